"""What `make derive` emits: which expressions go into which generated module."""

from __future__ import annotations

import difflib
from dataclasses import dataclass
from pathlib import Path

import sympy as sp

from derive import model, patterns, vectors
from derive.codegen import c, python
from derive.codegen.kernel import CABLES, PARAMS, SCALAR, STATE, Argument, Function, lower

GENERATED_DIR = Path(__file__).resolve().parent.parent / "generated"

POSE = Argument("q", tuple(model.q), STATE,
                "pose [x, y, z, θ1, θ2, θ3] of the platform's reference point (m, rad)")
VELOCITY = Argument("qd", tuple(model.qd), STATE, "velocity q̇ (m/s, rad/s)")
ACCELERATION = Argument("qdd", tuple(model.qdd), STATE, "acceleration q̈ (m/s², rad/s²)")
REFERENCE_VELOCITY = Argument("qd_ref", tuple(model.qd_ref), STATE, "reference velocity q̇_r")
REFERENCE_ACCELERATION = Argument("qdd_ref", tuple(model.qdd_ref), STATE, "reference acceleration q̈_r")
PLATFORM_PARAMS = Argument(
    "params", tuple(model.rho), PARAMS, "ρ = [m, Ixx, Iyy, Izz, Ixy, Ixz, Iyz] (kg, kg·m²), body frame"
)
PLATFORM_PARAMS_10 = Argument(
    "params", tuple(model.rho10), PARAMS,
    "ρ₁₀ = [m, m·cx, m·cy, m·cz, Ixx, Iyy, Izz, Ixy, Ixz, Iyz] (kg, kg·m, kg·m²), body frame, about O",
)
GRAVITY = Argument("gravity", (model.gravity,), SCALAR, "gravitational acceleration along −z (m/s²)")
PLATFORM_ANCHORS = Argument(
    "platform_anchors", tuple(model.anchor_platform), CABLES,
    "a_i, body frame, relative to the platform's reference point (m)"
)
BASE_ANCHORS = Argument("base_anchors", tuple(model.anchor_base), CABLES, "b_i, world frame (m)")
PULLEYS = Argument("pulleys", (*model.pulley_axis, model.pulley_radius), CABLES,
                   "[swivel axis s_i (unit, towards the winch), radius r_i > 0 (m)] of each pulley")
GEOMETRY = (POSE, PLATFORM_ANCHORS, BASE_ANCHORS)
PULLEY_GEOMETRY = (POSE, PLATFORM_ANCHORS, BASE_ANCHORS, PULLEYS)


def _structure(name: str, dynamics: model.Dynamics, rows: str) -> Function:
    return Function(
        name,
        f"Structure matrix K: column i is the {rows} wrench of a unit tension in cable i.",
        GEOMETRY,
        dynamics.structure_column,
        per_cable=True,
    )


def _pulley_structure(form: str, rows: str) -> Function:
    return Function(
        "pulley_structure_matrix",
        f"Structure matrix K of cables over swivel pulleys: column i is the {rows} wrench of a "
        "unit tension pulling along the segment from the platform anchor to the leave point.",
        PULLEY_GEOMETRY,
        model.structure_column(model.pulley_unit, form),
        per_cable=True,
    )


def _dynamics_functions(dynamics: model.Dynamics, form: str) -> list[Function]:
    return [
        Function("mass_matrix", f"Mass matrix M(q, ρ) of the {form} form.", (POSE, PLATFORM_PARAMS),
                 dynamics.mass_matrix),
        Function("coriolis_vector", f"Coriolis and centrifugal vector c(q, q̇, ρ) of the {form} form.",
                 (POSE, VELOCITY, PLATFORM_PARAMS), dynamics.coriolis_vector),
    ]


