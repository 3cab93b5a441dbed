"""Design optimisation (cablesim.planning.design) against what does not come from it: a
symmetric optimum located by symmetry and SciPy's bounded scalar search, feasibility by
SciPy's LP, tensions by solving K u = w, the trapezoid weights by hand, the start's own loss,
and a serial search for the resumed and the mapped ones."""

from __future__ import annotations

import json
import math
import pickle
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
from scipy.optimize import linprog, minimize_scalar

from cablesim.io import robot_file
from cablesim.planning.design import (
    INTERFERENCE_LOSS,
    DesignError,
    DesignProblem,
    DesignState,
    Region,
    Task,
    optimise,
)

TASK = Task(min=[-0.3, -0.3, 0.8], max=[0.3, 0.3, 1.2], resolution=3)
MIRROR = np.diag([-1.0, 1.0, 1.0])  # x -> -x
MIRROR_PAIRS = (1, 0, 5, 4, 3, 2)  # the cable each cable of the default robot is mirrored onto


@pytest.fixture(scope="module")
def default():
    return robot_file.load("default").robot


def lines_along_y(robot, cables=(0, 1), low=1.0, high=4.0):
    """The base anchors of ``cables`` free along lines parallel to y, x and z kept."""
    b = robot.base_anchors
    return tuple(Region((c,), [b[c, 0], low, b[c, 2]], [b[c, 0], high, b[c, 2]]) for c in cables)


def test_the_default_robot_is_its_own_mirror_image(default):
    """The premise of the symmetric optimum below: x -> -x maps every cable onto its pair."""
    for anchors in (default.base_anchors, default.platform_anchors):
        np.testing.assert_allclose(anchors @ MIRROR, anchors[list(MIRROR_PAIRS)], atol=1e-12)


def test_recovers_the_symmetric_optimum(default):
    """Cables 0 and 1 are mirror images (x -> -x); their base anchors may move along lines
    parallel to y, and the task box is its own mirror image. The mirror maps the design
    (y0, y1) onto (y1, y0) with the same largest tension over the box, f(y0, y1) =
    f(y1, y0) (checked). That tension is the larger of the two cables' worst tensions, each
    rising as its anchor leaves its partner's place (the kink across the diagonal, checked),
    so the optimum is the symmetric placement y0 = y1, at the y that SciPy's bounded scalar
    search finds along the diagonal: differential evolution must find both."""
    problem = DesignProblem(default, TASK, "max_tension", lines_along_y(default))
    f = problem.loss
    assert f([2.0, 2.6]) == pytest.approx(f([2.6, 2.0]), rel=1e-12)
    diagonal = minimize_scalar(lambda y: f([y, y]), bounds=(1.5, 3.0), method="bounded",
                               options={"xatol": 1e-7})
    y_star, f_star = float(diagonal.x), float(diagonal.fun)
    for step in (0.01, 0.1):
        assert f([y_star + step, y_star - step]) > f_star + 5.0 * step  # the kink: ≥ 5 N/m
    result = optimise(problem, generations=60, population=10, seed=3, tolerance=1e-9)
    y0, y1 = result.best_x
    assert abs(y0 - y1) < 1e-4  # measured: 1e-8
    assert abs(y0 - y_star) < 0.01  # the diagonal is flat (f - f* ≈ 2.6 N/m² (y - y*)²): measured 2e-5
    assert result.best_loss == pytest.approx(f_star, abs=1e-4)  # measured: 2e-8 N
    assert result.best_loss < result.state.start_loss - 0.1  # 52.93 N at the start


@pytest.mark.parametrize("seed", range(4))
def test_never_worse_than_the_start(default, seed):
    """Two members per variable for one generation: too few to search, but the start is a
    member and the result is never worse; its loss is what evaluating it again gives."""
    regions = (Region((0, 1, 2), [-3.0, -3.0, 2.0], [3.0, 3.0, 3.2]),)
    problem = DesignProblem(default, TASK, "min_margin", regions, payload=5.0)
    result = optimise(problem, generations=1, population=2, seed=seed)
    start = problem.loss(problem.start)
    assert result.state.start_loss == start
    assert result.best_loss <= start
    assert problem.loss(result.best_x) == result.best_loss
    if not result.improved:
        np.testing.assert_array_equal(result.best_x, problem.start)


