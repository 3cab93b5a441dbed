"""Sweep specifications: a robot, controllers, and the robot-file fields that vary.

A spec is a TOML file (``docs/sweeps.md`` documents every key)::

    robot = "default"                 # a built-in robot, or a robot file (relative to the spec)
    controllers = ["adaptive", "slotine-li"]
    estimate = "table2"
    runs = 1000                       # draws; every controller runs every draw
    seed = 1
    duration = 10.0                   # s (default: the trajectory's)
    [set]                             # fields every draw shares (any value): the scenario
    "sensors.kind" = "pose"
    [vary]                            # any numeric field of the robot file, by its dotted path
    "platform.mass" = { normal = [15.0, 2.0] }
    "cables.0.base_anchor.2" = { uniform = [2.995, 3.005] }
    "control.kp.0" = { uniform = [50.0, 150.0], also = ["control.kp.1"] }  # one value, two fields
    [fail_if_above]                   # a finished run beyond one of these counts as failed
    final_position_error_m = 0.01

A controller may be a *variant*, a law with fields of its own set on top of ``[set]``, so
that a modification is compared with its law on the same draws::

    controllers = ["slotine-li", "slotine-li+composite"]
    [variants."slotine-li+composite"]
    law = "slotine-li"
    set = { "control.rate_hz" = 1000.0, "control.adaptation.composite" = true }

Reading is strict, in the robot file reader's vocabulary (:mod:`cablesim.io.strict`), and
every problem is reported at once (:class:`SpecError`): unknown keys with the nearest known
one, values of the wrong type or outside their range, a field path that the robot file
cannot hold, a distribution that makes no sense (negative standard deviation, uniform
low > high), and any draw that makes an invalid robot file (a mass drawn below zero), each
in the robot file reader's own words.

Draw ``d`` is a robot file: the robot's TOML data with the fields of ``[set]`` replaced and
every varied field set to a value drawn by a generator seeded with
``SeedSequence(seed, spawn_key=(d, crc32(path)))``. A
value therefore depends on the seed, the draw and the field alone: not on the worker
that runs it, the order, the other fields varied or the number of runs. Every controller
runs every draw (run ``k`` is draw ``k // len(controllers)`` of controller
``controllers[k % len(controllers)]``), so the laws are compared on the same robots, and
with the same sensor noise: its seed is drawn from ``SeedSequence(seed, spawn_key=(d,))``.
"""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import json
import math
import re
import tomllib
import zlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from cablesim import __version__, checks
from cablesim.control.laws import CONTROLLERS
from cablesim.io import inputs, strict
from cablesim.io import robot_file as config
from cablesim.sim import scenario

# The choices of `cablesim simulate --estimate`: the true parameters, or the robot file's [estimate].
ESTIMATES = ("table1", "table2")
TOP_LEVEL_KEYS = ("robot", "controllers", "variants", "estimate", "runs", "seed", "duration", "dt", "set",
                  "vary", "fail_if_above")
# Each distribution: its parameters, as a person writes them.
DISTRIBUTIONS = {
    "normal": "[mean, standard deviation]",
    "uniform": "[low, high]",
    "lognormal": "[μ, σ] of the value's natural logarithm",
    "choice": "[value, value, ...], each equally likely",
}
# Metrics a run can be failed on ([fail_if_above]); the sweep's rows have each as a column.
THRESHOLD_METRICS = ("rms_position_error_m", "max_position_error_m", "final_position_error_m",
                     "rms_orientation_error_rad", "final_orientation_error_rad", "max_tension_N",
                     "clamped_steps", "infeasible_steps", "mass_convergence_time_s",
                     "mass_convergence_after_change_s")
MAX_RUNS = 10_000_000
MAX_SPEC_BYTES = 1_000_000  # a spec is a page of TOML
MAX_SEED = 2**63 - 1
MAX_DRAW_PROBLEMS = 3  # invalid draws listed in full; the rest are counted
# Draws validated before the first run (a few ms each); a larger sweep's later draws are
# validated as they run, an invalid one a row of status "error" with the reader's problem.
CHECKED_DRAWS = 1_000
PROGRESS_DRAWS = 200  # from this many draws up front, the check shows its progress


