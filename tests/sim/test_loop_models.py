"""The loop's models (docs/loop.md) against closed forms: the winches' lag and rate limit,
payloads, external wrenches, cable breaks, model error, sensors with their noise,
latency, quantisation and observer, and the determinism of a seeded run."""

from __future__ import annotations

import ctypes
import dataclasses
import math

import numpy as np
import pytest
import scipy.linalg

from cablesim.control.laws import make_controller
from cablesim.failures import MEASUREMENT_FAILED
from cablesim.io import robot_file
from cablesim.model.parameters import RHO7, RHO10, about_center_of_mass, about_reference_point
from cablesim.model.robot import CableRobot
from cablesim.model.trajectories import MinimumJerkMove
from cablesim.native import calls, structs
from cablesim.sim.plant import Actuators, CableBreak, ExternalWrench, ModelError, Payload, Plant, Sensors
from cablesim.sim.simulator import simulate

G = 9.81


@pytest.fixture(scope="module")
def cfg():
    return robot_file.load()


def hold(cfg, duration=10.0):
    """The trajectory's first pose, held."""
    home = tuple(float(v) for v in cfg.trajectory.evaluate(0.0)[0])
    return MinimumJerkMove(start=home, goal=home, duration=duration)


def law(cfg, name, estimate=None, robot=None, **kwargs):
    robot = cfg.robot if robot is None else robot
    return make_controller(name, robot, robot.params if estimate is None else estimate, cfg.gains, **kwargs)


# ---------------------------------------------------------------------- the winches
@pytest.mark.compiler
def test_a_lagging_winch_follows_the_first_order_step_response(cfg):
    """Between two samples of a 50 Hz controller the command c is held, so each winch obeys
    u̇ = clip((c − u)/τ, −r, r): a ramp at the rate limit r while |c − u| > r τ, then
    u = c + (u_1 − c) e^(−(t − t_1)/τ). Every sample of every cable against that."""
    tau, limit, period = 0.02, 100.0, 20
    controller = law(cfg, "inverse-dynamics", rate_hz=50.0)
    q0, qd0, _ = hold(cfg).evaluate(0.0)
    plant = Plant(cfg.robot, actuators=Actuators(time_constant_s=tau, rate_limit=limit))
    result = simulate(plant, controller, hold(cfg), duration=1.0,
                      initial_state=(q0 + [0.02, 0, 0.01, 0, 0, 0], qd0))
    dt, ramps = 1e-3, 0
    for tick in range(0, len(result.times) - period, period):
        command = result.tensions[tick]
        assert np.all(result.tensions[tick:tick + period] == command)  # held
        for cable in range(cfg.robot.n_cables):
            c, u = command[cable], result.applied[tick:tick + period + 1, cable]
            ramp = max(abs(c - u[0]) - limit * tau, 0.0) / limit  # how long the rate limit acts
            j = np.arange(period + 1)
            on_ramp = j * dt <= ramp
            np.testing.assert_allclose(u[on_ramp], u[0] + np.sign(c - u[0]) * limit * j[on_ramp] * dt,
                                       rtol=0, atol=1e-9)
            # from the first sample after the ramp (RK4 steps over the kink with an error of
            # its own), the exponential
            first = int(np.argmax(~on_ramp)) if not on_ramp.all() else period
            expected = c + (u[first] - c) * np.exp(-(j[first:] - first) * dt / tau)
            np.testing.assert_allclose(u[first:], expected, rtol=0, atol=1e-7 * max(1.0, abs(c - u[first])))
            ramps += ramp > dt
    assert ramps > 10  # the rate limit was reached, not only the lag


@pytest.mark.compiler
def test_winches_saturate_into_their_own_range(cfg):
    """[actuators] min and max clip the commands, whatever the distribution's limits."""
    plant = Plant(cfg.robot, actuators=Actuators(min=25.0, max=40.0))
    result = simulate(plant, law(cfg, "inverse-dynamics"), cfg.trajectory, duration=2.0)
    np.testing.assert_array_equal(result.applied, np.clip(result.tensions, 25.0, 40.0))
    outside = np.any((result.tensions < 25.0) | (result.tensions > 40.0), axis=1)
    assert outside.any() and result.clamped[outside].all()


@pytest.mark.compiler
def test_a_time_constant_rk4_cannot_integrate_is_refused(cfg):
    with pytest.raises(ValueError, match="time_constant_s = 0.0005 s is shorter than the step"):
        simulate(Plant(cfg.robot, actuators=Actuators(time_constant_s=5e-4)), law(cfg, "adaptive"),
                 cfg.trajectory, duration=0.1)


