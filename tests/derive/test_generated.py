"""Tier 2: the generated code (cablesim.generated) equals the SymPy expressions of
derive.model at seeded random states.

The reference is the SymPy expression evaluated by mpmath at 30 significant digits from
the same double-precision inputs; the generated code must agree to ~1e-12 relative. The
table SPEC below says, independently of derive/build.py, which expression each generated
function must compute, so a function wired to the wrong expression fails too.
"""

from __future__ import annotations

import importlib
import inspect
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from types import ModuleType

import mpmath
import numpy as np
import pytest
import sympy as sp

from cablesim.generated import (
    dynamics,
    dynamics_rho10,
    kinematics,
    newton_euler,
    newton_euler_rho10,
    parameters,
)
from derive import model

pytestmark = pytest.mark.sympy

DIGITS = 30
RTOL = 1e-12

# Argument name -> the symbols it binds, in order.
SYMBOLS = {
    "q": tuple(model.q),
    "qd": tuple(model.qd),
    "qdd": tuple(model.qdd),
    "qd_ref": tuple(model.qd_ref),
    "qdd_ref": tuple(model.qdd_ref),
    "params": tuple(model.rho),
    "gravity": (model.gravity,),
    "platform_anchors": tuple(model.anchor_platform),
    "base_anchors": tuple(model.anchor_base),
    "pulleys": (*model.pulley_axis, model.pulley_radius),
}
CABLES = ("platform_anchors", "base_anchors", "pulleys")
GEOMETRY = ("q", "platform_anchors", "base_anchors")
PULLEY_GEOMETRY = (*GEOMETRY, "pulleys")


@dataclass(frozen=True)
class Spec:
    module: ModuleType
    name: str
    expression: sp.Matrix
    arguments: tuple[str, ...]
    layout: str | None = None  # per cable: "columns" (6, n) or "rows" (n, 3)
    parameters: str = "rho7"  # the parameter model of its "params"

    def key(self, argument: str) -> str:
        """Where random_values keeps the value of an argument ("params10" for ρ₁₀)."""
        return "params10" if argument == "params" and self.parameters == "rho10" else argument


