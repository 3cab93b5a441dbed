"""The robust modifications of both adaptive laws (cablesim.control.gains.Adaptation,
docs/model.md): the robot file's [control.adaptation], bit-identical laws when it is
absent, the C law against the NumPy oracle (tests/oracle.py), each modification's
closed-form behaviour in a hover, and closed-loop runs that track."""

import dataclasses
import math
import tomllib

import numpy as np
import pytest
import scipy.linalg
import scipy.optimize

from cablesim.control.gains import Adaptation, dead_zone_for_noise
from cablesim.control.laws import make_controller
from cablesim.io import robot_file
from cablesim.model.parameters import about_reference_point
from cablesim.model.robot import CableRobot
from cablesim.model.trajectories import MinimumJerkMove
from cablesim.sim.scenario import controller_for
from cablesim.sim.simulator import simulate
from tests import oracle

ADAPTIVE = ("adaptive", "slotine-li")
# One of each per law, the leakages small enough that on the default robot from Table 2
# (m̂ = 1 kg for 15 kg) the bias towards ρ₀ costs little tracking: in a hover, m̂ settles
# about 0.2 kg short of m with these σ (hover_mass), and with these ν not short at all.
LEAKAGES = {"adaptive": {"sigma": 3e-4, "nu": 0.02}, "slotine-li": {"sigma": 5e-3, "nu": 0.5}}
KINDS = ("sigma", "e", "dead-zone", "deficit")


def modification(name: str, kind: str) -> Adaptation:
    leakage = LEAKAGES[name]
    return {"sigma": Adaptation(modification="sigma", sigma=leakage["sigma"]),
            "e": Adaptation(modification="e", nu=leakage["nu"]),
            "dead-zone": Adaptation(dead_zone=0.05),
            "deficit": Adaptation(saturation="deficit")}[kind]


@pytest.fixture(scope="module")
def cfg():
    return robot_file.load()


def default_data() -> dict:
    return tomllib.loads(robot_file.builtin_text("default"))


def with_adaptation(cfg, adaptation: Adaptation):
    return dataclasses.replace(cfg.gains, adaptation=adaptation)


# ------------------------------------------------------------------------ the robot file
def test_the_robot_file_names_every_modification_and_dumps_it_back():
    data = default_data()
    data["control"]["adaptation"] = {"modification": "e", "nu": 0.25, "dead_zone": "sensor-noise",
                                     "dead_zone_factor": 2.0, "saturation": "deficit"}
    cfg = robot_file.from_data(data)
    assert cfg.gains.adaptation == Adaptation(modification="e", nu=0.25, dead_zone="sensor-noise",
                                              dead_zone_factor=2.0, saturation="deficit")
    assert robot_file.loads(robot_file.dump(cfg)) == cfg
    plain = robot_file.load()
    assert plain.gains.adaptation.is_default and "adaptation" not in robot_file.dump(plain)


@pytest.mark.parametrize("table, words", [
    ({"modification": "sigma"}, ["control.adaptation.sigma", "positive", "got 0"]),
    ({"modification": "sigma", "sigma": -1.0}, ["control.adaptation.sigma", "[0, 1e+100]", "-1"]),
    ({"modification": "leak"}, ["control.adaptation.modification", "none, sigma, e", "'leak'"]),
    ({"nu": 1.0}, ["control.adaptation.nu", "= 1", "modification = 'e'", "'none'"]),
    ({"dead_zone": -0.1}, ["control.adaptation.dead_zone", "[0, 1e+100]", "-0.1"]),
    ({"dead_zone": "noise"}, ["control.adaptation.dead_zone", "sensor-noise", "'noise'"]),
    ({"dead_zone_factor": 0.0}, ["control.adaptation.dead_zone_factor", "(0, 100]", "0"]),
    ({"saturation": "clip"}, ["control.adaptation.saturation", "freeze, deficit", "'clip'"]),
    ({"sigmaa": 1.0}, ["control.adaptation.sigmaa", "unknown key", "sigma"]),
])
def test_a_bad_modification_is_refused_naming_field_value_and_limit(table, words):
    data = default_data()
    data["control"]["adaptation"] = table
    with pytest.raises(robot_file.RobotFileError) as caught:
        robot_file.from_data(data)
    (problem,) = caught.value.problems
    for word in words:
        assert word in problem


