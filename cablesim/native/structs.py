"""The Python mirror of the closed loop's header (``cablesim/native/csrc/cablesim_loop.h``):
its codes and limits, its structs field by field, its functions' argument types, and the
check that holds the mirror to the library.

The library exports its side of the contract by name (``cs_constants``: the law, method,
sensor, estimator, event and failure codes, the limits and the thresholds; ``cs_layout``:
each struct's size and each field's byte offset). :func:`lib` compares both tables with
this module, :mod:`cablesim.failures` and :mod:`cablesim.checks` before it returns the
library, and refuses to run on any difference, naming the constant or field and both
values: a number changed on one side only cannot go unnoticed. Only :mod:`cablesim.native`
uses these structs; the rest of cablesim calls :mod:`cablesim.native.calls`.
"""

from __future__ import annotations

import ctypes
import functools
from collections.abc import Mapping
from ctypes import POINTER, c_char_p, c_double, c_int, c_int64, c_size_t, c_uint64, c_void_p
from typing import Any

from cablesim import checks, failures
from cablesim.native import compiled

MAX_CABLES = 64  # CS_MAX_CABLES
MAX_PARAMS = 10  # CS_MAX_PARAMS
MAX_PENDING = 4096  # CS_MAX_PENDING: samples on their way from sensor to controller
LAWS = {"inverse-dynamics": 0, "adaptive": 1, "slotine-li": 2, "pid": 3, "mpc": 4}
MPC_MAX_HORIZON = 50  # CS_MPC_MAX_HORIZON: control periods in model predictive control's horizon
MPC_MAX_VARIABLES = 160  # CS_MPC_MAX_VARIABLES: its QP's tensions, n · horizon
MODIFICATIONS = {"none": 0, "sigma": 1, "e": 2}  # the adaptive laws' leakage (docs/model.md)
SATURATIONS = {"freeze": 0, "deficit": 1}  # what a command the cables did not realise does to ρ̂
METHODS = {"exact": 0, "closed-form": 1, "qp": 2, "min-2-norm": 3, "min-1-norm": 4, "min-inf-norm": 5,
           "puncture": 6, "barycentre": 7}
BARYCENTRE_MAX_CABLES = 8  # CS_BARYCENTRE_MAX_CABLES: C's barycentre has a null space of at most 2 dimensions
SENSORS = {"ideal": 0, "pose": 1, "encoders": 2}
ESTIMATORS = {"observer": 0, "plant": 1}
EVENTS = {"payload": 0, "wrench": 1, "cable-break": 2}
CONTROLS = {"tension": 0, "length": 1}  # what a winch controls (cs_winches)
# What the statics of cables return (cs_solve_cable_end, cs_equilibrium)
STATICS = {"ok": 0, "bad-input": 1, "folded": 2, "unsolved": 3, "no-equilibrium": 4}
CATENARY_MAX_ITERATIONS = 60  # CS_CATENARY_MAX_ITERATIONS: Newton steps per start of a catenary solve
EQUILIBRIUM_MAX_ITERATIONS = 50  # CS_EQUILIBRIUM_MAX_ITERATIONS: Newton steps of an equilibrium solve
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
                ("min_mass", c_double), ("min_inertia_eigenvalue", c_double),
                ("modification", c_int64), ("leakage", c_double), ("dead_zone", c_double),
                ("saturation", c_int64), ("reference", _array(MAX_PARAMS)),
                ("composite", c_int64), ("filter_bandwidth", c_double), ("prediction_gain", c_double),
                ("observer_bandwidth", c_double),
                ("pid_kp", _array(MAX_CABLES)), ("pid_ki", _array(MAX_CABLES)),
                ("pid_kd", _array(MAX_CABLES)), ("pid_integral_limit", _array(MAX_CABLES)),
                ("mpc_horizon", c_int64), ("mpc_weights", _array(6)), ("mpc_null_space_weight", c_double)]


