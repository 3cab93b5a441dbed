"""The disturbance observer (cablesim.control.gains.Observer, a robot file's
[control.observer], docs/model.md): the robot file's field and its errors, bit-identical
runs when it is off, the estimate of a step external wrench against the closed form of a
first-order lag (open loop on a SciPy integration of the plant, and in the C loop), zero
estimate on the true model without disturbance, C against the NumPy oracle
(tests/oracle.py), the steady error of inverse dynamics under a wrench step that the
observer removes, a sine wrench through the lag, and the payload event (a model error)
with and without it."""

import dataclasses
import math
import tomllib

import numpy as np
import pytest
import scipy.integrate

from cablesim.control.gains import Adaptation, Observer
from cablesim.control.laws import make_controller
from cablesim.io import robot_file
from cablesim.model.parameters import about_reference_point
from cablesim.model.trajectories import MinimumJerkMove
from cablesim.sim.plant import ExternalWrench, Payload, Plant
from cablesim.sim.scenario import controller_for
from cablesim.sim.simulator import simulate
from cablesim.tensions.distribute import distribute_tensions
from tests import oracle

FORCE = np.array([5.0, -3.0, 4.0, 0.0, 0.0, 0.0])  # N at the centre of mass: its generalised force is itself


@pytest.fixture(scope="module")
def cfg():
    return robot_file.load()


def default_data() -> dict:
    return tomllib.loads(robot_file.builtin_text("default"))


def observed(cfg, hz: float, adaptation: Adaptation | None = None):
    gains = dataclasses.replace(cfg.gains, observer=Observer(hz))
    return gains if adaptation is None else dataclasses.replace(gains, adaptation=adaptation)


def hold(cfg, duration: float) -> MinimumJerkMove:
    home = tuple(float(v) for v in cfg.trajectory.evaluate(0.0)[0])
    return MinimumJerkMove(start=home, goal=home, duration=duration)


def lag(force, bandwidth_hz, times, onset):
    """F (1 − exp(−λ_O (t − t0))) for t ≥ t0, 0 before: a first-order lag's step response."""
    elapsed = np.clip(np.asarray(times) - onset, 0.0, None)
    return np.outer(-np.expm1(-2 * math.pi * bandwidth_hz * elapsed), force)


# ------------------------------------------------------------------------ the robot file
def test_the_robot_file_names_the_observer_and_dumps_it_back():
    data = default_data()
    data["control"]["rate_hz"] = 1000.0
    data["control"]["observer"] = {"bandwidth_hz": 3.0}
    cfg = robot_file.from_data(data)
    assert cfg.gains.observer == Observer(3.0)
    assert cfg.gains.observer.bandwidth == pytest.approx(2 * math.pi * 3.0, rel=1e-15)
    assert robot_file.loads(robot_file.dump(cfg)) == cfg
    assert robot_file.load().gains.observer == Observer()  # off by default
    assert "[control.observer]" not in robot_file.dump(robot_file.load())


@pytest.mark.parametrize("table, rate, words", [
    ({"bandwidth_hz": -1.0}, 1000.0, ["control.observer.bandwidth_hz", "[0, 1e+06]", "-1"]),
    ({"bandwidth_hz": 500.0}, 1000.0,
     ["control.observer.bandwidth_hz", "below half the control rate", "500"]),
    ({"bandwidth_hz": 2.0}, None,
     ["control.observer.bandwidth_hz > 0", "sampled controller", "control.rate_hz"]),
    ({"bandwidth": 2.0}, 1000.0, ["control.observer", "bandwidth"]),
])
def test_bad_observer_fields_are_refused_naming_field_value_and_limit(table, rate, words):
    data = default_data()
    if rate is not None:
        data["control"]["rate_hz"] = rate
    data["control"]["observer"] = table
    with pytest.raises(robot_file.RobotFileError) as caught:
        robot_file.from_data(data)
    (problem,) = caught.value.problems
    for word in words:
        assert word in problem


