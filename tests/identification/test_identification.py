"""Identification of the platform's dynamic parameters (cablesim.identify).

Runs are made here: an analytic multi-sine motion of the default robot's geometry, the
tensions that produce it from inverse dynamics (with 6 cables the tensions are unique),
sampled at 500 Hz. Noiseless runs must give back the platform to the accuracy of the
filtering; a run that does not rotate must say that it cannot tell the inertia, not print
a number; the physically consistent method must return a consistent platform where WLS
does not. Recovery from closed-loop simulations of the designed excitation, with noise,
is in test_identify_recovery.py.
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from samples import CENTER, PLATFORM7, RATE_HZ, multisine

import cablesim
from cablesim import CableRobot, load_robot
from cablesim.identification import platform
from cablesim.identification.dynamics import DEFAULT_CUTOFF_HZ, SAMPLES_PER_CUTOFF, prepare
from cablesim.model.parameters import RHO7, RHO10, about_reference_point, is_physical


def assert_within(actual, desired, bound) -> None:
    """|actual − desired| ≤ bound entry by entry (bound an array), with the offenders shown."""
    error = np.abs(np.asarray(actual) - np.asarray(desired))
    bad = ~(error <= bound)
    limits = np.broadcast_to(bound, error.shape)
    assert not np.any(bad), f"entries {np.flatnonzero(bad).tolist()}: errors {error[bad]} > {limits[bad]}"


def offset_robot() -> CableRobot:
    default = load_robot()
    return CableRobot(default.platform_anchors + CENTER, default.base_anchors,
                      about_reference_point(PLATFORM7, CENTER), tension_max=1000.0)


@pytest.fixture(scope="module")
def run():
    robot = offset_robot()
    t, q, qd, qdd = multisine(np.random.default_rng(3))
    return robot, t, q, robot.inverse_dynamics(q, qd, qdd)


@pytest.mark.parametrize("method", ["ols", "wls", "physical"])
def test_noiseless_run_gives_back_the_platform(run, method):
    robot, t, q, u = run
    result = cablesim.identify(robot, t, q, u, model="rho10", method=method)
    assert result.names == RHO10.names and result.model == "rho10" and result.method == method
    assert result.rank == 10 and np.all(result.identifiable) and result.base_parameters == []
    scales = np.array([15.0, 7.5, 7.5, 7.5] + [2.0] * 6)  # m, m·r, largest moment
    assert_within(result.params, robot.params, 2e-6 * scales)
    assert np.all(result.std < 1e-5 * scales)
    assert np.all(result.residual_rms < 1e-5 * result.wrench_rms)
    assert 1 < result.condition_number < 1e4


def test_seven_parameters_are_the_centre_of_mass_view(run):
    """rho7 on the same run fits a platform posed at its reference point: with the centre of
    mass 7 cm off it, the residual is far above the 10-parameter fit's."""
    robot, t, q, u = run
    seven = cablesim.identify(robot, t, q, u, model="rho7", method="wls")
    ten = cablesim.identify(robot, t, q, u, model="rho10", method="wls")
    assert seven.names == RHO7.names and seven.params.shape == (7,)
    assert np.all(seven.residual_rms[3:] > 100 * ten.residual_rms[3:])
    # ... and on a platform whose centre of mass is its reference point, rho7 is exact
    centred = CableRobot(robot.platform_anchors - CENTER, robot.base_anchors, PLATFORM7)
    t, q, qd, qdd = multisine(np.random.default_rng(4))
    result = cablesim.identify(centred, t, q, centred.inverse_dynamics(q, qd, qdd), model="rho7")
    assert_within(result.params, PLATFORM7, 2e-6 * np.array([15.0] + [2.0] * 6))


