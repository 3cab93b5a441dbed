"""The two built-in 8-cable robots: loading, geometry, and adaptive tracking with the
tensions distributed within the cable limits (suspended8 distributes in closed form,
constrained8 by QP).

When every command is feasible the cables produce exactly the wrench the control law asks
for, so the closed loop is that of the platform alone: an 8-cable robot must then track
exactly like the 6-cable default robot does with the same platform and law.
"""

from __future__ import annotations

import numpy as np
import pytest

import cablesim
from cablesim.analysis import workspace as ws
from cablesim.control.laws import make_controller
from cablesim.sim.simulator import SimulationResult, simulate

REDUNDANT = ("suspended8", "constrained8")
CASES = [(robot, law) for robot in REDUNDANT for law in ("adaptive", "slotine-li")]
SHORT_S = 1.0  # long enough for m̂ to climb most of the way from Table 2's 1 kg
TRUE_MASS = 15.0


def run(robot_name: str, law: str, duration: float | None) -> tuple:
    """(the controller, the trajectory it tracked, the run)."""
    config = cablesim.load(robot_name)
    controller = make_controller(law, config.robot, config.estimate, config.gains)
    result = simulate(config.robot, controller, config.trajectory, duration=duration)
    return controller, config.trajectory, result


@pytest.fixture(scope="module")
def short_runs() -> dict[tuple[str, str], tuple]:
    laws = ("adaptive", "slotine-li")
    return {case: run(*case, SHORT_S) for case in [*CASES, *(("default", law) for law in laws)]}


def assert_commands_realised(controller, trajectory, result: SimulationResult, every: int = 10) -> None:
    """At every `every`-th sample, the recorded tensions are within the robot's limits and
    produce the wrench the law asked for (K u = w): the distribution never failed."""
    robot = controller.robot
    slack = 1e-9 * robot.tension_max.max()
    assert np.all(result.tensions >= robot.tension_min - slack)
    assert np.all(result.tensions <= robot.tension_max + slack)
    for k in range(0, len(result.times), every):
        wrench = controller.wrench(result.q[k], result.qd[k], trajectory.evaluate(result.times[k]),
                                   result.estimate[k])
        produced = robot.structure_matrix(result.q[k]) @ result.tensions[k]
        assert np.linalg.norm(produced - wrench) <= 1e-8 * np.linalg.norm(wrench), (
            f"t = {result.times[k]:.3f} s: the tensions do not produce the commanded wrench")


# ----------------------------------------------------------------- the robot files
@pytest.mark.parametrize(("name", "method", "tension_min"),
                         [("suspended8", "closed-form", 2.0), ("constrained8", "qp", 10.0)])
def test_loads_by_name(name, method, tension_min):
    assert name in cablesim.robot_names()
    robot = cablesim.load_robot(name)
    assert robot.name == name and robot.n_cables == 8
    assert robot.tension_method == method
    np.testing.assert_array_equal(robot.tension_min, tension_min)
    config = cablesim.load(name)
    np.testing.assert_array_equal(robot.params, cablesim.load_robot("default").params)  # Table 1
    np.testing.assert_array_equal(config.estimate, cablesim.load("default").estimate)  # Table 2


@pytest.mark.parametrize("name", REDUNDANT)
def test_scenario_is_well_conditioned_and_inside(name):
    config = cablesim.load(name)
    robot = config.robot
    times = np.linspace(0.0, config.trajectory.duration, 1001)
    q, _, _ = config.trajectory.evaluate(times)
    singular = np.linalg.svd(robot.structure_matrix(q), compute_uv=False)
    assert np.max(singular[:, 0] / singular[:, -1]) < 5.0
    assert np.min(singular[:, -1]) > 0.4
    for dynamic in (False, True):
        check = ws.trajectory_margins(robot, config.trajectory, times, dynamic=dynamic)
        assert check.inside and check.margin_min_N > 30.0


def test_suspended_anchors_are_above_and_constrained_ones_on_both_sides():
    for name, below in (("suspended8", 0), ("constrained8", 4)):
        config = cablesim.load(name)
        q, _, _ = config.trajectory.evaluate(np.linspace(0.0, config.trajectory.duration, 201))
        height = config.robot.base_anchors[:, 2]
        lowest = q[:, 2].min() - 0.5
        highest = q[:, 2].max() + 0.5
        assert np.sum(height < lowest) == below
        assert np.sum(height > highest) == 8 - below


# ----------------------------------------------------------------- tracking
@pytest.mark.compiler
@pytest.mark.parametrize("case", CASES, ids=["-".join(c) for c in CASES])
def test_tracks_the_start_within_the_tension_limits(short_runs, case):
    controller, trajectory, result = short_runs[case]
    assert_commands_realised(controller, trajectory, result)
    assert result.clamped.sum() == 0
    assert result.position_error.max() < 0.03
    assert result.estimate[-1, 0] > 0.8 * TRUE_MASS  # the mass estimate climbs from 1 kg


@pytest.mark.compiler
@pytest.mark.parametrize("case", CASES, ids=["-".join(c) for c in CASES])
def test_closed_loop_is_that_of_the_platform_alone(short_runs, case):
    """Same platform, law and gains as the 6-cable default robot, the scenario only moved
    up: with every command realised exactly the errors and estimates are the same."""
    *_, result = short_runs[case]
    *_, reference = short_runs[("default", case[1])]
    np.testing.assert_allclose(result.q - result.q_desired, reference.q - reference.q_desired,
                               atol=1e-9)
    np.testing.assert_allclose(result.estimate, reference.estimate, rtol=1e-7, atol=1e-8)


@pytest.mark.compiler
@pytest.mark.parametrize("method", ["puncture", "barycentre"])
def test_suspended8_tracks_within_the_limits_with_each_variant(method):
    """The C loop distributing by the puncture method or the barycentre: every command
    realised within the limits, so the closed loop is that of the platform alone."""
    config = cablesim.load("suspended8")
    robot = config.robot.replace(tension_method=method)
    controller = make_controller("adaptive", robot, config.estimate, config.gains)
    result = simulate(robot, controller, config.trajectory, duration=SHORT_S)
    assert_commands_realised(controller, config.trajectory, result)
    assert result.clamped.sum() == 0
    assert result.position_error.max() < 0.03
    *_, reference = run("default", "adaptive", SHORT_S)
    np.testing.assert_allclose(result.q - result.q_desired, reference.q - reference.q_desired, atol=1e-9)


FULL_CASES = [pytest.param(case, id="-".join(case),
                           marks=[pytest.mark.slow] if case[0] == "constrained8" else [])
              for case in CASES]


@pytest.mark.compiler
@pytest.mark.parametrize("case", FULL_CASES)
def test_full_scenario(case):
    controller, trajectory, result = run(*case, None)
    assert result.times[-1] == pytest.approx(trajectory.duration)
    assert_commands_realised(controller, trajectory, result, every=50)
    assert result.clamped.sum() == 0
    summary = result.summary()
    assert summary["max_position_error_m"] < 0.03
    assert summary["final_position_error_m"] < 1e-3
    assert summary["final_params"][0] == pytest.approx(TRUE_MASS, rel=0.01)
