"""`cablesim stiffness`: the modes of a platform on elastic cables, printed at a pose typed in
degrees, against their closed forms; rigid cables and bad poses refused."""

import dataclasses
import math
import re

import numpy as np
import pytest

from cablesim.cli import main
from cablesim.io import robot_file
from cablesim.model.cables import make_model
from cablesim.model.robot import CableRobot

EA, DAMPING, RADIUS, LENGTH, MASS, INERTIA = 2e5, 150.0, 0.4, 2.0, 12.0, (0.7, 0.9, 1.3)


def vertical_file(tmp_path, heading_deg=0.0):
    """A robot file: a platform on 6 vertical elastic cables, anchors on a circle in the plane
    of its centre of mass, the base rotated by ``heading_deg`` about z (so that the pose of
    rest has θ3 = heading_deg)."""
    angles = np.radians(np.arange(6) * 60.0 + 15.0)
    a = np.column_stack([RADIUS * np.cos(angles), RADIUS * np.sin(angles), np.zeros(6)])
    turn = math.radians(heading_deg)
    Rz = np.array([[math.cos(turn), -math.sin(turn), 0.0], [math.sin(turn), math.cos(turn), 0.0], [0, 0, 1]])
    b = a @ Rz.T + [0.3, -0.2, 1.0 + LENGTH]
    robot = CableRobot(a, b, [MASS, *INERTIA, 0.0, 0.0, 0.0], tension_method="min-2-norm",
                       tension_max=1000.0, name="vertical",
                       cable_models=make_model("elastic", axial_stiffness=EA, damping=DAMPING))
    cfg = dataclasses.replace(robot_file.load(), robot=robot)
    path = tmp_path / "vertical.toml"
    path.write_text(robot_file.dump(cfg))
    return path


def printed_modes(out):
    rows = re.findall(r"^\s+(\d)\s+([\d.e+-]+)\s+([\d.e+-]+)$", out, flags=re.M)
    return np.array([[float(f), float(z)] for _, f, z in rows])


def test_stiffness_prints_the_closed_form_modes_at_a_pose_in_degrees(tmp_path, capsys):
    path = vertical_file(tmp_path, heading_deg=30.0)
    assert main(["stiffness", str(path), "--pose", "0.3,-0.2,1,0,0,30"]) == 0
    out = capsys.readouterr().out
    g = 9.81
    L0 = LENGTH * EA / (EA + MASS * g / 6)
    k = EA / L0
    omega2 = sorted([g / LENGTH, g / LENGTH, MASS * g * RADIUS**2 / (LENGTH * INERTIA[2]), 6 * k / MASS,
                     3 * k * RADIUS**2 / INERTIA[0], 3 * k * RADIUS**2 / INERTIA[1]])
    modes = printed_modes(out)
    assert modes.shape == (6, 2)
    assert modes[:, 0] == pytest.approx(np.sqrt(omega2) / (2 * math.pi), rel=1e-5)  # 6 digits printed
    bounce = 3  # the fourth lowest
    assert modes[bounce, 1] == pytest.approx(6 * DAMPING / L0 / (2 * math.sqrt(6 * k * MASS)), rel=1e-3)
    assert abs(modes[0, 1]) < 1e-12  # a pendulum swing does not stretch the cables
    assert f"{L0:.6g}" in out  # the wound length, a sixth of the weight on each cable
    assert "30]°" in out and "moved 0 mm" in out  # at rest where asked: the angle read in degrees
    assert main(["stiffness", str(path), "--pose", "0.3,-0.2,1,0,0,30", "--modes", "2"]) == 0
    assert printed_modes(capsys.readouterr().out).shape == (2, 2)


def test_stiffness_refuses_rigid_cables_and_bad_poses(tmp_path, capsys):
    assert main(["stiffness", "default", "--pose", "0,0,1,0,0,0"]) == 2
    assert "are rigid" in capsys.readouterr().err
    path = vertical_file(tmp_path)
    assert main(["stiffness", str(path), "--pose", "0,0,1"]) == 2
    assert "--pose must be 6 comma-separated finite numbers" in capsys.readouterr().err
