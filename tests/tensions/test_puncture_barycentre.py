"""The puncture method and the barycentre of the tension polytope
(cablesim/tensions/distribute.py), each against an independent construction: the barycentre
against the polytope's vertices enumerated by brute force (every choice of n - 6 cables at a
bound), then the segment's midpoint (r = n - 6 = 1), the shoelace centroid of their convex hull
(r = 2) or a Monte Carlo mean over the polytope (r = 3); the puncture against its geometric
definition (the first point of the segment from K⁺w to the closed form's answer within the
bounds, found by bisection)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from scipy.optimize import linprog
from scipy.spatial import ConvexHull

import cablesim
from cablesim.analysis.continuity import tension_steps
from cablesim.checks import bound_tolerance
from cablesim.tensions.distribute import distribute_tensions
from tests import samples


def feasible_problem(rng: np.random.Generator, n: int):
    """K, and the wrench of tensions of which about half are within 2 % of a bound, so that
    the bounds bite for most problems (K⁺w leaves them, the polytope is clipped by them)."""
    K = rng.normal(size=(6, n))
    lower, upper = rng.uniform(1.0, 10.0, n), rng.uniform(150.0, 300.0, n)
    fraction = np.where(rng.random(n) < 0.5, rng.choice([0.02, 0.98], n), rng.uniform(0.02, 0.98, n))
    return K, K @ (lower + (upper - lower) * fraction), lower, upper


def infeasible_problem(rng: np.random.Generator, n: int):
    """K and a wrench no tensions within the bounds produce (an LP margin below zero)."""
    while True:
        K = rng.normal(size=(6, n))
        lower, upper = rng.uniform(1.0, 10.0, n), rng.uniform(150.0, 300.0, n)
        w = K @ (0.5 * (lower + upper) + (upper - lower) * rng.uniform(-1.5, 1.5, n))
        if lp_margin(K, w, lower, upper) < -1e-3:
            return K, w, lower, upper


def lp_margin(K, w, lower, upper) -> float:
    """Largest t with K u = w and lower + t <= u <= upper - t: admissible tensions exist iff t >= 0."""
    n = K.shape[1]
    identity, ones = np.eye(n), np.ones((n, 1))
    fit = linprog(np.r_[np.zeros(n), -1.0], A_ub=np.block([[-identity, ones], [identity, ones]]),
                  b_ub=np.r_[-lower, upper], A_eq=np.hstack([K, np.zeros((6, 1))]), b_eq=w,
                  bounds=[(None, None)] * (n + 1), method="highs")
    assert fit.status == 0, fit.message
    return float(fit.x[n])


def widened(lower, upper):
    """The bounds the barycentre's polytope has (the docstring): widened by the bound tolerance."""
    tol = bound_tolerance(lower, upper)
    return lower - tol, upper + tol


def shoelace_centroid(points: np.ndarray) -> np.ndarray:
    """The area centroid of the convex hull of 2-D points, by the shoelace formula."""
    x, y = points[ConvexHull(points).vertices].T  # counter-clockwise
    x1, y1 = np.roll(x, -1), np.roll(y, -1)
    cross = x * y1 - x1 * y
    area = 0.5 * cross.sum()
    return np.array([((x + x1) * cross).sum(), ((y + y1) * cross).sum()]) / (6.0 * area)


def test_the_barycentre_of_one_redundant_cable_is_the_middle_of_the_tension_segment():
    rng = np.random.default_rng(71)
    for _ in range(100):
        K, w, lower, upper = feasible_problem(rng, 7)
        ends = samples.tension_vertices(K, w, *widened(lower, upper))
        assert len(ends) == 2  # a segment in a 1-D null space
        result = distribute_tensions(K, w, lower, upper, method="barycentre")
        assert result.feasible and result.iterations == 2
        np.testing.assert_allclose(result.tensions, ends.mean(axis=0), rtol=0, atol=1e-9 * upper.max())