KINEMATICS = [
    Function("rotation_matrix", "R(Θ) = Rz(θ3)·Ry(θ2)·Rx(θ1), body to world (eq. 3).", (POSE,),
             model.rotation),
    Function("euler_rate_matrix", "P(Θ) of eq. 5: body angular velocity ω = P Θ̇.", (POSE,),
             model.euler_rate),
    Function("euler_rate_matrix_dot", "Ṗ(Θ, Θ̇), the time derivative of P.", (POSE, VELOCITY),
             model.euler_rate_dot),
    Function("angular_velocity", "ω = P Θ̇, the angular velocity in the body frame.", (POSE, VELOCITY),
             model.omega),
    Function("cable_vectors", "l_i = b_i − c − R a_i, from platform anchor to base anchor (eq. 1).",
             GEOMETRY, model.cable_vector, per_cable=True, cable_layout="rows"),
    Function("cable_lengths", "|l_i|, the straight length of each cable (m).",
             GEOMETRY, sp.Matrix([model.cable_length]), per_cable=True, cable_layout="rows"),
    Function("cable_length_rates", "l̇_i = d|l_i|/dt along q̇, the rate each cable pays out (m/s).",
             (POSE, VELOCITY, PLATFORM_ANCHORS, BASE_ANCHORS), model.cable_length_rate,
             per_cable=True, cable_layout="rows"),
    Function("cable_unit_vectors", "e_i = l_i / |l_i|, the direction a tension pulls (eq. 2).",
             GEOMETRY, model.cable_unit, per_cable=True, cable_layout="rows"),
    Function("pulley_cable_vectors", "Over a swivel pulley: the segment from the platform anchor to "
             "the point where the cable leaves the pulley.",
             PULLEY_GEOMETRY, model.pulley_cable_vector, per_cable=True, cable_layout="rows"),
    Function("pulley_cable_lengths", "Over a swivel pulley: the wrapped arc r β plus the segment (m).",
             PULLEY_GEOMETRY, sp.Matrix([model.pulley_cable_length]), per_cable=True, cable_layout="rows"),
    Function("pulley_cable_length_rates", "Over a swivel pulley: l̇_i along q̇ (m/s).",
             (POSE, VELOCITY, PLATFORM_ANCHORS, BASE_ANCHORS, PULLEYS), model.pulley_cable_length_rate,
             per_cable=True, cable_layout="rows"),
    Function("pulley_wrap_angles", "Over a swivel pulley: β_i, the angle the cable wraps (rad).",
             PULLEY_GEOMETRY, sp.Matrix([model.pulley_wrap_angle]), per_cable=True, cable_layout="rows"),
]

def _rigid_body_functions(body: model.RigidBody, params: Argument) -> list[Function]:
    """M, c, C, g, both regressors and the energy of one parameter model."""
    return [
        Function("mass_matrix", "Mass matrix M(q, ρ) of the generalised (Lagrange) form.", (POSE, params),
                 body.mass_matrix),
        Function("coriolis_vector", "Coriolis and centrifugal vector c(q, q̇, ρ) of the generalised "
                 "(Lagrange) form.", (POSE, VELOCITY, params), body.coriolis_vector),
        Function("coriolis_matrix", "Coriolis matrix C(q, q̇, ρ): C q̇ = c and Ṁ − 2C skew-symmetric.",
                 (POSE, VELOCITY, params), body.coriolis_matrix),
        Function("gravity_vector", GRAVITY_SUMMARY[body.parameters.name],
                 (POSE, params, GRAVITY), body.gravity_vector),
        Function("regressor", "Regressor Y(q, q̇, q̈) with Y ρ = M q̈ + c + g.",
                 (POSE, VELOCITY, ACCELERATION, GRAVITY), body.regressor),
        Function("slotine_li_regressor", "Regressor Y(q, q̇, q̇_r, q̈_r) with Y ρ = M q̈_r + C q̇_r + g.",
                 (POSE, VELOCITY, REFERENCE_VELOCITY, REFERENCE_ACCELERATION, GRAVITY),
                 body.slotine_li_regressor),
        Function("mechanical_energy", "[kinetic, potential] energy (J); potential zero at z = 0.",
                 (POSE, VELOCITY, params, GRAVITY),
                 sp.Matrix([body.kinetic_energy, body.potential_energy])),
    ]


def _momentum_functions(body: model.RigidBody) -> list[Function]:
    """The regressors of composite adaptation's filtered model (no q̈), of one parameter model."""
    regressors = model.momentum_regressors(body)
    return [
        Function("momentum_regressor", "Regressor Y_p(q, q̇) of the generalised momentum: Y_p ρ = M q̇.",
                 (POSE, VELOCITY), regressors.momentum),
        Function("momentum_remainder_regressor", "Regressor Y_r(q, q̇) with Y_r ρ = g − Cᵀ q̇, so that "
                 "d/dt(Y_p ρ) + Y_r ρ = M q̈ + c + g.", (POSE, VELOCITY, GRAVITY), regressors.remainder),
    ]


