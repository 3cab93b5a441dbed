"""Tier 1: symbolic identities of the derived model (derive.model), proved exactly.

An expression in sin and cos of the angles q3, q4, q5 is zero for every angle iff it is
zero after the Weierstrass substitution sin θ = 2t/(1+t²), cos θ = (1−t²)/(1+t²): the
result is a rational function of t (and of the other symbols), and it is zero iff the
expanded numerator is the zero polynomial. That is exact: no floating point, no
``simplify`` heuristics.

``is_zero`` builds that numerator directly with polynomial arithmetic (ten times faster
than ``together`` + ``expand`` of the substituted expression, which
``is_zero_by_together`` does and ``test_zero_tests_agree`` compares it with): writing
sᵢ, cᵢ for sin qᵢ, cos qᵢ, each monomial s^a c^b of angle k becomes
(2t)^a (1−t²)^b (1+t²)^(D−a−b) with D the largest a+b of that angle, i.e. the numerator
over the common denominator (1+t²)^D.
"""

from __future__ import annotations

import time

import pytest
import sympy as sp

from derive import model
from derive.codegen import STATE, Argument, Function

pytestmark = pytest.mark.sympy

_T = sp.symbols("t3:6", real=True)
_S = sp.symbols("s3:6", real=True)
_C = sp.symbols("c3:6", real=True)
_TRIG = {}
_WEIERSTRASS = {}
for _angle, _t, _s, _c in zip(model.angles, _T, _S, _C, strict=True):
    _TRIG[sp.sin(_angle)] = _s
    _TRIG[sp.cos(_angle)] = _c
    _WEIERSTRASS[sp.sin(_angle)] = 2 * _t / (1 + _t**2)
    _WEIERSTRASS[sp.cos(_angle)] = (1 - _t**2) / (1 + _t**2)


def _no_angles_left(expr: sp.Expr) -> None:
    left = expr.free_symbols & set(model.angles)
    assert not left, f"angles {left} survive the substitution (a trig form it does not cover)"


def weierstrass_numerator(expr: sp.Expr) -> sp.Poly:
    """The numerator, as a polynomial in t3, t4, t5, of expr after the substitution."""
    polynomial = sp.sympify(expr).xreplace(_TRIG)
    _no_angles_left(polynomial)
    p = sp.Poly(polynomial, *_S, *_C)
    assert not p.domain.is_EX, f"not a polynomial in sin and cos: {expr}"
    terms = p.terms()
    degree = [max(m[k] + m[k + 3] for m, _ in terms) for k in range(3)]
    domain = p.domain
    two_t = [sp.Poly(2 * t, *_T, domain=domain) for t in _T]
    one_minus = [sp.Poly(1 - t**2, *_T, domain=domain) for t in _T]
    one_plus = [sp.Poly(1 + t**2, *_T, domain=domain) for t in _T]
    total = sp.Poly(0, *_T, domain=domain)
    for monomial, coeff in terms:
        term = sp.Poly(coeff, *_T, domain=domain)
        for k in range(3):
            a, b = monomial[k], monomial[k + 3]
            term = term * two_t[k] ** a * one_minus[k] ** b * one_plus[k] ** (degree[k] - a - b)
        total = total + term
    return total


def is_zero(expr: sp.Expr) -> bool:
    return weierstrass_numerator(expr).is_zero


def is_zero_by_together(expr: sp.Expr) -> bool:
    """The plain form of the same test: substitute, ``together``, expand the numerator."""
    substituted = sp.sympify(expr).xreplace(_WEIERSTRASS)
    _no_angles_left(substituted)
    numerator, _ = sp.fraction(sp.together(substituted))
    return sp.expand(numerator) == 0


def nonzero_entries(matrix: sp.Matrix) -> list[tuple[int, int]]:
    """Indices of the entries that are not identically zero (entry-wise, which is faster)."""
    return [(i, j) for i in range(matrix.rows) for j in range(matrix.cols)
            if not is_zero(matrix[i, j])]


def assert_zero(matrix: sp.Matrix) -> None:
    bad = nonzero_entries(matrix)
    assert not bad, f"entries {bad} are not identically zero"


