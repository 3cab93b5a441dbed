"""The cable-space PID on winches that wind length (docs/cables.md): the C loop against the
NumPy oracle (tests/oracle.py), a mass on one vertical elastic cable against the closed
form of its linearised loop (poles and response by the matrix exponential) and against
the exact steady state of a P law under a constant load, the integral removing that
offset, closed-loop tracking on the built-in robots with Dyneema-like and steel-like
cables, and what the gains, the robot file and the simulator refuse."""

import dataclasses
import math
from importlib import resources

import numpy as np
import pytest
import scipy.linalg

from cablesim.control.gains import PidGains
from cablesim.control.laws import make_controller
from cablesim.io import robot_file
from cablesim.model.cables import make_model
from cablesim.model.trajectories import MinimumJerkMove
from cablesim.sim.plant import Actuators, Plant
from cablesim.sim.simulator import simulate
from tests import oracle
from tests.sim.test_winches import vertical_robot

TOLERANCE = 1e-9


@pytest.fixture(scope="module")
def cfg():
    return robot_file.load()


def with_pid(gains, **fields):
    return dataclasses.replace(gains, pid=PidGains(**fields))


@pytest.mark.compiler
@pytest.mark.parametrize(("compensation", "limit"), [("elastic", 0.01), ("none", 0.01), ("elastic", 2e-6)])
def test_the_c_pid_agrees_with_the_numpy_oracle(cfg, compensation, limit):
    robot = cfg.robot.replace(cable_models=make_model("elastic", axial_stiffness=1e5, damping=30.0))
    plant = Plant(robot, actuators=Actuators(control="length", compensation=compensation))
    gains = with_pid(cfg.gains, kp=0.5, ki=5.0, kd=0.002, integral_limit=limit)
    law = make_controller("pid", robot, cfg.estimate, gains)  # the paper's wrong estimate: errors to correct
    result = simulate(plant, law, cfg.trajectory, duration=0.2, dt=1e-3)
    a = plant.actuators
    winches = oracle.Winches([1e5] * 6, [30.0] * 6, [1e5] * 6 if compensation == "elastic" else None,
                             a.drum_radius, a.drum_inertia, a.drum_friction, a.position_bandwidth_hz,
                             a.torque_max)
    expected = oracle.run_winches(oracle.NumpyLaw("pid", robot, gains), robot, winches, cfg.trajectory,
                                  result.q[0], result.qd[0], result.estimate[0], len(result.times) - 1, 1e-3)
    assert "failure" not in expected
    for field in ("q", "qd", "tensions", "applied"):
        actual, wanted = getattr(result, field), expected[field]
        scale = max(1.0, float(np.abs(wanted).max()))
        assert np.abs(actual - wanted).max() <= TOLERANCE * scale, field  # measured: 6e-13 at most
    assert np.all(result.estimate == result.estimate[0])  # the PID does not adapt
    # the feed-forward is the desired motion's: the same tensions whatever the measured state
    q_d, qd_d, qdd_d = cfg.trajectory.evaluate(0.1)
    k = 100
    assert np.allclose(result.tensions[k], law.command(result.q[k] + 0.01, result.qd[k], (q_d, qd_d, qdd_d))
                       .tensions, rtol=0, atol=1e-9)
    held = np.abs(expected["integral"]) >= limit
    assert held.any() == (limit < 1e-3)  # the small limit does hold some integral (anti-windup at work)