class Filter(ctypes.Structure):
    _fields_ = [("regressor", _array(6 * MAX_PARAMS)), ("wrench", _array(6)),
                ("momentum", _array(6 * MAX_PARAMS)), ("remainder", _array(6 * MAX_PARAMS)),
                ("tensions", _array(MAX_CABLES)), ("applied", _array(6)), ("samples", c_int64)]


class Winches(ctypes.Structure):
    _fields_ = [("control", c_int64), ("axial_stiffness", c_void_p), ("damping", c_void_p),
                ("compensation", c_void_p), ("radius", c_void_p), ("inertia", c_void_p),
                ("friction", c_void_p), ("bandwidth", c_void_p), ("torque_max", c_void_p),
                ("weight_per_metre", c_void_p), ("compensation_weight", c_void_p)]


class Plant(ctypes.Structure):
    _fields_ = [("robot", Robot), ("n_params", c_int64), ("params", c_void_p), ("saturation_min", c_void_p),
                ("saturation_max", c_void_p), ("time_constant", c_double), ("rate_limit", c_double),
                ("winches", Winches)]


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


RECORDED = ("q", "qd", "q_measured", "tensions", "applied", "estimate", "clamped", "feasible", "disturbance",
            "wound", "wound_rate")


class Record(ctypes.Structure):
    _fields_ = [(name, c_void_p) for name in RECORDED]


class Summary(ctypes.Structure):
    _fields_ = [("samples", c_int64), ("sum_position_sq", c_double), ("max_position", c_double),
                ("final_position", c_double), ("sum_orientation_sq", c_double),
                ("final_orientation", c_double), ("min_tension", c_double), ("max_tension", c_double),
                ("clamped_steps", c_int64), ("infeasible_steps", c_int64), ("frozen_steps", c_int64),
                ("final_estimate", _array(MAX_PARAMS)), ("stop_code", c_int64), ("stop_step", c_int64),
                ("stop_index", c_int64), ("stop_value", c_double), ("violations", c_int64),
                ("qp_fallbacks", c_int64)]


class Mpc(ctypes.Structure):
    """cs_mpc: model predictive control's last plan (the next QP's warm start) and workspace."""

    _fields_ = [("hessian", _array(MPC_MAX_VARIABLES**2)),
                ("work", _array(MPC_MAX_VARIABLES * (MPC_MAX_VARIABLES + 2))),
                ("gradient", _array(MPC_MAX_VARIABLES)), ("lower", _array(MPC_MAX_VARIABLES)),
                ("upper", _array(MPC_MAX_VARIABLES)), ("plan", _array(MPC_MAX_VARIABLES)),
                ("multipliers", _array(MPC_MAX_VARIABLES)), ("active", c_int64 * MPC_MAX_VARIABLES),
                ("planned", c_int64), ("iterations", c_int64), ("fallbacks", c_int64)]


class CableEnd(ctypes.Structure):
    _fields_ = [("force", _array(3)), ("direction", _array(3)), ("direction_base", _array(3)),
                ("tension_platform", c_double), ("tension_base", c_double), ("stiffness", _array(9)),
                ("axial", c_double), ("horizontal", c_double), ("vertical", c_double),
                ("flexibility", _array(4)), ("iterations", c_int64)]


class Statics(ctypes.Structure):
    _fields_ = [("robot", Robot), ("axial_stiffness", c_void_p), ("weight_per_metre", c_void_p),
                ("mass", c_double), ("centre", _array(3))]


STRUCTS: dict[str, type[ctypes.Structure]] = {
    "cs_robot": Robot, "cs_law": Law, "cs_filter": Filter, "cs_winches": Winches, "cs_plant": Plant,
    "cs_sensors": Sensors, "cs_event": Event, "cs_setup": Setup, "cs_record": Record, "cs_summary": Summary,
    "cs_limits": Limits, "cs_cable_end": CableEnd, "cs_statics": Statics, "cs_mpc": Mpc}

