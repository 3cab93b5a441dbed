"""Design optimisation: where to mount the anchors so that the robot holds a task.

A *design* is a robot's base anchors b_i (world frame) and platform anchors a_i (body
frame). A mounting region (:class:`Region`) lets the anchors of some cables move within a
box [min, max] (m); a box without extent along an axis fixes that coordinate (a box flat
along two axes is a line), and an anchor in no region keeps the starting robot's place.
The free coordinates are the design variables x; :meth:`DesignProblem.design` makes the
robot of a design.

The task (:class:`Task`) is a box of positions, sampled by ``resolution`` points per axis
from min to max inclusive (faces and corners, where the margin and the tensions are
usually at their worst), at each of a list of orientations; the platform carries a payload
(extra mass at its reference point, the centre of mass of a 7-parameter platform) and the
cables must also hold the robot file's wrench box. Three measures of a design over the
task's poses (:meth:`DesignProblem.measure`):

* ``feasible_fraction``: the share of the task box, per orientation, that is
  wrench-feasible (capacity margin ≥ 0), by the trapezoid rule on the grid, averaged over
  the orientations (maximised);
* ``min_margin``: the smallest capacity margin over the poses (N; maximised), negative
  where some pose is not held;
* ``max_tension``: the largest tension the robot's own distribution method gives for the
  static wrench over the poses (N; minimised). A design where the method finds no
  tensions at some poses ranks below every design that holds them all: its loss is
  max(tension_max) · (1 + the share of poses it fails), above any tension it could give;
  so this objective needs finite tension limits.

The capacity margin and the tensions are those of :mod:`cablesim.analysis.workspace`.

Interference
------------
With ``interference_free`` (the default) a design must also be interference-free at every
task pose: no two cables closer than ``cable_diameter`` and no cable through the
``platform_shape``, by :func:`cablesim.analysis.kinds.interference_clearance` (the robot
file's ``[all_cables] diameter`` and ``[platform] shape``). It is on by default because a
design whose cables rub or cut through the platform cannot be built, and the search, left
alone, likes to cross cables (crossed pairs resist moments better). The constraint is
Deb's feasibility rule folded into the one loss the optimiser sees: an interfering design's
loss is :data:`INTERFERENCE_LOSS` · (1 + overlap / 1 m), where the *overlap* (m, > 0) is the
task-weighted mean over the poses of how deeply they interfere (max(0, −clearance), the
weights of ``feasible_fraction``). That is above the loss of every interference-free design
(the measures of inputs within cablesim's checks, forces ≤ 1e15 N and lengths ≤ 1e6 m, are
far below 1e30), so any interference-free design beats any interfering one, and among
interfering designs the one that interferes less wins, which leads a population that
starts tangled out of it. (SciPy's own ``constraints`` would evaluate the constraint in
this process, one candidate after another, outside ``mapper`` and outside the history that
a resumed search replays; one loss keeps every evaluation on the cluster and in the
history.) :meth:`DesignProblem.interference` says whether and where a design interferes.

The optimiser
-------------
:func:`optimise` runs :func:`scipy.optimize.differential_evolution` (strategy best1bin,
Latin hypercube initial population, mutation dithered in [0.5, 1), recombination 0.7) on
the loss (the objective, negated where it is maximised). Guarantees:

* The starting design is a member of the initial population, and DE's selection keeps a
  member only for a trial at least as good, so the population's best never gets worse;
  the result is the start itself unless a design beat it (:attr:`DesignResult.improved`),
  so it is **never worse than the start**.
* Updating is deferred (a generation's trials are all made before any is judged), so the
  candidates of a generation are independent: ``mapper`` may evaluate them anywhere, one
  evaluation per candidate (a Dask cluster, :mod:`cablesim.experiments.design`), and the
  result is the same as the serial one's.
* Given the seed, the run is deterministic. After each generation ``on_generation`` gets a
  :class:`DesignState`: the history and every generation's losses. ``optimise(...,
  resume=state)`` replays the search from the seed taking the saved losses instead of
  evaluating the candidates again (a digest of each generation's candidates checks that
  they are the ones saved; SciPy keeps state between generations that it does not expose,
  so a replay is how to meet it), then goes on: the result is that of a search never
  stopped, bit for bit.
* It ends after ``generations`` generations, or earlier once the losses of the population
  agree to ``tolerance`` (SciPy's test: std ≤ tolerance · |mean|) and none of its members
  interferes (:meth:`DesignState.converged`).
* A design the robot cannot have (two cables with the same anchors) or whose measure is
  not finite (a cable of zero length at a task pose) has an infinite loss.
* With ``interference_free``, the result is interference-free whenever an
  interference-free design was evaluated (it beats every interfering one), and a start
  that interferes is still the start: the result is the start only if no design
  interferes less (or, among interference-free ones, is better). Interference is checked at
  the task's poses, not between them.

ValueError (:class:`DesignError`, listing every problem with its field) for a region that
names no cable or a cable twice, a min above its max, a starting anchor outside its
region (the start must be a member of the population), no free coordinate, a task too
large, an unknown objective, a negative payload, ``max_tension`` with an infinite
tension limit, ``interference_free`` not a bool, or a cable diameter not in [0, 1e6] m.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from cablesim import checks
from cablesim.analysis import kinds
from cablesim.analysis.workspace import capacity_margin_batch, tension_peaks
from cablesim.model.robot import CableRobot

__all__ = ["INTERFERENCE_LOSS", "OBJECTIVES", "DesignError", "DesignProblem", "DesignResult", "DesignState",
           "Generation", "Batch", "Interference", "Measures", "Region", "Task", "interfering", "optimise"]

# name: (sense, unit, what it is)
OBJECTIVES = {
    "feasible_fraction": ("maximise", "", "feasible fraction of the task box"),
    "min_margin": ("maximise", "N", "smallest capacity margin over the task"),
    "max_tension": ("minimise", "N", "largest tension over the task"),
}
FRAMES = ("base", "platform")
AXES = "xyz"
MAX_RESOLUTION = 100
MAX_TASK_POSES = 50_000  # poses per evaluation: K of 24 cables at them is 58 MB
DEFAULT_GENERATIONS = 50
DEFAULT_POPULATION = 10  # members per design variable (SciPy's popsize)
DEFAULT_TOLERANCE = 1e-3  # SciPy's 0.01 stops a search of margins of ~20 N at a spread of 0.2 N
MIN_MEMBERS = 5  # SciPy's smallest population
MUTATION = (0.5, 1.0)
RECOMBINATION = 0.7
INTERFERENCE_LOSS = 1e100
"""The loss of an interfering design is this times (1 + its overlap in m): above every
interference-free design's (module docstring)."""
Mapper = Callable[[Callable[[np.ndarray], float], Iterable[np.ndarray]], Iterable[float]]


