"""Workspace kinds against independent answers: a closure boundary derived by hand, two
cables made to cross at a computed pose, a cable through the platform by hand, linprog for
the static and closure conditions, a brute-force loop for the orientation workspace, a
first failure in closed form along a circle; every kind on the built-in robots, and bad
values refused by name."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.optimize import linprog

import cablesim
from cablesim.analysis import kinds
from cablesim.analysis.kinds import ConvexShape, KindSettings
from cablesim.cli import main
from cablesim.io import robot_file
from cablesim.model import geometry
from cablesim.model.robot import CableRobot
from cablesim.model.trajectories import Circle
from cablesim.report import kinds as report

PLATFORM = [15.0, 1.25, 0.75, 2.0, 0.0, 0.0, 0.0]
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
BUILT_IN = ("default", "cogiro", "ipanema2", "segesta", "suspended8", "constrained8")

# ----------------------------------------------------------------- the mirror robot
# Four planar cables, each doubled by its mirror image in the plane z = 0: base anchors
# (b_x, b_y, ±H), platform anchors (a_x, a_y, ±C). At a pose in that plane with Θ = 0 the pair
# (t, t') pulls in the plane with s = t + t' ≥ 0 and out of it with δ = t − t', |δ| ≤ s:
# K = [[P, 0], [0, O]] in the coordinates (s, δ), P the planar wrenches (f_x, f_y, m_z) and O
# the out-of-plane ones (f_z, m_x, m_y). Any wrench is reached (s from P's positive span plus a
# positive null vector large enough that s ≥ |δ|) exactly when P positively spans R³ and O has
# rank 3. P is 3 × 4: it positively spans R³ when its null vector, the signed minors
# (−1)^j det P_{−j}, has all four of one strict sign. With base corners (±S, ±S) and platform
# anchors (A, A), (−A, A), (−A, 0), (A, 0) the minors factor by hand into
#     −2AS(S + y)(S − A + x),  2AS(S + y)(x − (S − A)),
#     −2AS(x − (S − A))(y − (S − A)),  2AS(x + S − A)(y − (S − A)),
# all negative exactly inside the rectangle |x| < S − A, −S < y < S − A.
S, A, H, C = 2.0, 0.5, 1.5, 0.2
BASE_XY = [(S, S), (-S, S), (-S, -S), (S, -S)]
ANCHOR_XY = [(A, A), (-A, A), (-A, 0.0), (A, 0.0)]


def mirror_robot() -> CableRobot:
    platform, base = [], []
    for (bx, by), (ax, ay) in zip(BASE_XY, ANCHOR_XY, strict=True):
        for side in (1.0, -1.0):
            platform.append([ax, ay, side * C])
            base.append([bx, by, side * H])
    return CableRobot(platform, base, PLATFORM, name="mirror")


def planar_minors(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The signed minors (−1)^j det P_{−j} of the planar wrenches, in closed form (above)."""
    k = 2 * A * S
    return np.array([-k * (S + y) * (S - A + x), k * (S + y) * (x - (S - A)),
                     -k * (x - (S - A)) * (y - (S - A)), k * (x + S - A) * (y - (S - A))])


def test_the_closed_form_minors_are_those_of_the_planar_wrenches():
    """The hand factorisation against determinants of the planar columns built from the
    anchors (no code under test)."""
    rng = np.random.default_rng(3)
    for x, y in rng.uniform(-1.9, 1.9, (20, 2)):
        columns = []
        for (bx, by), (ax, ay) in zip(BASE_XY, ANCHOR_XY, strict=True):
            dx, dy = bx - x - ax, by - y - ay
            columns.append([dx, dy, ax * dy - ay * dx])
        P = np.array(columns).T
        minors = [(-1) ** j * np.linalg.det(np.delete(P, j, axis=1)) for j in range(4)]
        np.testing.assert_allclose(minors, planar_minors(np.array(x), np.array(y)), rtol=1e-10, atol=1e-12)