_P = c_void_p  # an array's data
_PROTOTYPES: dict[str, tuple[Any, list[Any]]] = {
    "cs_constants": (c_size_t, [POINTER(c_char_p), POINTER(c_double), c_size_t]),
    "cs_layout": (c_size_t, [POINTER(c_char_p), POINTER(c_size_t), c_size_t]),
    "cs_wrench": (c_int, [POINTER(Law), POINTER(Robot), _P, _P, _P, _P, _P]),
    "cs_command": (c_int, [POINTER(Law), POINTER(Robot), _P, _P, _P, _P, _P, _P, _P, _P]),
    "cs_estimate_rate": (c_int, [POINTER(Law), POINTER(Robot), _P, _P, _P, _P, _P, POINTER(Filter), _P]),
    "cs_project": (None, [POINTER(Law), _P]),
    "cs_update": (c_int, [POINTER(Law), POINTER(Robot), _P, _P, _P, _P, POINTER(Filter), _P, c_double]),
    "cs_estimate_rate_unrealised": (c_int, [POINTER(Law), POINTER(Robot), _P, _P, _P, _P, _P, _P,
                                            POINTER(Filter), _P]),
    "cs_update_unrealised": (c_int, [POINTER(Law), POINTER(Robot), _P, _P, _P, _P, _P, POINTER(Filter), _P,
                                     c_double]),
    "cs_filter_sample": (c_int, [POINTER(Law), POINTER(Robot), POINTER(Filter), _P, _P, _P, c_double]),
    "cs_disturbance_sample": (c_int, [POINTER(Law), POINTER(Robot), POINTER(Filter), _P, _P, _P, c_double,
                                      _P]),
    "cs_disturbance_hold": (c_int, [POINTER(Law), POINTER(Robot), POINTER(Filter), _P, _P]),
    "cs_command_compensated": (c_int, [POINTER(Law), POINTER(Robot), _P, _P, _P, _P, _P, _P, _P, _P, _P]),
    "cs_distribute": (c_int, [c_int64, c_int64, _P, _P, _P, _P, _P, c_double, _P, _P, _P, _P]),
    "cs_observer_gains": (None, [c_double, c_double, _P]),
    "cs_forward_kinematics": (c_int, [POINTER(Robot), _P, _P]),
    "cs_normal_numbers": (None, [c_uint64, c_int64, _P]),
    "cs_elastic_tensions": (c_int, [POINTER(Plant), _P, _P, _P, _P, _P, _P]),
    "cs_pid_lengths": (c_int, [POINTER(Law), POINTER(Robot), _P, _P, _P, _P, _P, _P, _P, _P, _P]),
    "cs_catenary_span": (None, [c_double, c_double, c_double, c_double, c_double, _P]),
    "cs_catenary_flexibility": (c_int, [c_double, c_double, c_double, c_double, c_double, _P]),
    "cs_catenary_solve": (c_int, [c_double, c_double, c_double, c_double, c_double, _P, _P,
                                  POINTER(c_int64)]),
    "cs_solve_cable_end": (c_int, [c_double, c_double, _P, _P, c_double, _P, POINTER(CableEnd)]),
    "cs_wound_length": (c_int, [c_double, c_double, _P, _P, _P, c_double, POINTER(c_double),
                                POINTER(c_double), POINTER(c_double)]),
    "cs_platform_statics": (c_int, [POINTER(Statics), _P, _P, _P, _P, _P, _P, _P, POINTER(c_int64)]),
    "cs_equilibrium": (c_int, [POINTER(Statics), _P, _P, _P, _P, POINTER(c_int64), POINTER(c_double),
                               POINTER(c_int64)]),
    "cs_boxqp": (c_int, [c_int64, _P, _P, _P, _P, _P, _P, _P, _P, _P]),
    "cs_mpc_command": (c_int, [POINTER(Law), POINTER(Robot), _P, _P, _P, c_int64, c_double, _P, _P,
                               POINTER(Mpc), _P, _P, _P]),
    "cs_run_new": (c_void_p, [POINTER(Setup)]),
    "cs_run_free": (None, [c_void_p]),
    "cs_run_steps": (c_int, [c_void_p, c_int64, _P, POINTER(Record), POINTER(Summary), _P]),
}


