"""Property-based fuzzing of the Python API's arguments.

Each example takes a valid call (the robot's constructor, its methods, the tension
distribution, a controller's constructor and gains, ``command`` and ``update``) and
replaces one argument by a mutation of it: a NaN or an infinity in one entry, the whole
scaled, one entry set to any float, another shape, another type, or the same values as a
plain list. The call must either succeed or raise a ValueError or TypeError whose message
names the argument; NaN, a value of the wrong type, a non-positive time step must be
refused. Anything else fails: another exception, a warning (pytest turns them into
errors), a NaN that is accepted.

Computations take any finite numbers and overflow to inf as IEEE arithmetic does (or, in
the single-state kernels' Python floats, raise OverflowError; that is how the simulation
engines see a blow-up), so for magnitudes no robot has (beyond ABSURD, or below its
inverse) floating-point overflow is not counted as a failure; within that range it is.

Example counts come from the hypothesis profile of tests/conftest.py.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import inspect
import math
import re
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from hypothesis import event, given
from hypothesis import strategies as st

from cablesim.control.laws import LAW_CLASSES, make_controller, project_estimate
from cablesim.io import robot_file
from cablesim.model.parameters import about_reference_point
from cablesim.model.robot import CableRobot
from cablesim.model.trajectories import PaperTrajectory
from cablesim.sim import scenario
from cablesim.tensions import distribute
from cablesim.tensions.distribute import distribute_tensions, distribute_tensions_batch

SIX = robot_file.load("default")
EIGHT = robot_file.load("suspended8")
HOME = SIX.trajectory.evaluate(0.0)[0]
HOME8 = EIGHT.trajectory.evaluate(0.0)[0]
ZERO = np.zeros(6)


def _robot_arguments(cfg: scenario.RobotConfig) -> dict[str, Any]:
    robot = cfg.robot
    return dict(platform_anchors=robot.platform_anchors, base_anchors=robot.base_anchors,
                params=robot.params, gravity=robot.gravity, tension_min=robot.tension_min[0],
                tension_max=robot.tension_max, tension_method=robot.tension_method, name=robot.name)


def _method(cfg: scenario.RobotConfig, name: str) -> Callable[..., Any]:
    return getattr(cfg.robot, name)


K8 = EIGHT.robot.structure_matrix(HOME8)
W8 = EIGHT.robot.gravity_vector(HOME8)
K6 = SIX.robot.structure_matrix(HOME)
W6 = SIX.robot.gravity_vector(HOME)
QDD = np.array([0.1, -0.2, 0.3, 0.05, -0.02, 0.01])

# name -> (the call, its valid keyword arguments)
CONSTRUCTORS = {
    "CableRobot(6)": (CableRobot, _robot_arguments(SIX)),
    "CableRobot(8)": (CableRobot, _robot_arguments(EIGHT)),
}
METHODS = {
    f"{method}({cfg.robot.n_cables})": (_method(cfg, method), {k: v for k, v in args.items() if k in keep})
    for cfg, home in ((SIX, HOME), (EIGHT, HOME8))
    for args in [dict(q=home, qd=QDD, qdd=QDD, qd_ref=QDD, qdd_ref=QDD, params=cfg.robot.params,
                      tensions=np.full(cfg.robot.n_cables, 30.0))]
    for method, keep in {
        "rotation_matrix": ("q",), "cable_lengths": ("q",), "structure_matrix": ("q",),
        "newton_euler_structure_matrix": ("q",), "mass_matrix": ("q", "params"),
        "coriolis_vector": ("q", "qd", "params"), "coriolis_matrix": ("q", "qd", "params"),
        "gravity_vector": ("q", "params"), "regressor": ("q", "qd", "qdd"),
        "slotine_li_regressor": ("q", "qd", "qd_ref", "qdd_ref"),
        "mechanical_energy": ("q", "qd", "params"), "forward_dynamics": ("q", "qd", "tensions", "params"),
        "inverse_dynamics": ("q", "qd", "qdd", "params"),
    }.items()
}
DISTRIBUTIONS = {
    "distribute_tensions(closed-form)": (distribute_tensions, dict(K=K8, wrench=W8, lower=2.0, upper=500.0,
                                                                  method="closed-form")),
    "distribute_tensions(qp)": (distribute_tensions, dict(K=K8, wrench=W8, lower=np.full(8, 2.0),
                                                          upper=np.full(8, 500.0), method="qp")),
    "distribute_tensions(exact)": (distribute_tensions, dict(K=K6, wrench=W6, lower=0.0, upper=1000.0,
                                                             method="exact")),
    "distribute_tensions(exact, a limit per cable)": (distribute_tensions, dict(
        K=K6, wrench=W6, lower=np.linspace(0.0, 5.0, 6), upper=np.linspace(900.0, 1000.0, 6),
        method="exact")),
    "distribute_tensions_batch": (distribute_tensions_batch, dict(K=np.stack([K8, K8 * 1.01]),
                                                                  wrench=np.stack([W8, W8]), lower=2.0,
                                                                  upper=500.0, method="closed-form")),
}
LAWS = ("inverse-dynamics", "adaptive", "slotine-li")
LAWS10 = ("adaptive", "slotine-li")
# The default robot with its centre of mass off the reference point: 10 parameters adapt.
TEN = CableRobot(SIX.robot.platform_anchors, SIX.robot.base_anchors,
                 about_reference_point(SIX.robot.params, [0.02, -0.01, 0.05]))
TEN_ESTIMATE = about_reference_point(SIX.estimate, np.zeros(3))
TEN_GAINS = dataclasses.replace(SIX.gains, gamma_inv=np.r_[SIX.gains.gamma_inv[0], [1.0] * 3,
                                                           SIX.gains.gamma_inv[1:]])


@functools.cache
def _law(name: str, ten: bool = False) -> Any:
    """The controller, built on first use: controllers run C, and collecting this module
    must not need a compiler (the tests that call them are marked `compiler`)."""
    if ten:
        return make_controller(name, TEN, TEN_ESTIMATE, TEN_GAINS)
    return make_controller(name, SIX.robot, SIX.estimate, SIX.gains)


def _with_gains(name: str) -> Callable[..., Any]:
    def make(**field: Any) -> Any:
        return make_controller(name, SIX.robot, SIX.estimate,
                               dataclasses.replace(SIX.gains, **field))
    return make


def _fresh(name: str, method: str, ten: bool = False) -> Callable[..., Any]:
    """The law's method on a copy, so that ``update`` leaves the shared law alone."""
    def call(**kwargs: Any) -> Any:
        return getattr(copy.copy(_law(name, ten)), method)(**kwargs)
    unbound = inspect.signature(getattr(LAW_CLASSES[name], method))
    call.__signature__ = unbound.replace(  # type: ignore[attr-defined]
        parameters=list(unbound.parameters.values())[1:])  # without self
    return call