def test_the_barycentre_of_two_redundant_cables_is_the_area_centroid_of_the_tension_polygon():
    rng = np.random.default_rng(72)
    clipped = 0
    for _ in range(100):
        K, w, lower, upper = feasible_problem(rng, 8)
        corners = samples.tension_vertices(K, w, *widened(lower, upper))
        # Another basis than the method's: the centroid is affine-invariant.
        basis = scipy.linalg.null_space(K)
        origin = corners.mean(axis=0)
        centroid = origin + basis @ shoelace_centroid((corners - origin) @ basis)
        result = distribute_tensions(K, w, lower, upper, method="barycentre")
        assert result.feasible and result.iterations == len(corners)
        np.testing.assert_allclose(result.tensions, centroid, rtol=0, atol=1e-9 * upper.max())
        clipped += len(corners) > 4
    assert clipped > 50  # most polygons are not a mere quadrilateral


@pytest.mark.parametrize("seed", range(3))
def test_the_barycentre_in_three_dimensions_is_the_mean_of_the_tension_polytope(seed):
    """r = 3: against the mean of points drawn uniformly from the polytope (rejection from its
    vertices' bounding box), to five standard errors of that mean."""
    rng = np.random.default_rng(73 + seed)
    K, w, lower, upper = feasible_problem(rng, 9)
    result = distribute_tensions(K, w, lower, upper, method="barycentre")
    assert result.feasible
    corners = samples.tension_vertices(K, w, lower, upper)
    basis = scipy.linalg.null_space(K)
    origin = corners.mean(axis=0)
    box = (corners - origin) @ basis
    drawn = rng.uniform(box.min(axis=0), box.max(axis=0), size=(400_000, 3))
    tensions = origin + drawn @ basis.T
    inside = tensions[np.all((tensions >= lower) & (tensions <= upper), axis=1)]
    assert len(inside) > 20_000
    standard_error = inside.std(axis=0) / np.sqrt(len(inside))
    assert np.all(np.abs(result.tensions - inside.mean(axis=0)) <= 5.0 * standard_error)


def entry_point(start, end, lower, upper) -> float:
    """The smallest s in [0, 1] with start + s (end - start) within the bounds, by bisection:
    the points within are an interval (the box is convex) that holds s = 1."""
    def within(s):
        u = start + s * (end - start)
        return bool(np.all(u >= lower) and np.all(u <= upper))
    if within(0.0):
        return 0.0
    low, high = 0.0, 1.0
    for _ in range(60):
        middle = 0.5 * (low + high)
        low, high = (low, middle) if within(middle) else (middle, high)
    return high


@pytest.mark.parametrize("n", (7, 8, 12))
def test_the_puncture_is_where_the_segment_from_the_least_tensions_to_the_closed_form_enters_the_box(n):
    rng = np.random.default_rng(74 + n)
    inside = punctured = over_upper = 0
    for _ in range(150):
        K, w, lower, upper = feasible_problem(rng, n)
        closed = distribute_tensions(K, w, lower, upper, method="closed-form")
        result = distribute_tensions(K, w, lower, upper, method="puncture")
        least = np.linalg.pinv(K) @ w
        if np.all((least >= lower) & (least <= upper)):
            inside += 1
            assert result.feasible and result.iterations == 1
            np.testing.assert_allclose(result.tensions, least, rtol=0, atol=1e-9 * upper.max())
            continue
        assert result.feasible == closed.feasible
        if not closed.feasible:
            continue
        punctured += 1
        over_upper += bool(np.any(least > upper))
        assert np.all(result.tensions >= lower) and np.all(result.tensions <= upper)
        s = entry_point(least, closed.tensions, lower, upper)
        np.testing.assert_allclose(result.tensions, least + s * (closed.tensions - least), rtol=0,
                                   atol=1e-9 * upper.max())
        assert np.linalg.norm(K @ result.tensions - w) <= 1e-9 * np.linalg.norm(w)
        assert np.linalg.norm(result.tensions) <= np.linalg.norm(closed.tensions) * (1 + 1e-12)
    # Every branch was taken (at n = 12, K⁺w of these problems always leaves the bounds).
    assert (inside > 5 or n == 12) and punctured > 50 and over_upper > 5, (inside, punctured, over_upper)


