"""Issue 25, round three: inputs, folders, resources, option parsing and the Dask
connection, from the command line.

Every case builds its robot files, data files, specs and folder trees in ``tmp_path``
(a FIFO stands in for a pipe, a device node made there for /dev/zero), runs the command,
and checks the exit code, the first line of the message and every file's bytes of the
whole tree before and after. Markers of "earlier results" are written here by hand in
the documented layout (``files``: name -> bytes and SHA-256), not by the code under test.
A run that could hang without its fix runs in a subprocess or a thread with a deadline.
"""

from __future__ import annotations

import hashlib
import json
import os
import signal
import socket
import stat
import subprocess
import sys
import threading
import time
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from cablesim.cli import main
from cablesim.experiments import sweep as experiment
from cablesim.io import datafile

MARKER = "cablesim-run.json"
SIMULATE = ["simulate", "--controller", "inverse-dynamics", "--estimate", "table1", "--duration", "0.02"]
DEFAULT = (resources.files("cablesim") / "robots" / "default.toml").read_text(encoding="utf-8")
SPEC = ('robot = "{robot}"\ncontrollers = ["adaptive"]\nruns = 2\nduration = 0.02\n'
        '[vary]\n"platform.mass" = {{ uniform = [14.0, 16.0] }}\n')


# ------------------------------------------------------------------------ helpers
def snapshot(root: Path) -> dict[str, bytes | str]:
    """Every path below root with its bytes (files), target (links) or kind."""
    state: dict[str, bytes | str] = {}
    for path in sorted(root.rglob("*")):
        key = str(path.relative_to(root))
        mode = path.lstat().st_mode
        if stat.S_ISLNK(mode):
            state[key] = f"link -> {os.readlink(path)}"
        elif stat.S_ISREG(mode):
            state[key] = path.read_bytes()
        elif stat.S_ISDIR(mode):
            state[key] = "dir"
        else:
            state[key] = f"special {stat.S_IFMT(mode):o}"
    return state


def sealed(folder: Path, files: dict[str, bytes]) -> Path:
    """A folder as cablesim leaves it: ``files`` and a marker listing each with its size
    and SHA-256 (written here, by the format docs describe)."""
    folder.mkdir(parents=True, exist_ok=True)
    for name, data in files.items():
        (folder / name).write_bytes(data)
    listing = {name: {"bytes": len(data), "sha256": hashlib.sha256(data).hexdigest()}
               for name, data in files.items()}
    (folder / MARKER).write_text(json.dumps({"format_version": 2, "command": "cablesim (earlier)",
                                             "files": listing}))
    return folder


def first_line(capsys) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err, err
    return err.strip().splitlines()[0]


def refused(args: list[str], capsys) -> str:
    """The first line of the message of a run that must be refused with exit status 2."""
    code = main(args)
    line = first_line(capsys)
    assert code == 2, line
    return line


@pytest.fixture
def work(tmp_path, monkeypatch):
    """tmp_path as the working directory, HOME inside it (the compiled engine's cache
    stays where it is, outside the snapshots)."""
    monkeypatch.setenv("XDG_CACHE_HOME", os.environ.get("XDG_CACHE_HOME", str(Path.home() / ".cache")))
    home = tmp_path.parent / f"{tmp_path.name}-home"
    home.mkdir()
    monkeypatch.setenv("HOME", str(home))
    monkeypatch.chdir(tmp_path)
    return tmp_path


def trajectory_csv(path: Path) -> bytes:
    """A trajectory file: the default robot holding still at its home pose for 1 s."""
    t = np.linspace(0.0, 1.0, 11)
    poses = np.tile([0.0, 0.0, 1.0, 0.0, 0.0, 0.0], (t.size, 1))
    datafile.write_run(path, datafile.Run(t=t, poses=poses))
    return path.read_bytes()


def robot_with_trajectory_file(folder: Path, name: str = "my.toml", file: str = "exc/excitation.csv") -> Path:
    head, rest = DEFAULT.split("[trajectory]")
    tail = rest.split("[wrench_box]")[1]
    path = folder / name
    path.write_text(f'{head}[trajectory]\nkind = "file"\nfile = "{file}"\n\n[wrench_box]{tail}')
    return path


class Deadline(BaseException):
    """Raised by SIGALRM in the test's main thread when a call overstays."""


