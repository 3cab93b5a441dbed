"""Property-based fuzzing of sweep specs (`cablesim sweep SPEC`).

Three surfaces:

* a valid spec mutated at one or more places (a top-level key retyped, deleted or
  unknown; a ``[vary]`` entry of a real, a malformed or an absent field path with any
  distribution and any parameters; a ``[set]`` entry of any path and value; a
  ``[fail_if_above]`` entry of any metric and limit), written as TOML and given to the
  command line: it must be accepted (the sweep would start: the cluster is replaced by
  a stand-in here) or refused with exit status 2 and a ``cablesim: error:`` message, never
  a traceback or another exception, and nothing may be written;
* any bytes as the spec file: the same;
* specs near what a person writes (real numeric fields, any distribution with numbers
  of any size): accepted or refused plainly, the same way;
* an accepted spec, with a short duration: its last run must give a row
  (ok, failed, diverged or error), and an error row's cause must not be a Python
  exception from inside (IndexError, KeyError, TypeError, ...).

Runs are kept to at most 50 draws: validating every draw of ``runs = 10000000`` up front
is another issue's. Example counts come from the hypothesis profile of tests/conftest.py
(surfaces 1 to 3 run it in full, surface 4 a sixth of it, each example one simulation).
"""

from __future__ import annotations

import math
import os
import re
import tempfile
from pathlib import Path
from typing import Any

import pytest
from hypothesis import event, given, settings
from hypothesis import strategies as st

from cablesim.cli import main
from cablesim.cli import sweep as sweep_command
from cablesim.experiments import sweep as experiment
from cablesim.experiments.spec import DISTRIBUTIONS, THRESHOLD_METRICS, TOP_LEVEL_KEYS, SpecError, load_spec
from cablesim.io import toml

BASE: dict[str, Any] = {
    "robot": "default", "controllers": ["adaptive", "slotine-li"], "estimate": "table2", "runs": 3,
    "seed": 1, "duration": 0.02, "dt": 0.001,
    "set": {"sensors.kind": "pose"},
    "vary": {"platform.mass": {"normal": [15.0, 0.5]}},
    "fail_if_above": {"final_position_error_m": 0.01},
}
# Real field paths of the default robot, and near misses.
PATHS = ["platform.mass", "gravity", "cables.0.base_anchor.2", "cables[1].platform_anchor[0]",
         "control.kp.0", "control.gamma_inv.3", "tensions.min", "tensions.max", "trajectory.radius",
         "sensors.pose_noise_std.0", "actuators.time_constant_s", "model_error.mass", "platform",
         "cables", "cables.99.base_anchor.0", "cables.0", "cables.0.base_anchor", "platform.mass.0",
         "name", "trajectory.kind", "control", "", ".", "a..b", "cables.-1.base_anchor.0", "ünïcode.ß",
         "events.0.time", "platform.inertia.xx", "x" * 300, "cables.0.base_anchor.2.1"]

INT64 = st.integers(min_value=-(2**63), max_value=2**63 - 1)
FLOATS = st.floats(allow_nan=True, allow_infinity=True) | st.sampled_from(
    [0.0, -0.0, 1e-300, 1e300, -1.0, 0.5, 15.0, 1e6, math.inf, -math.inf, math.nan])
SCALARS = st.one_of(st.booleans(), INT64, FLOATS, st.text(max_size=12))
VALUES = st.recursive(SCALARS, lambda inner: st.lists(inner, max_size=4)
                      | st.dictionaries(st.text(max_size=6), inner, max_size=3), max_leaves=8)


@st.composite
def distributions(draw) -> Any:
    kind = draw(st.sampled_from([*DISTRIBUTIONS, "gauss", ""]))
    parameters = draw(st.one_of(st.lists(st.one_of(FLOATS, INT64), max_size=4), VALUES))
    entry: Any = {kind: parameters}
    if draw(st.booleans()):
        entry["also"] = draw(st.one_of(st.lists(st.sampled_from(PATHS), max_size=3), VALUES))
    if draw(st.integers(0, 9)) == 0:
        entry = draw(VALUES)  # not a table of one distribution at all
    return entry


