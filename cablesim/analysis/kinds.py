"""Workspace kinds: which poses satisfy which condition, on grids of positions or orientations
and along a trajectory, beside the wrench-feasible workspace of :mod:`.workspace`.

Each *kind* is a condition on one pose q = [x, y, z, θ1, θ2, θ3] with a signed *value* that
says by how much it holds (positive or zero inside; the unit in :data:`UNITS`):

``wrench-feasible``
    The capacity margin (N) of :mod:`.workspace`: the weight plus the wrench box held with
    every tension within its limits; held where the margin is ≥ 0.
``closure``
    Wrench-closure: the cables' structure matrix K positively spans R⁶, so that tensions
    u ≥ 0, of no upper limit, produce any wrench. Equivalently K has rank 6 and a strictly
    positive u with K u = 0. The value is the *closure degree*: the radius of the largest
    ball of wrenches (Newton-Euler coordinates, as the capacity margin) about zero that
    tensions in [0, 1] produce, i.e. the capacity margin of the zero wrench for unit tension
    limits, by the same hyperplane shifting (wrench per newton of tension: dimensionless for
    forces, metres for moments). Why it decides closure: the zero wrench is an interior
    point of Z₁ = {K u : 0 ≤ u ≤ 1} exactly when every direction c has a column with
    c·k_j < 0, which is Gordan's condition for the columns to span R⁶ positively. Held where
    the degree exceeds :data:`CLOSURE_RTOL` times the largest column norm. Where the cables
    do not span positively, zero lies on the border of Z₁ and the degree is 0 up to rounding
    (−inf for K of rank < 5): unlike the capacity margin it does not grow negative outside.
``static``
    The weight alone held by the robot's own tension method (or the one asked for), within
    its limits and above its floor (:func:`.workspace.static_tensions`). The value is the
    *tension margin* (N), the least distance of those tensions from their limits,
    min_j min(u_j − lower_j, upper_j − u_j); −inf where the method finds none. For the
    complete methods (qp, the min-norm ones, barycentre) it is held exactly where the weight
    is wrench-feasible; closed-form and puncture may give up near the border.
``interference``
    No cable touches another or passes through the platform. Two cables interfere when the
    shortest distance between their segments (platform anchor to the point where the cable
    leaves the base, over a pulley the point where it leaves the wheel; the wrapped arc is
    not checked) is below the cable diameter; pairs that share an anchor are not compared
    (they meet there by design). A cable interferes with the platform, given as the convex
    hull of a set of body-frame vertices (:class:`ConvexShape`), when a length of it beyond
    :data:`PENETRATION_RTOL` of the hull's size lies inside the hull: grazing its own anchor
    on the surface, or running along a face, is no interference. The value (m) is the
    smallest clearance between two cables (distance − diameter) and, where a cable passes
    through the platform, minus the length of cable inside it; +inf with no pair to compare
    and no shape. The distance between segments is Ericson's closest-point algorithm
    (*Real-Time Collision Detection*, 2005, §5.1.9); the clipping of a segment by the hull's
    half-spaces is Cyrus and Beck's.

:func:`kind_workspace` evaluates a kind on a grid of positions at one orientation (the
grids of :func:`.workspace.grid_axes`), :func:`orientation_workspace` on a grid of Euler
angles at one position, and :func:`first_failures` finds along a trajectory the first time
each condition breaks: sampled every :data:`.workspace.PATH_STEP_S` and refined by bisection
between the last sample that holds and the first that does not. Bad arguments raise
ValueError naming the argument, its value and the limit.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from cablesim import checks
from cablesim.analysis import workspace as ws
from cablesim.model.geometry import Bounds
from cablesim.model.robot import CableRobot
from cablesim.model.trajectories import Trajectory
from cablesim.tensions.distribute import METHODS

__all__ = ["CLOSURE_RTOL", "DEFAULT_CABLE_DIAMETER_M", "KINDS", "ConvexShape", "FirstFailure", "KindResult",
           "KindSettings", "OrientationResult", "closure_degree", "evaluate", "first_failures",
           "interference_clearance", "kind_workspace", "orientation_axes", "orientation_workspace",
           "segment_distances", "static_margin"]

KINDS = ("wrench-feasible", "closure", "static", "interference")
"""The conditions a pose can be checked for (module docstring)."""
UNITS = {"wrench-feasible": "N", "closure": "N per N of tension", "static": "N", "interference": "m"}
VALUE_NAMES = {"wrench-feasible": "capacity margin", "closure": "closure degree", "static": "tension margin",
               "interference": "clearance"}
DEFAULT_CABLE_DIAMETER_M = 0.004
"""The cable diameter a robot file that gives none has (m): a 4 mm steel wire rope, as the
laboratory robots cablesim ships carry (``docs/cables.md``)."""
CLOSURE_RTOL = 1e-12
"""A closure degree at most this times the largest column norm of K counts as zero: the
rounding of a rank-deficient K."""
PENETRATION_RTOL = 1e-9
"""A length of cable inside the platform's hull up to this times the hull's diameter is
rounding (an anchor on the surface), not interference."""
MAX_TILT_DEG = 89.0
"""The largest tilt of an orientation grid: θ2 = ±90° is the Euler angles' singularity."""
_CHUNK = 4096  # poses per block of the interference check: pairs × poses × 3 doubles per array
BISECTION_S = 1e-9
"""How closely :func:`first_failures` brackets a failure in time (s)."""


