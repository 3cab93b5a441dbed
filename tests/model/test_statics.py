"""Statics on elastic and sagging cables against independent constructions: the wrench
against the generated structure matrix and gravity vector, the stiffness against finite
differences of the wrench, a platform on vertical cables against its closed-form
frequencies (a mass on springs, a pendulum, a trifilar pendulum), the equilibrium against
a Newton-Euler force and moment balance and its rigid limit."""

import math

import numpy as np
import pytest

import cablesim
from cablesim.model import statics
from cablesim.model.cables import RIGID, make_model
from cablesim.model.parameters import about_reference_point
from cablesim.model.robot import CableRobot

ELASTIC = make_model("elastic", axial_stiffness=1e5)
CATENARY = make_model("catenary", axial_stiffness=1e5, weight_per_metre=2.0)
POSE = np.array([0.1, -0.05, 1.2, 0.05, -0.03, 0.1])


def default(model, offset=False):
    robot = cablesim.load_robot()
    params = about_reference_point(robot.params, np.array([0.02, -0.01, 0.05])) if offset else robot.params
    return robot.replace(cable_models=model, params=params)


@pytest.mark.parametrize("offset", [False, True])
def test_the_wrench_of_elastic_cables_is_the_structure_matrix_times_their_tensions(offset):
    robot = default(ELASTIC, offset)
    lengths = robot.cable_lengths(POSE) * 0.995
    ends = statics.cable_ends(robot, POSE, lengths)
    tensions = np.array([e.tension_platform for e in ends])
    assert np.all(tensions > 0)
    wrench = statics.generalized_wrench(robot, POSE, lengths)
    assert wrench == pytest.approx(robot.structure_matrix(POSE) @ tensions, rel=1e-12, abs=1e-9)
    net = statics.stiffness_matrix(robot, POSE, lengths).wrench
    assert net - wrench == pytest.approx(-robot.gravity_vector(POSE), abs=1e-10)


@pytest.mark.parametrize("model", [ELASTIC, CATENARY], ids=["elastic", "catenary"])
@pytest.mark.parametrize("offset", [False, True])
def test_the_stiffness_is_minus_the_derivative_of_the_wrench(model, offset):
    robot = default(model, offset)
    lengths = robot.cable_lengths(POSE) * 0.997  # not an equilibrium: the matrix holds anywhere
    K = statics.stiffness_matrix(robot, POSE, lengths)
    step = 1e-6
    fd = np.column_stack([-(statics.stiffness_matrix(robot, POSE + step * e, lengths).wrench
                            - statics.stiffness_matrix(robot, POSE - step * e, lengths).wrench) / (2 * step)
                          for e in np.eye(6)])
    assert K.total == pytest.approx(fd, rel=1e-6, abs=1e-7 * np.abs(K.total).max())
    assert np.abs(K.total - K.total.T).max() <= 1e-12 * np.abs(K.total).max()  # a potential's Hessian
    assert K.total == pytest.approx(K.elastic + K.geometric)


def test_weightless_catenaries_are_the_elastic_statics():
    elastic = default(ELASTIC)
    light = default(make_model("catenary", axial_stiffness=1e5, weight_per_metre=1e-9))
    lengths = elastic.cable_lengths(POSE) * 0.997
    K = statics.stiffness_matrix(elastic, POSE, lengths)
    K_light = statics.stiffness_matrix(light, POSE, lengths)
    scale = np.abs(K.total).max()
    assert np.abs(K_light.total - K.total).max() < 1e-6 * scale
    assert np.abs(K_light.wrench - K.wrench).max() < 1e-6 * np.abs(K.wrench).max()


def vertical_robot(ea, radius=0.4, length=2.0, mass=12.0, inertia=(0.7, 0.9, 1.3)):
    """A platform hanging from 6 vertical cables, anchors on a circle of ``radius`` in the
    plane of the centre of mass, 60° apart."""
    angles = np.radians(np.arange(6) * 60.0 + 15.0)
    a = np.column_stack([radius * np.cos(angles), radius * np.sin(angles), np.zeros(6)])
    b = a + [0.0, 0.0, length]
    rho = [mass, *inertia, 0.0, 0.0, 0.0]
    return CableRobot(a, b, rho, tension_method="min-2-norm",
                      cable_models=make_model("elastic", axial_stiffness=ea))


