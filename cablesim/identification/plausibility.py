"""Measured data that cannot come from the robot: the checks identification and
calibration make before they fit, each naming the columns and the likely cause (angles in
degrees, lengths in millimetres, load cells of inverted sign, another robot's data).

A fit of such data would return numbers (a negative mass, encoder offsets of hundreds of
metres) without complaint; these checks refuse them instead, and they are cheap: one
evaluation of the cable lengths, or of a quantile of the tensions.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from cablesim.model.geometry import robot_size
from cablesim.model.robot import CableRobot

DEGREE_SUSPECT_RAD = 0.3
"""A run with an angle beyond this (17°) is worth testing as a file written in degrees."""
BETTER_SHARE = 0.2
"""Another reading of the units is named when it leaves at most this share of the residual."""
UNIT_FACTORS = {"millimetres": 1000.0, "centimetres": 100.0}
UNIT_TOLERANCE = 1.5  # a median length within this factor of 1000 × the robot's looks like mm
NEGATIVE_SHARE_WARNING = 0.01
"""A cable whose tension is negative in more than this share of the samples is warned about."""


def columns(prefix: str, n: int) -> str:
    """'u1 … u8': the columns of a group of the data-file layout."""
    return f"{prefix}1 … {prefix}{n}" if n > 1 else f"{prefix}1"


def check_tensions(tensions: ArrayLike) -> list[str]:
    """Refuse tensions that push (a cable whose median tension is negative: cables only
    pull); the warnings for cables that push in a few samples (noise or a load-cell offset)."""
    u = np.asarray(tensions, dtype=float)
    median = np.median(u, axis=0)
    share = np.mean(u < 0, axis=0)
    pushing = np.flatnonzero(median < 0)
    if pushing.size:
        names = ", ".join(f"u{i + 1}" for i in pushing)
        raise ValueError(
            f"tension column(s) {names}: mostly negative (u{pushing[0] + 1} in "
            f"{100 * share[pushing[0]]:.0f} % of the samples, median {median[pushing[0]]:.4g} N); "
            "cables only pull, so these cannot be measured tensions: the load cells' sign looks inverted")
    return [f"tension column u{i + 1}: negative in {100 * share[i]:.1f} % of the samples (min "
            f"{u[:, i].min():.4g} N); cables only pull: load-cell noise or a zero offset?"
            for i in np.flatnonzero(share > NEGATIVE_SHARE_WARNING)]


def as_radians(poses: np.ndarray) -> np.ndarray | None:
    """The poses with their angle columns read as degrees, or None when no angle is large
    enough for a file in degrees to be suspected."""
    if np.max(np.abs(poses[:, 3:])) <= DEGREE_SUSPECT_RAD:
        return None
    converted = poses.copy()
    converted[:, 3:] = np.radians(converted[:, 3:])
    return converted


DEGREES = ("the angles theta1, theta2, theta3 look like degrees (the largest is {largest:.4g}); "
           "a data file holds radians (docs/data-files.md)")


def length_mismatch(robot: CableRobot, poses: np.ndarray, lengths: np.ndarray) -> float:
    """RMS (m) of the measured lengths less the robot's at the poses, each cable's mean
    difference (its encoder's zero offset) removed."""
    difference = lengths - robot.cable_lengths(poses)
    difference -= difference.mean(axis=0)
    return float(np.sqrt(np.mean(difference**2)))


def length_units(robot: CableRobot, lengths: np.ndarray, typical: float) -> str | None:
    """Why lengths are far from the ``typical`` length (m) of this robot's cables, if a unit
    explains it: 'the lengths … look like millimetres'; None otherwise."""
    measured = float(np.median(np.abs(lengths)))
    for unit, factor in UNIT_FACTORS.items():
        if typical > 0 and abs(math.log(measured / (factor * typical))) < math.log(UNIT_TOLERANCE):
            return (f"the lengths {columns('l', robot.n_cables)} look like {unit} (median {measured:.5g} "
                    f"where this robot's cables are about {typical:.4g} m long); a data file holds metres")
    return None


def explain_lengths(robot: CableRobot, poses: np.ndarray, lengths: np.ndarray) -> str | None:
    """The likely cause when measured lengths do not fit the poses on this robot: lengths in
    another unit, or angles in degrees; None if neither explains them."""
    model = robot.cable_lengths(poses)
    units = length_units(robot, lengths, float(np.median(model)))
    if units is not None:
        return units
    converted = as_radians(poses)
    if converted is not None and length_mismatch(robot, converted, lengths) \
            <= BETTER_SHARE * length_mismatch(robot, poses, lengths):
        return DEGREES.format(largest=float(np.max(np.abs(poses[:, 3:]))))
    return None


MISFIT_SHARE = 0.05
"""Lengths that differ from the robot's at the measured poses by more than this share of its
frame (after each encoder's offset) are another robot's: anchor errors are far smaller."""


def check_lengths(robot: CableRobot, poses: np.ndarray, lengths: np.ndarray) -> None:
    """Refuse measured lengths that do not fit the measured poses on this robot, naming
    the likely cause (units, or another robot)."""
    cause = explain_lengths(robot, poses, lengths)
    if cause is not None:
        raise ValueError(cause)
    mismatch, frame = length_mismatch(robot, poses, lengths), robot_size(robot.base_anchors)
    if mismatch > MISFIT_SHARE * frame:
        raise ValueError(
            f"the lengths {columns('l', robot.n_cables)} differ from robot {robot.name!r}'s cable "
            f"lengths at the poses by {mismatch:.4g} m RMS (each encoder's offset removed), "
            f"{100 * mismatch / frame:.2g} % of its {frame:.4g} m frame: the data do not fit this robot "
            "(recorded on another robot, or the poses in another frame?)")


def typical_length(robot: CableRobot) -> float:
    """About how long the robot's cables are (m): the median distance of its base anchors
    from their centre, for lengths measured at unknown poses."""
    b = robot.base_anchors
    return float(np.median(np.linalg.norm(b - b.mean(axis=0), axis=1)))
