"""Robot files: loading by name or path, every problem reported at once in the file's own
names, writing a robot back (dump), and the facts of `cablesim check`."""

import dataclasses
import math
import tomllib
from importlib import resources

import numpy as np
import pytest

import cablesim
from cablesim.cli import main
from cablesim.io import robot_file, toml
from cablesim.model.cables import RIGID, make_model
from cablesim.model.geometry import default_bounds
from cablesim.model.robot import CableRobot
from cablesim.model.trajectories import Circle, MinimumJerkMove, PaperTrajectory
from cablesim.sim import check, scenario


def default_text():
    return (resources.files("cablesim") / "robots" / "default.toml").read_text()


def problems_of(text: str) -> list[str]:
    with pytest.raises(robot_file.RobotFileError) as info:
        robot_file.loads(text, "test.toml")
    assert str(info.value).startswith("test.toml: ")
    return info.value.problems


def only_problem(text: str) -> str:
    problems = problems_of(text)
    assert len(problems) == 1, problems
    return problems[0]


def replaced(old: str, new: str, text: str | None = None) -> str:
    text = default_text() if text is None else text
    assert old in text, old
    return text.replace(old, new, 1)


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


def test_every_problem_is_reported_at_once_with_its_field(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(default_text()
                    .replace("mass = 15.0", "mass = 0.0")
                    .replace("kp = [100.0, 100.0, 100.0, 100.0, 100.0, 100.0]", "kp = [1, 2]")
                    .replace('kind = "paper"', 'kind = "spiral"')
                    .replace("max = 1000.0", "max = -3.0")
                    .replace("gravity = 9.81 ", "gravty = 9.81 "))
    with pytest.raises(robot_file.RobotFileError) as info:
        robot_file.load(path)
    message = str(info.value)
    assert message.startswith(f"{path}: 5 problem(s)")
    expected = [
        "platform.mass must be in (0, 1e+09] kg, got 0 kg",
        "control.kp: expected a list of 6 numbers, got a list [1, 2]",
        "trajectory.kind: expected one of paper, min-jerk, circle, file, got 'spiral'",
        "tensions.max[0] must be in [0, inf] N, got -3 N",
        "gravty: unknown key at the top level; did you mean 'gravity'?",
    ]
    assert sorted(info.value.problems) == sorted(expected)


def test_limits_that_contradict_are_reported_in_the_files_names():
    text = replaced("min = 0.0  ", "min = 50.0 ", replaced("max = 1000.0", "max = 10.0"))
    assert only_problem(text) == ("tensions.min[0] = 50 N exceeds tensions.max[0] = 10 N; the lower "
                                  "limit must not exceed the upper")


@pytest.mark.parametrize(("old", "new", "path", "hint"), [
    ("[tensions]", "[tension]", "tension", "unknown table at the top level; did you mean 'tensions'?"),
    ("max = 1000.0", "maximum = 1000.0", "tensions.maximum", "did you mean 'max'?"),
    ("gravity = 9.81 ", "gravity_ = 9.81 ", "gravity_", "did you mean 'gravity'?"),
    ("mass = 15.0", "mass = 15.0\ncolour = 'red'", "platform.colour", "expected one of mass, inertia"),
    ("xx = 1.25", "xx = 1.25, ixx = 0.0", "platform.inertia.ixx", "did you mean 'xx'?"),
    ("xx = 1.25", "xx = 1.25, zx = 0.0", "platform.inertia.zx", "expected one of xx, yy, zz, xy, xz, yz"),
    ("mass = 1.0", "masss = 1.0", "estimate.masss", "did you mean 'mass'?"),
    ("kd = [", "kdd = [", "control.kdd", "did you mean 'kd'?"),
    ("radius = 0.3", "raduis = 0.3", "trajectory.raduis", "did you mean 'radius'?"),
    ("fade_in = 1.0", "period = 1.0", "trajectory.period", "of kind 'paper': it belongs to 'circle'"),
    ("[wrench_box]", "[wrench_box]\nmins = [0, 0, 0, 0, 0, 0]", "wrench_box.mins", "did you mean 'min'?"),
    ("base_anchor = [0.217889356869145,", "base_anchr = [0.217889356869145,", "cables[0].base_anchr",
     "did you mean 'base_anchor'?"),
    ('name = "default"', 'name = "default"\n"odd key" = 1', '"odd key"', "unknown key at the top level"),
])
def test_every_unknown_key_is_an_error_with_the_nearest_known_key(old, new, path, hint):
    problems = problems_of(replaced(old, new))
    mine = [p for p in problems if p.startswith(f"{path}: ")]
    assert len(mine) == 1, problems
    assert hint in mine[0]


def test_sources_of_robot_numbers_are_a_known_key():
    cfg = robot_file.loads(replaced('name = "default"', 'name = "default"\nsource = "CASPR, model X"'))
    assert cfg.provenance == "CASPR, model X"
    assert 'source = "CASPR, model X"' in robot_file.dump(cfg)


@pytest.mark.parametrize(("old", "new", "expected"), [
    ("platform_anchor = [0.409576022144496, 0.286788218175523, 0.1]", "platform_anchor = 0.4",
     "cables[0].platform_anchor: expected a list of 3 numbers, got a number 0.4"),
    ("center = [0.0, 0.0, 1.0]", "center = 1.0",
     "trajectory.center: expected a list of 3 numbers, got a number 1.0"),
    ("kp = [100.0, 100.0, 100.0, 100.0, 100.0, 100.0]", "kp = [100.0, 100.0, true, 100.0, 100.0, 100.0]",
     "control.kp: expected a list of 6 numbers, got a list [100.0, 100.0, True, 100.0, 100.0, 100.0]"),
    ("mass = 15.0", 'mass = "15"', "platform.mass: expected a number, got a string '15'"),
    ('method = "exact"', 'method = "exactly"',
     "tensions.method: expected one of exact, closed-form, qp, min-2-norm, min-1-norm, "
     "min-inf-norm, puncture, barycentre, got 'exactly' "
     "(did you mean 'exact'?)"),
    ('name = "default"', "name = 6", "name: expected a string, got an integer 6"),
    ("[platform]", "[[platform]]", "platform: expected a table, got a list [{'inertia': {'xx': 1.25, "
     "'xy': 0.0, 'xz': 0.0, 'yy': 0.75, ...}, 'mass': 15.0}]"),
    ("[platform]", "[platform]\n[platform]", None),
])
def test_values_of_the_wrong_kind_are_refused(old, new, expected):
    problems = problems_of(replaced(old, new))
    if expected is None:  # a key given twice is no TOML at all
        assert problems[0].startswith("not valid TOML")
    else:
        assert expected in problems


def test_tension_limits_may_be_one_number_or_one_per_cable():
    per_cable = replaced("max = 1000.0", "max = [100.0, 200.0, 300.0, 400.0, 500.0, 600.0]")
    np.testing.assert_array_equal(robot_file.loads(per_cable).robot.tension_max,
                                  [100, 200, 300, 400, 500, 600])
    robot = robot_file.loads(replaced("max = 1000.0", "max = 123.0")).robot
    np.testing.assert_array_equal(robot.tension_max, np.full(6, 123.0))  # what the plant saturates at
    assert "tensions.max must be a number or have shape (6,)" in only_problem(
        replaced("max = 1000.0", "max = [1.0, 2.0]"))


def test_nan_is_never_a_value_and_inf_only_an_upper_tension_limit():
    assert "platform.mass must be finite" in only_problem(replaced("mass = 15.0", "mass = nan"))
    assert "gravity must be in [0, 1000]" in only_problem(replaced("gravity = 9.81 ", "gravity = inf "))
    assert "tensions.min[0] must be at most 1e+15 N" in only_problem(replaced("min = 0.0  ", "min = inf  "))
    assert math.isinf(robot_file.loads(replaced("max = 1000.0", "max = inf")).robot.tension_max[0])
    eight = (resources.files("cablesim") / "robots" / "suspended8.toml").read_text()
    unbounded_middle = robot_file.loads(replaced("max = 500.0", "max = inf", eight)).robot
    home = unbounded_middle.inverse_dynamics(np.array([0, 0, 1.0, 0, 0, 0]), np.zeros(6), np.zeros(6))
    assert np.all(home < 200.0)  # the middle of [2, inf] is no target: the load sets the tensions
    unbounded = replaced('method = "closed-form"', 'method = "min-2-norm"',
                         replaced("max = 500.0", "max = inf", eight))
    robot = robot_file.loads(unbounded).robot  # the smallest tensions need no upper limit
    assert math.isinf(robot.tension_max[0]) and robot.tension_method == "min-2-norm"
    centroid = replaced('method = "closed-form"', 'method = "barycentre"',
                        replaced("max = 500.0", "max = inf", eight))
    assert 'tensions.max must be finite for tensions.method "barycentre"' in only_problem(centroid)


@pytest.mark.parametrize(("old", "new", "expected"), [
    ("platform_anchor = [0.409576022144496,", "platform_anchor = [1e308,",
     "cables[0].platform_anchor[0] must be in [-1e+06, 1e+06] m, got 1e+308 m"),
    ("base_anchor = [0.217889356869145,", "base_anchor = [-2e6,",
     "cables[0].base_anchor[0] must be in [-1e+06, 1e+06] m, got -2e+06 m"),
    ("mass = 15.0", "mass = 1e300", "platform.mass must be in (0, 1e+09] kg, got 1e+300 kg"),
    ("kp = [100.0,", "kp = [1e200,", "control.kp[0] must be in [1e-100, 1e+100] 1/s², got 1e+200 1/s²"),
    ("kd = [20.0,", "kd = [1e-300,", "control.kd[0] must be in [1e-100, 1e+100] 1/s, got 1e-300 1/s"),
    ("max = 1000.0", "max = 1e300", "tensions.max[0] must be at most 1e+15 N or inf for no limit"),
    ("duration = 10.0", "duration = 1e300", "trajectory.duration must be in [0.001, 1e+09] s"),
    ("fade_in = 1.0", "fade_in = 1e-300", "trajectory.fade_in must be in [0.001, 1e+09] s"),
    ("min_mass = 0.1", "min_mass = 1e300", "control.min_mass must be in (0, 1e+09] kg"),
])
def test_values_that_would_overflow_are_refused_when_read(old, new, expected):
    assert expected in only_problem(replaced(old, new))


def test_impossible_platforms_are_refused_in_the_files_names():
    rod_too_long = replaced("xx = 1.25, yy = 0.75, zz = 2.0", "xx = 1.0, yy = 1.0, zz = 3.0")
    assert only_problem(rod_too_long).startswith(
        "platform.inertia: is no rigid body's: its principal moments 1, 1, 3 kg·m² break the triangle "
        "inequality I1 + I2 ≥ I3 (2 < 3)")
    negative = replaced("xy = 0.0, xz = 0.0", "xy = 2.0, xz = 0.0")
    assert only_problem(negative).startswith("platform.inertia: must form a positive definite tensor")
    # The default platform is a flat plate, the triangle's edge (1.25 + 0.75 = 2); rounding
    # within TRIANGLE_RTOL passes, more does not.
    robot_file.loads(replaced("zz = 2.0,", "zz = 2.0000015,"))
    assert "triangle" in only_problem(replaced("zz = 2.0,", "zz = 2.0001,"))
    estimate = replaced("xx = 2.0, yy = 2.0, zz = 2.0, xy = 1.0", "xx = 2.0, yy = 2.0, zz = 2.0, xy = 3.0")
    assert only_problem(estimate).startswith("estimate.inertia: must form a positive definite tensor")
    assert "estimate.mass must be in (0" in only_problem(replaced("mass = 1.0", "mass = -1.0"))


def test_the_estimate_need_not_be_a_rigid_body():
    """Table 2 (eigenvalues 1, 1, 4) is no body, which is fine for an initial guess (ERRATA.md)."""
    np.testing.assert_array_equal(robot_file.load().estimate, [1.0, 2.0, 2.0, 2.0, 1.0, 1.0, 1.0])


def test_fewer_than_six_or_coincident_cables_are_named():
    text = default_text()
    first_cable = text.index("[[cables]]")
    five = text[:first_cable] + "[[cables]]" + text[first_cable:].split("[[cables]]", 2)[2]
    assert problems_of(five) == ["cables: a spatial robot needs at least 6 cables (a robot of fewer degrees "
                                 "of freedom names its motion pattern: motion = '2R3T' or '1R2T' or '3T' or "
                                 "'2T'), the file has 5"]
    last = text.rindex("[[cables]]")
    twice = text[:last] + text[first_cable:text.index("[[cables]]", first_cable + 1)]
    assert only_problem(twice).startswith("cables[0] and cables[5]: the same platform_anchor and base_anchor")


def test_bad_files_name_the_file(tmp_path):
    with pytest.raises(robot_file.RobotFileError, match="(?s)nope.toml: .*no such file, and not a built-in"):
        robot_file.load(tmp_path / "nope.toml")
    with pytest.raises(robot_file.RobotFileError, match="is a folder, not a robot file"):
        robot_file.load(tmp_path)
    broken = tmp_path / "broken.toml"
    broken.write_text("[platform\nmass = 1")
    with pytest.raises(robot_file.RobotFileError, match="(?s)broken.toml: .*not valid TOML"):
        robot_file.load(broken)
    binary = tmp_path / "robot.npz"
    binary.write_bytes(b"PK\x03\x04\x00\x00binary")
    with pytest.raises(robot_file.RobotFileError,
                       match=r"(?s)robot.npz: .*binary file \(a NUL byte at offset 4"):
        robot_file.load(binary)
    latin1 = tmp_path / "latin1.toml"
    latin1.write_bytes(b'name = "d\xe9faut"\n')
    with pytest.raises(robot_file.RobotFileError, match=r"(?s)latin1.toml: .*not UTF-8 text \(byte 0xe9 at"):
        robot_file.load(latin1)
    with pytest.raises(TypeError, match="robot must be"):
        robot_file.load(3)  # type: ignore[arg-type]


def with_trajectory(table: str) -> str:
    head, rest = default_text().split("[trajectory]")
    return head + "[trajectory]\n" + table + "\n[wrench_box]" + rest.split("[wrench_box]")[1]


def test_trajectory_kinds_and_their_angles_in_degrees():
    circle = robot_file.loads(with_trajectory(
        'kind = "circle"\ncenter = [0, 0, 1]\nradius = 0.2\nperiod = 5.0\nduration = 5.0\n'
        "orientation = [10.0, -5.0, 30.0]")).trajectory
    assert circle == Circle((0, 0, 1), 0.2, 5.0, 5.0, tuple(math.radians(d) for d in (10.0, -5.0, 30.0)))
    move = robot_file.loads(with_trajectory(
        'kind = "min-jerk"\nstart = [0, 0, 1, 0, 0, 0]\ngoal = [0.2, 0, 1.1, 4.0, -2.0, 45.0]\n'
        "duration = 2.0")).trajectory
    assert isinstance(move, MinimumJerkMove)
    np.testing.assert_allclose(move.evaluate(2.0)[0], [0.2, 0, 1.1, *np.radians([4.0, -2.0, 45.0])])
    assert isinstance(robot_file.load().trajectory, PaperTrajectory)


def test_theta2_of_a_trajectory_stays_clear_of_the_euler_singularity():
    problem = only_problem(with_trajectory(
        'kind = "circle"\ncenter = [0, 0, 1]\nradius = 0.2\nperiod = 5.0\nduration = 5.0\n'
        "orientation = [0.0, 90.0, 0.0]"))
    assert problem == "trajectory.orientation[1] (θ2) must be in (-90, 90) degrees, got 90 degrees"
    problem = only_problem(with_trajectory(
        'kind = "min-jerk"\nstart = [0, 0, 1, 0, 0, 0]\ngoal = [0, 0, 1, 0, -95, 0]\nduration = 2.0'))
    assert problem == "trajectory.goal[4] (θ2) must be in (-90, 90) degrees, got -95 degrees"
    assert "trajectory.amplitude_deg" in only_problem(replaced("amplitude_deg = 5.0", "amplitude_deg = 90.0"))


def test_a_kind_without_its_fields_names_each_missing_one():
    problems = problems_of(with_trajectory('kind = "circle"\nradius = 0.2'))
    assert sorted(problems) == ["trajectory.center: missing list of 3 numbers",
                                "trajectory.duration: missing number (s)",
                                "trajectory.period: missing number (s)"]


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


# ------------------------------------------------------------------------------ dump
def assert_same_robot_file(a: scenario.RobotConfig, b: scenario.RobotConfig) -> None:
    """Field by field, independently of RobotConfig.__eq__."""
    for field in ("platform_anchors", "base_anchors", "params", "tension_min", "tension_max"):
        np.testing.assert_array_equal(getattr(a.robot, field), getattr(b.robot, field), err_msg=field)
    for field in ("name", "gravity", "tension_method", "cable_models"):
        assert getattr(a.robot, field) == getattr(b.robot, field), field
    assert a.robot.pattern is b.robot.pattern
    assert (a.gains is None) == (b.gains is None)  # None: a motion pattern's file, no closed loop
    for field in dataclasses.fields(a.gains) if a.gains is not None else ():
        np.testing.assert_array_equal(getattr(a.gains, field.name), getattr(b.gains, field.name))
    np.testing.assert_array_equal(a.estimate, b.estimate)
    np.testing.assert_array_equal(a.wrench_min, b.wrench_min)
    np.testing.assert_array_equal(a.wrench_max, b.wrench_max)
    assert type(a.trajectory) is type(b.trajectory)
    assert dataclasses.astuple(a.trajectory) == dataclasses.astuple(b.trajectory)  # type: ignore[call-overload]
    assert (a.description, a.provenance) == (b.description, b.provenance)


VARIANTS = {
    "circle": with_trajectory('kind = "circle"\ncenter = [0, 0.1, 1]\nradius = 0.2\nperiod = 5.0\n'
                              "duration = 5.0\norientation = [10.0, -5.0, 33.3]"),
    "min-jerk": with_trajectory('kind = "min-jerk"\nstart = [0, 0, 1, 0.1, 0.2, 0.3]\n'
                                "goal = [0.2, 0, 1.1, 12.5, -7.0, 45.0]\nduration = 2.0"),
    "per-cable": replaced("max = 1000.0", "max = [100.0, 200.0, 300.0, 400.0, 500.0, 600.0]"),
    "no-max-no-method": replaced("max = 1000.0", "").replace('method = "exact"', ""),
    "odd-text": replaced('description = "6-cable fully suspended robot of the seed paper\'s study"',
                         'description = "quotes \\" and \\\\ and a tab\\t, a newline\\n, θ and \\u007f"'),
    "no-optional-tables": default_text().split("[estimate]")[0] + "[[cables]]"
    + default_text().split("[[cables]]", 1)[1],
    "elastic-cables": replaced("[all_cables]\n", '[all_cables]\nmodel = "elastic"\naxial_stiffness = 2.5e5\n'
                               "damping = 40.0\n"),
    "catenary-cable": replaced("[[cables]]                          # 3\n", '[[cables]]\nmodel = "catenary"\n'
                               "axial_stiffness = 7.3e5\nweight_per_metre = 0.61\n"),
}


@pytest.mark.parametrize("text", [*(robot_file.load(n) for n in robot_file.robot_names())]
                         + list(VARIANTS.values()),
                         ids=[*robot_file.robot_names(), *VARIANTS])
def test_dump_reads_back_as_the_same_robot(text):
    cfg = text if isinstance(text, scenario.RobotConfig) else robot_file.loads(text)
    dumped = robot_file.dump(cfg)
    again = robot_file.loads(dumped)
    assert_same_robot_file(again, cfg)
    assert again == cfg
    assert robot_file.dump(again) == dumped
    data = tomllib.loads(dumped)
    written = robot_file.TOP_LEVEL_KEYS if data["motion"] == "3R3T" else robot_file.PATTERN_KEYS
    assert set(data) == set(written)  # every field written out
    assert set(data["trajectory"]) == set(robot_file.TRAJECTORY_KEYS[data["trajectory"]["kind"]])


def test_dump_writes_angles_in_degrees_as_typed():
    dumped = robot_file.dump(robot_file.loads(VARIANTS["circle"]))
    assert "orientation = [10.0, -5.0, 33.3]" in dumped
    dumped = robot_file.dump(robot_file.loads(VARIANTS["min-jerk"]))
    assert "goal = [0.2, 0.0, 1.1, 12.5, -7.0, 45.0]" in dumped


def test_robot_configs_differ_when_any_field_does():
    cfg = robot_file.load()
    robot = cfg.robot

    def rebuilt(**change):
        args = dict(platform_anchors=robot.platform_anchors, base_anchors=robot.base_anchors,
                    params=robot.params, gravity=robot.gravity, tension_min=robot.tension_min,
                    tension_max=robot.tension_max, tension_method=robot.tension_method, name=robot.name)
        return dataclasses.replace(cfg, robot=CableRobot(**(args | change)))

    assert rebuilt() == cfg
    assert dataclasses.replace(cfg, source="elsewhere") == cfg  # where it was read is no part of it
    moved = robot.base_anchors.copy()
    moved[2, 1] += 1e-9
    changed = [
        rebuilt(base_anchors=moved), rebuilt(platform_anchors=robot.platform_anchors * 1.01),
        rebuilt(params=robot.params * [2, 1, 1, 1, 1, 1, 1]), rebuilt(gravity=9.8),
        rebuilt(tension_min=1.0), rebuilt(tension_max=999.0), rebuilt(tension_method="qp"),
        rebuilt(name="other"), rebuilt(cable_models=make_model("elastic", axial_stiffness=1e5)),
        dataclasses.replace(cfg, estimate=cfg.estimate * 2),
        dataclasses.replace(cfg, gains=dataclasses.replace(cfg.gains, min_mass=0.2)),
        dataclasses.replace(cfg, gains=dataclasses.replace(cfg.gains, kd=cfg.gains.kd + 1)),
        dataclasses.replace(cfg, trajectory=PaperTrajectory(radius=0.31)),
        dataclasses.replace(cfg, wrench_min=cfg.wrench_min - 1),
        dataclasses.replace(cfg, wrench_max=cfg.wrench_max + 1),
        dataclasses.replace(cfg, description="other"), dataclasses.replace(cfg, provenance="other"),
        dataclasses.replace(cfg, workspace_grid=((-1.0, 1.0), (-1.0, 1.0), (0.5, 2.5))),
    ]
    for other in changed:
        assert other != cfg
        assert robot_file.loads(robot_file.dump(other)) == other


def grid(low: str, high: str | None = None) -> str:
    """The default robot with [workspace] grid_min = low (and grid_max = high) set."""
    text = replaced("# grid_min = [-2.5, -2.5, 0.0]", f"grid_min = {low}")
    return text if high is None else replaced("# grid_max = [2.5, 2.5, 3.0]", f"grid_max = {high}", text)


def test_the_workspace_grid_is_read_written_back_and_its_problems_named():
    cfg = robot_file.loads(grid("[-1, -1, 0.5]", "[1, 1, 2.5]"))
    assert cfg.workspace_grid == ((-1.0, 1.0), (-1.0, 1.0), (0.5, 2.5)) == cfg.workspace_bounds
    assert robot_file.loads(robot_file.dump(cfg)) == cfg
    default = robot_file.load()
    assert default.workspace_grid is None and default.workspace_bounds == default_bounds(default.robot)
    assert only_problem(grid("[0, 0, 3]", "[1, 1, 1]")) == ("workspace.grid_min[2]: 3 m is not below "
                                                           "workspace.grid_max[2] = 1 m")
    assert only_problem(grid("[0, 0, 0]")).startswith("workspace.grid_max: missing")


def test_toml_text_reads_back_as_the_same_data():
    data = {"a": 1, "b b": "x\"y\\z\n\x01\x7f", "t": True, "f": -0.0, "big": 1e300, "l": [1, [2.5, "s"], []],
            "tab": {"inline": {"deep": {"x": 1}}, "list": [{"k": 1}, 2], "": 3},
            "empty": {}, "rows": [{"a": [1, 2]}, {"b": {"c": 1}}], "nothing": []}
    text = toml.toml_text(data)
    assert tomllib.loads(text) == data


# ----------------------------------------------------------------------------- check
def test_check_of_the_built_in_robots():
    for name in robot_file.robot_names():
        facts = check.check(robot_file.load(name))
        cfg = robot_file.load(name)
        assert facts["cables"] == cfg.robot.n_cables
        assert facts["tension_method"] == cfg.robot.tension_method
        assert facts["mass_kg"] == cfg.robot.params[0]
        assert facts["home_feasible"] == (facts["home_margin_N"] >= 0)
        assert facts["path_feasible"] == (facts["path_min_margin_N"] >= 0)
        assert facts["home_margin_N"] >= facts["path_min_margin_N"]
    for name in ("default", "suspended8", "constrained8"):  # built around the paper's scenario
        assert check.check(robot_file.load(name))["path_feasible"]


def six_cable_home(text: str):
    """The home pose, K and the weight of a 6-cable robot, for the exact solve as an oracle."""
    cfg = robot_file.loads(text)
    home = cfg.trajectory.evaluate(0.0)[0]
    return cfg, np.linalg.solve(cfg.robot.structure_matrix(home), cfg.robot.gravity_vector(home))


@pytest.mark.parametrize("limit", [1000.0, 46.0, 45.0, 20.0])
def test_check_home_feasibility_agrees_with_the_exact_solve_of_six_cables(tmp_path, limit):
    """With 6 cables the hover tensions are unique: the home pose is feasible exactly when
    they are within the limits."""
    path = tmp_path / "robot.toml"
    path.write_text(replaced("max = 1000.0", f"max = {limit}"))
    _, tensions = six_cable_home(path.read_text())
    facts = check.check(robot_file.load(path))
    assert facts["home_feasible"] == bool(np.all((tensions >= 0) & (tensions <= limit)))
    assert facts["home_feasible"] == (limit > 46.05)  # the largest hover tension, 46.04 N
    if facts["home_feasible"]:
        np.testing.assert_allclose(facts["home_tensions_N"], tensions, rtol=1e-12)
    else:
        assert facts["home_tensions_N"] is None and facts["home_margin_N"] < 0


def test_check_raises_the_files_problems():
    with pytest.raises(robot_file.RobotFileError, match="nope"):
        robot_file.load("nope")


def test_nearly_undamped_gains_have_their_exact_lyapunov_matrix():
    """K_P 1e9 with K_D 1e-6 (damping ratio 2e-11), which the general solver used before could
    not solve and the file was refused for: the closed form's P_L satisfies its equation. Every
    stable diagonal gain within the file's limits (1e-100 to 1e100) has one; the run's
    step-size check judges whether the gains can be integrated."""
    from cablesim.control.stability import error_dynamics_matrix, lyapunov_matrix

    stiff = robot_file.loads(replaced("kd = [20.0, 20.0, 20.0, 20.0, 20.0, 20.0]", "kd = " + str([1e-6] * 6),
                                      replaced("kp = [100.0, 100.0, 100.0, 100.0, 100.0, 100.0]",
                                               "kp = " + str([1e9] * 6))))
    g = stiff.gains
    p, a = lyapunov_matrix(g.kp, g.kd, g.lyapunov_q), error_dynamics_matrix(g.kp, g.kd)
    residual = a.T @ p + p @ a + np.diag(g.lyapunov_q)
    assert np.abs(residual).max() <= 1e-12 * np.abs(p).max() and np.linalg.eigvalsh(p).min() > 0


def test_a_gain_may_be_one_number_for_every_axis():
    cfg = robot_file.loads(replaced("kp = [100.0, 100.0, 100.0, 100.0, 100.0, 100.0]", "kp = 100"))
    np.testing.assert_array_equal(cfg.gains.kp, np.full(6, 100.0))
    assert cfg == robot_file.load()


def test_the_pretension_floor_is_read_checked_and_written_back():
    cfg = robot_file.loads(replaced("floor = 0.0", "floor = 25.0"))
    np.testing.assert_array_equal(cfg.robot.tension_floor, np.full(6, 25.0))
    assert robot_file.loads(robot_file.dump(cfg)).robot.tension_floor.tolist() == [25.0] * 6
    assert only_problem(replaced("floor = 0.0", "floor = 2000.0")) == (
        "tensions.floor[0] = 2000 N exceeds tensions.max[0] = 1000 N; the pretension must not exceed "
        "the upper limit")
    assert "tensions.floor must be a number or have shape (6,)" in only_problem(
        replaced("floor = 0.0", "floor = [1.0, 2.0]"))
    assert not robot_file.load().robot.tension_floor.any()  # none unless given


def test_check_warns_when_the_home_tensions_dwarf_the_weight():
    """SEGESTA's 125 g platform hangs on kilonewtons when the distribution aims at the middle
    of its 0..5,000 N limits; min-2-norm (its file's method) brings it down to the load."""
    segesta = robot_file.load("segesta")
    assert segesta.robot.tension_method == "min-2-norm" and check.check(segesta)["warnings"] == []
    middle = dataclasses.replace(segesta, robot=segesta.robot.replace(tension_method="closed-form"))
    (warning,) = check.check(middle)["warnings"]
    assert warning.startswith("segesta: the home tensions") and 'method = "min-2-norm"' in warning
    assert f"({segesta.robot.params[0] * segesta.robot.gravity:.3g} N)" in warning
    assert check.check(robot_file.load("suspended8"))["warnings"] == []


# ------------------------------------------------------------------------------ cable models
def with_models(all_cables: str = "", first: str = "") -> str:
    """The default robot with [all_cables] set to ``all_cables`` and ``first`` added to its
    first cable."""
    text = replaced("[all_cables]\n", "[all_cables]\n" + all_cables)
    return replaced("[[cables]]                          # 1\n", "[[cables]]\n" + first, text)


def test_all_cables_sets_every_cable_that_sets_no_model_of_its_own():
    cfg = robot_file.loads(with_models('model = "elastic"\naxial_stiffness = 2e5\ndamping = 3.0\n',
                                       'model = "catenary"\nweight_per_metre = 0.5\n'))
    first, *others = cfg.robot.cable_models
    # The catenary keeps the EA of [all_cables] (its kind takes it), not the damping (it has none).
    assert first == make_model("catenary", axial_stiffness=2e5, weight_per_metre=0.5)
    assert others == [make_model("elastic", axial_stiffness=2e5, damping=3.0)] * 5
    rows = cfg.robot.cable_table()
    assert rows[0]["model"] == "catenary" and rows[1]["damping"] == 3.0
    # One cable may stay rigid in an elastic robot.
    mixed = robot_file.loads(with_models('model = "elastic"\naxial_stiffness = 2e5\n', 'model = "rigid"\n'))
    assert mixed.robot.cable_models[0] == RIGID and mixed.robot.cable_models[1].kind == "elastic"


def test_rigid_stays_the_default_and_the_same_robot():
    default = robot_file.load()
    assert default.robot.cable_models == (RIGID,) * 6 and not default.robot.has_cable_models
    explicit = robot_file.loads(with_models('model = "rigid"\n', 'model = "rigid"\n'))
    assert explicit == default
    assert robot_file.dump(explicit) == robot_file.dump(default)  # no model written for a rigid cable
    q = np.array([0.1, -0.2, 1.1, 0.1, 0.05, -0.2])
    np.testing.assert_array_equal(explicit.robot.structure_matrix(q), default.robot.structure_matrix(q))
    np.testing.assert_array_equal(explicit.robot.inverse_dynamics(q, np.ones(6), np.ones(6)),
                                  default.robot.inverse_dynamics(q, np.ones(6), np.ones(6)))


@pytest.mark.parametrize(("all_cables", "first", "expected"), [
    ('model = "elastic"\naxial_stiffness = 0.0\n', "",
     "all_cables.axial_stiffness must be in (0, 1e+15] N, got 0 N"),
    ('model = "elastic"\naxial_stiffness = -5e4\n', "",
     "all_cables.axial_stiffness must be in (0, 1e+15] N, got -50000 N"),
    ('model = "elastic"\naxial_stiffness = 1e5\ndamping = -1.0\n', "",
     "all_cables.damping must be in [0, 1e+15] N·s, got -1 N·s"),
    ('model = "catenary"\naxial_stiffness = 1e5\nweight_per_metre = 2e15\n', "",
     "all_cables.weight_per_metre must be in [0, 1e+15] N/m, got 2e+15 N/m"),
    ('model = "elastic"\naxial_stiffness = inf\n', "",
     "all_cables.axial_stiffness must be in (0, 1e+15] N, got inf N"),
    ('model = "elastic"\n', "", "all_cables.axial_stiffness: missing; the elastic model needs its axial"),
    ('model = "catenary"\naxial_stiffness = 1e5\n', "", "all_cables.weight_per_metre: missing"),
    ('model = "spring"\n', "", "all_cables.model: expected one of rigid, elastic, catenary, got 'spring'"),
    ('axial_stiffness = 1e5\n', "",
     "all_cables.axial_stiffness: the rigid model has no axial_stiffness (it belongs to elastic and "
     "catenary)"),
    ('axial_stiffnes = 1e5\n', "", "did you mean 'axial_stiffness'?"),
    ("", 'model = "elastic"\naxial_stiffness = 1e5\nweight_per_metre = 1.0\n',
     "cables[0].weight_per_metre: the elastic model has no weight_per_metre (it belongs to catenary)"),
    ("", 'model = "catenary"\nweight_per_metre = 1.0\n', "cables[0].axial_stiffness: missing"),
    ("", 'model = "elastic"\naxial_stiffness = "stiff"\n',
     "cables[0].axial_stiffness: expected a number, got a string 'stiff'"),
    ("", 'model = "elastic"\naxial_stiffness = 1e5\npulley_radius = 0.05\npulley_axis = [0, 0, 1]\n',
     "cable 0 is elastic and runs over a swivel pulley (radius 0.05 m)"),
])
def test_cable_model_fields_are_checked_once_with_field_value_and_limit(all_cables, first, expected):
    # A problem of [all_cables] is said once, not once for every cable that takes it.
    assert expected in only_problem(with_models(all_cables, first))


def test_check_and_simulate_say_the_simulator_takes_elastic_cables_as_rigid(tmp_path, capsys):
    """Cable models feed the statics only: a run on a file with elastic cables must not pass
    for a run on stretching cables."""
    text = robot_file.builtin_text("default").replace('# model = "elastic"', 'model = "elastic"', 1).replace(
        "# axial_stiffness = 1.0e5", "axial_stiffness = 1.0e5", 1)
    elastic = robot_file.loads(text)
    assert [m.kind for m in elastic.robot.cable_models] == ["elastic"] * 6
    (note,) = [w for w in check.check(elastic)["warnings"] if "cable model" in w]
    assert note.startswith("cables 0 (elastic), 1 (elastic)") and "take every cable as rigid" in note
    assert not [w for w in check.check(robot_file.load("default"))["warnings"] if "cable model" in w]
    path = tmp_path / "elastic.toml"
    path.write_text(text)
    assert main(["simulate", "--robot", str(path), "--controller", "adaptive", "--duration", "0.01",
                 "--no-figures",
                 "--out", str(tmp_path / "run")]) == 0
    assert "take every cable as rigid" in capsys.readouterr().err