@pytest.mark.parametrize("n", (7, 8, 9))
def test_both_name_an_unreachable_wrench_infeasible(n):
    """The barycentre is complete (its fallback, as the QP's, the nearest admissible wrench);
    the puncture, no more complete than the closed form, still never calls a wrench it cannot
    meet feasible."""
    rng = np.random.default_rng(75 + n)
    for _ in range(20):
        K, w, lower, upper = infeasible_problem(rng, n)
        results = {method: distribute_tensions(K, w, lower, upper, method=method)
                   for method in ("puncture", "barycentre", "qp")}
        for result in results.values():
            assert not result.feasible
            assert np.all(result.tensions >= lower) and np.all(result.tensions <= upper)
        # The nearest admissible wrench is unique (a projection onto a convex set).
        np.testing.assert_allclose(K @ results["barycentre"].tensions, K @ results["qp"].tensions, rtol=0,
                                   atol=1e-9 * np.linalg.norm(w))


@pytest.mark.parametrize("n", (7, 8, 9))
def test_the_barycentre_finds_tensions_wherever_a_linear_program_does(n):
    rng = np.random.default_rng(76 + n)
    for _ in range(30):
        K, w, lower, upper = feasible_problem(rng, n)
        assert lp_margin(K, w, lower, upper) > 0.0
        result = distribute_tensions(K, w, lower, upper, method="barycentre")
        assert result.feasible and np.all(result.tensions >= lower) and np.all(result.tensions <= upper)
        assert np.linalg.norm(K @ result.tensions - w) <= 1e-9 * np.linalg.norm(w)


def test_the_barycentre_refuses_an_unbounded_limit_naming_it():
    K, w, lower, upper = feasible_problem(np.random.default_rng(77), 8)
    upper[3] = np.inf
    with pytest.raises(ValueError, match="upper"):
        distribute_tensions(K, w, lower, upper, method="barycentre")
    # The closed form aims the unbounded cable at its lower limit.
    assert distribute_tensions(K, w, lower, upper, method="puncture").feasible
    robot = cablesim.load_robot("suspended8")
    with pytest.raises(ValueError, match='tension_max must be finite for tension_method "barycentre"'):
        robot.replace(tension_max=np.inf, tension_method="barycentre")


SUSPENDED_FLOOR = 40.0  # N, above suspended8's smallest minimum-norm tension on its scenario, 39 N


def test_the_barycentres_largest_tension_step_shrinks_with_the_step_along_the_trajectory():
    """suspended8's scenario's first 2 s sampled every 2 and 1 ms, with a floor that clips
    the polygon: a continuous method's largest step per ms stays the same as the samples
    get denser (a jump's would double)."""
    config = cablesim.load("suspended8")
    robot = config.robot.replace(tension_floor=SUSPENDED_FLOOR)
    coarse, fine = (tension_steps(robot, config.trajectory, np.arange(0.0, 2.0, dt), ("barycentre",))
                    for dt in (2e-3, 1e-3))
    assert 0.8 <= fine["barycentre"].N_per_ms / coarse["barycentre"].N_per_ms <= 1.25, (coarse, fine)


