"""Robots as TOML files: geometry, platform, tension limits, gains and a trajectory.

A file names its fields as in ``cablesim/robots/default.toml``, which documents them.
Every problem in a file is collected and reported at once, each with the file, the
field and what was expected, as a :class:`RobotFileError` (a ValueError).
Robots shipped with cablesim are addressable by name (``default``, ...), any other
robot by the path of its file.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from cablesim import defaults
from cablesim.robot import STANDARD_GRAVITY, CableRobot
from cablesim.trajectories import KINDS, Circle, MinimumJerkMove, PaperTrajectory, Trajectory

INERTIA_KEYS = ("xx", "yy", "zz", "xy", "xz", "yz")


class RobotFileError(ValueError):
    """A robot file with one or more problems; ``problems`` lists them."""

    def __init__(self, source: str, problems: list[str]) -> None:
        self.problems = problems
        listing = "\n".join(f"  - {p}" for p in problems)
        super().__init__(f"{source}: {len(problems)} problem(s) in the robot file:\n{listing}")


@dataclass(frozen=True)
class ControlGains:
    """Gains of the three controllers (diagonal matrices as their diagonals)."""

    kp: np.ndarray  # (6,) 1/s²
    kd: np.ndarray  # (6,) 1/s
    lyapunov_q: np.ndarray  # (12,) Q of Aᵀ P_L + P_L A = −Q
    gamma_inv: np.ndarray  # (7,) adaptation rates Γ⁻¹
    slotine_lambda: np.ndarray  # (6,) 1/s
    slotine_kd: np.ndarray  # (6,) N·s/m, N·m·s/rad
    min_mass: float  # projection: m̂ ≥ min_mass (kg)
    min_inertia_eigenvalue: float  # projection: eig(Î) ≥ this (kg·m²)


@dataclass(frozen=True)
class RobotConfig:
    """Everything a robot file says."""

    robot: CableRobot
    estimate: np.ndarray  # (7,) initial parameter estimate ("table2")
    gains: ControlGains
    trajectory: Trajectory
    wrench_min: np.ndarray  # (6,) box of extra wrenches the workspace must also hold
    wrench_max: np.ndarray
    source: str


class _Reader:
    """Reads fields and collects every problem instead of stopping at the first."""

    def __init__(self) -> None:
        self.problems: list[str] = []

    def problem(self, field: str, message: str) -> None:
        self.problems.append(f"{field}: {message}")

    def table(self, data: dict, key: str, field: str, required: bool = True) -> dict:
        value = data.get(key)
        if value is None:
            if required:
                self.problem(field, "missing table")
            return {}
        if not isinstance(value, dict):
            self.problem(field, f"expected a table, got {type(value).__name__}")
            return {}
        return value

    def number(self, data: dict, key: str, field: str, default: float | None = None,
               minimum: float | None = None, exclusive: bool = False) -> float:
        value = data.get(key, default)
        if value is None:
            self.problem(field, "missing number")
            return math.nan
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            self.problem(field, f"expected a finite number, got {value!r}")
            return math.nan
        if minimum is not None and (value <= minimum if exclusive else value < minimum):
            self.problem(field, f"expected a number {'>' if exclusive else '≥'} {minimum}, got {value}")
        return float(value)

    def vector(self, data: dict, key: str, field: str, size: int, default: Any = None,
               positive: bool = False, allow_infinite: bool = False) -> np.ndarray:
        value = data.get(key, default)
        if value is None:
            self.problem(field, f"missing list of {size} numbers")
            return np.full(size, math.nan)
        if isinstance(value, int | float) and not isinstance(value, bool):
            value = [value] * size  # a scalar stands for the same value everywhere
        ok = (
            isinstance(value, list) and len(value) == size
            and all(isinstance(v, int | float) and not isinstance(v, bool)
                    and not math.isnan(v) and (allow_infinite or math.isfinite(v)) for v in value)
        )
        if not ok:
            kind = "numbers" if allow_infinite else "finite numbers"
            self.problem(field, f"expected a list of {size} {kind} (or one number), got {value!r}")
            return np.full(size, math.nan)
        array = np.array(value, dtype=float)
        if positive and np.any(array <= 0):
            self.problem(field, f"expected positive numbers, got {value}")
        return array

    def params(self, data: dict, field: str) -> np.ndarray:
        mass = self.number(data, "mass", f"{field}.mass", minimum=0.0, exclusive=True)
        inertia = self.table(data, "inertia", f"{field}.inertia")
        unknown = sorted(set(inertia) - set(INERTIA_KEYS))
        if unknown:
            self.problem(f"{field}.inertia", f"unknown keys {unknown}; expected {list(INERTIA_KEYS)}")
        values = [self.number(inertia, k, f"{field}.inertia.{k}") for k in INERTIA_KEYS]
        return np.array([mass, *values])


def robot_names() -> list[str]:
    """Names of the robots shipped with cablesim."""
    folder = resources.files("cablesim") / "robots"
    return sorted(p.name.removesuffix(".toml") for p in folder.iterdir() if p.name.endswith(".toml"))


def builtin_text(name: str) -> str:
    """The TOML text of a built-in robot."""
    return (resources.files("cablesim") / "robots" / f"{name}.toml").read_text(encoding="utf-8")


def _locate(robot: str | Path | None) -> tuple[str, str]:
    """(source label, TOML text) of a robot name or file."""
    if robot is None:
        robot = "default"
    path = Path(robot)
    if isinstance(robot, str) and robot in robot_names():
        return f"built-in robot {robot!r}", builtin_text(robot)
    if not path.is_file():
        raise RobotFileError(
            str(robot), [f"no such file, and not a built-in robot ({', '.join(robot_names())})"]
        )
    return str(path), path.read_text(encoding="utf-8")


def load(robot: str | Path | None = None) -> RobotConfig:
    """Read and validate a robot: a built-in name, a TOML file path, or None for the default."""
    source, text = _locate(robot)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise RobotFileError(source, [f"not valid TOML: {error}"]) from error
    read = _Reader()
    gravity = read.number(data, "gravity", "gravity", default=STANDARD_GRAVITY, minimum=0.0)
    params = read.params(read.table(data, "platform", "platform"), "platform")
    estimate_table = read.table(data, "estimate", "estimate", required=False)
    # Without [estimate] the estimate is relative to the platform (cablesim.defaults), as are
    # the gains [control] does not set.
    estimate = (read.params(estimate_table, "estimate") if estimate_table
                else defaults.default_estimate(params))

    cables = data.get("cables")
    platform_anchors, base_anchors = [], []
    if not isinstance(cables, list) or not cables:
        read.problem("cables", "expected an array of tables [[cables]] with platform_anchor and base_anchor")
    else:
        for i, cable in enumerate(cables):
            cable = cable if isinstance(cable, dict) else {}
            platform_anchors.append(read.vector(cable, "platform_anchor", f"cables[{i}].platform_anchor", 3))
            base_anchors.append(read.vector(cable, "base_anchor", f"cables[{i}].base_anchor", 3))
    n = len(platform_anchors)
    if 0 < n < 6:
        read.problem("cables", f"a spatial robot needs at least 6 cables, the file has {n}")

    tensions = read.table(data, "tensions", "tensions", required=False)
    tension_min = read.vector(tensions, "min", "tensions.min", n or 1, default=0.0)
    tension_max = read.vector(tensions, "max", "tensions.max", n or 1, default=math.inf,
                              allow_infinite=True)
    method = tensions.get("method")
    gains = _gains(read, read.table(data, "control", "control", required=False), params, gravity)
    trajectory = _trajectory(read, read.table(data, "trajectory", "trajectory", required=False))
    box = read.table(data, "wrench_box", "wrench_box", required=False)
    wrench_min = read.vector(box, "min", "wrench_box.min", 6, default=0.0)
    wrench_max = read.vector(box, "max", "wrench_box.max", 6, default=0.0)
    if np.any(wrench_min > wrench_max):
        read.problem("wrench_box", "min must not exceed max in any component")
    if read.problems:
        raise RobotFileError(source, read.problems)
    try:
        robot_model = CableRobot(
            np.array(platform_anchors), np.array(base_anchors), params, gravity,
            tension_min=tension_min, tension_max=tension_max, tension_method=method,
            name=str(data.get("name", Path(source).stem)),
        )
    except ValueError as error:
        raise RobotFileError(source, [str(error)]) from error
    return RobotConfig(robot_model, estimate, gains, trajectory, wrench_min, wrench_max, source)


def load_robot(robot: str | Path | None = None) -> CableRobot:
    """The robot of a built-in name or a TOML file; None gives the default robot."""
    return load(robot).robot


def _gains(read: _Reader, table: dict, params: np.ndarray, gravity: float) -> ControlGains:
    sizes = {"kp": 6, "kd": 6, "lyapunov_q": 12, "gamma_inv": 7, "slotine_lambda": 6, "slotine_kd": 6}
    scalars = ("min_mass", "min_inertia_eigenvalue")
    given: dict[str, Any] = {
        key: read.vector(table, key, f"control.{key}", size, positive=True)
        for key, size in sizes.items() if key in table
    }
    given |= {key: read.number(table, key, f"control.{key}", minimum=0.0, exclusive=True)
              for key in scalars if key in table}
    unknown = sorted(set(table) - set(sizes) - set(scalars))
    if unknown:
        read.problem("control", f"unknown keys {unknown}; expected {sorted([*sizes, *scalars])}")
    if not np.all(np.isfinite(params)) or read.problems:  # reported; the gains are not used
        return ControlGains(**{key: np.full(size, math.nan) for key, size in sizes.items()},
                            min_mass=math.nan, min_inertia_eigenvalue=math.nan)
    return ControlGains(**defaults.derive_gains(params, gravity, given))


def _trajectory(read: _Reader, table: dict) -> Trajectory:
    kind = table.get("kind", "paper")
    if kind not in KINDS:
        read.problem("trajectory.kind", f"expected one of {sorted(KINDS)}, got {kind!r}")
        return PaperTrajectory()
    field = "trajectory"
    allowed = {
        "paper": {"duration", "center", "radius", "amplitude_deg", "frequencies_hz", "fade_in"},
        "min-jerk": {"start", "goal", "duration"},
        "circle": {"center", "radius", "period", "duration", "orientation"},
    }[kind]
    unknown = sorted(set(table) - allowed - {"kind"})
    if unknown:
        read.problem(field, f"keys {unknown} do not belong to kind {kind!r}; expected {sorted(allowed)}")
    if kind == "paper":
        defaults = PaperTrajectory()
        return PaperTrajectory(
            duration=read.number(table, "duration", f"{field}.duration", defaults.duration, 0.0, True),
            center=tuple(read.vector(table, "center", f"{field}.center", 3, list(defaults.center))),
            radius=read.number(table, "radius", f"{field}.radius", defaults.radius, 0.0),
            amplitude_deg=read.number(table, "amplitude_deg", f"{field}.amplitude_deg",
                                      defaults.amplitude_deg, 0.0),
            frequencies_hz=tuple(read.vector(table, "frequencies_hz", f"{field}.frequencies_hz", 3,
                                             list(defaults.frequencies_hz))),
            fade_in=read.number(table, "fade_in", f"{field}.fade_in", defaults.fade_in, 0.0, True),
        )
    if kind == "min-jerk":
        return MinimumJerkMove(
            start=tuple(read.vector(table, "start", f"{field}.start", 6)),
            goal=tuple(read.vector(table, "goal", f"{field}.goal", 6)),
            duration=read.number(table, "duration", f"{field}.duration", None, 0.0, True),
        )
    return Circle(
        center=tuple(read.vector(table, "center", f"{field}.center", 3)),
        radius=read.number(table, "radius", f"{field}.radius", None, 0.0),
        period=read.number(table, "period", f"{field}.period", None, 0.0, True),
        duration=read.number(table, "duration", f"{field}.duration", None, 0.0, True),
        orientation=tuple(read.vector(table, "orientation", f"{field}.orientation", 3, [0.0, 0.0, 0.0])),
    )
