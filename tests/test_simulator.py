"""Closed-loop simulation: the paper's results, measured, and both engines in agreement."""

import numpy as np
import pytest

from cablesim import config
from cablesim.controllers import AdaptiveController, make_controller
from cablesim.robot import CableRobot
from cablesim.simulator import SimulationDiverged, simulate
from cablesim.trajectories import MinimumJerkMove, PaperTrajectory


@pytest.fixture(scope="module")
def cfg():
    return config.load()


def run(cfg, name, estimate, **kwargs):
    trajectory = kwargs.pop("trajectory", cfg.trajectory)
    gains = kwargs.pop("gains", cfg.gains)
    law = make_controller(name, cfg.robot, trajectory, estimate, gains)
    return simulate(law, **kwargs)


@pytest.mark.parametrize("robot", ["default", "suspended8"])  # exact and closed-form tensions
@pytest.mark.parametrize("name", ["inverse-dynamics", "adaptive", "slotine-li"])
def test_fast_engine_agrees_with_reference_engine(robot, name):
    cfg = config.load(robot)
    fast = run(cfg, name, cfg.estimate, duration=0.4, engine="fast")
    reference = run(cfg, name, cfg.estimate, duration=0.4, engine="reference")
    for field in ("q", "qd", "tensions", "estimate"):
        np.testing.assert_allclose(getattr(fast, field), getattr(reference, field), rtol=1e-9, atol=1e-9)
    assert np.array_equal(fast.clamped, reference.clamped)
    assert np.array_equal(fast.feasible, reference.feasible)


def test_fast_engine_refuses_a_tension_method_it_does_not_compile():
    cfg = config.load("constrained8")  # qp
    with pytest.raises(ValueError, match="engine='reference'"):
        run(cfg, "adaptive", cfg.estimate, duration=0.1, engine="fast")


def test_inverse_dynamics_with_true_parameters_tracks_exactly(cfg):
    result = run(cfg, "inverse-dynamics", cfg.robot.params)
    assert result.position_error.max() < 1e-6
    assert result.tensions.min() > 0


def test_inverse_dynamics_with_table2_sags(cfg):
    result = run(cfg, "inverse-dynamics", cfg.estimate)
    sag = result.q_desired[-1, 2] - result.q[-1, 2]
    assert sag > 1.0
    # The static sag of the 1 kg estimate: (m - m̂) g / (m̂ K_P), an independent formula.
    assert sag == pytest.approx((15.0 - 1.0) * 9.81 / (1.0 * 100.0), rel=0.01)


@pytest.mark.parametrize("name", ["adaptive", "slotine-li"])
def test_adaptive_laws_from_table2_converge(cfg, name):
    result = run(cfg, name, cfg.estimate)
    summary = result.summary()
    assert summary["final_position_error_m"] < 1e-3
    assert abs(summary["final_params"][0] - 15.0) < 0.15
    assert summary["min_tension_N"] > 0 and summary["clamped_steps"] == 0


def test_adaptive_error_shrinks_over_a_short_horizon(cfg):
    result = run(cfg, "adaptive", cfg.estimate, duration=3.0)
    early = result.position_error[result.times < 0.5].max()
    late = result.position_error[result.times > 2.5].max()
    assert late < 0.05 * early


def test_plant_clamps_negative_tensions_and_counts_them(cfg):
    # DEFAULT_ROBOT.md: at 20° amplitude a cable would have to push (-8 N).
    steep = PaperTrajectory(amplitude_deg=20.0)
    fast = run(cfg, "inverse-dynamics", cfg.robot.params, trajectory=steep, duration=4.0)
    assert fast.tensions.min() < 0
    assert fast.clamped.sum() > 0
    assert fast.clamped.sum() >= np.sum(np.any(fast.tensions < 0, axis=1))


def _stiff(cfg):
    return cfg.gains.__class__(**{**cfg.gains.__dict__, "kp": np.full(6, 1e6), "kd": np.full(6, 2e3)})


