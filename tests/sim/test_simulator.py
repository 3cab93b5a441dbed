"""Closed-loop simulation: the C loop against the NumPy oracle (tests/oracle.py) for every
law and tension distribution, the paper's results, and what a run refuses or reports."""

import os
import re
import subprocess
import sys
from importlib import resources

import numpy as np
import pytest

from cablesim.control import gains as defaults
from cablesim.control.gains import ControlGains
from cablesim.control.laws import AdaptiveController, make_controller
from cablesim.failures import SimulationDiverged
from cablesim.io import robot_file
from cablesim.model.parameters import about_reference_point
from cablesim.model.robot import CableRobot
from cablesim.model.trajectories import MinimumJerkMove, PaperTrajectory
from cablesim.sim.plant import Plant, RunLimits
from cablesim.sim.simulator import RunSummary, SimulationResult, check_trajectory, simulate
from tests import oracle

LAWS = ("inverse-dynamics", "adaptive", "slotine-li")
TOLERANCE = 1e-9


@pytest.fixture(scope="module")
def cfg():
    return robot_file.load()


def run(cfg, name, estimate, robot=None, rate_hz=None, **kwargs):
    trajectory = kwargs.pop("trajectory", cfg.trajectory)
    gains = kwargs.pop("gains", cfg.gains)
    robot = cfg.robot if robot is None else robot
    law = make_controller(name, robot, estimate, gains, rate_hz=rate_hz)
    return simulate(robot, law, trajectory, **kwargs)


LOWER, UPPER = np.array([10.0] * 4 + [200.0] * 4), np.array([400.0] * 4 + [1000.0] * 4)


def tight_constrained8():
    """constrained8 with top winches of 10 … 400 N and bottom ones of 200 … 1000 N: the
    middle of the limits is no equilibrium, so the QP holds cables at their limits."""
    robot = robot_file.load("constrained8").robot
    return CableRobot(robot.platform_anchors, robot.base_anchors, robot.params, tension_min=LOWER,
                      tension_max=UPPER, tension_method="qp", name="constrained8-tight")


def assert_matches_oracle(cfg, robot, name, duration, control_period=0):
    dt = 1e-3
    result = run(cfg, name, cfg.estimate, robot=robot, duration=duration,
                 rate_hz=None if not control_period else 1 / (control_period * dt))
    law = oracle.NumpyLaw(name, robot, cfg.gains)
    expected = oracle.run(law, robot, cfg.trajectory, result.q[0], result.qd[0], result.estimate[0],
                          len(result.times) - 1, dt, control_period)
    for field in ("q", "qd", "tensions", "estimate"):
        actual, wanted = getattr(result, field), expected[field]
        scale = max(1.0, float(np.abs(wanted).max()))
        assert np.abs(actual - wanted).max() <= TOLERANCE * scale, field
    assert np.array_equal(result.clamped, expected["clamped"])
    assert np.array_equal(result.feasible, expected["feasible"])
    return result


@pytest.mark.compiler
@pytest.mark.parametrize("robot", ["default", "suspended8", "constrained8"])  # exact, closed form, qp
@pytest.mark.parametrize("name", LAWS)
def test_the_c_loop_agrees_with_the_numpy_oracle(cfg, robot, name):
    assert_matches_oracle(cfg, robot_file.load(robot).robot, name, 0.2)


@pytest.mark.compiler
@pytest.mark.parametrize("name", LAWS)
def test_the_c_loop_agrees_with_the_oracle_where_the_qp_bounds_are_active(cfg, name):
    robot = tight_constrained8()
    result = assert_matches_oracle(cfg, robot, name, 0.2)
    at_bound = np.isclose(result.tensions, LOWER) | np.isclose(result.tensions, UPPER)
    assert at_bound.any(axis=1).mean() > 0.5 and result.feasible.all()  # the active set did work


