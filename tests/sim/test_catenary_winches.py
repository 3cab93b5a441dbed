"""Catenary cables in the plant on winches that wind length (docs/cables.md): the C loop
against the NumPy oracle (tests/oracle.py, on the Python reference catenary) with sag
compensation, elastic compensation and none; a mass on one vertical catenary ringing about
the catenary's equilibrium at its closed-form frequency; and sag compensation holding a
mass on one catenary exactly where the elastic compensation lets it drift."""

import math
from importlib import resources

import numpy as np
import pytest

from cablesim.control.laws import make_controller
from cablesim.io import robot_file
from cablesim.model.cables import make_model
from cablesim.model.trajectories import MinimumJerkMove
from cablesim.sim.plant import Actuators, Plant
from cablesim.sim.simulator import simulate
from tests import oracle

TOLERANCE = 1e-9
EA, W = 1e5, 2.0  # a heavy Dyneema-like rope: the default robot's cables sag visibly
FROZEN = {"drum_inertia": 1e12, "drum_friction": 0.0, "torque_max": 1e-300}  # the drums cannot turn


@pytest.fixture(scope="module")
def cfg():
    return robot_file.load()


def sagging(robot, w=W):
    return robot.replace(cable_models=make_model("catenary", axial_stiffness=EA, weight_per_metre=w))


@pytest.mark.compiler
@pytest.mark.parametrize("compensation", ["sag", "elastic", "none"])
@pytest.mark.parametrize("name", ["inverse-dynamics", "slotine-li"])
def test_the_c_loop_on_catenaries_agrees_with_the_numpy_oracle(cfg, name, compensation):
    robot = sagging(cfg.robot)
    plant = Plant(robot, actuators=Actuators(control="length", compensation=compensation))
    law = make_controller(name, robot, robot.params, cfg.gains)  # the paper's estimate asks 2 N of cable 0
    result = simulate(plant, law, cfg.trajectory, duration=0.2, dt=1e-3)
    a = plant.actuators
    winches = oracle.Winches([EA] * 6, [0.0] * 6, None if compensation == "none" else [EA] * 6, a.drum_radius,
                             a.drum_inertia, a.drum_friction, a.position_bandwidth_hz, a.torque_max,
                             weight=[W] * 6, compensation_weight=[W] * 6 if compensation == "sag" else None)
    expected = oracle.run_winches(oracle.NumpyLaw(name, robot, cfg.gains), robot, winches, cfg.trajectory,
                                  result.q[0], result.qd[0], result.estimate[0], len(result.times) - 1, 1e-3)
    assert "failure" not in expected
    for field in ("q", "qd", "tensions", "applied", "estimate"):
        actual, wanted = getattr(result, field), expected[field]
        scale = max(1.0, float(np.abs(wanted).max()))
        assert np.abs(actual - wanted).max() <= TOLERANCE * scale, field


def vertical_catenary(cfg, w=W):
    """The default robot with cable 0 a catenary straight up from the centre of mass at the
    path's start and the other five elastic and so soft (EA = 1e-6 N) that they pull nothing."""
    q0, _, _ = cfg.trajectory.evaluate(0.0)
    a, b = cfg.robot.platform_anchors.copy(), cfg.robot.base_anchors.copy()
    a[0], b[0] = 0.0, [q0[0], q0[1], 3.0]
    models = ([make_model("catenary", axial_stiffness=EA, weight_per_metre=w)]
              + [make_model("elastic", axial_stiffness=1e-6)] * 5)
    return cfg.robot.replace(platform_anchors=a, base_anchors=b, cable_models=models), q0


def clipped(tension):
    """The saturation that holds cable 0's command at ``tension`` and the others' at 0."""
    lower = np.zeros(6)
    lower[0] = tension
    return {"min": tuple(lower), "max": tuple(lower)}