@pytest.mark.compiler
@pytest.mark.parametrize("limit", [0.01, 2e-6])
def test_the_sampled_c_pid_agrees_with_the_numpy_oracle(cfg, limit):
    robot = cfg.robot.replace(cable_models=make_model("elastic", axial_stiffness=1e5, damping=30.0))
    plant = Plant(robot, actuators=Actuators(control="length"))
    gains = with_pid(cfg.gains, kp=0.5, ki=5.0, kd=0.002, integral_limit=limit)
    law = make_controller("pid", robot, cfg.estimate, gains, rate_hz=200.0)  # every 5 steps
    result = simulate(plant, law, cfg.trajectory, duration=0.2, dt=1e-3)
    a = plant.actuators
    winches = oracle.Winches([1e5] * 6, [30.0] * 6, [1e5] * 6, a.drum_radius, a.drum_inertia, a.drum_friction,
                             a.position_bandwidth_hz, a.torque_max)
    expected = oracle.run_winches(oracle.NumpyLaw("pid", robot, gains), robot, winches, cfg.trajectory,
                                  result.q[0], result.qd[0], result.estimate[0], len(result.times) - 1, 1e-3,
                                  control_period=5)
    assert "failure" not in expected
    for field in ("q", "qd", "tensions", "applied"):
        actual, wanted = getattr(result, field), expected[field]
        scale = max(1.0, float(np.abs(wanted).max()))
        assert np.abs(actual - wanted).max() <= TOLERANCE * scale, field  # measured: 3e-13 at most
    sample = 5 * (np.arange(len(result.times)) // 5)
    assert np.array_equal(result.tensions, result.tensions[sample])  # held over each period
    held = np.abs(expected["integral"]) >= limit
    assert held.any() == (limit < 1e-3)  # anti-windup holds some integral at the small limit


@pytest.mark.compiler
def test_the_sampled_pid_approaches_the_pid_at_every_stage_as_its_period_shrinks(cfg):
    """A zero-order hold is first order in its period T: halving T halves the difference."""
    robot = cfg.robot.replace(cable_models=make_model("elastic", axial_stiffness=1e5, damping=30.0))
    plant = Plant(robot, actuators=Actuators(control="length"))
    gains = with_pid(cfg.gains, kp=0.5, ki=5.0, kd=0.002)

    def run(rate_hz):
        law = make_controller("pid", robot, cfg.estimate, gains, rate_hz=rate_hz)
        return simulate(plant, law, cfg.trajectory, duration=0.5, dt=2.5e-4).q

    every_stage = run(None)
    differences = [np.abs(run(rate) - every_stage).max() for rate in (500.0, 1000.0, 2000.0)]
    assert differences[0] > 1e-7  # the hold is seen
    for coarse, fine in zip(differences, differences[1:], strict=False):
        assert 1.6 < coarse / fine < 3.0  # measured: 2.4, 2.2 (0.15, 0.063, 0.029 mm)


def single_cable_loop(mass, ea, damping, wound, tension, drum_mass, omega, friction, kp, ki, kd):
    """A (5, 5) of the mass on one vertical cable under the PID, linearised about an
    equilibrium of tension t and wound length L0, state [δz, δż, δL0, δL̇0, δ∫e] (z up, the
    cable above: l = b − z, so e = l_d − l = δz and ė = δż):
      m δz̈ = δt,  δt = −(EA/L0) δz − ((EA + t)/L0) δL0 − (c/L0)(δż + δL̇0);
      m_d δL̈0 = δt + m_d ω² (δL0_c − δL0) + 2 m_d ω (δL̇0_c − δL̇0) − (b/r²) δL̇0,
      δL0_c = k_P δz + k_D δż + k_I δ∫e,  δL̇0_c = k_P δż + k_I δz,  d/dt δ∫e = δz."""
    tension_row = np.array([-ea / wound, -damping / wound, -(ea + tension) / wound, -damping / wound, 0.0])
    target = np.array([kp, kd, 0.0, 0.0, ki])
    target_rate = np.array([ki, kp, 0.0, 0.0, 0.0])
    unit = np.eye(5)
    a = np.zeros((5, 5))
    a[0, 1] = a[2, 3] = a[4, 0] = 1.0
    a[1] = tension_row / mass
    a[3] = (tension_row + drum_mass * omega**2 * (target - unit[2])
            + 2 * drum_mass * omega * (target_rate - unit[3]) - friction * unit[3]) / drum_mass
    return a


def hanging_mass(cfg, ea, pid, duration):
    """One vertical elastic cable with a 15 kg mass, estimated 2 % light (a constant load of
    0.02 m g the feed-forward misses), held at its start by the PID: the run and its numbers."""
    robot, q0 = vertical_robot(cfg, ea)
    robot = robot.replace(cable_models=[make_model("elastic", axial_stiffness=ea, damping=30.0)]
                          + list(robot.cable_models[1:]))
    upper = (1e3, 0.0, 0.0, 0.0, 0.0, 0.0)  # the five soft cables pull nothing
    plant = Plant(robot, actuators=Actuators(control="length", min=0.0, max=upper))
    estimate = robot.params.copy()
    estimate[0] *= 0.98
    law = make_controller("pid", robot, estimate, dataclasses.replace(cfg.gains, pid=pid))
    result = simulate(plant, law, MinimumJerkMove(tuple(q0), tuple(q0), duration), dt=5e-4)
    return robot, plant, estimate, q0, result


def equilibrium_length(ea, tension, wanted, feedforward, drum_stiffness, kp):
    """The cable's length l* at rest under the P law (k_I = 0), exactly: the drum's loop
    holds L0 = L0_c + (t − u)/(m_d ω²) (its feed-forward u misses t − u), the cable
    L0 = l* EA/(EA + t), the law L0_c = l_d EA/(EA + u) + k_P (l_d − l*)."""
    ratio = ea / (ea + feedforward)
    return ((ratio + kp) * wanted + (tension - feedforward) / drum_stiffness) / (ea / (ea + tension) + kp)


@pytest.mark.compiler
def test_a_mass_on_one_cable_follows_the_closed_form_of_its_linearised_loop(cfg):
    ea, kp, ki, kd = 1e5, 0.5, 5.0, 0.002
    robot, plant, estimate, q0, result = hanging_mass(cfg, ea, PidGains(kp=kp, ki=ki, kd=kd), 2.0)
    a = plant.actuators
    mass, g = robot.params[0], robot.gravity
    u = estimate[0] * g
    assert abs(result.tensions[0, 0] - u) < 1e-9 * u  # the feed-forward: the estimated weight on cable 0
    wanted = robot.cable_lengths(q0)[0]
    drum_mass, omega = a.drum_inertia / a.drum_radius**2, 2 * math.pi * a.position_bandwidth_hz
    tension = mass * g  # at rest on the desired pose: the integral has taken up the load
    wound = wanted * ea / (ea + tension)
    target = wound - (tension - u) / (drum_mass * omega**2)
    integral = (target - wanted * ea / (ea + u)) / ki
    loop = single_cable_loop(mass, ea, 30.0, wound, tension, drum_mass, omega,
                             a.drum_friction / a.drum_radius**2, kp, ki, kd)
    assert np.linalg.eigvals(loop).real.max() < -1.0  # stable: every pole left of −1/s
    start = np.array([0.0, 0.0, wanted * ea / (ea + u) - wound, 0.0, -integral])  # drums at rest, ∫e = 0
    expected = np.array([(scipy.linalg.expm(loop * t) @ start)[0] for t in result.times])
    actual = result.q[:, 2] - q0[2]
    peak = np.abs(expected).max()
    assert peak > 1e-5  # the load moves the mass by tens of µm before the integral takes it up
    assert np.abs(actual - expected).max() < 2e-4 * peak  # measured: 1.6e-5 (a model without k_D: 6e-2)
    assert np.abs(result.q[:, [0, 1, 3, 4, 5]] - q0[[0, 1, 3, 4, 5]]).max() < 1e-9


@pytest.mark.compiler
def test_the_integral_removes_a_constant_loads_offset_that_p_alone_leaves(cfg):
    ea, kp = 1e5, 0.5
    robot, plant, estimate, q0, proportional = hanging_mass(cfg, ea, PidGains(kp=kp, ki=0.0), 4.0)
    *_, integral = hanging_mass(cfg, ea, PidGains(kp=kp, ki=5.0), 4.0)
    a = plant.actuators
    mass, g = robot.params[0], robot.gravity
    wanted = robot.cable_lengths(q0)[0]
    drum_stiffness = a.drum_inertia / a.drum_radius**2 * (2 * math.pi * a.position_bandwidth_hz)**2
    length = equilibrium_length(ea, mass * g, wanted, estimate[0] * g, drum_stiffness, kp)
    offset = wanted - length  # z* − z_d: the mass sags by the load's share of the stiffened cable
    assert offset < -1e-5
    final = proportional.q[-1, 2] - q0[2]
    assert abs(final - offset) < 1e-8 * abs(offset)  # measured: 2.7e-11 of it
    assert abs(integral.q[-1, 2] - q0[2]) < 1e-4 * abs(offset)  # measured: 1.7e-6 of it
    # the P gain stiffens the cable by (1 + k_P): without it the offset is (1 + k_P) times larger
    bare = wanted - equilibrium_length(ea, mass * g, wanted, estimate[0] * g, drum_stiffness, 0.0)
    assert abs(bare / offset - (1 + kp)) < 1e-3 * (1 + kp)  # measured: 1.5007


@pytest.mark.compiler
@pytest.mark.parametrize("ea", [1e5, 1e6], ids=["Dyneema-like", "steel-like"])
@pytest.mark.parametrize("name", ["default", "suspended8", "cogiro"])
def test_the_pid_tracks_each_robots_trajectory_on_elastic_cables(name, ea):
    cfg = robot_file.load(name)
    gains = cfg.gains
    if (name, ea) == ("cogiro", 1e5):  # the default k_I does not hold it there (docs/cables.md): P alone
        gains = with_pid(gains, ki=0.0)
    robot = cfg.robot.replace(cable_models=make_model("elastic", axial_stiffness=ea, damping=50.0))
    plant = Plant(robot, actuators=Actuators(control="length"))
    result = simulate(plant, make_controller("pid", robot, robot.params, gains), cfg.trajectory, dt=1e-3)
    assert not result.stopped
    # measured: 0.0055, 0.0049, 0.0048, 0.0047, 0.037 (P alone), 0.0024 mm RMS
    assert result.stats["rms_position_error_m"] < 5e-5
    assert result.stats["max_position_error_m"] < 5e-4  # measured: 0.2 mm at most (CoGiRo, P alone)
    assert result.applied.min() > 0  # no cable went slack


def test_pid_gains_are_refused_by_name_value_and_limit():
    with pytest.raises(ValueError, match=r"pid.kp must be in \[0, 100\], got -1"):
        PidGains(kp=-1.0)
    with pytest.raises(ValueError, match=r"pid.integral_limit must be in \(0, 1000\] m·s, got 0"):
        PidGains(integral_limit=0.0)
    with pytest.raises(ValueError, match=r"pid.ki\[2\] must be in \[0, 10000\] 1/s, got 20000 1/s"):
        PidGains(ki=(1.0, 1.0, 2e4))
    with pytest.raises(ValueError, match="pid.kd has 2 values, but the robot has 6 cables"):
        PidGains(kd=(0.0, 0.1)).per_cable(6)
    assert [v.tolist() for v in PidGains(kp=(1, 2)).per_cable(2)] == [[1, 2], [5, 5], [0, 0], [0.01, 0.01]]


@pytest.mark.compiler
def test_the_pid_needs_winches_that_wind_length(cfg):
    law = make_controller("pid", cfg.robot, cfg.robot.params, cfg.gains)
    with pytest.raises(ValueError, match='the pid law commands wound lengths: .* got control = "tension"'):
        simulate(cfg.robot, law, cfg.trajectory, duration=0.01)


@pytest.mark.compiler
def test_wound_lengths_give_the_pid_command_of_a_users_loop(cfg):
    robot = cfg.robot.replace(cable_models=make_model("elastic", axial_stiffness=1e5))
    gains = with_pid(cfg.gains, kp=0.5, ki=5.0, kd=0.01, integral_limit=1e-3)
    law = make_controller("pid", robot, robot.params, gains)
    desired = cfg.trajectory.evaluate(1.0)
    q, qd = desired[0] + 0.002, desired[1] - 0.01
    u = law.command(q, qd, desired).tensions
    integral = np.linspace(-2e-3, 2e-3, 6)
    target, rate, integral_rate = law.wound_lengths(q, qd, desired, integral, u, np.full(6, 1e5))
    expected = oracle.Winches([1e5] * 6, [0.0] * 6, [1e5] * 6, 0.05, 0.01, 0.0, 20.0, 100.0).pid_targets(
        oracle.NumpyLaw("pid", robot, gains), q, qd, desired, integral, u)
    for actual, wanted in zip((target, rate, integral_rate), expected, strict=True):
        assert np.abs(actual - wanted).max() < 1e-12
    # each commanded length moves with its cable's error by k_P (finite differences of e; at
    # rest, so that the D term does not move with the pose)
    step, rest = 1e-7, np.zeros(6)
    moved, *_ = law.wound_lengths(q, rest, desired, np.zeros(6), u, np.full(6, 1e5))
    nudged, *_ = law.wound_lengths(q + [0, 0, step, 0, 0, 0], rest, desired, np.zeros(6), u, np.full(6, 1e5))
    error_change = -(robot.cable_lengths(q + [0, 0, step, 0, 0, 0]) - robot.cable_lengths(q))
    assert np.allclose(nudged - moved, 0.5 * error_change, rtol=1e-5, atol=1e-15)


def test_the_robot_file_reads_and_writes_pid_gains():
    base = resources.files("cablesim.robots").joinpath("default.toml").read_text()
    text = base.replace("[actuators]", "[control.pid]\nkp = 0.8\nki = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]\n"
                        "integral_limit = 0.002\n\n[actuators]", 1)
    loaded = robot_file.loads(text)
    assert loaded.gains.pid == PidGains(kp=0.8, ki=(1.0, 2.0, 3.0, 4.0, 5.0, 6.0), integral_limit=0.002)
    assert robot_file.loads(robot_file.dump(loaded)).gains.pid == loaded.gains.pid
    assert robot_file.load().gains.pid == PidGains()
    with pytest.raises(robot_file.RobotFileError, match=r"control.pid.kp must be in \[0, 100\], got 300"):
        robot_file.loads(text.replace("kp = 0.8", "kp = 300.0"))
    with pytest.raises(robot_file.RobotFileError, match="control.pid.ki has 7 values, but the robot has 6"):
        robot_file.loads(text.replace("6.0]", "6.0, 7.0]"))
    with pytest.raises(robot_file.RobotFileError, match="gain"):
        robot_file.loads(text.replace("kp = 0.8", "gain = 0.8"))
