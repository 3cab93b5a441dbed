"""Robot files of the other motion patterns (motion = "3T" ...): what they hold, read back,
and every problem named with the pattern and what it needs."""

from __future__ import annotations

import re

import numpy as np
import pytest

from cablesim.io import robot_file
from cablesim.model.parameters import about_reference_point

CAMERA = robot_file.builtin_text("stadium-camera")
PLANAR = robot_file.builtin_text("kntu-planar")
TOOL = robot_file.builtin_text("tool-axis5")


def problems_of(text: str) -> list[str]:
    with pytest.raises(robot_file.RobotFileError) as info:
        robot_file.loads(text, "test.toml")
    return info.value.problems


def test_the_file_holds_the_patterns_robot_in_its_coordinates():
    cfg = robot_file.loads(TOOL)
    robot = cfg.robot
    assert robot.pattern.name == "2R3T" and robot.model.name == "rho2"
    assert robot.params.tolist() == [5.0, 0.15]
    np.testing.assert_allclose(cfg.trajectory.start, [0.0, 0.0, 1.5, np.radians(-35.0), np.radians(20.0)])
    assert cfg.wrench_min.shape == (5,) and cfg.gains is None


def test_a_centre_of_mass_on_the_axis_is_the_model_about_o_by_the_parallel_axis_theorem():
    text = TOOL.replace("inertia = { transverse = 0.15 }", "inertia = { transverse = 0.15 }\n"
                        "center_of_mass = [0.0, 0.0, 0.05]", 1)
    robot = robot_file.loads(text).robot
    assert robot.model.name == "rho3"
    # Independently: the 6-DOF ρ₁₀ of the tool [It, It, 0] about C moved by c = [0, 0, 0.05].
    rho10 = about_reference_point([5.0, 0.15, 0.15, 0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.05])
    np.testing.assert_allclose(robot.params, [rho10[0], rho10[3], rho10[4]], rtol=1e-15)
    again = robot_file.loads(robot_file.dump(robot_file.loads(text))).robot
    np.testing.assert_allclose(again.params, robot.params, rtol=1e-14)


@pytest.mark.parametrize("text, change, message", [
    (CAMERA, ("mass = 30.0", "mass = 30.0\ninertia = { yy = 1.0 }"),
     r"platform.inertia: a 3T robot's platform is a point mass .* no inertia"),
    (CAMERA, ('[trajectory]', '[control]\nkp = 1.0\n\n[trajectory]'),
     r"control: the closed loop runs 3R3T robots only so far; a 3T robot file has only name, description"),
    (CAMERA, ("start = [-40.0, -25.0, 10.0]", "start = [-40.0, -25.0, 10.0, 0.0]"),
     r"trajectory.start: expected a list of 3 numbers"),
    (PLANAR, ("base_anchor = [-1.12, 0.0, -1.05]", "base_anchor = [-1.12, 0.3, -1.05]"),
     r"base_anchors\[0\] = \[-1.12, 0.3, -1.05\] has y = 0.3 m, but a 1R2T robot .* uses only \[x, z\]"),
    (PLANAR, ("start = [-0.15, -0.1, 0.0]", "start = [-0.15, -0.1, 400.0]"),
     r"trajectory.start\[2\] \(θ2\) must be .*360"),
    (TOOL, ("start = [0.0, 0.0, 1.5, -35.0, 20.0]", "start = [0.0, 0.0, 1.5, -90.0, 20.0]"),
     r"trajectory.start\[3\] \(θ1\) must be .*90"),
    (TOOL, ("inertia = { transverse = 0.15 }",
            "inertia = { transverse = 0.15 }\ncenter_of_mass = [0.1, 0.0, 0.0]"),
     r"platform.center_of_mass: \[0.1, 0.0, 0.0\] leaves the 2R3T platform .* only its platform anchors' "
     r"components"),
    (TOOL, ("[[cables]]                           # the foot", "[wrench_box]\nmin = [0.0, 0.0, 0.0]\n\n"
            "[[cables]]                           # the foot"),
     r"wrench_box.min: expected a list of 5 numbers"),
    (TOOL, ('method = "exact"', 'method = "qp"\nfloor = 2000.0'),
     r"tensions.floor\[0\] = 2000 N exceeds tensions.max\[0\] = 1000 N"),
    (TOOL, ("min = 5.0 ", "min = 1001.0 "), r"tensions.min\[0\] = 1001 N exceeds tensions.max\[0\] = 1000 N"),
    (CAMERA, ('method = "closed-form"', 'method = "exact"'),
     r'tensions.method "exact" needs exactly 3 cables \(one per degree of freedom\), this robot has 4'),
    (CAMERA, ('motion = "3T"', 'motion = "4T"'), r"motion: .*'4T'"),
])
def test_a_problem_of_a_pattern_file_names_its_field_and_what_the_pattern_needs(text, change, message):
    changed = text.replace(*change, 1)
    assert changed != text
    found = problems_of(changed)
    assert any(re.search(message, p) for p in found), found


def test_too_few_cables_name_the_pattern_and_its_dof():
    cut = TOOL[:TOOL.index("[[cables]]                           # the foot")]
    assert problems_of(cut) == ["cables: a 2R3T robot needs at least 5 cables, one per degree of freedom "
                                "(6 to be fully constrained), the file has 3"]