@pytest.fixture
def past_the_step_check(monkeypatch):
    """These runs go beyond RK4's stability on purpose, which simulate() refuses before the
    run (test_stiff_gains_are_refused_before_the_run): let them reach the run itself."""
    monkeypatch.setattr("cablesim.simulator.check_step_size", lambda controller, dt: None)


def test_stiff_gains_are_refused_before_the_run(cfg):
    law = make_controller("inverse-dynamics", cfg.robot, cfg.trajectory, cfg.robot.params, _stiff(cfg))
    with pytest.raises(ValueError, match="dt = 0.01 s is too long for RK4.*kp.* = 1e"):
        simulate(law, duration=2.0, dt=0.01)


def test_a_diverging_run_stops_and_both_engines_say_when_and_why(cfg, past_the_step_check):
    """Gains far beyond RK4's stability at dt = 10 ms, on winches without an upper limit."""
    robot = cfg.robot
    unlimited = CableRobot(robot.platform_anchors, robot.base_anchors, robot.params)
    verdicts = []
    for engine in ("fast", "reference"):
        law = make_controller("inverse-dynamics", unlimited, cfg.trajectory, robot.params, _stiff(cfg))
        with pytest.raises(SimulationDiverged, match=r"diverged at t = \d+\.\d+ s: ") as caught:
            simulate(law, duration=2.0, dt=0.01, engine=engine)
        verdicts.append((caught.value.time, caught.value.cause, str(caught.value)))
    assert verdicts[0] == verdicts[1]


@pytest.mark.parametrize("engine", ["fast", "reference"])
def test_the_plant_saturates_at_the_upper_tension_limit(cfg, engine, past_the_step_check):
    """The same unstable gains on the default robot's 1000 N winches: every applied tension
    stays within [0, 1000] N, so the loop stays bounded, and the saturated steps are counted."""
    law = make_controller("inverse-dynamics", cfg.robot, cfg.trajectory, cfg.robot.params, _stiff(cfg))
    result = simulate(law, duration=0.5, dt=0.01, engine=engine)
    above = np.any(result.tensions > cfg.robot.tension_max, axis=1)
    assert above.any() and result.clamped[above].all()
    assert result.summary()["clamped_steps"] >= int(above.sum())


def test_trajectory_through_a_singular_structure_matrix_is_refused(cfg):
    # Platform anchors sit 0.1 m above C: at z = 2.9 every cable is horizontal.
    up = MinimumJerkMove(start=(0, 0, 1.0, 0, 0, 0), goal=(0, 0, 2.9, 0, 0, 0), duration=2.0)
    with pytest.raises(ValueError, match="structure matrix is invertible"):
        run(cfg, "adaptive", cfg.estimate, trajectory=up)


def test_trajectory_through_gimbal_lock_is_refused(cfg):
    tilt = MinimumJerkMove(start=(0, 0, 1.0, 0, 0, 0), goal=(0, 0, 1.0, 0, np.pi / 2, 0), duration=2.0)
    with pytest.raises(ValueError, match="θ2 = ±π/2"):
        run(cfg, "inverse-dynamics", cfg.estimate, trajectory=tilt)


@pytest.mark.parametrize("kwargs, match", [({"dt": 0.0}, "dt"), ({"duration": -1.0}, "duration"),
                                           ({"engine": "gpu"}, "engine")])
def test_bad_run_settings_are_refused(cfg, kwargs, match):
    with pytest.raises(ValueError, match=match):
        run(cfg, "adaptive", cfg.estimate, **kwargs)


@pytest.mark.parametrize("engine", ["fast", "reference"])
def test_commands_outside_the_tension_limits_are_counted(cfg, engine):
    # From Table 2 (m̂ = 1 kg) the first commands ask each cable for about 2 N, below 30 N.
    robot = cfg.robot
    strict = CableRobot(robot.platform_anchors, robot.base_anchors, robot.params, tension_min=30.0,
                        tension_max=1000.0)
    law = make_controller("adaptive", strict, cfg.trajectory, cfg.estimate, cfg.gains)
    result = simulate(law, duration=0.2, engine=engine)
    below = np.any(result.tensions < 30.0, axis=1)
    assert below[0] and np.array_equal(~result.feasible, below)
    assert result.summary()["infeasible_steps"] == int(below.sum())


