"""The compiled engine's disk cache follows the generated code: after `make derive`
changes a kernel, the fast engine runs the new kernel, not the one it compiled before.
Run in a temporary copy of the package with its own cache folder."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import cablesim
from cablesim import generated

# Final height of a short inverse-dynamics run (true parameters) on each engine.
SCRIPT = """
import cablesim
from cablesim.controllers import make_controller
from cablesim.simulator import simulate
cfg = cablesim.load()
law = make_controller("inverse-dynamics", cfg.robot, cfg.trajectory, cfg.robot.params, cfg.gains)
for engine in ("fast", "reference"):
    print(repr(float(simulate(law, duration=0.2, engine=engine).q[-1, 2])))
"""


def run_copy(root: Path) -> list[float]:
    env = {**os.environ, "PYTHONPATH": str(root / "pkg"), "XDG_CACHE_HOME": str(root / "cache")}
    env.pop("NUMBA_CACHE_DIR", None)
    done = subprocess.run([sys.executable, "-c", SCRIPT], env=env, capture_output=True, text=True,
                          timeout=600, cwd=root)
    assert done.returncode == 0, done.stderr
    return [float(line) for line in done.stdout.split()]


@pytest.mark.slow
def test_editing_a_generated_kernel_reaches_the_compiled_engine(tmp_path):
    package = tmp_path / "pkg" / "cablesim"
    shutil.copytree(Path(cablesim.__file__).parent, package,
                    ignore=shutil.ignore_patterns("__pycache__", "generated"))
    shutil.copytree(Path(generated.__file__).parent, package / "generated",
                    ignore=shutil.ignore_patterns("__pycache__"))
    fast, reference = run_copy(tmp_path)
    assert fast == pytest.approx(reference, abs=1e-9)
    assert run_copy(tmp_path)[0] == fast  # from the cache: the same answer

    kernel = package / "generated" / "dynamics.py"
    text = kernel.read_text()
    assert text.count("out[2] = gravity*m\n") == 1
    kernel.write_text(text.replace("out[2] = gravity*m\n", "out[2] = 1.01*gravity*m\n"))
    fast_after, reference_after = run_copy(tmp_path)
    assert abs(reference_after - reference) > 1e-6  # the edit changes the plant
    assert fast_after == pytest.approx(reference_after, abs=1e-9)
