"""The exact tension solve of as many cables as degrees of freedom (six for 3R3T), compiled:
``u = K⁻¹ w`` with its condition test, the bound check and the wrench residual in one call,
for one pose or a batch.

:func:`cablesim.tensions.distribute_tensions` runs :func:`solve` for ``method="exact"``,
:func:`cablesim.tensions.distribute_tensions_batch` runs :func:`solve_batch` (the same
function on each pose, so that the two agree bit for bit). What exact, singular and
feasible mean is the module docstring of :mod:`cablesim.tensions.distribute`. The solve is
a k × k system (6 × 6 for 3R3T), a few hundred flops: through LAPACK's wrappers (a solve, then
a condition estimate) and the NumPy operations around them the call cost three times the bare
``np.linalg.solve``; compiled in one function it costs little more than the call itself.
Loaded on first use (numba's import costs more than the rest of cablesim), cached in a
folder keyed by this file (:mod:`cablesim.jitcache`).
"""

from __future__ import annotations

import numba
import numpy as np

from cablesim.jitcache import cache_folder

_previous_cache_dir = numba.config.CACHE_DIR  # type: ignore[attr-defined]
_cache = cache_folder(__file__)
if _cache is not None:
    numba.config.CACHE_DIR = _cache  # type: ignore[attr-defined]


@numba.njit(cache=True, nogil=True, error_model="numpy")
def solve(K, w, lower, upper, bound_tol, condition_limit, wrench_rtol):  # pragma: no cover (compiled)
    """(u, regular, feasible, ‖K u − w‖) for a square (k, k) K (6 × 6 for 3R3T): u = K⁻¹ w, unclipped.

    LU with partial pivoting, as LAPACK's getrf. K counts as singular (``regular`` False,
    the other outputs then meaningless) when a pivot vanishes or its 1-norm condition
    number ‖K‖₁ ‖K⁻¹‖₁, computed exactly from the factors, exceeds ``condition_limit``.
    ``feasible``: K regular, u within the bounds up to ``bound_tol`` and meeting w within
    the backward error ``wrench_rtol`` of cablesim.tensions.distribute.
    """
    size = K.shape[0]
    lu = K.copy()
    order = np.arange(size)
    for col in range(size):
        pivot = col
        for row in range(col + 1, size):
            if abs(lu[row, col]) > abs(lu[pivot, col]):
                pivot = row
        if lu[pivot, col] == 0.0:
            return np.zeros(size), False, False, 0.0
        if pivot != col:
            for j in range(size):
                lu[col, j], lu[pivot, j] = lu[pivot, j], lu[col, j]
            order[col], order[pivot] = order[pivot], order[col]
        for row in range(col + 1, size):
            factor = lu[row, col] / lu[col, col]
            lu[row, col] = factor
            for j in range(col + 1, size):
                lu[row, j] -= factor * lu[col, j]

    def substitute(b):  # x with K x = b, from the factors
        x = np.empty(size)
        for i in range(size):
            x[i] = b[order[i]]
            for j in range(i):
                x[i] -= lu[i, j] * x[j]
        for i in range(size - 1, -1, -1):
            for j in range(i + 1, size):
                x[i] -= lu[i, j] * x[j]
            x[i] /= lu[i, i]
        return x

    norm_k = 0.0
    norm_inverse = 0.0
    unit = np.zeros(size)
    for j in range(size):
        norm_k = max(norm_k, np.sum(np.abs(K[:, j])))
        unit[j] = 1.0
        norm_inverse = max(norm_inverse, np.sum(np.abs(substitute(unit))))
        unit[j] = 0.0
    if not norm_k * norm_inverse <= condition_limit:  # NaN (an overflowed inverse) included
        return np.zeros(size), False, False, 0.0

    u = substitute(w)
    within = True
    for i in range(size):
        within = within and lower[i] - bound_tol <= u[i] <= upper[i] + bound_tol
    residual = 0.0
    w_norm = 0.0
    u_norm = 0.0
    k_norm = 0.0
    for r in range(size):
        produced = 0.0
        for i in range(size):
            produced += K[r, i] * u[i]
            k_norm += K[r, i] ** 2
        residual += (produced - w[r]) ** 2
        w_norm += w[r] ** 2
        u_norm += u[r] ** 2
    residual = np.sqrt(residual)
    feasible = within and residual <= wrench_rtol * (np.sqrt(w_norm) + np.sqrt(k_norm) * np.sqrt(u_norm))
    return u, True, feasible, residual


@numba.njit(cache=True, nogil=True, error_model="numpy")
def solve_batch(K, w, lower, upper, bound_tol, condition_limit, wrench_rtol):  # pragma: no cover (compiled)
    """:func:`solve` on each pose of K (N, k, k) and w (N, k): (u, regular, feasible, residual)."""
    count = K.shape[0]
    u = np.zeros((count, K.shape[1]))
    regular = np.zeros(count, dtype=np.bool_)
    feasible = np.zeros(count, dtype=np.bool_)
    residual = np.zeros(count)
    for k in range(count):
        u[k], regular[k], feasible[k], residual[k] = solve(
            K[k], w[k], lower, upper, bound_tol, condition_limit, wrench_rtol)
    return u, regular, feasible, residual


numba.config.CACHE_DIR = _previous_cache_dir  # type: ignore[attr-defined]