@pytest.mark.compiler
def test_the_observer_needs_a_sampled_loop_and_is_not_silently_dropped(cfg):
    law = make_controller("inverse-dynamics", cfg.robot, cfg.estimate, observed(cfg, 2.0))
    with pytest.raises(ValueError, match="needs a sampled controller"):
        simulate(cfg.robot, law, cfg.trajectory, duration=0.01)
    with pytest.raises(ValueError, match="below half the control rate"):
        make_controller("inverse-dynamics", cfg.robot, cfg.estimate, observed(cfg, 2.0), rate_hz=3.0)
    with pytest.raises(ValueError, match=r"is sampled: pass the sample period, command\(q, qd, desired, dt"):
        law.command(cfg.trajectory.evaluate(0.0)[0], np.zeros(6), cfg.trajectory.evaluate(0.0))
    with pytest.raises(ValueError, match="dt must be a positive sample period"):
        law.command(cfg.trajectory.evaluate(0.0)[0], np.zeros(6), cfg.trajectory.evaluate(0.0), dt=0.0)


@pytest.mark.compiler
def test_the_observer_off_gives_the_run_without_the_field_bit_for_bit():
    """bandwidth_hz = 0: the same run to the last bit as the file without [control.observer],
    sampled at 1 kHz with pose noise, clipped commands and a wrench event; d̂ stays 0."""
    data = default_data()
    data["control"]["rate_hz"] = 1000.0
    data["tensions"]["max"] = 60.0
    data["sensors"].update(kind="pose", pose_noise_std=[3e-4] * 3 + [0.0] * 3)
    data["events"] = [{"kind": "wrench", "time": 0.3, "wrench": [2.0, 0.0, -3.0, 0.0, 0.1, 0.0]}]
    absent = robot_file.from_data(data)
    data["control"]["observer"] = {"bandwidth_hz": 0.0}
    off = robot_file.from_data(data)
    runs = [simulate(c.plant, controller_for(c, "adaptive", "table2"), c.trajectory, duration=1.0, seed=3)
            for c in (absent, off)]
    assert (~runs[0].feasible | runs[0].clamped).any()
    for field in ("q", "qd", "tensions", "estimate"):
        assert np.array_equal(getattr(runs[0], field), getattr(runs[1], field)), field
    assert not runs[1].disturbance.any()


# ------------------------------------------------------------ a step wrench, open loop
@pytest.mark.compiler
def test_the_estimate_of_a_step_wrench_is_a_first_order_lag_in_open_loop(cfg):
    """The true platform under constant tensions (gravity's at the start) and a step force
    F from t0 = 0.1 s, integrated by SciPy (DOP853, rtol 1e-11); the observer sampled at
    1 kHz on its poses and rates: d̂(t_k) = F (1 − exp(−λ_O (t_k − t0))) within 2e-6 |F|
    (measured 1.7e-7), so d̂ reaches 1 − 1/e of F one time constant 1/λ_O after the step
    (to a sample) and tends to F (at 12.6 time constants, F within e^−12.6 + 2e-6)."""
    robot, hz, period, onset, end = cfg.robot, 2.0, 1e-3, 0.1, 1.1
    law = make_controller("inverse-dynamics", robot, robot.params, observed(cfg, hz), rate_hz=1 / period).law
    q0 = cfg.trajectory.evaluate(0.0)[0]
    tensions = distribute_tensions(robot.structure_matrix(q0), robot.gravity_vector(q0), robot.tension_min,
                                   robot.tension_max, method=robot.tension_method).tensions

    def rate(t, x, force):
        q, qd = x[:6], x[6:]
        pushed = np.linalg.solve(robot.mass_matrix(q), force)
        return np.concatenate([qd, robot.forward_dynamics(q, qd, tensions) + pushed])

    times = np.arange(int(round(end / period)) + 1) * period
    states, x = [], np.concatenate([q0, np.zeros(6)])
    for (t0, t1), force in (((0.0, onset), np.zeros(6)), ((onset, end), FORCE)):
        inside = times[(times >= t0 - 1e-12) & (times <= t1 + 1e-12)]
        solved = scipy.integrate.solve_ivp(rate, (t0, t1), x, t_eval=inside, args=(force,), method="DOP853",
                                           rtol=1e-11, atol=1e-12)
        states.extend(solved.y.T[:-1] if t1 < end else solved.y.T)
        x = solved.y[:, -1]
    states = np.array(states)
    assert np.abs(states[-1, :3] - q0[:3]).max() > 0.01  # the platform moves: K(q) u changes
    estimates = []
    for state in states:
        status, disturbance = law.sample_disturbance(state[:6], state[6:], robot.params, period)
        assert status == 0 and law.hold_disturbance(state[:6], tensions) == 0
        estimates.append(disturbance)
    estimates = np.array(estimates)
    np.testing.assert_allclose(estimates, lag(FORCE, hz, times, onset), rtol=0,
                               atol=2e-6 * np.linalg.norm(FORCE))
    tau = 1 / (2 * math.pi * hz)
    first = times[np.argmax(estimates[:, 0] >= (1 - math.exp(-1)) * FORCE[0])]
    assert abs(first - (onset + tau)) <= period
    remaining = math.exp(-(end - onset) / tau)  # of the step, at the last sample (12.6 time constants)
    assert np.linalg.norm(estimates[-1] - FORCE) <= (remaining + 2e-6) * np.linalg.norm(FORCE)


