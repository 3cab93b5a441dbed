"""The loop's tension distribution in C (cablesim/native/csrc/tensions.c) against
cablesim.tensions.distribute:
the QP's dual active-set method against DAQP, its infeasible fallback against scipy's
bounded least squares, Pott's closed form against the NumPy one, on seeded random problems
with bounds active, inactive and out of reach; and what exact, feasible and singular mean
(the docstring of cablesim/tensions/distribute.py) on every path that distributes tensions:
Python's single and batch calls, the C loop's and ``CableRobot.inverse_dynamics``, on the
same requests."""

from __future__ import annotations

import numpy as np
import pytest

from cablesim import load_robot
from cablesim.checks import BOUND_RTOL, EXACT_CONDITION_LIMIT, bound_tolerance
from cablesim.failures import STRUCTURE_SINGULAR
from cablesim.io import robot_file
from cablesim.native import calls
from cablesim.tensions.distribute import distribute_tensions, distribute_tensions_batch
from tests import samples

TOLERANCE = 1e-9


def c_distribute(method: str, K, w, lower, upper, fixed=None, weights=None):
    status, u, feasible, iterations = calls.distribute(method, K, w, lower, upper, fixed, weights)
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


@pytest.mark.compiler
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


@pytest.mark.compiler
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


@pytest.mark.compiler
def test_the_exact_solve_is_the_solve_as_it_is():
    rng = np.random.default_rng(13)
    for _ in range(200):
        K, w = rng.normal(size=(6, 6)), rng.normal(size=6) * 50
        u, ok, _ = c_distribute("exact", K, w, np.zeros(6), np.full(6, 30.0))
        expected = np.linalg.solve(K, w)
        np.testing.assert_allclose(u, expected, rtol=1e-9, atol=1e-9 * np.abs(expected).max())
        assert ok == bool(np.all(expected >= 0) and np.all(expected <= 30.0))


def redundant_problems(count: int, seed: int):
    """(K, w, lower, upper) of 7 or 8 cables (the barycentre's polytope a segment or a
    polygon), the wrench made by tensions inside the limits or reaching a third beyond them."""
    rng = np.random.default_rng(seed)
    for trial in range(count):
        n = 7 + trial % 2
        K = rng.normal(size=(6, n))
        lower = rng.uniform(0.0, 5.0, n)
        upper = lower + rng.uniform(5.0, 50.0, n)
        reach = 0.3 * (upper - lower) * (trial % 3 == 0)
        yield K, K @ rng.uniform(lower - reach, upper + reach), lower, upper


@pytest.mark.compiler
@pytest.mark.parametrize("method", ["puncture", "barycentre"])
def test_the_puncture_and_the_barycentre_are_pythons(method):
    """To 1e-12 of the largest tension, with the same count of solves (puncture) or of the
    polytope's vertices (barycentre); an infeasible barycentre's fallback the nearest
    admissible wrench, an infeasible puncture's the closed form's clipped answer. The
    puncture's end, the closed form's answer, is as well conditioned as the cables its last
    solve kept free (see the closed form's test): its tolerance grows with their condition²."""
    feasible = punctured = infeasible = 0
    for K, w, lower, upper in redundant_problems(3000, seed=15):
        expected = distribute_tensions(K, w, lower, upper, method=method)
        u, ok, iterations = c_distribute(method, K, w, lower, upper)
        assert ok == expected.feasible and iterations == expected.iterations
        assert np.all(u >= lower) and np.all(u <= upper)
        least = np.linalg.pinv(K) @ w
        if ok:
            feasible += 1
            punctured += bool(np.any((least < lower) | (least > upper)))
            condition = 1.0
            if method == "puncture" and iterations > 2:  # the closed form fixed cables
                closed = distribute_tensions(K, w, lower, upper, method="closed-form").tensions
                free = ~(np.isclose(closed, lower, rtol=0, atol=1e-12) | np.isclose(closed, upper, rtol=0,
                                                                                   atol=1e-12))
                condition = np.linalg.cond(K[:, free]) if free.sum() >= 6 else np.linalg.cond(K)
            error = np.abs(u - expected.tensions).max()
            assert error <= 1e-12 * condition**2 * np.abs(expected.tensions).max()
        elif method == "barycentre":
            infeasible += 1
            scale = np.linalg.norm(w)
            assert np.linalg.norm(K @ u - K @ expected.tensions) <= TOLERANCE * scale
        else:
            infeasible += 1
            assert np.abs(u - expected.tensions).max() <= TOLERANCE * np.abs(expected.tensions).max()
    assert feasible > 1800 and punctured > 1000 and infeasible > 500, (feasible, punctured, infeasible)


