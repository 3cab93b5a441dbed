"""`cablesim design`: the spec's every bad value named, the output folder (resume, another
spec refused, a folder cablesim did not write refused), the best design as a robot file that
`check` and `simulate` accept and that reads back as written, and Dask against serial."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from cablesim.cli import main
from cablesim.cli.design import table
from cablesim.experiments import design as experiment
from cablesim.experiments.design import DesignSpecError, load_design_spec
from cablesim.experiments.sweep import available_cores as experiment_cores
from cablesim.io import robot_file

SPEC = """
robot = "default"
objective = "min_margin"
payload = 2.0
[task]
min = [-0.3, -0.3, 0.8]
max = [0.3, 0.3, 1.2]
resolution = 3
[[base_regions]]
cables = [0, 1]
min = [-1.0, 2.0, 2.5]
max = [1.0, 2.6, 3.2]
[optimiser]
generations = 4
population = 2
seed = 1
tolerance = 0.0
"""


def write_spec(folder: Path, text: str = SPEC, name: str = "anchors.toml") -> Path:
    path = folder / name
    path.write_text(text)
    return path


def history(out: Path) -> dict:
    return json.loads((out / experiment.HISTORY_FILE).read_text())


@pytest.mark.parametrize("change, expected", [
    (("objective = \"min_margin\"", "objective = \"max_margin\""),
     "objective: expected one of feasible_fraction, min_margin, max_tension, got 'max_margin' "
     "(did you mean 'min_margin'?)"),
    (("payload = 2.0", "payload = -2.0"), "payload must be in [0, 1e+09] kg, got -2 kg"),
    (("resolution = 3", "resolution = 1"), "task.resolution: expected a whole number in [2, 100], got 1"),
    (("max = [0.3, 0.3, 1.2]", "max = [0.3, -0.4, 1.2]"), "task.min[1]: -0.3 m exceeds task.max[1] = -0.4 m"),
    (("cables = [0, 1]", "cables = [0, 6]"),
     "base_regions[0].cables: cable 6 does not exist; the robot has cables 0 to 5"),
    (("cables = [0, 1]", "cables = []"),
     "base_regions[0].cables: expected a non-empty list of cable numbers"),
    (("min = [-1.0, 2.0, 2.5]", "min = [-1.0, 2.5, 2.5]"),
     "base_regions[0]: cable 0's base anchor in the starting robot, [0.217889, 2.490487, 3.0] m, is outside "
     "the region (y = 2.49049 m, the region 2.5 to 2.6 m)"),
    (("min = [-1.0, 2.0, 2.5]", "min = [-1.0, 2.0]"), "base_regions[0].min: expected a list of 3 numbers"),
    (("generations = 4", "generations = 0"),
     "optimiser.generations: expected a whole number in [1, 10000], got 0"),
    (("population = 2", "population = 0"),
     "optimiser.population: expected a whole number in [1, 1000], got 0"),
    (("seed = 1", "seed = -1"),
     "optimiser.seed: expected a whole number in [0, 9223372036854775807], got -1"),
    (("tolerance = 0.0", "tolerance = -1.0"), "optimiser.tolerance must be in [0, inf), got -1"),
    (("[optimiser]", "[optimizer]"), "optimizer: unknown table at the top level; did you mean 'optimiser'?"),
    (("robot = \"default\"", "robot = \"no-such-robot.toml\""), "not a readable robot file, nor a built-in"),
    (("resolution = 3", "resolution = 3\norientations = [[0, 90, 0]]"),
     "task.orientations[0]: θ2 = 90° is at or beyond the Euler-angle singularity"),
    (("resolution = 3", "resolution = 3\norientations = [[0, 0]]"),
     "task.orientations[0]: expected a list of 3 numbers"),
    (("payload = 2.0", "payload = 2.0\ninterference_free = \"yes\""),
     "interference_free: expected true or false, got a string 'yes'"),
])
def test_every_bad_value_is_named(tmp_path, capsys, change, expected):
    text = SPEC
    for old, new in zip(change[::2], change[1::2], strict=True):
        text = text.replace(old, new)
    spec = write_spec(tmp_path, text)
    with pytest.raises(DesignSpecError) as caught:
        load_design_spec(spec)
    assert expected in str(caught.value)
    assert main(["design", str(spec), "--out", str(tmp_path / "out"), "--serial"]) == 2
    err = capsys.readouterr().err
    assert expected in err and "Traceback" not in err and err.startswith("cablesim: error:")
    assert not (tmp_path / "out").exists()


def test_no_task_and_a_missing_spec(tmp_path):
    with pytest.raises(DesignSpecError, match="task: missing table"):
        load_design_spec(write_spec(tmp_path, 'robot = "default"\n'))
    with pytest.raises(DesignSpecError, match="no-such.toml"):
        load_design_spec(tmp_path / "no-such.toml")


@pytest.fixture(scope="module")
def designed(tmp_path_factory):
    """The spec designed serially, figures and all."""
    folder = tmp_path_factory.mktemp("design")
    spec = write_spec(folder)
    out = folder / "out"
    assert main(["design", str(spec), "--out", str(out), "--serial"]) == 0
    return spec, out


def test_the_design_folder(designed, capsys):
    spec, out = designed
    names = {p.name for p in out.iterdir()}
    assert names == {"cablesim-run.json", "robot.toml", "design.toml", "history.json", "summary.json",
                     "objective.png", "workspace.png"}
    summary = json.loads((out / "summary.json").read_text())
    assert summary["figures"] == ["objective.png", "workspace.png"]
    assert summary["best"]["objective"] >= summary["start"]["objective"]  # never worse
    assert summary["generations"] == 4 and summary["evaluations"] == 5 * 12  # 2 per variable × 6
    assert [g["generation"] for g in history(out)["state"]["history"]] == [0, 1, 2, 3, 4]
    assert summary["interference_free"] is True and summary["spec"]["interference_free"] is True
    for name in ("start", "best"):  # the default robot's cables stay apart, its closest pair named
        found = summary[name]["interference"]
        assert found["free"] and found["interfering_poses"] == 0 and found["clearance_m"] > 0
        assert found["where"].startswith("cables ") and len(found["pose"]) == 6
    text = table(summary)
    assert "interfering task poses" in text and "start: free, closest cables" in text


def test_the_robot_files_diameter_and_shape_and_the_switch(tmp_path):
    """The constraint takes the robot file's [all_cables] diameter and [platform] shape;
    interference_free = false turns it off and is another spec (another digest)."""
    text = robot_file.builtin_text("default").replace("diameter = 0.004", "diameter = 0.01")
    text = text.replace("#   shape = [[0.5, 0.0, 0.1]", "shape = [[0.5, 0.0, 0.1]", 1)
    (tmp_path / "r.toml").write_text(text)
    on = load_design_spec(write_spec(tmp_path, SPEC.replace('robot = "default"', 'robot = "r.toml"')))
    assert on.problem.interference_free and on.problem.cable_diameter == 0.01
    assert on.problem.platform_shape is not None and on.problem.platform_shape.vertices.shape == (4, 3)
    off = load_design_spec(write_spec(tmp_path, SPEC.replace('robot = "default"', 'robot = "r.toml"')
                                      .replace("payload = 2.0", "payload = 2.0\ninterference_free = false"),
                                      "off.toml"))
    assert not off.problem.interference_free and off.digest() != on.digest()
    assert off.describe()["interference_free"] is False


def test_the_written_design_reads_back_and_check_accepts_it(designed, capsys):
    spec, out = designed
    written = robot_file.load(out / "design.toml")
    loaded = load_design_spec(spec)
    state = experiment.DesignState.from_json(history(out)["state"])
    summary = json.loads((out / "summary.json").read_text())
    best = np.array([v["best_m"] for v in summary["variables"]])
    np.testing.assert_array_equal(written.robot.base_anchors[:2].ravel(), best)  # exactly, through TOML
    np.testing.assert_array_equal(written.robot.base_anchors[2:], loaded.config.robot.base_anchors[2:])
    assert written.robot.params[0] == loaded.config.robot.params[0]  # without the payload
    assert written == experiment.design_config(loaded, experiment.optimise(
        loaded.problem, generations=4, population=2, seed=1, tolerance=0.0, resume=state))
    assert main(["check", str(out / "design.toml")]) == 0
    assert ": ok" in capsys.readouterr().out


@pytest.mark.compiler
def test_simulate_follows_the_written_design(designed, tmp_path):
    spec, out = designed
    assert main(["simulate", "--robot", str(out / "design.toml"), "--controller", "adaptive", "--duration",
                 "0.2", "--no-figures", "--out", str(tmp_path / "run")]) == 0


def test_resume_after_a_stop_and_with_more_generations(tmp_path, monkeypatch, capsys):
    """Stopped after generation 2 (Ctrl-C), run again: as the straight run of 4, and raising
    generations to 6 goes on from 4."""
    spec = write_spec(tmp_path)
    straight = tmp_path / "straight"
    assert main(["design", str(spec), "--out", str(straight), "--serial", "--no-figures"]) == 0

    class Stop:
        def __init__(self, label: str) -> None:
            pass

        def __call__(self, fraction: float) -> None:
            if fraction >= 0.5:
                raise KeyboardInterrupt

    out = tmp_path / "out"
    monkeypatch.setattr("cablesim.cli.common.ProgressBar", Stop)
    assert main(["design", str(spec), "--out", str(out), "--serial", "--no-figures"]) == 130
    assert "2 of 4 generations are done and kept" in capsys.readouterr().err
    assert {p.name for p in out.iterdir()} == {"cablesim-run.json", "history.json"}
    assert history(out)["state"]["history"][-1]["generation"] == 2
    monkeypatch.undo()
    assert main(["design", str(spec), "--out", str(out), "--serial", "--no-figures"]) == 0
    assert history(out)["state"] == history(straight)["state"]
    assert main(["design", str(write_spec(tmp_path, SPEC.replace("generations = 4", "generations = 6"))),
                 "--out", str(out), "--serial", "--no-figures"]) == 0
    assert [g["evaluations"] for g in history(out)["state"]["history"]] == [12, 24, 36, 48, 60, 72, 84]


def test_another_spec_or_a_foreign_folder_is_refused(designed, tmp_path, capsys):
    spec, out = designed
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    other = write_spec(tmp_path, SPEC.replace("seed = 1", "seed = 2"))
    assert main(["design", str(other), "--out", str(out), "--serial"]) == 2
    err = capsys.readouterr().err
    assert "it holds the history of another design spec" in err and "Traceback" not in err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("mine")
    assert main(["design", str(spec), "--out", str(mine), "--serial"]) == 2
    assert "a folder that cablesim did not write" in capsys.readouterr().err
    assert (mine / "notes.txt").read_text() == "mine"


def test_the_options_exclude_each_other(designed, capsys):
    spec, out = designed
    assert main(["design", str(spec), "--out", str(out), "--serial", "--workers", "1"]) == 2
    assert "--serial and --workers exclude each other" in capsys.readouterr().err


def test_dask_evaluates_as_the_serial_run_does(designed, tmp_path):
    """A local cluster of 2 worker processes, one task per candidate: the same history."""
    spec, out = designed
    clustered = tmp_path / "clustered"
    workers = str(min(2, experiment_cores()))
    assert main(["design", str(spec), "--out", str(clustered), "--workers", workers, "--no-figures"]) == 0
    assert history(clustered)["state"] == history(out)["state"]


def test_a_robot_file_beside_the_spec(tmp_path, capsys):
    """A robot file named relative to the spec is read from there and is an input: a --out
    holding it is refused."""
    (tmp_path / "r8.toml").write_text(robot_file.builtin_text("suspended8"))
    text = (SPEC.replace('robot = "default"', 'robot = "r8.toml"')
            .replace("min = [-1.0, 2.0, 2.5]", "min = [2.0, 2.0, 2.5]").replace("max = [1.0, 2.6, 3.2]",
                                                                                  "max = [2.6, 2.6, 3.2]")
            .replace("generations = 4", "generations = 1"))
    spec = write_spec(tmp_path, text)
    loaded = load_design_spec(spec)
    assert loaded.robot == str((tmp_path / "r8.toml").resolve()) and loaded.config.robot.n_cables == 8
    assert main(["design", str(spec), "--out", str(tmp_path), "--serial"]) == 2
    assert "an input of this run" in capsys.readouterr().err
    assert main(["design", str(spec), "--out", str(tmp_path / "out"), "--serial", "--no-figures"]) == 0
    assert robot_file.load(tmp_path / "out" / "design.toml").robot.n_cables == 8
