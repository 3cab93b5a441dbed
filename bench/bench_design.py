"""Design optimisation (issue 23: the default robot's anchors in under 10 min on 2 cores):
the worked example of docs/design.md (examples/design/anchors.toml: the six base anchors of
the default robot, 18 variables, 50 generations of 180 candidates, the smallest capacity
margin over a box around the paper's path at three orientations with a 2 kg payload) run by
`cablesim design` in a new process on a local cluster of two workers, figures included;
against the baseline of the same spec's candidates evaluated serially in this process (one
generation's worth, random designs in the regions): the cost of an evaluation without Dask.

    .venv/bin/python -m bench design
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from bench.timing import table
from cablesim.experiments.design import load_design_spec

SPEC = Path(__file__).resolve().parents[1] / "examples" / "design" / "anchors.toml"
TARGET_S = 600.0
WORKERS = 2


def run(generations: int | None = None) -> str:
    """The section; ``generations`` other than the example's makes a smoke run of it."""
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / SPEC.name
        text = SPEC.read_text(encoding="utf-8")
        if generations is not None:
            text = text.replace("generations = 50", f"generations = {generations}")
        path.write_text(text, encoding="utf-8")
        problem = load_design_spec(path).problem
        low, high = problem.bounds
        candidates = np.random.default_rng(0).uniform(low, high, (10 * len(low), len(low)))
        start = time.perf_counter()
        for x in candidates:
            problem.loss(x)
        serial_s = (time.perf_counter() - start) / len(candidates)
        out = Path(folder) / "out"
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "cablesim", "design", str(path), "--out", str(out), "--workers",
                        str(WORKERS)], check=True, capture_output=True)
        elapsed = time.perf_counter() - start
        summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    evaluations = summary["evaluations"]
    rows = [[f"default, {len(low)} variables, {summary['generations']} generations", f"{evaluations:,}",
             f"{elapsed:.1f}", f"{TARGET_S:g}", "yes" if elapsed <= TARGET_S else "NO",
             f"{1e3 * elapsed / evaluations:.2f}", f"{1e3 * serial_s:.2f}",
             f"{summary['start']['objective']:.2f}", f"{summary['best']['objective']:.2f}"]]
    return (f"## Design optimisation (`cablesim design`, {WORKERS} workers, in a new process)\n\n"
            + table(["design", "evaluations", "wall time (s)", "target (s)", "met", "ms per evaluation",
                     "serial ms per evaluation", "start margin (N)", "best margin (N)"], rows))


if __name__ == "__main__":
    print(run())