GRAVITY_SUMMARY = {
    "rho7": "Gravity vector g(ρ) = [0, 0, m·g, 0, 0, 0] on the left: M q̈ + c + g = K u.",
    "rho10": "Gravity vector g(q, ρ) = [0, 0, m·g, g·Pᵀ (h × Rᵀ e_z)] on the left: M q̈ + c + g = K u.",
}
GENERALISED = [
    _structure("structure_matrix", model.generalised, "generalised (virtual-work)"),
    _pulley_structure("generalised", "generalised (virtual-work)"),
    *_rigid_body_functions(model.RIGID_BODIES["rho7"], PLATFORM_PARAMS),
    *_momentum_functions(model.RIGID_BODIES["rho7"]),
]
# The 10-parameter model: K is the structure matrix of `dynamics` (anchors relative to O).
RIGID_BODY_10 = [*_rigid_body_functions(model.RIGID_BODIES["rho10"], PLATFORM_PARAMS_10),
                 *_momentum_functions(model.RIGID_BODIES["rho10"])]

def _newton_euler_gravity(body: model.RigidBody, params: Argument) -> Function:
    return Function("gravity_vector", "Gravity vector of the Newton-Euler form: the weight as world-frame "
                    "force and its body-frame moment about the reference point, on the left.",
                    (POSE, params, GRAVITY), body.newton_euler_gravity_vector)


NEWTON_EULER = [
    _structure("structure_matrix", model.newton_euler, "Newton-Euler (body-frame moment)"),
    _pulley_structure("newton_euler", "Newton-Euler (body-frame moment)"),
    *_dynamics_functions(model.newton_euler, "Newton-Euler (not symmetric)"),
    _newton_euler_gravity(model.RIGID_BODIES["rho7"], PLATFORM_PARAMS),
]
_TEN = model.RIGID_BODIES["rho10"]
NEWTON_EULER_10 = [
    Function("mass_matrix", "Mass matrix M_NE(q, ρ₁₀) of the Newton-Euler form (not symmetric).",
             (POSE, PLATFORM_PARAMS_10), _TEN.newton_euler_mass_matrix),
    Function("coriolis_vector", "Coriolis and centrifugal vector c_NE(q, q̇, ρ₁₀) of the Newton-Euler form.",
             (POSE, VELOCITY, PLATFORM_PARAMS_10), _TEN.newton_euler_coriolis_vector),
    _newton_euler_gravity(_TEN, PLATFORM_PARAMS_10),
]

# Module name -> (docstring, functions): generated/<module>.py, and a section of the C library.
MODULES = {
    "kinematics": ("Platform and cable kinematics of a cable-driven parallel robot.", KINEMATICS),
    "dynamics": (
        "Dynamics in the generalised (Lagrange) form M q̈ + c + g = K u, and its regressors.",
        GENERALISED,
    ),
    "newton_euler": (
        "The paper's Newton-Euler form (eqs. 9-15, body-frame moments): "
        "blkdiag(I3, Pᵀ) times it gives the generalised form.",
        NEWTON_EULER,
    ),
    "dynamics_rho10": (
        "Dynamics of the 10-parameter model about a platform reference point O (q the pose of O, "
        "anchors relative to O), M q̈ + c + g = K u with K of `dynamics`, and its regressors.",
        RIGID_BODY_10,
    ),
    "newton_euler_rho10": (
        "The Newton-Euler form of the 10-parameter model (world-frame force, body-frame moment about "
        "O); blkdiag(I3, Pᵀ) times it gives `dynamics_rho10`. K_NE is that of `newton_euler`.",
        NEWTON_EULER_10,
    ),
}
# Parameter model -> the modules of its kernels (generalised, Newton-Euler form);
# generated/parameters.py describes each.
PARAMETER_MODULES = {"rho7": ("dynamics", "newton_euler"), "rho10": ("dynamics_rho10", "newton_euler_rho10")}
PARAMETERS_DOC = ("The platform parameter models of the generated dynamics: size, names, units and "
                  "where mass, first moment and inertia sit in ρ.")