@pytest.mark.compiler
@pytest.mark.parametrize("name", ADAPTIVE)
def test_the_modifications_off_give_the_run_without_them_bit_for_bit(name):
    """[control.adaptation] with every field at its default: the same run to the last bit
    as the robot file without the table, on a path whose commands the cables do not all
    realise (the saturation rule acts) and with pose noise (the dead zone would act)."""
    data = default_data()
    data["tensions"]["max"] = 60.0  # the sag's commands clip: the freeze rule acts
    data["sensors"].update(kind="pose", pose_noise_std=[3e-4] * 3 + [0.0] * 3)
    absent = robot_file.from_data(data)
    data["control"]["adaptation"] = {"modification": "none", "sigma": 0.0, "nu": 0.0, "dead_zone": 0.0,
                                     "saturation": "freeze"}
    off = robot_file.from_data(data)
    runs = [simulate(c.plant, controller_for(c, name, "table2"), c.trajectory, duration=1.0, seed=3)
            for c in (absent, off)]
    assert (~runs[0].feasible | runs[0].clamped).any()
    for field in ("q", "qd", "tensions", "estimate"):
        assert np.array_equal(getattr(runs[0], field), getattr(runs[1], field)), field


@pytest.mark.compiler
def test_a_sensor_noise_dead_zone_is_sized_from_the_pose_sensor(cfg):
    """"sensor-noise" with the plant's rates: 3 √(Σ_ij E_ij² σ_j²) over the position
    columns of E = Bᵀ P_L (the paper's law) or Λ (Slotine-Li)."""
    data = default_data()
    noise = np.array([1e-3, 2e-3, 0.5e-3, 0.0, 0.0, 0.0])
    data["sensors"].update(kind="pose", pose_noise_std=noise.tolist(), estimator="plant")
    data["control"]["adaptation"] = {"dead_zone": "sensor-noise"}
    noisy = robot_file.from_data(data)
    g = cfg.gains
    a = np.block([[np.zeros((6, 6)), np.eye(6)], [-np.diag(g.kp), -np.diag(g.kd)]])
    p = scipy.linalg.solve_continuous_lyapunov(a.T, -np.diag(g.lyapunov_q))
    weights = {"adaptive": p[6:, :6], "slotine-li": np.diag(g.slotine_lambda)}
    for name in ADAPTIVE:
        zone = controller_for(noisy, name, "table2").law.struct.dead_zone
        assert zone == pytest.approx(3 * math.sqrt(np.sum(weights[name] ** 2 * noise**2)), rel=1e-12)
    data["sensors"]["kind"] = "encoders"
    with pytest.raises(ValueError, match="sensors.kind = 'pose'.*'encoders'"):
        controller_for(robot_file.from_data(data), "adaptive", "table2")


# ------------------------------------------------------------ the C law against the oracle
def ten_parameter_robot(name: str) -> CableRobot:
    base = robot_file.load(name).robot
    return CableRobot(base.platform_anchors, base.base_anchors,
                      about_reference_point(base.params, [0.02, -0.01, 0.05]),
                      tension_min=base.tension_min, tension_max=base.tension_max,
                      tension_method=base.tension_method)


