"""Monte Carlo sweeps on Dask: one row per run, computed in batches on a cluster.

A run is one closed loop: draw ``d`` of the spec made into a robot file, validated by
the robot file reader, the controller made from it and simulated; its row holds the run
index, the draw, the controller, the drawn values (one column per varied field, named by
its path), ``status`` (ok, diverged, failed, error), ``cause`` and ``failure_time_s``,
every metric of the run's summary and ``mass_convergence_time_s``. A run that diverges,
fails a ``[fail_if_above]`` limit or is refused is a row like any other, never a crash
of the sweep. Rows depend on the spec and the run index alone (:mod:`.spec`), so they
are the same on any cluster, in any order, in any batch; only ``wall_time_s`` says where
a run ran.

Runs go to the cluster in batches (:func:`batch_size`), a few dozen per worker, so that
Dask's scheduling costs a fraction of a percent of the runs. The rows of every finished
batch are kept in a checkpoint folder beside the output folder (:class:`Checkpoint`,
named by the spec's digest); a sweep run again with the same spec and output adopts
them, and the rows of a finished output folder of the same digest, and runs only what
is missing.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import logging
import math
import os
import shlex
import shutil
import socket
import time
import uuid
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

import numpy as np

from cablesim import __version__
from cablesim.experiments.spec import SweepSpec
from cablesim.failures import FAILURES, SimulationDiverged
from cablesim.io import output
from cablesim.report.sweep import failure_kind
from cablesim.sim.plant import Plant
from cablesim.sim.scenario import controller_for
from cablesim.sim.simulator import simulate

# m̂ has converged once it stays within this fraction of the plant's mass to the end.
MASS_CONVERGENCE_TOLERANCE = 0.05
QUANTILES = {"min": 0.0, "p05": 0.05, "p25": 0.25, "median": 0.5, "p75": 0.75, "p95": 0.95, "max": 1.0}
BATCHES_PER_WORKER = 16  # enough that the last batches even out the workers' loads
MAX_BATCH = 32  # runs per task; a batch of the paper's 10 s runs takes a few seconds
SCHEDULER_TIMEOUT_S = 30.0
ROWS_FILE = "rows.parquet"
Progress = Callable[[float], None]


# ------------------------------------------------------------------------------ a run
def run_row(spec: SweepSpec, k: int, cache: dict[tuple[int, str | None], Any] | None = None
            ) -> dict[str, Any]:
    """The row of run ``k``. ``cache`` keeps the validated robots of the last draw, which
    the next controller of the same draw reuses (a variant its own)."""
    draw, controller = spec.run(k)
    row: dict[str, Any] = {"run": k, "draw": draw, "controller": controller, **spec.values(draw),
                           "status": "ok", "cause": "", "failure_time_s": None}
    try:
        cache = {} if cache is None else cache
        key = (draw, controller if controller in spec.variants else None)
        if key not in cache:
            if draw not in {cached for cached, _ in cache}:
                cache.clear()
            cache[key] = spec.config(draw, controller)
        cfg = cache[key]
        law = controller_for(cfg, spec.law(controller), spec.estimate, spec.dt)
        result = simulate(cfg.plant, law, cfg.trajectory, duration=spec.duration, dt=spec.dt,
                          seed=spec.noise_seed(draw))
    except SimulationDiverged as error:
        return row | {"status": "diverged", "cause": FAILURES[error.cause], "failure_time_s": error.time}
    except ValueError as error:  # refused, in cablesim's words (a draw's gains too fast for dt)
        return row | {"status": "error", "cause": str(error)}
    except Exception as error:  # noqa: BLE001 - a failed run is a result, not the sweep's end
        return row | {"status": "error", "cause": f"{type(error).__name__}: {error}"}
    result.initial_estimate = spec.estimate
    mass = plant_mass(cfg.plant, result.times)
    metrics: dict = result.summary() | run_metrics(result.times, result.estimate[:, 0], mass)
    violation = metrics["limit_violation"]
    row |= {key: value for key, value in metrics.items() if key != "controller"}
    if violation is not None:  # left the frame, a cable's length range or the orientation bound
        row |= {"cause": FAILURES[violation["code"]], "failure_time_s": violation["time_s"]}
        if violation["stopped"]:
            return row | {"status": "stopped"}
    exceeded = [f"{key} = {row[key]:.4g} > {limit:g}" for key, limit in spec.fail_if_above
                if row[key] is not None and row[key] > limit]
    if exceeded:
        row |= {"status": "failed", "cause": "; ".join(exceeded)}
    return row


def plant_mass(plant: Plant, times: np.ndarray) -> np.ndarray:
    """The plant's mass at each sample t_k = k dt: the platform's, with the payloads
    attached or released by then, at the step the simulator applies them."""
    return plant.mass_history(times)


def run_metrics(times: np.ndarray, mass_estimate: np.ndarray, mass: np.ndarray) -> dict[str, float | None]:
    """What a sweep adds to a run's summary: when m̂ converged (the time after which it
    stays within MASS_CONVERGENCE_TOLERANCE of the plant's mass, payloads included; None
    if it ends outside), as an absolute time and counted from the last change of the
    plant's mass (the last payload event; t = 0 without one; 0 if m̂ was already within
    the tolerance of the new mass then)."""
    outside = np.abs(mass_estimate - mass) > MASS_CONVERGENCE_TOLERANCE * mass
    if outside[-1]:
        return {"mass_convergence_time_s": None, "mass_convergence_after_change_s": None}
    last = np.flatnonzero(outside)
    converged = float(times[last[-1] + 1]) if len(last) else 0.0
    changes = np.flatnonzero(np.diff(np.broadcast_to(mass, np.shape(times))) != 0)
    changed = float(times[changes[-1] + 1]) if len(changes) else 0.0
    return {"mass_convergence_time_s": converged,
            "mass_convergence_after_change_s": max(0.0, converged - changed)}


def run_batch(spec: SweepSpec, runs: Sequence[int]) -> tuple[list[dict[str, Any]], dict[str, float]]:
    """The rows of ``runs`` and how long they took: one Dask task."""
    start = time.perf_counter()
    cache: dict[tuple[int, str | None], Any] = {}
    rows = [run_row(spec, k, cache) for k in runs]
    simulated = sum(row.get("wall_time_s") or 0.0 for row in rows)
    return rows, {"batch_s": time.perf_counter() - start, "simulate_s": simulated}


def replay_command(spec: SweepSpec, k: int) -> str:
    return shlex.join(["cablesim", "sweep", spec.source, "--replay", str(k), "--out", f"replay-{k}"])


# ------------------------------------------------------------------------ checkpoint
class Checkpoint:
    """The rows of finished batches of one sweep, beside its output folder.

    ``.{out}.sweep-{digest}/`` holds one JSON file per batch, each written whole (to a
    temporary name, then renamed), so a sweep killed at any instant leaves only whole
    batches. A lock on the folder keeps two sweeps from writing it at once. It is
    removed once the output folder is in place.
    """

    def __init__(self, target: Path, digest: str) -> None:
        self.folder = target.parent / f".{target.name}.sweep-{digest}"
        self.target = target
        self._lock: int | None = None

    def __enter__(self) -> Checkpoint:
        self.folder.mkdir(exist_ok=True)
        lock = os.open(self.folder / "lock", os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(lock)
            raise ValueError(f"another sweep of this spec is writing {str(self.target)!r} (it holds the "
                             "lock on the runs done so far); wait for it to end") from None
        self._lock = lock
        return self

    def __exit__(self, *exc: object) -> None:
        if self._lock is not None:
            os.close(self._lock)
            self._lock = None

    def rows(self) -> list[dict[str, Any]]:
        """The rows it holds (none if it does not exist)."""
        rows = []
        for path in sorted(self.folder.glob("batch-*.json")):
            try:
                rows += json.loads(path.read_text(encoding="utf-8"))
            except (OSError, ValueError):  # cut short by a crash of the machine: run again
                continue
        return rows

    def add(self, rows: list[dict[str, Any]]) -> None:
        name = f"batch-{rows[0]['run']:09d}-{uuid.uuid4().hex[:8]}"
        output.write_atomically(self.folder / f"{name}.json", json.dumps(rows))

    def remove(self) -> None:
        """This checkpoint, and those of other specs for the same folder that no sweep holds."""
        for folder in self.target.parent.glob(f".{self.target.name}.sweep-*"):
            if folder == self.folder or not _locked(folder):
                shutil.rmtree(folder, ignore_errors=True)


def _locked(folder: Path) -> bool:
    try:
        lock = os.open(folder / "lock", os.O_RDWR)
    except OSError:
        return False
    try:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        return False
    except BlockingIOError:
        return True
    finally:
        os.close(lock)


def finished_rows(target: Path, digest: str) -> list[dict[str, Any]]:
    """The rows of a finished sweep in ``target`` if it ran the same spec (same digest)."""
    try:
        summary = json.loads((target / "summary.json").read_text(encoding="utf-8"))
        if summary.get("spec", {}).get("digest") != digest:
            return []
        import pyarrow.parquet as pq

        rows = pq.read_table(target / ROWS_FILE).to_pylist()
    except (OSError, ValueError, AttributeError):  # no such folder, not a sweep's, unreadable
        return []
    return [{key: value for key, value in row.items() if key != "replay"} for row in rows]


# ---------------------------------------------------------------------------- Dask
def check_address_form(address: str) -> tuple[str, int]:
    """(host, port) of a scheduler address ``tcp://HOST:PORT`` (or ``HOST:PORT``); a clear
    ValueError for anything else, other protocols included (tls:// needs certificates and
    ucx:// a library that cablesim takes no options for; inproc:// is no other process)."""
    text = address.strip()
    parts = urlsplit(text if "://" in text else f"tcp://{text}")
    if parts.scheme != "tcp":
        raise ValueError(f"--scheduler: cablesim connects to a Dask scheduler over tcp:// only, got "
                         f"{address!r}; give tcp://HOST:PORT, as `dask scheduler` prints it")
    try:
        port = parts.port
    except ValueError:
        port = None
    if not parts.hostname or port is None or port == 0 or parts.path not in ("", "/") or parts.query:
        raise ValueError(f"--scheduler: expected tcp://HOST:PORT (as `dask scheduler` prints it), "
                         f"got {address!r}")
    return parts.hostname, port


def check_address(address: str, timeout: float | None = None) -> None:
    """A clear ValueError, within ``timeout`` (default :data:`SCHEDULER_TIMEOUT_S`), for a
    scheduler address that is malformed, where nothing listens, or where what listens does
    not greet as a Dask scheduler does (Dask itself would retry until its timeout, wait
    for ever on a server that never answers, or take a stranger's first bytes for the
    length of a message to allocate)."""
    host, port = check_address_form(address)
    timeout = SCHEDULER_TIMEOUT_S if timeout is None else timeout
    deadline = time.monotonic() + timeout
    try:
        connection = socket.create_connection((host, port), timeout=timeout)
    except OSError as error:
        reason = "no answer" if isinstance(error, TimeoutError) else error.strerror or error
        raise ValueError(f"--scheduler: cannot reach a Dask scheduler at {address}: {reason}") from None
    with connection:
        problem = _greeting_problem(connection, deadline)
    if problem is not None:
        raise ValueError(f"--scheduler: {address} is not a Dask scheduler: {problem}; give the address "
                         "`dask scheduler` prints (tcp://HOST:8786 by default)")


MAX_GREETING_BYTES = 1 << 16  # a scheduler's first message (its handshake) is a few dozen bytes


def _greeting_problem(connection: socket.socket, deadline: float) -> str | None:
    """Why the first message on ``connection`` is not a Dask scheduler's handshake (a
    length, then a msgpack'd table of compression, python and pickle protocol), or None."""
    import struct

    def receive(count: int) -> bytes | None:
        data = b""
        while len(data) < count:
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            connection.settimeout(left)
            try:
                chunk = connection.recv(count - len(data))
            except TimeoutError:
                return None
            except OSError as error:
                raise ValueError(f"--scheduler: the connection failed: {error.strerror or error}") from None
            if not chunk:
                return data
            data += chunk
        return data

    seconds = f"{SCHEDULER_TIMEOUT_S:g}"
    head = receive(8)
    if head is None:
        return f"it accepted the connection but sent nothing within {seconds} s"
    if len(head) < 8:
        return "it closed the connection without a greeting"
    (size,) = struct.unpack("<Q", head)
    if not 0 < size <= MAX_GREETING_BYTES:
        return "its first bytes are no Dask message"
    body = receive(size)
    if body is None:
        return f"its greeting did not arrive within {seconds} s"
    try:
        from distributed.protocol.core import loads
        from distributed.protocol.utils import unpack_frames

        frames, more = unpack_frames(body, partial=True)
        greeting = loads(frames, deserialize=False) if not more else None
    except Exception:  # noqa: BLE001 - whatever garbage makes the decoder raise
        greeting = None
    if not (isinstance(greeting, dict) and "python" in greeting and "compression" in greeting):
        return "its first message is no Dask handshake"
    return None


def available_cores() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


@contextlib.contextmanager
def cluster(scheduler: str | None = None, workers: int | None = None) -> Iterator[Any]:
    """A Dask client: of the scheduler at ``scheduler``, or of a local cluster of
    ``workers`` processes (default: one per core) with one thread each. ValueError if
    the scheduler cannot be reached, has no workers or runs another cablesim."""
    from distributed import Client, LocalCluster

    if scheduler is not None:
        check_address(scheduler)
        try:
            client = Client(scheduler, timeout=SCHEDULER_TIMEOUT_S)
        except Exception as error:  # noqa: BLE001 - OSError, TimeoutError, a protocol error, ...
            raise ValueError(f"--scheduler: cannot connect to the Dask scheduler at {scheduler}: "
                             f"{error}") from None
        with client:
            try:
                client.wait_for_workers(1, timeout=SCHEDULER_TIMEOUT_S)
            except TimeoutError:
                raise ValueError(f"--scheduler: the Dask scheduler at {scheduler} has no workers "
                                 f"(none joined within {SCHEDULER_TIMEOUT_S:g} s); start some with "
                                 f"`dask worker {scheduler}`") from None
            try:
                versions = set(client.run(_cablesim_version).values())
            except Exception as error:  # noqa: BLE001 - whatever a worker without cablesim raises
                raise ValueError(f"--scheduler: the workers at {scheduler} cannot run cablesim "
                                 f"({type(error).__name__}: {error}); install it where they run") from None
            if versions != {__version__}:
                raise ValueError(f"--scheduler: the workers run cablesim {', '.join(sorted(versions))}, "
                                 f"this is cablesim {__version__}: install the same version on both")
            yield client
        return
    n = available_cores() if workers is None else workers
    # Everything on 127.0.0.1; the scheduler's HTTP server (health, and the dashboard where
    # bokeh is installed) on a free port, so that two sweeps at once do not collide.
    with LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address="127.0.0.1:0", silence_logs=logging.ERROR) as local, \
            Client(local) as client:
        yield client


