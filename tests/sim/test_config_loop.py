"""The loop's sections of a robot file ([sensors], [actuators], [[events]], [model_error],
[control] rate_hz): read strictly, every problem with its field, written back by dump, and
what they do in a run."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from cablesim.cli import main
from cablesim.io import robot_file
from cablesim.sim import check
from cablesim.sim.plant import CableBreak, ExternalWrench, Payload

LOOP = """
[sensors]
kind = "pose"
rate_hz = 500.0
latency_s = 0.002
pose_noise_std = [0.001, 0.001, 0.001, 0.1, 0.2, 0.3]
estimator_bandwidth_hz = 25.0

[actuators]
time_constant_s = 0.01
rate_limit = 2000.0
max = 900.0

[model_error]
base_anchor_errors = [[0.005, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0], [0, -0.005, 0]]
mass = 14.0

[[events]]
kind = "payload-attach"
time = 5.0
mass = 5.0
inertia = { xx = 0.1, yy = 0.1, zz = 0.2 }

[[events]]
kind = "wrench"
time = 2.0
wrench = [0, 0, 10, 0, 0, 1]
duration = 1.0
shape = "sine"
frequency_hz = 1.5
phase_deg = 90.0

[[events]]
kind = "cable-break"
time = 7.0
cable = 3
detection_delay_s = 0.01
"""


def default_text() -> str:
    return robot_file.builtin_text("default")


def with_loop(extra: str = LOOP, control: str = "rate_hz = 1000.0") -> str:
    """The default robot with loop sections (replacing its own [sensors] ... [model_error])."""
    text = default_text()
    start, end = text.index("[sensors]"), text.index("# [[events]]")
    text = text[:start] + text[end:]
    text = text.replace("[control]", f"[control]\n{control}", 1)
    return text.replace("[[cables]]", extra + "\n[[cables]]", 1)


def problems(text: str) -> list[str]:
    with pytest.raises(robot_file.RobotFileError) as info:
        robot_file.loads(text)
    return info.value.problems


def test_the_default_file_is_the_ideal_loop():
    loop = robot_file.load().loop
    assert loop.sensors.kind == "ideal" and loop.actuators.time_constant_s == 0.0 and not loop.events
    assert loop.control_rate_hz is None
    cfg = robot_file.load()
    assert np.array_equal(cfg.model_robot.base_anchors, cfg.robot.base_anchors)
    assert cfg.model_robot.params[0] == cfg.robot.params[0]


def test_every_field_is_read_in_its_units_and_written_back():
    cfg = robot_file.loads(with_loop())
    loop = cfg.loop
    assert loop.control_rate_hz == 1000.0
    sensors, actuators = loop.sensors, loop.actuators
    assert sensors.kind == "pose" and sensors.rate_hz == 500.0 and sensors.latency_s == 0.002
    np.testing.assert_allclose(loop.sensors.pose_noise_std[3:], np.radians([0.1, 0.2, 0.3]))
    assert actuators.time_constant_s == 0.01 and actuators.max == 900.0 and actuators.min is None
    assert [type(e) for e in loop.events] == [Payload, ExternalWrench, CableBreak]
    payload, wrench, brake = loop.events
    assert payload.inertia == (0.1, 0.1, 0.2, 0.0, 0.0, 0.0) and wrench.phase_deg == 90.0 and brake.cable == 3
    model = cfg.model_robot
    assert model.params[0] == 14.0 and model.base_anchors[0, 0] == cfg.robot.base_anchors[0, 0] + 0.005
    again = robot_file.loads(robot_file.dump(cfg))
    assert again == cfg and robot_file.dump(again) == robot_file.dump(cfg)
    plant = cfg.plant
    assert plant.robot is cfg.robot  # the plant's events in time order:
    assert [type(e) for e in plant.events] == [ExternalWrench, Payload, CableBreak]


@pytest.mark.parametrize("replace, expected", [
    ('kind = "pose"', 'sensors.kind: expected one of ideal, pose, encoders, got \'camera\'',),
    ("rate_hz = 500.0", "sensors.rate_hz must be in (0, 1e+06] Hz, got 0 Hz"),
    ("latency_s = 0.002", "sensors.latency_s must be in [0, 1e+09] s, got -0.1 s"),
    ("pose_noise_std = [0.001, 0.001, 0.001, 0.1, 0.2, 0.3]",
     "sensors.pose_noise_std: expected a list of 6 numbers, got a list [0.001, 0.001]"),
    ("estimator_bandwidth_hz = 25.0", "sensors.estimator_bandwidth_hz must be in (0, 1e+06] Hz, got 0 Hz"),
    ("time_constant_s = 0.01", "actuators.time_constant_s must be in [0, 1e+09] s, got -1 s"),
    ("rate_limit = 2000.0", "actuators.rate_limit must be in (0, 1e+15] N/s, got 0 N/s"),
    ("max = 900.0", "actuators.max: expected a list of 6 numbers, got a list [900.0, 900.0]"),
    ("mass = 14.0", "model_error.mass must be in (0, 1e+09] kg, got -1 kg"),
    ("time = 5.0", "events[0].time must be in [0, 1e+09] s, got -5 s"),
    ("mass = 5.0", "events[0].mass must be in (0, 1e+09] kg, got 0 kg"),
    ('shape = "sine"', "events[1].shape: expected one of step, sine, got 'square'"),
    ("wrench = [0, 0, 10, 0, 0, 1]", "events[1].wrench: expected a list of 6 numbers, got a list [0, 0, 10]"),
    ("cable = 3", "events[2].cable: expected the index of a cable (0 … 5), got 6"),
    ("detection_delay_s = 0.01", "events[2].detection_delay_s must be in [0, 1e+09] s, got -0.01 s"),
])
def test_a_bad_field_is_named(replace, expected):
    bad = {'kind = "pose"': 'kind = "camera"', "rate_hz = 500.0": "rate_hz = 0.0",
           "latency_s = 0.002": "latency_s = -0.1",
           "pose_noise_std = [0.001, 0.001, 0.001, 0.1, 0.2, 0.3]": "pose_noise_std = [0.001, 0.001]",
           "estimator_bandwidth_hz = 25.0": "estimator_bandwidth_hz = 0.0",
           "time_constant_s = 0.01": "time_constant_s = -1.0", "rate_limit = 2000.0": "rate_limit = 0.0",
           "max = 900.0": "max = [900.0, 900.0]", "mass = 14.0": "mass = -1.0", "time = 5.0": "time = -5.0",
           "mass = 5.0": "mass = 0.0", 'shape = "sine"': 'shape = "square"',
           "wrench = [0, 0, 10, 0, 0, 1]": "wrench = [0, 0, 10]", "cable = 3": "cable = 6",
           "detection_delay_s = 0.01": "detection_delay_s = -0.01"}[replace]
    text = with_loop(LOOP.replace(replace, bad, 1))
    assert expected in problems(text)


@pytest.mark.parametrize("extra, expected", [
    ('[sensors]\nkind = "ideal"\nlatency_s = 0.01\n', 'sensors.kind "ideal" measures the true state'),
    ("[sensors]\nencoder_offset = [0.0, 0.1]\n", "sensors.encoder_offset: expected a list of 6 numbers"),
    ('[sensors]\nkind = "pose"\nestimator = "kalman"\n', "sensors.estimator: expected one of observer"),
    ("[sensors]\npose_noise_std = [0, 0, 0, 0, 400, 0]\n", "sensors.pose_noise_std[3:6][1] must be in"),
    ("[actuators]\nrate_limit = 100.0\n", "actuators.rate_limit needs actuators.time_constant_s > 0"),
    ("[actuators]\nmin = 500.0\nmax = 100.0\n", "actuators: actuators.min[0] = 500 exceeds actuators.max"),
    ("[model_error]\nbase_anchor_errors = [[0, 0, 0]]\n",
     "model_error.base_anchor_errors: expected a list of one [dx, dy, dz] per cable (6 rows)"),
    ("[model_error]\nplatform_anchor_errors = [[0, 0]" + ", [0, 0, 0]" * 5 + "]\n",
     "model_error.platform_anchor_errors[0]: expected a list of 3 numbers"),
    ("[model_error]\ncenter_of_mass = [0, 0]\n", "model_error.center_of_mass: expected a list of 3 numbers"),
    ("[model_error]\ncenter_of_mass = [0, 0, 1e12]\n", "model_error.center_of_mass[2] must be in"),
    ('[[events]]\nkind = "payload-release"\ntime = 1.0\nmass = 20.0\n',
     "events[0]: releasing the payload at t = 1 s leaves the platform with"),
    ('[[events]]\nkind = "payload-attach"\ntime = 1.0\nmass = 1.0\ncable = 2\n',
     "events[0].cable: unknown key in [events[0]] of kind 'payload-attach': it belongs to 'cable-break'"),
    ('[[events]]\nkind = "explosion"\ntime = 1.0\n',
     "events[0].kind: expected one of payload-attach, payload-release, wrench, cable-break, got 'explosion'"),
    ('[[events]]\ntime = 1.0\n', "events[0].kind: missing text"),
    ('[[events]]\nkind = "wrench"\ntime = 1.0\nwrench = [0, 0, 1, 0, 0, 0]\nshape = "sine"\n',
     "events[0].frequency_hz: missing number (Hz)"),
    ('[[events]]\nkind = "wrench"\ntime = 1.0\nwrench = [0, 0, 1, 0, 0, 0]\nfrequency_hz = 2.0\n',
     'events[0]: wrench.frequency_hz belongs to shape "sine"; a step has none'),
    ('[[events]]\nkind = "cable-break"\ntime = 1.0\ncable = 1.5\n',
     "events[0].cable: expected the index of a cable (0 … 5), got 1.5"),
    ('[[events]]\nkind = "cable-break"\ntime = 1.0\ncable = 1\ndetected = "yes"\n',
     "events[0].detected: expected true or false, got 'yes'"),
    ("[sensor]\nkind = \"pose\"\n", "sensor: unknown table at the top level; did you mean 'sensors'?"),
    ("[actuators]\ntime_constant = 0.1\n",
     "actuators.time_constant: unknown key in [actuators]; did you mean 'time_constant_s'?"),
])
def test_a_bad_section_is_named(extra, expected):
    text = with_loop(extra, control="")
    found = problems(text)
    assert any(p.startswith(expected) for p in found), found


def test_a_payload_off_the_centre_of_mass_makes_the_plant_ten_parameters():
    cfg = robot_file.loads(with_loop('[[events]]\nkind = "payload-attach"\ntime = 1.0\nmass = 1.0\n'
                                 "center_of_mass = [0.1, 0, 0]\n", control=""))
    assert cfg.loop.events[0].center_of_mass == (0.1, 0.0, 0.0) and cfg.plant.parameter_count == 10
    assert robot_file.loads(robot_file.dump(cfg)) == cfg
    found = problems(with_loop('[[events]]\nkind = "payload-release"\ntime = 1.0\nmass = 20.0\n'
                               "center_of_mass = [0.1, 0, 0]\n", control=""))
    assert found[0].startswith("events[0]: releasing the payload at t = 1 s leaves the platform")


def test_a_bad_control_rate_is_named_and_every_problem_comes_at_once():
    text = with_loop(LOOP.replace("mass = 14.0", "mass = 0.0").replace("cable = 3", "cable = -1"),
                     control="rate_hz = -5.0")
    found = problems(text)
    assert "control.rate_hz must be in (0, 1e+06] Hz, got -5 Hz" in found
    assert "model_error.mass must be in (0, 1e+09] kg, got 0 kg" in found
    assert any(p.startswith("events[2].cable: expected the index of a cable") for p in found)


@pytest.mark.compiler
def test_simulate_runs_the_files_plant_and_model(tmp_path):
    """inverse-dynamics from table1 (the model's 15 kg, exact) picks up 5 kg at t = 1 s:
    the run's z error ends at −Δm g / (m̂ K_P); the seed is recorded."""
    robot = tmp_path / "loaded.toml"
    robot.write_text(with_loop('[[events]]\nkind = "payload-attach"\ntime = 1.0\nmass = 5.0\n', control=""))
    out = tmp_path / "run"
    assert main(["simulate", "--robot", str(robot), "--controller", "inverse-dynamics", "--estimate",
                 "table1", "--duration", "3", "--seed", "11", "--out", str(out)]) == 0
    with np.load(out / "inverse_dynamics_exact.npz") as data:
        sag = data["q"][-1, 2] - data["q_desired"][-1, 2]
    assert sag == pytest.approx(-5.0 * 9.81 / (15.0 * 100.0), rel=0.01)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["provenance"]["seed"] == 11
    assert summary["scenarios"]["inverse_dynamics_exact"]["seed"] == 11
    assert math.isfinite(summary["scenarios"]["inverse_dynamics_exact"]["rms_position_error_m"])


def test_the_simulation_section_is_read_written_back_and_every_problem_named():
    text = default_text().replace("keep_going = false", "keep_going = true\nframe_min = [-1, -1, 0.5]\n"
                                  "frame_max = [1, 1, 2.5]").replace(
        "cable_length_max = inf", "cable_length_max = [3, 3, 3, 3, 3, 3.5]").replace(
        "max_orientation_error_deg = 90.0", "max_orientation_error_deg = 30.0")
    cfg = robot_file.loads(text)
    limits = cfg.plant.limits
    assert limits.keep_going and limits.frame == ((-1.0, 1.0), (-1.0, 1.0), (0.5, 2.5))
    assert limits.cable_length_max == (3.0,) * 5 + (3.5,)
    assert limits.max_orientation_error == pytest.approx(math.radians(30.0))
    assert robot_file.loads(robot_file.dump(cfg)) == cfg
    found = problems(default_text().replace("keep_going = false", 'keep_going = "yes"\n'
                                            "frame_min = [0, 0, 5]\nframe_max = [1, 1, 1]").replace(
        "cable_length_min = 0.0", "cable_length_min = [1, 2]").replace(
        "max_orientation_error_deg = 90.0", "max_orientation_error_deg = 0"))
    assert "simulation.keep_going: expected true or false, got 'yes'" in found
    assert "simulation.frame_min[2]: 5 m is not below simulation.frame_max[2] = 1 m" in found
    assert any(p.startswith("simulation.cable_length_min: expected a list of 6 numbers") for p in found)
    assert any(p.startswith("simulation.max_orientation_error_deg must be in (0, inf] degrees")
               for p in found)
    assert problems(default_text().replace("cable_length_min = 0.0", "cable_length_min = 9.0").replace(
        "cable_length_max = inf", "cable_length_max = 5.0")) == [
        "simulation.cable_length_min[0] = 9 m exceeds simulation.cable_length_max[0] = 5 m"]


@pytest.mark.compiler
def test_simulate_stops_where_the_platform_leaves_its_frame_and_says_so(tmp_path, capsys):
    """Inverse dynamics from Table 2 sags 1.37 m from z = 1 m: through the default robot's
    floor. The run stops there (exit 1, results up to there), the cause in the output and
    summary.json; --keep-going or the file's keep_going runs on and warns."""
    out = tmp_path / "stopped"
    args = ["simulate", "--controller", "inverse-dynamics", "--estimate", "table2"]
    assert main([*args, "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert "stopped at t = 0.576 s (left-frame): the platform left the robot's frame: z = " in err
    assert "below the floor at z = 0 m" in err
    scenario = json.loads((out / "summary.json").read_text())["scenarios"]["inverse_dynamics_uncertain"]
    assert scenario["limit_violation"]["stopped"] and scenario["duration_s"] == pytest.approx(0.576)
    with np.load(out / "inverse_dynamics_uncertain.npz") as data:
        assert data["q"][-1, 2] < 0.0 <= data["q"][-2, 2]
    robot = tmp_path / "going.toml"
    robot.write_text(default_text().replace("keep_going = false", "keep_going = true"))
    for extra in (["--keep-going"], ["--robot", str(robot)]):
        going = tmp_path / f"going{len(extra)}"
        assert main([*args, *extra, "--out", str(going)]) == 0
        captured = capsys.readouterr()
        assert "WARNING, from t = 0.576 s (left-frame)" in captured.err
        assert "WARNING" not in captured.out  # said once, as a warning
        scenario = json.loads((going / "summary.json").read_text())["scenarios"]["inverse_dynamics_uncertain"]
        assert scenario["duration_s"] == 10.0 and not scenario["limit_violation"]["stopped"]
        with np.load(going / "inverse_dynamics_uncertain.npz") as data:
            deepest, end = data["q"][:, 2].min(), data["q"][-1, 2]
        assert f"at worst z = {deepest:.4g} m" in scenario["limit_violation"]["message"]
        assert deepest < end < -0.3  # overshoots to 0.97 m below, settles 0.37 m below


@pytest.mark.compiler
def test_simulate_stops_where_the_platform_turns_over_and_says_so(tmp_path, capsys):
    """CoGiRo after a cable break turns past 90° at t = 5.374 s: the run stops there as
    diverged (exit 1); --keep-going or the file's keep_going runs on and warns."""
    from test_simulator import broken_cogiro

    robot = tmp_path / "broken.toml"
    robot.write_text(broken_cogiro())
    args = ["simulate", "--controller", "adaptive", "--no-figures"]
    assert main([*args, "--robot", str(robot), "--out", str(tmp_path / "stopped")]) == 1
    err = capsys.readouterr().err
    assert ("stopped at t = 5.374 s (diverged): the run diverged: the orientation error reached 90.1°, "
            "beyond 90°; the results end there") in err
    (scenario,) = json.loads((tmp_path / "stopped" / "summary.json").read_text())["scenarios"].values()
    assert scenario["limit_violation"]["cause"] == "diverged"
    assert scenario["duration_s"] == pytest.approx(5.374)
    going = tmp_path / "going.toml"
    going.write_text(broken_cogiro("keep_going = true\n"))
    for extra in (["--robot", str(robot), "--keep-going"], ["--robot", str(going)]):
        out = tmp_path / f"going{len(extra)}"
        assert main([*args, *extra, "--out", str(out)]) == 0
        assert "WARNING, from t = 5.374 s (diverged): the run diverged" in capsys.readouterr().err
        (scenario,) = json.loads((out / "summary.json").read_text())["scenarios"].values()
        assert scenario["duration_s"] == 20.0 and not scenario["limit_violation"]["stopped"]


def test_check_judges_the_path_with_the_files_cable_breaks_and_payloads(tmp_path, capsys):
    cogiro = robot_file.builtin_text("cogiro")
    assert check.check(robot_file.loads(cogiro))["path_feasible"]
    event = '\n[[events]]\nkind = "cable-break"\ntime = 2.0\ncable = 0\n'
    broken = check.check(robot_file.loads(cogiro + event))
    (phase,) = broken["events"]
    assert phase["event"] == "cable 0 breaks" and phase["time_s"] == 2.0
    assert broken["path_feasible_without_events"] and not broken["path_feasible"]
    assert not phase["path_feasible"] and phase["worst_time_s"] >= 2.0
    assert broken["path_min_margin_N"] == phase["min_margin_N"] < 0
    # Six winches of at most 1 kN cannot hold the 15 kg platform with 800 kg on it (7.8 kN);
    # with 1 kg more it is held, with the margins of a 16 kg platform from then on.
    payload = '[[events]]\nkind = "payload-attach"\ntime = 5.0\nmass = {}\n'
    heavy = check.check(robot_file.loads(with_loop(payload.format(800.0), control="")))
    light = check.check(robot_file.loads(with_loop(payload.format(1.0), control="")))
    from cablesim.analysis import workspace

    sixteen = robot_file.loads(default_text().replace("mass = 15.0", "mass = 16.0", 1))  # the platform after
    assert sixteen.robot.params[0] == 16.0
    after = workspace.trajectory_margins(sixteen.robot, sixteen.trajectory, np.linspace(5.0, 10.0, 501))
    assert not heavy["path_feasible"] and heavy["events"][0]["event"].startswith("payload of 800 kg attached")
    assert light["path_feasible"] and light["events"][0]["min_margin_N"] == pytest.approx(after.margin_min_N)
    robot = tmp_path / "heavy.toml"
    robot.write_text(with_loop(payload.format(800.0), control=""))
    assert main(["check", str(robot)]) == 0
    out = capsys.readouterr().out
    assert "NOT held within the limits at some poses with the file's events" in out
    assert "from t = 5 s  payload of 800 kg attached (platform 815 kg): the rest of the path NOT held" in out


@pytest.mark.compiler
def test_the_estimates_figure_draws_the_true_mass_as_a_step_at_the_payload(tmp_path, monkeypatch):
    """A 5 kg payload at t = 1 s: after it the true mass is 20 kg, so an m̂ of 17 kg is an
    under-estimate; the figure's "true m" line must say 20 kg from the pickup on."""
    from cablesim.report import plots

    figures = []
    real = plots.save
    monkeypatch.setattr(plots, "save", lambda fig, path, results=(): figures.append(
        [(line.get_label(), line.get_xdata(), line.get_ydata()) for ax in fig.axes for line in ax.lines])
        or real(fig, path, results))
    monkeypatch.setattr(plots, "MAX_PROCESSES", 1)  # every figure drawn here, where save is seen
    robot = tmp_path / "loaded.toml"
    robot.write_text(with_loop('[[events]]\nkind = "payload-attach"\ntime = 1.0\nmass = 5.0\n', control=""))
    assert main(["simulate", "--robot", str(robot), "--controller", "slotine-li", "--duration", "2",
                 "--out", str(tmp_path / "run")]) == 0
    lines = next(f for f in figures if any(label == "m̂" for label, _, _ in f))
    (_, t, mass), = [(label, x, y) for label, x, y in lines if label == "true m"]
    t, mass = np.asarray(t, float), np.asarray(mass, float)
    assert np.all(mass[t < 1.0] == 15.0) and np.all(mass[t >= 1.0] == 20.0) and t.max() == 2.0


def test_events_and_a_latency_that_cannot_be_are_refused_with_their_field_and_limit():
    """A cable broken twice, a payload 100 m off a platform whose frame is 6.7 m across, a
    latency longer than the run: refused all at once, each named with its value and limit."""
    extra = ('[[events]]\nkind = "cable-break"\ntime = 2.0\ncable = 1\n\n[[events]]\nkind = "cable-break"\n'
             'time = 1.0\ncable = 1\n\n[[events]]\nkind = "payload-attach"\ntime = 1.0\nmass = 2.0\n'
             'center_of_mass = [100.0, 0.0, 0.0]\n\n[sensors]\nkind = "pose"\nlatency_s = 20.0\n')
    # the default robot's frame, anchors at 90°, 210° and 330° ± 5° on 2.5 m: x ±2.27 m,
    # y −1.43 … 2.49 m, z 0 … 3 m
    size = float(np.linalg.norm([2 * 2.5 * math.cos(math.radians(25)),
                                 2.5 * (math.sin(math.radians(85)) + math.sin(math.radians(35))), 3.0]))
    found = problems(with_loop(extra, control=""))
    assert sorted(found) == [
        "events[0].cable: cable 1 breaks already at t = 1 s (events[1]); a cable breaks once",
        f"events[2].center_of_mass: the payload sits 100 m from the platform's reference point, beyond the "
        f"robot's size (its frame's diagonal, {size:.4g} m)",
        "sensors.latency_s: 20 s is not shorter than the trajectory's duration 10 s: no sample would reach "
        "the controller during the run"]


@pytest.mark.compiler
def test_the_plant_and_the_run_refuse_them_too():
    from cablesim.control.laws import make_controller
    from cablesim.sim.plant import Plant, Sensors
    from cablesim.sim.simulator import simulate

    cfg = robot_file.load()
    with pytest.raises(ValueError, match=r"plant.events\[1\] \(CableBreak\) cable: cable 2 breaks already at "
                                         r"t = 1 s \(events\[0\]\)"):
        Plant(cfg.robot, events=(CableBreak(1.0, 2), CableBreak(3.0, 2)))
    with pytest.raises(ValueError, match="center_of_mass: the payload sits 50 m from the platform's"):
        Plant(cfg.robot, events=(Payload(time=1.0, mass=1.0, center_of_mass=(0.0, 50.0, 0.0)),))
    late = Plant(cfg.robot, sensors=Sensors(kind="pose", latency_s=0.5))
    law = make_controller("slotine-li", cfg.robot, cfg.estimate, cfg.gains)
    with pytest.raises(ValueError, match=r"sensors.latency_s = 0.5 s is not shorter than the run \(0.5 s\)"):
        simulate(late, law, cfg.trajectory, duration=0.5)


@pytest.mark.compiler
def test_an_event_after_the_end_of_the_run_is_said(tmp_path, capsys):
    robot = tmp_path / "late.toml"
    robot.write_text(with_loop('[[events]]\nkind = "cable-break"\ntime = 7.0\ncable = 2\n', control=""))
    assert main(["simulate", "--robot", str(robot), "--controller", "inverse-dynamics", "--estimate",
                 "table1", "--duration", "2", "--out", str(tmp_path / "run")]) == 0
    assert ("note: the break of cable 2 at t = 7 s comes after the end of the run (t = 2 s) and does not "
            "happen in it") in capsys.readouterr().err