# ------------------------------------------------------------------------- events
@pytest.mark.compiler
def test_inverse_dynamics_sags_under_a_payload_by_the_static_formula(cfg):
    """5 kg picked up at t = 5 s by a hovering platform whose controller knows m̂ = 15 kg:
    m̂ (g − K_P z̃) = (m + Δm) g gives z̃ = −Δm g / (m̂ K_P); nothing else moves."""
    plant = Plant(cfg.robot, events=(Payload(time=5.0, mass=5.0, inertia=(0.1, 0.1, 0.2, 0, 0, 0)),))
    result = simulate(plant, law(cfg, "inverse-dynamics"), hold(cfg))
    error = result.q - result.q_desired
    assert error[-1, 2] == pytest.approx(-5.0 * G / (15.0 * 100.0), rel=1e-6)
    assert np.abs(error[result.times < 5.0]).max() < 1e-12  # exact until the pick-up
    assert np.abs(error[:, [0, 1, 3, 4, 5]]).max() < 1e-12  # at the centre of mass: no tilt


@pytest.mark.compiler
@pytest.mark.parametrize("name", ["adaptive", "slotine-li"])
def test_the_adaptive_laws_learn_the_payload(cfg, name):
    plant = Plant(cfg.robot, events=(Payload(time=5.0, mass=5.0),))
    result = simulate(plant, law(cfg, name), hold(cfg))
    assert result.estimate[-1, 0] == pytest.approx(20.0, abs=0.05)
    assert result.position_error[-1] < 1e-4 < result.position_error.max()


@pytest.mark.compiler
def test_a_released_payload_is_taken_from_the_platform(cfg):
    """The platform starts 5 kg heavier (a carried load, its model includes it) and drops it
    at t = 2 s: the controller, still assuming 20 kg, lifts by Δm g / (m̂ K_P)."""
    robot = cfg.robot
    loaded = CableRobot(robot.platform_anchors, robot.base_anchors, robot.params + [5, 0, 0, 0, 0, 0, 0],
                        tension_min=robot.tension_min, tension_max=robot.tension_max)
    plant = Plant(loaded, events=(Payload(time=2.0, mass=5.0, released=True),))
    result = simulate(plant, law(cfg, "inverse-dynamics", robot=loaded), hold(cfg))
    assert result.q[-1, 2] - result.q_desired[-1, 2] == pytest.approx(5.0 * G / (20.0 * 100.0), rel=1e-6)


@pytest.mark.compiler
def test_an_off_centre_payload_tilts_inverse_dynamics_by_the_static_formula(cfg):
    """5 kg at c = (0.1, 0, 0) m from the platform's centre of mass: the plant runs the
    10-parameter model, and the controller (m̂ = 15 kg, Î_yy = 0.75 kg·m²) settles where
    its wrench holds the payload's weight: z̃ = −Δm g / (m̂ K_P) and, as the generalised
    gravity of θ2 is −Δm g c_x cos θ2, θ̃2 = Δm g c_x cos θ̃2 / (Î_yy K_P)."""
    payload = Payload(time=1.0, mass=5.0, inertia=(0.01, 0.02, 0.02, 0, 0, 0), center_of_mass=(0.1, 0, 0))
    plant = Plant(cfg.robot, events=(payload,))
    assert plant.parameter_count == 10
    result = simulate(plant, law(cfg, "inverse-dynamics"), hold(cfg, 8.0))
    error = result.q[-1] - result.q_desired[-1]
    tilt = 0.0
    for _ in range(50):  # the fixed point
        tilt = 5.0 * G * 0.1 * math.cos(tilt) / (0.75 * 100.0)
    assert error[2] == pytest.approx(-5.0 * G / (15.0 * 100.0), rel=1e-6)
    assert error[4] == pytest.approx(tilt, rel=1e-6)
    assert np.abs(error[[0, 1, 3, 5]]).max() < 1e-9
    np.testing.assert_allclose(Payload(1.0, 5.0).delta(10), [5.0] + [0.0] * 9)  # at O: mass only


def test_releasing_more_than_the_platform_carries_is_refused(cfg):
    with pytest.raises(ValueError, match="no rigid body"):
        Plant(cfg.robot, events=(Payload(time=1.0, mass=20.0, released=True),))


@pytest.mark.compiler
def test_an_external_wrench_offsets_inverse_dynamics_by_the_static_formula(cfg):
    """A world force f_z = −20 N and moment m_z = 2 N·m at Θ = 0 (P = R = I): K_P z̃ m = f_z
    and K_P θ̃3 Izz = m_z; they stop after 3 s and the error decays again."""
    wrench = ExternalWrench(time=1.0, wrench=(0.0, 0.0, -20.0, 0.0, 0.0, 2.0), duration=3.0)
    result = simulate(Plant(cfg.robot, events=(wrench,)), law(cfg, "inverse-dynamics"), hold(cfg))
    error = result.q - result.q_desired
    k = np.searchsorted(result.times, 3.999)
    assert error[k, 2] == pytest.approx(-20.0 / (15.0 * 100.0), rel=1e-5)
    assert error[k, 5] == pytest.approx(2.0 / (2.0 * 100.0), rel=1e-5)
    assert np.abs(error[-1]).max() < 1e-6 and np.abs(error[result.times < 1.0]).max() < 1e-12


