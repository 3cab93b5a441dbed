"""What the loop can model beyond the ideal robot of the paper: sensors, actuators, events
and a controller's robot that differs from the plant. docs/loop.md describes each model,
the estimator, and when the controller learns what; the robot files' sections of the same
names ([sensors], [actuators], [[events]], [model_error]) hold the same fields
(``cablesim/robots/default.toml`` documents them).

Every class checks its fields when made and names the field in its error. Angles are in
radians here (degrees in robot files). What depends on the run's step (rates, latencies and
time constants that must fit dt) is checked by :func:`cablesim.sim.simulator.simulate`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from cablesim import checks
from cablesim.control.gains import Drums
from cablesim.model.geometry import robot_size
from cablesim.model.parameters import about_center_of_mass, about_reference_point, inertia_matrix
from cablesim.model.robot import CableRobot

SENSOR_KINDS = ("ideal", "pose", "encoders")
ESTIMATORS = ("observer", "plant")
WRENCH_SHAPES = ("step", "sine")
DEFAULT_BANDWIDTH_HZ = 20.0
CONTROLS = ("tension", "length")
COMPENSATIONS = ("elastic", "sag", "none")
# A winch that winds length, when [actuators] gives none of its fields: a 5 cm drum whose
# motor and drum weigh 4 kg along the cable (J/r²), a 20 Hz position loop, 2 kN at the drum.
LENGTH_WINCH_DEFAULTS = {"drum_radius": 0.05, "drum_inertia": 0.01, "drum_friction": 0.01,
                         "position_bandwidth_hz": 20.0, "torque_max": 100.0}
LENGTH_WINCH_UNITS = {"drum_radius": "m", "drum_inertia": "kg·m²", "drum_friction": "N·m·s/rad",
                      "position_bandwidth_hz": "Hz", "torque_max": "N·m"}


def _number(name: str, value: float, low: float = 0.0, *, open_low: bool = False,
            allow_infinite: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise TypeError(f"{name} must be a number, got {value!r}")
    number = float(value)
    if math.isnan(number) or (not allow_infinite and math.isinf(number)):
        raise ValueError(f"{name} must be a finite number, got {number}")
    if number < low or (open_low and number == low):
        raise ValueError(f"{name} must be {'>' if open_low else '≥'} {low:g}, got {number:g}")
    return number


def _vector(name: str, value: ArrayLike, size: int, *, nonnegative: bool = False) -> tuple[float, ...]:
    array = checks.finite_array(name, value)
    if array.shape != (size,):
        raise ValueError(f"{name} must be {size} numbers, got shape {array.shape}")
    if nonnegative and np.any(array < 0):
        raise ValueError(f"{name} must be ≥ 0, got {array.tolist()}")
    return tuple(float(v) for v in array)


@dataclass(frozen=True)
class Sensors:
    """What the controller measures.

    ``kind``: "ideal" (the true q, q̇ and q̈, the paper's loop), "pose" (a camera-like pose
    measurement with Gaussian noise ``pose_noise_std`` per coordinate, m and rad) or
    "encoders" (cable lengths with ``encoder_resolution`` m per count, Gaussian
    ``encoder_noise_std`` m and a zero error ``encoder_offset`` m per cable, turned into a
    pose by forward kinematics on the controller's robot; on winches that wind length the
    drums' encoders, which read the wound lengths L0 with that resolution, noise and
    offset, each turned into a cable length by the controller's elastic model with the
    tension u it last commanded, l̂ = L0 (EA_c + u)/EA_c, or L0 itself without
    compensation). Pose and encoders sample every
    1/``rate_hz`` s (None: at the controller's rate, or every step for a controller
    evaluated at every RK stage), each sample reaching the controller ``latency_s`` later.
    ``estimator``: "observer" estimates q, q̇ and q̈ from the sampled poses (a third-order
    kinematic observer with a triple pole at −2π ``estimator_bandwidth_hz``), "plant"
    takes the true q̇ and q̈ of the sample's instant with the measured pose (an idealised
    rate sensor, to study the pose noise alone).
    """

    kind: str = "ideal"
    rate_hz: float | None = None
    latency_s: float = 0.0
    pose_noise_std: tuple[float, ...] = (0.0,) * 6
    encoder_resolution: float = 0.0
    encoder_noise_std: float = 0.0
    encoder_offset: float | tuple[float, ...] = 0.0
    estimator: str = "observer"
    estimator_bandwidth_hz: float = DEFAULT_BANDWIDTH_HZ

    def __post_init__(self) -> None:
        if self.kind not in SENSOR_KINDS:
            raise ValueError(f"sensors.kind must be one of {', '.join(SENSOR_KINDS)}, got {self.kind!r}")
        if self.estimator not in ESTIMATORS:
            raise ValueError(f"sensors.estimator must be one of {', '.join(ESTIMATORS)}, "
                             f"got {self.estimator!r}")
        if self.rate_hz is not None:
            _number("sensors.rate_hz", self.rate_hz, open_low=True)
        _number("sensors.latency_s", self.latency_s)
        object.__setattr__(self, "pose_noise_std",
                           _vector("sensors.pose_noise_std", self.pose_noise_std, 6, nonnegative=True))
        _number("sensors.encoder_resolution", self.encoder_resolution)
        _number("sensors.encoder_noise_std", self.encoder_noise_std)
        if np.ndim(self.encoder_offset) == 0:
            _number("sensors.encoder_offset", self.encoder_offset, -math.inf)  # type: ignore[arg-type]
        else:
            offsets = checks.finite_array("sensors.encoder_offset", self.encoder_offset)
            if offsets.ndim != 1:
                raise ValueError(f"sensors.encoder_offset must be one number or one per cable, got shape "
                                 f"{offsets.shape}")
            object.__setattr__(self, "encoder_offset", tuple(float(v) for v in offsets))
        _number("sensors.estimator_bandwidth_hz", self.estimator_bandwidth_hz, open_low=True)
        if self.kind == "ideal" and (self.latency_s or any(self.pose_noise_std) or self.encoder_resolution
                                     or self.encoder_noise_std or np.any(self.encoder_offset)):
            raise ValueError('sensors.kind "ideal" measures the true state: give kind "pose" or "encoders" '
                             "for noise, latency, resolution or offsets")

    def offsets(self, n: int) -> np.ndarray:
        """The encoders' zero errors, one per cable."""
        if np.ndim(self.encoder_offset) == 0:
            return np.full(n, float(self.encoder_offset))  # type: ignore[arg-type]
        offsets = np.array(self.encoder_offset, dtype=float)
        if offsets.shape != (n,):
            raise ValueError(f"sensors.encoder_offset has {offsets.size} entries for a robot of {n} cables")
        return offsets


