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
2-D LP per grid point, :func:`topp_ra`) finds the fastest profile ṡ(s) on a grid of s that
meets these constraints at the grid points, with s̈ constant between them.

What :func:`retime` guarantees, and when it fails
-------------------------------------------------
* The path is the trajectory's poses without their timing (:func:`geometric_path`: a
  spline over their chord length, so that q' is about unit length everywhere and the
  ends are no singular points of the timing).
* TOPP-RA keeps the constraints at every grid point on both states an interval touches
  there (its interpolation scheme), with s̈ constant between grid points. Its profile
  rides the limits and switches s̈ abruptly; the written trajectory averages s(t) over a
  few sample steps (:func:`_sample`), so that the C² spline ``simulate`` lays through
  its samples follows it without ringing, at the cost of those few steps of time.
* The written trajectory (:attr:`Retimed.trajectory`) is checked as ``simulate`` will
  follow it: the tensions M q̈ + c + g needs, accelerations included, against
  [max(tension_min, tension_floor), tension_max] (and the wrench box) every
  :data:`CHECK_STEP_S` and at the times ``simulate`` checks a path at before it runs it
  (:func:`~cablesim.analysis.workspace.require_feasible_path`), and its winch speeds
  against the limit at the same times. Where it leaves them (between grid points,
  through the averaging), the next plan keeps a capacity margin (reserve) at the grid
  points that motion came from, as much as it missed there, and lowers the winches'
  bound on ṡ² there alike, up to :data:`RESERVE_ROUNDS` plans. :attr:`Retimed.margin_min_N`
  and :attr:`Retimed.max_cable_speed` say how it ended (:attr:`Retimed.within_limits`): on
  the built-in robots' paths within after 2 to 4 plans at the default grid; on a coarse
  grid the limits bend between grid points more than reserves mend (the default robot's
  path: within at 300 points, 16 N outside at 100).
* The motion starts and ends at rest (ṡ = 0).
* The best uniform time scaling of the trajectory (:func:`uniform_scaling`) is, up to the
  respline of the path, one of the profiles TOPP-RA chooses from, so the timing is not
  slower than it but for the grid's discretisation, the averaging and the reserve.
* ValueError, naming where, if the path is infeasible at rest (a pose where the cables
  cannot hold the weight: outside the static workspace), if a pose has no structure
  matrix (a cable of zero length, θ2 at ±90°), if the path never moves, or if TOPP-RA
  finds no timing.

The timing is written as a trajectory sampled at equal times
(:class:`~cablesim.model.trajectories.SampledTrajectory`, what ``cablesim simulate``
follows through a C² spline).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from cablesim import checks, memory
from cablesim.analysis.workspace import (
    PATH_STEP_S,
    trajectory_margins,
    wrench_polytope_facets,
)
from cablesim.model.robot import CableRobot
from cablesim.model.trajectories import SampledTrajectory, Trajectory

__all__ = ["DEFAULT_GRID", "PathConstraints", "Retimed", "as_timed", "chord_lengths", "geometric_path",
           "path_constraints", "retime", "topp_ra", "uniform_scaling"]

