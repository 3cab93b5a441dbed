"""The command line end to end, in temporary folders."""

import json
import subprocess
import sys

import numpy as np
import pytest

from cablesim.cli import SCENARIOS, main
from cablesim.io import robot_file
from cablesim.io.output import seal

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
SUMMARY_KEYS = {
    "controller", "initial_estimate", "duration_s", "rms_position_error_m", "max_position_error_m",
    "final_position_error_m", "rms_orientation_error_rad", "min_tension_N", "max_tension_N",
    "clamped_steps", "infeasible_steps", "final_params", "wall_time_s",
}


def assert_png(path):
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE and len(data) > 10_000, path


def assert_summary_matches_data(scenario, data):
    error = np.linalg.norm(data["q"][:, :3] - data["q_desired"][:, :3], axis=1)
    assert scenario["rms_position_error_m"] == pytest.approx(np.sqrt(np.mean(error**2)), rel=1e-12)
    assert scenario["max_position_error_m"] == pytest.approx(error.max(), rel=1e-12)
    assert scenario["final_position_error_m"] == pytest.approx(error[-1], rel=1e-12, abs=1e-15)
    assert scenario["min_tension_N"] == pytest.approx(data["tensions"].min(), rel=1e-12)
    assert scenario["max_tension_N"] == pytest.approx(data["tensions"].max(), rel=1e-12)
    assert scenario["clamped_steps"] == int(data["clamped"].sum())
    assert scenario["infeasible_steps"] == int((~data["feasible"]).sum())
    assert scenario["final_params"] == pytest.approx(data["estimate"][-1].tolist(), rel=1e-12)
    assert scenario["duration_s"] == pytest.approx(data["times"][-1])


@pytest.mark.compiler
def test_reproduce_writes_the_papers_figures_data_and_summary(tmp_path):
    out = tmp_path / "results"
    assert main(["reproduce", "--out", str(out)]) == 0
    for k in range(4, 11):
        assert_png(out / f"fig{k:02d}.png")
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary["scenarios"]) == set(SCENARIOS)
    for key, scenario in summary["scenarios"].items():
        assert set(scenario) >= SUMMARY_KEYS
        assert_summary_matches_data(scenario, np.load(out / f"{key}.npz"))
    assert summary["scenarios"]["adaptive_uncertain"]["final_position_error_m"] < 1e-3
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no staging left


@pytest.mark.compiler
@pytest.mark.slow  # about 5 s or more; held by make test-all
def test_reproduce_runs_fig_5_through_the_floor_to_its_end_and_says_so(tmp_path, capsys, monkeypatch):
    """Inverse dynamics from Table 2 (figs 5 and 6) sags 1.37 m below the path at z = 1 m:
    through the floor of the default robot's 3 m frame. It is the paper's own scenario, so
    it runs to its end, and the output, summary.json and its figures say where it went."""
    from cablesim.report import plots

    notes: dict[str, list[str]] = {}
    real = plots.save

    def save(fig, path, results=()):
        written = real(fig, path, results)
        notes[path.name] = [t.get_text() for t in fig.texts if t is not fig._suptitle]
        return written

    monkeypatch.setattr(plots, "save", save)
    monkeypatch.setattr(plots, "MAX_PROCESSES", 1)  # every figure drawn here, where save is seen
    out = tmp_path / "results"
    assert main(["reproduce", "--out", str(out)]) == 0
    err = capsys.readouterr().err
    summary = json.loads((out / "summary.json").read_text())
    sagging = summary["scenarios"]["inverse_dynamics_uncertain"]
    with np.load(out / "inverse_dynamics_uncertain.npz") as data:
        z, t = data["q"][:, 2], data["times"]
    assert sagging["duration_s"] == 10.0 and z[-1] < -0.35  # to the end, 0.37 m under the floor
    violation = sagging["limit_violation"]
    assert violation["cause"] == "left-frame" and not violation["stopped"]
    assert violation["time_s"] == t[np.argmax(z < 0)]
    (warning,) = summary["warnings"]
    assert warning.startswith("inverse_dynamics_uncertain: WARNING, from t = 0.576 s (left-frame)")
    assert warning in err
    for figure in ("fig05.png", "fig06.png"):
        (text,) = notes[figure]
        assert "below the floor at z = 0 m" in text and "(the run went on)" in text
    for key, scenario in summary["scenarios"].items():  # the others stay inside their limits
        assert (scenario["limit_violation"] is None) == (key != "inverse_dynamics_uncertain")
    assert not notes["fig07.png"] and not notes["fig10.png"]


