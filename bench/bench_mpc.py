"""Model predictive control's step: the mpc law's command per 1 kHz control period (a QP of
n · 10 tensions, cs_mpc_command) on the default robot and suspended8, in the C loop (a run's
wall time per control period, less inverse dynamics' in the same loop: the QP's share) and
as one call from Python; issue 24's target is one control period, 1 ms, at horizon 10."""

from __future__ import annotations

import numpy as np

from bench.timing import median_seconds, table
from cablesim.control.laws import make_controller
from cablesim.io import robot_file
from cablesim.sim.simulator import simulate

RATE_HZ = 1000.0
RUN_S = 2.0  # of the robot's own path, sampled at RATE_HZ
TARGET_S = 1e-3  # one control period at 1 kHz


def _loop_seconds(name: str, law_name: str) -> float:
    """Median wall time of a RUN_S run with ``law_name`` at RATE_HZ, per control period."""
    cfg = robot_file.load(name)
    law = make_controller(law_name, cfg.robot, cfg.robot.params, cfg.gains, rate_hz=RATE_HZ)
    simulate(cfg.robot, law, cfg.trajectory, duration=0.01)  # build or load the library
    runs = [simulate(cfg.robot, make_controller(law_name, cfg.robot, cfg.robot.params, cfg.gains,
                                                rate_hz=RATE_HZ), cfg.trajectory, duration=RUN_S,
                     record="summary").wall_time_s for _ in range(5)]
    return float(np.median(runs)) / (RUN_S * RATE_HZ)


def _call_seconds(name: str) -> float:
    """One MpcController.command from Python on the path, warm-started as in a loop."""
    cfg = robot_file.load(name)
    law = make_controller("mpc", cfg.robot, cfg.robot.params, cfg.gains, rate_hz=RATE_HZ)
    q, qd, qdd = cfg.trajectory.evaluate(law.horizon_times(1.0))
    return median_seconds(lambda: law.command(q[0], qd[0], (q, qd, qdd)))


def run() -> str:
    rows = []
    for name in ("default", "suspended8"):
        n = robot_file.load(name).robot.n_cables
        mpc, inverse = _loop_seconds(name, "mpc"), _loop_seconds(name, "inverse-dynamics")
        step = mpc - inverse
        rows.append([f"mpc step in the C loop, {name} ({n} cables, QP of {10 * n})", f"{1e6 * mpc:.0f}",
                     f"{1e6 * step:.0f}", "≤ 1000 µs", "yes" if mpc <= TARGET_S else "NO"])
        call = _call_seconds(name)
        rows.append([f"MpcController.command from Python, {name}", f"{1e6 * call:.0f}", "", "", ""])
    headers = ["what", "per control period (µs)", "beyond inverse dynamics (µs)", "target", "met"]
    return "## Model predictive control\n\n" + table(headers, rows)


if __name__ == "__main__":
    print(run())
