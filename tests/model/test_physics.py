"""Tier 3: physical properties of the runtime model (cablesim.CableRobot).

Energies, momenta and cable lengths are computed here with the NumPy reference of
conftest.py (from ERRATA.md), not with the code under test. Trajectories are integrated
with scipy's DOP853 at rtol = atol = 1e-12.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from cablesim import CableRobot, load_robot
from cablesim.generated import newton_euler

TOL = 1e-12
# A platform with non-diagonal inertia (positive definite: eigenvalues ~0.4, 1.0, 1.8).
PARAMS = np.array([12.0, 1.1, 0.8, 1.3, 0.15, -0.2, 0.1])
Q0 = np.array([0.05, -0.1, 1.0, 0.2, -0.15, 0.3])
# Tumbling: fast rotation about all three axes, plus some translation.
QD0 = np.array([0.3, -0.2, 0.25, 2.5, -1.0, 3.0])
DURATION = 0.6
# Elastic cables: tension k (L − L0), L0 shorter than the cables at Q0 so they pull.
STIFFNESS = 400.0
SLACK = 0.85


def _integrate(rhs, q0, qd0, duration, samples=61):
    sol = solve_ivp(lambda t, y: np.concatenate([y[6:], rhs(y[:6], y[6:])]), (0.0, duration),
                    np.concatenate([q0, qd0]), method="DOP853", rtol=TOL, atol=TOL,
                    t_eval=np.linspace(0.0, duration, samples))
    assert sol.success, sol.message
    q, qd = sol.y[:6].T, sol.y[6:].T
    # the motion must stay clear of the Euler singularity for the check to mean anything
    assert np.max(np.abs(q[:, 4])) < 1.4
    return q, qd


def _free_robot(sample) -> CableRobot:
    a, b = sample.geometry(6)
    return CableRobot(a, b, PARAMS, gravity=0.0)


def _elastic_robot() -> CableRobot:
    default = load_robot()
    return CableRobot(default.platform_anchors, default.base_anchors, PARAMS, gravity=9.81)


def _rest_lengths(robot, ref):
    return SLACK * ref.cable_lengths(Q0, robot.platform_anchors, robot.base_anchors)


def _elastic_tensions(robot, ref, q, rest):
    return STIFFNESS * (ref.cable_lengths(q, robot.platform_anchors, robot.base_anchors) - rest)


def _elastic_energy(robot, ref, q, qd, rest):
    kinetic = ref.kinetic_energy(q, qd, robot.params)
    lengths = ref.cable_lengths(q, robot.platform_anchors, robot.base_anchors)
    elastic = 0.5 * STIFFNESS * np.sum((lengths - rest) ** 2)
    return kinetic + robot.params[0] * robot.gravity * q[2] + elastic


def _drift(energies: np.ndarray) -> float:
    return float(np.max(np.abs(energies - energies[0])) / abs(energies[0]))


# ------------------------------------------------------------------- free flight
@pytest.fixture
def free_flight(sample):
    robot = _free_robot(sample)
    zeros = np.zeros(6)
    q, qd = _integrate(lambda q, qd: robot.forward_dynamics(q, qd, zeros), Q0, QD0, DURATION)
    return robot, q, qd


def test_free_flight_conserves_energy(free_flight, ref):
    robot, q, qd = free_flight
    energy = np.array([ref.kinetic_energy(a, b, robot.params) for a, b in zip(q, qd, strict=True)])
    assert np.ptp(q[:, 3:], axis=0).min() > 0.3, "the platform must actually tumble"
    assert _drift(energy) < 1e-8


def test_free_flight_conserves_linear_momentum(free_flight):
    robot, _, qd = free_flight
    momentum = robot.params[0] * qd[:, :3]
    np.testing.assert_allclose(momentum, np.broadcast_to(momentum[0], momentum.shape),
                               rtol=0, atol=1e-9 * np.linalg.norm(momentum[0]))


def test_free_flight_conserves_angular_momentum(free_flight, ref):
    """About C in the world frame: h = R Ī ω, ω the body angular velocity."""
    robot, q, qd = free_flight
    inertia = ref.inertia(robot.params)
    h = np.array([ref.rotation(a) @ inertia @ ref.omega_body(a, b)
                  for a, b in zip(q, qd, strict=True)])
    body = np.array([inertia @ ref.omega_body(a, b) for a, b in zip(q, qd, strict=True)])
    assert np.ptp(body, axis=0).max() > 0.1 * np.linalg.norm(h[0]), "Īω must change"
    np.testing.assert_allclose(h, np.broadcast_to(h[0], h.shape), rtol=0,
                               atol=1e-8 * np.linalg.norm(h[0]))


# ---------------------------------------------------------- elastic cables, gravity
def test_elastic_cables_and_gravity_conserve_energy(ref):
    robot = _elastic_robot()
    rest = _rest_lengths(robot, ref)

    def rhs(q, qd):
        return robot.forward_dynamics(q, qd, _elastic_tensions(robot, ref, q, rest))

    q, qd = _integrate(rhs, Q0, QD0, DURATION)
    energy = np.array([_elastic_energy(robot, ref, a, b, rest) for a, b in zip(q, qd, strict=True)])
    assert _drift(energy) < 1e-8


def _newton_euler_rhs(robot, ref, rest, world_moments: bool):
    """q̈ of M_NE q̈ + c_NE + g = K_NE u, with body moments a × Rᵀ e or the paper's (R a) × e."""
    a, b = robot.platform_anchors, robot.base_anchors
    m, g = robot.params[0], robot.gravity

    def rhs(q, qd):
        r = ref.rotation(q)
        vectors = ref.cable_vectors(q, a, b)
        lengths = np.linalg.norm(vectors, axis=1)
        e = vectors / lengths[:, None]
        u = STIFFNESS * (lengths - rest)
        moments = np.cross(a @ r.T, e) if world_moments else np.cross(a, e @ r)
        wrench = np.concatenate([e.T @ u, moments.T @ u])
        gravity = np.array([0.0, 0.0, m * g, 0.0, 0.0, 0.0])
        c = newton_euler.coriolis_vector(q, qd, robot.params)
        return np.linalg.solve(newton_euler.mass_matrix(q, robot.params), wrench - c - gravity)

    return rhs