PACKAGE_DOC = "Generated dynamics of cablesim (the `generated/` folder, installed as cablesim.generated)."
C_LIBRARY_DOC = "Generated dynamics of cablesim: every quantity of the Python modules as a C99 function."
C_DIR = "c"


def parameter_layouts() -> list[dict]:
    """What generated/parameters.py says of each model, read off the derivation's symbols."""
    layouts = []
    for name, (module, newton_euler) in PARAMETER_MODULES.items():
        p = model.RIGID_BODIES[name].parameters
        index = {s: k for k, s in enumerate(p.symbols)}
        first = None if all(h == 0 for h in p.first_moment) else tuple(index[h] for h in p.first_moment)
        layouts.append({
            "name": name, "module": module, "newton_euler_module": newton_euler, "names": p.names,
            "units": p.units, "reference": p.reference,
            "mass": index[p.mass], "first_moment": first,
            "inertia": tuple(tuple(index[p.inertia[r, c]] for c in range(3)) for r in range(3)),
        })
    return layouts


def render_all() -> dict[str, str]:
    """Path relative to generated/ -> text of every generated file."""
    kernels = {module: (doc, [lower(f) for f in functions]) for module, (doc, functions) in MODULES.items()}
    files = {f"{module}.py": python.render_module(ks, docstring=doc) for module, (doc, ks) in kernels.items()}
    files["__init__.py"] = python.render_package(docstring=PACKAGE_DOC)
    layouts = parameter_layouts()
    files["parameters.py"] = python.render_parameters(layouts, docstring=PARAMETERS_DOC)
    parameters = {layout[key]: layout for layout in layouts for key in ("module", "newton_euler_module")}
    for name, text in c.render_library(kernels, docstring=C_LIBRARY_DOC, parameters=parameters).items():
        files[f"{C_DIR}/{name}"] = text
    files[vectors.FILE_NAME] = vectors.render({m: fs for m, (_, fs) in MODULES.items()})
    for pattern in patterns.PATTERNS.values():
        files.update(render_pattern(pattern))
    return files


def write_all(out_dir: Path = GENERATED_DIR) -> list[Path]:
    written = []
    for name, text in render_all().items():
        path = out_dir / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
        written.append(path)
    return written


def _committed(out_dir: Path) -> set[str]:
    return {str(p.relative_to(out_dir)) for p in out_dir.rglob("*")
            if p.is_file() and "__pycache__" not in p.parts}


def stale_files(out_dir: Path = GENERATED_DIR) -> dict[str, str]:
    """Relative path -> unified diff for every generated file that differs from a fresh render
    (missing and no longer derived files included)."""
    expected = render_all()
    diffs = {}
    for name in sorted(_committed(out_dir) | set(expected)):
        path = out_dir / name
        old = path.read_text(encoding="utf-8") if path.exists() else ""
        new = expected.get(name, "")
        if old != new:
            diffs[name] = "".join(
                difflib.unified_diff(
                    old.splitlines(keepends=True), new.splitlines(keepends=True),
                    fromfile=f"generated/{name} (committed)", tofile=f"generated/{name} (derived now)",
                )
            )
    return diffs


# ------------------------------------------------------------------ motion patterns
# Each pattern of derive.patterns gets generated/<package>/: its kinematics and dynamics
# modules, pattern.py (coordinates, embedding, parameter models), a C library with its own
# prefix and its test vectors. The 3R3T files above are not touched by any of it.
PATTERN_DOC = "Generated dynamics of the {name} motion pattern ({summary}); see derive/patterns.py."
PATTERN_FILE_DOC = ("The {name} motion pattern as data: its coordinates, their embedding into the 6-DOF "
                    "pose, its anchors, and its parameter models with their embedding into the 6-DOF ρ.")


@dataclass(frozen=True)
class PatternArguments:
    """The generated functions' arguments of one pattern, and the 6-DOF ones they restrict."""

    pose: Argument
    velocity: Argument
    acceleration: Argument
    reference_velocity: Argument
    reference_acceleration: Argument
    geometry: tuple[Argument, ...]  # (pose, [platform anchors,] base anchors)
    parameters: dict[str, Argument]  # parameter model name -> its argument
    restrictions: dict[Argument, tuple[Argument, tuple[int, ...]]]


