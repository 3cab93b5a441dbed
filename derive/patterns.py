"""Motion patterns (Pott's classification) as restrictions of the 6-DOF model.

A pattern is the spatial platform of :mod:`derive.model` with some pose coordinates held
at zero, some anchor components at zero, and its parameters restricted to those the
pattern's motion can excite. Every pattern's embedding is a selection: the reduced pose
q_r holds the entries ``pose_axes`` of q = [x, y, z, θ1, θ2, θ3] (the same SymPy
symbols), the rest are 0, so q = E q_r, q̇ = E q̇_r, q̈ = E q̈_r with E the constant
(6, k) selection matrix, and L_r(q_r, q̇_r) = L(E q_r, E q̇_r). The Euler-Lagrange
equations of L_r are Eᵀ times those of L on the embedded path, so

    M_r = Eᵀ M E,  c_r = Eᵀ c,  C_r = Eᵀ C E,  g_r = Eᵀ g,  K_r = Eᵀ K

(virtual work for K), all evaluated at (E q_r, E q̇_r) and at the embedded parameters.
Ṁ_r − 2 C_r = Eᵀ (Ṁ − 2C) E is skew-symmetric because Ṁ − 2C is. Nothing is derived
twice: :func:`restrict` substitutes and projects the expressions of the 6-DOF model.

The patterns, each with its coordinates, anchors and parameters:

* **3T**, a point mass (cable cameras, 3D printers): q = [x, y, z]; the cables meet at
  one point (no platform anchors); ρ = [m]. No orientation, so K's rows are forces.
* **2T**, a point mass in the vertical x-z plane: q = [x, z], base anchors (x, z); ρ = [m].
* **1R2T**, a planar body in the vertical x-z plane: q = [x, z, θ2], θ2 the rotation
  about the y axis (R = Ry(θ2), ω = θ̇2 e_y); anchors (x, z) in body and world frame.
  Only m and Iyy enter the planar dynamics about the centre of mass (ρ = [m, Iyy]), and
  about a reference point O only m, m·cx, m·cz and Iyy about O (ρ = [m, mcx, mcz, Iyy]):
  Ixx, Izz, the products and m·cy act only out of the plane, where the plane's
  constraint takes them up. All of these are identifiable from planar motion.
* **2R3T**, a symmetric tool axis: the platform anchors lie on the body z axis
  (a_i = [0, 0, a_i]), so no cable has a moment about it, and the inertia is symmetric
  about it. q = [x, y, z, θ1, θ2] with θ3 = 0: R = Ry(θ2)·Rx(θ1), the value of
  R = Rz(θ3)·Ry(θ2)·Rx(θ1) at θ3 = 0, and the tool axis n = R e_z =
  [cos θ1 sin θ2, −sin θ1, cos θ1 cos θ2] points straight up at θ1 = θ2 = 0: the two
  angles are tilts about x and then about y, a chart whose only singularity is
  cos θ1 = 0 (the axis horizontal along ±y): regular for every axis of the upper and lower
  half-space, where a tool hanging or standing on a cable robot points (about body x, where
  θ1 would be the spin itself, the vertical axis would be the singularity θ2 = ±90°).
  The spin about the axis is dropped: with no axial moment and an axisymmetric body, the
  axial angular velocity is conserved (Euler's equation) and is taken as zero, so the
  rotational energy is ½ I_t |ṅ|² with I_t the transverse inertia. The embedded body
  [Ixx, Iyy, Izz] = [I_t, I_t, 0] gives exactly that: the θ3 = 0 chart gives the body a
  spin rate ω_z = −sin θ1 θ̇2, which a zero axial inertia makes carry no energy
  (tests/derive/test_patterns.py derives the tool from n by hand). ρ = [m, It] about the
  centre of mass on the axis, [m, mcz, It] about a reference point O on the axis
  (c = [0, 0, cz]).
* **3R3T** is the spatial model itself (generated/ at the top level).
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from derive import model

AXIS_NAMES = ("x", "y", "z", "θ1", "θ2", "θ3")
# The transverse inertia of the 2R3T tool (about any axis through its reference point
# perpendicular to the tool axis).
transverse_inertia = sp.Symbol("It", real=True)


@dataclass(frozen=True)
class ParameterModel:
    """A pattern's parameter vector: which 6-DOF model it restricts and how."""

    name: str  # "rho<size>"
    base: str  # "rho7" or "rho10": the 6-DOF model it is a restriction of
    symbols: sp.Matrix  # (k, 1)
    names: tuple[str, ...]
    units: tuple[str, ...]
    reference: str  # the point the pose and the inertia refer to
    embedding: dict[sp.Symbol, sp.Expr]  # every 6-DOF parameter as an expression of these

    @property
    def matrix(self) -> sp.Matrix:
        """Π with ρ₆ = Π ρ_r (the embedding is linear)."""
        full = model.RIGID_BODIES[self.base].parameters.symbols
        return sp.Matrix([self.embedding[s] for s in full]).jacobian(self.symbols)

    @property
    def sources(self) -> tuple[int, ...]:
        """For each reduced parameter, the index in the 6-DOF ρ of the first entry equal
        to it (where a physical 6-DOF platform's value of it can be read)."""
        full = list(model.RIGID_BODIES[self.base].parameters.symbols)
        return tuple(next(k for k, s in enumerate(full) if self.embedding[s] == p) for p in self.symbols)


