"""Time-optimal motion along a given path: the fastest timing s(t) the cables can hold.

A geometric path q(s), s ∈ [0, S], is timed by s(t). Along it

    q̇ = q'(s) ṡ,    q̈ = q'(s) s̈ + q''(s) ṡ²,

and the wrench the cables must produce, M(q) q̈ + c(q, q̇) + g(q) (c quadratic in q̇), is
affine in (s̈, ṡ²) at each s:

    w = A(s) s̈ + B(s) ṡ² + G(s),   A = M q',   B = M q'' + c(q, q'),   G = g.

The cables can produce w when it lies in the available wrench set of the tension limits,
a polytope whose facets hyperplane shifting gives
(:func:`cablesim.analysis.workspace.wrench_polytope_facets`): low_c ≤ n_c · w ≤ high_c for
every facet normal n_c, so each facet is two linear inequalities in (s̈, ṡ²), for any
number of cables n ≥ 6 (for n = 6 the facets are the rows of K⁻¹, each cable's tension
bounds on u = K⁻¹ w). The robot file's wrench box (extra wrenches the cables must also
hold) shifts each offset by the box's support. A winch speed limit |l̇_i| = |l_i'(s)| ṡ ≤
v bounds ṡ² ≤ (v / |l_i'|)². Wrenches are in the coordinates of K_NE (world force,
body-frame moment), as for the capacity margin.

TOPP-RA (Pham & Pham 2018, the ``toppra`` package: reachability analysis with Seidel's
2-D LP per grid point) finds the fastest profile ṡ(s) on a grid of s that meets these
constraints at every grid point, with s̈ constant between grid points.

What :func:`retime` guarantees, and when it fails
-------------------------------------------------
* The path is the trajectory's poses without their timing (:func:`geometric_path`: a
  spline over their chord length, so that q' is about unit length everywhere and the
  ends are no singular points of the timing).
* At every grid point the tensions the planned motion needs exist within
  [max(tension_min, tension_floor), tension_max] (and hold the wrench box), and every
  winch runs within the speed limit. Between grid points the constraint is not checked
  (collocation): the plan may leave the limits there by an amount that falls as the
  grid step (on the default robot's path, at most 6.9 N of its 1,000 N at 1,000 points,
  2.2 N at 3,000).
* The motion starts and ends at rest (ṡ = 0).
* The best uniform time scaling of the trajectory (:func:`uniform_scaling`) is one of the
  profiles TOPP-RA chooses from, so the timing is not slower than it, up to the grid's
  discretisation.
* ValueError, naming where, if the path is infeasible at rest (a pose where the cables
  cannot hold the weight: outside the static workspace), if a pose has no structure
  matrix (a cable of zero length, θ2 at ±90°), or if TOPP-RA finds no timing.

The timing is written as a trajectory sampled at equal times
(:class:`~cablesim.model.trajectories.SampledTrajectory`, what ``cablesim simulate``
follows through a C² spline). The time-optimal profile rides the limits and switches s̈
abruptly, from grid point to grid point; the spline smooths the switches, so the
tensions ``simulate`` asks for may leave the limits by a little, again falling as the
grid step (22 N on the default robot at 1,000 points, 6.6 N at 3,000):
:attr:`Retimed.spline_margin_min_N` says by how much, checked every millisecond.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from cablesim import checks, memory
from cablesim.analysis.workspace import trajectory_margins, wrench_polytope_facets
from cablesim.model.robot import CableRobot
from cablesim.model.trajectories import SampledTrajectory, Trajectory

__all__ = ["DEFAULT_GRID", "Retimed", "as_path", "path_constraints", "retime", "uniform_scaling"]

DEFAULT_GRID = 1000
"""Grid points along the path unless told otherwise."""
MIN_GRID, MAX_GRID = 10, 1_000_000
# toppra's Seidel solver bounds s̈ and ṡ² by ±1e8 (its VAR_MAX), and its feasible sets
# by ṡ² ≤ 1e4 (MAXX): a maximum-velocity curve that reaches MAX_X is unbounded there.
TOPPRA_BOUND = 1e8
MAX_X = 1e4
# Constraint rows, facets, poses and TOPP-RA's arrays per grid point and combination.
BYTES_PER_POINT_AND_FACET = 12 * 8
CHECK_STEP_S = 1e-3
"""Step (s) at which the written trajectory's spline is checked against the limits."""


