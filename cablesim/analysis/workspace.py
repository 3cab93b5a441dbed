"""Wrench-feasible workspace: where the cables can hold the platform, and with what margin.

A pose q is *wrench-feasible* when every wrench of the required set

    R(q) = { g(q) + w : wrench_min ≤ w ≤ wrench_max }

lies in the available wrench set of the cables

    Z(q) = { K(q) u : tension_lower ≤ u ≤ tension_max },

a zonotope (Minkowski sum of the segments [lower_j, upper_j]·k_j of the columns of K), with
``tension_lower`` the higher of each cable's limit and the robot's pretension floor: the
tensions the distribution may give.
g = [0, 0, m·g, 0, 0, 0] is the static wrench the cables must produce (K u = g in
``M q̈ + c + g = K u``, :mod:`cablesim.model.robot`), and the box [wrench_min, wrench_max] of the
robot file holds the extra wrenches the cables must *also* produce (an external wrench
f_ext acting on the platform asks the cables for w = −f_ext).

Coordinates and units of the margin
-----------------------------------
Wrenches are compared in Newton-Euler coordinates [f; m]: the force in the world frame
(N) and the moment about the centre of mass in the body frame (N·m). The generalised
structure matrix of :meth:`CableRobot.structure_matrix` has moment rows Pᵀ(a_i × Rᵀ e_i)
(``docs/model.md``); they are mapped back by P⁻ᵀ, so that the margin and the
wrench box keep their physical meaning at any orientation (at Θ = 0, P = I and both forms
agree). The *capacity margin* is the signed Euclidean distance, in this 6-vector, from the
required set to the border of Z: positive inside (the largest r such that every wrench
within r of R can still be produced), negative outside. The norm mixes N and N·m (1 N·m
weighs like 1 N, a characteristic length of 1 m); for a pure force disturbance it reads
in newtons, which is how the results are labelled (``margin_*_N``). Outside, the value is
minus the largest violation of a facet inequality: its sign is exact, its magnitude a
lower bound of the distance to Z.

Method: hyperplane shifting
---------------------------
Gouttefarde & Gosselin (2006), Bouchard, Gosselin & Moore (2010), "On the ability of a
cable-driven robot to generate a prescribed set of wrenches". Every facet of Z is parallel
to 5 linearly independent columns of K. For each of the C(n, 5) combinations of 5 columns
the normal c orthogonal to them is the generalised cross product (the cofactors of the
6 × 5 matrix, built here as wedge products shared between combinations, vectorised over
the batch). The two supporting hyperplanes of Z with normal c have offsets

    h⁺(c) = Σ_j max(c·k_j lower_j, c·k_j upper_j),  h⁻(c) = Σ_j min(…)

over the other columns, and the margin is the minimum over the combinations of
h⁺(c) − max_{r∈R} c·r and min_{r∈R} c·r − h⁻(c) (with |c| = 1; the box enters through its
support function, which is the worst of its 2⁶ vertices). Combinations whose columns are
linearly dependent give no facet and are skipped; they are never needed, since every facet
is spanned by some 5 independent columns. The result is exact up to rounding, needs no
optimisation, and costs C(n, 5) small products per pose: 6 for 6 cables, 56 for 8.

Grids
-----
:func:`wrench_feasible_workspace` evaluates a grid of positions at one orientation, with
one batched structure matrix. Default bounds (:func:`cablesim.model.geometry.default_bounds`):
the bounding box of
the base anchors in x and y; in z from the floor z = 0 (the world origin is on the floor,
as for the built-in robots) or the lowest base anchor if that is lower, up to the highest
base anchor. The grid points are the centres of R × R × R equal cells of that box, so the
feasible volume (number of feasible points × cell volume) is the midpoint rule and
converges as R grows. Arrays are indexed [ix, iy, iz].

The method's tensions
---------------------
Whether a wrench *can* be held does not depend on how the tensions are chosen; how high they
are, and whether an incomplete method (Pott's closed form, the puncture method) finds them,
does. With ``method`` (one of :data:`cablesim.tensions.distribute.METHODS`),
:func:`wrench_feasible_workspace` also distributes the static wrench at every grid point by
that method (the robot's limits and floor; the wrench box takes no part) and keeps the
largest tension (``tension_peak``, NaN where the method finds none) and where it finds them
(``method_feasible``, a subset of ``feasible`` up to the tolerances for every method, equal
to it for the complete ones).

This module computes; :mod:`cablesim.report.workspace` draws the slices and writes the
report folder.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import cache
from itertools import combinations
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from cablesim import checks, memory
from cablesim.model.geometry import Bounds, default_bounds
from cablesim.model.robot import CableRobot
from cablesim.model.trajectories import Trajectory
from cablesim.tensions.distribute import METHODS, distribute_tensions_batch

if TYPE_CHECKING:
    pass

__all__ = [
    "DEFAULT_RESOLUTION",
    "TrajectoryMargins",
    "WorkspaceResult",
    "capacity_margin",
    "capacity_margin_batch",
    "cell_volumes",
    "feasible_poses",
    "facet_normals",
    "grid_axes",
    "grid_poses",
    "static_tensions",
    "tension_peaks",
    "trajectory_margins",
    "usable_poses",
    "wrench_feasible_workspace",
    "wrench_polytope_facets",
    "zonotope_margin",
]

DEFAULT_RESOLUTION = 20
"""Grid points per axis of the 3-D grid unless told otherwise."""
CHUNK_POSES = 20_000
"""Poses evaluated at once: bounds the memory of the facet normals (~60 MB for 8 cables)."""
# The grid, its poses and margins, and the meshgrid's temporaries; a chunk's facet normals.
GRID_BYTES_PER_POINT = 14 * 8
CHUNK_BYTES_PER_POSE = 3_000
PATH_STEP_S = 0.01
"""Sampling step (s) of a trajectory checked by :func:`trajectory_margins`."""
DEGENERATE_RTOL = 1e-10
"""A combination of 5 columns spans no facet when |c| (the norm of their generalised
cross product) is below this times the product of their norms (Hadamard's bound)."""
_CHUNK = 1024  # poses per vectorised block: small enough to stay in cache
# A block's arrays hold about this many doubles per combination and pose beyond the n of
# the projections (normals, wedge products, supports, slacks); blocks are cut to
# BLOCK_BYTES, so that C(n, 5) combinations of many cables (42,504 for 24) fit.
_DOUBLES_PER_COMBINATION = 30
BLOCK_BYTES = 64 * 2**20
# The plan of combinations (Python tuples and sets while it is built, index arrays after).
PLAN_BYTES_PER_COMBINATION = 600


# ------------------------------------------------------------------ facet normals
@cache
def _wedge_table(k: int) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.float64]]:
    """How a k-vector of R⁶ wedged with a vector gives a (k+1)-vector.

    Components are indexed by sorted row subsets (itertools.combinations order):
    (w ∧ v)[S] = Σ_{r ∈ S} (−1)^(rows of S after r) w[S \\ r] v[r], the expansion of the
    minor det([A | v])[S] along its last column. Returns (index of S \\ r, r, sign), each of
    shape (C(6, k+1), k+1).
    """
    position = {s: i for i, s in enumerate(combinations(range(6), k))}
    larger = list(combinations(range(6), k + 1))
    index = np.empty((len(larger), k + 1), dtype=np.intp)
    rows = np.empty((len(larger), k + 1), dtype=np.intp)
    signs = np.empty((len(larger), k + 1))
    for a, subset in enumerate(larger):
        for j, r in enumerate(subset):
            index[a, j] = position[subset[:j] + subset[j + 1:]]
            rows[a, j] = r
            signs[a, j] = (-1.0) ** (k - j)
    return index, rows, signs