@pytest.mark.compiler
def test_a_mass_on_one_vertical_catenary_rings_about_its_equilibrium(cfg):
    # The drum frozen at the length L0 that gives 200 N at the platform at q0 (l = 3 − z0 =
    # L0 + (t L0 + w L0²/2)/EA): the 15 kg mass rings about the catenary's equilibrium, where
    # the cable holds m g, l* = L0 + (m g L0 + w L0²/2)/EA, at √(EA/(L0 m))/2π (dτ_A/dl = EA/L0).
    robot, q0 = vertical_catenary(cfg)
    pull, m = 200.0, robot.params[0]
    plant = Plant(robot, actuators=Actuators(control="length", **clipped(pull), **FROZEN))
    law = make_controller("inverse-dynamics", robot, robot.params, cfg.gains)
    result = simulate(plant, law, MinimumJerkMove(tuple(q0), tuple(q0), 2.0), dt=2e-4)
    span = 3.0 - q0[2]
    L0 = (-(EA + pull) + math.sqrt((EA + pull) ** 2 + 2 * W * EA * span)) / W  # l = L0 + (t L0 + w L0²/2)/EA
    rest = L0 + (m * robot.gravity * L0 + 0.5 * W * L0 * L0) / EA
    centre = 0.5 * (result.q[:, 2].max() + result.q[:, 2].min())
    assert centre == pytest.approx(3.0 - rest, abs=1e-9)
    z = result.q[:, 2] - centre
    up = np.flatnonzero((z[:-1] < 0) & (z[1:] >= 0))
    crossings = result.times[up] - z[up] * (result.times[up + 1] - result.times[up]) / (z[up + 1] - z[up])
    measured = (len(crossings) - 1) / (crossings[-1] - crossings[0])
    assert len(crossings) > 10
    assert measured == pytest.approx(math.sqrt(EA / (L0 * m)) / (2 * math.pi), rel=1e-8)
    assert result.applied[:, 0].max() == pytest.approx(pull, rel=1e-12)  # τ_A at the platform, from 200 N
    assert np.abs(result.q[:, [0, 1, 3, 4, 5]] - q0[[0, 1, 3, 4, 5]]).max() < 1e-9  # purely vertical


@pytest.mark.compiler
def test_sag_compensation_holds_a_mass_on_one_catenary_where_elastic_compensation_lets_it_sink(cfg):
    # The law asks m g of cable 0 at q0: wound for it on the catenary, the drum's feed-forward
    # the catenary's base tension m g + w L0, nothing moves; wound as an elastic line, with the
    # platform's tension as feed-forward, the drum pays the cable's weight out.
    robot, q0 = vertical_catenary(cfg, w=20.0)
    law = make_controller("inverse-dynamics", robot, robot.params, cfg.gains)
    hold = MinimumJerkMove(tuple(q0), tuple(q0), 1.0)
    moved = {}
    for compensation in ("sag", "elastic"):
        plant = Plant(robot, actuators=Actuators(control="length", compensation=compensation,
                                                 **clipped(robot.params[0] * robot.gravity)))
        result = simulate(plant, law, hold, dt=1e-3)
        moved[compensation] = float(np.abs(result.q - q0).max())
    assert moved["sag"] < 1e-9, moved  # the solves' rounding: measured 1.8e-10 m
    assert moved["elastic"] > 1e-4, moved


def test_a_first_command_too_light_for_a_catenary_is_refused_by_name(cfg):
    robot = sagging(cfg.robot)
    plant = Plant(robot, actuators=Actuators(control="length", compensation="sag"))
    law = make_controller("inverse-dynamics", robot, cfg.estimate, cfg.gains)
    with pytest.raises(ValueError, match="first command's tensions .* cable 0: a catenary of weight 2 N/m "
                                         "cannot span .* with a tension of 2.08"):
        simulate(plant, law, cfg.trajectory, duration=0.01)


def test_the_pid_law_refuses_sag_compensation(cfg):
    robot = sagging(cfg.robot)
    plant = Plant(robot, actuators=Actuators(control="length", compensation="sag"))
    with pytest.raises(ValueError, match='compensates its cables\' stretch only: .* not "sag"'):
        simulate(plant, make_controller("pid", robot, robot.params, cfg.gains), cfg.trajectory, duration=0.01)


def test_the_robot_file_reads_catenaries_on_length_winches_with_sag_compensation():
    base = resources.files("cablesim.robots").joinpath("default.toml").read_text()
    text = base.replace("[all_cables]\n", '[all_cables]\nmodel = "catenary"\naxial_stiffness = 1e5\n'
                                          "weight_per_metre = 0.6\n").replace(
        "[actuators]", '[actuators]\ncontrol = "length"\ncompensation = "sag"\n#', 1)
    loaded = robot_file.loads(text)
    assert loaded.plant.actuators.compensation == "sag"
    assert robot_file.loads(robot_file.dump(loaded)).plant.actuators == loaded.plant.actuators