def with_deadline(seconds: float, call, *args):
    """call(*args), failing the test if it has not returned within ``seconds`` (SIGALRM
    interrupts whatever the main thread waits on: a socket, a lock, Dask's event loop)."""

    def expire(signum, frame):
        raise Deadline(f"still running after {seconds} s")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        return call(*args)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


# ------------------------------------------------------ inputs named inside inputs
def _exc_tree(work: Path) -> None:
    """exc/: an excitation folder as `cablesim excite` leaves it, whose excitation.csv
    the robot file my.toml follows."""
    exc = work / "exc"
    exc.mkdir()
    data = trajectory_csv(exc / "excitation.csv")
    sealed(exc, {"excitation.csv": data, "summary.json": b"{}\n"})
    robot_with_trajectory_file(work)


def test_simulate_refuses_out_holding_the_robot_files_trajectory(work, capsys):
    _exc_tree(work)
    before = snapshot(work)
    line = refused([*SIMULATE, "--robot", "my.toml", "--out", "exc"], capsys)
    assert line.startswith("cablesim: refusing to write results to 'exc': it holds")
    assert "excitation.csv" in line
    assert "an input of this run" in line
    assert snapshot(work) == before


def test_identify_refuses_out_holding_the_robot_files_trajectory(work, capsys):
    _exc_tree(work)
    (work / "run.csv").write_text("t,x,y,z,theta1,theta2,theta3,u1,u2,u3,u4,u5,u6\n"
                                  + "".join(f"{k / 100},0,0,1,0,0,0,50,50,50,50,50,50\n" for k in range(50)))
    before = snapshot(work)
    line = refused(["identify", "--robot", "my.toml", "--data", "run.csv", "--out", "exc"], capsys)
    assert "excitation.csv" in line and "an input of this run" in line
    assert snapshot(work) == before


def test_sweep_refuses_out_holding_its_robots_trajectory(work, capsys):
    _exc_tree(work)
    (work / "spec.toml").write_text(SPEC.format(robot="my.toml"))
    before = snapshot(work)
    line = refused(["sweep", "spec.toml", "--out", "exc"], capsys)
    assert "excitation.csv" in line and "an input of this run" in line
    assert snapshot(work) == before


def test_sweep_refuses_out_holding_its_robot_file(work, capsys):
    folder = sealed(work / "robots", {"r.toml": DEFAULT.encode()})
    (work / "spec.toml").write_text(SPEC.format(robot="robots/r.toml"))
    before = snapshot(work)
    line = refused(["sweep", "spec.toml", "--out", str(folder)], capsys)
    assert "r.toml" in line and "an input of this run" in line
    assert snapshot(work) == before


# ---------------------------------------------------------------- replay
@pytest.mark.compiler
def test_replay_never_replaces_the_sweeps_results(work, capsys, monkeypatch):
    (work / "spec.toml").write_text(SPEC.format(robot="default"))
    sealed(work / "study", {"rows.parquet": b"PAR1 rows of 2 runs PAR1", "summary.json": b"{}\n",
                            "robot.toml": DEFAULT.encode()})
    before = snapshot(work)
    line = refused(["sweep", "spec.toml", "--out", "study", "--replay", "1"], capsys)
    assert line == ("cablesim: refusing to write the replay to 'study': it holds the results of a sweep "
                    "(rows.parquet), which one run would replace; write the replay elsewhere, e.g. "
                    "--out replay-1")
    assert snapshot(work) == before
    # elsewhere it runs
    assert main(["sweep", "spec.toml", "--out", "replay-1", "--replay", "1"]) == 0
    assert (work / "replay-1" / "summary.json").is_file()
    assert {k: v for k, v in snapshot(work).items() if not k.startswith("replay-1")} == before


# ------------------------------------------------------------- the marker
def test_a_users_file_beside_the_results_is_kept_and_named(work, capsys):
    sealed(work / "run", {"run.csv": b"t,x\n0,1\n", "summary.json": b"{}\n"})
    (work / "run" / "analysis.ipynb").write_text('{"cells": []}')
    before = snapshot(work)
    line = refused([*SIMULATE, "--out", "run"], capsys)
    assert line == ("cablesim: refusing to write results to 'run': it holds 'analysis.ipynb', which "
                    "cablesim did not write there; choose a new folder name, or move those files out "
                    "of it yourself")
    assert snapshot(work) == before


