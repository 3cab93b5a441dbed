"""`cablesim design`: the spec of a design optimisation, its history in the output folder,
and its candidates on the Dask cluster the sweeps use.

A spec is a TOML file (``docs/design.md`` documents every key)::

    robot = "default"              # a built-in robot, or a robot file (relative to the spec)
    objective = "min_margin"       # feasible_fraction | min_margin | max_tension
    payload = 0.0                  # kg, carried at the platform's reference point
    interference_free = true       # no cable touching another or the platform at any task pose
    [task]
    min = [-0.3, -0.3, 0.8]        # m, world frame: the box the robot must hold
    max = [0.3, 0.3, 1.2]
    resolution = 5                 # grid points per axis, faces included
    orientations = [[0, 0, 0]]     # degrees; every grid position at each
    [[base_regions]]               # where base anchors may be mounted (m, world frame)
    cables = [0, 1]                # each of these anchors anywhere in the box
    min = [-1.0, 2.0, 2.5]
    max = [1.0, 2.5, 3.0]
    [[platform_regions]]           # optional: platform anchors (m, body frame)
    [optimiser]
    generations = 50
    population = 10                # members per design variable
    seed = 0
    tolerance = 0.01               # stop once the population's objective agrees to this share

Reading is strict, in the vocabulary of the robot file reader (:mod:`cablesim.io.strict`),
every problem at once (:class:`DesignSpecError`): types and ranges here, the relations
between the values (a min above its max, an anchor of the starting robot outside its
region, a cable in two regions) by :class:`cablesim.planning.design.DesignProblem`, whose
field names are the spec's. The interference check takes the cable diameter and the
platform's shape from the robot file (``[all_cables] diameter``, ``[platform] shape``).

The history
-----------
After every generation the output folder holds ``history.json``: the spec's digest and the
search's state (:class:`cablesim.planning.design.DesignState`: every generation's
evaluations and best design, the last population), from which a search is replayed without
evaluating a design twice. The folder is written whole each time (``history.json`` and the marker of
:mod:`cablesim.io.output`, swapped in atomically), so a run killed at any instant leaves
the last generation's. Run again with the same spec (the digest covers everything but
``generations`` and ``tolerance``, so raising either goes on), it resumes from there; a
folder holding another spec's history is refused, as is any folder that
:func:`cablesim.io.output.check_target` refuses (one cablesim did not write).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import tomllib
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from cablesim import __version__, checks
from cablesim.experiments.spec import read_robot
from cablesim.io import inputs, output, robot_file, strict
from cablesim.planning.design import (
    DEFAULT_GENERATIONS,
    DEFAULT_POPULATION,
    DEFAULT_TOLERANCE,
    FRAMES,
    MAX_RESOLUTION,
    OBJECTIVES,
    DesignError,
    DesignProblem,
    DesignResult,
    DesignState,
    Region,
    Task,
    optimise,
)
from cablesim.sim.scenario import RobotConfig

TOP_LEVEL_KEYS = ("robot", "objective", "payload", "interference_free", "task", "base_regions",
                  "platform_regions", "optimiser")
TASK_KEYS = ("min", "max", "resolution", "orientations")
REGION_KEYS = ("cables", "min", "max")
OPTIMISER_KEYS = ("generations", "population", "seed", "tolerance")
MAX_SPEC_BYTES = 1_000_000
MAX_GENERATIONS = 10_000  # the history holds every evaluation, ~30 bytes each, rewritten per generation
MAX_POPULATION = 1_000
MAX_SEED = 2**63 - 1
MAX_ORIENTATIONS = 1_000
HISTORY_FILE = "history.json"
DESIGN_FILE = "design.toml"
SUMMARY_FILE = "summary.json"
HISTORY_FORMAT = "cablesim design history"
Progress = Callable[[float], None]


class DesignSpecError(strict.FileProblems):
    """A design spec with one or more problems; ``problems`` lists them."""

    document = "design spec"


@dataclass(frozen=True, eq=False)
class DesignSpec:
    """A validated design spec. ``config`` is the starting robot's file, read."""

    source: str  # the spec file, for messages
    robot: str  # as the spec names it: a built-in name or the robot file's absolute path
    robot_data: dict[str, Any]  # the robot file's TOML data
    config: RobotConfig
    problem: DesignProblem
    generations: int
    population: int
    seed: int
    tolerance: float
    orientations_deg: list[list[float]]

    def describe(self) -> dict[str, Any]:
        """The spec as summary.json and the history record it."""
        p = self.problem
        regions = {f"{frame}_regions": [{"cables": list(r.cables), "min": r.min.tolist(),
                                         "max": r.max.tolist()} for r in getattr(p, f"{frame}_regions")]
                   for frame in FRAMES}
        return {"robot": self.robot, "objective": p.objective, "payload_kg": p.payload,
                "interference_free": p.interference_free,
                "task": {"min": p.task.min.tolist(), "max": p.task.max.tolist(),
                         "resolution": p.task.resolution, "orientations_deg": self.orientations_deg},
                **regions, "optimiser": {"generations": self.generations, "population": self.population,
                                         "seed": self.seed, "tolerance": self.tolerance},
                "digest": self.digest()}

    def digest(self) -> str:
        """What the search depends on, hashed: everything but when it stops (generations,
        tolerance), so that raising either goes on from the history; and cablesim's version."""
        identity = {"cablesim_version": __version__, "robot_data": self.robot_data, **self._problem(),
                    "population": self.population, "seed": self.seed}
        text = json.dumps(identity, sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def _problem(self) -> dict[str, Any]:
        """The problem as plain data, angles in radians as the search takes them."""
        p = self.problem
        return {"objective": p.objective, "payload_kg": p.payload, "interference_free": p.interference_free,
                "task": {"min": p.task.min.tolist(), "max": p.task.max.tolist(),
                         "resolution": p.task.resolution, "orientations": p.task.orientations.tolist()},
                **{f"{frame}_regions": [[list(r.cables), r.min.tolist(), r.max.tolist()]
                                        for r in getattr(p, f"{frame}_regions")] for frame in FRAMES}}


# ------------------------------------------------------------------------ reading
def load_design_spec(path: str | Path) -> DesignSpec:
    """Read and validate a design spec file; :class:`DesignSpecError` lists every problem."""
    path = Path(path)
    try:
        text = inputs.read_text(path, "design spec", MAX_SPEC_BYTES)
    except inputs.InputRefused as error:
        raise DesignSpecError(str(path), [error.reason]) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise DesignSpecError(str(path), [f"not valid TOML: {error}"]) from error
    return parse_design_spec(data, str(path), path.resolve().parent)


def parse_design_spec(data: dict[str, Any], source: str, folder: Path) -> DesignSpec:
    """A spec from its TOML data; ``folder`` is where a relative robot path starts."""
    read = strict.Reader()
    read.unknown(data, "", TOP_LEVEL_KEYS)
    robot, robot_data = read_robot(read, data.get("robot", "default"), folder)
    cfg = None
    if robot_data is not None:
        robot_folder = Path(robot).parent if Path(robot).is_absolute() else folder
        try:
            cfg = robot_file.from_data(robot_data, f"robot {robot}", name=Path(robot).stem,
                                       folder=robot_folder)
        except robot_file.RobotFileError as error:
            read.problems += [f"robot: {problem}" for problem in error.problems]
    objective = read.text(data, "objective", "objective", "min_margin", choices=tuple(OBJECTIVES))
    payload = read.number(data, "payload", "payload", 0.0, 0.0, checks.MAX_MASS_KG, unit="kg")
    interference_free = data.get("interference_free", True)
    if not isinstance(interference_free, bool):
        read.problem("interference_free", f"expected true or false, got {strict.kind(interference_free)} "
                     f"{checks.short(interference_free)}")
    task_table = read.table(data, "task", "task", TASK_KEYS, required=True)
    task, orientations = _task(read, task_table) if task_table is not None else (None, [])
    regions = {frame: _regions(read, data, f"{frame}_regions") for frame in FRAMES}
    optimiser = read.table(data, "optimiser", "optimiser", OPTIMISER_KEYS) or {}
    generations = read.integer(optimiser, "generations", "optimiser.generations", DEFAULT_GENERATIONS, 1,
                               MAX_GENERATIONS)
    population = read.integer(optimiser, "population", "optimiser.population", DEFAULT_POPULATION, 1,
                              MAX_POPULATION)
    seed = read.integer(optimiser, "seed", "optimiser.seed", 0, 0, MAX_SEED)
    tolerance = read.number(optimiser, "tolerance", "optimiser.tolerance", DEFAULT_TOLERANCE, 0.0, math.inf,
                            open_high=True)
    problem = None
    if cfg is not None and objective is not None and payload is not None and task is not None \
            and all(r is not None for r in regions.values()):
        try:
            problem = DesignProblem(cfg.robot, task, objective, regions["base"] or (),
                                    regions["platform"] or (), payload, cfg.wrench_min, cfg.wrench_max,
                                    interference_free is True, cfg.cable_diameter, cfg.platform_shape)
        except DesignError as error:
            read.problems += error.problems
    if read.problems:
        raise DesignSpecError(source, read.problems)
    assert cfg is not None and problem is not None and generations is not None and population is not None
    assert seed is not None and tolerance is not None
    return DesignSpec(source, robot, robot_data or {}, cfg, problem, generations, population, seed, tolerance,
                      orientations)


def _task(read: strict.Reader, table: dict) -> tuple[Task | None, list[list[float]]]:
    low, high = (read.numbers(table, key, f"task.{key}", 3, strict.REQUIRED, -checks.MAX_LENGTH_M,
                              checks.MAX_LENGTH_M, unit="m") for key in ("min", "max"))
    resolution = read.integer(table, "resolution", "task.resolution", 5, 2, MAX_RESOLUTION)
    raw = table.get("orientations", [[0.0, 0.0, 0.0]])
    orientations: list[list[float]] = []
    if not (isinstance(raw, list) and 1 <= len(raw) <= MAX_ORIENTATIONS):
        read.problem("task.orientations", f"expected a list of 1 to {MAX_ORIENTATIONS} orientations "
                     f"[θ1, θ2, θ3] (degrees), got {checks.short(raw)}")
    else:
        for k in range(len(raw)):
            angles = read.numbers({"o": raw[k]}, "o", f"task.orientations[{k}]", 3, strict.REQUIRED,
                                  -robot_file.MAX_ANGLE_DEG, robot_file.MAX_ANGLE_DEG, unit="°")
            if angles is not None:
                orientations.append(angles.tolist())
    if low is None or high is None or resolution is None or len(orientations) != len(raw):
        return None, orientations
    return Task(low, high, resolution, np.radians(orientations)), orientations


def _regions(read: strict.Reader, data: dict, key: str) -> tuple[Region, ...] | None:
    """The regions of ``[[key]]``, or None with their problems."""
    entries = data.get(key, [])
    if not (isinstance(entries, list) and all(isinstance(e, dict) for e in entries)):
        read.problem(key, f"expected tables [[{key}]], each with cables, min and max; got "
                     f"{strict.kind(entries)} {checks.short(entries)}")
        return None
    regions: list[Region] | None = []
    for i, entry in enumerate(entries):
        where = f"{key}[{i}]"
        read.unknown(entry, where, REGION_KEYS)
        cables = entry.get("cables", strict.REQUIRED)
        if not (isinstance(cables, list) and cables and all(isinstance(c, int) and not isinstance(c, bool)
                                                            and c >= 0 for c in cables)):
            given = ("nothing" if cables is strict.REQUIRED
                     else f"{strict.kind(cables)} {checks.short(cables)}")
            read.problem(f"{where}.cables", f"expected a non-empty list of cable numbers (from 0), got "
                         f"{given}")
            cables = None
        low = read.numbers(entry, "min", f"{where}.min", 3, strict.REQUIRED, -checks.MAX_LENGTH_M,
                           checks.MAX_LENGTH_M, unit="m")
        high = read.numbers(entry, "max", f"{where}.max", 3, strict.REQUIRED, -checks.MAX_LENGTH_M,
                            checks.MAX_LENGTH_M, unit="m")
        if cables is None or low is None or high is None:
            regions = None
        elif regions is not None:
            regions.append(Region(tuple(cables), low, high))
    return None if regions is None else tuple(regions)


# ------------------------------------------------------------------------ history
def read_history(target: Path, spec: DesignSpec) -> DesignState | None:
    """The state a run of ``spec`` left in ``target`` (None: none to resume). OutputRefused
    if ``target`` holds the history of another spec, or one that cannot be read."""
    path = target / HISTORY_FILE
    if not path.exists() and not path.is_symlink():
        return None
    try:
        document = json.loads(path.read_text(encoding="utf-8"))
        digest = document["spec_digest"] if document.get("format") == HISTORY_FORMAT else None
    except (OSError, ValueError, AttributeError, KeyError):
        digest = None
    if digest is None:
        raise output.OutputRefused(f"refusing to write the design to {str(target)!r}: its {HISTORY_FILE} is "
                                   "no design history this cablesim can read; choose a new folder for --out, "
                                   "or remove that folder yourself to start again")
    if digest != spec.digest():
        raise output.OutputRefused(
            f"refusing to write the design to {str(target)!r}: it holds the history of another design spec "
            f"(digest {digest}; {spec.source} has {spec.digest()}: the robot, task, regions, objective, "
            "payload, population or seed differ, or cablesim's version), which this run would replace; "
            "choose a new folder for --out, or remove that folder yourself to start again")
    try:
        return DesignState.from_json(document["state"])
    except (KeyError, TypeError, ValueError) as error:
        raise output.OutputRefused(f"refusing to write the design to {str(target)!r}: its {HISTORY_FILE} has "
                                   f"this spec's digest but its state does not read ({error}); remove that "
                                   "folder yourself to start again") from error


def write_history(folder: Path, spec: DesignSpec, state: DesignState) -> None:
    """``folder``/history.json, compact (it holds every evaluation of the search)."""
    document = {"format": HISTORY_FORMAT, "spec_digest": spec.digest(), "spec": spec.describe(),
                "variables": spec.problem.variables, "objective": spec.problem.objective,
                "state": state.to_json()}
    output.write_atomically(folder / HISTORY_FILE, json.dumps(document, separators=(",", ":")) + "\n")


class DaskMapper:
    """Candidates of a generation on a Dask cluster: one task per candidate, losses in order."""

    def __init__(self, client: Any) -> None:
        self.client = client

    def __call__(self, func: Callable[[np.ndarray], float], candidates: Iterable[np.ndarray]) -> list[float]:
        futures = self.client.map(func, list(candidates), pure=False)
        return list(self.client.gather(futures))


def run_design(spec: DesignSpec, target: Path, provenance: dict[str, Any], inputs: list[str], *,
               scheduler: str | None = None, workers: int | None = None, serial: bool = False,
               progress: Progress | None = None) -> DesignResult:
    """Search the designs of ``spec``, resuming from the history in ``target`` (a checked
    output folder) and writing it there after every generation (module docstring). The
    candidates run on the cluster at ``scheduler``, on a local cluster of ``workers``
    processes (default: one per core), or here with ``serial``."""
    from cablesim.experiments.sweep import cluster

    resume = read_history(target, spec)

    def save(state: DesignState) -> None:
        with output.atomic_directory(target, provenance, inputs) as staging:
            write_history(staging, spec, state)
        if progress is not None:
            progress(min(1.0, state.generation / spec.generations))

    def search(mapper: DaskMapper | None) -> DesignResult:
        return optimise(spec.problem, generations=spec.generations, population=spec.population,
                        seed=spec.seed, tolerance=spec.tolerance, mapper=mapper, resume=resume,
                        on_generation=save)

    if progress is not None:
        progress(0.0 if resume is None else min(1.0, resume.generation / spec.generations))
    finished = resume is not None and (resume.generation >= spec.generations
                                       or resume.converged(spec.tolerance))
    if serial or finished:  # no cluster to start for a search that is done
        result = search(None)
    else:
        with cluster(scheduler, workers) as client:
            result = search(DaskMapper(client))
    if progress is not None:
        progress(1.0)
    return result


# ------------------------------------------------------------------------ results
def summarise(spec: DesignSpec, result: DesignResult) -> dict[str, Any]:
    """The start and the best design: every measure, the objective, whether and where each
    interferes, the anchors that moved."""
    problem = result.problem
    sense, unit, what = OBJECTIVES[problem.objective]
    start, best = result.start_robot, result.best_robot
    moved = [{"variable": name, "start_m": float(a), "best_m": float(b)}
             for name, a, b in zip(problem.variables, result.state.start_x, result.best_x, strict=True)]
    last = result.state.history[-1]
    return {
        "objective": {"name": problem.objective, "sense": sense, "unit": unit, "meaning": what},
        "interference_free": problem.interference_free,
        "start": {"objective": result.start_objective, **problem.measure(start).as_dict(),
                  "interference": problem.interference(start).as_dict()},
        "best": {"objective": result.best_objective, **problem.measure(best).as_dict(),
                 "interference": problem.interference(best).as_dict()},
        "improved": result.improved,
        "variables": moved,
        "generations": last.generation,
        "evaluations": last.evaluations,
        "stopped": "converged" if result.converged else "generations",
    }


def design_config(spec: DesignSpec, result: DesignResult) -> RobotConfig:
    """The starting robot file with the best design's anchors."""
    return dataclasses.replace(spec.config, robot=result.best_robot)


def write_results(out: Path, spec: DesignSpec, result: DesignResult, summary: dict[str, Any],
                  provenance: dict[str, Any], figures: list[str]) -> list[str]:
    """history.json, design.toml (the best design as a robot file, checked by reading it
    back) and summary.json into ``out``; the names written."""
    write_history(out, spec, result.state)
    improved = "improved on" if result.improved else "no design beat"
    found = result.problem.interference(result.best_robot)
    cables = ("its cables interfere nowhere in the task" if found.free
              else f"its cables interfere at {found.interfering_poses} task poses")
    command = provenance.get("command", f"cablesim design {spec.source}")
    notes = [f"The best design of `{command}`: the anchors of {spec.robot}",
             f"placed for {result.problem.objective} ({improved} the start: "
             f"{_value(result.start_objective)} -> {_value(result.best_objective)}); the platform's mass is",
             f"the robot's own, without the spec's payload; {cables}."]
    text = robot_file.dump(design_config(spec, result), notes)
    output.write_atomically(out / DESIGN_FILE, text, check=lambda path: robot_file.load(path))
    output.write_json(out / SUMMARY_FILE, {"provenance": provenance, "spec": spec.describe(), **summary,
                                           "design_file": DESIGN_FILE, "history_file": HISTORY_FILE,
                                           "figures": figures})
    return [HISTORY_FILE, DESIGN_FILE, SUMMARY_FILE]


def _value(value: float | None) -> str:
    return "none" if value is None else f"{value:.6g}"
