"""Measured runs as CSV files: time, pose, cable tensions and cable lengths.

One layout serves every measured or simulated run (calibration, identification,
``cablesim simulate --record``); ``docs/data-files.md`` describes it for people who
write such files by other means. In short:

* UTF-8 text, comma-separated; lines that start with ``#`` are comments, blank lines
  are skipped. The first other line is the header of column names.
* ``t`` (s) is the first column, strictly increasing down the file.
* After it, any of these groups, in any order of columns: the pose ``x, y, z, theta1,
  theta2, theta3`` (m, rad; all six or none), tensions ``u1 … un`` (N) and lengths
  ``l1 … ln`` (m), each numbered from 1 without gaps. Tensions and lengths, when both
  are given, have the same n.
* Every cell is a finite number (no NaN, no empty cells).

Reading stops at the first problem with a :class:`DataFileError` (a ValueError) that
names the file, the line and the column. Writing replaces the file atomically: a
failed write leaves the previous file as it was.
"""

from __future__ import annotations

import csv
import math
import re
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from cablesim import checks
from cablesim.io import inputs
from cablesim.model.trajectories import SampledTrajectory

POSE_COLUMNS = ("x", "y", "z", "theta1", "theta2", "theta3")
_NUMBERED = re.compile(r"^([ul])([1-9][0-9]*)$")
_GROUPS = {"u": "tensions", "l": "lengths"}
MAX_TIME_S = 1e9  # 30 years of samples
MAX_ANGLE_RAD = 1e3  # 160 turns: no platform on cables turns further
_NUMBER = re.compile(r"\s*[+-]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][+-]?[0-9]+)?\s*\Z")


class DataFileError(ValueError):
    """A data file that does not follow the layout; ``line`` and ``column`` say where."""

    def __init__(self, source: str, message: str, line: int | None = None,
                 column: str | None = None) -> None:
        self.source, self.line, self.column = source, line, column
        where = "".join([f", line {line}" if line is not None else "",
                         f", column {column!r}" if column is not None else ""])
        super().__init__(f"{source}{where}: {message}")


@dataclass(frozen=True, eq=False)
class Run:
    """The samples of one run; a group the file does not hold is None."""

    t: np.ndarray  # (N,) s, strictly increasing
    poses: np.ndarray | None = None  # (N, 6) m, rad
    tensions: np.ndarray | None = None  # (N, n) N
    lengths: np.ndarray | None = None  # (N, n) m

    def __post_init__(self) -> None:
        t = checks.finite_array("t", self.t)
        if t.ndim != 1 or t.size == 0:
            raise ValueError(f"t must be a non-empty 1-D array of times (s), got shape {t.shape}")
        if np.any(np.diff(t) <= 0):
            k = int(np.argmax(np.diff(t) <= 0)) + 1
            raise ValueError(f"t must be strictly increasing, but t[{k}] = {t[k]} follows "
                             f"t[{k - 1}] = {t[k - 1]}")
        object.__setattr__(self, "t", t)
        widths = {}
        for name in ("poses", "tensions", "lengths"):
            value = getattr(self, name)
            if value is None:
                continue
            array = checks.finite_array(name, value)
            if array.ndim != 2 or array.shape[0] != t.size:
                raise ValueError(f"{name} must have shape ({t.size}, columns), one row per "
                                 f"sample of t, got {array.shape}")
            widths[name] = array.shape[1]
            object.__setattr__(self, name, array)
        if widths.get("poses", 6) != 6:
            raise ValueError(f"poses must have 6 columns {list(POSE_COLUMNS)}, got {widths['poses']}")
        cables = {w for k, w in widths.items() if k != "poses"}
        if len(cables) > 1:
            raise ValueError(f"tensions and lengths must have one column per cable each, the same "
                             f"number; got {widths['tensions']} and {widths['lengths']}")
        if 0 in cables:
            raise ValueError("tensions and lengths must have at least one column")

    @property
    def n_samples(self) -> int:
        return int(self.t.size)

    @property
    def n_cables(self) -> int | None:
        """Cables of the tension or length columns, None if the file has neither."""
        for group in (self.tensions, self.lengths):
            if group is not None:
                return int(group.shape[1])
        return None

    def columns(self) -> list[str]:
        """Column names of this run in the order :func:`write_run` writes them."""
        names = ["t"]
        if self.poses is not None:
            names += POSE_COLUMNS
        for prefix, group in (("u", self.tensions), ("l", self.lengths)):
            if group is not None:
                names += [f"{prefix}{i + 1}" for i in range(group.shape[1])]
        return names