@pytest.mark.compiler
@pytest.mark.parametrize("size", [7, 10])
@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("name", ADAPTIVE)
def test_the_c_rate_of_each_modification_is_the_oracles(cfg, rng, name, kind, size):
    """ρ̂̇ at random states, estimates and commands (realised and not), by C and by NumPy;
    the dead zone placed at the median |ε| of the samples, so that both sides of it count."""
    robot = cfg.robot if size == 7 else ten_parameter_robot("default")
    base = cfg.estimate if size == 7 else about_reference_point(cfg.estimate, [0.0, 0.0, 0.0])
    gains = dataclasses.replace(cfg.gains, gamma_inv=np.full(size, 50.0))
    samples = []
    for _ in range(40):
        q = np.array([*rng.uniform(-0.2, 0.2, 2), 1.0 + rng.uniform(-0.2, 0.2), *rng.uniform(-0.1, 0.1, 3)])
        desired = [q + rng.normal(0, 0.01, 6), rng.normal(0, 0.1, 6), rng.normal(0, 0.5, 6)]
        samples.append((q, rng.normal(0, 0.1, 6), rng.normal(0, 0.5, 6), desired,
                        rng.uniform(0, 600, robot.n_cables)))
    adaptation = modification(name, kind)
    reference = make_controller(name, robot, base, gains).estimate
    if kind == "dead-zone":
        probe = oracle.NumpyLaw(name, robot, gains, reference)
        sizes = [np.linalg.norm(_law_error(probe, q, qd, d)) for q, qd, _, d, _ in samples]
        adaptation = Adaptation(dead_zone=float(np.median(sizes)))
    gains = dataclasses.replace(gains, adaptation=adaptation)
    law = make_controller(name, robot, base, gains)
    numpy_law = oracle.NumpyLaw(name, robot, gains, law.estimate)
    zero = 0
    for q, qd, qdd, desired, tensions in samples:
        estimate = law.project(law.estimate + rng.normal(0, 0.05, size) * np.abs(law.estimate).clip(0.1))
        wanted = numpy_law.rate(q, qd, qdd, desired, estimate)
        np.testing.assert_allclose(law.estimate_rate(q, qd, qdd, desired, estimate), wanted,
                                   rtol=1e-9, atol=1e-9 * np.abs(wanted).max())
        unrealised = law.estimate_rate_unrealised(q, qd, qdd, desired, tensions, estimate)
        if gains.adaptation.saturation == "deficit":
            deficit = numpy_law.deficit(q, qd, desired, estimate, tensions)
            wanted = numpy_law.rate(q, qd, qdd, desired, estimate, deficit)
            np.testing.assert_allclose(unrealised, wanted, rtol=1e-9, atol=1e-9 * np.abs(wanted).max())
        else:
            assert not unrealised.any()
        zero += not wanted.any()
    assert zero == (20 if kind == "dead-zone" else 0)  # the zone holds half the samples


def _law_error(law: oracle.NumpyLaw, q, qd, desired) -> np.ndarray:
    """ε: Bᵀ P_L ξ (the paper's law) or s (Slotine-Li)."""
    error, rate = q - desired[0], qd - desired[1]
    if law.name == "adaptive":
        return law.bt_p @ np.concatenate([error, rate])
    return rate + law.gains.slotine_lambda * error


CAPS = {"default": 70.0, "suspended8": np.inf}  # N: the default robot's sag overshoots 70 N; not so
# far that the saturated loop amplifies the distributions' rounding (C against NumPy) past 1e-9


