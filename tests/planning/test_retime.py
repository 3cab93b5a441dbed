"""The time-optimal retimer (cablesim.planning.retime) against what does not come from it:
closed-form time-optimal profiles (bang-bang with a speed limit; a vertical line of a
suspended robot, its force bounds from SciPy's LP on a structure matrix written here), the
best uniform time scaling found by bisection with the tension distribution's own
feasibility (DAQP), and the C closed loop following the written trajectory."""

from __future__ import annotations

import inspect
import json
import math

import numpy as np
import pytest
from scipy.optimize import linprog

from cablesim.analysis.workspace import require_feasible_path
from cablesim.cli import main
from cablesim.control.laws import make_controller
from cablesim.io import robot_file
from cablesim.io.datafile import read_trajectory
from cablesim.model.trajectories import SampledTrajectory, Trajectory
from cablesim.planning.retime import (
    DURATION_STEP_S,
    PathConstraints,
    as_timed,
    geometric_path,
    path_constraints,
    retime,
    topp_ra,
    uniform_scaling,
)
from cablesim.sim.simulator import simulate
from cablesim.tensions.distribute import distribute_tensions_batch


@pytest.fixture(scope="module")
def default():
    return robot_file.load("default")


def vertical_line(z0: float, z1: float) -> np.ndarray:
    return np.array([[0.0, 0.0, z0, 0.0, 0.0, 0.0], [0.0, 0.0, z1, 0.0, 0.0, 0.0]])


# ------------------------------------------------------------------ closed forms
def test_bang_bang_with_a_speed_limit_is_the_closed_form_trapezoid(default):
    """|s̈| bounds A (accelerating), D (braking) and ṡ ≤ v: ṡ² = min(2 A s, v², 2 D (L − s)),
    at the grid (constant s̈ between grid points is exact for it) but for toppra's own margin, and the
    duration
    v/A + v/D + (L − v²/2A − v²/2D)/v up to the intervals where the profile switches."""
    count, A, D, v = 1001, 3.0, 1.5, 0.8
    path = geometric_path(default.robot, as_timed(vertical_line(0.6, 1.6), default.robot), 200)
    s = np.linspace(*path.path_interval, count)
    L = float(s[-1])
    assert L == pytest.approx(1.0)
    rows = PathConstraints(
        s=s, q=path(s), a=np.tile([1.0, -1.0], (count, 1)), b=np.zeros((count, 2)),
        c=np.tile([-A, -D], (count, 1)), x_max_winch=np.full(count, v**2),
        combinations=np.zeros((1, 5), dtype=np.intp), usable=np.ones((count, 2), dtype=bool))
    sd, sdd, times, _ = topp_ra(rows, path)
    exact = np.sqrt(np.minimum.reduce([2 * A * s, np.full(count, v**2), 2 * D * (L - s)]))
    # toppra's forward pass takes 1e-8 off ṡ² at each step (its TINY, to stay inside its sets).
    assert np.max(np.abs(sd**2 - exact**2)) <= 1e-8 * count
    assert sdd.max() == pytest.approx(A, rel=1e-5) and sdd.min() == pytest.approx(-D, rel=1e-5)
    duration = v / A + v / D + (L - v**2 / (2 * A) - v**2 / (2 * D)) / v
    assert times[-1] == pytest.approx(duration, rel=1e-3)


def structure_matrix_at_rest(robot, q):
    """K at an unrotated pose from the anchors (docs/model.md): unit vectors u_i from the
    platform anchor to the base anchor, moments a_i × u_i (body frame = world frame here)."""
    anchors = q[:3] + robot.platform_anchors
    u = robot.base_anchors - anchors
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    return np.vstack([u.T, np.cross(robot.platform_anchors, u).T])


def vertical_force_limit(robot, z: float) -> float:
    """The largest upward force on the unrotated platform at height z that cables within
    their limits can give with no other force or moment: max f, K u = f e_z, by HiGHS."""
    K = structure_matrix_at_rest(robot, np.array([0.0, 0.0, z]))
    e_z = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    cost = np.zeros(robot.n_cables + 1)
    cost[-1] = -1.0
    bounds = [*zip(robot.tension_lower, robot.tension_max, strict=True), (None, None)]
    solved = linprog(cost, A_eq=np.hstack([K, -e_z[:, None]]), b_eq=np.zeros(6), bounds=bounds,
                     method="highs")
    assert solved.status == 0
    return float(solved.x[-1])


