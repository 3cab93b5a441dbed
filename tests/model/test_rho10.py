"""The 10-parameter model about a platform reference point O, at run time.

Physics is checked by physics: the same platform described about its centre of mass C
(7 parameters, anchors relative to C) and about O (10 parameters, anchors relative to O)
moves the same way; energy and momenta computed here from the centre of mass's motion
(conftest's NumPy reference, not the generated energy) are conserved; with c = 0 the
10-parameter kernels are the 7-parameter ones. The symbolic identities of the model are in
test_symbolic.py, its generated code against SymPy in test_generated.py, Kane's method
in test_independent.py.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from test_physics import _integrate

from cablesim import CableRobot, load_robot
from cablesim.analysis import workspace
from cablesim.control.laws import make_controller
from cablesim.io import robot_file
from cablesim.model import parameters
from cablesim.model.parameters import RHO7, RHO10, about_center_of_mass, about_reference_point
from cablesim.sim.simulator import simulate

PARAMS7 = np.array([12.0, 1.1, 0.8, 1.3, 0.15, -0.2, 0.1])  # about C, eigenvalues ~0.4, 1.0, 1.8
CENTER = np.array([0.08, -0.05, -0.12])  # C from O, body frame (m)
Q0 = np.array([0.05, -0.1, 1.0, 0.2, -0.15, 0.3])
QD0 = np.array([0.3, -0.2, 0.25, 2.5, -1.0, 3.0])


def _pair(anchors_about_o: np.ndarray, base: np.ndarray, gravity: float = 9.81):
    """(the platform about O with 10 parameters, the same platform about C with 7)."""
    about_o = CableRobot(anchors_about_o, base, about_reference_point(PARAMS7, CENTER), gravity=gravity)
    about_c = CableRobot(anchors_about_o - CENTER, base, PARAMS7, gravity=gravity)
    return about_o, about_c


def _centre_state(robot: CableRobot, ref, q: np.ndarray, qd: np.ndarray):
    """(q, q̇) of the centre of mass C = O + R c from those of O."""
    r, w = ref.rotation(q), ref.omega_body(q, qd)
    return (np.concatenate([q[:3] + r @ CENTER, q[3:]]),
            np.concatenate([qd[:3] + r @ np.cross(w, CENTER), qd[3:]]))


# --------------------------------------------------------------- the parameter layout
def test_parallel_axis_round_trip_and_layout():
    rho10 = about_reference_point(PARAMS7, CENTER)
    assert RHO10.mass(rho10) == PARAMS7[0]
    np.testing.assert_allclose(RHO10.center_of_mass(rho10), CENTER, rtol=1e-15)
    # I_O = I_C + m(|c|² I − c cᵀ): the xx entry by hand
    m, (cx, cy, cz) = PARAMS7[0], CENTER
    assert RHO10.inertia(rho10)[0, 0] == pytest.approx(PARAMS7[1] + m * (cy**2 + cz**2), rel=1e-15)
    assert RHO10.inertia(rho10)[0, 1] == pytest.approx(PARAMS7[4] - m * cx * cy, rel=1e-15)
    back, center = about_center_of_mass(rho10)
    np.testing.assert_allclose(back, PARAMS7, rtol=1e-14)
    np.testing.assert_allclose(center, CENTER, rtol=1e-14)
    with pytest.raises(ValueError, match="rho7 model has no first moment"):
        RHO7.compose(1.0, [0.1, 0.0, 0.0], np.eye(3))


def test_pseudo_inertia_of_point_masses(rng):
    """J = Σ m_k [x_k; 1][x_k; 1]ᵀ for point masses at x_k (from O): the pseudo-inertia of the
    ρ₁₀ built from their first and second moments (inertia as ∫ |x|² I − x xᵀ dm)."""
    masses, points = rng.uniform(0.5, 2.0, 8), rng.normal(scale=0.3, size=(8, 3))
    inertia = sum(mk * (x @ x * np.eye(3) - np.outer(x, x)) for mk, x in zip(masses, points, strict=True))
    rho = RHO10.compose(masses.sum(), masses @ points, inertia)
    homogeneous = np.column_stack([points, np.ones(8)])
    expected = (masses[:, None] * homogeneous).T @ homogeneous
    np.testing.assert_allclose(RHO10.pseudo_inertia(rho), expected, rtol=1e-13, atol=1e-14)
    np.testing.assert_allclose(RHO10.from_pseudo_inertia(expected), rho, rtol=1e-13, atol=1e-14)
    assert parameters.is_physical(rho)
    # Principal moments that break the triangle inequality are no mass distribution.
    assert not parameters.is_physical(np.array([1.0, 0.1, 0.1, 1.0, 0.0, 0.0, 0.0]))
    # The default robot's flat platform (Izz = Ixx + Iyy) is on the boundary.
    flat = load_robot().params
    assert np.linalg.eigvalsh(RHO7.pseudo_inertia(flat))[0] == pytest.approx(0.0, abs=1e-12)


def test_parameter_vectors_are_checked_by_model(sample):
    a, b = sample.geometry(6)
    with pytest.raises(ValueError, match=r"shape \(7,\): \[m, Ixx.*or \(10,\): \[m, mcx"):
        CableRobot(a, b, np.ones(8))
    not_physical = about_reference_point(PARAMS7, CENTER)
    not_physical[4] -= 1.2  # Ixx about C would be 1.1 − 1.2 < 0
    with pytest.raises(ValueError, match=r"params\[4:10\].*parallel-axis.*positive definite"):
        CableRobot(a, b, not_physical)
    robot = CableRobot(a, b, about_reference_point(PARAMS7, CENTER))
    with pytest.raises(ValueError, match=r"params must have shape \(10,\) or \(N, 10\) \(\[m, mcx"):
        robot.mass_matrix(sample.pose(3), PARAMS7)


# ------------------------------------------------------------ c = 0 is today's model
def test_zero_offset_is_the_seven_parameter_model(sample):
    a, b = sample.geometry(6)
    seven = CableRobot(a, b, PARAMS7)
    ten = CableRobot(a, b, about_reference_point(PARAMS7, np.zeros(3)))
    assert ten.model is RHO10 and seven.model is RHO7
    q, qd, qdd = sample.pose(20), sample.velocity(20), sample.velocity(20, 3.0)
    for name in ("mass_matrix", "gravity_vector"):
        np.testing.assert_allclose(getattr(ten, name)(q), getattr(seven, name)(q), rtol=1e-15, atol=1e-15)
    for name in ("coriolis_vector", "coriolis_matrix", "mechanical_energy"):
        np.testing.assert_allclose(getattr(ten, name)(q, qd), getattr(seven, name)(q, qd),
                                   rtol=1e-14, atol=1e-14)
    y10, y7 = ten.regressor(q, qd, qdd), seven.regressor(q, qd, qdd)
    columns = [RHO10.names.index(n) for n in RHO7.names]
    np.testing.assert_allclose(y10[..., columns], y7, rtol=1e-14, atol=1e-13)
    np.testing.assert_allclose(y10 @ ten.params, y7 @ seven.params, rtol=1e-13, atol=1e-12)


# ------------------------------------------------- one platform, two descriptions
def test_offset_platform_moves_as_its_centre_of_mass_description(sample, ref):
    """Forward dynamics about O, mapped to C (p̈_C = p̈ + R(α × c + ω × (ω × c))), equals the
    7-parameter forward dynamics of the same platform about C; and the regressor Y₁₀ ρ₁₀ is
    the generalised wrench K u the cables apply."""
    a, b = sample.geometry(6)
    about_o, about_c = _pair(a, b)
    for _ in range(10):
        q, qd = sample.pose(), sample.velocity()
        u = sample.rng.uniform(5.0, 80.0, 6)
        qdd = about_o.forward_dynamics(q, qd, u)
        q_c, qd_c = _centre_state(about_o, ref, q, qd)
        qdd_c = about_c.forward_dynamics(q_c, qd_c, u)
        r, w = ref.rotation(q), ref.omega_body(q, qd)
        p_dot = ref.euler_rate(q + 1e-7 * qd) - ref.euler_rate(q - 1e-7 * qd)  # Ṗ by central difference
        alpha = ref.euler_rate(q) @ qdd[3:] + (p_dot / 2e-7) @ qd[3:]
        np.testing.assert_allclose(qdd_c[3:], qdd[3:], rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(qdd_c[:3], qdd[:3] + r @ (np.cross(alpha, CENTER)
                                                            + np.cross(w, np.cross(w, CENTER))),
                                   rtol=1e-7, atol=1e-7)
        wrench = about_o.structure_matrix(q) @ u
        np.testing.assert_allclose(about_o.regressor(q, qd, qdd) @ about_o.params, wrench,
                                   rtol=1e-11, atol=1e-10)


def test_offset_platform_needs_the_same_tensions(sample, ref):
    """Inverse dynamics of a motion about O and of the same motion about C: same tensions."""
    default = load_robot()
    about_o, about_c = _pair(default.platform_anchors + CENTER, default.base_anchors)
    q = np.array([0.1, -0.05, 1.1, 0.05, -0.03, 0.2])
    qd = np.array([0.1, 0.2, -0.1, 0.3, -0.2, 0.25])
    qdd = np.array([0.5, -0.3, 0.2, 1.0, -0.5, 0.7])
    u = about_o.inverse_dynamics(q, qd, qdd)
    np.testing.assert_allclose(about_c.forward_dynamics(*_centre_state(about_o, ref, q, qd), u)[3:],
                               qdd[3:], rtol=1e-10, atol=1e-10)


# ------------------------------------------------------------------------- energy
def _energy(robot: CableRobot, ref, q, qd) -> float:
    """½ m |v_C|² + ½ ωᵀ I_C ω + m g z_C, from the centre of mass's motion."""
    q_c, qd_c = _centre_state(robot, ref, q, qd)
    return ref.kinetic_energy(q_c, qd_c, PARAMS7) + PARAMS7[0] * robot.gravity * q_c[2]


