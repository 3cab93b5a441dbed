"""Input checks shared by the runtime: every bad input becomes a ValueError that names
the argument, what it was and what was expected, before NumPy sees it."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from cablesim.parameters import MODELS

# |cos θ2| below this: P(Θ) (eq. 5) is singular to working precision (gimbal lock).
EULER_SINGULARITY_COS = 1e-6


def finite_array(name: str, value: ArrayLike) -> np.ndarray:
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{name} must be an array of numbers, got {value!r}") from error
    if not np.all(np.isfinite(array)):
        bad = np.argwhere(~np.isfinite(array))[0]
        where = f" at index {tuple(int(i) for i in bad)}" if array.ndim else ""
        raise ValueError(f"{name} must be finite, but has {array[tuple(bad)]}{where}")
    return array


def vector_or_batch(name: str, value: ArrayLike, size: int, what: str) -> np.ndarray:
    """A (size,) vector or an (N, size) batch of them."""
    array = finite_array(name, value)
    if array.ndim not in (1, 2) or array.shape[-1] != size:
        raise ValueError(
            f"{name} must have shape ({size},) or (N, {size}) ({what}), got shape {array.shape}"
        )
    return array


def same_batch(names: tuple[str, ...], arrays: tuple[np.ndarray, ...]) -> None:
    shapes = [a.shape for a in arrays]
    if len({a.ndim for a in arrays}) > 1 or len({s[0] for s in shapes if len(s) == 2}) > 1:
        listing = ", ".join(f"{n} {s}" for n, s in zip(names, shapes, strict=True))
        raise ValueError(f"{', '.join(names)} must all be single states or batches of one size: {listing}")


def anchors(name: str, value: ArrayLike) -> np.ndarray:
    array = finite_array(name, value)
    if array.ndim != 2 or array.shape[1] != 3:
        raise ValueError(f"{name} must have shape (n, 3), one row per cable, got shape {array.shape}")
    return array


def params(name: str, value: ArrayLike, size: int | None = None) -> np.ndarray:
    """One ρ of the parameter model of ``size`` entries, or of either model (7 or 10) when
    ``size`` is None."""
    array = finite_array(name, value)
    allowed = [m for m in MODELS.values() if size is None or m.size == size]
    if array.ndim != 1 or array.shape[0] not in [m.size for m in allowed]:
        listing = " or ".join(f"({m.size},): [{', '.join(m.names)}]" for m in allowed)
        raise ValueError(f"{name} must have shape {listing}, got shape {array.shape}")
    return array


def away_from_euler_singularity(q: np.ndarray) -> None:
    """P(Θ) is singular where cos θ2 = 0; M and the generalised K lose rank there."""
    cos_theta2 = np.abs(np.cos(q[..., 4]))
    if np.any(cos_theta2 < EULER_SINGULARITY_COS):
        index = int(np.argmin(cos_theta2))
        theta2 = float(np.ravel(q[..., 4])[index])
        where = f" (state {index} of the batch)" if q.ndim == 2 else ""
        raise ValueError(
            f"q[4] = θ2 = {theta2:.6g} rad{where} is at the Euler-angle singularity "
            f"cos θ2 = 0 (θ2 = ±{math.pi / 2:.6g}), where P(Θ) of eq. 5 is singular; "
            "keep |θ2| < π/2 or re-orient the body frame"
        )
