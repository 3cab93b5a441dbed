"""Monte Carlo sweeps on Dask: 1,000 runs of the paper's 10 s scenario with `cablesim
sweep` (a new process, a local cluster of two workers), one worker against two on the same
runs, and where the time goes: the runs themselves, their setup on the worker, Dask's
scheduling and the serialisation of specs and rows."""

from __future__ import annotations

import copy
import json
import multiprocessing
import os
import pickle
import statistics
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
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


def _bare(pool: ProcessPoolExecutor, spec_path: Path, n: int, runs: int) -> float:
    """Wall time of ``runs`` runs split over ``n`` processes of ``pool`` without Dask."""
    start = time.perf_counter()
    list(pool.map(_rows, [spec_path] * n, [list(range(k, runs, n)) for k in range(n)]))
    return time.perf_counter() - start


def _rows(spec_path: Path, runs: list[int]) -> None:
    sweep.run_batch(load_spec(spec_path), runs)


def _scaling(folder: Path) -> dict[str, float]:
    """Median wall times of SCALING_RUNS runs on warm clusters of one and two workers, and
    on one and two bare processes (what this machine allows two processes at the time)."""
    path = _spec(folder, SCALING_RUNS // 2)
    spec = load_spec(path)
    warm = load_spec(_spec(folder, 2))
    times: dict[str, list[float]] = {"dask 1": [], "dask 2": [], "bare 1": [], "bare 2": []}
    spawn = multiprocessing.get_context("spawn")
    with sweep.cluster(workers=1) as one, sweep.cluster(workers=2) as two, \
            ProcessPoolExecutor(1, mp_context=spawn) as bare_one, \
            ProcessPoolExecutor(2, mp_context=spawn) as bare_two:
        for client in (one, two):  # each worker loads the compiled engine once
            sweep.execute(warm, client, range(warm.total_runs), lambda rows: None)
        _bare(bare_one, path, 1, 2)
        _bare(bare_two, path, 2, 4)
        for _ in range(REPEATS):
            for n, client in ((1, one), (2, two)):
                timing = sweep.execute(spec, client, range(spec.total_runs), lambda rows: None)
                times[f"dask {n}"].append(timing.elapsed_s)
            times["bare 1"].append(_bare(bare_one, path, 1, spec.total_runs))
            times["bare 2"].append(_bare(bare_two, path, 2, spec.total_runs))
    return {key: statistics.median(value) for key, value in times.items()}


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
        scaling = _scaling(folder)
        load = os.getloadavg()[0]
        spec = load_spec(folder / f"spec{TOTAL_RUNS // 2}.toml")
        rows, _ = sweep.run_batch(spec, [0, 1])
        batch = [copy.deepcopy(row) for row in rows * (sweep.MAX_BATCH // 2)]  # distinct, as sent
    per_task = _scheduling_per_task()
    serialise = median_seconds(lambda: pickle.loads(pickle.dumps(batch)), repeat=7)
    serialise_spec = median_seconds(lambda: pickle.loads(pickle.dumps(spec)), repeat=7)
    speedup = scaling["dask 1"] / scaling["dask 2"]
    bare = scaling["bare 1"] / scaling["bare 2"]
    timing = summary["timing"]
    runs, batches = summary["runs"]["total"], timing["batches"]
    outside = total - timing["elapsed_s"]
    capacity = timing["elapsed_s"] * timing["workers"]
    rows_out = [
        [f"`cablesim sweep`, {runs:,} runs of 10 s, 2 workers (new process)", f"{total:.1f}",
         "< 150 s", "yes" if total < 150 else "NO"],
        [f"{SCALING_RUNS} runs, 1 worker (median of {REPEATS})", f"{scaling['dask 1']:.1f}", "", ""],
        [f"{SCALING_RUNS} runs, 2 workers (median of {REPEATS})", f"{scaling['dask 2']:.1f}",
         f"{speedup:.2f}× (≥ 1.7×)", "yes" if speedup >= 1.7 else "NO"],
        [f"the same runs, 1 bare process without Dask (median of {REPEATS})", f"{scaling['bare 1']:.1f}",
         "", ""],
        [f"the same runs, 2 bare processes without Dask (median of {REPEATS})", f"{scaling['bare 2']:.1f}",
         f"{bare:.2f}×: what the machine gave two processes", ""],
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
            + f"\nLoad average (1 min) of the shared machine after the runs: {load:.1f} on "
            f"{os.cpu_count()} cores.\n"
            + f"\nWhere the {runs:,}-run sweep's time goes (of {timing['workers']} workers × "
            f"{timing['elapsed_s']:.1f} s = {capacity:.1f} worker-seconds):\n\n"
            + table(["what", "s", "share"], where))


if __name__ == "__main__":
    print(run())
