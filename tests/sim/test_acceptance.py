"""Every built-in robot without a [control] table works out of the box: with the gains and
the estimate derived from its platform (cablesim.control.gains), each law tracks the robot's own
trajectory to its end within 1 mm and 0.05°, every command realisable within the cable
limits, and inverse dynamics from the true platform tracks it exactly.

The three robots of the quick test span the library's scales: 125 g (SEGESTA), 91 kg with
products of inertia and an offset centre of mass (CoGiRo), and 30 t (FAST). The slow test
runs all of them.
"""

from __future__ import annotations

import numpy as np
import pytest

from cablesim.control.laws import TENSION_LAWS, make_controller
from cablesim.io import robot_file
from cablesim.sim.simulator import simulate
from tools import library_table

FINAL_POSITION_M = 1e-3
FINAL_ORIENTATION_DEG = 0.05


def check(name: str, law: str) -> None:
    cfg = robot_file.load(name)
    result = simulate(cfg.robot, make_controller(law, cfg.robot, cfg.estimate, cfg.gains), cfg.trajectory)
    assert result.times[-1] == pytest.approx(cfg.trajectory.duration)
    assert result.position_error[-1] < FINAL_POSITION_M, f"{name}, {law}: {result.position_error[-1]:.3g} m"
    orientation = np.degrees(result.orientation_error[-1])
    assert orientation < FINAL_ORIENTATION_DEG, f"{name}, {law}: {orientation:.3g}°"
    assert result.feasible.all(), f"{name}, {law}: {np.count_nonzero(~result.feasible)} infeasible steps"
    assert not result.clamped.any()


def test_the_library_is_what_the_acceptance_covers():
    assert {"cogiro", "fast", "segesta", "ipanema1", "ipanema2", "caroca", "robocrane",
            "cablerobot-simulator", "acrobot", "macarm"} == set(library_table.robots())


@pytest.mark.compiler
@pytest.mark.parametrize("name, law", [
    # SEGESTA under inverse dynamics takes half a minute: it runs in the slow set.
    pytest.param(name, law, marks=pytest.mark.slow) if (name, law) == ("segesta", "inverse-dynamics")
    else (name, law)
    for name in ("segesta", "cogiro", "fast") for law in TENSION_LAWS])
def test_robots_across_the_scales_track_out_of_the_box(name, law):
    check(name, law)


@pytest.mark.slow
@pytest.mark.parametrize("law", TENSION_LAWS)
@pytest.mark.parametrize("name", library_table.robots())
def test_every_robot_without_control_tracks_out_of_the_box(name, law):
    check(name, law)


@pytest.mark.slow
@pytest.mark.parametrize("name", library_table.robots())
def test_inverse_dynamics_from_the_true_platform_tracks_exactly(name):
    cfg = robot_file.load(name)
    law = make_controller("inverse-dynamics", cfg.robot, cfg.robot.params, cfg.gains)
    result = simulate(cfg.robot, law, cfg.trajectory)
    assert result.position_error.max() < 1e-9 and result.orientation_error.max() < 1e-9
