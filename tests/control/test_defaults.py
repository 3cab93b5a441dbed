"""Gains and estimates derived from the platform, and the step-size check (cablesim.control.gains).

Checked by what the derivation claims: the paper's robot is untouched, force-unit gains
scale with the platform so that the closed loop of a platform scaled by any factor is the
same, the mass estimate of both adaptive laws settles with the designed time constant, and
the step-size limit is where RK4 really goes unstable.
"""

from __future__ import annotations

import dataclasses
import tomllib

import numpy as np
import pytest

from cablesim.control import gains as defaults
from cablesim.control import stability
from cablesim.control.gains import ControlGains
from cablesim.control.laws import make_controller
from cablesim.io import robot_file
from cablesim.model.robot import CableRobot
from cablesim.model.trajectories import MinimumJerkMove
from cablesim.sim.simulator import SimulationDiverged, simulate

LAWS = ("inverse-dynamics", "adaptive", "slotine-li")


def robot_text(name: str) -> str:
    return robot_file.builtin_text(name)


def test_paper_robot_keeps_its_gains_and_estimate():
    cfg = robot_file.load("default")
    table = tomllib.loads(robot_text("default"))
    for key, value in table["control"].items():
        np.testing.assert_array_equal(getattr(cfg.gains, key), value, err_msg=key)
    estimate = table["estimate"]
    np.testing.assert_array_equal(cfg.estimate, [estimate["mass"], *estimate["inertia"].values()])


def test_file_without_control_or_estimate_gets_them_from_its_platform():
    cfg = robot_file.load("cogiro")
    rho = cfg.robot.params
    assert "control" not in tomllib.loads(robot_text("cogiro"))
    np.testing.assert_allclose(cfg.gains.kp, defaults.NATURAL_FREQUENCY**2)
    np.testing.assert_allclose(cfg.gains.slotine_kd,
                               2 * defaults.NATURAL_FREQUENCY * defaults.mass_diagonal(rho))
    np.testing.assert_allclose(cfg.estimate[0], defaults.ESTIMATE_MASS_SHARE * rho[0])
    np.testing.assert_allclose(cfg.estimate[1:], defaults.ESTIMATE_INERTIA_SHARE * rho[1:])
    assert cfg.gains.min_mass == pytest.approx(defaults.MIN_MASS_SHARE * rho[0])
    assert robot_file.load("segesta").estimate[0] == pytest.approx(0.98 * 0.125)  # never 1 kg


def test_gains_a_file_sets_are_kept_and_the_others_follow_them(tmp_path):
    text = robot_text("cogiro").replace("\n[trajectory]",  # the table, not a comment naming it
                                        "\n[control]\nkp = 900.0\nmin_mass = 5.0\n\n[trajectory]", 1)
    path = tmp_path / "tuned.toml"
    path.write_text(text)
    gains = robot_file.load(path).gains
    np.testing.assert_array_equal(gains.kp, 900.0)
    assert gains.min_mass == 5.0
    np.testing.assert_allclose(gains.kd, 2 * 30.0)  # critically damped at ω = √900
    np.testing.assert_allclose(gains.slotine_lambda, 30.0)


