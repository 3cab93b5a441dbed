"""Property-based fuzzing of robot files.

Every built-in robot file (and a circle and a min-jerk variant of the default, for the
angle fields) is mutated at one field: deleted, renamed, retyped, scaled, made NaN or
infinite, or given an unknown key beside it. Each mutated file must either load, and then
carry the mutated value (read back from its dump, which must itself load as the same
robot), or raise a RobotFileError each of whose problems names the mutated field or a
table holding it. Anything else fails: another exception, a warning (pytest turns them
into errors), a NaN or an unknown key that loads.

Example counts come from the hypothesis profile of tests/conftest.py.
"""

from __future__ import annotations

import copy
import math
import pathlib
import re
import tempfile
import tomllib
from importlib import resources
from typing import Any

import numpy as np
import pytest
from hypothesis import assume, event, given
from hypothesis import strategies as st

from cablesim.control import gains
from cablesim.io import robot_file, toml
from cablesim.model.patterns import NAMES as PATTERNS
from cablesim.sim import check, scenario

Path = tuple[str | int, ...]


def _text(name: str) -> str:
    return (resources.files("cablesim") / "robots" / f"{name}.toml").read_text(encoding="utf-8")


def _variant(trajectory: dict) -> dict:
    data = tomllib.loads(_text("default"))
    data["trajectory"] = trajectory
    return data