def test_a_start_nothing_can_beat_is_returned_exactly(default):
    """The whole task is held at the start (feasible fraction 1, the most there is)."""
    problem = DesignProblem(default, TASK, "feasible_fraction", lines_along_y(default, low=2.0, high=3.0))
    result = optimise(problem, generations=2, population=4, seed=0)
    assert result.start_objective == 1.0 and not result.improved
    np.testing.assert_array_equal(result.best_robot.base_anchors, default.base_anchors)


def test_resume_goes_on_as_if_never_stopped(default):
    b = default.base_anchors[2]
    vertical = Region((2,), [b[0], b[1], 2.0], [b[0], b[1], 3.5])
    problem = DesignProblem(default, TASK, "min_margin", (*lines_along_y(default), vertical))
    options = {"population": 4, "seed": 5, "tolerance": 0.0}
    straight = optimise(problem, generations=6, **options)
    states: list[DesignState] = []
    optimise(problem, generations=3, on_generation=states.append, **options)
    saved = DesignState.from_json(json.loads(json.dumps(states[-1].to_json())))  # as a file keeps it
    evaluated: list[int] = []

    def counting(func, candidates):
        xs = list(candidates)
        evaluated.append(len(xs))
        return map(func, xs)

    resumed = optimise(problem, generations=6, resume=saved, mapper=counting, **options)
    members = 4 * 3
    assert evaluated == [members] * 3  # generations 4 to 6 only: the saved ones are replayed
    assert [g.generation for g in resumed.state.history] == list(range(7))
    assert resumed.state.history == straight.state.history  # bit for bit
    np.testing.assert_array_equal(resumed.best_x, straight.best_x)
    np.testing.assert_array_equal(resumed.state.population, straight.state.population)
    done = optimise(problem, generations=6, resume=resumed.state, **options)  # nothing left to do
    assert done.state is resumed.state


def test_a_mapper_gives_the_serial_result(default):
    """Deferred updating: a generation's candidates are independent, in any order and place."""
    problem = pickle.loads(pickle.dumps(DesignProblem(default, TASK, "min_margin", lines_along_y(default))))
    serial = optimise(problem, generations=3, population=5, seed=2)
    with ThreadPoolExecutor(3) as pool:
        mapped = optimise(problem, generations=3, population=5, seed=2, mapper=pool.map)
    assert [g.best_loss for g in mapped.state.history] == [g.best_loss for g in serial.state.history]
    np.testing.assert_array_equal(mapped.best_x, serial.best_x)


def lp_feasible(K: np.ndarray, w: np.ndarray, low: np.ndarray, high: np.ndarray) -> bool:
    """Some u in [low, high] with K u = w (SciPy's HiGHS)."""
    bounds = [(lo, None if math.isinf(hi) else hi) for lo, hi in zip(low, high, strict=True)]
    return linprog(np.zeros(K.shape[1]), A_eq=K, b_eq=w, bounds=bounds, method="highs").status == 0


def test_measures_against_an_lp_and_solved_tensions(default):
    """A task that the robot only partly holds (a low payload-laden box near the frame's
    edge): the feasible fraction by LP feasibility at each grid point, weighted by hand
    (trapezoid: ½ at the faces per axis), and the largest tension by solving K u = w."""
    task = Task(min=[0.6, -0.4, 0.2], max=[1.6, 0.4, 2.6], resolution=4,
                orientations=np.radians([[0.0, 0.0, 0.0], [0.0, 0.0, 20.0]]))
    problem = DesignProblem(default, task, "feasible_fraction", lines_along_y(default), payload=10.0)
    measures = problem.measure(default)
    loaded = problem.loaded(default)
    assert loaded.params[0] == default.params[0] + 10.0
    axes = [np.linspace(lo, hi, 4) for lo, hi in zip(task.min, task.max, strict=True)]
    per_axis = np.array([0.5, 1.0, 1.0, 0.5]) / 3.0
    total, peak, failed = 0.0, 0.0, 0
    for theta in task.orientations:
        for i, x in enumerate(axes[0]):
            for j, y in enumerate(axes[1]):
                for k, z in enumerate(axes[2]):
                    q = np.array([x, y, z, *theta])
                    K, w = loaded.newton_euler_structure_matrix(q), loaded.newton_euler_wrench(q)
                    if lp_feasible(K, w, loaded.tension_lower, loaded.tension_max):
                        total += per_axis[i] * per_axis[j] * per_axis[k] / len(task.orientations)
                    u = np.linalg.solve(loaded.structure_matrix(q), loaded.gravity_vector(q))
                    if np.all(u >= loaded.tension_min) and np.all(u <= loaded.tension_max):
                        peak = max(peak, float(u.max()))
                    else:
                        failed += 1
    assert 0.2 < total < 0.9  # a task the robot partly holds: the test can fail
    assert measures.feasible_fraction == pytest.approx(total, abs=1e-12)
    assert measures.poses_without_tensions == failed > 0
    assert measures.max_tension_N == pytest.approx(peak, rel=1e-9)
    assert problem.loss(problem.start) == -measures.feasible_fraction