def _cablesim_version() -> str:
    import cablesim

    return cablesim.__version__


def worker_count(client: Any) -> int:
    return len(client.scheduler_info(n_workers=-1)["workers"])


def batch_size(runs: int, workers: int) -> int:
    return max(1, min(MAX_BATCH, math.ceil(runs / (workers * BATCHES_PER_WORKER))))


@dataclass
class Timing:
    """Where the time of a sweep went (s)."""

    elapsed_s: float = 0.0  # wall time of the runs on the cluster, from the first submit
    workers: int = 0
    batches: int = 0
    batch_runs: int = 0
    worker_busy_s: float = 0.0  # the batches' own times on their workers, summed
    simulate_s: float = 0.0  # of which simulate() itself
    result_bytes: int = 0  # rows sent back, pickled

    def describe(self) -> dict[str, Any]:
        capacity = self.elapsed_s * self.workers
        return {
            "elapsed_s": self.elapsed_s, "workers": self.workers, "batches": self.batches,
            "runs_per_batch": self.batch_runs, "worker_busy_s": self.worker_busy_s,
            "simulate_s": self.simulate_s,
            "run_setup_s": self.worker_busy_s - self.simulate_s,
            "idle_and_overhead_s": capacity - self.worker_busy_s,
            "worker_utilisation": self.worker_busy_s / capacity if capacity else None,
            "result_bytes": self.result_bytes,
        }


