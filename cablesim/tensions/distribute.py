"""Tension distribution: cable tensions that produce a requested platform wrench.

A robot with ``n >= 6`` cables has a structure (wrench) matrix ``K`` of shape ``(6, n)``:
column ``i`` is the wrench that a unit tension in cable ``i`` exerts on the platform. A robot
of another motion pattern (:mod:`cablesim.model.patterns`) has k < 6 degrees of freedom and
K of shape ``(k, n)``, n ≥ k: everything below holds with k in place of 6 (``"exact"`` needs
n = k, the closed form solves k x k systems, the barycentre's polytope has r = n − k
dimensions).
Tensions ``u`` of shape ``(n,)`` must satisfy ``K @ u = w`` for the requested wrench ``w``
and stay within ``lower <= u <= upper`` (cables cannot push, and break or slip when pulled
too hard). For ``n > 6`` there are infinitely many solutions; ``"closed-form"`` and
``"qp"`` aim at the *middle of the bounds* ``u_m = (lower + upper) / 2``, the choice with the
most margin (a cable whose upper limit is unbounded, inf, has no middle: it aims at its lower
bound, so that an "unbounded" rating never sets the tensions), ``"min-2-norm"`` at the
smallest (weighted) tensions, the choice that spares the winches when the limits are far
above the load, ``"puncture"`` between the two, and ``"barycentre"`` at the centre of all
admissible tensions.

A pretension ``floor`` (N, one number or one per cable; none by default) raises every method's
lower bound to ``max(lower, floor)``: slack cables lose stiffness long before they reach 0 N.

Methods
-------
``"exact"`` (``n = 6`` only)
    ``u = K^-1 w``, the unique solution, by LU with partial pivoting compiled with numba
    (:mod:`cablesim.tensions.exact`).
``"closed-form"``
    The *improved* closed-form method of Pott [1]_ (not his first, plain closed form, which
    stops at the first violation): ``u = u_m + K_r^+ (w - K u_m)``; while a
    tension is out of bounds and more than 6 cables are free, the cable with the largest
    violation is fixed at the bound it violates, its force moves to the wrench side, its
    column is removed and the solve is repeated. At most ``n - 5`` solves of a 6 x 6 system
    ``K_r K_r^T``: fast and of fixed worst-case cost, made for control loops.

    Guarantees: if the middle solution ``u_m + K^+ (w - K u_m)`` is inside the bounds it is
    returned, and it is then the same answer as ``"qp"``. The method is *not complete*:
    cables once fixed are never released, so near the border of the feasible set it may
    report infeasible where a solution exists (use ``"qp"`` to decide feasibility). The
    tensions vary continuously with ``K`` and ``w``, except where two cables that both
    violate their bounds swap places as the largest violation.
``"qp"``
    The exact optimum of ``min ||u - u_m||^2  s.t.  K u = w,  lower <= u <= upper``, solved by
    the dual active-set solver DAQP [2]_. The problem is strictly convex, so the answer is
    unique and continuous (piecewise affine) in ``w``; it is complete: it reports feasible
    exactly when admissible tensions exist (up to the tolerances below).
``"min-2-norm"``
    The exact optimum of ``min u^T W u  s.t.  K u = w,  lower <= u <= upper`` with ``W`` the
    diagonal of the positive ``weights`` (all 1 if not given), by DAQP: the smallest
    tensions, so those set by the load and the floor rather than by the winches' rating.
    Guarantees, completeness and continuity as ``"qp"`` (the same solver with another
    target and Hessian); the C loop runs it with ``W = I``, and ``cs_distribute`` with the
    caller's weights.
``"min-1-norm"``
    The least total tension: the linear program ``min sum(u)  s.t.  K u = w,  lower <= u <=
    upper`` (the 1-norm, cables pulling: ``lower >= 0``), by HiGHS (``scipy.optimize.linprog``)
    here and by a bounded-variable simplex method in the C loop. A linear program's optimum
    need not be unique: a whole face of the feasible set is optimal where the total is set by
    the wrench (cables that all pull up alike, a symmetric robot). A *second stage* makes it
    unique: of the optimal tensions, those of least 2-norm, by DAQP on the *optimal face*
    that complementary slackness names from the program's multipliers (a cable whose reduced
    cost is not zero, beyond ``REDUCED_COST_RTOL``, held at the bound its sign names).

    Guarantees: complete, as ``"qp"`` (feasible exactly when admissible tensions exist); the
    total is the least (to HiGHS's tolerances, 1e-10); the answer is unique, the same from
    HiGHS and from the C loop's simplex method whichever optimal vertex each finds. It is
    *not continuous*: typically ``n - 6`` cables sit at a bound, and along a path the optimum
    jumps from one vertex (or face) to another where the optimal face changes; the second
    stage picks one point of each face and does not smooth the jumps. Where the second stage
    fails (rounding in a degenerate program, not seen in tests) the tensions are the
    program's optimum as its solver found it: least still, no longer unique. The program's
    limits have no tolerance; where it is infeasible but tensions within ``bound_tolerance``
    of the limits exist (as DAQP decides for ``"qp"``), the answer is the least 2-norm of
    those, feasible: a set thinner than the tolerance has no optimum worth telling apart.
    Infeasible requests get the nearest admissible tensions, ``feasible=False`` (below).
``"min-inf-norm"``
    The least largest tension ``t*``: ``min s  s.t.  K u = w,  lower <= u <= upper,  u <= s``
    (cables pulling), by HiGHS here and the same simplex method in the C loop, made unique by
    the same second stage: of the tensions whose largest is ``t*``, those of least 2-norm
    (the cables whose ceiling's multiplier is not zero held at one common tension ``t*``, the
    others at most ``t*``: exact equalities, no slab of tolerance). The most even tensions at
    the top. Guarantees and failures as ``"min-1-norm"``: complete, ``t*`` the least, the
    answer unique; not continuous either, as the set of cables at the top changes.
``"puncture"``
    The puncture method of Müller, Reichert and Bruckmann [3]_ (CASPR's ``id_cf_pm``, there on
    Pott's plain closed form), here on the improved closed form: the minimum-norm tensions
    ``u_p = K^+ w`` (one 6 x 6 solve) if they are within the bounds; otherwise the closed
    form's ``u_cf``, and if that is infeasible the request is reported infeasible (with the
    closed form's answer clipped, as ``"closed-form"``); else the point where the segment
    from ``u_p`` to ``u_cf`` first enters the bounds, ``u_p + s (u_cf - u_p)`` with the
    smallest ``s`` in [0, 1] that puts every cable within its lower *and* upper bound (every
    point of the segment meets the wrench, both ends do). CASPR looks at the lower bounds
    only, and can return tensions above an upper one.

    Guarantees: when it reports feasible the tensions meet the wrench and lie within both
    bounds of every cable (a point of a segment whose ends meet the wrench). It reports
    feasible where ``u_p`` is admissible or the closed form succeeds, so it is not complete
    either: where ``u_p`` is not admissible and the closed form fails it reports infeasible
    though admissible tensions may exist (use ``"qp"`` to decide). It is not optimal in any
    norm: its 2-norm lies between that of ``u_p`` (the least) and the closed form's
    (``u_cf - u_p`` lies in the null space of ``K``, orthogonal to ``u_p``, so the norm grows
    with ``s``). Cost: the closed form's plus one 6 x 6 solve. Continuity: ``s`` is the
    largest of the cables' entry points, each continuous, and falls to 0 as ``u_p`` enters
    the bounds, so the tensions vary continuously where the closed form's do, *except* where
    ``u_p`` crosses a bound at which the closed form holds that same cable: that cable then
    enters the bounds only at ``s = 1``, and the answer jumps from a point inside the segment
    (``u_p`` itself if it was admissible) to ``u_cf``.
``"barycentre"``
    The volume centroid of the polytope of admissible tensions ``{u : K u = w, lower <= u
    <= upper}`` (Mikelsons et al. [4]_; for ``n = 8`` the polygon of Gouttefarde et al.
    [5]_), computed in the coordinates ``λ`` of an orthonormal basis ``N`` of the null space
    of ``K`` (``u = u_p + N λ``, ``u_p`` and ``N`` from a QR factorisation of ``K^T``), in
    ``r = n - 6`` dimensions: for ``r = 0`` ``u_p``, for ``r = 1`` the middle of an interval,
    for ``r = 2`` the area centroid of a polygon (a box around it clipped by the ``2 n``
    half-planes of the bounds, then a fan of triangles), and for ``r >= 3`` (Python only) by
    qhull: the vertices by ``scipy.spatial.HalfspaceIntersection`` about the Chebyshev
    centre (a linear program), their convex hull (``scipy.spatial.ConvexHull``, facets
    triangulated), and the cones from the centre over its facets, their centroids weighted
    by their volumes. The polytope is taken with its bounds widened by
    ``bound_tolerance`` (the tensions are then clipped into the bounds, as every method's),
    so that a request admissible within the tolerance has a polytope of nonzero volume. The
    centroid is affine-invariant: the answer does not depend on the basis ``N``.

    Guarantees: complete, as ``"qp"``: feasible exactly when admissible tensions exist (up to
    the tolerances), with the nearest admissible wrench as fallback otherwise; unique; the
    centre of mass of the admissible tensions, so away from every bound the polytope has
    room to leave, but the optimum of no cost (not the most margin: that is the Chebyshev
    centre's, and not ``"qp"``'s middle of the bounds); continuous in ``K``
    and ``w`` as long as the polytope keeps a nonzero volume, which the widened one always
    has (where it is too thin for the arithmetic, the answer is the mean of its vertices,
    still admissible; for ``r >= 3`` the Chebyshev centre where qhull cannot resolve it).
    ``upper`` must be finite (the polytope must be bounded). The C loop runs it for ``n <=
    8`` (``r <= 2``, every built-in robot of 8 cables) and refuses more cables by name,
    pointing at ``"qp"``; in Python ``r >= 3`` costs a linear program and two qhull calls,
    which grow quickly with ``r`` (the polytope's vertices and facets multiply).

Exact, feasible, singular
-------------------------
One meaning each, on every path that distributes tensions: :func:`distribute_tensions` and
:func:`distribute_tensions_batch` here, the C loop's ``cs_distribute``
(``cablesim/native/csrc/tensions.c``, which the controllers and the simulator run) and
:meth:`cablesim.model.robot.CableRobot.inverse_dynamics`.

*exact*
    Returns ``K^-1 w`` as it is: any sign, and beyond the bounds if that is what the
    wrench takes. Six cables have no other tensions to offer; a negative tension is a cable
    asked to push, for the plant (which saturates it) or the user to see, not something to
    clip away. The bounds are judged (*feasible*), not enforced. Upper bounds may be
    infinite (unbounded) for every method but ``"barycentre"`` (whose polytope must be
    bounded); ``"closed-form"``, ``"qp"`` and ``"puncture"`` then aim such a cable at its
    lower bound (:func:`limits_middle`).
*singular*
    ``K`` counts as singular when a pivot of its LU factors vanishes or its 1-norm
    condition number ``||K||_1 ||K^-1||_1`` (computed exactly from the factors) exceeds
    ``EXACT_CONDITION_LIMIT``. Only exact asks, since only its answer needs ``K^-1``: a
    singular ``K`` has no exact tensions. Here the result then says ``singular=True`` and
    ``feasible=False``, with the minimum-norm least-squares tensions (singular values below
    ``s_max / EXACT_CONDITION_LIMIT`` dropped) as they are; the C loop stops with
    ``STRUCTURE_SINGULAR``; ``CableRobot.inverse_dynamics`` raises :class:`ValueError`.
    The other methods judge each answer by *feasible* alone: a ``K`` of lower rank leaves
    some wrenches out of reach, which they report infeasible.
*feasible*
    The returned tensions meet the wrench, ``||K u - w|| <= WRENCH_RTOL (||w|| +
    ||K||_F ||u||)`` (2-norms: a normwise relative backward error, so that a wrench near zero,
    pretension only, is judged by the size of the cable forces rather than by its own size),
    and lie within the bounds up to ``bound_tolerance``, ``BOUND_RTOL * max(|lower|,
    |upper|)`` over all cables' finite bounds (an infinite one has no size to be relative to);
    for exact, ``K`` is also regular. Every method but exact returns tensions clipped
    exactly into the bounds, on success and on failure; exact returns its solve unclipped.
    ``CableRobot.inverse_dynamics`` returns tensions that meet the wrench or raises: exact's
    solve whatever the bounds (raising for a singular ``K``), the other methods' tensions
    only when feasible.

The thresholds (``EXACT_CONDITION_LIMIT``, ``WRENCH_RTOL``, ``BOUND_RTOL``) and
``bound_tolerance`` are in :mod:`cablesim.checks`, which the C loop's copies are held to
when it loads.

Failures never raise. On failure the tensions are, for ``"closed-form"`` and ``"puncture"``,
the closed form's answer clipped to the bounds (cheap, so a control loop or a workspace grid
stays fast, but not the nearest wrench), for ``"qp"``, the min-norm methods and
``"barycentre"`` the tensions within the bounds whose wrench is nearest to ``w`` in the
2-norm (bounded least squares, ``scipy.optimize.lsq_linear`` with BVLS: slower, run only on
failure), and for ``"exact"`` its solve (above). Malformed requests (wrong shapes, NaN, inf
other than an upper bound or one of ``"barycentre"``, ``lower > upper``, unknown method,
``floor`` above ``upper``, weights not positive or given to another method than
``"min-2-norm"``) raise :class:`ValueError` naming the offending argument.

:func:`distribute_tensions_batch` solves many poses at once (batch axis first), vectorised
for ``"exact"``, ``"closed-form"`` and ``"puncture"`` (suitable for workspace grids of
10^4..10^5 poses); the optimising methods and ``"barycentre"`` loop over the poses.

References
----------
.. [1] A. Pott, "An improved force distribution algorithm for over-constrained cable-driven
   parallel robots", in Computational Kinematics (CK 2013), Mechanisms and Machine
   Science 15, Springer, 2014.
.. [2] D. Arnström, A. Bemporad, D. Axehill, "A dual active-set solver for embedded
   quadratic programming using recursive LDL^T updates", IEEE Transactions on Automatic
   Control 67(8), 2022.
.. [3] K. Müller, C. Reichert, T. Bruckmann, "Analysis of a real-time capable cable force
   computation method", in Cable-Driven Parallel Robots (CableCon 2014), Mechanisms and
   Machine Science 32, pp. 227-238, Springer, 2015.
.. [4] L. Mikelsons, T. Bruckmann, M. Hiller, D. Schramm, "A real-time capable force
   calculation algorithm for redundant tendon-based parallel manipulators", IEEE
   International Conference on Robotics and Automation (ICRA), 2008.
.. [5] M. Gouttefarde, J. Lamaury, C. Reichert, T. Bruckmann, "A versatile tension
   distribution algorithm for n-DOF parallel robots driven by n + 2 cables", IEEE
   Transactions on Robotics 31(6), 2015.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Final

import numpy as np
from numpy.typing import ArrayLike, NDArray

from cablesim import checks
from cablesim.checks import EXACT_CONDITION_LIMIT, WRENCH_RTOL, bound_tolerance

__all__ = [
    "METHODS",
    "limits_middle",
    "TensionBatchResult",
    "TensionResult",
    "distribute_tensions",
    "distribute_tensions_batch",
]

METHODS: Final = ("exact", "closed-form", "qp", "min-2-norm", "min-1-norm", "min-inf-norm", "puncture",
                  "barycentre")
"""The valid values of ``method``."""
_METHOD_SET: Final = frozenset(METHODS)
_LP_METHODS: Final = frozenset(("min-1-norm", "min-inf-norm"))
# Complete, with the nearest admissible wrench as fallback.
_OPTIMISING_METHODS: Final = frozenset(("qp", "min-2-norm", "barycentre")) | _LP_METHODS
# Those whose answer an infinite upper limit leaves defined: not the centroid of an unbounded polytope.
_UNBOUNDED_METHODS: Final = _METHOD_SET - {"barycentre"}


VANISHING_STRUCTURE: Final = 1e-50
# The most rows a structure matrix has: one per degree of freedom of a spatial robot (a
# motion pattern of fewer, cablesim.model.patterns, has fewer rows).
MAX_DOF: Final = 6
"""A ``K`` with no entry this large is refused: its solves would overflow."""

_DAQP_EQUALITY: Final = 5  # DAQP sense flag for an equality constraint
# The cones over qhull's triangulated facets partition the polytope when their volumes add up
# to qhull's own volume within this (rounding gives about 1e-15).
HULL_VOLUME_RTOL: Final = 1e-9


@functools.cache
def _lapack():
    """scipy's LAPACK wrappers, loaded on first use: scipy.linalg adds a third of a
    second to ``import cablesim``, and many programs never distribute a tension."""
    from scipy.linalg import lapack

    return lapack


def limits_middle(lower: NDArray[np.float64], upper: NDArray[np.float64]) -> NDArray[np.float64]:
    """The middle-of-limits target ``(lower + upper) / 2`` of ``"closed-form"`` and ``"qp"``,
    with a cable whose upper limit is unbounded (inf) aimed at its lower bound instead: an
    unbounded limit has no middle, and must not pull the tensions up to it."""
    return np.where(upper < math.inf, 0.5 * (lower + upper), lower)


@dataclass(frozen=True, eq=False)
class TensionResult:
    """Tensions for one pose.

    Attributes
    ----------
    tensions : ndarray, shape (n,)
        Cable tensions: within the bounds for every method but ``"exact"``, the solve as it
        is for that one (see the module).
    feasible : bool
        True if ``tensions`` meet the wrench and the bounds (see the module).
    method : str
        The method used.
    wrench_residual : float
        ``||K @ tensions - wrench||`` (2-norm).
    iterations : int
        ``"exact"``: 1; ``"closed-form"``: number of 6 x 6 solves (1 + cables fixed at a
        bound); ``"qp"``, ``"min-2-norm"``: DAQP active-set iterations; ``"min-1-norm"``,
        ``"min-inf-norm"``: HiGHS iterations and the second stage's DAQP iterations (the C
        loop's: simplex pivots and its active-set steps); ``"puncture"``: 1 + the closed
        form's solves (1 alone where the minimum-norm tensions are admissible);
        ``"barycentre"``: the number of vertices of the polytope (0 if it is empty).
    singular : bool
        ``"exact"`` found ``K`` singular (see the module) and has no tensions; always False
        for the other methods.
    """

    tensions: NDArray[np.float64]
    feasible: bool
    method: str
    wrench_residual: float
    iterations: int
    singular: bool


@dataclass(frozen=True, eq=False)
class TensionBatchResult:
    """Tensions for ``N`` poses; fields as in :class:`TensionResult`, batch axis first.

    Attributes
    ----------
    tensions : ndarray, shape (N, n)
    feasible : ndarray of bool, shape (N,)
    method : str
    wrench_residual : ndarray, shape (N,)
    iterations : ndarray of int, shape (N,)
    singular : ndarray of bool, shape (N,)
    """

    tensions: NDArray[np.float64]
    feasible: NDArray[np.bool_]
    method: str
    wrench_residual: NDArray[np.float64]
    iterations: NDArray[np.int_]
    singular: NDArray[np.bool_]


def distribute_tensions(
    K: ArrayLike,
    wrench: ArrayLike,
    lower: ArrayLike,
    upper: ArrayLike,
    method: str = "closed-form",
    floor: ArrayLike | None = None,
    weights: ArrayLike | None = None,
) -> TensionResult:
    """Cable tensions that produce ``wrench`` within the tension bounds.

    Parameters
    ----------
    K : array_like, shape (6, n)
        Structure matrix, ``n >= 6`` cables.
    wrench : array_like, shape (6,)
        Requested wrench (force, moment).
    lower, upper : float or array_like, shape (n,)
        Tension bounds in N; scalars apply to every cable. ``upper`` may be inf
        (unbounded), except for ``"barycentre"``.
    method : str
        One of :data:`METHODS` (see the module docstring). ``"exact"`` needs ``n = 6``.
    floor : float or array_like, shape (n,), optional
        Pretension in N: the lower bounds become ``max(lower, floor)`` (None: no floor).
    weights : array_like, shape (n,), optional
        ``"min-2-norm"`` only: the positive diagonal of ``W`` (default all 1).

    Returns
    -------
    TensionResult
        Never raises for an infeasible request: ``feasible`` is False and the tensions are
        the method's fallback (see the module).

    Raises
    ------
    ValueError
        On malformed input; the message names the argument.
    """
    K_arr, K_norm = _structure(K)
    k, n = K_arr.shape
    w = checks.vector("wrench", wrench, k, "one entry per row of K (force and moment)")
    if type(method) is not str or method not in _METHOD_SET or (method == "exact" and n != k):
        _check_method(method, n, k)
    lo, up, bound_tol, weight = _validated_request(lower, upper, floor, weights, method, n)

    if method == "exact":
        return _exact(K_arr, w, lo, up, bound_tol)
    if method == "closed-form":
        u, in_bounds, iterations = _closed_form(K_arr, w, lo, up, bound_tol)
    elif method == "qp":
        u, in_bounds, iterations = _qp(K_arr, w, lo, up, bound_tol, limits_middle(lo, up), None)
    elif method in _LP_METHODS:
        u, in_bounds, iterations = _lp(K_arr, w, lo, up, bound_tol, largest=method == "min-inf-norm")
    elif method == "puncture":
        u, in_bounds, iterations = _puncture(K_arr, w, lo, up, bound_tol)
    elif method == "barycentre":
        u, in_bounds, iterations = _barycentre(K_arr, w, lo, up, bound_tol)
    else:
        u, in_bounds, iterations = _qp(K_arr, w, lo, up, bound_tol, np.zeros(n), weight)
    tensions = np.minimum(np.maximum(u, lo), up)
    residual_norm = math.hypot(*(K_arr @ tensions - w).tolist())
    wrench_scale = math.hypot(*w.tolist()) + K_norm * math.hypot(*tensions.tolist())
    feasible = in_bounds and residual_norm <= WRENCH_RTOL * wrench_scale
    if method in _OPTIMISING_METHODS and not feasible:
        tensions = _nearest_admissible(K_arr, w, lo, up)
        residual = K_arr @ tensions - w
        residual_norm = math.sqrt(residual @ residual)
    return TensionResult(tensions, feasible, method, residual_norm, iterations, False)


def distribute_tensions_batch(
    K: ArrayLike,
    wrench: ArrayLike,
    lower: ArrayLike,
    upper: ArrayLike,
    method: str = "closed-form",
    floor: ArrayLike | None = None,
    weights: ArrayLike | None = None,
) -> TensionBatchResult:
    """Tension distribution for ``N`` poses at once; same answers as :func:`distribute_tensions`.

    Parameters
    ----------
    K : array_like, shape (N, 6, n)
        Structure matrices, ``n >= 6`` cables.
    wrench : array_like, shape (N, 6) or (6,)
        Requested wrenches; a single wrench applies to every pose.
    lower, upper : float or array_like, shape (n,)
        Tension bounds, the same for every pose; ``upper`` may be inf (unbounded), except
        for ``"barycentre"``.
    method : str
        One of :data:`METHODS`; ``"exact"``, ``"closed-form"`` and ``"puncture"`` are
        vectorised, the optimising methods and ``"barycentre"`` loop over the poses.
    floor, weights
        As in :func:`distribute_tensions`, the same for every pose.

    Returns
    -------
    TensionBatchResult

    Raises
    ------
    ValueError
        On malformed input; the message names the argument.
    """
    K_arr = checks.finite_array("K", K)
    if K_arr.ndim != 3 or not 1 <= K_arr.shape[1] <= MAX_DOF or K_arr.shape[2] < K_arr.shape[1]:
        raise ValueError(f"K must have shape (N, k, n) with k ≤ {MAX_DOF} degrees of freedom and n >= k "
                         f"cables, got shape {K_arr.shape}")
    N, k, n = K_arr.shape
    _not_vanishing(K_arr)
    w = checks.finite_array("wrench", wrench)
    if w.shape == (k,):
        w = np.broadcast_to(w, (N, k))
    elif w.shape != (N, k):
        raise ValueError(f"wrench must have shape ({N}, {k}) or ({k},) (one per structure matrix of K, "
                         f"or one for all), got shape {w.shape}")
    _check_method(method, n, k)
    lo, up, bound_tol, _ = _validated_request(lower, upper, floor, weights, method, n)

    if method == "exact":
        return _exact_batch(np.ascontiguousarray(K_arr), np.ascontiguousarray(w), lo, up, bound_tol)
    if method in _OPTIMISING_METHODS:
        results = [distribute_tensions(K_arr[k], w[k], lo, up, method=method, weights=weights)
                   for k in range(N)]
        return TensionBatchResult(
            tensions=np.array([r.tensions for r in results]).reshape(N, n),
            feasible=np.array([r.feasible for r in results], dtype=bool),
            method=method,
            wrench_residual=np.array([r.wrench_residual for r in results], dtype=float),
            iterations=np.array([r.iterations for r in results], dtype=int),
            singular=np.zeros(N, dtype=bool),
        )
    if method == "puncture":
        u, in_bounds, iterations = _puncture_batch(K_arr, w, lo, up, bound_tol)
    else:
        u, in_bounds, iterations = _closed_form_batch(K_arr, w, lo, up, bound_tol)
    tensions = np.minimum(np.maximum(u, lo), up)
    residual = np.einsum("kij,kj->ki", K_arr, tensions) - w
    residual_norm = np.sqrt(np.einsum("ki,ki->k", residual, residual))
    K_norm = np.linalg.norm(K_arr, axis=(1, 2))
    wrench_scale = np.linalg.norm(w, axis=1) + K_norm * np.linalg.norm(tensions, axis=1)
    feasible = in_bounds & (residual_norm <= WRENCH_RTOL * wrench_scale)
    return TensionBatchResult(tensions, feasible, method, residual_norm, iterations, np.zeros(N, dtype=bool))


# --- validation ---------------------------------------------------------------------------


def _structure(K: ArrayLike) -> tuple[NDArray[np.float64], float]:
    """K as a finite (k, n) float array, 1 ≤ k ≤ MAX_DOF rows and n ≥ k cables, with some
    entry not vanishing, and ‖K‖_F."""
    if (type(K) is np.ndarray and K.dtype == np.float64 and K.ndim == 2 and 1 <= K.shape[0] <= MAX_DOF
            and K.shape[1] >= K.shape[0]):
        flat = K.ravel()
        # ‖K‖_F ≥ max|K_ij| ≥ ‖K‖_F / √(6n): a large enough norm clears the vanishing test,
        # and a finite one the finiteness test, in one product.
        squared = float(flat @ flat)
        if math.isfinite(squared) and squared >= VANISHING_STRUCTURE**2 * flat.size:
            return K, math.sqrt(squared)
    K_arr = checks.finite_array("K", K)
    if K_arr.ndim != 2 or not 1 <= K_arr.shape[0] <= MAX_DOF or K_arr.shape[1] < K_arr.shape[0]:
        raise ValueError(f"K must have shape (k, n) with k ≤ {MAX_DOF} degrees of freedom and n >= k "
                         f"cables, got shape {K_arr.shape}")
    _not_vanishing(K_arr[None])
    return K_arr, float(np.linalg.norm(K_arr))


def _validated_bounds(
    lower: ArrayLike, upper: ArrayLike, n: int, infinite_upper: bool = False
) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
    """Bounds as (n,) arrays, and the tolerance on bound violations; ``infinite_upper``
    admits upper bounds of inf."""
    if type(lower) is float and type(upper) is float and -math.inf < lower <= upper < math.inf:
        return _uniform_bounds(lower, upper, n)  # the usual call, in a fraction of a microsecond
    if (type(lower) is np.ndarray and type(upper) is np.ndarray and lower.dtype == upper.dtype == np.float64
            and lower.shape == upper.shape == (n,)):  # a robot's own limits: one pass over the cables
        lo_list, up_list = lower.tolist(), upper.tolist()
        # A sum is finite only if every term is (an overflow goes the long way, which is exact).
        if math.isfinite(sum(lo_list) + sum(up_list)) and all(map(float.__le__, lo_list, up_list)):
            return lower, upper, bound_tolerance(lo_list, up_list)
    lo = _bound_array(lower, "lower", n)
    up = _bound_array(upper, "upper", n, math.inf if infinite_upper else checks.FINITE)
    lo_list, up_list = lo.tolist(), up.tolist()
    if any(a > b for a, b in zip(lo_list, up_list, strict=True)):
        cable = int(np.argmax(lo > up))
        raise ValueError(
            f"lower must not exceed upper: cable {cable} has lower={lo[cable]} > upper={up[cable]}"
        )
    return lo, up, bound_tolerance(lo_list, up_list)


@functools.lru_cache(maxsize=64)
def _uniform_bounds(lower: float, upper: float, n: int
                    ) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
    """The same bounds for every cable, made once (read-only: callers share them)."""
    lo, up = np.full(n, lower), np.full(n, upper)
    lo.flags.writeable = up.flags.writeable = False
    return lo, up, bound_tolerance((lower,), (upper,))


def _bound_array(value: ArrayLike, name: str, n: int, limit: float = checks.FINITE) -> NDArray[np.float64]:
    """A bound per cable, each within ±``limit`` (inf: any but NaN)."""
    if type(value) is float and math.isfinite(value):  # the usual case: no array checks
        return np.full(n, float(value))
    array = checks.finite_array(name, value, limit)
    if array.ndim == 0:
        return np.full(n, array)
    if array.shape != (n,):
        raise ValueError(
            f"{name} must be a scalar or have shape ({n},) for the n = {n} cables of K, "
            f"got shape {array.shape}"
        )
    return array


def _floored(lower: NDArray[np.float64], upper: NDArray[np.float64], floor: ArrayLike, n: int
             ) -> tuple[NDArray[np.float64], float]:
    """The lower bounds raised to the pretension floor, and the tolerance on the new bounds."""
    pretension = _bound_array(floor, "floor", n)
    if np.any(pretension > upper):
        cable = int(np.argmax(pretension > upper))
        raise ValueError(f"floor must not exceed upper: cable {cable} has floor={pretension[cable]} "
                         f"> upper={upper[cable]}")
    lo = np.maximum(lower, pretension)
    return lo, bound_tolerance(lo.tolist(), upper.tolist())


def _validated_request(
    lower: ArrayLike, upper: ArrayLike, floor: ArrayLike | None, weights: ArrayLike | None,
    method: str, n: int,
) -> tuple[NDArray[np.float64], NDArray[np.float64], float, NDArray[np.float64] | None]:
    """The bounds (raised to the floor), their tolerance and min-2-norm's weights (None: all
    1) of one request, checked before any solve, whatever the method."""
    lo, up, bound_tol = _validated_bounds(lower, upper, n, infinite_upper=method in _UNBOUNDED_METHODS)
    if floor is not None:
        lo, bound_tol = _floored(lo, up, floor, n)
    weight = None if weights is None else _validated_weights(weights, method, n)
    return lo, up, bound_tol, weight


def _validated_weights(weights: ArrayLike, method: str, n: int) -> NDArray[np.float64]:
    """min-2-norm's weights as an (n,) array of positive numbers."""
    if method != "min-2-norm":
        raise ValueError(f"weights apply to method 'min-2-norm' only, got method {method!r}")
    weight = _bound_array(weights, "weights", n)
    if not np.all(weight > 0.0):
        cable = int(np.argmax(~(weight > 0.0)))
        raise ValueError(f"weights must be positive: cable {cable} has weight {weight[cable]}")
    return weight


