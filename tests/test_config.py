"""Robot files: loading by name or path, and every problem reported at once."""

import math

import numpy as np
import pytest

import cablesim
from cablesim import config
from cablesim.trajectories import Circle, MinimumJerkMove, PaperTrajectory


def default_text():
    from importlib import resources

    return (resources.files("cablesim") / "robots" / "default.toml").read_text()


def test_default_robot_anchors_follow_the_formula_of_default_robot_md():
    robot = cablesim.load_robot()
    for k in range(3):
        for j, sign in enumerate((-1, 1)):
            i = 2 * k + j
            phi, beta = math.radians(90 + 120 * k + sign * 55), math.radians(90 + 120 * k + sign * 5)
            a = [0.5 * math.cos(phi), 0.5 * math.sin(phi), 0.1]
            b = [2.5 * math.cos(beta), 2.5 * math.sin(beta), 3.0]
            np.testing.assert_allclose(robot.platform_anchors[i], a, atol=1e-12)
            np.testing.assert_allclose(robot.base_anchors[i], b, atol=1e-12)
    np.testing.assert_array_equal(robot.params, [15, 1.25, 0.75, 2, 0, 0, 0])


def test_default_robot_is_what_load_robot_gives_by_default_and_by_name(tmp_path):
    path = tmp_path / "copy.toml"
    path.write_text(default_text())
    for robot in (cablesim.load_robot("default"), cablesim.load_robot(path), cablesim.load_robot(str(path))):
        np.testing.assert_array_equal(robot.base_anchors, cablesim.load_robot().base_anchors)


def test_every_problem_is_reported_with_its_field(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(default_text()
                    .replace("mass = 15.0", "mass = 0.0")
                    .replace("kp = [100.0, 100.0, 100.0, 100.0, 100.0, 100.0]", "kp = [1, 2]")
                    .replace('kind = "paper"', 'kind = "spiral"')
                    .replace("max = 1000.0", "max = -3.0"))
    with pytest.raises(config.RobotFileError) as info:
        config.load(path)
    message = str(info.value)
    assert str(path) in message
    for field in ("platform.mass: expected a number > 0.0", "control.kp: expected a list of 6",
                  "trajectory.kind: expected one of"):
        assert field in message
    assert len(info.value.problems) >= 3


def test_limits_that_contradict_are_reported(tmp_path):
    path = tmp_path / "limits.toml"
    path.write_text(default_text().replace("min = 0.0  ", "min = 50.0 ", 1)
                    .replace("max = 1000.0", "max = 10.0"))
    with pytest.raises(ValueError, match="tension_min.* exceeds tension_max"):
        config.load(path)


def test_missing_file_and_invalid_toml(tmp_path):
    with pytest.raises(config.RobotFileError, match="no such file, and not a built-in robot"):
        config.load(tmp_path / "nope.toml")
    broken = tmp_path / "broken.toml"
    broken.write_text("[platform\nmass = 1")
    with pytest.raises(config.RobotFileError, match="not valid TOML"):
        config.load(broken)


def with_trajectory(table: str) -> str:
    head, rest = default_text().split("[trajectory]")
    return head + "[trajectory]\n" + table + "\n[wrench_box]" + rest.split("[wrench_box]")[1]


def test_trajectory_kinds(tmp_path):
    cases = {
        'kind = "min-jerk"\nstart = [0, 0, 1, 0, 0, 0]\ngoal = [0.2, 0, 1.1, 0, 0, 0]\nduration = 2.0':
            MinimumJerkMove,
        'kind = "circle"\ncenter = [0, 0, 1]\nradius = 0.2\nperiod = 5.0\nduration = 5.0': Circle,
    }
    for table, kind in cases.items():
        path = tmp_path / "t.toml"
        path.write_text(with_trajectory(table))
        assert isinstance(config.load(path).trajectory, kind)
    assert isinstance(config.load().trajectory, PaperTrajectory)


@pytest.mark.parametrize("trajectory", [
    PaperTrajectory(),
    MinimumJerkMove(start=(0, 0, 1, 0, 0, 0), goal=(0.3, -0.2, 1.2, 0.1, 0.05, -0.1), duration=3.0),
    Circle(center=(0, 0, 1), radius=0.4, period=4.0, duration=8.0),
])
def test_trajectory_derivatives_are_consistent(trajectory):
    """Velocity and acceleration against central differences of the analytic position."""
    t = np.linspace(0.05, trajectory.duration - 0.05, 200)
    h = 1e-5
    q, qd, qdd = trajectory.evaluate(t)
    qp, qdp, _ = trajectory.evaluate(t + h)
    qm, qdm, _ = trajectory.evaluate(t - h)
    np.testing.assert_allclose((qp - qm) / (2 * h), qd, atol=1e-7)
    np.testing.assert_allclose((qdp - qdm) / (2 * h), qdd, atol=1e-6)