def _header(source: str, names: list[str], line: int) -> dict[str, int]:
    """Column name -> position, after checking the names against the layout."""
    names = [name.strip() for name in names]
    if not names or names[0] != "t":
        raise DataFileError(source, f"the first column must be 't' (time, s), got {names[:1]}", line)
    seen: dict[str, int] = {}
    for k, name in enumerate(names):
        if name in seen:
            raise DataFileError(source, "appears twice in the header", line, name)
        if name not in POSE_COLUMNS and name != "t" and not _NUMBERED.match(name):
            raise DataFileError(
                source, "is not a column of the layout: expected t, x, y, z, theta1, theta2, "
                "theta3, u1 … un (tensions) or l1 … ln (lengths)", line, name)
        seen[name] = k
    pose = [c for c in POSE_COLUMNS if c in seen]
    if pose and len(pose) < 6:
        missing = [c for c in POSE_COLUMNS if c not in seen]
        raise DataFileError(source, f"the pose needs all six of {', '.join(POSE_COLUMNS)}; "
                            f"missing {', '.join(missing)}", line, missing[0])
    counts = {}
    for prefix, group in _GROUPS.items():
        numbers = sorted(int(m.group(2)) for m in map(_NUMBERED.match, seen) if m and m.group(1) == prefix)
        gaps = sorted(set(range(1, (numbers[-1] if numbers else 0) + 1)) - set(numbers))
        if gaps:
            raise DataFileError(source, f"{group} {prefix}1 … {prefix}{numbers[-1]} must be numbered "
                                "without gaps", line, f"{prefix}{gaps[0]}")
        counts[prefix] = len(numbers)
    if counts["u"] and counts["l"] and counts["u"] != counts["l"]:
        raise DataFileError(source, f"tensions have {counts['u']} columns and lengths {counts['l']}; "
                            "both must have one per cable", line)
    return seen


def _limit(name: str) -> tuple[float, str]:
    """The largest magnitude a column's numbers may have, and its unit (beyond it a
    computation on them would overflow, and no robot measures it)."""
    if name == "t":
        return MAX_TIME_S, "s"
    if name.startswith("theta"):
        return MAX_ANGLE_RAD, "rad"
    if name.startswith("u"):
        return checks.MAX_FORCE_N, "N"
    return checks.MAX_LENGTH_M, "m"


def _csv_rows(source: str, reader: Any) -> Iterator[list[str]]:
    """The rows of ``reader``, with the csv module's own errors (a field past its size
    limit, an unclosed quote) said as the data file's, at their line."""
    while True:
        try:
            fields = next(reader)
        except StopIteration:
            return
        except csv.Error as error:
            raise DataFileError(source, f"is not a CSV data file here ({error})", reader.line_num) from None
        yield fields


def read_run(path: str | Path, n_cables: int | None = None,
             require: Iterable[str] = ()) -> Run:
    """The run of a data file.

    Args:
        path: the CSV file.
        n_cables: if given, the tension and length columns must number this many.
        require: groups the file must hold, of "poses", "tensions", "lengths".
    """
    source = str(path)
    try:
        raw = inputs.read_bytes(path, "data file")
    except inputs.InputRefused as error:
        raise DataFileError(source, error.reason) from None
    try:
        text = raw.decode("utf-8-sig")  # a spreadsheet's BOM is no column name
    except UnicodeDecodeError as error:
        raise DataFileError(source, f"is not UTF-8 text ({error.reason})") from error
    header: dict[str, int] | None = None
    names: list[str] = []
    limits: dict[str, tuple[float, str]] = {}
    rows: list[list[float]] = []
    reader = csv.reader(text.splitlines())
    for fields in _csv_rows(source, reader):
        line = reader.line_num
        if not fields or not "".join(fields).strip() or fields[0].lstrip().startswith("#"):
            continue
        if header is None:
            header = _header(source, fields, line)
            names = list(header)
            limits = {name: _limit(name) for name in names}
            continue
        if len(fields) != len(names):
            raise DataFileError(source, f"has {len(fields)} fields, the header has {len(names)}", line)
        values = []
        for name, field in zip(names, fields, strict=True):
            # Python's float() also reads '3_7.5' as 37.5 and digits of other scripts: a cell
            # must be a decimal number as every spreadsheet and program writes it.
            value = float(field) if _NUMBER.match(field) else math.nan
            if not math.isfinite(value):
                hint = " (digits may not be grouped with '_')" if "_" in field else ""
                raise DataFileError(source, f"{field.strip()!r} is not a finite number{hint}", line, name)
            limit, unit = limits[name]
            if abs(value) > limit:
                raise DataFileError(source, f"{value:g} is beyond the ±{limit:g} {unit} of any run", line,
                                    name)
            values.append(value)
        if rows and values[0] <= rows[-1][0]:
            raise DataFileError(source, f"t = {values[0]!r} s does not come after the previous "
                                f"sample's t = {rows[-1][0]!r} s (t must increase)", line, "t")
        rows.append(values)
    if header is None:
        raise DataFileError(source, "has no header row")
    if not rows:
        raise DataFileError(source, "has a header but no samples")
    data = np.array(rows)

    def group(columns: list[str]) -> np.ndarray | None:
        return data[:, [header[c] for c in columns]] if columns else None

    numbered = {p: sorted((c for c in header if (m := _NUMBERED.match(c)) and m.group(1) == p),
                          key=lambda c: int(c[1:])) for p in _GROUPS}
    run = Run(
        t=data[:, 0],
        poses=group([c for c in POSE_COLUMNS if c in header]),
        tensions=group(numbered["u"]),
        lengths=group(numbered["l"]),
    )
    if n_cables is not None and run.n_cables not in (None, n_cables):
        raise DataFileError(source, f"has {run.n_cables} cables in its tension or length columns, "
                            f"the robot has {n_cables}")
    for name in require:
        if name not in ("poses", "tensions", "lengths"):
            raise ValueError(f"require must name poses, tensions or lengths, got {name!r}")
        if getattr(run, name) is None:
            wanted = {"poses": ", ".join(POSE_COLUMNS), "tensions": "u1 … un", "lengths": "l1 … ln"}
            raise DataFileError(source, f"has no {name} columns ({wanted[name]}), which this use needs")
    return run