# ------------------------------------------------------------------ the path
def as_timed(path: Trajectory | ArrayLike, robot: CableRobot) -> Trajectory:
    """A trajectory as it is, or waypoints (K, 6), K ≥ 2 (m, rad) timed by their cumulative
    chord length (:func:`chord_lengths`, as if at about 1 m/s) through a clamped cubic spline,
    at rest at both ends. ValueError for waypoints that repeat the one before (no length
    between them) or are not (K, 6) finite numbers."""
    if isinstance(path, Trajectory):
        if not (math.isfinite(path.duration) and path.duration > 0):
            raise ValueError(f"the path's duration must be a positive number of seconds, got {path.duration}")
        return path
    poses = checks.finite_array("waypoints", path)
    if poses.ndim != 2 or poses.shape[1] != 6 or len(poses) < 2:
        raise ValueError(f"waypoints must be (K, 6) poses [x, y, z, θ1, θ2, θ3] (m, rad) with K ≥ 2, "
                         f"got shape {poses.shape}")
    steps = np.diff(chord_lengths(robot, poses))
    if np.any(steps <= 0.0):
        k = int(np.argmax(steps <= 0.0))
        raise ValueError(f"waypoints[{k + 1}] repeats waypoints[{k}] ({poses[k].tolist()}): a path "
                         "needs distinct consecutive poses")
    return SampledTrajectory(np.concatenate([[0.0], np.cumsum(steps)]), poses)


def chord_lengths(robot: CableRobot, poses: np.ndarray) -> np.ndarray:
    """Cumulative length (m) along poses (K, 6): the distance the centre moves plus, for the
    rotation, the arc the platform's farthest anchor moves (angle × its radius)."""
    radius = max(float(np.linalg.norm(robot.platform_anchors, axis=1).max()), 1e-3)
    steps = np.linalg.norm(np.diff(poses[:, :3], axis=0), axis=1) + radius * np.linalg.norm(
        np.diff(poses[:, 3:], axis=0), axis=1)
    return np.concatenate([[0.0], np.cumsum(steps)])


def geometric_path(robot: CableRobot, timed: Trajectory, samples: int) -> Any:
    """The path of ``timed`` without its timing: ``samples`` poses at equal times, joined by
    a cubic spline (toppra's SplineInterpolator, not-a-knot) over their chord length
    (:func:`chord_lengths`), so that q'(s) is about unit length everywhere, ends included.
    Where the trajectory holds still, its repeated poses are dropped (a hold is no path).
    ValueError if it never moves."""
    q = timed.evaluate(np.linspace(0.0, timed.duration, samples))[0]
    length = chord_lengths(robot, q)
    keep = np.concatenate([[True], np.diff(length) > checks.PATH_STEP_RTOL * max(length[-1], 1e-300)])
    if length[-1] <= 0 or keep.sum() < 2:
        raise ValueError("the path never moves: its poses are all the same, nothing to retime")
    return _spline_class()(length[keep], q[keep])


@cache
def _spline_class() -> type:
    """toppra's SplineInterpolator without its deprecated get_duration, which warns when
    the Seidel solver asks for it."""
    from toppra import SplineInterpolator

    class Spline(SplineInterpolator):  # type: ignore[misc]
        def get_duration(self) -> float:
            return float(self.duration)

    return Spline