@st.composite
def specs(draw) -> dict[str, Any]:
    data: dict[str, Any] = {k: (dict(v) if isinstance(v, dict) else v) for k, v in BASE.items()}
    for _ in range(draw(st.integers(1, 4))):
        where = draw(st.sampled_from(["top", "delete", "unknown", "vary", "set", "fail", "runs"]))
        if where == "top":
            data[draw(st.sampled_from(TOP_LEVEL_KEYS))] = draw(VALUES)
        elif where == "delete":
            data.pop(draw(st.sampled_from(TOP_LEVEL_KEYS)), None)
        elif where == "unknown":
            data[draw(st.text(min_size=1, max_size=8))] = draw(VALUES)
        elif where == "runs":
            data["runs"] = draw(st.integers(-3, 50))
        elif where in ("vary", "set"):
            table = data.get(where)
            if not isinstance(table, dict):
                table = data[where] = {}
            path = draw(st.sampled_from(PATHS) | st.text(max_size=10))
            table[path] = draw(distributions()) if where == "vary" else draw(VALUES)
        else:
            table = data.get("fail_if_above")
            if not isinstance(table, dict):
                table = data["fail_if_above"] = {}
            table[draw(st.sampled_from([*THRESHOLD_METRICS, "speed"]))] = draw(VALUES)
    if isinstance(data.get("runs"), int) and data["runs"] > 50:
        data["runs"] = 50
    return data


NUMERIC_PATHS = ["platform.mass", "gravity", "cables.0.base_anchor.2", "cables.3.platform_anchor.1",
                 "control.kp.0", "control.kd.2", "control.gamma_inv.0", "tensions.max", "tensions.min",
                 "sensors.pose_noise_std.0", "model_error.mass", "platform.inertia.xx"]


@st.composite
def plausible_specs(draw, sane: bool = False) -> dict[str, Any]:
    """Specs near what a person writes: real numeric fields, distributions with numbers
    of any sign and size around the fields' values, every controller and estimate."""
    data = dict(BASE)
    data["controllers"] = draw(st.lists(st.sampled_from(["adaptive", "slotine-li", "inverse-dynamics"]),
                                        min_size=1, max_size=3, unique=True))
    data["estimate"] = draw(st.sampled_from(["table1", "table2"]))
    data["runs"] = draw(st.integers(1, 4))
    data["seed"] = draw(st.integers(0, 2**63 - 1))
    data["duration"] = draw(st.sampled_from([0.01, 0.02, 0.05]))
    payload = {"events": [{"kind": "payload-attach", "time": 0.005, "mass": 2.0}]}
    data["set"] = draw(st.sampled_from([{}, {"sensors.kind": "pose"}, {"sensors.kind": "encoders"}, payload]))
    vary = {}
    for path in draw(st.lists(st.sampled_from(NUMERIC_PATHS), min_size=1, max_size=3, unique=True)):
        kind = draw(st.sampled_from(list(DISTRIBUTIONS)))
        number = (st.floats(0.5, 30.0) if sane else
                  st.floats(-2000, 2000, allow_nan=False) | st.sampled_from([0.0, 1e-9, 1.0, 15.0, 3.0]))
        size = draw(st.integers(1, 3)) if kind == "choice" else 2
        vary[path] = {kind: draw(st.lists(number, min_size=size, max_size=size))}
    data["vary"] = vary
    return data


class Accepted(BaseException):
    """The stand-in for the cluster: the spec passed every check before the sweep."""


def _run_sweep(*args: Any, **kwargs: Any) -> Any:
    raise Accepted


def _toml(data: dict[str, Any]) -> str | None:
    try:
        return toml.toml_text(data)
    except (TypeError, ValueError):
        return None