def combination_count(n: int) -> int:
    """C(n, 5): the facets hyperplane shifting visits for n cables."""
    return math.comb(n, 5)


def require_memory(n: int) -> None:
    """ValueError, with the estimate, if hyperplane shifting over n cables cannot fit in
    memory even one pose at a time (C(n, 5) combinations of 5 columns)."""
    count = combination_count(n)
    memory.require(count * (PLAN_BYTES_PER_COMBINATION + 8 * (n + _DOUBLES_PER_COMBINATION)),
                   f"the wrench-feasibility check of {n} cables ({count:,} combinations of 5 cables)",
                   "the workspace, feasibility and trajectory checks need fewer cables")


def _block_poses(n: int) -> int:
    """Poses per vectorised block for n cables: at most _CHUNK, within BLOCK_BYTES."""
    per_pose = 8 * combination_count(n) * (n + _DOUBLES_PER_COMBINATION)
    return max(1, min(_CHUNK, BLOCK_BYTES // per_pose))


@cache
def _column_plan(n: int) -> tuple[NDArray[np.intp], list[tuple[NDArray[np.intp], NDArray[np.intp]]],
                                  NDArray[np.intp], NDArray[np.bool_]]:
    """Which wedge products to build for all 5-column combinations of n columns.

    Level k holds the k-column prefixes of the combinations; each is a prefix of level
    k − 1 wedged with one more column, so shared prefixes are computed once. Returns
    (columns of level 1, [(parent index, new column) for levels 2..5], the combinations
    (C, 5), and their membership mask (C, n)).
    """
    combos = list(combinations(range(n), 5))
    levels = [sorted({c[:k] for c in combos}) for k in range(1, 6)]
    first = np.array([c[0] for c in levels[0]], dtype=np.intp)
    steps = []
    for k in range(1, 5):
        position = {c: i for i, c in enumerate(levels[k - 1])}
        parents = np.array([position[c[:-1]] for c in levels[k]], dtype=np.intp)
        columns = np.array([c[-1] for c in levels[k]], dtype=np.intp)
        steps.append((parents, columns))
    combo_array = np.array(levels[4], dtype=np.intp)
    members = np.zeros((len(combo_array), n), dtype=bool)
    members[np.arange(len(combo_array))[:, None], combo_array] = True
    return first, steps, combo_array, members


def facet_normals(K: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.bool_], NDArray[np.intp]]:
    """Unit normals orthogonal to every combination of 5 columns of K.

    Args:
        K: (N, 6, n) structure matrices, n ≥ 6 (any wrench coordinates).

    Returns:
        normals (N, C, 6) with C = C(n, 5), unit length (zero where degenerate);
        valid (N, C) bool, False where the 5 columns are linearly dependent
        (see :data:`DEGENERATE_RTOL`); combinations (C, 5), the column indices.
    """
    K = np.asarray(K, dtype=float)
    if K.ndim != 3 or K.shape[1] != 6 or K.shape[2] < 6:
        raise ValueError(f"K must have shape (N, 6, n) with n >= 6 cables, got shape {K.shape}")
    require_memory(K.shape[2])
    normals, valid = _normals(np.ascontiguousarray(K.transpose(2, 1, 0)))
    return normals.transpose(2, 0, 1), valid.T, _column_plan(K.shape[2])[2]


def _normals(columns: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """:func:`facet_normals` with the batch axis last: columns (n, 6, N) -> normals
    (C, 6, N), valid (C, N). Batch-last keeps every gather a copy of contiguous rows."""
    first, steps, combos, _ = _column_plan(columns.shape[0])
    wedge = columns[first]  # 1-vectors: the columns themselves, (m, 6, N)
    for k, (parents, new) in enumerate(steps, start=1):
        index, rows, signs = _wedge_table(k)
        previous, vector = wedge[parents], columns[new]
        wedge = np.zeros((len(parents), index.shape[0], columns.shape[2]))
        for j in range(k + 1):
            wedge += signs[:, j, None] * previous[:, index[:, j]] * vector[:, rows[:, j]]
    # The 5-vector's component over "all rows but i" is the minor M_i; c_i = (−1)^i M_i is
    # the cofactor vector, c·x = det([A | x]). combinations(range(6), 5) omits rows 5..0.
    normals = wedge[:, ::-1] * np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0])[:, None]
    length = np.sqrt(np.einsum("cib,cib->cb", normals, normals))
    column_norms = np.sqrt(np.einsum("jib,jib->jb", columns, columns))
    hadamard = np.prod(column_norms[combos], axis=1)
    valid = length > DEGENERATE_RTOL * hadamard
    normals /= np.where(valid, length, np.inf)[:, None, :]
    return normals, valid