def test_bad_platform_is_reported_not_crashed_on(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(robot_text("cogiro").replace("mass = 91.058", "mass = -1.0", 1))
    with pytest.raises(robot_file.RobotFileError, match=r"platform.mass must be in \(0, 1e\+09\] kg"):
        robot_file.load(path)


def test_force_unit_gains_scale_with_the_platform_and_the_others_do_not():
    rho = robot_file.load("cogiro").robot.params
    base, scaled = defaults.derive_gains(rho, 9.81), defaults.derive_gains(1e3 * rho, 9.81)
    for key in ("kp", "kd", "slotine_lambda"):
        np.testing.assert_allclose(scaled[key], base[key], rtol=1e-14, err_msg=key)
    for key in ("slotine_kd", "lyapunov_q", "gamma_inv", "min_mass", "min_inertia_eigenvalue"):
        np.testing.assert_allclose(scaled[key], 1e3 * np.asarray(base[key]), rtol=1e-12, err_msg=key)


def scaled_run(name: str, law: str, factor: float, duration: float):
    """The robot with its platform and tension limits scaled by ``factor``, with the gains
    and estimate derived for that platform."""
    cfg = robot_file.load(name)
    robot = cfg.robot
    rho = factor * robot.params
    scaled = CableRobot(robot.platform_anchors, robot.base_anchors, rho, robot.gravity,
                        tension_min=factor * robot.tension_min, tension_max=factor * robot.tension_max,
                        tension_method=robot.tension_method, name=f"{name} ×{factor:g}")
    gains = ControlGains(**defaults.derive_gains(rho, robot.gravity))
    controller = make_controller(law, scaled, defaults.default_estimate(rho), gains)
    return simulate(scaled, controller, cfg.trajectory, duration=duration)


@pytest.mark.compiler
@pytest.mark.parametrize("law", LAWS)
def test_closed_loop_is_the_same_for_a_platform_scaled_by_any_factor(law):
    """M, c, g and every force-unit gain scale by the factor; the error dynamics must not."""
    reference = scaled_run("cogiro", law, 1.0, 2.0)
    for factor in (1e-3, 1e3):
        result = scaled_run("cogiro", law, factor, 2.0)
        np.testing.assert_allclose(result.q - result.q_desired, reference.q - reference.q_desired,
                                   rtol=0, atol=1e-10)
        np.testing.assert_allclose(result.estimate / factor, reference.estimate, rtol=1e-8, atol=1e-12)
        assert result.feasible.all() and reference.feasible.all()


@pytest.mark.compiler
@pytest.mark.parametrize("law", ["adaptive", "slotine-li"])
def test_mass_estimate_settles_with_the_designed_time_constant(law):
    """Hovering, the mass estimate error of both laws decays as exp(−t/τ_a) (the
    quasi-static analysis of the module docstring; within 15 %)."""
    cfg = robot_file.load("cogiro")
    home = tuple(float(v) for v in cfg.trajectory.evaluate(0.0)[0])
    hold = MinimumJerkMove(start=home, goal=home, duration=3.0)
    result = simulate(cfg.robot, make_controller(law, cfg.robot, cfg.estimate, cfg.gains), hold)
    error = np.abs(result.estimate[:, 0] / cfg.robot.params[0] - 1)
    k1, k2 = np.searchsorted(result.times, [1.0, 3.0])
    tau = (result.times[k2] - result.times[k1]) / np.log(error[k1] / error[k2])
    assert tau == pytest.approx(defaults.ADAPTATION_PERIODS / defaults.NATURAL_FREQUENCY, rel=0.15)


# ------------------------------------------------------------------------ step size
@pytest.mark.compiler
def test_paper_gains_on_the_125_g_platform_are_refused_before_the_run():
    segesta, paper = robot_file.load("segesta"), robot_file.load("default").gains
    for gains, refused in ((paper, True), (segesta.gains, False)):
        controller = make_controller("slotine-li", segesta.robot, segesta.estimate, gains)
        if refused:
            with pytest.raises(ValueError, match=r"dt = 0.001 s is too long for RK4.*slotine_kd.*"
                                                 r"use dt ≤ 4.18e-05 s"):
                simulate(segesta.robot, controller, segesta.trajectory)
        else:
            stability.check_step_size(controller, segesta.trajectory, 1e-3)


@pytest.mark.compiler
@pytest.mark.parametrize("law", LAWS)
def test_step_limit_is_where_rk4_goes_unstable(law, monkeypatch):
    """Hovering with stiff gains, from 1 nm off: just below the limit the error decays;
    just above, the fastest mode grows until the run fails."""
    cfg = robot_file.load("cogiro")
    home = np.asarray(cfg.trajectory.evaluate(0.0)[0])
    hold = MinimumJerkMove(start=tuple(home), goal=tuple(home), duration=1.0)
    stiff = dataclasses.replace(cfg.gains, kp=cfg.gains.kp * 1e4, kd=cfg.gains.kd * 1e2,
                                slotine_lambda=cfg.gains.slotine_lambda * 1e2,
                                slotine_kd=cfg.gains.slotine_kd * 1e2)
    controller = make_controller(law, cfg.robot, cfg.robot.params, stiff)
    limit = min(mode.longest_step() for mode in stability.closed_loop_modes(controller, hold))
    with pytest.raises(ValueError, match="too long for RK4"):
        stability.check_step_size(controller, hold, 1.05 * limit)
    stability.check_step_size(controller, hold, 0.95 * limit)
    monkeypatch.setattr("cablesim.sim.simulator.check_step_size", lambda controller, trajectory, dt: None)
    start = (home + 1e-9, np.zeros(6))  # small: the stiff feedback stays within the tensions
    below = simulate(cfg.robot, controller, hold, duration=300 * 0.95 * limit, dt=0.95 * limit,
                     initial_state=start)
    assert below.position_error[-1] < 1e-10
    try:
        above = simulate(cfg.robot, controller, hold, duration=300 * 1.05 * limit, dt=1.05 * limit,
                         initial_state=start)
        assert above.position_error[-1] > 1e-3
    except SimulationDiverged:
        pass


@pytest.mark.compiler
@pytest.mark.parametrize("law", ["adaptive", "slotine-li"])
def test_ten_parameter_modes_are_the_seven_parameter_ones_at_the_centre_of_mass(law):
    """A platform posed at its centre of mass in the 10-parameter model, with the same rates
    for m and Ī: the adaptation loops of the step-size check read those rates, not the
    first moments' (which sit where the inertia's rates are in the 7-parameter layout)."""
    from cablesim.model.parameters import about_reference_point

    cfg = robot_file.load()
    # Not the default's flat platform, which is on the border of the 10-parameter set: its
    # projection moves Ī by 1e-3, enough to split the error loops' double roots.
    thick = np.r_[cfg.robot.params[:3], 1.6, cfg.robot.params[4:]]

    def robot(params):
        return CableRobot(cfg.robot.platform_anchors, cfg.robot.base_anchors, params,
                          tension_min=cfg.robot.tension_min, tension_max=cfg.robot.tension_max,
                          tension_method=cfg.robot.tension_method)

    base, ten = robot(thick), robot(about_reference_point(thick, np.zeros(3)))
    rates = cfg.gains.gamma_inv
    gains10 = dataclasses.replace(cfg.gains, gamma_inv=np.r_[rates[0], [1e-3] * 3, rates[1:]])
    modes7 = stability.closed_loop_modes(make_controller(law, base, base.params, cfg.gains), cfg.trajectory)
    modes10 = stability.closed_loop_modes(make_controller(law, ten, ten.params, gains10), cfg.trajectory)
    assert len(modes7) == len(modes10)
    for seven, ten_mode in zip(modes7, modes10, strict=True):
        assert ten_mode.eigenvalue == pytest.approx(seven.eigenvalue, rel=1e-9, abs=1e-9)


def test_rates_for_another_model_are_the_rates_derive_gains_gives_it():
    """At c = 0 the 10-parameter platform is the 7-parameter one: its derived rates are the
    7-parameter derived rates laid out for 10, the first moments' at the inertia's (α/g)²."""
    from cablesim.model.parameters import about_reference_point

    rho7 = robot_file.load("cogiro").robot.params
    rho10 = about_reference_point(rho7, np.zeros(3))
    seven = defaults.derive_gains(rho7, 9.81)["gamma_inv"]
    ten = defaults.derive_gains(rho10, 9.81)["gamma_inv"]
    np.testing.assert_allclose(defaults.rates_for_model(seven, rho10, 9.81), ten, rtol=1e-12)
    np.testing.assert_allclose(defaults.rates_for_model(ten, rho7, 9.81), seven, rtol=1e-12)
    paper = robot_file.load().gains.gamma_inv  # given, not derived: m and Ī keep theirs
    np.testing.assert_array_equal(defaults.rates_for_model(paper, rho10, 9.81)[[0, 4, 5, 6, 7, 8, 9]], paper)