class SpecError(strict.FileProblems):
    """A sweep specification with one or more problems; ``problems`` lists them."""

    document = "sweep spec"


@dataclass(frozen=True)
class Variation:
    """One varied robot-file field: its path and its distribution, and the fields that
    take the same value (``also``: the x, y and z of one noise level)."""

    path: str  # dotted, list entries by number: "cables.2.base_anchor.0"
    distribution: str  # a key of DISTRIBUTIONS
    parameters: tuple[float, ...]
    also: tuple[str, ...] = ()

    @property
    def paths(self) -> tuple[str, ...]:
        return (self.path, *self.also)

    def draw(self, seed: int, draw: int) -> float:
        """The value of draw ``draw``: depends on (seed, draw, path) only."""
        sequence = np.random.SeedSequence(seed, spawn_key=(draw, zlib.crc32(self.path.encode())))
        rng = np.random.default_rng(sequence)
        p = self.parameters
        if self.distribution == "normal":
            return float(rng.normal(p[0], p[1]))
        if self.distribution == "uniform":
            return float(rng.uniform(p[0], p[1]))
        if self.distribution == "lognormal":
            return float(rng.lognormal(p[0], p[1]))
        return p[int(rng.integers(len(p)))]


@dataclass(frozen=True, eq=False)
class Variant:
    """A controller of a spec that is a law with fields of its own: the robot file's data
    with ``[set]`` and then its ``set`` applied."""

    law: str  # a name of CONTROLLERS
    fixed: dict[str, Any]  # its set, as the spec gives it
    robot_data: dict[str, Any]