@pytest.mark.compiler
@pytest.mark.parametrize("period", [0, 2])  # at every RK stage, and sampled every 2 steps
@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("name", ADAPTIVE)
@pytest.mark.parametrize("robot_name", sorted(CAPS))
def test_the_c_loop_with_each_modification_agrees_with_the_oracle(cfg, robot_name, name, kind, period):
    """0.2 s of the paper's path from Table 2, by C and by NumPy; the default robot's
    tensions capped at 70 N so that commands are not realised and the saturation rule acts."""
    base = robot_file.load(robot_name).robot
    robot = CableRobot(base.platform_anchors, base.base_anchors, base.params, tension_min=base.tension_min,
                       tension_max=np.minimum(base.tension_max, CAPS[robot_name]),
                       tension_method=base.tension_method)
    adaptation = modification(name, kind)
    gains = with_adaptation(cfg, adaptation)
    dt = 1e-3
    law = make_controller(name, robot, cfg.estimate, gains, rate_hz=None if not period else 1 / (period * dt))
    result = simulate(robot, law, cfg.trajectory, duration=0.2)
    expected = oracle.run(oracle.NumpyLaw(name, robot, gains), robot, cfg.trajectory, result.q[0],
                          result.qd[0], result.estimate[0], 200, dt, period)
    assert "failure" not in expected
    for field in ("q", "qd", "tensions", "estimate"):
        actual, wanted = getattr(result, field), expected[field]
        assert np.abs(actual - wanted).max() <= 1e-9 * max(1.0, float(np.abs(wanted).max())), field
    assert np.array_equal(result.feasible, expected["feasible"])
    assert np.array_equal(result.clamped, expected["clamped"])
    if adaptation.saturation == "deficit" and robot_name == "default":  # not realised, adapted from
        assert (result.clamped | ~result.feasible).any() and result.stats["adaptation_paused_steps"] == 0


# ---------------------------------------------------------- closed forms, in a hover
HOVER = (0.0, 0.0, 1.0, 0.0, 0.0, 0.0)


def hover(cfg, name, adaptation, duration, rate_hz=None):
    """The default robot held at (0, 0, 1 m), level, from Table 2 (m̂ = 1 kg for 15 kg).
    At rest only the mass's column of the regressor is nonzero, the gravity's g e_z, and
    the errors' equations decouple: the z axis alone carries an error."""
    law = make_controller(name, cfg.robot, cfg.estimate, with_adaptation(cfg, adaptation), rate_hz=rate_hz)
    return law, simulate(cfg.robot, law, MinimumJerkMove(HOVER, HOVER, duration), duration=duration)


def paper_p(cfg) -> float:
    """(Bᵀ P_L)_zz: how the paper's law's ε_z weighs q̃_z."""
    g = cfg.gains
    a = np.block([[np.zeros((6, 6)), np.eye(6)], [-np.diag(g.kp), -np.diag(g.kd)]])
    return float(scipy.linalg.solve_continuous_lyapunov(a.T, -np.diag(g.lyapunov_q))[8, 2])


def hover_mass(cfg, name, leakage) -> float:
    """m̂ where a hover settles with the leakage ℓ(ε_z) pulling towards m₀. At rest the law's
    error equations give q̃_z = g (m̂ − m)/(m̂ K_P) (the paper's law, Φ_m = g/m̂) or
    s_z = g (m̂ − m)/K_D (Slotine-Li, W_m = g), and ρ̂̇_m = 0 is W_m ε_z + ℓ (m̂ − m₀) = 0."""
    g, gravity, m, m0 = cfg.gains, cfg.robot.gravity, cfg.robot.params[0], cfg.estimate[0]

    def balance(mass):
        if name == "adaptive":
            error = paper_p(cfg) * gravity * (mass - m) / (mass * g.kp[2])
            return gravity / mass * error + leakage(error) * (mass - m0)
        error = gravity * (mass - m) / g.slotine_kd[2]
        return gravity * error + leakage(error) * (mass - m0)

    return scipy.optimize.brentq(balance, m0 + 1e-9, m)


