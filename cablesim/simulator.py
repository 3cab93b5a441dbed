"""Closed-loop simulation: a controller tracking its trajectory on the true robot.

The plant always uses the robot's true parameters and saturates every commanded
tension into the robot's limits [tension_min, tension_max] (a cable cannot push, and a
winch has a largest force); every step in which either bound clamped a cable is
counted. Integration is fixed-step RK4 (1 kHz by default) of the state
[q, q̇, ρ̂]; the control is evaluated at every RK stage (not held over the step), and an
adaptive estimate is projected back into its admissible set after each step.

Two engines give the same answer (tests hold them to it):

* ``"reference"``: the controller objects of :mod:`cablesim.controllers` and the
  validated :class:`~cablesim.robot.CableRobot` methods, any number of cables;
* ``"fast"``: :mod:`cablesim.fastsim`, the same laws compiled with numba over the
  generated kernels (about 100× faster), for robots whose tension method is "exact"
  or "closed-form"; "auto" picks it wherever it applies.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from cablesim import checks, memory
from cablesim.controllers import Controller
from cablesim.defaults import check_step_size
from cablesim.failures import (
    DIVERGED_POSITION_ERROR_M,
    ESTIMATE_SINGULAR,
    GIMBAL_LOCK,
    NOT_FINITE,
    STRUCTURE_SINGULAR,
    TOO_FAR,
    SimulationDiverged,
)

# The desired path is checked every 10 ms; a structure matrix whose singular values span
# less than this ratio is refused well before the solve itself breaks down.
TRAJECTORY_CHECK_STEP_S = 0.01
TRAJECTORY_SINGULAR_RATIO = 1e-6
ENGINES = ("auto", "fast", "reference")
FAST_TENSION_METHODS = ("exact", "closed-form")
Progress = Callable[[float], None]  # called with the fraction done, 0..1
# Bytes recorded per step: q, q̇, their desired values, ρ̂ (at most 10), two flags (plus n tensions).
RECORD_BYTES_PER_STEP = 8 * (4 * 6 + 10) + 2


@dataclass
class SimulationResult:
    """Samples at every step k = 0..K (times t_k = k·dt)."""

    robot: str
    controller: str
    times: np.ndarray  # (K+1,)
    q: np.ndarray  # (K+1, 6)
    qd: np.ndarray  # (K+1, 6)
    q_desired: np.ndarray  # (K+1, 6)
    qd_desired: np.ndarray  # (K+1, 6)
    tensions: np.ndarray  # (K+1, n) commanded at t_k (before the plant saturates them)
    clamped: np.ndarray  # (K+1,) bool: the step from t_k saturated a cable at either limit in some RK stage
    feasible: np.ndarray  # (K+1,) bool: the command at t_k met its wrench within the tension limits
    estimate: np.ndarray  # (K+1, k) ρ̂ at t_k, k the size of the robot's ρ
    wall_time_s: float = 0.0
    engine: str = ""
    initial_estimate: str = "custom"  # "table1", "table2" or "custom": where ρ̂ started

    @property
    def position_error(self) -> np.ndarray:
        """|c − c_d| (m) at every sample."""
        return np.linalg.norm(self.q[:, :3] - self.q_desired[:, :3], axis=1)

    @property
    def orientation_error(self) -> np.ndarray:
        """|Θ − Θ_d| (rad) at every sample."""
        return np.linalg.norm(self.q[:, 3:] - self.q_desired[:, 3:], axis=1)

    def summary(self) -> dict:
        position, orientation = self.position_error, self.orientation_error
        return {
            "controller": self.controller,
            "initial_estimate": self.initial_estimate,
            "duration_s": float(self.times[-1]),
            "rms_position_error_m": float(np.sqrt(np.mean(position**2))),
            "max_position_error_m": float(position.max()),
            "final_position_error_m": float(position[-1]),
            "rms_orientation_error_rad": float(np.sqrt(np.mean(orientation**2))),
            "final_orientation_error_rad": float(orientation[-1]),
            "min_tension_N": float(self.tensions.min()),
            "max_tension_N": float(self.tensions.max()),
            "clamped_steps": int(self.clamped.sum()),
            "infeasible_steps": int(np.count_nonzero(~self.feasible)),
            "final_params": self.estimate[-1].tolist(),
            "wall_time_s": self.wall_time_s,
        }

    def arrays(self) -> dict[str, np.ndarray]:
        """The recorded data, for np.savez."""
        return {
            "times": self.times, "q": self.q, "qd": self.qd, "q_desired": self.q_desired,
            "qd_desired": self.qd_desired, "tensions": self.tensions, "clamped": self.clamped,
            "feasible": self.feasible,
            "estimate": self.estimate, "position_error": self.position_error,
            "orientation_error": self.orientation_error,
        }


def check_trajectory(controller: Controller, duration: float) -> None:
    """Refuse a desired motion that crosses the Euler singularity or a pose where the
    structure matrix loses rank: no controller can follow it there."""
    robot = controller.robot
    times = np.linspace(0.0, duration, max(2, int(duration / TRAJECTORY_CHECK_STEP_S) + 1))
    q_d, _, _ = controller.trajectory.evaluate(times)
    near_gimbal_lock = np.abs(np.cos(q_d[:, 4])) < 1e-3
    if np.any(near_gimbal_lock):
        t = times[np.argmax(near_gimbal_lock)]
        raise ValueError(f"the trajectory reaches θ2 = ±π/2 at t = {t:.3f} s, where P(Θ) is singular")
    singular = np.linalg.svd(robot.structure_matrix(q_d), compute_uv=False)
    ratio = singular[:, -1] / singular[:, 0]
    if np.any(ratio < TRAJECTORY_SINGULAR_RATIO):
        k = int(np.argmin(ratio))
        raise ValueError(
            f"the trajectory leaves the region where the structure matrix is invertible: at "
            f"t = {times[k]:.3f} s (q = {np.round(q_d[k], 4).tolist()}) its singular values "
            f"span a ratio of {ratio[k]:.2g}; move the path away from that pose"
        )


def simulate(
    controller: Controller,
    duration: float | None = None,
    dt: float = 1e-3,
    engine: str = "auto",
    progress: Progress | None = None,
    initial_state: tuple[ArrayLike, ArrayLike] | None = None,
) -> SimulationResult:
    """Track ``controller.trajectory`` for ``duration`` s (default: the trajectory's) with
    RK4 steps of ``dt``, from ``initial_state`` = (q, q̇) (default: on the trajectory at
    t = 0). ``engine`` is "fast", "reference" or "auto" (fast wherever it applies)."""
    robot = controller.robot
    if initial_state is None:
        q0, qd0, _ = controller.trajectory.evaluate(0.0)
    else:
        q0 = checks.vector_or_batch("initial q", initial_state[0], 6, "the pose at t = 0")
        qd0 = checks.vector_or_batch("initial qd", initial_state[1], 6, "the velocity at t = 0")
        if q0.ndim != 1 or qd0.ndim != 1:
            raise ValueError("initial_state must be one pose (6,) and one velocity (6,)")
    duration = controller.trajectory.duration if duration is None else float(duration)
    if not (math.isfinite(duration) and duration > 0):
        raise ValueError(f"duration must be a positive number of seconds, got {duration}")
    if not (math.isfinite(dt) and 0 < dt <= duration):
        raise ValueError(f"dt must be positive and at most the duration, got {dt}")
    steps = int(round(duration / dt))
    if abs(steps * dt - duration) > 1e-9 * duration:
        raise ValueError(
            f"dt = {dt:g} s does not divide the duration {duration:g} s ({duration / dt:.6g} steps); "
            f"use dt = {duration / max(steps, 1):.6g} s for {max(steps, 1)} steps"
        )
    memory.require((steps + 1) * (RECORD_BYTES_PER_STEP + 8 * robot.n_cables) + (2 * steps + 1) * 8 * 18,
                   f"recording {steps + 1:,} steps (duration {duration:g} s at dt = {dt:g} s)",
                   "shorten the duration or raise dt")
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {', '.join(ENGINES)}, got {engine!r}")
    compiled = (robot.tension_method in FAST_TENSION_METHODS and not robot.has_pulleys
                and robot.model.first_moment_index is None)
    known_law = False
    if engine != "reference" and compiled:
        from cablesim import fastsim  # numba: loaded only when the fast engine may run

        known_law = type(controller) in fastsim.LAW_CODES
    if engine == "auto":
        engine = "fast" if compiled and known_law else "reference"
    if engine == "fast" and robot.has_pulleys:
        raise ValueError("the fast engine compiles point-anchor cables only; this robot has "
                         "pulleys: use engine='reference'")
    if engine == "fast" and robot.model.first_moment_index is not None:
        raise ValueError("the fast engine compiles the 7-parameter model (pose at the centre of "
                         "mass); this robot's centre of mass is off its reference point: use "
                         "engine='reference'")
    if engine == "fast" and not compiled:
        raise ValueError(
            f"the fast engine compiles the tension methods {', '.join(FAST_TENSION_METHODS)}; this "
            f"robot uses {robot.tension_method!r}: use engine='reference'"
        )
    if engine == "fast" and not known_law:
        raise ValueError(
            f"the fast engine runs only the laws it has compiled, not {type(controller).__name__}, "
            "which may override them: use engine='reference'"
        )
    check_trajectory(controller, duration)
    check_step_size(controller, dt)
    times = np.arange(steps + 1) * dt
    q_desired, qd_desired, _ = controller.trajectory.evaluate(times)
    start = time.perf_counter()
    out = _allocate(steps, robot.n_cables, robot.model.size)
    if engine == "fast":
        fastsim.run(controller, q0, qd0, times, dt, progress, out)
    else:
        _run_reference(controller, q0, qd0, times, q_desired, dt, progress, out)
    return SimulationResult(
        robot=robot.name, controller=controller.name, times=times, q_desired=q_desired,
        qd_desired=qd_desired, wall_time_s=time.perf_counter() - start, engine=engine, **out,
    )


def _allocate(steps: int, n: int, n_params: int) -> dict[str, Any]:
    """The recorded arrays of a run, filled in place by the engines."""
    return {
        "q": np.zeros((steps + 1, 6)), "qd": np.zeros((steps + 1, 6)),
        "tensions": np.zeros((steps + 1, n)), "clamped": np.zeros(steps + 1, dtype=bool),
        "feasible": np.ones(steps + 1, dtype=bool),
        "estimate": np.zeros((steps + 1, n_params)),
    }


class _Stop(Exception):
    def __init__(self, cause: int) -> None:
        self.cause = cause


def _run_reference(
    controller: Controller, q: np.ndarray, qd: np.ndarray, times: np.ndarray,
    q_desired: np.ndarray, dt: float, progress: Progress | None, out: dict[str, Any],
) -> None:
    robot = controller.robot
    adaptive = controller.adaptive
    lower, upper = robot.tension_min, robot.tension_max
    steps = len(times) - 1
    estimate = controller.estimate.copy()

    def stage(t: float, q: np.ndarray, qd: np.ndarray, est: np.ndarray):
        # The same checks, in the same order, as the fast engine's stage.
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd)) and np.all(np.isfinite(est))):
            raise _Stop(NOT_FINITE)
        if abs(math.cos(q[4])) < checks.EULER_SINGULARITY_COS:
            raise _Stop(GIMBAL_LOCK)
        # Compiled code overflows to inf and goes on, where Python's float arithmetic
        # raises: each OverflowError below becomes what the fast engine's checks make of inf.
        try:
            try:
                command = controller.command(t, q, qd, estimate=est)
            except np.linalg.LinAlgError:
                raise _Stop(STRUCTURE_SINGULAR) from None
            if not np.all(np.isfinite(command.wrench)):
                raise _Stop(NOT_FINITE)
            applied = np.clip(command.tensions, lower, upper)
            qdd = robot.forward_dynamics(q, qd, applied)
        except OverflowError:
            raise _Stop(NOT_FINITE) from None
        if not np.all(np.isfinite(qdd)):
            raise _Stop(NOT_FINITE)
        try:
            rate = controller.estimate_rate(t, q, qd, qdd, est) if adaptive else np.zeros_like(est)
        except np.linalg.LinAlgError:
            raise _Stop(ESTIMATE_SINGULAR) from None
        except OverflowError:  # an infinite rate: the next check of the estimate stops the run
            rate = np.full_like(est, math.inf)
        return qdd, rate, command, bool(np.any(applied != command.tensions))

    report_every = max(1, steps // 100)
    h = 0.5 * dt
    with np.errstate(over="ignore", invalid="ignore"):  # a blow-up is caught by the checks
        for k in range(steps + 1):
            t = times[k]
            try:
                qdd1, r1, command, c1 = stage(t, q, qd, estimate)
                out["q"][k], out["qd"][k], out["estimate"][k] = q, qd, estimate
                out["tensions"][k], out["feasible"][k] = command.tensions, command.feasible
                if k == steps:
                    out["clamped"][k] = c1
                    break
                qdd2, r2, _, c2 = stage(t + h, q + h * qd, qd + h * qdd1, estimate + h * r1)
                q3, qd3 = q + h * (qd + h * qdd1), qd + h * qdd2
                qdd3, r3, _, c3 = stage(t + h, q3, qd3, estimate + h * r2)
                q4, qd4 = q + dt * (qd + h * qdd2), qd + dt * qdd3
                qdd4, r4, _, c4 = stage(t + dt, q4, qd4, estimate + dt * r3)
            except _Stop as stop:
                raise SimulationDiverged(t, stop.cause) from None
            out["clamped"][k] = c1 or c2 or c3 or c4
            q = q + dt / 6 * (qd + 2 * (qd + h * qdd1) + 2 * qd3 + qd4)
            qd = qd + dt / 6 * (qdd1 + 2 * qdd2 + 2 * qdd3 + qdd4)
            estimate = estimate + dt / 6 * (r1 + 2 * r2 + 2 * r3 + r4)
            if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd)) and np.all(np.isfinite(estimate))):
                raise SimulationDiverged(times[k + 1], NOT_FINITE)
            if adaptive:
                estimate = controller.project(estimate)
            if np.linalg.norm(q[:3] - q_desired[k + 1, :3]) > DIVERGED_POSITION_ERROR_M:
                raise SimulationDiverged(times[k + 1], TOO_FAR)
            if progress is not None and k % report_every == 0:
                progress(k / steps)
    if progress is not None:
        progress(1.0)
