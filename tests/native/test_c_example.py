"""examples/c: the paper's adaptive law sampled at 1 kHz in a C program of its own over
cablesim's C loop functions, built with its own Makefile against a header written by
`cablesim export c`, and run for the whole scenario against cablesim.sim.simulator.simulate
with rate_hz = 1000 on the same robot file: every recorded sample to 1e-9.

Robots: the default (6 cables, the exact solve), suspended8 (8 cables, the closed-form
distribution), constrained8 (8 cables, QP), suspended8 over swivel pulleys, and suspended8
with its centre of mass off its reference point (the 10-parameter model). Every build
has -Wall -Wextra -Wpedantic -Werror; the sanitizer test builds the loop, the generated C
and the example with AddressSanitizer and UndefinedBehaviorSanitizer and runs them.
Skipped without a C compiler or make (and the sanitizer test without sanitizer support).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest
from machines import MACHINE_VARIANTS

import cablesim
from cablesim.control.laws import make_controller
from cablesim.io import export_c, robot_file
from cablesim.io.toml import toml_text
from cablesim.native.compiled import find_compiler
from cablesim.sim.simulator import simulate

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "c"
TOLERANCE = 1e-9
STRICT = "-O2 -std=c99 -Wall -Wextra -Wpedantic -Werror"
SANITIZERS = "-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer"

pytestmark = pytest.mark.skipif(find_compiler() is None or shutil.which("make") is None,
                                reason="no C compiler or no make: examples/c is not built or checked")


def _build(build: Path, robot_header: Path | None = None, cflags: str = STRICT, ldflags: str = "") -> Path:
    command = ["make", "-C", str(EXAMPLE), f"BUILD={build}", f"CC={find_compiler()}", f"CFLAGS={cflags}",
               f"LDFLAGS={ldflags}"]
    if robot_header is not None:
        command.append(f"ROBOT={robot_header}")
    result = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    return build / "closed_loop"


def pulley_robot(tmp_path: Path) -> Path:
    """suspended8 with a swivel pulley of 5 cm at every base anchor, the axis up its post."""
    text = robot_file.builtin_text("suspended8")
    data = tomllib.loads(text)
    lines = text.replace('name = "suspended8"', 'name = "suspended8-pulleys"', 1).splitlines()
    out, seen = [], 0
    for line in lines:
        out.append(line)
        if line.startswith("base_anchor"):
            axis = [0.0, 0.0, -1.0] if seen % 2 == 0 else [0.1, 0.0, -1.0]
            out += ["pulley_radius = 0.05", f"pulley_axis = {axis}"]
            seen += 1
    assert seen == len(data["cables"]) == 8
    path = tmp_path / "pulleys.toml"
    path.write_text("\n".join(out) + "\n")
    assert robot_file.load(path).robot.has_pulleys
    return path


def rho10_robot(tmp_path: Path) -> Path:
    """suspended8 with its centre of mass off the anchors' reference point (the 10-parameter
    model), its estimate and gains from cablesim.defaults."""
    lines, skip = [], False
    for line in robot_file.builtin_text("suspended8").splitlines():
        if line.startswith("["):
            skip = line.startswith(("[estimate]", "[control]"))
        if not skip:
            lines.append(line)
        if line == "mass = 15.0" and not skip:
            lines.append("center_of_mass = [0.0, 0.01, 0.03]")
    path = tmp_path / "rho10.toml"
    path.write_text("\n".join(lines) + "\n")
    assert robot_file.load(path).robot.model.size == 10
    return path


def linear_program_robot(method: str):
    """suspended8 distributing its tensions by the linear program ``method``."""
    def write(tmp_path: Path) -> Path:
        text = robot_file.builtin_text("suspended8")
        assert text.count('method = "closed-form"') == 1
        path = tmp_path / f"{method}.toml"
        path.write_text(text.replace('method = "closed-form"', f'method = "{method}"'))
        return path
    return write


def observer_robot(tmp_path: Path) -> Path:
    """The default robot with a 2 Hz disturbance observer (from Table 2, d̂ holds the weight
    the 1 kg estimate misses, then what its adaptation leaves), the inertia adapting at 10
    rather than 100: at 100 the sampled update of the inertia estimate with the observer has
    a mode that flips sign and grows about 2.7 times a step from 1.1 s (docs/model.md), which
    amplifies the C and Python trajectories' 1e-12 difference in their desired motion."""
    data = tomllib.loads(robot_file.builtin_text("default"))
    data["control"]["rate_hz"] = 1000.0
    data["control"]["observer"] = {"bandwidth_hz": 2.0}
    data["control"]["gamma_inv"] = [200.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0]
    path = tmp_path / "observer.toml"
    path.write_text(toml_text(data))
    assert robot_file.load(path).gains.observer.on
    return path


