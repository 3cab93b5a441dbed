"""Wrench-feasible workspace: the batched hyperplane-shifting grid against the
straightforward baseline, one ``scipy.optimize.linprog`` feasibility problem per point.

Both run in the same process on the same poses. The grid is timed whole (structure
matrices included); the baseline on an evenly spaced subsample of the grid's points
(per point: its structure matrix and one LP), scaled to points per second. Every time is
the median of repeated runs (``bench.timing.median_seconds``). The target is a speed-up
of at least 20×.

    .venv/bin/python -m bench workspace
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import linprog

import cablesim
from bench.timing import median_seconds, table
from cablesim.analysis import workspace as ws

ROBOTS = ("default", "suspended8", "constrained8")
TARGET_SPEEDUP = 20.0


def linprog_feasible(robot: cablesim.CableRobot, q: np.ndarray) -> bool:
    """The baseline: is there tension_min ≤ u ≤ tension_max with K(q) u = g(q)?"""
    bounds = [(lo, None if math.isinf(up) else up)
              for lo, up in zip(robot.tension_min, robot.tension_max, strict=True)]
    result = linprog(np.zeros(robot.n_cables), A_eq=robot.structure_matrix(q),
                     b_eq=robot.gravity_vector(q), bounds=bounds, method="highs")
    return result.status == 0


def measure(name: str, resolution: int = 20, baseline_points: int = 200,
            repeats: int = 5) -> dict[str, float | int | str]:
    """Points per second of both methods on one robot, and how often they agree."""
    robot = cablesim.load_robot(name)
    grid = ws.wrench_feasible_workspace(robot, resolution=resolution)  # also warms caches
    grid_s = median_seconds(lambda: ws.wrench_feasible_workspace(robot, resolution=resolution),
                            repeat=repeats)
    positions = grid.positions().reshape(-1, 3)
    chosen = np.linspace(0, len(positions) - 1, baseline_points).round().astype(int)
    poses = np.hstack([positions[chosen], np.zeros((len(chosen), 3))])
    baseline_s = median_seconds(lambda: [linprog_feasible(robot, q) for q in poses],
                                repeat=max(1, repeats // 2), min_time=0.0)
    margins = grid.margin.reshape(-1)[chosen]
    decided = np.abs(margins) > 1e-6
    answers = np.array([linprog_feasible(robot, q) for q in poses])
    agree = int(np.sum(answers[decided] == (margins[decided] > 0)))
    grid_rate = grid.margin.size / grid_s
    baseline_rate = len(poses) / baseline_s
    return {"robot": name, "cables": robot.n_cables, "points": int(grid.margin.size),
            "grid_rate": grid_rate, "baseline_rate": baseline_rate,
            "speedup": grid_rate / baseline_rate, "agree": agree, "decided": int(decided.sum()),
            "feasible_fraction": float(grid.feasible.mean())}


def run(resolution: int = 20, baseline_points: int = 200, repeats: int = 5) -> str:
    """The benchmark as a Markdown section."""
    rows = []
    for name in ROBOTS:
        row = measure(name, resolution, baseline_points, repeats)
        below = "" if row["speedup"] >= TARGET_SPEEDUP else f" (below {TARGET_SPEEDUP:.0f}×)"
        rows.append([row["robot"], row["cables"], row["points"], f"{row['grid_rate']:,.0f}",
                     f"{row['baseline_rate']:,.0f}", f"{row['speedup']:.0f}×{below}",
                     f"{row['agree']}/{row['decided']}", f"{row['feasible_fraction']:.1%}"])
    headers = ["robot", "cables", "grid points", "hyperplane shifting (points/s)",
               "linprog per point (points/s)", "speed-up", "same answer", "feasible"]
    return (f"## Wrench-feasible workspace\n\n{resolution}³ grid at Θ = 0, static gravity; "
            f"median of {repeats} runs; linprog on {baseline_points} of the points, scaled. "
            f"Target: ≥ {TARGET_SPEEDUP:.0f}×.\n\n" + table(headers, rows))


if __name__ == "__main__":
    print(run())