DEFAULT_GRID = 1000
"""Grid points along the path unless told otherwise."""
MIN_GRID, MAX_GRID = 10, 1_000_000
# toppra's Seidel solver bounds s̈ and ṡ² by ±1e8 (its VAR_MAX), and its feasible sets
# by ṡ² ≤ 1e4 (MAXX): a maximum-velocity curve that reaches MAX_X is unbounded there.
TOPPRA_BOUND = 1e8
MAX_X = 1e4
# Constraint rows (both sides of each facet, and again interpolated), facets, poses and
# TOPP-RA's arrays per grid point and combination of 5 cables.
BYTES_PER_POINT_AND_FACET = 12 * 8
CHECK_STEP_S = 1e-3
"""Step (s) at which the written trajectory's spline is checked against the limits (and at
the steps of :func:`~cablesim.analysis.workspace.require_feasible_path`, what ``simulate``
checks)."""
DURATION_STEP_S = 1e-3
"""The written motion lasts a whole number of these: the default step of ``simulate``
(:func:`cablesim.sim.simulator.simulate`, which needs its step to divide the duration)."""
CHORD_OVERSAMPLING = 8
"""Equal times per knot of the geometric path on which its chord length is measured."""
SAMPLE_STEP_S = 2e-3
"""The written motion is sampled at least this often unless told how many samples: the
averaging's window is a few samples (:data:`SMOOTHING_STEPS`), and on a coarse grid a
sample per grid point would make it long against the motion."""
SMOOTHING_STEPS = 8
"""The written timing's s(t) is averaged over this many sample steps (:func:`_sample`)."""
RESERVE_ROUNDS = 6
"""Plans at most: the first without a reserve, each next one with a larger one."""
RESERVE_GROWTH = 1.1
"""Each round adds this times the deficit the round before left to the reserve."""
RESERVE_PAD_RTOL = 1e-4
"""And this share of the largest finite tension limit: the deficits fall about tenfold a
round, and the pad ends the rounds once they are that small."""
RESERVE_SHARE = 0.9
"""The reserve takes at most this share of a point's static margin."""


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
    """The path of ``timed`` without its timing: ``samples`` of its poses at equal steps of
    chord length (:func:`chord_lengths`, found on :data:`CHORD_OVERSAMPLING` times as many
    equal times), joined by a cubic spline (toppra's SplineInterpolator, not-a-knot) over
    their chord length, so that q'(s) is about unit length everywhere, ends included, and
    the knots are evenly spread (equal times would crowd them where the trajectory starts
    and stops, and the spline's q'' would be noise there). Where the trajectory holds still
    no chord length passes (a hold is no path). ValueError if it never moves."""
    t = np.linspace(0.0, timed.duration, CHORD_OVERSAMPLING * samples)
    length = chord_lengths(robot, timed.evaluate(t)[0])
    moving = np.concatenate([[True], np.diff(length) > checks.PATH_STEP_RTOL * max(length[-1], 1e-300)])
    if length[-1] <= 0 or moving.sum() < 2:
        raise ValueError("the path never moves: its poses are all the same, nothing to retime")
    q = timed.evaluate(np.interp(np.linspace(0.0, length[-1], samples), length[moving], t[moving]))[0]
    return _spline_class()(chord_lengths(robot, q), q)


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
    usable: NDArray[np.bool_]  # (N, R): the row is a facet (the others are 0 s̈ + 0 ṡ² − 1 ≤ 0)

    @property
    def static_margin(self) -> NDArray[np.float64]:
        """(N,) the smallest slack −c of the rows at rest (N, as the facets' unit normals
        measure the wrench): < 0 where the cables cannot hold the platform still."""
        return -self.c.max(axis=1)

    def reserved(self, reserve_N: NDArray[np.float64], winch_share: NDArray[np.float64]) -> PathConstraints:
        """The rows with every facet at point i moved inwards by ``reserve_N[i]`` (N of
        wrench), but at most :data:`RESERVE_SHARE` of the static margin there, so that a
        point held at rest stays held (the plan then keeps that capacity margin there), and
        the winches' bound on ṡ² at ``winch_share[i]`` (≤ 1) of its own."""
        shift = np.minimum(reserve_N, RESERVE_SHARE * np.maximum(self.static_margin, 0.0))
        return dataclasses.replace(self, c=np.where(self.usable, self.c + shift[:, None], self.c),
                                   x_max_winch=self.x_max_winch * winch_share)


def _speed_limit(cable_speed: float | None) -> float:
    if cable_speed is None:
        return math.inf
    value = float(cable_speed) if isinstance(cable_speed, int | float) else math.nan
    if not (value > 0):  # NaN, zero, negative
        raise ValueError(f"cable_speed must be a positive winch speed limit (m/s) or None (no limit), "
                         f"got {cable_speed!r}")
    return value