@dataclass(frozen=True, eq=False)
class PathConstraints:
    """The linear constraints a·s̈ + b·ṡ² + c ≤ 0 at each grid point s (rows (N, R)),
    and the winch bound ṡ² ≤ x_max (N,) (inf where none)."""

    s: NDArray[np.float64]
    q: NDArray[np.float64]
    a: NDArray[np.float64]
    b: NDArray[np.float64]
    c: NDArray[np.float64]
    x_max_winch: NDArray[np.float64]
    combinations: NDArray[np.intp]  # (C, 5): row r < C is facet r's upper side, row C + r its lower

    @property
    def static_margin(self) -> NDArray[np.float64]:
        """(N,) the smallest slack −c of the rows at rest (N, as the facets' unit normals
        measure the wrench): < 0 where the cables cannot hold the platform still."""
        return -self.c.max(axis=1)


def _speed_limit(cable_speed: float | None) -> float:
    if cable_speed is None:
        return math.inf
    value = float(cable_speed) if isinstance(cable_speed, int | float) else math.nan
    if not (value > 0):  # NaN, zero, negative
        raise ValueError(f"cable_speed must be a positive winch speed limit (m/s) or None (no limit), "
                         f"got {cable_speed!r}")
    return value


def _grid(grid: int) -> int:
    if isinstance(grid, bool) or not isinstance(grid, int | np.integer) or not MIN_GRID <= grid <= MAX_GRID:
        raise ValueError(f"grid must be a whole number of points along the path from {MIN_GRID} to "
                         f"{MAX_GRID:,}, got {grid!r}")
    return int(grid)


def path_constraints(robot: CableRobot, path: Any, s: ArrayLike, *, cable_speed: float | None = None,
                     wrench_min: ArrayLike | None = None, wrench_max: ArrayLike | None = None
                     ) -> PathConstraints:
    """The tension and winch constraints of ``robot`` at the points s of ``path``, a
    :class:`Trajectory` (its time is the path coordinate) or a toppra path (``path(s, k)``
    the k-th derivative): module docstring. ValueError where the path has no structure
    matrix (a zero-length cable, the Euler singularity)."""
    speed = _speed_limit(cable_speed)
    points = np.asarray(s, dtype=float)
    count = math.comb(robot.n_cables, 5)
    memory.require(BYTES_PER_POINT_AND_FACET * points.size * 2 * count,
                   f"retiming {points.size:,} grid points of {robot.n_cables} cables",
                   "use a coarser grid")
    if isinstance(path, Trajectory):
        q, qs, qss = path.evaluate(points)
    else:
        q, qs, qss = (path(points, order) for order in range(3))
    checks.away_from_euler_singularity(q)
    defined = robot.geometry_defined(q)
    defined[defined] = np.all(robot.cable_lengths(q[defined]) > 1e-9, axis=-1)
    if not defined.all():
        k = int(np.argmin(defined))
        raise ValueError(f"the path has no cable geometry at s = {points[k]:.6g} (q = "
                         f"{np.round(q[k], 6).tolist()}): a cable of zero length or a pose its pulley "
                         "cannot wrap")
    K = robot.newton_euler_structure_matrix(q)
    lower = np.maximum(robot.tension_min, robot.tension_floor)
    normals, low, high, valid, combinations = wrench_polytope_facets(K, lower, robot.tension_max)
    weight = robot.newton_euler_wrench(q)
    accel = robot.newton_euler_wrench(q, np.zeros_like(qs), qs) - weight
    square = robot.newton_euler_wrench(q, qs, qss) - weight
    bmin = np.zeros(6) if wrench_min is None else checks.finite_array("wrench_min", wrench_min)
    bmax = np.zeros(6) if wrench_max is None else checks.finite_array("wrench_max", wrench_max)
    if bmin.shape != (6,) or bmax.shape != (6,) or np.any(bmin > bmax):
        raise ValueError(f"wrench_min and wrench_max must be (6,) with wrench_min ≤ wrench_max, got "
                         f"{bmin.tolist()} and {bmax.tolist()}")
    positive, negative = np.maximum(normals, 0.0), np.maximum(-normals, 0.0)
    box_high = positive @ bmax - negative @ bmin  # the box's support along each normal
    box_low = positive @ bmin - negative @ bmax
    na, nb, ng = (np.einsum("pci,pi->pc", normals, w) for w in (accel, square, weight))
    with np.errstate(invalid="ignore"):  # inf − inf where a bound is infinite: the row is dropped
        a = np.concatenate([na, -na], axis=1)
        b = np.concatenate([nb, -nb], axis=1)
        c = np.concatenate([ng + box_high - high, low - box_low - ng], axis=1)
    usable = np.concatenate([valid & np.isfinite(high), valid & np.isfinite(low)], axis=1)
    a[~usable], b[~usable], c[~usable] = 0.0, 0.0, -1.0
    c[~valid.any(axis=1)] = math.inf  # rank < 5: the polytope is flat, nothing is held
    with np.errstate(divide="ignore"):
        rates = np.abs(robot.cable_velocities(q, qs)).max(axis=1)  # |l'| (m per unit of s)
        x_max = np.where(rates > 0, (speed / rates) ** 2, math.inf)
    return PathConstraints(points, q, a, b, c, x_max, combinations)


