"""Statics of a platform on elastic or sagging cables: the wrench of the cables for given
unstretched lengths, the static equilibrium pose, the 6×6 stiffness matrix and the
vibration modes about an equilibrium.

Coordinates
-----------
Everything here is in the generalised coordinates of the dynamics (``docs/model.md``):
the pose q = [x, y, z, θ1, θ2, θ3] and the generalised forces conjugate to it, Q = Σ Jᵢᵀ fᵢ
with Jᵢ = ∂Aᵢ/∂q = [I₃ | −R [aᵢ]× P] the Jacobian of anchor i's world position Aᵢ = p + R aᵢ
(P the Euler-rate matrix, ω = P Θ̇, body frame). The first three rows of Q are the
world-frame force, the last three Pᵀ times the body-frame moment about the reference point:
exactly ``robot.structure_matrix(q) @ u`` for tensions u along the chords. The weight is a
force −m g ẑ at the centre of mass, so that Q_weight = −g(q) of :meth:`CableRobot.gravity_vector`.

The stiffness matrix is K_s = −∂(Q_cables + Q_weight)/∂q at fixed unstretched lengths, in
the same coordinates (N/m, N/rad, N·m/rad):

    K_s = Σᵢ Jᵢᵀ Sᵢ Jᵢ − Σᵢ ∂Jᵢᵀ/∂q · fᵢ − ∂J_cᵀ/∂q · f_weight

with Sᵢ = −∂fᵢ/∂Aᵢ each cable's 3×3 end stiffness (:func:`cablesim.model.cables.cable_end`).
The forces derive from a potential (the cables' strain energy and the weights), so K_s is
symmetric at any pose. It splits into an *elastic* part Σ kᵢ (Jᵢᵀdᵢ)(Jᵢᵀdᵢ)ᵀ, kᵢ = dᵢᵀ Sᵢ dᵢ
the axial stiffness along the cable's direction dᵢ at the platform (EA/L0 for a stretched
elastic cable), and the *geometric* rest, which for elastic cables is proportional to the
tensions (tᵢ/lᵢ (I − eᵢeᵢᵀ) per cable and the turning of the forces with the platform).

The linearised motion about an equilibrium q* is M(q*) δq̈ + K_s δq = 0 with the mass
matrix M of :meth:`CableRobot.mass_matrix` — both in q-coordinates with Euler rates, a
consistent pair (the Coriolis terms are quadratic in q̇ and drop out) — so the vibration
modes solve the generalised symmetric eigenproblem K_s φ = ω² M φ. An elastic cable's
strain-rate damping adds C δq̇ (:func:`damping_matrix`), reported as each mode's damping
ratio φᵀ C φ / 2ω (light damping; the modes stay those of the undamped problem).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from cablesim import checks
from cablesim.generated import kinematics as _kin
from cablesim.model.cables import CableEnd, cable_end, cable_shape, end_of, unstretched_length
from cablesim.model.robot import CableRobot
from cablesim.native import calls, structs
from cablesim.tensions.distribute import distribute_tensions

__all__ = ["Equilibrium", "Holding", "Modes", "StaticAnalysis", "Stiffness", "cable_ends", "cable_shapes",
           "damping_matrix", "equilibrium", "generalized_wrench", "holding_lengths", "require_models",
           "static_analysis", "stiffness_matrix", "unstretched_lengths", "vibration_modes"]

MAX_ITERATIONS = 50
"""Newton steps of :func:`holding_lengths`' fixed point (the equilibrium's are C's,
CS_EQUILIBRIUM_MAX_ITERATIONS)."""


@dataclass(frozen=True, eq=False)
class Stiffness:
    """The stiffness of the platform at a pose (q-coordinates, see the module): ``total`` =
    ``elastic`` + ``geometric`` (6, 6); ``wrench`` (6,) the net generalised force of the
    cables and the weight there (zero at an equilibrium); ``ends`` each cable's state."""

    total: np.ndarray
    elastic: np.ndarray
    geometric: np.ndarray
    wrench: np.ndarray
    ends: tuple[CableEnd, ...]


