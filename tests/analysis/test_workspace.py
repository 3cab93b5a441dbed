"""Wrench-feasible workspace: hand-checked poses, independent references (a closed form for
6 cables, scipy's linprog for any number), grid refinement, trajectories and the report."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.optimize import linprog

import cablesim
from cablesim.analysis import workspace as ws
from cablesim.model import geometry
from cablesim.model.robot import CableRobot
from cablesim.model.trajectories import Circle
from cablesim.report import workspace
from cablesim.sim.scenario import RobotConfig

ROBOTS = ("default", "suspended8", "constrained8")
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
# A margin this close to zero (N) is a border case where either feasibility answer is right.
BORDER_N = 1e-6
SUMMARY_KEYS = {"grid_points", "feasible_fraction", "feasible_volume_m3", "margin_min_N",
                "margin_median_N", "margin_max_N"}


@pytest.fixture(scope="module")
def configs() -> dict[str, RobotConfig]:
    return {name: cablesim.load(name) for name in ROBOTS}


def ne_structure(ref, robot: CableRobot, q: np.ndarray) -> np.ndarray:
    """K in Newton-Euler coordinates, column i = [e_i; a_i × Rᵀ e_i] (ERRATA.md), from the
    NumPy reference of conftest, not from the code under test."""
    a, b = robot.platform_anchors, robot.base_anchors
    directions = ref.cable_vectors(q, a, b)
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    moments = np.cross(a, directions @ ref.rotation(q))  # rows a_i × Rᵀ e_i
    return np.vstack([directions.T, moments.T])


def lp_feasible(K: np.ndarray, wrench: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> bool:
    """Is there lower ≤ u ≤ upper with K u = wrench? One LP (HiGHS)."""
    bounds = [(lo, None if math.isinf(up) else up) for lo, up in zip(lower, upper, strict=True)]
    result = linprog(np.zeros(K.shape[1]), A_eq=K, b_eq=wrench, bounds=bounds, method="highs")
    return result.status == 0


def lp_support(K: np.ndarray, direction: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> float:
    """max over lower ≤ u ≤ upper of direction · K u, by LP."""
    bounds = list(zip(lower, upper, strict=True))
    result = linprog(-(direction @ K), bounds=bounds, method="highs")
    assert result.status == 0
    return -float(result.fun)


def box_vertices(box_min: np.ndarray, box_max: np.ndarray) -> np.ndarray:
    """The 2⁶ vertices of the wrench box, (64, 6)."""
    corners = np.array(np.meshgrid(*[[0, 1]] * 6, indexing="ij")).reshape(6, -1).T
    return np.where(corners == 1, box_max, box_min)


def random_poses(rng: np.random.Generator, robot: CableRobot, count: int,
                 tilt_deg: float = 15.0) -> np.ndarray:
    """Positions anywhere in the default bounds (inside and outside the workspace),
    orientations within ±tilt_deg."""
    (x0, x1), (y0, y1), (z0, z1) = geometry.default_bounds(robot)
    low = [x0, y0, z0 + 0.3, *[-math.radians(tilt_deg)] * 3]
    high = [x1, y1, z1 - 0.3, *[math.radians(tilt_deg)] * 3]
    return rng.uniform(low, high, size=(count, 6))


# ------------------------------------------------------------------ by hand
def test_home_pose_of_the_default_robot_is_feasible(configs):
    robot = configs["default"].robot
    home = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    K = robot.structure_matrix(home)
    tensions = np.linalg.solve(K, robot.gravity_vector(home))
    # DEFAULT_ROBOT.md: every cable holds 37.64 N there, well within [0, 1000] N.
    np.testing.assert_allclose(tensions, 37.64, atol=0.01)
    margin = ws.capacity_margin(robot, home)
    assert margin > 0
    # 6 cables: Z is the parallelotope K·[lower, upper]; its facets are u_i = bound, with
    # normal row i of K⁻¹, so the margin is min_i min(u_i − lo, up − u_i) / |row_i(K⁻¹)|.
    rows = np.linalg.norm(np.linalg.inv(K), axis=1)
    expected = np.min(np.minimum(tensions - 0.0, 1000.0 - tensions) / rows)
    assert margin == pytest.approx(expected, rel=1e-9)
    # A cable at 37.64 N can lose at most 37.64 N of tension: the margin is smaller.
    assert margin < 37.64


@pytest.mark.parametrize("position", [(3.0, 0.0, 1.0), (0.0, -2.5, 1.0), (0.0, 0.0, 3.5)],
                         ids=["beyond +x", "beyond -y", "above the base plane"])
def test_points_outside_the_anchors_are_infeasible(configs, position, ref):
    robot = configs["default"].robot
    q = np.array([*position, 0.0, 0.0, 0.0])
    assert ws.capacity_margin(robot, q) < 0
    assert not lp_feasible(ne_structure(ref, robot, q), robot.gravity_vector(q),
                           robot.tension_min, robot.tension_max)


def test_margin_matches_the_closed_form_of_six_cables(configs, rng, ref):
    """Random poses and orientations of the default robot, unbounded tensions included."""
    base = configs["default"].robot
    unbounded = CableRobot(base.platform_anchors, base.base_anchors, base.params,
                           tension_min=2.0, tension_max=np.inf)
    for robot in (base, unbounded):
        poses = random_poses(rng, robot, 200)
        margins = ws.capacity_margin_batch(robot, poses)
        for q, margin in zip(poses, margins, strict=True):
            K = ne_structure(ref, robot, q)
            tensions = np.linalg.solve(K, robot.gravity_vector(q))
            rows = np.linalg.norm(np.linalg.inv(K), axis=1)
            slack = np.minimum(tensions - robot.tension_min, robot.tension_max - tensions)
            assert margin == pytest.approx(np.min(slack / rows), rel=1e-7, abs=1e-9)


# ------------------------------------------------------------------ against linprog
@pytest.mark.parametrize("name", ROBOTS)
def test_margin_sign_agrees_with_linprog(configs, rng, name, ref):
    robot = configs[name].robot
    poses = random_poses(rng, robot, 120)
    margins = ws.capacity_margin_batch(robot, poses)
    assert 0.1 < np.mean(margins > 0) < 0.95, "the sample must hold both kinds of pose"
    checked = 0
    for q, margin in zip(poses, margins, strict=True):
        if abs(margin) < BORDER_N:
            continue
        feasible = lp_feasible(ne_structure(ref, robot, q), robot.gravity_vector(q),
                               robot.tension_min, robot.tension_max)
        assert feasible == (margin > 0), f"q = {q.tolist()}, margin {margin}"
        checked += 1
    assert checked > 100


@pytest.mark.parametrize("name", ROBOTS)
def test_margin_sign_with_a_wrench_box_agrees_with_linprog(configs, rng, name, ref):
    """Every vertex of the box must be producible (64 LPs per pose). The box is lopsided,
    so that a sign error (g − w for g + w) would show."""
    robot = configs[name].robot
    box_min = np.array([-2.0, -8.0, -15.0, -1.5, -0.5, -1.0])
    box_max = np.array([6.0, 3.0, 5.0, 0.5, 1.0, 2.0])
    poses = random_poses(rng, robot, 16)
    poses[:4, :3] = configs[name].trajectory.evaluate(0.0)[0][:3]  # surely inside, some
    margins = ws.capacity_margin_batch(robot, poses, box_min, box_max)
    assert np.any(margins > 0) and np.any(margins < 0)
    for q, margin in zip(poses, margins, strict=True):
        if abs(margin) < BORDER_N:
            continue
        K = ne_structure(ref, robot, q)
        wrenches = robot.gravity_vector(q) + box_vertices(box_min, box_max)
        every = all(lp_feasible(K, w, robot.tension_min, robot.tension_max) for w in wrenches)
        assert every == (margin > 0), f"q = {q.tolist()}, margin {margin}"


@pytest.mark.parametrize("name", ROBOTS)
def test_box_margin_is_the_worst_vertex(configs, rng, name):
    """Every facet inequality is affine in the wrench, so the box's margin is the smallest
    margin of its 2⁶ vertices taken one at a time, inside and outside alike."""
    robot = configs[name].robot
    box_min = np.array([-2.0, -8.0, -15.0, -1.5, -0.5, -1.0])
    box_max = np.array([6.0, 3.0, 5.0, 0.5, 1.0, 2.0])
    poses = random_poses(rng, robot, 10)
    poses[:3, :3] = configs[name].trajectory.evaluate(0.0)[0][:3]
    K = robot.newton_euler_structure_matrix(poses)
    for q, K_q, margin in zip(poses, K, ws.capacity_margin_batch(robot, poses, box_min, box_max),
                              strict=True):
        vertices = robot.gravity_vector(q) + box_vertices(box_min, box_max)
        each = ws.zonotope_margin(np.broadcast_to(K_q, (64, 6, robot.n_cables)), vertices,
                                  robot.tension_min, robot.tension_max)
        assert margin == pytest.approx(each.min(), rel=1e-9, abs=1e-9)


@pytest.mark.parametrize("name", ["suspended8", "constrained8"])
def test_margin_is_the_distance_to_the_border(configs, rng, name, ref):
    """Inside, every wrench within the margin is producible (LP), and along the facet
    normals the LP support of Z leaves exactly the margin (so no facet is missed)."""
    robot = configs[name].robot
    lo, up = robot.tension_min, robot.tension_max
    q = configs[name].trajectory.evaluate(3.0)[0]
    margin = ws.capacity_margin(robot, q)
    assert margin > 1.0
    K = ne_structure(ref, robot, q)
    g = robot.gravity_vector(q)
    for direction in rng.normal(size=(20, 6)):
        direction /= np.linalg.norm(direction)
        assert lp_feasible(K, g + 0.999 * margin * direction, lo, up)
    normals, valid, _ = ws.facet_normals(K[None])
    directions = np.concatenate([normals[0][valid[0]], -normals[0][valid[0]]])
    slack = np.array([lp_support(K, d, lo, up) - d @ g for d in directions])
    assert slack.min() == pytest.approx(margin, rel=1e-6)
    worst = directions[int(np.argmin(slack))]
    assert not lp_feasible(K, g + 1.01 * margin * worst, lo, up)


# ------------------------------------------------------------------ the building blocks
def test_facet_normals_are_the_cofactors(rng):
    K = rng.normal(size=(5, 6, 8))
    normals, valid, combos = ws.facet_normals(K)
    assert combos.shape == (math.comb(8, 5), 5) and valid.all()
    for b in range(len(K)):
        for c, columns in enumerate(combos):
            A = K[b][:, columns]
            cofactors = np.array([(-1) ** i * np.linalg.det(np.delete(A, i, axis=0))
                                  for i in range(6)])
            np.testing.assert_allclose(normals[b, c], cofactors / np.linalg.norm(cofactors),
                                       atol=1e-12)
            np.testing.assert_allclose(normals[b, c] @ A, 0.0, atol=1e-12)


def test_dependent_columns_span_no_facet(rng):
    K = rng.normal(size=(6, 7))
    K[:, 3] = 2.0 * K[:, 1]  # combinations holding both columns are degenerate
    normals, valid, combos = ws.facet_normals(K[None])
    both = np.isin(combos, [1, 3]).sum(axis=1) == 2
    np.testing.assert_array_equal(valid[0], ~both)
    assert np.all(normals[0][both] == 0.0)


def test_flat_zonotopes_have_no_interior(rng):
    rank4 = rng.normal(size=(6, 4)) @ rng.normal(size=(4, 8))
    assert ws.zonotope_margin(rank4, np.zeros(6), 0.0, 10.0) == -np.inf
    rank5 = rng.normal(size=(6, 5)) @ rng.normal(size=(5, 8))
    inside_span = rank5 @ np.full(8, 5.0)
    assert ws.zonotope_margin(rank5, inside_span, 0.0, 10.0) == pytest.approx(0.0, abs=1e-9)
    assert ws.zonotope_margin(rank5, inside_span + rng.normal(size=6), 0.0, 10.0) < 0


def test_zero_length_cable_is_not_a_pose(configs):
    robot = configs["default"].robot
    q = np.zeros(6)
    q[:3] = robot.base_anchors[0] - robot.platform_anchors[0]
    assert ws.capacity_margin(robot, q) == -np.inf


def test_bad_arguments_are_refused(configs):
    robot = configs["default"].robot
    with pytest.raises(ValueError, match="orientation"):
        ws.wrench_feasible_workspace(robot, orientation=(0.0, 0.0))
    with pytest.raises(ValueError, match="wrench_min"):
        ws.capacity_margin(robot, [0, 0, 1, 0, 0, 0], wrench_min=np.ones(6), wrench_max=np.zeros(6))
    with pytest.raises(ValueError, match="increasing"):
        ws.wrench_feasible_workspace(robot, x=[1.0, 0.0])


def test_margin_is_defined_at_the_euler_singularity(configs):
    """Newton-Euler coordinates need no P⁻¹, so θ2 = π/2 (gimbal lock of the angles, not of
    the robot) has a margin, the limit of its neighbours'."""
    robot = configs["default"].robot
    at = ws.capacity_margin(robot, [0, 0, 1, 0, math.pi / 2, 0])
    near = ws.capacity_margin(robot, [0, 0, 1, 0, math.pi / 2 - 1e-7, 0])
    assert math.isfinite(at) and at == pytest.approx(near, abs=1e-5)