G, NE = model.generalised, model.newton_euler
TEN = model.RIGID_BODIES["rho10"]
SPEC = [
    Spec(kinematics, "rotation_matrix", model.rotation, ("q",)),
    Spec(kinematics, "euler_rate_matrix", model.euler_rate, ("q",)),
    Spec(kinematics, "euler_rate_matrix_dot", model.euler_rate_dot, ("q", "qd")),
    Spec(kinematics, "angular_velocity", model.omega, ("q", "qd")),
    Spec(kinematics, "cable_vectors", model.cable_vector, GEOMETRY, "rows"),
    Spec(kinematics, "cable_lengths", sp.Matrix([model.cable_vector.norm()]), GEOMETRY, "rows"),
    Spec(kinematics, "cable_length_rates",
         sp.Matrix([model.cable_vector.dot(model.time_derivative(model.cable_vector))
                    / model.cable_vector.norm()]),
         ("q", "qd", "platform_anchors", "base_anchors"), "rows"),
    Spec(kinematics, "cable_unit_vectors", model.cable_unit, GEOMETRY, "rows"),
    Spec(kinematics, "pulley_cable_vectors", model.pulley_cable_vector, PULLEY_GEOMETRY, "rows"),
    Spec(kinematics, "pulley_cable_lengths", sp.Matrix([model.pulley_cable_length]), PULLEY_GEOMETRY,
         "rows"),
    Spec(kinematics, "pulley_cable_length_rates",
         sp.Matrix([model.time_derivative(sp.Matrix([model.pulley_cable_length]))[0]]),
         ("q", "qd", "platform_anchors", "base_anchors", "pulleys"), "rows"),
    Spec(kinematics, "pulley_wrap_angles", sp.Matrix([model.pulley_wrap_angle]), PULLEY_GEOMETRY, "rows"),
    Spec(dynamics, "pulley_structure_matrix", model.structure_column(model.pulley_unit, "generalised"),
         PULLEY_GEOMETRY, "columns"),
    Spec(newton_euler, "pulley_structure_matrix",
         model.structure_column(model.pulley_unit, "newton_euler"), PULLEY_GEOMETRY, "columns"),
    Spec(dynamics, "structure_matrix", G.structure_column, GEOMETRY, "columns"),
    Spec(dynamics, "mass_matrix", G.mass_matrix, ("q", "params")),
    Spec(dynamics, "coriolis_vector", G.coriolis_vector, ("q", "qd", "params")),
    Spec(dynamics, "coriolis_matrix", model.coriolis_matrix, ("q", "qd", "params")),
    Spec(dynamics, "gravity_vector", G.gravity_vector, ("q", "params", "gravity")),
    Spec(dynamics, "regressor", model.regressor, ("q", "qd", "qdd", "gravity")),
    Spec(dynamics, "slotine_li_regressor", model.slotine_li_regressor,
         ("q", "qd", "qd_ref", "qdd_ref", "gravity")),
    Spec(dynamics, "mechanical_energy", sp.Matrix([model.kinetic_energy, model.potential_energy]),
         ("q", "qd", "params", "gravity")),
    Spec(newton_euler, "structure_matrix", NE.structure_column, GEOMETRY, "columns"),
    Spec(newton_euler, "mass_matrix", NE.mass_matrix, ("q", "params")),
    Spec(newton_euler, "coriolis_vector", NE.coriolis_vector, ("q", "qd", "params")),
    Spec(newton_euler, "gravity_vector", sp.Matrix([0, 0, model.mass * model.gravity, 0, 0, 0]),
         ("q", "params", "gravity")),
    Spec(newton_euler_rho10, "mass_matrix", TEN.newton_euler_mass_matrix, ("q", "params"),
         parameters="rho10"),
    Spec(newton_euler_rho10, "coriolis_vector", TEN.newton_euler_coriolis_vector, ("q", "qd", "params"),
         parameters="rho10"),
    Spec(newton_euler_rho10, "gravity_vector", TEN.newton_euler_gravity_vector, ("q", "params", "gravity"),
         parameters="rho10"),
    *[Spec(dynamics_rho10, name, expression, arguments, parameters="rho10")
      for name, expression, arguments in (
        ("mass_matrix", TEN.mass_matrix, ("q", "params")),
        ("coriolis_vector", TEN.coriolis_vector, ("q", "qd", "params")),
        ("coriolis_matrix", TEN.coriolis_matrix, ("q", "qd", "params")),
        ("gravity_vector", TEN.gravity_vector, ("q", "params", "gravity")),
        ("regressor", TEN.regressor, ("q", "qd", "qdd", "gravity")),
        ("slotine_li_regressor", TEN.slotine_li_regressor, ("q", "qd", "qd_ref", "qdd_ref", "gravity")),
        ("mechanical_energy", sp.Matrix([TEN.kinetic_energy, TEN.potential_energy]),
         ("q", "qd", "params", "gravity")),
    )],
    # composite adaptation's regressors: of the momentum M q̇, and of g − Cᵀ q̇
    *[Spec(module, name, expression, arguments, parameters=body.parameters.name)
      for module, body in ((dynamics, model.RIGID_BODIES["rho7"]), (dynamics_rho10, TEN))
      for name, expression, arguments in (
        ("momentum_regressor", (body.mass_matrix * model.qd).jacobian(body.parameters.symbols), ("q", "qd")),
        ("momentum_remainder_regressor", (body.gravity_vector - body.coriolis_matrix.T * model.qd).jacobian(
            body.parameters.symbols), ("q", "qd", "gravity")),
    )],
]
IDS = [f"{s.module.__name__.rsplit('.', 1)[-1]}.{s.name}" for s in SPEC]