class DesignError(ValueError):
    """A design problem with one or more problems; ``problems`` lists them, each with its field."""

    def __init__(self, problems: list[str]) -> None:
        self.problems = problems
        listing = "\n".join(f"  - {p}" for p in problems)
        super().__init__(f"{len(problems)} problem(s) in the design problem:\n{listing}")


@dataclass(frozen=True, eq=False)
class Region:
    """A mounting region: the anchors of ``cables`` (indices from 0) each free within the
    box [min, max] (m; world frame for base anchors, body frame for platform anchors)."""

    cables: tuple[int, ...]
    min: np.ndarray
    max: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "cables", tuple(int(c) for c in self.cables))
        for name in ("min", "max"):
            value = checks.vector(name, getattr(self, name), 3, "[x, y, z] (m)", checks.MAX_LENGTH_M)
            object.__setattr__(self, name, value.copy())


@dataclass(frozen=True, eq=False)
class Task:
    """Positions [min, max] (m, world frame), ``resolution`` points per axis with extent,
    at each of ``orientations`` (K, 3) [θ1, θ2, θ3] (rad)."""

    min: np.ndarray
    max: np.ndarray
    resolution: int = 5
    orientations: np.ndarray = field(default_factory=lambda: np.zeros((1, 3)))

    def __post_init__(self) -> None:
        for name in ("min", "max"):
            value = checks.vector(f"task.{name}", getattr(self, name), 3, "[x, y, z] (m)",
                                  checks.MAX_LENGTH_M)
            object.__setattr__(self, name, value.copy())
        theta = np.atleast_2d(checks.finite_array("task.orientations", self.orientations))
        if theta.ndim != 2 or theta.shape[1] != 3 or len(theta) == 0:
            raise ValueError(f"task.orientations must be (K, 3) orientations [θ1, θ2, θ3] (rad), K ≥ 1, "
                             f"got shape {theta.shape}")
        object.__setattr__(self, "orientations", theta.copy())

    def problems(self) -> list[str]:
        found = [f"task.min[{i}]: {self.min[i]:g} m exceeds task.max[{i}] = {self.max[i]:g} m"
                 for i in range(3) if self.min[i] > self.max[i]]
        if isinstance(self.resolution, bool) or not isinstance(self.resolution, int | np.integer) \
                or not 2 <= self.resolution <= MAX_RESOLUTION:
            found.append(f"task.resolution: expected a whole number in [2, {MAX_RESOLUTION}] (points per "
                         f"axis), got {checks.short(self.resolution)}")
            return found
        for k, theta in enumerate(self.orientations):
            if math.cos(theta[1]) < checks.EULER_SINGULARITY_COS:
                found.append(f"task.orientations[{k}]: θ2 = {math.degrees(theta[1]):g}° is at or beyond "
                             "the Euler-angle singularity (±90°); keep |θ2| < 90°")
        if not found and self.pose_count > MAX_TASK_POSES:
            found.append(f"task: {self.pose_count:,} poses ({self.resolution} points per axis × "
                         f"{len(self.orientations)} orientations) exceed {MAX_TASK_POSES:,} per evaluation; "
                         "lower task.resolution or give fewer orientations")
        return found

    def axes(self) -> list[np.ndarray]:
        """The grid's points along x, y and z: one where the box has no extent."""
        return [np.array([lo]) if lo == hi else np.linspace(lo, hi, self.resolution)
                for lo, hi in zip(self.min, self.max, strict=True)]

    @property
    def pose_count(self) -> int:
        return math.prod(a.size for a in self.axes()) * len(self.orientations)

    def poses(self) -> tuple[np.ndarray, np.ndarray]:
        """(poses (N, 6), weights (N,) summing to 1): every grid position at every
        orientation, each weighted by its share of the box (trapezoid rule), the
        orientations alike."""
        axes = self.axes()
        grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
        weight = np.ones(1)
        for axis in axes:
            w = np.ones(axis.size)
            if axis.size > 1:
                w[[0, -1]] = 0.5
            weight = np.multiply.outer(weight, w).ravel()
        weight /= weight.sum() * len(self.orientations)
        poses = np.concatenate([np.column_stack([grid, np.broadcast_to(theta, (len(grid), 3))])
                                for theta in self.orientations])
        return poses, np.tile(weight, len(self.orientations))