def _tensions_platform(self: Equilibrium | Holding) -> np.ndarray:
    """(n,) each cable's tension at the platform (N)."""
    return np.array([e.tension_platform for e in self.ends])


def _tensions_base(self: Equilibrium | Holding) -> np.ndarray:
    """(n,) each cable's tension at its base point (N)."""
    return np.array([e.tension_base for e in self.ends])


@dataclass(frozen=True, eq=False)
class Equilibrium:
    """A static equilibrium: the pose ``q`` (6,), each cable's state ``ends`` there, the
    Newton steps taken and the net generalised force left (``residual``, its 2-norm)."""

    q: np.ndarray
    ends: tuple[CableEnd, ...]
    iterations: int
    residual: float

    tensions_platform = property(_tensions_platform)
    tensions_base = property(_tensions_base)


@dataclass(frozen=True, eq=False)
class Modes:
    """Vibration modes of K_s φ = ω² M φ: ``eigenvalues`` ω² (1/s², ascending, (6,)),
    ``frequencies_hz`` √(ω²)/2π (NaN for a negative ω², an unstable direction), ``shapes``
    (6, 6), column k the mode of eigenvalue k, M-orthonormal (φᵀ M φ = I), and
    ``damping_ratios`` ζₖ = φₖᵀ C φₖ / (2 ωₖ) (6,) of a damping matrix C (zero without one,
    NaN where ω² ≤ 0): the modal damping of light damping, exact where C is diagonal in the
    modes (Φᵀ C Φ diagonal), as for a platform bouncing on equal cables."""

    eigenvalues: np.ndarray
    frequencies_hz: np.ndarray
    shapes: np.ndarray
    damping_ratios: np.ndarray


@dataclass(frozen=True, eq=False)
class StaticAnalysis:
    """:func:`static_analysis`: the pose asked for and its rigid tensions, the unstretched
    lengths that give those tensions there, the equilibrium the platform finds on them, and
    its stiffness, damping matrix (:func:`damping_matrix`) and modes at that equilibrium."""

    pose: np.ndarray
    rigid_tensions: np.ndarray
    lengths: np.ndarray
    equilibrium: Equilibrium
    stiffness: Stiffness
    damping: np.ndarray
    modes: Modes


# ------------------------------------------------------------------ the pieces
def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


class _Pose:
    """R and P at one pose, and a body point's world position and Jacobian."""

    def __init__(self, q: np.ndarray) -> None:
        self.q = q
        self.R = _kin.rotation_matrix(q)
        self.P = _kin.euler_rate_matrix(q)

    def point(self, a: np.ndarray) -> np.ndarray:
        return self.q[:3] + self.R @ a

    def jacobian(self, a: np.ndarray) -> np.ndarray:
        """∂(p + R a)/∂q (3, 6) = [I₃ | −R [a]× P]."""
        return np.hstack([np.eye(3), -self.R @ _skew(a) @ self.P])


def require_models(robot: CableRobot) -> None:
    """ValueError, naming the cables, unless every cable of ``robot`` is elastic or catenary."""
    rigid = [i for i, m in enumerate(robot.cable_models) if m.rigid]
    if rigid:
        raise ValueError(f"cables {rigid} are rigid: the statics of a platform on its cables need every "
                         "cable elastic or catenary (a rigid cable's tension is not a function of the "
                         "pose; set [[cables]] model, or [all_cables] model for every cable)")


def _pose(q: ArrayLike) -> np.ndarray:
    pose = checks.vector("q", q, 6, "a pose [x, y, z, θ1, θ2, θ3] (m, rad)")
    checks.away_from_euler_singularity(pose)
    return pose


def _lengths(robot: CableRobot, lengths: ArrayLike) -> np.ndarray:
    values = checks.vector("lengths", lengths, robot.n_cables, "one unstretched length per cable (m)")
    bad = np.flatnonzero(~(values > 0))
    if bad.size:
        raise ValueError(f"lengths[{int(bad[0])}] = {values[bad[0]]:g} m: an unstretched length must be "
                         "positive")
    return values