@pytest.mark.compiler
def test_a_sinusoidal_wrench_drives_the_error_dynamics_at_its_frequency(cfg):
    """z̃̈ + K_D z̃̇ + K_P z̃ = f(t)/m with f = A sin ω t: the steady amplitude is
    (A/m) / |K_P − ω² + i K_D ω|."""
    amplitude, frequency = 30.0, 2.0
    wrench = ExternalWrench(time=0.0, wrench=(0, 0, amplitude, 0, 0, 0), shape="sine", frequency_hz=frequency)
    result = simulate(Plant(cfg.robot, events=(wrench,)), law(cfg, "inverse-dynamics"), hold(cfg))
    late = result.times > 6.0
    swing = result.q[late, 2] - result.q_desired[late, 2]
    omega = 2 * math.pi * frequency
    expected = amplitude / 15.0 / abs(100.0 - omega**2 + 20j * omega)
    assert 0.5 * (swing.max() - swing.min()) == pytest.approx(expected, rel=1e-3)


@pytest.mark.compiler
def test_a_redundant_robot_survives_a_cable_break(cfg):
    """suspended8 loses cable 2 at t = 4 s: the plant gets nothing from it, the controller
    learns of it 20 ms later and distributes over the other seven."""
    eight = robot_file.load("suspended8")
    controller = make_controller("inverse-dynamics", eight.robot, eight.robot.params, eight.gains)
    intact = simulate(eight.robot, controller, eight.trajectory)
    broken = simulate(Plant(eight.robot, events=(CableBreak(time=4.0, cable=2, detection_delay_s=0.02),)),
                      controller, eight.trajectory)
    after, known = broken.times >= 4.0, broken.times >= 4.02
    assert np.all(broken.applied[after, 2] == 0.0) and np.all(broken.tensions[known, 2] == 0.0)
    assert np.all(broken.tensions[after & ~known, 2] > 0)  # asked of a cable that is gone
    assert broken.position_error.max() > 10 * intact.position_error.max()  # it was felt ...
    assert broken.feasible[broken.times > 6.0].all() and broken.position_error[-1] < 1e-6  # ... survived


@pytest.mark.compiler
def test_a_break_the_controller_never_learns_of_leaves_an_error(cfg):
    eight = robot_file.load("suspended8")
    controller = make_controller("inverse-dynamics", eight.robot, eight.robot.params, eight.gains)
    never = CableBreak(time=4.0, cable=2, detected=False)
    unknown = simulate(Plant(eight.robot, events=(never,)), controller, eight.trajectory)
    assert np.all(unknown.tensions[unknown.times >= 4.0, 2] > 0)
    assert unknown.position_error[-1] > 1e-4


@pytest.fixture(scope="module")
def cogiro_break():
    """CoGiRo (closed-form distribution, 100 … 5000 N) loses cable 0 at t = 2 s."""
    cogiro = robot_file.load("cogiro")
    return cogiro, Plant(cogiro.robot, events=(CableBreak(time=2.0, cable=0),))


@pytest.mark.compiler
def test_clamped_counts_the_commands_at_a_tension_limit(cogiro_break):
    """The closed form clips inside the limits, so the winches never clip: a step counts as
    clamped when a cable's command sits at a limit, as the tensions figure shows it."""
    cogiro, plant = cogiro_break
    controller = make_controller("inverse-dynamics", cogiro.robot, cogiro.estimate, cogiro.gains)
    result = simulate(plant, controller, cogiro.trajectory, duration=4.0)
    alive = result.tensions[:, 1:]  # cable 0 is gone from t = 2 s (and commanded 0 N then)
    at_limit = np.any((alive <= 100.0 + 1e-6) | (alive >= 5000.0 - 1e-6), axis=1)
    assert at_limit[result.times >= 2.0].mean() > 0.9  # after the break: pinned at 100 N or 5000 N
    assert np.all(result.clamped[at_limit])
    assert result.summary()["clamped_steps"] == int(result.clamped.sum()) >= int(at_limit.sum())
    assert not result.clamped[result.times < 2.0].any()  # before it: within the limits