def execute(spec: SweepSpec, client: Any, runs: Sequence[int],
            on_batch: Callable[[list[dict[str, Any]]], None]) -> Timing:
    """Run ``runs`` on the cluster in batches; ``on_batch`` gets each batch's rows as it
    finishes (in any order)."""
    import pickle

    from distributed import as_completed

    timing = Timing(workers=worker_count(client))
    size = batch_size(len(runs), timing.workers)
    batches = [list(runs[i:i + size]) for i in range(0, len(runs), size)]
    timing.batches, timing.batch_runs = len(batches), size
    start = time.perf_counter()
    shared = client.scatter(spec, broadcast=True)
    futures = [client.submit(run_batch, shared, batch, pure=False) for batch in batches]
    for future in as_completed(futures):
        rows, batch_timing = future.result()
        timing.worker_busy_s += batch_timing["batch_s"]
        timing.simulate_s += batch_timing["simulate_s"]
        timing.result_bytes += len(pickle.dumps(rows))
        on_batch(rows)
    timing.elapsed_s = time.perf_counter() - start
    return timing


# ----------------------------------------------------------------------- the sweep
@dataclass
class SweepResult:
    spec: SweepSpec
    rows: list[dict[str, Any]]  # by run index
    adopted: int  # rows taken from a checkpoint or a finished folder
    timing: Timing = field(default_factory=Timing)

    @property
    def computed(self) -> int:
        return len(self.rows) - self.adopted