def _parameter_model(base: str, kept: tuple[str, ...], *, renamed: dict[str, sp.Expr] | None = None,
                     reference: str | None = None) -> ParameterModel:
    """The restriction of the 6-DOF model ``base`` to the parameters named ``kept``; every
    other one is 0, or the expression ``renamed`` gives it (in the kept symbols)."""
    p = model.RIGID_BODIES[base].parameters
    by_name = dict(zip(p.names, p.symbols, strict=True))
    unit = dict(zip(p.names, p.units, strict=True))
    symbols = [transverse_inertia if name == "It" else by_name[name] for name in kept]
    embedding: dict[sp.Symbol, sp.Expr] = {s: sp.S.Zero for s in p.symbols}
    embedding.update({by_name[name]: by_name[name] for name in kept if name in by_name})
    embedding.update({by_name[name]: value for name, value in (renamed or {}).items()})
    units = tuple("kg·m²" if name == "It" else unit[name] for name in kept)
    return ParameterModel(f"rho{len(kept)}", base, sp.Matrix(symbols), kept, units,
                          reference or p.reference, embedding)


@dataclass(frozen=True)
class Pattern:
    """A motion pattern: which pose coordinates, anchor components and parameters remain."""

    name: str  # Pott's name: "3T", "2T", "1R2T", "2R3T"
    package: str  # generated/<package>/
    summary: str
    pose_axes: tuple[int, ...]  # indices into q = [x, y, z, θ1, θ2, θ3]
    platform_anchor_axes: tuple[int, ...]  # body-frame components of a_i (none: a point)
    base_anchor_axes: tuple[int, ...]  # world components of b_i
    moment_axes: tuple[int, ...]  # body axes of the moments of its Newton-Euler form
    parameter_models: tuple[ParameterModel, ...]  # centre of mass first, then about O

    @property
    def coordinates(self) -> tuple[str, ...]:
        return tuple(AXIS_NAMES[k] for k in self.pose_axes)

    @property
    def oriented(self) -> bool:
        return any(k >= 3 for k in self.pose_axes)

    @property
    def embedding(self) -> sp.Matrix:
        """E, (6, k): q = E q_r."""
        return sp.Matrix(6, len(self.pose_axes), lambda r, c: int(self.pose_axes[c] == r))

    def _select(self, full: sp.Matrix, axes: tuple[int, ...]) -> sp.Matrix:
        return sp.Matrix([full[k] for k in axes]) if axes else sp.zeros(0, 1)

    @property
    def force_axes(self) -> tuple[int, ...]:
        """The world axes of its translation (the force rows of its Newton-Euler form)."""
        return tuple(k for k in self.pose_axes if k < 3)

    def reduced(self, full: sp.Matrix) -> sp.Matrix:
        """The entries of a 6-vector of state symbols (q, q̇, ...) that remain."""
        return self._select(full, self.pose_axes)

    @property
    def platform_anchor(self) -> sp.Matrix:
        return self._select(model.anchor_platform, self.platform_anchor_axes)

    @property
    def base_anchor(self) -> sp.Matrix:
        return self._select(model.anchor_base, self.base_anchor_axes)

    def substitution(self, parameters: ParameterModel | None = None) -> dict[sp.Symbol, sp.Expr]:
        """Every symbol of the 6-DOF model that the pattern fixes, with its value: the pose,
        velocity and acceleration coordinates and the anchor components it drops are 0, the
        parameters are those of ``parameters``."""
        zero: dict[sp.Symbol, sp.Expr] = {}
        for state in (model.q, model.qd, model.qdd, model.qd_ref, model.qdd_ref):
            zero.update({s: sp.S.Zero for k, s in enumerate(state) if k not in self.pose_axes})
        zero.update({s: sp.S.Zero for k, s in enumerate(model.anchor_platform)
                     if k not in self.platform_anchor_axes})
        zero.update({s: sp.S.Zero for k, s in enumerate(model.anchor_base) if k not in self.base_anchor_axes})
        if parameters is not None:
            zero.update({s: v for s, v in parameters.embedding.items() if s != v})
        return zero