def _axes(axes: tuple[int, ...]) -> str:
    return ", ".join("xyz"[k] for k in axes)


def pattern_arguments(pattern: patterns.Pattern) -> PatternArguments:
    coordinates = ", ".join(pattern.coordinates)
    units = "m, rad" if pattern.oriented else "m"
    rates = "m/s, rad/s" if pattern.oriented else "m/s"
    states = [
        (POSE, Argument("q", tuple(pattern.reduced(model.q)), STATE,
                        f"pose [{coordinates}] of the platform's reference point ({units})")),
        (VELOCITY, Argument("qd", tuple(pattern.reduced(model.qd)), STATE, f"velocity q̇ ({rates})")),
        (ACCELERATION, Argument("qdd", tuple(pattern.reduced(model.qdd)), STATE,
                                f"acceleration q̈ ({rates.replace('/s', '/s²')})")),
        (REFERENCE_VELOCITY, Argument("qd_ref", tuple(pattern.reduced(model.qd_ref)), STATE,
                                      "reference velocity q̇_r")),
        (REFERENCE_ACCELERATION, Argument("qdd_ref", tuple(pattern.reduced(model.qdd_ref)), STATE,
                                          "reference acceleration q̈_r")),
    ]
    restrictions = {reduced: (full, pattern.pose_axes) for full, reduced in states}
    base = Argument("base_anchors", tuple(pattern.base_anchor), CABLES,
                    f"b_i [{_axes(pattern.base_anchor_axes)}], world frame (m)")
    restrictions[base] = (BASE_ANCHORS, pattern.base_anchor_axes)
    geometry: tuple[Argument, ...] = (states[0][1], base)
    if pattern.platform_anchor_axes:
        platform = Argument("platform_anchors", tuple(pattern.platform_anchor), CABLES,
                            f"a_i [{_axes(pattern.platform_anchor_axes)}], body frame, relative to the "
                            "platform's reference point (m)")
        restrictions[platform] = (PLATFORM_ANCHORS, pattern.platform_anchor_axes)
        geometry = (states[0][1], platform, base)
    parameters = {}
    for p in pattern.parameter_models:
        values = ", ".join(p.names)
        argument = Argument("params", tuple(p.symbols), PARAMS,
                            f"ρ = [{values}] ({', '.join(dict.fromkeys(p.units))}), about {p.reference}")
        parameters[p.name] = argument
        restrictions[argument] = (PLATFORM_PARAMS if p.base == "rho7" else PLATFORM_PARAMS_10, p.sources)
    pose, velocity, acceleration, velocity_ref, acceleration_ref = (reduced for _, reduced in states)
    return PatternArguments(pose, velocity, acceleration, velocity_ref, acceleration_ref, geometry,
                            parameters, restrictions)


def _pattern_kinematics(pattern: patterns.Pattern, args: PatternArguments) -> list[Function]:
    k = patterns.kinematics(pattern)
    rows = _axes(pattern.base_anchor_axes)
    cable_arguments = (args.pose, args.velocity, *args.geometry[1:])
    oriented = [
        Function("rotation_matrix", "R, body to world: R = Rz(θ3)·Ry(θ2)·Rx(θ1) at the pattern's pose.",
                 (args.pose,), k.rotation),
        Function("angular_velocity", "ω, the angular velocity in the body frame.", (args.pose, args.velocity),
                 k.angular_velocity),
    ] if k.rotation is not None and k.angular_velocity is not None else []
    return [
        *oriented,
        Function("cable_vectors", f"l_i = b_i − c − R a_i, from platform anchor to base anchor: [{rows}] "
                 "(m).",
                 args.geometry, k.cable_vector, per_cable=True, cable_layout="rows"),
        Function("cable_lengths", "|l_i|, the straight length of each cable (m).",
                 args.geometry, sp.Matrix([k.cable_length]), per_cable=True, cable_layout="rows"),
        Function("cable_length_rates", "l̇_i = d|l_i|/dt along q̇, the rate each cable pays out (m/s).",
                 cable_arguments, sp.Matrix([k.cable_length_rate]), per_cable=True, cable_layout="rows"),
        Function("cable_unit_vectors", f"e_i = l_i / |l_i|, the direction a tension pulls: [{rows}].",
                 args.geometry, k.cable_unit, per_cable=True, cable_layout="rows"),
    ]


