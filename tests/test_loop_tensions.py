"""The loop's tension distribution in C (cablesim/native/csrc/tensions.c) against
cablesim.tensions.distribute:
the QP's dual active-set method against DAQP, its infeasible fallback against scipy's
bounded least squares, Pott's closed form against the NumPy one, on seeded random problems
with bounds active, inactive and out of reach."""

from __future__ import annotations

import numpy as np
import pytest

from cablesim.native import calls
from cablesim.tensions.distribute import distribute_tensions

TOLERANCE = 1e-9


def c_distribute(method: str, K, w, lower, upper, fixed=None):
    status, u, feasible, iterations = calls.distribute(method, K, w, lower, upper, fixed)
    assert status == 0
    return u, feasible, iterations


def problems(count: int, seed: int):
    """(K, w, lower, upper): random structure matrices of 7 … 12 cables, wrenches made by
    tensions inside the limits (feasible) or reaching a third beyond them."""
    rng = np.random.default_rng(seed)
    for trial in range(count):
        n = int(rng.integers(7, 13))
        K = rng.normal(size=(6, n))
        lower = np.full(n, 1.0) if trial % 2 else rng.uniform(0.0, 5.0, n)
        upper = lower + rng.uniform(5.0, 50.0, n)
        reach = 0.3 * (upper - lower) * (trial % 3 == 0)
        yield K, K @ rng.uniform(lower - reach, upper + reach), lower, upper


def test_the_qp_is_daqps_optimum_and_its_fallback_the_nearest_wrench():
    feasible = active = infeasible = 0
    for K, w, lower, upper in problems(1500, seed=11):
        expected = distribute_tensions(K, w, lower, upper, method="qp")
        u, ok, _ = c_distribute("qp", K, w, lower, upper)
        assert ok == expected.feasible
        assert np.all(u >= lower) and np.all(u <= upper)
        if ok:
            feasible += 1
            at_bound = np.isclose(u, lower, rtol=0, atol=1e-9) | np.isclose(u, upper, rtol=0, atol=1e-9)
            active += bool(at_bound.any())
            assert np.abs(u - expected.tensions).max() <= TOLERANCE * np.abs(expected.tensions).max()
        else:
            # The nearest wrench within reach is unique (a projection onto a convex set), the
            # tensions producing it generically too.
            infeasible += 1
            scale = np.linalg.norm(w)
            assert np.linalg.norm(K @ u - K @ expected.tensions) <= TOLERANCE * scale
            assert np.linalg.norm(K @ u - w) <= np.linalg.norm(K @ expected.tensions - w) + TOLERANCE * scale
    assert feasible > 1000 and active > 400 and infeasible > 200  # every branch was exercised


def test_the_closed_form_is_potts_as_numpy_computes_it():
    for K, w, lower, upper in problems(1500, seed=12):
        expected = distribute_tensions(K, w, lower, upper, method="closed-form")
        u, ok, solves = c_distribute("closed-form", K, w, lower, upper)
        assert ok == expected.feasible and solves == expected.iterations
        # Each cable fixed at a bound removes a column: the later solves are as well
        # conditioned as the cables left, so the tolerance follows their conditioning.
        free = ~(np.isclose(u, lower, rtol=0, atol=1e-12) | np.isclose(u, upper, rtol=0, atol=1e-12))
        condition = np.linalg.cond(K[:, free]) if free.sum() >= 6 else np.linalg.cond(K)
        scale = condition**2 * np.abs(expected.tensions).max()
        assert np.abs(u - expected.tensions).max() <= TOLERANCE * scale


def test_the_exact_solve_is_the_solve_as_it_is():
    rng = np.random.default_rng(13)
    for _ in range(200):
        K, w = rng.normal(size=(6, 6)), rng.normal(size=6) * 50
        u, ok, _ = c_distribute("exact", K, w, np.zeros(6), np.full(6, 30.0))
        expected = np.linalg.solve(K, w)
        np.testing.assert_allclose(u, expected, rtol=1e-9, atol=1e-9 * np.abs(expected).max())
        assert ok == bool(np.all(expected >= 0) and np.all(expected <= 30.0))


@pytest.mark.parametrize("method", ["closed-form", "qp"])
def test_a_cable_known_broken_carries_nothing_and_the_others_take_its_share(method):
    """With cable 3 left out, the distribution is that of the robot without it."""
    for K, w, lower, upper in problems(200, seed=14):
        fixed = np.zeros(K.shape[1], dtype=bool)
        fixed[3] = True
        u, ok, _ = c_distribute(method, K, w, lower, upper, fixed)
        rest = ~fixed
        expected = distribute_tensions(K[:, rest], w, lower[rest], upper[rest], method=method)
        assert u[3] == 0.0 and ok == expected.feasible
        if ok:
            np.testing.assert_allclose(u[rest], expected.tensions, rtol=1e-7, atol=1e-7)