def test_closure_of_the_mirror_robot_is_the_rectangle_derived_by_hand():
    robot = mirror_robot()
    axis = np.linspace(-1.95, 1.95, 40)  # no point on the boundary lines ±1.5, 1.5
    result = kinds.kind_workspace(robot, "closure", x=axis, y=axis, z=[0.0])
    X, Y = np.meshgrid(axis, axis, indexing="ij")
    inside = (np.abs(X) < S - A) & (Y < S - A) & (Y > -S)
    minors = planar_minors(X, Y)
    assert np.array_equal(np.all(minors < 0, axis=0), inside)  # the factorisation's reading
    # O's rank, independently: the out-of-plane wrenches of the upper cables.
    for x, y in zip(X[inside], Y[inside], strict=True):
        d = np.array([[bx - x - ax, by - y - ay, H - C]
                      for (bx, by), (ax, ay) in zip(BASE_XY, ANCHOR_XY, strict=True)])
        a = np.array([[ax, ay, C] for ax, ay in ANCHOR_XY])
        out_of_plane = np.column_stack([d[:, 2], a[:, 1] * d[:, 2] - C * d[:, 1],
                                        C * d[:, 0] - a[:, 0] * d[:, 2]])  # f_z, m_x, m_y per unit δ
        assert np.linalg.svd(out_of_plane, compute_uv=False)[-1] > 1e-3
    held = result.held[:, :, 0]
    assert held.sum() == inside.sum() > 500
    assert np.array_equal(held, inside)
    assert np.all(result.value[:, :, 0][inside] > 0)


@pytest.mark.parametrize("line, boundary", [("x", S - A), ("y", S - A), ("-x", -(S - A))])
def test_the_closure_degree_changes_sign_on_the_boundary_derived_by_hand(line, boundary):
    robot = mirror_robot()

    def degree(s: float) -> float:
        q = {"x": [s, 0.3, 0, 0, 0, 0], "y": [-0.4, s, 0, 0, 0, 0], "-x": [s, -0.7, 0, 0, 0, 0]}[line]
        return float(kinds.closure_degree(robot, np.array([q]))[0][0])

    inner, outer = (0.0, 1.9) if line != "-x" else (0.0, -1.9)
    assert degree(inner) > 0 and degree(outer) <= 1e-12
    for _ in range(60):
        middle = 0.5 * (inner + outer)
        inner, outer = (middle, outer) if degree(middle) > 1e-12 else (inner, middle)
    assert abs(inner - boundary) < 1e-9


def lp_closure_level(K: np.ndarray) -> float:
    """How clearly K positively spans R⁶, by linprog and SVD, apart from hyperplane shifting:
    the largest t with K u = 0, Σu = 1, u ≥ t (u of any sign; > 0: a strictly positive null
    vector), −1 where no null vector sums to 1 or K has rank < 6 (SVD). Closure iff > 0."""
    if np.linalg.svd(K, compute_uv=False)[-1] < 1e-9:
        return -1.0
    n = K.shape[1]
    cost = np.r_[np.zeros(n), -1.0]
    A_ub = np.hstack([-np.eye(n), np.ones((n, 1))])  # t − u ≤ 0
    A_eq = np.vstack([np.hstack([K, np.zeros((6, 1))]), np.r_[np.ones(n), 0.0]])
    result = linprog(cost, A_ub=A_ub, b_ub=np.zeros(n), A_eq=A_eq, b_eq=np.r_[np.zeros(6), 1.0],
                     bounds=[(None, None)] * (n + 1), method="highs")
    return float(-result.fun) if result.status == 0 else -1.0


def lp_closure(K: np.ndarray) -> bool | None:
    """Closure by :func:`lp_closure_level`; None within 1e-6 of the border (either is right)."""
    level = lp_closure_level(K)
    return None if abs(level) < 1e-6 else level > 0