def _pattern_dynamics(pattern: patterns.Pattern, args: PatternArguments, parameters: patterns.ParameterModel,
                      structure: bool) -> list[Function]:
    body = patterns.restrict(pattern, parameters)
    params = args.parameters[parameters.name]
    state = (args.pose, args.velocity)
    rows = "force" if not pattern.oriented else "generalised (virtual-work) force"
    return [
        *([Function("structure_matrix", f"Structure matrix K = Eᵀ K₆: column i is the {rows} of a unit "
                    "tension in cable i.", args.geometry, body.structure_column, per_cable=True)]
          if structure else []),
        Function("mass_matrix", "Mass matrix M(q, ρ) = Eᵀ M₆ E.", (args.pose, params), body.mass_matrix),
        Function("coriolis_vector", "Coriolis and centrifugal vector c(q, q̇, ρ) = Eᵀ c₆.", (*state, params),
                 body.coriolis_vector),
        Function("coriolis_matrix", "Coriolis matrix C(q, q̇, ρ) = Eᵀ C₆ E: C q̇ = c and Ṁ − 2C "
                 "skew-symmetric.",
                 (*state, params), body.coriolis_matrix),
        Function("gravity_vector", "Gravity vector g(q, ρ) = Eᵀ g₆ on the left: M q̈ + c + g = K u.",
                 (args.pose, params, GRAVITY), body.gravity_vector),
        Function("regressor", "Regressor Y(q, q̇, q̈) with Y ρ = M q̈ + c + g.",
                 (*state, args.acceleration, GRAVITY), body.regressor, matrix=True),
        Function("slotine_li_regressor", "Regressor Y(q, q̇, q̇_r, q̈_r) with Y ρ = M q̈_r + C q̇_r + g.",
                 (*state, args.reference_velocity, args.reference_acceleration, GRAVITY),
                 body.slotine_li_regressor, matrix=True),
        Function("mechanical_energy", "[kinetic, potential] energy (J); potential zero at z = 0.",
                 (*state, params, GRAVITY), sp.Matrix([body.kinetic_energy, body.potential_energy])),
    ]


def pattern_modules(pattern: patterns.Pattern) -> dict[str, tuple[str, list[Function]]]:
    """Module name -> (docstring, functions) of one pattern: `kinematics`, `dynamics` (the
    parameter model about the centre of mass, with K) and, for a body, `dynamics_<model>`
    about a reference point O (its K is that of `dynamics`: anchors are relative to the pose's
    reference point in both)."""
    args = pattern_arguments(pattern)
    modules = {"kinematics": (f"Platform and cable kinematics of the {pattern.name} motion pattern.",
                              _pattern_kinematics(pattern, args))}
    for module, p in zip(pattern_module_names(pattern).values(), pattern.parameter_models, strict=True):
        centre = module == "dynamics"
        where = "in the generalised form" if centre else "about a platform reference point O,"
        structure = "K u" if centre else "K u with K of `dynamics`"
        modules[module] = (f"Dynamics of the {pattern.name} motion pattern {where} "
                           f"M q̈ + c + g = {structure}, ρ = [{', '.join(p.names)}], and its regressors.",
                           _pattern_dynamics(pattern, args, p, structure=centre))
        if has_newton_euler(pattern):
            moments = ", ".join("xyz"[k] for k in pattern.moment_axes)
            modules[module.replace("dynamics", "newton_euler")] = (
                f"The Newton-Euler form of `{module}` (world-frame force, body-frame moments about "
                f"{moments}; the axial moment is identically zero): blkdiag(I, P[{moments}, rotations]ᵀ) "
                f"times it gives `{module}`." + ("" if centre else " K_NE is that of `newton_euler`."),
                _pattern_newton_euler(pattern, args, p, structure=centre))
    return modules