# ------------------------------------------------------------------------ the platform
class ConvexShape:
    """A convex platform: the hull (scipy's qhull) of body-frame vertices (m), relative to
    the platform's reference point, as its anchors are.

    Raises ValueError, naming ``name``, for fewer than 4 vertices, vertices that are not
    finite, or a hull without volume (all vertices in a plane)."""

    def __init__(self, vertices: ArrayLike, name: str = "shape") -> None:
        from scipy.spatial import ConvexHull, QhullError

        points = checks.finite_array(name, vertices)
        if points.ndim != 2 or points.shape[1] != 3 or len(points) < 4:
            raise ValueError(f"{name} must be at least 4 vertices [x, y, z] (m, body frame), got shape "
                             f"{points.shape}")
        try:
            hull = ConvexHull(points)
        except QhullError as error:
            raise ValueError(f"{name}: the vertices span no volume (all in one plane or line), so they "
                             f"are no convex body: {str(error).splitlines()[0]}") from error
        self.vertices = points[np.sort(hull.vertices)]  # the hull's, in the order given: a mesh has many more
        self.normals = hull.equations[:, :3]  # unit outward normals
        self.offsets = -hull.equations[:, 3]  # inside: normals · x ≤ offsets
        self.size = _diameter(self.vertices)
        self.volume = float(hull.volume)

    def depth(self, points: ArrayLike) -> np.ndarray:
        """How deep each body-frame point (..., 3) lies inside the hull (m): the distance to the
        nearest face plane, positive inside, negative outside (then a lower bound of the distance)."""
        p = np.asarray(points, dtype=float)
        return np.min(self.offsets - p @ self.normals.T, axis=-1)

    def anchors_problem(self, anchors: np.ndarray, names: Sequence[str]) -> str | None:
        """Why platform anchors (n, 3) do not fit the shape (one lies inside the hull, so its cable
        passes through the platform at every pose), or None."""
        depth = self.depth(anchors)
        inside = depth > PENETRATION_RTOL * self.size
        if inside.any():
            i = int(np.argmax(depth))
            return (f"{names[i]} lies {depth[i]:.4g} m inside the platform's shape: its cable would run "
                    "through the platform at every pose; put the anchor on the hull's surface or outside it")
        return None


def _diameter(points: np.ndarray, rows: int = 256) -> float:
    """The largest distance between two of ``points`` (k, 3), a block of rows at a time so
    that a mesh's thousands of hull vertices need no k × k array."""
    from scipy.spatial.distance import cdist

    return max(float(cdist(points[i:i + rows], points).max()) for i in range(0, len(points), rows))