# ------------------------------------------------------------------ grids
@pytest.mark.parametrize("name", ROBOTS)
def test_grid_and_single_pose_agree(configs, name):
    robot = configs[name].robot
    result = ws.wrench_feasible_workspace(robot, resolution=6, orientation=(0.05, -0.03, 0.1))
    assert result.margin.shape == (6, 6, 6)
    for index in [(0, 0, 0), (2, 3, 1), (3, 2, 4), (5, 5, 5), (1, 4, 2)]:
        q = [result.x[index[0]], result.y[index[1]], result.z[index[2]], 0.05, -0.03, 0.1]
        assert ws.capacity_margin(robot, q) == pytest.approx(result.margin[index], rel=1e-12)
        assert result.feasible[index] == (result.margin[index] >= 0)


def test_grid_covers_the_default_bounds(configs):
    robot = configs["default"].robot
    (x0, x1), (y0, y1), (z0, z1) = geometry.default_bounds(robot)
    assert (x0, x1) == pytest.approx((-2.265769, 2.265769), abs=1e-6)
    assert (z0, z1) == (0.0, 3.0)
    result = ws.wrench_feasible_workspace(robot, resolution=4)
    np.testing.assert_allclose(result.z, [0.375, 1.125, 1.875, 2.625])
    assert result.cell_volumes.sum() == pytest.approx((x1 - x0) * (y1 - y0) * (z1 - z0))


