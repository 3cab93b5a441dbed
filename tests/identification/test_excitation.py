"""Trajectories from files (waypoints or sampled tables) and the designed excitation."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from cablesim import load
from cablesim.analysis.workspace import require_feasible_path, trajectory_margins
from cablesim.cli import main
from cablesim.identification import excitation
from cablesim.identification.excitation import FourierTrajectory, design_excitation, scaled_regressor
from cablesim.io import datafile
from cablesim.io import robot_file as config
from cablesim.io.datafile import read_trajectory
from cablesim.model.geometry import default_bounds
from cablesim.model.trajectories import PaperTrajectory, SampledTrajectory

WAYPOINTS_T = np.array([0.0, 1.0, 2.5, 4.0])
WAYPOINTS_Q = np.array([[0.0, 0.0, 1.0, 0.0, 0.0, 0.0], [0.2, -0.1, 1.1, 0.05, 0.0, 0.1],
                        [0.1, 0.2, 0.9, -0.05, 0.08, 3.1], [0.0, 0.0, 1.0, 0.0, 0.0, -3.0]])


def finite_difference(trajectory, t, h=1e-5):
    (qm, qdm, _), (qp, qdp, _) = trajectory.evaluate(t - h), trajectory.evaluate(t + h)
    return (qp - qm) / (2 * h), (qdp - qdm) / (2 * h)


# ------------------------------------------------------------------ sampled trajectories
def test_waypoints_are_joined_with_continuous_accelerations_from_and_to_rest():
    path = SampledTrajectory(WAYPOINTS_T, WAYPOINTS_Q)
    q, qd, qdd = path.evaluate(WAYPOINTS_T)
    unwrapped = WAYPOINTS_Q.copy()
    unwrapped[3, 5] += 2 * math.pi  # θ3 from 3.1 rad to −3.0 rad is 0.18 rad on, not 6.1 back
    np.testing.assert_allclose(q, unwrapped, rtol=0, atol=1e-15)
    np.testing.assert_allclose(qd[[0, -1]], 0.0, atol=1e-15)
    assert path.duration == 4.0
    t = np.linspace(0.05, 3.95, 40)
    velocity, acceleration = finite_difference(path, t)
    np.testing.assert_allclose(path.evaluate(t)[1], velocity, rtol=0, atol=1e-7)
    np.testing.assert_allclose(path.evaluate(t)[2], acceleration, rtol=0, atol=1e-5)
    # C²: the acceleration has no jump at an inner waypoint
    before, after = path.evaluate(1.0 - 1e-9)[2], path.evaluate(1.0 + 1e-9)[2]
    np.testing.assert_allclose(before, after, rtol=0, atol=1e-6)
    # and the pose holds after the end
    q_end, qd_end, qdd_end = path.evaluate(9.0)
    np.testing.assert_allclose(q_end, unwrapped[-1], atol=1e-15)
    assert not qd_end.any() and not qdd_end.any()


def test_a_dense_table_reproduces_its_motion():
    paper = PaperTrajectory()
    times = np.linspace(0.0, paper.duration, 2001)
    table = SampledTrajectory(times, paper.evaluate(times)[0])
    t = np.linspace(0.5, 9.5, 97)
    for ours, theirs in zip(table.evaluate(t), paper.evaluate(t), strict=True):
        scale = np.max(np.abs(theirs))
        np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-4 * scale)


def test_trajectory_files_in_the_data_layout_and_in_robot_files(tmp_path):
    file = datafile.write_run(tmp_path / "moves.csv", datafile.Run(t=WAYPOINTS_T + 3.0, poses=WAYPOINTS_Q))
    path = read_trajectory(file)
    np.testing.assert_array_equal(path.times, WAYPOINTS_T)  # counted from the first row
    robot_file = tmp_path / "robot.toml"
    text = config.builtin_text("default")
    start = text.index("[trajectory]")
    end = text.index("[wrench_box]")
    robot_file.write_text(text[:start] + '[trajectory]\nkind = "file"\nfile = "moves.csv"\n\n' + text[end:])
    cfg = config.load(robot_file)
    assert isinstance(cfg.trajectory, SampledTrajectory)
    np.testing.assert_allclose(cfg.trajectory.evaluate(2.5)[0], path.evaluate(2.5)[0])
    assert cfg.trajectory.describe()["kind"] == "file"
    robot_file.write_text(text[:start] + '[trajectory]\nkind = "file"\nfile = "missing.csv"\n\n' + text[end:])
    with pytest.raises(config.RobotFileError, match=r"trajectory.file: .*missing.csv.*cannot be read"):
        config.load(robot_file)
    no_pose = datafile.write_run(tmp_path / "no_pose.csv",
                                 datafile.Run(t=WAYPOINTS_T, tensions=np.ones((4, 6))))
    with pytest.raises(ValueError, match="has no poses columns"):
        read_trajectory(no_pose)


# ------------------------------------------------------------------------ excitation
def test_fourier_series_starts_and_ends_at_rest_at_home(rng):
    home = np.array([0.1, -0.1, 1.0, 0.0, 0.02, 0.0])
    series = FourierTrajectory(home, 8.0, rng.normal(size=(6, 3)), rng.normal(size=(6, 3)), periods=2)
    assert series.duration == 16.0 and series.harmonics == 4
    for t in (0.0, 8.0, 16.0):
        q, qd, qdd = series.evaluate(t)
        np.testing.assert_allclose(q, home, atol=1e-12)
        np.testing.assert_allclose(qd, 0.0, atol=1e-12)
        np.testing.assert_allclose(qdd, 0.0, atol=1e-12)
    t = np.linspace(0.3, 15.7, 30)
    velocity, acceleration = finite_difference(series, t)
    np.testing.assert_allclose(series.evaluate(t)[1], velocity, rtol=0, atol=1e-6)
    np.testing.assert_allclose(series.evaluate(t)[2], acceleration, rtol=0, atol=1e-5)
    table = series.sampled()
    assert table.times[1] == pytest.approx(1 / excitation.TABLE_RATE_HZ)
    accelerations = series.evaluate(t)[2]
    np.testing.assert_allclose(table.evaluate(t)[2], accelerations, rtol=0,
                               atol=1e-4 * np.max(np.abs(accelerations)))


def _check_designed(cfg, designed, home):
    path = designed.trajectory
    require_feasible_path(cfg.robot, path)
    times = np.linspace(0.0, path.duration, 1001)
    q = path.evaluate(times)[0]
    frame = np.array(default_bounds(cfg.robot))
    clearance = excitation.BOX_CLEARANCE * (frame[:, 1] - frame[:, 0])
    assert np.all(q[:, :3] >= frame[:, 0] + clearance) and np.all(q[:, :3] <= frame[:, 1] - clearance)
    assert np.max(np.abs(q[:, 3:])) <= math.radians(excitation.ANGLE_LIMIT_DEG) + 1e-6
    for t in (0.0, path.duration):
        q0, qd0, qdd0 = path.evaluate(t)
        np.testing.assert_allclose(q0, home, atol=1e-12)
        assert np.max(np.abs(qd0)) < 1e-12 and np.max(np.abs(qdd0)) < 1e-12
    assert trajectory_margins(cfg.robot, path, dynamic=True).margin_min_N > 0
    s = np.linalg.svd(scaled_regressor(cfg.robot, path, designed.model, 400), compute_uv=False)
    assert s[0] / s[-1] == pytest.approx(designed.condition_number, rel=0.05)


def test_a_few_iterations_already_keep_every_constraint(monkeypatch):
    monkeypatch.setattr(excitation, "MAX_ITERATIONS", 3)
    cfg = load()
    home = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    designed = design_excitation(cfg.robot, 10.0, home, seed=1)
    _check_designed(cfg, designed, home)
    assert designed.trajectory.harmonics == excitation.MAX_HARMONICS
    with pytest.raises(ValueError, match="at least 2: make it longer"):
        design_excitation(cfg.robot, 1.5, home)
    with pytest.raises(ValueError, match="outside the wrench-feasible workspace"):
        design_excitation(cfg.robot, 10.0, np.array([0.0, 0.0, 3.5, 0.0, 0.0, 0.0]))


@pytest.mark.slow
def test_designed_excitation_is_far_better_conditioned():
    cfg = load()
    home = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    designed = design_excitation(cfg.robot, 20.0, home, compare_with=cfg.trajectory)
    _check_designed(cfg, designed, home)
    assert designed.condition_number < 0.02 * designed.start_condition_number
    assert designed.condition_number < 0.5 * designed.robot_condition_number
    assert designed.sigma_min > 50 * designed.start_sigma_min


@pytest.mark.compiler
def test_excite_writes_a_file_that_simulate_follows(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(excitation, "MAX_ITERATIONS", 3)
    out = tmp_path / "exc"
    assert main(["excite", "--duration", "10", "--home", "0,0,1,0,0,0", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "condition number of the scaled regressor (rho10): robot file's trajectory" in printed
    summary = json.loads((out / "summary.json").read_text())
    assert summary["condition_number"] <= summary["start_condition_number"]  # 3 iterations: no more
    assert (out / "excitation.png").is_file()
    path = read_trajectory(out / "excitation.csv")
    assert path.duration == pytest.approx(10.0)
    run = tmp_path / "run"
    assert main(["simulate", "--controller", "inverse-dynamics", "--estimate", "table1", "--trajectory",
                 str(out / "excitation.csv"), "--duration", "2", "--out", str(run)]) == 0
    result = json.loads((run / "summary.json").read_text())
    assert result["trajectory"]["kind"] == "file"
    scenario = next(iter(result["scenarios"].values()))
    assert scenario["rms_position_error_m"] < 1e-6
