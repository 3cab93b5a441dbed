"""The motion patterns of derive.patterns (3T, 2T, 1R2T, 2R3T), proved exactly.

Tier 1 for each pattern and parameter model: the identities of test_symbolic.py (Y ρ,
symmetry, Hessian of T, Lagrange's equations of the pattern's own T − V, ∇V, C q̇ = c,
Ṁ − 2C skew, Slotine-Li), the structure matrix as virtual work of the pattern's own
anchor point, and derivations by hand that use nothing of derive.model: Newton's law for
the point masses, the Lagrangian of a planar body, and the tool axis n of 2R3T (whose
spin carries no energy). The dropped parameters are shown not to enter the planar model.
"""

from __future__ import annotations

import pytest
import sympy as sp
from test_symbolic import assert_zero, is_zero

from derive import model, patterns

pytestmark = pytest.mark.sympy

CASES = [(p, m) for p in patterns.PATTERNS.values() for m in p.parameter_models]
each = pytest.mark.parametrize(("pattern", "params"), CASES, ids=[f"{p.name}-{m.name}" for p, m in CASES])


def _body(pattern: patterns.Pattern, params: patterns.ParameterModel) -> patterns.RestrictedBody:
    return patterns.restrict(pattern, params)


def _states(pattern: patterns.Pattern) -> tuple[sp.Matrix, ...]:
    return tuple(pattern.reduced(s) for s in (model.q, model.qd, model.qdd, model.qd_ref, model.qdd_ref))


def _time_derivative(expr: sp.Matrix, pattern: patterns.Pattern) -> sp.Matrix:
    """d/dt along the pattern's own q̇ (the chain rule over its coordinates only)."""
    q, qd, *_ = _states(pattern)
    return sum((expr.diff(a) * b for a, b in zip(q, qd, strict=True)), sp.zeros(*expr.shape))


# ------------------------------------------------------------------ identities
@each
def test_regressor_times_params_is_the_dynamics(pattern, params):
    body = _body(pattern, params)
    _, _, qdd, _, _ = _states(pattern)
    forces = body.mass_matrix * qdd + body.coriolis_vector + body.gravity_vector
    assert_zero(body.regressor * params.symbols - forces)
    assert not body.regressor.free_symbols & set(params.symbols)
    assert body.regressor.shape == (len(pattern.pose_axes), len(params.symbols))


@each
def test_mass_matrix_is_the_kinetic_energy_hessian_and_symmetric(pattern, params):
    body = _body(pattern, params)
    _, qd, *_ = _states(pattern)
    assert_zero(body.mass_matrix - body.mass_matrix.T)
    assert_zero(sp.hessian(body.kinetic_energy, qd) - body.mass_matrix)


@each
def test_lagrange_equations_of_the_patterns_energy(pattern, params):
    """d/dt ∂L/∂q̇ − ∂L/∂q of the pattern's L = T − V, in its own coordinates."""
    body = _body(pattern, params)
    q, qd, qdd, _, _ = _states(pattern)
    lagrangian = body.kinetic_energy - body.potential_energy
    momentum = sp.Matrix([lagrangian.diff(v) for v in qd])
    d_dt = _time_derivative(momentum, pattern) + momentum.jacobian(qd) * qdd
    euler_lagrange = d_dt - sp.Matrix([lagrangian.diff(v) for v in q])
    assert_zero(euler_lagrange - (body.mass_matrix * qdd + body.coriolis_vector + body.gravity_vector))
    assert_zero(sp.Matrix([body.potential_energy.diff(v) for v in q]) - body.gravity_vector)


@each
def test_coriolis_matrix_is_skew_consistent(pattern, params):
    body = _body(pattern, params)
    _, qd, *_ = _states(pattern)
    assert_zero(body.coriolis_matrix * qd - body.coriolis_vector)
    s = _time_derivative(body.mass_matrix, pattern) - 2 * body.coriolis_matrix
    assert_zero(s + s.T)


@each
def test_slotine_li_regressor(pattern, params):
    body = _body(pattern, params)
    _, qd, qdd, qd_ref, qdd_ref = _states(pattern)
    forces = body.mass_matrix * qdd_ref + body.coriolis_matrix * qd_ref + body.gravity_vector
    assert_zero(body.slotine_li_regressor * params.symbols - forces)
    same = {**dict(zip(qd_ref, qd, strict=True)), **dict(zip(qdd_ref, qdd, strict=True))}
    assert_zero(body.slotine_li_regressor.xreplace(same) - body.regressor)


# ------------------------------------------------------- derivations by hand
g = model.gravity
m = sp.Symbol("m", real=True)


def _plane_rotation(theta: sp.Symbol) -> sp.Matrix:
    """Body to world in the x-z plane, turned by θ about y: x_w = x cos θ + z sin θ,
    z_w = −x sin θ + z cos θ (z turns towards x for θ > 0)."""
    return sp.Matrix([[sp.cos(theta), sp.sin(theta)], [-sp.sin(theta), sp.cos(theta)]])


