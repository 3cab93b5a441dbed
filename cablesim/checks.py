"""Input checks shared by the runtime: every bad input becomes a ValueError (a TypeError for
a value of the wrong kind) that names the argument, what it was and what was expected,
before NumPy sees it.

The same checks serve the Python API and the robot files: each takes the name to report,
so a file's problem reads ``platform.inertia`` where the API's reads ``params[1:7]``.
"""

from __future__ import annotations

import math
import reprlib
import sys
from collections.abc import Iterable
from typing import Final

import numpy as np
from numpy.typing import ArrayLike

_FLOAT = np.dtype(np.float64)

# ------------------------------------------------------ numerical thresholds, once
# The C loop holds its copies of those it uses to these when it loads
# (cablesim.native.structs.check_contract).
BOUND_RTOL: Final = 1e-10
"""Bound violation accepted, relative to the largest bound magnitude (:func:`bound_tolerance`)."""
WRENCH_RTOL: Final = 1e-9
"""Relative backward error ``||K u - w|| / (||w|| + ||K||_F ||u||)`` accepted as meeting ``w``."""
PATH_STEP_RTOL: Final = 1e-12
"""Consecutive samples of a path closer than this times its length are one pose (a hold):
the retimer drops them from the spline it lays over the path (cablesim.planning.retime)."""
EXACT_CONDITION_LIMIT: Final = 1e10
"""1-norm condition number of a structure matrix above which it counts as singular
(cablesim.tensions.distribute)."""
STATIONARY_STEP_RTOL: Final = 1e-12
"""Forward kinematics is stationary when its step is below this times (1 + max |q|)
(cablesim.model.kinematics)."""
REDUCED_COST_RTOL: Final = 1e-9
"""A reduced cost (or a ceiling's multiplier) of ``"min-1-norm"``'s and ``"min-inf-norm"``'s
linear programs counts as zero within this times the size of its terms, ``1 + sum |terms|``
(the costs are 1): it decides the optimal face of their second stage
(cablesim.tensions.distribute)."""
TENSIONS_ABOVE_WEIGHT: Final = 100.0
"""Home tensions above this many platform weights are set by the tension limits, not the
load (issue 20: SEGESTA's 125 g platform on kilonewtons under closed-form): ``check`` warns,
and the CASPR importer chooses ``"min-2-norm"`` above a floor instead."""
EULER_SINGULARITY_COS: Final = 1e-6
"""|cos θ2| below this: P(Θ) (eq. 5) is singular to working precision (gimbal lock)."""
PATH_SINGULAR_RATIO: Final = 1e-6
"""A desired path along which the structure matrix's singular values span less than this
ratio is refused before a run (cablesim.sim.simulator.check_trajectory): a margin, well
before the exact tension solve calls K singular (cablesim.tensions.distribute), where the
tensions a controller would ask for are already out of any winch's reach."""
CATENARY_SPAN_RTOL: Final = 1e-13
"""An elastic catenary's end forces (H, V) are solved when its span (x, z) is met to this
times (chord + unstretched length) (cablesim.model.cables)."""
EQUILIBRIUM_WRENCH_RTOL: Final = 1e-10
"""A static equilibrium is found when the net generalised force is below this times the
platform's weight plus the largest cable force, in N and N·m (cablesim.model.statics)."""
DIVERGED_POSITION_ERROR_M: Final = 10.0
"""A tracking error this large is no longer tracking: the run stops and says so."""
DIVERGED_ORIENTATION_ERROR_DEG: Final = 90.0
"""An orientation error |Θ − Θ_d| this large has turned the platform over: the run diverged
(the default of the run's limits)."""


def bound_tolerance(lower: Iterable[float], upper: Iterable[float]) -> float:
    """How far (N) tensions may lie outside the bounds ``lower <= upper`` (one per cable)
    and count as within them: BOUND_RTOL × max(|lower|, |upper|) over all cables' finite
    bounds (an unbounded limit, inf, has no size a tolerance could be relative to). Lists are
    the fast case."""
    largest = max(max(upper), -min(lower))  # max(|lower|, |upper|), as lower <= upper
    if largest == math.inf:
        largest = max([-min(lower), max(lower), *(b for b in upper if b < math.inf)])
    return BOUND_RTOL * float(largest) if largest < math.inf else 0.0


# The largest finite float: the default limit of the checks, which then refuse only NaN
# and inf. Computations (poses, velocities, wrenches) take any finite numbers and overflow
# to inf as IEEE arithmetic does, which is how the simulation engines detect a blow-up.
FINITE = sys.float_info.max

# What describes a robot (in its file or its constructor) must stay within these: beyond
# them the numbers are typing errors, and their products overflow before a run starts.
MAX_LENGTH_M = 1e6  # anchors, trajectory positions
MAX_MASS_KG = 1e9
MAX_INERTIA_KG_M2 = MAX_MASS_KG * MAX_LENGTH_M**2
MAX_GRAVITY = 1e3  # m/s²
MAX_FORCE_N = 1e15  # tension limits, wrench box (N and N·m)
# Principal moments of a rigid body satisfy I1 + I2 ≥ I3 (and permutations); equality is a
# flat plate. Violations within this fraction of the largest moment are rounding.
TRIANGLE_RTOL = 1e-6

_short = reprlib.Repr()
_short.maxlist = _short.maxtuple = 8
_short.maxstring = _short.maxother = 60