@pytest.mark.compiler
def test_the_tensions_figure_says_how_many_steps_it_shows_at_a_limit(cogiro_break, tmp_path, monkeypatch):
    from cablesim.report import plots

    cogiro, plant = cogiro_break
    controller = make_controller("inverse-dynamics", cogiro.robot, cogiro.estimate, cogiro.gains)
    result = simulate(plant, controller, cogiro.trajectory, duration=3.0)
    titles = []
    real = plots.save
    monkeypatch.setattr(plots, "save", lambda fig, path, results=(): titles.append(fig.axes[0].get_title())
                        or real(fig, path, results))
    limits = (cogiro.robot.tension_min, cogiro.robot.tension_max)
    plots.tensions(result, tmp_path / "tensions.png", "cogiro", limits)
    (title,) = titles
    assert result.clamped.sum() > 900  # from the break at t = 2 s on
    assert f"steps at a tension limit {int(result.clamped.sum())}," in title
    assert f"steps whose wrench the cables could not give {int((~result.feasible).sum())})" in title


@pytest.mark.compiler
def test_an_adaptive_law_does_not_learn_from_commands_the_cables_cannot_realise(cogiro_break):
    """After the break CoGiRo's seven cables cannot give the wrench the law asks for: the
    error equation the law adapts on does not hold, and m̂ must not run away (it went to
    20,000 kg for the 91 kg platform when it learned from those steps)."""
    cogiro, plant = cogiro_break
    for rate_hz in (None, 1000.0):  # ρ̂ in the ODE's stages, and sampled every step
        controller = make_controller("adaptive", cogiro.robot, cogiro.estimate, cogiro.gains, rate_hz=rate_hz)
        result = simulate(plant, controller, cogiro.trajectory, duration=4.0, keep_going=True)
        mass = result.estimate[:, 0]
        assert abs(mass[-1] - 91.058) < 0.05 * 91.058, rate_hz
        assert result.summary()["adaptation_paused_steps"] > 0
        if rate_hz is not None:  # ρ̂ moves exactly at the steps whose command the cables realised
            moved = np.any(np.diff(result.estimate, axis=0) != 0, axis=1)
            realised = result.feasible[:-1]
            assert not moved[~realised].any() and moved[realised].mean() > 0.99


def test_a_cable_the_robot_does_not_have_is_refused(cfg):
    with pytest.raises(ValueError, match="cable-break.cable = 6, but the robot's cables are 0 … 5"):
        Plant(cfg.robot, events=(CableBreak(time=1.0, cable=6),))


# --------------------------------------------------------------------- model error
@pytest.mark.compiler
def test_a_lighter_model_sags_by_the_static_formula(cfg):
    """[model_error] mass = 14 kg: inverse dynamics from the model's parameters sags by
    (m − m̂) g / (m̂ K_P)."""
    model = ModelError(mass=14.0).apply(cfg.robot)
    result = simulate(cfg.robot, law(cfg, "inverse-dynamics", robot=model), hold(cfg))
    assert result.q_desired[-1, 2] - result.q[-1, 2] == pytest.approx(1.0 * G / (14.0 * 100.0), rel=1e-6)


def test_a_model_centre_of_mass_moves_the_reference_point_not_the_inertia_about_it(cfg):
    """[model_error] center_of_mass: the model is the same body (mass, inertia about its own
    centre of mass) with its centre of mass there, in the 10 parameters of a point off it
    or the 7 of one at it; its mass error keeps the centre of mass where it was."""
    offset = CableRobot(cfg.robot.platform_anchors, cfg.robot.base_anchors,
                        about_reference_point(cfg.robot.params, [0.02, -0.01, 0.05]))
    at_point = ModelError(center_of_mass=(0.0, 0.0, 0.0)).apply(offset)
    assert at_point.model is RHO7
    np.testing.assert_allclose(at_point.params, cfg.robot.params, rtol=1e-12, atol=1e-15)
    moved = ModelError(center_of_mass=(0.0, 0.0, 0.03), mass=14.0).apply(offset)
    np.testing.assert_allclose(moved.center_of_mass, [0.0, 0.0, 0.03], rtol=1e-12)
    lighter = ModelError(mass=14.0).apply(offset)
    np.testing.assert_allclose(lighter.center_of_mass, offset.center_of_mass, rtol=1e-12)
    central, _ = about_center_of_mass(lighter.params)
    np.testing.assert_allclose(central, np.r_[14.0, cfg.robot.params[1:]], rtol=1e-12, atol=1e-15)
    with pytest.raises(ValueError, match=r"model_error.center_of_mass must have shape \(3,\)"):
        ModelError(center_of_mass=(0.0, 0.0))


