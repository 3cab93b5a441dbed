"""The C side of the controllers and the loop (``cablesim/native/csrc/cablesim_loop.h``) through
ctypes: the structs mirrored field by field (their sizes checked against C's when the
library loads), the functions with their argument types, and the builders that fill the
structs from cablesim's objects.

A struct holds raw pointers into NumPy arrays; each builder returns the struct with the
arrays it points to (:class:`Bound`), which must stay alive as long as the struct is used.
"""

from __future__ import annotations

import ctypes
import functools
from ctypes import POINTER, c_char_p, c_double, c_int, c_int64, c_size_t, c_uint64, c_void_p
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from cablesim.checks import BOUND_RTOL
from cablesim.native import compiled

if TYPE_CHECKING:  # the builders read a robot's arrays; native sits below the model
    from cablesim.model.robot import CableRobot

MAX_CABLES = 64  # CS_MAX_CABLES
MAX_PARAMS = 10  # CS_MAX_PARAMS
MAX_PENDING = 4096  # samples on their way from sensor to controller (loop.c)
LAWS = {"inverse-dynamics": 0, "adaptive": 1, "slotine-li": 2}
METHODS = {"exact": 0, "closed-form": 1, "qp": 2}
SENSORS = {"ideal": 0, "pose": 1, "encoders": 2}
ESTIMATORS = {"observer": 0, "plant": 1}
PAYLOAD, WRENCH, CABLE_BREAK = 0, 1, 2
NEVER = 2**62  # a step no run reaches


def _array(size: int) -> Any:
    return c_double * size


class Robot(ctypes.Structure):
    _fields_ = [("n", c_int64), ("platform_anchors", c_void_p), ("base_anchors", c_void_p),
                ("pulleys", c_void_p), ("tension_min", c_void_p), ("tension_max", c_void_p),
                ("gravity", c_double),
                ("method", c_int64), ("bound_tol", c_double)]


class Law(ctypes.Structure):
    _fields_ = [("kind", c_int64), ("n_params", c_int64), ("kp", _array(6)), ("kd", _array(6)),
                ("bt_p", _array(72)), ("gamma_inv", _array(MAX_PARAMS)), ("lambda_", _array(6)),
                ("slotine_kd", _array(6)),
                ("min_mass", c_double), ("min_inertia_eigenvalue", c_double)]


class Plant(ctypes.Structure):
    _fields_ = [("robot", Robot), ("n_params", c_int64), ("params", c_void_p), ("saturation_min", c_void_p),
                ("saturation_max", c_void_p), ("time_constant", c_double), ("rate_limit", c_double)]


class Sensors(ctypes.Structure):
    _fields_ = [("kind", c_int64), ("period_steps", c_int64), ("latency_steps", c_int64),
                ("estimator", c_int64), ("pose_noise_std", _array(6)), ("resolution", c_double),
                ("length_noise_std", c_double), ("length_offsets", c_void_p), ("bandwidth", c_double)]


class Event(ctypes.Structure):
    _fields_ = [("kind", c_int64), ("step", c_int64), ("end_step", c_int64), ("cable", c_int64),
                ("detected_step", c_int64), ("params", _array(MAX_PARAMS)), ("wrench", _array(6)),
                ("frequency", c_double), ("phase", c_double), ("time", c_double)]


class Limits(ctypes.Structure):
    _fields_ = [("frame", c_void_p), ("length_min", c_void_p), ("length_max", c_void_p),
                ("max_orientation_error", c_double), ("keep_going", c_int64)]


class Setup(ctypes.Structure):
    _fields_ = [("plant", Plant), ("model", Robot), ("law", Law), ("sensors", Sensors),
                ("events", c_void_p), ("n_events", c_int64), ("control_period_steps", c_int64),
                ("steps", c_int64), ("dt", c_double), ("seed", c_uint64), ("q0", c_void_p),
                ("qd0", c_void_p), ("estimate0", c_void_p), ("limits", Limits)]


RECORDED = ("q", "qd", "q_measured", "tensions", "applied", "estimate", "clamped", "feasible")


class Record(ctypes.Structure):
    _fields_ = [(name, c_void_p) for name in RECORDED]


class Summary(ctypes.Structure):
    _fields_ = [("samples", c_int64), ("sum_position_sq", c_double), ("max_position", c_double),
                ("final_position", c_double), ("sum_orientation_sq", c_double),
                ("final_orientation", c_double), ("min_tension", c_double), ("max_tension", c_double),
                ("clamped_steps", c_int64), ("infeasible_steps", c_int64), ("frozen_steps", c_int64),
                ("final_estimate", _array(MAX_PARAMS)), ("stop_code", c_int64), ("stop_step", c_int64),
                ("stop_index", c_int64), ("stop_value", c_double), ("violations", c_int64)]


STRUCTS = {"cs_robot": Robot, "cs_law": Law, "cs_plant": Plant, "cs_sensors": Sensors, "cs_event": Event,
           "cs_setup": Setup, "cs_record": Record, "cs_summary": Summary, "cs_limits": Limits}