@dataclass(frozen=True)
class Actuators:
    """The winches. ``control`` "tension" (the default): each is a tension source tracking
    its commanded tension through a first-order lag of ``time_constant_s`` (0: none) with
    |u̇| ≤ ``rate_limit`` N/s (inf: none; needs a lag). "length": each is a drum that winds
    the cable's unstretched length L0 (docs/cables.md), of radius ``drum_radius`` m,
    inertia ``drum_inertia`` kg·m² (motor and drum, at the drum) and viscous friction
    ``drum_friction`` N·m·s/rad, with a critically damped position loop of
    ``position_bandwidth_hz`` on the reflected mass J/r², the law's tension as feed-forward
    and the motor's torque within ±``torque_max`` N·m; the law's tensions become commanded
    lengths at the measured pose, L0 = l EA/(EA + t) with the controller's EA
    (``compensation`` "elastic", the default), the length of the controller's catenary with
    tension t at the platform end ("sag": its EA and weight; its motor's feed-forward is then
    the catenary's base tension) or the rigid length l ("none"). Either way
    the law's tensions are saturated into [``min``, ``max``] N (scalars or one per cable;
    None: the robot's tension limits). The drum's fields are each one number for every drum
    or one per cable (:meth:`drum`); they belong to length control: given with "tension"
    they are refused by name; absent with "length" they take :data:`LENGTH_WINCH_DEFAULTS`."""

    time_constant_s: float = 0.0
    rate_limit: float = math.inf
    min: float | tuple[float, ...] | None = None
    max: float | tuple[float, ...] | None = None
    control: str = "tension"
    compensation: str | None = None
    drum_radius: float | tuple[float, ...] | None = None
    drum_inertia: float | tuple[float, ...] | None = None
    drum_friction: float | tuple[float, ...] | None = None
    position_bandwidth_hz: float | tuple[float, ...] | None = None
    torque_max: float | tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        if self.control not in CONTROLS:
            raise ValueError(f"actuators.control must be one of {', '.join(CONTROLS)}, got {self.control!r}")
        length = self.control == "length"
        for key in ("compensation", *LENGTH_WINCH_DEFAULTS):
            if not length and getattr(self, key) is not None:
                raise ValueError(f'actuators.{key} belongs to control = "length" (a winch that winds '
                                 "length); a tension source has none")
        if length:
            if self.compensation is None:
                object.__setattr__(self, "compensation", "elastic")
            if self.compensation not in COMPENSATIONS:
                raise ValueError(f"actuators.compensation must be one of {', '.join(COMPENSATIONS)}, "
                                 f"got {self.compensation!r}")
            for key, default in LENGTH_WINCH_DEFAULTS.items():
                value = default if getattr(self, key) is None else getattr(self, key)
                if np.ndim(value) == 0:
                    checked: float | tuple[float, ...] = _number(f"actuators.{key}", value,
                                                                 open_low=key != "drum_friction")
                elif np.ndim(value) == 1 and np.size(value) > 0:
                    checked = tuple(_number(f"actuators.{key}[{i}]", v, open_low=key != "drum_friction")
                                    for i, v in enumerate(value))  # type: ignore[arg-type]
                else:
                    raise ValueError(f"actuators.{key} must be one number or one per cable, got "
                                     f"{checks.short(value)}")
                object.__setattr__(self, key, checked)
            if self.time_constant_s or math.isfinite(self.rate_limit):
                raise ValueError('actuators.time_constant_s and rate_limit belong to control = "tension": a '
                                 "drum that winds length has its inertia and position loop instead")
        _number("actuators.time_constant_s", self.time_constant_s)
        _number("actuators.rate_limit", self.rate_limit, open_low=True, allow_infinite=True)
        if math.isfinite(self.rate_limit) and self.time_constant_s == 0:
            raise ValueError("actuators.rate_limit needs actuators.time_constant_s > 0: a rate limit acts on "
                             "the winch's lag")
        for key in ("min", "max"):
            value = getattr(self, key)
            if value is None:
                continue
            try:
                array = np.asarray(value, dtype=float)
            except (TypeError, ValueError):
                raise ValueError(f"actuators.{key} must be numbers, got {value!r}") from None
            if np.any(np.isnan(array)) or (key == "min" and not np.all(np.isfinite(array))):
                raise ValueError(f"actuators.{key} must be {'finite ' if key == 'min' else ''}numbers, "
                                 f"got {array.tolist()}")
            if array.ndim > 1:
                raise ValueError(f"actuators.{key} must be one number or one per cable, "
                                 f"got shape {array.shape}")
            if np.any(array < 0):
                raise ValueError(f"actuators.{key} must be ≥ 0 (a cable cannot push), got {array.tolist()}")
            object.__setattr__(self, key, float(array) if array.ndim == 0 else tuple(array.tolist()))

    def limits(self, robot: CableRobot) -> tuple[np.ndarray, np.ndarray]:
        """The saturation (lower, upper), one value per cable."""
        n = robot.n_cables
        bounds = []
        for key, default in (("min", robot.tension_min), ("max", robot.tension_max)):
            value = getattr(self, key)
            if value is None:
                bounds.append(default.copy())
                continue
            if np.ndim(value) == 1 and np.size(value) != n:
                raise ValueError(f"actuators.{key} has {np.size(value)} entries for a robot of {n} cables")
            bounds.append(np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy())
        lower, upper = bounds
        if np.any(lower > upper):
            i = int(np.argmax(lower > upper))
            raise ValueError(f"actuators.min[{i}] = {lower[i]:g} exceeds actuators.max[{i}] = {upper[i]:g}")
        return lower, upper

    def drum(self, key: str, n: int) -> np.ndarray:
        """A drum field (a key of :data:`LENGTH_WINCH_DEFAULTS`) for each of n cables;
        ValueError for a tension source or a list of another length."""
        if self.control != "length":
            raise ValueError('a tension source has no drum: actuators.control is not "length"')
        value = np.asarray(getattr(self, key), dtype=float)
        if value.ndim == 1 and value.size != n:
            raise ValueError(f"actuators.{key} has {value.size} entries for a robot of {n} cables")
        return np.broadcast_to(value, (n,)).copy()

    def reflected_masses(self, n: int) -> np.ndarray:
        """J/r² (kg) of each of n drums: a drum that winds length as a mass along its cable."""
        return self.drum("drum_inertia", n) / self.drum("drum_radius", n) ** 2

    def drums(self, n: int) -> Drums:
        """The n drums as the PID's gain design sees them (cablesim.control.gains.design_pid_gains)."""
        return Drums(*(tuple(self.drum(key, n)) for key in ("drum_radius", "drum_inertia", "drum_friction",
                                                             "position_bandwidth_hz")))

    def check_cables(self, robot: CableRobot) -> None:
        """ValueError naming a list of drums of another length than the robot's cables, or
        the first cable whose model a winch that winds length cannot drive: it stretches an
        elastic or catenary cable (rigid ones would need an infinitely stiff loop)."""
        if self.control != "length":
            return
        for key in LENGTH_WINCH_DEFAULTS:  # a list of drums, one per cable
            self.drum(key, robot.n_cables)
        for i, model in enumerate(robot.cable_models):
            if model.rigid:
                raise ValueError(f'actuators.control = "length" winds elastic or catenary cables, but cable '
                                 f'{i} is rigid: give it model = "elastic" with its axial_stiffness '
                                 "([all_cables] or [[cables]], docs/cables.md), or control = \"tension\"")


