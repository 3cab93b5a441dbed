"""The built-in robots of CASPR's model library: what the files hold, and the listing.

The numbers checked here are read off CASPR's published model files by hand (cable count,
mass, one attachment each), independently of the importer that wrote the robot files.
"""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

from cablesim.analysis import workspace as ws
from cablesim.io import caspr, library, robot_file

# name: (cables, mass kg, (Ixx, Iyy, Izz), com_location, cable 1's base and platform points
# as the XML gives them, relative to the joint unless the model says "com")
CASPR = {
    "cogiro": (8, 91.058, (36.598, 35.982, 25.439), (-0.034, -0.013, 0.264),
               (-7.1775, -5.4361, 5.3911), (0.5032, -0.4928, 0.0)),
    "ipanema1": (8, 25.0, (14.0, 14.0, 14.0), (0, 0, 0), (-2.0, 1.5, 2.0), (-0.06, 0.06, 0.0)),
    "ipanema2": (8, 10.0, (1.0, 1.0, 1.0), (0.0, 0.0, 0.5), (-4.0, 3.0, 5.0), (-0.65, 0.125, 0.25)),
    "caroca": (8, 150.0, (6.5, 20.0, 22.5), (0, 0, 0), (1.659, -2.850, 3.221), (0.16, 0.14, 0.105)),
    "fast": (6, 30091.8, (1e4, 1e4, 1e4), (0, 0, 0), (259.8076, 150.0, 270.0), (3.25, 5.6292, 0.0)),
    "robocrane": (6, 1.0, (1.0, 1.0, 1.0), (0, 0, 0), (-3.0, -1.7321, 3.0), (0.0, -0.8660, 0.0)),
    "segesta": (10, 0.125, (3e-4, 3e-4, 3e-4), (0, 0, 0), (0.74, -0.679, 0.0), (0.04, 0.0, 0.035)),
    "cablerobot-simulator": (8, 100.0, (10.0, 10.0, 10.0), (0, 0, 0), (0.8, 14.9, 7.9), (-1.4, 0.5, -0.7)),
    "acrobot": (8, 1.0, (1.0, 1.0, 1.0), (0.1645, 0.177, 0.149), (0.095, 0.040, 1.165), (0.306, 0.0, 0.137)),
    "macarm": (8, 1.0, (1.0, 1.0, 1.0), None, (0.0, 0.0, 0.0), (-0.255, -0.165, -0.025)),  # "com"
}


def text(name: str) -> str:
    return robot_file.builtin_text(name)


@pytest.mark.parametrize("name", CASPR)
def test_built_in_robot_holds_the_published_numbers(name):
    cables, mass, moments, com, base, platform = CASPR[name]
    robot = robot_file.load(name).robot
    assert robot.n_cables == cables
    assert robot.params[0] == mass
    np.testing.assert_array_equal(robot.params[1:4], moments)
    np.testing.assert_array_equal(robot.base_anchors[0], base)
    shift = np.zeros(3) if com is None else np.array(com)
    np.testing.assert_allclose(robot.platform_anchors[0], np.array(platform) - shift, rtol=0, atol=1e-15)
    data = tomllib.loads(text(name))
    assert data["source"].startswith("CASPR (github.com/darwinlau/CASPR")
    assert text(name).startswith(caspr.MARKER)  # written by the importer


@pytest.mark.parametrize("name", CASPR)
def test_default_trajectory_is_inside_the_dynamic_workspace(name):
    cfg = robot_file.load(name)
    check = ws.trajectory_margins(cfg.robot, cfg.trajectory, dynamic=True)
    assert check.inside, f"{name}: margin {check.margin_min_N:.3g} N at t = {check.worst_time} s"
    start, _, _ = cfg.trajectory.evaluate(0.0)
    assert np.all(cfg.robot.cable_lengths(start) > 0.01)


def test_listing_has_every_built_in_robot_with_cables_mass_size_and_source():
    rows = {row.name: row for row in library.rows()}
    assert set(rows) == set(robot_file.robot_names()) and set(CASPR) <= set(rows)
    for name, (cables, mass, *_) in CASPR.items():
        assert (rows[name].cables, rows[name].mass_kg) == (cables, mass)
        assert "CASPR" in rows[name].source
    assert rows["fast"].size_m == pytest.approx((519.6152, 600.0, 270.0))
    assert rows["default"].source == library.OWN_SOURCE
    listing = library.table()
    assert "segesta" in listing and "10 cables" in listing and "0.125 kg" in listing