G = model.generalised
NE = model.newton_euler
M = G.mass_matrix
P = model.euler_rate
R = model.rotation


# --------------------------------------------------------- the zero test itself
def test_zero_test_detects_nonzero_and_is_fast():
    t1, t2 = model.angles[:2]
    start = time.perf_counter()
    assert is_zero(sp.sin(t1) ** 2 + sp.cos(t1) ** 2 - 1)
    assert is_zero(sp.sin(t1 + t2).expand(trig=True) - sp.sin(t1) * sp.cos(t2)
                   - sp.cos(t1) * sp.sin(t2))
    assert not is_zero(sp.sin(t1) ** 2 - sp.cos(t1) ** 2)
    assert not is_zero(sp.sin(t1) * sp.cos(t2) - sp.sin(t2) * sp.cos(t1))
    # A perturbation of one entry of a real identity is caught.
    bump = sp.Matrix(6, 6, lambda i, j: int((i, j) == (4, 5)))
    assert nonzero_entries(M - M.T + bump) == [(4, 5)]
    assert time.perf_counter() - start < 2.0


def test_zero_tests_agree():
    t1, t2, t3 = model.angles
    cases = [
        (M - M.T)[4, 5],
        (model.coriolis_matrix * model.qd - G.coriolis_vector)[5],
        M[5, 5],
        sp.sin(t1) * sp.cos(t2) ** 3 - sp.sin(t3) ** 2 * model.q[0],
        (sp.sin(t1) ** 2 + sp.cos(t1) ** 2 - 1) * model.rho[1],
    ]
    for case in cases:
        assert is_zero(case) == is_zero_by_together(case), case


# ---------------------------------------------------------------- identities
BODIES = list(model.RIGID_BODIES.values())
each_model = pytest.mark.parametrize("body", BODIES, ids=[b.parameters.name for b in BODIES])


@each_model
def test_regressor_times_params_is_the_dynamics(body):
    forces = body.mass_matrix * model.qdd + body.coriolis_vector + body.gravity_vector
    rho = body.parameters.symbols
    assert_zero(body.regressor * rho - forces)
    assert not body.regressor.free_symbols & set(rho), "Y must not depend on ρ"


@each_model
def test_mass_matrix_symmetric(body):
    assert_zero(body.mass_matrix - body.mass_matrix.T)


def test_newton_euler_mass_matrix_is_not_symmetric():
    """ERRATA row 2: Ī·P is not symmetric, which is why the generalised form is used."""
    assert nonzero_entries(NE.mass_matrix - NE.mass_matrix.T)


@each_model
def test_mdot_minus_2c_skew(body):
    s = model.time_derivative(body.mass_matrix) - 2 * body.coriolis_matrix
    assert_zero(s + s.T)


def test_naive_coriolis_split_is_not_skew():
    """ERRATA: the split Pᵀ(Ī Ṗ + [ω]× Ī P) gives C q̇ = c but not Ṁ − 2C skew."""
    inertia = model.inertia
    naive = sp.diag(sp.zeros(3, 3), P.T * (inertia * model.euler_rate_dot
                                          + model.skew(model.omega) * inertia * P))
    assert_zero(naive * model.qd - G.coriolis_vector)
    s = model.time_derivative(M) - 2 * naive
    assert nonzero_entries(s + s.T)


@each_model
def test_coriolis_matrix_times_qd_is_coriolis_vector(body):
    assert_zero(body.coriolis_matrix * model.qd - body.coriolis_vector)


def test_body_angular_velocity():
    """Rᵀ Ṙ = [P Θ̇]×: ω = P Θ̇ is the body-frame angular velocity."""
    r_dot = model.time_derivative(R)
    assert_zero(R.T * r_dot - model.skew(P * model.angle_rates))


def test_world_angular_velocity_is_not_p_thetadot():
    """Ṙ Rᵀ = [R P Θ̇]× (world frame), and that differs from [P Θ̇]×."""
    r_dot = model.time_derivative(R)
    assert_zero(r_dot * R.T - model.skew(R * P * model.angle_rates))
    assert nonzero_entries(r_dot * R.T - model.skew(P * model.angle_rates))