@pytest.mark.compiler
def test_the_barycentre_of_a_point_is_that_point():
    """Every cable but six held (lower = upper): a polygon (or segment) of no area, only the
    bound tolerance's, whose centroid is the six others' solve."""
    for K, w, lower, upper in redundant_problems(200, seed=16):
        n = K.shape[1]
        held, free = slice(0, n - 6), slice(n - 6, n)
        upper[held] = lower[held]
        w = K[:, free] @ (0.5 * (lower[free] + upper[free])) + K[:, held] @ lower[held]
        u, ok, _ = c_distribute("barycentre", K, w, lower, upper)
        assert ok
        point = np.r_[lower[held], np.linalg.solve(K[:, free], w - K[:, held] @ lower[held])]
        np.testing.assert_allclose(u, point, rtol=0, atol=1e-9 * upper.max())


@pytest.mark.compiler
@pytest.mark.parametrize("method", ["closed-form", "qp", "puncture", "barycentre", "min-1-norm",
                                    "min-inf-norm"])
def test_a_cable_known_broken_carries_nothing_and_the_others_take_its_share(method):
    """With cable 3 left out, the distribution is that of the robot without it."""
    cases = redundant_problems(200, seed=14) if method == "barycentre" else problems(200, seed=14)
    for K, w, lower, upper in cases:
        fixed = np.zeros(K.shape[1], dtype=bool)
        fixed[3] = True
        u, ok, _ = c_distribute(method, K, w, lower, upper, fixed)
        rest = ~fixed
        expected = distribute_tensions(K[:, rest], w, lower[rest], upper[rest], method=method)
        assert u[3] == 0.0 and ok == expected.feasible
        if ok:
            np.testing.assert_allclose(u[rest], expected.tensions, rtol=1e-7, atol=1e-7)


# --- exact, feasible, singular: one meaning on every path ----------------------------------

HOME = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
AT_REST = np.zeros(6)


def every_path(robot, q, qdd):
    """(tensions, feasible, singular) by each path for the request of robot at q, q̇ = 0
    and q̈: Python's single call, its batch, the C loop's; and CableRobot's tensions (or
    the ValueError it raised); and the request (K, w)."""
    K = robot.structure_matrix(q)
    w = robot.mass_matrix(q) @ qdd + robot.gravity_vector(q)
    lower, upper, method = robot.tension_min, robot.tension_max, robot.tension_method
    single = distribute_tensions(K, w, lower, upper, method)
    batch = distribute_tensions_batch(K[None], w[None], lower, upper, method)
    status, u, feasible, _ = calls.distribute(method, K, w, lower, upper)
    assert status in (0, STRUCTURE_SINGULAR)
    try:
        robots: np.ndarray | ValueError = robot.inverse_dynamics(q, AT_REST, qdd)
    except ValueError as error:
        robots = error
    paths = {"single": (single.tensions, single.feasible, single.singular),
             "batch": (batch.tensions[0], bool(batch.feasible[0]), bool(batch.singular[0])),
             "C": (u, feasible, status == STRUCTURE_SINGULAR)}
    return paths, robots, (K, w)


def assert_every_path(paths, feasible: bool, singular: bool = False, tensions=None):
    for path, (u, path_feasible, path_singular) in paths.items():
        assert (path_feasible, path_singular) == (feasible, singular), path
        if tensions is not None:
            np.testing.assert_allclose(u, tensions, rtol=1e-12, err_msg=path)


@pytest.mark.compiler
@pytest.mark.parametrize("qdd, feasible", [(AT_REST, True), ([0.0, 0.0, -20.0, 0.0, 0.0, 0.0], False)],
                         ids=["hovering", "pushing"])
def test_exact_is_the_solve_as_it_is_on_every_path(qdd, feasible):
    """Falling faster than gravity asks every cable to push: exact returns those negative
    tensions, infeasible, on every path, and CableRobot returns them too."""
    paths, robots, (K, w) = every_path(load_robot(), HOME, np.asarray(qdd))
    solve = np.linalg.solve(K, w)
    assert np.all(solve > 0) == feasible
    assert_every_path(paths, feasible, tensions=solve)
    np.testing.assert_array_equal(robots, paths["batch"][0])


