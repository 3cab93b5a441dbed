"""Composite adaptation of Slotine-Li (cablesim.control.gains.Adaptation.composite,
docs/model.md): the robot file's fields and their errors, bit-identical runs when it is off,
the filtered regressor built without acceleration against the continuous filter of
Y(q, q̇, q̈) with the true acceleration, the C law and loop against the NumPy oracle
(tests/oracle.py), parameter convergence on an excitation path against the truth and the
identification of the same run, and closed-loop runs that track."""

import dataclasses
import tomllib

import numpy as np
import pytest
import scipy.integrate

from cablesim.control.gains import Adaptation
from cablesim.control.laws import make_controller
from cablesim.identification.dynamics import identify
from cablesim.identification.excitation import design_excitation
from cablesim.io import robot_file
from cablesim.model.parameters import about_reference_point
from cablesim.model.robot import CableRobot
from cablesim.model.trajectories import PaperTrajectory
from cablesim.sim.scenario import controller_for
from cablesim.sim.simulator import simulate
from tests import oracle

COMPOSITE = Adaptation(composite=True, filter_hz=5.0, prediction_gain=1.0)


@pytest.fixture(scope="module")
def cfg():
    return robot_file.load()


def default_data() -> dict:
    return tomllib.loads(robot_file.builtin_text("default"))


def composite_gains(cfg, adaptation: Adaptation = COMPOSITE):
    return dataclasses.replace(cfg.gains, adaptation=adaptation)


# ------------------------------------------------------------------------ the robot file
def test_the_robot_file_names_composite_adaptation_and_dumps_it_back():
    data = default_data()
    data["control"]["rate_hz"] = 1000.0
    data["control"]["adaptation"] = {"composite": True, "filter_hz": 4.0, "prediction_gain": 2.5,
                                     "saturation": "deficit"}
    cfg = robot_file.from_data(data)
    assert cfg.gains.adaptation == Adaptation(composite=True, filter_hz=4.0, prediction_gain=2.5,
                                              saturation="deficit")
    assert cfg.gains.adaptation.filter_bandwidth == pytest.approx(2 * np.pi * 4.0, rel=1e-15)
    assert robot_file.loads(robot_file.dump(cfg)) == cfg


@pytest.mark.parametrize("table, rate, words", [
    ({"composite": "yes"}, 1000.0, ["control.adaptation.composite", "true or false", "'yes'"]),
    ({"composite": True, "prediction_gain": 1.0}, 1000.0,
     ["control.adaptation.filter_hz", "positive", "composite = true", "got 0"]),
    ({"composite": True, "filter_hz": 5.0}, 1000.0,
     ["control.adaptation.prediction_gain", "positive", "got 0"]),
    ({"composite": True, "filter_hz": -1.0, "prediction_gain": 1.0}, 1000.0,
     ["control.adaptation.filter_hz", "[0, 1e+06]", "-1"]),
    ({"filter_hz": 5.0}, 1000.0, ["control.adaptation.filter_hz = 5", "composite is false"]),
    ({"prediction_gain": 2.0}, 1000.0, ["control.adaptation.prediction_gain = 2", "composite is false"]),
    ({"composite": True, "filter_hz": 500.0, "prediction_gain": 1.0}, 1000.0,
     ["control.adaptation.filter_hz", "below half the control rate", "500 Hz", "500"]),
    ({"composite": True, "filter_hz": 5.0, "prediction_gain": 1.0}, None,
     ["control.adaptation.composite = true", "sampled controller", "control.rate_hz"]),
])
def test_bad_composite_fields_are_refused_naming_field_value_and_limit(table, rate, words):
    data = default_data()
    if rate is not None:
        data["control"]["rate_hz"] = rate
    data["control"]["adaptation"] = table
    with pytest.raises(robot_file.RobotFileError) as caught:
        robot_file.from_data(data)
    (problem,) = caught.value.problems
    for word in words:
        assert word in problem


@pytest.mark.compiler
def test_composite_is_slotine_lis_and_needs_a_sampled_loop(cfg):
    with pytest.raises(ValueError, match="composite adaptation of Slotine-Li; the adaptive law has none"):
        make_controller("adaptive", cfg.robot, cfg.estimate, composite_gains(cfg), rate_hz=1000.0)
    make_controller("inverse-dynamics", cfg.robot, cfg.estimate, composite_gains(cfg))  # adapts nothing
    law = make_controller("slotine-li", cfg.robot, cfg.estimate, composite_gains(cfg))  # a user's loop
    with pytest.raises(ValueError, match="needs a sampled controller"):
        simulate(cfg.robot, law, cfg.trajectory, duration=0.01)
    q, qd, desired = np.array([0, 0, 1.0, 0, 0, 0]), np.zeros(6), cfg.trajectory.evaluate(0.0)
    with pytest.raises(ValueError, match="pass its tensions"):
        law.update(q, qd, np.zeros(6), desired, 1e-3)