def test_a_vertical_line_of_the_suspended_robot_is_the_closed_form_profile(default):
    """The default robot (centre of mass at the pose's point, cables from above, tensions ≥ 0)
    lifted straight up: the cables must give m (z̈ + g) e_z, so z̈ ≤ f(z)/m − g (f the LP's
    largest upward force, one bound) and z̈ ≥ −g (slack cables: free fall). The time-optimal
    ṡ² is min(2 ∫₀ˢ (f/m − g), 2 g (L − s)), the forward and backward extremals."""
    robot = default.robot
    assert not robot.has_pulleys and np.allclose(robot.center_of_mass, 0.0)
    q = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    assert np.allclose(structure_matrix_at_rest(robot, q), robot.newton_euler_structure_matrix(q))
    z0, z1, count = 0.5, 1.5, 401
    path = geometric_path(robot, as_timed(vertical_line(z0, z1), robot), 2 * count)
    s = np.linspace(*path.path_interval, count)
    m, g = robot.params[0], robot.gravity
    up = np.array([vertical_force_limit(robot, z0 + x) for x in s]) / m - g
    forward = 2 * np.concatenate([[0.0], np.cumsum(np.diff(s) * 0.5 * (up[1:] + up[:-1]))])
    optimal = np.sqrt(np.minimum(forward, 2 * g * (s[-1] - s)))
    sd, _, times, _ = topp_ra(path_constraints(robot, path, s), path)
    assert np.max(np.abs(sd - optimal)) < 2e-3 * optimal.max()
    # The time it takes, by the closed form's own quadrature, and through retime(): never faster
    # than the optimum, and slower only by the written motion's smoothing and reserve.
    dt = 2 * np.diff(s) / (optimal[1:] + optimal[:-1])
    assert times[-1] == pytest.approx(dt.sum(), rel=2e-3)
    planned = retime(robot, vertical_line(z0, z1), grid=count)
    assert dt.sum() * (1 - 2e-3) < planned.planned_duration < planned.duration < 1.05 * dt.sum()


# ------------------------------------------------------------------ the constraint rows
def held_by_lp(robot, K, wrench) -> bool:
    """Tensions within the limits exist for the wrench: HiGHS on K u = w, lower ≤ u ≤ upper."""
    bounds = list(zip(robot.tension_lower, robot.tension_max, strict=True))
    return linprog(np.zeros(robot.n_cables), A_eq=K, b_eq=wrench, bounds=bounds, method="highs").status == 0


@pytest.mark.parametrize("name", ["default", "suspended8"])
def test_the_rows_hold_exactly_the_motions_the_cables_can(name):
    """At points along the robot's path and random (s̈, ṡ²), the rows' verdict (every
    a s̈ + b ṡ² + c ≤ 0) is the LP's on the wrench the model asks for that motion,
    M (q' s̈ + q'' ṡ²) + c(q, q' ṡ) + g, away from the boundary (1e-6 of the limits)."""
    cfg = robot_file.load(name)
    robot = cfg.robot
    path = geometric_path(robot, cfg.trajectory, 400)
    s = np.linspace(*path.path_interval, 9)[1:-1]
    rows = path_constraints(robot, path, s)
    rng = np.random.default_rng(7)
    q, qs, qss = path(s), path(s, 1), path(s, 2)
    K = robot.newton_euler_structure_matrix(q)
    checked = held = 0
    for k in range(s.size):
        for sdd, x in zip(rng.uniform(-10.0, 10.0, 30), rng.uniform(0.0, 5.0, 30), strict=True):
            slack = float(np.max(rows.a[k] * sdd + rows.b[k] * x + rows.c[k]))
            if abs(slack) < 1e-6 * robot.tension_max.max():
                continue
            wrench = robot.newton_euler_wrench(q[k], qs[k] * math.sqrt(x), qs[k] * sdd + qss[k] * x)
            verdict = held_by_lp(robot, K[k], wrench)
            assert verdict == (slack <= 0), f"s = {s[k]:.4g}, s̈ = {sdd:.4g}, ṡ² = {x:.4g}: slack {slack:.4g}"
            checked, held = checked + 1, held + verdict
    assert checked > 180 and 10 < held < checked - 10, (checked, held)  # both verdicts are tried