@dataclass(frozen=True)
class Measures:
    """A design's measures over the task (module docstring); None where not computed."""

    feasible_fraction: float | None = None
    min_margin_N: float | None = None
    max_tension_N: float | None = None  # over the poses where the method finds tensions
    poses_without_tensions: int | None = None  # of the robot's method, for max_tension

    def as_dict(self) -> dict[str, Any]:
        return {key: (None if isinstance(value, float) and not math.isfinite(value) else value)
                for key, value in self.__dict__.items()}


@dataclass(frozen=True)
class Interference:
    """Whether a design interferes over the task, and where it comes closest: the smallest
    clearance (m; negative where it interferes, :func:`cablesim.analysis.kinds.interference_clearance`),
    the pose with it (x, y, z in m, θ1, θ2, θ3 in degrees), what it is there (``cables 0 and
    1``, ``cable 3 through the platform``), and how many task poses interfere."""

    free: bool
    clearance_m: float | None  # None: nothing to compare (one cable, no shape)
    interfering_poses: int
    where: str | None
    pose: tuple[float, ...] | None

    def as_dict(self) -> dict[str, Any]:
        return {"free": self.free, "clearance_m": self.clearance_m,
                "interfering_poses": self.interfering_poses, "where": self.where,
                "pose": None if self.pose is None else list(self.pose)}


