"""The lowest-frequency map over a workspace slice: the closed-form pendulum of a platform on
vertical cables, the √EA law of stiff elastic cables, and the command that writes the map."""

import dataclasses
import json
import math

import numpy as np
import pytest

from cablesim.analysis.stiffness import NOT_HELD, lowest_frequency_map
from cablesim.cli import main
from cablesim.io import robot_file
from cablesim.model.cables import make_model
from tests.cli.test_cli_stiffness import LENGTH, vertical_file


def test_on_vertical_cables_only_the_rest_point_is_held_and_it_swings_as_a_pendulum(tmp_path):
    robot = robot_file.load(vertical_file(tmp_path)).robot
    # 3 × 3 grid centred on the point under the anchors: elsewhere every cable leans the same
    # way, and no tensions hold the weight without a sideways force
    fmap = lowest_frequency_map(robot, ((0.2, 0.4), (-0.3, -0.1), (0.0, 3.0)), z=1.0, resolution=3)
    held = np.isfinite(fmap.lowest_hz)
    assert held.sum() == 1 and held[1, 1]
    assert fmap.lowest_hz[1, 1] == pytest.approx(math.sqrt(9.81 / LENGTH) / (2 * math.pi), rel=1e-9)
    assert fmap.lowest_translation[1, 1] == pytest.approx(1.0, abs=1e-9)  # a sway, no rotation
    assert (fmap.reason[~held] == NOT_HELD).all()
    assert fmap.summary()["softest_point_m"] == pytest.approx([0.3, -0.2, 1.0])


def test_stiff_elastic_cables_scale_the_frequencies_with_the_root_of_their_stiffness():
    """With EA far above the tensions the elastic part of the stiffness dominates (the
    geometric part is ~ t/l against EA/L0), so that four times EA gives twice every
    frequency; whether the weight is held does not depend on EA at all."""
    cfg = robot_file.load("suspended8")
    maps = [lowest_frequency_map(cfg.robot.replace(cable_models=make_model("elastic", axial_stiffness=ea)),
                                 cfg.workspace_bounds, z=1.5, resolution=5) for ea in (1e9, 4e9)]
    held = np.isfinite(maps[0].lowest_hz)
    assert held.sum() >= 9
    np.testing.assert_array_equal(held, np.isfinite(maps[1].lowest_hz))
    np.testing.assert_allclose(maps[1].lowest_hz[held] / maps[0].lowest_hz[held], 2.0, rtol=1e-5)


def test_bad_slices_and_rigid_cables_are_refused(tmp_path):
    robot = robot_file.load(vertical_file(tmp_path)).robot
    bounds = ((0.0, 1.0), (0.0, 1.0), (0.0, 3.0))
    with pytest.raises(ValueError, match="at least 2 grid points per axis, got 1"):
        lowest_frequency_map(robot, bounds, z=1.0, resolution=1)
    with pytest.raises(ValueError, match="height must be finite"):
        lowest_frequency_map(robot, bounds, z=math.nan)
    with pytest.raises(ValueError, match="are rigid"):
        lowest_frequency_map(robot_file.load("default").robot, bounds, z=1.0)


def test_stiffness_out_writes_the_map_and_refuses_a_bad_resolution(tmp_path, capsys):
    cfg = robot_file.load("cogiro")
    elastic = dataclasses.replace(cfg, robot=cfg.robot.replace(
        cable_models=make_model("elastic", axial_stiffness=1e6)))
    path = tmp_path / "cogiro_elastic.toml"
    path.write_text(robot_file.dump(elastic))
    out = tmp_path / "map"
    assert main(["stiffness", str(path), "--out", str(out), "--resolution", "4"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    data = np.load(out / "stiffness.npz")
    assert summary["points"] == 16 == data["lowest_hz"].size
    assert summary["with_frequency"] == int(np.isfinite(data["lowest_hz"]).sum()) > 0
    assert (out / "stiffness_xy.png").stat().st_size > 10_000
    capsys.readouterr()
    assert main(["stiffness", str(path), "--out", str(tmp_path / "other"), "--resolution", "1"]) == 2
    assert "--resolution must be at least 2 grid points per axis, got 1" in capsys.readouterr().err
    assert not (tmp_path / "other").exists()