def run_sweep(spec: SweepSpec, target: Path, *, scheduler: str | None = None, workers: int | None = None,
              progress: Progress | None = None) -> SweepResult:
    """Every row of the sweep, adopting those that a killed or finished sweep of the same
    spec left for ``target`` (a checked output folder) and computing the rest."""
    digest = spec.digest()
    checkpoint = Checkpoint(target, digest)

    def earlier() -> dict[int, dict[str, Any]]:
        return {row["run"]: row for row in finished_rows(target, digest) + checkpoint.rows()
                if row["run"] < spec.total_runs}

    done = earlier()
    timing = Timing()
    if len(done) < spec.total_runs:
        with cluster(scheduler, workers) as client, checkpoint:  # nothing is written before both
            done = earlier()  # as they are now that this sweep holds the checkpoint
            adopted = len(done)
            pending = [k for k in range(spec.total_runs) if k not in done]
            if progress is not None:
                progress(adopted / spec.total_runs)

            def finished(rows: list[dict[str, Any]]) -> None:
                checkpoint.add(rows)
                done.update((row["run"], row) for row in rows)
                if progress is not None:
                    progress(len(done) / spec.total_runs)

            timing = execute(spec, client, pending, finished)
    else:
        adopted = len(done)
        if progress is not None:
            progress(1.0)
    return SweepResult(spec, [done[k] for k in range(spec.total_runs)], adopted, timing)