@pytest.mark.compiler
@pytest.mark.parametrize("name", ADAPTIVE)
def test_sigma_modification_settles_at_its_analytic_bias(cfg, name):
    """σ (ρ̂ − ρ₀) against W_m ε_z: m̂ settles between m₀ = 1 kg and m = 15 kg where they
    balance (hover_mass), and every inertia estimate, unforced at rest, back at ρ₀."""
    sigma = 0.2 if name == "adaptive" else 0.5
    law, result = hover(cfg, name, Adaptation(modification="sigma", sigma=sigma), 6.0)
    wanted = hover_mass(cfg, name, lambda error: sigma)
    assert 3.0 < wanted < 13.0  # a bias worth measuring
    assert result.estimate[-1, 0] == pytest.approx(wanted, rel=1e-6)
    np.testing.assert_allclose(result.estimate[-1, 1:], law.estimate[1:], atol=1e-9)
    without = hover(cfg, name, Adaptation(), 6.0)[1]
    assert without.estimate[-1, 0] == pytest.approx(cfg.robot.params[0], rel=1e-4)


@pytest.mark.compiler
@pytest.mark.parametrize("name", ADAPTIVE)
def test_e_modification_settles_at_its_analytic_bias(cfg, name):
    """ν |ε| (ρ̂ − ρ₀): with one error component W_m ε_z + ν |ε_z| (m̂ − m₀) = 0 has the root
    m̂ = m₀ + g/ν for Slotine-Li (W_m = g, whatever K_D) and m̂ (m̂ − m₀) = g/ν for the
    paper's law (W_m = g/m̂), where ε_z < 0 (m̂ = m, ε = 0, is the other root, beyond it)."""
    nu = 0.2 if name == "adaptive" else 1.0
    gravity, m0 = cfg.robot.gravity, cfg.estimate[0]
    wanted = ((m0 + math.sqrt(m0**2 + 4 * gravity / nu)) / 2 if name == "adaptive" else m0 + gravity / nu)
    assert wanted < cfg.robot.params[0]  # below m: the root that m̂ rising from m₀ meets first
    law, result = hover(cfg, name, Adaptation(modification="e", nu=nu), 8.0)
    assert result.estimate[-1, 0] == pytest.approx(wanted, rel=1e-5)
    np.testing.assert_allclose(result.estimate[-1, 1:], law.estimate[1:], atol=1e-6)


@pytest.mark.compiler
@pytest.mark.parametrize("name", ADAPTIVE)
def test_no_adaptation_while_the_error_is_inside_the_dead_zone(cfg, name):
    """Sampled at 1 kHz: ρ̂ moves over a period exactly when |ε| at its sample exceeds the
    zone (ε computed here from the record), and the hover ends with |ε| inside the zone and
    m̂ off m by no more than the zone allows at rest, |ε_z(m̂)| ≤ zone, but off it."""
    zone = 0.5 if name == "adaptive" else 0.05
    law, result = hover(cfg, name, Adaptation(dead_zone=zone), 4.0, rate_hz=1000.0)
    probe = oracle.NumpyLaw(name, cfg.robot, cfg.gains)
    sizes = np.array([np.linalg.norm(_law_error(probe, q, qd, (qdes, qddes, None)))
                      for q, qd, qdes, qddes in zip(result.q, result.qd, result.q_desired, result.qd_desired,
                                                    strict=True)])
    moved = np.any(np.diff(result.estimate, axis=0) != 0, axis=1)
    inside = sizes[:-1] <= zone
    assert inside.sum() > 1000 and (~inside).sum() > 10  # both sides of the zone were visited
    assert not moved[inside].any()
    assert moved[~inside].all()
    assert sizes[-1] <= zone
    g, gravity, m = cfg.gains, cfg.robot.gravity, cfg.robot.params[0]
    mass = result.estimate[-1, 0]
    at_rest = abs(paper_p(cfg) * gravity * (m - mass) / (mass * g.kp[2]) if name == "adaptive"
                  else gravity * (m - mass) / g.slotine_kd[2])
    assert at_rest <= zone * (1 + 1e-3)
    assert abs(mass - m) > 0.01  # the zone leaves a bias