def test_feasible_volume_converges(configs):
    """The volume is a midpoint rule: its error is at most the volume of the cells the
    border crosses, which halves with each halving of the cell. Successive refinements
    must differ by less than that, and the bound must shrink."""
    robot = configs["default"].robot
    volumes, border_volumes = [], []
    for resolution in (12, 24, 48):
        result = ws.wrench_feasible_workspace(robot, resolution=resolution)
        feasible = result.feasible
        border = np.zeros_like(feasible)
        for axis in range(3):
            differs = np.diff(feasible, axis=axis)
            border[tuple(slice(1, None) if a == axis else slice(None) for a in range(3))] |= differs
            border[tuple(slice(None, -1) if a == axis else slice(None) for a in range(3))] |= differs
        volumes.append(result.summary()["feasible_volume_m3"])
        border_volumes.append(float(result.cell_volumes[border].sum()))
    differences = np.abs(np.diff(volumes))
    assert np.all(differences <= np.array(border_volumes[:-1]) + np.array(border_volumes[1:]))
    assert border_volumes[2] < 0.6 * border_volumes[1] < 0.36 * border_volumes[0]
    assert differences[-1] < 0.02 * volumes[-1]


def test_summary_reports_the_feasible_points(configs):
    result = ws.wrench_feasible_workspace(configs["default"].robot, resolution=8)
    summary = result.summary()
    assert set(summary) == SUMMARY_KEYS
    inside = result.margin[result.feasible]
    assert summary["grid_points"] == 512
    assert summary["feasible_fraction"] == pytest.approx(inside.size / 512)
    assert summary["margin_min_N"] == pytest.approx(inside.min())
    assert summary["margin_max_N"] == pytest.approx(inside.max())
    assert 0 < summary["margin_min_N"] < summary["margin_median_N"] < summary["margin_max_N"]
    empty = ws.wrench_feasible_workspace(configs["default"].robot, x=[3.0], y=[0.0], z=[1.0])
    assert empty.summary()["margin_min_N"] is None and empty.summary()["feasible_fraction"] == 0