def test_a_users_file_in_a_subfolder_is_named_too(work, capsys):
    sealed(work / "run", {"summary.json": b"{}\n"})
    (work / "run" / "notes").mkdir()
    (work / "run" / "notes" / "todo.md").write_text("check run 3")
    before = snapshot(work)
    line = refused([*SIMULATE, "--out", "run"], capsys)
    assert "'notes/todo.md'" in line
    assert snapshot(work) == before


def test_a_changed_result_file_is_not_replaced(work, capsys):
    sealed(work / "run", {"summary.json": b"{}\n", "tracking.png": b"png"})
    (work / "run" / "summary.json").write_text('{"my": "edit"}')
    before = snapshot(work)
    line = refused([*SIMULATE, "--out", "run"], capsys)
    assert line.startswith("cablesim: refusing to write results to 'run': 'summary.json' changed since "
                           "cablesim wrote it")
    assert snapshot(work) == before


@pytest.mark.parametrize("marker", [b"", b"{}", b"{not json", b'{"files": ["summary.json"]}',
                                    b'{"files": {"summary.json": {"bytes": "3"}}}', b"\xff\xfe"])
def test_a_marker_that_does_not_parse_or_list_files_is_not_cablesims(work, capsys, marker):
    folder = work / "mine"
    folder.mkdir()
    (folder / MARKER).write_bytes(marker)
    (folder / "thesis.tex").write_text("\\chapter{results}")
    before = snapshot(work)
    line = refused([*SIMULATE, "--out", "mine"], capsys)
    assert line.startswith(f"cablesim: refusing to write results to 'mine': its {MARKER} is not one "
                           "cablesim wrote")
    assert snapshot(work) == before


@pytest.mark.compiler
def test_the_marker_lists_every_file_written_with_its_size_and_hash(work, capsys):
    assert main([*SIMULATE, "--record", "run.csv", "--out", "run"]) == 0
    capsys.readouterr()
    files = json.loads((work / "run" / MARKER).read_text())["files"]
    written = {p.name: p.read_bytes() for p in (work / "run").iterdir() if p.name != MARKER}
    assert set(files) == set(written) >= {"run.csv", "summary.json", "robot.toml", "tracking.png"}
    for name, data in written.items():
        assert files[name] == {"bytes": len(data), "sha256": hashlib.sha256(data).hexdigest()}
    assert main([*SIMULATE, "--out", "run"]) == 0  # its own folder, as written: replaced
    assert not (work / "run" / "run.csv").exists()


# -------------------------------------------------------- resources
def test_workers_above_the_cores_are_refused_before_any_process(work, capsys, monkeypatch):
    import distributed

    def no_cluster(*args, **kwargs):
        raise AssertionError("a cluster was started")

    monkeypatch.setattr(distributed, "LocalCluster", no_cluster)
    (work / "spec.toml").write_text(SPEC.format(robot="default"))
    before = snapshot(work)
    cores = experiment.available_cores()
    line = refused(["sweep", "spec.toml", "--out", "o", "--workers", "1000"], capsys)
    assert line == (f"cablesim: error: --workers must be between 1 and {cores} (the cores this process "
                    f"may use: one worker process per core), got 1000")
    assert snapshot(work) == before


def test_an_excitation_beyond_memory_is_refused_with_the_estimate(work, capsys, monkeypatch):
    from cablesim.cli import excite

    def no_design(*args, **kwargs):
        raise AssertionError("the design started")

    monkeypatch.setattr(excite, "design_excitation", no_design)
    before = snapshot(work)
    line = refused(["excite", "--duration", "1e6", "--out", "exc"], capsys)
    assert line.startswith("cablesim: error: an excitation of --duration 1e+06 s would need about ")
    assert "GiB of memory, more than the " in line and "design a shorter one" in line
    assert snapshot(work) == before


def _device(path: Path) -> Path:
    """A character device like /dev/zero (1, 5), made in tmp_path; skipped where the
    file system or the user may not make one."""
    try:
        os.mknod(path, 0o644 | stat.S_IFCHR, os.makedev(1, 5))
    except (PermissionError, OSError) as error:
        pytest.skip(f"cannot make a device node here: {error}")
    return path