def _refuse_static(robot: CableRobot, path: Trajectory, rows: PathConstraints) -> None:
    """ValueError naming the first grid point where the platform cannot be held at rest."""
    margin = rows.static_margin
    if np.all(margin >= 0):
        return
    k = int(np.argmax(margin < 0))
    q = rows.q[k]
    pose = [*np.round(q[:3], 4).tolist(), *np.round(np.degrees(q[3:]), 3).tolist()]
    where = (f"t = {rows.s[k]:.6g} s of the trajectory's {path.duration:.6g} s (grid point {k}), pose "
             f"{pose} (m, degrees)")
    cause = ""
    if math.isfinite(margin[k]) and robot.n_cables == 6:
        row = int(np.argmax(rows.c[k]))
        count = len(rows.combinations)
        cable = int(np.setdiff1d(np.arange(6), rows.combinations[row % count])[0])
        bound = "maximum" if row < count else "minimum"
        cause = f": cable {cable + 1} would have to go past its {bound} tension"
    raise ValueError(f"the path is infeasible at rest at {where}: the cables cannot hold the platform "
                     f"there even without moving (outside the static workspace; the weight misses the "
                     f"available wrench set by {-margin[k]:.4g} N){cause}. Change the path or the limits")


# ------------------------------------------------------------------ the baseline
def uniform_scaling(robot: CableRobot, path: Trajectory | ArrayLike, *, cable_speed: float | None = None,
                    grid: int = DEFAULT_GRID, wrench_min: ArrayLike | None = None,
                    wrench_max: ArrayLike | None = None) -> float:
    """The smallest factor k such that q(t / k), the path at its own timing slowed k times
    (duration k·S), keeps every tension and winch within limits at the ``grid`` points:
    the wrench is G + B / k² there (the timing's s̈ is 0), so each constraint row bounds
    1/k² from above and the best k is the tightest of them, exact (no search). ValueError
    as :func:`retime` for a path infeasible at rest."""
    trajectory = as_timed(path, robot)
    rows = path_constraints(robot, trajectory, np.linspace(0.0, trajectory.duration, _grid(grid)),
                            cable_speed=cable_speed, wrench_min=wrench_min, wrench_max=wrench_max)
    _refuse_static(robot, trajectory, rows)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratios = np.where(rows.b > 0, -rows.c / rows.b, math.inf)  # b λ + c ≤ 0, c ≤ 0
    largest = min(float(ratios.min()), float(rows.x_max_winch.min()))  # λ = 1/k²
    return 0.0 if math.isinf(largest) else 1.0 / math.sqrt(largest)