@pytest.mark.parametrize("engine", ["fast", "reference"])
def test_exact_inverse_dynamics_error_follows_the_linear_error_dynamics(cfg, engine):
    """With ρ̂ = ρ the closed loop is q̃̈ + K_D q̃̇ + K_P q̃ = 0 exactly: from an offset e0 at
    rest, with K_P = 100 and K_D = 20 (critically damped), q̃(t) = e0 (1 + 10 t) e^(−10 t)."""
    q0, qd0, _ = cfg.trajectory.evaluate(0.0)
    offset = np.array([0.02, -0.01, 0.03, 0.01, -0.02, 0.015])
    law = make_controller("inverse-dynamics", cfg.robot, cfg.trajectory, cfg.robot.params, cfg.gains)
    result = simulate(law, duration=1.0, engine=engine, initial_state=(q0 + offset, qd0))
    t = result.times[:, None]
    expected = offset * (1 + 10 * t) * np.exp(-10 * t)
    np.testing.assert_allclose(result.q - result.q_desired, expected, atol=1e-9)


def test_initial_state_is_checked(cfg):
    law = make_controller("adaptive", cfg.robot, cfg.trajectory, cfg.estimate, cfg.gains)
    with pytest.raises(ValueError, match="initial q"):
        simulate(law, duration=0.1, initial_state=(np.zeros(5), np.zeros(6)))


@pytest.mark.parametrize("law", ["adaptive", "slotine-li", "inverse-dynamics"])
@pytest.mark.parametrize("gains", [{"gamma_inv": [1e9] * 7}, {"gamma_inv": [1e200] * 7},
                                   {"kp": [1e6] * 6, "kd": [2e3] * 6}])
def test_both_engines_give_the_same_verdict(cfg, law, gains, past_the_step_check):
    """Blow-ups of every kind (the estimate running away to inf, gains past RK4's
    stability): the same time and cause from both engines, never a message from inside
    NumPy or numba."""
    robot = cfg.robot
    unlimited = CableRobot(robot.platform_anchors, robot.base_anchors, robot.params)
    settings = cfg.gains.__class__(**{**cfg.gains.__dict__, **{k: np.array(v) for k, v in gains.items()}})
    verdicts = []
    for engine in ("fast", "reference"):
        controller = make_controller(law, unlimited, cfg.trajectory, cfg.estimate, settings)
        try:
            result = simulate(controller, duration=0.5, dt=0.01, engine=engine)
            verdicts.append(("ran", round(float(result.position_error[-1]), 9)))
        except SimulationDiverged as error:
            verdicts.append((error.time, error.cause, str(error)))
    assert verdicts[0] == verdicts[1]


def test_the_fast_engine_refuses_a_subclass_that_may_change_the_law(cfg):
    class Tweaked(AdaptiveController):
        def wrench(self, t, q, qd, estimate):
            return 1.1 * super().wrench(t, q, qd, estimate)

    law = Tweaked(cfg.robot, cfg.trajectory, cfg.estimate, cfg.gains)
    with pytest.raises(ValueError, match="Tweaked"):
        simulate(law, duration=0.1, engine="fast")
    tweaked = simulate(law, duration=0.1)  # auto: the reference engine runs the subclass's law
    plain = simulate(make_controller("adaptive", cfg.robot, cfg.trajectory, cfg.estimate, cfg.gains),
                     duration=0.1)
    assert tweaked.engine == "reference" and plain.engine == "fast"
    assert not np.allclose(tweaked.tensions, plain.tensions)


@pytest.mark.parametrize("kwargs, match", [
    ({"duration": 1.0, "dt": 0.3}, "does not divide"),
    ({"duration": 1e9}, "memory"),
])
def test_unworkable_run_sizes_are_refused_up_front(cfg, kwargs, match):
    law = make_controller("adaptive", cfg.robot, cfg.trajectory, cfg.estimate, cfg.gains)
    with pytest.raises(ValueError, match=match):
        simulate(law, **kwargs)