@cache
def _reference_function(index: int) -> Callable[..., sp.Matrix]:
    spec = SPEC[index]
    symbols = [s for a in spec.arguments
               for s in (model.RIGID_BODIES[spec.parameters].parameters.symbols if a == "params"
                         else SYMBOLS[a])]
    return sp.lambdify(symbols, spec.expression, modules="mpmath", cse=True)


def reference(index: int, values: dict[str, np.ndarray]) -> np.ndarray:
    """The expression at one state, computed with 30 digits, rounded to double at the end."""
    spec = SPEC[index]
    fn = _reference_function(index)

    def flat(names: tuple[str, ...], cable: int | None = None) -> list:
        out: list[mpmath.mpf] = []
        for name in names:
            value = np.atleast_1d(values[spec.key(name)] if cable is None or name not in CABLES
                                  else values[name][cable])
            out.extend(mpmath.mpf(float(v)) for v in value)
        return out

    with mpmath.workdps(DIGITS):
        if spec.layout is None:
            return np.array(fn(*flat(spec.arguments)).tolist(), dtype=float).reshape(
                spec.expression.shape if spec.expression.cols > 1 else (-1,))
        n = values["platform_anchors"].shape[0]
        cols = [np.array(fn(*flat(spec.arguments, i)).tolist(), dtype=float).ravel()
                for i in range(n)]
    stacked = np.array(cols)  # (n, rows)
    return stacked.T if spec.layout == "columns" else stacked


def assert_matches(actual: np.ndarray, expected: np.ndarray) -> None:
    assert actual.shape == expected.shape
    scale = max(1.0, float(np.max(np.abs(expected))))
    np.testing.assert_allclose(actual, expected, rtol=RTOL, atol=RTOL * scale)


def random_values(sample, n: int, size: int | None = None) -> dict[str, np.ndarray]:
    a, b = sample.geometry(n)
    axes = sample.rng.normal(size=(n, 3))
    values = {
        "q": sample.pose(size),
        "qd": sample.velocity(size),
        "qdd": sample.velocity(size, scale=3.0),
        "qd_ref": sample.velocity(size),
        "qdd_ref": sample.velocity(size, scale=3.0),
        "params": (sample.params() if size is None
                   else np.array([sample.params() for _ in range(size)])),
        "params10": (sample.params10() if size is None
                     else np.array([sample.params10() for _ in range(size)])),
        "gravity": np.array(sample.rng.uniform(1.0, 12.0)),
        "platform_anchors": a,
        "base_anchors": b,
        "pulleys": np.column_stack([axes / np.linalg.norm(axes, axis=1, keepdims=True),
                                    sample.rng.uniform(0.02, 0.1, n)]),
    }
    return values


def call(fn: Callable[..., np.ndarray], spec: Spec, values: dict[str, np.ndarray]) -> np.ndarray:
    kwargs: dict[str, object] = {name: values[spec.key(name)] for name in spec.arguments}
    if "gravity" in kwargs:
        kwargs["gravity"] = float(values["gravity"])
    return fn(**kwargs)


def one_state(values: dict[str, np.ndarray], k: int) -> dict[str, np.ndarray]:
    out = dict(values)
    for name in ("q", "qd", "qdd", "qd_ref", "qdd_ref"):
        out[name] = values[name][k]
    for name in ("params", "params10"):
        if values[name].ndim == 2:
            out[name] = values[name][k]
    return out


# ------------------------------------------------------------------------- tests
def test_every_generated_function_is_specified():
    for module in (kinematics, dynamics, newton_euler, dynamics_rho10, newton_euler_rho10):
        specified = {s.name for s in SPEC if s.module is module}
        expected = {name for s in specified for name in (s, f"{s}_batch")}
        assert set(module.__all__) == expected, module.__name__


