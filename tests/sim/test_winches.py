"""Winches that wind length on elastic cables (docs/cables.md): the C loop against the NumPy
oracle (tests/oracle.py), energy on undamped cables with frozen drums, a mass on one
vertical cable against its analytic frequency, very stiff cables against today's rigid
run, and what the robot file and the simulator refuse."""

import dataclasses
import math
from importlib import resources

import numpy as np
import pytest

from cablesim.control.laws import make_controller
from cablesim.io import robot_file
from cablesim.model.cables import make_model
from cablesim.model.kinematics import forward_kinematics
from cablesim.model.trajectories import MinimumJerkMove
from cablesim.sim.plant import Actuators, Plant, Sensors
from cablesim.sim.simulator import check_winch_step_size, simulate
from tests import oracle

LAWS = ("inverse-dynamics", "adaptive", "slotine-li")
TOLERANCE = 1e-9
FROZEN = {"drum_inertia": 1e12, "drum_friction": 0.0, "torque_max": 1e-300}  # the drums cannot turn


@pytest.fixture(scope="module")
def cfg():
    return robot_file.load()


def elastic(robot, ea=1e5, damping=0.0):
    return robot.replace(cable_models=make_model("elastic", axial_stiffness=ea, damping=damping or None))


def length_plant(robot, **fields):
    return Plant(robot, actuators=Actuators(control="length", **fields))


@pytest.mark.compiler
@pytest.mark.parametrize("compensation", ["elastic", "none"])
@pytest.mark.parametrize("name", LAWS)
def test_the_c_loop_on_length_winches_agrees_with_the_numpy_oracle(cfg, name, compensation):
    robot = elastic(cfg.robot, 1e5, 30.0)
    plant = length_plant(robot, compensation=compensation)
    law = make_controller(name, robot, cfg.estimate, cfg.gains)
    result = simulate(plant, law, cfg.trajectory, duration=0.2, dt=1e-3)
    a = plant.actuators
    winches = oracle.Winches([1e5] * 6, [30.0] * 6, [1e5] * 6 if compensation == "elastic" else None,
                             a.drum_radius, a.drum_inertia, a.drum_friction, a.position_bandwidth_hz,
                             a.torque_max)
    expected = oracle.run_winches(oracle.NumpyLaw(name, robot, cfg.gains), robot, winches, cfg.trajectory,
                                  result.q[0], result.qd[0], result.estimate[0], len(result.times) - 1, 1e-3)
    assert "failure" not in expected
    for field in ("q", "qd", "tensions", "applied", "estimate", "wound", "wound_rate"):
        actual, wanted = getattr(result, field), expected[field]
        scale = max(1.0, float(np.abs(wanted).max()))
        assert np.abs(actual - wanted).max() <= TOLERANCE * scale, field
    # the cables stretch: what they pull with is not what the law asked for
    assert np.abs(result.applied - result.tensions).max() > 1e-3
    # the drums' recorded rate is that of their recorded length (central differences, O(dt²))
    difference = (result.wound[2:] - result.wound[:-2]) / 2e-3
    scale = np.abs(result.wound_rate).max()
    assert np.abs(difference - result.wound_rate[1:-1]).max() < 1e-2 * scale  # measured: 1e-3 at most
    assert set(result.arrays()) >= {"wound", "wound_rate"}


def test_the_oracle_starts_the_drums_at_the_first_commands_tensions(cfg):
    robot = elastic(cfg.robot, 2e5)
    law = oracle.NumpyLaw("inverse-dynamics", robot, cfg.gains)
    winches = oracle.Winches([2e5] * 6, [0.0] * 6, [2e5] * 6, 0.05, 0.01, 0.0, 20.0, 100.0)
    q0, qd0, _ = cfg.trajectory.evaluate(0.0)
    out = oracle.run_winches(law, robot, winches, cfg.trajectory, q0, qd0, cfg.robot.params, 0, 1e-3)
    # independent of the wound-length formula: the elastic law at the wound lengths gives the tensions
    lengths = robot.cable_lengths(q0)
    assert np.allclose(2e5 * (lengths - out["wound"][0]) / out["wound"][0], out["tensions"][0], rtol=1e-12)


def energy(robot, ea, q, qd, wound):
    """Platform (kinetic + gravity) and spring energy, the drums frozen."""
    mass = robot.params[0]
    stretch = np.maximum(robot.cable_lengths(q) - wound, 0.0)
    return (0.5 * qd @ robot.mass_matrix(q) @ qd + mass * robot.gravity * q[2]
            + np.sum(0.5 * ea * stretch**2 / wound))