def test_motion_without_rotation_cannot_tell_the_inertia(run):
    """Translations alone excite m and, through the moment of the weight and of the
    platform's own acceleration about O, the first moments, but never the inertia: those
    six are NaN, not noise, and the base parameters say what was identified."""
    robot = run[0]
    t, q, qd, qdd = multisine(np.random.default_rng(5), rotate=False)
    result = cablesim.identify(robot, t, q, robot.inverse_dynamics(q, qd, qdd), model="rho10")
    assert result.rank == 4
    np.testing.assert_array_equal(result.identifiable, [True] * 4 + [False] * 6)
    assert np.all(np.isnan(result.params[4:])) and np.all(np.isfinite(result.params[:4]))
    assert_within(result.params[:4], robot.params[:4], 2e-6 * np.array([15.0, 7.5, 7.5, 7.5]))
    assert [b["combination"] for b in result.base_parameters] == ["m", "mcx", "mcy", "mcz"]
    summary = result.summary()
    assert list(summary["params"].values())[4:] == [None] * 6 and summary["rank"] == 4


def test_physical_method_keeps_the_platform_consistent():
    """The default robot's flat platform (Izz = Ixx + Iyy: on the boundary J ⪰ 0) from a
    run with 2 N of tension noise: this WLS estimate breaks the triangle inequality, the
    physical one does not, at a small cost in residual, and stays within the noise."""
    robot = load_robot()
    rng = np.random.default_rng(24)
    t, q, qd, qdd = multisine(rng)
    u = robot.inverse_dynamics(q, qd, qdd) + rng.normal(0, 2.0, (t.size, 6))
    wls = cablesim.identify(robot, t, q, u, model="rho7", method="wls")
    physical = cablesim.identify(robot, t, q, u, model="rho7", method="physical")
    assert wls.rank == 7 and physical.rank == 7
    assert not is_physical(wls.params)
    assert is_physical(physical.params, tolerance=1e-9)
    moments = np.linalg.eigvalsh(RHO7.inertia(physical.params))
    assert moments[2] <= moments[0] + moments[1] + 1e-9
    cost = [np.sum((r.residual_rms / wls.weights) ** 2) for r in (wls, physical)]
    assert cost[0] <= cost[1] < 1.01 * cost[0]
    assert_within(physical.params, robot.params, 4 * wls.std)


def test_lengths_instead_of_poses(run):
    """Encoder lengths through forward kinematics give the same platform."""
    robot, t, q, u = run
    result = cablesim.identify(robot, t, None, u, lengths=robot.cable_lengths(q))
    np.testing.assert_allclose(result.params, robot.params, rtol=0, atol=1e-4)


def test_prediction_and_cross_validation(run):
    robot, t, q, u = run
    result = cablesim.identify(robot, t, q, u)
    t2, q2, qd2, qdd2 = multisine(np.random.default_rng(7))
    u2 = robot.inverse_dynamics(q2, qd2, qdd2)
    predicted = result.predict(t2, q2)
    assert predicted.shape == (t2.size, 6)
    middle = slice(int(RATE_HZ), -int(RATE_HZ))
    measured = np.einsum("kij,kj->ki", robot.structure_matrix(q2), u2)
    np.testing.assert_allclose(predicted[middle], measured[middle], rtol=0, atol=1e-4)
    check = result.validate(t2, q2, u2)
    assert max(check["relative_residual"].values()) < 1e-5
    # a validation run from another platform shows in the residual
    other = CableRobot(robot.platform_anchors, robot.base_anchors, 1.2 * robot.params)
    worse = result.validate(t2, q2, other.inverse_dynamics(q2, qd2, qdd2))
    assert min(list(worse["relative_residual"].values())[:3]) > 0.1


def test_preparation_filters_both_sides_alike():
    """Poses and tensions through one filter: a tension made of the pose itself stays so."""
    robot = load_robot()
    t, q, _, _ = multisine(np.random.default_rng(8))
    noise = np.random.default_rng(9).normal(0, 1e-3, q.shape)
    samples = prepare(robot, t, q + noise, q + noise, cutoff_hz=DEFAULT_CUTOFF_HZ)
    np.testing.assert_allclose(samples.tensions, samples.q, rtol=0, atol=1e-12)
    kept = np.searchsorted(t, samples.t)
    assert np.max(np.abs(samples.q - q[kept])) < 0.3 * np.max(np.abs(noise))
    rate = 1.0 / np.median(np.diff(samples.t))
    assert rate == pytest.approx(SAMPLES_PER_CUTOFF * DEFAULT_CUTOFF_HZ)
    assert samples.t[0] >= t[0] + 1.0 - 1e-9 and samples.t[-1] <= t[-1] - 1.0 + 1e-9