ROBOTS = {"observer": observer_robot, "pulleys": pulley_robot, "rho10": rho10_robot,
          "min-1-norm": linear_program_robot("min-1-norm"),
          "min-inf-norm": linear_program_robot("min-inf-norm")}


def _compare(csv: Path, robot: str | Path | None, duration: float | None = None) -> None:
    data = np.loadtxt(csv, delimiter=",", skiprows=1, ndmin=2)
    cfg = cablesim.load(robot)
    law = make_controller("adaptive", cfg.robot, cfg.estimate, cfg.gains, rate_hz=1000.0)
    result = simulate(cfg.robot, law, cfg.trajectory, duration=duration)
    n, p = cfg.robot.n_cables, cfg.robot.model.size
    assert data.shape == (len(result.times), 13 + n + p)
    columns = {"t": (0, result.times[:, None]), "q": (1, result.q), "qd": (7, result.qd),
               "tensions": (13, result.tensions), "estimate": (13 + n, result.estimate)}
    for name, (start, expected) in columns.items():
        actual = data[:, start:start + expected.shape[1]]
        scale = max(1.0, float(np.abs(expected).max()))
        error = float(np.abs(actual - expected).max())
        assert error <= TOLERANCE * scale, f"{cfg.robot.name}, {name}: C and Python differ by {error:.3g}"
    if duration is None:  # the scenario did something: the estimate learnt the mass
        mass = cfg.robot.params[0]
        assert abs(data[-1, 13 + n] - mass) < 1e-3 * mass < abs(data[0, 13 + n] - mass)


def test_default_robot_h_is_what_export_c_writes():
    """The committed header is the command's output for the default robot, not a copy by hand."""
    assert (EXAMPLE / "default_robot.h").read_text(encoding="utf-8") == export_c.header_text("default")


@pytest.mark.slow
@pytest.mark.parametrize("variant", MACHINE_VARIANTS, ids=list(MACHINE_VARIANTS))
def test_the_header_is_the_same_on_any_machine(variant):
    """Its gains come from a Lyapunov solve (LAPACK): under another BLAS kernel, thread count
    or SIMD path the command writes the committed bytes (with every digit of a double, the
    last ones differed under OpenBLAS's generic kernel)."""
    env = {**os.environ, **MACHINE_VARIANTS[variant]}
    code = ("import sys; from cablesim.io import export_c; "
            "sys.stdout.write(export_c.header_text('default'))")
    result = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                            timeout=300)
    if result.returncode != 0 and "NPY_DISABLE_CPU_FEATURES" in env:  # a feature this CPU lacks
        pytest.skip(result.stderr.strip().splitlines()[-1])
    assert result.returncode == 0, result.stderr
    assert result.stdout == (EXAMPLE / "default_robot.h").read_text(encoding="utf-8")