# ------------------------------------------------------------------------ settings
@dataclass(frozen=True, eq=False)
class KindSettings:
    """What the kinds need beyond the robot: the wrench box (N, N·m; wrench-feasible), the
    tension method (static; None: the robot's), the cable diameter (m, ≥ 0; interference) and
    the platform's shape (interference; None: cables only)."""

    wrench_min: np.ndarray | None = None
    wrench_max: np.ndarray | None = None
    method: str | None = None
    cable_diameter: float = DEFAULT_CABLE_DIAMETER_M
    platform_shape: ConvexShape | None = None

    def __post_init__(self) -> None:
        diameter = checks.finite_scalar("cable_diameter", self.cable_diameter)
        checks.in_range("cable_diameter", diameter, 0.0, checks.MAX_LENGTH_M, unit="m")
        if self.method is not None and (not isinstance(self.method, str) or self.method not in METHODS):
            raise ValueError(f"method must be one of {', '.join(METHODS)} or None, got "
                             f"{checks.short(self.method)}")
        if self.platform_shape is not None and not isinstance(self.platform_shape, ConvexShape):
            raise TypeError(f"platform_shape must be a ConvexShape or None, got "
                            f"{checks.short(self.platform_shape)}")


def _kind(kind: object) -> str:
    if not isinstance(kind, str) or kind not in KINDS:
        raise ValueError(f"kind must be one of {', '.join(KINDS)}, got {checks.short(kind)}")
    return kind


def _method(robot: CableRobot, settings: KindSettings) -> str:
    method = settings.method or robot.tension_method
    if method == "exact" and robot.n_cables != robot.dof:
        raise ValueError(f'method "exact" needs exactly {robot.dof} cables, robot {robot.name!r} has '
                         f"{robot.n_cables}")
    return method