def test_bad_input_is_named(run):
    robot, t, q, u = run
    cases = [
        (dict(model="rho9"), "model must be one of rho7, rho10"),
        (dict(method="ml"), "method must be one of ols, wls, physical"),
        (dict(cutoff_hz=300.0), r"cutoff_hz must be positive and below the Nyquist frequency 250 Hz"),
        (dict(q=q[:, :5]), r"q must have shape \(10000, 6\)"),
        (dict(tensions=u[:, :5]), r"tensions must have shape \(10000, 6\)"),
        (dict(times=np.r_[t[:5000], t[5000:] + 0.01]), "times must be uniformly sampled"),
        (dict(times=t[::-1]), "times must increase"),
        (dict(q=None), "give the poses q or the cable lengths"),
        (dict(lengths=robot.cable_lengths(q)), "give the poses q or the cable lengths"),
    ]
    for override, message in cases:
        arguments = dict(robot=robot, times=t, q=q, tensions=u) | override
        with pytest.raises(ValueError, match=message):
            cablesim.identify(**arguments)
    with pytest.raises(ValueError, match="too short for a filter"):
        cablesim.identify(robot, t[:600], q[:600], u[:600])


def test_angles_in_degrees_are_refused_not_fitted(run):
    """Issue 25: a run whose angles were written in degrees gave m = 14.36 kg for 15."""
    robot, t, q, u = run
    degrees = q.copy()
    degrees[:, 3:] = np.degrees(q[:, 3:])
    with pytest.raises(ValueError, match="angles theta1, theta2, theta3 look like degrees"):
        cablesim.identify(robot, t, degrees, u)


def test_tensions_that_push_are_refused_and_a_few_negative_ones_warned_about(run):
    """Issue 25: every tension negated gave m = −15 kg; cables only pull."""
    robot, t, q, u = run
    with pytest.raises(ValueError, match=r"u1, u2, .* mostly negative .*sign looks inverted"):
        cablesim.identify(robot, t, q, -u)
    some = u.copy()
    some[::20, 2] = -0.5  # 5 % of cable 3's samples, as an offset load cell reads a slack cable
    result = cablesim.identify(robot, t, q, some)
    assert len(result.warnings) == 1 and result.warnings[0].startswith("tension column u3: negative in 5.0 %")
    assert result.summary()["warnings"] == list(result.warnings)


def test_data_of_another_robot_are_refused_naming_the_misfit():
    """Issue 18: CoGiRo's run identified with IPAnema 2's geometry (8 cables both)."""
    cogiro, ipanema = load_robot("cogiro"), load_robot("ipanema2")
    t, q, qd, qdd = multisine(np.random.default_rng(11))
    q = q + np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])  # about [0, 0, 2]: inside both frames
    u = cogiro.inverse_dynamics(q, qd, qdd)
    assert cablesim.identify(cogiro, t, q, u).force_misfit < 1e-6
    with pytest.raises(ValueError, match=r"do not fit robot 'ipanema2': the best platform leaves \d+ % "
                                         r"of the measured force"):
        cablesim.identify(ipanema, t, q, u)


def test_a_run_drowned_in_tension_noise_is_said_to_be_so_not_another_robots(run):
    """Tensions with 300 N of noise on a 15 kg platform: the force is mostly noise, which the
    result says (and its σ show), instead of blaming the robot."""
    robot, t, q, u = run
    noisy = u + np.random.default_rng(12).normal(0, 300.0, u.shape)
    result = cablesim.identify(robot, t, q, noisy)
    assert result.force_misfit > 0.1
    (warning,) = [w for w in result.warnings if not w.startswith("tension column")]  # those push too
    assert re.match(r"the tensions' noise \(σ ≈ (29\d|30\d) N per cable", warning)  # 300 N estimated
    assert "this run hardly tells the platform" in warning
    assert abs(result.params[0] - 15.0) < 5 * result.std[0]