@dataclass(frozen=True)
class Kinematics:
    """The pattern's kinematics: orientation (None without one) and cables."""

    rotation: sp.Matrix | None
    angular_velocity: sp.Matrix | None  # body frame
    cable_vector: sp.Matrix  # world frame, 3 entries (the plane's 2 for planar patterns)
    cable_length: sp.Expr
    cable_length_rate: sp.Expr
    cable_unit: sp.Matrix


@dataclass(frozen=True)
class RestrictedBody:
    """M_r q̈_r + c_r + g_r = K_r u of a pattern in one of its parameter models."""

    parameters: ParameterModel
    structure_column: sp.Matrix
    mass_matrix: sp.Matrix
    coriolis_vector: sp.Matrix
    coriolis_matrix: sp.Matrix
    gravity_vector: sp.Matrix
    regressor: sp.Matrix
    slotine_li_regressor: sp.Matrix
    kinetic_energy: sp.Expr
    potential_energy: sp.Expr


def _at(expression: sp.Matrix | sp.Expr, values: dict[sp.Symbol, sp.Expr]):
    """``expression`` with the pattern's values; xreplace rebuilds every node, so sin 0,
    cos 0 and the products with 0 they make evaluate away as it goes."""
    return sp.sympify(expression).xreplace(values)


def kinematics(pattern: Pattern) -> Kinematics:
    values = pattern.substitution()
    # In a plane the world vectors' y component is an exact zero: keep the plane's rows.
    rows = pattern.base_anchor_axes
    vector = _at(model.cable_vector, values)
    if any(vector[k] != 0 for k in range(3) if k not in rows):
        raise ValueError(f"{pattern.name}: a cable vector has a component off the base anchors' axes "
                         f"{rows}; the pattern's anchors and pose do not keep the cables in its plane")
    return Kinematics(
        rotation=_at(model.rotation, values) if pattern.oriented else None,
        angular_velocity=_at(model.omega, values) if pattern.oriented else None,
        cable_vector=pattern._select(vector, rows),
        cable_length=_at(model.cable_length, values),
        cable_length_rate=_at(model.cable_length_rate[0], values),
        cable_unit=pattern._select(_at(model.cable_unit, values), rows),
    )


def restrict(pattern: Pattern, parameters: ParameterModel) -> RestrictedBody:
    """The 6-DOF rigid body of ``parameters.base`` restricted to ``pattern``."""
    body = model.RIGID_BODIES[parameters.base]
    values = pattern.substitution(parameters)
    e = pattern.embedding
    mass_matrix = e.T * _at(body.mass_matrix, values) * e
    coriolis_vector = e.T * _at(body.coriolis_vector, values)
    coriolis_matrix = e.T * _at(body.coriolis_matrix, values) * e
    gravity_vector = e.T * _at(body.gravity_vector, values)
    qdd, qdd_ref, qd_ref = (pattern.reduced(s) for s in (model.qdd, model.qdd_ref, model.qd_ref))
    forces = mass_matrix * qdd + coriolis_vector + gravity_vector
    reference_forces = mass_matrix * qdd_ref + coriolis_matrix * qd_ref + gravity_vector
    return RestrictedBody(
        parameters=parameters,
        structure_column=e.T * _at(model.generalised.structure_column, values),
        mass_matrix=mass_matrix,
        coriolis_vector=coriolis_vector,
        coriolis_matrix=coriolis_matrix,
        gravity_vector=gravity_vector,
        regressor=model._linear_coefficients(forces, parameters.symbols),
        slotine_li_regressor=model._linear_coefficients(reference_forces, parameters.symbols),
        kinetic_energy=_at(body.kinetic_energy, values),
        potential_energy=_at(body.potential_energy, values),
    )