def _ends(robot: CableRobot, pose: _Pose, lengths: np.ndarray) -> tuple[CableEnd, ...]:
    ends = []
    for i, (model, a, b) in enumerate(zip(robot.cable_models, robot.platform_anchors,
                                          robot.base_anchors, strict=True)):
        try:
            ends.append(cable_end(model, pose.point(a), b, float(lengths[i])))
        except ValueError as error:
            raise ValueError(f"cable {i}: {error}") from None
    return tuple(ends)


def _statics(robot: CableRobot) -> calls.StaticsStruct:
    """C's cs_statics of the robot: its cables' EA and w (0 for an elastic line), its mass and
    centre of mass."""
    models = robot.cable_models
    return calls.StaticsStruct(robot, [m.axial_stiffness for m in models],
                               [m.weight_per_metre if m.kind == "catenary" else 0.0 for m in models],
                               float(robot.params[0]), robot.center_of_mass)


def _starts(ends: tuple[CableEnd, ...]) -> np.ndarray:
    """(n, 2) the catenaries' (H, V) of ``ends`` to start from (NaN: none)."""
    return np.array([[e.horizontal, e.vertical] for e in ends])


def _cable_failure(robot: CableRobot, q: np.ndarray, lengths: np.ndarray, cable: int) -> ValueError:
    """The error of C's statics failing at ``cable``: the cable's own, in its terms."""
    if cable < 0:
        return ValueError(f"the statics at q = {np.round(q, 6).tolist()} are not finite (gimbal lock, or a "
                          "length or stiffness out of range)")
    try:
        cable_end(robot.cable_models[cable], _Pose(q).point(robot.platform_anchors[cable]),
                  robot.base_anchors[cable], float(lengths[cable]))
    except ValueError as error:
        return ValueError(f"cable {cable}: {error}")
    return ValueError(f"cable {cable}: no catenary found from its neighbouring solution at q = "
                      f"{np.round(q, 6).tolist()}")


def _evaluate(robot: CableRobot, q: np.ndarray, lengths: np.ndarray) -> Stiffness:
    """The stiffness, wrench and cable ends at q (C's cs_platform_statics)."""
    status, cable, ends, wrench, total, elastic = _statics(robot).platform(q, lengths)
    if status != structs.STATICS["ok"]:
        raise _cable_failure(robot, q, lengths, cable)
    return Stiffness(total, elastic, total - elastic, wrench, tuple(end_of(e) for e in ends))


# ------------------------------------------------------------------ the public calls
def cable_ends(robot: CableRobot, q: ArrayLike, lengths: ArrayLike) -> tuple[CableEnd, ...]:
    """Each cable's state at pose q with unstretched ``lengths`` (n,) (m): its force on the
    platform, tensions at both ends, direction at the platform and end stiffness. Every cable
    must be elastic or catenary; ValueError names a cable whose catenary has no solution."""
    require_models(robot)
    return _ends(robot, _Pose(_pose(q)), _lengths(robot, lengths))


def generalized_wrench(robot: CableRobot, q: ArrayLike, lengths: ArrayLike) -> np.ndarray:
    """Q (6,): the cables' generalised force at q for unstretched ``lengths`` (the weight not
    included): Σ Jᵢᵀ fᵢ, which is ``robot.structure_matrix(q) @ u`` for forces along the chords."""
    require_models(robot)
    pose = _Pose(_pose(q))
    ends = _ends(robot, pose, _lengths(robot, lengths))
    return sum((pose.jacobian(a).T @ e.force for a, e in zip(robot.platform_anchors, ends, strict=True)),
               np.zeros(6))


def stiffness_matrix(robot: CableRobot, q: ArrayLike, lengths: ArrayLike) -> Stiffness:
    """The platform's stiffness at pose q with unstretched ``lengths`` fixed (see the module
    for its coordinates and parts). Not only at an equilibrium: ``wrench`` says how far q is
    from one."""
    require_models(robot)
    return _evaluate(robot, _pose(q), _lengths(robot, lengths))