def test_free_flight_conserves_energy_and_momenta(sample, ref):
    a, b = sample.geometry(6)
    robot, _ = _pair(a, b, gravity=0.0)
    q, qd = _integrate(lambda q, qd: robot.forward_dynamics(q, qd, np.zeros(6)), Q0, QD0, 0.6)
    assert np.ptp(q[:, 3:], axis=0).min() > 0.3, "the platform must actually tumble"
    energy = np.array([_energy(robot, ref, x, v) for x, v in zip(q, qd, strict=True)])
    assert np.max(np.abs(energy - energy[0])) < 1e-8 * energy[0]
    np.testing.assert_allclose(energy, robot.mechanical_energy(q, qd).sum(axis=1), rtol=1e-12)
    states = [_centre_state(robot, ref, x, v) for x, v in zip(q, qd, strict=True)]
    velocity = np.array([v[:3] for _, v in states])
    # the centre of mass, not O, moves in a straight line at constant speed
    np.testing.assert_allclose(velocity, np.broadcast_to(velocity[0], velocity.shape), rtol=0, atol=1e-9)
    assert np.ptp(qd[:, :3], axis=0).max() > 0.05, "O itself must not"
    spin = np.array([ref.rotation(x) @ ref.inertia(PARAMS7) @ ref.omega_body(x, v) for x, v in states])
    np.testing.assert_allclose(spin, np.broadcast_to(spin[0], spin.shape), rtol=0,
                               atol=1e-8 * np.linalg.norm(spin[0]))