@pytest.mark.compiler
def test_a_robot_file_whose_model_puts_the_centre_of_mass_at_the_reference_point_adapts_seven():
    """The platform's centre of mass 5 cm off and [model_error] center_of_mass = [0, 0, 0]:
    the controller of the robot file adapts the 7 parameters of its model, as a hand-made
    7-parameter controller on that model does, to the bit."""
    from cablesim.sim.scenario import controller_for

    text = robot_file.builtin_text("default").replace(
        "mass = 15.0 ", "center_of_mass = [0.02, -0.01, 0.05]\nmass = 15.0 ", 1)
    text = "\n".join(line for line in text.splitlines() if not line.startswith("gamma_inv"))
    text = text.replace("[model_error]", "[model_error]\ncenter_of_mass = [0.0, 0.0, 0.0]", 1)
    cfg = robot_file.loads(text)
    assert cfg.robot.model is RHO10 and cfg.model_robot.model is RHO7
    law = controller_for(cfg, "slotine-li", "table2")
    assert law.estimate.shape == (7,) and law.gains.gamma_inv.shape == (7,)
    rates = cfg.gains.gamma_inv[[0, 4, 5, 6, 7, 8, 9]]
    by_hand = make_controller("slotine-li", cfg.model_robot, about_center_of_mass(cfg.estimate)[0],
                              dataclasses.replace(cfg.gains, gamma_inv=rates))
    first = simulate(cfg.robot, law, cfg.trajectory, duration=1.0)
    second = simulate(cfg.robot, by_hand, cfg.trajectory, duration=1.0)
    np.testing.assert_array_equal(first.q, second.q)
    assert np.degrees(first.orientation_error[-1]) > 0.1  # the weight's moment it cannot model
    again = robot_file.loads(robot_file.dump(cfg))
    assert again.loop.model_error.center_of_mass == (0.0, 0.0, 0.0)


@pytest.mark.compiler
def test_anchors_measured_5_mm_off_leave_a_static_error(cfg):
    rng = np.random.default_rng(5)
    error = ModelError(base_anchor_errors=0.005 * rng.normal(size=(6, 3)) / math.sqrt(3))
    model = error.apply(cfg.robot)
    assert np.abs(model.base_anchors - cfg.robot.base_anchors).max() > 0.002
    exact = simulate(cfg.robot, law(cfg, "inverse-dynamics"), hold(cfg))
    off = simulate(cfg.robot, law(cfg, "inverse-dynamics", robot=model), hold(cfg))
    assert exact.position_error[-1] < 1e-12 and 1e-6 < off.position_error[-1] < 0.05


# -------------------------------------------------------------------------- sensors
def sampled(cfg, name="adaptive", **kwargs):
    return law(cfg, name, estimate=cfg.estimate, rate_hz=1000.0, **kwargs)


@pytest.mark.compiler
@pytest.mark.parametrize("sensors", [Sensors(kind="pose", estimator="plant"),
                                     Sensors(kind="encoders", estimator="plant")])
@pytest.mark.parametrize("name", ["adaptive", "slotine-li"])
def test_a_noise_free_sensor_reproduces_the_ideal_loop(cfg, sensors, name):
    """Pose (or cable lengths and forward kinematics) without noise, latency or offset,
    with the true rates: the loop of the ideal sensor to 1e-12."""
    ideal = simulate(cfg.robot, sampled(cfg, name), cfg.trajectory, duration=2.0)
    measured = simulate(Plant(cfg.robot, sensors=sensors), sampled(cfg, name), cfg.trajectory, duration=2.0)
    for field in ("q", "qd", "tensions", "estimate", "q_measured"):
        scale = max(1.0, np.abs(getattr(ideal, field)).max())
        assert np.abs(getattr(measured, field) - getattr(ideal, field)).max() <= 1e-12 * scale, field


@pytest.mark.compiler
@pytest.mark.parametrize("robot", ["default", "suspended8"])
def test_encoder_quantisation_bounds_the_pose_error(robot):
    """Lengths rounded to δ = 0.1 mm are off by at most δ/2 each; through forward kinematics
    (K^T Δq = Δl in the least-squares sense) each coordinate j is off by at most
    Σ_i |[(K K^T)⁻¹ K]_ji| δ/2, to first order."""
    cfg = robot_file.load(robot)
    resolution = 1e-4
    encoders = Sensors(kind="encoders", encoder_resolution=resolution, estimator="plant")
    plant = Plant(cfg.robot, sensors=encoders)
    law = make_controller("slotine-li", cfg.robot, cfg.estimate, cfg.gains, rate_hz=1000.0)
    result = simulate(plant, law, cfg.trajectory, duration=2.0)
    structure = cfg.robot.structure_matrix(result.q)
    gain = np.linalg.solve(structure @ structure.transpose(0, 2, 1), structure)  # (N, 6, n)
    bound = np.abs(gain).sum(axis=2) * resolution / 2
    error = np.abs(result.q_measured - result.q)
    assert np.all(error <= bound * 1.001 + 1e-15)
    assert (error / bound).max() > 0.3  # the bound is approached: the rounding is there
    if cfg.robot.n_cables == 6:  # six lengths fix the pose: it reproduces the rounded lengths
        counts = cfg.robot.cable_lengths(result.q_measured) / resolution
        assert np.abs(counts - np.round(counts)).max() < 1e-6