def _fresh10(name: str, method: str) -> Callable[..., Any]:
    return _fresh(name, method, ten=True)


CONTROLLERS = {
    **{f"make_controller({name})": (make_controller, dict(name=name, robot=SIX.robot, estimate=SIX.estimate,
                                                          gains=SIX.gains))
       for name in LAWS},
    **{f"gains.{field.name}({name})": (_with_gains(name), {field.name: getattr(SIX.gains, field.name)})
       for name in LAWS for field in dataclasses.fields(SIX.gains)},
    **{f"make_controller({name}, 10 parameters)": (make_controller, dict(
        name=name, robot=TEN, estimate=TEN_ESTIMATE, gains=TEN_GAINS))
       for name in LAWS10},
    **{f"project_estimate({size})": (project_estimate, dict(estimate=estimate, min_mass=SIX.gains.min_mass,
                                                           min_inertia_eigenvalue=SIX.gains.min_inertia_eigenvalue))
       for size, estimate in ((7, SIX.estimate), (10, TEN_ESTIMATE))},
}
# [q_d, q̇_d, q̈_d] as one (3, 6) array, so that its entries and shape are mutated too
DESIRED = np.array(SIX.trajectory.evaluate(0.5))
LOOP = {
    **{f"{method}({name})": (_fresh(name, method), dict(q=HOME, qd=QDD, desired=DESIRED,
                                                        estimate=SIX.estimate))
       for name in LAWS for method in ("command", "wrench")},
    **{f"estimate_rate({name})": (_fresh(name, "estimate_rate"), dict(q=HOME, qd=QDD, qdd=QDD,
                                                                      desired=DESIRED, estimate=SIX.estimate))
       for name in LAWS},
    **{f"update({name})": (_fresh(name, "update"), dict(q=HOME, qd=QDD, qdd=QDD, desired=DESIRED, dt=1e-3))
       for name in LAWS},
    **{f"update({name}, 10 parameters)": (_fresh10(name, "update"), dict(q=HOME, qd=QDD, qdd=QDD,
                                                                         desired=DESIRED, dt=1e-3))
       for name in LAWS10},
}
# The valid words of each text argument (None: any text, a robot's name): any other word must
# be refused, a valid one may be (the exact solve with 8 cables).
TEXT_CHOICES = {"tension_method": distribute.METHODS, "method": distribute.METHODS, "name": None}

FACTORS = [-1.0, 0.0, 1e-300, 1e-9, 0.5, 2.0, 1e6, 1e12, 1e49, 1e60, 1e300]
ABSURD = 1e100


def _absurd(value: Any) -> bool:
    try:
        array = np.asarray(value)
    except (TypeError, ValueError):
        return False
    if array.dtype.kind not in "iuf":
        return False  # no numbers the call could compute with
    magnitude = np.abs(array.astype(float))
    return bool(np.any(magnitude > ABSURD) or np.any((magnitude > 0) & (magnitude < 1 / ABSURD)))


def _set(base: np.ndarray, index: int, value: float) -> np.ndarray:
    out = base.astype(float).copy()
    out.flat[index] = value
    return out