def test_elastic_cables_and_gravity_conserve_energy(ref):
    """Cables as springs at the anchors (relative to O) and gravity at C: the structure
    matrix of the anchors and the 10-parameter dynamics are consistent."""
    default = load_robot()
    robot, _ = _pair(default.platform_anchors, default.base_anchors)
    rest = 0.85 * robot.cable_lengths(Q0)

    def rhs(q, qd):
        return robot.forward_dynamics(q, qd, 400.0 * (robot.cable_lengths(q) - rest))

    q, qd = _integrate(rhs, Q0, QD0, 0.6)
    elastic = 200.0 * np.sum((robot.cable_lengths(q) - rest) ** 2, axis=1)
    energy = np.array([_energy(robot, ref, x, v) for x, v in zip(q, qd, strict=True)]) + elastic
    assert np.max(np.abs(energy - energy[0])) < 1e-8 * abs(energy[0])


def test_mass_matrix_positive_definite_and_skew_identity(sample):
    a, b = sample.geometry(6)
    robot, _ = _pair(a, b)
    h = 1e-6
    for _ in range(10):
        q, qd = sample.pose(), sample.velocity()
        mass = robot.mass_matrix(q)
        np.testing.assert_allclose(mass, mass.T, rtol=0, atol=1e-14)
        assert np.linalg.eigvalsh(mass)[0] > 0
        m_dot = (robot.mass_matrix(q + h * qd) - robot.mass_matrix(q - h * qd)) / (2 * h)
        s = m_dot - 2 * robot.coriolis_matrix(q, qd)
        np.testing.assert_allclose(s + s.T, 0.0, atol=1e-7)
        np.testing.assert_allclose(robot.coriolis_matrix(q, qd) @ qd, robot.coriolis_vector(q, qd),
                                   rtol=1e-12, atol=1e-12)