def _not_vanishing(K: NDArray[np.float64]) -> None:
    """A structure matrix has unit force columns; one whose entries all vanish would need
    tensions (and intermediates of the solves) beyond the floating-point range."""
    peak = np.max(np.abs(K), axis=(1, 2)) if K.size else np.zeros(len(K))
    tiny = peak < VANISHING_STRUCTURE
    if np.any(tiny):
        where = f" (pose {int(np.argmax(tiny))})" if len(K) > 1 else ""
        raise ValueError(f"K{where} has no entry of magnitude {VANISHING_STRUCTURE:g} or more: "
                         "it is no structure matrix (its force rows hold the cables' unit directions)")


def _check_method(method: str, n: int, k: int) -> None:
    if not isinstance(method, str) or method not in METHODS:
        valid = ", ".join(repr(m) for m in METHODS)
        raise ValueError(f"method must be one of {valid}, got {checks.short(method)}")
    if method == "exact" and n != k:
        raise ValueError(
            f"method 'exact' needs K with n = {k} cables (one per row), got n = {n}; use 'closed-form' "
            "or 'qp'"
        )


# --- single pose ----------------------------------------------------------------------------


@functools.cache
def _compiled_exact():
    """The compiled exact solves (cablesim.tensions.exact), imported on first use: numba's
    import costs more than the rest of cablesim."""
    from cablesim.tensions import exact

    return exact