def test_a_failed_pose_ranks_below_every_held_design(default):
    """max_tension: a design that holds every pose has a loss below the tension limit, one
    that fails some above it, by the share it fails."""
    far = Task(min=[1.8, -0.2, 0.5], max=[2.2, 0.2, 1.0], resolution=3)
    problem = DesignProblem(default, far, "max_tension", lines_along_y(default))
    measures = problem.measure(default)
    assert measures.poses_without_tensions > 0
    share = measures.poses_without_tensions / 27
    assert problem.loss(problem.start) == pytest.approx(1000.0 * (1 + share))
    held = DesignProblem(default, TASK, "max_tension", lines_along_y(default))
    assert held.loss(held.start) < 1000.0


def test_every_problem_is_named_with_its_value_and_limit(default):
    regions = (Region((0, 9), [0.0, 0.0, 0.0], [1.0, 1.0, 1.0]),  # cable 9; cable 0's anchor outside
               Region((1, 1), [0.0, 2.0, 3.5], [0.0, 3.0, 3.0]),  # min above max
               Region((), [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]))
    task = Task(min=[0.0, 0.0, 1.0], max=[1.0, -1.0, 2.0], resolution=3,
                orientations=np.radians([[0, 90, 0]]))
    with pytest.raises(DesignError) as caught:
        DesignProblem(default.replace(tension_max=np.inf), task, "max_tension", regions, payload=-1.0)
    text = str(caught.value)
    for expected in ("task.min[1]: 0 m exceeds task.max[1] = -1 m",
                     "task.orientations[0]: θ2 = 90° is at or beyond the Euler-angle singularity",
                     "objective: max_tension", "tensions.max is inf N",
                     "payload: expected a mass in [0, 1e+09] kg, got -1.0",
                     "base_regions[0].cables: cable 9 does not exist; the robot has cables 0 to 5",
                     "base_regions[1].min[2]: 3.5 m exceeds base_regions[1].max[2] = 3 m",
                     "base_regions[2].cables: names no cable"):
        assert expected in text, text
    with pytest.raises(DesignError, match=r"base_regions\[0\]: cable 0's base anchor in the starting "
                                          r"robot, \[0.217889, 2.490487, 3.0\] m, is outside the region "
                                          r"\(y = 2.49049 m, the region 0 to 1 m\)"):
        DesignProblem(default, TASK, "min_margin", (Region((0,), [0.0, 0.0, 0.0], [1.0, 1.0, 3.0]),))
    with pytest.raises(DesignError, match=r"cable 0 is already in platform_regions\[0\]"):
        DesignProblem(default, TASK, platform_regions=(Region((0,), [-1, -1, -1], [1, 1, 1]),
                                                       Region((0,), [-1, -1, -1], [1, 1, 1])))
    with pytest.raises(DesignError, match="no anchor coordinate is free"):
        DesignProblem(default, TASK)


def test_a_design_outside_its_regions_or_impossible(default):
    problem = DesignProblem(default, TASK, "min_margin", lines_along_y(default))
    with pytest.raises(ValueError, match=r"x\[1\] \(cables\[1\].base_anchor.y\) = 5 m is outside its region, "
                                         r"1 to 4 m"):
        problem.design([2.0, 5.0])
    # both anchors of cables 0 and 1 moved onto each other: one cable twice, no robot
    twice = DesignProblem(default, TASK, "min_margin",
                          base_regions=(Region((0, 1), [-0.5, 2.0, 2.5], [0.5, 3.0, 3.5]),),
                          platform_regions=(Region((0, 1), [-0.5, -0.5, -0.5], [0.5, 0.5, 0.5]),))
    assert twice.variables[:3] == ["cables[0].base_anchor.x", "cables[0].base_anchor.y",
                                   "cables[0].base_anchor.z"]
    b, a = [0.0, 2.5, 3.0], [0.0, 0.3, 0.1]
    with pytest.raises(ValueError, match="cables 0 and 1 have coincident anchors"):
        twice.design(b + b + a + a)
    assert twice.loss(b + b + a + a) == math.inf
    assert math.isfinite(twice.loss(b + [0.1, 2.5, 3.0] + a + a))