# --------------------------------------------------------------------- the margin
def _support(projection: NDArray[np.float64], lower: NDArray[np.float64],
             upper: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """max and min over lower ≤ u ≤ upper of Σ_j p_j u_j for p = projection (C, n, N);
    upper may be inf. Returns two (C, N) arrays."""
    positive = np.maximum(projection, 0.0)
    negative = np.maximum(-projection, 0.0)
    infinite = np.isinf(upper)
    finite_upper = np.where(infinite, 0.0, upper)
    high = np.einsum("cjb,j->cb", positive, finite_upper) - np.einsum("cjb,j->cb", negative, lower)
    low = np.einsum("cjb,j->cb", positive, lower) - np.einsum("cjb,j->cb", negative, finite_upper)
    if infinite.any():
        high[np.any(positive[:, infinite] > 0, axis=1)] = np.inf
        low[np.any(negative[:, infinite] > 0, axis=1)] = -np.inf
    return high, low


def zonotope_margin(
    K: ArrayLike,
    wrench: ArrayLike,
    lower: ArrayLike,
    upper: ArrayLike,
    box_min: ArrayLike | None = None,
    box_max: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """Signed distance of the required set {wrench + w : box_min ≤ w ≤ box_max} from the
    border of {K u : lower ≤ u ≤ upper}, by hyperplane shifting (module docstring).

    Args:
        K: (N, 6, n) or (6, n) structure matrices.
        wrench: (N, 6) or (6,) wrenches the cables must produce.
        lower, upper: (n,) or scalar tension bounds (N); upper may be inf.
        box_min, box_max: (6,) extra wrenches (default none).

    Returns:
        (N,) margins (a 0-d array for a single K): > 0 inside, < 0 outside; +inf if Z is
        all of R⁶ (unbounded tensions that span it); −inf if K has rank < 5 (Z is flat).
    """
    K_arr = checks.finite_array("K", K)
    single = K_arr.ndim == 2
    if single:
        K_arr = K_arr[None]
    if K_arr.ndim != 3 or not 2 <= K_arr.shape[1] <= 6 or K_arr.shape[2] < K_arr.shape[1]:
        raise ValueError(f"K must have shape (N, k, n) with 2 ≤ k ≤ 6 rows and n >= k cables, got "
                         f"{np.shape(K)}")
    N, k, n = K_arr.shape
    w = checks.finite_array("wrench", wrench)
    w = np.broadcast_to(w, (N, k)) if w.shape == (k,) else w
    if w.shape != (N, k):
        raise ValueError(f"wrench must have shape ({N}, {k}) or ({k},), got {np.shape(wrench)}")
    lo, up = _bounds(lower, upper, n)
    bmin, bmax = _box(box_min, box_max, k)
    if k == 6:
        require_memory(n)
        _, _, _, members = _column_plan(n)
        step = _block_poses(n)
    else:  # a motion pattern of fewer DOF (cablesim.model.patterns): C(n, k − 1) small facets
        step = max(N, 1)
    margin = np.empty(N)
    for start in range(0, N, step):
        block = slice(start, start + step)
        columns = np.ascontiguousarray(K_arr[block].transpose(2, 1, 0))  # (n, k, b)
        normals, valid, high, low = (_facets(columns, lo, up, members) if k == 6
                                     else _pattern_facets(columns, lo, up))
        centre = np.einsum("cib,bi->cb", normals, w[block])
        box_high = np.einsum("cib,i->cb", np.maximum(normals, 0.0), bmax) - np.einsum(
            "cib,i->cb", np.maximum(-normals, 0.0), bmin)
        box_low = np.einsum("cib,i->cb", np.maximum(normals, 0.0), bmin) - np.einsum(
            "cib,i->cb", np.maximum(-normals, 0.0), bmax)
        slack = np.minimum(high - centre - box_high, centre + box_low - low)
        slack[~valid] = np.inf
        block_margin = slack.min(axis=0)
        block_margin[~valid.any(axis=0)] = -np.inf
        margin[block] = block_margin
    return margin[0] if single else margin


def _facets(columns: NDArray[np.float64], lower: NDArray[np.float64], upper: NDArray[np.float64],
            members: NDArray[np.bool_]) -> tuple[NDArray[np.float64], NDArray[np.bool_],
                                                 NDArray[np.float64], NDArray[np.float64]]:
    """The facets of the zonotope of ``columns`` (n, 6, b), batch last: normals (C, 6, b),
    valid (C, b), and the offsets h⁺, h⁻ (C, b) of the two supporting hyperplanes per normal."""
    normals, valid = _normals(columns)
    projection = np.einsum("cib,jib->cjb", normals, columns)
    projection[members] = 0.0  # exactly in the facet: their segments lie along it
    high, low = _support(projection, lower, upper)
    return normals, valid, high, low


def _pattern_facets(columns: NDArray[np.float64], lower: NDArray[np.float64], upper: NDArray[np.float64]
                    ) -> tuple[NDArray[np.float64], NDArray[np.bool_], NDArray[np.float64],
                               NDArray[np.float64]]:
    """:func:`_facets` for k < 6 rows (a motion pattern's wrenches): each combination of
    k − 1 columns gives the normal of cofactors c_j = (−1)^j det(A without row j), A the
    (k, k − 1) matrix of its columns, so that c·x = det([A | x]). Few columns, few
    combinations: the determinants directly, not the shared wedge products of 6 rows."""
    n, k, b = columns.shape
    combos = np.array(list(combinations(range(n), k - 1)), dtype=np.intp).reshape(-1, k - 1)
    chosen = columns[combos].transpose(0, 3, 2, 1)  # (C, b, k, k − 1): rows of wrench, columns of cable
    normals = np.stack([(-1.0) ** j * np.linalg.det(np.delete(chosen, j, axis=2)) for j in range(k)],
                       axis=1)  # (C, k, b)
    length = np.sqrt(np.einsum("cib,cib->cb", normals, normals))
    column_norms = np.sqrt(np.einsum("jib,jib->jb", columns, columns))
    valid = length > DEGENERATE_RTOL * np.prod(column_norms[combos], axis=1)
    normals /= np.where(valid, length, np.inf)[:, None, :]
    members = np.zeros((len(combos), n), dtype=bool)
    members[np.arange(len(combos))[:, None], combos] = True
    projection = np.einsum("cib,jib->cjb", normals, columns)
    projection[members] = 0.0  # exactly in the facet: their segments lie along it
    high, low = _support(projection, lower, upper)
    return normals, valid, high, low


def wrench_polytope_facets(K: ArrayLike, lower: ArrayLike, upper: ArrayLike
                           ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64],
                                      NDArray[np.bool_], NDArray[np.intp]]:
    """The available wrench set {K u : lower ≤ u ≤ upper} as linear inequalities, by
    hyperplane shifting (module docstring): a wrench w is in it iff

        low[c] ≤ normals[c] · w ≤ high[c]   for every valid combination c.

    Args:
        K: (N, 6, n) structure matrices, n ≥ 6.
        lower, upper: (n,) or scalar tension bounds (N); upper may be inf (high is then inf).

    Returns:
        normals (N, C, 6), unit; low, high (N, C); valid (N, C), False where the 5 columns
        of the combination are linearly dependent (no facet: ignore the row); combinations
        (C, 5), the cables each normal is orthogonal to. C = C(n, 5). For n = 6 each normal
        is the row of K⁻¹ of the one cable its combination leaves out, scaled to unit length:
        the inequalities are that cable's tension bounds.
    """
    K_arr = checks.finite_array("K", K)
    if K_arr.ndim != 3 or K_arr.shape[1] != 6 or K_arr.shape[2] < 6:
        raise ValueError(f"K must have shape (N, 6, n) with n >= 6 cables, got {np.shape(K)}")
    N, _, n = K_arr.shape
    lo, up = _bounds(lower, upper, n)
    require_memory(n)
    _, _, combos, members = _column_plan(n)
    count = combination_count(n)
    normals, high, low = np.empty((N, count, 6)), np.empty((N, count)), np.empty((N, count))
    valid = np.empty((N, count), dtype=bool)
    step = _block_poses(n)
    for start in range(0, N, step):
        block = slice(start, start + step)
        columns = np.ascontiguousarray(K_arr[block].transpose(2, 1, 0))
        c, v, h, g = _facets(columns, lo, up, members)
        normals[block], valid[block], high[block], low[block] = c.transpose(2, 0, 1), v.T, h.T, g.T
    return normals, low, high, valid, combos


def _bounds(lower: ArrayLike, upper: ArrayLike, n: int) -> tuple[np.ndarray, np.ndarray]:
    lo = np.broadcast_to(np.asarray(lower, dtype=float), (n,)).copy()
    up = np.broadcast_to(np.asarray(upper, dtype=float), (n,)).copy()
    if not np.all(np.isfinite(lo)) or np.any(np.isnan(up)):
        raise ValueError("tension lower bounds must be finite and upper bounds not NaN")
    if np.any(lo > up):
        cable = int(np.argmax(lo > up))
        raise ValueError(f"lower must not exceed upper: cable {cable} has {lo[cable]} > {up[cable]}")
    return lo, up


def _box(box_min: ArrayLike | None, box_max: ArrayLike | None, k: int = 6) -> tuple[np.ndarray, np.ndarray]:
    bmin = np.zeros(k) if box_min is None else checks.finite_array("wrench_min", box_min)
    bmax = np.zeros(k) if box_max is None else checks.finite_array("wrench_max", box_max)
    if bmin.shape != (k,) or bmax.shape != (k,):
        raise ValueError(f"wrench_min and wrench_max must have shape ({k},), one per wrench component, got "
                         f"{bmin.shape}, {bmax.shape}")
    if np.any(bmin > bmax):
        raise ValueError(f"wrench_min {bmin.tolist()} must not exceed wrench_max {bmax.tolist()}")
    return bmin, bmax


def capacity_margin_batch(
    robot: CableRobot,
    q: ArrayLike,
    wrench_min: ArrayLike | None = None,
    wrench_max: ArrayLike | None = None,
    wrench: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """Capacity margins (N) at the poses q (N, k): (N,), k the robot's DOF (6 for 3R3T).

    ``wrench`` (N, k) or (k,) is the wrench the cables must produce in Newton-Euler
    coordinates, by default the static one, g(q) (the platform's weight). Poses where a
    cable has zero length get −inf.
    """
    k = robot.dof
    poses = checks.vector_or_batch("q", q, k, f"one {robot.pattern.describe_pose()} pose per row")
    poses = poses.reshape(-1, k)
    required = robot.newton_euler_wrench(poses) if wrench is None else np.broadcast_to(
        checks.finite_array("wrench", wrench), poses.shape)
    margin = np.full(len(poses), -np.inf)
    usable = usable_poses(robot, poses)  # a pose where a cable is undefined: −inf, not an error
    if usable.any():
        K = robot.newton_euler_structure_matrix(poses[usable])
        margin[usable] = zonotope_margin(K, required[usable], robot.tension_lower, robot.tension_max,
                                         wrench_min, wrench_max)
    return margin


def usable_poses(robot: CableRobot, poses: np.ndarray) -> NDArray[np.bool_]:
    """(N,) at which poses (N, 6) every cable's geometry is defined and no cable has zero
    length: where a workspace condition can be evaluated (elsewhere it does not hold)."""
    usable = robot.geometry_defined(poses)
    usable[usable] = np.all(robot.cable_lengths(poses[usable]) > 1e-9, axis=-1)
    return usable


def tension_peaks(robot: CableRobot, q: ArrayLike, method: str) -> NDArray[np.float64]:
    """The largest tension (N) that ``method`` gives for the static wrench at the poses q
    (N, 6), within the robot's limits and above its floor: (N,), NaN where it finds no
    feasible tensions (or a cable has zero length)."""
    tensions = static_tensions(robot, q, method)
    peak = np.full(len(tensions), np.nan)
    found = ~np.isnan(tensions[:, 0])
    peak[found] = tensions[found].max(axis=1)
    return peak


def static_tensions(robot: CableRobot, q: ArrayLike, method: str) -> NDArray[np.float64]:
    """The tensions (N) that ``method`` gives for the static wrench (the weight) at the poses
    q (N, 6), within the robot's limits and above its floor: (N, n), rows of NaN where it
    finds no feasible tensions (or a cable has zero length, or its geometry is undefined)."""
    poses = checks.vector_or_batch("q", q, robot.dof, "one pose per row").reshape(-1, robot.dof)
    tensions = np.full((len(poses), robot.n_cables), np.nan)
    usable = usable_poses(robot, poses)
    if usable.any():
        result = distribute_tensions_batch(
            robot.structure_matrix(poses[usable]), robot.gravity_vector(poses[usable]),
            robot.tension_min, robot.tension_max, method=method,
            floor=robot.tension_floor if robot.tension_floor.any() else None)
        tensions[np.flatnonzero(usable)[result.feasible]] = result.tensions[result.feasible]
    return tensions


def capacity_margin(
    robot: CableRobot,
    q: ArrayLike,
    wrench_min: ArrayLike | None = None,
    wrench_max: ArrayLike | None = None,
) -> float:
    """Capacity margin (N) of one pose q (k,) for the static wrench plus the box."""
    pose = checks.vector_or_batch("q", q, robot.dof, "one pose")
    if pose.ndim != 1:
        raise ValueError(f"q must be one pose of shape ({robot.dof},), got {pose.shape}; "
                         "use capacity_margin_batch for many")
    return float(capacity_margin_batch(robot, pose[None], wrench_min, wrench_max)[0])


def feasible_poses(robot: CableRobot, count: int, rng: np.random.Generator, tilt: float = 0.35,
                   max_candidates: int = 2_000_000) -> np.ndarray:
    """``count`` random poses (count, k) of the wrench-feasible workspace (capacity margin
    ≥ 0 for the static wrench): positions uniform in the bounding box of the feasible
    positions at Θ = 0 (found on ``default_bounds``), each angle uniform in ±tilt (rad),
    kept where feasible; a motion pattern's robot draws its own coordinates (the others
    are 0). ValueError if ``max_candidates`` draws do not yield ``count``."""
    box = np.array(default_bounds(robot))
    shape = robot.pattern

    def margins(poses: np.ndarray) -> np.ndarray:  # of 6-DOF poses, at the pattern's coordinates
        return capacity_margin_batch(robot, shape.restrict_pose(poses) if not shape.spatial else poses)

    level = np.column_stack([rng.uniform(box[:, 0], box[:, 1], (5_000, 3)), np.zeros((5_000, 3))])
    inside = level[margins(level) >= 0, :3]
    if inside.size == 0:
        raise ValueError(f"robot {robot.name!r} holds its platform at no position of its workspace box "
                         "at Θ = 0")
    low, high = inside.min(axis=0), inside.max(axis=0)
    found: list[np.ndarray] = []
    drawn, have = 0, 0
    while have < count:
        if drawn >= max_candidates:
            raise ValueError(f"only {have} of {drawn} random poses of robot {robot.name!r} with angles "
                             f"within ±{tilt} rad are wrench-feasible; {count} were asked for")
        # Sized from the yield so far, so that a robot feasible almost everywhere pays little.
        expected = (have + 1) / (drawn + 1) if drawn else 0.05
        batch = int(min(max(1.5 * (count - have) / expected, 200), max_candidates - drawn))
        candidates = np.column_stack([rng.uniform(low, high, (batch, 3)),
                                      rng.uniform(-tilt, tilt, (batch, 3))])
        keep = candidates[margins(candidates) >= 0]
        found.append(keep)
        drawn, have = drawn + batch, have + len(keep)
    poses = np.concatenate(found)[:count]
    return poses if shape.spatial else shape.restrict_pose(poses)


def grid_axes(bounds: Bounds, resolution: int | Sequence[int] = DEFAULT_RESOLUTION
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cell centres of ``resolution`` equal cells per axis of the box ``bounds``."""
    counts = [resolution] * 3 if isinstance(resolution, int) else list(resolution)
    if len(counts) != 3 or any(int(r) != r or r < 1 for r in counts):
        raise ValueError(f"resolution must be a positive integer or three of them, got {resolution}")
    axes = []
    for (start, stop), count in zip(bounds, counts, strict=True):
        if not (math.isfinite(start) and math.isfinite(stop) and stop > start):
            raise ValueError(f"bounds must be finite intervals (low < high), got {bounds}")
        step = (stop - start) / count
        axes.append(start + step * (np.arange(count) + 0.5))
    return axes[0], axes[1], axes[2]


def _cell_widths(axis: np.ndarray) -> np.ndarray:
    """Width of the cell of each point: between the midpoints to its neighbours (the ends
    mirror their neighbour); a single point has width 0 (a slice has no volume)."""
    if axis.size < 2:
        return np.zeros(axis.size)
    edges = np.concatenate([[1.5 * axis[0] - 0.5 * axis[1]], 0.5 * (axis[1:] + axis[:-1]),
                            [1.5 * axis[-1] - 0.5 * axis[-2]]])
    return np.diff(edges)


def _axis(name: str, value: ArrayLike) -> np.ndarray:
    axis = np.atleast_1d(checks.finite_array(name, value))
    if axis.ndim != 1 or axis.size == 0 or np.any(np.diff(axis) <= 0):
        raise ValueError(f"{name} must be a non-empty increasing 1-D array of positions (m)")
    return axis


def cell_volumes(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
    """(Nx, Ny, Nz) m³: the volume each point of the grid x × y × z stands for."""
    wx, wy, wz = (_cell_widths(a) for a in (x, y, z))
    return wx[:, None, None] * wy[None, :, None] * wz[None, None, :]


def grid_poses(robot: CableRobot, x: ArrayLike | None, y: ArrayLike | None, z: ArrayLike | None,
               orientation: ArrayLike, resolution: int, bounds: Bounds | None
               ) -> tuple[list[np.ndarray], np.ndarray, np.ndarray]:
    """The grid of a workspace: its axes (an axis left None is ``resolution`` cell centres of
    ``bounds``, default :func:`default_bounds`), the orientation θ (3,) checked (rad), and the
    poses (Nx·Ny·Nz, k) in [ix, iy, iz] order, in the robot's coordinates (k = 6 for 3R3T).
    A planar robot (2T, 1R2T) takes the slice y = 0, its plane, unless y is given (it must
    then be [0]); the angles a pattern does not have must be 0. ValueError, with the
    estimate, if the grid would not fit in memory."""
    theta = checks.finite_array("orientation", orientation)
    if theta.shape != (3,):
        raise ValueError(f"orientation must be [θ1, θ2, θ3] (rad), shape (3,), got {theta.shape}")
    default = list(grid_axes(bounds or default_bounds(robot), resolution))
    shape = robot.pattern
    if 1 not in shape.pose_axes:  # planar: the x-z plane
        default[1] = np.zeros(1)
    axes = [default[i] if value is None else _axis(name, value)
            for i, (name, value) in enumerate((("x", x), ("y", y), ("z", z)))]
    for axis in range(6):
        values = axes[axis] if axis < 3 else theta[axis - 3:axis - 2]
        if axis not in shape.pose_axes and np.any(values != 0):
            name = ("x", "y", "z", "orientation[0] (θ1)", "orientation[1] (θ2)", "orientation[2] (θ3)")[axis]
            raise ValueError(f"{name} must be 0 for a {shape.name} robot ({shape.summary}), got "
                             f"{checks.short(values.tolist())}")
    points = math.prod(a.size for a in axes)
    memory.require(GRID_BYTES_PER_POINT * points + CHUNK_POSES * CHUNK_BYTES_PER_POSE,
                   f"a workspace grid of {' × '.join(str(a.size) for a in axes)} = {points:,} points",
                   "use a coarser resolution")
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    poses = np.concatenate([grid, np.broadcast_to(theta, (len(grid), 3))], axis=1)
    return axes, theta, shape.restrict_pose(poses) if not shape.spatial else poses


@dataclass(frozen=True, eq=False)
class WorkspaceResult:
    """The capacity margin on a grid of positions at one orientation; arrays [ix, iy, iz]."""

    robot: str
    x: np.ndarray  # (Nx,) m
    y: np.ndarray  # (Ny,) m
    z: np.ndarray  # (Nz,) m
    orientation: np.ndarray  # (3,) θ1, θ2, θ3 (rad)
    margin: np.ndarray  # (Nx, Ny, Nz) N; see the module docstring for its units
    wrench_min: np.ndarray  # (6,)
    wrench_max: np.ndarray  # (6,)
    method: str | None = None  # the distribution method of tension_peak, if asked for
    tension_peak: np.ndarray | None = None  # (Nx, Ny, Nz) N: its largest tension, NaN where it fails
    motion: str = "3R3T"  # the robot's motion pattern (cablesim.model.patterns)

    @property
    def method_feasible(self) -> np.ndarray | None:
        """(Nx, Ny, Nz) bool: the method found tensions for the static wrench (None: no method)."""
        return None if self.tension_peak is None else np.isfinite(self.tension_peak)

    @property
    def feasible(self) -> np.ndarray:
        """(Nx, Ny, Nz) bool: the required wrenches can all be produced (margin ≥ 0)."""
        return self.margin >= 0.0

    @property
    def cell_volumes(self) -> np.ndarray:
        """(Nx, Ny, Nz) m³: the volume each grid point stands for."""
        return cell_volumes(self.x, self.y, self.z)

    def feasible_area(self) -> float:
        """m²: the feasible area of a slice (one axis of a single point, as a planar robot's
        x-z plane), each point standing for its cell in the other two axes."""
        axes = (self.x, self.y, self.z)
        flat = [i for i, a in enumerate(axes) if a.size == 1]
        if len(flat) != 1:
            raise ValueError(f"feasible_area needs a slice (one axis of a single point), got a grid of "
                             f"{' × '.join(str(a.size) for a in axes)}")
        first, second = (_cell_widths(axes[i]) for i in range(3) if i != flat[0])
        return float((first[:, None] * second[None, :])[np.squeeze(self.feasible, axis=flat[0])].sum())

    def positions(self) -> np.ndarray:
        """(Nx, Ny, Nz, 3) the grid positions."""
        return np.stack(np.meshgrid(self.x, self.y, self.z, indexing="ij"), axis=-1)

    def summary(self) -> dict[str, Any]:
        """grid_points, feasible_fraction, feasible_volume_m3 and the margin's min, median
        and max over the feasible points (None when no point is feasible or the value is
        infinite, so that the dict stays valid JSON)."""
        feasible = self.feasible
        inside = self.margin[feasible]
        stats: dict[str, float | None] = {"margin_min_N": None, "margin_median_N": None,
                                          "margin_max_N": None}
        if inside.size:
            for key, value in zip(stats, (inside.min(), np.median(inside), inside.max()),
                                  strict=True):
                stats[key] = float(value) if math.isfinite(value) else None
        summary: dict[str, Any] = {
            "grid_points": int(self.margin.size),
            "feasible_fraction": float(feasible.mean()),
            "feasible_volume_m3": float(self.cell_volumes[feasible].sum()),
            **stats,
        }
        if self.tension_peak is not None:
            found = self.tension_peak[np.isfinite(self.tension_peak)]
            summary.update(method=self.method,
                           method_feasible_fraction=float(np.isfinite(self.tension_peak).mean()),
                           tension_peak_min_N=float(found.min()) if found.size else None,
                           tension_peak_median_N=float(np.median(found)) if found.size else None,
                           tension_peak_max_N=float(found.max()) if found.size else None)
        return summary


def wrench_feasible_workspace(
    robot: CableRobot,
    x: ArrayLike | None = None,
    y: ArrayLike | None = None,
    z: ArrayLike | None = None,
    orientation: ArrayLike = (0.0, 0.0, 0.0),
    wrench_min: ArrayLike | None = None,
    wrench_max: ArrayLike | None = None,
    resolution: int = DEFAULT_RESOLUTION,
    bounds: Bounds | None = None,
    progress: Callable[[float], None] | None = None,
    method: str | None = None,
) -> WorkspaceResult:
    """Capacity margin on the grid x × y × z (m) at a fixed orientation [θ1, θ2, θ3] (rad).

    An axis left None is ``resolution`` cell centres of ``bounds`` (default:
    :func:`default_bounds`). The wrench box defaults to none (static gravity only); pass
    ``config.wrench_min, config.wrench_max`` for the robot file's. With ``method``, also the
    largest tension that distribution method gives for the static wrench at each point
    (:func:`tension_peaks`; module docstring). The grid is evaluated in chunks of
    :data:`CHUNK_POSES` poses, each reported to ``progress`` (fraction done).
    """
    axes, theta, poses = grid_poses(robot, x, y, z, orientation, resolution, bounds)
    bmin, bmax = _box(wrench_min, wrench_max, robot.dof)
    if method is not None:
        _check_method(method, robot.n_cables, robot.dof)
    margin = np.empty(len(poses))
    peak = None if method is None else np.empty(len(poses))
    for start in range(0, len(poses), CHUNK_POSES):
        stop = min(start + CHUNK_POSES, len(poses))
        margin[start:stop] = capacity_margin_batch(robot, poses[start:stop], bmin, bmax)
        if peak is not None and method is not None:
            peak[start:stop] = tension_peaks(robot, poses[start:stop], method)
        if progress is not None:
            progress(stop / len(poses))
    shape = tuple(a.size for a in axes)
    return WorkspaceResult(robot.name, axes[0], axes[1], axes[2], theta, margin.reshape(shape),
                           bmin, bmax, method, None if peak is None else peak.reshape(shape),
                           robot.pattern.name)


def _check_method(method: str, n: int, dof: int = 6) -> None:
    if not isinstance(method, str) or method not in METHODS:
        raise ValueError(f"method must be one of {', '.join(METHODS)}, got {checks.short(method)}")
    if method == "exact" and n != dof:
        raise ValueError(f'method "exact" needs exactly {dof} cables, this robot has {n}')


# --------------------------------------------------------------------- trajectories
@dataclass(frozen=True, eq=False)
class TrajectoryMargins:
    """The capacity margin at every sampled pose of a trajectory."""

    times: np.ndarray  # (N,) s
    q: np.ndarray  # (N, 6) desired poses
    margin: np.ndarray  # (N,) N

    @property
    def feasible(self) -> np.ndarray:
        return self.margin >= 0.0

    @property
    def inside(self) -> bool:
        """Every sampled pose is wrench-feasible."""
        return bool(np.all(self.feasible))

    @property
    def margin_min_N(self) -> float:
        return float(self.margin.min())

    @property
    def worst_time(self) -> float:
        """When the margin is smallest (s)."""
        return float(self.times[int(np.argmin(self.margin))])


def trajectory_margins(
    robot: CableRobot,
    trajectory: Trajectory,
    times: ArrayLike | None = None,
    wrench_min: ArrayLike | None = None,
    wrench_max: ArrayLike | None = None,
    dynamic: bool = False,
) -> TrajectoryMargins:
    """Check every pose of a trajectory, at its own orientation ("mark the path").

    ``times`` default: every :data:`PATH_STEP_S` over the trajectory's duration. With
    ``dynamic`` the cables must produce M q̈ + c + g of the true platform along the motion
    instead of the static g (the box is added either way).
    """
    if times is None:
        count = max(2, int(round(trajectory.duration / PATH_STEP_S)) + 1)
        times = np.linspace(0.0, trajectory.duration, count)
    t = np.atleast_1d(checks.finite_array("times", times))
    q, qd, qdd = trajectory.evaluate(t)
    wrench = robot.newton_euler_wrench(q, qd, qdd) if dynamic else None  # in K_NE's coordinates
    margin = capacity_margin_batch(robot, q, wrench_min, wrench_max, wrench=wrench)
    return TrajectoryMargins(t, q, margin)


def require_feasible_path(robot: CableRobot, trajectory: Trajectory, duration: float | None = None) -> None:
    """ValueError unless the tensions for the desired motion itself (the true platform's
    M q̈ + c + g along the path, accelerations included) stay within the tension limits,
    sampled every :data:`PATH_STEP_S` up to ``duration``: no controller can follow a path
    the cables cannot hold. The message names the first time and the cable that fails."""
    end = trajectory.duration if duration is None else min(duration, trajectory.duration)
    times = np.linspace(0.0, end, max(2, int(round(end / PATH_STEP_S)) + 1))
    check = trajectory_margins(robot, trajectory, times=times, dynamic=True)
    if check.inside:
        return
    k = int(np.argmax(~check.feasible))
    q, qd, qdd = trajectory.evaluate(check.times[k])
    wrench = robot.newton_euler_wrench(q, qd, qdd)
    from cablesim.tensions.distribute import distribute_tensions  # the nearest admissible tensions

    nearest = distribute_tensions(robot.newton_euler_structure_matrix(q), wrench, robot.tension_min,
                                  robot.tension_max, method="qp")
    unconstrained = np.linalg.lstsq(robot.newton_euler_structure_matrix(q), wrench, rcond=None)[0]
    violation = np.maximum(robot.tension_min - unconstrained, unconstrained - robot.tension_max)
    cable = int(np.argmax(violation))
    bound = "below its minimum" if unconstrained[cable] < robot.tension_min[cable] else "above its maximum"
    raise ValueError(
        f"the desired motion leaves the dynamic wrench-feasible workspace at t = {check.times[k]:.3f} s "
        f"(q = {np.round(q, 4).tolist()}): cable {cable + 1} would need {unconstrained[cable]:.4g} N, "
        f"{bound} ({robot.tension_min[cable]:g}..{robot.tension_max[cable]:g} N); the nearest "
        f"admissible tensions miss the wrench by {nearest.wrench_residual:.3g}. Change the "
        "path or the limits, or run it anyway with --force"
    )


