"""Controllers: the Lyapunov matrix, projection, and use in a hand-written loop."""

import dataclasses

import numpy as np
import pytest

from cablesim.control.laws import (
    AdaptiveController,
    InverseDynamicsController,
    SlotineLiController,
    make_controller,
    project_estimate,
)
from cablesim.control.stability import error_dynamics_matrix, lyapunov_matrix
from cablesim.io import robot_file
from cablesim.model.parameters import RHO10, about_reference_point, inertia_matrix, is_physical
from cablesim.model.robot import CableRobot
from cablesim.model.trajectories import PaperTrajectory
from cablesim.sim.simulator import simulate
from tests import oracle


@pytest.fixture(scope="module")
def cfg():
    return robot_file.load()


def test_lyapunov_solution_satisfies_its_equation(cfg):
    g = cfg.gains
    p = lyapunov_matrix(g.kp, g.kd, g.lyapunov_q)
    a = error_dynamics_matrix(g.kp, g.kd)
    residual = a.T @ p + p @ a + np.diag(g.lyapunov_q)
    assert np.abs(residual).max() < 1e-9 * np.abs(p).max()
    assert np.linalg.eigvalsh(p).min() > 0


def test_lyapunov_closed_form_is_scipys_solution():
    """The per-degree-of-freedom closed form against SciPy's Bartels-Stewart solver of the
    whole 12 x 12 equation, on gains over six decades."""
    from scipy.linalg import solve_continuous_lyapunov

    rng = np.random.default_rng(11)
    for _ in range(50):
        kp, kd = 10.0 ** rng.uniform(-1, 5, 6), 10.0 ** rng.uniform(-1, 3, 6)
        q = 10.0 ** rng.uniform(-2, 4, 12)
        p = lyapunov_matrix(kp, kd, q)
        reference = solve_continuous_lyapunov(error_dynamics_matrix(kp, kd).T, -np.diag(q))
        np.testing.assert_allclose(p, reference, rtol=1e-9, atol=1e-12 * np.abs(reference).max())


@pytest.mark.parametrize("kp, kd", [(-100.0, 20.0), (100.0, 0.0), (100.0, -5.0)])
def test_gains_without_a_lyapunov_solution_are_refused(cfg, kp, kd):
    with pytest.raises(ValueError, match="stable"):
        lyapunov_matrix(np.full(6, kp), np.full(6, kd), cfg.gains.lyapunov_q)


@pytest.mark.compiler
def test_projection_keeps_the_estimated_mass_matrix_invertible_from_the_edge(cfg):
    g = cfg.gains
    # At the edge of the admissible set, then pushed out of it by an update.
    edge = np.array([g.min_mass, g.min_inertia_eigenvalue, 1.0, 1.0, 0.0, 0.0, 0.0])
    controller = AdaptiveController(cfg.robot, edge, g)
    controller.estimate = edge.copy()
    outward = np.array([-5.0, -3.0, 0.0, 0.0, 2.0, 0.0, 0.0])
    projected = controller.project(edge + outward)
    assert projected[0] >= g.min_mass
    assert np.linalg.eigvalsh(inertia_matrix(projected)).min() >= g.min_inertia_eigenvalue * (1 - 1e-9)
    mass = cfg.robot.mass_matrix(np.array([0.1, 0.0, 1.0, 0.05, -0.05, 0.1]), projected)
    assert np.isfinite(np.linalg.cond(mass)) and np.linalg.cond(mass) < 1e8
    # Projection leaves admissible estimates alone.
    inside = cfg.robot.params
    assert np.array_equal(project_estimate(inside, g.min_mass, g.min_inertia_eigenvalue), inside)


@pytest.mark.compiler
def test_table2_read_with_the_textbook_sign_is_singular_and_gets_projected(cfg):
    textbook = np.array([1.0, 2.0, 2.0, 2.0, -1.0, -1.0, -1.0])  # −Ixy convention: eigenvalues 0, 3, 3
    assert np.linalg.eigvalsh(inertia_matrix(textbook)).min() < 1e-12
    controller = AdaptiveController(cfg.robot, textbook, cfg.gains)
    assert np.linalg.eigvalsh(inertia_matrix(controller.estimate)).min() >= 1e-3 * (1 - 1e-9)


