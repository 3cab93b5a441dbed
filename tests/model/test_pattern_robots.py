"""CableRobot of every motion pattern (3T, 2T, 1R2T, 2R3T) against the 6-DOF model restricted
to it (q₆ = E q, ρ₆ = Π ρ, the generated 3R3T kernels called directly), its tension
distribution against K u = w within the limits, and its bad-input errors."""

from __future__ import annotations

import numpy as np
import pytest

from cablesim.generated import dynamics as spatial
from cablesim.generated import dynamics_rho10 as spatial_rho10
from cablesim.generated import kinematics as spatial_kinematics
from cablesim.model.patterns import NAMES, pattern
from cablesim.model.robot import CableRobot
from cablesim.tensions.distribute import METHODS

PATTERNS = [name for name in NAMES if name != "3R3T"]
GRAVITY = 9.81
# A platform per parameter model: about C, and about O with the centre of mass off it.
PARAMS = {
    ("3T", "rho1"): [30.0], ("2T", "rho1"): [12.0],
    ("1R2T", "rho2"): [4.0, 0.3], ("1R2T", "rho4"): [4.0, 0.2, -0.12, 0.45],
    ("2R3T", "rho2"): [6.0, 0.4], ("2R3T", "rho3"): [6.0, 0.3, 0.5],
}
SPATIAL_KERNELS = {"rho7": spatial, "rho10": spatial_rho10}


