"""Output folders never destroy what cablesim did not write (cablesim.io.output and the
command line). Every case runs inside a temporary folder, with stand-ins (a FIFO for a
device, a symlink, the working directory itself) instead of real system paths, and
checks that nothing outside the output folder changed."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from cablesim.cli import main
from cablesim.io.output import MARKER, OutputRefused, atomic_directory, check_target, seal

# A short run of each kind: every command writes through the same atomic folder.
SIMULATE = ["simulate", "--controller", "inverse-dynamics", "--estimate", "table1", "--duration", "0.02"]


def snapshot(root: Path) -> dict[str, bytes | str]:
    """Every path below root with its contents (files), target (links) or kind."""
    state: dict[str, bytes | str] = {}
    for path in sorted(root.rglob("*")):
        key = str(path.relative_to(root))
        if path.is_symlink():
            state[key] = f"link -> {os.readlink(path)}"
        elif path.is_fifo():
            state[key] = "fifo"
        elif path.is_file():
            state[key] = path.read_bytes()
        else:
            state[key] = "dir"
    return state


@pytest.fixture
def work(tmp_path, monkeypatch):
    """A working directory with a user's files in it, and HOME beside it (where caches
    may be written, so it stays out of the snapshots)."""
    work = tmp_path / "work"
    work.mkdir()
    (work / "notes.txt").write_text("a user's file\n")
    (work / "data").mkdir()
    (work / "data" / "measurements.csv").write_text("t,x\n0,1\n")
    (tmp_path / "home").mkdir()
    # Keep the compiled engine's cache where it is, or each run would compile anew.
    monkeypatch.setenv("XDG_CACHE_HOME", os.environ.get("XDG_CACHE_HOME", str(Path.home() / ".cache")))
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    monkeypatch.chdir(work)
    return work


def refused(args, capsys) -> str:
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    return err


@pytest.mark.parametrize("out, why", [
    (".", "working directory"),
    ("", "empty"),
    ("data/..", "working directory"),
    ("notes.txt", "not a folder"),
    ("data", "did not write"),
    ("../home", "home folder"),
])
def test_refuses_folders_it_did_not_write(work, capsys, out, why):
    before = snapshot(work)
    assert why in refused([*SIMULATE, "--out", out], capsys)
    assert snapshot(work) == before


def test_refuses_an_ancestor_of_the_working_directory(work, capsys, monkeypatch):
    monkeypatch.chdir(work / "data")
    before = snapshot(work)
    assert "ancestors" in refused([*SIMULATE, "--out", ".."], capsys)
    assert snapshot(work) == before


def test_refuses_a_device_like_file_and_a_symlink(work, capsys):
    os.mkfifo(work / "pipe")  # stands in for /dev/null: exists, is not a folder
    (work / "link").symlink_to(work / "data", target_is_directory=True)
    before = snapshot(work)
    assert "not a folder" in refused([*SIMULATE, "--out", "pipe"], capsys)
    assert "symbolic link" in refused([*SIMULATE, "--out", "link"], capsys)
    assert snapshot(work) == before


def test_refuses_the_folder_holding_the_robot_file(work, capsys):
    main(["robots", "--show", "default"])
    (work / "exp1").mkdir()
    (work / "exp1" / "r.toml").write_text(capsys.readouterr().out)
    before = snapshot(work)
    err = refused([*SIMULATE, "--robot", "exp1/r.toml", "--out", "exp1"], capsys)
    assert "exp1/r.toml" in err and "input" in err
    assert snapshot(work) == before


@pytest.mark.compiler
def test_replaces_only_its_own_folder_and_leaves_the_rest(work, capsys):
    before = snapshot(work)
    assert main([*SIMULATE, "--out", "run"]) == 0
    assert (work / "run" / MARKER).is_file() and (work / "run" / "summary.json").is_file()
    first = (work / "run" / MARKER).read_text()
    assert main([*SIMULATE, "--out", "run"]) == 0  # its own folder: replaced
    after = snapshot(work)
    assert {k: v for k, v in after.items() if not k.startswith("run")} == before
    assert not [p for p in work.iterdir() if p.name.startswith(".")]  # no staging left
    assert '"cablesim_version"' in first and '"command"' in first


@pytest.mark.compiler
def test_an_empty_folder_is_used(work):
    (work / "empty").mkdir()
    assert main([*SIMULATE, "--out", "empty"]) == 0
    assert (work / "empty" / MARKER).is_file()


@pytest.mark.parametrize("out, reason", [
    ("notes.txt/run", "is not a folder"),
    ("x" * 300, "too long"),
])
def test_file_system_errors_are_one_line(work, capsys, out, reason):
    before = snapshot(work)
    assert reason in refused([*SIMULATE, "--out", out], capsys)
    assert snapshot(work) == before


def test_a_failed_block_leaves_the_previous_results(work):
    (work / "old").mkdir()
    (work / "old" / "result.txt").write_text("previous")
    seal(work / "old", {"command": "an earlier run"})
    before = snapshot(work)
    with pytest.raises(RuntimeError), atomic_directory("old", {"command": "test"}) as staging:
        (staging / "half.txt").write_text("half")
        raise RuntimeError("the run failed")
    assert snapshot(work) == before


def test_stale_staging_of_dead_processes_is_removed_and_nothing_else(work):
    dead = work / ".run.partial-999999999-abc"  # above any pid: that process is gone
    alive = work / f".run.partial-{os.getpid()}-abc"
    other = work / ".run.partial-notes"  # not a staging name of ours
    for path in (dead, alive, other):
        path.mkdir()
    with atomic_directory("run", {"command": "test"}) as staging:
        (staging / "x").write_text("x")
    assert not dead.exists() and alive.exists() and other.exists()


def test_check_target_accepts_a_new_name(work):
    assert check_target("fresh") == work / "fresh"
    with pytest.raises(OutputRefused):
        check_target(".")


def _wait_for_staging(folder: Path, proc: subprocess.Popen, timeout: float = 120.0) -> None:
    deadline = time.monotonic() + timeout
    while not list(folder.glob(".out.partial-*")):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "the run never started writing"
        time.sleep(0.02)


@pytest.mark.compiler
@pytest.mark.parametrize("signum, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_an_interrupted_run_removes_its_staging_and_keeps_the_previous_results(work, signum, code):
    (work / "out").mkdir()
    (work / "out" / "result.txt").write_text("previous")
    seal(work / "out", {"command": "an earlier run"})
    before = snapshot(work)
    proc = subprocess.Popen(
        # The paper's five scenarios and seven figures keep writing into the staging folder
        # for seconds after it appears (an animation of 100 frames now takes under two): the
        # signal lands inside.
        [sys.executable, "-m", "cablesim", "reproduce", "--out", "out"],
        cwd=work, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        # as from a terminal: a test run started in the background (`make test &`, some CI)
        # passes SIGINT on ignored, and Python then never raises KeyboardInterrupt
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        _wait_for_staging(work, proc)
        proc.send_signal(signum)
        _, err = proc.communicate(timeout=300)
    finally:  # a run that outlives the test is ended, its pipes closed
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == code, err
    assert "interrupted; previous results untouched" in err and "Traceback" not in err
    assert snapshot(work) == before


def test_a_closed_pipe_ends_quietly(tmp_path):
    proc = subprocess.run(f"{sys.executable} -m cablesim robots | head -1", shell=True, cwd=tmp_path,
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and proc.stderr == "" and proc.stdout.count("\n") == 1


def test_every_whole_file_is_on_disk_before_its_name(tmp_path, monkeypatch):
    """A data file, a marked file and a sweep's checkpoint batch all go through one writer,
    which flushes the bytes to disk before renaming them into place (a crash right after the
    rename must not leave an empty file under the final name)."""
    import cablesim.io.output as output
    from cablesim.experiments.sweep import Checkpoint
    from cablesim.io import datafile

    events: list[str] = []
    real_fsync, real_replace = os.fsync, os.replace
    monkeypatch.setattr(output.os, "fsync", lambda fd: events.append("fsync") or real_fsync(fd))
    monkeypatch.setattr(output.os, "replace", lambda a, b: events.append(f"replace {Path(b).name}")
                        or real_replace(a, b))
    datafile.write_run(tmp_path / "run.csv", datafile.Run(t=np.arange(3.0), lengths=np.ones((3, 6))))
    output.write_marked_file("# mine\n", tmp_path / "note.txt", "# mine", "a test", "note")
    checkpoint = Checkpoint.__new__(Checkpoint)
    checkpoint.folder = tmp_path / "checkpoint"
    checkpoint.folder.mkdir()
    checkpoint.add([{"run": 0}])
    replaced = [e for e in events if e.startswith("replace")]
    assert [e.split()[1] for e in replaced][:2] == ["run.csv", "note.txt"] and len(replaced) == 3
    assert events == [step for name in replaced for step in ("fsync", name)]


@pytest.mark.compiler
@pytest.mark.parametrize("command", [[*SIMULATE, "--record", "run.csv"],
                                     ["workspace", "--resolution", "5", "--trajectory"]])
def test_every_file_a_command_keeps_is_renamed_into_place_whole(work, monkeypatch, command):
    """The data, the figures (drawn in forked processes), the robot file, summary.json and
    the marker of a results folder each go through the one atomic writer: on disk under a
    temporary name, then renamed (logged to a file, so that the forked figure writers'
    renames count too)."""
    import cablesim.io.output as output

    log = work.parent / "renamed.log"
    real_replace = os.replace

    def logged(source, target):
        with open(log, "a", encoding="utf-8") as file:
            file.write(f"{Path(target).name}\n")
        real_replace(source, target)

    monkeypatch.setattr(output.os, "replace", logged)
    assert main([*command, "--out", "results"]) == 0
    kept = set(os.listdir(work / "results"))
    assert {"summary.json", MARKER, "robot.toml"} <= kept and any(name.endswith(".png") for name in kept)
    assert any(name.endswith(".npz") for name in kept) or "run.csv" in kept
    assert kept <= set(log.read_text(encoding="utf-8").split())


def test_a_writer_that_fails_midway_leaves_the_file_as_it_was(tmp_path):
    import cablesim.io.output as output

    target = tmp_path / "rows.parquet"
    target.write_bytes(b"the previous rows")
    with pytest.raises(RuntimeError), output.atomic_file(target) as staging:
        assert staging.parent == tmp_path and staging.suffix == ".parquet"  # a writer going by suffix
        staging.write_bytes(b"half of the ro")
        raise RuntimeError("the writer failed")
    assert target.read_bytes() == b"the previous rows" and os.listdir(tmp_path) == ["rows.parquet"]


def test_a_figure_that_fails_to_render_leaves_no_png(tmp_path):
    from cablesim.report import plots

    figure = plots.new_figure((2.0, 2.0))
    figure.add_subplot().plot([0, 1], [0, 1])

    def fails(path, **options):
        Path(path).write_bytes(b"\x89PNG half")
        raise MemoryError("the renderer gave up")

    figure.savefig = fails  # type: ignore[method-assign]
    with pytest.raises(MemoryError):
        plots.save(figure, tmp_path / "figure.png")
    assert os.listdir(tmp_path) == []