def test_the_wrench_box_is_held_at_each_of_its_corners(default):
    """With a box of side forces the cables must also hold, the retimed motion is slower, and
    at its samples the LP finds tensions for the motion's wrench plus each corner of the box."""
    robot = default.robot
    box = np.array([4.0, 4.0, 0.0, 0.0, 0.0, 0.0])
    free = retime(robot, default.trajectory, grid=300)
    boxed = retime(robot, default.trajectory, grid=300, wrench_min=-box, wrench_max=box)
    assert boxed.duration > free.duration and boxed.margin_min_N >= 0
    times = np.linspace(0.0, boxed.duration, 61)
    q, qd, qdd = boxed.trajectory.evaluate(times)
    K = robot.newton_euler_structure_matrix(q)
    wrench = robot.newton_euler_wrench(q, qd, qdd)
    corners = [np.array([fx, fy, 0.0, 0.0, 0.0, 0.0]) for fx in (-4.0, 4.0) for fy in (-4.0, 4.0)]
    missed = [(k, corner.tolist()) for k in range(times.size) for corner in corners
              if not held_by_lp(robot, K[k], wrench[k] + corner)]
    assert not missed


# ------------------------------------------------------------------ the uniform baseline
class Slowed(Trajectory):
    """q(t / k): the trajectory at its own timing, k times slower."""

    def __init__(self, trajectory: Trajectory, k: float) -> None:
        self.trajectory, self.k, self.duration = trajectory, k, k * trajectory.duration

    def _evaluate(self, t):
        q, qd, qdd = self.trajectory.evaluate(t / self.k)
        return q, qd / self.k, qdd / self.k**2


def feasible_by_distribution(robot, trajectory: Trajectory, count: int) -> bool:
    """Tensions within the limits exist for M q̈ + c + g at ``count`` equal times: the qp's
    verdict (DAQP, the distribution cablesim runs)."""
    q, qd, qdd = trajectory.evaluate(np.linspace(0.0, trajectory.duration, count))
    found = distribute_tensions_batch(robot.newton_euler_structure_matrix(q),
                                      robot.newton_euler_wrench(q, qd, qdd), robot.tension_lower,
                                      robot.tension_max, method="qp")
    return bool(found.feasible.all())


def bisected_factor(robot, trajectory: Trajectory, count: int) -> float:
    low, high = 1e-3, 1.0
    while not feasible_by_distribution(robot, Slowed(trajectory, high), count):
        low, high = high, 2 * high
    while high - low > 1e-5 * high:
        middle = 0.5 * (low + high)
        low, high = (low, middle) if feasible_by_distribution(robot, Slowed(trajectory, middle), count) else (
            middle, high)
    return high


@pytest.mark.parametrize("name", ["default", "suspended8"])
def test_never_slower_than_the_best_uniform_time_scaling_found_by_bisection(name):
    cfg = robot_file.load(name)
    count = 1000
    k = bisected_factor(cfg.robot, cfg.trajectory, count)
    assert uniform_scaling(cfg.robot, cfg.trajectory, grid=count) == pytest.approx(k, rel=2e-5)
    planned = retime(cfg.robot, cfg.trajectory, grid=count)
    assert planned.uniform_factor == pytest.approx(k, rel=2e-5)
    assert planned.duration < k * cfg.trajectory.duration
    assert planned.margin_min_N >= 0.0


# ------------------------------------------------------------------ the C loop follows it
TENSION_TOLERANCE_N = 1e-6
"""How far a commanded tension may be past its limit: the C loop's solves, not the plan."""


@pytest.mark.compiler
@pytest.mark.parametrize("name", ["default", "suspended8", "cogiro"])
def test_inverse_dynamics_follows_the_retimed_path_within_the_tension_limits(name, tmp_path):
    """The file `cablesim retime` writes, read back as simulate reads it, passes simulate's own
    check, and the C loop under inverse dynamics from the true platform tracks it (1e-5 m,
    1e-4 rad) with tensions at every step (none infeasible) within the limits. The timing
    rides the limits, so the distribution must be complete there: the default robot's six
    cables have the one solution (exact); suspended8 and CoGiRo run the qp (the closed form
    is not complete, module docstring of cablesim.tensions.distribute)."""
    cfg = robot_file.load(name)
    robot = cfg.robot if cfg.robot.n_cables == 6 else cfg.robot.replace(tension_method="qp")
    out = tmp_path / "out"
    assert main(["retime", "--robot", name, "--out", str(out), "--no-figures"]) == 0
    trajectory = read_trajectory(out / "retimed.csv")
    require_feasible_path(robot, trajectory)
    law = make_controller("inverse-dynamics", robot, robot.params, cfg.gains)
    result = simulate(robot, law, trajectory)
    assert result.times[-1] == pytest.approx(trajectory.duration)
    assert result.feasible.all(), f"{np.count_nonzero(~result.feasible)} infeasible steps"
    assert np.all(result.tensions >= robot.tension_lower - TENSION_TOLERANCE_N)
    assert np.all(result.tensions <= robot.tension_max + TENSION_TOLERANCE_N)
    assert result.position_error.max() < 1e-5 and result.orientation_error.max() < 1e-4