def _points(name: str, value: int) -> int:
    whole = isinstance(value, int | np.integer) and not isinstance(value, bool)
    if not (whole and MIN_GRID <= value <= MAX_GRID):
        raise ValueError(f"{name} must be a whole number of points from {MIN_GRID} to {MAX_GRID:,}, "
                         f"got {value!r}")
    return int(value)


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
    memory.require(BYTES_PER_POINT_AND_FACET * points.size * 4 * count,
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
    normals, low, high, valid, combinations = wrench_polytope_facets(
        K, robot.tension_lower, robot.tension_max)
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
    return PathConstraints(points, q, a, b, c, x_max, combinations, usable)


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
    rows = path_constraints(robot, trajectory, np.linspace(0.0, trajectory.duration, _points("grid", grid)),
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

    ``s`` (N,) the grid (m of chord length, :func:`chord_lengths`), ``sd`` (N,) ṡ, ``sdd``
    (N − 1,) s̈ on each interval, ``times`` (N,) the time each grid point is reached (s);
    ``sd_max`` (N,) the maximum-velocity curve of the last plan's constraints (the largest
    ṡ each point allows at some s̈: tensions with the reserve, and winches; inf where
    nothing bounds it) and ``sd_max_winch`` the winches' own (inf without a speed limit);
    ``sd_uniform`` (N,) ṡ of the best uniform time scaling; ``trajectory`` the motion
    sampled at equal times, what the file holds and ``simulate`` follows;
    ``uniform_factor`` the best uniform scaling's k (:func:`uniform_scaling`);
    ``reserve_N`` (N,) the capacity margin the last of ``rounds`` plans kept at each grid
    point (module docstring); ``check_times`` and ``check_margin`` (N) the dynamic capacity
    margin of ``trajectory`` as its spline moves (< 0: it leaves the limits there)."""

    robot: str
    s: NDArray[np.float64]
    sd: NDArray[np.float64]
    sdd: NDArray[np.float64]
    times: NDArray[np.float64]
    sd_max: NDArray[np.float64]
    sd_max_winch: NDArray[np.float64]
    sd_uniform: NDArray[np.float64]
    trajectory: SampledTrajectory
    path_duration: float
    uniform_factor: float
    cable_speed: float | None
    reserve_N: NDArray[np.float64]
    rounds: int
    check_times: NDArray[np.float64]
    check_margin: NDArray[np.float64]
    max_cable_speed: float  # the largest |l̇| of ``trajectory`` at its check times (m/s)

    @property
    def duration(self) -> float:
        """How long the written motion takes (s): what ``simulate`` runs."""
        return self.trajectory.duration

    @property
    def planned_duration(self) -> float:
        """How long TOPP-RA's timing takes at the grid (s), before the written motion's
        averaging (:func:`_sample`) adds its few sample steps."""
        return float(self.times[-1])

    @property
    def uniform_duration(self) -> float:
        """The best uniform time scaling's duration (s): :func:`uniform_scaling` × S."""
        return self.uniform_factor * self.path_duration

    @property
    def margin_min_N(self) -> float:
        """The smallest dynamic capacity margin of ``trajectory`` (N): ≥ 0 when every
        tension it needs is within the limits at every check time."""
        return float(self.check_margin.min())

    @property
    def within_limits(self) -> bool:
        """Every tension and winch speed of ``trajectory`` within its limits at every check time."""
        winches = self.cable_speed is None or self.max_cable_speed <= self.cable_speed
        return self.margin_min_N >= 0 and winches

    def summary(self) -> dict[str, Any]:
        return {
            "duration_s": self.duration,
            "planned_duration_s": self.planned_duration,
            "original_duration_s": self.path_duration,
            "speed_up": self.path_duration / self.duration,
            "uniform_scaling_duration_s": self.uniform_duration,
            "speed_up_over_uniform_scaling": self.uniform_duration / self.duration,
            "grid_points": int(self.s.size),
            "path_length_m": float(self.s[-1]),
            "trajectory_samples": int(self.trajectory.times.size),
            "cable_speed_limit_m_s": self.cable_speed,
            "max_cable_speed_m_s": self.max_cable_speed,
            "reserve_max_N": float(self.reserve_N.max()),
            "planning_rounds": self.rounds,
            "margin_min_N": self.margin_min_N,
            "within_limits": self.within_limits,
        }


def retime(robot: CableRobot, path: Trajectory | ArrayLike, *, cable_speed: float | None = None,
           grid: int = DEFAULT_GRID, samples: int | None = None, wrench_min: ArrayLike | None = None,
           wrench_max: ArrayLike | None = None,
           progress: Callable[[float], None] | None = None) -> Retimed:
    """The fastest timing of ``path`` (a trajectory, or waypoints (K, 6): :func:`as_timed`)
    that keeps every tension of ``robot`` within its limits and every winch within
    ``cable_speed`` (m/s, None: no limit) at ``grid`` points along it, from rest to rest;
    sampled at ``samples`` equal times (default: ``grid``, or more to sample at least every
    :data:`SAMPLE_STEP_S`) as a trajectory. The path is
    :func:`geometric_path` of the trajectory. ``progress(fraction)`` hears of each step.
    What it guarantees and when it raises: the module docstring."""
    report = progress or (lambda fraction: None)
    timed = as_timed(path, robot)
    count = _points("grid", grid)
    chosen = None if samples is None else _points("samples", samples)
    speed = _speed_limit(cable_speed)
    limits: dict[str, Any] = {"cable_speed": cable_speed, "wrench_min": wrench_min, "wrench_max": wrench_max}
    uniform = uniform_scaling(robot, timed, grid=count, **limits)  # refuses a pose the cables cannot hold
    report(0.1)
    geometry = geometric_path(robot, timed, 2 * count)
    start, end = (float(v) for v in geometry.path_interval)
    s = np.linspace(start, end, count)
    rows = path_constraints(robot, geometry, s, **limits)
    report(0.25)
    reserve, winch_share = np.zeros(count), np.ones(count)
    limits_N = np.concatenate([robot.tension_lower, robot.tension_max])
    scale = float(np.abs(limits_N[np.isfinite(limits_N)]).max(initial=1.0))  # N: the pad's unit
    for rounds in range(1, RESERVE_ROUNDS + 1):
        sd, sdd, times, feasible = topp_ra(rows.reserved(reserve, winch_share), geometry)
        rows_out = chosen or max(count, math.ceil(times[-1] / SAMPLE_STEP_S) + 1)
        sampled, window = _sample(geometry, s, sd, sdd, times, rows_out)
        check_times = _check_times(sampled.duration)
        check = trajectory_margins(robot, sampled, times=check_times, wrench_min=wrench_min,
                                   wrench_max=wrench_max, dynamic=True)
        q_out, qd_out, _ = sampled.evaluate(check_times)
        winch = np.abs(robot.cable_velocities(q_out, qd_out)).max(axis=1)  # (m/s) at each check time
        fast = winch > speed
        if (check.inside and not fast.any()) or rounds == RESERVE_ROUNDS:
            break
        missed = _worst(check_times, ~check.feasible, -check.margin, times, window)
        reserve += RESERVE_GROWTH * missed + np.where(missed > 0, RESERVE_PAD_RTOL * scale, 0.0)
        # ṡ² scales the winch speeds squared: ask for the share they went over, and a little more
        over = _worst(check_times, fast, (winch / speed) ** 2, times, window)
        winch_share /= np.maximum(over, 1.0) ** RESERVE_GROWTH
        report(0.25 + 0.75 * rounds / RESERVE_ROUNDS)
    report(1.0)
    with np.errstate(invalid="ignore"):
        top = np.where(feasible[:, 1] >= MAX_X * (1 - 1e-9), math.inf, feasible[:, 1])
    return Retimed(
        robot=robot.name, s=s, sd=sd, sdd=sdd, times=times, sd_max=np.sqrt(top),
        sd_max_winch=np.sqrt(rows.x_max_winch), sd_uniform=_uniform_speed(robot, timed, uniform, s),
        trajectory=sampled, path_duration=timed.duration, uniform_factor=uniform,
        cable_speed=None if math.isinf(speed) else speed, reserve_N=reserve, rounds=rounds,
        check_times=check_times, check_margin=check.margin,
        max_cable_speed=float(winch.max()))


def _worst(check_times: np.ndarray, failing: np.ndarray, amount: np.ndarray, times: np.ndarray,
           window: float) -> NDArray[np.float64]:
    """(N,) at each grid point, the largest ``amount`` of the ``failing`` check times that
    average the plan there (:func:`_sample`: the time t averages the plan over
    [t − window, t]), 0 where none does, so that the next round reserves it there."""
    worst = np.zeros(times.size)
    where = np.flatnonzero(failing)
    first = np.maximum(np.searchsorted(times, check_times[where] - window, side="right") - 1, 0)
    last = np.minimum(np.searchsorted(times, check_times[where], side="left"), times.size - 1)
    for lo, hi, value in zip(first, last, amount[where], strict=True):
        worst[lo:hi + 1] = np.maximum(worst[lo:hi + 1], value)
    return worst


def _check_times(duration: float) -> NDArray[np.float64]:
    """Every :data:`CHECK_STEP_S`, and the times ``simulate`` checks a path at
    (:func:`~cablesim.analysis.workspace.require_feasible_path`)."""
    fine = np.linspace(0.0, duration, max(2, int(round(duration / CHECK_STEP_S)) + 1))
    coarse = np.linspace(0.0, duration, max(2, int(round(duration / PATH_STEP_S)) + 1))
    return np.union1d(fine, coarse)


def _uniform_speed(robot: CableRobot, timed: Trajectory, factor: float, s: np.ndarray) -> NDArray[np.float64]:
    """ṡ (m/s of chord length) at the grid points s when the trajectory runs slowed ``factor``
    times: its own chord speed divided by the factor."""
    t = np.linspace(0.0, timed.duration, 4 * s.size)
    length = chord_lengths(robot, timed.evaluate(t)[0])
    rate = np.gradient(length, t) / factor if factor > 0 else np.full(t.size, math.inf)
    order = np.concatenate([[True], np.diff(length) > 0])  # where it holds still, s stands
    return np.interp(s, length[order], rate[order])


def _interpolated(rows: PathConstraints) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """TOPP-RA's interpolation scheme: the rows of point i on (s̈_i, ṡ_i²), and those of
    point i + 1 on the state the interval reaches there, (s̈_i, ṡ_i² + 2 Δs s̈_i). The
    collocation scheme (point i alone) lets the tensions at i + 1 leave the limits by a
    share of the jump of s̈ there, hundreds of N on CoGiRo's path; the last point repeats."""
    delta = np.diff(rows.s)[:, None]
    a_next = np.concatenate([rows.a[1:] + 2 * delta * rows.b[1:], rows.a[-1:]])
    b_next = np.concatenate([rows.b[1:], rows.b[-1:]])
    c_next = np.concatenate([rows.c[1:], rows.c[-1:]])
    return (np.concatenate([rows.a, a_next], axis=1), np.concatenate([rows.b, b_next], axis=1),
            np.concatenate([rows.c, c_next], axis=1))


def topp_ra(rows: PathConstraints, path: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """TOPP-RA (toppra's Seidel solver, interpolation scheme: :func:`_interpolated`) on the
    rows of a toppra ``path`` at their grid ``rows.s``, from rest to rest: ṡ (N,), s̈ (N − 1,
    constant on each interval), the time (s) each grid point is reached (N,) and the
    feasible sets of ṡ² (N, 2), whose top is the maximum-velocity curve. ValueError naming
    the grid point past which no timing exists."""
    import toppra  # loads where it is used: the other commands pay nothing for it
    from toppra.constraint import LinearConstraint

    s = rows.s
    count = s.size

    class Polytope(LinearConstraint):  # type: ignore[misc]
        """The rows a s̈ + b ṡ² + c ≤ 0 and ṡ² ≤ x_max, precomputed on the grid."""

        def __init__(self) -> None:
            super().__init__()
            self.identical = True

        def compute_constraint_params(self, _path: Any, gridpoints: np.ndarray, *args: Any) -> tuple:
            if not np.array_equal(gridpoints, s):
                raise RuntimeError("toppra asked for the constraints on another grid")
            a, b, c = _interpolated(rows)
            xbound = np.column_stack([np.zeros(count), np.minimum(rows.x_max_winch, TOPPRA_BOUND)])
            return a, b, c, np.eye(a.shape[1]), np.zeros(a.shape[1]), None, xbound

    instance = toppra.algorithm.TOPPRA([Polytope()], path, gridpoints=s, solver_wrapper="seidel")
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
            count: int) -> tuple[SampledTrajectory, float]:
    """The timed path at ``count`` equal times, its s(t) averaged over the last τ =
    :data:`SMOOTHING_STEPS` sample steps: where TOPP-RA's s̈ jumps (s(t) = s_i + ṡ_i t' +
    s̈_i t'²/2 on interval i), the average's ramps across τ, which the C² spline ``simulate``
    lays through the samples follows without ringing. The motion takes τ longer, from rest
    to rest (the average of a motion at rest before 0 and after its end), τ a little more
    than those steps so that the duration is a whole number of :data:`DURATION_STEP_S`. Returns the
    trajectory and τ (s)."""
    steps = count - 1
    shortest = times[-1] * steps / (steps - SMOOTHING_STEPS)  # T + τ with τ = SMOOTHING_STEPS (T + τ) / steps
    duration = math.ceil(shortest / DURATION_STEP_S * (1 - 1e-12)) * DURATION_STEP_S
    window = duration - times[-1]
    t = np.linspace(0.0, duration, count)
    delta = np.diff(times)
    pieces = s[:-1] * delta + sd[:-1] * delta**2 / 2 + sdd * delta**3 / 6  # ∫ s dt over each interval
    before = np.concatenate([[0.0], np.cumsum(pieces)])

    def integral(at: np.ndarray) -> np.ndarray:  # ∫_0^at s dt, s held at its ends outside [0, T]
        inside = np.clip(at, 0.0, times[-1])
        i = np.clip(np.searchsorted(times, inside, side="right") - 1, 0, s.size - 2)
        u = inside - times[i]
        return (before[i] + s[i] * u + sd[i] * u**2 / 2 + sdd[i] * u**3 / 6
                + s[0] * np.minimum(at, 0.0) + s[-1] * np.maximum(at - times[-1], 0.0))

    position = np.clip((integral(t) - integral(t - window)) / window, s[0], s[-1])
    position[0], position[-1] = s[0], s[-1]
    return SampledTrajectory(t, path(position)), window