def cable_shapes(robot: CableRobot, q: ArrayLike, lengths: ArrayLike, points: int = 50) -> np.ndarray:
    """(n, points, 3): each cable from its platform anchor to its base point at pose q with
    unstretched ``lengths`` (m), at equal steps of unstretched length, for drawing: a
    catenary's curve, the chord of an elastic cable (also when slack, which it does not
    draw as sagging). ValueError names a cable whose catenary has no solution."""
    pose = _Pose(_pose(q))
    L0 = _lengths(robot, lengths)
    if isinstance(points, bool) or not isinstance(points, int | np.integer) or points < 2:
        raise ValueError(f"points must be a whole number ≥ 2 (the two ends), got {checks.short(points)}")
    count = int(points)
    shapes = np.empty((robot.n_cables, count, 3))
    for i, (model, a, b) in enumerate(zip(robot.cable_models, robot.platform_anchors,
                                          robot.base_anchors, strict=True)):
        try:
            shapes[i] = cable_shape(model, pose.point(a), b, float(L0[i]), count)
        except ValueError as error:
            raise ValueError(f"cable {i}: {error}") from None
    return shapes


def unstretched_lengths(robot: CableRobot, q: ArrayLike, tensions: ArrayLike) -> np.ndarray:
    """L0 (n,): the length each cable must be wound to (unstretched) so that at pose q its
    tension at the platform is ``tensions`` (n,) (N): a rigid cable's length
    (:meth:`CableRobot.cable_lengths`, with a pulley's arc), |l| EA/(EA + t) for an elastic
    one, Irvine's catenary for a sagging one (:func:`cables.unstretched_length`).
    ValueError names a cable that cannot span its anchors with its tension."""
    pose = _Pose(_pose(q))
    u = checks.vector("tensions", tensions, robot.n_cables, "one tension per cable (N)")
    out = robot.cable_lengths(pose.q)
    for i, (model, a, b) in enumerate(zip(robot.cable_models, robot.platform_anchors,
                                          robot.base_anchors, strict=True)):
        if model.rigid:
            continue
        try:
            out[i] = unstretched_length(model, pose.point(a), b, float(u[i]))
        except ValueError as error:
            raise ValueError(f"cable {i}: {error}") from None
    return out


@dataclass(frozen=True, eq=False)
class Holding:
    """:func:`holding_lengths`: the unstretched ``lengths`` (n,) that hold the platform at rest
    at ``q``, each cable's state there (``ends``), the fixed-point steps taken and whether
    the robot's distribution found tensions within its limits at every step (``feasible``)."""

    q: np.ndarray
    lengths: np.ndarray
    ends: tuple[CableEnd, ...]
    iterations: int
    feasible: bool

    tensions_platform = property(_tensions_platform)
    tensions_base = property(_tensions_base)


HOLDING_TENSION_RTOL = 1e-10
"""The fixed point of :func:`holding_lengths` is reached when no tension changes by more than
this times the largest."""