# -------------------------------------------------------------------- robot files
def _offset_file(tmp_path, center="[0.02, -0.01, 0.05]", estimate_center=None):
    text = robot_file.builtin_text("default").replace(
        "mass = 15.0 ", f"center_of_mass = {center}\nmass = 15.0 ", 1)
    text = "\n".join(line for line in text.splitlines() if not line.startswith("gamma_inv"))
    if estimate_center is not None:
        text = text.replace("mass = 1.0\n", f"mass = 1.0\ncenter_of_mass = {estimate_center}\n")
    path = tmp_path / "offset.toml"
    path.write_text(text)
    return path


def test_robot_file_center_of_mass_makes_a_ten_parameter_robot(tmp_path):
    cfg = robot_file.load(_offset_file(tmp_path))
    center = np.array([0.02, -0.01, 0.05])
    assert cfg.robot.model is RHO10
    np.testing.assert_allclose(cfg.robot.center_of_mass, center, rtol=1e-15)
    np.testing.assert_allclose(cfg.robot.params, about_reference_point(load_robot().params, center),
                               rtol=1e-15)
    # [estimate] gives no centre of mass: the estimate puts it at O
    assert cfg.estimate.shape == (10,) and np.all(RHO10.first_moment(cfg.estimate) == 0)
    assert cfg.gains.gamma_inv.shape == (10,)
    cfg = robot_file.load(_offset_file(tmp_path, estimate_center="[0.0, 0.0, 0.04]"))
    np.testing.assert_allclose(RHO10.center_of_mass(cfg.estimate), [0.0, 0.0, 0.04], rtol=1e-15)
    # a zero centre of mass is the 7-parameter robot it always was
    assert robot_file.load(_offset_file(tmp_path, center="[0.0, 0.0, 0.0]")).robot.model is RHO7


def test_robot_file_centre_of_mass_problems_are_named(tmp_path):
    # the default robot's seven rates, kept when a centre of mass is added
    kept = robot_file.builtin_text("default").replace("mass = 15.0 ",
                                                  "center_of_mass = [0.0, 0.0, 0.05]\nmass = 15.0 ")
    with pytest.raises(robot_file.RobotFileError,
                       match=r"control.gamma_inv: expected 10 adaptation rates, one "
                       r"per platform parameter \[m, mcx, mcy, mcz, .*center_of_mass; got 7"):
        robot_file.loads(kept)
    with pytest.raises(robot_file.RobotFileError, match=r"platform.center_of_mass: expected a list of 3"):
        robot_file.load(_offset_file(tmp_path, center="[0.1, 0.2]"))
    with pytest.raises(robot_file.RobotFileError, match=r"estimate.center_of_mass: .*the platform has none"):
        robot_file.load(_offset_file(tmp_path, center="[0.0, 0.0, 0.0]", estimate_center="[0.1, 0.0, 0.0]"))


@pytest.mark.compiler
def test_ten_parameter_robot_runs_inverse_dynamics(tmp_path):
    cfg = robot_file.load(_offset_file(tmp_path))
    law = make_controller("inverse-dynamics", cfg.robot, cfg.robot.params, cfg.gains)
    result = simulate(cfg.robot, law, cfg.trajectory, duration=0.2, dt=1e-3)
    assert result.engine == "c" and result.estimate.shape == (201, 10)
    assert result.position_error.max() < 1e-9  # exact parameters: the law cancels the dynamics