def rows_table(result: SweepResult) -> Any:
    """The rows as an Arrow table, with each run's replay command."""
    import pyarrow as pa

    rows = [row | {"replay": replay_command(result.spec, row["run"])} for row in result.rows]
    columns: dict[str, None] = {}
    for row in rows:
        columns.update(dict.fromkeys(row))
    return pa.table({name: pa.array([row.get(name) for row in rows]) for name in columns})


def write_results(out: Path, result: SweepResult, summary: dict[str, Any], provenance: dict[str, Any],
                  figures: list[str]) -> list[str]:
    """rows.parquet and summary.json of a sweep into ``out``; the names written."""
    import pyarrow.parquet as pq

    with output.atomic_file(out / ROWS_FILE) as staging:
        pq.write_table(rows_table(result), staging)
    document = {
        "provenance": provenance,
        "spec": result.spec.describe(),
        "runs": {"total": len(result.rows), "adopted": result.adopted, "computed": result.computed},
        "mass_convergence_tolerance": MASS_CONVERGENCE_TOLERANCE,
        **summary,
        "timing": result.timing.describe(),
        "figures": figures,
    }
    output.write_json(out / "summary.json", document)
    return [ROWS_FILE, "summary.json"]


def summarise(result: SweepResult) -> dict[str, Any]:
    """Per controller: counts, failure rate and causes, quantiles of every metric over
    the runs that finished (ok or failed a limit)."""
    spec = result.spec
    metrics = _metric_columns(spec, result.rows)
    controllers = {}
    for name in spec.controllers:
        rows = [row for row in result.rows if row["controller"] == name]
        failed = [row for row in rows if row["status"] != "ok"]
        causes: dict[str, int] = {}
        for row in failed:
            causes[failure_kind(row)] = causes.get(failure_kind(row), 0) + 1
        quantiles = {}
        for metric in metrics:
            values = np.array([row[metric] for row in rows if row.get(metric) is not None], dtype=float)
            if len(values):
                quantiles[metric] = {"mean": float(values.mean()),
                                     **{k: float(np.quantile(values, q)) for k, q in QUANTILES.items()}}
        controllers[name] = {
            "runs": len(rows), "ok": len(rows) - len(failed), "failed": len(failed),
            "failure_rate": len(failed) / len(rows), "failure_causes": causes,
            "mass_not_converged": sum(1 for row in rows if row["status"] in ("ok", "failed")
                                      and row.get("mass_convergence_time_s") is None),
            "mass_finished": sum(1 for row in rows if row["status"] in ("ok", "failed")),
            "mass_converged": sum(1 for row in rows if row["status"] in ("ok", "failed")
                                  and row.get("mass_convergence_time_s") is not None),
            "quantiles": quantiles,
        }
    failures = [{key: row[key] for key in ("run", "draw", "controller", "status", "cause")}
                | {"replay": replay_command(spec, row["run"])}
                for row in result.rows if row["status"] != "ok"]
    return {"controllers": controllers, "failed_runs": failures,
            "mass_convergence_tolerance": MASS_CONVERGENCE_TOLERANCE}


def _metric_columns(spec: SweepSpec, rows: list[dict[str, Any]]) -> list[str]:
    """The numeric columns that a run measured (not its identity or drawn values)."""
    skip = {"run", "draw", "failure_time_s", "wall_time_s", *(v.path for v in spec.vary)}
    columns: dict[str, None] = {}
    for row in rows:
        if row["status"] in ("ok", "failed"):
            columns.update(dict.fromkeys(
                key for key, value in row.items() if key not in skip
                and isinstance(value, int | float) and not isinstance(value, bool)))
    return list(columns)
