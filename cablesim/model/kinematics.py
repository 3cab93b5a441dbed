"""Forward kinematics: the pose of the platform from its measured cable lengths.

Problem
-------
Given lengths L (n,) find q minimising |l(q) − L|², l_i(q) the generated cable lengths
(:meth:`CableRobot.cable_lengths`). Its Jacobian is analytic: virtual work gives
∂l/∂q = −Kᵀ with the generalised structure matrix K (:meth:`CableRobot.structure_matrix`),
so each iteration costs one evaluation of the lengths and one of K (over swivel pulleys:
the wrapped lengths and the segments' directions). With 6 cables the
system is square; with more, every length is used and the least-squares residual says
how consistent they are.

Method
------
Levenberg-Marquardt with Marquardt's scaling (the diagonal of KKᵀ, which makes the damping
independent of metres versus radians) and Nielsen's update of the damping, compiled with
numba over the generated single-pose kernels. Near a solution of consistent lengths the
damping vanishes and the iteration is Gauss-Newton (quadratic convergence); each solve
stops when it is stationary (below).

Starts. A batch along a trajectory starts each pose from the previous solution (warm
start). Without a guess, and whenever a start ends in a solution that is not plausible
(below), the solve is *cold*: the position is first found by trilateration, treating the
platform as unrotated — with p_i = b_i − a_i, the spheres |p_i − c| = L_i give linear
equations in c after subtracting their mean; when the p_i are coplanar (as for most
suspended robots) the normal direction is fixed by the mean sphere, which gives two
mirror positions. These, then the centre of the robot's workspace box
(:func:`cablesim.model.geometry.default_bounds`), each at the orientations of
``_ORIENTATIONS`` (unrotated first), are the starts, tried in turn.

Assembly modes. A 6-cable robot has several poses with the same lengths (most of them
upside down, or with crossed cables). A converged solution is *plausible* when it lies in
the workspace box and, with 6 cables, the unique static tensions K⁻¹ g that hold the
platform's weight respect the lower tension limit. The cold start takes the first
plausible solution; failing that, the first converged one inside the box, then anywhere.
With more cables, redundant lengths leave (in practice) one mode and the box suffices.
A warm-started solution within :data:`WARM_STEP` of its start continues the start's mode
and is taken as it is (a moving platform may be outside the static workspace); one that
jumped farther must be plausible too. Along a trajectory that is all it takes; for
unrelated sets of lengths pass ``warm_start=False``, since a warm start from an unrelated
pose can land in another plausible mode.

Contract
--------
Forward kinematics is written twice: here, and in the C loop's encoder sensor
(``cs_forward_kinematics`` in ``cablesim/native/csrc/sensors.c``, plain Gauss-Newton from
the previous measurement, at most 30 iterations). The methods differ; what they promise
does not:

* Inputs: the robot's geometry, the lengths L (n,) and a start pose. C is always given
  its start; here it is optional (cold start) and a batch may start each pose from the
  previous solution.
* *Stationary*: an iteration's step is below :data:`cablesim.checks.STATIONARY_STEP_RTOL`
  (1 + max |q|).
* *Converged*: stationary within the iteration limit, at a finite pose away from the Euler
  singularity (|cos θ2| ≥ :data:`cablesim.checks.EULER_SINGULARITY_COS`, where K loses rank
  and the angles are not unique), with the RMS of l(q) − L at most ``max_residual`` (m).
  C's is ``max_residual = inf``: the loop's lengths carry the encoders' noise and are
  matched to the controller's model with its anchor errors, and their least-squares pose
  is the measurement. Lengths that no pose produces (too long, too short, inconsistent
  between cables) end at a least-squares point with a larger residual: never a wrong pose
  marked good. Measured lengths carry noise: with more than 6 cables, raise
  ``max_residual`` to the encoders' noise level.
* On failure: the pose of the smallest residual reached, flagged (here converged = False
  with that residual; C returns ``CS_MEASUREMENT_FAILED``), never an exception.
* The angles: here in the canonical range θ1, θ3 ∈ (−π, π], θ2 ∈ [−π/2, π/2] (the triples
  (θ1 + π, π − θ2, θ3 + π) and (θ1, θ2, θ3) are the same rotation); C keeps the branch of
  its start, which the loop compares with the trajectory's.

Motion patterns
---------------
A robot of another motion pattern (:mod:`cablesim.model.patterns`) is solved by the same
method in its own coordinates, with SciPy's Levenberg-Marquardt (MINPACK, Marquardt's
scaling) over the robot's generated kernels and the same Jacobian −Kᵀ, the same contract
(stationary, converged, plausible, warm starts) and the same starts: trilateration (the
cables of a point mass meet at one point, so it is exact there; a planar robot takes the
positions' x and z), then the box's centre, each with the pattern's angles at 0 and at ±0.4
rad. Its angles are canonical as its chart has them: a planar θ2 in (−π, π], a tool axis's
θ1 ∈ [−π/2, π/2] with θ2 ∈ (−π, π] ((π − θ1, θ2 + π) points the axis the same way).
There is no C twin yet: the closed loop runs 3R3T robots only so far.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import ArrayLike

from cablesim import checks
from cablesim.checks import EULER_SINGULARITY_COS, STATIONARY_STEP_RTOL
from cablesim.generated import dynamics as _dyn
from cablesim.generated import kinematics as _kin
from cablesim.jitcache import cache_folder
from cablesim.model.geometry import default_bounds
from cablesim.model.robot import CableRobot

__all__ = ["DEFAULT_MAX_RESIDUAL", "KinematicsResult", "forward_kinematics"]

DEFAULT_MAX_RESIDUAL = 1e-6
"""RMS length residual (m) up to which lengths count as consistent with the pose found."""
INITIAL_DAMPING = 1e-6
"""Levenberg-Marquardt damping of the first step, relative to diag(KKᵀ): nearly Gauss-Newton,
so that a good start converges quadratically; failed steps raise it."""
MAX_ITERATIONS = 60
"""Jacobian evaluations per start; a solve that needs more is not converging."""
WARM_STEP = 0.1
"""m and rad: a solution this close to its start continues the start's assembly mode and
is taken without the plausibility test (which a pose moving fast may fail)."""
# Orientations (θ1, θ2, θ3) tried at each cold-start position, in turn: unrotated, turned
# about z, tilted about one axis, tilted about all three.
_ORIENTATIONS = np.array(
    [[0.0, 0.0, 0.0], [0.0, 0.0, 0.5 * math.pi], [0.0, 0.0, -0.5 * math.pi], [0.0, 0.0, math.pi]]
    + [[s * 0.4 if i == j else 0.0 for j in range(3)] for i in range(3) for s in (1, -1)]
    + [[0.3 * sx, 0.3 * sy, 0.3 * sz] for sx in (1, -1) for sy in (1, -1) for sz in (1, -1)]
)

# Cached in a folder keyed by this file and the generated kernels (cablesim.jitcache), set
# for this module's functions only. error_model="numpy": a division by a zero cable length
# gives inf/NaN (a rejected step) instead of raising inside the compiled loop.
_previous_cache_dir = numba.config.CACHE_DIR  # type: ignore[attr-defined]
_cache = cache_folder(__file__)
if _cache is not None:
    numba.config.CACHE_DIR = _cache  # type: ignore[attr-defined]
_jit = numba.njit(cache=True, nogil=True, error_model="numpy")
_cable_lengths = _jit(_kin.cable_lengths)
_structure_matrix = _jit(_dyn.structure_matrix)
_pulley_cable_lengths = _jit(_kin.pulley_cable_lengths)
_pulley_structure_matrix = _jit(_dyn.pulley_structure_matrix)


@dataclass(frozen=True, eq=False)
class KinematicsResult:
    """Poses found for the lengths given; scalars for one pose, arrays (N, …) for a batch."""

    q: np.ndarray  # (6,) or (N, 6): [x, y, z, θ1, θ2, θ3] (m, rad)
    residual: float | np.ndarray  # RMS of l(q) − L over the cables (m); () or (N,)
    iterations: int | np.ndarray  # Jacobian evaluations, over every start tried
    converged: bool | np.ndarray  # stationary with residual ≤ max_residual

    def __repr__(self) -> str:
        count = 1 if self.q.ndim == 1 else len(self.q)
        good = int(np.sum(self.converged))
        return (f"KinematicsResult({count} pose(s), {good} converged, "
                f"max residual {float(np.max(self.residual)):.3g} m)")


# ------------------------------------------------------------------ compiled solver
def _cables(robot: CableRobot) -> tuple:
    """The robot's cables as the compiled solver takes them: (anchors a, b, point-anchor
    cables: a, b, indices, pulley cables: a, b, [axis, radius], indices)."""
    on = robot.on_pulley
    a, b = robot.platform_anchors, robot.base_anchors
    return tuple(np.ascontiguousarray(x) for x in (
        a, b, a[~on], b[~on], np.flatnonzero(~on), a[on], b[on], robot.pulley_table, np.flatnonzero(on)))


@_jit
def _lengths(q, cables):
    """Cable lengths at q: the point-anchor kernel and the pulley kernel, in cable order."""
    _, _, a, b, point, a_pulley, b_pulley, table, pulley = cables
    out = np.empty(point.size + pulley.size)
    straight = _cable_lengths(q, a, b)
    wrapped = _pulley_cable_lengths(q, a_pulley, b_pulley, table)
    for k in range(point.size):
        out[point[k]] = straight[k, 0]
    for k in range(pulley.size):
        out[pulley[k]] = wrapped[k, 0]
    return out


@_jit
def _structure(q, cables):
    """The generalised structure matrix K (6, n) at q, in cable order."""
    _, _, a, b, point, a_pulley, b_pulley, table, pulley = cables
    out = np.empty((6, point.size + pulley.size))
    straight = _structure_matrix(q, a, b)
    wrapped = _pulley_structure_matrix(q, a_pulley, b_pulley, table)
    for i in range(6):
        for k in range(point.size):
            out[i, point[k]] = straight[i, k]
        for k in range(pulley.size):
            out[i, pulley[k]] = wrapped[i, k]
    return out


@_jit
def _cost(q, measured, cables):
    """(residual vector, its squared norm); the norm is inf where a length is not finite."""
    r = _lengths(q, cables) - measured
    total = 0.0
    for value in r:
        total += value * value
    if not math.isfinite(total):
        total = math.inf
    return r, total


@_jit
def _cholesky_solve(m, rhs):
    """x with m x = rhs for symmetric positive definite m; (x, ok)."""
    size = m.shape[0]
    low = np.zeros((size, size))
    for i in range(size):
        for j in range(i + 1):
            s = m[i, j]
            for k in range(j):
                s -= low[i, k] * low[j, k]
            if i == j:
                if not s > 0.0:
                    return rhs, False
                low[i, i] = math.sqrt(s)
            else:
                low[i, j] = s / low[j, j]
    y = np.zeros(size)
    for i in range(size):
        s = rhs[i]
        for k in range(i):
            s -= low[i, k] * y[k]
        y[i] = s / low[i, i]
    x = np.zeros(size)
    for i in range(size - 1, -1, -1):
        s = y[i]
        for k in range(i + 1, size):
            s -= low[k, i] * x[k]
        x[i] = s / low[i, i]
    return x, True


@_jit
def _levenberg_marquardt(start, measured, cables, step_tol, max_iterations):
    """Minimise |l(q) − L|² from ``start``: (q, squared residual norm, iterations, stationary)."""
    n = measured.shape[0]
    q = start.copy()
    r, cost = _cost(q, measured, cables)
    if cost == math.inf:
        return q, cost, 0, False
    damping, growth = -1.0, 2.0
    normal = np.zeros((6, 6))
    gradient = np.zeros(6)  # K r = −Jᵀ r: the Gauss-Newton step solves KKᵀ dq = K r
    for iteration in range(1, max_iterations + 1):
        structure = _structure(q, cables)
        for i in range(6):
            gradient[i] = 0.0
            for k in range(n):
                gradient[i] += structure[i, k] * r[k]
            for j in range(i + 1):
                s = 0.0
                for k in range(n):
                    s += structure[i, k] * structure[j, k]
                normal[i, j] = s
                normal[j, i] = s
        scale = np.zeros(6)
        largest = 0.0
        for i in range(6):
            largest = max(largest, normal[i, i])
        for i in range(6):
            scale[i] = max(normal[i, i], 1e-12 * largest)
        if damping < 0.0:
            damping = INITIAL_DAMPING
        size = 1.0
        for value in q:
            size = max(size, abs(value))
        for _ in range(40):
            damped = normal.copy()
            for i in range(6):
                damped[i, i] += damping * scale[i]
            step, ok = _cholesky_solve(damped, gradient)
            if not ok:
                damping *= growth
                growth *= 2.0
                continue
            small = True
            for value in step:
                if abs(value) > step_tol * size:
                    small = False
            trial = q + step
            r_trial, cost_trial = _cost(trial, measured, cables)
            if small:
                if cost_trial <= cost:
                    return trial, cost_trial, iteration, True
                return q, cost, iteration, True
            predicted = 0.0
            for i in range(6):
                predicted += step[i] * (gradient[i] + damping * scale[i] * step[i])
            ratio = (cost - cost_trial) / predicted if predicted > 0.0 else -1.0
            if ratio > 0.0:
                q, r, cost = trial, r_trial, cost_trial
                damping *= max(1.0 / 3.0, 1.0 - (2.0 * ratio - 1.0) ** 3)
                growth = 2.0
                break
            damping *= growth
            growth *= 2.0
        else:
            return q, cost, iteration, True  # no damping gives descent: a minimum at rounding level
    return q, cost, max_iterations, False


@_jit
def _trilateration(measured, a, b):
    """Start positions (k, 3), k = 1 or 2, from the spheres |b_i − a_i − c| = L_i."""
    n = measured.shape[0]
    p = b - a
    mean_p = np.zeros(3)
    for i in range(n):
        mean_p += p[i] / n
    d = p - mean_p
    spread, mean_l2 = 0.0, 0.0
    for i in range(n):
        spread += (d[i] @ d[i]) / n
        mean_l2 += measured[i] ** 2 / n
    # 2 d_i·δ = (|d_i|² − spread) − (L_i² − mean L²), with c = mean_p + δ.
    moment = np.zeros((3, 3))
    rhs = np.zeros(3)
    for i in range(n):
        value = 0.5 * ((d[i] @ d[i] - spread) - (measured[i] ** 2 - mean_l2))
        for j in range(3):
            rhs[j] += d[i, j] * value
            for k in range(3):
                moment[j, k] += d[i, j] * d[i, k]
    eigenvalues, vectors = np.linalg.eigh(moment)
    delta = np.zeros(3)
    null = -1
    for j in range(3):
        if eigenvalues[j] > 1e-9 * eigenvalues[2]:
            delta += vectors[:, j] * (vectors[:, j] @ rhs) / eigenvalues[j]
        else:
            null = j
    if null < 0:
        out = np.empty((1, 3))
        out[0] = mean_p + delta
        return out
    # The mean sphere: mean |p_i − c|² = spread + |δ|² = mean L².
    height = math.sqrt(max(mean_l2 - spread - delta @ delta, 0.0))
    out = np.empty((2, 3))
    out[0] = mean_p + delta + height * vectors[:, null]
    out[1] = mean_p + delta - height * vectors[:, null]
    return out


@_jit
def _converged(q, cost, n, stationary, tolerance):
    """The contract's converged (module docstring) for n cables: stationary, finite, away
    from the Euler singularity, with an RMS residual within ``tolerance``."""
    return (stationary and cost < math.inf and math.sqrt(cost / n) <= tolerance
            and abs(math.cos(q[4])) >= EULER_SINGULARITY_COS)


@_jit
def _inside(q, box):
    for j in range(3):
        if q[j] < box[j, 0] or q[j] > box[j, 1]:
            return False
    return True


@_jit
def _near(q, start):
    """Within WARM_STEP of the start in every coordinate: the same branch of solutions."""
    for j in range(6):
        if abs(q[j] - start[j]) > WARM_STEP:
            return False
    return True


@_jit
def _holds_its_weight(q, cables, weight, tension_min):
    """A square robot (n = 6) at q: do the unique static tensions K⁻¹ g respect the lower limit?"""
    structure = _structure(q, cables)
    normal = np.zeros((6, 6))
    rhs = np.zeros(6)
    for i in range(6):
        rhs[i] = structure[2, i] * weight  # Kᵀ g with g = [0, 0, m·g, 0, 0, 0]
        for j in range(6):
            for k in range(6):
                normal[i, j] += structure[k, i] * structure[k, j]
    tensions, ok = _cholesky_solve(normal, rhs)
    if not ok:
        return False
    for i in range(6):
        if tensions[i] < tension_min[i]:
            return False
    return True


@_jit
def _cold(measured, cables, box, weight, tension_min, step_tol, max_iterations, tolerance):
    """The most plausible of the cold starts' solutions: (q, cost, iterations, converged).

    Converged solutions rank: inside the workspace box and (with 6 cables) holding the
    platform's weight with tensions above their limits; inside the box; anywhere.
    The first of the first rank ends the search.
    """
    n = measured.shape[0]
    positions = _trilateration(measured, cables[0], cables[1])
    # Trilateration positions inside the box first, then those outside, then the centre.
    order = np.empty((positions.shape[0] + 1, 3))
    k = 0
    for inside in (True, False):
        for i in range(positions.shape[0]):
            if _inside(positions[i], box) == inside:
                order[k] = positions[i]
                k += 1
    for j in range(3):
        order[k, j] = 0.5 * (box[j, 0] + box[j, 1])
    best_q, best_cost, best_rank, total = np.zeros(6), math.inf, 3, 0
    start = np.zeros(6)
    for theta in _ORIENTATIONS:
        for position in order:
            start[:3] = position
            start[3:] = theta
            q, cost, iterations, stationary = _levenberg_marquardt(
                start, measured, cables, step_tol, max_iterations)
            total += iterations
            rank = 3
            if _converged(q, cost, n, stationary, tolerance):
                rank = 2
                if _inside(q, box):
                    rank = 1
                    if n != 6 or _holds_its_weight(q, cables, weight, tension_min):
                        return q, cost, total, True
            if rank < best_rank or (rank == best_rank and cost < best_cost):
                best_q, best_cost, best_rank = q, cost, rank
    return best_q, best_cost, total, best_rank < 3


@_jit
def _solve_batch(measured, guesses, mode, warm, cables, box, weight, tension_min, step_tol,
                 max_iterations, tolerance):
    """Every pose of ``measured`` (N, n). mode 0: no guess; 1: guesses[0] starts the first
    pose; 2: guesses[k] starts pose k. ``warm``: a pose without a guess of its own starts
    from the previous solution when that converged. A start falls back to the cold start
    unless it converges inside the workspace box, and either near the start (the same
    assembly mode) or to a plausible pose (see :func:`_cold`)."""
    count, n = measured.shape
    poses = np.zeros((count, 6))
    costs = np.zeros(count)
    iterations = np.zeros(count, dtype=np.int64)
    converged = np.zeros(count, dtype=np.bool_)
    for k in range(count):
        total, good = 0, False
        q, cost = np.zeros(6), math.inf
        have_start = mode == 2 or (k == 0 and mode == 1) or (k > 0 and warm and converged[k - 1])
        if have_start:
            start = guesses[k] if mode == 2 else (guesses[0] if k == 0 else poses[k - 1])
            q, cost, used, stationary = _levenberg_marquardt(
                start, measured[k], cables, step_tol, max_iterations)
            total += used
            good = (_converged(q, cost, n, stationary, tolerance) and _inside(q, box)
                    and (_near(q, start) or n != 6 or _holds_its_weight(q, cables, weight, tension_min)))
        if not good:
            cold_q, cold_cost, used, good = _cold(measured[k], cables, box, weight, tension_min, step_tol,
                                                  max_iterations, tolerance)
            total += used
            if good or cold_cost <= cost:  # a failure returns the smallest residual reached
                q, cost = cold_q, cold_cost
        poses[k], costs[k], iterations[k], converged[k] = q, cost, total, good
    return poses, costs, iterations, converged


# ------------------------------------------------------------------------ the API
def canonical_angles(q: np.ndarray) -> np.ndarray:
    """Poses with θ2 ∈ [−π/2, π/2] and θ1, θ3 ∈ (−π, π], the same rotations."""
    out = np.array(q, dtype=float, copy=True)
    theta = out[..., 3:]
    theta2 = np.arctan2(np.sin(theta[..., 1]), np.cos(theta[..., 1]))
    flip = np.abs(theta2) > 0.5 * math.pi
    theta[..., 0] = np.where(flip, theta[..., 0] + math.pi, theta[..., 0])
    theta[..., 1] = np.where(flip, np.sign(theta2) * math.pi - theta2, theta2)
    theta[..., 2] = np.where(flip, theta[..., 2] + math.pi, theta[..., 2])
    for j in (0, 2):
        theta[..., j] = -np.remainder(-theta[..., j] + math.pi, 2 * math.pi) + math.pi
    return out


def forward_kinematics(
    robot: CableRobot,
    lengths: ArrayLike,
    initial_guess: ArrayLike | None = None,
    *,
    warm_start: bool = True,
    max_residual: float = DEFAULT_MAX_RESIDUAL,
) -> KinematicsResult:
    """The pose(s) whose cable lengths are ``lengths``.

    Args:
        robot: the robot whose geometry maps poses to lengths.
        lengths: (n,) one set of cable lengths (m), or (N, n) a batch (e.g. along a
            trajectory: each pose then starts from the previous solution).
        initial_guess: None (cold start, see the module docstring), a pose (6,) to start
            the first solve from, or (N, 6) one start per pose of a batch. A start that
            does not converge inside the workspace box falls back to the cold start.
        warm_start: start each pose of a batch that has no guess of its own from the
            previous solution. Right for a trajectory sampled finely enough (the warm start
            follows the robot's assembly mode); turn it off for unrelated sets of lengths.
        max_residual: RMS of l(q) − L (m) up to which a stationary point counts as
            converged; raise it to the noise level of measured lengths, or inf to take
            any least-squares pose (as the C loop's encoder sensor does).

    Returns:
        :class:`KinematicsResult`; for one set of lengths its fields are scalars.
    """
    n, k = robot.n_cables, robot.dof
    measured = checks.finite_array("lengths", lengths)
    if measured.ndim not in (1, 2) or measured.shape[-1] != n:
        raise ValueError(f"lengths must have shape ({n},) or (N, {n}), one length per cable of "
                         f"the robot, got shape {measured.shape}")
    if np.any(measured < 0):
        index = tuple(int(i) for i in np.argwhere(measured < 0)[0])
        raise ValueError(f"lengths must be ≥ 0 (m), but lengths{list(index)} = {measured[index]}")
    if not (isinstance(max_residual, int | float) and max_residual > 0):  # NaN fails too
        raise ValueError(f"max_residual must be a positive number of metres (inf: any), got {max_residual!r}")
    batch = measured.reshape(-1, n)
    guesses, mode = np.zeros((1, k)), 0
    if initial_guess is not None:
        guess = checks.vector_or_batch("initial_guess", initial_guess, k,
                                       f"a pose {robot.pattern.describe_pose()}")
        if guess.ndim == 2 and (measured.ndim != 2 or guess.shape[0] != batch.shape[0]):
            raise ValueError(f"initial_guess must have shape ({k},) or ({batch.shape[0]}, {k}), one pose "
                             f"per set of lengths, got {guess.shape}")
        guesses, mode = guess.reshape(-1, k), 2 if guess.ndim == 2 else 1
    box = np.array(default_bounds(robot), dtype=float)
    if robot.pattern.spatial:
        poses, costs, iterations, converged = _solve_batch(
            np.ascontiguousarray(batch), np.ascontiguousarray(guesses), mode, bool(warm_start),
            _cables(robot), box, float(robot.params[0] * robot.gravity),
            robot.tension_min, STATIONARY_STEP_RTOL, MAX_ITERATIONS, float(max_residual))
        poses = canonical_angles(poses)
    else:
        poses, costs, iterations, converged = _PatternSolver(robot, box, float(max_residual)).batch(
            batch, guesses, mode, bool(warm_start))
    residual = np.sqrt(costs / n)
    if measured.ndim == 1:
        return KinematicsResult(poses[0], float(residual[0]), int(iterations[0]), bool(converged[0]))
    return KinematicsResult(poses, residual, iterations, converged)


class _PatternSolver:
    """Forward kinematics of a motion pattern's robot ("Motion patterns" in the module
    docstring): the compiled solver's steps, in its coordinates, over SciPy's MINPACK."""

    def __init__(self, robot: CableRobot, box: np.ndarray, max_residual: float) -> None:
        self.robot, self.box, self.max_residual = robot, box, max_residual
        shape = robot.pattern
        self.positions = [i for i, axis in enumerate(shape.pose_axes) if axis < 3]
        self.axes = [shape.pose_axes[i] for i in self.positions]  # their x, y, z
        self.angles = list(shape.angle_indices)

    def residual(self, q: np.ndarray, measured: np.ndarray) -> np.ndarray:
        try:
            return self.robot.cable_lengths(q) - measured
        except ValueError:  # a cable of zero length or a pose beyond the floating-point range
            return np.full(measured.shape, 1e150)

    def jacobian(self, q: np.ndarray, measured: np.ndarray) -> np.ndarray:
        try:
            return -self.robot.structure_matrix(q).T  # ∂l/∂q by virtual work
        except ValueError:
            return np.zeros((measured.size, q.size))

    def solve(self, start: np.ndarray, measured: np.ndarray) -> tuple[np.ndarray, float, int, bool]:
        """(q, squared residual norm, Jacobian evaluations, converged) from ``start``."""
        from scipy.optimize import least_squares  # slow to import, only patterns need it here

        fit = least_squares(self.residual, start, jac=self.jacobian, args=(measured,), method="lm",
                            x_scale="jac", xtol=STATIONARY_STEP_RTOL, ftol=1e-15, gtol=1e-15,
                            max_nfev=100 * MAX_ITERATIONS)
        q = self.canonical(fit.x)
        cost = float(np.sum(self.residual(q, measured) ** 2))
        singular = self.robot.pattern.singular_axis  # the chart's: cos of that angle must not vanish
        regular = (singular is None
                   or abs(math.cos(q[self.robot.pattern.pose_axes.index(singular)])) >= EULER_SINGULARITY_COS)
        rms = math.sqrt(cost / measured.size) if math.isfinite(cost) else math.inf
        good = fit.status > 0 and rms <= self.max_residual and regular
        return q, cost, int(fit.njev or 0), good

    def canonical(self, q: np.ndarray) -> np.ndarray:
        """The pattern's angles in their canonical ranges (module docstring)."""
        out = q.copy()
        angles = self.angles
        if len(angles) == 2:  # a tool axis: (π − θ1, θ2 + π) is the same axis
            first, second = angles
            tilt = math.remainder(out[first], 2 * math.pi)
            if abs(tilt) > 0.5 * math.pi:
                tilt, out[second] = math.copysign(math.pi, tilt) - tilt, out[second] + math.pi
            out[first] = tilt
        for index in angles[-1:]:  # into (−π, π]
            turn = math.remainder(out[index], 2 * math.pi)
            out[index] = math.pi if turn == -math.pi else turn
        return out

    def inside(self, q: np.ndarray) -> bool:
        return all(self.box[axis, 0] <= q[i] <= self.box[axis, 1]
                   for i, axis in zip(self.positions, self.axes, strict=True))

    def plausible(self, q: np.ndarray) -> bool:
        """In the box and, with as many cables as DOF, holding its weight with tensions K⁻¹ g
        at or above the lower limit (the compiled solver's test)."""
        robot = self.robot
        if not self.inside(q):
            return False
        if not robot.suspended_only:
            return True
        try:
            tensions = np.linalg.solve(robot.structure_matrix(q), robot.gravity_vector(q))
        except (np.linalg.LinAlgError, ValueError):
            return False
        return bool(np.all(tensions >= robot.tension_min))

    def starts(self, measured: np.ndarray) -> list[np.ndarray]:
        """The cold starts: trilateration's positions inside the box first, then the others,
        then the box's centre, each with the angles at 0, then at ±0.4 rad one at a time."""
        robot = self.robot
        points = list(_trilateration(measured, robot.platform_anchors, robot.base_anchors))
        points.sort(key=lambda p: not all(self.box[j, 0] <= p[j] <= self.box[j, 1] for j in self.axes))
        points.append(self.box.mean(axis=1))
        axes = np.eye(len(self.angles))
        turns = [np.zeros(len(self.angles))] + [s * 0.4 * row for row in axes for s in (1, -1)]
        out = []
        for turn in turns:
            for point in points:
                q = np.zeros(robot.dof)
                q[self.positions] = point[self.axes]
                q[self.angles] = turn
                out.append(q)
        return out

    def cold(self, measured: np.ndarray) -> tuple[np.ndarray, float, int, bool]:
        """The first plausible converged solution of the cold starts; else the first converged
        one inside the box, then anywhere, then the smallest residual (not converged)."""
        best, best_rank, total = None, 4, 0
        for start in self.starts(measured):
            q, cost, used, good = self.solve(start, measured)
            total += used
            rank = 3
            if good:
                rank = 2
                if self.inside(q):
                    rank = 1
                    if self.plausible(q):
                        return q, cost, total, True
            if best is None or rank < best_rank or (rank == best_rank and cost < best[1]):
                best, best_rank = (q, cost), rank
        assert best is not None
        return best[0], best[1], total, best_rank < 3

    def batch(self, measured: np.ndarray, guesses: np.ndarray, mode: int, warm: bool
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Every pose of ``measured`` (N, n), started as :func:`_solve_batch` starts them."""
        count = len(measured)
        poses = np.zeros((count, self.robot.dof))
        costs, iterations = np.zeros(count), np.zeros(count, dtype=np.int64)
        converged = np.zeros(count, dtype=bool)
        for k in range(count):
            total, good, q, cost = 0, False, poses[k], math.inf
            if mode == 2 or (k == 0 and mode == 1) or (k > 0 and warm and converged[k - 1]):
                start = guesses[k] if mode == 2 else (guesses[0] if k == 0 else poses[k - 1])
                q, cost, total, good = self.solve(start, measured[k])
                near = bool(np.all(np.abs(q - start) <= WARM_STEP))
                good = good and self.inside(q) and (near or self.plausible(q))
            if not good:
                cold_q, cold_cost, used, good = self.cold(measured[k])
                total += used
                if good or cold_cost <= cost:
                    q, cost = cold_q, cold_cost
            poses[k], costs[k], iterations[k], converged[k] = q, cost, total, good
        return poses, costs, iterations, converged


numba.config.CACHE_DIR = _previous_cache_dir  # type: ignore[attr-defined]