def _lagrange(kinetic: sp.Expr, potential: sp.Expr, q: list, qd: list, qdd: list) -> sp.Matrix:
    """M q̈ + c + g of a Lagrangian: d/dt ∂L/∂q̇ − ∂L/∂q by the chain rule."""
    lagrangian = kinetic - potential
    rows = []
    for v in qd:
        momentum = lagrangian.diff(v)
        rows.append(sum(momentum.diff(a) * b for a, b in zip(q, qd, strict=True))
                    + sum(momentum.diff(b) * c for b, c in zip(qd, qdd, strict=True)))
    return sp.Matrix(rows) - sp.Matrix([lagrangian.diff(a) for a in q])


def _split(forces: sp.Matrix, qdd: list) -> tuple[sp.Matrix, sp.Matrix]:
    """(M, c + g) of forces linear in q̈."""
    mass = forces.jacobian(sp.Matrix(qdd))
    return mass, forces.xreplace({a: 0 for a in qdd})


def test_point_masses_are_newtons_law():
    """m q̈ + m g e_z = Σ u_i (b_i − p)/|b_i − p|, and the energy ½ m |ṗ|² + m g z."""
    for name, axes in (("3T", (0, 1, 2)), ("2T", (0, 2))):
        pattern = patterns.PATTERNS[name]
        body = _body(pattern, pattern.parameter_models[0])
        p, v = sp.Matrix([model.q[k] for k in axes]), sp.Matrix([model.qd[k] for k in axes])
        b = sp.Matrix([model.anchor_base[k] for k in axes])
        up = sp.Matrix([int(k == 2) for k in axes])
        assert body.mass_matrix == m * sp.eye(len(axes))
        assert body.coriolis_vector == sp.zeros(len(axes), 1) == body.coriolis_matrix * v
        assert body.gravity_vector == m * g * up
        inv_length = 1 / sp.sqrt(((b - p).T * (b - p))[0])
        assert sp.simplify(body.structure_column - (b - p) * inv_length) == sp.zeros(len(axes), 1)
        assert sp.expand(body.kinetic_energy - m * v.dot(v) / 2) == 0
        assert sp.expand(body.potential_energy - m * g * p[-1]) == 0


def _with_inverse_length(column: sp.Matrix, pattern: patterns.Pattern, inverse: sp.Symbol) -> sp.Matrix:
    """The structure column with 1/|l| (its only square root) as a symbol."""
    square = model.cable_vector.dot(model.cable_vector).xreplace(pattern.substitution())
    out = column.xreplace({sp.Pow(square, sp.Rational(-1, 2)): inverse})
    assert not any(a.exp == sp.Rational(-1, 2) for a in out.atoms(sp.Pow)), "a square root survived"
    return out


def test_planar_body_is_its_own_lagrangian():
    """1R2T about O: the centre of mass at O + R₂(θ) c in the plane, T = ½ m |v_C|² +
    ½ I_C θ̇², I_O = I_C + m |c|², V = m g z_C; and a cable's torque about O is the y
    component of (R a) × e (in the x-z plane: r_z e_x − r_x e_z)."""
    pattern = patterns.PATTERNS["1R2T"]
    q, qd, qdd = (list(pattern.reduced(s)) for s in (model.q, model.qd, model.qdd))
    cx, cz, central = sp.symbols("cx cz I_C", real=True)
    turn = _plane_rotation(q[2])
    offset = turn * sp.Matrix([cx, cz])
    v_c = sp.Matrix(qd[:2]) + offset.diff(q[2]) * qd[2]
    kinetic = m * v_c.dot(v_c) / 2 + central * qd[2] ** 2 / 2
    potential = m * g * (q[1] + offset[1])
    mass_mine, rest_mine = _split(_lagrange(kinetic, potential, q, qd, qdd), qdd)
    for params in pattern.parameter_models:
        body = _body(pattern, params)
        if params.name == "rho2":  # about C: c = 0
            values = {cx: 0, cz: 0, central: params.symbols[1]}
        else:  # ρ₄ = [m, m cx, m cz, I_O]
            mcx, mcz, about_o = params.symbols[1:]
            values = {cx: mcx / m, cz: mcz / m, central: about_o - (mcx**2 + mcz**2) / m}
        assert_zero(sp.expand(mass_mine.xreplace(values) - body.mass_matrix))
        assert_zero(sp.expand(rest_mine.xreplace(values) - body.coriolis_vector - body.gravity_vector))

    inverse = sp.Symbol("inverse_length", positive=True)
    r = turn * sp.Matrix([model.anchor_platform[0], model.anchor_platform[2]])
    direction = sp.Matrix([model.anchor_base[0] - q[0] - r[0], model.anchor_base[2] - q[1] - r[1]]) * inverse
    mine = sp.Matrix([direction[0], direction[1], r[1] * direction[0] - r[0] * direction[1]])
    column = _body(pattern, pattern.parameter_models[0]).structure_column
    assert_zero(_with_inverse_length(column, pattern, inverse) - mine)