# ------------------------------------------------------------ closed-loop runs that track
@pytest.mark.compiler
@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("name", ADAPTIVE)
@pytest.mark.parametrize("robot_name", ["default", "suspended8"])
def test_each_modification_tracks_the_papers_path(robot_name, name, kind):
    """The robot file's 10 s path from Table 2 at 1 kHz, each modification on: it ends
    within 5 mm of the path (the bias of a leakage is a few mm at most here)."""
    cfg = robot_file.load(robot_name)
    gains = with_adaptation(cfg, modification(name, kind))
    law = make_controller(name, cfg.robot, cfg.estimate, gains, rate_hz=1000.0)
    result = simulate(cfg.robot, law, cfg.trajectory)
    assert result.position_error[-1] < 5e-3
    assert np.degrees(result.orientation_error[-1]) < 1.0


def test_the_noise_zone_is_three_root_mean_squares_of_the_noise(cfg):
    """dead_zone_for_noise with the plant's rates: the root-mean-square |ε| of the noise
    alone, measured on 20,000 draws of it, times the factor."""
    rng = np.random.default_rng(5)
    noise = np.array([1e-3, 1e-3, 1e-3, 1e-3, 0.0, 2e-3])
    law = oracle.NumpyLaw("adaptive", cfg.robot, cfg.gains)
    draws = rng.normal(0, 1, (20000, 6)) * noise
    measured = math.sqrt(np.mean(np.sum((draws @ law.bt_p[:, :6].T) ** 2, axis=1)))
    zone = dead_zone_for_noise("adaptive", cfg.gains, noise, observer=None)
    assert zone / 3 == pytest.approx(measured, rel=0.02)


@pytest.mark.parametrize("name", ADAPTIVE)
def test_the_tracking_leakages_cost_the_hover_what_their_comment_says(cfg, name):
    m = cfg.robot.params[0]
    assert 0.1 < m - hover_mass(cfg, name, lambda error: LEAKAGES[name]["sigma"]) < 0.3
    nu, m0, gravity = LEAKAGES[name]["nu"], cfg.estimate[0], cfg.robot.gravity
    bias_root = (m0 + math.sqrt(m0**2 + 4 * gravity / nu)) / 2 if name == "adaptive" else m0 + gravity / nu
    assert bias_root > m  # e-modification's biased root lies beyond m: m̂ reaches m first


@pytest.mark.compiler
@pytest.mark.parametrize("saturation", ["freeze", "deficit"])
@pytest.mark.parametrize("name", ADAPTIVE)
def test_a_users_loop_updates_after_an_unrealised_command_as_the_oracle(cfg, rng, name, saturation):
    """Controller.update(..., unrealised=u): ρ̂ unchanged ("freeze"), or Π(ρ̂ + dt ρ̂̇) with
    the oracle's ρ̂̇ on the error with the wrench deficit's removed ("deficit")."""
    gains = with_adaptation(cfg, Adaptation(saturation=saturation))
    law = make_controller(name, cfg.robot, cfg.estimate, gains)
    numpy_law = oracle.NumpyLaw(name, cfg.robot, gains, law.estimate)
    q = np.array([0.1, -0.05, 1.05, 0.02, -0.03, 0.01])
    qd, qdd = rng.normal(0, 0.1, 6), rng.normal(0, 0.5, 6)
    desired = [q + rng.normal(0, 0.01, 6), rng.normal(0, 0.1, 6), rng.normal(0, 0.5, 6)]
    tensions = np.array([-20.0, 50.0, 80.0, 10.0, 3000.0, 40.0])  # pushes and beyond the winch
    before = law.estimate.copy()
    law.update(q, qd, qdd, desired, 2e-3, unrealised=tensions)
    if saturation == "freeze":
        assert np.array_equal(law.estimate, before)
        return
    rate = numpy_law.rate(q, qd, qdd, desired, before, numpy_law.deficit(q, qd, desired, before, tensions))
    assert np.abs(rate).max() > 0
    np.testing.assert_allclose(law.estimate, numpy_law.project(before + 2e-3 * rate), rtol=1e-9, atol=1e-12)