@pytest.mark.compiler
def test_energy_is_conserved_on_undamped_cables_with_frozen_winches(cfg):
    robot = elastic(cfg.robot, 1e5)
    plant = length_plant(robot, **FROZEN)
    law = make_controller("inverse-dynamics", robot, cfg.robot.params, cfg.gains)
    q0, _, _ = cfg.trajectory.evaluate(0.0)
    qd0 = np.array([0.01, -0.006, 0.008, 0.02, -0.01, 0.016])  # set it vibrating
    errors = []
    for dt in (1e-3, 5e-4):
        result = simulate(plant, law, cfg.trajectory, duration=1.0, dt=dt, initial_state=(q0, qd0))
        # the drums' lengths: those the first command's tensions give at q0 (frozen since)
        wound = robot.cable_lengths(q0) * 1e5 / (1e5 + np.clip(result.tensions[0], robot.tension_min,
                                                               robot.tension_max))
        values = np.array([energy(robot, 1e5, q, qd, wound)
                           for q, qd in zip(result.q, result.qd, strict=True)])
        assert np.all(result.applied > 0)  # stretched throughout: the potential is smooth
        kinetic = 0.5 * qd0 @ robot.mass_matrix(q0) @ qd0
        errors.append(np.abs(values - values[0]).max() / kinetic)
    assert errors[0] < 2e-5  # of the initial kinetic energy, over 1 s of vibration at 10-20 Hz
    assert errors[0] / errors[1] > 16 * 0.7  # fourth order: halving dt divides the drift by about 2⁴


def vertical_robot(cfg, ea):
    """The default robot with cable 0 straight up from the centre of mass at the path's start
    and the other five so soft (EA = 1e-6 N) that they pull nothing."""
    q0, _, _ = cfg.trajectory.evaluate(0.0)
    a, b = cfg.robot.platform_anchors.copy(), cfg.robot.base_anchors.copy()
    a[0], b[0] = 0.0, [q0[0], q0[1], 3.0]
    models = [make_model("elastic", axial_stiffness=ea)] + [make_model("elastic", axial_stiffness=1e-6)] * 5
    return cfg.robot.replace(platform_anchors=a, base_anchors=b, cable_models=models), q0


@pytest.mark.compiler
def test_a_mass_on_one_vertical_cable_rings_at_its_analytic_frequency(cfg):
    ea, pull = 1e5, 200.0  # the cable starts pulling 200 N on a 15 kg mass: it oscillates about m g
    robot, q0 = vertical_robot(cfg, ea)
    lower, upper = np.zeros(6), np.zeros(6)
    lower[0] = upper[0] = pull  # the first command clipped to 200 N on cable 0, 0 on the others
    plant = Plant(robot, actuators=Actuators(control="length", min=tuple(lower), max=tuple(upper), **FROZEN))
    hold = MinimumJerkMove(tuple(q0), tuple(q0), 2.0)
    law = make_controller("inverse-dynamics", robot, robot.params, cfg.gains)
    result = simulate(plant, law, hold, dt=2e-4)
    wound = (3.0 - q0[2]) * ea / (ea + pull)
    expected = math.sqrt(ea / (wound * robot.params[0])) / (2 * math.pi)
    z = result.q[:, 2] - 0.5 * (result.q[:, 2].max() + result.q[:, 2].min())
    up = np.flatnonzero((z[:-1] < 0) & (z[1:] >= 0))
    crossings = result.times[up] - z[up] * (result.times[up + 1] - result.times[up]) / (z[up + 1] - z[up])
    measured = (len(crossings) - 1) / (crossings[-1] - crossings[0])
    assert len(crossings) > 10
    assert abs(measured / expected - 1) < 1e-8  # measured: 1.7e-10
    assert np.abs(result.q[:, [0, 1, 3, 4, 5]] - q0[[0, 1, 3, 4, 5]]).max() < 1e-9  # purely vertical


