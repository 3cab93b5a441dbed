"""Swivel pulleys at the base anchors: lengths against an independent construction of the
leave point, the power identity, radius 0 as the point anchor, and every use of them."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.optimize import brentq

from cablesim import CableRobot, calibrate, forward_kinematics, load_robot
from cablesim.analysis.workspace import capacity_margin_batch
from cablesim.generated import dynamics as _dyn
from cablesim.generated import kinematics as _kin
from cablesim.identification.calibration import with_geometry
from cablesim.io import robot_file


def pulley_robot(n: int, sample, radius=(0.02, 0.12), point_cables=(1,)) -> CableRobot:
    """Random anchors above the platform, each base anchor on a swivel pulley whose axis
    leans up to 30° off the vertical (towards its winch); some cables stay point anchors."""
    a, b = sample.geometry(n)
    tilt = sample.rng.uniform(0, np.radians(30), n)
    heading = sample.rng.uniform(0, 2 * np.pi, n)
    axes = np.column_stack([np.sin(tilt) * np.cos(heading), np.sin(tilt) * np.sin(heading), np.cos(tilt)])
    radii = sample.rng.uniform(*radius, n)
    radii[list(point_cables)] = 0.0
    return CableRobot(a, b, sample.params(), tension_max=1000.0, pulley_radii=radii,
                      pulley_axes=3.0 * axes)


def poses(sample, count):
    q = sample.pose(count)
    q[:, 2] = sample.rng.uniform(0.5, 1.5, count)
    q[:, 3:] *= 0.4
    return q


@pytest.fixture(params=[6, 8], ids=["n6", "n8"])
def robot(request, sample) -> CableRobot:
    return pulley_robot(request.param, sample)


def tangent_construction(anchor, base, axis, radius):
    """The cable over the wheel by construction, with no formula of the model: the wheel
    is the circle of radius r in the plane of the swivel axis and the anchor, through the
    base anchor, centred on the anchor's side. The cable runs from the base anchor along
    the rim (leaving b against the axis, away from the winch) and leaves it where the
    segment to the anchor is tangent to the rim and points on along the cable's travel;
    that point is found numerically, as a root of the tangency condition."""
    axis = axis / np.linalg.norm(axis)
    radial = (anchor - base) - ((anchor - base) @ axis) * axis
    towards = radial / np.linalg.norm(radial)
    centre = base + radius * towards

    def rim(phi):
        return centre - radius * (np.cos(phi) * towards + np.sin(phi) * axis)

    def travel(phi):  # d rim / d phi, normalised
        return np.sin(phi) * towards - np.cos(phi) * axis

    def tangency(phi):
        return (anchor - rim(phi)) @ (rim(phi) - centre)

    grid = np.linspace(-0.5 * np.pi, 2 * np.pi, 2001)
    values = np.array([tangency(phi) for phi in grid])
    roots = [brentq(tangency, lo, hi, xtol=1e-15) for lo, hi, f0, f1 in
             zip(grid[:-1], grid[1:], values[:-1], values[1:], strict=True) if f0 * f1 < 0]
    ahead = [phi for phi in roots if travel(phi) @ (anchor - rim(phi)) > 0]
    assert len(ahead) == 1, roots
    phi = ahead[0]
    return radius * phi + np.linalg.norm(anchor - rim(phi)), rim(phi), centre, phi


def test_lengths_and_leave_points_match_a_construction_of_the_tangent_point(robot, sample, ref):
    for q in poses(sample, 20):
        anchors = q[:3] + robot.platform_anchors @ ref.rotation(q).T
        lengths, vectors = robot.cable_lengths(q), robot.cable_vectors(q)
        for i in np.flatnonzero(robot.pulley_radii > 0):
            length, leave, centre, wrap = tangent_construction(
                anchors[i], robot.base_anchors[i], robot.pulley_axes[i], robot.pulley_radii[i])
            assert lengths[i] == pytest.approx(length, abs=1e-12)
            assert robot.pulley_wrap_angles(q)[i] == pytest.approx(wrap, abs=1e-12)
            np.testing.assert_allclose(anchors[i] + vectors[i], leave, rtol=0, atol=1e-12)
            # The segment is tangent to the wheel at the leave point.
            tangent_point = anchors[i] + vectors[i]
            assert np.linalg.norm(tangent_point - centre) == pytest.approx(robot.pulley_radii[i], abs=1e-12)
            assert abs((tangent_point - centre) @ vectors[i]) < 1e-12
        straight = np.flatnonzero(robot.pulley_radii == 0)
        np.testing.assert_allclose(lengths[straight], np.linalg.norm(
            robot.base_anchors[straight] - anchors[straight], axis=1), rtol=1e-14)


def test_power_identity_holds_over_pulleys(robot, sample):
    """l̇ = −Kᵀ q̇: the length rate (the chain rule of the wrapped length) against the
    structure matrix (tensions pulling along the segments), two separate derivations."""
    q, qd = poses(sample, 100), sample.velocity(100)
    expected = -np.einsum("kin,ki->kn", robot.structure_matrix(q), qd)
    np.testing.assert_allclose(robot.cable_velocities(q, qd), expected, rtol=0, atol=1e-9)
    h = 1e-6
    central = (robot.cable_lengths(q + h * qd) - robot.cable_lengths(q - h * qd)) / (2 * h)
    np.testing.assert_allclose(robot.cable_velocities(q, qd), central, rtol=0, atol=1e-7)
    # The Newton-Euler columns are the generalised ones without Pᵀ.
    K, K_ne = robot.structure_matrix(q), robot.newton_euler_structure_matrix(q)
    np.testing.assert_allclose(K[:, :3], K_ne[:, :3], rtol=0, atol=1e-15)


def test_radius_zero_is_the_point_anchor(sample):
    a, b = sample.geometry(7)
    params = sample.params()
    plain = CableRobot(a, b, params, tension_max=1000.0)
    zero = CableRobot(a, b, params, tension_max=1000.0, pulley_radii=np.zeros(7),
                      pulley_axes=sample.rng.normal(size=(7, 3)))
    assert not zero.has_pulleys
    q, qd = poses(sample, 5), sample.velocity(5)
    for method, args in (("cable_lengths", (q,)), ("cable_vectors", (q,)), ("structure_matrix", (q,)),
                         ("newton_euler_structure_matrix", (q,)), ("cable_velocities", (q, qd))):
        np.testing.assert_array_equal(getattr(zero, method)(*args), getattr(plain, method)(*args))
    # The generated pulley formulas themselves tend to the point anchor as r → 0.
    table = np.column_stack([sample.rng.normal(size=(7, 3)), np.zeros(7)])
    table[:, :3] /= np.linalg.norm(table[:, :3], axis=1, keepdims=True)
    np.testing.assert_allclose(_kin.pulley_cable_lengths_batch(q, a, b, table)[..., 0],
                               plain.cable_lengths(q), rtol=1e-14)
    np.testing.assert_allclose(_dyn.pulley_structure_matrix_batch(q, a, b, table),
                               plain.structure_matrix(q), rtol=0, atol=1e-14)


def test_mixed_cables_keep_their_order(sample):
    robot = pulley_robot(8, sample, point_cables=(0, 5, 6))
    q = poses(sample, 3)
    single = np.array([robot.structure_matrix(x) for x in q])
    np.testing.assert_allclose(robot.structure_matrix(q), single, rtol=1e-13, atol=1e-15)
    plain = CableRobot(robot.platform_anchors, robot.base_anchors, robot.params, tension_max=1000.0)
    for i in (0, 5, 6):
        np.testing.assert_array_equal(robot.cable_lengths(q)[:, i], plain.cable_lengths(q)[:, i])
    assert np.all(robot.pulley_wrap_angles(q)[:, [0, 5, 6]] == 0)
    assert np.all(robot.pulley_wrap_angles(q)[:, [1, 2, 3, 4, 7]] > 0)


def test_dynamics_workspace_and_forward_kinematics_honour_pulleys(sample, rng):
    nominal = load_robot("suspended8")
    axes = np.tile([0.0, 0.0, 1.0], (8, 1))
    robot = CableRobot(nominal.platform_anchors, nominal.base_anchors, nominal.params,
                       tension_min=2.0, tension_max=500.0, pulley_radii=0.05, pulley_axes=axes)
    q = np.array([0.2, -0.1, 1.5, 0.05, -0.02, 0.1])
    u = robot.inverse_dynamics(q, np.zeros(6), np.zeros(6))
    np.testing.assert_allclose(robot.structure_matrix(q) @ u, robot.gravity_vector(q), atol=1e-9)
    np.testing.assert_allclose(robot.forward_dynamics(q, np.zeros(6), u), 0.0, atol=1e-9)
    margin = capacity_margin_batch(robot, q[None])[0]
    assert margin > 0 and margin != pytest.approx(capacity_margin_batch(nominal, q[None])[0], rel=1e-6)
    path = q + np.outer(np.linspace(0, 1, 200), [0.3, 0.2, -0.2, 0.1, 0.1, -0.2])
    result = forward_kinematics(robot, robot.cable_lengths(path))
    assert np.all(result.converged)
    np.testing.assert_allclose(result.q, path, rtol=0, atol=1e-9)
    cold = forward_kinematics(robot, robot.cable_lengths(path[::20]), warm_start=False)
    np.testing.assert_allclose(cold.q, path[::20], rtol=0, atol=1e-9)


def test_calibration_moves_pulleys_with_their_anchors(rng, ref):
    nominal = load_robot("suspended8")
    axes = np.tile([0.0, 0.0, 1.0], (8, 1))
    nominal = CableRobot(nominal.platform_anchors, nominal.base_anchors, nominal.params,
                         tension_min=2.0, tension_max=500.0, pulley_radii=0.04, pulley_axes=axes)
    true = with_geometry(nominal, nominal.platform_anchors + rng.normal(0, 0.005, (8, 3)),
                         nominal.base_anchors + rng.normal(0, 0.005, (8, 3)))
    box = np.column_stack([rng.uniform(-1, 1, (40, 2)), rng.uniform(0.8, 2.0, 40),
                           rng.uniform(-0.3, 0.3, (40, 3))])
    lengths = true.cable_lengths(box) + 0.01
    result = calibrate(nominal, box, lengths)
    np.testing.assert_allclose(result.estimates["base_anchors"], true.base_anchors, rtol=0, atol=1e-9)
    np.testing.assert_allclose(result.estimates["length_offsets"], 0.01, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(result.robot.pulley_radii, nominal.pulley_radii)


def test_robot_files_give_pulleys(tmp_path):
    from importlib import resources

    text = (resources.files("cablesim") / "robots" / "default.toml").read_text()
    first = "base_anchor = [0.217889356869145, 2.490486745229364, 3.0]\n"
    path = tmp_path / "pulleys.toml"
    path.write_text(text.replace(first, first + "pulley_radius = 0.05\npulley_axis = [0, 0, 2]\n"))
    robot = robot_file.load_robot(path)
    assert robot.has_pulleys and robot.pulley_radii.tolist() == [0.05, 0, 0, 0, 0, 0]
    np.testing.assert_array_equal(robot.pulley_axes[0], [0.0, 0.0, 1.0])
    path.write_text(text.replace(first, first + "pulley_radius = 0.05\n"))
    with pytest.raises(robot_file.RobotFileError, match=r"cables\[0\].pulley_axis: missing list of 3"):
        robot_file.load_robot(path)
    path.write_text(text.replace(first, first + "pulley_radius = -0.05\npulley_axis = [0, 0, 1]\n"))
    with pytest.raises(robot_file.RobotFileError, match=r"cables\[0\].pulley_radius must be in \[0, "):
        robot_file.load_robot(path)
    path.write_text(text.replace(first, first + "pulley_radius = 0.05\npulley_axis = [0, 0, 0]\n"))
    with pytest.raises(robot_file.RobotFileError, match=r"cables\[0\].pulley_axis: expected a direction"):
        robot_file.load_robot(path)
    # A robot file written back (every output folder's robot.toml) keeps the pulleys.
    path.write_text(text.replace(first, first + "pulley_radius = 0.05\npulley_axis = [0, 1, 2]\n"))
    cfg = robot_file.load(path)
    assert robot_file.loads(robot_file.dump(cfg)) == cfg
    assert robot_file.loads(robot_file.dump(cfg)).robot.has_pulleys


def test_the_cable_table_is_the_one_description_of_point_anchors_and_pulleys(sample):
    """CableRobot.cable_table, which robot files write and the CASPR importer checks its
    files against: a point anchor has no pulley keys, a pulley its radius and unit axis;
    the table builds the same robot again, and a robot file holds it as it is."""
    import tomllib

    from cablesim.model.robot import POINT_ANCHOR_AXIS

    robot = pulley_robot(8, sample, point_cables=(0, 5))
    table = robot.cable_table()
    anchors, pulley = {"platform_anchor", "base_anchor"}, {"pulley_radius", "pulley_axis"}
    assert [set(row) for row in table] == [anchors if i in (0, 5) else anchors | pulley for i in range(8)]
    rebuilt = CableRobot([row["platform_anchor"] for row in table], [row["base_anchor"] for row in table],
                         robot.params, tension_max=1000.0,
                         pulley_radii=[row.get("pulley_radius", 0.0) for row in table],
                         pulley_axes=[row.get("pulley_axis", POINT_ANCHOR_AXIS) for row in table])
    assert rebuilt.cable_table() == table
    np.testing.assert_array_equal(rebuilt.pulley_axes, robot.pulley_axes)
    cfg = robot_file.load("default")
    cfg = dataclasses.replace(cfg, robot=robot.replace(tension_min=0.0, tension_max=1000.0,
                                                       tension_method="closed-form"))
    assert tomllib.loads(robot_file.dump(cfg))["cables"] == table


def test_bad_pulleys_are_named(sample):
    a, b = sample.geometry(6)
    axes = np.tile([0.0, 0.0, 1.0], (6, 1))
    axes[2] = 0.0
    with pytest.raises(ValueError, match=r"pulley_axes\[2\] = \[0.0, 0.0, 0.0\] must be a non-zero"):
        CableRobot(a, b, sample.params(), pulley_radii=0.1, pulley_axes=axes)
    with pytest.raises(ValueError, match="pulley_radii must be 6 radii ≥ 0"):
        CableRobot(a, b, sample.params(), pulley_radii=[-0.1] * 6)
    robot = CableRobot(a, b, sample.params(), pulley_radii=[0.0, 0.0, 0.5, 0, 0, 0])
    # Platform anchor 2 put on its pulley's swivel axis (the vertical through b_2).
    q = np.zeros(6)
    q[:3] = b[2] - a[2] - [0.0, 0.0, 1.0]
    with pytest.raises(ValueError, match="cable 2 has its platform anchor on its pulley's swivel axis"):
        robot.structure_matrix(q)
    # ... and inside the wheel.
    q[:3] = b[2] - a[2] + [0.5, 0.0, -0.05]
    with pytest.raises(ValueError, match="cable 2 has its platform anchor inside its pulley's wheel"):
        robot.cable_lengths(q[None])
    assert robot.has_pulleys


@pytest.mark.compiler
def test_a_pulley_robot_simulates_in_c_as_the_numpy_oracle_does():
    """suspended8 with a pulley at every base anchor: the C loop merges the pulley kernels
    per cable as CableRobot does (the oracle runs CableRobot's methods), and Slotine-Li from
    the true platform tracks exactly."""
    from cablesim.control.laws import make_controller
    from cablesim.sim.simulator import simulate
    from tests import oracle

    cfg = robot_file.load("suspended8")
    nominal = cfg.robot
    radii = np.array([0.05, 0.0, 0.08, 0.05, 0.03, 0.05, 0.0, 0.06])  # two point anchors among them
    robot = CableRobot(nominal.platform_anchors, nominal.base_anchors, nominal.params,
                       tension_min=2.0, tension_max=500.0, tension_method="closed-form",
                       pulley_radii=radii, pulley_axes=np.tile([0.0, 0.0, 1.0], (8, 1)))
    law = make_controller("slotine-li", robot, robot.params, cfg.gains)
    result = simulate(robot, law, cfg.trajectory, duration=0.2)
    assert result.engine == "c" and result.summary()["max_position_error_m"] < 1e-6
    numpy_law = oracle.NumpyLaw("slotine-li", robot, cfg.gains)
    expected = oracle.run(numpy_law, robot, cfg.trajectory, result.q[0], result.qd[0], result.estimate[0],
                          200, 1e-3)
    np.testing.assert_allclose(result.tensions, expected["tensions"], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(result.q, expected["q"], atol=1e-12)
    point = simulate(nominal, make_controller("slotine-li", nominal, robot.params, cfg.gains), cfg.trajectory,
                     duration=0.2)
    assert np.abs(point.tensions - result.tensions).max() > 1e-3  # the pulleys changed the geometry