def _anchors(name: str, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Platform anchors on the pattern's components and base anchors around a frame."""
    shape = pattern(name)
    a = np.zeros((n, 3))
    b = np.zeros((n, 3))
    a[:, list(shape.platform_anchor_axes)] = rng.uniform(-0.3, 0.3, (n, len(shape.platform_anchor_axes)))
    b[:, list(shape.base_anchor_axes)] = rng.uniform(-3.0, 3.0, (n, len(shape.base_anchor_axes)))
    return a, b


def _state(name: str, rng: np.random.Generator, count: int) -> tuple[np.ndarray, ...]:
    k = pattern(name).dof
    q = rng.uniform(-0.5, 0.5, (count, k))  # angles within ±0.5 rad, off the 2R3T singularity
    return q, rng.normal(size=(count, k)), rng.normal(size=(count, k))


@pytest.mark.parametrize("name, model", sorted(PARAMS))
def test_kernels_are_the_restricted_6dof_model(name, model):
    rng = np.random.default_rng(hash((name, model)) % 2**32)
    shape = pattern(name)
    a, b = _anchors(name, shape.dof + 2, rng)
    rho = np.array(PARAMS[name, model])
    robot = CableRobot(a, b, rho, GRAVITY, motion=name)
    assert robot.model.name == model and robot.dof == shape.dof
    embedding = shape.models[model].embedding
    E = shape.selection
    rho6 = embedding @ rho
    six = SPATIAL_KERNELS[shape.models[model].base.name]
    q, qd, qdd = _state(name, rng, 5)
    worst = 0.0
    for i in range(len(q)):
        q6, qd6, qdd6 = E @ q[i], E @ qd[i], E @ qdd[i]
        pairs = [
            (robot.structure_matrix(q[i]), E.T @ spatial.structure_matrix(q6, a, b)),
            (robot.mass_matrix(q[i]), E.T @ six.mass_matrix(q6, rho6) @ E),
            (robot.coriolis_vector(q[i], qd[i]), E.T @ six.coriolis_vector(q6, qd6, rho6)),
            (robot.coriolis_matrix(q[i], qd[i]), E.T @ six.coriolis_matrix(q6, qd6, rho6) @ E),
            (robot.gravity_vector(q[i]), E.T @ six.gravity_vector(q6, rho6, GRAVITY)),
            (robot.regressor(q[i], qd[i], qdd[i]), E.T @ six.regressor(q6, qd6, qdd6, GRAVITY) @ embedding),
            (robot.slotine_li_regressor(q[i], qd[i], qd[i] * 0.5, qdd[i]),
             E.T @ six.slotine_li_regressor(q6, qd6, qd6 * 0.5, qdd6, GRAVITY) @ embedding),
            (robot.mechanical_energy(q[i], qd[i]), six.mechanical_energy(q6, qd6, rho6, GRAVITY)),
            (robot.cable_lengths(q[i]), spatial_kinematics.cable_lengths(q6, a, b)[:, 0]),
            (robot.cable_vectors(q[i]), spatial_kinematics.cable_vectors(q6, a, b)),
            (robot.cable_velocities(q[i], qd[i]), spatial_kinematics.cable_length_rates(q6, qd6, a, b)[:, 0]),
            (robot.rotation_matrix(q[i]), spatial_kinematics.rotation_matrix(q6)),
        ]
        for ours, restricted in pairs:
            assert ours.shape == restricted.shape
            worst = max(worst, float(np.max(np.abs(ours - restricted))))
    assert worst < 1e-11
    # The batch kernels give the single-state ones' values.
    np.testing.assert_allclose(robot.mass_matrix(q), [robot.mass_matrix(x) for x in q], atol=1e-12)
    np.testing.assert_allclose(robot.structure_matrix(q), [robot.structure_matrix(x) for x in q], atol=1e-12)
    # Virtual work: l̇ = −Kᵀ q̇ (the generalised K).
    np.testing.assert_allclose(robot.cable_velocities(q[0], qd[0]), -robot.structure_matrix(q[0]).T @ qd[0],
                               atol=1e-12)


def _feasible_robot(name: str, n: int, method: str) -> CableRobot:
    """n cables from anchors spread around and above a working box at the origin."""
    shape = pattern(name)
    # Spread unevenly, so that no two cables are collinear through the box's centre.
    angles = np.linspace(0.0, 2 * np.pi, n, endpoint=False) + 0.5 + 0.1 * np.arange(n)
    b = np.zeros((n, 3))
    planar = 1 not in shape.base_anchor_axes
    b[:, 0] = 4.0 * np.cos(angles)
    if planar:
        b[:, 2] = 4.0 * np.sin(angles) + 1.0  # around the box in the x-z plane
    else:  # alternately above and below the box
        b[:, 1] = 4.0 * np.sin(angles)
        b[:, 2] = np.where(np.arange(n) % 2, -1.0, 4.0)
    a = np.zeros((n, 3))
    if shape.platform_anchor_axes == (2,):  # a tool axis: the top pulled up, the bottom down
        a[:, 2] = np.where(np.arange(n) % 2, -0.2, 0.2)
    elif shape.platform_anchor_axes:  # turned off their cables' directions both ways: moments of both signs
        turn = np.where(np.arange(n) % 2, 0.7, -0.7)
        a[:, 0], a[:, 2] = 0.3 * np.cos(angles + turn), 0.3 * np.sin(angles + turn)
    model = next(iter(shape.models))
    return CableRobot(a, b, PARAMS[name, model], GRAVITY, motion=name, tension_min=5.0, tension_max=3000.0,
                      tension_method=method)


@pytest.mark.parametrize("name", PATTERNS)
@pytest.mark.parametrize("method", [m for m in METHODS if m != "exact"])
def test_tension_distribution_meets_the_wrench_within_the_limits(name, method):
    shape = pattern(name)
    robot = _feasible_robot(name, shape.dof + 2, method)
    rng = np.random.default_rng(7)
    q = rng.uniform(-0.3, 0.3, (12, shape.dof))
    q[:, list(shape.pose_axes).index(2)] += 1.0  # z: the box's middle, below the upper anchors
    qd, qdd = 0.2 * rng.normal(size=q.shape), 0.2 * rng.normal(size=q.shape)
    tensions = robot.inverse_dynamics(q, qd, qdd)
    wrench = (np.einsum("kij,kj->ki", robot.mass_matrix(q), qdd) + robot.coriolis_vector(q, qd)
              + robot.gravity_vector(q))
    produced = np.einsum("kij,kj->ki", robot.structure_matrix(q), tensions)
    assert np.max(np.abs(produced - wrench)) < 1e-8 * (1 + np.max(np.abs(wrench)))
    assert np.all(tensions >= 5.0 - 1e-9) and np.all(tensions <= 3000.0 + 1e-9)


@pytest.mark.parametrize("name", PATTERNS)
def test_exact_is_the_square_solve_of_a_robot_with_one_cable_per_dof(name):
    robot = _feasible_robot(name, pattern(name).dof, None)
    assert robot.tension_method == "exact" and robot.suspended_only
    q = np.zeros(robot.dof)
    q[list(robot.pattern.pose_axes).index(2)] = 1.0
    u = robot.inverse_dynamics(q, np.zeros(robot.dof), np.zeros(robot.dof))
    np.testing.assert_allclose(u, np.linalg.solve(robot.structure_matrix(q), robot.gravity_vector(q)),
                               rtol=1e-12, atol=1e-12)


def test_the_spatial_default_is_unchanged():
    rng = np.random.default_rng(3)
    a, b = rng.uniform(-1, 1, (8, 3)), rng.uniform(-3, 3, (8, 3))
    rho = [5.0, 0.4, 0.5, 0.6, 0.0, 0.0, 0.0]
    default, named = CableRobot(a, b, rho), CableRobot(a, b, rho, motion="3R3T")
    q = np.array([0.1, -0.2, 0.3, 0.1, 0.2, -0.1])
    assert default.dof == 6 and default.pattern.spatial and "motion" not in default.describe()
    np.testing.assert_array_equal(default.structure_matrix(q), named.structure_matrix(q))
    assert default.replace(name="again").pattern is default.pattern


# --------------------------------------------------------------------- bad input
def test_a_robot_of_a_pattern_round_trips_through_replace_and_pickle():
    import pickle

    robot = _feasible_robot("1R2T", 4, "closed-form")
    again = pickle.loads(pickle.dumps(robot))
    assert again.pattern.name == "1R2T" and robot.replace(name="x").pattern.name == "1R2T"
    pose = [0.1, 1.0, 0.2]
    np.testing.assert_array_equal(again.structure_matrix(pose), robot.structure_matrix(pose))


@pytest.mark.parametrize("change, message", [
    ({"motion": "4T"}, r"motion must be one of 3R3T, 2R3T, 1R2T, 3T, 2T, got '4T'"),
    ({"platform_anchors": [[0.0, 0.0, 0.1]] * 4},
     r"platform_anchors\[0\] = \[0.0, 0.0, 0.1\] has z = 0.1 m, but a 3T robot .* uses none .* must be 0"),
    ({"base_anchors": [[1.0, 0, 3], [-1, 0, 3]], "platform_anchors": np.zeros((2, 3))},
     r"have 2 rows, but a 3T robot needs at least 3 cables to control 3 degrees of freedom"),
    ({"params": [30.0, 1.0]}, r"params of a 3T robot must have shape \(1,\): \[m\]"),
    ({"params": [-1.0]}, r"params\[0\] \(mass m\) of the 3T robot must be in \(0, .*\] kg, got -1"),
    ({"pulley_radii": 0.05, "pulley_axes": [[0, 0, 1]] * 4},
     r"cable 0 runs over a swivel pulley \(radius 0.05 m\), but the 3T kernels take point anchors only"),
    ({"tension_method": "exact"}, r'"exact" needs exactly 3 cables \(one per degree of freedom\), .* has 4'),
])
def test_a_point_mass_robot_refuses_what_does_not_fit_its_pattern(change, message):
    fields = {"platform_anchors": np.zeros((4, 3)),
              "base_anchors": [[50, 35, 35], [-50, 35, 35], [-50, -35, 35], [50, -35, 35]],
              "params": [30.0], "motion": "3T"} | change
    with pytest.raises(ValueError, match=message):
        CableRobot(**fields)


def test_planar_and_tool_axis_robots_name_the_component_they_do_not_use():
    base = [[1, 0, 3], [1, 2, 3], [-1, 0, 3], [0, 0, -1]]
    with pytest.raises(ValueError, match=r"base_anchors\[1\] = \[1.0, 2.0, 3.0\] has y = 2 m, but a "
                                         r"1R2T robot .* uses only \[x, z\] of its base anchors"):
        CableRobot(np.zeros((4, 3)), base, [4.0, 0.3], motion="1R2T")
    tool = [[0.1, 0, 0.2]] + [[0, 0, 0.2]] * 4
    with pytest.raises(ValueError, match=r"platform_anchors\[0\] = \[0.1, 0.0, 0.2\] has x = 0.1 m, "
                                         r"but a 2R3T robot .* uses only \[z\]"):
        CableRobot(tool, np.eye(5, 3) * 3 + [0, 0, 1], [6.0, 0.4], motion="2R3T")
    with pytest.raises(ValueError, match=r"params\[3\] \(Iyy\) of the 1R2T robot, less the parallel-axis "
                                         r"term of its centre of mass, must be a moment of inertia"):
        CableRobot(np.zeros((4, 3)), [[1, 0, 3], [-1, 0, 3], [-1, 0, -1], [1, 0, -1]], [4.0, 1.0, 1.0, 0.1],
                   motion="1R2T")


def test_poses_and_params_of_the_wrong_size_name_the_pattern():
    robot = _feasible_robot("2R3T", 6, "closed-form")
    with pytest.raises(ValueError, match=r"q must have shape \(5,\).* 2R3T pattern, \[x, y, z, θ1, θ2\]"):
        robot.structure_matrix(np.zeros(6))
    with pytest.raises(ValueError, match=r"params must have shape \(2,\).*\[m, It\] of the 2R3T robot"):
        robot.mass_matrix(np.zeros(5), params=[1.0, 2.0, 3.0, 4.0])
    with pytest.raises(ValueError, match=r"model of a 2R3T robot must be one of rho2, rho3, got 'rho7'"):
        robot.regressor(np.zeros(5), np.zeros(5), np.zeros(5), model="rho7")
    with pytest.raises(ValueError, match=r"q\[3\] = θ1 = 1.5708 rad of the 2R3T robot is at its chart's "
                                         r"singularity cos θ1 = 0"):
        robot.forward_dynamics([0, 0, 1, np.pi / 2, 0], np.zeros(5), np.full(6, 10.0))


# ----------------------------------------------------------- wrench-feasible workspace
@pytest.mark.parametrize("name", PATTERNS)
def test_the_workspace_is_where_linprog_finds_tensions(name):
    from scipy.optimize import linprog

    from cablesim.analysis.workspace import wrench_feasible_workspace

    robot = _feasible_robot(name, pattern(name).dof + 1, "closed-form")
    result = wrench_feasible_workspace(robot, x=np.linspace(-4.5, 4.5, 7), z=np.linspace(-1.5, 4.5, 7),
                                       y=None if 1 not in robot.pattern.pose_axes else np.linspace(-3, 3, 5))
    assert result.y.size == (1 if 1 not in robot.pattern.pose_axes else 5)
    poses = robot.pattern.restrict_pose(np.concatenate(
        [result.positions().reshape(-1, 3), np.zeros((result.margin.size, 3))], axis=1))
    agree = clear = 0
    for pose, margin in zip(poses, result.margin.ravel(), strict=True):
        if not np.all(robot.cable_lengths(pose) > 1e-9):
            continue
        K = robot.newton_euler_structure_matrix(pose)
        fit = linprog(np.zeros(robot.n_cables), A_eq=K, b_eq=robot.newton_euler_wrench(pose),
                      bounds=list(zip(robot.tension_lower, robot.tension_max, strict=True)), method="highs")
        if abs(margin) > 1e-6:  # away from the border, where rounding decides
            clear += 1
            agree += (fit.status == 0) == (margin > 0)
    assert clear > 20 and agree == clear
    assert 0 < result.feasible.mean() < 1  # the grid crosses the border


def test_a_planar_workspace_refuses_a_slice_off_its_plane():
    from cablesim.analysis.workspace import wrench_feasible_workspace

    robot = _feasible_robot("1R2T", 4, "closed-form")
    with pytest.raises(ValueError, match=r"y must be 0 for a 1R2T robot \(a planar body in the vertical"):
        wrench_feasible_workspace(robot, y=[0.5], resolution=3)
    with pytest.raises(ValueError, match=r"orientation\[0\] \(θ1\) must be 0 for a 1R2T robot"):
        wrench_feasible_workspace(robot, orientation=[0.1, 0.0, 0.0], resolution=3)


def test_the_closed_loop_refuses_a_pattern_robot_by_name():
    from cablesim.control.gains import ControlGains
    from cablesim.control.laws import Controller

    robot = _feasible_robot("3T", 4, "closed-form")
    with pytest.raises(ValueError, match=r"the closed loop \(simulate, sweeps, export c\) runs 3R3T robots "
                                         r"only so far; a 3T robot \(a point mass in space.*\) is not one"):
        Controller(robot, [30.0], ControlGains.__new__(ControlGains))


# ------------------------------------------------------------ built-in robots, FK
BUILT_IN = {"stadium-camera": "3T", "kntu-planar": "1R2T", "tool-axis5": "2R3T"}


@pytest.mark.parametrize("name", sorted(BUILT_IN))
def test_a_built_in_pattern_robot_checks_and_its_workspace_holds_its_trajectory(name):
    from cablesim.analysis.workspace import trajectory_margins
    from cablesim.io import robot_file
    from cablesim.sim.check import check

    cfg = robot_file.load(name)
    assert cfg.robot.pattern.name == BUILT_IN[name] and cfg.gains is None
    facts = check(cfg)
    assert facts["motion"].startswith(BUILT_IN[name]) and facts["home_feasible"] and facts["path_feasible"]
    # The dynamic wrench M q̈ + c + g along the whole path, and tensions that meet it.
    path = trajectory_margins(cfg.robot, cfg.trajectory, dynamic=True)
    assert path.inside and path.margin_min_N > 0
    t = np.linspace(0.0, cfg.trajectory.duration, 101)
    q, qd, qdd = cfg.trajectory.evaluate(t)
    u = cfg.robot.inverse_dynamics(q, qd, qdd)
    assert np.all(u >= cfg.robot.tension_lower - 1e-9) and np.all(u <= cfg.robot.tension_max + 1e-9)


def _poses_near_the_trajectory(cfg, count: int, rng: np.random.Generator) -> np.ndarray:
    """Random wrench-feasible poses around the robot file's path: ±10 % of the box in
    position, ±0.1 rad in angle (a tool axis's workspace is tilted: no level search)."""
    from cablesim.analysis.workspace import capacity_margin_batch
    from cablesim.model.geometry import default_bounds

    robot = cfg.robot
    path = cfg.trajectory.evaluate(np.linspace(0.0, cfg.trajectory.duration, count))[0]
    box = np.array(default_bounds(robot))
    spread = np.array([0.1 * (box[axis, 1] - box[axis, 0]) if axis < 3 else 0.1
                       for axis in robot.pattern.pose_axes])
    poses = path + rng.uniform(-1, 1, path.shape) * spread
    return poses[capacity_margin_batch(robot, poses) >= 0]


@pytest.mark.parametrize("name", sorted(BUILT_IN))
def test_forward_kinematics_inverts_the_lengths_cold_and_warm(name):
    from cablesim.io import robot_file
    from cablesim.model.kinematics import forward_kinematics

    cfg = robot_file.load(name)
    robot = cfg.robot
    poses = _poses_near_the_trajectory(cfg, 60, np.random.default_rng(11))
    assert len(poses) > 20
    # The lengths of the 6-DOF kernels at the embedded pose, not the code under test's.
    lengths = np.array([spatial_kinematics.cable_lengths(robot.pattern.embed_pose(q), robot.platform_anchors,
                                                         robot.base_anchors)[:, 0] for q in poses])
    cold = forward_kinematics(robot, lengths, warm_start=False)
    assert np.all(cold.converged) and np.max(np.abs(cold.q - poses)) < 1e-9
    path = cfg.trajectory.evaluate(np.arange(0.0, cfg.trajectory.duration, 0.05))[0]
    warm = forward_kinematics(robot, robot.cable_lengths(path))
    assert np.all(warm.converged) and np.max(np.abs(warm.q - path)) < 1e-9
    single = forward_kinematics(robot, lengths[0], initial_guess=poses[0] + 0.01)
    assert single.converged is True and np.max(np.abs(single.q - poses[0])) < 1e-9


@pytest.mark.parametrize("name", sorted(BUILT_IN))
def test_lengths_no_pose_produces_are_flagged_with_their_residual(name):
    from cablesim.io import robot_file
    from cablesim.model.kinematics import forward_kinematics

    cfg = robot_file.load(name)
    robot = cfg.robot
    home = cfg.trajectory.evaluate(0.0)[0]
    exact = robot.cable_lengths(home)
    cases = [0.05 * exact]  # too short for the anchors' spread (triangle inequality)
    if not robot.suspended_only:  # n = k: nearby lengths are another pose's, consistent
        cases.append(exact + 0.05 * exact.max() * (np.arange(robot.n_cables) == 0))  # one cable too long
    for lengths in cases:
        result = forward_kinematics(robot, lengths)
        assert result.converged is False
        residual = np.sqrt(np.mean((robot.cable_lengths(result.q) - lengths) ** 2))
        assert result.residual == pytest.approx(residual, rel=1e-9) and result.residual > 1e-4 * lengths.max()


def test_a_tool_axis_turned_over_is_the_same_axis_in_canonical_angles():
    from cablesim.io import robot_file
    from cablesim.model.kinematics import forward_kinematics

    robot = robot_file.load("tool-axis5").robot
    q = np.array([0.0, 0.0, 1.5, np.radians(-30), np.radians(25)])
    flipped = np.array([0.0, 0.0, 1.5, np.pi - q[3], q[4] + np.pi])  # the same axis, the other chart point
    np.testing.assert_allclose(robot.cable_lengths(flipped), robot.cable_lengths(q), atol=1e-12)
    result = forward_kinematics(robot, robot.cable_lengths(q), initial_guess=flipped)
    assert result.converged and np.max(np.abs(result.q - q)) < 1e-9