# --------------------------------------------------------------------------- interference
SPUN = Task(min=[-0.3, -0.3, 0.9], max=[0.3, 0.3, 1.1], resolution=3,
            orientations=np.radians([[0, 0, 0], [0, 0, 10], [0, 0, -10]]))


def along_x(robot, low=-0.8, high=0.8):
    """The base anchors of cables 0 and 1 free along x, y and z kept: crossing them (x0 < x1,
    where their platform anchors have a0x > a1x) resists the spins better."""
    b = robot.base_anchors
    return tuple(Region((c,), [low, b[c, 1], b[c, 2]], [high, b[c, 1], b[c, 2]]) for c in (0, 1))


def segment_distance(p0, p1, q0, q1) -> float:
    """The shortest distance between segments p0p1 and q0q1 by SciPy's bounded quasi-Newton
    search over (s, t) in [0, 1]² of the squared distance (a convex quadratic: its local
    minimum is the global one), from four starts, not the closed form under test."""
    from scipy.optimize import minimize

    p0, p1, q0, q1 = (np.asarray(v, dtype=float) for v in (p0, p1, q0, q1))

    def squared(st):
        gap = p0 + st[0] * (p1 - p0) - q0 - st[1] * (q1 - q0)
        return gap @ gap

    best = min(minimize(squared, start, bounds=[(0, 1), (0, 1)], method="L-BFGS-B",
                        options={"ftol": 1e-15, "gtol": 1e-12}).fun
               for start in ([0.5, 0.5], [0, 0], [1, 1], [0, 1]))
    return math.sqrt(max(best, 0.0))


def pair_distances(robot, poses, i, j) -> np.ndarray:
    """The distance between cables i and j at each pose: the platform anchor R a + p to the
    base anchor (no pulleys on the default robot), by :func:`segment_distance`."""
    out = []
    for q in poses:
        R = robot.rotation_matrix(q[None])[0]
        a = q[:3, None] + R @ robot.platform_anchors[[i, j]].T
        b = robot.base_anchors[[i, j]]
        out.append(segment_distance(a[:, 0], b[0], a[:, 1], b[1]))
    return np.array(out)


@pytest.fixture(scope="module")
def crossing(default):
    """The search of :func:`along_x` with and without the interference constraint."""
    options = {"generations": 30, "population": 10, "seed": 4, "tolerance": 0.0}
    free = DesignProblem(default, SPUN, "min_margin", along_x(default), payload=2.0)
    loose = DesignProblem(default, SPUN, "min_margin", along_x(default), payload=2.0, interference_free=False)
    return free, optimise(free, **options), loose, optimise(loose, **options)


def test_the_unconstrained_optimum_crosses_two_cables(default, crossing):
    """Without the constraint the search crosses cables 0 and 1 (x0 < x1): at the level task
    poses the two cables lie in one plane and cut through each other. The kinds module and
    an independent segment distance agree that they touch."""
    free, _, loose, result = crossing
    x0, x1 = result.best_x
    assert x0 < x1 - 0.5  # measured: -0.8 and 0.8, the ends of the lines
    robot = result.best_robot
    poses = SPUN.poses()[0]
    mine = pair_distances(robot, poses, 0, 1)
    clearance = free.clearances(robot)
    assert not np.any(robot.pulley_radii)  # the segments run anchor to anchor
    assert mine.min() < 1e-6  # the cables meet
    assert np.sum(clearance < 0) == np.sum(mine < default_diameter())  # the same poses interfere
    assert not free.interference(robot).free
    report = free.interference(robot)
    assert report.where == "cables 0 and 1" and report.interfering_poses > 0
    assert report.clearance_m == pytest.approx(mine.min() - default_diameter(), abs=1e-9)
    assert loose.interference(robot).as_dict() == report.as_dict()  # the report does not depend on the flag