# -------------------------------------------------------------------------- events
@dataclass(frozen=True)
class Payload:
    """A payload attached to the platform at ``time`` s (``released``: dropped from it):
    ``mass`` kg, ``inertia`` [xx, yy, zz, xy, xz, yz] kg·m² about its own centre of mass,
    which sits at ``center_of_mass`` (body frame, m) from the platform's reference point
    (its centre of mass for a 7-parameter platform). Its ρ is added to (or taken from) the
    plant's; off the reference point that needs the 10-parameter model (parallel-axis
    theorem), which the plant then runs. The controller is not told."""

    time: float
    mass: float
    inertia: tuple[float, ...] = (0.0,) * 6
    center_of_mass: tuple[float, ...] = (0.0, 0.0, 0.0)
    released: bool = False

    def __post_init__(self) -> None:
        _number("payload.time", self.time)
        _number("payload.mass", self.mass, open_low=True)
        object.__setattr__(self, "inertia", _vector("payload.inertia", self.inertia, 6))
        offset = _vector("payload.center_of_mass", self.center_of_mass, 3)
        object.__setattr__(self, "center_of_mass", tuple(v + 0.0 for v in offset))  # no −0.0

    @property
    def off_center(self) -> bool:
        """Whether it sits off the reference point (it needs the 10-parameter model)."""
        return any(self.center_of_mass)

    def delta(self, size: int = 7) -> np.ndarray:
        """Δρ the event adds to a platform of the 7- or 10-parameter model."""
        own = np.array([self.mass, *self.inertia])  # about its centre of mass
        if size == 7 and self.off_center:
            raise ValueError("a payload off the reference point changes a 10-parameter platform only")
        change = about_reference_point(own, self.center_of_mass) if size == 10 else own
        return -change if self.released else change