@pytest.mark.parametrize("name", ["ipanema2", "constrained8", "segesta", "suspended8"])
def test_closure_agrees_with_linprog_at_random_poses(name):
    robot = cablesim.load_robot(name)
    rng = np.random.default_rng(11)
    box = np.array(geometry.default_bounds(robot))
    poses = np.column_stack([rng.uniform(box[:, 0], box[:, 1], (150, 3)), rng.uniform(-0.3, 0.3, (150, 3))])
    degree, held = kinds.closure_degree(robot, poses)
    K = robot.newton_euler_structure_matrix(poses)
    expected = [lp_closure(k) for k in K]
    decided = np.array([e is not None for e in expected])
    assert decided.sum() > 140  # nearly every pose is clear of the border
    assert np.array_equal(held[decided], np.array(expected, dtype=bool)[decided])
    assert np.all(degree[held] > 0) and np.all(np.abs(degree[decided & ~held]) < 1e-12)  # 0 on Z₁'s border
    count = sum(bool(e) for e in expected)
    assert (10 < count < 140) if name != "suspended8" else count == 0  # nothing pulls a suspended one down


# ----------------------------------------------------------------- static
def lp_holds(robot: CableRobot, q: np.ndarray) -> bool:
    bounds = [(lo, None if math.isinf(up) else up)
              for lo, up in zip(robot.tension_lower, robot.tension_max, strict=True)]
    result = linprog(np.zeros(robot.n_cables), A_eq=robot.structure_matrix(q), b_eq=robot.gravity_vector(q),
                     bounds=bounds, method="highs")
    return result.status == 0


@pytest.mark.parametrize("name", ["constrained8", "segesta", "suspended8", "default"])
def test_static_agrees_with_linprog_at_random_poses(name):
    robot = cablesim.load_robot(name)
    rng = np.random.default_rng(5)
    box = np.array(geometry.default_bounds(robot))
    poses = np.column_stack([rng.uniform(box[:, 0], box[:, 1], (120, 3)), rng.uniform(-0.2, 0.2, (120, 3))])
    margin, held = kinds.static_margin(robot, poses)
    expected = np.array([lp_holds(robot, q) for q in poses])
    assert not np.any(held & ~expected)  # what the method holds, the limits allow
    capacity = kinds.evaluate(robot, "wrench-feasible", poses)[0]
    clear = np.abs(capacity) > 1e-6
    if robot.tension_method in ("qp", "min-2-norm", "exact"):  # complete: the same set
        assert np.array_equal(held[clear], expected[clear])
    assert 5 < expected.sum() < 120
    # The margin: the least distance of the method's tensions to their limits, recomputed.
    for q, value, ok in zip(poses[:20], margin[:20], held[:20], strict=True):
        result = cablesim.distribute_tensions(robot.structure_matrix(q), robot.gravity_vector(q),
                                              robot.tension_min, robot.tension_max,
                                              method=robot.tension_method, floor=robot.tension_floor)
        assert ok == result.feasible
        if ok:
            u = result.tensions
            assert value == pytest.approx(min((u - robot.tension_lower).min(), (robot.tension_max - u).min()),
                                          abs=1e-9)
        else:
            assert value == -math.inf


# ----------------------------------------------------------------- interference
def segment_distance_oracle(p0, p1, q0, q1) -> float:
    """min over (s, t) ∈ [0, 1]² of |p0 + s d1 − q0 − t d2|: the interior stationary point if
    it lies in the square, else the best of the four edges (each a 1-D convex problem solved
    by clamping), written apart from Ericson's algorithm."""
    d1, d2, r = p1 - p0, q1 - q0, p0 - q0
    candidates = []

    def distance(s, t):
        return float(np.linalg.norm(r + s * d1 - t * d2))

    M = np.array([[d1 @ d1, -(d1 @ d2)], [-(d1 @ d2), d2 @ d2]])
    if abs(np.linalg.det(M)) > 1e-14:
        s, t = np.linalg.solve(M, [-(d1 @ r), d2 @ r])
        if 0 <= s <= 1 and 0 <= t <= 1:
            candidates.append(distance(s, t))
    for s in (0.0, 1.0):
        t = np.clip((d2 @ (r + s * d1)) / (d2 @ d2), 0, 1)
        candidates.append(distance(s, t))
    for t in (0.0, 1.0):
        s = np.clip(-(d1 @ (r - t * d2)) / (d1 @ d1), 0, 1) if d1 @ d1 > 0 else 0.0  # a point
        candidates.append(distance(s, t))
    return min(candidates)