@dataclass(frozen=True)
class NewtonEuler:
    """M_NE q̈_r + c_NE + g_NE = K_NE u: the world-frame force on the pattern's axes and the
    body-frame moments about ``moment_axes``, with ``relation`` B, B · (each of them) = the
    generalised form. The other rows of the 6-DOF form are identically 0 = 0 in the pattern.
    With at most one rotation B = I (the moment about y of a planar body is its generalised
    force), and the form is the generalised one."""

    structure_column: sp.Matrix
    mass_matrix: sp.Matrix
    coriolis_vector: sp.Matrix
    gravity_vector: sp.Matrix
    relation: sp.Matrix
    dropped: sp.Matrix  # the rows left out, every one of each side (tests: identically zero)


def newton_euler(pattern: Pattern, parameters: ParameterModel) -> NewtonEuler:
    """The Newton-Euler form of the 6-DOF model of ``parameters.base``, restricted: its rows
    of force along the pattern's axes and of moment about ``moment_axes``, its columns
    along E. B = blkdiag(I, P[moment_axes, rotations]ᵀ), since the generalised rotational
    rows are Pᵀ times the body moment and the moments left out vanish."""
    body = model.RIGID_BODIES[parameters.base]
    values = pattern.substitution(parameters)
    e = pattern.embedding
    rows = [*pattern.force_axes, *(3 + k for k in pattern.moment_axes)]
    left_out = [k for k in range(6) if k not in rows]
    column = _at(model.structure_column(model.cable_unit, "newton_euler"), values)
    mass = _at(body.newton_euler_mass_matrix, values) * e
    coriolis = _at(body.newton_euler_coriolis_vector, values)
    gravity = _at(body.newton_euler_gravity_vector, values)
    rotations = [k - 3 for k in pattern.pose_axes if k >= 3]
    euler_rate = _at(model.euler_rate, values)
    relation = sp.diag(sp.eye(len(pattern.force_axes)),
                       sp.Matrix(len(rotations), len(pattern.moment_axes),
                                 lambda r, c: euler_rate[pattern.moment_axes[c], rotations[r]]))
    return NewtonEuler(
        structure_column=column.extract(rows, [0]),
        mass_matrix=mass.extract(rows, list(range(mass.cols))),
        coriolis_vector=coriolis.extract(rows, [0]),
        gravity_vector=gravity.extract(rows, [0]),
        relation=relation,
        dropped=sp.Matrix.hstack(*(m.extract(left_out, list(range(m.cols)))
                                   for m in (column, mass, coriolis, gravity))),
    )


_MASS = "the point where the cables meet (the centre of mass)"
_CENTRE = "the centre of mass C"
_AXIS = "the platform reference point O, on the tool axis"
_TOOL = {"Iyy": transverse_inertia, "Ixx": transverse_inertia}

PATTERNS = {
    "3T": Pattern("3T", "motion_3t", "a point mass in space: q = [x, y, z], cables meeting at one point",
                  (0, 1, 2), (), (0, 1, 2), (), (_parameter_model("rho7", ("m",), reference=_MASS),)),
    "2T": Pattern("2T", "motion_2t", "a point mass in the vertical x-z plane: q = [x, z]",
                  (0, 2), (), (0, 2), (), (_parameter_model("rho7", ("m",), reference=_MASS),)),
    "1R2T": Pattern(
        "1R2T", "motion_1r2t", "a planar body in the vertical x-z plane: q = [x, z, θ2], θ2 about y",
        (0, 2, 4), (0, 2), (0, 2), (1,),
        (_parameter_model("rho7", ("m", "Iyy"), reference=_CENTRE),
         _parameter_model("rho10", ("m", "mcx", "mcz", "Iyy"))),
    ),
    "2R3T": Pattern(
        "2R3T", "motion_2r3t", "a symmetric tool axis (body z): q = [x, y, z, θ1, θ2], θ3 = 0, no spin",
        (0, 1, 2, 3, 4), (2,), (0, 1, 2), (0, 1),
        (_parameter_model("rho7", ("m", "It"), renamed=_TOOL, reference="the centre of mass C, on the axis"),
         _parameter_model("rho10", ("m", "mcz", "It"), renamed=_TOOL, reference=_AXIS)),
    ),
}
