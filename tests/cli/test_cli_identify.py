"""`cablesim identify`: data file in, summary, identified robot file and figures out."""

from __future__ import annotations

import json

import numpy as np
import pytest
from samples import CENTER, PLATFORM7, multisine

from cablesim.cli import main
from cablesim.control.laws import make_controller
from cablesim.io import datafile
from cablesim.io import robot_file as config
from cablesim.model.parameters import RHO10, about_reference_point
from cablesim.sim.simulator import simulate

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def offset_robot_file(tmp_path):
    """The default robot carrying PLATFORM7 with its centre of mass at CENTER (robot file)."""
    text = config.builtin_text("default").replace(
        "mass = 15.0 ", f"center_of_mass = {CENTER.tolist()}\nmass = 15.0 ", 1)
    text = "\n".join(line for line in text.splitlines() if not line.startswith("gamma_inv"))
    for key, value in zip(("mass = 15.0", "xx = 1.25, yy = 0.75, zz = 2.0, xy = 0.0, xz = 0.0, yz = 0.0"),
                          ("mass = 15.0", "xx = 1.3, yy = 0.8, zz = 1.9, xy = 0.05, xz = -0.04, yz = 0.03"),
                          strict=True):
        text = text.replace(key, value, 1)
    path = tmp_path / "offset.toml"
    path.write_text(text)
    return path


def recorded(tmp_path, robot, seed: int, name: str, lengths: bool = False):
    t, q, qd, qdd = multisine(np.random.default_rng(seed))
    u = robot.inverse_dynamics(q, qd, qdd)
    run = datafile.record(t, poses=None if lengths else q, tensions=u,
                          lengths=robot.cable_lengths(q) if lengths else None,
                          noise={"tensions": 0.5}, seed=seed)
    return datafile.write_run(tmp_path / name, run)


@pytest.fixture(scope="module")
def identified(tmp_path_factory):
    tmp_path = tmp_path_factory.mktemp("identify")
    robot_file = offset_robot_file(tmp_path)
    robot = config.load(robot_file).robot
    data = recorded(tmp_path, robot, 1, "run.csv")
    check = recorded(tmp_path, robot, 2, "check.csv", lengths=True)
    out = tmp_path / "ident"
    code = main(["identify", "--robot", str(robot_file), "--data", str(data), "--validate", str(check),
                 "--out", str(out)])
    return code, robot, out


def test_summary_holds_the_estimate_and_the_cross_validation(identified, capsys):
    code, robot, out = identified
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    for key in ("params", "std", "relative_std", "condition_number", "residual_rms", "method", "model",
                "cross_validation", "rank", "base_parameters", "identifiable"):
        assert key in summary, key
    assert summary["model"] == "rho10" and summary["method"] == "wls"
    assert list(summary["params"]) == list(RHO10.names)
    error = np.array(list(summary["params"].values())) - robot.params
    std = np.array(list(summary["std"].values()))
    assert np.all(np.abs(error) < 5 * std)
    assert summary["rank"] == 10 and summary["base_parameters"] == []
    assert list(summary["cross_validation"]["relative_residual"]) == ["x", "y", "z", "theta1", "theta2",
                                                                      "theta3"]
    # a new run is predicted as well as the run identified from: to its noise
    validation = np.array(list(summary["cross_validation"]["residual_rms"].values()))
    assert np.all(validation < 1.5 * np.array(list(summary["residual_rms"].values())))
    assert summary["cross_validation"]["relative_residual"]["z"] < 1e-3
    for name in summary["figures"]:
        assert (out / name).read_bytes()[:8] == PNG_SIGNATURE
    assert set(summary["figures"]) == {"wrench.png", "validation.png", "parameters.png"}