def test_segment_distances_agree_with_an_independent_minimisation():
    rng = np.random.default_rng(7)
    points = rng.normal(size=(400, 4, 3))
    points[:50, 3] = points[:50, 2] + 0.7 * (points[:50, 1] - points[:50, 0])  # parallel pairs
    points[50:60, 1] = points[50:60, 0]  # a point against a segment
    got = kinds.segment_distances(points[:, 0], points[:, 1], points[:, 2], points[:, 3])
    expected = [segment_distance_oracle(*p) for p in points]
    np.testing.assert_allclose(got, expected, rtol=1e-10, atol=1e-12)


CROSSING_POSE = np.array([0.1, -0.2, 1.2, 0.1, -0.05, 0.2])


def crossing_robot() -> tuple[CableRobot, np.ndarray]:
    """constrained8 with its first two cables re-anchored at the base so that their segments
    meet at X at CROSSING_POSE: b = A + λ (X − A) with λ > 1 puts X inside each segment."""
    base = cablesim.load_robot("constrained8")
    q = CROSSING_POSE
    rotation = base.rotation_matrix(q)
    anchors = q[:3] + base.platform_anchors @ rotation.T
    crossing = q[:3] + np.array([0.05, 0.7, 0.9])
    b = base.base_anchors.copy()
    b[0] = anchors[0] + 3.0 * (crossing - anchors[0])
    b[1] = anchors[1] + 2.5 * (crossing - anchors[1])
    return base.replace(base_anchors=b), crossing


def test_two_cables_made_to_cross_are_zero_apart_there_and_apart_nearby():
    robot, crossing = crossing_robot()
    distances, i, j = kinds.cable_distances(robot, CROSSING_POSE[None])
    pair = int(np.flatnonzero((i == 0) & (j == 1))[0])
    assert distances[0, pair] < 1e-12
    clearance, free = kinds.interference_clearance(robot, CROSSING_POSE[None])
    assert not free[0] and clearance[0] == pytest.approx(-kinds.DEFAULT_CABLE_DIAMETER_M, abs=1e-12)
    rng = np.random.default_rng(2)
    nearby = CROSSING_POSE + rng.normal(scale=[0.02, 0.02, 0.02, 0.01, 0.01, 0.01], size=(30, 6))
    got = kinds.cable_distances(robot, nearby)[0][:, pair]
    A = nearby[:, None, :3] + np.einsum("kij,nj->kni", robot.rotation_matrix(nearby), robot.platform_anchors)
    b = robot.base_anchors
    expected = [segment_distance_oracle(a[0], b[0], a[1], b[1]) for a in A]
    np.testing.assert_allclose(got, expected, rtol=1e-10, atol=1e-14)
    assert np.all(got > 0) and got.max() > kinds.DEFAULT_CABLE_DIAMETER_M  # apart, some free of each other


CUBE = [[sx * 0.25, sy * 0.25, sz * 0.2] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]


def test_a_cable_through_the_platform_by_hand():
    """constrained8's platform is the box of its anchors. Cable 0, from the corner (0.25, 0.25,
    −0.2) re-anchored to the base point (−2, −2, 3), runs into the box: at q = (0, 0, 1.5) its
    direction is d = (−2.25, −2.25, 1.7) and it leaves through x = −0.25 (and y = −0.25) at
    t = 0.5/2.25, before the top z = 0.2 at t = 0.4/1.7: 0.5/2.25·|d| of it inside."""
    base = cablesim.load_robot("constrained8")
    b = base.base_anchors.copy()
    b[0] = [-2.0, -2.0, 3.0]
    robot = base.replace(base_anchors=b)
    shape = ConvexShape(CUBE)
    q = np.array([[0.0, 0.0, 1.5, 0.0, 0.0, 0.0]])
    inside = kinds.platform_penetration(robot, q, shape)[0]
    d = np.array([-2.25, -2.25, 1.7])
    assert inside[0] == pytest.approx(0.5 / 2.25 * np.linalg.norm(d), rel=1e-12)
    assert np.all(inside[1:] == 0)  # the others leave their corners outwards
    clearance, free = kinds.interference_clearance(robot, q, 0.0, shape)
    assert not free[0] and clearance[0] == pytest.approx(-inside[0], rel=1e-12)
    # The robot as built: no cable through its box at the middle of its frame.
    assert np.all(kinds.platform_penetration(base, q, shape) == 0)


