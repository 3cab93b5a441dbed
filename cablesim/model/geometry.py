"""The robot's frame as numbers: its workspace box, its size, and angles as a person types
them. One definition each, used by kinematics, the plant's limits, calibration and the
workspace analysis."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from cablesim.model.robot import CableRobot


def readable_degrees(radians: float) -> float:
    """Degrees that read back (``math.radians``) as exactly ``radians``, the shortest such
    decimal near ``math.degrees(radians)`` (5.0, not 5.000000000000001)."""
    guess = math.degrees(radians)
    candidates, below, above = [guess], guess, guess
    for _ in range(4):
        below, above = math.nextafter(below, -math.inf), math.nextafter(above, math.inf)
        candidates += [below, above]
    exact = [c for c in candidates if math.radians(c) == radians]
    return min(exact, key=lambda c: len(repr(c))) if exact else guess


# -------------------------------------------------------------------------- grids
Bounds = tuple[tuple[float, float], tuple[float, float], tuple[float, float]]


def default_bounds(robot: CableRobot) -> Bounds:
    """((x0, x1), (y0, y1), (z0, z1)): the base anchors' bounding box in x and y, and in z
    from min(0, lowest base anchor) (the floor) to the highest base anchor; never empty."""
    return anchor_bounds(robot.base_anchors)


def anchor_bounds(base_anchors: np.ndarray) -> Bounds:
    """:func:`default_bounds` of a robot with these base anchors (n, 3)."""
    b = np.asarray(base_anchors, dtype=float)
    low, high = b.min(axis=0), b.max(axis=0)
    # Anchors all in one vertical plane leave an axis without extent: give it the largest.
    flat = high[:2] - low[:2] <= 0
    half = 0.5 * max(float(np.max(high - low)), 1.0)
    low[:2], high[:2] = np.where(flat, low[:2] - half, low[:2]), np.where(flat, high[:2] + half, high[:2])
    z_low = min(0.0, float(low[2]))
    if z_low >= high[2]:  # every anchor on or below the floor: take as deep as wide
        z_low = float(high[2]) - float(max(high[0] - low[0], high[1] - low[1]))
    return ((float(low[0]), float(high[0])), (float(low[1]), float(high[1])),
            (z_low, float(high[2])))


def robot_size(base_anchors: np.ndarray) -> float:
    """The robot's size (m): the diagonal of its frame, the box of its base anchors down to the floor."""
    low = np.minimum(base_anchors.min(axis=0), [np.inf, np.inf, 0.0])
    return float(np.linalg.norm(base_anchors.max(axis=0) - low))