@pytest.mark.compiler
def test_composite_off_gives_the_run_without_the_fields_bit_for_bit():
    """[control.adaptation] composite = false with zero filter and gain: the same run to the
    last bit as the file without them, sampled at 1 kHz with pose noise and clipped commands."""
    data = default_data()
    data["control"]["rate_hz"] = 1000.0
    data["tensions"]["max"] = 60.0
    data["sensors"].update(kind="pose", pose_noise_std=[3e-4] * 3 + [0.0] * 3)
    absent = robot_file.from_data(data)
    data["control"]["adaptation"] = {"composite": False, "filter_hz": 0.0, "prediction_gain": 0.0}
    off = robot_file.from_data(data)
    runs = [simulate(c.plant, controller_for(c, "slotine-li", "table2"), c.trajectory, duration=1.0, seed=3)
            for c in (absent, off)]
    assert (~runs[0].feasible | runs[0].clamped).any()
    for field in ("q", "qd", "tensions", "estimate"):
        assert np.array_equal(getattr(runs[0], field), getattr(runs[1], field)), field


# --------------------------------------------------- the filtered regressor without q̈
def ten_parameter_robot(name: str) -> CableRobot:
    base = robot_file.load(name).robot
    return base.replace(params=about_reference_point(base.params, [0.02, -0.01, 0.05]))


def filtered_by_c(robot, gains, trajectory, period, duration):
    """W of C's filters sampled every ``period`` s along the trajectory, at each sample."""
    law = make_controller("slotine-li", robot, robot.params, gains)
    times = np.arange(int(round(duration / period)) + 1) * period
    q, qd, _ = trajectory.evaluate(times)
    out = []
    for qk, qdk in zip(q, qd, strict=True):
        assert law.law.sample_filter(qk, qdk, np.zeros(robot.n_cables), period) == 0
        out.append(law.law.filtered()[0])
    return times, np.array(out)


@pytest.mark.compiler
@pytest.mark.parametrize("size", [7, 10])
def test_the_filtered_regressor_without_acceleration_is_the_filter_of_y_with_it(cfg, size):
    """W from the momentum (C, sampled at T) against F[Y(q, q̇, q̈)] with the true q̈ of a
    smooth closed-form motion, F integrated continuously by SciPy (rtol 1e-10). The
    sampled filter is second order in T: its error, largest in the fade-in's jerk, is
    1.1e-5 of max |W| at T = 1 ms (bound 2e-5) and 4.0 times that at 2 ms (4.5e-5)."""
    robot = cfg.robot if size == 7 else ten_parameter_robot("default")
    gains = composite_gains(cfg) if size == 7 else dataclasses.replace(
        composite_gains(cfg), gamma_inv=np.full(10, 50.0))
    path = PaperTrajectory(center=(0.05, -0.02, 1.0), radius=0.3, amplitude_deg=8.0, fade_in=0.5)
    bandwidth, duration = gains.adaptation.filter_bandwidth, 2.0

    def rate(t, w):
        q, qd, qdd = path.evaluate(np.array([t]))
        return bandwidth * (robot.regressor(q[0], qd[0], qdd[0]).ravel() - w)

    errors = {}
    for period in (1e-3, 2e-3):
        times, filtered = filtered_by_c(robot, gains, path, period, duration)
        exact = scipy.integrate.solve_ivp(rate, (0.0, duration), np.zeros(6 * size), t_eval=times,
                                          rtol=1e-10, atol=1e-12, method="DOP853").y.T.reshape(-1, 6, size)
        errors[period] = np.abs(filtered - exact).max() / np.abs(exact).max()
    assert errors[1e-3] < 2e-5
    assert 3.5 < errors[2e-3] / errors[1e-3] < 4.5


# ------------------------------------------------------------ the C law against the oracle
MIXED = Adaptation(composite=True, filter_hz=2.0, prediction_gain=3.0, saturation="deficit",
                   modification="sigma", sigma=5e-3)