@pytest.mark.slow  # builds the program (about 5-20 s) and runs the scenario in Python too
def test_c_closed_loop_matches_the_simulator(tmp_path):
    program = _build(tmp_path)
    csv = tmp_path / "loop.csv"
    run = subprocess.run([str(program), str(csv)], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert "simulated 10.000 s" in run.stderr
    _compare(csv, None)


@pytest.mark.slow  # one build per robot (about 5-20 s each)
@pytest.mark.parametrize("robot", ["suspended8", "constrained8", "pulleys", "rho10", "min-1-norm",
                                   "min-inf-norm", "observer"])
def test_c_closed_loop_matches_the_simulator_on_other_robots(tmp_path, robot):
    path = ROBOTS[robot](tmp_path) if robot in ROBOTS else robot
    header = export_c.write_header(path, tmp_path / "robot.h")
    program = _build(tmp_path / "build", header)
    csv = tmp_path / "loop.csv"
    run = subprocess.run([str(program), str(csv)], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    _compare(csv, path)


def _sanitizers_work(tmp_path: Path) -> bool:
    source = tmp_path / "probe.c"
    source.write_text("int main(void) { return 0; }\n")
    probe = subprocess.run([find_compiler() or "cc", *SANITIZERS.split(), str(source), "-o",
                            str(tmp_path / "probe")], capture_output=True, text=True)
    return probe.returncode == 0 and subprocess.run([str(tmp_path / "probe")]).returncode == 0


@pytest.mark.slow  # builds with sanitizers (about 20 s per robot)
@pytest.mark.parametrize("robot", ["constrained8", "pulleys", "min-inf-norm"])
def test_c_loop_generated_c_and_example_under_address_and_undefined_sanitizers(tmp_path, robot):
    if not _sanitizers_work(tmp_path):
        pytest.skip(f"{find_compiler()} cannot build and run with {SANITIZERS}")
    path = ROBOTS[robot](tmp_path) if robot in ROBOTS else robot
    header = export_c.write_header(path, tmp_path / "robot.h")
    program = _build(tmp_path / "build", header, cflags=f"-O1 -g -std=c99 -Wall -Wextra -Wpedantic -Werror "
                     f"{SANITIZERS}", ldflags=SANITIZERS)
    csv = tmp_path / "loop.csv"
    env = {**os.environ, "ASAN_OPTIONS": "detect_leaks=1:abort_on_error=0",
           "UBSAN_OPTIONS": "print_stacktrace=1:halt_on_error=1"}
    run = subprocess.run([str(program), str(csv), "2.0"], capture_output=True, text=True, timeout=300,
                         env=env)
    assert run.returncode == 0, run.stderr
    assert "runtime error" not in run.stderr and "Sanitizer" not in run.stderr, run.stderr
    _compare(csv, path, duration=2.0)


@pytest.mark.slow  # builds the loop and the generated C with sanitizers (about 20 s)
def test_whole_c_loop_under_address_and_undefined_sanitizers(tmp_path):
    """cs_run_new and cs_run_steps, the loop the simulator runs, with encoders, a sampled
    controller, lagging winches, a payload, a wrench and a cable break, under each law
    (tests/native/c/loop_driver.c), on suspended8 over pulleys."""
    if not _sanitizers_work(tmp_path):
        pytest.skip(f"{find_compiler()} cannot build and run with {SANITIZERS}")
    header = export_c.write_header(pulley_robot(tmp_path), tmp_path / "robot.h")
    root = EXAMPLE.parent.parent
    program = tmp_path / "driver"
    sources = [root / "tests" / "native" / "c" / "loop_driver.c", root / "generated" / "c" / "cablesim.c",
               *sorted((root / "cablesim" / "native" / "csrc").glob("*.c"))]
    build = subprocess.run([find_compiler() or "cc", "-O1", "-g", "-std=c99", "-Wall", "-Wextra",
                            "-Wpedantic", "-Werror", *SANITIZERS.split(), f'-DROBOT_HEADER="{header}"',
                            f"-I{root / 'generated' / 'c'}", f"-I{root / 'cablesim' / 'native' / 'csrc'}",
                            *map(str, sources), "-o", str(program), "-lm"],
                           capture_output=True, text=True, timeout=300)
    assert build.returncode == 0, build.stderr
    env = {**os.environ, "ASAN_OPTIONS": "detect_leaks=1",
           "UBSAN_OPTIONS": "print_stacktrace=1:halt_on_error=1"}
    run = subprocess.run([str(program), "1500"], capture_output=True, text=True, timeout=300, env=env)
    assert run.returncode == 0, run.stderr
    assert run.stderr.count("samples") == 4  # inverse dynamics, both adaptive laws, mpc
    assert "runtime error" not in run.stderr and "Sanitizer" not in run.stderr, run.stderr


@pytest.mark.slow  # about 5 s or more; held by make test-all
def test_c_closed_loop_refuses_bad_arguments_and_leaves_no_csv(tmp_path):
    program = _build(tmp_path)
    bad = subprocess.run([str(program), str(tmp_path / "x.csv"), "-1"], capture_output=True, text=True)
    assert bad.returncode == 2 and "usage" in bad.stderr
    unwritable = subprocess.run([str(program), str(tmp_path / "missing" / "x.csv")],
                                capture_output=True, text=True)
    assert unwritable.returncode == 2
    assert not list(tmp_path.rglob("x.csv*"))


def test_export_c_refuses_what_the_example_does_not_model(tmp_path, capsys):
    from cablesim.cli import main

    robot = tmp_path / "circle.toml"
    robot.write_text(robot_file.builtin_text("default").replace('kind = "paper"', 'kind = "circle"', 1)
                     .replace("amplitude_deg = 5.0", "period = 10.0").replace(
                         "frequencies_hz = [0.5, 0.4, 0.3]\n", "").replace("fade_in = 1.0", ""))
    assert main(["export", "c", "--robot", str(robot), "--out", str(tmp_path / "r.h")]) == 2
    assert "follows the paper's scenario only" in capsys.readouterr().err
    noisy = tmp_path / "noisy.toml"
    noisy.write_text(robot_file.builtin_text("default").replace('kind = "ideal"', 'kind = "pose"', 1))
    assert main(["export", "c", "--robot", str(noisy), "--out", str(tmp_path / "r.h")]) == 2
    assert "beyond the ideal loop" in capsys.readouterr().err
    floored = tmp_path / "floored.toml"
    floored.write_text(robot_file.builtin_text("default").replace("floor = 0.0", "floor = 5.0", 1))
    assert main(["export", "c", "--robot", str(floored), "--out", str(tmp_path / "r.h")]) == 2
    assert "a [tensions] floor, which examples/c does not model" in capsys.readouterr().err
    robust = tmp_path / "robust.toml"
    robust.write_text(robot_file.builtin_text("default") + '\n[control.adaptation]\nmodification = "sigma"\n'
                      'sigma = 0.1\n')
    assert main(["export", "c", "--robot", str(robust), "--out", str(tmp_path / "r.h")]) == 2
    assert "it sets [control.adaptation]" in capsys.readouterr().err
    predictive = tmp_path / "predictive.toml"
    predictive.write_text(robot_file.builtin_text("default") + "\n[control.mpc]\nhorizon = 5\n")
    assert main(["export", "c", "--robot", str(predictive), "--out", str(tmp_path / "r.h")]) == 2
    assert "it sets [control.mpc]" in capsys.readouterr().err
    linear = tmp_path / "linear.toml"
    linear.write_text(robot_file.builtin_text("default").replace('method = "exact"', 'method = "min-1-norm"',
                                                                  1))
    assert main(["export", "c", "--robot", str(linear), "--out", str(tmp_path / "linear.h")]) == 0
    assert "#define TENSION_METHOD CS_MIN_1_NORM\n" in (tmp_path / "linear.h").read_text()
    capsys.readouterr()
    theirs = tmp_path / "theirs.h"
    theirs.write_text("/* mine */\n")
    assert main(["export", "c", "--out", str(theirs)]) == 2
    assert "was not written by `cablesim export c`" in capsys.readouterr().err
    assert theirs.read_text() == "/* mine */\n" and not (tmp_path / "r.h").exists()
