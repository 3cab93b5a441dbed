"""Desired motions with analytic position, velocity and acceleration.

Every trajectory maps a time t (s), a float or an array of shape (N,), to
(q, q̇, q̈), each (6,) or (N, 6), in the pose coordinates q = [x, y, z, θ1, θ2, θ3].

Besides the analytic kinds, :class:`SampledTrajectory` follows poses given at times (a few
waypoints with their timing, or a densely sampled table such as ``cablesim excite``
writes) through a cubic spline per coordinate: positions, velocities and accelerations
continuous, at rest at the first and last pose (zero velocity there). Such a trajectory
is read from a file in the data-file layout (``docs/data-files.md``: columns t, x, y, z,
theta1, theta2, theta3, angles in radians) by :func:`read_trajectory`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike


def minimum_jerk(tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ on [0, 1], held at 0 before and 1 after, and its τ-derivatives."""
    tau = np.clip(tau, 0.0, 1.0)
    s = tau**3 * (10 - 15 * tau + 6 * tau**2)
    ds = 30 * tau**2 * (1 - tau) ** 2
    dds = 60 * tau * (1 - tau) * (1 - 2 * tau)
    return s, ds, dds


class Trajectory:
    """Base of the trajectories: ``evaluate(t) -> (q, qd, qdd)``."""

    duration: float

    def evaluate(self, t: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        times = np.asarray(t, dtype=float)
        q, qd, qdd = self._evaluate(np.atleast_1d(times))
        if times.ndim == 0:
            return q[0], qd[0], qdd[0]
        return q, qd, qdd

    def _evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        raise NotImplementedError

    def describe(self) -> dict:
        """The trajectory as a robot file's [trajectory] table would give it."""
        kind = next(name for name, cls in KINDS.items() if isinstance(self, cls))
        fields = dataclasses.asdict(self)  # type: ignore[call-overload]
        return {"kind": kind} | {k: [float(x) for x in v] if isinstance(v, tuple) else float(v)
                                 for k, v in fields.items()}


@dataclass(frozen=True)
class PaperTrajectory(Trajectory):
    """The scenario of DEFAULT_ROBOT.md: one revolution of a horizontal circle whose
    phase follows a minimum-jerk profile (starts and ends at rest), and on top
    θ_k = A sin(2π f_k t) h(t) with h a minimum-jerk fade-in."""

    duration: float = 10.0
    center: tuple[float, float, float] = (0.0, 0.0, 1.0)
    radius: float = 0.3
    amplitude_deg: float = 5.0
    frequencies_hz: tuple[float, float, float] = (0.5, 0.4, 0.3)
    fade_in: float = 1.0

    def _evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        s, ds, dds = minimum_jerk(t / self.duration)
        phase = 2 * math.pi * s
        dphase = 2 * math.pi * ds / self.duration
        ddphase = 2 * math.pi * dds / self.duration**2
        cos, sin = np.cos(phase), np.sin(phase)
        q, qd, qdd = (np.zeros((t.size, 6)) for _ in range(3))
        r = self.radius
        q[:, 0] = self.center[0] + r * cos
        q[:, 1] = self.center[1] + r * sin
        q[:, 2] = self.center[2]
        qd[:, 0] = -r * sin * dphase
        qd[:, 1] = r * cos * dphase
        qdd[:, 0] = -r * (cos * dphase**2 + sin * ddphase)
        qdd[:, 1] = r * (-sin * dphase**2 + cos * ddphase)

        h, dh, ddh = minimum_jerk(t / self.fade_in)
        dh, ddh = dh / self.fade_in, ddh / self.fade_in**2
        amplitude = math.radians(self.amplitude_deg)
        for k, f in enumerate(self.frequencies_hz):
            w = 2 * math.pi * f
            wave, dwave, ddwave = np.sin(w * t), w * np.cos(w * t), -(w**2) * np.sin(w * t)
            q[:, 3 + k] = amplitude * wave * h
            qd[:, 3 + k] = amplitude * (dwave * h + wave * dh)
            qdd[:, 3 + k] = amplitude * (ddwave * h + 2 * dwave * dh + wave * ddh)
        return q, qd, qdd


@dataclass(frozen=True)
class MinimumJerkMove(Trajectory):
    """Point to point, q(t) = start + (goal − start)·s(t/T), at rest at both ends and held after."""

    start: tuple[float, ...]
    goal: tuple[float, ...]
    duration: float

    def _evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        s, ds, dds = minimum_jerk(t / self.duration)
        start, delta = np.asarray(self.start), np.asarray(self.goal) - np.asarray(self.start)
        return (
            start + s[:, None] * delta,
            (ds / self.duration)[:, None] * delta,
            (dds / self.duration**2)[:, None] * delta,
        )


@dataclass(frozen=True)
class Circle(Trajectory):
    """A horizontal circle at constant speed, fixed orientation; starts moving."""

    center: tuple[float, float, float]
    radius: float
    period: float
    duration: float
    orientation: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def _evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        w = 2 * math.pi / self.period
        cos, sin = np.cos(w * t), np.sin(w * t)
        q, qd, qdd = (np.zeros((t.size, 6)) for _ in range(3))
        r = self.radius
        q[:, :3] = self.center
        q[:, 0] += r * cos
        q[:, 1] += r * sin
        q[:, 3:] = self.orientation
        qd[:, 0], qd[:, 1] = -r * w * sin, r * w * cos
        qdd[:, 0], qdd[:, 1] = -r * w**2 * cos, -r * w**2 * sin
        return q, qd, qdd


@dataclass(frozen=True, eq=False)
class SampledTrajectory(Trajectory):
    """Poses q_k at times t_k (k = 0..K, t_0 = 0, strictly increasing), joined by a cubic
    spline per coordinate with zero velocity at both ends (clamped): C², so the
    accelerations a controller feeds forward are continuous. Before t_0 and after t_K the
    pose holds. Angles are unwrapped first, so a table crossing ±π is no jump.

    ``source`` names the file it came from (what a robot file's ``file`` key gives)."""

    times: np.ndarray
    poses: np.ndarray
    source: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        t = np.asarray(self.times, dtype=float)
        q = np.array(self.poses, dtype=float)
        if t.ndim != 1 or t.size < 2 or not np.all(np.isfinite(t)):
            raise ValueError(f"times must be at least 2 finite sample times (s), got shape {t.shape}")
        if t[0] != 0.0 or np.any(np.diff(t) <= 0):
            raise ValueError("times must start at 0 and increase strictly")
        if q.shape != (t.size, 6) or not np.all(np.isfinite(q)):
            raise ValueError(f"poses must be ({t.size}, 6) finite numbers, one pose per time, got {q.shape}")
        q[:, 3:] = np.unwrap(q[:, 3:], axis=0)
        object.__setattr__(self, "times", t)
        object.__setattr__(self, "poses", q)

    @property
    def duration(self) -> float:  # type: ignore[override]
        return float(self.times[-1])

    @cached_property
    def _spline(self) -> Any:
        from scipy.interpolate import CubicSpline  # scipy loads where it is used

        return CubicSpline(self.times, self.poses, axis=0, bc_type="clamped")

    def _evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        inside = (t >= 0.0) & (t <= self.duration)
        clipped = np.clip(t, 0.0, self.duration)
        spline = self._spline
        moving = inside[:, None]
        return (spline(clipped), np.where(moving, spline(clipped, 1), 0.0),
                np.where(moving, spline(clipped, 2), 0.0))

    def describe(self) -> dict:
        """A robot file's [trajectory] table for it: the file, by its absolute path."""
        return {"kind": "file", "file": str(Path(self.source).resolve()) if self.source else ""}

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, SampledTrajectory):
            return NotImplemented
        return bool(np.array_equal(self.times, other.times) and np.array_equal(self.poses, other.poses))

    __hash__ = None  # type: ignore[assignment]  # mutable arrays: equal by value, not hashable


KINDS = {"paper": PaperTrajectory, "min-jerk": MinimumJerkMove, "circle": Circle, "file": SampledTrajectory}
