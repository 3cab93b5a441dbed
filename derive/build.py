"""What `make derive` emits: which expressions go into which generated module."""

from __future__ import annotations

import difflib
from pathlib import Path

import sympy as sp

from derive import model, vectors
from derive.codegen import c, python
from derive.codegen.kernel import CABLES, PARAMS, SCALAR, STATE, Argument, Function, lower

GENERATED_DIR = Path(__file__).resolve().parent.parent / "generated"

POSE = Argument("q", tuple(model.q), STATE, "pose [x, y, z, θ1, θ2, θ3] of the centre of mass (m, rad)")
VELOCITY = Argument("qd", tuple(model.qd), STATE, "velocity q̇ (m/s, rad/s)")
ACCELERATION = Argument("qdd", tuple(model.qdd), STATE, "acceleration q̈ (m/s², rad/s²)")
REFERENCE_VELOCITY = Argument("qd_ref", tuple(model.qd_ref), STATE, "reference velocity q̇_r")
REFERENCE_ACCELERATION = Argument("qdd_ref", tuple(model.qdd_ref), STATE, "reference acceleration q̈_r")
PLATFORM_PARAMS = Argument(
    "params", tuple(model.rho), PARAMS, "ρ = [m, Ixx, Iyy, Izz, Ixy, Ixz, Iyz] (kg, kg·m²), body frame"
)
GRAVITY = Argument("gravity", (model.gravity,), SCALAR, "gravitational acceleration along −z (m/s²)")
PLATFORM_ANCHORS = Argument(
    "platform_anchors", tuple(model.anchor_platform), CABLES, "a_i, body frame, relative to C (m)"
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

GENERALISED = [
    _structure("structure_matrix", model.generalised, "generalised (virtual-work)"),
    _pulley_structure("generalised", "generalised (virtual-work)"),
    *_dynamics_functions(model.generalised, "generalised (Lagrange)"),
    Function("coriolis_matrix", "Coriolis matrix C(q, q̇, ρ): C q̇ = c and Ṁ − 2C skew-symmetric.",
             (POSE, VELOCITY, PLATFORM_PARAMS), model.coriolis_matrix),
    Function("gravity_vector", "Gravity vector g(ρ) = [0, 0, m·g, 0, 0, 0] on the left: M q̈ + c + g = K u.",
             (POSE, PLATFORM_PARAMS, GRAVITY), model.generalised.gravity_vector),
    Function("regressor", "Regressor Y(q, q̇, q̈) with Y ρ = M q̈ + c + g.",
             (POSE, VELOCITY, ACCELERATION, GRAVITY), model.regressor),
    Function("slotine_li_regressor", "Regressor Y(q, q̇, q̇_r, q̈_r) with Y ρ = M q̈_r + C q̇_r + g.",
             (POSE, VELOCITY, REFERENCE_VELOCITY, REFERENCE_ACCELERATION, GRAVITY),
             model.slotine_li_regressor),
    Function("mechanical_energy", "[kinetic, potential] energy (J); potential zero at z = 0.",
             (POSE, VELOCITY, PLATFORM_PARAMS, GRAVITY),
             model.sp.Matrix([model.kinetic_energy, model.potential_energy])),
]

NEWTON_EULER = [
    _structure("structure_matrix", model.newton_euler, "Newton-Euler (body-frame moment)"),
    _pulley_structure("newton_euler", "Newton-Euler (body-frame moment)"),
    *_dynamics_functions(model.newton_euler, "Newton-Euler (not symmetric)"),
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
}
PACKAGE_DOC = "Generated dynamics of cablesim (the `generated/` folder, installed as cablesim.generated)."
C_LIBRARY_DOC = "Generated dynamics of cablesim: every quantity of the Python modules as a C99 function."
C_DIR = "c"


def render_all() -> dict[str, str]:
    """Path relative to generated/ -> text of every generated file."""
    kernels = {module: (doc, [lower(f) for f in functions]) for module, (doc, functions) in MODULES.items()}
    files = {f"{module}.py": python.render_module(ks, docstring=doc) for module, (doc, ks) in kernels.items()}
    files["__init__.py"] = python.render_package(docstring=PACKAGE_DOC)
    for name, text in c.render_library(kernels, docstring=C_LIBRARY_DOC).items():
        files[f"{C_DIR}/{name}"] = text
    files[vectors.FILE_NAME] = vectors.render({m: fs for m, (_, fs) in MODULES.items()})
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