@pytest.mark.compiler
def test_identified_robot_file_loads_as_the_identified_platform(identified):
    _, robot, out = identified
    summary = json.loads((out / "summary.json").read_text())
    cfg = config.load(out / summary["robot_file"])
    assert cfg.robot.model is RHO10
    np.testing.assert_allclose(cfg.robot.params, list(summary["params"].values()), rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(cfg.robot.center_of_mass, CENTER, atol=2e-3)
    np.testing.assert_array_equal(cfg.robot.base_anchors, robot.base_anchors)
    assert cfg.trajectory == config.load(None).trajectory
    # the robot file's gains, and adaptive control of all ten parameters from the file
    source = config.load(offset_robot_file(out.parent))
    assert cfg.gains == source.gains
    law = make_controller("adaptive", cfg.robot, cfg.estimate, cfg.gains)
    assert simulate(cfg.robot, law, cfg.trajectory, duration=0.5).estimate.shape == (501, 10)


def test_a_seven_parameter_robot_identified_in_ten_keeps_its_gains(tmp_path):
    """The default robot (7 parameters, the paper's gains) identified as rho10: the file
    loads, its gains stay the paper's, the adaptation rates laid out for ten parameters."""
    cfg = config.load()
    data = recorded(tmp_path, cfg.robot, 3, "run.csv")
    out = tmp_path / "ident"
    assert main(["identify", "--data", str(data), "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    identified = config.load(out / summary["robot_file"])
    assert identified.robot.model is RHO10
    assert np.array_equal(identified.gains.kp, cfg.gains.kp)
    assert np.array_equal(identified.gains.gamma_inv[[0, 4, 5, 6, 7, 8, 9]], cfg.gains.gamma_inv)
    # The flat platform's WLS fit breaks I1 + I2 ≥ I3 in this run: the file, which must hold
    # a rigid body, gets the physically consistent fit and says why.
    assert summary["method"] == "wls" and summary["robot_file_method"] == "physical"
    assert "break the triangle inequality" in (out / summary["robot_file"]).read_text()


def test_unidentifiable_parameters_keep_the_robot_files_values(tmp_path, capsys):
    """A run without rotation: the inertia stays the robot file's, and says so."""
    robot_file = offset_robot_file(tmp_path)
    robot = config.load(robot_file).robot
    t, q, qd, qdd = multisine(np.random.default_rng(3), rotate=False)
    run = datafile.record(t, q, robot.inverse_dynamics(q, qd, qdd))
    data = datafile.write_run(tmp_path / "flat.csv", run)
    out = tmp_path / "ident"
    assert main(["identify", "--robot", str(robot_file), "--data", str(data), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert printed.count("not identified") == 6 and "rank 4 of 10" in printed
    summary = json.loads((out / "summary.json").read_text())
    assert summary["params"]["Ixx"] is None and summary["identifiable"]["Ixx"] is False
    text = (out / summary["robot_file"]).read_text()
    assert "# Ixx was not identifiable from the run: the robot file's value is kept." in text
    np.testing.assert_allclose(config.load(out / summary["robot_file"]).robot.params,
                               about_reference_point(PLATFORM7, CENTER), rtol=1e-6, atol=1e-6)


def test_bad_data_and_outputs_are_refused(tmp_path, capsys):
    data = tmp_path / "run.csv"
    data.write_text("t,x,y,z,theta1,theta2,theta3\n0,0,0,1,0,0,0\n0.01,0,0,1,0,0,0\n")
    assert main(["identify", "--data", str(data), "--out", str(tmp_path / "a")]) == 2
    assert "has no tensions columns" in capsys.readouterr().err
    assert main(["identify", "--data", str(data), "--out", str(tmp_path)]) == 2
    assert "it holds" in capsys.readouterr().err
    assert not (tmp_path / "a").exists()


def recorded_at_home(tmp_path, cfg, seed: int, name: str):
    """A multisine run of a robot file about its trajectory's start, tensions from inverse
    dynamics (distributed over the cables as the robot file says), 0.5 N of noise."""
    t, q, qd, qdd = multisine(np.random.default_rng(seed))
    q = q + cfg.trajectory.evaluate(0.0)[0] - np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    run = datafile.record(t, poses=q, tensions=cfg.robot.inverse_dynamics(q, qd, qdd),
                          noise={"tensions": 0.5}, seed=seed)
    return datafile.write_run(tmp_path / name, run)


@pytest.mark.compiler
@pytest.mark.parametrize("name", ["suspended8", pytest.param("cogiro", marks=pytest.mark.slow)])
def test_eight_cable_robots_are_identified_and_the_file_drives_the_original(tmp_path, capsys, name):
    """Issue 18: identify (rho10 by default) refused every robot without 6 cables; the file
    it writes must run a controller on the identified platform against the original robot."""
    cfg = config.load(name)
    data = recorded_at_home(tmp_path, cfg, 4, "run.csv")
    out = tmp_path / "ident"
    assert main(["identify", "--robot", name, "--data", str(data), "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    mass, std = summary["params"]["m"], summary["std"]["m"]
    assert abs(mass - cfg.robot.params[0]) < 5 * std
    identified = config.load(out / summary["robot_file"])
    assert identified.robot.n_cables == 8
    assert identified.robot.tension_method == cfg.robot.tension_method
    np.testing.assert_array_equal(identified.robot.tension_max, cfg.robot.tension_max)
    # [estimate] is the identified platform too, and the description says its mass
    np.testing.assert_array_equal(identified.estimate, identified.robot.params)
    assert f"{identified.robot.params[0]:.6g} kg" in identified.description
    assert f"{cfg.robot.params[0]:.6g} kg platform" not in identified.description
    capsys.readouterr()
    # simulate --estimate FILE: the controller starts from the identified platform, the plant
    # is the original robot; inverse dynamics keeps its estimate, so m̂ is the identified mass
    run = tmp_path / "sim"
    assert main(["simulate", "--robot", name, "--controller", "inverse-dynamics", "--estimate",
                 str(out / summary["robot_file"]), "--duration", "0.2", "--out", str(run)]) == 0
    result = json.loads((run / "summary.json").read_text())
    (scenario,) = result["scenarios"].values()
    assert scenario["final_params"][0] == pytest.approx(identified.robot.params[0], rel=1e-12)
    assert result["robot"]["params"]["m"] == cfg.robot.params[0]  # the plant is the original


def test_simulate_estimate_refuses_a_file_of_another_robot(tmp_path, capsys):
    other = tmp_path / "six.toml"
    other.write_text(config.builtin_text("default"))
    code = main(["simulate", "--robot", "suspended8", "--controller", "adaptive", "--estimate",
                 str(other), "--duration", "0.1", "--out", str(tmp_path / "sim")])
    assert code == 2
    assert "has 6 cables, --robot 'suspended8' 8" in capsys.readouterr().err
    assert main(["simulate", "--controller", "adaptive", "--estimate", "table3", "--duration", "0.1",
                 "--out", str(tmp_path / "sim")]) == 2
    assert "--estimate must be table1, table2 or a robot file" in capsys.readouterr().err


def test_data_that_cannot_come_from_the_robot_are_refused_with_the_cause(tmp_path, capsys):
    """Issues 18 and 25: the file's lengths in millimetres, another robot's run: exit 2, the
    cause named, nothing written (before, the wrong robot failed on an internal
    parallel-axis message and the millimetres were not looked at)."""
    cfg = config.load("cogiro")
    t, q, qd, qdd = multisine(np.random.default_rng(5))
    q = q + np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    u = cfg.robot.inverse_dynamics(q, qd, qdd)
    millimetres = datafile.write_run(tmp_path / "mm.csv", datafile.Run(
        t=t, poses=q, tensions=u, lengths=1000 * cfg.robot.cable_lengths(q)))
    out = tmp_path / "ident"
    assert main(["identify", "--robot", "cogiro", "--data", str(millimetres), "--out", str(out)]) == 2
    assert "the lengths l1 … l8 look like millimetres" in capsys.readouterr().err
    good = datafile.write_run(tmp_path / "run.csv", datafile.Run(t=t, poses=q, tensions=u))
    assert main(["identify", "--robot", "ipanema2", "--data", str(good), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "the data do not fit robot 'ipanema2'" in err and "parallel-axis" not in err
    assert not out.exists()
