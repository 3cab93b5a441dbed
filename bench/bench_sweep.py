"""Monte Carlo sweeps on Dask: 1,000 runs of the paper's 10 s scenario with `cablesim
sweep` (a new process, a local cluster of two workers), one worker against two on the same
runs, and where the time goes: the runs themselves, their setup on the worker, Dask's
scheduling and the serialisation of specs and rows."""

from __future__ import annotations

import copy
import json
import pickle
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench.timing import median_seconds, table
from cablesim.experiments import sweep
from cablesim.experiments.spec import load_spec

SPEC = """
robot = "default"
controllers = ["adaptive", "slotine-li"]
estimate = "table2"
runs = {runs}                       # draws; two controllers each
seed = 1
duration = 10.0
[vary]
"platform.mass" = {{ uniform = [10.0, 20.0] }}
"""
TOTAL_RUNS = 1000
SCALING_RUNS = 120  # per measurement of one worker against two
REPEATS = 3


def _spec(folder: Path, runs: int):
    path = folder / f"spec{runs}.toml"
    path.write_text(SPEC.format(runs=runs))
    return path


def _scaling(folder: Path) -> tuple[float, float]:
    """Median wall time of SCALING_RUNS runs on warm clusters of one and two workers."""
    spec = load_spec(_spec(folder, SCALING_RUNS // 2))
    warm = load_spec(_spec(folder, 2))
    times: dict[int, list[float]] = {1: [], 2: []}
    with sweep.cluster(workers=1) as one, sweep.cluster(workers=2) as two:
        for client in (one, two):  # each worker loads the compiled engine once
            sweep.execute(warm, client, range(warm.total_runs), lambda rows: None)
        for _ in range(REPEATS):
            for n, client in ((1, one), (2, two)):
                timing = sweep.execute(spec, client, range(spec.total_runs), lambda rows: None)
                times[n].append(timing.elapsed_s)
    return statistics.median(times[1]), statistics.median(times[2])


def _scheduling_per_task() -> float:
    """Dask's cost of one task on a warm local cluster of two workers (s)."""
    with sweep.cluster(workers=2) as client:
        client.gather(client.map(abs, range(-50, 0)))

        def round_trip() -> None:
            client.gather(client.map(abs, range(-200, 0), pure=False))

        return median_seconds(round_trip, repeat=5, min_time=0.0) / 200


def run() -> str:
    with tempfile.TemporaryDirectory() as work:
        folder = Path(work)
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "cablesim", "sweep", str(_spec(folder, TOTAL_RUNS // 2)),
                        "--out", str(folder / "out"), "--workers", "2"], check=True, capture_output=True)
        total = time.perf_counter() - start
        summary = json.loads((folder / "out" / "summary.json").read_text())
        one, two = _scaling(folder)
        spec = load_spec(folder / f"spec{TOTAL_RUNS // 2}.toml")
        rows, _ = sweep.run_batch(spec, [0, 1])
        batch = [copy.deepcopy(row) for row in rows * (sweep.MAX_BATCH // 2)]  # distinct, as sent
    per_task = _scheduling_per_task()
    serialise = median_seconds(lambda: pickle.loads(pickle.dumps(batch)), repeat=7)
    serialise_spec = median_seconds(lambda: pickle.loads(pickle.dumps(spec)), repeat=7)
    timing = summary["timing"]
    runs, batches = summary["runs"]["total"], timing["batches"]
    outside = total - timing["elapsed_s"]
    capacity = timing["elapsed_s"] * timing["workers"]
    rows_out = [
        [f"`cablesim sweep`, {runs:,} runs of 10 s, 2 workers (new process)", f"{total:.1f}",
         "< 150 s", "yes" if total < 150 else "NO"],
        [f"{SCALING_RUNS} runs, 1 worker (median of {REPEATS})", f"{one:.1f}", "", ""],
        [f"{SCALING_RUNS} runs, 2 workers (median of {REPEATS})", f"{two:.1f}", f"{one / two:.2f}× (≥ 1.7×)",
         "yes" if one / two >= 1.7 else "NO"],
    ]
    where = [
        ["the runs: simulate() on the workers", f"{timing['simulate_s']:.1f}",
         f"{100 * timing['simulate_s'] / capacity:.1f} %"],
        ["the runs: robot file, controller and checks on the workers", f"{timing['run_setup_s']:.1f}",
         f"{100 * timing['run_setup_s'] / capacity:.1f} %"],
        [f"idle workers and Dask ({batches} tasks of {timing['runs_per_batch']} runs)",
         f"{timing['idle_and_overhead_s']:.1f}", f"{100 * timing['idle_and_overhead_s'] / capacity:.1f} %"],
        [f"of which scheduling: {1e3 * per_task:.2f} ms per task", f"{per_task * batches:.2f}",
         f"{100 * per_task * batches / capacity:.2f} %"],
        [f"of which serialisation: rows {1e3 * serialise:.2f} ms per batch "
         f"({timing['result_bytes'] / batches / 1e3:.0f} kB), "
         f"spec {1e3 * serialise_spec:.2f} ms (sent once)",
         f"{serialise * batches:.3f}", f"{100 * serialise * batches / capacity:.3f} %"],
        ["outside the cluster: start, spec, figures, Parquet (not in the %)", f"{outside:.1f}", ""],
    ]
    return ("## Sweeps on Dask\n\n" + table(["what", "wall (s)", "target", "met"], rows_out)
            + f"\nWhere the {runs:,}-run sweep's time goes (of {timing['workers']} workers × "
            f"{timing['elapsed_s']:.1f} s = {capacity:.1f} worker-seconds):\n\n"
            + table(["what", "s", "share"], where))


if __name__ == "__main__":
    print(run())