@dataclass(frozen=True)
class ExternalWrench:
    """An external wrench from ``time`` s for ``duration`` s (inf: to the end): a world-frame
    force at the centre of mass and a world-frame moment, ``wrench`` = [fx, fy, fz, mx, my,
    mz] (N, N·m), held ("step") or times sin(2π ``frequency_hz`` (t − time) + phase)
    ("sine"). The controller is not told."""

    time: float
    wrench: tuple[float, ...]
    duration: float = math.inf
    shape: str = "step"
    frequency_hz: float = 0.0
    phase_deg: float = 0.0

    def __post_init__(self) -> None:
        _number("wrench.time", self.time)
        object.__setattr__(self, "wrench", _vector("wrench.wrench", self.wrench, 6))
        _number("wrench.duration", self.duration, open_low=True, allow_infinite=True)
        if self.shape not in WRENCH_SHAPES:
            raise ValueError(f"wrench.shape must be one of {', '.join(WRENCH_SHAPES)}, got {self.shape!r}")
        _number("wrench.frequency_hz", self.frequency_hz, open_low=self.shape == "sine")
        if self.shape == "step" and self.frequency_hz:
            raise ValueError('wrench.frequency_hz belongs to shape "sine"; a step has none')
        _number("wrench.phase_deg", self.phase_deg, -math.inf)


