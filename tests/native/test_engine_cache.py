"""The compiled loop follows its sources: after `make derive` changes a generated kernel, or
an edit changes the loop's C, the simulator runs the new code, never a cached library built
from the old. Run in a temporary copy of the package with its own cache folder."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import cablesim
from cablesim import generated

# Final height of a 1 s inverse-dynamics run with the true parameters, and how many
# libraries the cache holds.
SCRIPT = """
import os
import cablesim
from cablesim.control.laws import make_controller
from cablesim.sim.simulator import simulate
cfg = cablesim.load()
law = make_controller("inverse-dynamics", cfg.robot, cfg.robot.params, cfg.gains)
print(repr(float(simulate(cfg.robot, law, cfg.trajectory, duration=1.0).q[-1, 2])))
print(len([f for f in os.listdir(os.environ["CABLESIM_CACHE_DIR"]) if f.endswith(".so")]))
"""


def run_copy(root: Path) -> tuple[float, int]:
    env = {**os.environ, "PYTHONPATH": str(root / "pkg"), "CABLESIM_CACHE_DIR": str(root / "cache")}
    done = subprocess.run([sys.executable, "-c", SCRIPT], env=env, capture_output=True, text=True,
                          timeout=600, cwd=root)
    assert done.returncode == 0, done.stderr
    height, libraries = done.stdout.split()
    return float(height), int(libraries)


def edit(path: Path, old: str, new: str, within: str = "") -> None:
    """Replace ``old`` by ``new``: the one occurrence, or the first after ``within``."""
    text = path.read_text()
    start = text.index(within) if within else 0
    assert text.count(old, start) == 1 or within, old
    at = text.index(old, start)
    path.write_text(text[:at] + new + text[at + len(old):])


@pytest.mark.slow  # compiles the library three times
def test_editing_the_c_sources_reaches_the_simulator(tmp_path):
    package = tmp_path / "pkg" / "cablesim"
    shutil.copytree(Path(cablesim.__file__).parent, package,
                    ignore=shutil.ignore_patterns("__pycache__", "generated"))
    shutil.copytree(Path(generated.__file__).parent, package / "generated",
                    ignore=shutil.ignore_patterns("__pycache__"))
    height, libraries = run_copy(tmp_path)
    assert libraries == 1
    assert run_copy(tmp_path) == (height, 1)  # from the cache

    # Gravity 1 % stronger in the generated kernel: the plant sags by 1 % of g / K_P.
    edit(package / "generated" / "c" / "cablesim.c", "    out[2] = gravity*m;\n",
         "    out[2] = 1.01*gravity*m;\n", within="void cablesim_dynamics_gravity_vector(")
    sagged, libraries = run_copy(tmp_path)
    assert libraries == 2
    assert abs((height - sagged) - 0.01 * 9.81 / 100.0) < 2e-4

    # The plant's winches clip at half the commanded tension: an edit of the loop's C.
    edit(package / "native" / "csrc" / "loop.c", "            applied[i] = target;\n",
         "            applied[i] = 0.5 * target;\n")
    fallen, libraries = run_copy(tmp_path)
    assert libraries == 3 and fallen < sagged - 0.01