@pytest.mark.slow  # about 5 s or more; held by make test-all
def test_lengths_in_millimetres_are_named_when_no_pose_fits_them(run):
    robot, t, q, u = run
    with pytest.raises(ValueError, match=r"match no pose .*: the lengths l1 … l6 look like millimetres"):
        cablesim.identify(robot, t[:800], None, u[:800], lengths=1000 * robot.cable_lengths(q[:800]))


# ------------------------------------------------------------- the identified platform
def test_the_identified_robot_carries_the_identified_platform_and_keeps_the_rest(run):
    robot, t, q, u = run
    robot = robot.replace(tension_min=5.0, tension_method="qp", name="offset")
    result = cablesim.identify(robot, t, q, u, model="rho10")
    identified = platform.identified_robot(robot, result)
    np.testing.assert_array_equal(identified.params, result.params)  # its centre of mass is off O
    assert identified.name == "offset-identified"
    for field in ("platform_anchors", "base_anchors", "tension_min", "tension_max", "pulley_radii"):
        np.testing.assert_array_equal(getattr(identified, field), getattr(robot, field))
    assert (identified.gravity, identified.tension_method) == (robot.gravity, "qp")
    # the 7-parameter view of the same run: the robot file's 7 parameters, not 10
    seven = cablesim.identify(robot, t, q, u, model="rho7")
    assert platform.identified_platform(robot, seven).size == 7


def test_a_parameter_the_run_cannot_identify_keeps_the_robots_value(run):
    robot = run[0]
    t, q, qd, qdd = multisine(np.random.default_rng(5), rotate=False)
    result = cablesim.identify(robot, t, q, robot.inverse_dynamics(q, qd, qdd), model="rho10")
    params = platform.identified_platform(robot, result)
    np.testing.assert_array_equal(params[4:], robot.params[4:])
    np.testing.assert_array_equal(params[:4], result.params[:4])
    assert platform.rigid_body_problem(robot, result) is None


def test_a_fit_that_is_no_rigid_body_is_replaced_by_the_physical_fit_and_says_why():
    robot = load_robot()  # the flat platform with tension noise: WLS breaks I1 + I2 ≥ I3
    rng = np.random.default_rng(24)
    t, q, qd, qdd = multisine(rng)
    noisy = robot.inverse_dynamics(q, qd, qdd) + rng.normal(0, 2.0, (t.size, 6))
    data = {"times": t, "q": q, "tensions": noisy}
    wls = cablesim.identify(robot, **data, model="rho7", method="wls")
    assert "triangle inequality" in platform.rigid_body_problem(robot, wls)
    fit, note = platform.rigid_body_fit(robot, wls, **data)
    assert (fit.method, fit.model, fit.cutoff_hz) == ("physical", "rho7", wls.cutoff_hz)
    assert platform.rigid_body_problem(robot, fit) is None
    assert note.startswith("The wls estimate's platform is no rigid body's") and "(method physical)" in note
    assert platform.rigid_body_fit(robot, fit, **data) == (fit, "")


def test_a_scenario_on_a_robot_of_another_parameter_model_lays_its_rates_out_for_it():
    cfg = cablesim.load()  # 7 parameters, the paper's rates
    robot = cfg.robot.replace(params=about_reference_point(cfg.robot.params, CENTER))
    moved = cfg.with_robot(robot, robot.params)
    assert moved.robot is robot and moved.estimate is robot.params
    assert moved.gains.gamma_inv.size == 10
    np.testing.assert_array_equal(moved.gains.gamma_inv[[0, 4, 5, 6, 7, 8, 9]], cfg.gains.gamma_inv)
    assert moved.gains.kp is cfg.gains.kp
    assert cfg.with_robot(cfg.robot, cfg.estimate) == cfg