@dataclass(frozen=True)
class CableBreak:
    """Cable ``cable`` (from 0) breaks at ``time`` s: the plant gets no tension from it from
    then on. The controller learns of it ``detection_delay_s`` later (``detected`` False:
    never) and then distributes over the other cables; a 6-cable robot has none to spare."""

    time: float
    cable: int
    detection_delay_s: float = 0.0
    detected: bool = True

    def __post_init__(self) -> None:
        _number("cable-break.time", self.time)
        if isinstance(self.cable, bool) or not isinstance(self.cable, int | np.integer) or self.cable < 0:
            raise ValueError(f"cable-break.cable must be a cable's index (from 0), got {self.cable!r}")
        _number("cable-break.detection_delay_s", self.detection_delay_s)


Event = Payload | ExternalWrench | CableBreak


@dataclass(frozen=True)
class RunLimits:
    """Where a run must stay, checked at every sample (docs/loop.md): the platform's
    reference point inside ``frame`` (((x0, x1), (y0, y1), (z0, z1)) m; None: the robot's
    frame, the box of its base anchors down to the floor, :func:`cablesim.model.geometry.default_bounds`;
    ``check_frame`` False: anywhere), each cable's length within [``cable_length_min``,
    ``cable_length_max``] m (one number or one per cable; default 0 and inf), and the
    orientation error |Θ − Θ_d| below ``max_orientation_error`` rad. The first sample
    outside stops the run, its results up to there with the cause; ``keep_going`` runs on
    to the end and reports the first."""

    keep_going: bool = False
    check_frame: bool = True
    frame: tuple[tuple[float, float], ...] | None = None
    cable_length_min: float | tuple[float, ...] = 0.0
    cable_length_max: float | tuple[float, ...] = math.inf
    max_orientation_error: float = math.radians(checks.DIVERGED_ORIENTATION_ERROR_DEG)

    def __post_init__(self) -> None:
        for key in ("keep_going", "check_frame"):
            if not isinstance(getattr(self, key), bool):
                raise TypeError(f"simulation.{key} must be true or false, got {getattr(self, key)!r}")
        if self.frame is not None:
            box = checks.finite_array("simulation.frame", self.frame)
            if box.shape != (3, 2) or np.any(box[:, 0] >= box[:, 1]):
                raise ValueError(f"simulation.frame must be [[x0, x1], [y0, y1], [z0, z1]] with each low "
                                 f"below its high, got {box.tolist()}")
            object.__setattr__(self, "frame", tuple(tuple(float(v) for v in row) for row in box))
        for key, infinite in (("cable_length_min", False), ("cable_length_max", True)):
            value = getattr(self, key)
            if np.ndim(value) == 0:
                object.__setattr__(self, key, _number(f"simulation.{key}", value, allow_infinite=infinite))
            else:
                array = np.asarray(value, dtype=float)
                if array.ndim != 1 or np.any(np.isnan(array)) or np.any(array < 0) or (
                        not infinite and not np.all(np.isfinite(array))):
                    raise ValueError(f"simulation.{key} must be one length ≥ 0 (m) or one per cable, got "
                                     f"{array.tolist()}")
                object.__setattr__(self, key, tuple(array.tolist()))
        _number("simulation.max_orientation_error", self.max_orientation_error, open_low=True,
                allow_infinite=True)

    def lengths(self, n: int) -> tuple[np.ndarray, np.ndarray] | None:
        """The cables' (min, max) lengths, one per cable; None when they are not checked."""
        ranges = []
        for key in ("cable_length_min", "cable_length_max"):
            value = np.asarray(getattr(self, key), dtype=float)
            if value.ndim == 1 and value.size != n:
                raise ValueError(f"simulation.{key} has {value.size} entries for a robot of {n} cables")
            ranges.append(np.broadcast_to(value, (n,)).copy())
        low, high = ranges
        if np.any(low > high):
            i = int(np.argmax(low > high))
            raise ValueError(f"simulation.cable_length_min[{i}] = {low[i]:g} m exceeds "
                             f"simulation.cable_length_max[{i}] = {high[i]:g} m")
        if np.all(low <= 0) and np.all(np.isinf(high)):
            return None
        return low, high

    def box(self, robot: CableRobot) -> tuple[tuple[float, float], ...] | None:
        """The frame the platform must stay in, None when not checked."""
        if not self.check_frame:
            return None
        if self.frame is not None:
            return self.frame
        from cablesim.model.geometry import default_bounds

        return default_bounds(robot)


