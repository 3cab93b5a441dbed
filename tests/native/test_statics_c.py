"""The statics of cables in C (catenary.c, statics.c, sagging.c) under the address and
undefined-behaviour sanitizers (tests/native/c/statics_driver.c): forward kinematics with
sag, cold and warm, the platform's statics, the wound lengths and the plant's catenaries, on
suspended8 with catenaries and elastic cables mixed, against the library's results through
Python and the platform's balance."""

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

from cablesim.io import robot_file
from cablesim.model import statics
from cablesim.model.cables import make_model
from cablesim.native.compiled import find_compiler
from tests.native.test_c_example import SANITIZERS, _sanitizers_work

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.slow  # builds the library's C with sanitizers (about 20 s)
def test_the_statics_of_cables_under_address_and_undefined_sanitizers(tmp_path):
    if find_compiler() is None or not _sanitizers_work(tmp_path):
        pytest.skip(f"{find_compiler()} cannot build and run with {SANITIZERS}")
    program = tmp_path / "statics_driver"
    sources = [ROOT / "tests" / "native" / "c" / "statics_driver.c",
               ROOT / "generated" / "c" / "cablesim.c",
               *sorted((ROOT / "cablesim" / "native" / "csrc").glob("*.c"))]
    flags = ["-O1", "-g", "-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror", *SANITIZERS.split()]
    include = [f"-I{ROOT / 'generated' / 'c'}", f"-I{ROOT / 'cablesim' / 'native' / 'csrc'}"]
    build = subprocess.run([find_compiler() or "cc", *flags, *include, *map(str, sources), "-o", str(program),
                            "-lm"], capture_output=True, text=True, timeout=300)
    assert build.returncode == 0, build.stderr

    cfg = robot_file.load("suspended8")
    catenary = make_model("catenary", axial_stiffness=7.3e5, weight_per_metre=0.61)
    elastic = make_model("elastic", axial_stiffness=7.3e5)
    robot = cfg.robot.replace(cable_models=[catenary] * 6 + [elastic] * 2)
    q0 = cfg.trajectory.evaluate(0.0)[0] + [0.0, 0.0, 0.0, 0.02, -0.01, 0.03]
    lengths = statics.unstretched_lengths(robot, q0, robot.inverse_dynamics(q0, np.zeros(6), np.zeros(6)))
    def row(values):
        return " ".join(repr(float(x)) for x in values)

    rows = [f"{robot.n_cables}"]
    for a, b, m, L0 in zip(robot.platform_anchors, robot.base_anchors, robot.cable_models, lengths,
                           strict=True):
        rows.append(row([*a, *b, m.axial_stiffness, m.weight_per_metre, L0]))
    rows += [row([robot.params[0], *robot.center_of_mass, robot.gravity]), row(q0)]
    env = {**os.environ, "ASAN_OPTIONS": "detect_leaks=1",
           "UBSAN_OPTIONS": "print_stacktrace=1:halt_on_error=1"}
    run = subprocess.run([str(program)], input="\n".join(rows) + "\n", capture_output=True, text=True,
                         timeout=300, env=env)
    assert run.returncode == 0, run.stderr
    assert "runtime error" not in run.stderr and "Sanitizer" not in run.stderr, run.stderr

    cold, warm, wound, sagging = (np.array(line.split(), dtype=float) for line in run.stdout.splitlines())
    expected = statics.equilibrium(robot, lengths, q0)
    for found in (cold, warm):
        assert found[0] == 0  # CS_STATICS_OK
        assert found[3:] == pytest.approx(expected.q, abs=1e-9)
    assert warm[1] <= 1  # from its own equilibrium: at most a step
    assert wound == pytest.approx(lengths, rel=1e-9)  # each cable's tension there winds its length back
    # The plant's view of the catenaries (cs_sagging_cables): their tensions at both ends, and
    # with the tangents' generalised force beyond K τ_A the platform's balance with its weight.
    n, sags = robot.n_cables, np.array([m.kind == "catenary" for m in robot.cable_models])
    platform, base, tangents = sagging[:n], sagging[n:2 * n], sagging[2 * n:]
    assert platform[sags] == pytest.approx(expected.tensions_platform[sags], rel=1e-9)
    assert base[sags] == pytest.approx(expected.tensions_base[sags], rel=1e-9)
    assert np.all(platform[~sags] == 0.0)  # the elastic ones left as they were
    tensions = np.where(sags, platform, expected.tensions_platform)
    pulled = robot.structure_matrix(cold[3:]) @ tensions + tangents
    assert np.abs(pulled - robot.gravity_vector(cold[3:])).max() <= 1e-9 * robot.params[0] * robot.gravity