# ------------------------------------------------------------------ retiming
@dataclass(frozen=True, eq=False)
class Retimed:
    """A path's time-optimal timing.

    ``s`` (N,) the grid, ``sd`` (N,) ṡ, ``sdd`` (N − 1,) s̈ on each interval, ``times``
    (N,) the time each grid point is reached (s); ``sd_max`` (N,) the maximum-velocity
    curve (the largest ṡ each point allows at some s̈; inf where nothing bounds it) and
    ``sd_max_winch`` the winches' part of it; ``trajectory`` the motion sampled at equal
    times, what the file holds and ``simulate`` follows; ``uniform_factor`` the best
    uniform scaling's k (:func:`uniform_scaling`); ``spline_margin_min_N`` the smallest
    dynamic capacity margin of ``trajectory`` as its spline moves, every
    :data:`CHECK_STEP_S` (< 0: it leaves the limits there, module docstring)."""

    robot: str
    s: NDArray[np.float64]
    sd: NDArray[np.float64]
    sdd: NDArray[np.float64]
    times: NDArray[np.float64]
    sd_max: NDArray[np.float64]
    sd_max_winch: NDArray[np.float64]
    trajectory: SampledTrajectory
    path_duration: float
    uniform_factor: float
    cable_speed: float | None
    spline_margin_min_N: float
    max_cable_speed: float  # the largest |l̇| of ``trajectory`` at its samples (m/s)

    @property
    def duration(self) -> float:
        return float(self.times[-1])

    @property
    def uniform_duration(self) -> float:
        """The best uniform time scaling's duration (s): :func:`uniform_scaling` × S."""
        return self.uniform_factor * self.path_duration

    def summary(self) -> dict[str, Any]:
        return {
            "duration_s": self.duration,
            "original_duration_s": self.path_duration,
            "speed_up": self.path_duration / self.duration,
            "uniform_scaling_duration_s": self.uniform_duration,
            "speed_up_over_uniform_scaling": self.uniform_duration / self.duration,
            "grid_points": int(self.s.size),
            "trajectory_samples": int(self.trajectory.times.size),
            "cable_speed_limit_m_s": self.cable_speed,
            "max_cable_speed_m_s": self.max_cable_speed,
            "spline_margin_min_N": self.spline_margin_min_N,
        }


def retime(robot: CableRobot, path: Trajectory | ArrayLike, *, cable_speed: float | None = None,
           grid: int = DEFAULT_GRID, samples: int | None = None, wrench_min: ArrayLike | None = None,
           wrench_max: ArrayLike | None = None) -> Retimed:
    """The fastest timing of ``path`` (a trajectory, or waypoints (K, 6): :func:`as_timed`)
    that keeps every tension of ``robot`` within its limits and every winch within
    ``cable_speed`` (m/s, None: no limit) at ``grid`` points along it, from rest to rest;
    sampled at ``samples`` equal times (default: ``grid``) as a trajectory. The path is
    :func:`geometric_path` of the trajectory. What it guarantees and when it raises: the
    module docstring."""
    import toppra  # loads where it is used: the other commands pay nothing for it

    timed = as_timed(path, robot)
    count = _grid(grid)
    rows_out = count if samples is None else _grid(samples)
    speed = _speed_limit(cable_speed)
    limits = {"cable_speed": cable_speed, "wrench_min": wrench_min, "wrench_max": wrench_max}
    uniform = uniform_scaling(robot, timed, grid=count, **limits)  # refuses a pose outside the static workspace
    geometry = geometric_path(robot, timed, 2 * count)
    s = np.linspace(*geometry.path_interval, count)
    rows = path_constraints(robot, geometry, s, **limits)
    sd, sdd, times, feasible = _topp_ra(toppra, rows, geometry, s)
    sampled = _sample(geometry, s, sd, sdd, times, rows_out)
    check = trajectory_margins(robot, sampled, times=np.linspace(
        0.0, sampled.duration, max(2, int(round(sampled.duration / CHECK_STEP_S)) + 1)),
        wrench_min=wrench_min, wrench_max=wrench_max, dynamic=True)
    q_out, qd_out, _ = sampled.evaluate(sampled.times)
    with np.errstate(invalid="ignore"):
        top = np.where(feasible[:, 1] >= MAX_X * (1 - 1e-9), math.inf, feasible[:, 1])
    return Retimed(
        robot=robot.name, s=s, sd=sd, sdd=sdd, times=times, sd_max=np.sqrt(top),
        sd_max_winch=np.sqrt(rows.x_max_winch), trajectory=sampled, path_duration=timed.duration,
        uniform_factor=uniform, cable_speed=None if math.isinf(speed) else speed,
        spline_margin_min_N=check.margin_min_N,
        max_cable_speed=float(np.abs(robot.cable_velocities(q_out, qd_out)).max()))