@dataclass(frozen=True, eq=False)
class DesignProblem:
    """Where the anchors may go, what the robot must hold, and what is optimised (module
    docstring). ``robot`` is the starting design, without the payload; ``wrench_min`` and
    ``wrench_max`` the box of extra wrenches (N, N·m) the cables must also hold (default
    none); ``interference_free``: whether designs must be interference-free over the task
    with cables of ``cable_diameter`` (m) and the platform of ``platform_shape`` (None: the
    cables only). Raises :class:`DesignError` listing every problem."""

    robot: CableRobot
    task: Task
    objective: str = "min_margin"
    base_regions: tuple[Region, ...] = ()
    platform_regions: tuple[Region, ...] = ()
    payload: float = 0.0  # kg
    wrench_min: np.ndarray = field(default_factory=lambda: np.zeros(6))
    wrench_max: np.ndarray = field(default_factory=lambda: np.zeros(6))
    interference_free: bool = True
    cable_diameter: float = kinds.DEFAULT_CABLE_DIAMETER_M
    platform_shape: kinds.ConvexShape | None = None
    # Made from the above: the free coordinates (frame, cable, axis), their bounds, the task's poses.
    _free: tuple[tuple[int, int, int], ...] = field(init=False, repr=False)
    _bounds: tuple[np.ndarray, np.ndarray] = field(init=False, repr=False)
    _task_poses: tuple[np.ndarray, np.ndarray] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "base_regions", tuple(self.base_regions))
        object.__setattr__(self, "platform_regions", tuple(self.platform_regions))
        for name in ("wrench_min", "wrench_max"):
            object.__setattr__(self, name, checks.vector(name, getattr(self, name), 6, "N, N·m").copy())
        problems = self.task.problems()
        if self.objective not in OBJECTIVES:
            problems.append(f"objective: expected one of {', '.join(OBJECTIVES)}, got "
                            f"{checks.short(self.objective)}")
        elif self.objective == "max_tension" and not np.all(np.isfinite(self.robot.tension_max)):
            problems.append("objective: max_tension ranks a design that fails a pose below every one that "
                            "holds them all by the tension limit, so it needs finite limits; the robot's "
                            f"tensions.max is {_limits(self.robot.tension_max)}")
        if not (isinstance(self.payload, int | float) and not isinstance(self.payload, bool)
                and 0.0 <= self.payload <= checks.MAX_MASS_KG):
            problems.append(f"payload: expected a mass in [0, {checks.MAX_MASS_KG:g}] kg, got "
                            f"{checks.short(self.payload)}")
        if not isinstance(self.interference_free, bool):
            problems.append(f"interference_free: expected true or false, got "
                            f"{checks.short(self.interference_free)}")
        try:
            kinds.KindSettings(cable_diameter=self.cable_diameter, platform_shape=self.platform_shape)
        except (TypeError, ValueError) as error:
            problems.append(str(error))
        if np.any(self.wrench_min > self.wrench_max):
            i = int(np.argmax(self.wrench_min > self.wrench_max))
            problems.append(f"wrench_min[{i}]: {self.wrench_min[i]:g} exceeds wrench_max[{i}] = "
                            f"{self.wrench_max[i]:g}")
        low = np.stack([self.robot.base_anchors, self.robot.platform_anchors])  # (frame, cable, axis)
        high = low.copy()
        for f, frame in enumerate(FRAMES):
            taken: dict[int, int] = {}
            for r, region in enumerate(getattr(self, f"{frame}_regions")):
                found = self._region_problems(f"{frame}_regions[{r}]", region, frame, low[f], taken, r)
                problems += found
                if not found:
                    low[f, list(region.cables)] = region.min
                    high[f, list(region.cables)] = region.max
        free = np.argwhere(high > low)
        if not problems and free.size == 0:
            problems.append("base_regions: no anchor coordinate is free (every region is a point, or there "
                            "is none): give a region some extent along an axis")
        if problems:
            raise DesignError(problems)
        object.__setattr__(self, "_free", tuple((int(f), int(c), int(a)) for f, c, a in free))
        object.__setattr__(self, "_bounds", (low[tuple(free.T)], high[tuple(free.T)]))
        object.__setattr__(self, "_task_poses", self.task.poses())

    def _region_problems(self, where: str, region: Region, frame: str, start: np.ndarray,
                         taken: dict[int, int], index: int) -> list[str]:
        n = self.robot.n_cables
        found = []
        if not region.cables:
            found.append(f"{where}.cables: names no cable; give the cables (from 0) whose {frame} anchors "
                         "move within this region")
        for cable in region.cables:
            if not 0 <= cable < n:
                found.append(f"{where}.cables: cable {cable} does not exist; the robot has cables 0 to "
                             f"{n - 1}")
            elif cable in taken:
                found.append(f"{where}.cables: cable {cable} is already in {frame}_regions[{taken[cable]}]; "
                             "an anchor has one region")
            else:
                taken[cable] = index
        for i in range(3):
            if region.min[i] > region.max[i]:
                found.append(f"{where}.min[{i}]: {region.min[i]:g} m exceeds {where}.max[{i}] = "
                             f"{region.max[i]:g} m")
        if found:
            return found
        for cable in region.cables:
            outside = (start[cable] < region.min) | (start[cable] > region.max)
            if outside.any():
                i = int(np.argmax(outside))
                found.append(f"{where}: cable {cable}'s {frame} anchor in the starting robot, "
                             f"{np.round(start[cable], 6).tolist()} m, is outside the region "
                             f"({AXES[i]} = {start[cable][i]:g} m, the region {region.min[i]:g} to "
                             f"{region.max[i]:g} m): the starting design must lie in its regions")
        return found

    # ------------------------------------------------------------------ designs
    @property
    def variables(self) -> list[str]:
        """The design variables' names: ``cables[2].base_anchor.x``."""
        return [f"cables[{cable}].{FRAMES[frame]}_anchor.{AXES[axis]}" for frame, cable, axis in self._free]

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) of the design variables (m)."""
        low, high = self._bounds
        return low.copy(), high.copy()

    @property
    def start(self) -> np.ndarray:
        """The starting robot's design variables."""
        anchors = np.stack([self.robot.base_anchors, self.robot.platform_anchors])
        return np.array([anchors[f, c, a] for f, c, a in self._free])

    def design(self, x: ArrayLike) -> CableRobot:
        """The robot of design ``x`` (without the payload). ValueError for an x of the wrong
        size, outside the bounds, or a robot that cannot be (two cables with the same anchors)."""
        values = checks.vector("x", x, len(self._free), f"the {len(self._free)} design variables")
        low, high = self._bounds
        if np.any((values < low) | (values > high)):
            i = int(np.argmax((values < low) | (values > high)))
            raise ValueError(f"x[{i}] ({self.variables[i]}) = {values[i]:g} m is outside its region, "
                             f"{low[i]:g} to {high[i]:g} m")
        anchors = np.stack([self.robot.base_anchors, self.robot.platform_anchors])
        for value, (frame, cable, axis) in zip(values, self._free, strict=True):
            anchors[frame, cable, axis] = value
        return self.robot.replace(base_anchors=anchors[0], platform_anchors=anchors[1])

    def loaded(self, robot: CableRobot) -> CableRobot:
        """``robot`` carrying the payload at its reference point."""
        if self.payload == 0:
            return robot
        params = robot.params.copy()
        params[robot.model.mass_index] += self.payload
        return robot.replace(params=params)

    # ----------------------------------------------------------------- measures
    def measure(self, robot: CableRobot, which: Sequence[str] = tuple(OBJECTIVES)) -> Measures:
        """The measures ``which`` (names of :data:`OBJECTIVES`) of ``robot`` (without the
        payload, which is added here) over the task."""
        loaded = self.loaded(robot)
        poses, weights = self._task_poses
        values: dict[str, Any] = {}
        if "feasible_fraction" in which or "min_margin" in which:
            margin = capacity_margin_batch(loaded, poses, self.wrench_min, self.wrench_max)
            values.update(feasible_fraction=float(weights[margin >= 0.0].sum()),
                          min_margin_N=float(margin.min()))
        if "max_tension" in which:
            peaks = tension_peaks(loaded, poses, loaded.tension_method)
            held = np.isfinite(peaks)
            values.update(max_tension_N=float(peaks[held].max()) if held.any() else math.nan,
                          poses_without_tensions=int((~held).sum()))
        return Measures(**values)

    def clearances(self, robot: CableRobot) -> np.ndarray:
        """(N,) m: the interference clearance of ``robot`` at each task pose (negative where
        it interferes; −inf where a cable's geometry is undefined)."""
        return kinds.interference_clearance(robot, self._task_poses[0], self.cable_diameter,
                                            self.platform_shape)[0]

    def overlap(self, robot: CableRobot) -> float:
        """How much ``robot`` interferes over the task (m): the task-weighted mean of
        max(0, −clearance) over the poses; 0 for an interference-free design, inf where a
        cable's geometry is undefined."""
        return float(self._task_poses[1] @ np.maximum(0.0, -self.clearances(robot)))

    def interference(self, robot: CableRobot) -> Interference:
        """Whether and where ``robot`` interferes over the task (:class:`Interference`)."""
        poses = self._task_poses[0]
        clearance = self.clearances(robot)
        count = int(np.sum(clearance < 0.0))
        if np.all(clearance == np.inf):
            return Interference(True, None, 0, None, None)
        k = int(np.argmin(clearance))
        pose = (*poses[k, :3].tolist(), *np.degrees(poses[k, 3:]).tolist())
        if not math.isfinite(clearance[k]):
            return Interference(False, None, count, "a cable's geometry is undefined", pose)
        # What sets the clearance at that pose: the closest pair, or the cable deepest in the platform.
        closest: list[tuple[float, str]] = []
        distances, i, j = kinds.cable_distances(robot, poses[k:k + 1])
        if distances.size:
            pair = int(np.argmin(distances[0]))
            closest.append((distances[0, pair] - self.cable_diameter, f"cables {i[pair]} and {j[pair]}"))
        shape = self.platform_shape
        if shape is not None:
            length = kinds.platform_penetration(robot, poses[k:k + 1], shape)[0]
            cable = int(np.argmax(length))
            if length[cable] > kinds.PENETRATION_RTOL * shape.size:
                closest.append((-length[cable], f"cable {cable} through the platform"))
        where = min(closest)[1]
        return Interference(count == 0, float(clearance[k]), count, where, pose)

    def loss(self, x: ArrayLike) -> float:
        """What the optimiser minimises at design ``x``: the objective, negated where it is
        maximised, or with ``interference_free`` for a design that interferes
        :data:`INTERFERENCE_LOSS` · (1 + overlap / 1 m) (module docstring); inf for a design
        that cannot be or is not measured."""
        try:
            robot = self.design(x)
        except ValueError:
            return math.inf
        if self.interference_free:
            overlap = self.overlap(robot)
            if overlap > 0.0:
                return INTERFERENCE_LOSS * (1.0 + overlap) if math.isfinite(overlap) else math.inf
        return self.loss_of(self.measure(robot, (self.objective,)))

    def loss_of(self, measures: Measures) -> float:
        if self.objective == "feasible_fraction":
            value = -measures.feasible_fraction if measures.feasible_fraction is not None else math.inf
        elif self.objective == "min_margin":
            value = -measures.min_margin_N if measures.min_margin_N is not None else math.inf
        else:
            failed = measures.poses_without_tensions
            if failed is None or measures.max_tension_N is None:
                return math.inf
            cap = float(self.robot.tension_max.max())
            value = measures.max_tension_N if failed == 0 else cap * (1.0 + failed / len(self._task_poses[0]))
        return value if math.isfinite(value) else math.inf

    def objective_value(self, loss: float) -> float | None:
        """The objective in its own sense and unit from a loss (None for an infinite one or
        one of an interfering design)."""
        if not math.isfinite(loss) or interfering(loss):
            return None
        return -loss if OBJECTIVES[self.objective][0] == "maximise" else loss