def test_the_platform_shape_refuses_flat_vertices_and_anchors_inside():
    with pytest.raises(ValueError, match="platform.shape: the vertices span no volume"):
        ConvexShape([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], "platform.shape")
    with pytest.raises(ValueError, match="at least 4 vertices"):
        ConvexShape([[0, 0, 0], [1, 0, 0], [0, 1, 0]])
    problem = ConvexShape(CUBE).anchors_problem(np.array([[0.0, 0.0, 0.0]]), ["cables[0].platform_anchor"])
    assert problem is not None and problem.startswith("cables[0].platform_anchor lies 0.2 m inside")


# ----------------------------------------------------------------- robot-file fields
def edited(name: str, before: str, after: str) -> str:
    text = robot_file.builtin_text(name)
    assert before in text
    return text.replace(before, after, 1)


def test_a_robot_file_gives_the_cable_diameter_and_the_platform_shape():
    text = edited("constrained8", "[platform]", "[platform]\nshape = " + json.dumps(CUBE) + "\n#")
    text = text.replace("[tensions]", "[all_cables]\ndiameter = 0.006\n\n[tensions]", 1)
    cfg = robot_file.loads(text)
    assert cfg.cable_diameter == 0.006 and cfg.platform_shape is not None
    assert cfg.platform_shape.volume == pytest.approx(0.5 * 0.5 * 0.4)
    assert robot_file.loads(robot_file.dump(cfg)) == cfg
    assert robot_file.load("constrained8").cable_diameter == kinds.DEFAULT_CABLE_DIAMETER_M


@pytest.mark.parametrize("table, message", [
    ("[all_cables]\ndiameter = -0.001\n", "all_cables.diameter must be in [0, 1] m, got -0.001 m"),
    ("[all_cables]\ndiameter = 0.5\n", "all_cables.diameter: 0.5 m is more than the 0.4 m between "
                                       "cables[0].platform_anchor and cables[5].platform_anchor: cables "
                                       "this thick would touch at every pose"),
    ("[all_cables]\ndiameter = \"thin\"\n", "all_cables.diameter: expected a number"),
])
def test_a_bad_cable_diameter_is_refused_by_name(table, message):
    text = edited("constrained8", "[tensions]", table + "\n[tensions]")
    with pytest.raises(robot_file.RobotFileError) as error:
        robot_file.loads(text)
    assert message in str(error.value)


@pytest.mark.parametrize("shape, message", [
    ("[[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]]", "platform.shape: the vertices span no volume"),
    ("[[0, 0], [1, 0]]", "platform.shape: expected a list of vertices [x, y, z]"),
    ("[[-0.1, -0.1, -0.1], [0.1, -0.1, -0.1], [0, 0.1, -0.1], [0, 0, 0.1]]",
     "platform.shape: cables[0].platform_anchor lies"),
])
def test_a_bad_platform_shape_is_refused_by_name(shape, message):
    text = edited("constrained8", "[platform]", f"[platform]\nshape = {shape}\n#")
    if "lies" in message:  # an anchor at the origin, inside the tetrahedron
        text = text.replace("platform_anchor = [0.25, 0.25, -0.2]", "platform_anchor = [0.0, 0.0, -0.05]", 1)
    with pytest.raises(robot_file.RobotFileError) as error:
        robot_file.loads(text)
    assert message in str(error.value)