# (arguments, the input's role in the message). FILE is replaced by the special file.
SPECIAL_INPUTS = {
    "robot": ([*SIMULATE, "--robot", "FILE", "--out", "o"], "robot file"),
    "trajectory": ([*SIMULATE, "--trajectory", "FILE", "--out", "o"], "data file"),
    "identify data": (["identify", "--data", "FILE", "--out", "o"], "data file"),
    "identify validate": (["identify", "--data", "good.csv", "--validate", "FILE", "--out", "o"],
                          "data file"),
    "calibrate data": (["calibrate", "--data", "FILE", "--out", "o"], "data file"),
    "sweep spec": (["sweep", "FILE", "--out", "o"], "sweep spec"),
    "spec's robot": (["sweep", "spec.toml", "--out", "o"], "robot file"),
    "check": (["check", "FILE"], "robot file"),
}


def _special_tree(work: Path, kind: str) -> Path:
    special = work / "special"
    if kind == "fifo":
        os.mkfifo(special)
    else:
        _device(special)
    (work / "spec.toml").write_text(SPEC.format(robot="special"))
    (work / "good.csv").write_text("t,x,y,z,theta1,theta2,theta3,u1,u2,u3,u4,u5,u6\n"
                                   + "".join(f"{k / 100},0,0,1,0,0,0,50,50,50,50,50,50\n" for k in range(50)))
    return special