@pytest.mark.compiler
@pytest.mark.slow
@pytest.mark.parametrize("name", LAWS)
def test_very_stiff_cables_on_a_stiff_light_winch_approach_the_rigid_tension_source(cfg, name):
    """A length winch differs from a tension source by the cable's stretch (∝ 1/EA) and by the
    drum: its loop has no acceleration feed-forward, so the cable also pulls the drum's
    inertia J/r² L̈0. Both vanish together: EA ten times stiffer and J ten times lighter
    bring the run about ten times nearer today's rigid one (measured: ×8.6 … ×8.9), within
    0.2 mm and 0.1 mrad of it at EA = 1e8 N, J = 1e-4 kg·m² on a 200 Hz loop."""
    estimate = cfg.robot.params if name == "inverse-dynamics" else cfg.estimate  # one that tracks
    rigid = simulate(cfg.robot, make_controller(name, cfg.robot, estimate, cfg.gains), cfg.trajectory,
                     duration=0.5, dt=5e-5)
    assert rigid.wound is None and "wound" not in rigid.arrays()  # a tension source has no drum
    deviations = []
    for ea, inertia in ((1e7, 1e-3), (1e8, 1e-4)):
        robot = elastic(cfg.robot, ea)
        plant = length_plant(robot, drum_inertia=inertia, drum_friction=0.0, position_bandwidth_hz=200.0,
                             torque_max=1e3)
        run = simulate(plant, make_controller(name, robot, estimate, cfg.gains), cfg.trajectory,
                       duration=0.5, dt=5e-5)
        deviation = np.abs(run.q - rigid.q).max(axis=0)
        deviations.append((deviation[:3].max(), deviation[3:].max()))
    (position_soft, angle_soft), (position, angle) = deviations
    assert position < 2e-4 and angle < 1e-4
    assert position_soft / position > 5 and angle_soft / angle > 5


def test_a_length_winch_needs_elastic_or_catenary_cables(cfg):
    with pytest.raises(ValueError, match=r'cable 0 is rigid: give it model = "elastic"'):
        length_plant(cfg.robot)
    models = [make_model("elastic", axial_stiffness=1e5)] * 5 + [
        make_model("catenary", axial_stiffness=1e5, weight_per_metre=0.6)]
    length_plant(cfg.robot.replace(cable_models=models))  # catenaries: tests/sim/test_catenary_winches.py


def test_drum_fields_belong_to_length_control():
    with pytest.raises(ValueError, match=r"actuators.drum_radius belongs to control = \"length\""):
        Actuators(drum_radius=0.05)
    with pytest.raises(ValueError, match="actuators.time_constant_s and rate_limit belong"):
        Actuators(control="length", time_constant_s=0.01)
    with pytest.raises(ValueError, match="actuators.position_bandwidth_hz must be > 0"):
        Actuators(control="length", position_bandwidth_hz=0.0)
    with pytest.raises(ValueError, match="actuators.control must be one of tension, length"):
        Actuators(control="position")


@pytest.mark.compiler
def test_a_step_too_long_for_the_cable_modes_is_refused_with_the_largest_dt(cfg):
    robot = elastic(cfg.robot, 1e8)  # the drum on its cable near 600 Hz
    plant = length_plant(robot)
    q0, _, _ = cfg.trajectory.evaluate(0.0)
    with pytest.raises(ValueError, match=r"dt = 0.001 s is too long for RK4 on .* needs dt ≤ ([0-9.e-]+) s"
                       ) as error:
        check_winch_step_size(plant, q0, 1e-3)
    largest = float(error.value.args[0].split("needs dt ≤ ")[1].split(" s")[0])
    check_winch_step_size(plant, q0, 0.99 * largest)
    law = make_controller("slotine-li", robot, cfg.estimate, cfg.gains)
    with pytest.raises(ValueError, match="too long for RK4"):
        simulate(plant, law, cfg.trajectory, duration=0.1, dt=1e-3)


def test_the_robot_file_reads_length_winches(cfg):
    base = resources.files("cablesim.robots").joinpath("default.toml").read_text()
    text = base.replace("[all_cables]\n", '[all_cables]\nmodel = "elastic"\naxial_stiffness = 1e5\n').replace(
        "[actuators]", '[actuators]\ncontrol = "length"\ncompensation = "none"\ndrum_radius = 0.1\n'
                       "position_bandwidth_hz = 15.0\n#", 1)
    loaded = robot_file.loads(text)
    a = loaded.plant.actuators
    assert (a.control, a.compensation, a.drum_radius) == ("length", "none", 0.1)
    assert a.position_bandwidth_hz == 15.0
    assert a.drum_inertia == 0.01 and a.torque_max == 100.0  # the defaults of a length winch
    with pytest.raises(robot_file.RobotFileError, match="cable 0 is rigid"):
        robot_file.loads(base.replace("[actuators]", '[actuators]\ncontrol = "length"\n#', 1))
    with pytest.raises(robot_file.RobotFileError, match="actuators.compensation"):
        robot_file.loads(text.replace('compensation = "none"', 'compensation = "stretch"'))
    assert dataclasses.replace(a) == a