@dataclass(frozen=True, eq=False)
class SweepSpec:
    """A validated sweep. Picklable: workers get everything they need from it, with no
    file to read."""

    source: str  # the spec file, for messages
    robot: str  # as the spec names it: a built-in name or the robot file's absolute path
    robot_data: dict[str, Any]  # the robot file's TOML data, with [set] applied
    controllers: tuple[str, ...]  # the names the rows carry: a law's, or a variant's
    estimate: str
    runs: int  # draws
    seed: int
    duration: float
    dt: float
    vary: tuple[Variation, ...]
    fail_if_above: tuple[tuple[str, float], ...]
    fixed: dict[str, Any]  # [set] as the spec gives it
    variants: dict[str, Variant] = dataclasses.field(default_factory=dict)  # by name

    def law(self, controller: str) -> str:
        """The law a controller of the spec runs: its own name, or its variant's law."""
        return self.variants[controller].law if controller in self.variants else controller

    @property
    def total_runs(self) -> int:
        return self.runs * len(self.controllers)

    def run(self, k: int) -> tuple[int, str]:
        """(draw, controller) of run ``k``."""
        return k // len(self.controllers), self.controllers[k % len(self.controllers)]

    def noise_seed(self, draw: int) -> int:
        """The seed of the sensor noise of a draw (``simulate(..., seed=)``); every
        controller of the draw gets the same noise. 63 bits, for the int64 columns of Parquet."""
        return int(np.random.SeedSequence(self.seed, spawn_key=(draw,)).generate_state(1, np.uint64)[0]) >> 1

    def values(self, draw: int) -> dict[str, float]:
        """The varied fields of a draw, by path."""
        return {v.path: v.draw(self.seed, draw) for v in self.vary}

    def robot_file(self, draw: int, controller: str | None = None) -> dict[str, Any]:
        """The robot file's TOML data of a draw, for ``controller`` (a variant's fields set)."""
        variant = self.variants.get(controller or "")
        data = copy.deepcopy(self.robot_data if variant is None else variant.robot_data)
        values = self.values(draw)
        for variation in self.vary:
            for path in variation.paths:
                problem = _set(data, _keys(path), values[variation.path])
                assert problem is None, problem  # the spec was read only if every path could be set
        return data

    def base_config(self) -> scenario.RobotConfig:
        """The robot every draw starts from: the robot file with [set] applied."""
        return robot_config(self.robot_data, f"{self.source}, robot with [set]", self.robot)

    def config(self, draw: int, controller: str | None = None) -> scenario.RobotConfig:
        """The validated robot of a draw (for ``controller``: a variant's fields set);
        RobotFileError if the draw makes it invalid."""
        label = f"{self.source}, draw {draw}" + (f", {controller}" if controller in self.variants else "")
        return robot_config(self.robot_file(draw, controller), label, self.robot)

    def digest(self) -> str:
        """What the rows of this sweep depend on, hashed: everything but the number of
        runs (so that raising it keeps the runs done), and cablesim's version."""
        identity = {
            "cablesim_version": __version__, "robot_data": self.robot_data,
            "controllers": self.controllers, "estimate": self.estimate, "seed": self.seed,
            "duration": self.duration, "dt": self.dt, "fail_if_above": self.fail_if_above,
            "vary": [(v.paths, v.distribution, v.parameters) for v in self.vary],
        }
        if self.variants:  # (absent otherwise: the rows of a sweep without variants are kept)
            identity["variants"] = {name: (v.law, v.fixed) for name, v in self.variants.items()}
        text = json.dumps(identity, sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def describe(self) -> dict[str, Any]:
        """The spec as summary.json records it."""
        return {
            "robot": self.robot,
            "controllers": [{"name": name, "law": self.variants[name].law, "set": self.variants[name].fixed}
                            if name in self.variants else name for name in self.controllers],
            "estimate": self.estimate, "runs": self.runs, "seed": self.seed, "duration_s": self.duration,
            "dt_s": self.dt,
            "set": self.fixed,
            "vary": {v.path: {v.distribution: list(v.parameters)} | ({"also": list(v.also)} if v.also else {})
                     for v in self.vary},
            "fail_if_above": dict(self.fail_if_above), "digest": self.digest(),
        }


def robot_config(data: dict[str, Any], source: str, robot: str) -> scenario.RobotConfig:
    """A robot file's TOML data, read and validated by the robot file reader; ``robot`` as
    :func:`read_robot` gives it (a built-in name or the file's absolute path), so that a
    trajectory file it names resolves beside the robot file, as ``simulate`` resolves it."""
    folder = Path(robot).parent if Path(robot).is_absolute() else None
    return config.from_data(data, source, folder=folder)


def load_spec(path: str | Path, progress: Callable[[float], None] | None = None) -> SweepSpec:
    """Read and validate a sweep spec file, and the first :data:`CHECKED_DRAWS` draws it
    makes (``progress`` is told the fraction checked)."""
    path = Path(path)
    try:
        text = inputs.read_text(path, "sweep spec", MAX_SPEC_BYTES)
    except inputs.InputRefused as error:
        raise SpecError(str(path), [error.reason]) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise SpecError(str(path), [f"not valid TOML: {error}"]) from error
    return parse_spec(data, str(path), path.resolve().parent, progress)


def parse_spec(data: dict[str, Any], source: str, folder: Path,
               progress: Callable[[float], None] | None = None) -> SweepSpec:
    """A spec from its TOML data; ``folder`` is where a relative robot path starts."""
    read = strict.Reader()
    read.unknown(data, "", TOP_LEVEL_KEYS)
    robot, robot_data = read_robot(read, data.get("robot", "default"), folder)
    fixed = read.table(data, "set", "set", None)  # None: no [set], or one whose problem is said
    if robot_data is not None and "set" in data:
        robot_data = None if fixed is None else _fixed(read, fixed, robot_data)
    fixed = fixed or {}
    controllers, variants = _controllers(read, data.get("controllers", ["adaptive"]),
                                         data.get("variants", {}), robot, robot_data)
    estimate = read.text(data, "estimate", "estimate", "table2", choices=ESTIMATES)
    runs = read.integer(data, "runs", "runs", 100, 1, MAX_RUNS)
    seed = read.integer(data, "seed", "seed", 0, 0, MAX_SEED)
    base = None
    if robot_data is not None:
        try:
            base = robot_config(robot_data, f"robot {robot}", robot)
        except config.RobotFileError as error:
            label = "robot with [set]" if fixed else "robot"
            read.problems += [f"{label}: {p}" for p in error.problems]
    duration = None  # without a robot, its problems are reported
    if base is not None or "duration" in data:
        default = None if base is None else base.trajectory.duration
        duration = read.number(data, "duration", "duration", default, 0.0, config.MAX_DURATION_S,
                               open_low=True, unit="s")
    dt = read.number(data, "dt", "dt", 1e-3, 0.0, config.MAX_DURATION_S, open_low=True, unit="s")
    if duration is not None and dt is not None:
        steps = round(duration / dt)
        if steps < 1 or abs(steps * dt - duration) > 1e-9 * duration:
            read.problem("dt", f"{dt:g} s must divide the duration {duration:g} s into whole steps")
    vary = _variations(read, read.table(data, "vary", "vary", None) or {}, robot_data)
    if base is not None and duration is not None:  # every run of the sweep is this long
        from cablesim.sim.simulator import late_events

        for note in late_events(base.plant, duration):
            read.problem("duration", f"{duration:g} s, but {note.split(' comes after')[0]} comes after it: "
                         "every run would end before it happens; lengthen the duration or move the event")
        sensors = base.loop.sensors
        if sensors.kind != "ideal" and sensors.latency_s >= duration:
            read.problem("duration", f"{duration:g} s is not longer than sensors.latency_s = "
                         f"{sensors.latency_s:g} s: no sample would reach the controller")
    for name in controllers:  # a law it cannot run, said before any run (a variant's: in _controllers)
        if base is not None and name not in variants and (problem := _law_problem(base, name)):
            read.problem("controllers", f"{name}: {problem}")
    setters = [("[set]", fixed)] + [(f"the set of variant {name!r}", v.fixed)
                                    for name, v in variants.items()]
    for where, table in setters:  # a field is set for every draw or varied, not both
        for raw_path in table:
            path = _canonical_path(raw_path)
            for variation in vary:
                both = [p for p in variation.paths if p == path]  # (a list set, one entry varied: fine)
                if both:
                    read.problem(_vary_path(variation.path), f"{both[0]} is also in {where} ({raw_path} = "
                                 f"{checks.short(table[raw_path])}): a field is either set for every draw "
                                 "or varied, not both")
    # (a [vary] whose entries were refused above already has its problem: no follow-on one)
    if not data.get("vary") and runs is not None and runs > 1 and base is not None and not _noisy(base):
        read.problem("vary", f"nothing is varied and the robot's sensors have no noise, so the {runs} "
                     f"draws (× {len(controllers) or 1} controllers) would all be the same run; vary a "
                     "field in [vary], give [sensors] noise (each draw has its own noise seed), or set "
                     "runs = 1")
    thresholds = _thresholds(read, read.table(data, "fail_if_above", "fail_if_above", THRESHOLD_METRICS)
                             or {})
    if read.problems:
        raise SpecError(source, read.problems)
    assert robot_data is not None and runs is not None and seed is not None and estimate is not None
    assert duration is not None and dt is not None
    spec = SweepSpec(source, robot, robot_data, controllers, estimate, runs, seed, duration, dt,
                     vary, thresholds, fixed, variants)
    _check_draws(spec, progress)
    return spec


def _law_problem(cfg: scenario.RobotConfig, law: str) -> str | None:
    """Why ``law`` cannot run on the robot file ``cfg`` whatever the draw, or None: what
    make_controller and simulate would refuse at every run (they ask the same questions)."""
    from cablesim.sim.simulator import pid_plant_problem

    if cfg.gains is None:
        return None  # a motion pattern's robot: its problem is said where the robot is read
    if law == "mpc":
        return cfg.gains.mpc.run_problem(cfg.robot.n_cables, cfg.loop.control_rate_hz, cfg.gains.observer)
    if law == "pid":
        return pid_plant_problem(cfg.loop.actuators)
    return None


def _noisy(cfg: scenario.RobotConfig) -> bool:
    """Whether runs of the same robot differ by their noise seed alone."""
    sensors = cfg.loop.sensors
    return sensors.kind != "ideal" and bool(any(sensors.pose_noise_std) or sensors.encoder_noise_std)


def read_robot(read: strict.Reader, robot: object, folder: Path) -> tuple[str, dict | None]:
    """(the robot as named, its TOML data) of a spec's ``robot``: a built-in name or a robot
    file relative to ``folder`` (the spec's; then its absolute path), its problem said."""
    if not isinstance(robot, str) or not robot:
        read.problem("robot", f"expected a built-in robot's name or a robot file, got {checks.short(robot)}")
        return "", None
    if robot in config.robot_names():
        text = config.builtin_text(robot)
    else:
        path = folder / robot
        try:
            text = inputs.read_text(path, "robot file", config.MAX_FILE_BYTES)
        except inputs.InputRefused as error:
            read.problem("robot", f"{str(path)!r}: {error.reason}; not a readable robot file, nor a "
                         f"built-in robot ({', '.join(config.robot_names())})")
            return robot, None
        robot = str(path.resolve())
    try:
        return robot, tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        read.problem("robot", f"{robot}: not valid TOML: {error}")
        return robot, None


VARIANT_KEYS = ("law", "set")
MAX_VARIANT_NAME = 60  # a column value and a legend entry


def _controllers(read: strict.Reader, value: object, table: object, robot: str,
                 robot_data: dict[str, Any] | None) -> tuple[tuple[str, ...], dict[str, Variant]]:
    """The controllers' names (``value``) and the variants among them (``table``, the
    spec's [variants]), each variant's robot file validated (its problems said under its
    table)."""
    if not (isinstance(value, list) and value and all(isinstance(v, str) for v in value)):
        read.problem("controllers", f"expected a list of controller names ({', '.join(CONTROLLERS)}, or "
                     f"of [variants]), got {checks.short(value)}")
        return (), {}
    if not isinstance(table, dict):
        read.problem("variants", f"expected a table of variants, got {checks.short(table)}")
        return (), {}
    variants: dict[str, Variant] = {}
    for name, entry in table.items():
        where = f"variants.{json.dumps(name, ensure_ascii=False)}"
        if not (0 < len(name) <= MAX_VARIANT_NAME and name.strip() == name):
            read.problem(where, f"a variant's name has 1 to {MAX_VARIANT_NAME} characters without "
                         "surrounding spaces")
            continue
        if name in CONTROLLERS:
            read.problem(where, f"{name!r} is a law's name; a variant needs its own (e.g. "
                         "\"slotine-li+composite\")")
            continue
        if not isinstance(entry, dict):
            read.problem(where, f"expected a table with law and set, got {checks.short(entry)}")
            continue
        read.unknown(entry, where, VARIANT_KEYS)
        law = read.text(entry, "law", f"{where}.law", strict.REQUIRED, choices=CONTROLLERS)
        fields = read.table(entry, "set", f"{where}.set", None)
        if not entry.get("set"):
            read.problem(f"{where}.set", "a variant sets at least one field (else it is its law)")
            continue
        if law is None or fields is None or robot_data is None:
            continue
        data = _fixed(read, fields, robot_data, where=f"{where}.set")
        if data is None:
            continue
        try:
            cfg = robot_config(data, f"variant {name!r}", robot)
        except config.RobotFileError as error:
            read.problems += [f"{where}: {p}" for p in error.problems]
            continue
        if problem := _law_problem(cfg, law):  # a law its robot file cannot run, said before any run
            read.problem("controllers", f"{name}: {problem}")
        variants[name] = Variant(law, fields, data)
    for name in value:
        if name not in CONTROLLERS and name not in table:
            read.problem("controllers", f"unknown controller {name!r}; "
                         f"{strict.hint(name, (*CONTROLLERS, *table))}, or a table [variants.\"{name}\"]")
    if len(set(value)) < len(value):
        read.problem("controllers", f"each controller once, got {checks.short(value)}")
    return tuple(value), variants


def _finite(value: object) -> bool:
    return strict.is_number(value) and math.isfinite(value)


def _canonical_path(text: str) -> str:
    """"cables[2].base_anchor[0]" (the robot reader's spelling) -> "cables.2.base_anchor.0"."""
    return re.sub(r"\[(\d+)\]", r".\1", text)


def _vary_path(path: str) -> str:
    """The spec's own path of a [vary] entry: vary."platform.mass"."""
    return f"vary.{json.dumps(path, ensure_ascii=False)}"


def _variations(read: strict.Reader, table: dict, robot_data: dict | None) -> tuple[Variation, ...]:
    variations: list[Variation] = []
    taken: set[str] = set()
    for raw_path, entry in table.items():
        where = _vary_path(raw_path)
        also: object = []
        if isinstance(entry, dict) and "also" in entry:
            entry = dict(entry)
            also = entry.pop("also")
        if not (isinstance(also, list) and all(isinstance(a, str) for a in also)):
            read.problem(f"{where}.also", "expected a list of field paths that take the same value, got "
                         f"{checks.short(also)}")
            continue
        paths = [_canonical_path(p) for p in (raw_path, *also)]
        malformed = [p for p in paths if not all(p.split("."))]
        if malformed:
            read.problem(where, f"{malformed[0]!r} is no field path; a path is names and list numbers "
                         "joined by dots, e.g. platform.mass or cables.0.base_anchor.2")
            continue
        twice = [p for p in paths if p in taken or paths.count(p) > 1]
        if twice:
            read.problem(where, f"{twice[0]} is varied twice")
            continue
        taken.update(paths)
        variation = _distribution(read, where, paths, entry)
        if variation is None:
            continue
        if robot_data is not None:
            found = [problem for path in paths
                     if (problem := _set(copy.deepcopy(robot_data), _keys(path), variation.parameters[0]))]
            if found:
                for problem in found:
                    read.problem(where, problem)
                continue
        variations.append(variation)
    return tuple(variations)


def _keys(path: str) -> tuple[str | int, ...]:
    return tuple(int(k) if k.isdigit() else k for k in path.split("."))


def _distribution(read: strict.Reader, where: str, paths: list[str], entry: object) -> Variation | None:
    if not (isinstance(entry, dict) and len(entry) == 1):
        read.problem(where, "expected one distribution, e.g. { normal = [mean, std] } or "
                     f"{{ uniform = [low, high] }}; got {checks.short(entry)}")
        return None
    ((kind, parameters),) = entry.items()
    if kind not in DISTRIBUTIONS:
        read.problem(where, f"unknown distribution {kind!r}; {strict.hint(kind, DISTRIBUTIONS)}")
        return None
    expected = DISTRIBUTIONS[kind]
    count_ok = isinstance(parameters, list) and (len(parameters) >= 1 if kind == "choice"
                                                 else len(parameters) == 2)
    if not (count_ok and all(map(_finite, parameters))):
        read.problem(where, f"{kind} takes {expected} (finite numbers), got {checks.short(parameters)}")
        return None
    if kind in ("normal", "lognormal") and parameters[1] < 0:
        what = "standard deviation" if kind == "normal" else "σ"
        read.problem(where, f"the {what} of a {kind} distribution must be ≥ 0, got {parameters[1]}")
        return None
    if kind == "uniform" and parameters[0] > parameters[1]:
        read.problem(where, f"uniform [low, high] needs low ≤ high, got low = {parameters[0]} > "
                     f"high = {parameters[1]}")
        return None
    values = tuple(parameters if kind == "choice" else (float(p) for p in parameters))
    return Variation(paths[0], kind, values, tuple(paths[1:]))


def _fixed(read: strict.Reader, table: dict, robot_data: dict[str, Any], where: str = "set"
           ) -> dict[str, Any] | None:
    """The robot file's data with the fields of ``table`` ([set], or a variant's set at
    ``where``) replaced (any TOML value: the scenario every draw shares), or None with the
    problems."""
    data = copy.deepcopy(robot_data)
    ok = True
    label = where
    for raw_path, value in table.items():
        path = _canonical_path(raw_path)
        where = f"{label}.{json.dumps(raw_path, ensure_ascii=False)}"
        if not all(path.split(".")):
            read.problem(where, f"{raw_path!r} is no field path")
            ok = False
        elif problem := _set(data, _keys(path), value, numeric=False):
            read.problem(where, problem)
            ok = False
    return data if ok else None


def _set(data: dict[str, Any], keys: tuple[str | int, ...], value: Any, numeric: bool = True) -> str | None:
    """Set the field at ``keys`` of a robot file's data to ``value``; a table the file
    leaves out (a section with its defaults) is created. A ``numeric`` field must be a
    number where the file has it. The problem, if it cannot be set."""
    node: Any = data
    for depth, key in enumerate(keys):
        here = ".".join(str(k) for k in keys[:depth]) or "the robot file"
        last = depth == len(keys) - 1
        if isinstance(node, dict):
            if isinstance(key, int):
                return f"{here} is a table, not a list: it has no entry {key}"
            if last:
                if numeric and key in node and not _finite(node[key]):
                    return _not_a_number(".".join(map(str, keys)), node[key])
                node[key] = value
                return None
            node = node.setdefault(key, {})
        elif isinstance(node, list):
            if not isinstance(key, int):
                return f"{here} is a list: name its entries by number, e.g. {here}.0"
            if key >= len(node):
                return f"{here} has {len(node)} entries (0 to {len(node) - 1}), not {key}"
            if last:
                if numeric and not _finite(node[key]):
                    return _not_a_number(".".join(map(str, keys)), node[key])
                node[key] = value
                return None
            node = node[key]
        else:
            return f"{here} is {strict.kind(node)}, it has no field {key}"
    return None


def _not_a_number(path: str, value: object) -> str:
    if isinstance(value, dict):
        first = next(iter(value), "…")
        return f"{path} is a table; vary one of its numbers, e.g. {path}.{first}"
    if isinstance(value, list):
        return f"{path} is a list of {len(value)}; vary one entry, e.g. {path}.0"
    return f"{path} is {strict.kind(value)} ({value!r}), not a number"


def _thresholds(read: strict.Reader, table: dict) -> tuple[tuple[str, float], ...]:
    limits = [(key, read.number(table, key, f"fail_if_above.{key}", strict.REQUIRED, -math.inf, math.inf,
                                open_low=True, open_high=True)) for key in table if key in THRESHOLD_METRICS]
    return tuple((key, limit) for key, limit in limits if limit is not None)


def _check_draws(spec: SweepSpec, progress: Callable[[float], None] | None = None) -> None:
    """Every draw must make a valid robot file: a problem among the first
    :data:`CHECKED_DRAWS` is reported before any run (the others as they run)."""
    invalid = []
    checked = min(spec.runs, CHECKED_DRAWS) if spec.vary else 0
    if checked < PROGRESS_DRAWS:  # checked in a moment: a progress line would only be noise
        progress = None
    for draw in range(checked):
        try:
            for controller in (None, *spec.variants):
                spec.config(draw, controller)
        except config.RobotFileError as error:
            invalid.append((draw, error.problems))
        if progress is not None and (draw + 1) % max(1, checked // 100) == 0:
            progress((draw + 1) / checked)
    if progress is not None and checked:
        progress(1.0)
    if not invalid:
        return
    if len(invalid) == checked:  # a field the robot file cannot have, most likely: say it once
        raise SpecError(spec.source, [f"every draw makes an invalid robot; draw 0: {problem}"
                                      for problem in invalid[0][1]])
    problems = []
    for draw, found in invalid[:MAX_DRAW_PROBLEMS]:
        values = ", ".join(f"{path} = {value:.6g}" for path, value in spec.values(draw).items())
        problems.append(f"draw {draw} ({values}) makes an invalid robot: {'; '.join(found)}")
    if len(invalid) > MAX_DRAW_PROBLEMS:
        of = f"the first {checked:,}" if checked < spec.runs else f"{spec.runs}"
        problems.append(f"... {len(invalid)} of {of} draws are invalid in all")
    problems.append("narrow the distributions (a uniform one stays within its bounds) so that every "
                    "draw is a valid robot file")
    raise SpecError(spec.source, problems)