def has_newton_euler(pattern: patterns.Pattern) -> bool:
    """Whether the pattern's Newton-Euler form differs from its generalised form (it does
    with two rotations; with at most one, B = I and no module is emitted)."""
    relation = patterns.newton_euler(pattern, pattern.parameter_models[0]).relation
    return relation != sp.eye(relation.rows)


def _pattern_newton_euler(pattern: patterns.Pattern, args: PatternArguments,
                          parameters: patterns.ParameterModel, structure: bool) -> list[Function]:
    form = patterns.newton_euler(pattern, parameters)
    params = args.parameters[parameters.name]
    return [
        *([Function("structure_matrix", "Structure matrix K_NE: column i is the world-frame force and "
                    "body-frame moment of a unit tension in cable i.", args.geometry, form.structure_column,
                    per_cable=True)] if structure else []),
        Function("mass_matrix", "Mass matrix M_NE(q, ρ) of the Newton-Euler form (not symmetric).",
                 (args.pose, params), form.mass_matrix),
        Function("coriolis_vector", "Coriolis and centrifugal vector c_NE(q, q̇, ρ) of the Newton-Euler form.",
                 (args.pose, args.velocity, params), form.coriolis_vector),
        Function("gravity_vector", "Gravity vector of the Newton-Euler form: the weight as world-frame force "
                 "and its body-frame moment about the reference point, on the left.",
                 (args.pose, params, GRAVITY), form.gravity_vector),
    ]


def pattern_module_names(pattern: patterns.Pattern) -> dict[str, str]:
    """Parameter model -> the module of its kernels: `dynamics` for the first (about the
    centre of mass), `dynamics_<model>` for one about a reference point."""
    return {p.name: "dynamics" if k == 0 else f"dynamics_{p.name}"
            for k, p in enumerate(pattern.parameter_models)}


def pattern_description(pattern: patterns.Pattern,
                        modules: dict[str, tuple[str, list[Function]]]) -> dict:
    """What generated/<package>/pattern.py says of the pattern."""
    module_of = pattern_module_names(pattern)
    assert set(module_of.values()) <= set(modules)
    return {
        "name": pattern.name, "summary": pattern.summary, "coordinates": pattern.coordinates,
        "pose_axes": pattern.pose_axes, "platform_anchor_axes": pattern.platform_anchor_axes,
        "base_anchor_axes": pattern.base_anchor_axes,
        "models": [{"name": p.name, "module": module_of[p.name], "base": p.base, "names": p.names,
                    "newton_euler_module": (module_of[p.name].replace("dynamics", "newton_euler")
                                            if has_newton_euler(pattern) else None),
                    "units": p.units, "reference": p.reference,
                    "embedding": [[int(x) for x in p.matrix.row(r)] for r in range(p.matrix.rows)]}
                   for p in pattern.parameter_models],
    }


def render_pattern(pattern: patterns.Pattern) -> dict[str, str]:
    """Path relative to generated/ -> text of every file of one pattern."""
    modules = pattern_modules(pattern)
    kernels = {module: (doc, [lower(f) for f in functions]) for module, (doc, functions) in modules.items()}
    folder = pattern.package
    files = {f"{folder}/{module}.py": python.render_module(ks, docstring=doc)
             for module, (doc, ks) in kernels.items()}
    summary = {"name": pattern.name, "summary": pattern.summary}
    files[f"{folder}/__init__.py"] = python.render_package(docstring=PATTERN_DOC.format(**summary))
    files[f"{folder}/pattern.py"] = python.render_pattern(pattern_description(pattern, modules),
                                                          docstring=PATTERN_FILE_DOC.format(**summary))
    prefix = f"{c.PREFIX}_{pattern.package.removeprefix('motion_')}"
    parameters = {module: {"names": p.names, "mass": p.names.index("m")}
                  for p, module in zip(pattern.parameter_models, pattern_module_names(pattern).values(),
                                       strict=True)}
    library = c.render_library(kernels, docstring=PATTERN_DOC.format(**summary), parameters=parameters,
                               prefix=prefix)
    files.update({f"{folder}/{C_DIR}/{name}": text for name, text in library.items()})
    restrictions = pattern_arguments(pattern).restrictions
    files[f"{folder}/{vectors.FILE_NAME}"] = vectors.render({m: fs for m, (_, fs) in modules.items()},
                                                            restrictions)
    return files