def holding_lengths(robot: CableRobot, q: ArrayLike) -> Holding:
    """The unstretched lengths that hold the platform at rest exactly at pose q: the tensions
    are those the robot's distribution gives for its weight with each cable pulling along
    its own direction at the platform (a catenary's tangent, not the chord), and the lengths
    those that give the tensions. The direction depends on the tension, so the tensions are
    a fixed point t = T(t), T(t) = distribute(K(q, t), g(q)) with K's columns Jᵢᵀdᵢ, found by
    Newton on T(t) − t (its Jacobian by differences, n + 1 maps a step) from the rigid
    tensions: a plain iteration contracts only by ~0.7 a step on FAST's long cables. An
    elastic cable pulls along its chord, so elastic cables settle at once (the rigid
    tensions and |l| EA/(EA + t)). ``feasible`` is False where the distribution finds no
    tensions within the limits (the tensions are then its best effort). ValueError when a
    catenary cannot span its anchors with its tension or Newton does not settle."""
    require_models(robot)
    pose = _Pose(_pose(q))
    weight = robot.gravity_vector(pose.q)
    floor = robot.tension_floor if robot.tension_floor.any() else None

    def mapped(t: np.ndarray) -> tuple[np.ndarray, bool]:
        ends = _ends(robot, pose, unstretched_lengths(robot, pose.q, np.maximum(t, 0.0)))
        K = np.column_stack([pose.jacobian(a).T @ e.direction
                             for a, e in zip(robot.platform_anchors, ends, strict=True)])
        result = distribute_tensions(K, weight, robot.tension_min, robot.tension_max,
                                     method=robot.tension_method, floor=floor)
        return result.tensions, bool(result.feasible)

    tensions = robot.inverse_dynamics(pose.q, np.zeros(6), np.zeros(6))
    n = robot.n_cables
    for iteration in range(1, MAX_ITERATIONS + 1):
        image, feasible = mapped(tensions)
        residual = image - tensions
        scale = float(np.max(np.abs(image)))
        if float(np.max(np.abs(residual))) <= HOLDING_TENSION_RTOL * scale:
            lengths = unstretched_lengths(robot, pose.q, np.maximum(image, 0.0))
            return Holding(pose.q, lengths, _ends(robot, pose, lengths), iteration, feasible)
        h = 1e-7 * scale
        jacobian = np.column_stack([(mapped(tensions + h * e)[0] - image) / h for e in np.eye(n)])
        try:
            step = np.linalg.solve(jacobian - np.eye(n), -residual)
        except np.linalg.LinAlgError:
            step = residual  # the plain fixed-point step
        # Newton where it lowers the residual, else the plain step
        trial = tensions + step
        worse = not np.all(np.isfinite(trial)) or (
            np.max(np.abs(mapped(trial)[0] - trial)) >= np.max(np.abs(residual)))
        if worse:
            trial = image
        tensions = trial
    raise ValueError(f"the tensions that hold the platform at q = {np.round(pose.q, 6).tolist()} did not "
                     f"settle in {MAX_ITERATIONS} steps (the last residual "
                     f"{np.max(np.abs(residual)):.3g} N): "
                     "the cables sag too much for the tensions their directions need")


def equilibrium(robot: CableRobot, lengths: ArrayLike, start: ArrayLike,
                previous: Equilibrium | None = None) -> Equilibrium:
    """Forward kinematics with sag: the static equilibrium pose of the platform on its cables
    of unstretched ``lengths`` (n,) under its weight, by Newton on the six equations
    Q_cables(q) + Q_weight(q) = 0 with the stiffness matrix as Jacobian (q ← q + K_s⁻¹ Q),
    each step halved until |Q| falls, from ``start`` (the rigid pose is a good one, a
    previous pose a better one); the catenaries' first solves start from ``previous``'s (a
    neighbouring equilibrium) if given. In C (cs_equilibrium).

    Converged when |Q| ≤ EQUILIBRIUM_WRENCH_RTOL (m g + the largest cable tension), or at 10³
    times that plus the rounding of the lengths (64 ε Σ EA: a very stiff cable's force is
    known only to EA ε) where Newton can lower |Q| no further; the equilibrium found is the
    one the start leads to (a platform can have several). Raises ValueError when Newton
    stalls or runs out of steps, with the residual reached, or names a cable with no
    solution at the start."""
    require_models(robot)
    q0 = _pose(start)
    L0 = _lengths(robot, lengths)
    status, q, ends, iterations, residual, cable = _statics(robot).equilibrium(
        L0, q0, None if previous is None else _starts(previous.ends))
    if status == structs.STATICS["ok"]:
        return Equilibrium(q, tuple(end_of(e) for e in ends), iterations, residual)
    if status != structs.STATICS["no-equilibrium"]:
        raise _cable_failure(robot, q0, L0, cable)
    raise ValueError(f"no static equilibrium found from q = {np.round(q0, 6).tolist()}: Newton stopped at "
                     f"q = {np.round(q, 6).tolist()} with a net force of {residual:.3g} "
                     "(N, N·m); the cables may be too long to hold the platform, or the start too far")


