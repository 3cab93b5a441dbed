"""examples/c: the paper's adaptive law sampled at 1 kHz in a C program of its own over
cablesim's C loop functions, built with its own Makefile and run for the whole 10 s
scenario, against cablesim.simulator.simulate with rate_hz = 1000 on the same robot: every
recorded sample to 1e-9.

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
from cablesim.controllers import make_controller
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


@pytest.mark.slow  # builds the program (about 5 s) and runs 10 s of the scenario in Python too
def test_c_closed_loop_matches_the_simulator(tmp_path):
    program = _build(tmp_path)
    csv = tmp_path / "loop.csv"
    run = subprocess.run([str(program), str(csv)], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert "simulated 10.000 s" in run.stderr
    data = np.loadtxt(csv, delimiter=",", skiprows=1)

    cfg = cablesim.load()
    law = make_controller("adaptive", cfg.robot, cfg.trajectory, cfg.estimate, cfg.gains, rate_hz=1000.0)
    result = simulate(cfg.robot, law)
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