# ----------------------------------------------------------------- orientations
def test_the_orientation_workspace_matches_a_brute_force_loop():
    """Each orientation checked alone: wrench-feasible by linprog, closure by linprog and SVD,
    interference by the segment oracle."""
    robot = cablesim.load_robot("ipanema2")
    position = np.array([0.5, -0.3, 3.0])
    theta1, theta2, theta3 = kinds.orientation_axes(math.radians(40), math.radians(40), 7, 3)
    settings = KindSettings(cable_diameter=0.03)
    results = {kind: kinds.orientation_workspace(robot, position, kind, theta1, theta2, theta3, settings)
               for kind in ("wrench-feasible", "closure", "interference")}
    for i, a in enumerate(theta1):
        for j, b in enumerate(theta2):
            for k, c in enumerate(theta3):
                q = np.array([*position, a, b, c])
                K = robot.newton_euler_structure_matrix(q)
                margin = results["wrench-feasible"].value[i, j, k]
                if abs(margin) > 1e-6:
                    expected = lp_holds(robot, q)
                    assert results["wrench-feasible"].held[i, j, k] == expected
                closure = lp_closure(K)
                if closure is not None:
                    assert results["closure"].held[i, j, k] == closure
                ends = q[:3] + robot.platform_anchors @ robot.rotation_matrix(q).T
                pairs = zip(*kinds.cable_pairs(robot), strict=True)
                nearest = min(segment_distance_oracle(ends[m], robot.base_anchors[m], ends[n],
                                                      robot.base_anchors[n]) for m, n in pairs)
                assert results["interference"].value[i, j, k] == pytest.approx(nearest - 0.03, abs=1e-12)
    for result in results.values():
        assert 0 < result.held.mean() <= 1
    assert not results["interference"].held.all()  # the thick cables touch at some tilts


def test_orientation_grids_refuse_bad_angles():
    with pytest.raises(ValueError, match=r"tilt must be in \(0, 1.55334"):
        kinds.orientation_axes(math.radians(95), 0.0)
    with pytest.raises(ValueError, match="spin must be in"):
        kinds.orientation_axes(0.3, -0.1)
    with pytest.raises(ValueError, match="resolution must be an integer from 2"):
        kinds.orientation_axes(0.3, 0.1, resolution=1)
    robot = cablesim.load_robot("default")
    with pytest.raises(ValueError, match="theta2 reaches 90°"):
        kinds.orientation_workspace(robot, [0, 0, 1], "closure", [0.0], [0.0, math.pi / 2], [0.0])


# ----------------------------------------------------------------- first failure
def test_the_first_failure_along_a_circle_is_where_it_leaves_the_rectangle():
    """Circle of radius 1.6 about (−0.5, 0, 0): y = 1.6 sin ωt reaches the closure boundary
    y = S − A = 1.5 at ωt = asin(1.5/1.6), with |x| < 1.5 there (closed form)."""
    robot = mirror_robot()
    period = 8.0
    circle = Circle((-0.5, 0.0, 0.0), 1.6, period, period)
    rows = {f.condition: f for f in kinds.first_failures(robot, circle, KindSettings(cable_diameter=0.0))}
    expected = math.asin(1.5 / 1.6) / (2 * math.pi / period)
    assert rows["closure"].time == pytest.approx(expected, abs=1e-8)  # CLOSURE_RTOL moves it ~1e-10 s
    assert rows["closure"].pose is not None and rows["closure"].pose[1] == pytest.approx(1.5, abs=1e-8)
    assert rows["closure"].detail.startswith("the cables' wrenches")
    table = report.first_failure_table(list(rows.values()))
    assert table.splitlines()[0].startswith("condition,time_s,x_m") and len(table.splitlines()) == 6


