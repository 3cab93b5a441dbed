"""Robots as TOML files: geometry, platform, tension limits, gains and a trajectory.

A file names its fields as in ``cablesim/robots/default.toml``, which documents them.
Robots shipped with cablesim are addressable by name (``default``, ...), any other robot
by the path of its file.

Reading is strict (:mod:`cablesim.io.strict`, whose vocabulary sweep specs share), and
every problem in a file is reported at once, each with its TOML path
(``platform.inertia``, ``cables[2].base_anchor``; cables count from 0) and what was
expected, as one :class:`RobotFileError` (a ValueError):

* a key or table the format does not know is an error, with the nearest known key;
* a vector is a list of exactly its size (only tension limits may be one number for
  every cable); NaN is never a value, inf only an upper tension limit;
* the platform must be a rigid body (positive mass, principal moments positive and
  satisfying I1 + I2 ≥ I3); the estimate needs only what the controllers need (positive
  mass, positive definite inertia: Table 2 of the paper is no body);
* magnitudes stay within the limits of :mod:`cablesim.checks` (1e6 m, 1e9 kg, 1e15 N,
  gains within [1e-100, 1e100], times of a trajectory within [1e-3, 1e9] s), so that no
  product overflows in a run;
* gains that [control] does not set, and the estimate if there is no [estimate], are
  derived from the platform (:mod:`cablesim.control.gains`);
* each cable is rigid unless ``[all_cables]`` or its own ``[[cables]]`` table sets its
  ``model`` (elastic, catenary) and that model's fields (:mod:`cablesim.model.cables`,
  ``docs/cables.md``); a problem of ``[all_cables]`` is said once;
* angles are in degrees (``amplitude_deg``, the angles of a min-jerk ``start`` and
  ``goal``, a circle's ``orientation``), radians inside; θ2 stays within ±90°;
* ``motion`` names the robot's motion pattern (:mod:`cablesim.model.patterns`; 3R3T by
  default): a file of another pattern (3T, 2T, 1R2T, 2R3T) gives the platform's mass and
  the moments of inertia its pattern has, anchors whose unused components are 0, a min-jerk
  trajectory in the pattern's coordinates and a wrench box of its DOF, and none of the
  closed loop's tables ([control], [estimate], [sensors], ...: the loop is 3R3T's so far).

:func:`dump` writes a loaded robot back as TOML with every field resolved, such that
``loads(dump(cfg)) == cfg``; :func:`cablesim.sim.check.check` gives the facts a person
checks a file for.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from collections.abc import Sequence
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from cablesim import checks
from cablesim.analysis.kinds import DEFAULT_CABLE_DIAMETER_M, ConvexShape
from cablesim.control import gains as defaults
from cablesim.control.gains import (
    DEAD_ZONE_FACTOR,
    GAIN_SIZES,
    MAX_DEAD_ZONE_FACTOR,
    MAX_FILTER_HZ,
    MAX_GAIN,
    MAX_OBSERVER_HZ,
    MIN_GAIN,
    MODIFICATIONS,
    SATURATIONS,
    SENSOR_NOISE,
    Adaptation,
    ControlGains,
    MpcGains,
    Observer,
    PidGains,
    check_gain,
    design_pid_gains,
)
from cablesim.io import inputs, strict
from cablesim.io.datafile import read_trajectory
from cablesim.io.mesh import MeshError, read_mesh_vertices
from cablesim.io.strict import REQUIRED
from cablesim.io.toml import toml_text
from cablesim.model import parameters
from cablesim.model.cables import FIELD_UNITS, KIND_FIELDS, MODELS, CableModel, make_model
from cablesim.model.geometry import Bounds, readable_degrees
from cablesim.model.parameters import about_center_of_mass, about_reference_point, model_of
from cablesim.model.patterns import NAMES as PATTERNS
from cablesim.model.patterns import SPATIAL, Pattern, PatternModel, pattern
from cablesim.model.robot import (
    POINT_ANCHOR_AXIS,
    STANDARD_GRAVITY,
    CableRobot,
    default_tension_method,
    tension_bound,
    tension_limits_problem,
)
from cablesim.model.trajectories import KINDS, MinimumJerkMove, PaperTrajectory, Trajectory
from cablesim.sim.plant import (
    COMPENSATIONS,
    CONTROLS,
    DEFAULT_BANDWIDTH_HZ,
    ESTIMATORS,
    LENGTH_WINCH_DEFAULTS,
    LENGTH_WINCH_UNITS,
    SENSOR_KINDS,
    WRENCH_SHAPES,
    Actuators,
    CableBreak,
    Event,
    ExternalWrench,
    LoopSettings,
    ModelError,
    Payload,
    RunLimits,
    Sensors,
    event_problems,
    payload_problem,
)
from cablesim.sim.scenario import RobotConfig
from cablesim.tensions.distribute import METHODS

INERTIA_KEYS = ("xx", "yy", "zz", "xy", "xz", "yz")

# The known keys of every table of the format.
TOP_LEVEL_KEYS = ("name", "description", "source", "motion", "gravity", "platform", "estimate", "all_cables",
                  "cables", "tensions", "control", "trajectory", "wrench_box", "workspace", "sensors",
                  "actuators", "events", "model_error", "simulation")
# What a file of a motion pattern other than 3R3T may hold: the closed loop's tables are 3R3T's.
PATTERN_KEYS = ("name", "description", "source", "motion", "gravity", "platform", "cables", "tensions",
                "trajectory", "wrench_box", "workspace")
# A pattern's moment of inertia (a name of its parameter model) as [platform.inertia] names it.
PATTERN_INERTIA_KEYS = {"Iyy": "yy", "It": "transverse"}
PLATFORM_KEYS = ("mass", "inertia", "center_of_mass")
SHAPE_KEY = "shape"  # [platform] only: the platform's convex shape, for the interference check
MESH_KEY, MESH_SCALE_KEY = "mesh", "mesh_scale"  # ... or the convex hull of a mesh file, m per its unit
MAX_MESH_SCALE = 1e3
DIAMETER_KEY = "diameter"  # [all_cables] only: every cable's diameter, for the interference check
ANCHOR_KEYS = ("platform_anchor", "base_anchor")
# A cable's model (cablesim.model.cables): per cable in [[cables]], or for every cable that
# does not set its own in [all_cables].
MODEL_KEYS = ("model", *FIELD_UNITS)
CABLE_KEYS = (*ANCHOR_KEYS, "pulley_radius", "pulley_axis", *MODEL_KEYS)
TENSION_KEYS = ("min", "max", "floor", "method")
WRENCH_BOX_KEYS = ("min", "max")
WORKSPACE_KEYS = ("grid_min", "grid_max")
TRAJECTORY_KEYS = {
    "paper": ("kind", "duration", "center", "radius", "amplitude_deg", "frequencies_hz", "fade_in"),
    "min-jerk": ("kind", "start", "goal", "duration"),
    "circle": ("kind", "center", "radius", "period", "duration", "orientation"),
    "file": ("kind", "file"),
}
# Entries of trajectory fields that are angles: degrees in a file, radians in the objects.
ANGLE_FIELDS = {"min-jerk": {"start": 3, "goal": 3}, "circle": {"orientation": 0}}
# Times of a trajectory (durations, fade-in, period): below the minimum their squares,
# which divide the accelerations, lose all precision.
MIN_DURATION_S, MAX_DURATION_S = 1e-3, 1e9
MAX_ANGLE_DEG = 360.0
MAX_FREQUENCY_HZ = 1e3
MAX_FILE_BYTES = 10_000_000
# The loop's sections (cablesim.sim.plant, docs/loop.md).
CONTROL_RATE_KEY = "rate_hz"  # in [control], beside the gains
ADAPTATION_KEY = "adaptation"  # [control.adaptation]: the adaptive laws' robust modifications
ADAPTATION_KEYS = tuple(field.name for field in dataclasses.fields(Adaptation))
OBSERVER_KEY = "observer"  # [control.observer]: the disturbance observer
OBSERVER_KEYS = tuple(field.name for field in dataclasses.fields(Observer))
PID_KEY = "pid"  # [control.pid]: the cable-space PID's gains (PidGains)
PID_KEYS = tuple(field.name for field in dataclasses.fields(PidGains))
MPC_KEY = "mpc"  # [control.mpc]: model predictive control's horizon and weights (MpcGains)
MPC_KEYS = tuple(field.name for field in dataclasses.fields(MpcGains))
SENSOR_KEYS = ("kind", "rate_hz", "latency_s", "pose_noise_std", "encoder_resolution", "encoder_noise_std",
               "encoder_offset", "estimator", "estimator_bandwidth_hz")
ACTUATOR_KEYS = ("time_constant_s", "rate_limit", "min", "max", "control", "compensation",
                 *LENGTH_WINCH_DEFAULTS)
PAYLOAD_KEYS = ("kind", "time", "mass", "inertia", "center_of_mass")
EVENT_KEYS = {"payload-attach": PAYLOAD_KEYS, "payload-release": PAYLOAD_KEYS,
              "wrench": ("kind", "time", "wrench", "duration", "shape", "frequency_hz", "phase_deg"),
              "cable-break": ("kind", "time", "cable", "detection_delay_s", "detected")}
MODEL_ERROR_KEYS = ("platform_anchor_errors", "base_anchor_errors", "mass", "center_of_mass")
SIMULATION_KEYS = ("keep_going", "check_frame", "frame_min", "frame_max", "cable_length_min",
                   "cable_length_max", "max_orientation_error_deg")
MAX_RATE_HZ = 1e6
MAX_CABLE_DIAMETER_M = 1.0  # far above any cable of a cable robot; the anchors' spacing bounds it closer


class RobotFileError(strict.FileProblems):
    """A robot file with one or more problems; ``problems`` lists them."""

    document = "robot file"


# ---------------------------------------------------------------------------- reading
class _Reader(strict.Reader):
    """The strict reader with the robot file's own fields: platforms, cables, tension
    limits, poses and angles."""

    def platform(self, data: dict, key: str, *, body: bool, required: bool,
                 keys: tuple[str, ...] = PLATFORM_KEYS) -> np.ndarray | None:
        table = self.table(data, key, key, keys, required)
        if table is None:
            return None
        mass = self.number(table, "mass", f"{key}.mass", REQUIRED, 0.0, checks.MAX_MASS_KG,
                           open_low=True, unit="kg")
        inertia = self.table(table, "inertia", f"{key}.inertia", INERTIA_KEYS, required=True)
        if inertia is None:
            return None
        limit = checks.MAX_INERTIA_KG_M2
        values = [self.number(inertia, k, f"{key}.inertia.{k}", REQUIRED, -limit, limit, unit="kg·m²")
                  for k in INERTIA_KEYS]
        if mass is None or None in values:
            return None
        rho = np.array([mass, *values])
        problem = parameters.inertia_problem(rho, body=body)
        if problem:
            self.problem(f"{key}.inertia", problem)
            return None
        # The inertia is about the centre of mass; off the reference point the platform is
        # the 10-parameter one about that point (parallel-axis theorem).
        center = self.numbers(table, "center_of_mass", f"{key}.center_of_mass", 3, [0.0] * 3,
                              -checks.MAX_LENGTH_M, checks.MAX_LENGTH_M, unit="m")
        if center is None:
            return None
        return about_reference_point(rho, center) if np.any(center != 0) else rho

    def model_fields(self, table: dict, path: str, kind: str) -> dict[str, float] | None:
        """The model fields ``table`` (at ``path``) sets, each a number within its limits and
        one that ``kind`` takes; None after a problem (every one said)."""
        fields: dict[str, float] = {}
        ok = True
        for key, unit in FIELD_UNITS.items():
            if key not in table:
                continue
            if key not in KIND_FIELDS[kind]:
                owners = " and ".join(k for k, keys in KIND_FIELDS.items() if key in keys)
                self.problem(f"{path}.{key}", f"the {kind} model has no {key} (it belongs to {owners})")
                ok = False
                continue
            value = self.number(table, key, f"{path}.{key}", REQUIRED, 0.0, checks.MAX_FORCE_N,
                                open_low=key == "axial_stiffness", unit=unit)
            if value is None:
                ok = False
            else:
                fields[key] = value
        return fields if ok else None

    def default_model(self, data: dict) -> tuple[str, dict[str, float]] | None:
        """[all_cables]: the kind and fields of every cable that sets no ``model`` of its own
        (rigid without the table), checked once here rather than once per cable."""
        table = self.table(data, "all_cables", "all_cables", (*MODEL_KEYS, DIAMETER_KEY)) or {}
        kind = self.text(table, "model", "all_cables.model", "rigid", choices=MODELS)
        if kind is None:
            return None
        fields = self.model_fields(table, "all_cables", kind)
        if fields is None or self.guard(make_model, kind, "all_cables", **fields) is None:
            return None
        return kind, fields

    def cable_model(self, cable: dict, path: str, default: tuple[str, dict[str, float]]) -> CableModel | None:
        """A cable's model: its own kind (``model``) or that of [all_cables], with its own
        fields and, where it sets none, those of [all_cables] that its kind takes."""
        kind = self.text(cable, "model", f"{path}.model", default[0], choices=MODELS)
        if kind is None:
            return None
        own = self.model_fields(cable, path, kind)
        if own is None:
            return None
        inherited = {key: value for key, value in default[1].items() if key in KIND_FIELDS[kind]}
        return self.guard(make_model, kind, path, **{**inherited, **own})

    def cables(self, data: dict, least: int = 6, motion: str = SPATIAL
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, list[CableModel]] | None:
        """(platform anchors, base anchors, pulley radii, pulley axes, models), a row per cable;
        at least ``least`` cables (the DOF of the ``motion`` pattern)."""
        default = self.default_model(data)
        cables = data.get("cables")
        if not (isinstance(cables, list) and cables and all(isinstance(c, dict) for c in cables)):
            got = "nothing" if cables is None else f"{strict.kind(cables)} {checks.short(cables)}"
            self.problem("cables", "expected an array of tables [[cables]], each with platform_anchor "
                                   f"and base_anchor; got {got}")
            return None
        rows, radii, axes, models = [], [], [], []
        limit = checks.MAX_LENGTH_M
        for i, cable in enumerate(cables):
            path = f"cables[{i}]"
            self.unknown(cable, path, CABLE_KEYS)
            models.append(None if default is None else self.cable_model(cable, path, default))
            rows.append([self.numbers(cable, key, f"{path}.{key}", 3, REQUIRED, -limit, limit, unit="m")
                         for key in ANCHOR_KEYS])
            # A swivel pulley at the base anchor (optional): radius 0 is a point anchor.
            radius = self.number(cable, "pulley_radius", f"{path}.pulley_radius", 0.0, 0.0, limit, unit="m")
            axis = self.numbers(cable, "pulley_axis", f"{path}.pulley_axis", 3,
                                REQUIRED if radius else list(POINT_ANCHOR_AXIS), -limit, limit)
            if radius and axis is not None and not np.any(axis):
                self.problem(f"{path}.pulley_axis", "expected a direction (the swivel axis, towards "
                                                    "the winch), got [0, 0, 0]")
                axis = None
            radii.append(radius)
            axes.append(axis)
        if len(cables) < least:
            what = ("a spatial robot needs at least 6 cables (a robot of fewer degrees of freedom names its "
                    f"motion pattern: motion = {' or '.join(repr(p) for p in PATTERNS[1:])})"
                    if motion == SPATIAL else
                    f"a {motion} robot needs at least {least} cables, one per degree of freedom ({least + 1} "
                    "to be fully constrained)")
            self.problem("cables", f"{what}, the file has {len(cables)}")
            return None
        if (any(v is None for row in rows for v in row) or None in radii or any(x is None for x in axes)
                or None in models):
            return None
        a, b = (np.array([row[k] for row in rows]) for k in (0, 1))
        twice = checks.coincident_cables(a, b)
        if twice:
            i, j = twice
            self.problem(f"cables[{i}] and cables[{j}]", "the same platform_anchor and base_anchor: "
                                                         "one cable twice, and K loses rank")
            return None
        return a, b, np.array(radii), np.array(axes), models  # type: ignore[return-value]

    def tension_limit(self, table: dict, key: str, n: int | None, default: float) -> np.ndarray | None:
        path = f"tensions.{key}"
        value = table.get(key, default)
        if not (strict.is_number(value) or isinstance(value, list) and all(map(strict.is_number, value))):
            self.problem(path, f"expected a number or a list of one per cable, got {strict.kind(value)} "
                               f"{checks.short(value)}")
            return None
        if n is None:  # the cables have problems: check the values alone
            n = len(value) if isinstance(value, list) else 1
        return self.guard(tension_bound, path, value, n, allow_infinite=key == "max")

    def pose(self, table: dict, key: str, path: str, default: Any) -> np.ndarray | None:
        """[x, y, z (m), θ1, θ2, θ3 (degrees)], angles returned in radians."""
        values = self.numbers(table, key, path, 6, default, -math.inf, math.inf)
        if values is None:
            return None
        position = self.guard(checks.in_range, path, values[:3], -checks.MAX_LENGTH_M,
                              checks.MAX_LENGTH_M, unit="m")
        angles = self.angles(values[3:], path, first=3)
        return None if position is None or angles is None else np.concatenate([position, angles])

    def pattern_pose(self, table: dict, key: str, path: str, shape: Pattern) -> np.ndarray | None:
        """A pose in a pattern's coordinates: positions (m) and angles (degrees; radians returned),
        the tilt θ1 of a tool axis within ±90° (its chart's singularity)."""
        values = self.numbers(table, key, path, shape.dof, REQUIRED, -math.inf, math.inf)
        if values is None:
            return None
        ok = True
        for i, (name, axis) in enumerate(zip(shape.coordinates, shape.pose_axes, strict=True)):
            if axis < 3:
                ok &= self.guard(checks.in_range, f"{path}[{i}] ({name})", values[i], -checks.MAX_LENGTH_M,
                                 checks.MAX_LENGTH_M, unit="m") is not None
                continue
            limit = 90.0 if axis == shape.singular_axis else MAX_ANGLE_DEG
            singular = axis == shape.singular_axis
            ok &= self.guard(checks.in_range, f"{path}[{i}] ({name})", values[i], -limit, limit,
                             open_low=singular, open_high=singular, unit="degrees") is not None
            values[i] = math.radians(values[i])
        return values if ok else None

    def angles(self, degrees: np.ndarray, path: str, first: int) -> np.ndarray | None:
        """Three Euler angles in degrees (entries first..first+2 of ``path``), in radians."""
        ok = True
        for k, value in enumerate(degrees):
            limit = 90.0 if k == 1 else MAX_ANGLE_DEG  # θ2 = ±90° is the Euler singularity
            name = f"{path}[{first + k}] (θ{k + 1})"
            ok &= self.guard(checks.in_range, name, value, -limit, limit, open_low=k == 1,
                             open_high=k == 1, unit="degrees") is not None
        return np.array([math.radians(d) for d in degrees]) if ok else None


def from_data(data: dict, source: str = "<robot data>", name: str = "custom",
              folder: str | Path | None = None) -> RobotConfig:
    """Read and validate a robot from the TOML data of a robot file (what
    :func:`tomllib.loads` gives; it is not changed), as :func:`loads` reads its text."""
    if not isinstance(data, dict):
        raise TypeError(f"data must be a robot file's TOML data (a dict), got {checks.short(data)}")
    read = _Reader()
    read.unknown(data, "", TOP_LEVEL_KEYS)
    motion = read.text(data, "motion", "motion", SPATIAL, choices=PATTERNS)
    if motion is None:  # the file's kind is unknown: its other fields cannot be read
        raise RobotFileError(source, read.problems)
    if motion != SPATIAL:
        return _pattern_robot(read, data, pattern(motion), source, name)
    robot_name = read.text(data, "name", "name", name)
    description = read.text(data, "description", "description", "")
    provenance = read.text(data, "source", "source", "")
    gravity = read.number(data, "gravity", "gravity", STANDARD_GRAVITY, 0.0, checks.MAX_GRAVITY,
                          unit="m/s²")
    params = read.platform(data, "platform", body=True, required=True,
                           keys=(*PLATFORM_KEYS, SHAPE_KEY, MESH_KEY, MESH_SCALE_KEY))
    # Without [estimate] the estimate is relative to the platform (cablesim.control.gains), as are
    # the gains [control] does not set.
    estimate = (read.platform(data, "estimate", body=False, required=False) if "estimate" in data
                else None if params is None else defaults.default_estimate(params))
    if params is not None and estimate is not None and estimate.size != params.size:
        if estimate.size < params.size:  # an estimate with its centre of mass at the reference point
            estimate = about_reference_point(estimate, np.zeros(3))
        else:
            read.problem("estimate.center_of_mass", "the estimate has a centre of mass off the reference "
                         "point, the platform has none: give [platform] its center_of_mass")
            estimate = None
    anchors = read.cables(data)
    n = None if anchors is None else len(anchors[0])

    method, lower, upper, floor = _tensions(read, data, n)

    control = read.table(data, "control", "control",
                         (*defaults.GAIN_KEYS, CONTROL_RATE_KEY, ADAPTATION_KEY, OBSERVER_KEY, PID_KEY,
                          MPC_KEY)) or {}
    gains = _gains(read, control, params, gravity)
    adaptation = _adaptation(read, read.table(control, ADAPTATION_KEY, f"control.{ADAPTATION_KEY}",
                                              ADAPTATION_KEYS) or {})
    observer_table = read.table(control, OBSERVER_KEY, f"control.{OBSERVER_KEY}", OBSERVER_KEYS) or {}
    observer = Observer(read.number(observer_table, "bandwidth_hz", f"control.{OBSERVER_KEY}.bandwidth_hz",
                                    0.0, 0.0, MAX_OBSERVER_HZ, unit="Hz") or 0.0)
    pid_table = read.table(control, PID_KEY, f"control.{PID_KEY}", PID_KEYS) or {}
    pid = _pid(read, pid_table, n)
    mpc = _mpc(read, read.table(control, MPC_KEY, f"control.{MPC_KEY}", MPC_KEYS) or {}, n)
    if gains is not None:
        gains = (None if adaptation is None or pid is None or mpc is None
                 else dataclasses.replace(gains, adaptation=adaptation, observer=observer, pid=pid, mpc=mpc))
    loop = _loop(read, data, control, n, params)
    if adaptation is not None and loop is not None:
        for sampled in (adaptation, observer):  # what needs a sampled controller, and its rate
            try:
                sampled.check_rate(loop.control_rate_hz)
            except ValueError as error:
                read.problems.append(f"control.{error}")
    if folder is None:  # where a trajectory or mesh file's relative name resolves
        folder = Path(source).parent if Path(source).is_file() else Path.cwd()
    folder = Path(folder)
    trajectory = _trajectory(read, read.table(data, "trajectory", "trajectory", None) or {}, folder)
    box = read.table(data, "wrench_box", "wrench_box", WRENCH_BOX_KEYS) or {}
    wrench = [read.numbers(box, key, f"wrench_box.{key}", 6, [0.0] * 6, -checks.MAX_FORCE_N,
                           checks.MAX_FORCE_N, unit="N, N·m") for key in WRENCH_BOX_KEYS]
    if wrench[0] is not None and wrench[1] is not None and np.any(wrench[0] > wrench[1]):
        i = int(np.argmax(wrench[0] > wrench[1]))
        read.problem(f"wrench_box.min[{i}]", f"{wrench[0][i]:g} exceeds wrench_box.max[{i}] = "
                                             f"{wrench[1][i]:g}")
    diameter, shape = _interference(read, data, anchors, folder)
    grid_table = read.table(data, "workspace", "workspace", WORKSPACE_KEYS) or {}
    grid = _box(read, grid_table, "workspace", WORKSPACE_KEYS) if grid_table else None
    if loop is not None and anchors is not None:  # the events against the robot: breaks, payloads
        for index, key, message in event_problems(loop.events, anchors[1]):
            read.problem(f"events[{index}].{key}", message)
    if loop is not None and trajectory is not None and loop.sensors.latency_s >= trajectory.duration > 0:
        read.problem("sensors.latency_s", f"{loop.sensors.latency_s:g} s is not shorter than the "
                     f"trajectory's duration {trajectory.duration:g} s: no sample would reach the controller "
                     "during the run")
    if read.problems:
        raise RobotFileError(source, read.problems)
    assert anchors is not None and params is not None and estimate is not None and gains is not None
    assert trajectory is not None and wrench[0] is not None and wrench[1] is not None
    assert loop is not None
    try:  # everything it checks was checked above, in the file's names
        robot = CableRobot(anchors[0], anchors[1], params, gravity,  # type: ignore[arg-type]
                           tension_min=lower, tension_max=upper,  # type: ignore[arg-type]
                           tension_floor=floor,  # type: ignore[arg-type]
                           tension_method=method, pulley_radii=anchors[2], pulley_axes=anchors[3],
                           cable_models=anchors[4], name=robot_name)  # type: ignore[arg-type]
    except ValueError as error:
        raise RobotFileError(source, [str(error)]) from error
    cfg = RobotConfig(robot, estimate, gains, trajectory, wrench[0], wrench[1], source, description or "",
                      provenance or "", loop, grid,
                      DEFAULT_CABLE_DIAMETER_M if diameter is None else diameter, shape)
    for section, check in (("actuators", lambda: loop.actuators.limits(robot)),
                           ("actuators", lambda: loop.actuators.check_cables(robot)),
                           ("model_error", lambda: cfg.model_robot)):
        try:  # what needs the robot: saturation against its limits, the model's geometry
            check()
        except ValueError as error:
            raise RobotFileError(source, [f"{section}: {error}"]) from error
    if loop.actuators.control == "length" and not {"kp", "ki", "kd"} <= set(pid_table):
        cfg = _designed_pid(cfg, pid_table, source)
    return cfg


def _designed_pid(cfg: RobotConfig, table: dict, source: str) -> RobotConfig:
    """The file's robot with the PID gains its [control.pid] leaves out designed for the
    controller's robot (its cables, with [model_error]) and the drums at the trajectory's
    start (cablesim.control.gains.design_pid_gains), those it gives held."""
    assert cfg.gains is not None  # a 3R3T robot's: only those have a closed loop
    given = {key: tuple(value) if isinstance(value, list) else value for key, value in table.items()}
    q0 = cfg.trajectory.evaluate(0.0)[0]
    try:
        pid = design_pid_gains(cfg.model_robot, q0, cfg.loop.actuators.drums(cfg.robot.n_cables), given)
    except ValueError as error:
        raise RobotFileError(source, [f"control.{PID_KEY}: the gains the file leaves out are designed at the "
                                      f"trajectory's start, where {error}"]) from error
    return dataclasses.replace(cfg, gains=dataclasses.replace(cfg.gains, pid=pid))


def _tensions(read: _Reader, data: dict, n: int | None, dof: int = 6
              ) -> tuple[str | None, np.ndarray | None, np.ndarray | None, np.ndarray | None]:
    """[tensions]: the method (the default for n cables of ``dof`` degrees of freedom if it
    names none) and the min, max and floor limits, checked together, their problems said."""
    tensions = read.table(data, "tensions", "tensions", TENSION_KEYS) or {}
    method = read.text(tensions, "method", "tensions.method", None, choices=METHODS)
    lower = read.tension_limit(tensions, "min", n, 0.0)
    upper = read.tension_limit(tensions, "max", n, math.inf)
    floor = read.tension_limit(tensions, "floor", n, 0.0)
    if n is not None:
        method = method or (None if "method" in tensions else default_tension_method(n, dof))
        if lower is not None and upper is not None and method is not None and floor is not None:
            problem = tension_limits_problem(lower, upper, method, n, floor, names=(
                "tensions.min", "tensions.max", "tensions.method", "tensions.floor"), dof=dof)
            if problem:
                read.problems.append(problem)
    return method, lower, upper, floor


def _pattern_robot(read: _Reader, data: dict, shape: Pattern, source: str, name: str) -> RobotConfig:
    """A robot file of a motion pattern other than 3R3T (the module docstring): its robot, its
    trajectory and wrench box in the pattern's coordinates; no closed loop (``gains`` None)."""
    for key in data:
        if key in TOP_LEVEL_KEYS and key not in PATTERN_KEYS:
            read.problem(key, f"the closed loop runs 3R3T robots only so far; a {shape.name} robot file has "
                              f"only {', '.join(PATTERN_KEYS)}")
    robot_name = read.text(data, "name", "name", name)
    description = read.text(data, "description", "description", "")
    provenance = read.text(data, "source", "source", "")
    gravity = read.number(data, "gravity", "gravity", STANDARD_GRAVITY, 0.0, checks.MAX_GRAVITY, unit="m/s²")
    params = _pattern_platform(read, data, shape)
    anchors = read.cables(data, shape.dof, shape.name)
    n = None if anchors is None else len(anchors[0])
    method, lower, upper, floor = _tensions(read, data, n, shape.dof)
    table = read.table(data, "trajectory", "trajectory", None) or {}
    trajectory = None
    kind = read.text(table, "kind", "trajectory.kind", "min-jerk", choices=("min-jerk",))
    if kind is not None:
        read.unknown(table, "trajectory", TRAJECTORY_KEYS[kind], TRAJECTORY_KEYS)
        ends = [read.pattern_pose(table, key, f"trajectory.{key}", shape) for key in ("start", "goal")]
        duration = read.number(table, "duration", "trajectory.duration", REQUIRED, MIN_DURATION_S,
                               MAX_DURATION_S, unit="s")
        if ends[0] is not None and ends[1] is not None and duration is not None:
            trajectory = MinimumJerkMove(tuple(ends[0]), tuple(ends[1]), duration)
    box = read.table(data, "wrench_box", "wrench_box", WRENCH_BOX_KEYS) or {}
    wrench = [read.numbers(box, key, f"wrench_box.{key}", shape.dof, [0.0] * shape.dof, -checks.MAX_FORCE_N,
                           checks.MAX_FORCE_N, unit="N, N·m") for key in WRENCH_BOX_KEYS]
    grid_table = read.table(data, "workspace", "workspace", WORKSPACE_KEYS) or {}
    grid = _box(read, grid_table, "workspace", WORKSPACE_KEYS) if grid_table else None
    if read.problems:
        raise RobotFileError(source, read.problems)
    assert params is not None and anchors is not None and trajectory is not None
    assert wrench[0] is not None and wrench[1] is not None
    try:  # the anchors' components and the tension limits against the pattern, in its words
        robot = CableRobot(anchors[0], anchors[1], params, gravity,  # type: ignore[arg-type]
                           tension_min=lower, tension_max=upper,  # type: ignore[arg-type]
                           tension_floor=floor,  # type: ignore[arg-type]
                           tension_method=method, pulley_radii=anchors[2], pulley_axes=anchors[3],
                           cable_models=anchors[4], name=robot_name, motion=shape.name)  # type: ignore[arg-type]
    except ValueError as error:
        raise RobotFileError(source, [str(error)]) from error
    return RobotConfig(robot, robot.params, None, trajectory, wrench[0], wrench[1], source, description or "",
                       provenance or "", LoopSettings(), grid)


def _pattern_inertia_keys(model: PatternModel) -> list[str]:
    """[platform.inertia]'s keys for a pattern's model about the centre of mass."""
    return [PATTERN_INERTIA_KEYS[name] for name in model.names if name != "m"]


def _pattern_platform(read: _Reader, data: dict, shape: Pattern) -> np.ndarray | None:
    """ρ of a pattern's platform from [platform]: mass, the moments of inertia the pattern has
    about the centre of mass (none for a point mass), and the centre of mass off the reference
    point on the components the platform anchors use (then ρ is in the model about O)."""
    central = next(iter(shape.models.values()))
    assert isinstance(central, PatternModel)
    keys = _pattern_inertia_keys(central)
    table = read.table(data, "platform", "platform", ("mass", "center_of_mass", "inertia"), required=True)
    if table is None:
        return None
    if not keys and "inertia" in table:
        read.problem("platform.inertia", f"a {shape.name} robot's platform is a point mass "
                                         f"({shape.summary}): it has no inertia to give")
        return None
    mass = read.number(table, "mass", "platform.mass", REQUIRED, 0.0, checks.MAX_MASS_KG, open_low=True,
                       unit="kg")
    moments: list[float | None] = []
    if keys:
        inertia = read.table(table, "inertia", "platform.inertia", tuple(keys), required=True)
        if inertia is None:
            return None
        moments = [read.number(inertia, k, f"platform.inertia.{k}", REQUIRED, 0.0, checks.MAX_INERTIA_KG_M2,
                               open_low=True, unit="kg·m²") for k in keys]
    center = read.numbers(table, "center_of_mass", "platform.center_of_mass", 3, [0.0] * 3,
                          -checks.MAX_LENGTH_M, checks.MAX_LENGTH_M, unit="m")
    if mass is None or None in moments or center is None:
        return None
    rho = np.array([mass, *moments], dtype=float)
    if not np.any(center):
        return rho
    off = [axis for axis in range(3) if center[axis] and axis not in shape.platform_anchor_axes]
    if off or len(shape.models) == 1:
        read.problem("platform.center_of_mass", f"{center.tolist()} leaves the {shape.name} platform "
                     f"({shape.summary}): only its platform anchors' components may be off 0")
        return None
    about_o = list(shape.models.values())[1]
    assert isinstance(about_o, PatternModel)
    full = about_reference_point(central.embed(rho), center)  # ρ₁₀ by the parallel-axis theorem
    return full[_entries(about_o)]


def _entries(model: PatternModel) -> list[int]:
    """Where each parameter of a pattern's model sits in its 6-DOF ρ (the first row of Π that
    takes it), so that ρ = ρ₆[_entries(model)] for a ρ₆ = Π ρ."""
    return [int(np.flatnonzero(column)[0]) for column in model.embedding.T]


def _pattern_platform_table(robot: CableRobot) -> dict:
    """[platform] of a pattern robot: mass and moments about the centre of mass, the centre of
    mass off the reference point if any (the inverse of :func:`_pattern_platform`)."""
    model = robot.model
    central = next(iter(robot.pattern.models.values()))
    assert isinstance(model, PatternModel) and isinstance(central, PatternModel)
    if model is central:  # as given, so that the file reads back bit for bit
        rho, center = robot.params, np.zeros(3)
    else:
        rho7, center = about_center_of_mass(model.embed(robot.params))
        rho = rho7[_entries(central)]
    table: dict[str, Any] = {"mass": float(rho[central.mass_index])}
    if central.size > 1:
        table["inertia"] = dict(zip(_pattern_inertia_keys(central), _plain(rho[1:]), strict=True))
    if np.any(center):
        table["center_of_mass"] = _plain(center)
    return table


def _interference(read: _Reader, data: dict, anchors: tuple | None, folder: Path
                  ) -> tuple[float | None, ConvexShape | None]:
    """[all_cables] diameter (m) and [platform] shape (vertices, m, body frame) or mesh (a
    file relative to ``folder``, its convex hull), checked against the anchors: two cables
    whose anchors are closer than their diameter touch at every pose, and an anchor inside
    the shape has its cable run through the platform at every pose."""
    cables = data.get("all_cables")
    cables = cables if isinstance(cables, dict) else {}
    diameter = read.number(cables, DIAMETER_KEY, f"all_cables.{DIAMETER_KEY}", DEFAULT_CABLE_DIAMETER_M, 0.0,
                           MAX_CABLE_DIAMETER_M, unit="m")
    if diameter is not None and anchors is not None:
        for side, points in (("platform_anchor", anchors[0]), ("base_anchor", anchors[1])):
            gaps = np.linalg.norm(points[:, None] - points[None], axis=-1)
            gaps[gaps == 0] = np.inf  # a shared anchor is meant: those cables meet there
            i, j = np.unravel_index(int(np.argmin(gaps)), gaps.shape)
            if gaps[i, j] < diameter:
                read.problem(f"all_cables.{DIAMETER_KEY}",
                             f"{diameter:g} m is more than the {gaps[i, j]:.4g} m between "
                             f"cables[{min(i, j)}].{side} and cables[{max(i, j)}].{side}: cables this thick "
                             "would touch at every pose")
                break
    platform = data.get("platform")
    platform = platform if isinstance(platform, dict) else {}
    vertices = platform.get(SHAPE_KEY)
    if MESH_KEY in platform:
        path = f"platform.{MESH_KEY}"
        if vertices is not None:
            read.problem(path, f"give the platform's shape once: platform.{SHAPE_KEY} (vertices) or "
                         f"platform.{MESH_KEY} (a file), not both")
            return diameter, None
        vertices = _mesh(read, platform, folder)
        if vertices is None:
            return diameter, None
    elif MESH_SCALE_KEY in platform:
        read.problem(f"platform.{MESH_SCALE_KEY}", f"belongs to platform.{MESH_KEY}, which is not given")
        return diameter, None
    else:
        path = f"platform.{SHAPE_KEY}"
    if vertices is None:
        return diameter, None
    if not (isinstance(vertices, list)
            and all(isinstance(v, list) and len(v) == 3 and all(map(strict.is_number, v)) for v in vertices)):
        read.problem(path, "expected a list of vertices [x, y, z] (m, body frame, from the platform's "
                           f"reference point), got {strict.kind(vertices)} {checks.short(vertices)}")
        return diameter, None
    if read.guard(checks.in_range, path, np.array(vertices, dtype=float), -checks.MAX_LENGTH_M,
                  checks.MAX_LENGTH_M, unit="m") is None:
        return diameter, None
    shape = read.guard(ConvexShape, vertices, path)
    if shape is not None and anchors is not None:
        names = [f"cables[{i}].platform_anchor" for i in range(len(anchors[0]))]
        problem = shape.anchors_problem(anchors[0], names)
        if problem:
            read.problem(path, problem)
            return diameter, None
    return diameter, shape


def _mesh(read: _Reader, platform: dict, folder: Path) -> list[list[float]] | None:
    """[platform] mesh's vertices (m: the file's times mesh_scale), its problem said."""
    name = read.text(platform, MESH_KEY, f"platform.{MESH_KEY}", None)
    scale = read.number(platform, MESH_SCALE_KEY, f"platform.{MESH_SCALE_KEY}", 1.0, 0.0, MAX_MESH_SCALE,
                        open_low=True, unit="m per unit of the file")
    if name is None or scale is None:
        return None
    try:
        points = read_mesh_vertices(folder / name)
    except MeshError as error:
        read.problem(f"platform.{MESH_KEY}", str(error))
        return None
    return (scale * points).tolist()


def _gains(read: _Reader, table: dict, params: np.ndarray | None, gravity: float | None
           ) -> ControlGains | None:
    """The gains [control] sets, and the others derived from the platform (cablesim.control.gains);
    every one within the format's range, given or derived, so that a dump reads back."""
    given: dict[str, Any] = {}
    for key in defaults.GAIN_KEYS:
        if key not in table:
            continue
        path = f"control.{key}"
        raw: np.ndarray | float | None
        if key in GAIN_SIZES:  # a diagonal: a list, or one number for every axis
            size = GAIN_SIZES[key][0] or (7 if params is None else params.size)
            value = table[key]
            if key == "gamma_inv" and params is not None and isinstance(value, list) and len(value) != size:
                offset = ", as [platform] sets center_of_mass" if model_of(params).first_moment_index else ""
                read.problem(path, f"expected {size} adaptation rates, one per platform parameter "
                                   f"[{', '.join(model_of(params).names)}]{offset}; got {len(value)}: "
                                   f"{checks.short(value)}")
                given[key] = None
                continue
            raw = read.numbers({key: [value] * size if strict.is_number(value) else value}, key, path, size,
                               REQUIRED, -math.inf, math.inf)
        else:
            raw = read.number(table, key, path, REQUIRED, -math.inf, math.inf)
        given[key] = None if raw is None else read.guard(
            check_gain, path, raw, bounded=True, params_size=None if params is None else params.size)
    if params is None or gravity is None or any(v is None for v in given.values()):
        return None
    sources = "platform.mass, platform.inertia and gravity (cablesim.control.gains)"
    try:
        with np.errstate(all="ignore"):  # out-of-range results are refused just below
            values = defaults.derive_gains(params, gravity, given)
    except ArithmeticError:  # Python floats: a gravity so small that its square is 0
        read.problem("control", f"the gains [control] does not set cannot be derived from {sources}")
        return None
    for key in sorted(set(values) - set(given)):
        try:
            check_gain(f"control.{key}", values[key], bounded=True)
        except ValueError:
            read.problem(f"control.{key}", f"derived from {sources} as {checks.short(values[key])}, "
                         f"outside [{MIN_GAIN:g}, {MAX_GAIN:g}]; set it in [control]")
            return None
    from cablesim.control.stability import lyapunov_matrix  # here: controllers imports this module

    # Gains within their ranges can still be decades apart, so that the adaptive law's
    # Lyapunov equation has no usable solution: say so now rather than when a law is made.
    if read.guard(lyapunov_matrix, values["kp"], values["kd"], values["lyapunov_q"]) is None:
        read.problems[-1] = f"control: {read.problems[-1]}"
        return None
    return ControlGains(**values)


def _adaptation(read: _Reader, table: dict) -> Adaptation | None:
    """[control.adaptation]: the robust modifications of the adaptive laws (Adaptation,
    docs/model.md); without the table, none (today's laws)."""
    path = f"control.{ADAPTATION_KEY}"
    fields: dict[str, Any] = {
        "modification": read.text(table, "modification", f"{path}.modification", "none",
                                  choices=MODIFICATIONS),
        "saturation": read.text(table, "saturation", f"{path}.saturation", "freeze", choices=SATURATIONS),
        "dead_zone_factor": read.number(table, "dead_zone_factor", f"{path}.dead_zone_factor",
                                        DEAD_ZONE_FACTOR, 0.0, MAX_DEAD_ZONE_FACTOR, open_low=True),
    }
    for key in ("sigma", "nu"):
        fields[key] = read.number(table, key, f"{path}.{key}", 0.0, 0.0, MAX_GAIN)
    fields["composite"] = table.get("composite", False)
    if not isinstance(fields["composite"], bool):
        read.problem(f"{path}.composite", f"expected true or false, got {checks.short(fields['composite'])}")
        fields["composite"] = None
    fields["filter_hz"] = read.number(table, "filter_hz", f"{path}.filter_hz", 0.0, 0.0, MAX_FILTER_HZ,
                                      unit="Hz")
    fields["prediction_gain"] = read.number(table, "prediction_gain", f"{path}.prediction_gain", 0.0, 0.0,
                                            MAX_GAIN)
    if isinstance(table.get("dead_zone"), str):  # sized from the run's sensors
        fields["dead_zone"] = read.text(table, "dead_zone", f"{path}.dead_zone", None,
                                        choices=(SENSOR_NOISE,))
    else:
        fields["dead_zone"] = read.number(table, "dead_zone", f"{path}.dead_zone", 0.0, 0.0, MAX_GAIN)
    if any(value is None for value in fields.values()):
        return None
    try:  # what needs two fields: a leakage with its modification, a filter with composite
        return Adaptation(**fields)
    except ValueError as error:
        read.problems.append(f"control.{error}")
        return None


def _pid(read: _Reader, table: dict, n: int | None) -> PidGains | None:
    """[control.pid]: the cable-space PID's gains, each one number or one per cable
    (PidGains); without the table, the defaults."""
    fields = {key: tuple(value) if isinstance(value, list) else value for key, value in table.items()}
    try:
        pid = PidGains(**fields)
        if n is not None:
            pid.per_cable(n)
    except (ValueError, TypeError) as error:
        read.problems.append(f"control.{error}")
        return None
    return pid


def _mpc(read: _Reader, table: dict, n: int | None) -> MpcGains | None:
    """[control.mpc]: model predictive control's horizon and weights (MpcGains); without the
    table, the defaults."""
    fields: dict[str, Any] = {key: tuple(value) if isinstance(value, list) else value
                              for key, value in table.items()}
    try:
        mpc = MpcGains(**fields)
        if n is not None and table:  # (the defaults are checked when an mpc controller is made)
            mpc.check_size(n)
    except (ValueError, TypeError) as error:
        read.problems.append(f"control.{error}")
        return None
    return mpc


def _loop(read: _Reader, data: dict, control: dict, n: int | None, params: np.ndarray | None
          ) -> LoopSettings | None:
    """[control] rate_hz, [sensors], [actuators], [[events]] and [model_error]."""
    rate = (read.number(control, CONTROL_RATE_KEY, f"control.{CONTROL_RATE_KEY}", REQUIRED, 0.0,
                        MAX_RATE_HZ, open_low=True, unit="Hz") if CONTROL_RATE_KEY in control else None)
    sensors = _sensors(read, read.table(data, "sensors", "sensors", SENSOR_KEYS) or {}, n)
    actuators = _actuators(read, read.table(data, "actuators", "actuators", ACTUATOR_KEYS) or {}, n)
    events = _events(read, data, n, params)
    error_table = read.table(data, "model_error", "model_error", MODEL_ERROR_KEYS) or {}
    model_error = _model_error(read, error_table, n, params)
    limits = _simulation(read, read.table(data, "simulation", "simulation", SIMULATION_KEYS) or {}, n)
    if (CONTROL_RATE_KEY in control and rate is None) or any(
            part is None for part in (sensors, actuators, events, model_error, limits)):
        return None
    return LoopSettings(sensors, actuators, events, model_error, rate, limits)  # type: ignore[arg-type]


def _simulation(read: _Reader, table: dict, n: int | None) -> RunLimits | None:
    """[simulation]: where a run must stay, and whether it stops there (RunLimits)."""
    fields: dict[str, Any] = {}
    for key, default in (("keep_going", False), ("check_frame", True)):  # bool values
        value = table.get(key, default)
        if not isinstance(value, bool):
            read.problem(f"simulation.{key}", f"expected true or false, got {checks.short(value)}")
            value = None
        fields[key] = value
    length = checks.MAX_LENGTH_M
    if "frame_min" in table or "frame_max" in table:
        fields["frame"] = _box(read, table, "simulation", ("frame_min", "frame_max"))
    for name, least, high in (("cable_length_min", 0.0, length), ("cable_length_max", math.inf, math.inf)):
        fields[name] = _per_cable(read, table, name, f"simulation.{name}", n, least, 0.0, high, "m")
    fields["max_orientation_error"] = read.number(
        table, "max_orientation_error_deg", "simulation.max_orientation_error_deg",
        checks.DIVERGED_ORIENTATION_ERROR_DEG, 0.0, math.inf, open_low=True, unit="degrees")
    if any(v is None for v in fields.values()):
        return None
    fields["max_orientation_error"] = math.radians(fields["max_orientation_error"])
    limits = read.guard(RunLimits, **fields)
    if limits is not None and n is not None:
        try:  # the range of each cable: its minimum below its maximum
            limits.lengths(n)
        except ValueError as error:
            read.problems.append(str(error))
            return None
    return limits


def _box(read: _Reader, table: dict, section: str, keys: tuple[str, str]) -> Bounds | None:
    """The box [x0, y0, z0] … [x1, y1, z1] (m) that ``keys`` (low corner, high corner, both
    required) of ``table`` give; None when they have a problem (recorded)."""
    length = checks.MAX_LENGTH_M
    corners = [read.numbers(table, key, f"{section}.{key}", 3, REQUIRED, -length, length, unit="m")
               for key in keys]
    if corners[0] is None or corners[1] is None:
        return None
    if np.any(corners[0] >= corners[1]):
        i = int(np.argmax(corners[0] >= corners[1]))
        read.problem(f"{section}.{keys[0]}[{i}]", f"{corners[0][i]:g} m is not below "
                     f"{section}.{keys[1]}[{i}] = {corners[1][i]:g} m")
        return None
    return tuple(zip(corners[0].tolist(), corners[1].tolist(), strict=True))  # type: ignore[return-value]


def _per_cable(read: _Reader, table: dict, key: str, path: str, n: int | None, default: Any,
               low: float, high: float, unit: str) -> float | tuple[float, ...] | None:
    """One number for every cable, or a list of one per cable."""
    value = table.get(key, default)
    if isinstance(value, list):
        size = n if n is not None else len(value)
        array = read.numbers(table, key, path, size, REQUIRED, low, high, unit=unit)
        return None if array is None else tuple(array.tolist())
    return read.number(table, key, path, default, low, high, unit=unit)


def _sensors(read: _Reader, table: dict, n: int | None) -> Sensors | None:
    length, duration = checks.MAX_LENGTH_M, MAX_DURATION_S
    fields: dict[str, Any] = {
        "kind": read.text(table, "kind", "sensors.kind", "ideal", choices=SENSOR_KINDS),
        "latency_s": read.number(table, "latency_s", "sensors.latency_s", 0.0, 0.0, duration, unit="s"),
        "encoder_resolution": read.number(table, "encoder_resolution", "sensors.encoder_resolution", 0.0,
                                          0.0, length, unit="m"),
        "encoder_noise_std": read.number(table, "encoder_noise_std", "sensors.encoder_noise_std", 0.0, 0.0,
                                         length, unit="m"),
        "encoder_offset": _per_cable(read, table, "encoder_offset", "sensors.encoder_offset", n, 0.0, -length,
                                     length, "m"),
        "estimator": read.text(table, "estimator", "sensors.estimator", "observer", choices=ESTIMATORS),
        "estimator_bandwidth_hz": read.number(table, "estimator_bandwidth_hz",
                                              "sensors.estimator_bandwidth_hz", DEFAULT_BANDWIDTH_HZ, 0.0,
                                              MAX_RATE_HZ, open_low=True, unit="Hz"),
    }
    rate = (read.number(table, "rate_hz", "sensors.rate_hz", REQUIRED, 0.0, MAX_RATE_HZ, open_low=True,
                        unit="Hz") if "rate_hz" in table else None)
    noise = read.numbers(table, "pose_noise_std", "sensors.pose_noise_std", 6, [0.0] * 6, 0.0, length,
                         unit="m, m, m, degrees, degrees, degrees")
    if noise is not None and read.guard(checks.in_range, "sensors.pose_noise_std[3:6]", noise[3:], 0.0,
                                        MAX_ANGLE_DEG, unit="degrees") is None:
        noise = None
    if any(v is None for v in fields.values()) or noise is None or ("rate_hz" in table and rate is None):
        return None
    pose_noise = (*noise[:3].tolist(), *(math.radians(d) for d in noise[3:]))
    return read.guard(Sensors, rate_hz=rate, pose_noise_std=pose_noise, **fields)


def _actuators(read: _Reader, table: dict, n: int | None) -> Actuators | None:
    force = checks.MAX_FORCE_N
    fields: dict[str, Any] = {
        "time_constant_s": read.number(table, "time_constant_s", "actuators.time_constant_s", 0.0, 0.0,
                                       MAX_DURATION_S, unit="s"),
    }
    if "rate_limit" in table:  # absent: none (inf is no value of a file but an upper tension limit)
        fields["rate_limit"] = read.number(table, "rate_limit", "actuators.rate_limit", REQUIRED, 0.0,
                                           force, open_low=True, unit="N/s")
    for key in ("min", "max"):  # default: the robot's tension limits
        if key in table:
            fields[key] = _per_cable(read, table, key, f"actuators.{key}", n, REQUIRED, 0.0,
                                     force if key == "min" else math.inf, "N")
    fields["control"] = read.text(table, "control", "actuators.control", "tension", choices=CONTROLS)
    if "compensation" in table:
        fields["compensation"] = read.text(table, "compensation", "actuators.compensation", REQUIRED,
                                           choices=COMPENSATIONS)
    for key, unit in LENGTH_WINCH_UNITS.items():  # absent: the defaults of a length winch
        if key in table:  # one for every drum or one per cable
            fields[key] = _per_cable(read, table, key, f"actuators.{key}", n, REQUIRED, 0.0, force, unit)
            if fields[key] is not None and key != "drum_friction" and np.any(np.asarray(fields[key]) == 0):
                read.problem(f"actuators.{key}", "must be positive, got 0")
                fields[key] = None
    if any(v is None for v in fields.values()):
        return None
    return read.guard(Actuators, **fields)


def _events(read: _Reader, data: dict, n: int | None, params: np.ndarray | None) -> tuple[Event, ...] | None:
    """[[events]]; a payload released must leave the plant a rigid body."""
    events = data.get("events", [])
    if not (isinstance(events, list) and all(isinstance(e, dict) for e in events)):
        read.problem("events", f"expected an array of tables [[events]], got {strict.kind(events)} "
                               f"{checks.short(events)}")
        return None
    duration, length, force = MAX_DURATION_S, checks.MAX_LENGTH_M, checks.MAX_FORCE_N
    made: list[Event | None] = []
    for i, table in enumerate(events):
        path = f"events[{i}]"
        kind = read.text(table, "kind", f"{path}.kind", REQUIRED, choices=tuple(EVENT_KEYS))
        if kind is None:
            made.append(None)
            continue
        read.unknown(table, path, EVENT_KEYS[kind], EVENT_KEYS)
        time = read.number(table, "time", f"{path}.time", REQUIRED, 0.0, duration, unit="s")
        event: Event | None = None
        if kind.startswith("payload"):
            mass = read.number(table, "mass", f"{path}.mass", REQUIRED, 0.0, checks.MAX_MASS_KG,
                               open_low=True, unit="kg")
            inertia_table = read.table(table, "inertia", f"{path}.inertia", INERTIA_KEYS) or {}
            limit = checks.MAX_INERTIA_KG_M2
            inertia = [read.number(inertia_table, k, f"{path}.inertia.{k}", 0.0, -limit, limit, unit="kg·m²")
                       for k in INERTIA_KEYS]
            center = read.numbers(table, "center_of_mass", f"{path}.center_of_mass", 3, [0.0] * 3, -length,
                                  length, unit="m")
            if all(v is not None for v in (time, mass, center, *inertia)):
                event = _guarded(read, path, Payload, time=time, mass=mass, inertia=tuple(inertia),
                                 center_of_mass=tuple(center.tolist()),  # type: ignore[union-attr]
                                 released=kind == "payload-release")
        elif kind == "wrench":
            shape = read.text(table, "shape", f"{path}.shape", "step", choices=WRENCH_SHAPES)
            values = {
                "wrench": read.numbers(table, "wrench", f"{path}.wrench", 6, REQUIRED, -force, force,
                                       unit="N, N·m"),
                "duration": read.number(table, "duration", f"{path}.duration", REQUIRED, 0.0, duration,
                                        open_low=True, unit="s") if "duration" in table else math.inf,
                "frequency_hz": read.number(table, "frequency_hz", f"{path}.frequency_hz",
                                            REQUIRED if shape == "sine" else 0.0, 0.0, MAX_FREQUENCY_HZ,
                                            unit="Hz"),
                "phase_deg": read.number(table, "phase_deg", f"{path}.phase_deg", 0.0, -MAX_ANGLE_DEG,
                                         MAX_ANGLE_DEG, unit="degrees"),
            }
            if shape is not None and time is not None and all(v is not None for v in values.values()):
                event = _guarded(read, path, ExternalWrench, time=time, shape=shape,
                                 **values | {"wrench": tuple(values["wrench"].tolist())})  # type: ignore[union-attr]
        else:
            cable = table.get("cable", REQUIRED)
            if isinstance(cable, bool) or not isinstance(cable, int) or not 0 <= cable < (n or 2**31):
                cables = f"0 … {n - 1}" if n else "counted from 0"
                read.problem(f"{path}.cable", "missing cable index" if cable is REQUIRED else
                             f"expected the index of a cable ({cables}), got {checks.short(cable)}")
                cable = None
            delay = read.number(table, "detection_delay_s", f"{path}.detection_delay_s", 0.0, 0.0, duration,
                                unit="s")
            detected = table.get("detected", True)
            if not isinstance(detected, bool):
                read.problem(f"{path}.detected", f"expected true or false, got {checks.short(detected)}")
            elif all(v is not None for v in (time, cable, delay)):
                event = _guarded(read, path, CableBreak, time=time, cable=cable, detection_delay_s=delay,
                                 detected=detected)
        made.append(event)
    if any(e is None for e in made):
        return None
    events = tuple(e for e in made if e is not None)  # in the file's order; the plant sorts them
    if params is not None:  # the platform as the payloads come and go, in the model the plant runs
        ten = params.size == 10 or any(isinstance(e, Payload) and e.off_center for e in events)
        start = about_reference_point(params, np.zeros(3)) if ten and params.size == 7 else params
        problem = payload_problem(start, events)
        if problem is not None:
            read.problem(f"events[{problem[0]}]", problem[1])
            return None
    return events


def _guarded(read: _Reader, path: str, make: Any, **fields: Any) -> Any:
    """``make(**fields)``, a ValueError recorded under ``path``."""
    try:
        return make(**fields)
    except (ValueError, TypeError) as error:
        read.problem(path, str(error))
        return None


def _model_error(read: _Reader, table: dict, n: int | None, params: np.ndarray | None) -> ModelError | None:
    """Every field resolved: no anchor errors, the true mass and centre of mass unless the
    file says."""
    fields: dict[str, Any] = {}
    ok = True
    for key in ("platform_anchor_errors", "base_anchor_errors"):
        if key not in table:
            if n is not None:
                fields[key] = ((0.0, 0.0, 0.0),) * n
            continue
        rows, path = table[key], f"model_error.{key}"
        if not (isinstance(rows, list) and (n is None or len(rows) == n)):
            read.problem(path, f"expected a list of one [dx, dy, dz] per cable ({n} rows), got "
                               f"{strict.kind(rows)} {checks.short(rows)}")
            ok = False
            continue
        limit = checks.MAX_LENGTH_M
        read_rows = [read.numbers({key: row}, key, f"{path}[{j}]", 3, REQUIRED, -limit, limit, unit="m")
                     for j, row in enumerate(rows)]
        if any(r is None for r in read_rows):
            ok = False
            continue
        fields[key] = tuple(tuple(r.tolist()) for r in read_rows)  # type: ignore[union-attr]
    if "mass" in table or params is not None:
        fields["mass"] = read.number(table, "mass", "model_error.mass", None if params is None else params[0],
                                     0.0, checks.MAX_MASS_KG, open_low=True, unit="kg")
        ok &= fields["mass"] is not None
    if "center_of_mass" in table or params is not None:
        true_center = None if params is None else about_center_of_mass(params)[1].tolist()
        center = read.numbers(table, "center_of_mass", "model_error.center_of_mass", 3, true_center,
                              -checks.MAX_LENGTH_M, checks.MAX_LENGTH_M, unit="m")
        fields["center_of_mass"] = None if center is None else tuple(center.tolist())
        ok &= center is not None
    return read.guard(ModelError, **fields) if ok else None


def _trajectory(read: _Reader, table: dict, folder: Path) -> Trajectory | None:

    kind = read.text(table, "kind", "trajectory.kind", "paper", choices=tuple(KINDS))
    if kind is None:
        return None
    read.unknown(table, "trajectory", TRAJECTORY_KEYS[kind], TRAJECTORY_KEYS)
    if kind == "file":  # poses at times in the data-file layout, relative to the robot file
        name = read.text(table, "file", "trajectory.file", REQUIRED)
        if not name:
            if name == "":
                read.problem("trajectory.file", "expected the path of a trajectory file (t, x … theta3)")
            return None
        try:
            return read_trajectory(folder / name)
        except ValueError as error:
            read.problem("trajectory.file", str(error))
            return None
    length, duration = checks.MAX_LENGTH_M, MAX_DURATION_S

    def number(key: str, default: Any, low: float, high: float, unit: str, open_low: bool = False):
        return read.number(table, key, f"trajectory.{key}", default, low, high, open_low=open_low,
                           unit=unit)

    def position(key: str, default: Any):
        return read.numbers(table, key, f"trajectory.{key}", 3, default, -length, length, unit="m")

    fields: dict[str, Any]
    if kind == "paper":
        paper = PaperTrajectory()
        fields = {
            "duration": number("duration", paper.duration, MIN_DURATION_S, duration, "s"),
            "center": position("center", list(paper.center)),
            "radius": number("radius", paper.radius, 0.0, length, "m"),
            "amplitude_deg": read.number(table, "amplitude_deg", "trajectory.amplitude_deg",
                                         paper.amplitude_deg, 0.0, 90.0, open_high=True, unit="degrees"),
            "frequencies_hz": read.numbers(table, "frequencies_hz", "trajectory.frequencies_hz", 3,
                                           list(paper.frequencies_hz), 0.0, MAX_FREQUENCY_HZ, unit="Hz"),
            "fade_in": number("fade_in", paper.fade_in, MIN_DURATION_S, duration, "s"),
        }
    elif kind == "min-jerk":
        fields = {
            "start": read.pose(table, "start", "trajectory.start", REQUIRED),
            "goal": read.pose(table, "goal", "trajectory.goal", REQUIRED),
            "duration": number("duration", REQUIRED, MIN_DURATION_S, duration, "s"),
        }
    else:
        orientation = read.numbers(table, "orientation", "trajectory.orientation", 3, [0.0] * 3,
                                   -math.inf, math.inf)
        fields = {
            "center": position("center", REQUIRED),
            "radius": number("radius", REQUIRED, 0.0, length, "m"),
            "period": number("period", REQUIRED, MIN_DURATION_S, duration, "s"),
            "duration": number("duration", REQUIRED, MIN_DURATION_S, duration, "s"),
            "orientation": None if orientation is None
            else read.angles(orientation, "trajectory.orientation", first=0),
        }
    if any(v is None for v in fields.values()):
        return None
    return KINDS[kind](**{k: tuple(v) if isinstance(v, np.ndarray) else v for k, v in fields.items()})


def robot_names(motion: str | None = None) -> list[str]:
    """Names of the robots shipped with cablesim; with ``motion``, those of that motion
    pattern only (e.g. "3R3T", the ones the closed loop runs)."""
    folder = resources.files("cablesim") / "robots"
    names = sorted(p.name.removesuffix(".toml") for p in folder.iterdir() if p.name.endswith(".toml"))
    if motion is None:
        return names
    return [name for name in names if tomllib.loads(builtin_text(name)).get("motion", "3R3T") == motion]


def builtin_text(name: str) -> str:
    """The TOML text of a built-in robot."""
    return (resources.files("cablesim") / "robots" / f"{name}.toml").read_text(encoding="utf-8")


def _locate(robot: str | Path | None) -> tuple[str, str, str]:
    """(source label, TOML text, default name) of a robot name or file."""
    if robot is None:
        robot = "default"
    if isinstance(robot, str) and robot in robot_names():
        return f"built-in robot {robot!r}", builtin_text(robot), robot
    if not isinstance(robot, str | Path):
        raise TypeError(f"robot must be a built-in robot's name or a file's path, got {checks.short(robot)}")
    path = Path(robot)
    source = str(path)
    if not path.exists() and not path.is_symlink():
        raise RobotFileError(source, [f"no such file, and not a built-in robot ({', '.join(robot_names())})"])
    try:
        raw = inputs.read_bytes(path, "robot file", MAX_FILE_BYTES)
    except inputs.InputRefused as error:
        raise RobotFileError(source, [error.reason]) from None
    if b"\0" in raw:
        offset = raw.index(b"\0")
        raise RobotFileError(source, [f"is a binary file (a NUL byte at offset {offset}), not a robot "
                                      "file: robot files are TOML text"])
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as error:
        raise RobotFileError(source, [f"is not UTF-8 text (byte 0x{raw[error.start]:02x} at offset "
                                      f"{error.start}): robot files are TOML, which is UTF-8"]) from error
    return source, text, path.stem


def loads(text: str, source: str = "<robot text>", name: str = "custom",
          folder: str | Path | None = None) -> RobotConfig:
    """Read and validate a robot from TOML text; ``source`` labels its problems and
    ``name`` is the robot's name unless the text gives one. A trajectory file's relative
    name resolves in ``folder``, by default the folder of ``source`` if that is a file and
    the working directory otherwise."""
    if not isinstance(text, str):
        raise TypeError(f"text must be a string of TOML, got {checks.short(text)}")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise RobotFileError(source, [f"not valid TOML: {error}"]) from error
    return from_data(data, source, name, folder)


def load(robot: str | Path | None = None) -> RobotConfig:
    """Read and validate a robot: a built-in name, a TOML file path, or None for the default."""
    source, text, name = _locate(robot)
    return loads(text, source, name)


def load_robot(robot: str | Path | None = None) -> CableRobot:
    """The robot of a built-in name or a TOML file; None gives the default robot."""
    return load(robot).robot


# ---------------------------------------------------------------------------- writing
def dump(cfg: RobotConfig, notes: Sequence[str] = ()) -> str:
    """The robot as a TOML robot file with every field resolved (defaults written out,
    angles in degrees), ``notes`` its first comment lines; ``loads(dump(cfg)) == cfg``."""
    if not isinstance(cfg, RobotConfig):
        raise TypeError(f"cfg must be a RobotConfig (what load gives), got {checks.short(cfg)}")
    robot = cfg.robot
    header = [*notes, "A robot file written by cablesim: every field resolved, angles in degrees.",
              "cablesim/robots/default.toml documents the fields."]
    if cfg.gains is None:  # a motion pattern's robot: no closed loop
        return toml_text({
            "name": robot.name, "description": cfg.description, "source": cfg.provenance,
            "motion": robot.pattern.name, "gravity": robot.gravity,
            "platform": _pattern_platform_table(robot),
            "tensions": {"min": _limit(robot.tension_min), "max": _limit(robot.tension_max),
                         "method": robot.tension_method}
            | _given({"floor": _limit(robot.tension_floor) if robot.tension_floor.any() else None}),
            "trajectory": _pattern_trajectory_table(cfg.trajectory, robot.pattern),
            "wrench_box": {"min": _plain(cfg.wrench_min), "max": _plain(cfg.wrench_max)},
            "workspace": {} if cfg.workspace_grid is None else {
                "grid_min": [lo for lo, _ in cfg.workspace_grid],
                "grid_max": [hi for _, hi in cfg.workspace_grid]},
            "cables": [{key: row[key] for key in ANCHOR_KEYS} for row in robot.cable_table()],
        }, header)
    return toml_text({
        "name": robot.name,
        "description": cfg.description,
        "source": cfg.provenance,
        "motion": robot.pattern.name,
        "gravity": robot.gravity,
        "platform": _platform_table(robot.params) | ({} if cfg.platform_shape is None else
                                                     {SHAPE_KEY: cfg.platform_shape.vertices.tolist()}),
        "estimate": _platform_table(cfg.estimate),
        "tensions": {"min": _limit(robot.tension_min), "max": _limit(robot.tension_max),
                     "method": robot.tension_method}
        | _given({"floor": _limit(robot.tension_floor) if robot.tension_floor.any() else None}),
        "control": {f.name: _plain(getattr(cfg.gains, f.name)) for f in dataclasses.fields(cfg.gains)
                    if f.name not in (ADAPTATION_KEY, OBSERVER_KEY, PID_KEY, MPC_KEY)}
        | _given({CONTROL_RATE_KEY: cfg.loop.control_rate_hz})
        | ({} if cfg.gains.adaptation.is_default
           else {ADAPTATION_KEY: dataclasses.asdict(cfg.gains.adaptation)})
        | ({OBSERVER_KEY: dataclasses.asdict(cfg.gains.observer)} if cfg.gains.observer.on else {})
        | ({} if cfg.gains.pid.is_default else {PID_KEY: {
            key: list(value) if isinstance(value, tuple) else value
            for key, value in dataclasses.asdict(cfg.gains.pid).items()}})
        | ({} if cfg.gains.mpc.is_default else {MPC_KEY: {
            key: list(value) if isinstance(value, tuple) else value
            for key, value in dataclasses.asdict(cfg.gains.mpc).items()}}),
        "trajectory": _trajectory_table(cfg.trajectory),
        "wrench_box": {"min": _plain(cfg.wrench_min), "max": _plain(cfg.wrench_max)},
        "workspace": {} if cfg.workspace_grid is None else {"grid_min": [lo for lo, _ in cfg.workspace_grid],
                                                            "grid_max": [hi for _, hi in cfg.workspace_grid]},
        **_loop_tables(cfg.loop),
        "all_cables": {DIAMETER_KEY: cfg.cable_diameter},  # each cable's model is written with it
        "cables": robot.cable_table(),
    }, header)


def _given(table: dict) -> dict:
    """The entries that are not None (TOML has no null: a field left at its default)."""
    return {k: v for k, v in table.items() if v is not None}


def _loop_tables(loop: LoopSettings) -> dict:
    """[sensors], [actuators], [model_error] and [[events]] as a robot file writes them."""
    sensors, actuators, error = loop.sensors, loop.actuators, loop.model_error
    noise = [*sensors.pose_noise_std[:3], *(readable_degrees(r) for r in sensors.pose_noise_std[3:])]
    tables: dict[str, Any] = {
        "sensors": _given({
            "kind": sensors.kind, "rate_hz": sensors.rate_hz, "latency_s": sensors.latency_s,
            "pose_noise_std": noise, "encoder_resolution": sensors.encoder_resolution,
            "encoder_noise_std": sensors.encoder_noise_std, "encoder_offset": _plain(sensors.encoder_offset),
            "estimator": sensors.estimator, "estimator_bandwidth_hz": sensors.estimator_bandwidth_hz}),
        "actuators": _given({"time_constant_s": actuators.time_constant_s,
                             "rate_limit": None if math.isinf(actuators.rate_limit) else actuators.rate_limit,
                             "min": None if actuators.min is None else _plain(actuators.min),
                             "max": None if actuators.max is None else _plain(actuators.max),
                             **({} if actuators.control == "tension" else {
                                 "control": actuators.control, "compensation": actuators.compensation,
                                 **{key: _plain(getattr(actuators, key))
                                    for key in LENGTH_WINCH_DEFAULTS}})}),
    }
    errors = _given({"platform_anchor_errors": error.platform_anchor_errors,
                     "base_anchor_errors": error.base_anchor_errors, "mass": error.mass,
                     "center_of_mass": error.center_of_mass})
    tables["model_error"] = {k: v if not isinstance(v, tuple) else [_plain(row) for row in v]
                             if isinstance(v[0], tuple) else _plain(v) for k, v in errors.items()}
    events = []
    for event in loop.events:
        if isinstance(event, Payload):
            events.append({"kind": "payload-release" if event.released else "payload-attach",
                           "time": event.time, "mass": event.mass,
                           "inertia": dict(zip(INERTIA_KEYS, _plain(event.inertia), strict=True)),
                           "center_of_mass": _plain(event.center_of_mass)})
        elif isinstance(event, ExternalWrench):
            events.append({"kind": "wrench", "time": event.time, "wrench": _plain(event.wrench)}
                          | _given({"duration": None if math.isinf(event.duration) else event.duration})
                          | {"shape": event.shape, "frequency_hz": event.frequency_hz,
                             "phase_deg": event.phase_deg})
        else:
            events.append({"kind": "cable-break", "time": event.time, "cable": int(event.cable),
                           "detection_delay_s": event.detection_delay_s, "detected": event.detected})
    tables["events"] = events  # [[events]], or events = [] when there are none
    limits = loop.limits
    tables["simulation"] = {"keep_going": limits.keep_going, "check_frame": limits.check_frame} | (
        {} if limits.frame is None else {"frame_min": [lo for lo, _ in limits.frame],
                                          "frame_max": [hi for _, hi in limits.frame]}) | {
        "cable_length_min": _plain(limits.cable_length_min),
        "cable_length_max": _plain(limits.cable_length_max),
        "max_orientation_error_deg": readable_degrees(limits.max_orientation_error)}
    return tables


def _plain(value: Any) -> Any:
    return [float(v) for v in value] if isinstance(value, np.ndarray | tuple | list) else float(value)


def _platform_table(rho: np.ndarray) -> dict:
    """Mass and inertia about the centre of mass, and the centre of mass off the reference
    point in the 10-parameter model (which reads back to its ρ to rounding, through the
    parallel-axis theorem both ways)."""
    central, center = about_center_of_mass(rho)
    table = {"mass": float(central[0]), "inertia": dict(zip(INERTIA_KEYS, _plain(central[1:]), strict=True))}
    if model_of(rho).first_moment_index is not None:
        table["center_of_mass"] = _plain(center)
    return table


def _limit(values: np.ndarray) -> float | list[float]:
    """One number when every cable has the same limit, as a person writes it."""
    return float(values[0]) if np.all(values == values[0]) else _plain(values)


def _pattern_trajectory_table(trajectory: Trajectory, shape: Pattern) -> dict:
    """A pattern robot's min-jerk move, its angles in degrees."""
    table = trajectory.describe()
    for key in ("start", "goal"):
        table[key] = [readable_degrees(v) if i in shape.angle_indices else v
                      for i, v in enumerate(table[key])]
    return table


def _trajectory_table(trajectory: Trajectory) -> dict:
    table = trajectory.describe()
    for key, first in ANGLE_FIELDS.get(table["kind"], {}).items():
        table[key][first:first + 3] = [readable_degrees(r) for r in table[key][first:first + 3]]
    return table