def test_the_puncture_jumps_to_the_closed_form_where_the_least_tensions_cross_a_bound_it_holds():
    """The discontinuity the docstring names: on suspended8's scenario near t = 0.5875 s the
    closed form holds cable 5 at the floor and K⁺w crosses the floor in that cable; just
    before, the puncture is K⁺w, just after the closed form's answer (a jump of 0.02 N)."""
    config = cablesim.load("suspended8")
    robot = config.robot.replace(tension_floor=SUSPENDED_FLOOR, tension_method="puncture")

    def request(t):
        q, qd, qdd = (x[0] for x in config.trajectory.evaluate(np.array([t])))
        K = robot.structure_matrix(q)
        return K, robot.mass_matrix(q) @ qdd + robot.coriolis_vector(q, qd) + robot.gravity_vector(q)

    def least_cable_5(t):
        K, w = request(t)
        return (np.linalg.pinv(K) @ w)[5] - SUSPENDED_FLOOR

    low, high = 0.587, 0.588
    assert least_cable_5(low) > 0.0 > least_cable_5(high)
    for _ in range(40):
        middle = 0.5 * (low + high)
        low, high = (middle, high) if least_cable_5(middle) > 0.0 else (low, middle)
    # 1 µs on either side: K⁺w moves by about 10 µN, beyond the bound tolerance.
    before, after = (request(t) for t in (low - 1e-6, high + 1e-6))
    lower, upper = robot.tension_lower, robot.tension_max
    K, w = before
    np.testing.assert_allclose(distribute_tensions(K, w, lower, upper, "puncture").tensions,
                               np.linalg.pinv(K) @ w, rtol=0, atol=1e-4)
    K, w = after
    closed = distribute_tensions(K, w, lower, upper, "closed-form").tensions
    assert closed[5] == SUSPENDED_FLOOR
    np.testing.assert_allclose(distribute_tensions(K, w, lower, upper, "puncture").tensions, closed,
                               rtol=0, atol=1e-4)
    assert np.abs(closed - np.linalg.pinv(K) @ w).max() > 0.01  # a jump, not a kink


@pytest.mark.parametrize("n", (7, 8, 9))
def test_the_barycentre_of_a_point_is_that_point(n):
    """Every cable but six held (lower = upper): the polytope is one point (up to the bound
    tolerance), the six others' solve."""
    rng = np.random.default_rng(78 + n)
    for _ in range(20):
        K, w, lower, upper = feasible_problem(rng, n)
        held, free = slice(0, n - 6), slice(n - 6, n)
        upper[held] = lower[held]
        w = K[:, free] @ rng.uniform(lower[free], upper[free]) + K[:, held] @ lower[held]
        result = distribute_tensions(K, w, lower, upper, method="barycentre")
        assert result.feasible
        point = np.r_[lower[held], np.linalg.solve(K[:, free], w - K[:, held] @ lower[held])]
        np.testing.assert_allclose(result.tensions, point, rtol=0, atol=1e-9 * upper.max())


def delaunay_centroid(points: np.ndarray) -> np.ndarray:
    """The volume centroid of the convex hull of points (m, r): its Delaunay simplices'
    centroids weighted by their volumes."""
    from scipy.spatial import Delaunay

    simplices = points[Delaunay(points).simplices]
    volumes = np.abs(np.linalg.det(simplices[:, 1:] - simplices[:, :1]))
    return volumes @ simplices.mean(axis=1) / volumes.sum()


def test_the_barycentre_of_segesta_is_the_centroid_of_its_vertices_where_qhull_merges_facets():
    # SEGESTA's symmetric 10 cables (a 4-D polytope) along its path at 10 kHz: at t = 5.6973 s
    # qhull's triangulated hull overlapped and the centroid was 2.6 N off, between neighbours
    # 0.02 N apart. Against brute-force vertices and their Delaunay centroid.
    cfg = cablesim.load("segesta")
    robot = cfg.robot.replace(tension_method="barycentre")
    times = np.arange(56970, 56977) * 1e-4
    q, qd, qdd = cfg.trajectory.evaluate(times)
    tensions = robot.inverse_dynamics(q, qd, qdd)
    K = robot.structure_matrix(q)
    for k in range(len(times)):
        w = K[k] @ tensions[k]
        lower, upper = widened(robot.tension_lower, robot.tension_max)
        corners = samples.tension_vertices(K[k], w, lower, upper)
        basis = scipy.linalg.null_space(K[k])
        centre = corners.mean(axis=0)
        expected = centre + basis @ delaunay_centroid((corners - centre) @ basis)
        np.testing.assert_allclose(tensions[k], expected, rtol=0, atol=1e-9 * upper.max())