def test_a_robot_whose_cables_cross_fails_interference_at_the_first_sample():
    """constrained8's crossed pairs (cables 2, 3 and 4, 5 run between parallel lines of anchors)
    are the diagonals of a trapezoid: they meet at every pose, which the check reports."""
    cfg = cablesim.load("constrained8")
    rows = {f.condition: f for f in kinds.first_failures(cfg.robot, cfg.trajectory, cfg.kind_settings())}
    assert rows["interference"].time == 0.0
    assert "cables 2 and 3" in rows["interference"].detail or "cables 4 and 5" in rows["interference"].detail
    assert rows["wrench-feasible"].time is None and rows["static"].time is None


# ----------------------------------------------------------------- the built-in robots
@pytest.mark.parametrize("name", BUILT_IN)
def test_every_kind_on_the_built_in_robots(name):
    cfg = cablesim.load(name)
    robot = cfg.robot
    settings = cfg.kind_settings()
    summaries = {kind: kinds.kind_workspace(robot, kind, settings=settings, resolution=5,
                                            bounds=cfg.workspace_bounds).summary() for kind in kinds.KINDS}
    for summary in summaries.values():
        assert summary["grid_points"] == 125 and 0 <= summary["held_fraction"] <= 1
    # The weight held by the robot's own method is never more than the limits allow.
    assert summaries["static"]["held_fraction"] <= summaries["wrench-feasible"]["held_fraction"] + 1e-12
    suspended = robot.base_anchors[:, 2].min() > 0.5 * robot.base_anchors[:, 2].max()
    if suspended:
        assert summaries["closure"]["held_fraction"] == 0  # nothing pulls the platform down
    centre = cfg.trajectory.evaluate(np.array([0.0]))[0][0, :3]
    axes = kinds.orientation_axes(math.radians(20), math.radians(20), 5, 3)
    orientation = kinds.orientation_workspace(robot, centre, "wrench-feasible", *axes, settings)
    level = np.r_[centre, 0.0, 0.0, 0.0][None]
    assert orientation.held[2, 2, 1] == kinds.evaluate(robot, "wrench-feasible", level, settings)[1][0]
    rows = kinds.first_failures(robot, cfg.trajectory, settings)
    assert [r.condition for r in rows] == list(kinds.TRAJECTORY_CONDITIONS)


def test_kinds_refuse_bad_values_by_name():
    robot = cablesim.load_robot("suspended8")
    with pytest.raises(ValueError, match="kind must be one of wrench-feasible, closure, static, "
                                         "interference, got 'closed'"):
        kinds.kind_workspace(robot, "closed")
    with pytest.raises(ValueError, match=r"cable_diameter must be in \[0, 1e\+06\] m, got -0.01"):
        KindSettings(cable_diameter=-0.01)
    with pytest.raises(ValueError, match='method "exact" needs exactly 6 cables'):
        kinds.kind_workspace(robot, "static", settings=KindSettings(method="exact"), resolution=2)
    with pytest.raises(ValueError, match="conditions must be among"):
        kinds.first_failures(robot, cablesim.load("suspended8").trajectory, conditions=["feasible"])