@pytest.mark.compiler
@pytest.mark.parametrize("size", [7, 10])
@pytest.mark.parametrize("adaptation", [COMPOSITE, MIXED], ids=["plain", "with-deficit-and-sigma"])
def test_the_c_filters_and_rate_are_the_oracles(cfg, rng, size, adaptation):
    """Filters fed random samples (states and commands, pushing ones too), and ρ̂̇ at random
    states and estimates after each, realised and not, by C and by NumPy."""
    robot = cfg.robot if size == 7 else ten_parameter_robot("default")
    base = cfg.estimate if size == 7 else about_reference_point(cfg.estimate, [0.0, 0.0, 0.0])
    gains = dataclasses.replace(cfg.gains, gamma_inv=np.full(size, 50.0), adaptation=adaptation)
    law = make_controller("slotine-li", robot, base, gains)
    numpy_law = oracle.NumpyLaw("slotine-li", robot, gains, law.estimate)
    period = 2e-3
    q = np.array([0.05, -0.03, 1.0, 0.02, -0.03, 0.04])
    qd = rng.normal(0, 0.1, 6)
    for _ in range(30):
        q, qd = q + period * qd, qd + rng.normal(0, 0.05, 6)
        tensions = rng.uniform(-50, 600, robot.n_cables)
        assert law.law.sample_filter(q, qd, tensions, period) == 0
        numpy_law.filter.sample(q, qd, tensions, period)
        regressor, wrench, _ = law.law.filtered()
        np.testing.assert_allclose(regressor, numpy_law.filter.regressor, rtol=1e-9,
                                   atol=1e-9 * np.abs(numpy_law.filter.regressor).max())
        np.testing.assert_allclose(wrench, numpy_law.filter.wrench, rtol=1e-9, atol=1e-9)
        desired = [q + rng.normal(0, 0.01, 6), rng.normal(0, 0.1, 6), rng.normal(0, 0.5, 6)]
        estimate = law.project(law.estimate + rng.normal(0, 0.05, size) * np.abs(law.estimate).clip(0.1))
        qdd = rng.normal(0, 0.5, 6)
        wanted = numpy_law.rate(q, qd, qdd, desired, estimate)
        np.testing.assert_allclose(law.estimate_rate(q, qd, qdd, desired, estimate), wanted, rtol=1e-9,
                                   atol=1e-9 * np.abs(wanted).max())
        if adaptation.saturation == "deficit":
            deficit = numpy_law.deficit(q, qd, desired, estimate, tensions)
            wanted = numpy_law.rate(q, qd, qdd, desired, estimate, deficit)
            np.testing.assert_allclose(law.estimate_rate_unrealised(q, qd, qdd, desired, tensions, estimate),
                                       wanted, rtol=1e-9, atol=1e-9 * np.abs(wanted).max())
    without = make_controller("slotine-li", robot, base, dataclasses.replace(gains, adaptation=Adaptation()))
    assert np.abs(law.estimate_rate(q, qd, qdd, desired, estimate)
                  - without.estimate_rate(q, qd, qdd, desired, estimate)).max() > 1e-3  # the term acts


@pytest.mark.compiler
def test_the_dead_zone_stops_only_the_tracking_term(cfg):
    """Inside the zone (every sample here) only Wᵀ R (W ρ̂ − τ_f) adapts, as the oracle says."""
    gains = composite_gains(cfg, dataclasses.replace(COMPOSITE, dead_zone=1e9))
    law = make_controller("slotine-li", cfg.robot, cfg.estimate, gains)
    numpy_law = oracle.NumpyLaw("slotine-li", cfg.robot, gains, law.estimate)
    q, qd = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0]), np.zeros(6)
    desired = cfg.trajectory.evaluate(0.0)
    for k in range(3):
        q = q + np.array([1e-3, 0, 2e-3, 1e-3, 0, 0])
        qd = qd + 0.1
        tensions = np.full(6, 100.0 + 10 * k)
        law.law.sample_filter(q, qd, tensions, 1e-3)
        numpy_law.filter.sample(q, qd, tensions, 1e-3)
    rate = law.estimate_rate(q, qd, np.zeros(6), desired)
    assert np.abs(rate).max() > 1.0
    np.testing.assert_allclose(rate, numpy_law.rate(q, qd, np.zeros(6), desired, law.estimate), rtol=1e-9)


CAPS = {"default": 70.0, "suspended8": np.inf}  # as tests/control/test_robust.py: the default robot's
# commands clip, so that the saturation rules act