def test_a_platform_on_vertical_cables_vibrates_at_its_closed_form_frequencies():
    ea, r, length, m, (ixx, iyy, izz) = 2e5, 0.4, 2.0, 12.0, (0.7, 0.9, 1.3)
    robot = vertical_robot(ea, r, length, m, (ixx, iyy, izz))
    q = np.zeros(6)
    t = m * robot.gravity / 6
    L0 = length * ea / (ea + t)  # each cable carries a sixth of the weight
    lengths = np.full(6, L0)
    stiffness = statics.stiffness_matrix(robot, q, lengths)
    assert np.abs(stiffness.wrench).max() < 1e-9  # an equilibrium
    modes = statics.vibration_modes(robot, q, stiffness.total)
    k = ea / L0
    g = robot.gravity
    expected = {  # ω² of each mode
        "swing x": g / length, "swing y": g / length,  # a pendulum (parallel cables)
        "twist": m * g * r * r / (length * izz),  # the trifilar pendulum
        "bounce": 6 * k / m,  # a mass on 6 springs: √(k/m)/2π with k = Σ EA/L0
        "tilt x": 3 * k * r * r / ixx, "tilt y": 3 * k * r * r / iyy,  # Σ yᵢ² = 3 r²
    }
    assert np.sort(modes.eigenvalues) == pytest.approx(np.sort(list(expected.values())), rel=1e-12)
    bounce = np.argmin(np.abs(modes.eigenvalues - expected["bounce"]))
    assert modes.frequencies_hz[bounce] == pytest.approx(math.sqrt(6 * k / m) / (2 * math.pi), rel=1e-12)
    shape = modes.shapes[:, bounce]
    assert np.abs(shape[[0, 1, 3, 4, 5]]).max() < 1e-9 * abs(shape[2])  # straight up and down
    # The geometric part is the tensions' alone: the swings and the twist, in closed form.
    assert stiffness.geometric[0, 0] == pytest.approx(m * g / length, rel=1e-12)
    assert stiffness.geometric[5, 5] == pytest.approx(m * g * r * r / length, rel=1e-12)
    assert stiffness.elastic[2, 2] == pytest.approx(6 * k, rel=1e-12)