# ----------------------------------------------------------- a step wrench, closed loop
@pytest.mark.compiler
def test_the_observer_removes_the_steady_error_of_a_wrench_step_under_inverse_dynamics(cfg):
    """A hovering platform, its true model, a step force F from t = 1 s for 3 s at 1 kHz.
    Without the observer inverse dynamics settles at q̃ = M⁻¹ F / K_P = F / (m K_P) (3.3 mm
    in x; held to 1e-6, measured 4.8e-12); with it at 2 Hz the error ends below 1e-6 of that
    (measured 1.4e-11) and d̂(t_k) is the first-order lag's F (1 − exp(−λ_O (t_k − 1 s)))
    within 1e-6 |F| (measured 3.8e-8) in closed loop too."""
    plant = Plant(cfg.robot, events=(ExternalWrench(time=1.0, wrench=tuple(FORCE)),))
    steady = FORCE[:3] / (cfg.robot.params[0] * cfg.gains.kp[:3])
    runs = {hz: simulate(plant, make_controller("inverse-dynamics", cfg.robot, cfg.robot.params,
                                                observed(cfg, hz), rate_hz=1000.0), hold(cfg, 4.0))
            for hz in (0.0, 2.0)}
    error = {hz: (run.q - run.q_desired)[-1, :3] for hz, run in runs.items()}
    np.testing.assert_allclose(error[0.0], steady, rtol=1e-6)
    assert np.abs(error[2.0]).max() < 1e-6 * np.abs(steady).max()
    run = runs[2.0]
    np.testing.assert_allclose(run.disturbance, lag(FORCE, 2.0, run.times, 1.0), rtol=0,
                               atol=1e-6 * np.linalg.norm(FORCE))


@pytest.mark.compiler
@pytest.mark.parametrize("hz", [2.0, 5.0])
def test_the_estimate_is_zero_on_the_true_model_without_disturbance(cfg, hz):
    """The paper's 10 s path on the true model at 1 kHz: what d̂ holds is the sampled
    filters' second-order error alone, below 1e-5 N and N·m (measured 5.6e-6 on a moment,
    1e-7 of the largest commanded tension's scale)."""
    law = make_controller("inverse-dynamics", cfg.robot, cfg.robot.params, observed(cfg, hz), rate_hz=1000.0)
    run = simulate(cfg.robot, law, cfg.trajectory)
    assert np.abs(run.disturbance).max() < 1e-5
    assert run.position_error.max() < 1e-5


# ---------------------------------------------------------------- C against the oracle
def ten_parameter_robot(cfg):
    return cfg.robot.replace(params=about_reference_point(cfg.robot.params, [0.02, -0.01, 0.05]))


@pytest.mark.compiler
@pytest.mark.parametrize("size", [7, 10])
def test_the_c_observer_is_the_oracles_on_random_samples(cfg, rng, size):
    """Samples of random states, estimates and commands (pushing ones too): d̂ by C and NumPy."""
    robot = cfg.robot if size == 7 else ten_parameter_robot(cfg)
    gains = dataclasses.replace(observed(cfg, 3.0), gamma_inv=np.full(size, 50.0))
    law = make_controller("slotine-li", robot, robot.params, gains, rate_hz=500.0).law
    numpy_law = oracle.NumpyLaw("slotine-li", robot, gains, robot.params)
    period, q, qd = 2e-3, np.array([0.05, -0.03, 1.0, 0.02, -0.03, 0.04]), rng.normal(0, 0.1, 6)
    for k in range(30):
        q, qd = q + period * qd, qd + rng.normal(0, 0.05, 6)
        estimate = robot.params * rng.uniform(0.5, 1.5, size)
        status, actual = law.sample_disturbance(q, qd, estimate, period)
        wanted = numpy_law.observe(q, qd, estimate, period)
        assert status == 0
        np.testing.assert_allclose(actual, wanted, rtol=1e-9, atol=1e-9 * max(1.0, np.abs(wanted).max()))
        tensions = rng.uniform(-50, 600, robot.n_cables)
        assert law.hold_disturbance(q, tensions) == 0
        numpy_law.observer.hold(q, tensions)
        assert k < 2 or np.abs(wanted).max() > 1.0  # the estimate is not trivially zero