# ------------------------------------------------------------------ the command
def test_the_command_warns_of_a_motion_faster_than_the_tracking_gains(tmp_path, capsys):
    """SEGESTA's 0.125 kg on 5 kN ratings may cross its path in 9 ms, far inside the 0.31 s
    period of its gains (kp = 400/s²): inverse dynamics from the 2 % mass error diverges on it.
    CoGiRo's timing is slower than its gains' period and gets no warning."""
    assert main(["retime", "--robot", "segesta", "--out", str(tmp_path / "s"), "--no-figures"]) == 0
    assert "less than the period 0.314 s" in capsys.readouterr().out
    retimed = read_trajectory(tmp_path / "s" / "retimed.csv")
    assert retimed.duration < 2 * math.pi / math.sqrt(400.0)
    assert main(["retime", "--robot", "cogiro", "--out", str(tmp_path / "c"), "--no-figures"]) == 0
    assert "period" not in capsys.readouterr().out


def test_the_command_writes_the_trajectory_the_figure_and_the_summary(tmp_path, capsys):
    out = tmp_path / "fast"
    options = ["--robot", "suspended8", "--cable-speed", "1.5", "--grid", "300", "--out", str(out)]
    assert main(["retime", *options]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["figures"] == ["velocity.png"] and (out / "velocity.png").stat().st_size > 10_000
    assert summary["speed_up_over_uniform_scaling"] > 1.0 and summary["within_limits"]
    assert summary["cable_speed_limit_m_s"] == 1.5
    assert summary["max_cable_speed_m_s"] <= 1.5
    cfg = robot_file.load("suspended8")
    trajectory = read_trajectory(out / "retimed.csv")
    assert trajectory.duration == pytest.approx(summary["duration_s"], rel=1e-12)
    require_feasible_path(cfg.robot, trajectory)
    assert "faster" in capsys.readouterr().out


def test_the_written_duration_is_whole_steps_of_simulate(default):
    """simulate needs its step to divide the duration: the written one is whole default steps."""
    step = inspect.signature(simulate).parameters["dt"].default
    assert DURATION_STEP_S == step
    planned = retime(default.robot, vertical_line(0.8, 1.2), grid=50)
    steps = planned.duration / step
    assert abs(steps - round(steps)) < 1e-9 * steps


def test_progress_is_reported_to_the_end(default):
    heard: list[float] = []
    retime(default.robot, vertical_line(0.8, 1.2), grid=50, progress=heard.append)
    assert heard == sorted(heard) and heard[-1] == 1.0 and len(heard) >= 3


# ------------------------------------------------------------------ bad input
def test_a_path_outside_the_static_workspace_is_refused_where_it_leaves(default):
    # Above the base anchors (z = 3 m): no cable can pull the platform up there.
    with pytest.raises(ValueError, match=r"infeasible at rest.*static workspace"):
        retime(default.robot, vertical_line(1.0, 3.5))


def test_a_path_that_never_moves_is_refused(default, tmp_path):
    still = np.tile([0.0, 0.0, 1.0, 0.0, 0.0, 0.0], (2, 1))
    with pytest.raises(ValueError, match=r"waypoints\[1\] repeats waypoints\[0\]"):
        retime(default.robot, still)
    held = SampledTrajectory(np.array([0.0, 1.0, 2.0]), np.tile(still[0], (3, 1)))
    with pytest.raises(ValueError, match="never moves"):
        retime(default.robot, held)


def test_a_trajectory_file_without_the_pose_columns_is_refused(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("t,x,y,z\n0,0,0,1\n1,0,0,1.1\n")
    assert main(["retime", "--trajectory", str(bad), "--out", str(tmp_path / "out")]) == 2
    error = capsys.readouterr().err
    assert "theta1" in error and str(bad) in error
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("options, message", [
    ({"grid": 5}, "grid must be a whole number of points from 10"),
    ({"samples": 2.5}, "samples must be a whole number"),
    ({"cable_speed": 0.0}, "cable_speed must be a positive winch speed"),
    ({"cable_speed": math.nan}, "cable_speed must be a positive winch speed"),
])
def test_bad_options_are_named(default, options, message):
    with pytest.raises(ValueError, match=message):
        retime(default.robot, vertical_line(0.8, 1.2), **options)