# ------------------------------------------------------------------ trajectories
@pytest.mark.parametrize("name", ROBOTS)
def test_every_pose_of_the_scenario_is_inside(configs, name):
    config = configs[name]
    check = ws.trajectory_margins(config.robot, config.trajectory)
    assert check.inside and check.margin_min_N > 10.0
    assert len(check.times) == 1001 and np.ptp(check.q[:, 3:]) > 0.1  # tilts on the way
    moving = ws.trajectory_margins(config.robot, config.trajectory, dynamic=True)
    assert moving.inside


def test_a_path_leaving_the_workspace_is_flagged(configs):
    robot = configs["default"].robot
    wide = Circle(center=(0.5, 0.0, 1.0), radius=0.8, period=10.0, duration=10.0)
    check = ws.trajectory_margins(robot, wide)
    assert not check.inside and check.margin_min_N < 0
    assert 0.0 < np.mean(check.feasible) < 1.0


# ------------------------------------------------------------------ the report
def test_report_writes_figures_data_and_summary(configs, tmp_path):
    config = configs["default"]
    summary = workspace.write_workspace_report(config, tmp_path, resolution=10, trajectory=True)
    assert summary["trajectory_inside"] is True
    assert summary["trajectory_margin_min_N"] > 0
    on_disk = json.loads((tmp_path / "summary.json").read_text(encoding="utf-8"))
    assert on_disk == summary
    assert SUMMARY_KEYS | {"robot", "orientation_rad", "resolution", "trajectory_inside",
                           "trajectory_margin_min_N"} <= set(on_disk)
    assert on_disk["robot"] == "default" and on_disk["resolution"] == 10
    for name in ("workspace_xy.png", "workspace_xz.png", "workspace_yz.png"):
        data = (tmp_path / name).read_bytes()
        assert data[:8] == PNG_SIGNATURE and len(data) > 10_000
    with np.load(tmp_path / "workspace.npz") as data:
        assert data["margin"].shape == (10, 10, 10)
        assert data["trajectory_margin"].min() == pytest.approx(summary["trajectory_margin_min_N"])