@pytest.mark.compiler
@pytest.mark.parametrize("name", ["inverse-dynamics", "adaptive", "slotine-li"])
def test_the_c_loop_with_the_observer_agrees_with_the_oracle(cfg, name):
    """0.3 s of the paper's path from Table 2 (a model error the observer sees), sampled every
    2 steps, 5 Hz, by C and by NumPy: states, tensions, ρ̂ and d̂ to 1e-9 (relative)."""
    gains = observed(cfg, 5.0)
    dt, period, steps = 1e-3, 2, 300
    law = make_controller(name, cfg.robot, cfg.estimate, gains, rate_hz=1 / (period * dt))
    result = simulate(cfg.robot, law, cfg.trajectory, duration=steps * dt)
    expected = oracle.run(oracle.NumpyLaw(name, cfg.robot, gains), cfg.robot, cfg.trajectory, result.q[0],
                          result.qd[0], result.estimate[0], steps, dt, period)
    assert "failure" not in expected
    for field in ("q", "qd", "tensions", "estimate", "disturbance"):
        actual, wanted = getattr(result, field), expected[field]
        assert np.abs(actual - wanted).max() <= 1e-9 * max(1.0, float(np.abs(wanted).max())), field
    assert np.abs(result.disturbance).max() > 10.0  # Table 2's m̂ = 1 kg: d̂ holds the weight it misses


@pytest.mark.compiler
@pytest.mark.parametrize("name, saturation, tension_max", [
    ("inverse-dynamics", "freeze", None), ("slotine-li", "freeze", None),
    ("slotine-li", "freeze", 60.0), ("slotine-li", "deficit", 60.0)])
def test_a_users_loop_with_the_observer_gives_the_simulators_commands(cfg, name, saturation, tension_max):
    """The Python controller's own loop, fed the states the simulator's 1 kHz sampled loop
    measured (ideal sensors), gives its commands, d̂ and ρ̂ at every sample of 0.3 s of the
    paper's path from Table 2 (d̂ then holds the weight the model misses), to 1e-12; with a
    60 N limit some commands are not realised, and the estimate freezes or adapts from their
    deficit as the loop's does."""
    data = default_data()
    if tension_max is not None:
        data["tensions"]["max"] = tension_max
    robot = robot_file.from_data(data).robot
    gains, dt = observed(cfg, 5.0, Adaptation(saturation=saturation)), 1e-3
    ours = make_controller(name, robot, cfg.estimate, gains, rate_hz=1 / dt)
    result = simulate(robot, make_controller(name, robot, cfg.estimate, gains, rate_hz=1 / dt),
                      cfg.trajectory, duration=0.3, dt=dt)
    within = (result.tensions >= robot.tension_min) & (result.tensions <= robot.tension_max)
    realised = result.feasible & within.all(axis=1)
    assert realised.all() if tension_max is None else 0 < realised.sum() < len(realised)
    for k, t in enumerate(result.times[:-1]):
        desired = cfg.trajectory.evaluate(t)
        np.testing.assert_allclose(ours.estimate, result.estimate[k], rtol=1e-12, atol=1e-12)
        command = ours.command(result.q[k], result.qd[k], desired, dt=dt)
        np.testing.assert_allclose(command.disturbance, result.disturbance[k], rtol=0, atol=1e-12 * 150)
        np.testing.assert_allclose(command.tensions, result.tensions[k], rtol=1e-12, atol=1e-9)
        unrealised = None if realised[k] else command.tensions
        ours.update(result.q[k], result.qd[k], np.zeros(6), desired, dt, unrealised,
                    tensions=command.tensions)
    assert np.abs(result.disturbance).max() > 10.0
    if name == "slotine-li":
        assert np.abs(result.estimate[-1] - result.estimate[0]).max() > 0.1  # it adapted
        with pytest.raises(ValueError, match="the observer's d̂ is a deficit of the wrench"):
            ours.update(result.q[0], result.qd[0], np.zeros(6), cfg.trajectory.evaluate(0.0), dt)