def test_damping_ratios_are_those_of_the_damped_equations_of_motion():
    # M q̈ + C q̇ + K q = 0 as a first-order system: its eigenvalues s = −ζω ± iω√(1 − ζ²)
    # give each mode's damping ratio without the modal approximation (exact here: equal
    # cables on a symmetric circle make C diagonal in the modes).
    ea, c, r, length, m, inertia = 2e5, 150.0, 0.4, 2.0, 12.0, (0.7, 0.9, 1.3)
    robot = vertical_robot(ea, r, length, m, inertia)
    robot = robot.replace(cable_models=make_model("elastic", axial_stiffness=ea, damping=c))
    q = np.zeros(6)
    lengths = np.full(6, length * ea / (ea + m * robot.gravity / 6))
    K = statics.stiffness_matrix(robot, q, lengths).total
    C = statics.damping_matrix(robot, q, lengths)
    modes = statics.vibration_modes(robot, q, K, C)
    M = robot.mass_matrix(q)
    first_order = np.block([[np.zeros((6, 6)), np.eye(6)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    s = np.linalg.eigvals(first_order)
    s = s[s.imag > 0]  # one of each pair (every mode here is underdamped)
    assert sorted(-s.real / np.abs(s)) == pytest.approx(sorted(modes.damping_ratios), abs=1e-12)
    bounce = np.argmax(np.abs(modes.shapes[2]))
    k = ea / lengths[0]
    assert modes.damping_ratios[bounce] == pytest.approx(6 * c / lengths[0] / (2 * math.sqrt(6 * k * m)),
                                                         rel=1e-12)  # ζ = c' / (2√(k m)) of 6 springs
    assert np.all(statics.vibration_modes(robot, q, K).damping_ratios == 0.0)
    slack = statics.damping_matrix(robot, q, np.full(6, 1.01 * length))
    assert np.all(slack == 0.0)  # a slack cable neither pulls nor damps


def newton_euler_balance(robot, q, ends):
    """Σ forces and Σ moments about the centre of mass, world frame, from the anchors' world
    positions: the platform's balance without the generalised coordinates."""
    R = robot.rotation_matrix(q)
    c = q[:3] + R @ robot.center_of_mass
    forces = np.array([e.force for e in ends])
    anchors = q[:3] + robot.platform_anchors @ R.T
    weight = np.array([0.0, 0.0, -robot.params[0] * robot.gravity])
    return forces.sum(axis=0) + weight, np.cross(anchors - c, forces).sum(axis=0)


@pytest.mark.parametrize("offset", [False, True])
def test_the_equilibrium_balances_every_force_and_moment(offset):
    robot = default(CATENARY, offset)
    analysis = statics.static_analysis(robot, POSE)
    found = analysis.equilibrium
    force, moment = newton_euler_balance(robot, found.q, found.ends)
    weight = robot.params[0] * robot.gravity
    assert np.abs(force).max() < 1e-8 * weight
    assert np.abs(moment).max() < 1e-8 * weight
    # Sagging cables leave along their tangents: the rigid tensions do not quite hold the
    # platform at the pose asked, it settles nearby, each tension near the rigid one.
    assert 1e-7 < np.abs(found.q - POSE).max() < 1e-2
    assert found.tensions_platform == pytest.approx(analysis.rigid_tensions, rel=0.15)
    assert np.all(found.tensions_base > found.tensions_platform)  # the cables' weight


def test_elastic_cables_wound_to_their_tensions_hold_the_pose_exactly():
    robot = default(ELASTIC)
    analysis = statics.static_analysis(robot, POSE)
    assert analysis.equilibrium.q == pytest.approx(POSE, abs=1e-12)
    assert analysis.equilibrium.tensions_platform == pytest.approx(analysis.rigid_tensions, rel=1e-9)


def test_stiff_cables_wound_to_the_rigid_lengths_approach_the_rigid_pose():
    # Winding the rigid lengths exactly, the platform sinks until the cables stretch enough
    # to hold it: by O(1/EA), to the rigid pose as EA → ∞.
    base = cablesim.load_robot()
    lengths = base.cable_lengths(POSE)
    errors = []
    for ea in (1e6, 1e8):
        robot = base.replace(cable_models=make_model("elastic", axial_stiffness=ea))
        found = statics.equilibrium(robot, lengths, POSE - [0.0, 0.0, 1e-3, 0.0, 0.0, 0.0])
        tensions = robot.inverse_dynamics(found.q, np.zeros(6), np.zeros(6))
        assert found.tensions_platform == pytest.approx(tensions, rel=1e-3)
        errors.append(np.abs(found.q - POSE).max())
    assert errors[1] < 2e-6
    assert errors[0] / errors[1] == pytest.approx(100.0, rel=0.02)


def test_the_shapes_run_from_the_platform_anchors_to_the_base_points():
    robot = default(CATENARY)
    lengths = statics.unstretched_lengths(robot, POSE, np.full(6, 80.0))
    shapes = statics.cable_shapes(robot, POSE, lengths, points=7)
    assert shapes.shape == (6, 7, 3)
    R = robot.rotation_matrix(POSE)
    assert shapes[:, 0] == pytest.approx(POSE[:3] + robot.platform_anchors @ R.T, abs=1e-12)
    assert shapes[:, -1] == pytest.approx(robot.base_anchors, abs=1e-12)
    chords = robot.base_anchors - shapes[:, 0]
    middle = shapes[:, 3] - (shapes[:, 0] + 0.5 * chords)
    assert np.all(middle[:, 2] < -1e-3)  # every one sags below its chord
    with pytest.raises(ValueError, match="points must be a whole number ≥ 2"):
        statics.cable_shapes(robot, POSE, lengths, points=1)


def test_statics_refuses_rigid_cables_and_bad_lengths_by_name():
    robot = default(ELASTIC).replace(cable_models=[ELASTIC] * 5 + [RIGID])
    with pytest.raises(ValueError, match=r"cables \[5\] are rigid"):
        statics.stiffness_matrix(robot, POSE, np.ones(6))
    with pytest.raises(ValueError, match=r"lengths\[2\] = -1 m: an unstretched length must be positive"):
        statics.stiffness_matrix(default(ELASTIC), POSE, [1, 1, -1, 1, 1, 1])
    with pytest.raises(ValueError, match="runs over a swivel pulley"):
        default(RIGID).replace(pulley_radii=0.05, pulley_axes=[[0, 0, 1]] * 6, cable_models=ELASTIC)


def test_a_rigid_cable_is_wound_to_its_length_over_its_pulley():
    robot = default(RIGID).replace(pulley_radii=[0.05, 0, 0, 0, 0, 0], pulley_axes=[[0, 0, 1]] * 6)
    robot = robot.replace(cable_models=[RIGID, *[ELASTIC] * 5])
    lengths = statics.unstretched_lengths(robot, POSE, np.full(6, 100.0))
    chords = np.linalg.norm(robot.base_anchors - (POSE[:3] + robot.platform_anchors
                                                  @ robot.rotation_matrix(POSE).T), axis=1)
    assert lengths[0] == robot.cable_lengths(POSE)[0] and lengths[0] > chords[0]  # the arc wrapped
    assert lengths[1:] == pytest.approx(chords[1:] * 1e5 / (1e5 + 100.0), rel=1e-14)


def test_rigid_robots_are_unchanged():
    robot = cablesim.load_robot()
    assert robot.cable_models == (RIGID,) * 6 and not robot.has_cable_models
    assert all(set(row) == {"platform_anchor", "base_anchor"} for row in robot.cable_table())
    assert "cable_models" not in robot.describe()


# ------------------------------------------------------------------ holding lengths
@pytest.mark.parametrize("offset", [False, True])
def test_holding_lengths_hold_the_platform_exactly_at_the_pose_on_sagging_cables(offset):
    robot = default(CATENARY, offset)
    holding = statics.holding_lengths(robot, POSE)
    assert holding.feasible
    force, moment = newton_euler_balance(robot, POSE, holding.ends)  # without q-coordinates
    weight = robot.params[0] * robot.gravity
    assert np.abs(force).max() < 1e-9 * weight and np.abs(moment).max() < 1e-9 * weight
    assert statics.equilibrium(robot, holding.lengths, POSE).q == pytest.approx(POSE, abs=1e-12)
    # the tangent at the platform is steeper than the chord for these upward spans, so the
    # cables pull less upwards each: they carry more than along the chords
    rigid = robot.inverse_dynamics(POSE, np.zeros(6), np.zeros(6))
    assert holding.tensions_platform.sum() > rigid.sum()


def test_on_vertical_catenaries_the_holding_lengths_are_in_closed_form():
    """Vertical cables hang straight: each carries m g/6 at the platform and m g/6 + w L0 at
    the base, and a vertical elastic catenary of span l stretches to l = L0 + (t L0 + w L0²/2)/EA."""
    ea, w, length, mass = 2e5, 40.0, 2.0, 12.0
    robot = vertical_robot(ea, length=length, mass=mass).replace(
        cable_models=make_model("catenary", axial_stiffness=ea, weight_per_metre=w))
    q = np.zeros(6)
    holding = statics.holding_lengths(robot, q)
    t = mass * 9.81 / 6
    L0 = (-(ea + t) + math.sqrt((ea + t) ** 2 + 2 * w * ea * length)) / w  # the quadratic's root
    assert holding.lengths == pytest.approx(np.full(6, L0), rel=1e-12)
    assert holding.tensions_platform == pytest.approx(np.full(6, t), rel=1e-9)
    assert holding.tensions_base == pytest.approx(np.full(6, t + w * L0), rel=1e-9)


def test_weightless_catenaries_hold_with_the_elastic_lengths_of_the_rigid_tensions():
    robot = default(make_model("catenary", axial_stiffness=1e5, weight_per_metre=1e-9))
    holding = statics.holding_lengths(robot, POSE)
    rigid = robot.inverse_dynamics(POSE, np.zeros(6), np.zeros(6))
    chords = robot.cable_lengths(POSE)
    np.testing.assert_allclose(holding.lengths, chords * 1e5 / (1e5 + rigid), rtol=1e-9)
