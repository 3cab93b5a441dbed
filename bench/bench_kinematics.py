"""Forward kinematics against ``scipy.optimize.least_squares`` with the same analytic Jacobian.

For each built-in robot: random poses of its wrench-feasible workspace (angles within
±20°, :func:`cablesim.analysis.workspace.feasible_poses`) and its own trajectory sampled at
1 kHz. The baseline is ``least_squares(method="lm")`` on the same residual l(q) − L with
the Jacobian −Kᵀ from the robot's generated kernels, tolerances at 1e-15 so that it reaches
the same accuracy; warm-started along the trajectory from the previous pose, and cold from
the workspace centre (unrotated), which is what a solver without our starts would do.
Accuracy is the largest pose error over the random poses (cold starts). Times are medians
of repeats (``bench.timing``).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable

import numpy as np
from scipy.optimize import least_squares

from bench.timing import median_seconds, table
from cablesim import forward_kinematics, load, load_robot, robot_names
from cablesim.analysis.workspace import feasible_poses
from cablesim.model.geometry import default_bounds
from cablesim.model.robot import CableRobot

POSES = 200
TILT_RAD = np.radians(20.0)
RATE_HZ = 1000
BASELINE_POSES = 100  # least_squares is slow: a sub-sample of the trajectory
TARGET_WARM_US, TARGET_COLD_US = 20.0, 200.0
REPEATS = 5


def trajectory(name: str) -> np.ndarray:
    """The robot file's own trajectory, sampled at RATE_HZ."""
    cfg = load(name)
    return cfg.trajectory.evaluate(np.arange(0.0, cfg.trajectory.duration, 1.0 / RATE_HZ))[0]


def scipy_solve(robot: CableRobot, lengths: np.ndarray, start: np.ndarray) -> np.ndarray:
    result = least_squares(lambda q: robot.cable_lengths(q) - lengths, start,
                           jac=lambda q: -robot.structure_matrix(q).T, method="lm",
                           xtol=1e-15, ftol=1e-15, gtol=1e-15)
    return np.asarray(result.x)


def per_call_us(solve: Callable[[int], object], count: int) -> float:
    """Median µs of one call of solve(k), cycling k through range(count)."""
    calls = itertools.count()
    return 1e6 * median_seconds(lambda: solve(next(calls) % count), repeat=REPEATS, min_time=0.05)


def robot_row(name: str, rng: np.random.Generator) -> tuple[list[str], str]:
    robot = load_robot(name)
    poses = feasible_poses(robot, POSES, rng, tilt=TILT_RAD)
    lengths = robot.cable_lengths(poses)
    path = trajectory(name)
    path_lengths = robot.cable_lengths(path)
    forward_kinematics(robot, lengths[:2])  # load the compiled solver before timing

    cold = forward_kinematics(robot, lengths, warm_start=False)
    error = np.abs(cold.q - poses)
    warm = forward_kinematics(robot, path_lengths)
    warm_error = float(np.max(np.abs(warm.q - path)))
    cold_us = per_call_us(lambda k: forward_kinematics(robot, lengths[k]), POSES)
    warm_us = 1e6 * median_seconds(lambda: forward_kinematics(robot, path_lengths),
                                   repeat=REPEATS, min_time=0.0) / len(path)

    centre = np.zeros(6)
    centre[:3] = np.array(default_bounds(robot)).mean(axis=1)
    scipy_cold_us = per_call_us(lambda k: scipy_solve(robot, lengths[k], centre), POSES)
    scipy_found = sum(np.max(np.abs(scipy_solve(robot, target, centre) - q)) < 1e-9
                      for q, target in zip(poses, lengths, strict=True))
    sub = path_lengths[:BASELINE_POSES]

    def scipy_warm() -> None:
        q = path[0]
        for target in sub:
            q = scipy_solve(robot, target, q)

    scipy_warm_us = 1e6 * median_seconds(scipy_warm, repeat=REPEATS, min_time=0.0) / len(sub)
    row = [
        f"{name} (n = {robot.n_cables})",
        f"{np.max(error[:, :3]):.1e}", f"{np.max(error[:, 3:]):.1e}",
        f"{int(np.sum(cold.converged))}/{POSES}",
        f"{warm_us:.1f}", f"{scipy_warm_us:.0f}", f"{scipy_warm_us / warm_us:.0f}×",
        f"{cold_us:.0f}", f"{scipy_cold_us:.0f}", f"{scipy_cold_us / cold_us:.0f}×",
        f"{scipy_found}/{POSES}",
    ]
    note = (f"{name}: trajectory of {len(path)} poses, max error {warm_error:.1e}, "
            f"{np.mean(warm.iterations):.1f} iterations per pose warm, "
            f"{np.mean(cold.iterations):.1f} cold.")
    return row, note


def run() -> str:
    rng = np.random.default_rng(0)
    rows, notes = zip(*(robot_row(name, rng) for name in robot_names("3R3T")), strict=True)
    headers = ["robot", "max position error (m)", "max angle error (rad)", "converged",
               f"warm µs/pose (≤ {TARGET_WARM_US:.0f})", "least_squares warm µs/pose", "speed-up",
               f"cold µs (≤ {TARGET_COLD_US:.0f})", "least_squares cold µs", "speed-up",
               "least_squares cold found"]
    return "\n".join(["## Forward kinematics", "", table(headers, rows), *notes, ""])


if __name__ == "__main__":
    print(run())