def format_run(run: Run, comments: Iterable[str] = ()) -> str:
    """The text of a data file holding ``run``; each comment becomes a leading ``#`` line.

    Numbers are written with Python's shortest round-trip repr, so reading the file
    back gives the same floats bit for bit.
    """
    lines = [f"# {c}" for text in comments for c in str(text).splitlines()]
    lines.append(",".join(run.columns()))
    blocks = [run.t[:, None]] + [g for g in (run.poses, run.tensions, run.lengths) if g is not None]
    for row in np.hstack(blocks).tolist():
        lines.append(",".join(map(repr, row)))
    return "\n".join(lines) + "\n"


def write_run(path: str | Path, run: Run, comments: Iterable[str] = ()) -> Path:
    """Write ``run`` to ``path``, atomically (:func:`cablesim.io.output.write_atomically`)."""
    from cablesim.io.output import write_atomically

    return write_atomically(path, format_run(run, comments))


def record(t: ArrayLike, poses: ArrayLike | None = None, tensions: ArrayLike | None = None,
           lengths: ArrayLike | None = None, *, noise: dict[str, ArrayLike] | None = None,
           seed: int | None = None) -> Run:
    """A run from arrays, optionally with additive Gaussian noise (what a simulated
    sensor would read): ``noise`` maps "poses", "tensions" or "lengths" to a standard
    deviation, one for the group or one per column (m and rad, N, m), drawn from
    ``numpy.random.default_rng(seed)``."""
    given = {"poses": poses, "tensions": tensions, "lengths": lengths}
    groups = {name: None if v is None else checks.finite_array(name, v) for name, v in given.items()}
    rng = np.random.default_rng(seed)
    for name, sigma in (noise or {}).items():
        if name not in groups:
            raise ValueError(f"noise keys must be poses, tensions or lengths, got {name!r}")
        clean = groups[name]
        if clean is None:
            raise ValueError(f"noise[{name!r}] is given, but there are no {name} to add it to")
        deviation = np.asarray(sigma, dtype=float)
        if deviation.ndim > 1 or deviation.size not in (1, clean.shape[-1]) or not (
                np.all(np.isfinite(deviation)) and np.all(deviation >= 0)):
            raise ValueError(f"noise[{name!r}] must be one standard deviation ≥ 0 or one per column "
                             f"({clean.shape[-1]}), got {sigma!r}")
        groups[name] = clean + deviation * rng.standard_normal(clean.shape)
    return Run(t=np.asarray(t, dtype=float), poses=groups["poses"], tensions=groups["tensions"],
               lengths=groups["lengths"])


def read_trajectory(path: str | Path) -> SampledTrajectory:
    """The trajectory of a file in the data-file layout (t and the six pose columns; other
    columns are ignored). Times count from the first row."""
    from cablesim.io.datafile import read_run

    run = read_run(path, require=("poses",))
    if run.poses is None or run.n_samples < 2:
        raise ValueError(f"{path}: a trajectory needs at least 2 poses, the file has {run.n_samples}")
    return SampledTrajectory(run.t - run.t[0], run.poses, source=str(path))