@pytest.mark.compiler
@pytest.mark.parametrize("name", ["adaptive", "slotine-li"])
def test_adapting_ten_parameters_learns_a_centre_of_mass_seven_cannot_represent(name):
    """The default robot with its centre of mass 5 cm off the reference point, from Table 2
    with the default gains: adapting 7 parameters (a model with the centre of mass at the
    point) leaves the weight's moment about it to the inertia estimates, which cannot
    cancel it (Slotine-Li keeps tilting, the paper's law runs away); adapting all 10 the
    laws track and find the centre of mass in the plane the path tilts (its z component
    moves the weight's moment only when the platform tilts, which the paper's path barely
    does)."""
    cfg = robot_file.load()
    base, center = cfg.robot, np.array([0.02, -0.01, 0.05])

    def robot(params):
        return CableRobot(base.platform_anchors, base.base_anchors, params, tension_min=base.tension_min,
                          tension_max=base.tension_max, tension_method=base.tension_method)

    plant = robot(about_reference_point(base.params, center))
    rates = cfg.gains.gamma_inv
    gains10 = dataclasses.replace(cfg.gains, gamma_inv=np.r_[rates[0], [1.0] * 3, rates[1:]])
    law7 = make_controller(name, robot(base.params), cfg.estimate, cfg.gains)
    law10 = make_controller(name, plant, about_reference_point(cfg.estimate, np.zeros(3)),
                            gains10)
    seven, ten = simulate(plant, law7, cfg.trajectory), simulate(plant, law10, cfg.trajectory)
    assert ten.feasible.all() and ten.position_error[-1] < 1e-3
    assert ten.orientation_error[-1] < np.radians(0.05)
    assert abs(ten.estimate[-1, 0] - base.params[0]) < 0.05 * base.params[0]
    np.testing.assert_allclose(RHO10.center_of_mass(ten.estimate[-1])[:2], center[:2], atol=2e-3)
    assert seven.orientation_error[-1] > 10 * ten.orientation_error[-1]
    assert np.degrees(seven.orientation_error[-1]) > 0.3


# ---------------------------------------------------------- Newton-Euler form, workspace
def test_newton_euler_wrench_is_the_generalised_one_in_body_moments(sample, ref):
    a, b = sample.geometry(6)
    robot, _ = _pair(a, b)
    q, qd, qdd = sample.pose(8), sample.velocity(8), sample.velocity(8, 3.0)
    generalised = (np.einsum("kij,kj->ki", robot.mass_matrix(q), qdd) + robot.coriolis_vector(q, qd)
                   + robot.gravity_vector(q))
    wrench = robot.newton_euler_wrench(q, qd, qdd)
    for k in range(8):
        np.testing.assert_allclose(np.concatenate([wrench[k, :3], ref.euler_rate(q[k]).T @ wrench[k, 3:]]),
                                   generalised[k], rtol=1e-12, atol=1e-11)
        # the weight: m g up, and its moment about O, c × (m g Rᵀ e_z), in the body frame
        weight = PARAMS7[0] * robot.gravity * ref.rotation(q[k]).T @ [0.0, 0.0, 1.0]
        np.testing.assert_allclose(robot.newton_euler_wrench(q[k])[3:], np.cross(CENTER, weight),
                                   rtol=1e-13, atol=1e-13)


def test_offset_platform_has_the_workspace_of_its_centre_of_mass_description(ref):
    """A pose is wrench-feasible for the platform about O iff it is for the same platform
    about C (margins differ: moments about another point; their sign may not), at rest and
    along a motion."""
    default = load_robot()
    about_o, about_c = _pair(default.platform_anchors, default.base_anchors)
    rng = np.random.default_rng(11)
    poses = np.column_stack([rng.uniform(-1.0, 1.0, (400, 2)), rng.uniform(0.3, 2.5, 400),
                             rng.uniform(-0.3, 0.3, (400, 3))])
    centres = np.array([_centre_state(about_o, ref, x, np.zeros(6))[0] for x in poses])
    at_o = workspace.capacity_margin_batch(about_o, poses)
    at_c = workspace.capacity_margin_batch(about_c, centres)
    assert 50 < np.sum(at_o >= 0) < 350
    np.testing.assert_array_equal(at_o >= 0, at_c >= 0)


@pytest.mark.compiler
def test_command_line_simulates_an_offset_platform(tmp_path):
    """The path check before the run (the dynamic workspace) and the run itself."""
    from cablesim.cli import main

    out = tmp_path / "run"
    assert main(["simulate", "--robot", str(_offset_file(tmp_path)), "--controller", "inverse-dynamics",
                 "--estimate", "table1", "--duration", "0.5", "--out", str(out)]) == 0
    assert (out / "estimates.png").is_file()