@pytest.mark.compiler
def test_pose_noise_has_the_standard_deviation_given(cfg):
    sigma = np.array([1e-3, 2e-3, 5e-4, math.radians(0.1), math.radians(0.2), math.radians(0.05)])
    plant = Plant(cfg.robot, sensors=Sensors(kind="pose", pose_noise_std=tuple(sigma), estimator="plant"))
    result = simulate(plant, sampled(cfg, "slotine-li"), cfg.trajectory, duration=10.0)
    noise = result.q_measured[1:] - result.q[1:]
    np.testing.assert_allclose(noise.std(axis=0), sigma, rtol=0.03)
    assert np.all(np.abs(noise.mean(axis=0)) < 4 * sigma / np.sqrt(len(noise)))
    correlation = np.corrcoef(noise[1:, 0], noise[:-1, 0])[0, 1]
    assert abs(correlation) < 0.05  # white


@pytest.mark.compiler
def test_a_seeded_run_is_the_same_every_time_and_another_seed_is_not(cfg):
    plant = Plant(cfg.robot, sensors=Sensors(kind="pose", pose_noise_std=(1e-3,) * 3 + (1e-3,) * 3))
    first, again = (simulate(plant, sampled(cfg), cfg.trajectory, duration=1.0, seed=7) for _ in range(2))
    other = simulate(plant, sampled(cfg), cfg.trajectory, duration=1.0, seed=8)
    for field in ("q", "q_measured", "tensions", "estimate"):
        assert np.array_equal(getattr(first, field), getattr(again, field))
    assert not np.array_equal(first.q_measured, other.q_measured)
    assert first.summary()["seed"] == 7


@pytest.mark.compiler
def test_the_noise_generator_is_xoshiro256_starstar_seeded_by_splitmix64():
    """Its first numbers for seed 0, from the published reference algorithms (computed
    here in Python), and normals with the moments of N(0, 1)."""
    mask = (1 << 64) - 1

    def splitmix(x):
        x = (x + 0x9E3779B97F4A7C15) & mask
        z = x
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & mask
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & mask
        return x, z ^ (z >> 31)

    state, x = [], 0
    for _ in range(4):
        x, value = splitmix(x)
        state.append(value)

    def rotl(v, k):
        return ((v << k) | (v >> (64 - k))) & mask

    def draw():
        result = (rotl((state[1] * 5) & mask, 7) * 9) & mask
        t = (state[1] << 17) & mask
        state[2] ^= state[0]
        state[3] ^= state[1]
        state[1] ^= state[2]
        state[0] ^= state[3]
        state[2] ^= t
        state[3] = rotl(state[3], 45)
        return result

    u1 = ((draw() >> 11) + 1) * 2.0**-53
    u2 = (draw() >> 11) * 2.0**-53
    radius = math.sqrt(-2 * math.log(u1))
    out = calls.normal_numbers(0, 100_000)
    assert out[0] == pytest.approx(radius * math.cos(2 * math.pi * u2), rel=1e-15)
    assert out[1] == pytest.approx(radius * math.sin(2 * math.pi * u2), rel=1e-15)
    assert abs(out.mean()) < 0.01 and out.std() == pytest.approx(1.0, abs=0.01)
    assert np.mean(out**4) == pytest.approx(3.0, abs=0.1)


@pytest.mark.compiler
def test_latency_delays_each_sample_by_whole_steps(cfg):
    latency = 0.005
    plant = Plant(cfg.robot, sensors=Sensors(kind="pose", latency_s=latency, estimator="plant"))
    result = simulate(plant, sampled(cfg), cfg.trajectory, duration=1.0)
    np.testing.assert_array_equal(result.q_measured[5:], result.q[:-5])
    np.testing.assert_array_equal(result.q_measured[:5], np.tile(result.q[0], (5, 1)))  # the start, known


@pytest.mark.compiler
def test_a_slow_sensor_is_held_between_its_samples(cfg):
    plant = Plant(cfg.robot, sensors=Sensors(kind="pose", rate_hz=100.0, estimator="plant"))
    result = simulate(plant, sampled(cfg), cfg.trajectory, duration=0.5)
    for k in range(0, 500, 10):
        np.testing.assert_array_equal(result.q_measured[k:k + 10], np.tile(result.q[k], (10, 1)))


def observer_update(state, y, elapsed, period, gains):
    """cs_observer_update, internal to the loop: bound here for its test only."""
    library = structs.lib()
    function = library.cs_observer_update
    function.restype, function.argtypes = None, [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_double,
                                                 ctypes.c_double, ctypes.c_void_p]
    y = np.ascontiguousarray(y, dtype=float)
    function(state.ctypes.data, y.ctypes.data, elapsed, period, gains.ctypes.data)


