"""cs_boxqp, model predictive control's bound-constrained QP solver (boxqp.c), against two
independent solvers on random problems: DAQP (a dual active-set method) and SciPy's
bounded-variable least squares (BVLS, on the Cholesky factor of the same Hessian), and the
KKT conditions of its answer checked from H, g and the bounds alone."""

from __future__ import annotations

import daqp
import numpy as np
import pytest
import scipy.linalg
import scipy.optimize

from cablesim.native import calls, structs

PROBLEMS = 2000


def random_problem(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A positive definite H of size 1-40 with a condition number up to 1e6, g, and bounds:
    some infinite, some equal, most finite, so that the optimum has bounds at both sides."""
    d = int(rng.integers(1, 41))
    q, _ = np.linalg.qr(rng.standard_normal((d, d)))
    eigenvalues = np.logspace(0, rng.uniform(0, 6), d)
    hessian = (q * eigenvalues) @ q.T
    hessian = 0.5 * (hessian + hessian.T)
    gradient = rng.standard_normal(d) * eigenvalues.max() * rng.uniform(0.1, 3)
    lower = rng.uniform(-2, 0, d)
    upper = lower + rng.uniform(0, 3, d)
    lower[rng.random(d) < 0.1] = -np.inf
    upper[rng.random(d) < 0.1] = np.inf
    equal = rng.random(d) < 0.05
    upper[equal] = lower[equal] = np.where(np.isfinite(lower[equal]), lower[equal], 0.0)
    return hessian, gradient, lower, upper


def by_daqp(hessian, gradient, lower, upper) -> np.ndarray:
    d = gradient.size
    x, _, exitflag, _ = daqp.solve(hessian.copy(), gradient.copy(), np.zeros((0, d)),
                                   np.ascontiguousarray(upper), np.ascontiguousarray(lower),
                                   np.zeros(d, dtype=np.intc), primal_tol=1e-12)
    assert exitflag > 0
    return np.asarray(x)


def by_bvls(hessian, gradient, lower, upper) -> np.ndarray:
    """½ xᵀ H x + gᵀ x = ½ |R x + R⁻ᵀ g|² + const with H = Rᵀ R, over the variables whose
    bounds differ (BVLS takes no equal bounds: those are substituted)."""
    x = lower.copy()
    rest = lower < upper
    if rest.any():
        reduced = gradient[rest] + hessian[np.ix_(rest, ~rest)] @ x[~rest]
        factor = scipy.linalg.cholesky(hessian[np.ix_(rest, rest)])
        target = -scipy.linalg.solve_triangular(factor, reduced, trans="T")
        x[rest] = scipy.optimize.lsq_linear(factor, target, bounds=(lower[rest], upper[rest]), method="bvls",
                                            tol=1e-15, lsq_solver="exact").x
    return x


def scale(hessian, gradient, x) -> float:
    return 1.0 + float(np.abs(gradient).max() + np.abs(hessian).max() * np.abs(x).max())


def check_kkt(hessian, gradient, lower, upper, result) -> None:
    """Feasible, stationary on the free variables, the multipliers of the right sign on the
    bounds held (≥ 0 at lo, ≤ 0 at hi): the optimum of a convex QP, whatever solved it."""
    x = result.x
    size = scale(hessian, gradient, x)
    assert np.all(x >= lower) and np.all(x <= upper)
    grad = hessian @ x + gradient
    at_lower = result.active == -1
    at_upper = result.active == 1
    free = ~(at_lower | at_upper)
    assert np.all(x[at_lower] == lower[at_lower]) and np.all(x[at_upper] == upper[at_upper])
    assert np.abs(grad[free]).max(initial=0.0) <= 1e-9 * size
    distinct = lower < upper
    assert np.all(grad[at_lower & distinct] >= -1e-9 * size)
    assert np.all(grad[at_upper & distinct] <= 1e-9 * size)
    np.testing.assert_allclose(result.multipliers[~free], grad[~free], rtol=0, atol=1e-9 * size)
    assert np.all(result.multipliers[free] == 0.0)


def test_random_problems_against_daqp_bvls_and_kkt():
    rng = np.random.default_rng(20261225)
    worst_daqp = worst_bvls = 0.0
    bounded = 0
    for _ in range(PROBLEMS):
        hessian, gradient, lower, upper = random_problem(rng)
        result = calls.boxqp(hessian, gradient, lower, upper)
        assert result.solved
        check_kkt(hessian, gradient, lower, upper, result)
        size = 1.0 + np.abs(result.x).max()
        worst_daqp = max(worst_daqp, np.abs(result.x - by_daqp(hessian, gradient, lower, upper)).max() / size)
        worst_bvls = max(worst_bvls, np.abs(result.x - by_bvls(hessian, gradient, lower, upper)).max() / size)
        bounded += int(np.any(result.active != 0))
    assert worst_daqp <= 1e-9 and worst_bvls <= 1e-9, (worst_daqp, worst_bvls)
    assert bounded > PROBLEMS // 2  # most problems have bounds at their optimum


def test_warm_start_from_the_optimum_ends_in_one_solve():
    rng = np.random.default_rng(7)
    for _ in range(200):
        hessian, gradient, lower, upper = random_problem(rng)
        cold = calls.boxqp(hessian, gradient, lower, upper)
        warm = calls.boxqp(hessian, gradient, lower, upper, cold.active, cold.x)
        assert warm.solved and warm.iterations == 1
        np.testing.assert_allclose(warm.x, cold.x, rtol=0, atol=1e-10 * scale(hessian, gradient, cold.x))


def test_unconstrained_is_the_newton_point():
    rng = np.random.default_rng(3)
    hessian, gradient, _, _ = random_problem(rng)
    d = gradient.size
    result = calls.boxqp(hessian, gradient, np.full(d, -np.inf), np.full(d, np.inf))
    np.testing.assert_allclose(result.x, np.linalg.solve(hessian, -gradient), rtol=1e-9, atol=1e-12)
    assert result.iterations == 1 and not result.active.any()


def test_failures_are_reported():
    indefinite = np.diag([1.0, -1.0])
    assert not calls.boxqp(indefinite, np.zeros(2), np.full(2, -np.inf), np.full(2, np.inf)).solved
    assert not calls.boxqp(np.eye(2), np.zeros(2), np.array([1.0, 0.0]), np.array([0.0, 1.0])).solved
    with pytest.raises(ValueError, match="hessian must be square"):
        calls.boxqp(np.eye(structs.MPC_MAX_VARIABLES + 1), np.zeros(structs.MPC_MAX_VARIABLES + 1),
                    np.zeros(structs.MPC_MAX_VARIABLES + 1), np.ones(structs.MPC_MAX_VARIABLES + 1))