@pytest.mark.compiler
@pytest.mark.parametrize("method", ["exact", "closed-form", "qp", "min-1-norm", "min-inf-norm"])
@pytest.mark.parametrize("beyond, feasible", [(0.5, True), (2.0, False)])
def test_feasible_allows_the_bound_tolerance_on_every_path(method, beyond, feasible):
    """The lowest hovering tension put ``beyond`` bound tolerances below its lower limit:
    within the tolerance it counts as within the limits everywhere, past it nowhere (and
    CableRobot raises past it for closed-form and qp, not for exact)."""
    robot = load_robot()
    hover = robot.inverse_dynamics(HOME, AT_REST, AT_REST)
    lowest = int(np.argmin(hover))
    tension_min = np.zeros(6)
    tension_min[lowest] = hover[lowest] + beyond * bound_tolerance(robot.tension_min, robot.tension_max)
    moved = robot.replace(tension_min=tension_min, tension_method=method)
    paths, robots, _ = every_path(moved, HOME, AT_REST)
    assert_every_path(paths, feasible)
    if method == "exact" or feasible:
        np.testing.assert_array_equal(robots, paths["batch"][0])
    else:
        assert isinstance(robots, ValueError) and "no tensions within" in str(robots)


@pytest.mark.compiler
@pytest.mark.parametrize("beyond, feasible", [(0.5, True), (2.0, False)])
def test_an_infinite_upper_limit_takes_no_part_in_the_tolerance_on_every_path(beyond, feasible):
    """Without an upper limit the tolerance is relative to the finite limits alone: the
    lowest hovering tension ``beyond`` tolerances below its lower limit is feasible within
    it and infeasible past it, on every path."""
    robot = load_robot()
    hover = robot.inverse_dynamics(HOME, AT_REST, AT_REST)
    lowest = int(np.argmin(hover))
    tension_min = np.full(6, 0.5 * hover[lowest])
    tolerance = BOUND_RTOL * hover[lowest]  # of the largest finite limit, this one
    tension_min[lowest] = hover[lowest] + beyond * tolerance
    unlimited = robot.replace(tension_min=tension_min, tension_max=np.inf)
    assert bound_tolerance(unlimited.tension_min, unlimited.tension_max) == pytest.approx(tolerance, rel=1e-9)
    paths, robots, (K, w) = every_path(unlimited, HOME, AT_REST)
    assert_every_path(paths, feasible, tensions=np.linalg.solve(K, w))
    np.testing.assert_array_equal(robots, paths["batch"][0])


@pytest.mark.compiler
@pytest.mark.parametrize("condition, singular", [(0.5 * EXACT_CONDITION_LIMIT, False),
                                                 (2.0 * EXACT_CONDITION_LIMIT, True), (np.inf, True)])
def test_singular_is_the_1_norm_condition_limit_on_every_path(condition, singular):
    """The default robot with its platform anchors shrunk towards C until K's 1-norm
    condition number is about ``condition`` (inf: all at C, K of rank 3): singular on each
    path or on none; CableRobot raises exactly where it is."""
    robot = load_robot()
    scale, shrunk = 1.0, robot
    for _ in range(3 if np.isfinite(condition) else 1):  # the condition number tends to c / scale
        scale *= np.linalg.cond(shrunk.structure_matrix(HOME), 1) / condition
        shrunk = robot.replace(platform_anchors=scale * robot.platform_anchors)
    found = np.linalg.cond(shrunk.structure_matrix(HOME), 1)
    assert (found > EXACT_CONDITION_LIMIT) == singular
    assert np.isinf(condition) or 0.99 < found / condition < 1.01
    paths, robots, _ = every_path(shrunk, HOME, AT_REST)
    assert_every_path(paths, feasible=not singular, singular=singular)
    if singular:
        assert isinstance(robots, ValueError) and "singular" in str(robots)
    else:
        np.testing.assert_array_equal(robots, paths["batch"][0])


@pytest.mark.compiler
@pytest.mark.parametrize("method", ["closed-form", "qp", "min-1-norm", "min-inf-norm"])
def test_only_exact_asks_whether_k_is_singular(method):
    """Eight cables whose K has no last row: closed form and QP report the wrench out of
    reach (infeasible), not a singular K, on every path."""
    rng = np.random.default_rng(15)
    K = rng.normal(size=(6, 8))
    K[5] = 0.0
    lower, upper = np.full(8, 1.0), np.full(8, 100.0)
    w = K @ np.full(8, 50.0) + [0, 0, 0, 0, 0, 1.0]
    single = distribute_tensions(K, w, lower, upper, method)
    batch = distribute_tensions_batch(K[None], w[None], lower, upper, method)
    status, _, feasible, _ = calls.distribute(method, K, w, lower, upper)
    assert (single.feasible, single.singular) == (False, False)
    assert (batch.feasible[0], batch.singular[0]) == (False, False)
    assert (status, feasible) == (0, False)