@pytest.mark.compiler
def test_the_observer_has_its_triple_pole_where_documented():
    period, bandwidth = 1e-3, 20.0
    g, h, k = calls.observer_gains(period, bandwidth)
    transition = np.array([[1, period, period**2 / 2], [0, 1, period], [0, 0, 1]])
    correction = np.array([g, h / period, 2 * k / period**2])
    error = (np.eye(3) - np.outer(correction, [1, 0, 0])) @ transition
    theta = math.exp(-2 * math.pi * bandwidth * period)
    np.testing.assert_allclose(np.poly(error), np.poly([theta] * 3), atol=1e-12)


@pytest.mark.compiler
def test_the_observer_tracks_a_constant_acceleration_exactly_and_filters_noise_as_predicted():
    """A third-order observer follows y = a + b t + c t² without error once its transient
    is gone; under white noise of σ its steady covariance solves the discrete Lyapunov
    equation of its error dynamics."""
    period, bandwidth = 1e-3, 20.0
    gains = calls.observer_gains(period, bandwidth)
    state = np.zeros(18)
    for k in range(1, 3001):
        t = k * period
        observer_update(state, np.full(6, 0.3 + 0.5 * t + 0.7 * t * t), period, period, gains)
    t = 3000 * period
    exact = [0.3 + 0.5 * t + 0.7 * t * t, 0.5 + 1.4 * t, 1.4]  # y, ẏ, ÿ
    np.testing.assert_allclose(state[[0, 6, 12]], exact, rtol=1e-9)

    rng = np.random.default_rng(3)
    sigma, samples = 1e-3, []
    state = np.zeros(18)
    for k in range(60_000):
        observer_update(state, sigma * rng.normal(size=6), period, period, gains)
        if k > 2000:
            samples.append(state[[0, 6, 12]].copy())
    g, h, kk = gains
    transition = np.array([[1, period, period**2 / 2], [0, 1, period], [0, 0, 1]])
    correction = np.array([g, h / period, 2 * kk / period**2])
    closed = (np.eye(3) - np.outer(correction, [1, 0, 0])) @ transition
    covariance = scipy.linalg.solve_discrete_lyapunov(closed, sigma**2 * np.outer(correction, correction))
    np.testing.assert_allclose(np.std(samples, axis=0), np.sqrt(np.diag(covariance)), rtol=0.1)


@pytest.mark.compiler
def test_with_the_observer_a_noise_free_pose_sensor_tracks(cfg):
    plant = Plant(cfg.robot, sensors=Sensors(kind="pose", estimator_bandwidth_hz=30.0))
    for name in ("adaptive", "slotine-li"):
        result = simulate(plant, sampled(cfg, name), cfg.trajectory)
        assert result.position_error[-1] < 1e-3 and abs(result.estimate[-1, 0] - 15.0) < 0.5


