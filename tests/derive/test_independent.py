"""Tier 4: an independent derivation with sympy.physics.mechanics (Kane's method).

The same rigid body, built from nothing in derive/: frame B oriented from N by the
body-fixed 'ZYX' rotations θ3, θ2, θ1 (so that N.dcm(B) = Rz(θ3)·Ry(θ2)·Rx(θ1)), mass
centre at x, y, z, inertia dyadic in B with tensor entries, gravity along −N.z,
generalised speeds u = q̇, and six cable forces τ_i·e_i applied at the anchor points
C + R a_i towards the base anchors b_i (symbolic anchors and tensions). Kane's equations
M u̇ = forcing must agree with ours: the mass matrix with M of the generalised form, the
forcing with K τ − c − g, at seeded random states; against the runtime in double
precision and against derive.model at 30 digits.

The 10-parameter model is checked the same way, on a body whose mass centre C sits at c
(symbols, body frame) from the point O whose pose the coordinates are: O moves with u,
C and the anchors (relative to O) by Kane's two-point theorem, the inertia dyadic is
given about C and gravity acts at C. Ours takes ρ₁₀ = [m, m c, I_C + m(|c|² I − c cᵀ)].
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import mpmath
import numpy as np
import pytest
import sympy as sp
import sympy.physics.mechanics as me

from cablesim import CableRobot
from cablesim.model.parameters import about_reference_point
from derive import model

pytestmark = pytest.mark.sympy

N_CABLES = 6
DIGITS = 30


@dataclass(frozen=True)
class KaneModel:
    mass_matrix: sp.Matrix
    forcing: sp.Matrix
    rotation: sp.Matrix  # N.dcm(B): body components -> world components
    omega_body: sp.Matrix  # B's angular velocity in N, in B components
    args: tuple[sp.Symbol, ...]  # q, u, m, g, Ixx, Iyy, Izz, Ixy, Ixz, Iyz, [c], a, b, τ


def _kane(offset: bool) -> KaneModel:
    """Kane's equations of the platform; ``offset``: the coordinates are those of a point O
    with the mass centre at symbolic c from it (body frame), else of the mass centre."""
    coords = me.dynamicsymbols("x y z theta1 theta2 theta3")
    x, y, z, t1, t2, t3 = coords
    speeds = me.dynamicsymbols("u0:6")
    m, g = sp.symbols("m g", positive=True)
    ixx, iyy, izz, ixy, ixz, iyz = sp.symbols("Ixx Iyy Izz Ixy Ixz Iyz", real=True)
    frame_n = me.ReferenceFrame("N")
    frame_b = me.ReferenceFrame("B")
    frame_b.orient_body_fixed(frame_n, (t3, t2, t1), "ZYX")
    origin = me.Point("N0")
    origin.set_vel(frame_n, 0)
    reference = origin.locatenew("O", x * frame_n.x + y * frame_n.y + z * frame_n.z)
    reference.set_vel(frame_n, speeds[0] * frame_n.x + speeds[1] * frame_n.y + speeds[2] * frame_n.z)
    offset_symbols = sp.symbols("c0:3", real=True) if offset else ()
    if offset:
        centre = reference.locatenew("C", sum((ci * axis for ci, axis in zip(
            offset_symbols, (frame_b.x, frame_b.y, frame_b.z), strict=True)), sp.S.Zero * frame_b.x))
        centre.v2pt_theory(reference, frame_n, frame_b)
    else:
        centre = reference
    # me.inertia(frame, ixx, iyy, izz, ixy, iyz, izx): dyadic components, i.e. tensor entries
    body = me.RigidBody("P", centre, frame_b, m,
                        (me.inertia(frame_b, ixx, iyy, izz, ixy, iyz, ixz), centre))
    a = [sp.symbols(f"a{i}_0:3", real=True) for i in range(N_CABLES)]
    b = [sp.symbols(f"b{i}_0:3", real=True) for i in range(N_CABLES)]
    tensions = sp.symbols(f"tau0:{N_CABLES}", real=True)
    loads = [(centre, -m * g * frame_n.z)]
    for i in range(N_CABLES):
        anchor = reference.locatenew(f"A{i}", a[i][0] * frame_b.x + a[i][1] * frame_b.y
                                     + a[i][2] * frame_b.z)
        anchor.v2pt_theory(reference, frame_n, frame_b)
        base = origin.locatenew(f"B{i}", b[i][0] * frame_n.x + b[i][1] * frame_n.y
                                + b[i][2] * frame_n.z)
        loads.append((anchor, tensions[i] * base.pos_from(anchor).normalize()))
    kd = [qi.diff() - ui for qi, ui in zip(coords, speeds, strict=True)]
    method = me.KanesMethod(frame_n, q_ind=coords, u_ind=speeds, kd_eqs=kd)
    method.kanes_equations([body], loads)

    q_plain = sp.symbols("kq0:6", real=True)
    u_plain = sp.symbols("ku0:6", real=True)
    plain = {**dict(zip(coords, q_plain, strict=True)), **dict(zip(speeds, u_plain, strict=True))}
    # angle rates in ω appear as θ̇: replace them by u before the plain symbols
    rates = {qi.diff(): ui for qi, ui in zip(coords, speeds, strict=True)}
    omega = frame_b.ang_vel_in(frame_n).to_matrix(frame_b)
    return KaneModel(
        mass_matrix=me.msubs(method.mass_matrix, plain),
        forcing=me.msubs(method.forcing, plain),
        rotation=me.msubs(frame_n.dcm(frame_b), plain),
        omega_body=me.msubs(me.msubs(omega, rates), plain),
        args=(*q_plain, *u_plain, m, g, ixx, iyy, izz, ixy, ixz, iyz, *offset_symbols,
              *[s for v in a for s in v], *[s for v in b for s in v], *tensions),
    )


@pytest.fixture(scope="module")
def kane() -> KaneModel:
    return _kane(offset=False)


@pytest.fixture(scope="module")
def kane_offset() -> KaneModel:
    return _kane(offset=True)


@cache
def _ours_symbolic(parameters: str = "rho7") -> tuple[sp.Matrix, sp.Matrix, tuple[sp.Symbol, ...]]:
    """derive.model's M and K τ − c − g for six cables, with the argument order of
    KaneModel.args; for "rho10", ρ₁₀ written in m, the central inertia and c."""
    body = model.RIGID_BODIES[parameters]
    a = [sp.symbols(f"oa{i}_0:3", real=True) for i in range(N_CABLES)]
    b = [sp.symbols(f"ob{i}_0:3", real=True) for i in range(N_CABLES)]
    tensions = sp.symbols(f"otau0:{N_CABLES}", real=True)
    wrench = sp.zeros(6, 1)
    for i in range(N_CABLES):
        subs = {**dict(zip(model.anchor_platform, a[i], strict=True)),
                **dict(zip(model.anchor_base, b[i], strict=True))}
        wrench += model.generalised.structure_column.xreplace(subs) * tensions[i]
    mass_matrix = body.mass_matrix
    forcing = wrench - body.coriolis_vector - body.gravity_vector
    central = sp.symbols("oIxx oIyy oIzz oIxy oIxz oIyz", real=True)
    offset: tuple[sp.Symbol, ...] = ()
    if parameters == "rho10":
        p, m = body.parameters, model.mass
        offset = sp.symbols("oc0:3", real=True)
        c = sp.Matrix(offset)
        about_o = model.inertia_tensor(sp.Matrix(central)) + m * (c.dot(c) * sp.eye(3) - c * c.T)
        values = {**dict(zip(p.first_moment, m * c, strict=True)),
                  **{p.inertia[r, k]: about_o[r, k] for r in range(3) for k in range(3)}}
        mass_matrix, forcing = mass_matrix.xreplace(values), forcing.xreplace(values)
    else:
        values = dict(zip(model.rho[1:], central, strict=True))
        mass_matrix, forcing = mass_matrix.xreplace(values), forcing.xreplace(values)
    args = (*model.q, *model.qd, model.mass, model.gravity, *central, *offset,
            *[s for v in a for s in v], *[s for v in b for s in v], *tensions)
    return mass_matrix, forcing, args


@cache
def _compiled(expr: sp.ImmutableMatrix, args: tuple[sp.Symbol, ...]):
    return sp.lambdify(args, expr, modules="mpmath", cse=True)


def _evaluate(expr: sp.Matrix, args, values: np.ndarray) -> np.ndarray:
    """expr at the values of args, computed with DIGITS digits (an array of mpf)."""
    fn = _compiled(sp.ImmutableMatrix(expr), tuple(args))
    with mpmath.workdps(DIGITS):
        result = fn(*[mpmath.mpf(float(v)) for v in values])
        return np.array([[mpmath.mpf(x) for x in row] for row in result.tolist()], dtype=object)


def _states(sample, count: int, offset: bool = False):
    """(values in KaneModel.args order, robot, q, qd, tensions) at random states; ``offset``:
    the robot has the 10-parameter platform with its centre of mass at a random c."""
    a, b = sample.geometry(N_CABLES)
    params = sample.params()
    center = sample.rng.uniform(-0.3, 0.3, 3) if offset else np.zeros(0)
    gravity = 9.81
    robot = CableRobot(a, b, about_reference_point(params, center) if offset else params, gravity=gravity)
    out = []
    for _ in range(count):
        q, qd = sample.pose(), sample.velocity()
        tensions = sample.rng.uniform(0.0, 100.0, N_CABLES)
        values = np.concatenate([q, qd, params[:1], [gravity], params[1:], center, a.ravel(), b.ravel(),
                                 tensions])
        out.append((values, robot, q, qd, tensions))
    return out


def _as_float(array: np.ndarray) -> np.ndarray:
    return np.array(array.tolist(), dtype=float)


def test_frame_orientation_and_angular_velocity(kane, sample, ref):
    for values, _, q, qd, _ in _states(sample, 5):
        rotation = _as_float(_evaluate(kane.rotation, kane.args, values))
        np.testing.assert_allclose(rotation, ref.rotation(q), rtol=0, atol=1e-14)
        omega = _as_float(_evaluate(kane.omega_body, kane.args, values)).ravel()
        np.testing.assert_allclose(omega, ref.euler_rate(q) @ qd[3:], rtol=0, atol=1e-13)


@pytest.mark.parametrize("offset", [False, True], ids=["rho7", "rho10"])
def test_kane_mass_matrix_and_forcing_match_runtime(offset, kane, kane_offset, sample):
    kane = kane_offset if offset else kane
    for values, robot, q, qd, tensions in _states(sample, 6, offset):
        assert robot.model.name == ("rho10" if offset else "rho7")
        mass = _as_float(_evaluate(kane.mass_matrix, kane.args, values))
        forcing = _as_float(_evaluate(kane.forcing, kane.args, values)).ravel()
        ours = robot.structure_matrix(q) @ tensions - robot.coriolis_vector(q, qd) \
            - robot.gravity_vector(q)
        np.testing.assert_allclose(robot.mass_matrix(q), mass, rtol=1e-12,
                                   atol=1e-12 * np.abs(mass).max())
        np.testing.assert_allclose(ours, forcing, rtol=1e-11, atol=1e-11 * np.abs(forcing).max())
        # the same equations of motion: q̈ from Kane equals the runtime's forward dynamics
        np.testing.assert_allclose(robot.forward_dynamics(q, qd, tensions),
                                   np.linalg.solve(mass, forcing), rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("offset", [False, True], ids=["rho7", "rho10"])
def test_kane_matches_derive_model_at_high_precision(offset, kane, kane_offset, sample):
    kane = kane_offset if offset else kane
    mass_ours, forcing_ours, args_ours = _ours_symbolic("rho10" if offset else "rho7")
    for values, *_ in _states(sample, 3, offset):
        for theirs, ours in ((kane.mass_matrix, mass_ours), (kane.forcing, forcing_ours)):
            a = _evaluate(theirs, kane.args, values)
            b = _evaluate(ours, args_ours, values)
            with mpmath.workdps(DIGITS):
                scale = max(abs(x) for x in a.ravel())
                worst = max(abs(x - y) for x, y in zip(a.ravel(), b.ravel(), strict=True))
                assert worst <= mpmath.mpf("1e-24") * scale, (worst, scale)
