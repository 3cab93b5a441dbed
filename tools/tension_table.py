"""docs/tensions.md's table: each distribution method on built-in robots' default paths.

    python tools/tension_table.py [ROBOT ...]

For each robot (default: segesta, cogiro, suspended8) and each method for more than six
cables, the desired path is sampled at 1 kHz and at 10 kHz, its wrench M q̈ + c + g
distributed within the robot's limits and floor by that method as the C loop has it
(cs_distribute; Python's twin where C refuses, the barycentre beyond 8 cables), and the
table gives the least and the largest tension, the mean sum of tensions and the largest step
of a cable's tension per ms (cablesim.analysis.continuity) at both rates: a method
continuous along the path gives about the same rate at both, a jump ten times the rate at
10 kHz.
"""

from __future__ import annotations

import sys

import numpy as np

from cablesim.analysis.continuity import largest_step
from cablesim.io import robot_file
from cablesim.model.robot import CableRobot
from cablesim.native import calls
from cablesim.tensions.distribute import METHODS

ROBOTS = ("segesta", "cogiro", "suspended8")
RATES_HZ = (1_000, 10_000)


def header() -> list[str]:
    return ["| robot | method | tensions (N) | mean Σu (N) | step at 1 kHz (N/ms) | step at 10 kHz (N/ms) |",
            "| --- | --- | ---: | ---: | ---: | ---: |"]


def path_tensions(robot: CableRobot, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
    """(N, n) tensions of the path's wrenches, as the C loop distributes them; ValueError
    where the method finds none."""
    try:
        calls.c_method(robot.tension_method, robot.n_cables)
    except ValueError:  # a method or size the C loop refuses: Python's twin
        return robot.inverse_dynamics(q, qd, qdd)
    K, w = robot.newton_euler_structure_matrix(q), robot.newton_euler_wrench(q, qd, qdd)
    tensions = np.empty((len(q), robot.n_cables))
    for k in range(len(q)):
        _, tensions[k], feasible, _ = calls.distribute(robot.tension_method, K[k], w[k], robot.tension_lower,
                                                       robot.tension_max)
        if not feasible:
            raise ValueError(f"no tensions at pose {k} of the path")
    return tensions


def rows(name: str) -> list[str]:
    """The table's rows of robot ``name``, one per method (its own method marked)."""
    cfg = robot_file.load(name)
    robot, trajectory = cfg.robot, cfg.trajectory
    lines = []
    for method in METHODS:
        if method == "exact":  # six cables only
            continue
        distributing = robot.replace(tension_method=method)
        steps, tensions = [], None
        for rate in RATES_HZ:
            times = np.arange(0.0, trajectory.duration + 0.5 / rate, 1.0 / rate)
            try:
                u = path_tensions(distributing, *trajectory.evaluate(times))
            except ValueError as error:  # a method that finds no tensions somewhere on the path
                lines.append(f"| {name} | {method} | fails: {error} | | | |")
                break
            steps.append(largest_step(times, u).N_per_ms)
            tensions = u if tensions is None else tensions
        else:
            assert tensions is not None
            own = " (the file's)" if method == robot.tension_method else ""
            lines.append(f"| {name} | {method}{own} | {tensions.min():.3g}..{tensions.max():.4g} | "
                         f"{tensions.sum(axis=1).mean():.4g} | {steps[0]:.3g} | {steps[1]:.3g} |")
    return lines


def main(argv: list[str]) -> int:
    print("\n".join(header()))
    for name in argv or ROBOTS:
        print("\n".join(rows(name)), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