def length_file():
    base = resources.files("cablesim.robots").joinpath("default.toml").read_text()
    return base.replace("[all_cables]\n", '[all_cables]\nmodel = "elastic"\naxial_stiffness = 1e5\n').replace(
        "[actuators]", '[actuators]\ncontrol = "length"\ntorque_max = 80.0\n#', 1)


def test_length_winches_survive_the_robot_files_round_trip():
    loaded = robot_file.loads(length_file())
    again = robot_file.loads(robot_file.dump(loaded))
    assert again.plant.actuators == loaded.plant.actuators
    assert again.plant.actuators.torque_max == 80.0 and again.plant.actuators.compensation == "elastic"
    tension = robot_file.loads(robot_file.dump(robot_file.load()))
    assert tension.plant.actuators.control == "tension" and tension.plant.actuators.drum_radius is None


DRUMS = {"drum_radius": (0.04, 0.05, 0.06, 0.05, 0.045, 0.055),
         "drum_inertia": (0.008, 0.01, 0.012, 0.01, 0.009, 0.011),
         "drum_friction": (0.0, 0.01, 0.02, 0.01, 0.005, 0.015),
         "position_bandwidth_hz": (15.0, 20.0, 25.0, 18.0, 22.0, 20.0),
         "torque_max": (80.0, 100.0, 120.0, 100.0, 90.0, 110.0)}


@pytest.mark.compiler
def test_each_drum_its_own_agrees_with_the_numpy_oracle(cfg):
    robot = elastic(cfg.robot, 1e5, 30.0)
    plant = length_plant(robot, **DRUMS)
    law = make_controller("inverse-dynamics", robot, cfg.estimate, cfg.gains)
    result = simulate(plant, law, cfg.trajectory, duration=0.2, dt=1e-3)
    winches = oracle.Winches([1e5] * 6, [30.0] * 6, [1e5] * 6, *(np.array(DRUMS[key]) for key in DRUMS))
    expected = oracle.run_winches(oracle.NumpyLaw("inverse-dynamics", robot, cfg.gains), robot, winches,
                                  cfg.trajectory, result.q[0], result.qd[0], result.estimate[0],
                                  len(result.times) - 1, 1e-3)
    assert "failure" not in expected
    for field in ("q", "qd", "tensions", "applied"):
        actual, wanted = getattr(result, field), expected[field]
        scale = max(1.0, float(np.abs(wanted).max()))
        assert np.abs(actual - wanted).max() <= TOLERANCE * scale, field  # measured: 2e-12
    # not one drum repeated: the same run with every drum the first differs
    first = length_plant(robot, **{key: value[0] for key, value in DRUMS.items()})
    alike = simulate(first, law, cfg.trajectory, duration=0.2, dt=1e-3)
    assert np.abs(alike.applied - result.applied).max() > 1e-3


@pytest.mark.compiler
@pytest.mark.parametrize("compensation", ["elastic", "none"])
def test_the_drums_encoders_measure_the_wound_length(cfg, compensation):
    """On winches that wind length the encoders are the drums': each reads its L0, turned
    into a cable length by the controller's elastic model with the tension it last commanded,
    l̂ = L0 (EA_c + u)/EA_c (L0 itself without compensation), then forward kinematics."""
    ea = 1e5
    robot = elastic(cfg.robot, ea, 30.0)
    plant = Plant(robot, sensors=Sensors(kind="encoders", estimator="plant"),
                  actuators=Actuators(control="length", compensation=compensation))
    law = make_controller("pid", robot, robot.params, cfg.gains)  # a command the measurement does not move
    result = simulate(plant, law, cfg.trajectory, duration=0.2, dt=1e-3)
    lower, upper = plant.actuators.limits(robot)
    command = np.clip(result.tensions, lower, upper)
    last = np.vstack([command[:1], command[:-1]])  # the feed-forward before sample k: step k − 1's
    lengths = result.wound * ((ea + last) / ea if compensation == "elastic" else 1.0)
    expected = np.array([forward_kinematics(robot, read, q).q
                         for read, q in zip(lengths, result.q, strict=True)])
    assert np.abs(result.q_measured - expected).max() < 1e-9  # measured: 2e-15
    # what the drums do not know: the cable's stretch beyond the commanded tension's (none: all of it)
    error = np.abs(result.q_measured - result.q)[:, :3].max()
    assert (3e-8 < error < 1e-5) if compensation == "elastic" else error > 1e-3  # measured: 0.32 µm, 2.5 mm
    assert not result.stopped