def short(value: object) -> str:
    """A repr that stays one line long, for error messages."""
    return _short.repr(value)


def finite_array(name: str, value: ArrayLike, limit: float = FINITE) -> np.ndarray:
    """``value`` as a float array whose entries are finite and within ±``limit``."""
    if isinstance(value, str | bytes):
        raise TypeError(f"{name} must be a number or an array of numbers, got the text {short(value)}")
    try:
        array = np.asarray(value)
    except (TypeError, ValueError) as error:  # ragged nesting
        raise ValueError(f"{name} must be an array of numbers, got {short(value)}") from error
    if array.dtype.kind not in "iuf":
        raise TypeError(f"{name} must be a number or an array of numbers, got {short(value)}")
    array = array.astype(float, copy=False)
    if limit == FINITE and array.size > 64:  # a batch: a sum of finite numbers is finite unless
        with np.errstate(over="ignore", invalid="ignore"):  # it overflows (then the full test);
            # no temporary array, half the time of max(abs); one flat reduction, not a 2-D sum
            total = float(np.add.reduce(array.reshape(-1)))
        if math.isfinite(total):
            return array
    if array.size and not np.max(np.abs(array)) <= limit:  # one pass; NaN fails the test too
        magnitude = np.abs(array)
        bad = np.argwhere(~(magnitude <= limit))[0]
        where = f" at index {tuple(int(i) for i in bad)}" if array.ndim else ""
        found = array[tuple(bad)]
        if not math.isfinite(found):
            raise ValueError(f"{name} must be finite, but has {found}{where}")
        raise ValueError(f"{name} must be within ±{limit:g}, but has {found:g}{where}")
    return array


def finite_scalar(name: str, value: object, limit: float = FINITE) -> float:
    """One finite number within ±``limit``."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        if not (isinstance(value, np.ndarray) and value.shape == () and value.dtype.kind in "iuf"):
            raise TypeError(f"{name} must be a number, got {short(value)}")
    return float(finite_array(name, value, limit))


def in_range(name: str, value: ArrayLike, low: float, high: float, *, open_low: bool = False,
             open_high: bool = False, unit: str = "") -> np.ndarray:
    """``value`` (a number or an array) with every entry in [low, high]; ``open_low`` and
    ``open_high`` exclude the ends. ``high`` may be inf."""
    array = np.asarray(value, dtype=float)
    below = array <= low if open_low else array < low
    above = array >= high if open_high else array > high
    outside = below | above
    if np.any(outside):
        bad = np.argwhere(outside)[0] if array.ndim else ()
        where = f"[{', '.join(str(int(i)) for i in bad)}]" if array.ndim else ""
        found = float(array[tuple(bad)])
        interval = f"{'(' if open_low else '['}{low:g}, {high:g}{')' if open_high else ']'}"
        unit = f" {unit}" if unit else ""
        raise ValueError(f"{name}{where} must be in {interval}{unit}, got {found:g}{unit}")
    return array


def vector_or_batch(name: str, value: ArrayLike, size: int, what: str) -> np.ndarray:
    """A (size,) vector or an (N, size) batch of them."""
    # The common case in a control loop, in well under a microsecond: one float vector.
    # A sum of finite numbers is finite unless it overflows, when the full check decides.
    if (type(value) is np.ndarray and value.shape == (size,) and value.dtype == _FLOAT
            and math.isfinite(sum(value.tolist()))):
        return value
    array = finite_array(name, value)
    if array.ndim not in (1, 2) or array.shape[-1] != size:
        raise ValueError(
            f"{name} must have shape ({size},) or (N, {size}) ({what}), got shape {array.shape}"
        )
    return array


def vector(name: str, value: ArrayLike, size: int, what: str, limit: float = FINITE
           ) -> np.ndarray:
    """A single (size,) vector."""
    if (limit == FINITE and type(value) is np.ndarray and value.shape == (size,)
            and value.dtype == _FLOAT and math.isfinite(sum(value.tolist()))):
        return value  # as in vector_or_batch: the common case in one pass
    array = finite_array(name, value, limit)
    if array.shape != (size,):
        raise ValueError(f"{name} must have shape ({size},) ({what}), got shape {array.shape}")
    return array


def same_batch(names: tuple[str, ...], arrays: tuple[np.ndarray, ...]) -> None:
    shapes = [a.shape for a in arrays]
    if len({a.ndim for a in arrays}) > 1 or len({s[0] for s in shapes if len(s) == 2}) > 1:
        listing = ", ".join(f"{n} {s}" for n, s in zip(names, shapes, strict=True))
        raise ValueError(f"{', '.join(names)} must all be single states or batches of one size: {listing}")


def anchors(name: str, value: ArrayLike) -> np.ndarray:
    array = finite_array(name, value, MAX_LENGTH_M)
    if array.ndim != 2 or array.shape[1] != 3:
        raise ValueError(f"{name} must have shape (n, 3), one row per cable, got shape {array.shape}")
    return array


def coincident_cables(a: np.ndarray, b: np.ndarray) -> tuple[int, int] | None:
    """The first two cables with the same platform and base anchors (one cable twice), if any."""
    pairs = np.hstack([a, b])
    for i in range(len(pairs)):
        same = np.flatnonzero(np.all(np.abs(pairs[i + 1:] - pairs[i]) < 1e-12, axis=1))
        if same.size:
            return i, i + 1 + int(same[0])
    return None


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