# ------------------------------------------------------------------------ closure
def closure_degree(robot: CableRobot, q: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """(degree (N,), closure (N,) bool) at the poses q (N, k): the closure degree of the
    module docstring and whether the cables' wrenches positively span Rᵏ (k = 6 for 3R3T, the
    DOF of a motion pattern). −inf (and no closure) where a cable's geometry is undefined."""
    k = robot.dof
    poses = checks.vector_or_batch("q", q, k, "one pose per row").reshape(-1, k)
    degree = np.full(len(poses), -np.inf)
    held = np.zeros(len(poses), dtype=bool)
    usable = ws.usable_poses(robot, poses)
    if usable.any():
        K = robot.newton_euler_structure_matrix(poses[usable])
        value = ws.zonotope_margin(K, np.zeros(k), 0.0, 1.0)
        scale = np.linalg.norm(K, axis=1).max(axis=1)
        degree[usable] = value
        held[usable] = value > CLOSURE_RTOL * scale
    return degree, held


# ------------------------------------------------------------------------ static
def static_margin(robot: CableRobot, q: ArrayLike, method: str | None = None
                  ) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """(tension margin (N,) in N, held (N,) bool) at the poses q (N, 6): the weight held by
    ``method`` (default the robot's), the margin of the module docstring; −inf where the method
    finds no tensions."""
    chosen = _method(robot, KindSettings(method=method))
    tensions = ws.static_tensions(robot, q, chosen)
    held = ~np.isnan(tensions[:, 0])
    margin = np.full(len(tensions), -np.inf)
    if held.any():
        u = tensions[held]
        margin[held] = np.minimum(u - robot.tension_lower, robot.tension_max - u).min(axis=1)
    return margin, held


# ------------------------------------------------------------------------ interference
def segment_distances(p0: ArrayLike, p1: ArrayLike, q0: ArrayLike, q1: ArrayLike) -> NDArray[np.float64]:
    """Shortest distances between the segments [p0, p1] and [q0, q1], (..., 3) each,
    broadcast: (...). Ericson's closest points of two segments, degenerate segments (points)
    and parallel ones included."""
    p0, p1, q0, q1 = (np.asarray(v, dtype=float) for v in (p0, p1, q0, q1))
    d1, d2, r = p1 - p0, q1 - q0, p0 - q0
    a = np.einsum("...i,...i->...", d1, d1)
    e = np.einsum("...i,...i->...", d2, d2)
    b = np.einsum("...i,...i->...", d1, d2)
    c = np.einsum("...i,...i->...", d1, r)
    f = np.einsum("...i,...i->...", d2, r)
    tiny = 1e-300
    denominator = a * e - b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        # The closest point of the infinite lines, s clamped to the segment (parallel: s = 0).
        nearest = np.clip((b * f - c * e) / np.maximum(denominator, tiny), 0, 1)
        s = np.where(denominator > 1e-14 * a * e, nearest, 0.0)
        t = np.where(e > tiny, (b * s + f) / np.maximum(e, tiny), 0.0)
        # t outside [0, 1]: clamp it and take the closest s for that end.
        low, high = t < 0.0, t > 1.0
        t = np.clip(t, 0.0, 1.0)
        s = np.where(low, np.clip(-c / np.maximum(a, tiny), 0, 1), s)
        s = np.where(high, np.clip((b - c) / np.maximum(a, tiny), 0, 1), s)
        s = np.where(a > tiny, s, 0.0)
    gap = r + s[..., None] * d1 - t[..., None] * d2
    return np.sqrt(np.einsum("...i,...i->...", gap, gap))


def cable_pairs(robot: CableRobot) -> tuple[np.ndarray, np.ndarray]:
    """(i, j) of the pairs of cables (i < j) that share neither anchor, the pairs whose
    distance :func:`interference_clearance` checks."""
    n = robot.n_cables
    i, j = np.triu_indices(n, k=1)
    a, b = robot.platform_anchors, robot.base_anchors
    shared = np.all(a[i] == a[j], axis=1) | np.all(b[i] == b[j], axis=1)
    return i[~shared], j[~shared]


def cable_segments(robot: CableRobot, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(A, B), each (N, n, 3): each cable's platform anchor and the point where it leaves the
    base (world frame, m), at the poses (N, k) (in the robot's pattern's coordinates)."""
    rotated = np.einsum("kij,nj->kni", robot.rotation_matrix(poses), robot.platform_anchors)
    anchors = robot.pattern.embed_pose(poses)[:, None, :3] + rotated
    return anchors, anchors + robot.cable_vectors(poses)


def cable_distances(robot: CableRobot, q: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(distances (N, P) m, i (P,), j (P,)): the shortest distance between the segments of
    each pair of :func:`cable_pairs` at the poses q (N, 6)."""
    poses = checks.vector_or_batch("q", q, robot.dof, "one pose per row").reshape(-1, robot.dof)
    i, j = cable_pairs(robot)
    distances = np.empty((len(poses), len(i)))
    for start in range(0, len(poses), _CHUNK):
        block = slice(start, start + _CHUNK)
        A, B = cable_segments(robot, poses[block])
        distances[block] = segment_distances(A[:, i], B[:, i], A[:, j], B[:, j])
    return distances, i, j


def platform_penetration(robot: CableRobot, q: ArrayLike, shape: ConvexShape) -> np.ndarray:
    """(N, n) m: the length of each cable inside the platform's hull at the poses q (N, 6)
    (0 where it only touches), by clipping its segment with the hull's half-spaces."""
    poses = checks.vector_or_batch("q", q, robot.dof, "one pose per row").reshape(-1, robot.dof)
    inside = np.empty((len(poses), robot.n_cables))
    a = robot.platform_anchors
    room = shape.offsets - a @ shape.normals.T  # (n, F): ≥ 0 where a is on the inner side
    for start in range(0, len(poses), _CHUNK):
        block = poses[start:start + _CHUNK]
        # The cable in the body frame: a + t d, t ∈ [0, 1], with d = Rᵀ l.
        d = np.einsum("kji,knj->kni", robot.rotation_matrix(block), robot.cable_vectors(block))
        rate = d @ shape.normals.T  # (N, n, F)
        with np.errstate(divide="ignore", invalid="ignore"):
            bound = room / rate
        enter = np.max(np.where(rate < 0, bound, -np.inf), axis=-1, initial=0.0)
        leave = np.min(np.where(rate > 0, bound, np.inf), axis=-1, initial=1.0)
        parallel_outside = np.any((rate == 0) & (room < 0), axis=-1)
        span = np.where(parallel_outside, 0.0, np.maximum(leave - enter, 0.0))
        inside[start:start + len(block)] = span * np.linalg.norm(d, axis=-1)
    return inside


def interference_clearance(robot: CableRobot, q: ArrayLike, cable_diameter: float = DEFAULT_CABLE_DIAMETER_M,
                           platform_shape: ConvexShape | None = None
                           ) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """(clearance (N,) in m, free (N,) bool) at the poses q (N, 6): the value of the module
    docstring, and whether no cable touches another or runs through the platform."""
    settings = KindSettings(cable_diameter=cable_diameter, platform_shape=platform_shape)
    poses = checks.vector_or_batch("q", q, robot.dof, "one pose per row").reshape(-1, robot.dof)
    clearance = np.full(len(poses), -np.inf)
    usable = ws.usable_poses(robot, poses)
    if usable.any():
        distances, _, _ = cable_distances(robot, poses[usable])
        value = np.min(distances - settings.cable_diameter, axis=1, initial=np.inf)
        if platform_shape is not None:
            length = platform_penetration(robot, poses[usable], platform_shape).max(axis=1)
            through = length > PENETRATION_RTOL * platform_shape.size
            value = np.where(through, np.minimum(value, -length), value)
        clearance[usable] = value
    return clearance, clearance >= 0.0


# ------------------------------------------------------------------------ any kind
def evaluate(robot: CableRobot, kind: str, q: ArrayLike, settings: KindSettings | None = None,
             wrench: ArrayLike | None = None) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """(value (N,), held (N,) bool) of ``kind`` at the poses q (N, 6) (module docstring).
    ``wrench`` (N, 6): for wrench-feasible, the wrench the cables must produce instead of the
    weight (Newton-Euler coordinates, :func:`.workspace.capacity_margin_batch`)."""
    kind = _kind(kind)
    settings = settings or KindSettings()
    poses = checks.vector_or_batch("q", q, robot.dof, "one pose per row").reshape(-1, robot.dof)
    if kind == "wrench-feasible":
        margin = ws.capacity_margin_batch(robot, poses, settings.wrench_min, settings.wrench_max,
                                          wrench=wrench)
        return margin, margin >= 0.0
    if kind == "closure":
        return closure_degree(robot, poses)
    if kind == "static":
        return static_margin(robot, poses, _method(robot, settings))
    return interference_clearance(robot, poses, settings.cable_diameter, settings.platform_shape)


def _summary_number(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


# ------------------------------------------------------------------------ grids of positions
@dataclass(frozen=True, eq=False)
class KindResult:
    """A kind on a grid of positions at one orientation; arrays [ix, iy, iz]."""

    robot: str
    kind: str
    x: np.ndarray  # (Nx,) m
    y: np.ndarray  # (Ny,) m
    z: np.ndarray  # (Nz,) m
    orientation: np.ndarray  # (3,) θ1, θ2, θ3 (rad)
    value: np.ndarray  # (Nx, Ny, Nz), in UNITS[kind]
    held: np.ndarray  # (Nx, Ny, Nz) bool

    @property
    def unit(self) -> str:
        return UNITS[self.kind]

    @property
    def value_name(self) -> str:
        return VALUE_NAMES[self.kind]

    @property
    def cell_volumes(self) -> np.ndarray:
        """(Nx, Ny, Nz) m³: the volume each grid point stands for."""
        return ws.cell_volumes(self.x, self.y, self.z)

    def positions(self) -> np.ndarray:
        """(Nx, Ny, Nz, 3) the grid positions."""
        return np.stack(np.meshgrid(self.x, self.y, self.z, indexing="ij"), axis=-1)

    def summary(self) -> dict[str, Any]:
        """kind, grid_points, held_fraction, held_volume_m3 and the value's min, median and max
        over the points that hold (None where none holds or the value is infinite)."""
        inside = self.value[self.held]
        stats = dict.fromkeys(("value_min", "value_median", "value_max"))
        if inside.size:
            stats = {"value_min": _summary_number(inside.min()),
                     "value_median": _summary_number(np.median(inside)),
                     "value_max": _summary_number(inside.max())}
        return {"kind": self.kind, "value": self.value_name, "unit": self.unit,
                "grid_points": int(self.value.size), "held_fraction": float(self.held.mean()),
                "held_volume_m3": float(self.cell_volumes[self.held].sum()), **stats}


def kind_workspace(
    robot: CableRobot,
    kind: str,
    x: ArrayLike | None = None,
    y: ArrayLike | None = None,
    z: ArrayLike | None = None,
    orientation: ArrayLike = (0.0, 0.0, 0.0),
    settings: KindSettings | None = None,
    resolution: int = ws.DEFAULT_RESOLUTION,
    bounds: Bounds | None = None,
    progress: Callable[[float], None] | None = None,
) -> KindResult:
    """``kind`` on the grid x × y × z (m) at the orientation [θ1, θ2, θ3] (rad); an axis left
    None is ``resolution`` cell centres of ``bounds`` (default: the robot's frame), as
    :func:`.workspace.wrench_feasible_workspace` lays its grid."""
    kind = _kind(kind)
    settings = settings or KindSettings()
    if kind == "static":
        _method(robot, settings)
    axes, theta, poses = ws.grid_poses(robot, x, y, z, orientation, resolution, bounds)
    value, held = _evaluate_chunked(robot, kind, poses, settings, progress)
    shape = tuple(a.size for a in axes)
    return KindResult(robot.name, kind, axes[0], axes[1], axes[2], theta, value.reshape(shape),
                      held.reshape(shape))


def _evaluate_chunked(robot: CableRobot, kind: str, poses: np.ndarray, settings: KindSettings,
                      progress: Callable[[float], None] | None) -> tuple[np.ndarray, np.ndarray]:
    value, held = np.empty(len(poses)), np.empty(len(poses), dtype=bool)
    for start in range(0, len(poses), ws.CHUNK_POSES):
        stop = min(start + ws.CHUNK_POSES, len(poses))
        value[start:stop], held[start:stop] = evaluate(robot, kind, poses[start:stop], settings)
        if progress is not None:
            progress(stop / len(poses))
    return value, held


# ------------------------------------------------------------------------ grids of orientations
def orientation_axes(tilt: float, spin: float, resolution: int = 21, spins: int = 5
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """θ1 and θ2: ``resolution`` equally spaced angles over [−tilt, tilt]; θ3: ``spins`` over
    [−spin, spin] (one, 0, for spin = 0); all in rad. tilt in (0, 89°], spin in [0, 180°]."""
    checks.in_range("tilt", checks.finite_scalar("tilt", tilt), 0.0, math.radians(MAX_TILT_DEG),
                    open_low=True, unit="rad")
    checks.in_range("spin", checks.finite_scalar("spin", spin), 0.0, math.pi, unit="rad")
    for name, count, low in (("resolution", resolution, 2), ("spins", spins, 1)):
        if not isinstance(count, int | np.integer) or isinstance(count, bool) or not low <= count <= 1001:
            raise ValueError(f"{name} must be an integer from {low} to 1001, got {checks.short(count)}")
    tilts = np.linspace(-tilt, tilt, resolution)
    return tilts, tilts.copy(), np.linspace(-spin, spin, spins) if spin > 0 else np.zeros(1)


@dataclass(frozen=True, eq=False)
class OrientationResult:
    """A kind on a grid of Euler angles at one position; arrays [i1, i2, i3]."""

    robot: str
    kind: str
    position: np.ndarray  # (3,) m
    theta1: np.ndarray  # (N1,) rad
    theta2: np.ndarray  # (N2,) rad
    theta3: np.ndarray  # (N3,) rad
    value: np.ndarray  # (N1, N2, N3), in UNITS[kind]
    held: np.ndarray  # (N1, N2, N3) bool

    @property
    def unit(self) -> str:
        return UNITS[self.kind]

    @property
    def value_name(self) -> str:
        return VALUE_NAMES[self.kind]

    def tilt_held_all_round(self) -> float:
        """The largest tilt (rad) below which every grid orientation at the spin nearest zero
        holds: the distance √(θ1² + θ2²) of the nearest one that does not (the grid's tilt if
        every one holds; 0 if the level pose does not)."""
        k = int(np.argmin(np.abs(self.theta3)))
        radius = np.hypot(*np.meshgrid(self.theta1, self.theta2, indexing="ij"))
        failing = radius[~self.held[:, :, k]]
        return float(failing.min()) if failing.size else float(min(np.abs(self.theta1).max(),
                                                                    np.abs(self.theta2).max()))

    def summary(self) -> dict[str, Any]:
        inside = self.value[self.held]
        return {"kind": self.kind, "value": self.value_name, "unit": self.unit,
                "position_m": self.position.tolist(), "orientations": int(self.value.size),
                "held_fraction": float(self.held.mean()),
                "held_fraction_per_spin": {f"{math.degrees(s):g}": float(self.held[:, :, k].mean())
                                           for k, s in enumerate(self.theta3)},
                "tilt_held_all_round_deg": math.degrees(self.tilt_held_all_round()),
                "value_min": _summary_number(inside.min()) if inside.size else None,
                "value_max": _summary_number(inside.max()) if inside.size else None}


def orientation_workspace(robot: CableRobot, position: ArrayLike, kind: str, theta1: ArrayLike,
                          theta2: ArrayLike, theta3: ArrayLike, settings: KindSettings | None = None,
                          progress: Callable[[float], None] | None = None) -> OrientationResult:
    """``kind`` at the position (3,) (m) over the grid θ1 × θ2 × θ3 (rad, e.g. from
    :func:`orientation_axes`); |θ2| must stay below 90° (the Euler singularity)."""
    kind = _kind(kind)
    settings = settings or KindSettings()
    p = checks.finite_array("position", position)
    if p.shape != (3,):
        raise ValueError(f"position must be [x, y, z] (m), shape (3,), got {p.shape}")
    angles = []
    for name, values in (("theta1", theta1), ("theta2", theta2), ("theta3", theta3)):
        axis = np.atleast_1d(checks.finite_array(name, values))
        if axis.ndim != 1 or axis.size == 0 or np.any(np.diff(axis) <= 0):
            raise ValueError(f"{name} must be a non-empty increasing 1-D array of angles (rad)")
        angles.append(axis)
    if np.abs(angles[1]).max() >= math.pi / 2:
        raise ValueError(f"theta2 reaches {math.degrees(np.abs(angles[1]).max()):.6g}°; it must stay within "
                         "(−90°, 90°), the Euler angles' singularity")
    if kind == "static":
        _method(robot, settings)
    grid = np.stack(np.meshgrid(*angles, indexing="ij"), axis=-1).reshape(-1, 3)
    poses = np.concatenate([np.broadcast_to(p, (len(grid), 3)), grid], axis=1)
    value, held = _evaluate_chunked(robot, kind, poses, settings, progress)
    shape = tuple(a.size for a in angles)
    return OrientationResult(robot.name, kind, p, angles[0], angles[1], angles[2], value.reshape(shape),
                             held.reshape(shape))


# ------------------------------------------------------------------------ trajectories
TRAJECTORY_CONDITIONS = (*KINDS, "wrench-feasible (dynamic)")
"""The rows of :func:`first_failures`: every kind, and the wrench-feasible check of the
motion's own wrench M q̈ + c + g (what ``simulate`` requires of a path)."""


POSE_COLUMNS = ("x_m", "y_m", "z_m", "theta1_deg", "theta2_deg", "theta3_deg")


@dataclass(frozen=True)
class FirstFailure:
    """Where a condition first breaks along a trajectory: ``time`` (s) and ``pose`` (6,), or
    None for both if it holds at every sample; ``value`` there, in ``unit``; ``detail``
    names what breaks (the pair of cables, the cable through the platform)."""

    condition: str
    time: float | None
    pose: np.ndarray | None
    value: float | None
    unit: str
    detail: str

    def row(self) -> dict[str, Any]:
        """As a table row: condition, time_s, x … theta3 (m, degrees), value, unit, detail."""
        pose = [None] * 6 if self.pose is None else [*self.pose[:3].tolist(),
                                                     *np.degrees(self.pose[3:]).tolist()]
        return {"condition": self.condition, "time_s": self.time,
                **dict(zip(POSE_COLUMNS, pose, strict=True)),
                "value": self.value, "unit": self.unit, "detail": self.detail}


def first_failures(robot: CableRobot, trajectory: Trajectory, settings: KindSettings | None = None,
                   conditions: Sequence[str] = TRAJECTORY_CONDITIONS, times: ArrayLike | None = None
                   ) -> list[FirstFailure]:
    """For each condition (of :data:`TRAJECTORY_CONDITIONS`), the first time along the
    trajectory it breaks: the first of ``times`` (default: every :data:`.workspace.PATH_STEP_S`)
    where it does not hold, moved back by bisection towards the last sample before it that
    does, to :data:`BISECTION_S` (the first crossing in that step; a condition that holds
    nowhere fails at the first sample)."""
    settings = settings or KindSettings()
    for condition in conditions:
        if condition not in TRAJECTORY_CONDITIONS:
            raise ValueError(f"conditions must be among {', '.join(TRAJECTORY_CONDITIONS)}, got "
                             f"{checks.short(condition)}")
    if times is None:
        count = max(2, int(round(trajectory.duration / ws.PATH_STEP_S)) + 1)
        times = np.linspace(0.0, trajectory.duration, count)
    t = np.atleast_1d(checks.finite_array("times", times))
    if t.ndim != 1 or np.any(np.diff(t) <= 0):
        raise ValueError("times must be an increasing 1-D array of seconds")

    def check(condition: str, at: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        q, qd, qdd = trajectory.evaluate(at)
        k = robot.dof
        q = q.reshape(-1, k)
        if condition == "wrench-feasible (dynamic)":
            wrench = robot.newton_euler_wrench(q, qd.reshape(-1, k), qdd.reshape(-1, k))
            value, held = evaluate(robot, "wrench-feasible", q, settings, wrench=wrench)
        else:
            value, held = evaluate(robot, condition, q, settings)
        return value, held, q

    found = []
    for condition in conditions:
        kind = "wrench-feasible" if condition.startswith("wrench-feasible") else condition
        value, held, _ = check(condition, t)
        if held.all():
            found.append(FirstFailure(condition, None, None, None, UNITS[kind], "holds at every sample"))
            continue
        k = int(np.argmin(held))
        when = float(t[k])
        if k > 0:  # bisect between the last sample that holds and the first that does not
            good, bad = float(t[k - 1]), when
            while bad - good > BISECTION_S:
                middle = 0.5 * (good + bad)
                if check(condition, np.array([middle]))[1][0]:
                    good = middle
                else:
                    bad = middle
            when = bad
        at_value, _, q = check(condition, np.array([when]))
        found.append(FirstFailure(condition, when, robot.pattern.embed_pose(q[0]),  # its 6-DOF pose
                                  _summary_number(float(at_value[0])), UNITS[kind],
                                  _detail(robot, kind, q, settings)))
    return found


def _detail(robot: CableRobot, kind: str, q: np.ndarray, settings: KindSettings) -> str:
    """What breaks ``kind`` at the pose q (1, 6), in words."""
    if not ws.usable_poses(robot, q)[0]:
        return "a cable's geometry is undefined (zero length, or its anchor on a pulley)"
    if kind == "interference":
        distances, i, j = cable_distances(robot, q)
        if distances.size and (distances[0] < settings.cable_diameter).any():
            k = int(np.argmin(distances[0]))
            return (f"cables {i[k]} and {j[k]} are {distances[0, k]:.4g} m apart, closer than the cable "
                    f"diameter {settings.cable_diameter:g} m")
        shape = settings.platform_shape
        assert shape is not None
        length = platform_penetration(robot, q, shape)[0]
        return f"cable {int(np.argmax(length))} runs {length.max():.4g} m through the platform"
    if kind == "static":
        return f"{_method(robot, settings)} finds no tensions for the weight within the limits"
    if kind == "closure":
        return "the cables' wrenches no longer span every direction positively"
    return "the required wrenches leave the available wrench set"