class ContractMismatch(RuntimeError):
    """The library and this mirror of its header disagree: running would give wrong numbers."""


@functools.cache
def lib() -> ctypes.CDLL:
    """The C library with the loop's prototypes set and its contract checked
    (:func:`check_contract`); raises compiled.CompilerNotFound without a C compiler."""
    library = compiled.library()
    for name, (result, arguments) in _PROTOTYPES.items():
        function = getattr(library, name)
        function.restype, function.argtypes = result, arguments
    check_contract(library)
    return library


def _table(function: Any, value_type: Any) -> dict[str, Any]:
    """One of the library's tables (cs_constants, cs_layout) as {name: value}."""
    count = function(None, None, 0)
    names, values = (c_char_p * count)(), (value_type * count)()
    function(names, values, count)
    return {name.decode(): value for name, value in zip(names, values, strict=True)}


def c_name(prefix: str, name: str) -> str:
    """C's name of a code: "inverse-dynamics" of LAWS is CS_INVERSE_DYNAMICS, "pose" of
    SENSORS (prefix "SENSOR_") CS_SENSOR_POSE."""
    return f"CS_{prefix}{name.upper().replace('-', '_')}"


def _c_enum(prefix: str, codes: dict[str, int], source: str) -> dict[str, tuple[float, str]]:
    return {c_name(prefix, name): (code, f"{source}[{name!r}]") for name, code in codes.items()}


FAILURE_CODES = ("OK", "NOT_FINITE", "TOO_FAR", "GIMBAL_LOCK", "STRUCTURE_SINGULAR", "ESTIMATE_SINGULAR",
                 "MEASUREMENT_FAILED", "LEFT_FRAME", "CABLE_LENGTH", "ORIENTATION_DIVERGED")


def python_constants() -> dict[str, tuple[float, str]]:
    """What Python holds for each of C's constants: {C name: (value, where in Python)},
    read now (not at import), so that the check sees the values the code runs with."""
    here = "cablesim.native.structs"
    return {
        "CS_MAX_CABLES": (MAX_CABLES, f"{here}.MAX_CABLES"),
        "CS_MAX_PARAMS": (MAX_PARAMS, f"{here}.MAX_PARAMS"),
        "CS_MAX_PENDING": (MAX_PENDING, f"{here}.MAX_PENDING"),
        "CS_BARYCENTRE_MAX_CABLES": (BARYCENTRE_MAX_CABLES, f"{here}.BARYCENTRE_MAX_CABLES"),
        "CS_MPC_MAX_HORIZON": (MPC_MAX_HORIZON, f"{here}.MPC_MAX_HORIZON"),
        "CS_MPC_MAX_VARIABLES": (MPC_MAX_VARIABLES, f"{here}.MPC_MAX_VARIABLES"),
        "CS_EULER_SINGULARITY_COS": (checks.EULER_SINGULARITY_COS, "cablesim.checks.EULER_SINGULARITY_COS"),
        "CS_DIVERGED_POSITION_ERROR_M": (checks.DIVERGED_POSITION_ERROR_M,
                                         "cablesim.checks.DIVERGED_POSITION_ERROR_M"),
        "CS_WRENCH_RTOL": (checks.WRENCH_RTOL, "cablesim.checks.WRENCH_RTOL"),
        "CS_EXACT_CONDITION_LIMIT": (checks.EXACT_CONDITION_LIMIT, "cablesim.checks.EXACT_CONDITION_LIMIT"),
        "CS_STATIONARY_STEP_RTOL": (checks.STATIONARY_STEP_RTOL, "cablesim.checks.STATIONARY_STEP_RTOL"),
        "CS_REDUCED_COST_RTOL": (checks.REDUCED_COST_RTOL, "cablesim.checks.REDUCED_COST_RTOL"),
        "CS_CATENARY_SPAN_RTOL": (checks.CATENARY_SPAN_RTOL, "cablesim.checks.CATENARY_SPAN_RTOL"),
        "CS_EQUILIBRIUM_WRENCH_RTOL": (checks.EQUILIBRIUM_WRENCH_RTOL,
                                       "cablesim.checks.EQUILIBRIUM_WRENCH_RTOL"),
        "CS_CATENARY_MAX_ITERATIONS": (CATENARY_MAX_ITERATIONS, f"{here}.CATENARY_MAX_ITERATIONS"),
        "CS_EQUILIBRIUM_MAX_ITERATIONS": (EQUILIBRIUM_MAX_ITERATIONS, f"{here}.EQUILIBRIUM_MAX_ITERATIONS"),
        **_c_enum("STATICS_", STATICS, f"{here}.STATICS"),
        **_c_enum("", LAWS, f"{here}.LAWS"),
        **_c_enum("MODIFICATION_", MODIFICATIONS, f"{here}.MODIFICATIONS"),
        **_c_enum("SATURATION_", SATURATIONS, f"{here}.SATURATIONS"),
        **_c_enum("", METHODS, f"{here}.METHODS"),
        **_c_enum("SENSOR_", SENSORS, f"{here}.SENSORS"),
        **_c_enum("ESTIMATOR_", ESTIMATORS, f"{here}.ESTIMATORS"),
        **_c_enum("EVENT_", EVENTS, f"{here}.EVENTS"),
        **_c_enum("CONTROL_", CONTROLS, f"{here}.CONTROLS"),
        **{f"CS_{name}": (getattr(failures, name), f"cablesim.failures.{name}") for name in FAILURE_CODES},
    }