def default_diameter() -> float:
    return robot_file.load("default").cable_diameter  # the robot file's 4 mm


@pytest.mark.slow  # about 5 s or more; held by make test-all
def test_the_constraint_keeps_the_cables_apart(default, crossing):
    """With the constraint the best design interferes nowhere in the task (kinds, and the
    independent distance of every pair of cables at every task pose at least the diameter),
    beats the start, which is itself interference-free, and costs margin against the crossing
    optimum; interfering losses rank above every free one."""
    free, result, loose, crossed = crossing
    robot = result.best_robot
    poses = SPUN.poses()[0]
    assert free.interference(default).free and free.interference(robot).free
    for i, j in zip(*np.triu_indices(6, k=1), strict=True):
        assert pair_distances(robot, poses, i, j).min() >= default_diameter() - 1e-9
    x0, x1 = result.best_x
    assert x0 > x1  # uncrossed
    assert result.improved and result.best_loss < result.state.start_loss
    assert result.best_loss == loose.loss(result.best_x)  # a free design's loss is its objective's
    assert crossed.best_loss < result.best_loss  # the constraint costs margin
    assert free.loss(crossed.best_x) > INTERFERENCE_LOSS > max(g.best_loss for g in result.state.history)
    assert free.objective_value(free.loss(crossed.best_x)) is None


def test_an_interfering_start_is_kept_as_the_start_and_left(default):
    """A crossed start (x0 = -0.2 < x1 = 0.2) is the start; the search leaves it for a design
    that does not interfere, and is never worse than it."""
    b = default.base_anchors.copy()
    b[0, 0], b[1, 0] = -0.2, 0.2
    tangled = default.replace(base_anchors=b)
    problem = DesignProblem(tangled, SPUN, "min_margin", along_x(tangled), payload=2.0)
    assert not problem.interference(tangled).free
    result = optimise(problem, generations=10, population=10, seed=1, tolerance=0.0)
    np.testing.assert_array_equal(result.state.start_x, [-0.2, 0.2])
    assert result.state.start_loss > INTERFERENCE_LOSS and result.start_objective is None
    assert result.improved and problem.interference(result.best_robot).free
    # only the crossed corner to choose from: the best is the start or a design crossing less
    cornered = DesignProblem(tangled, SPUN, "min_margin", along_x(tangled, -0.2, -0.1)[:1]
                             + along_x(tangled, 0.1, 0.2)[1:], payload=2.0)
    stuck = optimise(cornered, generations=4, population=5, seed=0, tolerance=1e-3)
    assert stuck.best_loss <= stuck.state.start_loss and not cornered.interference(stuck.best_robot).free
    # its losses agree to 1e-3 (all 1e100 · (1 + a few mm)), but a tangled population has not converged
    assert np.std(stuck.state.losses) <= 1e-3 * np.mean(stuck.state.losses)
    assert not stuck.converged and stuck.state.generation == 4


def test_resume_is_bit_for_bit_with_interfering_candidates(default):
    """The resumed search of a problem where most candidates interfere (their losses the
    penalty's) equals the straight one."""
    problem = DesignProblem(default, SPUN, "min_margin", along_x(default), payload=2.0)
    options = {"population": 5, "seed": 7, "tolerance": 0.0}
    straight = optimise(problem, generations=6, **options)
    assert any(v > INTERFERENCE_LOSS for batch in straight.state.batches for v in batch.losses)
    states: list[DesignState] = []
    optimise(problem, generations=3, on_generation=states.append, **options)
    saved = DesignState.from_json(json.loads(json.dumps(states[-1].to_json())))
    resumed = optimise(problem, generations=6, resume=saved, **options)
    assert resumed.state.history == straight.state.history
    assert resumed.state.batches == straight.state.batches
    np.testing.assert_array_equal(resumed.best_x, straight.best_x)


def test_bad_interference_settings_are_named(default):
    with pytest.raises(DesignError) as caught:
        DesignProblem(default, SPUN, "min_margin", along_x(default), interference_free="yes",  # type: ignore[arg-type]
                      cable_diameter=-0.01)
    text = str(caught.value)
    assert "interference_free: expected true or false, got 'yes'" in text, text
    assert "cable_diameter" in text and "-0.01" in text, text
