"""The commands of measured robots: show, simulate --record, calibrate."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from cablesim import forward_kinematics, load_robot
from cablesim.cli import main
from cablesim.io.datafile import read_run
from cablesim.io.output import seal

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def assert_png(path):
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE and len(data) > 10_000, path


def test_show_draws_the_robot_and_lists_its_lengths(tmp_path, capsys, ref):
    out = tmp_path / "view"
    assert main(["show", "--robot", "suspended8", "--pose", "0.2,-0.1,1.5,-5,3,20", "--out", str(out)]) == 0
    assert_png(out / "robot.png")
    summary = json.loads((out / "summary.json").read_text())
    robot = load_robot("suspended8")
    q = np.array([0.2, -0.1, 1.5, *np.radians([-5.0, 3.0, 20.0])])
    np.testing.assert_allclose(summary["cable_lengths_m"],
                               ref.cable_lengths(q, robot.platform_anchors, robot.base_anchors), rtol=1e-13)
    assert summary["pose"]["angles_deg"] == pytest.approx([-5.0, 3.0, 20.0])
    assert summary["capacity_margin_N"] > 0
    printed = capsys.readouterr().out
    assert f"l8 = {summary['cable_lengths_m'][7]:.6f} m" in printed


def test_show_refuses_a_bad_pose(tmp_path, capsys):
    assert main(["show", "--pose", "1,2,3", "--out", str(tmp_path / "v")]) == 2
    assert "--pose must be 6 comma-separated finite numbers" in capsys.readouterr().err
    assert not (tmp_path / "v").exists()


@pytest.mark.compiler
def test_simulate_records_what_the_sensors_read(tmp_path):
    out = tmp_path / "run"
    args = ["simulate", "--robot", "suspended8", "--controller", "slotine-li", "--duration", "0.5",
            "--record", "run.csv", "--out", str(out)]
    assert main(args) == 0
    run = read_run(out / "run.csv", n_cables=8, require=["poses", "tensions", "lengths"])
    data = np.load(out / "slotine_li_uncertain.npz")
    robot = load_robot("suspended8")
    np.testing.assert_array_equal(run.t, data["times"])
    np.testing.assert_array_equal(run.poses, data["q"])
    np.testing.assert_array_equal(run.lengths, robot.cable_lengths(data["q"]))
    np.testing.assert_array_equal(run.tensions, np.clip(data["tensions"], 2.0, 500.0))
    # The recorded lengths give the recorded poses back.
    found = forward_kinematics(robot, run.lengths)
    np.testing.assert_allclose(found.q, run.poses, rtol=0, atol=1e-9)

    noisy = tmp_path / "noisy"
    assert main([*args[:-1], str(noisy), "--length-noise", "1e-4", "--angle-noise", "0.1",
                 "--seed", "7"]) == 0
    again = tmp_path / "again"
    assert main([*args[:-1], str(again), "--length-noise", "1e-4", "--angle-noise", "0.1",
                 "--seed", "7"]) == 0
    first, second = read_run(noisy / "run.csv"), read_run(again / "run.csv")
    np.testing.assert_array_equal(first.lengths, second.lengths)
    length_error = first.lengths - run.lengths
    assert 0.8e-4 < np.std(length_error) < 1.2e-4
    assert 0.8 < np.degrees(np.std(first.poses[:, 3:] - run.poses[:, 3:])) / 0.1 < 1.2
    np.testing.assert_array_equal(first.poses[:, :3], run.poses[:, :3])
    assert json.loads((noisy / "cablesim-run.json").read_text())["seed"] == 7


@pytest.mark.parametrize(("extra", "message"), [
    (["--record", "sub/run.csv"], "--record must be a plain file name ending in .csv"),
    (["--record", "run.txt"], "--record must be a plain file name ending in .csv"),
    (["--length-noise", "1e-3"], "only apply to a recording"),
    (["--record", "r.csv", "--tension-noise", "-1"], "--tension-noise must be a standard deviation ≥ 0"),
])
def test_simulate_refuses_bad_recording_options_before_running(tmp_path, capsys, extra, message):
    out = tmp_path / "run"
    code = main(["simulate", "--controller", "adaptive", "--duration", "0.1", *extra, "--out", str(out)])
    assert code == 2 and message in capsys.readouterr().err
    assert not out.exists()


def perturbed_robot_file(tmp_path, name="suspended8", seed=3):
    """A copy of a built-in robot file with every anchor coordinate moved by N(0, 5 mm)."""

    from cablesim.io import robot_file

    rng = np.random.default_rng(seed)

    def move(match):
        vector = np.array([float(v) for v in match.group(3).split(",")]) + rng.normal(0, 0.005, 3)
        return f"{match.group(1)}{match.group(2)}[{', '.join(repr(float(v)) for v in vector)}]"

    text = re.sub(r"^(\s*)(platform_anchor = |base_anchor = )\[([^\]]*)\]", move,
                  robot_file.builtin_text(name), flags=re.M)
    path = tmp_path / "true.toml"
    path.write_text(text)
    return path


def test_calibrate_recovers_the_robot_and_writes_a_robot_file_every_command_accepts(tmp_path, rng, capsys):
    from cablesim.analysis.workspace import feasible_poses
    from cablesim.io.datafile import Run, write_run

    true = load_robot(perturbed_robot_file(tmp_path))
    poses = feasible_poses(load_robot("suspended8"), 40, rng, tilt=0.3)
    offsets = np.linspace(-0.01, 0.01, 8)
    data = write_run(tmp_path / "measured.csv", Run(t=np.arange(40.0), poses=poses,
                                                    lengths=true.cable_lengths(poses) + offsets))
    out = tmp_path / "cal"
    assert main(["calibrate", "--robot", "suspended8", "--data", str(data), "--out", str(out)]) == 0
    calibrated = load_robot(out / "calibrated.toml")
    np.testing.assert_allclose(calibrated.base_anchors, true.base_anchors, rtol=0, atol=1e-9)
    np.testing.assert_allclose(calibrated.platform_anchors, true.platform_anchors, rtol=0, atol=1e-9)
    summary = json.loads((out / "summary.json").read_text())
    np.testing.assert_allclose(summary["estimates"]["length_offsets"]["value"], offsets, atol=1e-9)
    assert summary["rms_before_m"] > 1e-3 and summary["rms_after_m"] < 1e-12
    assert summary["unidentifiable"] == [] and summary["rank"] == 56
    assert len(summary["estimates"]["base_anchors"]["std"]) == 8
    assert_png(out / "residuals.png")
    text = (out / "calibrated.toml").read_text()
    assert text.startswith("# Calibrated by `cablesim calibrate`") and "# Encoder zero offsets" in text
    np.testing.assert_array_equal(load_robot(out / "robot.toml").base_anchors,
                                  load_robot("suspended8").base_anchors)  # the robot as given
    # the estimates are printed, each with its correction and σ (issue 18)
    printed = capsys.readouterr().out
    rows = {line.split()[0]: line for line in printed.splitlines()
            if line[:1] in "bao" and line[1:2].isdigit()}
    assert "correction ± σ (mm)" in printed and len(rows) == 24
    assert "-10 ± " in rows["o1"] and "+10 ± " in rows["o8"]
    assert main(["show", "--robot", str(out / "calibrated.toml"), "--out", str(tmp_path / "view")]) == 0
    capsys.readouterr()

    selfcal = tmp_path / "selfcal"
    assert main(["calibrate", "--robot", "suspended8", "--data", str(data), "--self-calibrate",
                 "--out", str(selfcal)]) == 0
    printed = capsys.readouterr().out
    assert printed.count("not identifiable: the world frame") == 6
    assert printed.count("not identifiable: the body frame") == 6


@pytest.mark.slow
def test_calibrate_from_a_simulated_recording(tmp_path):
    true = perturbed_robot_file(tmp_path)
    sim = tmp_path / "sim"
    assert main(["simulate", "--robot", str(true), "--controller", "slotine-li", "--duration", "2",
                 "--record", "run.csv", "--length-noise", "1e-4", "--out", str(sim)]) == 0
    out = tmp_path / "cal"
    assert main(["calibrate", "--robot", "suspended8", "--data", str(sim / "run.csv"),
                 "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["rms_after_m"] < 1.1e-4 < 1e-3 < summary["rms_before_m"]  # down to the noise


@pytest.mark.parametrize(("case", "message"), [
    ("no poses", "has no poses columns"),
    ("cables", "has 2 cables in its tension or length columns, the robot has 8"),
    ("estimate", "--estimate must list some of base_anchors"),
    ("out holds the data", "an input of this run"),
])
def test_calibrate_refuses_bad_input(tmp_path, capsys, case, message):
    from cablesim.io.datafile import Run, write_run

    folder = tmp_path / "data"
    if case == "out holds the data":  # a folder cablesim wrote, which it could replace
        folder.mkdir()
    lengths = np.ones((3, 2 if case == "cables" else 8))
    poses = None if case == "no poses" else np.zeros((3, 6))
    data = write_run(folder / "run.csv", Run(t=np.arange(3.0), poses=poses, lengths=lengths))
    if case == "out holds the data":
        seal(folder, {"command": "an earlier run"})
    out = folder if case == "out holds the data" else tmp_path / "cal"
    args = ["calibrate", "--robot", "suspended8", "--data", str(data), "--out", str(out)]
    if case == "estimate":
        args += ["--estimate", "anchors"]
    assert main(args) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "cal").exists()


@pytest.mark.compiler
def test_simulate_animates_the_run_with_cables_coloured_by_tension(tmp_path, capsys):
    from PIL import Image

    out = tmp_path / "anim"
    assert main(["simulate", "--controller", "adaptive", "--duration", "0.01", "--animate", "run.gif",
                 "--out", str(out)]) == 0
    with Image.open(out / "run.gif") as movie:
        assert movie.n_frames == 11  # one frame per sample of this short run
        first = np.asarray(movie.convert("RGB"))
        movie.seek(movie.n_frames - 1)
        assert first.shape[0] > 300 and first.std() > 10  # a picture, not a blank frame
    for bad in ("../run.gif", "run.png"):
        assert main(["simulate", "--controller", "adaptive", "--duration", "0.01", "--animate", bad,
                     "--out", str(tmp_path / "bad")]) == 2
        assert "--animate must be a plain file name" in capsys.readouterr().err
    assert not (tmp_path / "bad").exists()


def test_an_animation_needs_matching_samples():
    from cablesim.report.scene import animate_run

    robot = load_robot()
    with pytest.raises(ValueError, match="same samples"):
        animate_run(robot, np.zeros(3), np.zeros((3, 6)), np.zeros((2, 6)), "x.gif")


def test_calibration_poses_writes_poses_that_calibrate_cleanly(tmp_path, capsys):
    """Issue 18: a pose designer beside `excite`; its file, once lengths are measured at the
    poses, calibrates without a warning."""
    from cablesim.io.datafile import Run, write_run

    out = tmp_path / "design"
    assert main(["calibration-poses", "--robot", "suspended8", "--count", "24", "--candidates", "300",
                 "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    summary = json.loads((out / "summary.json").read_text())
    assert summary["condition_number"] < summary["random_condition_number"]
    assert f"condition number of the scaled calibration Jacobian {summary['condition_number']:.4g}" in printed
    design = read_run(out / "poses.csv", require=["poses"])
    assert design.poses.shape == (24, 6) and design.lengths is None
    true = load_robot(perturbed_robot_file(tmp_path))
    rng = np.random.default_rng(2)
    lengths = true.cable_lengths(design.poses) + rng.normal(0, 1e-4, (24, 8))
    measured = write_run(tmp_path / "measured.csv", Run(t=design.t, poses=design.poses, lengths=lengths))
    assert main(["calibrate", "--robot", "suspended8", "--data", str(measured),
                 "--out", str(tmp_path / "c")]) == 0
    captured = capsys.readouterr()
    assert "warning" not in captured.err and "weakly determined" not in captured.out
    for bad, message in ((["--count", "3"], "count must be an integer of at least 7 poses"),
                         (["--count", "20", "--tilt", "95"], "--tilt must be an angle in degrees")):
        assert main(["calibration-poses", "--robot", "suspended8", *bad, "--out", str(tmp_path / "x")]) == 2
        assert message in capsys.readouterr().err


def small_box_data(tmp_path, count: int, seed: int = 4):
    """Lengths (and poses) of the perturbed suspended8 with 1e-4 m of encoder noise at
    ``count`` poses within a few cm and half a degree of its home: poses that cannot
    resolve 5 mm anchor errors (issue 18)."""
    from cablesim.io.datafile import Run, write_run

    rng = np.random.default_rng(seed)
    true = load_robot(perturbed_robot_file(tmp_path))
    home = np.array([0.0, 0.0, 1.5, 0.0, 0.0, 0.0])
    poses = home + rng.uniform(-1, 1, (count, 6)) * [0.03, 0.03, 0.03, 0.01, 0.01, 0.01]
    lengths = true.cable_lengths(poses) + np.linspace(-0.01, 0.01, 8) + rng.normal(0, 1e-4, (count, 8))
    return write_run(tmp_path / "small-box.csv", Run(t=np.arange(float(count)), poses=poses, lengths=lengths))


def test_calibrate_names_the_weak_combinations_and_their_sigma(tmp_path, capsys):
    """Issue 18: rank 56 of 56 was printed for poses that cannot resolve the anchors; the
    command prints each weak combination of parameters with its σ, and warns."""
    from cablesim.identification.calibration import calibrate

    data = small_box_data(tmp_path, 40)
    out = tmp_path / "c"
    assert main(["calibrate", "--robot", "suspended8", "--data", str(data), "--out", str(out)]) == 0
    captured = capsys.readouterr()
    measured = read_run(data)
    weak = calibrate(load_robot("suspended8"), measured.poses, measured.lengths).weak
    printed = [re.fullmatch(r"weakly determined: (.+) \(σ ([0-9.e+]+) (m|mm)\)", line.strip())
               for line in captured.out.splitlines() if "weakly determined" in line]
    assert len(weak) == 6 and len(printed) == 6 and all(printed)
    for w, line in zip(weak, printed, strict=True):  # the weakest first, each in m or mm
        assert line[1] == w["combination"] and ("·b" in line[1] or "·a" in line[1])  # parameters named
        assert float(line[2]) * {"m": 1.0, "mm": 1e-3}[line[3]] == pytest.approx(w["std"], rel=5e-3)
    assert "corrections are smaller than their own σ" in captured.err
    summary = json.loads((out / "summary.json").read_text())
    assert [w["combination"] for w in summary["weak_combinations"]] == [w["combination"] for w in weak]


def test_self_calibration_warns_when_its_sigma_exceeds_the_corrections(tmp_path, capsys):
    """The same warning from --self-calibrate: 12 poses of a small box, the encoder offsets
    estimated with the poses (8 + 72 unknowns, to stay quick); the warning counts the 8
    offsets, not the estimated poses."""
    data = small_box_data(tmp_path, 12)
    assert main(["calibrate", "--robot", "suspended8", "--data", str(data), "--self-calibrate",
                 "--estimate", "length_offsets", "--out", str(tmp_path / "c")]) == 0
    captured = capsys.readouterr()
    assert "8 of 8 corrections are smaller than their own σ" in captured.err
    assert "self-calibration of suspended8 from 12 poses" in captured.out
    assert "weakly determined: " in captured.out
    summary = json.loads((tmp_path / "c" / "summary.json").read_text())
    assert summary["self_calibration"] and len(summary["warnings"]) == 1