def test_report_without_trajectory(configs, tmp_path):
    summary = workspace.write_workspace_report(configs["suspended8"], tmp_path, resolution=6,
                                        trajectory=False)
    assert "trajectory_inside" not in summary
    assert (tmp_path / "workspace_xz.png").read_bytes()[:8] == PNG_SIGNATURE


@pytest.mark.parametrize("trajectory", [True, False], ids=["through the path", "through the frame"])
def test_slices_are_cut_at_the_centre_not_at_a_grid_value(trajectory, tmp_path):
    """Issue 18: CoGiRo's slices go through the middle of its path's extent (with the
    trajectory) or its base anchors' centroid at the middle height of its [workspace] box
    (without), which no value of its 4³ grid holds; each slice's margins are the
    workspace's at that level."""
    config = cablesim.load("cogiro")
    robot = config.robot
    workspace.write_workspace_report(config, tmp_path, resolution=4, trajectory=trajectory, figures=False)
    data = np.load(tmp_path / "workspace.npz")
    if trajectory:
        path = data["trajectory_q"][:, :3]
        centre = 0.5 * (path.min(axis=0) + path.max(axis=0))
    else:
        (_, _), (_, _), (low, high) = config.workspace_bounds
        centre = np.array([*robot.base_anchors[:, :2].mean(axis=0), 0.5 * (low + high)])
    fine = ws.grid_axes(config.workspace_bounds, workspace.SLICE_RESOLUTION)
    for plane, normal in (("xy", 2), ("xz", 1), ("yz", 0)):
        level = float(data[f"slice_{plane}_level"])
        assert level == pytest.approx(centre[normal], abs=1e-12), plane
        assert np.abs(data["xyz"[normal]] - level).min() > 0.01, plane  # a plane the grid has not
        some = np.arange(0, workspace.SLICE_RESOLUTION, 25)  # a 5 × 5 sample of the slice's points
        axes = [axis[some] for axis in fine]
        axes[normal] = np.array([level])
        expected = ws.wrench_feasible_workspace(robot, *axes, wrench_min=config.wrench_min,
                                                wrench_max=config.wrench_max).margin
        np.testing.assert_array_equal(data[f"slice_{plane}_margin"][np.ix_(some, some)],
                                      np.squeeze(expected, axis=normal))