@pytest.mark.parametrize("index", range(len(SPEC)), ids=IDS)
def test_signature_order(index):
    spec = SPEC[index]
    for suffix in ("", "_batch"):
        fn = getattr(spec.module, spec.name + suffix)
        assert tuple(inspect.signature(fn).parameters) == spec.arguments


@pytest.mark.parametrize("n", [6, 8])
@pytest.mark.parametrize("index", range(len(SPEC)), ids=IDS)
def test_single_state_matches_sympy(index, n, sample):
    spec = SPEC[index]
    fn = getattr(spec.module, spec.name)
    for _ in range(4):
        values = random_values(sample, n)
        assert_matches(call(fn, spec, values), reference(index, values))


BATCH_CASES = [
    pytest.param(index, shape, id=f"{IDS[index]}-params_{shape}")
    for index, spec in enumerate(SPEC)
    for shape in (("shared", "per_state") if "params" in spec.arguments else ("shared",))
]


@pytest.mark.parametrize("n", [6, 8])
@pytest.mark.parametrize(("index", "params_shape"), BATCH_CASES)
def test_batch_matches_sympy(index, params_shape, n, sample):
    """params as (k,) shared by the batch, and (where a function takes them) as (N, k)."""
    spec = SPEC[index]
    size = 5
    values = random_values(sample, n, size)
    if params_shape == "shared":
        for name in ("params", "params10"):
            values[name] = values[name][0]  # (k,) shared by the batch
    out = call(getattr(spec.module, spec.name + "_batch"), spec, values)
    expected = np.array([reference(index, one_state(values, k)) for k in range(size)])
    assert_matches(out, expected)


@pytest.mark.parametrize("index", range(len(SPEC)), ids=IDS)
def test_batch_of_one_and_extreme_angles(index, sample):
    """A batch of one state, and angles near (not at) the Euler singularity and past ±π."""
    spec = SPEC[index]
    values = random_values(sample, 7, 1)
    values["q"][0, 3:] = [3.0, 1.5, -4.0]
    out = call(getattr(spec.module, spec.name + "_batch"), spec, values)
    assert_matches(out[0], reference(index, one_state(values, 0)))


@pytest.mark.parametrize("name", parameters.MODELS)
def test_parameter_layout_is_the_kernels_layout(name, sample):
    """generated/parameters.py places m, m·c and Ī where the kernels read them: at Θ = 0
    (P = R = I) the mass matrix is [[m I, −[h]×], [[h]×, Ī]] of the ρ built by the layout."""
    module = importlib.import_module(f"cablesim.generated.{parameters.MODULES[name]}")
    size = len(parameters.NAMES[name])
    assert len(parameters.UNITS[name]) == size == len(set(parameters.NAMES[name]))
    assert len(inspect.signature(module.mass_matrix).parameters) == 2
    mass, first_moment, inertia = 3.0, np.array([0.2, -0.1, 0.4]), sample.params()
    tensor = np.array([[inertia[1], inertia[4], inertia[5]], [inertia[4], inertia[2], inertia[6]],
                       [inertia[5], inertia[6], inertia[3]]])
    rho = np.full(size, np.nan)
    rho[parameters.MASS[name]] = mass
    moments = parameters.FIRST_MOMENT[name]
    if moments is None:
        first_moment = np.zeros(3)
    else:
        rho[list(moments)] = first_moment
    for r in range(3):
        for c in range(3):
            rho[parameters.INERTIA[name][r][c]] = tensor[r, c]
    assert np.all(np.isfinite(rho)), "every entry of ρ has a place"
    h = first_moment
    skew = np.array([[0, -h[2], h[1]], [h[2], 0, -h[0]], [-h[1], h[0], 0]])
    expected = np.block([[mass * np.eye(3), -skew], [skew, tensor]])
    np.testing.assert_allclose(module.mass_matrix(np.array([0.3, -0.2, 1.0, 0, 0, 0]), rho), expected,
                               rtol=0, atol=1e-14)