def test_the_robot_file_reads_one_drum_per_cable():
    lists = "".join(f"{key} = {list(value)}\n" for key, value in DRUMS.items())
    text = length_file().replace("torque_max = 80.0\n", lists, 1)
    loaded = robot_file.loads(text)
    a = loaded.plant.actuators
    assert all(getattr(a, key) == value for key, value in DRUMS.items())
    assert robot_file.loads(robot_file.dump(loaded)).plant.actuators == a
    masses = np.array(DRUMS["drum_inertia"]) / np.array(DRUMS["drum_radius"]) ** 2
    assert np.allclose(a.reflected_masses(6), masses, rtol=1e-15)
    with pytest.raises(robot_file.RobotFileError, match="actuators.drum_radius"):
        robot_file.loads(text.replace("drum_radius = [0.04, ", "drum_radius = [", 1))
    with pytest.raises(robot_file.RobotFileError, match="actuators.drum_inertia"):
        robot_file.loads(text.replace("drum_inertia = [0.008", "drum_inertia = [0.0", 1))
    with pytest.raises(ValueError, match=r"actuators.position_bandwidth_hz\[1\] must be > 0, got 0"):
        Actuators(control="length", position_bandwidth_hz=(20.0, 0.0))
    with pytest.raises(ValueError, match="actuators.drum_radius has 2 entries for a robot of 6 cables"):
        Actuators(control="length", drum_radius=(0.05, 0.05)).check_cables(robot_file.loads(text).robot)


def test_the_rigid_cable_note_is_left_out_where_length_winches_use_the_cables():
    from cablesim.sim.simulator import rigid_cable_notes

    robot = robot_file.loads(length_file()).robot
    assert rigid_cable_notes(robot) and not rigid_cable_notes(robot, "length")


@pytest.mark.compiler
def test_a_broken_cable_on_a_length_winch_pulls_nothing_and_a_sampled_law_tracks(cfg):
    from cablesim.sim.plant import CableBreak

    eight = robot_file.load("suspended8")
    robot = eight.robot.replace(cable_models=make_model("elastic", axial_stiffness=1e5, damping=50.0))
    plant = Plant(robot, actuators=Actuators(control="length"), events=(CableBreak(0.5, 3),))
    law = make_controller("slotine-li", robot, eight.estimate, eight.gains, rate_hz=500.0)
    result = simulate(plant, law, eight.trajectory, duration=1.5, dt=1e-3)
    assert np.all(result.applied[result.times >= 0.5, 3] == 0.0) and np.all(result.applied[:500, 3] > 0)
    assert result.stats["max_position_error_m"] < 0.02  # seven cables hold it, the law on its period


def rk4_largest_step(a):
    """The largest dt with RK4's amplification matrix of ẋ = A x of spectral radius ≤ 1, by
    bisection on the matrix polynomial (not on the eigenvalues)."""
    low, high = 0.0, 10.0 / np.abs(np.linalg.eigvals(a)).max()
    for _ in range(60):
        dt = 0.5 * (low + high)
        z = a * dt
        amplification = np.eye(len(a)) + z + z @ z / 2 + z @ z @ z / 6 + z @ z @ z @ z / 24
        stable = np.abs(np.linalg.eigvals(amplification)).max() <= 1
        low, high = (dt, high) if stable else (low, dt)
    return low


@pytest.mark.compiler
def test_the_largest_step_of_a_light_drum_is_that_of_its_cable_and_loop(cfg):
    # a 40 g drum on 1e5 N cables: its mode on the shortest cable is the fastest by far
    robot = elastic(cfg.robot, 1e5)
    plant = length_plant(robot, drum_inertia=1e-4, drum_friction=0.0)
    q0, _, _ = cfg.trajectory.evaluate(0.0)
    mass, omega = 1e-4 / 0.05**2, 2 * np.pi * 20.0
    stiffness = 1e5 / robot.cable_lengths(q0).min()  # L0 ≈ l to t/EA ≈ 1e-3
    a = np.array([[0.0, 1.0], [-(stiffness + mass * omega**2) / mass, -2 * omega]])
    expected = rk4_largest_step(a)
    with pytest.raises(ValueError, match=r"the drum of cable \d on its cable") as error:
        check_winch_step_size(plant, q0, 1.01 * expected)
    largest = float(error.value.args[0].split("needs dt ≤ ")[1].split(" s")[0])
    assert abs(largest / expected - 1) < 2e-3