def test_planar_dynamics_hold_no_out_of_plane_parameter():
    """Restricted with every 6-DOF parameter free, the planar body's M, c, g and energy hold
    only m, m·cx, m·cz and Iyy: the parameters 1R2T drops do not enter its motion."""
    pattern = patterns.PATTERNS["1R2T"]
    body, values, e = model.RIGID_BODIES["rho10"], pattern.substitution(), pattern.embedding
    pieces = [e.T * body.mass_matrix.xreplace(values) * e, e.T * body.coriolis_vector.xreplace(values),
              e.T * body.coriolis_matrix.xreplace(values) * e, e.T * body.gravity_vector.xreplace(values),
              sp.Matrix([body.kinetic_energy, body.potential_energy]).xreplace(values)]
    used = set().union(*(piece.free_symbols for piece in pieces)) & set(body.parameters.symbols)
    assert used == set(pattern.parameter_models[1].symbols)


def test_tool_axis_is_its_own_lagrangian():
    """2R3T about O on the axis, by hand: the axis n = Ry(θ2) Rx(θ1) e_z, the centre of mass
    at O + c n, T = ½ m |v_C|² + ½ I_tC |ṅ|² (no spin: the axial angular velocity is zero),
    I_tO = I_tC + m c², V = m g (z + c n_z); a cable's generalised force is the virtual
    work of the force at the anchor p + a n."""
    pattern = patterns.PATTERNS["2R3T"]
    q, qd, qdd = (list(pattern.reduced(s)) for s in (model.q, model.qd, model.qdd))
    t1, t2 = q[3], q[4]
    n = sp.Matrix([sp.cos(t1) * sp.sin(t2), -sp.sin(t1), sp.cos(t1) * sp.cos(t2)])
    n_dot = n.jacobian(sp.Matrix(q)) * sp.Matrix(qd)
    c, central = sp.symbols("c I_tC", real=True)
    v_c = sp.Matrix(qd[:3]) + c * n_dot
    kinetic = m * v_c.dot(v_c) / 2 + central * n_dot.dot(n_dot) / 2
    potential = m * g * (q[2] + c * n[2])
    mass_mine, rest_mine = _split(_lagrange(kinetic, potential, q, qd, qdd), qdd)
    for params in pattern.parameter_models:
        body = _body(pattern, params)
        if params.name == "rho2":
            values = {c: 0, central: params.symbols[1]}
        else:  # ρ₃ = [m, m c, I_tO]
            mc, about_o = params.symbols[1:]
            values = {c: mc / m, central: about_o - mc**2 / m}
        assert_zero(sp.expand(mass_mine.xreplace(values) - body.mass_matrix))
        assert_zero(sp.expand(rest_mine.xreplace(values) - body.coriolis_vector - body.gravity_vector))
        assert is_zero(sp.expand(kinetic.xreplace(values) - body.kinetic_energy))

    anchor = sp.Matrix(q[:3]) + model.anchor_platform[2] * n
    inverse = sp.Symbol("inverse_length", positive=True)
    column = _body(pattern, pattern.parameter_models[0]).structure_column
    assert_zero(_with_inverse_length(column, pattern, inverse)
                - anchor.jacobian(sp.Matrix(q)).T * (model.anchor_base - anchor) * inverse)


def test_tool_axis_of_the_chart_is_the_body_z_axis():
    """R = Rz(θ3)Ry(θ2)Rx(θ1) at θ3 = 0 points body z along n, and the tool has no
    inertia about it: the axial inertia Izz and the products are 0, Ixx = Iyy = It."""
    pattern = patterns.PATTERNS["2R3T"]
    rotation = patterns.kinematics(pattern).rotation
    t1, t2 = model.q[3], model.q[4]
    n = sp.Matrix([sp.cos(t1) * sp.sin(t2), -sp.sin(t1), sp.cos(t1) * sp.cos(t2)])
    assert_zero(rotation[:, 2] - n)
    tool = pattern.parameter_models[0].embedding
    rho = model.rho
    assert [tool[s] for s in rho] == [m, patterns.transverse_inertia, patterns.transverse_inertia, 0, 0, 0, 0]


# ------------------------------------------------------------ Newton-Euler form
@each
def test_newton_euler_form_gives_the_generalised_one(pattern, params):
    """B · (M_NE, c_NE, g_NE, K_NE) = (M, c, g, K) with B = blkdiag(I, P[moment axes,
    rotations]ᵀ), and every row of the 6-DOF form that the pattern leaves out is 0 = 0 in it
    (for 2R3T: the axial moment, of inertia, weight and cables alike)."""
    body, form = _body(pattern, params), patterns.newton_euler(pattern, params)
    b = form.relation
    assert_zero(b * form.mass_matrix - body.mass_matrix)
    assert_zero(b * form.coriolis_vector - body.coriolis_vector)
    assert_zero(b * form.gravity_vector - body.gravity_vector)
    assert_zero(b * form.structure_column - body.structure_column)
    assert_zero(form.dropped)
    rotations = sum(k >= 3 for k in pattern.pose_axes)
    assert (b == sp.eye(b.rows)) == (rotations <= 1)
