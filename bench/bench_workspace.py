"""Wrench-feasible workspace: the batched hyperplane-shifting grid against the
straightforward baseline, one ``scipy.optimize.linprog`` feasibility problem per point.

Both run in the same process on the same poses. The grid is timed whole (structure
matrices included); the baseline on an evenly spaced subsample of the grid's points
(per point: its structure matrix and one LP), scaled to points per second. Every time is
the median of repeated runs. The target is a speed-up of at least 20×.

    .venv/bin/python bench/bench_workspace.py
"""

from __future__ import annotations

import math
import statistics
import timeit

import numpy as np
from scipy.optimize import linprog

import cablesim
from cablesim import workspace as ws

ROBOTS = ("default", "suspended8", "constrained8")
TARGET_SPEEDUP = 20.0


def linprog_feasible(robot: cablesim.CableRobot, q: np.ndarray) -> bool:
    """The baseline: is there tension_min ≤ u ≤ tension_max with K(q) u = g(q)?"""
    bounds = [(lo, None if math.isinf(up) else up)
              for lo, up in zip(robot.tension_min, robot.tension_max, strict=True)]
    result = linprog(np.zeros(robot.n_cables), A_eq=robot.structure_matrix(q),
                     b_eq=robot.gravity_vector(q), bounds=bounds, method="highs")
    return result.status == 0


def _median_seconds(function, repeats: int) -> float:
    return statistics.median(timeit.repeat(function, number=1, repeat=repeats))


def measure(name: str, resolution: int = 20, baseline_points: int = 200,
            repeats: int = 5) -> dict[str, float | int | str]:
    """Points per second of both methods on one robot, and how often they agree."""
    robot = cablesim.load_robot(name)
    grid = ws.wrench_feasible_workspace(robot, resolution=resolution)  # also warms caches
    grid_s = _median_seconds(lambda: ws.wrench_feasible_workspace(robot, resolution=resolution),
                             repeats)
    positions = grid.positions().reshape(-1, 3)
    chosen = np.linspace(0, len(positions) - 1, baseline_points).round().astype(int)
    poses = np.hstack([positions[chosen], np.zeros((len(chosen), 3))])
    baseline_s = _median_seconds(lambda: [linprog_feasible(robot, q) for q in poses],
                                 max(1, repeats // 2))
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
    """The benchmark as a Markdown table."""
    rows = [measure(name, resolution, baseline_points, repeats) for name in ROBOTS]
    lines = [
        f"Wrench-feasible workspace, {resolution}³ grid at Θ = 0 (median of {repeats} runs; "
        f"linprog on {baseline_points} of the points, scaled)",
        "",
        "| robot | cables | grid points | hyperplane shifting (points/s) | linprog per point "
        "(points/s) | speed-up | same answer | feasible |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for row in rows:
        verdict = "" if row["speedup"] >= TARGET_SPEEDUP else f" (below {TARGET_SPEEDUP:.0f}×)"
        lines.append(
            f"| {row['robot']} | {row['cables']} | {row['points']} | {row['grid_rate']:,.0f} | "
            f"{row['baseline_rate']:,.0f} | {row['speedup']:.0f}×{verdict} | "
            f"{row['agree']}/{row['decided']} | {row['feasible_fraction']:.1%} |"
        )
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    print(run())