def test_newton_euler_form_with_body_moments_conserves_energy(ref):
    robot = _elastic_robot()
    rest = _rest_lengths(robot, ref)
    q, qd = _integrate(_newton_euler_rhs(robot, ref, rest, world_moments=False), Q0, QD0, DURATION)
    energy = np.array([_elastic_energy(robot, ref, a, b, rest) for a, b in zip(q, qd, strict=True)])
    assert _drift(energy) < 1e-8


def test_paper_world_frame_moments_do_not_conserve_energy(ref):
    """ERRATA row 1: the paper's (R a_i) × e_i in the body-frame Euler equation."""
    robot = _elastic_robot()
    rest = _rest_lengths(robot, ref)
    q, qd = _integrate(_newton_euler_rhs(robot, ref, rest, world_moments=True), Q0, QD0, DURATION)
    energy = np.array([_elastic_energy(robot, ref, a, b, rest) for a, b in zip(q, qd, strict=True)])
    assert _drift(energy) > 0.03


def test_newton_euler_structure_matrix_has_body_moments(sample, ref):
    a, b = sample.geometry(8)
    for _ in range(5):
        q = sample.pose()
        vectors = ref.cable_vectors(q, a, b)
        e = vectors / np.linalg.norm(vectors, axis=1)[:, None]
        expected = np.vstack([e.T, np.cross(a, e @ ref.rotation(q)).T])
        np.testing.assert_allclose(newton_euler.structure_matrix(q, a, b), expected,
                                   rtol=1e-12, atol=1e-12)


# ----------------------------------------------------------- matrix properties
def test_mass_matrix_symmetric_positive_definite(sample, ref):
    a, b = sample.geometry(6)
    robot = CableRobot(a, b, sample.params())
    q = sample.pose(200)
    mass = robot.mass_matrix(q)
    np.testing.assert_allclose(mass, np.swapaxes(mass, 1, 2), rtol=0, atol=1e-14)
    assert np.linalg.eigvalsh(mass).min() > 0
    for k in range(0, 200, 20):
        p = ref.euler_rate(q[k])
        expected = np.zeros((6, 6))
        expected[:3, :3] = robot.params[0] * np.eye(3)
        expected[3:, 3:] = p.T @ ref.inertia(robot.params) @ p
        np.testing.assert_allclose(mass[k], expected, rtol=1e-13, atol=1e-13)


def test_mass_matrix_loses_rank_at_euler_singularity(sample):
    robot = _free_robot(sample)
    q = Q0.copy()
    q[4] = np.pi / 2
    eigenvalues = np.linalg.eigvalsh(robot.mass_matrix(q))
    assert eigenvalues.min() < 1e-12 * eigenvalues.max()


def test_mdot_minus_2c_skew_numerically(sample):
    a, b = sample.geometry(6)
    robot = CableRobot(a, b, sample.params())
    h = 1e-6
    for _ in range(20):
        q, qd = sample.pose(), sample.velocity()
        m_dot = (robot.mass_matrix(q + h * qd) - robot.mass_matrix(q - h * qd)) / (2 * h)
        c = robot.coriolis_matrix(q, qd)
        s = m_dot - 2 * c
        scale = np.abs(c).max() + np.abs(m_dot).max()
        assert np.abs(s + s.T).max() < 1e-7 * scale
        np.testing.assert_allclose(c @ qd, robot.coriolis_vector(q, qd), rtol=1e-12,
                                   atol=1e-12 * np.abs(c @ qd).max())
        # and C is not simply symmetric/zero: the check has something to find
        assert np.abs(s).max() > 1e-3 * scale
