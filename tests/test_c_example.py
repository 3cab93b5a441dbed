"""examples/c: the paper's adaptive closed loop written in C over the generated kernels,
built with its own Makefile and run for the whole 10 s scenario, against cablesim's fast
engine (cablesim.simulator.simulate) on the same robot: every recorded sample to 1e-9.

The C program carries the robot, gains and trajectory as its own constants, so this also
checks them against the default robot file. Skipped without a C compiler or make.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import cablesim
from cablesim.compiled import find_compiler
from cablesim.controllers import make_controller, project_estimate
from cablesim.simulator import simulate

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "c"
TOLERANCE = 1e-9

pytestmark = pytest.mark.skipif(find_compiler() is None or shutil.which("make") is None,
                                reason="no C compiler or no make: examples/c is not built or checked")


def _build(tmp_path: Path) -> Path:
    result = subprocess.run(["make", "-C", str(EXAMPLE), f"BUILD={tmp_path}", f"CC={find_compiler()}"],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stdout + result.stderr
    return tmp_path / "closed_loop"


@pytest.mark.slow  # about 3 s, but the fast engine compiles for 20 s on a cold cache
def test_c_closed_loop_matches_the_fast_engine(tmp_path):
    program = _build(tmp_path)
    csv = tmp_path / "loop.csv"
    run = subprocess.run([str(program), str(csv)], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert "simulated 10.000 s" in run.stderr
    data = np.loadtxt(csv, delimiter=",", skiprows=1)

    cfg = cablesim.load()
    law = make_controller("adaptive", cfg.robot, cfg.trajectory, cfg.estimate, cfg.gains)
    result = simulate(law, engine="fast")
    assert data.shape == (len(result.times), 26)
    columns = {"t": (0, result.times[:, None]), "q": (1, result.q), "qd": (7, result.qd),
               "tensions": (13, result.tensions), "estimate": (19, result.estimate)}
    for name, (start, expected) in columns.items():
        actual = data[:, start:start + expected.shape[1]]
        scale = max(1.0, float(np.abs(expected).max()))
        error = float(np.abs(actual - expected).max())
        assert error <= TOLERANCE * scale, f"{name}: C and Python differ by {error:.3g}"
    # the scenario did something: the estimate learnt the mass from 1 kg
    assert abs(data[-1, 19] - cfg.robot.params[0]) < 1e-3 < abs(data[0, 19] - cfg.robot.params[0])


def test_c_closed_loop_refuses_bad_arguments_and_leaves_no_csv(tmp_path):
    program = _build(tmp_path)
    bad = subprocess.run([str(program), str(tmp_path / "x.csv"), "-1"], capture_output=True, text=True)
    assert bad.returncode == 2 and "usage" in bad.stderr
    unwritable = subprocess.run([str(program), str(tmp_path / "missing" / "x.csv")],
                                capture_output=True, text=True)
    assert unwritable.returncode == 2
    assert not list(tmp_path.rglob("x.csv*"))


PROJECT_DRIVER = r"""
#define main closed_loop_main
#include "closed_loop.c"
#undef main
int main(int argc, char **argv)
{
    double est[7];
    for (int i = 0; i < 7 && i + 1 < argc; ++i) est[i] = atof(argv[i + 1]);
    project(est);
    for (int i = 0; i < 7; ++i) printf("%.17g\n", est[i]);
    return 0;
}
"""


def test_c_projection_matches_python(tmp_path, sample):
    """The projection never acts in the default scenario, so it is checked on its own:
    estimates with a too light mass or an inertia with small or negative eigenvalues."""
    driver = tmp_path / "project.c"
    driver.write_text(PROJECT_DRIVER, encoding="utf-8")
    program = tmp_path / "project"
    generated = EXAMPLE.parent.parent / "generated" / "c"
    build = subprocess.run([find_compiler(), "-O2", "-std=c99", f"-I{EXAMPLE}", f"-I{generated}", str(driver),
                            str(generated / "cablesim.c"), "-o", str(program), "-lm"],
                           capture_output=True, text=True, timeout=120)
    assert build.returncode == 0, build.stderr
    min_mass, min_eigenvalue = 0.1, 0.001  # default_robot.h
    projected_inertia = 0
    for k in range(12):
        estimate = sample.params()
        estimate[0] = [0.05, 3.0][k % 2]
        if k % 3:  # shift the inertia so that one or more eigenvalues fall below the bound
            values = np.linalg.eigvalsh(np.array([[estimate[1], estimate[4], estimate[5]],
                                                  [estimate[4], estimate[2], estimate[6]],
                                                  [estimate[5], estimate[6], estimate[3]]]))
            estimate[1:4] -= values[k % 3 - 1] + 0.01 * (k - 6)
        out = subprocess.run([str(program), *map(repr, estimate.tolist())], capture_output=True, text=True)
        assert out.returncode == 0, out.stderr
        c_projected = np.array([float(x) for x in out.stdout.split()])
        expected = project_estimate(estimate, min_mass, min_eigenvalue)
        np.testing.assert_allclose(c_projected, expected, rtol=1e-12, atol=1e-12)
        projected_inertia += not np.allclose(expected[1:], estimate[1:])
    assert projected_inertia >= 4  # the eigenvalue clipping was exercised, not only the mass