def python_layout(structs: dict[str, type[ctypes.Structure]] = STRUCTS) -> dict[str, tuple[int, str]]:
    """Each mirrored struct's size and each field's byte offset, named as cs_layout names
    them (a field named after a Python keyword drops its trailing underscore: lambda_ is
    C's lambda): {name: (bytes, where in Python)}."""
    layout = {}
    for name, struct in structs.items():
        layout[name] = (ctypes.sizeof(struct), f"the size of {struct.__name__}")
        for field, *_ in struct._fields_:
            offset = getattr(struct, field).offset
            layout[f"{name}.{field.rstrip('_')}"] = (offset, f"the offset of {struct.__name__}.{field}")
    return layout


def _shown(value: float) -> str:
    return repr(int(value)) if float(value).is_integer() else repr(float(value))


def _differences(exported: Mapping[str, float], python: Mapping[str, tuple[float, str]]) -> list[str]:
    found = [f"{name} is {_shown(exported[name])} in C but {_shown(value)} in Python ({where})"
             for name, (value, where) in python.items() if name in exported and exported[name] != value]
    found += [f"{name} is {_shown(value)} in Python ({where}) but the library has no {name}"
              for name, (value, where) in python.items() if name not in exported]
    found += [f"{name} is {_shown(exported[name])} in C but has no counterpart in Python"
              for name in exported if name not in python]
    return found


def check_contract(library: ctypes.CDLL, structs: dict[str, type[ctypes.Structure]] = STRUCTS) -> None:
    """ContractMismatch naming every constant, struct size and field offset on which the
    library and the Python side differ (or that only one side has), with both values."""
    found = (_differences(_table(library.cs_constants, c_double), python_constants())
             + _differences(_table(library.cs_layout, c_size_t), python_layout(structs)))
    if found:
        raise ContractMismatch(
            "cablesim's C library and its Python mirror disagree, so the loop will not run:\n"
            + "\n".join(f"  - {problem}" for problem in found)
            + "\nmake both sides agree: cablesim/native/csrc (cablesim_loop.h, contract.c) and "
            "cablesim/native/structs.py, cablesim/checks.py, cablesim/failures.py")