@dataclass(frozen=True)
class ModelError:
    """How the controller's robot differs from the plant's: anchors off by
    ``platform_anchor_errors`` and ``base_anchor_errors`` ((n, 3) m, added to the true ones),
    a platform ``mass`` kg and a ``center_of_mass`` (m, body frame, from the reference point
    the anchors are measured from) in its parameters (None: the true ones; the inertia about
    the centre of mass stays the true one). A model whose centre of mass is at the reference
    point has the 7 parameters of one posed there, otherwise the 10 about the point."""

    platform_anchor_errors: tuple[tuple[float, ...], ...] | None = None
    base_anchor_errors: tuple[tuple[float, ...], ...] | None = None
    mass: float | None = None
    center_of_mass: tuple[float, float, float] | None = None

    def __post_init__(self) -> None:
        for key in ("platform_anchor_errors", "base_anchor_errors"):
            value = getattr(self, key)
            if value is not None:
                array = checks.anchors(f"model_error.{key}", value)
                object.__setattr__(self, key, tuple(tuple(float(v) for v in row) for row in array))
        if self.mass is not None:
            _number("model_error.mass", self.mass, open_low=True)
        if self.center_of_mass is not None:
            center = checks.vector("model_error.center_of_mass", self.center_of_mass, 3, "a point [x, y, z]")
            checks.in_range("model_error.center_of_mass", center, -checks.MAX_LENGTH_M, checks.MAX_LENGTH_M,
                            unit="m")
            object.__setattr__(self, "center_of_mass", tuple(float(v) for v in center))

    def apply(self, robot: CableRobot) -> CableRobot:
        """The controller's robot: ``robot`` with these errors."""
        a, b = robot.platform_anchors.copy(), robot.base_anchors.copy()
        for key, anchors in (("platform_anchor_errors", a), ("base_anchor_errors", b)):
            value = getattr(self, key)
            if value is not None:
                errors = np.array(value)
                if errors.shape != anchors.shape:
                    raise ValueError(f"model_error.{key} has {len(errors)} rows for a robot of "
                                     f"{len(anchors)} cables")
                anchors += errors
        central, center = about_center_of_mass(robot.params)
        if self.mass is not None:
            central[0] = self.mass
        if self.center_of_mass is not None:
            center = np.array(self.center_of_mass)
        params = about_reference_point(central, center) if np.any(center) else central
        return robot.replace(platform_anchors=a, base_anchors=b, params=params)


@dataclass(frozen=True, eq=False)
class Plant:
    """The true robot with its sensors, actuators and the events of a run (sorted by time)."""

    robot: CableRobot
    sensors: Sensors = field(default_factory=Sensors)
    actuators: Actuators = field(default_factory=Actuators)
    events: tuple[Event, ...] = ()
    limits: RunLimits = field(default_factory=RunLimits)

    def __post_init__(self) -> None:
        if not isinstance(self.robot, CableRobot):
            raise TypeError(f"plant.robot must be a CableRobot, got {type(self.robot).__name__}")
        parts = (("sensors", self.sensors, Sensors), ("actuators", self.actuators, Actuators),
                 ("limits", self.limits, RunLimits))
        for name, value, kind in parts:
            if not isinstance(value, kind):
                raise TypeError(f"plant.{name} must be a {kind.__name__}, got {type(value).__name__}")
        events = tuple(self.events)
        for i, event in enumerate(events):
            if not isinstance(event, Payload | ExternalWrench | CableBreak):
                raise TypeError(f"plant.events[{i}] must be a Payload, ExternalWrench or CableBreak, got "
                                f"{type(event).__name__}")
        events = tuple(sorted(events, key=lambda e: e.time))
        object.__setattr__(self, "events", events)
        n = self.robot.n_cables
        self.sensors.offsets(n)
        self.actuators.limits(self.robot)
        self.actuators.check_cables(self.robot)
        self.limits.lengths(n)
        for event in events:
            if isinstance(event, CableBreak) and event.cable >= n:
                raise ValueError(f"cable-break.cable = {event.cable}, but the robot's cables are 0 … {n - 1}")
        problem = payload_problem(self.initial_params(), events)
        if problem is not None:
            raise ValueError(problem[1])
        for index, name, message in event_problems(events, self.robot.base_anchors)[:1]:
            raise ValueError(f"plant.events[{index}] ({type(events[index]).__name__}) {name}: {message}")

    @property
    def parameter_count(self) -> int:
        """7, or 10 when the robot or a payload has its centre of mass off the reference point."""
        ten = self.robot.model.size == 10 or any(isinstance(e, Payload) and e.off_center for e in self.events)
        return 10 if ten else 7

    def mass_history(self, times: np.ndarray) -> np.ndarray:
        """The plant's mass at each sample t_k = k dt: the platform's, with the payloads
        attached or released by then, at the step the simulator applies them."""

        mass = np.full(len(times), self.robot.params[0])
        dt = times[1] - times[0] if len(times) > 1 else 1.0
        for event in self.events:
            if isinstance(event, Payload):
                mass[first_step(event.time, dt):] += event.delta()[0]
        return mass

    def initial_params(self) -> np.ndarray:
        """The plant's ρ at t = 0 in the model of :attr:`parameter_count`."""
        params = self.robot.params
        if self.parameter_count == params.size:
            return params.copy()
        return about_reference_point(params, np.zeros(3))


