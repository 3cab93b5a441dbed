"""Tension distribution: correctness against independent references (linprog, KKT, geometry)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linprog

from cablesim.tensions.distribute import (
    METHODS,
    TensionResult,
    distribute_tensions,
    distribute_tensions_batch,
)
from tests import samples

CABLE_COUNTS = (6, 7, 8, 12)
MIDDLE_METHODS = ("exact", "closed-form", "qp")  # the methods whose answer aims at the middle of the limits
# An LP margin closer than this (in N) to zero is a border case where both answers are right.
BORDER_MARGIN = 1e-7


def methods_for(n: int) -> tuple[str, ...]:
    return METHODS if n == 6 else tuple(m for m in METHODS if m != "exact")


def random_bounds(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    return rng.uniform(1.0, 10.0, n), rng.uniform(150.0, 300.0, n)


def feasible_problem(rng: np.random.Generator, n: int, near_bounds: bool = True):
    """Full-row-rank K and the wrench of tensions strictly inside random bounds.

    With ``near_bounds`` about half the tensions are within 1 % of a bound, so that the
    bounds bite for most problems.
    """
    K = rng.normal(size=(6, n))
    lower, upper = random_bounds(rng, n)
    fraction = rng.uniform(0.01, 0.99, n)
    if near_bounds:
        fraction = np.where(rng.random(n) < 0.5, rng.choice([0.01, 0.99], n), fraction)
    u_true = lower + (upper - lower) * fraction
    return K, K @ u_true, lower, upper, u_true


def straddling_problem(rng: np.random.Generator, n: int):
    """The wrench of tensions spread around the middle of the bounds, often beyond them."""
    K = rng.normal(size=(6, n))
    lower, upper = random_bounds(rng, n)
    spread = rng.uniform(0.7, 2.5) * rng.uniform(-1.0, 1.0, n)
    u = 0.5 * (lower + upper) + 0.5 * (upper - lower) * spread
    return K, K @ u, lower, upper


def middle_solution(K, wrench, lower, upper) -> np.ndarray:
    """Minimum-norm deviation from the middle of the bounds meeting the wrench, bounds ignored."""
    middle = 0.5 * (lower + upper)
    return middle + np.linalg.pinv(K) @ (wrench - K @ middle)


def strictly_inside(u, lower, upper, margin: float = 1e-6) -> bool:
    return bool(np.all(u > lower + margin) and np.all(u < upper - margin))


def lp_margin(K, wrench, lower, upper) -> float:
    """Largest t with K u = wrench and lower + t <= u <= upper - t: feasible iff t >= 0."""
    n = K.shape[1]
    identity = np.eye(n)
    result = linprog(
        c=np.r_[np.zeros(n), -1.0],
        A_ub=np.block([[-identity, np.ones((n, 1))], [identity, np.ones((n, 1))]]),
        b_ub=np.r_[-lower, upper],
        A_eq=np.hstack([K, np.zeros((6, 1))]),
        b_eq=wrench,
        bounds=[(None, None)] * (n + 1),
        method="highs",
    )
    assert result.status == 0, result.message
    return float(-result.fun)


def assert_admissible(result: TensionResult, K, wrench, lower, upper) -> None:
    """The answer is within bounds (exact: the solve as it is) and its reported residual is
    the true one."""
    u = result.tensions
    if result.method == "exact":
        np.testing.assert_allclose(u, np.linalg.solve(K, wrench), rtol=1e-9, atol=1e-9 * np.abs(u).max())
    else:
        assert np.all(u >= lower) and np.all(u <= upper)
    assert result.wrench_residual == pytest.approx(np.linalg.norm(K @ u - wrench), abs=1e-9)


def assert_meets_wrench(result: TensionResult, K, wrench, lower, upper) -> None:
    assert result.feasible
    assert_admissible(result, K, wrench, lower, upper)
    assert np.linalg.norm(K @ result.tensions - wrench) <= 1e-9 * np.linalg.norm(wrench)


def cost(u, lower, upper) -> float:
    return float(np.sum((u - 0.5 * (lower + upper)) ** 2))


# --- feasible problems --------------------------------------------------------------------


@pytest.mark.parametrize("n", CABLE_COUNTS)
def test_feasible_problems_are_solved_by_complete_methods(n):
    rng = np.random.default_rng(100 + n)
    for _ in range(40):
        K, wrench, lower, upper, u_true = feasible_problem(rng, n)
        for method in ("exact", "qp", "min-2-norm") if n == 6 else ("qp", "min-2-norm"):
            result = distribute_tensions(K, wrench, lower, upper, method=method)
            assert result.method == method
            assert_meets_wrench(result, K, wrench, lower, upper)
            if n == 6:  # the solution is unique
                np.testing.assert_allclose(result.tensions, u_true, rtol=1e-9)


@pytest.mark.parametrize("n", CABLE_COUNTS)
def test_every_method_returns_the_middle_solution_when_it_is_inside(n):
    """With u = u_m + K^T y, u is the middle solution itself: all methods must return it."""
    rng = np.random.default_rng(200 + n)
    for _ in range(40):
        K = rng.normal(size=(6, n))
        lower, upper = random_bounds(rng, n)
        middle = 0.5 * (lower + upper)
        offset = K.T @ rng.normal(size=6)
        room = np.min((upper - lower) / 2 / np.maximum(np.abs(offset), 1e-12))
        u_true = middle + rng.uniform(0.1, 0.95) * room * offset
        wrench = K @ u_true
        for method in set(methods_for(n)) & set(MIDDLE_METHODS):
            result = distribute_tensions(K, wrench, lower, upper, method=method)
            assert_meets_wrench(result, K, wrench, lower, upper)
            np.testing.assert_allclose(result.tensions, u_true, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("n", (7, 8, 12))
def test_closed_form_solves_many_problems_by_fixing_cables(n):
    """Feasible problems whose middle solution violates a bound: valid whenever it succeeds."""
    rng = np.random.default_rng(300 + n)
    solved_with_fixing = 0
    for _ in range(60):
        K, wrench, lower, upper, _ = feasible_problem(rng, n)
        result = distribute_tensions(K, wrench, lower, upper, method="closed-form")
        assert_admissible(result, K, wrench, lower, upper)
        if result.feasible:
            assert_meets_wrench(result, K, wrench, lower, upper)
            if not strictly_inside(middle_solution(K, wrench, lower, upper), lower, upper, 0.0):
                solved_with_fixing += 1
    assert solved_with_fixing >= 20


# --- feasibility against a linear program -------------------------------------------------


@pytest.mark.parametrize("n", CABLE_COUNTS)
def test_feasibility_agrees_with_linear_program(n):
    rng = np.random.default_rng(400 + n)
    verdicts = {True: 0, False: 0}
    for _ in range(60):
        K, wrench, lower, upper = straddling_problem(rng, n)
        margin = lp_margin(K, wrench, lower, upper)
        if abs(margin) < BORDER_MARGIN:
            continue
        lp_feasible = margin > 0
        verdicts[lp_feasible] += 1
        complete = ("qp", "min-2-norm", "min-1-norm", "min-inf-norm")
        for method in ("exact", *complete) if n == 6 else complete:
            result = distribute_tensions(K, wrench, lower, upper, method=method)
            assert result.feasible == lp_feasible, (method, margin)
            assert_admissible(result, K, wrench, lower, upper)
        closed_form = distribute_tensions(K, wrench, lower, upper, method="closed-form")
        assert_admissible(closed_form, K, wrench, lower, upper)
        if closed_form.feasible:
            assert lp_feasible, margin
        if strictly_inside(middle_solution(K, wrench, lower, upper), lower, upper):
            assert closed_form.feasible
    assert verdicts[True] >= 10 and verdicts[False] >= 10, verdicts


@pytest.mark.parametrize("n", (6, 8, 12))
def test_infeasible_qp_answer_is_nearest_admissible_wrench(n):
    """Optimality of min ||K u - w|| within bounds: the gradient points out of the box."""
    rng = np.random.default_rng(500 + n)
    for _ in range(20):
        K, wrench, lower, upper, _ = feasible_problem(rng, n)
        wrench = 5.0 * wrench
        result = distribute_tensions(K, wrench, lower, upper, method="qp")
        assert not result.feasible
        assert_admissible(result, K, wrench, lower, upper)
        u = result.tensions
        gradient = K.T @ (K @ u - wrench)
        tol = 1e-7 * np.linalg.norm(K) ** 2 * np.linalg.norm(u)
        at_lower, at_upper = u <= lower + 1e-9, u >= upper - 1e-9
        free = ~at_lower & ~at_upper
        assert np.all(np.abs(gradient[free]) <= tol)
        assert np.all(gradient[at_lower] >= -tol) and np.all(gradient[at_upper] <= tol)


def test_singular_structure_matrix_is_infeasible_not_an_error():
    rng = np.random.default_rng(600)
    lower, upper = random_bounds(rng, 6)
    K = rng.normal(size=(6, 6))
    K[:, 5] = K[:, 4]
    u_true = 0.5 * (lower + upper)
    for method in METHODS:
        result = distribute_tensions(K, K @ u_true + [1, 0, 0, 0, 0, 0], lower, upper, method)
        assert not result.feasible and result.singular == (method == "exact")
        if method != "exact":
            assert np.all(result.tensions >= lower) and np.all(result.tensions <= upper)
    # "exact" declines a singular K even when the wrench could be met, with the least-squares
    # tensions as they are.
    declined = distribute_tensions(K, K @ u_true, lower, upper, "exact")
    assert declined.singular and not declined.feasible
    np.testing.assert_allclose(declined.tensions, np.linalg.lstsq(K, K @ u_true, rcond=1e-10)[0], rtol=1e-9)
    K8 = rng.normal(size=(6, 8))
    K8[5] = 0.0  # no cable produces the last wrench component
    lower8, upper8 = random_bounds(rng, 8)
    for method in ("closed-form", "qp"):
        result = distribute_tensions(K8, np.ones(6), lower8, upper8, method)
        assert not result.feasible
        assert np.all(result.tensions >= lower8) and np.all(result.tensions <= upper8)


def test_exact_treats_ill_conditioned_structure_matrix_as_singular():
    """Documented limit: condition number 1e10. Below it the solve is used, above it not."""
    rng = np.random.default_rng(650)
    lower, upper = np.full(6, 5.0), np.full(6, 200.0)
    rotation_left, _ = np.linalg.qr(rng.normal(size=(6, 6)))
    rotation_right, _ = np.linalg.qr(rng.normal(size=(6, 6)))
    u_true = rng.uniform(50.0, 150.0, 6)
    for condition, regular in ((1e6, True), (1e12, False)):
        K = rotation_left @ np.diag(np.geomspace(1.0, 1.0 / condition, 6)) @ rotation_right
        result = distribute_tensions(K, K @ u_true, lower, upper, method="exact")
        assert result.feasible == regular and result.singular == (not regular), condition
        if regular:
            np.testing.assert_allclose(result.tensions, u_true, rtol=1e-6)


def test_exact_condition_limit_is_the_1_norm_condition_number():
    """The compiled solve computes ‖K‖₁‖K⁻¹‖₁ exactly: matrices whose 1-norm condition
    number (NumPy's, from the SVD-free inverse) sits 1 % either side of the limit fall on
    the documented sides of it."""
    from cablesim.checks import EXACT_CONDITION_LIMIT

    rng = np.random.default_rng(651)
    lower, upper = np.full(6, -1e12), np.full(6, 1e12)
    tested = 0
    for _ in range(20):
        left, _ = np.linalg.qr(rng.normal(size=(6, 6)))
        right, _ = np.linalg.qr(rng.normal(size=(6, 6)))
        base = left @ np.diag(np.geomspace(1.0, 1e-9, 6)) @ right
        cond = np.linalg.cond(base, 1)
        for side, regular in ((0.99, True), (1.01, False)):
            # scaling the smallest singular value scales the condition number nearly in proportion
            K = left @ np.diag(np.r_[np.geomspace(1.0, 1e-9, 6)[:5],
                                     1e-9 * cond / (side * EXACT_CONDITION_LIMIT)]) @ right
            if (np.linalg.cond(K, 1) <= EXACT_CONDITION_LIMIT) != regular:
                continue  # the proportional guess missed this side: not a test point
            w = K @ rng.uniform(-1.0, 1.0, 6)
            assert distribute_tensions(K, w, lower, upper, "exact").feasible == regular, (cond, side)
            tested += 1
    assert tested >= 30


def test_exact_matches_numpy_solve_for_any_array_layout():
    """The compiled solve against np.linalg.solve, on C- and Fortran-ordered and strided K."""
    rng = np.random.default_rng(652)
    lower, upper = np.full(6, -1e6), np.full(6, 1e6)
    for _ in range(50):
        K = rng.normal(size=(6, 6))
        w = rng.normal(size=6)
        expected = np.linalg.solve(K, w)
        for layout in (K, np.asfortranarray(K), np.repeat(K, 2, axis=1)[:, ::2]):
            result = distribute_tensions(layout, w, lower, upper, "exact")
            assert result.feasible
            np.testing.assert_allclose(result.tensions, expected, rtol=1e-9, atol=1e-12)
            assert result.wrench_residual == pytest.approx(np.linalg.norm(K @ result.tensions - w), abs=1e-12)


# --- optimality of the QP -------------------------------------------------------------------


@pytest.mark.parametrize("n", (7, 8, 12))
def test_qp_answer_satisfies_kkt_conditions(n):
    """u - u_m = K^T lam + mu, mu >= 0 on active lower, <= 0 on active upper, 0 elsewhere."""
    rng = np.random.default_rng(700 + n)
    problems_with_active_bounds = 0
    for _ in range(40):
        K, wrench, lower, upper, _ = feasible_problem(rng, n)
        u = distribute_tensions(K, wrench, lower, upper, method="qp").tensions
        deviation = u - 0.5 * (lower + upper)
        at_lower = u - lower <= 1e-7
        at_upper = upper - u <= 1e-7
        active = np.flatnonzero(at_lower | at_upper)
        problems_with_active_bounds += active.size > 0
        basis = np.hstack([K.T, np.eye(n)[:, active]])
        multipliers = np.linalg.lstsq(basis, deviation, rcond=None)[0]
        assert np.linalg.norm(basis @ multipliers - deviation) <= 1e-8 * np.linalg.norm(u)
        mu = multipliers[6:]
        assert np.all(mu[at_lower[active]] >= -1e-8)
        assert np.all(mu[at_upper[active]] <= 1e-8)
    assert problems_with_active_bounds >= 20


@pytest.mark.parametrize("n", (7, 8, 12))
def test_min_2_norm_answer_satisfies_kkt_conditions_above_the_floor(n):
    """W u = K^T lam + mu, mu >= 0 on active lower (the floor), <= 0 on active upper, 0 elsewhere."""
    rng = np.random.default_rng(750 + n)
    floor_active = 0
    for _ in range(40):
        K, wrench, lower, upper, _ = feasible_problem(rng, n, near_bounds=False)
        floor = rng.uniform(10.0, 30.0)  # above every lower limit
        weights = rng.uniform(0.2, 5.0, n)
        result = distribute_tensions(K, wrench, lower, upper, method="min-2-norm", floor=floor,
                                     weights=weights)
        floored = np.maximum(lower, floor)
        if not result.feasible:  # the floor may leave no admissible tensions
            assert lp_margin(K, wrench, floored, upper) < BORDER_MARGIN
            continue
        u = result.tensions
        assert np.all(u >= floored)
        at_lower = u - floored <= 1e-7
        at_upper = upper - u <= 1e-7
        floor_active += bool(np.any(at_lower & (floored > lower)))
        active = np.flatnonzero(at_lower | at_upper)
        basis = np.hstack([K.T, np.eye(n)[:, active]])
        multipliers = np.linalg.lstsq(basis, weights * u, rcond=None)[0]
        assert np.linalg.norm(basis @ multipliers - weights * u) <= 1e-8 * np.linalg.norm(weights * u)
        mu = multipliers[6:]
        assert np.all(mu[at_lower[active]] >= -1e-8)
        assert np.all(mu[at_upper[active]] <= 1e-8)
    assert floor_active >= 10


def test_min_2_norm_gives_smaller_tensions_than_the_middle_when_limits_are_far_above_the_load():
    rng = np.random.default_rng(760)
    K = rng.normal(size=(6, 8))
    wrench = K @ rng.uniform(20.0, 30.0, 8)  # a load of tens of N on limits of 5 kN
    smallest = distribute_tensions(K, wrench, 0.0, 5000.0, method="min-2-norm", floor=10.0)
    middle = distribute_tensions(K, wrench, 0.0, 5000.0, method="qp")
    assert smallest.feasible and middle.feasible
    assert np.all(smallest.tensions >= 10.0)
    assert np.linalg.norm(smallest.tensions) < 0.1 * np.linalg.norm(middle.tensions)


def test_the_floor_raises_every_methods_lower_limit():
    rng = np.random.default_rng(770)
    K, wrench, lower, upper, _ = feasible_problem(rng, 8)
    for method in ("closed-form", "qp", "min-2-norm"):
        plain = distribute_tensions(K, wrench, lower, upper, method=method)
        floor = plain.tensions.min() + 1.0
        floored = distribute_tensions(K, wrench, lower, upper, method=method, floor=floor)
        same = distribute_tensions(K, wrench, np.maximum(lower, floor), upper, method=method)
        np.testing.assert_array_equal(floored.tensions, same.tensions)
        assert floored.tensions.min() >= floor


def test_weights_shift_the_min_2_norm_away_from_costly_cables():
    rng = np.random.default_rng(780)
    K, wrench, lower, upper, _ = feasible_problem(rng, 8, near_bounds=False)
    plain = distribute_tensions(K, wrench, 0.0, 500.0, method="min-2-norm")
    costly = int(np.argmax(plain.tensions))
    weights = np.ones(8)
    weights[costly] = 10.0
    weighted = distribute_tensions(K, wrench, 0.0, 500.0, method="min-2-norm", weights=weights)
    assert weighted.feasible and weighted.tensions[costly] < 0.9 * plain.tensions[costly]
    batch = distribute_tensions_batch(np.stack([K, K]), wrench, 0.0, 500.0, method="min-2-norm",
                                      weights=weights)
    np.testing.assert_array_equal(batch.tensions[1], weighted.tensions)


@pytest.mark.parametrize("n", (7, 8))
def test_min_1_norm_is_the_least_total_tension_of_every_vertex(n):
    rng = np.random.default_rng(790 + n)
    for _ in range(20):
        K, wrench, lower, upper, _ = feasible_problem(rng, n)
        result = distribute_tensions(K, wrench, lower, upper, method="min-1-norm")
        assert_meets_wrench(result, K, wrench, lower, upper)
        least = min(u.sum() for u in samples.tension_vertices(K, wrench, lower, upper))
        assert result.tensions.sum() == pytest.approx(least, rel=1e-9)


@pytest.mark.parametrize("n", (7, 8, 12))
def test_min_inf_norm_is_the_lowest_ceiling_the_qp_finds_feasible(n):
    """The least largest tension, by bisection on a ceiling s with the QP deciding whether
    tensions within [lower, min(upper, s)] exist."""
    rng = np.random.default_rng(800 + n)
    for _ in range(10):
        K, wrench, lower, upper, _ = feasible_problem(rng, n)
        result = distribute_tensions(K, wrench, lower, upper, method="min-inf-norm")
        assert_meets_wrench(result, K, wrench, lower, upper)
        low, high = lower.max(), upper.max()
        while high - low > 1e-7 * high:
            ceiling = 0.5 * (low + high)
            if distribute_tensions(K, wrench, lower, np.minimum(upper, ceiling), method="qp").feasible:
                high = ceiling
            else:
                low = ceiling
        assert result.tensions.max() == pytest.approx(high, rel=1e-6)


def dual_optimum(K, wrench, lower, upper, largest: bool) -> float:
    """The optimum of the linear program's dual, by HiGHS: max w^T y + lower^T a - upper^T b
    s.t. K^T y + a - b = 1 (the 1-norm), or K^T y + a - b - mu = 0 with sum(mu) = 1 (the
    ∞-norm, mu the ceilings' multipliers); a, b, mu >= 0. By strong duality the least total
    (largest) tension."""
    n = K.shape[1]
    identity = np.eye(n)
    objective = -np.r_[wrench, lower, -upper]
    A_eq, b_eq = np.hstack([K.T, identity, -identity]), np.ones(n)
    if largest:
        objective = np.r_[objective, np.zeros(n)]
        A_eq = np.vstack([np.hstack([A_eq, -identity]), np.r_[np.zeros(6 + 2 * n), np.ones(n)]])
        b_eq = np.r_[np.zeros(n), 1.0]
    bounds = [(None, None)] * 6 + [(0, None)] * (len(objective) - 6)
    result = linprog(objective, A_eq=A_eq, b_eq=b_eq, bounds=bounds, method="highs")
    assert result.status == 0, result.message
    return float(-result.fun)


@pytest.mark.parametrize("method", ["min-1-norm", "min-inf-norm"])
def test_the_linear_programs_optimum_is_that_of_their_dual(method):
    """On problems of 7 … 12 cables with bounds active, the least total (largest) tension
    is the optimum of the dual program, to 1e-9: optimal, whatever the second stage does."""
    rng = np.random.default_rng(830 + (method == "min-inf-norm"))
    for k in range(150):
        n = int(rng.integers(7, 13))
        K, wrench, lower, upper, _ = feasible_problem(rng, n, near_bounds=k % 2 == 0)
        result = distribute_tensions(K, wrench, lower, upper, method=method)
        assert_meets_wrench(result, K, wrench, lower, upper)
        largest = method == "min-inf-norm"
        value = result.tensions.max() if largest else result.tensions.sum()
        assert value == pytest.approx(dual_optimum(K, wrench, lower, upper, largest), rel=1e-9)


@pytest.mark.parametrize("method", ["min-1-norm", "min-inf-norm"])
def test_the_second_stage_is_the_least_2_norm_on_the_optimal_face(method):
    """Where a whole region of tensions is optimal (tests/samples.py builds its bounds), the
    answer is min-2-norm's (DAQP) on that region, and the same whichever vertex HiGHS meets
    first: with the cables in another order, the answer is the same tensions reordered."""
    rng = np.random.default_rng(840 + (method == "min-inf-norm"))
    moved = 0
    for _ in range(100):
        n = int(rng.integers(7, 13))
        K, wrench, lower, upper, face_upper = samples.wide_optimal_face(rng, n, method == "min-inf-norm")
        result = distribute_tensions(K, wrench, lower, upper, method=method)
        least = distribute_tensions(K, wrench, lower, face_upper, method="min-2-norm")
        assert result.feasible and least.feasible
        scale = np.abs(least.tensions).max()
        np.testing.assert_allclose(result.tensions, least.tensions, rtol=0, atol=1e-9 * scale)
        order = rng.permutation(n)
        reordered = distribute_tensions(K[:, order], wrench, lower[order], upper[order], method=method)
        np.testing.assert_allclose(reordered.tensions, result.tensions[order], rtol=0, atol=1e-9 * scale)
        vertex = linprog(*lp_of(K, wrench, lower, upper, method), method="highs-ds").x[:n]
        moved += np.abs(vertex - least.tensions).max() > 1e-3 * scale  # the second stage did work
    assert moved > 50


def lp_of(K, wrench, lower, upper, method):
    """linprog's (c, A_ub, b_ub, A_eq, b_eq, bounds) for the primal program of ``method``."""
    n = K.shape[1]
    if method == "min-1-norm":
        return np.ones(n), None, None, K, wrench, np.column_stack([lower, upper])
    return (np.r_[np.zeros(n), 1.0], np.hstack([np.eye(n), -np.ones((n, 1))]), np.zeros(n),
            np.hstack([K, np.zeros((6, 1))]), wrench, [*zip(lower, upper, strict=True), (None, None)])


def test_closed_form_and_qp_coincide_without_fixing_and_qp_is_never_worse():
    rng = np.random.default_rng(800)
    coincide = qp_better_or_equal = 0
    for k in range(300):
        n = (7, 8, 12)[k % 3]
        K, wrench, lower, upper, _ = feasible_problem(rng, n, near_bounds=k % 2 == 0)
        closed_form = distribute_tensions(K, wrench, lower, upper, method="closed-form")
        qp = distribute_tensions(K, wrench, lower, upper, method="qp")
        if not (closed_form.feasible and qp.feasible):
            continue
        if strictly_inside(middle_solution(K, wrench, lower, upper), lower, upper):
            np.testing.assert_allclose(closed_form.tensions, qp.tensions, rtol=0, atol=1e-8)
            coincide += 1
        else:
            assert cost(qp.tensions, lower, upper) <= cost(closed_form.tensions, lower, upper) * (
                1 + 1e-9
            )
            qp_better_or_equal += 1
    assert coincide >= 20 and qp_better_or_equal >= 20, (coincide, qp_better_or_equal)


# --- continuity along a smooth path ---------------------------------------------------------


def _box_corners(half_sizes) -> np.ndarray:
    signs = np.array([[sx, sy, sz] for sz in (1, -1) for sy in (1, -1) for sx in (1, -1)])
    return signs * np.asarray(half_sizes)


BASE_ANCHORS = _box_corners([2.0, 1.5, 1.5])
# Crossing the cables of the platform's top and bottom faces makes the robot fully constrained.
PLATFORM_ANCHORS = _box_corners([0.2, 0.15, 0.1])[[1, 0, 3, 2, 6, 7, 4, 5]]


def _rotation(axis: int, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    i, j = [a for a in range(3) if a != axis]
    R = np.eye(3)
    R[i, i], R[i, j], R[j, i], R[j, j] = c, -s, s, c
    return R


def structure_matrix_on_path(s: float) -> np.ndarray:
    """K of an 8-cable box robot whose platform circles and wobbles as s goes from 0 to 1."""
    phase = 2 * np.pi * s
    position = 0.3 * np.array([np.cos(phase), 0.8 * np.sin(phase), 0.5 * np.sin(2 * phase)])
    R = _rotation(2, 0.3 * np.sin(phase)) @ _rotation(0, 0.15 * np.cos(phase))
    lever = PLATFORM_ANCHORS @ R.T
    towards_base = BASE_ANCHORS - position - lever
    directions = towards_base / np.linalg.norm(towards_base, axis=1, keepdims=True)
    return np.vstack([directions.T, np.cross(lever, directions).T])


def wrench_on_path(s: float) -> np.ndarray:
    """Weight of a 10 kg platform plus a varying load."""
    phase = 2 * np.pi * s
    c, s_ = np.cos(phase), np.sin(phase)
    return np.array([60 * s_, 30 * c, 98.1 + 60 * c, 0.5 * s_, 0.5, 0.3 * c])


@pytest.mark.parametrize("method", ["closed-form", "qp", "min-2-norm", "barycentre"])
def test_tensions_are_continuous_along_a_smooth_path(method):
    lower, upper = 10.0, 250.0
    max_jump = []
    some_cable_at_bound = False
    for steps in (200, 400, 800):
        path = np.linspace(0.0, 1.0, steps + 1)
        tensions = []
        for s in path:
            K, wrench = structure_matrix_on_path(s), wrench_on_path(s)
            result = distribute_tensions(K, wrench, lower, upper, method=method)
            assert_meets_wrench(result, K, wrench, lower, upper)
            tensions.append(result.tensions)
            middle = middle_solution(K, wrench, np.full(8, lower), np.full(8, upper))
            some_cable_at_bound |= not strictly_inside(middle, lower, upper, 0.0)
        max_jump.append(np.max(np.abs(np.diff(tensions, axis=0))))
    assert some_cable_at_bound  # the path crosses poses where the bounds bite
    for coarse, fine in zip(max_jump, max_jump[1:], strict=False):
        assert 0.4 <= fine / coarse <= 0.6, max_jump


# --- malformed requests ---------------------------------------------------------------------


def _valid_request(n: int = 8) -> dict:
    rng = np.random.default_rng(900)
    K, wrench, lower, upper, _ = feasible_problem(rng, n)
    return {"K": K, "wrench": wrench, "lower": lower, "upper": upper}


def _with_nan(array: np.ndarray, value: float, index) -> np.ndarray:
    array = np.array(array, dtype=float)
    array[index] = value
    return array


BAD_REQUESTS = {
    "K too many rows": ({"K": np.ones((7, 8))}, r"K must have shape \(k, n\) with k ≤ 6 degrees of freedom"),
    "K too few cables": ({"K": np.ones((6, 5))}, r"K must have shape \(k, n\) .* n >= k cables"),
    "wrench not of K's rows": ({"K": np.ones((3, 8))}, r"wrench must have shape \(3,\)"),
    "K one-dimensional": ({"K": np.ones(48)}, r"K must have shape"),
    "wrench wrong shape": ({"wrench": np.ones(5)}, r"wrench must have shape \(6,\)"),
    "lower wrong shape": ({"lower": np.ones(7)}, r"lower must be a scalar or have shape \(8,\)"),
    "upper wrong shape": ({"upper": np.ones((2, 8))}, r"upper must be a scalar or have shape"),
    "K with NaN": ({"K": lambda r: _with_nan(r["K"], np.nan, (2, 3))}, r"K must be finite"),
    "wrench with inf": ({"wrench": lambda r: _with_nan(r["wrench"], np.inf, 1)}, r"wrench must"),
    "lower with NaN": ({"lower": lambda r: _with_nan(r["lower"], np.nan, 0)}, r"lower must be fi"),
    "one lower -inf": ({"lower": lambda r: _with_nan(r["lower"], -np.inf, 5)}, r"lower must be finite"),
    "lower above upper": ({"lower": lambda r: _with_nan(r["lower"], 400.0, 3)}, r"cable 3"),
    "unknown method": ({"method": "pinv"}, r"method must be one of 'exact', 'closed-form', 'qp'"),
    "exact with 8 cables": ({"method": "exact"}, r"method 'exact' needs .*n = 6"),
    "floor above upper": ({"floor": 400.0}, r"floor must not exceed upper: cable 0"),
    "floor with NaN": ({"floor": np.nan}, r"floor must be finite"),
    "weights for qp": ({"method": "qp", "weights": np.ones(8)}, r"weights apply to method 'min-2-norm' only"),
    "weights not positive": ({"method": "min-2-norm", "weights": lambda r: _with_nan(np.ones(8), 0.0, 4)},
                             r"weights must be positive: cable 4"),
    "weights wrong shape": ({"method": "min-2-norm", "weights": np.ones(7)},
                            r"weights must be a scalar or have"),
}


@pytest.mark.parametrize("case", BAD_REQUESTS, ids=list(BAD_REQUESTS))
def test_malformed_requests_raise_value_error_naming_the_argument(case):
    changes, message = BAD_REQUESTS[case]
    request = _valid_request()
    for key, value in changes.items():
        request[key] = value(request) if callable(value) else value
    with pytest.raises(ValueError, match=message):
        distribute_tensions(**request)


def test_malformed_batch_requests_raise_value_error_naming_the_argument():
    request = _valid_request()
    K, wrench, lower, upper = request["K"], request["wrench"], request["lower"], request["upper"]
    stack = np.stack([K, K, K])
    with pytest.raises(ValueError, match=r"K must have shape \(N, k, n\)"):
        distribute_tensions_batch(K, wrench, lower, upper)
    with pytest.raises(ValueError, match=r"wrench must have shape \(3, 6\) or \(6,\)"):
        distribute_tensions_batch(stack, np.ones((2, 6)), lower, upper)
    with pytest.raises(ValueError, match=r"lower must not exceed upper: cable 0"):
        distribute_tensions_batch(stack, wrench, upper + 1.0, upper)
    with pytest.raises(ValueError, match=r"method must be one of"):
        distribute_tensions_batch(stack, wrench, lower, upper, method="lp")


# --- batches ----------------------------------------------------------------------------------


# n = 12: the barycentre's 6-D polytope takes about 10 s, so the slow set has it.
@pytest.mark.parametrize("n", (6, 8, pytest.param(12, marks=pytest.mark.slow)))
def test_batch_answers_equal_single_call_answers(n):
    rng = np.random.default_rng(1000 + n)
    problems = [straddling_problem(rng, n) for _ in range(60)]
    K = np.array([p[0] for p in problems])
    wrench = np.array([p[1] for p in problems])
    K[7, 5] = 0.0  # a singular pose among regular ones
    lower, upper = problems[0][2:]
    for method in methods_for(n):
        batch = distribute_tensions_batch(K, wrench, lower, upper, method=method)
        assert batch.method == method
        assert batch.tensions.shape == (60, n) and batch.feasible.shape == (60,)
        assert 0 < batch.feasible.sum() < 60
        for k in range(60):
            single = distribute_tensions(K[k], wrench[k], lower, upper, method=method)
            assert batch.feasible[k] == single.feasible
            assert batch.iterations[k] == single.iterations
            np.testing.assert_allclose(batch.tensions[k], single.tensions, rtol=1e-10, atol=1e-9)
            assert batch.wrench_residual[k] == pytest.approx(single.wrench_residual, abs=1e-8)


def test_batch_broadcasts_one_wrench_and_scalar_bounds():
    rng = np.random.default_rng(1100)
    K = rng.normal(size=(5, 6, 8))
    wrench = np.array([0.0, 0.0, 98.1, 0.0, 0.0, 0.0])
    batch = distribute_tensions_batch(K, wrench, 5.0, 200.0)
    for k in range(5):
        single = distribute_tensions(K[k], wrench, 5.0, 200.0)
        np.testing.assert_allclose(batch.tensions[k], single.tensions, rtol=1e-10, atol=1e-9)
        assert batch.feasible[k] == single.feasible


@pytest.mark.parametrize("method", ["qp", "min-2-norm"])
def test_batch_takes_a_read_only_broadcast_structure_matrix(method):
    rng = np.random.default_rng(1200)
    K, wrench, lower, upper, _ = feasible_problem(rng, 8)
    batch = distribute_tensions_batch(np.broadcast_to(K, (3, 6, 8)), wrench, lower, upper, method=method)
    single = distribute_tensions(K, wrench, lower, upper, method=method)
    np.testing.assert_array_equal(batch.tensions, np.tile(single.tensions, (3, 1)))
