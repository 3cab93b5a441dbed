"""Winches that wind length on elastic cables (docs/cables.md) against today's rigid run:
a 10 s run of the C loop at the same step (1 kHz RK4, control at every stage), on the
default robot and suspended8, Slotine-Li (which tracks on both kinds of winch) on rigid
cables with tension sources and on Dyneema-like elastic cables with length winches, and
the cable-space PID on the latter. Issue 21's target: at most 2× the rigid run."""

from __future__ import annotations

import numpy as np

from bench.timing import table
from cablesim.control.laws import make_controller
from cablesim.io import robot_file
from cablesim.model.cables import make_model
from cablesim.sim.plant import Actuators, Plant
from cablesim.sim.simulator import simulate

ROBOTS = ("default", "suspended8")
DT = 1e-3
EA, DAMPING = 1e5, 50.0  # Dyneema-like, as tools/winch_study.py
TARGET = 2.0


def runs(name: str) -> dict[str, tuple]:
    """{what: (plant, controller, trajectory)} of one robot: the rigid run and the elastic ones."""
    cfg = robot_file.load(name)
    elastic = cfg.robot.replace(cable_models=make_model("elastic", axial_stiffness=EA, damping=DAMPING))
    winches = Plant(elastic, actuators=Actuators(control="length"))
    return {
        "rigid": (Plant(cfg.robot), make_controller("slotine-li", cfg.robot, cfg.estimate, cfg.gains),
                  cfg.trajectory),
        "elastic": (winches, make_controller("slotine-li", elastic, cfg.estimate, cfg.gains), cfg.trajectory),
        "pid": (winches, make_controller("pid", elastic, elastic.params, cfg.gains), cfg.trajectory),
    }


def run(duration: float = 10.0, repeat: int = 7) -> str:
    cases = {name: runs(name) for name in ROBOTS}
    for robot_runs in cases.values():  # build or load the library; the step-size checks
        for plant, law, trajectory in robot_runs.values():
            simulate(plant, law, trajectory, duration=min(duration, 0.01), dt=DT, record="summary")
    seconds: dict[tuple[str, str], list[float]] = {(n, w): [] for n, r in cases.items() for w in r}
    for _ in range(repeat):  # interleaved, so that the shared machine's load falls on all alike
        for name, robot_runs in cases.items():
            for what, (plant, law, trajectory) in robot_runs.items():
                summary = simulate(plant, law, trajectory, duration=duration, dt=DT, record="summary")
                seconds[name, what].append(summary.wall_time_s)
    rows = []
    for name in ROBOTS:
        rigid = float(np.median(seconds[name, "rigid"]))
        rows.append([f"{duration:g} s slotine-li, rigid cables, tension sources, {name}", f"{rigid:.3f}",
                     "1.00", "", ""])
        for what, label in (("elastic", "slotine-li"), ("pid", "cable-space PID")):
            median = float(np.median(seconds[name, what]))
            ratio = median / rigid
            rows.append([f"the same with {label}, EA = {EA:.0e} N cables, length winches, {name}",
                         f"{median:.3f}", f"{ratio:.2f}", f"≤ {TARGET:g}× rigid",
                         "yes" if ratio <= TARGET else "NO"])
    return (f"## Winches that wind length (RK4 at {1 / DT:g} Hz)\n\n"
            + table(["what", "median (s)", "ratio", "target", "met"], rows))


if __name__ == "__main__":
    print(run())
