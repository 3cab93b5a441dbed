"""How fast the tensions change along a path, per distribution method: a method whose answer
jumps (Pott's closed form, where the cable it fixes at a bound changes) asks the winches for
a step no servo follows; one continuous in the wrench (the QPs, strictly convex) does not.

The path is sampled, the tensions are distributed at each sample by
:meth:`cablesim.model.robot.CableRobot.inverse_dynamics` (so with the robot's limits and
floor), and the largest change of a cable's tension between samples is reported per
millisecond. A continuous method's rate converges as the samples get denser; a jump's grows
as 1 / (sample spacing).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from cablesim import checks
from cablesim.model.robot import CableRobot
from cablesim.model.trajectories import Trajectory

__all__ = ["TensionStep", "largest_step", "tension_steps"]


@dataclass(frozen=True)
class TensionStep:
    """The largest change of a cable's tension between two samples of a path."""

    N_per_ms: float  # max over cables and intervals of |Δu| / Δt
    at_time_s: float  # the start of that interval
    cable: int


def largest_step(times: ArrayLike, tensions: ArrayLike) -> TensionStep:
    """The largest ``|u_i(t_k+1) - u_i(t_k)| / (t_k+1 - t_k)`` of tensions (N, n) sampled at
    ``times`` (N,) s, increasing, N ≥ 2."""
    t = checks.finite_array("times", times)
    u = checks.finite_array("tensions", tensions)
    if t.ndim != 1 or t.size < 2 or np.any(np.diff(t) <= 0.0):
        raise ValueError(f"times must be at least 2 increasing instants, got {checks.short(times)}")
    if u.ndim != 2 or u.shape[0] != t.size:
        raise ValueError(f"tensions must have shape ({t.size}, n), one row per time, got shape {u.shape}")
    rate = np.abs(np.diff(u, axis=0)) / (1e3 * np.diff(t))[:, None]
    k, cable = np.unravel_index(int(np.argmax(rate)), rate.shape)
    return TensionStep(float(rate[k, cable]), float(t[k]), int(cable))


def tension_steps(robot: CableRobot, trajectory: Trajectory, times: ArrayLike,
                  methods: Sequence[str]) -> dict[str, TensionStep]:
    """For each method, the largest tension step per ms between consecutive ``times`` (s,
    increasing) of ``trajectory``, the tensions distributed by the robot with that method.
    Raises ValueError where a method finds no tensions
    (:meth:`~cablesim.model.robot.CableRobot.inverse_dynamics`)."""
    t = np.atleast_1d(checks.finite_array("times", times))
    q, qd, qdd = trajectory.evaluate(t)
    return {method: largest_step(t, robot.replace(tension_method=method).inverse_dynamics(q, qd, qdd))
            for method in methods}