def _shapes(base: np.ndarray) -> list[Any]:
    variants: list[Any] = [base.ravel(), base[None], np.empty((0,)), float(base.flat[0]),
                           np.concatenate([base, base[:1]])]
    if base.ndim:
        variants += [base[:-1], base[..., :-1], base.T]
    return variants


WRONG_TYPES: list[Any] = ["1.0", None, {"a": 1}, [["x", "y"]], True, [1.0, [2.0]], object()]


def _none_is_default(call: Callable[..., Any], name: str) -> bool:
    parameter = inspect.signature(call).parameters.get(name)
    return parameter is not None and parameter.default is None


def mutations(name: str, base: Any, none_ok: bool) -> st.SearchStrategy[tuple[Any, bool | None]]:
    """(value, must_fail) pairs: True when no call may accept the value, None when it may."""
    if isinstance(base, str):
        choices = TEXT_CHOICES.get(name)
        text = st.text(max_size=12).map(lambda t: (t, None if choices is None or t in choices else True))
        return text | st.sampled_from([(None, None if none_ok else True), (3, True), ([base], True)])
    if isinstance(base, float | int) or isinstance(base, np.ndarray):
        array = np.asarray(base, dtype=float)
        index = st.integers(0, max(array.size - 1, 0))
        nonfinite = st.sampled_from([math.inf, -math.inf])
        typed = st.sampled_from(WRONG_TYPES).map(lambda v: (v, None if v is None and none_ok else True))
        strategies = [
            index.map(lambda i: (_set(array, i, math.nan) if array.ndim else math.nan, True)),
            st.tuples(index, nonfinite).map(lambda p: (_set(array, *p) if array.ndim else p[1], None)),
            (st.sampled_from(FACTORS) | st.floats(-1e3, 1e3)).map(lambda f: (array * f, None)),
            st.tuples(index, st.floats(allow_nan=False)).map(
                lambda p: (_set(array, *p) if array.ndim else p[1], None)),
            st.sampled_from(_shapes(array) if array.ndim else [np.array([base, base]), np.array(base)])
            .map(lambda v: (v, None)),
            typed,
            st.just((array.astype(complex), True)),
            st.just((array.tolist(), False)),  # the same numbers as a list must work
        ]
        if not array.ndim:
            strategies.append(st.sampled_from([(10**400, True), (np.float32(base), False)]))
        return st.one_of(strategies)
    # an object: a robot, a trajectory, gains
    return st.sampled_from([(None, True), ("robot", True), (3, True), (PaperTrajectory(), None),
                            (SIX.gains, None), (SIX.robot, None)])


def _names_argument(message: str, name: str) -> bool:
    """The name as a whole word; a gain also by its field alone (kp for gains.kp)."""
    names = [name, name.removeprefix("gains.")]
    return any(re.search(r"(?<![\w])" + re.escape(n) + r"(?![\w])", message) for n in names)


def _fuzz(data: Any, targets: dict[str, tuple[Callable[..., Any], dict[str, Any]]]) -> None:
    target = data.draw(st.sampled_from(sorted(targets)), label="call")
    call, arguments = targets[target]
    argument = data.draw(st.sampled_from(sorted(arguments)), label="argument")
    none_ok = _none_is_default(call, argument)
    value, must_fail = data.draw(mutations(argument, arguments[argument], none_ok), label="value")
    name = f"gains.{argument}" if target.startswith("gains.") else argument
    overflow = "ignore" if _absurd(value) else "raise"
    if overflow == "ignore":
        event("absurd magnitude")
    try:
        with np.errstate(over=overflow, invalid=overflow, divide=overflow):
            call(**(arguments | {argument: value}))
    except OverflowError:  # Python's float arithmetic (the single-state kernels) at IEEE overflow
        assert overflow == "ignore", f"{target}: overflow from {name} = {value!r}"
        event("overflowed")
        return
    except (ValueError, TypeError) as error:
        if overflow == "ignore" and "must be finite" in str(error):
            event("overflowed")  # an intermediate of the law overflowed to inf and was caught
            return
        event("refused")
        assert _names_argument(str(error), name), (target, name, str(error))
        return
    event("accepted")
    assert must_fail is not True, f"{target} accepted {name} = {value!r}"


@given(st.data())
def test_robot_constructor_arguments(data):
    _fuzz(data, CONSTRUCTORS)


@given(st.data())
def test_robot_method_arguments(data):
    _fuzz(data, METHODS)


@given(st.data())
def test_tension_distribution_arguments(data):
    _fuzz(data, DISTRIBUTIONS)


@pytest.mark.compiler
@given(st.data())
def test_controller_and_gain_arguments(data):
    _fuzz(data, CONTROLLERS)


@pytest.mark.compiler
@given(st.data())
def test_command_and_update_arguments(data):
    _fuzz(data, LOOP)


@pytest.mark.compiler
def test_valid_calls_are_valid():
    """The unmutated calls succeed, so every refusal above is the mutation's."""
    for targets in (CONSTRUCTORS, METHODS, DISTRIBUTIONS, CONTROLLERS, LOOP):
        for call, arguments in targets.values():
            call(**arguments)