def ten_parameter_gains(cfg, params):
    """The paper's gains, with the adaptation rates of a 10-parameter platform derived for it."""
    given = {key: getattr(cfg.gains, key) for key in defaults.GAIN_KEYS if key != "gamma_inv"}
    return ControlGains(**defaults.derive_gains(params, cfg.robot.gravity, given))


@pytest.mark.compiler
@pytest.mark.parametrize("robot, name", [("default", "inverse-dynamics"), ("default", "adaptive"),
                                         ("suspended8", "slotine-li"), ("suspended8", "adaptive")])
def test_a_ten_parameter_platform_agrees_with_the_oracle(cfg, robot, name):
    """A platform posed at a reference point 5 cm off its centre of mass (the 10-parameter
    model): every law adapts or uses all ten parameters, continuous and sampled, from Table
    2 with its centre of mass at the reference point, which the projection first makes
    physically consistent (Table 2 breaks the triangle inequalities)."""
    base = robot_file.load(robot).robot
    ten = CableRobot(base.platform_anchors, base.base_anchors,
                     about_reference_point(base.params, [0.02, -0.01, 0.05]), tension_min=base.tension_min,
                     tension_max=base.tension_max, tension_method=base.tension_method)
    assert ten.model.size == 10
    gains = ten_parameter_gains(cfg, ten.params)
    estimate = about_reference_point(cfg.estimate, [0.0, 0.0, 0.0])
    for period in (0, 2):
        dt = 1e-3
        law = make_controller(name, ten, estimate, gains,
                              rate_hz=None if not period else 1 / (period * dt))
        result = simulate(ten, law, cfg.trajectory, duration=0.2)
        expected = oracle.run(oracle.NumpyLaw(name, ten, gains), ten, cfg.trajectory,
                              result.q[0], result.qd[0], result.estimate[0], 200, dt, period)
        np.testing.assert_allclose(result.q, expected["q"], atol=1e-12)
        np.testing.assert_allclose(result.tensions, expected["tensions"], rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(result.estimate, expected["estimate"], rtol=1e-9, atol=1e-12)
        assert result.estimate.shape == (201, 10)
        if law.adaptive:  # projected at the start, and the first moments moved from zero
            assert np.abs(result.estimate[0] - estimate).max() > 0.1
            assert np.abs(result.estimate[-1, 1:4]).min() > 0
        assert result.summary()["final_params"] == result.estimate[-1].tolist()


@pytest.mark.compiler
@pytest.mark.parametrize("robot, name", [("default", "adaptive"), ("suspended8", "slotine-li"),
                                         ("constrained8", "inverse-dynamics")])
def test_a_sampled_controller_agrees_with_the_oracle(cfg, robot, name):
    """Every 2nd step: the command held, ρ̂ ← Π(ρ̂ + T ρ̂̇) at the samples."""
    assert_matches_oracle(cfg, robot_file.load(robot).robot, name, 0.2, control_period=2)


@pytest.mark.slow
@pytest.mark.parametrize("robot", ["default", "suspended8", "constrained8"])
@pytest.mark.parametrize("name", LAWS)
def test_every_law_and_distribution_sampled_agrees_with_the_oracle(cfg, robot, name):
    assert_matches_oracle(cfg, robot_file.load(robot).robot, name, 0.3, control_period=3)


@pytest.mark.compiler
def test_inverse_dynamics_with_true_parameters_tracks_exactly(cfg):
    result = run(cfg, "inverse-dynamics", cfg.robot.params)
    assert result.position_error.max() < 1e-6
    assert result.tensions.min() > 0


@pytest.mark.compiler
def test_inverse_dynamics_with_table2_sags(cfg):
    result = run(cfg, "inverse-dynamics", cfg.estimate, keep_going=True)  # through the floor
    sag = result.q_desired[-1, 2] - result.q[-1, 2]
    assert sag > 1.0
    # The static sag of the 1 kg estimate: (m - m̂) g / (m̂ K_P), an independent formula.
    assert sag == pytest.approx((15.0 - 1.0) * 9.81 / (1.0 * 100.0), rel=0.01)
    # It sinks through the floor of the default robot's frame (z = 0), which is reported.
    assert result.q[-1, 2] < -0.3
    violation = result.limit_violation
    assert violation["cause"] == "left-frame" and not violation["stopped"] and not result.stopped
    first = int(np.argmax(result.q[:, 2] < 0.0))
    assert violation["time_s"] == pytest.approx(result.times[first])
    assert violation["samples_outside"] == int(np.count_nonzero(result.q[:, 2] < 0.0))
    assert "below the floor at z = 0 m" in violation["message"]
    assert f"at worst z = {result.q[:, 2].min():.4g} m" in violation["message"]


@pytest.mark.compiler
def test_a_run_that_leaves_the_frame_stops_there_with_its_cause(cfg):
    result = run(cfg, "inverse-dynamics", cfg.estimate)
    below = np.flatnonzero(result.q[:, 2] < 0.0)
    assert result.stopped and list(below) == [len(result.times) - 1]  # the first sample under the floor
    assert result.times[-1] < 1.0 and result.duration_s == result.times[-1]
    assert all(len(a) == len(result.times) for a in result.arrays().values())
    summary = result.summary()
    assert summary["limit_violation"]["cause"] == "left-frame"
    assert summary["limit_violation"]["time_s"] == result.times[-1]
    # summary-only runs stop at the same sample with the same statistics
    quick = run(cfg, "inverse-dynamics", cfg.estimate, record="summary")
    assert quick.summary()["limit_violation"] == summary["limit_violation"]
    assert quick.stats == result.stats


@pytest.mark.compiler
def test_a_frame_of_the_callers_and_the_cable_length_range_stop_a_run(cfg):
    robot = cfg.robot
    law = make_controller("inverse-dynamics", robot, cfg.estimate, cfg.gains)
    box = RunLimits(frame=((-3.0, 3.0), (-3.0, 3.0), (0.5, 3.0)))
    result = simulate(Plant(robot, limits=box), law, cfg.trajectory)
    assert result.stopped and result.q[-1, 2] < 0.5 <= result.q[-2, 2]
    assert "below the frame's bottom at z = 0.5 m" in result.limit_violation["message"]
    # the lengths along the path, and a range that the sag leaves
    lengths = robot.cable_lengths(cfg.trajectory.evaluate(np.linspace(0, 10, 101))[0])
    limit = float(lengths.max()) + 0.05
    plant = Plant(robot, limits=RunLimits(check_frame=False, cable_length_max=limit))
    result = simulate(plant, law, cfg.trajectory)
    measured = robot.cable_lengths(result.q)
    assert result.stopped and result.limit_violation["cause"] == "cable-length"
    assert measured[-1].max() > limit and measured[:-1].max() <= limit
    cable = int(np.argmax(measured[-1]))
    assert result.limit_violation["message"].startswith(f"cable {cable}'s length left its range")
    with pytest.raises(ValueError, match=r"simulation.cable_length_min\[0\] = 9 m exceeds"):
        Plant(robot, limits=RunLimits(cable_length_min=(9.0,) + (0.0,) * 5, cable_length_max=5.0))


def broken_cogiro(simulation: str = "") -> str:
    """CoGiRo whose cable 0 breaks at t = 2 s (issue 18: it ran on, 98° off), its frame not
    checked so that the orientation alone stops the run; ``simulation``: more of [simulation]."""
    settings = f"\ncheck_frame = false\n{simulation}"
    text, found = re.subn(r"^\[simulation\].*$", lambda header: header[0] + settings,
                          robot_file.builtin_text("cogiro"), count=1, flags=re.M)
    assert found == 1
    return text + '\n[[events]]\nkind = "cable-break"\ntime = 2.0\ncable = 0\n'


@pytest.mark.compiler
def test_a_run_that_turns_the_platform_over_stops_there_as_diverged():
    """The adaptive law on CoGiRo after a cable break: the orientation error passes the
    default 90° at t = 5.374 s, where the run stops; going on, the platform spins (786°)."""
    cfg = robot_file.loads(broken_cogiro())
    law = make_controller("adaptive", cfg.robot, cfg.estimate, cfg.gains)
    result = simulate(cfg.plant, law, cfg.trajectory)
    degrees = np.degrees(result.orientation_error)
    assert result.stopped and degrees[-1] > 90.0 >= degrees[:-1].max()  # the first sample beyond
    assert result.times[-1] == pytest.approx(5.374)
    violation = result.limit_violation
    assert violation["cause"] == "diverged" and violation["stopped"] and violation["samples_outside"] == 1
    assert violation["message"] == (f"the run diverged: the orientation error reached {degrees[-1]:.4g}°, "
                                    "beyond 90°")
    going = simulate(cfg.plant, law, cfg.trajectory, keep_going=True)
    turned = np.degrees(going.orientation_error) > 90.0
    assert going.times[-1] == 20.0 and not going.stopped and turned.sum() > 10_000
    assert going.limit_violation == {**violation, "stopped": False, "samples_outside": int(turned.sum())}
    # the robot file's bound: 45° stops it half a second after the break
    strict = robot_file.loads(broken_cogiro("max_orientation_error_deg = 45.0\n"))
    early = simulate(strict.plant, law, strict.trajectory)
    degrees = np.degrees(early.orientation_error)
    assert early.limit_violation["cause"] == "diverged" and degrees[-1] > 45.0 >= degrees[:-1].max()
    assert 2.0 < early.times[-1] < 3.0 and early.limit_violation["message"].endswith("beyond 45°")


@pytest.mark.compiler
@pytest.mark.parametrize("name", ["adaptive", "slotine-li"])
def test_adaptive_laws_from_table2_converge(cfg, name):
    result = run(cfg, name, cfg.estimate)
    summary = result.summary()
    assert summary["final_position_error_m"] < 1e-3
    assert abs(summary["final_params"][0] - 15.0) < 0.15
    assert summary["min_tension_N"] > 0 and summary["clamped_steps"] == 0


@pytest.mark.compiler
def test_adaptive_error_shrinks_over_a_short_horizon(cfg):
    result = run(cfg, "adaptive", cfg.estimate, duration=3.0)
    early = result.position_error[result.times < 0.5].max()
    late = result.position_error[result.times > 2.5].max()
    assert late < 0.05 * early


@pytest.mark.compiler
def test_a_summary_only_run_keeps_the_same_statistics(cfg):
    law = make_controller("slotine-li", cfg.robot, cfg.estimate, cfg.gains)
    full = simulate(cfg.robot, law, cfg.trajectory, duration=1.0)
    brief = simulate(cfg.robot, law, cfg.trajectory, duration=1.0, record="summary")
    assert isinstance(brief, RunSummary) and not isinstance(brief, SimulationResult)
    a, b = full.summary(), brief.summary()
    for key in a:
        if key != "wall_time_s":
            assert a[key] == b[key], key
    # ... and they are the statistics of the recorded samples
    position = full.position_error
    assert a["rms_position_error_m"] == pytest.approx(np.sqrt(np.mean(position**2)), rel=1e-12)
    assert a["max_position_error_m"] == position.max() and a["final_position_error_m"] == position[-1]
    assert a["min_tension_N"] == full.tensions.min() and a["max_tension_N"] == full.tensions.max()
    assert a["final_params"] == full.estimate[-1].tolist()


@pytest.mark.compiler
def test_the_plant_is_its_own_input(cfg):
    """A controller built on a 10 % lighter model drives the true plant: the run differs
    from the one where model and plant agree (inverse dynamics with the model's mass)."""
    robot = cfg.robot
    light = CableRobot(robot.platform_anchors, robot.base_anchors, robot.params * [0.9, 1, 1, 1, 1, 1, 1])
    law = make_controller("inverse-dynamics", light, light.params, cfg.gains)
    on_true = simulate(robot, law, cfg.trajectory, duration=2.0)
    on_model = simulate(light, law, cfg.trajectory, duration=2.0)
    assert on_model.position_error.max() < 1e-6  # the model is exact for its own plant
    sag = on_true.q_desired[-1, 2] - on_true.q[-1, 2]
    assert sag == pytest.approx(1.5 * 9.81 / (13.5 * 100.0), rel=0.02)  # (m − m̂) g / (m̂ K_P)


@pytest.mark.compiler
def test_plant_clamps_negative_tensions_and_counts_them(cfg):
    # DEFAULT_ROBOT.md: at 20° amplitude a cable would have to push (-8 N).
    steep = PaperTrajectory(amplitude_deg=20.0)
    result = run(cfg, "inverse-dynamics", cfg.robot.params, trajectory=steep, duration=4.0)
    assert result.tensions.min() < 0
    assert result.clamped.sum() > 0
    assert result.clamped.sum() >= np.sum(np.any(result.tensions < 0, axis=1))
    np.testing.assert_array_equal(result.applied, np.clip(result.tensions, 0.0, 1000.0))


def _stiff(cfg):
    return cfg.gains.__class__(**{**cfg.gains.__dict__, "kp": np.full(6, 1e6), "kd": np.full(6, 2e3)})


@pytest.fixture
def past_the_step_check(monkeypatch):
    """These runs go beyond RK4's stability on purpose, which simulate() refuses before the
    run (test_stiff_gains_are_refused_before_the_run): let them reach the run itself."""
    monkeypatch.setattr("cablesim.sim.simulator.check_step_size", lambda controller, trajectory, dt: None)


def test_stiff_gains_are_refused_before_the_run(cfg):
    with pytest.raises(ValueError, match="dt = 0.01 s is too long for RK4.*kp.* = 1e"):
        run(cfg, "inverse-dynamics", cfg.robot.params, gains=_stiff(cfg), duration=2.0, dt=0.01)


@pytest.mark.compiler
def test_the_plant_saturates_at_the_upper_tension_limit(cfg, past_the_step_check):
    """Gains far beyond RK4's stability on the default robot's 1000 N winches: every applied
    tension stays within [0, 1000] N, so the loop stays bounded, and the saturated steps are counted."""
    result = run(cfg, "inverse-dynamics", cfg.robot.params, gains=_stiff(cfg), duration=0.5, dt=0.01)
    above = np.any(result.tensions > cfg.robot.tension_max, axis=1)
    assert above.any() and result.clamped[above].all()
    assert result.summary()["clamped_steps"] >= int(above.sum())
    assert result.applied.max() <= 1000.0


@pytest.mark.compiler
@pytest.mark.parametrize("law", LAWS)
@pytest.mark.parametrize("gains", [{"gamma_inv": [1e9] * 7}, {"gamma_inv": [1e200] * 7},
                                   {"kp": [1e6] * 6, "kd": [2e3] * 6}])
def test_a_blow_up_gets_the_oracles_verdict(cfg, law, gains, past_the_step_check):
    """Blow-ups of every kind (the estimate running away to inf, gains past RK4's
    stability), on winches without an upper limit: the same step and cause as the NumPy
    loop, never a message from inside C or NumPy."""
    robot = cfg.robot
    unlimited = CableRobot(robot.platform_anchors, robot.base_anchors, robot.params)
    settings = cfg.gains.__class__(**{**cfg.gains.__dict__, **{k: np.array(v) for k, v in gains.items()}})
    controller = make_controller(law, unlimited, cfg.estimate, settings)
    dt = 0.01
    expected = oracle.run(oracle.NumpyLaw(law, unlimited, settings), unlimited, cfg.trajectory,
                          *cfg.trajectory.evaluate(0.0)[:2], controller.estimate, 50, dt)
    anywhere = Plant(unlimited, limits=RunLimits(check_frame=False, max_orientation_error=np.inf))
    try:  # the hard failures, without the run's limits (the frame) that would stop it first
        result = simulate(anywhere, controller, cfg.trajectory, duration=0.5, dt=dt)
    except SimulationDiverged as error:
        step, cause = expected["failure"]
        assert (error.time, error.cause) == (pytest.approx(step * dt), cause)
        assert str(error).startswith(f"the simulation diverged at t = {step * dt:.3f} s: ")
    else:
        assert "failure" not in expected
        np.testing.assert_allclose(result.q, expected["q"], atol=1e-9)


@pytest.mark.compiler
def test_the_step_size_is_checked_on_the_trajectory_that_runs(cfg):
    """One controller, two desired motions: the adaptation loops are excited by the
    accelerations of the trajectory simulate is given, so a fast lift refuses a step that
    hovering takes."""
    home = np.asarray(cfg.trajectory.evaluate(0.0)[0])
    hover = MinimumJerkMove(start=tuple(home), goal=tuple(home), duration=1.0)
    lift = MinimumJerkMove(start=tuple(home), goal=tuple(home + [0, 0, 0.5, 0, 0, 0]), duration=0.2)
    law = make_controller("slotine-li", cfg.robot, cfg.estimate, cfg.gains)
    with pytest.raises(ValueError, match=r"dt = 0.02 s is too long for RK4 .* sliding variable of z with "
                                         r"estimate 0 adapting"):
        simulate(cfg.robot, law, lift, dt=0.02)
    assert simulate(cfg.robot, law, hover, dt=0.02, record="summary").duration_s == 1.0  # checked, and run


@pytest.mark.compiler
def test_simulate_takes_a_trajectory_only(cfg):
    law = make_controller("adaptive", cfg.robot, cfg.estimate, cfg.gains)
    with pytest.raises(TypeError, match="trajectory must be a Trajectory, got tuple"):
        simulate(cfg.robot, law, cfg.trajectory.evaluate(0.0))


@pytest.mark.compiler
def test_trajectory_through_a_singular_structure_matrix_is_refused(cfg):
    # Platform anchors sit 0.1 m above C: at z = 2.9 every cable is horizontal.
    up = MinimumJerkMove(start=(0, 0, 1.0, 0, 0, 0), goal=(0, 0, 2.9, 0, 0, 0), duration=2.0)
    with pytest.raises(ValueError, match="structure matrix is invertible"):
        run(cfg, "adaptive", cfg.estimate, trajectory=up)


def test_trajectory_through_gimbal_lock_is_refused(cfg):
    tilt = MinimumJerkMove(start=(0, 0, 1.0, 0, 0, 0), goal=(0, 0, 1.0, 0, np.pi / 2, 0), duration=2.0)
    with pytest.raises(ValueError, match="θ2 = ±π/2"):
        run(cfg, "inverse-dynamics", cfg.estimate, trajectory=tilt)


def test_gimbal_lock_crossed_between_two_samples_of_the_path_is_refused(cfg):
    """θ2 from 0 to 2 rad in 1 s passes π/2 at 3.6 rad/s, 36 mrad between the 10 ms samples
    of the check: no sample is near it, but cos θ2 changes sign."""
    through = MinimumJerkMove(start=(0, 0, 1.0, 0, 0, 0), goal=(0, 0, 1.0, 0, 2.0, 0), duration=1.0)
    q_d = through.evaluate(np.linspace(0.0, 1.0, 101))[0]
    assert np.abs(np.cos(q_d[:, 4])).min() > 1e-3
    with pytest.raises(ValueError, match=r"reaches θ2 = ±π/2 by t = 0.670 s"):
        check_trajectory(cfg.robot, through, 1.0)
    # a path that stops short of gimbal lock (|cos θ2| = 5e-4, P(Θ) still regular) is one to follow
    short = MinimumJerkMove(start=(0, 0, 1.0, 0, 0, 0), goal=(0, 0, 1.0, 0, np.pi / 2 - 5e-4, 0),
                            duration=2.0)
    check_trajectory(cfg.robot, short, 2.0)


@pytest.mark.compiler
@pytest.mark.parametrize("kwargs, match", [({"dt": 0.0}, "dt"), ({"duration": -1.0}, "duration"),
                                           ({"record": "some"}, "record"), ({"seed": -1}, "seed"),
                                           ({"rate_hz": 300.0}, "whole number of steps")])
def test_bad_run_settings_are_refused(cfg, kwargs, match):
    with pytest.raises(ValueError, match=match):
        run(cfg, "adaptive", cfg.estimate, **kwargs)


@pytest.mark.compiler
def test_commands_outside_the_tension_limits_are_counted(cfg):
    # From Table 2 (m̂ = 1 kg) the first commands ask each cable for about 2 N, below 30 N.
    robot = cfg.robot
    strict = CableRobot(robot.platform_anchors, robot.base_anchors, robot.params, tension_min=30.0,
                        tension_max=1000.0)
    result = run(cfg, "adaptive", cfg.estimate, robot=strict, duration=0.2)
    below = np.any(result.tensions < 30.0, axis=1)
    assert below[0] and np.array_equal(~result.feasible, below)
    assert result.summary()["infeasible_steps"] == int(below.sum())


@pytest.mark.compiler
@pytest.mark.parametrize("rate_hz", [None, 1000.0])
def test_exact_inverse_dynamics_error_follows_the_linear_error_dynamics(cfg, rate_hz):
    """With ρ̂ = ρ the closed loop is q̃̈ + K_D q̃̇ + K_P q̃ = 0 exactly: from an offset e0 at
    rest, with K_P = 100 and K_D = 20 (critically damped), q̃(t) = e0 (1 + 10 t) e^(−10 t).
    Sampled at 1 kHz the hold delays the control by about dt/2, a relative error of a few
    0.1 %."""
    q0, qd0, _ = cfg.trajectory.evaluate(0.0)
    offset = np.array([0.02, -0.01, 0.03, 0.01, -0.02, 0.015])
    result = run(cfg, "inverse-dynamics", cfg.robot.params, rate_hz=rate_hz, duration=1.0,
                 initial_state=(q0 + offset, qd0))
    t = result.times[:, None]
    expected = offset * (1 + 10 * t) * np.exp(-10 * t)
    tolerance = 1e-9 if rate_hz is None else 5e-3 * np.abs(offset).max()
    np.testing.assert_allclose(result.q - result.q_desired, expected, atol=tolerance)
    if rate_hz is not None:
        assert np.abs(result.q - result.q_desired - expected).max() > 1e-7  # the hold shows


@pytest.mark.compiler
def test_initial_state_is_checked(cfg):
    with pytest.raises(ValueError, match="initial q"):
        run(cfg, "adaptive", cfg.estimate, duration=0.1, initial_state=(np.zeros(5), np.zeros(6)))


@pytest.mark.compiler
def test_simulate_refuses_a_subclass_that_may_change_the_law(cfg):
    class Tweaked(AdaptiveController):
        def wrench(self, q, qd, desired, estimate=None):
            return 1.1 * super().wrench(q, qd, desired, estimate)

    law = Tweaked(cfg.robot, cfg.estimate, cfg.gains)
    with pytest.raises(TypeError, match="Tweaked.*your own loop"):
        simulate(cfg.robot, law, cfg.trajectory, duration=0.1)


@pytest.mark.compiler
def test_a_controller_for_another_robot_is_refused(cfg):
    other = robot_file.load("suspended8").robot
    law = make_controller("adaptive", other, cfg.estimate, cfg.gains)
    with pytest.raises(ValueError, match="8 cables, the plant 6"):
        simulate(cfg.robot, law, cfg.trajectory, duration=0.1)


@pytest.mark.compiler
def test_progress_is_reported_and_an_interrupt_stops_the_run(cfg):
    law = make_controller("adaptive", cfg.robot, cfg.estimate, cfg.gains)
    reports = []
    simulate(cfg.robot, law, cfg.trajectory, duration=2.0, progress=reports.append)
    assert reports == sorted(reports) and reports[-1] == 1.0 and len(reports) > 3

    def interrupt(fraction):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        simulate(cfg.robot, law, cfg.trajectory, duration=2.0, progress=interrupt)
    again = simulate(cfg.robot, law, cfg.trajectory, duration=0.1)  # still works
    assert again.summary()["final_position_error_m"] >= 0


@pytest.mark.compiler
@pytest.mark.parametrize("kwargs, match", [
    ({"duration": 1.0, "dt": 0.3}, "does not divide"),
    ({"duration": 1e9}, "memory"),
])
def test_unworkable_run_sizes_are_refused_up_front(cfg, kwargs, match):
    with pytest.raises(ValueError, match=match):
        run(cfg, "adaptive", cfg.estimate, **kwargs)


def test_without_a_compiler_the_command_says_what_to_install(tmp_path):
    """A new machine with no C compiler (here $CC points nowhere, and the library cache is
    empty): one line saying what to install, no traceback."""
    env = {**os.environ, "CC": str(tmp_path / "no-cc"), "CABLESIM_CACHE_DIR": str(tmp_path / "cache")}
    done = subprocess.run([sys.executable, "-m", "cablesim", "simulate", "--controller", "adaptive",
                           "--duration", "0.1", "--out", str(tmp_path / "out")], env=env, capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert "is no program" in done.stderr and "apt install gcc" in done.stderr
    assert not (tmp_path / "out").exists()


@pytest.mark.compiler
@pytest.mark.parametrize("method", ["min-1-norm", "min-inf-norm"])
# The adaptive law in the quick set; the others (3 s each) in the slow one.
@pytest.mark.parametrize("name", [law if law == "adaptive" else pytest.param(law, marks=pytest.mark.slow)
                                  for law in LAWS])
def test_the_linear_programs_in_the_c_loop_agree_with_the_oracle(cfg, method, name):
    """suspended8 distributing by a linear program: the C loop's simplex method in every
    law, continuous and sampled, against the oracle's HiGHS (then DAQP on the optimal face)."""
    robot = robot_file.load("suspended8").robot.replace(tension_method=method)
    assert_matches_oracle(cfg, robot, name, 0.2)
    assert_matches_oracle(cfg, robot, name, 0.2, control_period=2)


@pytest.mark.compiler
@pytest.mark.parametrize("method", ["min-1-norm", "min-inf-norm"])
def test_the_linear_programs_track_the_scenario_within_the_limits(tmp_path, method):
    """suspended8's robot file with ``[tensions] method`` a linear program, its 10 s scenario:
    every command met its wrench within the limits, so the motion is that of Pott's closed
    form (a distribution that realises the wrench does not change it): exact with the true
    platform, converging with Slotine-Li from Table 2. The tensions differ (the closed
    form's stay inside the limits, min-1-norm's rest on the lower one)."""
    eight = robot_file.load("suspended8")
    text = (resources.files("cablesim") / "robots" / "suspended8.toml").read_text()
    assert text.count('method = "closed-form"') == 1
    (tmp_path / "lp.toml").write_text(text.replace('method = "closed-form"', f'method = "{method}"'))
    robot = robot_file.load(tmp_path / "lp.toml").robot
    assert robot.tension_method == method
    for law, estimate in (("inverse-dynamics", robot.params), ("slotine-li", eight.estimate)):
        result = simulate(robot, make_controller(law, robot, estimate, eight.gains), eight.trajectory)
        closed_form = simulate(eight.robot, make_controller(law, eight.robot, estimate, eight.gains),
                               eight.trajectory)
        assert result.feasible.all() and result.stats["adaptation_paused_steps"] == 0
        assert np.all(result.tensions >= robot.tension_min) and np.all(result.tensions <= robot.tension_max)
        np.testing.assert_array_equal(result.applied, result.tensions)  # nothing for the winches to clip
        np.testing.assert_allclose(result.q, closed_form.q, rtol=0, atol=1e-9)
        assert result.position_error[result.times >= 5.0].max() < 1e-9
        assert np.abs(result.tensions - closed_form.tensions).max() > 1.0  # another distribution
