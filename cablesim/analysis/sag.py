"""What sag does to a robot: its tensions, the lengths its winches must wind, where the
platform goes when the winches wind lengths computed without sag, and where its weight is
still held within the limits (:func:`cablesim.model.statics.holding_lengths`)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from cablesim import checks
from cablesim.model import statics
from cablesim.model.cables import make_model
from cablesim.model.geometry import Bounds
from cablesim.model.robot import CableRobot

__all__ = ["SagEffect", "SagSlice", "sag_effect", "sag_slice"]


@dataclass(frozen=True, eq=False)
class SagEffect:
    """At one pose, the robot as its file gives it (catenary cables) against the same cables
    without their weight (elastic lines of the same EA):

    ``rigid_tensions`` (n,) the distribution's tensions along the chords; ``rigid_held``
    whether they are within the limits; ``tensions_platform``, ``tensions_base`` (n,) those
    that hold the platform on the sagging cables (NaN where none are found); ``held`` whether
    they, at both ends, are within the limits; ``length_correction`` (n,) the sagging
    cables' wound lengths minus the elastic lines' (m); ``sink`` (3,) and ``tilt`` (3,) where
    the platform rests (m, rad, from the pose) when the winches wind the elastic lines'
    lengths on the sagging cables (NaN where it finds no rest)."""

    q: np.ndarray
    rigid_tensions: np.ndarray
    rigid_held: bool
    tensions_platform: np.ndarray
    tensions_base: np.ndarray
    held: bool
    length_correction: np.ndarray
    sink: np.ndarray
    tilt: np.ndarray


def _within(robot: CableRobot, tensions: np.ndarray) -> bool:
    """Within the limits above the floor, by the tolerance the distribution allows them."""
    low, high = robot.tension_lower, robot.tension_max
    slack = checks.bound_tolerance(low.tolist(), high.tolist())
    return bool(np.all(tensions >= low - slack) and np.all(tensions <= high + slack))


def without_weight(robot: CableRobot) -> CableRobot:
    """``robot`` with every catenary an elastic line of the same EA (weight 0)."""
    return robot.replace(cable_models=[
        make_model("elastic", axial_stiffness=model.axial_stiffness) if model.kind == "catenary" else model
        for model in robot.cable_models])


def sag_effect(robot: CableRobot, q: ArrayLike) -> SagEffect:
    """:class:`SagEffect` at pose q of a robot whose cables are elastic or catenary. ValueError
    for rigid cables or where the weight needs a negative tension along the chords."""
    statics.require_models(robot)
    pose = np.asarray(q, dtype=float)
    n = robot.n_cables
    nan3, nan_n = np.full(3, np.nan), np.full(n, np.nan)
    line = without_weight(robot)
    rigid = robot.inverse_dynamics(pose, np.zeros(6), np.zeros(6))
    rigid_held = _within(robot, rigid)
    if np.any(rigid < 0):
        raise ValueError(f"at q = {np.round(pose, 6).tolist()} the weight needs a negative tension along the "
                         "chords: outside the wrench-feasible workspace")
    line_lengths = statics.unstretched_lengths(line, pose, rigid)
    try:
        holding = statics.holding_lengths(robot, pose)
    except ValueError:  # a catenary cannot carry its tension, or no tensions settle
        platform, base, held, correction = nan_n, nan_n, False, nan_n
    else:
        platform, base = holding.tensions_platform, holding.tensions_base
        held = holding.feasible and _within(robot, platform) and _within(robot, base)
        correction = holding.lengths - line_lengths
    try:
        rest = statics.equilibrium(robot, line_lengths, pose)
    except ValueError:
        sink, tilt = nan3, nan3
    else:
        sink, tilt = rest.q[:3] - pose[:3], rest.q[3:] - pose[3:]
    return SagEffect(pose, rigid, rigid_held, platform, base, held, correction, sink, tilt)


@dataclass(frozen=True, eq=False)
class SagSlice:
    """:func:`sag_slice`: on a grid of ``x`` × ``y`` at height ``z``, where the weight is held
    along the chords (``rigid_held``) and on the sagging cables (``held``), the rise of the
    largest tension (the sagging cables' at either end over the chords', a ratio minus one:
    the distribution may share the load differently, so cable by cable it can rise more),
    the largest length correction (m) and how far the platform sinks (m, the 2-norm of
    ``sink``) on lengths wound without sag; each (len(y), len(x)), NaN outside."""

    robot: str
    x: np.ndarray
    y: np.ndarray
    z: float
    rigid_held: np.ndarray
    held: np.ndarray
    tension_rise: np.ndarray
    length_correction: np.ndarray
    sink: np.ndarray

    def summary(self) -> dict:
        """Counts, and the medians and peaks of the effects where the weightless cables hold
        the weight (the workspace as it was designed), the length change where the sagging
        ones do."""
        def stats(values: np.ndarray, where: np.ndarray) -> tuple[float | None, float | None]:
            finite = values[where & np.isfinite(values)]
            return (float(np.median(finite)), float(np.max(finite))) if finite.size else (None, None)

        rise, sink = stats(self.tension_rise, self.rigid_held), stats(self.sink, self.rigid_held)
        return {"points": int(self.held.size), "rigid_held": int(self.rigid_held.sum()),
                "held": int(self.held.sum()), "tension_rise_median": rise[0], "tension_rise_max": rise[1],
                "length_correction_max_m": stats(np.abs(self.length_correction), self.held)[1],
                "sink_median_m": sink[0], "sink_max_m": sink[1]}


def sag_slice(robot: CableRobot, bounds: Bounds, z: float, orientation: ArrayLike = (0.0, 0.0, 0.0),
              resolution: int = 15, progress: Callable[[float], None] | None = None) -> SagSlice:
    """:func:`sag_effect` over a ``resolution`` × ``resolution`` grid of the x, y ranges of
    ``bounds`` at height ``z`` (m) and ``orientation`` (rad)."""
    statics.require_models(robot)
    theta = checks.finite_array("orientation", orientation)
    if theta.shape != (3,) or not math.isfinite(z) or resolution < 2:
        raise ValueError(f"a slice needs 3 angles, a finite height and at least 2 points per axis, got "
                         f"orientation shape {theta.shape}, z = {z!r}, resolution = {resolution}")
    x, y = np.linspace(*bounds[0], resolution), np.linspace(*bounds[1], resolution)
    shape = (resolution, resolution)
    rigid_held, held = np.zeros(shape, dtype=bool), np.zeros(shape, dtype=bool)
    rise, correction, sink = np.full(shape, np.nan), np.full(shape, np.nan), np.full(shape, np.nan)
    for j, yj in enumerate(y):
        for i, xi in enumerate(x):
            try:
                effect = sag_effect(robot, [xi, yj, z, *theta])
            except ValueError:
                continue
            rigid_held[j, i], held[j, i] = effect.rigid_held, effect.held
            top = np.fmax(effect.tensions_platform, effect.tensions_base)
            if np.all(np.isfinite(top)):
                rise[j, i] = float(np.max(top) / np.max(effect.rigid_tensions)) - 1.0
                largest = np.argmax(np.abs(effect.length_correction))
                correction[j, i] = float(effect.length_correction[largest])
            sink[j, i] = float(np.linalg.norm(effect.sink))
        if progress is not None:
            progress((j + 1) / resolution)
    return SagSlice(robot.name, x, y, float(z), rigid_held, held, rise, correction, sink)