def interfering(loss: float) -> bool:
    """Whether ``loss`` is that of a design that interferes (:data:`INTERFERENCE_LOSS`)."""
    return math.isfinite(loss) and loss >= INTERFERENCE_LOSS


def _limits(values: np.ndarray) -> str:
    return f"{values[0]:g} N" if np.all(values == values[0]) else str(values.tolist())


# --------------------------------------------------------------------- the search
@dataclass(frozen=True)
class Generation:
    """One generation of the search: losses of its population after selection."""

    generation: int  # 0: the initial population
    evaluations: int  # designs evaluated so far, in all
    best_loss: float
    median_loss: float  # over the members with a finite loss (inf if none)
    best_x: tuple[float, ...]


@dataclass(frozen=True)
class Batch:
    """The losses of one generation's candidates, in SciPy's order, and a digest of the
    candidates themselves (what a replay must meet to take the losses)."""

    candidates_sha256: str
    losses: tuple[float, ...]


def _digest(candidates: Sequence[np.ndarray]) -> str:
    return hashlib.sha256(np.ascontiguousarray(candidates, dtype=float).tobytes()).hexdigest()


@dataclass(frozen=True, eq=False)
class DesignState:
    """Where a search stands after a generation: enough to go on from there
    (``optimise(..., resume=state)``), and its history."""

    start_x: np.ndarray
    start_loss: float
    history: tuple[Generation, ...]  # generation 0 (the initial population) first
    batches: tuple[Batch, ...]  # every generation's evaluations, generation 0 first
    population: np.ndarray  # (S, N) after the last generation, its best first
    losses: np.ndarray  # (S,)

    @property
    def generation(self) -> int:
        return self.history[-1].generation

    @property
    def evaluations(self) -> int:
        return self.history[-1].evaluations

    def converged(self, tolerance: float) -> bool:
        """SciPy's test of the population: its losses all finite and std ≤ tolerance · |mean|;
        and no member interferes (losses of :data:`INTERFERENCE_LOSS` · (1 + overlap) agree
        to 1e-3 while the overlaps differ by a millimetre: a tangled population is searching)."""
        losses = self.losses
        return bool(np.all(np.isfinite(losses)) and not any(interfering(v) for v in losses)
                    and np.std(losses) <= tolerance * abs(float(np.mean(losses))))

    def to_json(self) -> dict[str, Any]:
        """Plain JSON data (an infinite loss as null); :meth:`from_json` reads it back exactly."""
        return {"start_x": self.start_x.tolist(), "start_loss": _number(self.start_loss),
                "history": [{"generation": g.generation, "evaluations": g.evaluations,
                             "best_loss": _number(g.best_loss), "median_loss": _number(g.median_loss),
                             "best_x": list(g.best_x)} for g in self.history],
                "population": self.population.tolist(), "losses": [_number(v) for v in self.losses],
                "batches": [{"candidates_sha256": b.candidates_sha256,
                             "losses": [_number(v) for v in b.losses]} for b in self.batches]}

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> DesignState:
        """ValueError (KeyError, TypeError) for data that is not a state's."""
        history = tuple(Generation(int(g["generation"]), int(g["evaluations"]), _loss(g["best_loss"]),
                                   _loss(g["median_loss"]), tuple(float(v) for v in g["best_x"]))
                        for g in data["history"])
        batches = tuple(Batch(str(b["candidates_sha256"]), tuple(_loss(v) for v in b["losses"]))
                        for b in data["batches"])
        population = np.array(data["population"], dtype=float)
        losses = np.array([_loss(v) for v in data["losses"]])
        if population.ndim != 2 or len(population) != len(losses) or not history \
                or len(batches) != len(history):
            raise ValueError("the population, its losses, the batches and the history do not fit together")
        return cls(np.array(data["start_x"], dtype=float), _loss(data["start_loss"]), history, batches,
                   population, losses)


