"""Closed-loop simulation speed: the C loop on every built-in robot against the default
robot, the NumPy oracle of the tests, cold starts in new processes, and the whole
`cablesim reproduce` command."""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from bench.timing import median_seconds, table
from cablesim.control.laws import make_controller
from cablesim.io import robot_file
from cablesim.sim.simulator import simulate

ORACLE_SECONDS = 0.5  # the NumPy loop runs 0.5 s of the 10 s scenario; scaled by 20 below
# A new process's first 10 s run, library load included (wall_time_s counts from the call).
COLD = """
import time
start = time.perf_counter()
import cablesim
from cablesim.control.laws import make_controller
from cablesim.sim.simulator import simulate
imported = time.perf_counter()
cfg = cablesim.load()
law = make_controller("adaptive", cfg.robot, cfg.estimate, cfg.gains)
result = simulate(cfg.robot, law, cfg.trajectory)
print(imported - start, time.perf_counter() - imported)
"""


def _adaptive(robot: str = "default"):
    cfg = robot_file.load(robot)
    return cfg, make_controller("adaptive", cfg.robot, cfg.estimate, cfg.gains)


def _oracle_seconds() -> float:
    from tests import oracle  # the tests' NumPy loop

    cfg, law = _adaptive()
    numpy_law = oracle.NumpyLaw("adaptive", cfg.robot, cfg.gains)
    q0, qd0, _ = cfg.trajectory.evaluate(0.0)
    steps = round(ORACLE_SECONDS / 1e-3)
    return median_seconds(lambda: oracle.run(numpy_law, cfg.robot, cfg.trajectory, q0, qd0, law.estimate,
                                             steps, 1e-3), repeat=3, min_time=0.0) * 10 / ORACLE_SECONDS


def _cold(cache: str | None) -> tuple[float, float]:
    """(import, load robot + first 10 s run) of a new process; cache None: the usual cache."""
    env = dict(os.environ) if cache is None else {**os.environ, "CABLESIM_CACHE_DIR": cache}
    done = subprocess.run([sys.executable, "-c", COLD], check=True, capture_output=True, text=True, env=env)
    imported, run = (float(x) for x in done.stdout.split())
    return imported, run


def run() -> str:
    # Every built-in 3R3T robot (those the closed loop runs), interleaved (one run of each in turn,
    # seven times) so that the
    # shared machine's load falls on all of them alike; medians.
    runs = {name: _adaptive(name) for name in robot_file.robot_names("3R3T")}
    for robot_cfg, law in runs.values():
        simulate(robot_cfg.robot, law, robot_cfg.trajectory, duration=0.01)  # build or load the library
    seconds: dict[str, list[float]] = {name: [] for name in runs}
    for _ in range(7):
        for name, (robot_cfg, law) in runs.items():
            seconds[name].append(simulate(robot_cfg.robot, law, robot_cfg.trajectory).wall_time_s)
    default = float(np.median(seconds["default"]))
    rows = [["10 s adaptive run, 1 kHz RK4, default robot", f"{default:.3f}", "1.00", "< 0.5 s",
             "yes" if default < 0.5 else "NO"]]
    for name, (robot_cfg, _) in runs.items():
        if name == "default":
            continue
        median = float(np.median(seconds[name]))
        robot = robot_cfg.robot
        rows.append([f"the same on {name} ({robot.n_cables} cables, {robot.tension_method})", f"{median:.3f}",
                     f"{median / default:.2f}", "≤ 2× default", "yes" if median <= 2 * default else "NO"])
    oracle = _oracle_seconds()
    rows.append(["the same run, the tests' NumPy oracle (0.5 s run × 20)", f"{oracle:.1f}",
                 f"{oracle / default:.0f}", "", ""])
    warm = sorted(_cold(None) for _ in range(3))[1]
    rows.append(["new process: first 10 s run, library load included", f"{warm[1]:.3f}", "", "< 0.5 s",
                 "yes" if warm[1] < 0.5 else "NO"])
    rows.append(["new process: `import cablesim` and the simulator", f"{warm[0]:.3f}", "", "", ""])
    with tempfile.TemporaryDirectory() as cache:
        cold = _cold(cache)
    rows.append(["empty cache: first 10 s run, compiling the library", f"{cold[1]:.2f}", "", "< 5 s",
                 "yes" if cold[1] < 5 else "NO"])
    for figures in (["--no-figures"], []):
        runs = []
        for _ in range(5):
            with tempfile.TemporaryDirectory() as out:
                start = time.perf_counter()
                subprocess.run([sys.executable, "-m", "cablesim", "simulate", "--controller", "adaptive",
                                "--duration", "10", "--out", f"{out}/s", *figures],
                               check=True, capture_output=True)
                runs.append(time.perf_counter() - start)
        median = float(np.median(runs))
        what = "without figures" if figures else "with its 4 figures"
        rows.append([f"`cablesim simulate` 10 s, {what} (new process)", f"{median:.2f}", "",
                     "" if figures else "< 2 s", "" if figures else "yes" if median < 2 else "NO"])
    reproduce = []
    for _ in range(3):
        with tempfile.TemporaryDirectory() as out:
            start = time.perf_counter()
            subprocess.run([sys.executable, "-m", "cablesim", "reproduce", "--out", f"{out}/r"],
                           check=True, capture_output=True)
            reproduce.append(time.perf_counter() - start)
    reproduce_median = sorted(reproduce)[1]
    rows.append(["`cablesim reproduce` (5 runs + 7 figures, new process)", f"{reproduce_median:.2f}", "",
                 "< 20 s", "yes" if reproduce_median < 20 else "NO"])
    return "## Simulation\n\n" + table(["what", "median (s)", "ratio", "target", "met"], rows)


if __name__ == "__main__":
    print(run())