@pytest.mark.parametrize("case", list(SPECIAL_INPUTS))
@pytest.mark.parametrize("kind", ["fifo", "device"])
def test_a_fifo_or_a_device_as_input_is_refused_before_reading(work, kind, case):
    """In a subprocess with a deadline: without the fix a FIFO blocks for ever and a device
    is read until memory runs out (the subprocess's address space is limited to 4 GB)."""
    special = _special_tree(work, kind)
    args, role = SPECIAL_INPUTS[case]
    before = snapshot(work)
    code = ("import resource, sys; resource.setrlimit(resource.RLIMIT_AS, (4 << 30, 4 << 30)); "
            "from cablesim.cli import main; sys.exit(main(sys.argv[1:]))")
    proc = subprocess.run([sys.executable, "-c", code, *(a.replace("FILE", "special") for a in args)],
                          cwd=work, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    what = "a FIFO (named pipe)" if kind == "fifo" else "a device"
    assert f"is {what}, not a {role}" in proc.stderr, proc.stderr
    assert proc.stderr.splitlines()[0].startswith(("cablesim: error: special", "cablesim: error: spec.toml",
                                                   f"cablesim: error: {special}"))
    assert snapshot(work) == before


def test_a_data_file_beyond_memory_is_refused_before_reading(work, capsys, monkeypatch):
    from cablesim import memory

    monkeypatch.setattr(memory, "available_bytes", lambda: 1 << 20)
    with open(work / "huge.csv", "wb") as file:  # sparse: 16 MB that take no room
        file.write(b"t,x,y,z,theta1,theta2,theta3\n")
        file.truncate(16 << 20)
    before = snapshot(work)
    line = refused([*SIMULATE, "--trajectory", "huge.csv", "--out", "o"], capsys)
    assert line == ("cablesim: error: huge.csv: reading this data file (16.8 MB) would need about 0.125 GiB "
                    "of memory, more than the 0.000488 GiB this machine can spare; give a smaller file")
    assert snapshot(work) == before


def test_a_spec_larger_than_a_spec_is_refused(work, capsys):
    with open(work / "big.toml", "wb") as file:
        file.write(b'robot = "default"\n')
        file.truncate(2_000_000)
    before = snapshot(work)
    assert main(["sweep", "big.toml", "--out", "o"]) == 2
    err = capsys.readouterr().err
    assert err.splitlines() == ["cablesim: error: big.toml: 1 problem(s) in the sweep spec:",
                                "  - is 2 MB, larger than the 1 MB a sweep spec may have"]
    assert snapshot(work) == before


# -------------------------------------------------------------- Dask
class Server:
    """A TCP server on 127.0.0.1 that accepts connections, sends ``greeting`` (None:
    nothing, ever) and holds each connection open (or closes it, with ``hang_up``)."""

    def __init__(self, greeting: bytes | None, hang_up: bool = False) -> None:
        self.greeting, self.hang_up = greeting, hang_up
        self.socket = socket.create_server(("127.0.0.1", 0))
        self.port = self.socket.getsockname()[1]
        self.held: list[socket.socket] = []
        # close() may run while the thread is between accept and holding a connection:
        # the lock makes the thread close what it accepted after close(), or a connection
        # left unclosed surfaces as a ResourceWarning in some later test
        self.lock, self.closed = threading.Lock(), False
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    def _serve(self) -> None:
        while True:
            try:
                connection, _ = self.socket.accept()
            except OSError:
                return
            try:
                if self.greeting is not None:
                    connection.sendall(self.greeting)
            except OSError:
                pass
            with self.lock:
                if self.hang_up or self.closed:
                    connection.close()
                else:
                    self.held.append(connection)

    def close(self) -> None:
        with self.lock:
            self.closed = True
            try:  # wakes the thread's accept, which close alone does not on Linux
                self.socket.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
            self.socket.close()
            for connection in self.held:
                connection.close()
        self.thread.join(timeout=5)


@pytest.mark.parametrize("greeting, hang_up, why", [
    (None, False, "it accepted the connection but sent nothing within 2 s"),
    (b"HTTP/1.1 400 Bad Request\r\n\r\n", False, "its first bytes are no Dask message"),
    (b"\xff" * 64, False, "its first bytes are no Dask message"),
    ((12).to_bytes(8, "little") + b"\x00" * 12, False, "its first message is no Dask handshake"),
    ((40).to_bytes(8, "little") + b"\x00" * 12, False, "its greeting did not arrive within 2 s"),
    (b"\x05\x00", True, "it closed the connection without a greeting"),
])
def test_a_server_that_is_no_dask_scheduler_is_refused_in_time(work, capsys, monkeypatch, greeting, hang_up,
                                                               why):
    monkeypatch.setattr(experiment, "SCHEDULER_TIMEOUT_S", 2.0)
    listening = Server(greeting, hang_up)
    try:
        (work / "spec.toml").write_text(SPEC.format(robot="default"))
        before = snapshot(work)
        address = f"tcp://127.0.0.1:{listening.port}"
        start = time.monotonic()
        code = with_deadline(40.0, main, ["sweep", "spec.toml", "--out", "o", "--scheduler", address])
        line = first_line(capsys)
        assert code == 2, line
        assert line == (f"cablesim: error: --scheduler: {address} is not a Dask scheduler: {why}; give the "
                        "address `dask scheduler` prints (tcp://HOST:8786 by default)")
        assert time.monotonic() - start < 15
        assert snapshot(work) == before
    finally:
        listening.close()


@pytest.mark.parametrize("address", ["tls://127.0.0.1:8786", "ucx://127.0.0.1:8786", "inproc://127.0.0.1/1/2",
                                     "ws://127.0.0.1:8786"])
def test_other_protocols_are_refused_plainly(work, capsys, address):
    (work / "spec.toml").write_text(SPEC.format(robot="default"))
    before = snapshot(work)
    line = with_deadline(40.0, refused, ["sweep", "spec.toml", "--out", "o", "--scheduler", address], capsys)
    assert line == (f"cablesim: error: --scheduler: cablesim connects to a Dask scheduler over tcp:// only, "
                    f"got {address!r}; give tcp://HOST:PORT, as `dask scheduler` prints it")
    assert snapshot(work) == before


def test_a_real_schedulers_greeting_is_accepted(work):
    """The probe against a real (local, worker-less) scheduler: no false refusal."""
    from distributed import LocalCluster

    with LocalCluster(n_workers=0, host="127.0.0.1", dashboard_address="127.0.0.1:0") as local:
        experiment.check_address(local.scheduler_address, timeout=10.0)


# ------------------------------------------------------------ messages
@pytest.mark.parametrize("args, option", [
    (["excite", "--home", "-0.1,0,1,0,0,0", "--duration", "1e6"], "--home"),
    (["show", "--pose", "-0.1,0,1,0,0,-5"], "--pose"),
    (["workspace", "--orientation", "-5,0,0", "--resolution", "1"], "--orientation"),
])
def test_negative_pose_and_vector_values_are_values(work, capsys, monkeypatch, args, option):
    """Each reaches the command (the first check after parsing refuses it), instead of
    argparse's "expected one argument"."""
    from cablesim.cli import show

    def stop(text: str, *_robot):
        raise ValueError(f"parsed {text}")

    monkeypatch.setattr(show, "pose_option", stop)
    line = refused([*args, "--out", "o"], capsys)
    assert "expected one argument" not in line
    expected = {"--home": "cablesim: error: an excitation of --duration 1e+06 s would need about",
                "--pose": "cablesim: error: parsed -0.1,0,1,0,0,-5",
                "--orientation": "cablesim: error: --resolution must be at least 2"}[option]
    assert line.startswith(expected)
    assert sorted(p.name for p in work.iterdir()) == []


def test_a_negative_home_pose_is_used(work, capsys, monkeypatch):
    from cablesim.cli import excite

    seen = {}

    def design(robot, duration, home, **kwargs):
        seen["home"] = home
        raise ValueError("stop here")

    monkeypatch.setattr(excite, "design_excitation", design)
    assert main(["excite", "--home", "-0.1,0,1,0,0,-5", "--duration", "20", "--out", "e"]) == 2
    assert first_line(capsys) == "cablesim: error: stop here"
    np.testing.assert_allclose(seen["home"], [-0.1, 0, 1, 0, 0, np.radians(-5)])


@pytest.mark.parametrize("value", ["-5", "-inf"])
def test_a_negative_number_reaches_the_options_own_check(work, capsys, value):
    with pytest.raises(SystemExit) as stop:
        main(["excite", "--duration", value, "--out", "e"])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert f"argument --duration: expected a positive number of seconds, got '{value}'" in err


def test_mp4_without_ffmpeg_is_refused_before_the_run(work, capsys, monkeypatch):
    from matplotlib import animation

    from cablesim.cli import simulate

    def no_run(*args, **kwargs):
        raise AssertionError("the run started")

    monkeypatch.setattr(animation.FFMpegWriter, "isAvailable", classmethod(lambda cls: False))
    monkeypatch.setattr(simulate, "run_one", no_run)
    before = snapshot(work)
    line = refused([*SIMULATE, "--animate", "x.mp4", "--out", "o"], capsys)
    assert line == ("cablesim: error: --animate x.mp4: writing MP4 needs ffmpeg, which is not installed "
                    "(not on PATH); install it or write a .gif")
    assert snapshot(work) == before


def test_a_csv_error_is_said_as_the_data_files(work, capsys):
    (work / "long.csv").write_text("t,x,y,z,theta1,theta2,theta3\n0,0,0,1,0,0,\"" + "0" * 200_000 + "\"\n")
    (work / "data.csv").write_text("t,x,y,z,theta1,theta2,theta3,u1\n0,0,0,1,0,0,0,1\n1,0,0,1,0,0,0,\""
                                   + "1" * 140_000 + "\"\n")
    before = snapshot(work)
    line = refused([*SIMULATE, "--trajectory", "long.csv", "--out", "o"], capsys)
    assert line == ("cablesim: error: long.csv, line 2: is not a CSV data file here (field larger than "
                    "field limit (131072))")
    line = refused(["identify", "--data", "data.csv", "--out", "o"], capsys)
    assert line == ("cablesim: error: data.csv, line 3: is not a CSV data file here (field larger than "
                    "field limit (131072))")
    assert snapshot(work) == before


def _recorded(work: Path) -> Path:
    t = np.arange(0.0, 1.0, 0.01)
    poses = np.tile([0.0, 0.0, 1.0, 0.0, 0.0, 0.0], (t.size, 1))
    datafile.write_run(work / "run.csv", datafile.Run(t=t, poses=poses, tensions=np.full((t.size, 6), 50.0),
                                                      lengths=np.ones((t.size, 6))))
    return work / "run.csv"


@pytest.mark.parametrize("cutoff", ["1e6", "0", "nan"])
def test_identify_cutoff_is_named_as_the_option(work, capsys, cutoff):
    _recorded(work)
    before = snapshot(work)
    line = refused(["identify", "--data", "run.csv", "--cutoff", cutoff, "--out", "o"], capsys)
    assert line == (f"cablesim: error: --cutoff must be a frequency above 0 and below 50 Hz (the Nyquist "
                    f"frequency of the samples of run.csv), got {float(cutoff):g} Hz")
    assert snapshot(work) == before


@pytest.mark.parametrize("noise", ["-1", "0", "nan"])
def test_calibrate_noise_is_named_as_the_option(work, capsys, noise):
    _recorded(work)
    before = snapshot(work)
    line = refused(["calibrate", "--data", "run.csv", "--noise", noise, "--out", "o"], capsys)
    assert line == ("cablesim: error: --noise must be a standard deviation of the lengths > 0 m, "
                    f"got {float(noise):g}")
    assert snapshot(work) == before


def test_a_locked_sweep_is_said_without_its_hidden_folder(work):
    target = work / "study"
    with experiment.Checkpoint(target, "0123456789abcdef"):
        with pytest.raises(ValueError) as error, experiment.Checkpoint(target, "0123456789abcdef"):
            pass
    message = str(error.value)
    assert message == (f"another sweep of this spec is writing {str(target)!r} (it holds the lock on the "
                       "runs done so far); wait for it to end")
    assert ".study" not in message


def test_an_imported_robot_file_that_does_not_read_back_is_named_as_itself(work, monkeypatch):
    """The importer's robot file is read back before it is put in place: a problem names
    the file asked for, not the hidden file it is staged in."""
    from cablesim.io import caspr, robot_file

    with pytest.raises(robot_file.RobotFileError) as error:
        caspr.write_robot_file(f"{caspr.MARKER}\nname = 1\n", work / "o.toml")
    first = str(error.value).splitlines()[0]
    assert first.startswith(f"{work / 'o.toml'}: ") and first.endswith(" problem(s) in the robot file:")
    assert ".partial" not in str(error.value)
    assert sorted(p.name for p in work.iterdir()) == []


@pytest.mark.compiler
def test_a_refused_runs_cause_is_the_message_without_pythons_class(work):
    """A run refused in cablesim's words (under g = 1000 m/s² the gains derived for
    Slotine-Li make dt = 1 ms unstable) keeps those words as its row's cause."""
    from cablesim.experiments.spec import load_spec

    (work / "spec.toml").write_text('robot = "default"\ncontrollers = ["slotine-li"]\nruns = 1\n'
                                    'duration = 0.02\n[set]\ngravity = 1000.0\n')
    row = experiment.run_row(load_spec(work / "spec.toml"), 0)
    assert row["status"] == "error"
    assert row["cause"].startswith("dt = 0.001 s is too long for RK4 on the fastest closed-loop mode of "
                                   "slotine-li"), row["cause"]


def test_a_sweep_whose_runs_do_not_fit_in_memory_is_refused_before_the_cluster(work, capsys, monkeypatch):
    import distributed

    def no_cluster(*args, **kwargs):
        raise AssertionError("a cluster was started")

    monkeypatch.setattr(distributed, "LocalCluster", no_cluster)
    (work / "spec.toml").write_text('robot = "default"\nruns = 2\nduration = 100000.0\n'
                                    '[vary]\n"platform.mass" = { uniform = [14.0, 16.0] }\n')
    before = snapshot(work)
    line = refused(["sweep", "spec.toml", "--out", "o", "--workers", "1"], capsys)
    assert line.startswith("cablesim: error: spec.toml: 1 run(s) at once of 100,000,001 steps each "
                           "(duration 100000 s at dt = 0.001 s) would need about ")
    assert line.endswith("shorten the spec's duration, raise its dt or use fewer --workers")
    assert snapshot(work) == before


@pytest.mark.parametrize("parameters, shown", [("3", "3"), ("false", "False"), ('"15"', "'15'"),
                                               ("{ mean = 15.0 }", "{'mean': 15.0}")])
def test_a_distribution_whose_parameters_are_no_list_is_refused(work, capsys, parameters, shown):
    """Found by tests/experiments/test_fuzz_sweepspec.py: `len()` of a number was a TypeError traceback."""
    (work / "spec.toml").write_text(f'robot = "default"\nruns = 2\n[vary]\n'
                                    f'"platform.mass" = {{ normal = {parameters} }}\n')
    before = snapshot(work)
    assert main(["sweep", "spec.toml", "--out", "o"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert err.splitlines() == ["cablesim: error: spec.toml: 1 problem(s) in the sweep spec:",
                                '  - vary."platform.mass": normal takes [mean, standard deviation] (finite '
                                f"numbers), got {shown}"]
    assert snapshot(work) == before