@pytest.mark.parametrize("kwargs, match", [
    ({"kind": "camera"}, "sensors.kind must be one of ideal, pose, encoders"),
    ({"kind": "pose", "pose_noise_std": (1.0,) * 5}, "pose_noise_std must be 6 numbers"),
    ({"kind": "pose", "pose_noise_std": (-1.0,) * 6}, "pose_noise_std must be ≥ 0"),
    ({"kind": "pose", "rate_hz": 0.0}, "rate_hz must be > 0"),
    ({"kind": "pose", "latency_s": -0.1}, "latency_s must be ≥ 0"),
    ({"kind": "encoders", "encoder_resolution": math.nan}, "encoder_resolution must be a finite number"),
    ({"kind": "pose", "estimator": "kalman"}, "estimator must be one of observer, plant"),
    ({"pose_noise_std": (1e-3,) * 6}, 'kind "ideal" measures the true state'),
])
def test_bad_sensors_are_refused_with_their_field(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Sensors(**kwargs)


@pytest.mark.compiler
@pytest.mark.parametrize("kwargs, match", [
    ({"sensors": Sensors(kind="pose", rate_hz=300.0)}, "sensors' period .* not a whole number of steps"),
    ({"sensors": Sensors(kind="encoders", encoder_offset=(0.0,) * 5)}, "encoder_offset has 5 entries"),
    ({"actuators": Actuators(min=(1.0,) * 4)}, "actuators.min has 4 entries"),
])
def test_loop_settings_that_do_not_fit_the_robot_or_the_step_are_refused(cfg, kwargs, match):
    with pytest.raises(ValueError, match=match):
        simulate(Plant(cfg.robot, **kwargs), sampled(cfg), cfg.trajectory, duration=0.1)


def test_an_actuator_rate_limit_needs_a_lag():
    with pytest.raises(ValueError, match="rate_limit needs actuators.time_constant_s > 0"):
        Actuators(rate_limit=100.0)


def with_pulleys(robot: CableRobot) -> CableRobot:
    radii = np.where(np.arange(robot.n_cables) % 3 == 1, 0.0, 0.05)  # some point anchors among them
    return CableRobot(robot.platform_anchors, robot.base_anchors, robot.params, tension_max=robot.tension_max,
                      tension_method=robot.tension_method, pulley_radii=radii,
                      pulley_axes=np.tile([0.0, 0.0, 1.0], (robot.n_cables, 1)))


def length_rms(model: CableRobot, q, lengths) -> float:
    return float(np.sqrt(np.mean((model.cable_lengths(q) - lengths) ** 2)))


@pytest.mark.compiler
@pytest.mark.parametrize("robot, pulleys", [("default", False), ("suspended8", False),
                                            ("constrained8", False), ("default", True), ("suspended8", True)])
def test_forward_kinematics_finds_the_pose_of_its_lengths_as_cablesim_kinematics_does(robot, pulleys):
    """Lengths from the generated NumPy kinematics at poses around the trajectory's start:
    the C Gauss-Newton of the encoder sensor, started there, finds the pose to 1e-10 (its
    lengths to 1e-12) and agrees with cablesim.model.kinematics.forward_kinematics."""
    from cablesim.model.kinematics import forward_kinematics

    cfg = robot_file.load(robot)
    model = with_pulleys(cfg.robot) if pulleys else cfg.robot
    home = cfg.trajectory.evaluate(0.0)[0]
    rng = np.random.default_rng(21)
    for _ in range(10):
        pose = home + rng.normal(size=6) * 0.05
        lengths = model.cable_lengths(pose)
        status, found = calls.forward_kinematics(model, lengths, home)
        assert status == 0
        np.testing.assert_allclose(found, pose, atol=1e-10)
        np.testing.assert_allclose(model.cable_lengths(found), lengths, atol=1e-12)
        python = forward_kinematics(model, lengths, home)
        assert python.converged
        np.testing.assert_allclose(found, python.q, atol=1e-9)


# Forward kinematics has one contract in C and Python (cablesim/model/kinematics.py): what
# converged means, what a failure returns.
@pytest.mark.compiler
def test_lengths_no_pose_has_fail_with_the_smallest_residual_reached(cfg):
    """A failed measurement in C, not converged in Python, and both return a pose whose
    lengths are nearer than the start's (C used to leave its last iterate, at 1e42 m)."""
    from cablesim.model.kinematics import forward_kinematics

    model, home = cfg.robot, cfg.trajectory.evaluate(0.0)[0]
    lengths = model.cable_lengths(home) * [1, 1, 1, 1, 1, 3]  # one far too long
    status, found = calls.forward_kinematics(model, lengths, home)
    python = forward_kinematics(model, lengths, home)
    assert status == MEASUREMENT_FAILED and not python.converged
    for pose in (found, python.q):
        assert length_rms(model, pose, lengths) <= length_rms(model, home, lengths)


@pytest.mark.compiler
def test_a_least_squares_pose_is_converged_for_any_residual_in_c_and_python():
    """Eight lengths that no pose has (one encoder 1 cm off): C, which accepts any residual,
    measures their least-squares pose; Python finds the same pose, converged with
    max_residual = inf and flagged with the default."""
    from cablesim.model.kinematics import forward_kinematics

    cfg = robot_file.load("suspended8")
    model, home = cfg.robot, cfg.trajectory.evaluate(0.0)[0]
    lengths = model.cable_lengths(home + 0.02)
    lengths[3] += 0.01
    status, found = calls.forward_kinematics(model, lengths, home)
    assert status == 0 and length_rms(model, found, lengths) > 1e-4
    accepting = forward_kinematics(model, lengths, home, max_residual=math.inf)
    strict = forward_kinematics(model, lengths, home)
    assert accepting.converged and not strict.converged
    for python in (accepting, strict):
        np.testing.assert_allclose(python.q, found, atol=1e-9)
        assert python.residual == pytest.approx(length_rms(model, found, lengths), rel=1e-9)


@pytest.mark.compiler
def test_a_pose_in_gimbal_lock_is_not_converged_in_c_or_python(cfg):
    """The lengths of a pose at θ2 = 90°, where the angles are not unique: neither side
    reports a pose for them (Python used to, converged)."""
    from cablesim.model.kinematics import forward_kinematics

    locked = cfg.trajectory.evaluate(0.0)[0].copy()
    locked[4] = math.pi / 2
    lengths = cfg.robot.cable_lengths(locked)
    status, _ = calls.forward_kinematics(cfg.robot, lengths, locked + 0.01)
    assert status == MEASUREMENT_FAILED
    for start in (locked + 0.01, None):
        python = forward_kinematics(cfg.robot, lengths, start)
        assert not python.converged and python.residual < 1e-12
