"""`make derive` and its parts, each in a new process (SymPy caches what it derived).

The derivation (R, P, the structure matrix, M, c, C, g, the regressors: run when
``derive.model`` is imported), lowering every function to a kernel (one ``cse`` each),
printing the Python and C backends, and the test vectors (mpmath at 60 digits). Then
``python -m derive --out TMP`` as a whole. Medians of five processes each. Target: the
whole under 15 s, the vectors not the largest part.
"""

from __future__ import annotations

import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench.timing import table

ROOT = Path(__file__).resolve().parent.parent
RUNS = 5
TARGET_S = 15.0

_PARTS = """
import json, time
start = time.perf_counter()
from derive import build, model, vectors
from derive.codegen import c, python
from derive.codegen.kernel import lower
parts = {"derivation": time.perf_counter() - start}
start = time.perf_counter()
kernels = {m: (d, [lower(f) for f in fs]) for m, (d, fs) in build.MODULES.items()}
parts["CSE (lower)"] = time.perf_counter() - start
start = time.perf_counter()
for m, (d, ks) in kernels.items():
    python.render_module(ks, docstring=d)
layouts = build.parameter_layouts()
c.render_library(kernels, docstring="", parameters={l[k]: l for l in layouts
                                                      for k in ("module", "newton_euler_module")})
parts["printing (Python, C)"] = time.perf_counter() - start
start = time.perf_counter()
vectors.render({m: fs for m, (_, fs) in build.MODULES.items()})
parts["test vectors"] = time.perf_counter() - start
print(json.dumps(parts))
"""


def _parts() -> dict[str, float]:
    runs = [json.loads(subprocess.run([sys.executable, "-c", _PARTS], cwd=ROOT, check=True,
                                      capture_output=True, text=True).stdout) for _ in range(RUNS)]
    return {name: statistics.median(r[name] for r in runs) for name in runs[0]}


def _whole() -> float:
    times = []
    for _ in range(RUNS):
        with tempfile.TemporaryDirectory() as out:
            start = time.perf_counter()
            subprocess.run([sys.executable, "-m", "derive", "--out", out], cwd=ROOT, check=True,
                           capture_output=True)
            times.append(time.perf_counter() - start)
    return statistics.median(times)


def run() -> str:
    parts = _parts()
    whole = _whole()
    rows = [[name, f"{s:.2f}", f"{100 * s / whole:.0f} %"] for name, s in parts.items()]
    rows.append(["`python -m derive` in a new process", f"{whole:.2f}", "100 %"])
    verdict = "met" if whole < TARGET_S and max(parts, key=parts.__getitem__) != "test vectors" else "MISSED"
    return (f"## derive\n\n{table(['part', 'median (s)', 'of the whole'], rows)}\n\n"
            f"Target: the whole < {TARGET_S:.0f} s, the vectors not its largest part: {verdict}.\n")