def event_problems(events: tuple[Event, ...] | list[Event], base_anchors: np.ndarray
                   ) -> list[tuple[int, str, str]]:
    """What is wrong with a run's events whatever its length, as (index in ``events``, field,
    problem): a cable broken twice, a payload that sits beyond the robot's size from the
    platform (a typo in its centre of mass: the platform cannot carry it there)."""
    found: list[tuple[int, str, str]] = []
    broken: dict[int, tuple[int, float]] = {}
    size = robot_size(base_anchors)
    for i in sorted(range(len(events)), key=lambda k: events[k].time):
        event = events[i]
        if isinstance(event, CableBreak):
            if event.cable in broken:
                first, when = broken[event.cable]
                found.append((i, "cable", f"cable {event.cable} breaks already at t = {when:g} s "
                                          f"(events[{first}]); a cable breaks once"))
            else:
                broken[event.cable] = (i, event.time)
        elif isinstance(event, Payload):
            offset = float(np.linalg.norm(event.center_of_mass))
            if offset > size:
                found.append((i, "center_of_mass", f"the payload sits {offset:g} m from the platform's "
                                                   "reference point, beyond the robot's size (its frame's "
                                                   f"diagonal, {size:.4g} m)"))
    return found


def payload_problem(params: np.ndarray, events: tuple[Event, ...] | list[Event]) -> tuple[int, str] | None:
    """The first payload (index in ``events``, taken in time order) that leaves the platform
    ρ = ``params`` (7 or 10 entries) no rigid body as the payloads come and go, and why."""
    rho = params.copy()
    for i in sorted(range(len(events)), key=lambda k: events[k].time):
        event = events[i]
        if not isinstance(event, Payload):
            continue
        rho = rho + event.delta(rho.size)
        at_center, _ = about_center_of_mass(rho) if rho.size == 10 else (rho, None)
        if at_center[0] <= 0 or np.linalg.eigvalsh(inertia_matrix(at_center))[0] <= 0:
            return i, (f"releasing the payload at t = {event.time:g} s leaves the platform with ρ = "
                       f"{np.round(rho, 6).tolist()}, no rigid body (mass and inertia must stay positive): "
                       "release only what the platform carries")
    return None


@dataclass(frozen=True)
class LoopSettings:
    """What a robot file says about the loop beyond the robot ([sensors], [actuators],
    [[events]], [model_error] and [control] rate_hz); the defaults are the paper's ideal loop."""

    sensors: Sensors = field(default_factory=Sensors)
    actuators: Actuators = field(default_factory=Actuators)
    events: tuple[Event, ...] = ()
    model_error: ModelError = field(default_factory=ModelError)
    control_rate_hz: float | None = None
    limits: RunLimits = field(default_factory=RunLimits)


def first_step(seconds: float, dt: float) -> int:
    """The first step boundary at or after a time (a time within 1e-9 of one is on it): the
    one rule of when an event happens, for the simulator and the plant's mass history."""
    return max(0, math.ceil(seconds / dt - 1e-9))
