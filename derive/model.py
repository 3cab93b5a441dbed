"""The symbolic model of a cable robot's platform: kinematics, dynamics, regressors.

Everything here follows ``shared/paper/ERRATA.md`` (the corrected reading of the
seed paper), not the paper's equations as printed:

* q = [x, y, z, θ1, θ2, θ3]: position of the centre of mass C in the world frame,
  then the Euler angles of eq. 3, R = Rz(θ3)·Ry(θ2)·Rx(θ1).
* ω = P(Θ) Θ̇ is the angular velocity in the *body* frame (Rᵀ Ṙ = [ω]×).
* ρ = [m, Ixx, Iyy, Izz, Ixy, Ixz, Iyz], the inertia about C in the body frame with
  the products entered as tensor entries (the 7-parameter model, "rho7").
* The 10-parameter model "rho10" about a platform reference point O that need not be
  the centre of mass: ρ₁₀ = [m, m·cx, m·cy, m·cz, Ixx, Iyy, Izz, Ixy, Ixz, Iyz], the
  first moments m·c (c from O to C, body frame) and the inertia about O; q is then the
  pose of O, and the anchors a_i are relative to O. With c = 0 it is the 7-parameter
  model, expression for expression (:func:`rigid_body` builds both from one derivation).
* Gravity lives on the left-hand side:  M q̈ + c + g = K u  (generalised form),
  with the Newton-Euler form M_NE q̈ + c_NE + g = K_NE u related to it by
  blkdiag(I3, Pᵀ).

The expressions are built in compact closed form (no ``simplify``: it does not finish
on the structure matrix); ``tests/derive/test_symbolic.py`` proves them equal to the
Lagrangian, Christoffel and virtual-work forms, and ``tests/derive/test_independent.py`` to
``sympy.physics.mechanics.KanesMethod``.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

q = sp.Matrix(sp.symbols("q0:6", real=True))
qd = sp.Matrix(sp.symbols("qd0:6", real=True))
qdd = sp.Matrix(sp.symbols("qdd0:6", real=True))
# Reference velocity and acceleration of Slotine-Li control.
qd_ref = sp.Matrix(sp.symbols("qdr0:6", real=True))
qdd_ref = sp.Matrix(sp.symbols("qddr0:6", real=True))
rho = sp.Matrix(sp.symbols("m Ixx Iyy Izz Ixy Ixz Iyz", real=True))
rho10 = sp.Matrix(sp.symbols("m mcx mcy mcz Ixx Iyy Izz Ixy Ixz Iyz", real=True))
gravity = sp.Symbol("gravity", real=True)
# One cable: platform anchor a (body frame, relative to C) and base anchor b (world).
anchor_platform = sp.Matrix(sp.symbols("a0:3", real=True))
anchor_base = sp.Matrix(sp.symbols("b0:3", real=True))

position = q[:3, 0]
angles = q[3:, 0]
angle_rates = qd[3:, 0]
mass = rho[0]


def skew(v: sp.Matrix) -> sp.Matrix:
    """[v]×, the matrix with [v]× w = v × w."""
    return sp.Matrix([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def time_derivative(expr: sp.Matrix) -> sp.Matrix:
    """d/dt of an expression in q, along q̇ (chain rule; no explicit time)."""
    return sum((expr.diff(qi) * qdi for qi, qdi in zip(q, qd, strict=True)), sp.zeros(*expr.shape))


def _rotation_matrix() -> sp.Matrix:
    t1, t2, t3 = angles
    rx = sp.Matrix([[1, 0, 0], [0, sp.cos(t1), -sp.sin(t1)], [0, sp.sin(t1), sp.cos(t1)]])
    ry = sp.Matrix([[sp.cos(t2), 0, sp.sin(t2)], [0, 1, 0], [-sp.sin(t2), 0, sp.cos(t2)]])
    rz = sp.Matrix([[sp.cos(t3), -sp.sin(t3), 0], [sp.sin(t3), sp.cos(t3), 0], [0, 0, 1]])
    return rz * ry * rx


def _euler_rate_matrix() -> sp.Matrix:
    t1, t2, _ = angles
    s1, c1, s2, c2 = sp.sin(t1), sp.cos(t1), sp.sin(t2), sp.cos(t2)
    return sp.Matrix([[1, 0, -s2], [0, c1, s1 * c2], [0, -s1, c1 * c2]])


def inertia_tensor(params: sp.Matrix) -> sp.Matrix:
    """Ī from the last six entries of ρ (either model), products of inertia as tensor
    entries (ERRATA, Table 2 row)."""
    ixx, iyy, izz, ixy, ixz, iyz = params[-6:]
    return sp.Matrix([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


rotation = _rotation_matrix()  # eq. 3
euler_rate = _euler_rate_matrix()  # eq. 5
euler_rate_dot = time_derivative(euler_rate)
omega = euler_rate * angle_rates  # eq. 4, body frame
inertia = inertia_tensor(rho)

# Eqs. 1-2: the cable vector from the platform anchor to the base anchor.
cable_vector = anchor_base - position - rotation * anchor_platform
cable_length = sp.sqrt(cable_vector.dot(cable_vector))
cable_unit = cable_vector / cable_length
# l̇ by the chain rule along q̇; tests/model/test_kinematics.py checks it against −Kᵀ q̇ (virtual
# work), which is derived independently through P(Θ).
cable_length_rate = time_derivative(sp.Matrix([cable_length]))

# A swivel pulley at the base anchor (the model of CASPR's and cdpyr's pulley kinematics,
# derived here). The cable comes from the winch along the swivel axis s (unit, pointing
# back towards the winch) and first touches the wheel at b; the wheel (radius r) turns
# about s so that its plane holds the platform anchor A = c + R a. With h = A − b split
# into its axial part h·s and its radial part of length ρ_r along w, the wheel's centre
# is m = b + r w; from m, A sits at d = (ρ_r − r) w + (h·s) s, |d| = ρ. The cable wraps
# from b through the angle β and leaves at the tangent point t along the segment of
# length λ = √(ρ² − r²):
#     β = atan2(h·s, ρ_r − r) + π − acos(r/ρ),   l = r β + λ,
# and pulls A towards t along e = −(λ d + r (ρ_r − r) s − r (h·s) w) / ρ² (in-plane,
# perpendicular to t − m). Valid for ρ > r and β ≥ 0, i.e. with A out of the wheel and
# not tucked under it; r = 0 is the point anchor (the runtime keeps point kernels for it).
pulley_axis = sp.Matrix(sp.symbols("s0:3", real=True))
pulley_radius = sp.Symbol("r", real=True)
anchor_world = position + rotation * anchor_platform
_reach = anchor_world - anchor_base
_axial = _reach.dot(pulley_axis)
_radial_vector = _reach - _axial * pulley_axis
_radial = sp.sqrt(_radial_vector.dot(_radial_vector))
_towards = _radial_vector / _radial
_in_plane = _radial - pulley_radius  # d·w
_distance2 = _in_plane**2 + _axial**2  # ρ²
_segment = sp.sqrt(_distance2 - pulley_radius**2)  # λ
# π − acos(r/ρ) written as atan2(λ, −r): the same angle in (π/2, π], without π (which
# strict C99 does not name).
pulley_wrap_angle = sp.atan2(_axial, _in_plane) + sp.atan2(_segment, -pulley_radius)
pulley_unit = -(
    (_segment * _in_plane - pulley_radius * _axial) * _towards
    + (_segment * _axial + pulley_radius * _in_plane) * pulley_axis
) / _distance2
pulley_cable_vector = _segment * pulley_unit  # from A to the leave point t
pulley_cable_length = pulley_radius * pulley_wrap_angle + _segment
pulley_cable_length_rate = time_derivative(sp.Matrix([pulley_cable_length]))


@dataclass(frozen=True)
class Dynamics:
    """M q̈ + c + g = K u for one choice of rotational rows."""

    mass_matrix: sp.Matrix
    coriolis_vector: sp.Matrix
    gravity_vector: sp.Matrix
    structure_column: sp.Matrix


def _block(top: sp.Matrix, bottom: sp.Matrix) -> sp.Matrix:
    return sp.Matrix.vstack(top, bottom)


def structure_column(unit: sp.Matrix, form: str) -> sp.Matrix:
    """The wrench of a unit tension pulling the platform anchor a along ``unit`` (world):
    [e; a × Rᵀ e] in Newton-Euler coordinates (ERRATA row 1: the body-frame moment, not
    (R a) × e), its rotational rows premultiplied by Pᵀ in the generalised form."""
    moment = anchor_platform.cross(rotation.T * unit)
    return _block(unit, euler_rate.T * moment if form == "generalised" else moment)


@dataclass(frozen=True)
class Parameters:
    """A platform parameter vector ρ and what its entries are."""

    name: str  # "rho7" or "rho10"
    symbols: sp.Matrix  # (k, 1), linear coordinates of the dynamics
    names: tuple[str, ...]
    units: tuple[str, ...]
    reference: str  # the point the pose q and the inertia refer to
    mass: sp.Symbol
    first_moment: sp.Matrix  # m·c in the body frame (zeros: the reference point is C)
    inertia: sp.Matrix  # (3, 3) about the reference point, body frame


def _parameters(name: str) -> Parameters:
    if name == "rho7":
        return Parameters(name, rho, tuple(map(str, rho)), ("kg",) + ("kg·m²",) * 6,
                          "the centre of mass C", rho[0], sp.zeros(3, 1), inertia_tensor(rho))
    if name == "rho10":
        return Parameters(name, rho10, tuple(map(str, rho10)), ("kg",) + ("kg·m",) * 3 + ("kg·m²",) * 6,
                          "the platform reference point O", rho10[0], rho10[1:4, 0], inertia_tensor(rho10))
    raise ValueError(f"unknown parameter model {name!r}; expected rho7 or rho10")


@dataclass(frozen=True)
class RigidBody:
    """The generalised (Lagrange) form M q̈ + c + g = K u of the platform in one parameter
    model, with its Coriolis matrix, regressors and energy."""

    parameters: Parameters
    mass_matrix: sp.Matrix
    coriolis_vector: sp.Matrix
    coriolis_matrix: sp.Matrix
    gravity_vector: sp.Matrix
    regressor: sp.Matrix  # Y(q, q̇, q̈) ρ = M q̈ + c + g
    slotine_li_regressor: sp.Matrix  # Y(q, q̇, q̇_r, q̈_r) ρ = M q̈_r + C q̇_r + g
    kinetic_energy: sp.Expr
    potential_energy: sp.Expr
    # The Newton-Euler form: world-frame force, body-frame moment about the reference point
    # (blkdiag(I3, Pᵀ) times it is the generalised form).
    newton_euler_mass_matrix: sp.Matrix
    newton_euler_coriolis_vector: sp.Matrix
    newton_euler_gravity_vector: sp.Matrix


def _linear_coefficients(expression: sp.Matrix, symbols: sp.Matrix) -> sp.Matrix:
    """The Jacobian of ``expression``, which is linear in ``symbols``: column k is the
    expression at the k-th unit vector. The same expressions as ``jacobian`` gives, term for
    term, at a tenth of its cost (tests/derive/test_symbolic.py holds Y ρ = M q̈ + c + g)."""
    return sp.Matrix.hstack(*(expression.xreplace({s: int(s == k) for s in symbols}) for k in symbols))


def rigid_body(parameters: str) -> RigidBody:
    """The platform's dynamics in the parameter model ``parameters`` ("rho7" or "rho10").

    With h = m·c the first moment and Ī the inertia about the reference point O (pose
    q = [p, Θ] of O), the centre of mass moves at ṗ + R (ω × c), so

        T = ½ m ṗ·ṗ + ṗ·R (ω × h) + ½ ωᵀ Ī ω,    V = g (m z + e_zᵀ R h),
        M = [[m I, −R [h]× P], [Pᵀ [h]× Rᵀ, Pᵀ Ī P]],
        c = [R (ω × (ω × h) − [h]× Ṗ Θ̇);  Pᵀ (Ī Ṗ Θ̇ + ω × Ī ω)],
        g = [0, 0, m g;  g Pᵀ (h × Rᵀ e_z)]

    (the rotational rows are Euler's equation about the moving point O, which gains
    h × Rᵀ p̈ but no velocity term). The Coriolis matrix keeps the translational rows'
    velocity terms in the coupling block, C = [[0, Ṁ₁₂], [0, Pᵀ Ī Ṗ − Pᵀ [Ī ω]× P]],
    which makes Ṁ − 2C skew-symmetric (its (1,2) block cancels the (2,1) block of Ṁ).
    With h = 0 every h term is an exact zero, and the 7-parameter model comes out
    expression for expression.
    """
    p = _parameters(parameters)
    m, h, inertia_o = p.mass, p.first_moment, p.inertia
    coupling = -rotation * skew(h) * euler_rate  # M₁₂
    coupling_dot = -rotation * (skew(omega) * skew(h) * euler_rate + skew(h) * euler_rate_dot)
    rotational = inertia_o * euler_rate_dot * angle_rates + omega.cross(inertia_o * omega)
    mass_matrix = _block(sp.Matrix.hstack(m * sp.eye(3), coupling),
                         sp.Matrix.hstack(coupling.T, euler_rate.T * inertia_o * euler_rate))
    translational = rotation * (omega.cross(omega.cross(h)) - skew(h) * euler_rate_dot * angle_rates)
    coriolis_vector = _block(translational, euler_rate.T * rotational)
    # A Coriolis matrix with C q̇ = c and Ṁ − 2C skew-symmetric (ERRATA: C_rot). The
    # tempting split Pᵀ(Ī Ṗ + [ω]× Ī P) is not skew-consistent.
    coriolis_matrix = _block(
        sp.Matrix.hstack(sp.zeros(3, 3), coupling_dot),
        sp.Matrix.hstack(sp.zeros(3, 3), euler_rate.T * inertia_o * euler_rate_dot
                         - euler_rate.T * skew(inertia_o * omega) * euler_rate),
    )
    up = sp.Matrix([0, 0, 1])
    weight_moment = gravity * h.cross(rotation.T * up)  # of the weight about O, body frame
    gravity_vector = _block(sp.Matrix([0, 0, m * gravity]), euler_rate.T * weight_moment)
    forces = mass_matrix * qdd + coriolis_vector + gravity_vector
    reference_forces = mass_matrix * qdd_ref + coriolis_matrix * qd_ref + gravity_vector
    linear_velocity = qd[:3, 0]
    return RigidBody(
        parameters=p,
        mass_matrix=mass_matrix,
        coriolis_vector=coriolis_vector,
        coriolis_matrix=coriolis_matrix,
        gravity_vector=gravity_vector,
        regressor=_linear_coefficients(forces, p.symbols),
        slotine_li_regressor=_linear_coefficients(reference_forces, p.symbols),
        kinetic_energy=(sp.Rational(1, 2) * m * linear_velocity.dot(linear_velocity)
                        + linear_velocity.dot(rotation * omega.cross(h))
                        + sp.Rational(1, 2) * omega.dot(inertia_o * omega)),
        potential_energy=gravity * (m * q[2] + (rotation * h)[2]),
        newton_euler_mass_matrix=_block(sp.Matrix.hstack(m * sp.eye(3), coupling),
                                        sp.Matrix.hstack(skew(h) * rotation.T, inertia_o * euler_rate)),
        newton_euler_coriolis_vector=_block(translational, rotational),
        newton_euler_gravity_vector=_block(sp.Matrix([0, 0, m * gravity]), weight_moment),
    )


RIGID_BODIES = {name: rigid_body(name) for name in ("rho7", "rho10")}
_rho7 = RIGID_BODIES["rho7"]

# The paper's Newton-Euler form (eqs. 7-15), 7 parameters.
_euler_rotational = inertia * euler_rate_dot * angle_rates + omega.cross(inertia * omega)
newton_euler = Dynamics(
    mass_matrix=sp.diag(mass * sp.eye(3), inertia * euler_rate),
    coriolis_vector=_block(sp.zeros(3, 1), _euler_rotational),
    gravity_vector=_rho7.gravity_vector,
    structure_column=structure_column(cable_unit, "newton_euler"),
)

# The generalised (Lagrange) form of the 7-parameter model: rotational rows premultiplied
# by Pᵀ, which makes M symmetric and gives the skew structure that adaptive control needs.
# Its structure column serves the 10-parameter model too: anchors are relative to the
# pose's reference point in both.
generalised = Dynamics(
    mass_matrix=_rho7.mass_matrix,
    coriolis_vector=_rho7.coriolis_vector,
    gravity_vector=_rho7.gravity_vector,
    structure_column=structure_column(cable_unit, "generalised"),
)
coriolis_matrix = _rho7.coriolis_matrix
regressor = _rho7.regressor
slotine_li_regressor = _rho7.slotine_li_regressor
kinetic_energy = _rho7.kinetic_energy
potential_energy = _rho7.potential_energy



@dataclass(frozen=True)
class MomentumRegressors:
    """The regressors of composite adaptation's filtered model, which needs no q̈: with
    p = M q̇ the generalised momentum and Ṁ = C + Cᵀ (C skew-consistent), the dynamics are
    M q̈ + c + g = ṗ − Cᵀ q̇ + g, so Y(q, q̇, q̈) = d/dt Y_p(q, q̇) + Y_r(q, q̇)."""

    momentum: sp.Matrix  # Y_p(q, q̇): Y_p ρ = M q̇
    remainder: sp.Matrix  # Y_r(q, q̇): Y_r ρ = g − Cᵀ q̇


def momentum_regressors(body: RigidBody) -> MomentumRegressors:
    """Y_p and Y_r of one parameter model (tests/derive/test_symbolic.py holds
    d/dt Y_p + Y_r = Y)."""
    symbols = body.parameters.symbols
    return MomentumRegressors(
        momentum=_linear_coefficients(body.mass_matrix * qd, symbols),
        remainder=_linear_coefficients(body.gravity_vector - body.coriolis_matrix.T * qd, symbols),
    )
