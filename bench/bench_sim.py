"""Closed-loop simulation speed: the fast (numba) engine against the NumPy reference loop,
and the whole `cablesim reproduce` command."""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time

from bench.timing import median_seconds, table
from cablesim import config
from cablesim.controllers import make_controller
from cablesim.simulator import simulate

REFERENCE_SECONDS = 1.0  # the NumPy loop runs 1 s of the 10 s scenario; scaled by 10 below


def _adaptive():
    cfg = config.load()
    return make_controller("adaptive", cfg.robot, cfg.trajectory, cfg.estimate, cfg.gains)


def run() -> str:
    law = _adaptive()
    simulate(law, duration=0.01, engine="fast")  # compile, or load the numba cache
    fast = median_seconds(lambda: simulate(law, engine="fast"), repeat=5, min_time=0.0)
    reference = 10 * median_seconds(
        lambda: simulate(law, duration=REFERENCE_SECONDS, engine="reference"), repeat=3, min_time=0.0
    )
    reproduce = []
    for _ in range(3):
        with tempfile.TemporaryDirectory() as out:
            start = time.perf_counter()
            subprocess.run([sys.executable, "-m", "cablesim", "reproduce", "--out", f"{out}/r"],
                           check=True, capture_output=True)
            reproduce.append(time.perf_counter() - start)
    reproduce_median = sorted(reproduce)[1]
    rows = [
        ["10 s adaptive run, 1 kHz RK4, fast engine", f"{fast:.3f}", f"{reference / fast:.0f}× faster",
         "< 0.5 s", "yes" if fast < 0.5 else "NO"],
        ["same run, NumPy reference loop (1 s run × 10)", f"{reference:.2f}", "1×", "", ""],
        ["`cablesim reproduce` (5 runs + 7 figures, new process)", f"{reproduce_median:.2f}", "", "< 20 s",
         "yes" if reproduce_median < 20 else "NO"],
    ]
    return "## Simulation\n\n" + table(["what", "median (s)", "ratio", "target", "met"], rows)


if __name__ == "__main__":
    print(run())
