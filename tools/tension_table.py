"""docs/tensions.md's table: each distribution method on built-in robots' default paths.

    python tools/tension_table.py [ROBOT ...]

For each robot (default: segesta, cogiro, suspended8) and each method for more than six
cables, the desired path is sampled at 1 kHz and at 10 kHz, its wrench M q̈ + c + g
distributed by the robot (its limits and floor) with that method, and the table gives the
least and the largest tension, the mean sum of tensions and the largest step of a cable's
tension per ms (cablesim.analysis.continuity) at both rates: a method continuous along the
path gives about the same rate at both, a jump gives ten times the rate at 10 kHz.
"""

from __future__ import annotations

import sys

import numpy as np

from cablesim.analysis.continuity import largest_step
from cablesim.io import robot_file
from cablesim.tensions.distribute import METHODS

ROBOTS = ("segesta", "cogiro", "suspended8")
RATES_HZ = (1_000, 10_000)


def header() -> list[str]:
    return ["| robot | method | tensions (N) | mean Σu (N) | step at 1 kHz (N/ms) | step at 10 kHz (N/ms) |",
            "| --- | --- | ---: | ---: | ---: | ---: |"]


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
                u = distributing.inverse_dynamics(*trajectory.evaluate(times))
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