def _exact(
    K: NDArray[np.float64],
    w: NDArray[np.float64],
    lower: NDArray[np.float64],
    upper: NDArray[np.float64],
    bound_tol: float,
) -> TensionResult:
    """The square system solved as it is if ``K`` is regular, else truncated least squares."""
    tensions, regular, feasible, residual = _compiled_exact().solve(
        K, w, lower, upper, bound_tol, EXACT_CONDITION_LIMIT, WRENCH_RTOL)
    if not regular:
        tensions = _truncated_least_squares(K, w)
        residual = math.hypot(*(K @ tensions - w).tolist())
    return TensionResult(tensions, feasible, "exact", residual, 1, not regular)


def _truncated_least_squares(K: NDArray[np.float64], w: NDArray[np.float64]) -> NDArray[np.float64]:
    """Minimum-norm least squares, ignoring directions weaker than the condition limit."""
    return np.asarray(np.linalg.lstsq(K, w, rcond=1.0 / EXACT_CONDITION_LIMIT)[0], dtype=float)


def _closed_form(
    K: NDArray[np.float64],
    w: NDArray[np.float64],
    lower: NDArray[np.float64],
    upper: NDArray[np.float64],
    bound_tol: float,
) -> tuple[NDArray[np.float64], bool, int]:
    """Pott's improved closed form.

    Returns (tensions before clipping, whether they are within bounds, number of solves).
    """
    k, n = K.shape
    middle = limits_middle(lower, upper)
    # Fixed cables sit at their bound in `base` and have weight 0 in `free`; the normal
    # matrix K_r K_r^T of the free cables is downdated by one outer product per fixed cable.
    base = middle.copy()
    free = np.ones(n)
    KT = K.T
    normal = K @ KT
    rhs = w - K @ middle
    solves = 0
    while True:
        solves += 1
        _, _, x, info = _lapack().dgesv(normal, rhs)
        if info != 0:  # singular: the free cables cannot span every wrench
            return base, False, solves
        u = KT @ x
        u *= free
        u += base
        violation = lower - u
        np.maximum(violation, u - upper, out=violation)
        worst = int(violation.argmax())
        if violation[worst] <= bound_tol:
            return u, True, solves
        if solves == n - k + 1:  # only k cables were free: their tensions were unique
            return u, False, solves
        bound = lower[worst] if u[worst] < lower[worst] else upper[worst]
        base[worst] = bound
        free[worst] = 0.0
        column = KT[worst]
        normal -= column[:, None] * column
        rhs -= column * (bound - middle[worst])