# ----------------------------------------------------------------- the command and its figures
@pytest.mark.parametrize("kind", ["closure", "static", "interference"])
def test_the_workspace_command_maps_each_kind(tmp_path, kind):
    out = tmp_path / kind
    assert main(["workspace", "--robot", "ipanema2", "--kind", kind, "--resolution", "5", "--trajectory",
                 "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["kind"] == kind and summary["grid_points"] == 125
    assert [row["condition"] for row in summary["first_failure"]] == list(kinds.TRAJECTORY_CONDITIONS)
    assert (out / "first_failure.csv").read_text().startswith("condition,time_s")
    assert summary["figures"] == [f"{kind}_xy.png", f"{kind}_xz.png", f"{kind}_yz.png"]
    for name in summary["figures"]:
        assert (out / name).read_bytes()[:8] == PNG_SIGNATURE
    data = np.load(out / f"{kind}.npz")
    assert data["value"].shape == (5, 5, 5) and data["held"].dtype == bool


def test_the_workspace_command_draws_the_orientation_workspace(tmp_path):
    out = tmp_path / "o"
    assert main(["workspace", "--robot", "cogiro", "--kind", "orientation", "--condition", "static",
                 "--resolution", "9", "--spins", "3", "--tilt", "25", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["orientations"] == 9 * 9 * 3 and summary["kind"] == "static"
    assert (out / "orientation.png").read_bytes()[:8] == PNG_SIGNATURE


@pytest.mark.parametrize("arguments, message", [
    (["--kind", "closed"], "--kind 'closed' is no workspace kind: did you mean 'closure'?"),
    (["--kind", "orientation", "--condition", "statics"],
     "--condition 'statics' is no condition: did you mean 'static'?"),
    (["--kind", "orientation", "--tilt", "95"], "--tilt must be in (0, 89] degrees"),
    (["--kind", "orientation", "--spin", "-1"], "--spin must be in [0, 180] degrees, got -1"),
    (["--kind", "orientation", "--position", "0,1"], "--position must be 3 comma-separated"),
    (["--kind", "orientation", "--spins", "0"], "--spins must be 1 to 12 panels, got 0"),
    (["--kind", "interference", "--resolution", "1"], "--resolution must be at least 2 grid points"),
])
def test_the_workspace_command_refuses_bad_kind_options(tmp_path, capsys, arguments, message):
    assert main(["workspace", *arguments, "--out", str(tmp_path / "ws")]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "ws").exists()


def test_the_default_workspace_command_adds_the_first_failures_with_a_trajectory(tmp_path, capsys):
    out = tmp_path / "ws"
    assert main(["workspace", "--resolution", "4", "--trajectory", "--no-figures", "--out", str(out)]) == 0
    assert "feasible_fraction" in json.loads((out / "summary.json").read_text())  # today's summary
    table = (out / "first_failure.csv").read_text()
    assert "interference" in table and "condition,time_s" in capsys.readouterr().out


def test_the_workspace_command_follows_a_trajectory_file(tmp_path):
    """A straight run along x at z = 3.5 m out of IPAnema 2's closure (about x = 3.2 m there):
    the first failure read back from first_failure.csv holds just before and not at its time."""
    from cablesim.io import datafile

    times = np.linspace(0.0, 4.0, 5)
    poses = np.zeros((5, 6))
    poses[:, 0], poses[:, 2] = np.linspace(0.0, 3.9, 5), 3.5
    path = datafile.write_run(tmp_path / "line.csv", datafile.Run(t=times, poses=poses))
    out = tmp_path / "ws"
    assert main(["workspace", "--robot", "ipanema2", "--kind", "closure", "--resolution", "3", "--no-figures",
                 "--trajectory", str(path), "--out", str(out)]) == 0
    rows = {row["condition"]: row for row in json.loads((out / "summary.json").read_text())["first_failure"]}
    when = rows["closure"]["time_s"]
    assert 0 < when < 4 and 3.0 < rows["closure"]["x_m"] < 3.5
    trajectory = datafile.read_trajectory(path)
    robot = cablesim.load_robot("ipanema2")
    before, at = (trajectory.evaluate(np.array([t]))[0] for t in (when - 1e-6, when))
    assert kinds.closure_degree(robot, before)[1][0] and not kinds.closure_degree(robot, at)[1][0]


def test_the_first_failure_names_the_cable_through_the_platform():
    """The re-anchored cable 0 of the hand-made case above runs through the box from the start;
    with lines of no diameter the crossed pairs of constrained8 only touch, which is allowed."""
    base = cablesim.load_robot("constrained8")
    b = base.base_anchors.copy()
    b[0] = [-2.0, -2.0, 3.0]
    robot = base.replace(base_anchors=b)
    circle = Circle((0.0, 0.0, 1.5), 0.1, 4.0, 4.0)
    settings = KindSettings(cable_diameter=0.0, platform_shape=ConvexShape(CUBE))
    (row,) = kinds.first_failures(robot, circle, settings, conditions=["interference"])
    assert row.time == 0.0 and row.detail.startswith("cable 0 runs") and "through the platform" in row.detail
    assert row.value is not None and row.value < -0.3  # about 0.2222·|d| of cable inside