@pytest.mark.compiler
def test_the_min_2_norm_is_daqps_weighted_optimum_above_the_floor():
    rng = np.random.default_rng(12)
    feasible = active = infeasible = 0
    for K, w, lower, upper in problems(2000, seed=12):
        n = K.shape[1]
        weights = rng.uniform(0.2, 5.0, n)
        floor = rng.uniform(0.0, 4.0)  # below every upper limit (lower + 5 or more)
        expected = distribute_tensions(K, w, lower, upper, method="min-2-norm", floor=floor, weights=weights)
        u, ok, _ = c_distribute("min-2-norm", K, w, np.maximum(lower, floor), upper, weights=weights)
        assert ok == expected.feasible
        assert np.all(u >= np.maximum(lower, floor)) and np.all(u <= upper)
        if ok:
            feasible += 1
            active += bool(np.isclose(u, np.maximum(lower, floor), rtol=0, atol=1e-9).any())
            assert np.abs(u - expected.tensions).max() <= 1e-12 * np.abs(expected.tensions).max() * n
        else:
            infeasible += 1
            scale = np.linalg.norm(w)
            assert np.linalg.norm(K @ u - K @ expected.tensions) <= TOLERANCE * scale
    assert feasible > 1000 and active > 900 and infeasible > 200  # every branch was exercised


@pytest.mark.compiler
def test_the_robots_pretension_floor_holds_in_python_and_in_the_c_loop():
    """A floor above the tensions the load needs: CableRobot and the C law's command keep
    every cable at or above it, with the same min-2-norm answer as distribute_tensions."""
    cfg = robot_file.load("constrained8")  # fully constrained: a floor raises the internal forces
    robot = cfg.robot.replace(tension_method="min-2-norm", tension_floor=60.0)
    K, w = robot.structure_matrix(HOME), robot.gravity_vector(HOME)
    unfloored = distribute_tensions(K, w, robot.tension_min, robot.tension_max, "min-2-norm")
    assert unfloored.tensions.min() < 60.0  # the floor bites
    expected = distribute_tensions(K, w, robot.tension_min, robot.tension_max, "min-2-norm", floor=60.0)
    assert expected.feasible and expected.tensions.min() >= 60.0
    np.testing.assert_allclose(robot.inverse_dynamics(HOME, AT_REST, AT_REST), expected.tensions, rtol=1e-12)
    gains = cfg.gains
    law = calls.Law("inverse-dynamics", robot, n_params=7, kp=gains.kp, kd=gains.kd, bt_p=None,
                    gamma_inv=gains.gamma_inv, slotine_lambda=gains.slotine_lambda,
                    slotine_kd=gains.slotine_kd, min_mass=gains.min_mass,
                    min_inertia_eigenvalue=gains.min_inertia_eigenvalue)
    status, tensions, _, feasible = law.command(HOME, AT_REST, np.concatenate([HOME, AT_REST, AT_REST]),
                                                robot.params)
    assert status == 0 and feasible
    np.testing.assert_allclose(tensions, expected.tensions, rtol=1e-9)


@pytest.mark.compiler
def test_an_unbounded_upper_limit_takes_no_part_in_the_min_2_norm_on_every_path():
    """inf is a limit min-2-norm never reaches: its answer is that of a finite limit far
    above the load, in Python, in the C loop and for a robot of unbounded cables."""
    robot = load_robot("constrained8").replace(tension_max=np.inf, tension_method="min-2-norm")
    K, w = robot.structure_matrix(HOME), robot.gravity_vector(HOME)
    bounded = distribute_tensions(K, w, robot.tension_min, 1e6, "min-2-norm")
    paths, robots, _ = every_path(robot, HOME, AT_REST)
    assert_every_path(paths, feasible=True, tensions=bounded.tensions)
    np.testing.assert_allclose(robots, bounded.tensions, rtol=1e-12)