def _qp(
    K: NDArray[np.float64],
    w: NDArray[np.float64],
    lower: NDArray[np.float64],
    upper: NDArray[np.float64],
    bound_tol: float,
    target: NDArray[np.float64],
    weight: NDArray[np.float64] | None,
) -> tuple[NDArray[np.float64], bool, int]:
    """Tensions minimising ``(u - target)^T diag(weight) (u - target)``, by DAQP (``weight``
    None: all 1, the common case, set up without the diagonal's products).

    Returns (tensions, whether DAQP solved it, DAQP iterations).
    """
    import daqp  # here: a compiled extension that only this method needs

    n = K.shape[1]
    # DAQP takes the n simple bounds first, then the rows of A; equal bounds with the
    # equality flag make K u = w. It needs C int flags and writable float64 buffers.
    sense = np.zeros(n + K.shape[0], dtype=np.intc)
    sense[n:] = _DAQP_EQUALITY
    u, _, exitflag, info = daqp.solve(
        np.eye(n) if weight is None else np.diag(weight),
        -target if weight is None else -weight * target,
        K if K.flags.c_contiguous and K.flags.writeable else np.array(K, order="C"),  # DAQP writes
        np.concatenate((upper, w)),
        np.concatenate((lower, w)),
        sense,
        primal_tol=max(bound_tol, 1e-12),  # DAQP needs a positive tolerance
    )
    return u, exitflag > 0, int(info["iterations"])


