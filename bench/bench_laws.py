"""The cost per step of issue 24's laws against today's adaptive law (the paper's), in the same
loop and the same run: a 10 s run of the default robot's path from Table 2, the controller
sampled at 1 kHz (composite adaptation and the observer need a period), each law's median
wall time over 7 interleaved runs, as a ratio to the paper's law's. Issue 24's target: at
most 1.5 times its cost per step. Model predictive control has its own section (mpc)."""

from __future__ import annotations

import dataclasses

import numpy as np

from bench.timing import table
from cablesim.control.gains import Adaptation, Observer
from cablesim.control.laws import make_controller
from cablesim.io import robot_file
from cablesim.sim.simulator import simulate

RATE_HZ = 1000.0
REPEATS = 7
TARGET_RATIO = 1.5
# (label, law, adaptation, observer bandwidth Hz, tension method or None: the robot's): the
# paper's law first, the baseline
VARIANTS = (
    ("the paper's adaptive law (baseline)", "adaptive", Adaptation(), 0.0, None),
    ("adaptive, σ-modification", "adaptive", Adaptation(modification="sigma", sigma=3e-4), 0.0, None),
    ("adaptive, e-modification", "adaptive", Adaptation(modification="e", nu=0.02), 0.0, None),
    ("adaptive, dead zone", "adaptive", Adaptation(dead_zone=0.05), 0.0, None),
    ("adaptive, saturation deficit", "adaptive", Adaptation(saturation="deficit"), 0.0, None),
    ("adaptive, observer 2 Hz", "adaptive", Adaptation(), 2.0, None),
    ("slotine-li", "slotine-li", Adaptation(), 0.0, None),
    ("slotine-li, composite (2 Hz, r = 1)", "slotine-li",
     Adaptation(composite=True, filter_hz=2.0, prediction_gain=1.0), 0.0, None),
    ("slotine-li, composite, saturation deficit", "slotine-li",
     Adaptation(composite=True, filter_hz=2.0, prediction_gain=1.0, saturation="deficit"), 0.0, None),
    ("slotine-li, observer 2 Hz", "slotine-li", Adaptation(), 2.0, None),
    ("inverse dynamics, observer 2 Hz", "inverse-dynamics", Adaptation(), 2.0, None),
    ("slotine-li, composite, bounded (qp, deficit)", "slotine-li",
     Adaptation(composite=True, filter_hz=2.0, prediction_gain=1.0, saturation="deficit"), 0.0, "qp"),
)


def run() -> str:
    cfg = robot_file.load("default")
    laws = []
    robots = []
    for _, law, adaptation, hz, method in VARIANTS:
        gains = dataclasses.replace(cfg.gains, adaptation=adaptation, observer=Observer(hz))
        robot = cfg.robot if method is None else cfg.robot.replace(tension_method=method)
        robots.append(robot)
        laws.append(lambda law=law, gains=gains, robot=robot: make_controller(law, robot, cfg.estimate, gains,
                                                                             rate_hz=RATE_HZ))
    simulate(cfg.robot, laws[0](), cfg.trajectory, duration=0.01)  # build or load the library
    seconds: list[list[float]] = [[] for _ in VARIANTS]
    for _ in range(REPEATS):  # interleaved, so that the machine's load falls on all alike
        for k, make in enumerate(laws):
            result = simulate(robots[k], make(), cfg.trajectory, record="summary")
            seconds[k].append(result.wall_time_s)
    medians = [float(np.median(s)) for s in seconds]
    steps = cfg.trajectory.duration * RATE_HZ
    rows = []
    for (label, *_), median in zip(VARIANTS, medians, strict=True):
        ratio = median / medians[0]
        rows.append([label, f"{1e6 * median / steps:.2f}", f"{ratio:.2f}", f"≤ {TARGET_RATIO:g}×",
                     "yes" if ratio <= TARGET_RATIO else "NO"])
    return ("## The adaptive laws' modifications: cost per step (default robot, 1 kHz, 10 s)\n\n"
            + table(["law", "µs per step", "ratio", "target", "met"], rows))


if __name__ == "__main__":
    print(run())