@pytest.mark.compiler
def test_simulate_with_a_robot_file(tmp_path):
    robot = tmp_path / "mine.toml"
    from importlib import resources

    robot.write_text((resources.files("cablesim") / "robots" / "default.toml").read_text()
                     .replace("mass = 15.0", "mass = 12.0"))
    out = tmp_path / "run"
    code = main(["simulate", "--robot", str(robot), "--controller", "slotine-li",
                 "--estimate", "table2", "--duration", "2", "--out", str(out)])
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    (key, scenario), = summary["scenarios"].items()
    assert key == "slotine_li_uncertain" and scenario["controller"] == "slotine-li"
    assert_summary_matches_data(scenario, np.load(out / f"{key}.npz"))
    assert abs(scenario["final_params"][0] - 12.0) < 1.0
    for name in ("tracking", "errors", "tensions", "estimates"):
        assert_png(out / f"{name}.png")


def test_broken_robot_file_is_reported_with_every_problem(tmp_path, capsys):
    robot = tmp_path / "broken.toml"
    robot.write_text('[platform]\nmass = -1\ninertia = {xx = 1, yy = 1, zz = "big", xy = 0, xz = 0, yz = 0}\n'
                     '[[cables]]\nplatform_anchor = [0, 0]\nbase_anchor = [1, 2, 3]\n')
    code = main(["simulate", "--robot", str(robot), "--controller", "adaptive", "--out",
                 str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2
    for expected in ("platform.mass", "platform.inertia.zz", "cables[0].platform_anchor", "at least 6"):
        assert expected in err
    assert not (tmp_path / "out").exists()


def test_failed_run_leaves_earlier_results_untouched(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "summary.json").write_text("good")
    seal(out, {"command": "an earlier run"})  # earlier results of cablesim's
    robot = tmp_path / "unstable.toml"
    from importlib import resources

    text = (resources.files("cablesim") / "robots" / "default.toml").read_text()
    head, rest = text.split("[trajectory]")
    tail = rest.split("[wrench_box]")[1]
    robot.write_text(head + '[trajectory]\nkind = "min-jerk"\nstart = [0, 0, 1, 0, 0, 0]\n'
                     'goal = [0, 0, 2.9, 0, 0, 0]\nduration = 2.0\n[wrench_box]' + tail)
    code = main(["simulate", "--robot", str(robot), "--controller", "adaptive", "--out", str(out)])
    assert code == 2
    assert "leaves the dynamic wrench-feasible workspace" in capsys.readouterr().err
    assert (out / "summary.json").read_text() == "good"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "unstable.toml"]


def test_unknown_controller_and_help():
    bad = subprocess.run([sys.executable, "-m", "cablesim", "simulate", "--controller", "lqr", "--out", "x"],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "invalid choice: 'lqr'" in bad.stderr
    helped = subprocess.run([sys.executable, "-m", "cablesim", "--help"], capture_output=True, text=True)
    assert helped.returncode == 0
    for command in ("reproduce", "simulate", "workspace", "robots"):
        assert command in helped.stdout


def test_robots_lists_the_built_in_robots(capsys):
    assert main(["robots"]) == 0
    assert "default" in capsys.readouterr().out


def test_workspace_command_marks_the_papers_path_inside(tmp_path):
    out = tmp_path / "ws"
    assert main(["workspace", "--resolution", "9", "--trajectory", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["trajectory_inside"] is True and summary["trajectory_margin_min_N"] > 0
    assert summary["grid_points"] == 9**3 and 0 < summary["feasible_fraction"] < 1
    for name in summary["figures"]:
        assert_png(out / name)


@pytest.mark.parametrize("method, message", [
    ("min-2-nrom", "--method 'min-2-nrom' is no tension distribution method: did you mean 'min-2-norm'?"),
    ("exact", "--method \"exact\" needs exactly 6 cables, robot 'suspended8' has 8")])
def test_workspace_command_refuses_a_bad_method(tmp_path, capsys, method, message):
    out = tmp_path / "ws"
    assert main(["workspace", "--robot", "suspended8", "--method", method, "--out", str(out)]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "ws").exists()


def test_workspace_command_maps_the_tensions_of_a_method(tmp_path):
    out = tmp_path / "ws"
    assert main(["workspace", "--robot", "suspended8", "--method", "min-2-norm", "--resolution", "4",
                 "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["method"] == "min-2-norm" and summary["tension_peak_max_N"] <= 500.0
    assert_png(out / "tensions_xy.png")


def test_workspace_command_refuses_a_bad_orientation(tmp_path, capsys):
    assert main(["workspace", "--orientation", "0,1", "--out", str(tmp_path / "ws")]) == 2
    assert "--orientation must be 3 comma-separated" in capsys.readouterr().err
    assert not (tmp_path / "ws").exists()


@pytest.mark.compiler
def test_simulate_a_redundant_robot_by_name(tmp_path):
    out = tmp_path / "s8"
    assert main(["simulate", "--robot", "suspended8", "--controller", "adaptive", "--duration", "1",
                 "--out", str(out)]) == 0
    (scenario,) = json.loads((out / "summary.json").read_text())["scenarios"].values()
    assert scenario["min_tension_N"] >= 2.0 - 1e-9 and scenario["infeasible_steps"] == 0


@pytest.mark.compiler
def test_simulate_mpc_needs_a_control_rate_and_runs_with_one(tmp_path, capsys):
    from importlib import resources

    default = (resources.files("cablesim") / "robots" / "default.toml").read_text()
    assert main(["simulate", "--controller", "mpc", "--duration", "0.1", "--out", str(tmp_path / "no")]) == 2
    assert "needs a sampled controller" in capsys.readouterr().err
    robot = tmp_path / "sampled.toml"
    robot.write_text(default.replace("# rate_hz = 1000.0 ", "rate_hz = 1000.0   ", 1)
                     + "\n[control.mpc]\nhorizon = 5\n")
    assert main(["check", str(robot)]) == 0
    assert "sampled at 1000 Hz, mpc horizon 5 periods" in capsys.readouterr().out
    out = tmp_path / "mpc"
    assert main(["simulate", "--robot", str(robot), "--controller", "mpc", "--estimate", "table1",
                 "--duration", "0.5", "--out", str(out), "--no-figures"]) == 0
    (scenario,) = json.loads((out / "summary.json").read_text())["scenarios"].values()
    assert scenario["controller"] == "mpc" and scenario["qp_fallbacks"] == 0
    assert scenario["rms_position_error_m"] < 1e-3


def test_version_check_and_show(tmp_path, capsys):
    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0 and capsys.readouterr().out.startswith("cablesim ")
    assert main(["robots", "--show", "suspended8"]) == 0
    shown = capsys.readouterr().out
    assert "[[cables]]" in shown
    (tmp_path / "mine.toml").write_text(shown)
    assert main(["check", str(tmp_path / "mine.toml")]) == 0
    facts = capsys.readouterr().out
    assert ": ok" in facts and "8" in facts and "held within the limits" in facts
    (tmp_path / "bad.toml").write_text(shown.replace("mass = 15.0", "mass = -1.0", 1))
    assert main(["check", str(tmp_path / "bad.toml")]) == 2
    assert "platform.mass" in capsys.readouterr().err
    assert main(["robots", "--show", "nonesuch"]) == 2


def test_check_says_what_the_file_adds_to_the_ideal_robot(tmp_path, capsys):
    text = robot_file.builtin_text("default")
    text = text.replace("[all_cables]\ndiameter = 0.004", '[all_cables]\nmodel = "catenary"\n'
                        'axial_stiffness = 7.3e5\nweight_per_metre = 0.61\ndiameter = 0.006', 1)
    text = text.replace('[actuators]', '[actuators]\ncontrol = "length"\nposition_bandwidth_hz = 25.0', 1)
    (tmp_path / "sagging.toml").write_text(text)
    assert main(["check", str(tmp_path / "sagging.toml")]) == 0  # catenaries on length winches
    assert "catenary" in capsys.readouterr().out
    (tmp_path / "elastic.toml").write_text(text.replace('"catenary"', '"elastic"').replace(
        "weight_per_metre = 0.61\n", "", 1))
    assert main(["check", str(tmp_path / "elastic.toml")]) == 0
    facts = capsys.readouterr().out
    assert "cable models      6 elastic, EA 7.3e+05 N" in facts
    assert "winches           drums that wind length (radius 0.05 m" in facts and "loop 25 Hz" in facts
    assert "interference      cables 6 mm thick, no platform shape" in facts
    assert "cable-space PID kp = " in facts  # designed for the drums, as the file gives none
    assert main(["check", "default"]) == 0
    facts = capsys.readouterr().out
    assert "cable models      6 rigid" in facts and "winches           tension sources" in facts
    assert "control           at every RK stage" in facts


def test_orientation_is_in_degrees_and_may_be_negative(tmp_path):
    out = tmp_path / "ws"
    assert main(["workspace", "--orientation", "-5,0,10", "--resolution", "3", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["orientation_rad"] == pytest.approx(np.radians([-5.0, 0.0, 10.0]).tolist())


@pytest.mark.compiler
@pytest.mark.parametrize("args, expected", [
    (["simulate", "--controller", "adaptive", "--dt", "0.3", "--duration", "1"], "does not divide"),
    (["simulate", "--controller", "adaptive", "--duration", "1e9"], "memory"),
    (["workspace", "--resolution", "3000"], "memory"),
])
def test_runs_too_large_or_ill_posed_are_refused_before_they_start(tmp_path, capsys, args, expected):
    assert main([*args, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert expected in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_every_help_shows_its_defaults():
    for command in ("simulate", "workspace", "reproduce"):
        helped = subprocess.run([sys.executable, "-m", "cablesim", command, "--help"],
                                capture_output=True, text=True)
        assert helped.returncode == 0 and "default" in helped.stdout
    workspace_help = subprocess.run([sys.executable, "-m", "cablesim", "workspace", "--help"],
                                    capture_output=True, text=True).stdout
    assert "degrees" in workspace_help


@pytest.mark.compiler
def test_a_path_outside_the_dynamic_workspace_is_refused_unless_forced(tmp_path, capsys):
    """At 20° amplitude the paper's path needs a cable to push (DEFAULT_ROBOT: −8 N):
    refused before the run with the time and the cable; --force runs it and counts
    the saturated steps."""
    shown = tmp_path / "steep.toml"
    main(["robots", "--show", "default"])
    shown.write_text(capsys.readouterr().out.replace("amplitude_deg = 5.0", "amplitude_deg = 20.0"))
    args = ["simulate", "--robot", str(shown), "--controller", "inverse-dynamics", "--estimate", "table1",
            "--duration", "4"]
    assert main([*args, "--out", str(tmp_path / "refused")]) == 2
    err = capsys.readouterr().err
    assert "dynamic wrench-feasible workspace at t = " in err and "below its minimum" in err
    assert "--force" in err and not (tmp_path / "refused").exists()
    assert main([*args, "--force", "--out", str(tmp_path / "forced")]) == 0
    (scenario,) = json.loads((tmp_path / "forced" / "summary.json").read_text())["scenarios"].values()
    assert scenario["clamped_steps"] > 0


@pytest.mark.compiler
def test_every_output_folder_holds_what_redoes_the_run(tmp_path):
    """The marker names the version, command and engine; robot.toml is the robot as
    resolved, and simulating from it gives the same numbers."""
    args = ["simulate", "--robot", "suspended8", "--controller", "slotine-li", "--duration", "0.5"]
    assert main([*args, "--out", str(tmp_path / "first")]) == 0
    marker = json.loads((tmp_path / "first" / "cablesim-run.json").read_text())
    assert marker["cablesim_version"] and marker["engine"] == "c" and marker["seed"] == 0
    assert marker["command"].startswith("cablesim simulate --robot suspended8")
    summary = json.loads((tmp_path / "first" / "summary.json").read_text())
    assert {k: v for k, v in marker.items() if k not in ("format_version", "files")} == summary["provenance"]
    assert "summary.json" in marker["files"] and "robot.toml" in marker["files"]  # what it wrote
    redo = ["simulate", "--robot", str(tmp_path / "first" / "robot.toml"), *args[3:]]
    assert main([*redo, "--out", str(tmp_path / "again")]) == 0
    first, again = (json.loads((tmp_path / d / "summary.json").read_text())["scenarios"]
                    for d in ("first", "again"))
    for key in first:
        for metric in ("rms_position_error_m", "final_position_error_m", "min_tension_N", "final_params"):
            assert first[key][metric] == again[key][metric]


def test_progress_in_a_log_is_a_line_per_tenth_once_the_work_is_long(monkeypatch, capsys):
    """Not a terminal: nothing before QUIET_S has passed, then one line per tenth done
    (never two for one tenth), and the "done" line."""
    from cablesim.cli import common

    clock = iter([0.0, 1.0, 2.0, 11.0, 12.0, 13.0, 50.0, 60.0])
    monkeypatch.setattr(common.time, "perf_counter", lambda: next(clock))
    monkeypatch.setattr(common.sys.stderr, "isatty", lambda: False)
    bar = common.ProgressBar("work")
    for fraction in (0.05, 0.15, 0.25, 0.27, 0.29, 0.95, 1.0):
        bar(fraction)
    lines = capsys.readouterr().err.splitlines()
    assert [line.split()[1:] for line in lines] == [
        ["25", "%", "after", "11", "s"], ["95", "%", "after", "50", "s"], ["done", "in", "60.0", "s"]]