@pytest.mark.compiler
def test_controllers_in_a_hand_written_loop_give_the_simulators_tensions(cfg):
    for name in ("inverse-dynamics", "adaptive", "slotine-li"):
        law = make_controller(name, cfg.robot, cfg.estimate, cfg.gains)
        result = simulate(cfg.robot, law, cfg.trajectory, duration=0.3)
        for k in (0, 57, 300):
            desired = cfg.trajectory.evaluate(result.times[k])
            command = law.command(result.q[k], result.qd[k], desired, estimate=result.estimate[k])
            np.testing.assert_allclose(command.tensions, result.tensions[k], rtol=1e-9, atol=1e-9)


@pytest.mark.compiler
@pytest.mark.parametrize("name", ["adaptive", "slotine-li"])
def test_update_in_a_users_loop_is_the_simulators_sampled_law(cfg, name):
    """A user's loop at 1 kHz (command, the plant's q̈, update, then an RK4 step of the
    plant written here) follows the simulator's controller with rate_hz = 1000: ρ̂ has one
    sampled evolution, ρ̂ ← Π(ρ̂ + dt ρ̂̇)."""
    robot, dt = cfg.robot, 1e-3
    simulated = simulate(robot, make_controller(name, robot, cfg.estimate, cfg.gains, rate_hz=1 / dt),
                         cfg.trajectory, duration=0.3)
    law = make_controller(name, robot, cfg.estimate, cfg.gains)
    q, qd, _ = cfg.trajectory.evaluate(0.0)
    for k in range(300):
        t = k * dt
        np.testing.assert_allclose(law.estimate, simulated.estimate[k], rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(q, simulated.q[k], atol=1e-12)
        desired = cfg.trajectory.evaluate(t)
        applied = np.clip(law.command(q, qd, desired).tensions, robot.tension_min, robot.tension_max)
        law.update(q, qd, robot.forward_dynamics(q, qd, applied), desired, dt)
        k1 = qd, robot.forward_dynamics(q, qd, applied)
        k2 = qd + dt / 2 * k1[1], robot.forward_dynamics(q + dt / 2 * k1[0], qd + dt / 2 * k1[1], applied)
        k3 = qd + dt / 2 * k2[1], robot.forward_dynamics(q + dt / 2 * k2[0], qd + dt / 2 * k2[1], applied)
        k4 = qd + dt * k3[1], robot.forward_dynamics(q + dt * k3[0], qd + dt * k3[1], applied)
        q = q + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        qd = qd + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
    assert law.estimate[0] > 2 * cfg.estimate[0]  # it adapted


@pytest.mark.compiler
def test_the_c_projection_matches_numpy(cfg, sample):
    """Estimates with a too light mass or an inertia with small or negative eigenvalues,
    projected by C (the laws' cs_project) and by the NumPy oracle."""
    g = cfg.gains
    numpy_law = oracle.NumpyLaw("adaptive", cfg.robot, g)
    projected_inertia = 0
    for k in range(24):
        estimate = sample.params()
        estimate[0] = [0.05, 3.0][k % 2]
        if k % 3:  # shift the inertia so that one or more eigenvalues fall below the bound
            values = np.linalg.eigvalsh(inertia_matrix(estimate))
            estimate[1:4] -= values[k % 3 - 1] + 0.01 * (k - 12)
        expected = numpy_law.project(estimate)
        np.testing.assert_allclose(project_estimate(estimate, g.min_mass, g.min_inertia_eigenvalue), expected,
                                   rtol=1e-12, atol=1e-12)
        projected_inertia += not np.allclose(expected[1:], estimate[1:])
    assert projected_inertia >= 8  # the eigenvalue clipping was exercised, not only the mass


def scaled_pseudo_inertia(rho, min_mass, bound):
    """J of ρ₁₀ with its mass row and column scaled by L = √(bound/min_mass) (docs/model.md)."""
    scale = np.diag([1.0, 1.0, 1.0, np.sqrt(bound / min_mass)])
    return scale @ RHO10.pseudo_inertia(rho) @ scale


def ten_parameter_estimates(sample, count):
    """Platforms, and estimates off them: too light, negative, mass moved far off, inertia
    shrunk below what the first moment needs."""
    for k in range(count):
        rho = sample.params10()
        kind = k % 4
        if kind == 1:
            rho[0] *= 0.01  # a mass too small for its first moment: J indefinite
        elif kind == 2:
            rho[1:4] *= 20.0  # the centre of mass several metres off
        elif kind == 3:
            rho[4:7] -= 0.8 * rho[4:7].min()  # inertia about O below the parallel-axis term
        yield rho


@pytest.mark.compiler
def test_the_c_projection_of_ten_parameters_matches_numpy(cfg, sample):
    """cs_project on ρ₁₀ against the oracle's eigenvalue clip of the scaled pseudo-inertia."""
    g = cfg.gains
    numpy_law = oracle.NumpyLaw("adaptive", cfg.robot, g)
    moved = 0
    for estimate in ten_parameter_estimates(sample, 40):
        expected = numpy_law.project(estimate)
        projected = project_estimate(estimate, g.min_mass, g.min_inertia_eigenvalue)
        np.testing.assert_allclose(projected, expected, rtol=1e-10, atol=1e-10 * np.abs(expected).max())
        moved += not np.allclose(expected, estimate)
    assert moved >= 25  # most estimates were outside the set


@pytest.mark.compiler
def test_the_ten_parameter_projection_is_the_nearest_consistent_platform(cfg, sample, rng):
    """What the projection promises, checked from its definition: the result is in the set
    (scaled J's eigenvalues ≥ λ, hence m̂ ≥ m_min and a physical platform), a point of the
    set is left alone, and no admissible point sampled nearby is nearer in the scaled J's
    Frobenius norm."""
    g = cfg.gains
    bound, min_mass = g.min_inertia_eigenvalue, g.min_mass
    for estimate in ten_parameter_estimates(sample, 24):
        projected = project_estimate(estimate, min_mass, bound)
        j = scaled_pseudo_inertia(projected, min_mass, bound)
        assert np.linalg.eigvalsh(j)[0] >= bound * (1 - 1e-9)
        assert projected[0] >= min_mass * (1 - 1e-9) and is_physical(projected)
        np.testing.assert_allclose(project_estimate(projected, min_mass, bound), projected, rtol=1e-12,
                                   atol=1e-12 * np.abs(projected).max())
        target = scaled_pseudo_inertia(estimate, min_mass, bound)
        distance = np.linalg.norm(j - target)
        for _ in range(50):  # admissible points around the projection
            candidate = projected + rng.normal(size=10) * 0.05 * np.abs(projected).max()
            c = scaled_pseudo_inertia(candidate, min_mass, bound)
            if np.linalg.eigvalsh(c)[0] >= bound:
                assert np.linalg.norm(c - target) >= distance * (1 - 1e-12)


@pytest.mark.compiler
def test_ten_parameter_laws_reduce_to_the_seven_parameter_ones_at_the_centre_of_mass(cfg, sample, rng):
    """A platform posed at its centre of mass in the 10-parameter model (h = 0): both adaptive
    laws ask for the wrench of the 7-parameter law and adapt m and Ī at its rates, and the
    first moments at rates of their own."""
    base = cfg.robot
    ten = CableRobot(base.platform_anchors, base.base_anchors,
                     about_reference_point(base.params, np.zeros(3)), tension_min=base.tension_min,
                     tension_max=base.tension_max, tension_method=base.tension_method)
    rates = cfg.gains.gamma_inv
    gains10 = dataclasses.replace(cfg.gains, gamma_inv=np.r_[rates[0], 0.3, 0.4, 0.5, rates[1:]])
    seven, shared = [0, 4, 5, 6, 7, 8, 9], [0, 1, 2, 3, 4, 5, 6]
    for name in ("adaptive", "slotine-li"):
        for _ in range(5):
            rho7 = sample.params()  # given to each call: no projection in between
            rho10 = about_reference_point(rho7, np.zeros(3))
            law7 = make_controller(name, base, rho7, cfg.gains)
            law10 = make_controller(name, ten, rho10, gains10)
            desired = cfg.trajectory.evaluate(rng.uniform(0.0, 10.0))
            q = np.r_[rng.uniform(-0.2, 0.2, 3) + [0.0, 0.0, 1.0], rng.uniform(-0.2, 0.2, 3)]
            qd, qdd = rng.normal(size=6), rng.normal(size=6)
            np.testing.assert_allclose(law10.wrench(q, qd, desired, rho10), law7.wrench(q, qd, desired, rho7),
                                       rtol=1e-12, atol=1e-10)
            rate7 = law7.estimate_rate(q, qd, qdd, desired, rho7)
            rate10 = law10.estimate_rate(q, qd, qdd, desired, rho10)
            np.testing.assert_allclose(rate10[seven], rate7[shared], rtol=1e-10,
                                       atol=1e-10 * np.abs(rate7).max())
            assert np.abs(rate10[1:4]).min() > 0


def test_adaptive_rates_must_match_the_parameter_model(cfg):
    base = cfg.robot
    ten = CableRobot(base.platform_anchors, base.base_anchors,
                     about_reference_point(base.params, [0, 0, 0.05]))
    with pytest.raises(ValueError, match=r"gains.gamma_inv has 7 adaptation rates.*10 parameters"):
        make_controller("slotine-li", ten, ten.params, cfg.gains)


@pytest.mark.compiler
def test_adaptive_controller_learns_in_a_users_own_loop(cfg):
    """Explicit-Euler loop written by a user, measuring q̈ from the plant."""
    robot = cfg.robot
    law = AdaptiveController(robot, cfg.estimate, cfg.gains)
    dt = 1e-3
    q, qd, _ = cfg.trajectory.evaluate(0.0)
    for k in range(3000):
        t = k * dt
        desired = cfg.trajectory.evaluate(t)
        command = law.command(q, qd, desired)
        qdd = robot.forward_dynamics(q, qd, np.maximum(command.tensions, 0))
        law.update(q, qd, qdd, desired, dt)
        q, qd = q + dt * qd, qd + dt * qdd
    assert abs(law.estimate[0] - 15.0) < 0.5  # from 1 kg
    q_d, _, _ = cfg.trajectory.evaluate(3000 * dt)
    assert np.linalg.norm(q[:3] - q_d[:3]) < 5e-3


@pytest.mark.compiler
def test_negative_tension_is_reported_not_dropped(cfg):
    # Asking the suspended robot to fall faster than gravity needs cables that push.
    falling = PaperTrajectory(center=(0.0, 0.0, 1.0), radius=0.0)
    law = InverseDynamicsController(cfg.robot, cfg.robot.params, cfg.gains)
    q, qd, _ = falling.evaluate(0.0)
    q = q + np.array([0.0, 0.0, 1.0, 0, 0, 0])  # 1 m above the path: v asks for -100 m/s² - ...
    command = law.command(q, qd, falling.evaluate(0.0))
    assert command.negative_cables.size > 0
    assert not command.feasible
    assert command.tensions.min() < 0


@pytest.mark.compiler
def test_slotine_li_estimate_rate_is_zero_on_the_reference():
    cfg = robot_file.load()
    law = SlotineLiController(cfg.robot, cfg.estimate, cfg.gains)
    q, qd, qdd = desired = cfg.trajectory.evaluate(2.0)
    assert np.allclose(law.estimate_rate(q, qd, qdd, desired, law.estimate), 0.0)


def test_unknown_controller_is_refused(cfg):
    with pytest.raises(ValueError, match="unknown controller 'lqr'.*adaptive"):
        make_controller("lqr", cfg.robot, cfg.estimate, cfg.gains)


@pytest.mark.parametrize("name, field, value", [
    ("inverse-dynamics", "kp", -100.0), ("adaptive", "kd", 0.0), ("slotine-li", "slotine_lambda", -1.0),
    ("slotine-li", "slotine_kd", 0.0),
])
def test_every_controller_refuses_unstable_gains(cfg, name, field, value):
    gains = cfg.gains.__class__(**{**cfg.gains.__dict__, field: np.full(6, value)})
    with pytest.raises(ValueError, match="stable"):
        make_controller(name, cfg.robot, cfg.estimate, gains)


def _trapezoid(values, times):
    return float(np.sum(0.5 * (values[1:] + values[:-1]) * np.diff(times)))


@pytest.mark.compiler
def test_paper_law_decreases_its_lyapunov_function_as_the_proof_says(cfg):
    """V = ξᵀ P_L ξ + ρ̃ᵀ Γ ρ̃ with V̇ = −ξᵀ Q ξ (eq. 30 corrected): along the simulated
    loop V never rises and falls by the integral of ξᵀ Q ξ."""
    law = make_controller("adaptive", cfg.robot, cfg.estimate, cfg.gains)
    result = simulate(cfg.robot, law, cfg.trajectory, duration=1.5)
    xi = np.hstack([result.q - result.q_desired, result.qd - result.qd_desired])
    rho_error = result.estimate - cfg.robot.params
    gamma = 1.0 / cfg.gains.gamma_inv
    v = np.einsum("ki,ij,kj->k", xi, law.lyapunov, xi) + np.einsum("ki,i,ki->k", rho_error, gamma, rho_error)
    assert np.all(np.diff(v) <= 1e-9 * v[0])
    dissipated = _trapezoid(np.einsum("ki,i,ki->k", xi, cfg.gains.lyapunov_q, xi), result.times)
    assert v[0] - v[-1] == pytest.approx(dissipated, rel=1e-3)


@pytest.mark.compiler
def test_slotine_li_decreases_its_lyapunov_function(cfg):
    """V = ½ sᵀ M s + ½ ρ̃ᵀ Γ ρ̃ with V̇ = −sᵀ K_D s; needs Ṁ − 2C skew."""
    law = make_controller("slotine-li", cfg.robot, cfg.estimate, cfg.gains)
    result = simulate(cfg.robot, law, cfg.trajectory, duration=1.5)
    s = (result.qd - result.qd_desired) + cfg.gains.slotine_lambda * (result.q - result.q_desired)
    mass = cfg.robot.mass_matrix(result.q)
    rho_error = result.estimate - cfg.robot.params
    gamma = 1.0 / cfg.gains.gamma_inv
    v = 0.5 * np.einsum("ki,kij,kj->k", s, mass, s) + 0.5 * np.einsum("ki,i,ki->k", rho_error, gamma,
                                                                      rho_error)
    assert np.all(np.diff(v) <= 1e-9 * v[0])
    dissipated = _trapezoid(np.einsum("ki,i,ki->k", s, cfg.gains.slotine_kd, s), result.times)
    assert v[0] - v[-1] == pytest.approx(dissipated, rel=1e-3)


@pytest.mark.compiler
def test_an_update_that_fails_leaves_the_estimate_as_it_was(cfg):
    law = make_controller("adaptive", cfg.robot, cfg.estimate, cfg.gains)
    before = law.estimate.copy()
    q, qd, _ = desired = cfg.trajectory.evaluate(0.5)
    with pytest.raises(ValueError, match="estimate is unchanged"):
        law.update(q + 0.1, qd, np.full(6, 1e200), desired, 1e200)
    np.testing.assert_array_equal(law.estimate, before)
    law.update(q + 0.1, qd, np.zeros(6), desired, 1e-3)
    assert not np.array_equal(law.estimate, before)


@pytest.mark.compiler
def test_a_controller_follows_the_desired_motion_it_is_given(cfg):
    """No trajectory of its own: the tensions are those of the desired motion passed in, as
    a tuple from trajectory.evaluate or as one (3, 6) array."""
    law = make_controller("inverse-dynamics", cfg.robot, cfg.robot.params, cfg.gains)
    assert not hasattr(law, "trajectory")
    q, qd, _ = cfg.trajectory.evaluate(1.0)
    here, later = cfg.trajectory.evaluate(1.0), cfg.trajectory.evaluate(2.0)
    on_path = law.command(q, qd, here)
    np.testing.assert_array_equal(law.command(q, qd, np.array(here)).tensions, on_path.tensions)
    as_lists = [list(part) for part in here]
    np.testing.assert_array_equal(law.command(q, qd, as_lists).tensions, on_path.tensions)
    assert not np.allclose(law.command(q, qd, later).tensions, on_path.tensions)
    # on the path with the true parameters the law asks for the plant's own inverse dynamics
    held = cfg.robot.structure_matrix(q) @ cfg.robot.inverse_dynamics(*here)
    np.testing.assert_allclose(on_path.wrench, held, rtol=1e-12)


@pytest.mark.compiler
@pytest.mark.parametrize("desired, match", [
    (None, r"desired must be \(q_d, qd_d, qdd_d\), three arrays of 6"),
    ("path", r"desired must be \(q_d, qd_d, qdd_d\)"),
    ((np.zeros(6), np.zeros(6)), r"desired must be \(q_d, qd_d, qdd_d\)"),
    (np.zeros(18), r"desired must be \(q_d, qd_d, qdd_d\)"),
    ((np.zeros(6), np.zeros(5), np.zeros(6)),
     r"desired\[1\] \(qd_d\) must have shape \(6,\) \(the desired velocity\)"),
    ((np.zeros(6), np.zeros(6), np.full(6, np.nan)), r"desired\[2\] \(qdd_d\) must be finite"),
])
@pytest.mark.parametrize("method", ["command", "wrench", "estimate_rate", "update"])
def test_a_desired_motion_of_the_wrong_shape_is_refused_by_name(cfg, desired, match, method):
    law = make_controller("adaptive", cfg.robot, cfg.estimate, cfg.gains)
    q, qd, qdd = cfg.trajectory.evaluate(0.0)
    arguments = {"command": (q, qd, desired), "wrench": (q, qd, desired),
                 "estimate_rate": (q, qd, qdd, desired), "update": (q, qd, qdd, desired, 1e-3)}[method]
    with pytest.raises(ValueError, match=match):
        getattr(law, method)(*arguments)