def _topp_ra(toppra: Any, rows: PathConstraints, geometry: Any, s: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """TOPP-RA on the rows: ṡ (N,), s̈ (N − 1,), the times (N,) and the feasible sets (N, 2)."""
    from toppra.constraint import LinearConstraint

    count = s.size

    class Polytope(LinearConstraint):  # type: ignore[misc]
        """The rows a s̈ + b ṡ² + c ≤ 0 and ṡ² ≤ x_max, precomputed on the grid."""

        def __init__(self) -> None:
            super().__init__()
            self.identical = True

        def compute_constraint_params(self, _path: Any, gridpoints: np.ndarray, *args: Any) -> tuple:
            if not np.array_equal(gridpoints, s):
                raise RuntimeError("toppra asked for the constraints on another grid")
            width = rows.a.shape[1]
            xbound = np.column_stack([np.zeros(count), np.minimum(rows.x_max_winch, TOPPRA_BOUND)])
            return rows.a, rows.b, rows.c, np.eye(width), np.zeros(width), None, xbound

    instance = toppra.algorithm.TOPPRA([Polytope()], geometry, gridpoints=s, solver_wrapper="seidel")
    _, sd, _, K = instance.compute_parameterization(0.0, 0.0, return_data=True)
    if sd is None or np.isnan(sd).any():
        failed = np.isnan(K).any(axis=1) if K is not None else np.ones(count, dtype=bool)
        k = int(np.flatnonzero(failed).max()) if failed.any() else 0
        pose = [*np.round(rows.q[k, :3], 4).tolist(), *np.round(np.degrees(rows.q[k, 3:]), 3).tolist()]
        raise ValueError(f"TOPP-RA finds no timing of the path past grid point {k} of {count} (pose {pose}, "
                         "m and degrees): the limits leave no way through there; try a finer --grid")
    feasible = instance.compute_feasible_sets()  # the maximum-velocity curve, for the figure
    delta = np.diff(s)
    x = sd**2
    sdd = (x[1:] - x[:-1]) / (2 * delta)
    pace = sd[1:] + sd[:-1]
    if np.any(pace <= 0):
        k = int(np.argmax(pace <= 0))
        raise ValueError(f"the timing stops at grid point {k} of {count} and cannot move on: the limits "
                         "hold the platform there but leave it no acceleration along the path")
    return sd, sdd, np.concatenate([[0.0], np.cumsum(2 * delta / pace)]), feasible


def _sample(path: Any, s: np.ndarray, sd: np.ndarray, sdd: np.ndarray, times: np.ndarray,
            count: int) -> SampledTrajectory:
    """The timed path at ``count`` equal times: s(t) = s_i + ṡ_i τ + s̈_i τ²/2 on interval i."""
    t = np.linspace(0.0, times[-1], count)
    i = np.clip(np.searchsorted(times, t, side="right") - 1, 0, s.size - 2)
    tau = t - times[i]
    position = np.clip(s[i] + sd[i] * tau + 0.5 * sdd[i] * tau**2, s[i], s[i + 1])
    position[-1] = s[-1]
    return SampledTrajectory(t, path(position))
