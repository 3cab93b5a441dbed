"""Workspace kinds: time per grid point of each kind (:func:`cablesim.analysis.kinds.kind_workspace`)
against a linear-programming check of the same condition, point by point, in the same run.

The checks (``scipy.optimize.linprog``, HiGHS) on an evenly spaced subsample of the grid's points,
each with its own structure matrix:

* wrench-feasible: is there tension_lower ≤ u ≤ tension_max with K u = g (the weight)?
* static: the same program (the method must find tensions where it has a solution);
* closure: max t subject to K u = 0, Σu = 1, u ≥ t (positive where a strictly positive null
  vector exists), with the rank of K by SVD;
* interference: for each pair of cables, the ∞-norm distance between their segments,
  min τ subject to |p0 + s d1 − q0 − t d2|_k ≤ τ, s, t ∈ [0, 1] (one program per pair); the
  Euclidean distance lies within [1, √3] times it, so the answer is decided where the
  diameter is outside that band.

Every time is the median of repeated runs (``bench.timing.median_seconds``); "same answer"
counts the points where the kind and the check agree, of those the check decides (away from
the border by 1e-6 of the kind's value).

    .venv/bin/python -m bench kinds
    .venv/bin/python -m bench.bench_kinds --tiny     # a 3³ grid, to see that it runs
"""

from __future__ import annotations

import argparse
import math

import numpy as np
from scipy.optimize import linprog

import cablesim
from bench.timing import median_seconds, table
from cablesim.analysis import kinds
from cablesim.model.robot import CableRobot

ROBOTS = ("default", "suspended8", "constrained8", "ipanema2")


def lp_feasible(robot: CableRobot, q: np.ndarray) -> bool:
    bounds = [(lo, None if math.isinf(up) else up)
              for lo, up in zip(robot.tension_lower, robot.tension_max, strict=True)]
    result = linprog(np.zeros(robot.n_cables), A_eq=robot.structure_matrix(q), b_eq=robot.gravity_vector(q),
                     bounds=bounds, method="highs")
    return result.status == 0


def lp_closure(robot: CableRobot, q: np.ndarray) -> bool | None:
    """Rank 6 (SVD) and a strictly positive null vector: the largest t with K u = 0, Σu = 1,
    u ≥ t is positive; None within 1e-6 of zero (the border)."""
    K = robot.newton_euler_structure_matrix(q)
    if np.linalg.svd(K, compute_uv=False)[-1] < 1e-9:
        return False
    n = K.shape[1]
    A_eq = np.vstack([np.hstack([K, np.zeros((6, 1))]), np.r_[np.ones(n), 0.0]])
    result = linprog(np.r_[np.zeros(n), -1.0], A_ub=np.hstack([-np.eye(n), np.ones((n, 1))]),
                     b_ub=np.zeros(n), A_eq=A_eq, b_eq=np.r_[np.zeros(6), 1.0],
                     bounds=[(None, None)] * (n + 1), method="highs")
    if result.status != 0:
        return False
    return None if abs(result.fun) < 1e-6 else -result.fun > 0


def lp_infinity_distances(robot: CableRobot, q: np.ndarray) -> np.ndarray:
    """The ∞-norm distance between the segments of each pair that kinds compares."""
    starts = q[:3] + robot.platform_anchors @ robot.rotation_matrix(q).T
    ends = starts + robot.cable_vectors(q)
    distances = []
    for i, j in zip(*kinds.cable_pairs(robot), strict=True):
        d1, d2, r = ends[i] - starts[i], ends[j] - starts[j], starts[i] - starts[j]
        rows = np.column_stack([d1, -d2, -np.ones(3)])  # (r + s d1 − t d2)_k − τ ≤ 0 and its negative
        A_ub = np.vstack([rows, np.column_stack([-d1, d2, -np.ones(3)])])
        result = linprog([0.0, 0.0, 1.0], A_ub=A_ub, b_ub=np.r_[-r, r], bounds=[(0, 1), (0, 1), (0, None)],
                         method="highs")
        distances.append(result.fun)
    return np.array(distances)


def lp_check(robot: CableRobot, kind: str, q: np.ndarray, diameter: float) -> bool | None:
    """The check's answer for one pose; None where it cannot decide (interference in the √3 band)."""
    if kind in ("wrench-feasible", "static"):
        return lp_feasible(robot, q)
    if kind == "closure":
        return lp_closure(robot, q)
    distance = lp_infinity_distances(robot, q)
    if np.any(math.sqrt(3) * distance < diameter):
        return False
    return True if np.all(distance >= diameter) else None


def measure(name: str, kind: str, resolution: int, baseline_points: int, repeats: int) -> list[object]:
    cfg = cablesim.load(name)
    robot, settings = cfg.robot, cfg.kind_settings()

    def grid() -> kinds.KindResult:
        return kinds.kind_workspace(robot, kind, settings=settings, resolution=resolution)

    result = grid()
    grid_s = median_seconds(grid, repeat=repeats)
    positions = result.positions().reshape(-1, 3)
    chosen = np.linspace(0, len(positions) - 1, baseline_points).round().astype(int)
    poses = np.hstack([positions[chosen], np.zeros((len(chosen), 3))])
    baseline_s = median_seconds(lambda: [lp_check(robot, kind, q, cfg.cable_diameter) for q in poses],
                                repeat=max(1, repeats // 2), min_time=0.0)
    answers = [lp_check(robot, kind, q, cfg.cable_diameter) for q in poses]
    held = result.held.reshape(-1)[chosen]
    # Away from the border, where either answer is right (closure: the check says where that is).
    clear = (np.abs(result.value.reshape(-1)[chosen]) > 1e-6 if kind != "closure"
             else np.ones(len(chosen), dtype=bool))
    decided = [k for k, answer in enumerate(answers) if answer is not None and clear[k]]
    if kind == "static" and robot.tension_method in ("closed-form", "puncture"):
        agree = sum(1 for k in decided if not held[k] or answers[k])  # incomplete: held ⊂ feasible
    else:
        agree = sum(1 for k in decided if held[k] == answers[k])
    per_point_us = 1e6 * grid_s / result.value.size
    baseline_us = 1e6 * baseline_s / len(poses)
    return [name, kind, robot.n_cables, result.value.size, f"{per_point_us:,.1f}", f"{baseline_us:,.0f}",
            f"{baseline_us / per_point_us:,.0f}×", f"{agree}/{len(decided)}", f"{result.held.mean():.1%}"]


def run(resolution: int = 20, baseline_points: int = 100, repeats: int = 5,
        robots: tuple[str, ...] = ROBOTS) -> str:
    """The benchmark as a Markdown section."""
    rows = [measure(name, kind, resolution, baseline_points, repeats)
            for name in robots for kind in kinds.KINDS]
    headers = ["robot", "kind", "cables", "grid points", "kind (µs/point)", "linprog check (µs/point)",
               "speed-up", "same answer", "held"]
    return (f"## Workspace kinds\n\n{resolution}³ grid at Θ = 0 on each robot file's settings (cable "
            f"diameter, platform shape, tension method); median of {repeats} runs; the linprog checks on "
            f"{baseline_points} of the points. The orientation workspace and the first failures evaluate "
            "the same kinds pose by pose.\n\n" + table(headers, rows))


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tiny", action="store_true", help="a 3³ grid, 3 checked points, 1 repeat")
    tiny = parser.parse_args().tiny
    print(run(3, 3, 1, ("default", "constrained8")) if tiny else run())