def _command(folder: Path, spec: Path) -> str:
    """The sweep command on ``spec``: "accepted" or the message's first line; fails the
    test on a traceback, another exit status or anything written."""
    before = sorted(os.listdir(folder))
    original = experiment.run_sweep
    experiment.run_sweep = _run_sweep  # sweep_command calls experiment.run_sweep at run time
    try:
        from contextlib import redirect_stderr
        from io import StringIO

        err = StringIO()
        with redirect_stderr(err):
            code = main(["sweep", str(spec), "--out", str(folder / "out")])
        outcome = None
    except Accepted:
        outcome = "accepted"
    finally:
        experiment.run_sweep = original
    assert sorted(os.listdir(folder)) == before
    if outcome is not None:
        return outcome
    text = err.getvalue()
    assert code == 2 and text.startswith("cablesim: error: ") and "Traceback" not in text, text
    return text.splitlines()[0]


@given(specs())
def test_mutated_specs_are_accepted_or_refused_plainly(data):
    text = _toml(data)
    if text is None:
        event("not writable as TOML")
        return
    with tempfile.TemporaryDirectory() as name:
        folder = Path(name)
        spec = folder / "spec.toml"
        spec.write_text(text, encoding="utf-8")
        outcome = _command(folder, spec)
        event(outcome if outcome == "accepted" else "refused")
        if outcome != "accepted":
            assert re.match(r"cablesim: error: .*spec\.toml", outcome), outcome


@given(st.binary(max_size=300) | st.text(max_size=300).map(str.encode))
def test_any_bytes_as_a_spec_are_refused_or_accepted_plainly(raw):
    with tempfile.TemporaryDirectory() as name:
        folder = Path(name)
        spec = folder / "spec.toml"
        spec.write_bytes(raw)
        outcome = _command(folder, spec)
        event(outcome if outcome == "accepted" else "refused")


@pytest.mark.slow  # 7 s of whole sweep specs read; the other fuzz profiles stay quick
@given(plausible_specs())
def test_plausible_specs_are_accepted_or_refused_plainly(data):
    with tempfile.TemporaryDirectory() as name:
        folder = Path(name)
        spec = folder / "spec.toml"
        spec.write_text(toml.toml_text(data), encoding="utf-8")
        outcome = _command(folder, spec)
        event(outcome if outcome == "accepted" else "refused")


@settings(max_examples=max(10, settings().max_examples // 6))
@given(plausible_specs(sane=True) | plausible_specs() | specs())
def test_an_accepted_specs_last_run_is_a_row(data):
    text = _toml(data)
    if text is None:
        return
    with tempfile.TemporaryDirectory() as name:
        spec_file = Path(name) / "spec.toml"
        spec_file.write_text(text, encoding="utf-8")
        try:
            spec = load_spec(spec_file)
        except SpecError:
            event("refused")
            return
    if spec.duration > 0.2:
        event("accepted, too long to run here")
        return
    row = experiment.run_row(spec, spec.total_runs - 1)
    event(f"row {row['status']}")
    assert row["status"] in ("ok", "failed", "diverged", "error")
    internal = ("IndexError", "KeyError", "TypeError", "AttributeError", "ZeroDivisionError",
                "AssertionError", "FloatingPointError", "OverflowError", "RuntimeError", "LinAlgError")
    assert not row["cause"].startswith(internal), row["cause"]


def test_the_stand_in_is_where_the_sweep_starts(tmp_path):
    """The fuzzing's "accepted" means the command got as far as the sweep itself."""
    assert sweep_command.experiment is experiment
    spec = tmp_path / "spec.toml"
    spec.write_text(toml.toml_text(BASE))
    assert _command(tmp_path, spec) == "accepted"
    spec.write_text(toml.toml_text(BASE | {"runs": 0}))
    assert _command(tmp_path, spec).startswith("cablesim: error: ")


pytestmark = pytest.mark.filterwarnings("error")