BASES: dict[str, dict] = {name: tomllib.loads(_text(name)) for name in robot_file.robot_names()} | {
    "default+circle": _variant({"kind": "circle", "center": [0.0, 0.1, 1.0], "radius": 0.2, "period": 5.0,
                                "duration": 5.0, "orientation": [10.0, -5.0, 30.0]}),
    "default+min-jerk": _variant({"kind": "min-jerk", "start": [0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
                                  "goal": [0.2, -0.1, 1.1, 5.0, -4.0, 20.0], "duration": 2.0}),
    "default+loop": tomllib.loads(_text("default")) | {  # every section of the loop, each field set
        "control": tomllib.loads(_text("default"))["control"] | {"rate_hz": 500.0},
        "sensors": {"kind": "encoders", "rate_hz": 250.0, "latency_s": 0.004,
                    "pose_noise_std": [0.001, 0.001, 0.002, 0.1, 0.1, 0.2], "encoder_resolution": 1e-5,
                    "encoder_noise_std": 1e-4, "encoder_offset": [0.001, 0.0, -0.001, 0.0, 0.002, 0.0],
                    "estimator": "observer", "estimator_bandwidth_hz": 25.0},
        "actuators": {"time_constant_s": 0.01, "rate_limit": 5000.0, "min": 1.0, "max": [900.0] * 6},
        "model_error": {"platform_anchor_errors": [[0.001, 0.0, 0.0]] * 6,
                        "base_anchor_errors": [[0.0, 0.002, -0.001]] * 6, "mass": 14.5,
                        "center_of_mass": [0.0, 0.001, 0.01]},
        "events": [
            {"kind": "payload-attach", "time": 2.0, "mass": 3.0,
             "inertia": {"xx": 0.1, "yy": 0.1, "zz": 0.2, "xy": 0.0, "xz": 0.0, "yz": 0.0},
             "center_of_mass": [0.0, 0.0, 0.0]},
            {"kind": "payload-release", "time": 6.0, "mass": 1.0},
            {"kind": "wrench", "time": 1.0, "wrench": [0.0, 0.0, -10.0, 0.0, 0.0, 1.0], "duration": 2.0,
             "shape": "sine", "frequency_hz": 2.0, "phase_deg": 30.0},
            {"kind": "cable-break", "time": 8.0, "cable": 2, "detection_delay_s": 0.05, "detected": True},
        ],
    },
}
KNOWN_KEYS = {*robot_file.TOP_LEVEL_KEYS, *robot_file.PLATFORM_KEYS, *robot_file.INERTIA_KEYS,
              *robot_file.CABLE_KEYS, *robot_file.TENSION_KEYS, *robot_file.WRENCH_BOX_KEYS, *gains.GAIN_KEYS,
              *(key for keys in robot_file.TRAJECTORY_KEYS.values() for key in keys),
              robot_file.CONTROL_RATE_KEY,
              *robot_file.SENSOR_KEYS, *robot_file.ACTUATOR_KEYS, *robot_file.MODEL_ERROR_KEYS,
              *robot_file.SIMULATION_KEYS, *robot_file.WORKSPACE_KEYS,
              *(key for keys in robot_file.EVENT_KEYS.values() for key in keys)}


def _paths(data: Any, prefix: Path = ()) -> list[Path]:
    """Every value's path: tables, their keys, list items, their items."""
    out: list[Path] = []
    items = data.items() if isinstance(data, dict) else enumerate(data) if isinstance(data, list) else ()
    for key, value in items:
        out.append(prefix + (key,))
        out += _paths(value, prefix + (key,))
    return out


def _get(data: Any, path: Path) -> Any:
    for key in path:
        data = data[key]
    return data


PATHS = {name: _paths(data) for name, data in BASES.items()}
TABLES = {name: [()] + [p for p in PATHS[name] if isinstance(_get(data, p), dict)]
          for name, data in BASES.items()}
BARE = re.compile(r"[A-Za-z0-9_-]+")


def _render(path: Path) -> str:
    """A path as the reader names it: platform.inertia.xx, cables[2].base_anchor[1]."""
    text = ""
    for key in path:
        if isinstance(key, int):
            text += f"[{key}]"
        else:
            name = key if BARE.fullmatch(key) else f'"{key}"'
            text += f".{name}" if text else name
    return text


def _names(*paths: Path) -> set[str]:
    return {_render(path[:k]) for path in paths for k in range(1, len(path) + 1)}


def _assert_problems_name(error: robot_file.RobotFileError, names: set[str]) -> None:
    """Each problem starts with, or mentions as a whole word, one of the names."""
    patterns = [re.compile(r"(?<![\w.\"])" + re.escape(name) + r"(?![\w\"])") for name in names]
    for problem in error.problems:
        assert any(p.search(problem) for p in patterns), (problem, sorted(names))


def _contained(mutated: Any, dumped: Any) -> bool:
    """Whether the value a file was given is what the loaded robot has (dumped back)."""
    if isinstance(mutated, dict):
        return isinstance(dumped, dict) and all(k in dumped and _contained(v, dumped[k])
                                                for k, v in mutated.items())
    if isinstance(mutated, str):
        return mutated == dumped
    if isinstance(mutated, list) and mutated and all(isinstance(v, dict) for v in mutated):
        return isinstance(dumped, list) and len(dumped) == len(mutated) and all(
            _contained(m, d) for m, d in zip(mutated, dumped, strict=True))
    # A number or a vector: a limit may read back as one number, a gain given as one number
    # reads back as its vector.
    values, back = np.asarray(mutated, dtype=float), np.asarray(dumped, dtype=float)
    try:
        values, back = np.broadcast_arrays(values, back)
    except ValueError:
        return False
    return bool(np.array_equal(back, values))


def _loads(data: dict, name: str) -> scenario.RobotConfig:
    return robot_file.loads(toml.toml_text(data), "fuzz.toml", name)


def _outcome(data: dict, base: str, names: set[str], mutated_path: Path | None = None,
             mutated: Any = None, must_fail: bool = False) -> scenario.RobotConfig | None:
    """Load the mutated file; check what it gives against the rules of the module docstring."""
    try:
        cfg = _loads(data, base)
    except robot_file.RobotFileError as error:
        event("refused")
        _assert_problems_name(error, names)
        return None
    event("loaded")
    assert not must_fail, "a mutation that no robot file may have was accepted"
    dumped = robot_file.dump(cfg)
    assert robot_file.loads(dumped, "dump") == cfg
    if mutated_path is not None:
        assert _contained(mutated, _get(tomllib.loads(dumped), mutated_path)), (mutated_path, mutated)
    return cfg


bases = st.sampled_from(sorted(BASES))
keys = st.text(alphabet="abcdefghijklmnopqrstuvwxyz_-. 0123456789XYZ", min_size=1, max_size=12)


@st.composite
def typos(draw, key: str) -> str:
    """A near miss of ``key``, as a person mistypes it, or any other key."""
    kind = draw(st.sampled_from(["drop", "double", "swap", "upper", "plural", "other"]))
    if kind == "other" or len(key) < 2:
        return draw(keys)
    i = draw(st.integers(0, len(key) - 2))
    return {"drop": key[:i] + key[i + 1:], "double": key[:i] + key[i] + key[i:],
            "swap": key[:i] + key[i + 1] + key[i] + key[i + 2:], "upper": key.upper(),
            "plural": key + "s"}[kind]


scalars = st.one_of(st.text(max_size=8), st.booleans(), st.integers(-2**63, 2**63 - 1),
                    st.floats(allow_nan=False))
values = st.one_of(
    scalars, st.lists(scalars, max_size=7), st.lists(st.floats(allow_nan=False), min_size=3, max_size=3),
    st.dictionaries(st.sampled_from(["mass", "min", "max", "kind", "xx"]) | keys, scalars, max_size=3),
    st.lists(st.dictionaries(st.sampled_from(["platform_anchor", "base_anchor"]) | keys,
                             st.lists(st.floats(-3, 3), min_size=3, max_size=3), max_size=2),
             min_size=1, max_size=2),
)
FACTORS = [-1.0, 0.0, 1e-300, 1e-9, 0.5, 1.0 + 1e-9, 2.0, 10.0, 1e6, 1e9, 1e300]
factors = st.sampled_from(FACTORS) | st.floats(-1e3, 1e3)


def _drawn_path(draw: st.DrawFn, base: str) -> Path:
    return draw(st.sampled_from(PATHS[base]))


def _without(data: dict, path: Path) -> dict:
    data = copy.deepcopy(data)
    del _get(data, path[:-1])[path[-1]]
    return data


def _with(data: dict, path: Path, value: Any) -> dict:
    data = copy.deepcopy(data)
    _get(data, path[:-1])[path[-1]] = value
    return data


def _kind_of_file(base: str, path: Path) -> bool:
    """Whether ``path`` is the ``motion`` of a file of another motion pattern than 3R3T: its
    kind. Without it (or under another name) the file reads as a 3R3T one, whose problems are
    those of every other field (a platform without its inertia, too few cables), not of motion."""
    return path == ("motion",) and BASES[base].get("motion", "3R3T") != "3R3T"


@given(st.data())
def test_a_deleted_field_is_a_default_or_a_problem_naming_it(data):
    base = data.draw(bases, label="robot")
    path = _drawn_path(data.draw, base)
    assume(not _kind_of_file(base, path))
    _outcome(_without(BASES[base], path), base, _names(path))


@given(st.data())
def test_a_renamed_key_is_a_problem_naming_it(data):
    base = data.draw(bases, label="robot")
    path = data.draw(st.sampled_from([p for p in PATHS[base] if isinstance(p[-1], str)]), label="path")
    new = data.draw(typos(path[-1]), label="new key")
    assume(new != path[-1] and not _kind_of_file(base, path))
    parent = _get(BASES[base], path[:-1])
    renamed = copy.deepcopy(BASES[base])
    table = _get(renamed, path[:-1])
    table[new] = table.pop(path[-1])
    unknown = new not in KNOWN_KEYS
    _outcome(renamed, base, _names(path, path[:-1] + (new,)), must_fail=unknown and new not in parent)


@given(st.data())
def test_a_retyped_value_loads_as_given_or_is_a_problem_naming_it(data):
    base = data.draw(bases, label="robot")
    path = _drawn_path(data.draw, base)
    value = data.draw(values, label="value")
    assume(not (_kind_of_file(base, path) and value in PATTERNS))  # another kind of file, as above
    _outcome(_with(BASES[base], path, value), base, _names(path), path, value)


def _scaled(value: Any, factor: float) -> Any:
    if isinstance(value, bool) or isinstance(value, str):
        return value
    if isinstance(value, int | float):
        return value * factor
    if isinstance(value, list):
        return [_scaled(v, factor) for v in value]
    return {k: _scaled(v, factor) for k, v in value.items()}


@pytest.mark.slow  # 11 s of whole robots checked; the other fuzz profiles stay quick
@given(st.data())
def test_scaled_numbers_load_and_check_or_are_a_problem_naming_them(data):
    base = data.draw(bases, label="robot")
    path = _drawn_path(data.draw, base)
    factor = data.draw(factors, label="factor")
    value = _scaled(_get(BASES[base], path), factor)
    cfg = _outcome(_with(BASES[base], path, value), base, _names(path), path, value)
    if cfg is not None:  # what `cablesim check` reports: every fact of the right kind
        facts = check.check(cfg)
        assert facts["cables"] == cfg.robot.n_cables
        assert isinstance(facts["home_feasible"], bool) and isinstance(facts["path_feasible"], bool)
        assert facts["home_feasible"] == (facts["home_margin_N"] >= 0)


@given(st.data())
def test_nan_is_always_a_problem_and_inf_only_an_upper_tension_limit(data):
    base = data.draw(bases, label="robot")
    path = data.draw(st.sampled_from([p for p in PATHS[base]
                                      if isinstance(_get(BASES[base], p), int | float)]), label="path")
    value = data.draw(st.sampled_from([math.nan, math.inf, -math.inf]), label="value")
    upper_limit = path[:2] in (("tensions", "max"), ("actuators", "max")) and value == math.inf
    _outcome(_with(BASES[base], path, value), base, _names(path), path, value,
             must_fail=not upper_limit)


@given(st.data())
def test_an_unknown_key_is_a_problem_naming_it(data):
    base = data.draw(bases, label="robot")
    table_path = data.draw(st.sampled_from(TABLES[base]), label="table")
    table = _get(BASES[base], table_path)
    new = data.draw(st.sampled_from(sorted(table)).flatmap(typos) if table else keys, label="key")
    assume(new not in KNOWN_KEYS)
    value = data.draw(values, label="value")
    _outcome(_with(BASES[base], table_path + (new,), value), base, _names(table_path + (new,)),
             must_fail=True)


@given(st.binary(max_size=200) | st.text(max_size=200).map(str.encode)
       | st.sampled_from([toml.toml_text(data) for data in BASES.values()]).flatmap(
           lambda text: st.integers(0, len(text)).map(lambda cut: text[:cut].encode())))
def test_any_bytes_are_a_robot_or_problems_naming_the_file(raw):
    """Whatever a file holds (binary, text, a robot file cut short) loads or is refused as one."""
    with tempfile.TemporaryDirectory() as folder:
        path = pathlib.Path(folder) / "robot.toml"
        path.write_bytes(raw)
        try:
            robot_file.load(path)
        except robot_file.RobotFileError as error:
            event("refused")
            assert str(error).startswith(f"{path}: ")
            return
        event("loaded")