def test_rotation_orthonormal():
    assert_zero(R.T * R - sp.eye(3))
    assert_zero(R * R.T - sp.eye(3))
    assert is_zero(R.det() - 1)


def test_rotation_is_z_y_x_product():
    t1, t2, t3 = model.angles
    rz = sp.rot_axis3(t3).T  # sympy's rot_axis* are passive (transposed) rotations
    ry = sp.rot_axis2(t2).T
    rx = sp.rot_axis1(t1).T
    assert_zero(R - rz * ry * rx)


def test_euler_rate_matrix_is_p_of_eq5():
    t1, t2, _ = model.angles
    s1, c1, s2, c2 = sp.sin(t1), sp.cos(t1), sp.sin(t2), sp.cos(t2)
    assert_zero(P - sp.Matrix([[1, 0, -s2], [0, c1, s1 * c2], [0, -s1, c1 * c2]]))
    assert_zero(model.euler_rate_dot - model.time_derivative(P))


@each_model
def test_newton_euler_form_of_each_model(body):
    """blkdiag(I3, Pᵀ) times the Newton-Euler form (moments about the reference point, body
    frame) is the generalised form; for 7 parameters it is the paper's form below."""
    b = sp.diag(sp.eye(3), P.T)
    assert_zero(b * body.newton_euler_mass_matrix - body.mass_matrix)
    assert_zero(b * body.newton_euler_coriolis_vector - body.coriolis_vector)
    assert_zero(b * body.newton_euler_gravity_vector - body.gravity_vector)
    if body.parameters.name == "rho7":
        assert_zero(body.newton_euler_mass_matrix - NE.mass_matrix)
        assert_zero(body.newton_euler_coriolis_vector - NE.coriolis_vector)


def test_newton_euler_and_generalised_related_by_blkdiag():
    b = sp.diag(sp.eye(3), P.T)
    assert_zero(b * NE.mass_matrix - G.mass_matrix)
    assert_zero(b * NE.coriolis_vector - G.coriolis_vector)
    assert_zero(b * NE.gravity_vector - G.gravity_vector)
    assert_zero(b * NE.structure_column - G.structure_column)


def _inverse_length_as_symbol(expr: sp.Matrix, inv_length: sp.Symbol) -> sp.Matrix:
    """Replace 1/|l| (the only square root in the cable terms) by a plain symbol."""
    square = model.cable_vector.dot(model.cable_vector)
    out = expr.xreplace({sp.Pow(square, sp.Rational(-1, 2)): inv_length,
                         sp.Pow(square, sp.Rational(1, 2)): 1 / inv_length})
    assert not any(isinstance(a, sp.Pow) and a.exp.is_Rational and a.exp.q == 2
                   for a in out.atoms(sp.Pow)), "a square root survived"
    return out


def test_structure_column_is_virtual_work():
    """For the force u·e at p = c + R a the generalised force is (∂p/∂q)ᵀ e u."""
    point = model.position + R * model.anchor_platform
    jacobian = point.jacobian(model.q)
    inv_length = sp.Symbol("inv_length", positive=True)
    e = model.cable_vector * inv_length
    column = _inverse_length_as_symbol(G.structure_column, inv_length)
    assert_zero(column - jacobian.T * e)
    # and with an arbitrary force direction: the moment rows are Pᵀ (a × Rᵀ e).
    f = sp.Matrix(sp.symbols("f0:3", real=True))
    rotational = P.T * model.anchor_platform.cross(R.T * f)
    assert_zero(sp.Matrix.vstack(f, rotational) - jacobian.T * f)


def test_paper_world_moment_is_not_virtual_work():
    """ERRATA row 1: (R a) × e in the Newton-Euler rows is not the body moment a × Rᵀ e."""
    f = sp.Matrix(sp.symbols("f0:3", real=True))
    a = model.anchor_platform
    assert nonzero_entries((R * a).cross(f) - a.cross(R.T * f))
    # ... while it is the world-frame moment: R (a × Rᵀ f) = (R a) × f.
    assert_zero(R * a.cross(R.T * f) - (R * a).cross(f))