def _lp(
    K: NDArray[np.float64],
    w: NDArray[np.float64],
    lower: NDArray[np.float64],
    upper: NDArray[np.float64],
    bound_tol: float,
    largest: bool,
) -> tuple[NDArray[np.float64], bool, int]:
    """The least total tension, or with ``largest`` the least largest tension: the linear
    program by HiGHS, then the minimum 2-norm tensions on its optimal face (:func:`_face_qp`).

    Returns (tensions, whether they were found, HiGHS's iterations and DAQP's). Where the
    second stage fails (rounding in a degenerate program) the tensions are HiGHS's optimum as
    it is: optimal still, if not the face's minimum 2-norm point.
    """
    from scipy.optimize import linprog  # slow to import, only these methods need it

    n = K.shape[1]
    # HiGHS's default tolerances (1e-7) are far looser than the answers' and the face's.
    options = {"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10}
    if largest:  # variables (u, s): minimise s with u - s <= 0
        cost = np.zeros(n + 1)
        cost[n] = 1.0
        fit = linprog(cost, A_ub=np.hstack((np.eye(n), -np.ones((n, 1)))), b_ub=np.zeros(n),
                      A_eq=np.hstack((K, np.zeros((K.shape[0], 1)))), b_eq=w,
                      bounds=[*zip(lower, upper, strict=True), (None, None)], method="highs", options=options)
    else:
        fit = linprog(np.ones(n), A_eq=K, b_eq=w, bounds=np.column_stack((lower, upper)), method="highs",
                      options=options)
    if fit.status != 0:
        # No tensions on the limits as they are; within the bound tolerance there may be, as
        # DAQP decides for "qp" (feasible means the same for every method): their least
        # 2-norm stands for the optimum of an admissible set thinner than the tolerance.
        u, solved, iterations = _qp(K, w, lower, upper, bound_tol, np.zeros(n), None)
        return u, solved, int(fit.nit) + iterations
    y = np.asarray(fit.eqlin.marginals, dtype=float)
    if largest:
        face_lower, face_upper, tight = _optimal_face(
            K, y, np.asarray(fit.ineqlin.marginals, dtype=float), 0.0, lower, upper, float(fit.x[n]))
    else:
        face_lower, face_upper, tight = _optimal_face(K, y, np.zeros(n), 1.0, lower, upper, math.inf)
    u, solved, iterations = _face_qp(K, w, face_lower, face_upper, tight, bound_tol)
    return (u if solved else np.asarray(fit.x[:n], dtype=float)), True, int(fit.nit) + iterations


def _optimal_face(
    K: NDArray[np.float64], y: NDArray[np.float64], z: NDArray[np.float64], cost: float,
    lower: NDArray[np.float64], upper: NDArray[np.float64], least: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
    """The optimal face of a linear program of tensions, by complementary slackness from its
    optimal multipliers: ``y`` of ``K u = w`` and, for min-inf-norm, ``z`` of the ceilings
    ``u_i <= s`` (0 for min-1-norm); ``cost`` is a tension's own (1 in the 1-norm, 0 in the
    ∞-norm) and ``least`` the least largest tension ``t*`` (inf for the 1-norm).

    A cable whose reduced cost ``cost - k_i^T y - z_i`` is not zero is held at the bound its
    sign names; one whose ceiling's multiplier is not zero (``-z_i > 0``) is *tight*, at the
    common largest tension; every other cable stays below ``t*``. "Not zero" is beyond
    ``REDUCED_COST_RTOL`` times the size of the terms (costs are 1). The tensions on these
    bounds that meet the wrench, the tight ones all equal, are the optimal ones, whichever
    optimal multipliers: what the C loop's simplex method and HiGHS find alike.

    Returns (lower, upper, tight) of the face.
    """
    products = K * y[:, None]
    reduced = cost - products.sum(axis=0) - z
    zero = checks.REDUCED_COST_RTOL * (1.0 + np.abs(products).sum(axis=0) + np.abs(z))
    at_upper = (reduced < -zero) & np.isfinite(upper)
    face_lower = np.where(at_upper, upper, lower)
    face_upper = np.where(reduced > zero, lower, upper)
    tight = -z > checks.REDUCED_COST_RTOL * (1.0 + np.abs(z))
    below = np.maximum(np.minimum(face_upper, least), face_lower)
    return face_lower, np.where(tight, face_upper, below), tight


def _face_qp(
    K: NDArray[np.float64], w: NDArray[np.float64], lower: NDArray[np.float64], upper: NDArray[np.float64],
    tight: NDArray[np.bool_], bound_tol: float,
) -> tuple[NDArray[np.float64], bool, int]:
    """The minimum 2-norm tensions on a linear program's optimal face (:func:`_optimal_face`),
    by DAQP: cables whose bounds are equal move to the wrench side, the tight ones become one
    tension (their columns summed, weight their count), so that the face's equalities are
    exact rather than relaxed to a slab only tolerances could resolve.

    Returns (tensions, whether DAQP solved it, DAQP iterations).
    """
    pinned = (lower == upper) & ~tight
    free = ~pinned & ~tight
    columns, low, high = [K[:, free]], [lower[free]], [upper[free]]
    weight = None
    if tight.any():
        common = float(lower[tight].max())
        columns.append(K[:, tight].sum(axis=1, keepdims=True))
        low.append(np.array([common]))
        high.append(np.array([max(float(upper[tight].min()), common)]))
        weight = np.append(np.ones(int(free.sum())), float(tight.sum()))
    face = np.hstack(columns)
    u = lower.copy()
    if face.shape[1] == 0:
        return u, False, 0
    v, solved, iterations = _qp(face, w - K[:, pinned] @ lower[pinned], np.concatenate(low),
                                np.concatenate(high), bound_tol, np.zeros(face.shape[1]), weight)
    u[free] = v[: int(free.sum())]
    if tight.any():
        u[tight] = v[-1]
    return u, solved, iterations


def _puncture(
    K: NDArray[np.float64],
    w: NDArray[np.float64],
    lower: NDArray[np.float64],
    upper: NDArray[np.float64],
    bound_tol: float,
) -> tuple[NDArray[np.float64], bool, int]:
    """The puncture method of Müller, Reichert and Bruckmann on Pott's improved closed form.

    Returns (tensions before clipping, whether they are within bounds, number of 6 x 6 solves).
    """
    _, _, x, info = _lapack().dgesv(K @ K.T, w)
    if info == 0:  # else K is singular: the closed form finds it so too
        least = K.T @ x
        if float(np.max(np.maximum(lower - least, least - upper))) <= bound_tol:
            return least, True, 1
    u, in_bounds, solves = _closed_form(K, w, lower, upper, bound_tol)
    if not in_bounds or info != 0:
        return u, False, 1 + solves
    return least + float(_puncture_step(least, u, lower, upper)) * (u - least), True, 1 + solves


def _puncture_step(least: NDArray[np.float64], closed: NDArray[np.float64], lower: NDArray[np.float64],
                   upper: NDArray[np.float64]) -> NDArray[np.float64]:
    """The smallest s in [0, 1] with ``least + s (closed - least)`` within the bounds, for
    ``closed`` within them (up to the tolerance) and the last axis the cables' (any batch
    axes before it): each cable outside its bounds at ``least`` enters them at the ratio of
    its distances to the bound (1 where ``closed`` is at the bound or just beyond it)."""
    below, above = least < lower, least > upper
    entering = np.where(below, closed > lower, closed < upper)
    bound = np.where(below, lower, upper)
    with np.errstate(divide="ignore", invalid="ignore"):
        step = np.where(entering, (bound - least) / (closed - least), 1.0)
    return np.minimum(np.max(np.where(below | above, step, 0.0), axis=-1), 1.0)


def _barycentre(
    K: NDArray[np.float64],
    w: NDArray[np.float64],
    lower: NDArray[np.float64],
    upper: NDArray[np.float64],
    bound_tol: float,
) -> tuple[NDArray[np.float64], bool, int]:
    """The centroid of the tension polytope (see the module).

    Returns (tensions, whether the polytope is not empty, its number of vertices).
    """
    k = K.shape[0]
    Q, R = np.linalg.qr(K.T, mode="complete")
    # K = Rᵀ Q₁ᵀ: the minimum-norm tensions are Q₁ y with Rᵀ y = w, the null space Q₂.
    y, info = _lapack().dtrtrs(R[:k], w, lower=0, trans=1)
    if info != 0 or not np.all(np.isfinite(y)):  # K of rank below k
        return 0.5 * (lower + upper), False, 0
    least = Q[:, :k] @ y
    offset, vertices = _polytope_centroid(least, Q[:, k:], lower - bound_tol, upper + bound_tol)
    if offset is None:
        return np.minimum(np.maximum(least, lower), upper), False, 0
    return least + Q[:, k:] @ offset, True, vertices


def _polytope_centroid(
    least: NDArray[np.float64], basis: NDArray[np.float64], lower: NDArray[np.float64],
    upper: NDArray[np.float64],
) -> tuple[NDArray[np.float64] | None, int]:
    """The centroid λ of {λ : lower <= least + basis λ <= upper} for an orthonormal ``basis``
    (n, r), and the polytope's number of vertices; (None, 0) if it is empty."""
    r = basis.shape[1]
    above, below = upper - least, least - lower  # basis λ <= above, -basis λ <= below
    if r == 0:
        return (np.zeros(0), 1) if np.all(above >= 0.0) and np.all(below >= 0.0) else (None, 0)
    if r == 1:
        return _interval_middle(basis[:, 0].tolist(), above.tolist(), below.tolist())
    if r == 2:
        # ‖λ‖ = ‖basis λ‖ <= radius on the polytope: the box [-radius, radius]² holds it.
        radius = 2.0 * math.sqrt(float(np.sum(np.maximum(np.abs(above), np.abs(below)) ** 2)))
        return _polygon_centroid(basis.tolist(), above.tolist(), below.tolist(), radius)
    return _polytope_centroid_qhull(np.vstack((basis, -basis)), np.concatenate((above, below)))


def _interval_middle(normal: list[float], above: list[float], below: list[float]
                     ) -> tuple[NDArray[np.float64] | None, int]:
    """The middle of {t : normal_i t <= above_i, -normal_i t <= below_i}."""
    low, high = -math.inf, math.inf
    for a, up, down in zip(normal, above, below, strict=True):
        if a > 0.0:
            high, low = min(high, up / a), max(low, -down / a)
        elif a < 0.0:
            high, low = min(high, -down / a), max(low, up / a)
        elif up < 0.0 or down < 0.0:  # this cable's tension does not move: out of its bounds
            return None, 0
    if not low <= high:
        return None, 0
    return np.array([0.5 * (low + high)]), 2


def _polygon_centroid(normals: list[list[float]], above: list[float], below: list[float], radius: float
                      ) -> tuple[NDArray[np.float64] | None, int]:
    """The area centroid of the polygon {λ : normal_i λ <= above_i, -normal_i λ <= below_i}
    within the box [-radius, radius]²: the box clipped by each half-plane in turn
    (Sutherland-Hodgman, counter-clockwise), then the centroids of a fan of triangles from
    the first vertex weighted by their areas (negative areas, rounding's, count as zero: the
    answer stays a convex combination of points of the polygon); the mean of the vertices
    where every area vanishes."""
    polygon = [(-radius, -radius), (radius, -radius), (radius, radius), (-radius, radius)]
    for (a0, a1), up, down in zip(normals, above, below, strict=True):
        for c0, c1, bound in ((a0, a1, up), (-a0, -a1, down)):
            distance = [c0 * x + c1 * y - bound for x, y in polygon]
            clipped = []
            for k, (x, y) in enumerate(polygon):
                j = k + 1 if k + 1 < len(polygon) else 0
                here, there = distance[k], distance[j]
                if here <= 0.0:
                    clipped.append((x, y))
                if (here < 0.0 < there) or (there < 0.0 < here):
                    t = here / (here - there)
                    clipped.append((x + t * (polygon[j][0] - x), y + t * (polygon[j][1] - y)))
            polygon = clipped
            if not polygon:
                return None, 0
    x0, y0 = polygon[0]
    area = sum_x = sum_y = 0.0
    for (x1, y1), (x2, y2) in zip(polygon[1:-1], polygon[2:], strict=True):
        dx1, dy1, dx2, dy2 = x1 - x0, y1 - y0, x2 - x0, y2 - y0
        twice = dx1 * dy2 - dx2 * dy1
        if twice > 0.0:
            area += twice
            sum_x += twice * (dx1 + dx2)
            sum_y += twice * (dy1 + dy2)
    if area > 0.0:
        return np.array([x0 + sum_x / (3.0 * area), y0 + sum_y / (3.0 * area)]), len(polygon)
    return np.mean(np.array(polygon), axis=0), len(polygon)


def _polytope_centroid_qhull(normals: NDArray[np.float64], bounds: NDArray[np.float64]
                             ) -> tuple[NDArray[np.float64] | None, int]:
    """The volume centroid of {λ : normals λ <= bounds} (r >= 3 dimensions, bounded): its
    vertices by qhull's halfspace intersection about the Chebyshev centre (a linear
    program), their convex hull with its facets triangulated, and the cones from the centre
    over those facets, their centroids weighted by their volumes (a Delaunay triangulation
    of the vertices would be a hull in r + 1 dimensions, far costlier); the mean of the
    vertices where qhull finds no volume, the Chebyshev centre where it cannot resolve the
    polytope (thinner than its precision)."""
    from scipy.optimize import linprog  # slow to import, only this method needs them
    from scipy.spatial import ConvexHull, HalfspaceIntersection, QhullError

    r = normals.shape[1]
    lengths = np.sqrt(np.einsum("ij,ij->i", normals, normals))
    moving = lengths > 0.0
    if np.any(bounds[~moving] < 0.0):  # a cable whose tension does not move, out of its bounds
        return None, 0
    normals, bounds, lengths = normals[moving], bounds[moving], lengths[moving]
    # The Chebyshev centre: the largest ball, radius t, inside every half-space.
    cost = np.zeros(r + 1)
    cost[r] = -1.0
    fit = linprog(cost, A_ub=np.column_stack((normals, lengths)), b_ub=bounds,
                  bounds=[(None, None)] * r + [(None, float(np.max(np.abs(bounds))))], method="highs")
    if fit.status != 0 or not fit.x[r] > 0.0:
        return None, 0
    centre = fit.x[:r]
    try:
        points = HalfspaceIntersection(np.column_stack((normals, -bounds)), centre).intersections
    except QhullError:
        return centre, 0
    try:
        hull = ConvexHull(points)
    except QhullError:
        return points.mean(axis=0), len(points)
    facets = points[hull.simplices]  # (F, r, r): r vertices each
    volumes = np.abs(np.linalg.det(facets - centre))  # r! times each cone's volume
    total = float(volumes.sum())
    if not total > 0.0:
        return points.mean(axis=0), len(points)
    if abs(total - math.factorial(r) * hull.volume) > HULL_VOLUME_RTOL * total:
        # qhull triangulates the facets it merged (a vertex where more than r facets meet,
        # as symmetric robots have) into simplices that can overlap: SEGESTA's centroid moved
        # 2.6 N between neighbouring poses. Its volume (facet areas times distances) stays
        # right, so the mismatch is the test; the Delaunay triangulation of the vertices, a
        # hull in r + 1 dimensions and costlier, is a true partition.
        from scipy.spatial import Delaunay

        simplices = points[Delaunay(points).simplices]  # (S, r + 1, r)
        volumes = np.abs(np.linalg.det(simplices[:, 1:] - simplices[:, :1]))
        return volumes @ simplices.mean(axis=1) / float(volumes.sum()), len(points)
    # A cone's centroid is the mean of its r + 1 corners, the centre one of them.
    return volumes @ ((facets.sum(axis=1) + centre) / (r + 1)) / total, len(points)


def _nearest_admissible(
    K: NDArray[np.float64],
    w: NDArray[np.float64],
    lower: NDArray[np.float64],
    upper: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Tensions within the bounds with the wrench nearest to ``w`` (bounded least squares)."""
    from scipy.optimize import lsq_linear  # slow to import, rarely needed

    # lsq_linear needs lower < upper strictly: cables with equal bounds are fixed.
    movable = lower < upper
    tensions = lower.copy()
    if movable.any():
        pinned = ~movable
        rhs = w - K[:, pinned] @ lower[pinned]
        fit = lsq_linear(K[:, movable], rhs, bounds=(lower[movable], upper[movable]), method="bvls")
        tensions[movable] = np.minimum(np.maximum(fit.x, lower[movable]), upper[movable])
    return tensions


# --- many poses -----------------------------------------------------------------------------


def _exact_batch(
    K: NDArray[np.float64],
    w: NDArray[np.float64],
    lower: NDArray[np.float64],
    upper: NDArray[np.float64],
    bound_tol: float,
) -> TensionBatchResult:
    """:func:`_exact` on every pose, by the same compiled solve."""
    u, regular, feasible, residual = _compiled_exact().solve_batch(
        K, w, lower, upper, bound_tol, EXACT_CONDITION_LIMIT, WRENCH_RTOL)
    for k in np.flatnonzero(~regular):
        u[k] = _truncated_least_squares(K[k], w[k])
        residual[k] = math.hypot(*(K[k] @ u[k] - w[k]).tolist())
    return TensionBatchResult(u, feasible, "exact", residual, np.ones(len(K), dtype=int), ~regular)


def _closed_form_batch(
    K: NDArray[np.float64],
    w: NDArray[np.float64],
    lower: NDArray[np.float64],
    upper: NDArray[np.float64],
    bound_tol: float,
) -> tuple[NDArray[np.float64], NDArray[np.bool_], NDArray[np.int_]]:
    """:func:`_closed_form` on every pose; each round works on the poses still violating."""
    N, k, n = K.shape
    middle = limits_middle(lower, upper)
    base = np.tile(middle, (N, 1))
    free = np.ones((N, n))
    KT = K.transpose(0, 2, 1)
    normal = K @ KT
    rhs = w - K @ middle
    tensions = base.copy()
    in_bounds = np.zeros(N, dtype=bool)
    solves = np.zeros(N, dtype=int)
    pending = np.arange(N)
    for round_number in range(1, n - k + 2):
        x, singular = _solve_each(normal[pending], rhs[pending])
        u = base[pending] + free[pending] * (KT[pending] @ x[:, :, None])[:, :, 0]
        tensions[pending] = u
        solves[pending] = round_number
        violation = np.maximum(lower - u, u - upper)
        worst = np.argmax(violation, axis=1)
        worst_violation = violation[np.arange(pending.size), worst]
        in_bounds[pending] = ~singular & (worst_violation <= bound_tol)
        go_on = ~singular & (worst_violation > bound_tol)
        if round_number == n - k + 1 or not go_on.any():
            break
        pending, worst, u_worst = pending[go_on], worst[go_on], u[go_on, worst[go_on]]
        bound = np.where(u_worst < lower[worst], lower[worst], upper[worst])
        base[pending, worst] = bound
        free[pending, worst] = 0.0
        column = K[pending, :, worst]
        normal[pending] -= column[:, :, None] * column[:, None, :]
        rhs[pending] -= column * (bound - middle[worst])[:, None]
    return tensions, in_bounds, solves


def _puncture_batch(
    K: NDArray[np.float64],
    w: NDArray[np.float64],
    lower: NDArray[np.float64],
    upper: NDArray[np.float64],
    bound_tol: float,
) -> tuple[NDArray[np.float64], NDArray[np.bool_], NDArray[np.int_]]:
    """:func:`_puncture` on every pose: the closed form only on the poses whose minimum-norm
    tensions leave the bounds."""
    KT = K.transpose(0, 2, 1)
    x, singular = _solve_each(K @ KT, w)
    least = (KT @ x[:, :, None])[:, :, 0]
    inside = ~singular & (np.max(np.maximum(lower - least, least - upper), axis=1) <= bound_tol)
    tensions, in_bounds, solves = least, inside.copy(), np.ones(len(K), dtype=int)
    pending = np.flatnonzero(~inside)
    if pending.size:
        closed, closed_in_bounds, closed_solves = _closed_form_batch(K[pending], w[pending], lower, upper,
                                                                      bound_tol)
        in_bounds[pending] = closed_in_bounds & ~singular[pending]
        solves[pending] += closed_solves
        step = _puncture_step(least[pending], closed, lower, upper)
        tensions[pending] = np.where(in_bounds[pending, None],
                                     least[pending] + step[:, None] * (closed - least[pending]), closed)
    return tensions, in_bounds, solves


def _solve_each(
    A: NDArray[np.float64], b: NDArray[np.float64]
) -> tuple[NDArray[np.floating], NDArray[np.bool_]]:
    """Solve the stack ``A x = b``; singular systems get x = 0 and are flagged."""
    singular = np.zeros(len(A), dtype=bool)
    try:
        return np.linalg.solve(A, b[:, :, None])[:, :, 0], singular
    except np.linalg.LinAlgError:  # some system is singular: find which, one by one
        x = np.zeros_like(b)
        for k in range(len(A)):
            _, _, x_k, info = _lapack().dgesv(A[k], b[k])
            singular[k] = info != 0
            if not singular[k]:
                x[k] = x_k
        return x, singular