@pytest.mark.compiler
@pytest.mark.parametrize("name, method", [("suspended8", "closed-form"), ("constrained8", "qp")])
def test_an_unbounded_cable_aims_at_its_lower_limit_on_every_path(name, method):
    """An unbounded limit has no middle: with every upper limit inf, "qp" aims at the lower
    limits c, so its answer is c + the min-2-norm tensions of the wrench w - K c (the same
    problem in u - c), and "closed-form" is c + K⁺ (w - K c) while that is within the limits;
    in Python, in the C loop and for the robot."""
    robot = load_robot(name).replace(tension_max=np.inf, tension_method=method)
    K, w = robot.structure_matrix(HOME), robot.gravity_vector(HOME)
    c = robot.tension_min
    if method == "qp":
        shifted = distribute_tensions(K, w - K @ c, 0.0, np.inf, "min-2-norm")
        expected = c + shifted.tensions
    else:
        expected = c + np.linalg.pinv(K) @ (w - K @ c)
        assert np.all(expected >= c)  # within the limits: the closed form's first solve
    assert expected.max() < 10 * w[2]  # set by the load, not by an "unbounded" rating
    paths, robots, _ = every_path(robot, HOME, AT_REST)
    assert_every_path(paths, feasible=True, tensions=expected)
    np.testing.assert_allclose(robots, expected, rtol=1e-12)


# --- the linear programs: the simplex method and its second stage against HiGHS and DAQP ----

LP_METHODS = ("min-1-norm", "min-inf-norm")
ROBOTS = ("suspended8", "constrained8", "cogiro", "ipanema2", "segesta", "caroca")  # 8 … 10 cables


def lp_problems(count: int, seed: int):
    """(K, w, lower, upper, floor): K random (7 … 12 cables, columns of unequal size) or a
    built-in robot's at a random pose; limits random per cable or common, every fifth
    problem with unbounded cables, every fourth with a pretension floor (None: none); the
    wrench of tensions inside the limits or reaching a third beyond them; every seventh a
    program whose optimal face is a whole region (tests/samples.py), where the second stage
    decides."""
    rng = np.random.default_rng(seed)
    robots = [load_robot(name) for name in ROBOTS]
    for trial in range(count):
        if trial % 7 == 0:
            n = int(rng.integers(7, 13))
            K, w, lower, upper, _ = samples.wide_optimal_face(rng, n, largest=trial % 2 == 1)
            yield K, w, lower, upper, None
            continue
        if trial % 2:
            n = int(rng.integers(7, 13))
            K = rng.normal(size=(6, n)) * rng.uniform(0.2, 3.0, n)
        else:
            robot = robots[trial % len(robots)]
            middle = robot.base_anchors.mean(axis=0) * [1.0, 1.0, 0.7]
            span = np.ptp(robot.base_anchors, axis=0)
            q = np.r_[middle + rng.uniform(-0.15, 0.15, 3) * span, np.radians(rng.uniform(-10.0, 10.0, 3))]
            K = robot.structure_matrix(q)
            n = K.shape[1]
        lower = np.full(n, rng.uniform(0.0, 5.0)) if trial % 3 else rng.uniform(0.0, 5.0, n)
        upper = lower + (rng.uniform(5.0, 50.0, n) if trial % 2 else rng.uniform(5.0, 50.0))
        floor = rng.uniform(0.0, 4.0) if trial % 4 == 1 else None  # below every upper limit
        floored = lower if floor is None else np.maximum(lower, floor)
        aim = upper.copy()
        if trial % 5 == 0:
            upper[rng.random(n) < 0.3] = np.inf
        reach = 0.3 * (aim - floored) * (trial % 3 == 0)
        yield K, K @ rng.uniform(floored - reach, aim + reach), lower, upper, floor


@pytest.mark.compiler
@pytest.mark.parametrize("count", [400, pytest.param(4000, marks=pytest.mark.slow)])
@pytest.mark.parametrize("method", LP_METHODS)
def test_the_linear_programs_in_c_are_highs_and_daqps_answer(method, count):
    """The C loop's simplex method and second stage against distribute_tensions (HiGHS,
    then DAQP on the optimal face) on ``count`` problems: the same verdict, the same tensions
    to 1e-12 of the largest, and where infeasible the same nearest wrench."""
    feasible = active = infeasible = 0
    for K, w, lower, upper, floor in lp_problems(count, seed=count + (method == "min-inf-norm")):
        expected = distribute_tensions(K, w, lower, upper, method=method, floor=floor)
        floored = lower if floor is None else np.maximum(lower, floor)
        u, ok, iterations = c_distribute(method, K, w, floored, upper)
        assert ok == expected.feasible
        assert np.all(u >= floored) and np.all(u <= upper) and iterations > 0
        if ok:
            feasible += 1
            at_bound = np.isclose(u, floored, rtol=0, atol=1e-9) | np.isclose(u, upper, rtol=0, atol=1e-9)
            active += bool(at_bound.any())
            assert np.abs(u - expected.tensions).max() <= 1e-12 * np.abs(expected.tensions).max()
        else:
            infeasible += 1
            scale = np.linalg.norm(w)
            assert np.linalg.norm(K @ u - K @ expected.tensions) <= TOLERANCE * scale
            assert np.linalg.norm(K @ u - w) <= np.linalg.norm(K @ expected.tensions - w) + TOLERANCE * scale
    assert feasible > 0.7 * count and active > 0.6 * count and infeasible > 0.1 * count  # every branch