def test_cable_unit_vector_points_to_base_anchor():
    inv_length = sp.Symbol("inv_length", positive=True)
    unit = _inverse_length_as_symbol(model.cable_unit, inv_length)
    assert_zero(unit - (model.anchor_base - model.position - R * model.anchor_platform)
                * inv_length)


@each_model
def test_mass_matrix_is_kinetic_energy_hessian(body):
    hessian = sp.hessian(body.kinetic_energy, model.qd)
    assert_zero(hessian - body.mass_matrix)
    assert is_zero(body.kinetic_energy - (model.qd.T * body.mass_matrix * model.qd)[0, 0] / 2)


@each_model
def test_coriolis_vector_from_christoffel_symbols(body):
    """c_i = Σ_jk Γ_ijk q̇_j q̇_k, Γ_ijk = ½(∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i)."""
    q, qd, mass_matrix = model.q, model.qd, body.mass_matrix
    dm = [mass_matrix.diff(qk) for qk in q]  # dm[k][i, j] = ∂M_ij/∂q_k

    def gamma(i: int, j: int, k: int) -> sp.Expr:
        return (dm[k][i, j] + dm[j][i, k] - dm[i][j, k]) / 2

    christoffel_c = sp.Matrix([
        sum(gamma(i, j, k) * qd[j] * qd[k] for j in range(6) for k in range(6))
        for i in range(6)
    ])
    assert_zero(christoffel_c - body.coriolis_vector)
    # The Christoffel C matrix is also skew-consistent (ERRATA), and gives the same c.
    christoffel_cm = sp.Matrix(6, 6, lambda i, j: sum(gamma(i, j, k) * qd[k] for k in range(6)))
    s = model.time_derivative(mass_matrix) - 2 * christoffel_cm
    assert_zero(s + s.T)


@each_model
def test_lagrange_equations_give_m_qdd_plus_c_plus_g(body):
    """d/dt ∂L/∂q̇ − ∂L/∂q with L = T − V, expanded along q̈, is M q̈ + c + g."""
    q, qd, qdd = model.q, model.qd, model.qdd
    lagrangian = body.kinetic_energy - body.potential_energy
    momentum = sp.Matrix([lagrangian.diff(v) for v in qd])
    d_dt = model.time_derivative(momentum) + momentum.jacobian(qd) * qdd
    euler_lagrange = d_dt - sp.Matrix([lagrangian.diff(v) for v in q])
    assert_zero(euler_lagrange - (body.mass_matrix * qdd + body.coriolis_vector + body.gravity_vector))


@each_model
def test_gravity_vector_is_potential_gradient(body):
    grad = sp.Matrix([body.potential_energy.diff(v) for v in model.q])
    assert_zero(grad - body.gravity_vector)


def test_gravity_of_the_centre_of_mass_model_is_its_weight_only():
    assert G.gravity_vector.free_symbols == {model.mass, model.gravity}


@each_model
def test_slotine_li_regressor_reduces_to_regressor(body):
    reduced = body.slotine_li_regressor.xreplace(
        {**dict(zip(model.qd_ref, model.qd, strict=True)),
         **dict(zip(model.qdd_ref, model.qdd, strict=True))}
    )
    assert_zero(reduced - body.regressor)


@each_model
def test_slotine_li_regressor_times_params(body):
    forces = (body.mass_matrix * model.qdd_ref + body.coriolis_matrix * model.qd_ref
              + body.gravity_vector)
    assert_zero(body.slotine_li_regressor * body.parameters.symbols - forces)


@each_model
def test_momentum_regressors_rebuild_the_regressor_without_acceleration(body):
    """Composite adaptation's filtered model: d/dt Y_p(q, q̇) + Y_r(q, q̇) = Y(q, q̇, q̈), the
    time derivative along q̇ and q̈ (Y_p ρ = M q̇ is the momentum, Y_r ρ = g − Cᵀ q̇)."""
    regressors = model.momentum_regressors(body)
    rho = body.parameters.symbols
    assert_zero(regressors.momentum * rho - body.mass_matrix * model.qd)
    momentum_rate = model.time_derivative(regressors.momentum) + sum(
        (regressors.momentum.diff(v) * a for v, a in zip(model.qd, model.qdd, strict=True)),
        sp.zeros(*regressors.momentum.shape))
    assert_zero(momentum_rate + regressors.remainder - body.regressor)