def test_grid_in_chunks_reports_progress_and_matches_one_batch(configs, monkeypatch):
    robot = configs["default"].robot
    whole = ws.wrench_feasible_workspace(robot, resolution=7)
    monkeypatch.setattr(ws, "CHUNK_POSES", 50)
    seen = []
    chunked = ws.wrench_feasible_workspace(robot, resolution=7, progress=seen.append)
    np.testing.assert_array_equal(chunked.margin, whole.margin)
    assert len(seen) == -(-7**3 // 50) and seen == sorted(seen) and seen[-1] == 1.0


def test_default_bounds_are_never_empty():
    """Base anchors all in the plane x = 0: the grid still has an extent in x, so the
    command line never asks the user about bounds it cannot set."""
    a = np.array([[0.1, 0.1, 0], [-0.1, 0.1, 0], [-0.1, -0.1, 0], [0.1, -0.1, 0],
                  [0, 0.1, 0.1], [0, -0.1, 0.1]])
    b = np.array([[0, 1, 3], [0, -1, 3], [0, 2, 2], [0, -2, 2], [0, 1.5, 3.5], [0, -1.5, 3.5]])
    robot = CableRobot(a, b, [15.0, 1.25, 0.75, 2.0, 0.0, 0.0, 0.0])
    (x0, x1), (y0, y1), (z0, z1) = geometry.default_bounds(robot)
    assert x0 < 0 < x1 and y0 < y1 and z0 < z1
    assert all(axis.size == 3 for axis in ws.grid_axes(geometry.default_bounds(robot), 3))


# ------------------------------------------------------------ floor and methods
def test_the_floor_is_a_lower_limit_of_the_workspace(configs):
    """A pretension floor f is what the distribution may not go below: the workspace with it is
    the workspace of a robot whose lower limits are f, and smaller than without it."""
    robot = configs["suspended8"].robot
    floored = robot.replace(tension_floor=60.0)
    as_limit = robot.replace(tension_min=np.maximum(robot.tension_min, 60.0))
    with_floor = ws.wrench_feasible_workspace(floored, resolution=8)
    as_limit_margin = ws.wrench_feasible_workspace(as_limit, resolution=8).margin
    np.testing.assert_array_equal(with_floor.margin, as_limit_margin)
    assert 0 < with_floor.feasible.sum() < ws.wrench_feasible_workspace(robot, resolution=8).feasible.sum()


@pytest.mark.parametrize("name", ["suspended8", "constrained8"])
def test_a_complete_method_holds_the_weight_exactly_where_the_cables_can(configs, name):
    """qp and min-2-norm decide feasibility (module docstring of cablesim.tensions.distribute):
    they find tensions wherever the margin is positive and nowhere it is negative; Pott's
    closed form, not complete, finds them nowhere else."""
    robot = configs[name].robot
    for method in ("qp", "min-2-norm", "closed-form"):
        result = ws.wrench_feasible_workspace(robot, resolution=7, method=method)
        found = result.method_feasible
        assert found is not None and result.method == method
        clear = np.abs(result.margin) > BORDER_N
        assert not np.any(found & (result.margin < -BORDER_N)), method
        if method != "closed-form":
            np.testing.assert_array_equal(found[clear], result.feasible[clear], err_msg=method)
        summary = result.summary()
        assert summary["method"] == method and summary["method_feasible_fraction"] == found.mean()


def test_min_inf_norm_needs_the_lowest_peak_tension_of_every_method(configs):
    """min-inf-norm minimises the largest tension: at every point no other method's largest
    tension is lower (HiGHS's optimum, to its tolerance)."""
    robot = configs["constrained8"].robot
    peaks = {method: ws.wrench_feasible_workspace(robot, resolution=4, method=method).tension_peak
             for method in ("min-inf-norm", "closed-form", "qp", "min-2-norm", "min-1-norm")}
    lowest = peaks.pop("min-inf-norm")
    assert lowest is not None and np.isfinite(lowest).sum() > 10
    for method, peak in peaks.items():
        both = np.isfinite(lowest) & np.isfinite(peak)
        assert np.all(lowest[both] <= peak[both] * (1 + 1e-7) + 1e-7), method


def test_the_report_maps_the_methods_tensions(configs, tmp_path):
    summary = workspace.write_workspace_report(configs["suspended8"], tmp_path, resolution=5,
                                               trajectory=False, method="min-2-norm")
    assert summary["method"] == "min-2-norm" and "tensions_xy.png" in summary["figures"]
    assert (tmp_path / "tensions_xy.png").read_bytes()[:8] == PNG_SIGNATURE
    with np.load(tmp_path / "workspace.npz") as data:
        assert np.nanmax(data["tension_peak"]) == pytest.approx(summary["tension_peak_max_N"])
        assert data["slice_xy_tension_peak"].shape == (workspace.SLICE_RESOLUTION,) * 2
    default = workspace.write_workspace_report(configs["suspended8"], tmp_path / "own", resolution=4,
                                               trajectory=False, figures=False)
    assert default["method"] == configs["suspended8"].robot.tension_method


def test_an_unknown_method_is_refused_by_name(configs):
    with pytest.raises(ValueError, match="method must be one of exact, closed-form"):
        ws.wrench_feasible_workspace(configs["suspended8"].robot, resolution=2, method="lp")
    with pytest.raises(ValueError, match='"exact" needs exactly 6 cables'):
        ws.wrench_feasible_workspace(configs["suspended8"].robot, resolution=2, method="exact")