@pytest.mark.compiler
@pytest.mark.parametrize("method", LP_METHODS)
def test_the_linear_programs_in_c_end_on_degenerate_programs(method):
    """Programs whose vertices are all degenerate: the wrench of every cable at a common
    floor (the one optimum, in both norms, is that floor, known without a solver), and
    cables whose limits are equal mixed with free ones (against HiGHS and DAQP): the simplex
    method ends, at the optimum, in a few pivots."""
    rng = np.random.default_rng(41 + (method == "min-inf-norm"))
    for trial in range(200):
        n = int(rng.integers(7, 13))
        K = rng.normal(size=(6, n)) * rng.uniform(0.2, 3.0, n)
        lower = np.full(n, rng.uniform(0.0, 5.0))
        upper = lower + rng.uniform(5.0, 50.0, n)
        if trial % 2:
            u, ok, iterations = c_distribute(method, K, K @ lower, lower, upper)
            assert ok and iterations <= 4 * n
            np.testing.assert_allclose(u, lower, rtol=0, atol=1e-12 * lower.max())
            continue
        pinned = rng.random(n) < 0.3
        upper[pinned] = lower[pinned]
        w = K @ rng.uniform(lower, upper)
        expected = distribute_tensions(K, w, lower, upper, method=method)
        u, ok, iterations = c_distribute(method, K, w, lower, upper)
        assert ok and expected.feasible and iterations <= 4 * n
        assert np.abs(u - expected.tensions).max() <= 1e-12 * np.abs(expected.tensions).max()


@pytest.mark.compiler
@pytest.mark.parametrize("method", LP_METHODS)
def test_the_c_loops_second_stage_is_the_least_2_norm_on_the_optimal_face(method):
    """Where a whole region of tensions is optimal (tests/samples.py), the C loop returns
    min-2-norm's tensions (DAQP) on it, whichever vertex its simplex method meets first:
    the cables in another order give the same tensions reordered."""
    rng = np.random.default_rng(23 + (method == "min-inf-norm"))
    for _ in range(300):
        n = int(rng.integers(7, 13))
        K, w, lower, upper, face_upper = samples.wide_optimal_face(rng, n, method == "min-inf-norm")
        least = distribute_tensions(K, w, lower, face_upper, method="min-2-norm")
        u, ok, _ = c_distribute(method, K, w, lower, upper)
        assert ok and least.feasible
        scale = np.abs(least.tensions).max()
        np.testing.assert_allclose(u, least.tensions, rtol=0, atol=1e-12 * scale)
        order = rng.permutation(n)
        reordered, _, _ = c_distribute(method, K[:, order], w, lower[order], upper[order])
        np.testing.assert_allclose(reordered, u[order], rtol=0, atol=1e-12 * scale)


@pytest.mark.compiler
def test_the_c_loop_refuses_a_barycentre_beyond_a_polygon_naming_what_to_use():
    robot = load_robot("constrained8")
    K, w = robot.structure_matrix(HOME), robot.gravity_vector(HOME)
    K9, lower, upper = np.hstack((K, K[:, :1])), np.full(9, 10.0), np.full(9, 3000.0)
    assert distribute_tensions(K9, w, lower, upper, "barycentre").feasible  # Python runs it
    with pytest.raises(ValueError, match="'barycentre' for up to 8 cables.*this robot has 9.*\"qp\""):
        calls.distribute("barycentre", K9, w, lower, upper)
    unbounded = np.full(8, 3000.0)
    unbounded[2] = np.inf  # refused by the robot (tension_limits_problem); cs_distribute finds no centroid
    _, ok, _ = c_distribute("barycentre", K, w, np.full(8, 10.0), unbounded)
    assert not ok