# ------------------------------------------- the 10-parameter model and the 7-parameter one
_RHO7, _RHO10 = model.RIGID_BODIES["rho7"], model.RIGID_BODIES["rho10"]
_AT_CENTRE = {h: 0 for h in _RHO10.parameters.first_moment}  # c = 0: O is the centre of mass
_FIELDS = ("mass_matrix", "coriolis_vector", "coriolis_matrix", "gravity_vector", "kinetic_energy",
           "potential_energy")


@pytest.mark.parametrize("field", _FIELDS)
def test_ten_parameters_at_the_centre_of_mass_are_the_seven_expression_for_expression(field):
    """With m·c = 0 the 10-parameter expressions are the 7-parameter ones, symbol for
    symbol (same m and inertia symbols), before any simplification."""
    assert sp.sympify(getattr(_RHO10, field)).xreplace(_AT_CENTRE) == getattr(_RHO7, field)


def test_ten_parameter_regressor_holds_the_seven_parameter_one():
    """Y₁₀'s columns of m and Ī are Y₇ (the first moments add columns, change none)."""
    names = _RHO10.parameters.names
    columns = [names.index(n) for n in _RHO7.parameters.names]
    for ten, seven in ((_RHO10.regressor, _RHO7.regressor),
                       (_RHO10.slotine_li_regressor, _RHO7.slotine_li_regressor)):
        assert_zero(ten[:, columns] - seven)
        assert all(not is_zero(ten[r, c]) for r, c in ((0, 1), (1, 2), (2, 3), (3, 2)))


def test_ten_parameter_coupling_is_the_offset_centre_of_mass():
    """The kinetic energy is that of the centre of mass C = O + R c moving with the body:
    ½ m |v_C|² + ½ ωᵀ I_C ω with I_C = I_O − m([c]×ᵀ[c]×) (parallel axes), for m, c, I_C
    as symbols."""
    m = model.mass
    c = sp.Matrix(sp.symbols("c0:3", real=True))
    inertia_c = model.inertia_tensor(sp.Matrix(sp.symbols("J0:6", real=True)))
    inertia_o = inertia_c + m * model.skew(c).T * model.skew(c)
    v_c = model.qd[:3, 0] + model.rotation * model.omega.cross(c)
    expected = m * v_c.dot(v_c) / 2 + model.omega.dot(inertia_c * model.omega) / 2
    p = _RHO10.parameters
    values = {**dict(zip(p.first_moment, m * c, strict=True)),
              **{p.inertia[r, k]: inertia_o[r, k] for r in range(3) for k in range(3)}}
    assert is_zero(sp.expand(_RHO10.kinetic_energy.xreplace(values) - expected))
    height = (model.position + model.rotation * c)[2]
    assert is_zero(sp.expand(_RHO10.potential_energy.xreplace(values) - m * model.gravity * height))


def test_time_derivative_is_the_chain_rule():
    x, t1 = model.q[0], model.q[3]
    expr = sp.Matrix([x**2 * sp.sin(t1)])
    expected = 2 * x * model.qd[0] * sp.sin(t1) + x**2 * sp.cos(t1) * model.qd[3]
    assert_zero(model.time_derivative(expr) - sp.Matrix([expected]))


# ------------------------------------------------------------------- codegen guard
def test_codegen_refuses_undeclared_symbol():
    stray = sp.Symbol("stray")
    pose = Argument("q", tuple(model.q), STATE, "pose")
    with pytest.raises(ValueError, match="stray"):
        Function("bad", "uses a symbol it does not declare", (pose,),
                 sp.Matrix([model.q[0] + stray]))
    # the same expression with every symbol declared is accepted
    Function("good", "declares all", (pose, Argument("s", (stray,), STATE, "s")),
             sp.Matrix([model.q[0] + stray]))