def damping_matrix(robot: CableRobot, q: ArrayLike, lengths: ArrayLike) -> np.ndarray:
    """C (6, 6): the cables' viscous damping in q-coordinates at pose q with unstretched
    ``lengths``, Σ (cᵢ/L0ᵢ) (Jᵢᵀeᵢ)(Jᵢᵀeᵢ)ᵀ over the stretched elastic cables, whose force
    c·l̇/L0 (:class:`cables.CableModel` ``damping``) pulls along the chord eᵢ with
    l̇ = eᵢᵀ Jᵢ q̇. A slack cable and a catenary (no damping field) add nothing."""
    require_models(robot)
    pose = _Pose(_pose(q))
    L0 = _lengths(robot, lengths)
    ends = _ends(robot, pose, L0)
    C = np.zeros((6, 6))
    for model, a, length, end in zip(robot.cable_models, robot.platform_anchors, L0, ends, strict=True):
        if model.damping and end.tension_platform > 0:
            column = pose.jacobian(a).T @ end.direction
            C += model.damping / length * np.outer(column, column)
    return C


def vibration_modes(robot: CableRobot, q: ArrayLike, stiffness: ArrayLike,
                    damping: ArrayLike | None = None) -> Modes:
    """The modes of K_s φ = ω² M(q) φ at pose q for a stiffness matrix (6, 6) in q-coordinates
    (:func:`stiffness_matrix`), M the robot's mass matrix in the same coordinates, and their
    damping ratios for a damping matrix (6, 6) (:func:`damping_matrix`) if given."""
    pose = _pose(q)
    K = _square("stiffness", stiffness)
    import scipy.linalg  # here: reading a robot file (the PID's design imports this module) needs no SciPy

    eigenvalues, shapes = scipy.linalg.eigh(0.5 * (K + K.T), robot.mass_matrix(pose))
    with np.errstate(invalid="ignore"):
        omega = np.where(eigenvalues > 0, np.sqrt(np.abs(eigenvalues)), np.nan)
    frequencies = np.where(eigenvalues == 0, 0.0, omega / (2 * math.pi))
    if damping is None:
        ratios = np.where(eigenvalues > 0, 0.0, np.nan)
    else:
        C = _square("damping", damping)
        ratios = np.einsum("ik,ij,jk->k", shapes, C, shapes) / (2 * omega)
    return Modes(eigenvalues, frequencies, shapes, ratios)


def _square(name: str, value: ArrayLike) -> np.ndarray:
    matrix = checks.finite_array(name, value)
    if matrix.shape != (6, 6):
        raise ValueError(f"{name} must have shape (6, 6), got {matrix.shape}")
    return matrix


def static_analysis(robot: CableRobot, q: ArrayLike) -> StaticAnalysis:
    """The platform at rest near pose q: the tensions the robot's distribution gives for its
    weight there (as rigid cables), the unstretched lengths that give those tensions at q,
    the equilibrium the platform finds on those lengths (q itself for elastic cables, a
    little off it where catenaries leave along their tangents), and the stiffness and
    vibration modes there. ValueError if q is outside the wrench-feasible workspace, a
    catenary cannot hold its tension, or no equilibrium is found."""
    require_models(robot)
    pose = _pose(q)
    tensions = robot.inverse_dynamics(pose, np.zeros(6), np.zeros(6))
    if np.any(tensions < 0):
        raise ValueError(f"at q = {np.round(pose, 6).tolist()} the weight needs a negative tension "
                         f"({np.round(tensions, 6).tolist()} N): outside the wrench-feasible workspace")
    lengths = unstretched_lengths(robot, pose, tensions)
    found = equilibrium(robot, lengths, pose)
    stiffness = stiffness_matrix(robot, found.q, lengths)
    damping = damping_matrix(robot, found.q, lengths)
    return StaticAnalysis(pose, tensions, lengths, found, stiffness, damping,
                          vibration_modes(robot, found.q, stiffness.total, damping))
