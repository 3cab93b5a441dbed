"""The platform's lowest vibration frequency over a horizontal slice of the workspace: where
a robot on elastic or sagging cables is softest (:func:`cablesim.model.statics.static_analysis`
at every grid point)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from cablesim import checks
from cablesim.model import statics
from cablesim.model.geometry import Bounds
from cablesim.model.robot import CableRobot

__all__ = ["FrequencyMap", "lowest_frequency_map"]

NOT_HELD, UNSTABLE = "not held", "unstable"
"""Why a grid point has no frequency: its weight needs a negative tension (or a catenary
cannot carry it, or no rest pose is found), or its stiffness has a negative direction."""


@dataclass(frozen=True, eq=False)
class FrequencyMap:
    """The lowest eigenfrequency ``lowest_hz`` (len(y), len(x)) in Hz of the platform resting
    at each (x, y) of a slice at height ``z`` and orientation ``orientation`` (rad), NaN where
    ``reason`` (same shape) says why there is none (:data:`NOT_HELD`, :data:`UNSTABLE`; ""
    where there is one), and how the lowest mode moves there: ``lowest_translation`` the share
    of its kinetic energy in translation (1: a sway or bounce, 0: a pure rotation; exact for
    the 7-parameter model, whose mass matrix about the centre of mass is block-diagonal)."""

    robot: str
    x: np.ndarray
    y: np.ndarray
    z: float
    orientation: np.ndarray
    lowest_hz: np.ndarray
    reason: np.ndarray
    lowest_translation: np.ndarray

    def summary(self) -> dict:
        """The slice in numbers: how many points have a frequency, its range and where the
        softest point is."""
        found = np.isfinite(self.lowest_hz)
        out: dict = {"points": int(self.lowest_hz.size), "with_frequency": int(found.sum()),
                     "not_held": int((self.reason == NOT_HELD).sum()),
                     "unstable": int((self.reason == UNSTABLE).sum())}
        if found.any():
            values = self.lowest_hz[found]
            j, i = np.unravel_index(np.nanargmin(self.lowest_hz), self.lowest_hz.shape)
            out.update(lowest_hz_min=float(values.min()), lowest_hz_median=float(np.median(values)),
                       lowest_hz_max=float(values.max()),
                       softest_point_m=[float(self.x[i]), float(self.y[j]), float(self.z)])
        return out


def lowest_frequency_map(robot: CableRobot, bounds: Bounds, z: float,
                         orientation: ArrayLike = (0.0, 0.0, 0.0), resolution: int = 21,
                         progress: Callable[[float], None] | None = None) -> FrequencyMap:
    """The lowest vibration frequency of ``robot`` (every cable elastic or catenary) resting
    on its weight at each point of a ``resolution`` × ``resolution`` grid over the x and y
    ranges of ``bounds``, at height ``z`` (m) and ``orientation`` (rad). ``progress`` gets the
    fraction done after each row. ValueError for rigid cables or a bad grid."""
    statics.require_models(robot)
    theta = checks.finite_array("orientation", orientation)
    if theta.shape != (3,):
        raise ValueError(f"orientation must have 3 angles, got shape {theta.shape}")
    if not math.isfinite(z):
        raise ValueError(f"the slice's height must be finite, got {z!r}")
    if resolution < 2:
        raise ValueError(f"the slice needs at least 2 grid points per axis, got {resolution}")
    x = np.linspace(*bounds[0], resolution)
    y = np.linspace(*bounds[1], resolution)
    lowest = np.full((resolution, resolution), np.nan)
    translation = np.full((resolution, resolution), np.nan)
    reason = np.full((resolution, resolution), NOT_HELD, dtype=object)
    for j, yj in enumerate(y):
        for i, xi in enumerate(x):
            try:
                analysis = statics.static_analysis(robot, [xi, yj, z, *theta])
            except ValueError:  # not held, a catenary that cannot carry it, no rest pose
                continue
            modes = analysis.modes
            if not modes.eigenvalues[0] > 0:
                reason[j, i] = UNSTABLE
                continue
            reason[j, i] = ""
            lowest[j, i] = modes.frequencies_hz[0]
            shape = modes.shapes[:, 0]
            mass = robot.mass_matrix(analysis.equilibrium.q)
            # φᵀ M φ = 1: the translational block's share of the mode's kinetic energy
            translation[j, i] = float(shape[:3] @ mass[:3, :3] @ shape[:3])
        if progress is not None:
            progress((j + 1) / resolution)
    return FrequencyMap(robot.name, x, y, float(z), theta, lowest, reason.astype(str), translation)