@pytest.mark.compiler
@pytest.mark.parametrize("saturation", ["freeze", "deficit"])
@pytest.mark.parametrize("robot_name", sorted(CAPS))
def test_the_c_loop_with_composite_adaptation_agrees_with_the_oracle(cfg, robot_name, saturation):
    """0.2 s of the paper's path from Table 2, sampled every 2 steps, by C and by NumPy."""
    base = robot_file.load(robot_name).robot
    robot = base.replace(tension_max=np.minimum(base.tension_max, CAPS[robot_name]))
    gains = composite_gains(cfg, dataclasses.replace(COMPOSITE, prediction_gain=3.0, saturation=saturation))
    dt, period = 1e-3, 2
    law = make_controller("slotine-li", robot, cfg.estimate, gains, rate_hz=1 / (period * dt))
    result = simulate(robot, law, cfg.trajectory, duration=0.2)
    expected = oracle.run(oracle.NumpyLaw("slotine-li", robot, gains), robot, cfg.trajectory, result.q[0],
                          result.qd[0], result.estimate[0], 200, dt, period)
    assert "failure" not in expected
    for field in ("q", "qd", "tensions", "estimate"):
        actual, wanted = getattr(result, field), expected[field]
        assert np.abs(actual - wanted).max() <= 1e-9 * max(1.0, float(np.abs(wanted).max())), field
    plain = simulate(robot, make_controller("slotine-li", robot, cfg.estimate, cfg.gains, rate_hz=500.0),
                     cfg.trajectory, duration=0.2)
    assert np.abs(plain.estimate[-1] - result.estimate[-1]).max() > 1e-3  # the prediction term acted


@pytest.mark.compiler
def test_a_users_loop_advances_the_filters_as_the_oracle(cfg, rng):
    """Controller.update(..., tensions=u) at each sample: the filters, then Π(ρ̂ + dt ρ̂̇)."""
    gains = composite_gains(cfg)
    law = make_controller("slotine-li", cfg.robot, cfg.estimate, gains)
    numpy_law = oracle.NumpyLaw("slotine-li", cfg.robot, gains, law.estimate)
    q = np.array([0.1, -0.05, 1.05, 0.02, -0.03, 0.01])
    for _ in range(5):
        qd, qdd = rng.normal(0, 0.1, 6), rng.normal(0, 0.5, 6)
        desired = [q + rng.normal(0, 0.01, 6), rng.normal(0, 0.1, 6), rng.normal(0, 0.5, 6)]
        tensions = rng.uniform(20, 300, 6)
        before = law.estimate.copy()
        law.update(q, qd, qdd, desired, 2e-3, tensions=tensions)
        numpy_law.filter.sample(q, qd, tensions, 2e-3)
        wanted = numpy_law.project(before + 2e-3 * numpy_law.rate(q, qd, qdd, desired, before))
        np.testing.assert_allclose(law.estimate, wanted, rtol=1e-9, atol=1e-12)
        q = q + 2e-3 * qd


# ------------------------------------------------------ convergence on an excitation path
@pytest.mark.slow
@pytest.mark.compiler
def test_composite_adaptation_converges_to_the_identified_parameters_on_an_excitation(cfg):
    """The default robot from Table 2 (m̂ = 1 kg, Î three times too large) on a 20 s
    excitation designed for the 7 parameters (cablesim.identification.excitation), sampled at
    1 kHz, r = 1 at 5 Hz: composite adaptation ends within 0.1 % of m and 1 % of the largest
    inertia entry of each (measured: 0.6 %), and as close to the identification (WLS) of the
    same run's poses and tensions (itself within 0.04 %); Slotine-Li alone, on the same
    path, is further off on every inertia entry and up to 5.7 % on one."""
    home = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    path = design_excitation(cfg.robot, 20.0, home, model="rho7").trajectory
    finals = {}
    for name, adaptation in (("composite", COMPOSITE), ("slotine-li", Adaptation())):
        law = make_controller("slotine-li", cfg.robot, cfg.estimate, composite_gains(cfg, adaptation),
                              rate_hz=1000.0)
        run = simulate(cfg.robot, law, path)
        finals[name] = run.estimate[-1]
        if name == "composite":
            identified = identify(cfg.robot, run.times, run.q, run.tensions, model="rho7").params
    truth, scale = cfg.robot.params, np.abs(cfg.robot.params[1:]).max()
    error = finals["composite"] - truth
    assert abs(error[0]) < 1e-3 * truth[0]
    assert np.abs(error[1:]).max() < 0.01 * scale
    assert np.abs(finals["composite"] - identified)[1:].max() < 0.01 * scale
    alone = np.abs(finals["slotine-li"] - truth)[1:]
    assert np.all(np.abs(error[1:]) < alone) and alone.max() > 0.03 * scale


# ------------------------------------------------------------ closed-loop runs that track
@pytest.mark.compiler
@pytest.mark.parametrize("robot_name", ["default", "suspended8"])
def test_composite_adaptation_tracks_the_papers_path(robot_name):
    """The robot file's 10 s path from Table 2 at 1 kHz: it ends within 1 mm and 0.5° of it."""
    cfg = robot_file.load(robot_name)
    law = make_controller("slotine-li", cfg.robot, cfg.estimate, composite_gains(cfg), rate_hz=1000.0)
    result = simulate(cfg.robot, law, cfg.trajectory)
    assert result.position_error[-1] < 1e-3
    assert np.degrees(result.orientation_error[-1]) < 0.5
