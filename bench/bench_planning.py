"""Time-optimal retiming: TOPP-RA on a 1,000-point path (issue 23: at most 1 s) against the
best uniform time scaling of the same path, computed in the same process from the same
constraint rows (exact: no search), on the default robot, suspended8 and CoGiRo. Each time
is the median of 3 runs; the whole retime is timed (constraints from the wrench-polytope
facets, TOPP-RA, sampling, the check of the written trajectory and its reserve plans).

    .venv/bin/python -m bench planning
"""

from __future__ import annotations

import cablesim
from bench.timing import median_seconds, table
from cablesim.planning.retime import DEFAULT_GRID, retime, uniform_scaling

ROBOTS = ("default", "suspended8", "cogiro")
TARGET_S = 1.0
REPEATS = 3


def run() -> str:
    rows = []
    for name in ROBOTS:
        cfg = cablesim.load(name)
        robot, path = cfg.robot, cfg.trajectory
        result = retime(robot, path)
        seconds = median_seconds(lambda r=robot, p=path: retime(r, p), repeat=REPEATS, min_time=0.0)
        uniform = median_seconds(lambda r=robot, p=path: uniform_scaling(r, p), repeat=REPEATS, min_time=0.0)
        rows.append([f"{name} ({robot.n_cables} cables)", f"{seconds:.2f}", f"{TARGET_S:g}",
                     "yes" if seconds <= TARGET_S else "NO", str(result.rounds), f"{uniform:.3f}",
                     f"{result.duration:.3f}", f"{result.uniform_duration:.3f}",
                     f"{result.uniform_duration / result.duration:.2f}×"])
    return (f"## Time-optimal retiming ({DEFAULT_GRID} points)\n\n"
            + table(["robot", "retime (s)", "target (s)", "met", "plans", "uniform scaling (s)",
                     "time-optimal duration (s)", "uniform duration (s)", "faster"], rows))


if __name__ == "__main__":
    print(run())
