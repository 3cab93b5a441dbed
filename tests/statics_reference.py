"""The Python reference of the platform's statics on catenary cables, for the tests and the bench:
the stiffness assembly and the equilibrium's Newton as cablesim had them in Python before
the C port (cablesim/native/csrc/statics.c), on the Python reference cable end
(catenary_reference.py). The tests hold C's forward kinematics with sag to it."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from cablesim import checks
from cablesim.checks import EQUILIBRIUM_WRENCH_RTOL, STATIONARY_STEP_RTOL
from cablesim.generated import kinematics as _kin
from cablesim.model.cables import CableEnd
from cablesim.model.robot import CableRobot
from tests.catenary_reference import cable_end

MAX_ITERATIONS = 50


class State(NamedTuple):
    total: np.ndarray
    elastic: np.ndarray
    wrench: np.ndarray
    ends: tuple[CableEnd, ...]


class Found(NamedTuple):
    q: np.ndarray
    ends: tuple[CableEnd, ...]
    iterations: int
    residual: float


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


class _Pose:
    """R, P and ∂P/∂θk at one pose, and the Jacobian and turning terms of a body point."""

    def __init__(self, q: np.ndarray) -> None:
        self.q = q
        self.R = _kin.rotation_matrix(q)
        self.P = _kin.euler_rate_matrix(q)
        self.dP = [_kin.euler_rate_matrix_dot(q, np.eye(6)[3 + k]) for k in range(3)]

    def point(self, a: np.ndarray) -> np.ndarray:
        return self.q[:3] + self.R @ a

    def jacobian(self, a: np.ndarray) -> np.ndarray:
        """∂(p + R a)/∂q (3, 6) = [I₃ | −R [a]× P]."""
        return np.hstack([np.eye(3), -self.R @ _skew(a) @ self.P])

    def turning(self, a: np.ndarray, f: np.ndarray) -> np.ndarray:
        """∂(Jᵀ f)/∂q at fixed f (6, 6): only its angle block, from the lever a turning with the
        platform. With Jθᵀ f = Pᵀ (a × Rᵀ f) and ∂R/∂θk = R [P eₖ]×."""
        fb = self.R.T @ f
        moment = np.cross(a, fb)
        out = np.zeros((6, 6))
        for k in range(3):
            out[3:, 3 + k] = self.dP[k].T @ moment - self.P.T @ np.cross(a, np.cross(self.P[:, k], fb))
        return out


def _ends(robot: CableRobot, pose: _Pose, lengths: np.ndarray,
          starts: tuple[CableEnd, ...] | None = None) -> tuple[CableEnd, ...]:
    ends = []
    for i, (model, a, b) in enumerate(zip(robot.cable_models, robot.platform_anchors,
                                          robot.base_anchors, strict=True)):
        start = None
        if starts is not None and math.isfinite(starts[i].horizontal):
            start = (starts[i].horizontal, starts[i].vertical)
        ends.append(cable_end(model, pose.point(a), b, float(lengths[i]), start))
    return tuple(ends)


def _weight(robot: CableRobot) -> np.ndarray:
    return np.array([0.0, 0.0, -robot.params[0] * robot.gravity])


def _evaluate(robot: CableRobot, q: np.ndarray, lengths: np.ndarray,
              starts: tuple[CableEnd, ...] | None = None) -> State:
    pose = _Pose(q)
    ends = _ends(robot, pose, lengths, starts)
    wrench = np.zeros(6)
    total = np.zeros((6, 6))
    elastic = np.zeros((6, 6))
    for a, end in zip(robot.platform_anchors, ends, strict=True):
        J = pose.jacobian(a)
        wrench += J.T @ end.force
        total += J.T @ end.stiffness @ J - pose.turning(a, end.force)
        column = J.T @ end.direction
        elastic += end.axial * np.outer(column, column)
    c = robot.center_of_mass
    weight = _weight(robot)
    wrench += pose.jacobian(c).T @ weight
    total -= pose.turning(c, weight)
    return State(total, elastic, wrench, ends)


def equilibrium(robot: CableRobot, lengths: ArrayLike, start: ArrayLike) -> Found:
    """The static equilibrium pose of the platform on its cables of unstretched ``lengths``
    (n,) under its weight: Newton on the six equations Q_cables(q) + Q_weight(q) = 0 with the
    stiffness matrix as Jacobian (q ← q + K_s⁻¹ Q), each step halved until |Q| falls, from
    ``start`` (the rigid pose is a good one).

    Converged when |Q| ≤ EQUILIBRIUM_WRENCH_RTOL (m g + the largest cable tension); the
    equilibrium found is the one the start leads to (a platform can have several). Raises
    ValueError when Newton stalls or runs out of steps, with the residual reached."""
    q = np.array(start, dtype=float)
    L0 = np.asarray(lengths, dtype=float)
    state = _evaluate(robot, q, L0)
    weight = robot.params[0] * robot.gravity
    # A length is known to a relative ε, so a cable's force only to ~ EA·ε: very stiff cables
    # (EA ≫ tension/ε·RTOL) cannot reach the relative tolerance on the net force
    rounding = 64 * np.finfo(float).eps * sum(m.axial_stiffness for m in robot.cable_models)
    for iteration in range(MAX_ITERATIONS + 1):
        norm = float(np.linalg.norm(state.wrench))
        scale = weight + max(e.tension_platform for e in state.ends)
        if norm <= EQUILIBRIUM_WRENCH_RTOL * scale:
            return Found(q, state.ends, iteration, norm)
        if iteration == MAX_ITERATIONS:
            break
        try:
            step = np.linalg.solve(state.total, state.wrench)
        except np.linalg.LinAlgError:
            step = np.linalg.lstsq(state.total, state.wrench, rcond=None)[0]
        if not np.all(np.isfinite(step)):
            break
        factor = 1.0
        while factor > 1e-10:
            trial = q + factor * step
            try:
                if abs(math.cos(trial[4])) < checks.EULER_SINGULARITY_COS:
                    raise ValueError("gimbal lock")
                candidate = _evaluate(robot, trial, L0, state.ends)
            except ValueError:
                factor *= 0.5
                continue
            if np.linalg.norm(candidate.wrench) < norm:
                q, state = trial, candidate
                break
            factor *= 0.5
        else:  # no step lowers the net force: done if it is at rounding level
            if norm <= 1e3 * EQUILIBRIUM_WRENCH_RTOL * scale + rounding:
                return Found(q, state.ends, iteration, norm)
            break
        if float(np.max(np.abs(factor * step))) <= STATIONARY_STEP_RTOL * (1 + float(np.max(np.abs(q)))):
            norm = float(np.linalg.norm(state.wrench))
            if norm <= 1e3 * EQUILIBRIUM_WRENCH_RTOL * scale + rounding:  # stationary at rounding level
                return Found(q, state.ends, iteration + 1, norm)
            break
    first = np.round(start, 6).tolist()
    raise ValueError(f"no static equilibrium found from q = {first}: Newton stopped at q = "
                     f"{np.round(q, 6).tolist()} with a net force of {np.linalg.norm(state.wrench):.3g} "
                     "(N, N·m); the cables may be too long to hold the platform, or the start too far")


