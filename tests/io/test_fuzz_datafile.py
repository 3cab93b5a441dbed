"""Property-based fuzzing of data files (docs/data-files.md) and of what reads them.

Two valid runs, one to identify from (the default robot, a short multi-sine with poses,
tensions and lengths) and one to calibrate from (poses and lengths of suspended8), are
written as CSV text and corrupted at one place: a cell replaced by any text or by a
near-number ('3_7.5', '1e400', 'nan', a digit of another script), a column scaled (by
1000 as millimetres would be, by 180/π as degrees would be, negated, zeroed), a column or
row deleted, duplicated or swapped, a header name changed, the text cut short or given a
random line. The reader must return a run or raise a DataFileError naming the file; a run
it returns goes on to identification or calibration as the commands do, which must return
a result or refuse with a ValueError. Anything else fails: another exception, a warning
(pytest turns them into errors), a NaN in a result.

Identification and calibration take a fraction of a second each here, so these tests run
a tenth of the profile's examples (tests/conftest.py).
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np
from hypothesis import event, given, settings
from hypothesis import strategies as st
from samples import multisine

from cablesim import calibrate
from cablesim.analysis.workspace import feasible_poses
from cablesim.cli.identify import _read
from cablesim.identification.dynamics import identify
from cablesim.io import datafile, robot_file

EXAMPLES = max(20, settings().max_examples // 10)

SIX = robot_file.load("default").robot
EIGHT = robot_file.load("suspended8").robot


def _identification_text() -> str:
    t, q, qd, qdd = multisine(np.random.default_rng(1))
    keep = slice(0, 3000, 5)  # 6 s at 100 Hz: the filter's edges leave 4 s
    q, qd, qdd = q[keep], qd[keep], qdd[keep]
    run = datafile.record(t[keep], poses=q, tensions=SIX.inverse_dynamics(q, qd, qdd),
                          lengths=SIX.cable_lengths(q), noise={"tensions": 0.2}, seed=1)
    return datafile.format_run(run)


def _calibration_text() -> str:
    poses = feasible_poses(EIGHT, 15, np.random.default_rng(2), tilt=0.3)
    lengths = EIGHT.cable_lengths(poses) + 0.01 + np.random.default_rng(3).normal(0, 1e-4, (15, 8))
    return datafile.format_run(datafile.Run(t=np.arange(15.0), poses=poses, lengths=lengths))


BASES = {"identify": _identification_text(), "calibrate": _calibration_text()}

NEAR_NUMBERS = ["3_7.5", "1_000", "1e400", "-1e400", "nan", "inf", "", " ", "1,5", "0x10", "١٢", "1e-400",
                "-0", "+.5", "5.", "1e5e5", "--1", "1 2", "½", "٣.٥", "1e", "e5", "\t3\t"]
FACTORS = [1000.0, 0.001, 100.0, 180.0 / math.pi, -1.0, 0.0, 1e300, 1e-300, 2.0]


def _table(text: str) -> tuple[list[str], list[list[str]]]:
    lines = text.splitlines()
    return lines[:1], [line.split(",") for line in lines[1:]]  # the header is the first line here


class Corrupted(str):
    """The corrupted text, shown by what was done to it (a failing example's repr)."""

    what = ""

    def __repr__(self) -> str:
        return f"<{self.what}>"


@st.composite
def corrupted(draw: st.DrawFn, base: str) -> str:
    text = BASES[base]
    header, rows = _table(text)
    names = header[0].split(",")
    kind = draw(st.sampled_from(["cell", "near-number", "scale", "drop column", "rename", "drop row",
                                 "duplicate row", "swap rows", "cut", "random line"]))
    event(kind)
    row = draw(st.integers(0, len(rows) - 1))
    column = draw(st.integers(0, len(names) - 1))
    detail = ""
    if kind == "cell":
        rows[row][column] = draw(st.text(max_size=12).map(lambda s: s.replace(",", "").replace("\n", "")))
        detail = repr(rows[row][column])
    elif kind == "near-number":
        rows[row][column] = detail = draw(st.sampled_from(NEAR_NUMBERS))
    elif kind == "scale":
        factor = draw(st.sampled_from(FACTORS))
        detail = f"× {factor:g}"
        for cells in rows:
            cells[column] = repr(float(cells[column]) * factor)
    elif kind == "drop column":
        names.pop(column)
        for cells in rows:
            cells.pop(column)
    elif kind == "rename":
        names[column] = draw(st.sampled_from(["t", "x", "u0", "u7", "l9", "theta4", "X", "l1", " u1", ""]))
    elif kind == "drop row":
        rows.pop(row)
    elif kind == "duplicate row":
        rows.insert(row, list(rows[row]))
    elif kind == "swap rows":
        other = draw(st.integers(0, len(rows) - 1))
        rows[row], rows[other] = rows[other], rows[row]
    out = "\n".join([",".join(names)] + [",".join(cells) for cells in rows]) + "\n"
    if kind == "cut":
        out = out[:draw(st.integers(0, len(out)))]
    elif kind == "random line":
        lines = out.splitlines()
        lines.insert(draw(st.integers(0, len(lines))), draw(st.text(max_size=40)))
        out = "\n".join(lines) + "\n"
    result = Corrupted(out)
    label = names[column] if column < len(names) else column
    result.what = f"{base}: {kind} at row {row}, column {label} {detail}"
    return result


def _read_or_refuse(text: str, path: Path, n_cables: int) -> datafile.Run | None:
    path.write_text(text, encoding="utf-8", errors="surrogatepass")
    try:
        return datafile.read_run(path, n_cables=n_cables)
    except datafile.DataFileError as error:
        assert str(error).startswith(str(path)), error
        event("refused by the reader")
        return None


@settings(max_examples=EXAMPLES)
@given(corrupted("identify"))
def test_a_corrupted_run_is_identified_or_refused_plainly(text):
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "run.csv"
        if _read_or_refuse(text, path, SIX.n_cables) is None:
            return
        try:
            data = _read(str(path), SIX)  # what `cablesim identify` passes on
            result = identify(SIX, **data)
        except ValueError as error:
            assert str(error), "a refusal says why"
            event("refused by identification")
            return
    event("identified")
    assert np.all(np.isfinite(result.solution)) and np.all(np.isfinite(result.std))
    assert result.force_misfit <= 0.1


@settings(max_examples=EXAMPLES)
@given(corrupted("calibrate"))
def test_a_corrupted_measurement_is_calibrated_or_refused_plainly(text):
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "measured.csv"
        run = _read_or_refuse(text, path, EIGHT.n_cables)
        if run is None:
            return
        try:
            if run.poses is None or run.lengths is None:
                raise ValueError("needs poses and lengths")  # what the command requires
            result = calibrate(EIGHT, run.poses, run.lengths)
        except ValueError as error:
            assert str(error), "a refusal says why"
            event("refused by calibration")
            return
    event("calibrated")
    for name in ("base_anchors", "platform_anchors", "length_offsets"):
        assert np.all(np.isfinite(result.estimates[name]))
    assert np.all(np.isfinite(result.residual_after))


@settings(max_examples=EXAMPLES * 5)
@given(st.binary(max_size=300) | st.text(max_size=300).map(str.encode)
       | st.sampled_from(list(BASES.values())).flatmap(
           lambda text: st.integers(0, len(text)).map(lambda cut: text[:cut].encode())))
def test_any_bytes_are_a_run_or_refused_naming_the_file(raw):
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "run.csv"
        path.write_bytes(raw)
        try:
            run = datafile.read_run(path)
        except datafile.DataFileError as error:
            assert str(error).startswith(str(path))
            event("refused")
            return
    event("read")
    assert np.all(np.isfinite(run.t)) and np.all(np.diff(run.t) > 0)