# ------------------------------------------------------------------ the payload event
@pytest.mark.compiler
def test_the_observer_improves_tracking_after_a_payload(cfg):
    """5 kg picked up at 2 s on the paper's 10 s path at 1 kHz, from the true platform: the
    RMS position error after the pickup, inverse dynamics 32.2 mm alone, 1.34 mm with the
    observer at 2 Hz (held below 5 %) and 0.58 mm at 5 Hz; the paper's adaptive law 2.39 mm
    alone, 0.56 mm at 5 Hz (held below 30 %); it and Slotine-Li still learn the payload's
    mass (to 0.01 kg: ρ̂ adapts with d̂ taken out as a deficit)."""
    plant = Plant(cfg.robot, events=(Payload(time=2.0, mass=5.0, inertia=(0.05, 0.05, 0.1, 0, 0, 0)),))

    def after(name, hz):
        run = simulate(plant, make_controller(name, cfg.robot, cfg.robot.params, observed(cfg, hz),
                                              rate_hz=1000.0), cfg.trajectory)
        return math.sqrt(np.mean(run.position_error[run.times >= 2.0] ** 2)), run.estimate[-1, 0]

    alone, _ = after("inverse-dynamics", 0.0)
    with_observer, _ = after("inverse-dynamics", 2.0)
    assert alone > 0.03 and with_observer < 0.05 * alone
    alone, _ = after("adaptive", 0.0)
    with_observer, mass = after("adaptive", 5.0)
    assert with_observer < 0.3 * alone
    assert abs(mass - (cfg.robot.params[0] + 5.0)) < 0.01
    _, mass = after("slotine-li", 5.0)  # whose tracking the observer does not improve (docs/model.md)
    assert abs(mass - (cfg.robot.params[0] + 5.0)) < 0.01


@pytest.mark.compiler
def test_a_sine_wrench_is_estimated_through_the_lag_and_its_error_shrinks_by_one_minus_it(cfg):
    """F sin(ω (t − t0)) from t0 = 0.5 s, 1 Hz, against a 2 Hz observer under inverse dynamics
    on the true model (hovering, 1 kHz): d̂ is the first-order lag's response
    F (sin ωt − r cos ωt + r e^(−λ_O t)) / (1 + r²), r = ω/λ_O, within 2e-5 |F| (measured
    4.2e-6); the loop q̃̈ + K_D q̃̇ + K_P q̃ = M⁻¹ (τ − d̂) is linear, so over the last second the
    error's amplitude is |1 − H(jω)| = r/√(1 + r²) = 0.447 of that without the observer (to 2 %,
    measured 0.63 %)."""
    frequency, hz, onset = 1.0, 2.0, 0.5
    plant = Plant(cfg.robot, events=(ExternalWrench(time=onset, wrench=tuple(FORCE), shape="sine",
                                                    frequency_hz=frequency),))
    amplitude = {}
    for chosen in (0.0, hz):
        law = make_controller("inverse-dynamics", cfg.robot, cfg.robot.params, observed(cfg, chosen),
                              rate_hz=1000.0)
        run = simulate(plant, law, hold(cfg, 3.0))
        amplitude[chosen] = np.abs(run.q - run.q_desired)[run.times >= 2.0, :3].max(axis=0)
    omega, bandwidth, ratio = 2 * math.pi * frequency, 2 * math.pi * hz, frequency / hz
    t = np.clip(run.times - onset, 0.0, None)
    response = ((np.sin(omega * t) - ratio * np.cos(omega * t) + ratio * np.exp(-bandwidth * t))
                / (1 + ratio**2))
    np.testing.assert_allclose(run.disturbance, np.outer(response, FORCE), rtol=0,
                               atol=2e-5 * np.linalg.norm(FORCE))
    np.testing.assert_allclose(amplitude[hz] / amplitude[0.0], ratio / math.sqrt(1 + ratio**2), rtol=0.02)