def _number(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def _loss(value: float | None) -> float:
    return math.inf if value is None else float(value)


@dataclass(frozen=True, eq=False)
class DesignResult:
    """The outcome of :func:`optimise`: the best design found, never worse than the start
    (and interference-free if any design evaluated was, with ``interference_free``)."""

    problem: DesignProblem
    state: DesignState
    best_x: np.ndarray
    best_loss: float
    converged: bool  # stopped because the population's losses agreed to the tolerance

    @property
    def improved(self) -> bool:
        """Whether a design beat the start (otherwise the result is the start itself)."""
        return self.best_loss < self.state.start_loss

    @property
    def start_robot(self) -> CableRobot:
        return self.problem.robot

    @property
    def best_robot(self) -> CableRobot:
        """The robot of the best design, without the payload."""
        return self.problem.design(self.best_x)

    @property
    def start_objective(self) -> float | None:
        return self.problem.objective_value(self.state.start_loss)

    @property
    def best_objective(self) -> float | None:
        return self.problem.objective_value(self.best_loss)


class _Evaluations:
    """The map SciPy evaluates a generation with: it keeps every generation's losses (a
    :class:`Batch`) and, while a resumed search replays the generations done, gives their
    saved losses back instead of evaluating the candidates again: the replay draws exactly
    the candidates of the first run (same seed), which the digest checks; one that differs
    (another SciPy) is evaluated, and the search goes on from there."""

    def __init__(self, mapper: Mapper | None, replay: Sequence[Batch]) -> None:
        self.mapper = mapper
        self.replay = list(replay)
        self.batches: list[Batch] = []
        self.initial: list[np.ndarray] = []  # generation 0's candidates
        self.count = 0

    @property
    def replaying(self) -> bool:
        """Whether the generation just evaluated was one of the replay's."""
        return len(self.batches) <= len(self.replay)

    def __call__(self, func: Callable[[np.ndarray], float], candidates: Iterable[np.ndarray]) -> list[float]:
        xs = [np.asarray(x, dtype=float) for x in candidates]
        digest = _digest(xs)
        k = len(self.batches)
        if k < len(self.replay) and self.replay[k].candidates_sha256 == digest:
            losses = list(self.replay[k].losses)
        else:
            del self.replay[k:]  # from here on, the search is new
            evaluate = map if self.mapper is None else self.mapper
            losses = [float(v) for v in evaluate(func, xs)]
        self.batches.append(Batch(digest, tuple(losses)))
        self.initial = self.initial or xs
        self.count += len(xs)
        return losses


def _median(losses: np.ndarray) -> float:
    finite = losses[np.isfinite(losses)]
    return float(np.median(finite)) if finite.size else math.inf


def optimise(
    problem: DesignProblem,
    *,
    generations: int = DEFAULT_GENERATIONS,
    population: int = DEFAULT_POPULATION,
    seed: int = 0,
    tolerance: float = DEFAULT_TOLERANCE,
    mapper: Mapper | None = None,
    resume: DesignState | None = None,
    on_generation: Callable[[DesignState], None] | None = None,
) -> DesignResult:
    """Search the designs of ``problem`` by differential evolution (module docstring).

    Args:
        generations: the most generations in all (a resumed search counts those done).
        population: members per design variable (at least :data:`MIN_MEMBERS` in all).
        seed: of the generator behind the initial population, mutation and crossover.
        tolerance: stop once the population's losses agree to it (SciPy's ``tol``).
        mapper: ``mapper(func, candidates) -> losses`` in order, as the builtin ``map``
            (the default: serial, here) or a Dask client's map and gather.
        resume: a state that ``on_generation`` was given by a search of the same problem,
            population and seed: the search is replayed to it from the saved losses (no
            design evaluated twice) and goes on.
        on_generation: called with the state after every generation past ``resume`` (to
            save it, to show progress).
    """
    from scipy.optimize import differential_evolution

    if isinstance(generations, bool) or not isinstance(generations, int) or generations < 1:
        raise ValueError(f"generations must be a whole number ≥ 1, got {checks.short(generations)}")
    if isinstance(population, bool) or not isinstance(population, int) or population < 1:
        raise ValueError(f"population must be a whole number ≥ 1 (members per design variable), got "
                         f"{checks.short(population)}")
    tolerance = float(checks.in_range("tolerance", checks.finite_scalar("tolerance", tolerance), 0.0,
                                      math.inf))
    low, high = problem.bounds
    if resume is not None:
        if resume.population.shape[1] != len(low):
            raise ValueError(f"resume holds designs of {resume.population.shape[1]} variables, the problem "
                             f"has {len(low)}: it is another problem's state")
        if resume.generation >= generations or resume.converged(tolerance):
            return _result(problem, resume, resume.population[0], float(resume.losses[0]),
                           resume.converged(tolerance))
    start_x = problem.start
    start_loss = problem.loss(start_x) if resume is None else resume.start_loss
    evaluations = _Evaluations(mapper, () if resume is None else resume.batches)
    history: list[Generation] = []
    states: list[DesignState] = []

    def callback(intermediate_result: Any) -> None:
        if not history:  # generation 0: the initial population, as evaluated
            first = np.array(evaluations.batches[0].losses)
            best = int(np.argmin(first))
            history.append(Generation(0, len(first), float(first[best]), _median(first),
                                      tuple(evaluations.initial[best])))
        losses = np.asarray(intermediate_result.population_energies, dtype=float)
        members = np.asarray(intermediate_result.population, dtype=float)
        history.append(Generation(len(history), evaluations.count, float(losses[0]), _median(losses),
                                  tuple(members[0])))
        states.append(DesignState(start_x, start_loss, tuple(history), tuple(evaluations.batches),
                                  members.copy(), losses.copy()))
        if on_generation is not None and not evaluations.replaying:
            on_generation(states[-1])
        if states[-1].converged(tolerance):  # SciPy's own test, less the tangled populations
            raise StopIteration

    # maxiter ≥ 1: SciPy calls back after every generation, so at least once. SciPy's own
    # test (tol = 0 leaves only a population of equal losses) gives way to the callback, which
    # stops the search by DesignState.converged.
    result = differential_evolution(
        problem.loss, list(zip(low, high, strict=True)), strategy="best1bin", maxiter=generations,
        popsize=population, tol=0.0, mutation=MUTATION, recombination=RECOMBINATION, rng=seed,
        callback=callback, polish=False, init="latinhypercube", updating="deferred", workers=evaluations,
        x0=start_x)
    state = states[-1]
    return _result(problem, state, np.asarray(result.x, dtype=float), float(result.fun),
                   state.converged(tolerance))


def _result(problem: DesignProblem, state: DesignState, best_x: np.ndarray, best_loss: float,
            converged: bool) -> DesignResult:
    """The result, the start itself (exactly) unless a design beat it."""
    if not best_loss < state.start_loss:
        best_x, best_loss = state.start_x, state.start_loss
    return DesignResult(problem, state, np.array(best_x, dtype=float), best_loss, converged)