_P = c_void_p  # an array's data
_PROTOTYPES: dict[str, tuple[Any, list[Any]]] = {
    "cs_struct_size": (c_size_t, [c_char_p]),
    "cs_wrench": (c_int, [POINTER(Law), POINTER(Robot), _P, _P, _P, _P, _P]),
    "cs_command": (c_int, [POINTER(Law), POINTER(Robot), _P, _P, _P, _P, _P, _P, _P, _P]),
    "cs_estimate_rate": (c_int, [POINTER(Law), POINTER(Robot), _P, _P, _P, _P, _P, _P]),
    "cs_project": (None, [POINTER(Law), _P]),
    "cs_update": (c_int, [POINTER(Law), POINTER(Robot), _P, _P, _P, _P, _P, c_double]),
    "cs_distribute": (c_int, [c_int64, c_int64, _P, _P, _P, _P, c_double, _P, _P, _P, _P]),
    "cs_plant_acceleration": (c_int, [POINTER(Plant), _P, _P, _P, _P, _P, _P]),
    "cs_plant_step": (c_int, [POINTER(Plant), _P, _P, _P, c_double]),
    "cs_observer_gains": (None, [c_double, c_double, _P]),
    "cs_forward_kinematics": (c_int, [POINTER(Robot), _P, _P]),
    "cs_normal_numbers": (None, [c_uint64, c_int64, _P]),
    "cs_run_new": (c_void_p, [POINTER(Setup)]),
    "cs_run_free": (None, [c_void_p]),
    "cs_run_steps": (c_int, [c_void_p, c_int64, _P, POINTER(Record), POINTER(Summary), _P]),
}


@functools.cache
def lib() -> ctypes.CDLL:
    """The C library with the loop's prototypes set; raises compiled.CompilerNotFound
    without a C compiler."""
    library = compiled.library()
    for name, (result, arguments) in _PROTOTYPES.items():
        function = getattr(library, name)
        function.restype, function.argtypes = result, arguments
    for name, struct in STRUCTS.items():
        size = library.cs_struct_size(name.encode())
        if size != ctypes.sizeof(struct):
            raise RuntimeError(f"{name} is {size} bytes in C but {ctypes.sizeof(struct)} in "
                               "cablesim/native/closed_loop.py: the mirror has drifted from cablesim_loop.h")
    return library


def pointer(array: np.ndarray | None) -> int | None:
    """The address of a C-contiguous array's data (None for NULL)."""
    return None if array is None else array.ctypes.data


def vector(values: Any, size: int | None = None) -> np.ndarray:
    array = np.ascontiguousarray(values, dtype=float)
    if size is not None and array.shape != (size,):
        raise ValueError(f"expected {size} numbers, got shape {array.shape}")
    return array


@dataclass
class Bound:
    """A struct and the arrays its pointers refer to."""

    struct: Any
    keep: list[np.ndarray] = field(default_factory=list)

    def hold(self, array: np.ndarray) -> int:
        self.keep.append(array)
        return array.ctypes.data


def bound_tolerance(lower: np.ndarray, upper: np.ndarray) -> float:
    """cablesim.tensions.distribute's tolerance on the tension limits."""
    return BOUND_RTOL * max(float(upper.max()), -float(lower.min()))


def robot(model: CableRobot) -> Bound:
    """cs_robot of a robot: its geometry, tension limits and distribution method."""
    if model.n_cables > MAX_CABLES:
        raise ValueError(f"the C loop runs robots of up to {MAX_CABLES} cables, this one has "
                         f"{model.n_cables}")
    bound = Bound(Robot())
    s = bound.struct
    lower, upper = vector(model.tension_min), vector(model.tension_max)
    s.n = model.n_cables
    s.platform_anchors = bound.hold(np.ascontiguousarray(model.platform_anchors, dtype=float))
    s.base_anchors = bound.hold(np.ascontiguousarray(model.base_anchors, dtype=float))
    if model.has_pulleys:  # [axis, radius] per cable, radius 0 for a point anchor, as CableRobot has them
        s.pulleys = bound.hold(np.ascontiguousarray(np.column_stack([model.pulley_axes, model.pulley_radii]),
                                                    dtype=float))
    s.tension_min, s.tension_max = bound.hold(lower), bound.hold(upper)
    s.gravity = model.gravity
    s.method = METHODS[model.tension_method]
    s.bound_tol = bound_tolerance(lower, upper)  # inf without upper limits: only "exact" allows that
    return bound


def law(kind: str, gains: Any, bt_p: np.ndarray | None, n_params: int = 7) -> Law:
    """cs_law of a law by name, its ControlGains, (the paper's law) Bᵀ P_L, and the size of
    its estimate (7 or 10, the parameter model)."""
    s = Law()
    s.kind, s.n_params = LAWS[kind], n_params
    s.kp[:], s.kd[:] = vector(gains.kp, 6), vector(gains.kd, 6)
    s.bt_p[:] = np.zeros(72) if bt_p is None else np.ascontiguousarray(bt_p, dtype=float).ravel()
    rates = vector(gains.gamma_inv)
    s.gamma_inv[:rates.size] = rates
    s.lambda_[:], s.slotine_kd[:] = vector(gains.slotine_lambda, 6), vector(gains.slotine_kd, 6)
    s.min_mass, s.min_inertia_eigenvalue = float(gains.min_mass), float(gains.min_inertia_eigenvalue)
    return s
