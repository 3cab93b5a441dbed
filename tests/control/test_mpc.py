"""Model predictive control (the mpc law, csrc/mpc.c): inverse dynamics' command whenever no
bound is active, the QP C assembles against the oracle's independent one, its tensions
optimal on that QP when bounds bind (KKT), the C loop against the NumPy oracle, and the
refusals of what it cannot run."""

from __future__ import annotations

import dataclasses
import tomllib

import numpy as np
import pytest

from cablesim.control.gains import MpcGains, Observer
from cablesim.control.laws import MpcController, make_controller
from cablesim.io import robot_file
from cablesim.io.toml import toml_text
from cablesim.model.parameters import about_reference_point
from cablesim.model.robot import CableRobot
from cablesim.sim.simulator import simulate
from tests import oracle

RATE_HZ = 1000.0
LOWER, UPPER = np.array([10.0] * 4 + [200.0] * 4), np.array([400.0] * 4 + [1000.0] * 4)


@pytest.fixture(scope="module")
def cfg():
    return robot_file.load()


def with_method(robot: CableRobot, method: str, lower=None, upper=None) -> CableRobot:
    return CableRobot(robot.platform_anchors, robot.base_anchors, robot.params,
                      tension_min=robot.tension_min if lower is None else lower,
                      tension_max=robot.tension_max if upper is None else upper, tension_method=method,
                      name=f"{robot.name}-{method}")


def tight_constrained8() -> CableRobot:
    """constrained8 with top winches of 10 … 400 N and bottom ones of 200 … 1000 N: the middle
    of the limits is no equilibrium, so cables sit at their limits (tests/sim/test_simulator.py)."""
    return with_method(robot_file.load("constrained8").robot, "qp", LOWER, UPPER)


def random_states(cfg, law: MpcController, rng, count: int):
    """States about a mm and 5 mm/s off the file's path, with the horizon's desired motion."""
    for _ in range(count):
        t = rng.uniform(0.0, cfg.trajectory.duration)
        horizon = cfg.trajectory.evaluate(law.horizon_times(t))
        q = horizon[0][0] + rng.normal(0.0, 0.001, 6)
        qd = horizon[1][0] + rng.normal(0.0, 0.005, 6)
        yield q, qd, horizon


ROBOTS = [("default", None), ("suspended8", None), ("cogiro", None), ("suspended8", "qp"),
          ("suspended8", "min-2-norm"), ("default", "rho10")]  # the methods; the 10-parameter model


@pytest.mark.compiler
@pytest.mark.parametrize("name, method", ROBOTS)
def test_with_no_bound_active_it_is_inverse_dynamics(name, method):
    """On random states near each robot's own path (its file's gains and estimate): wherever
    the QP's optimum holds no bound (the whole horizon), the mpc command equals inverse
    dynamics' (the robot's distribution) to 1e-9 of its largest tension, and K u meets the
    wrench; the exact, closed-form, qp and min-2-norm methods aim where the QP's null-space
    term does."""
    cfg = robot_file.load(name)
    robot, estimate = cfg.robot, cfg.estimate
    if method == "rho10":  # a centre of mass 5 cm off the reference point: the 10-parameter kernels
        robot = CableRobot(robot.platform_anchors, robot.base_anchors,
                           about_reference_point(robot.params, [0.02, -0.01, 0.05]),
                           tension_min=robot.tension_min, tension_max=robot.tension_max,
                           tension_method=robot.tension_method)
        estimate = about_reference_point(robot_file.load(name).robot.params, [0.0, 0.0, 0.03])
    elif method is not None:
        robot = with_method(robot, method)
    inverse = make_controller("inverse-dynamics", robot, estimate, cfg.gains, rate_hz=RATE_HZ)
    mpc = make_controller("mpc", robot, estimate, cfg.gains, rate_hz=RATE_HZ)
    rng = np.random.default_rng(24)
    compared, worst = 0, 0.0
    for q, qd, horizon in random_states(cfg, mpc, rng, 300):
        command = mpc.command(q, qd, horizon)
        if np.array(mpc.law.mpc.active)[:robot.n_cables * mpc.gains.mpc.horizon].any():
            continue
        reference = inverse.command(q, qd, (horizon[0][0], horizon[1][0], horizon[2][0]))
        assert command.feasible and reference.feasible
        np.testing.assert_allclose(command.wrench, reference.wrench, rtol=1e-12, atol=1e-9)
        worst = max(worst, float(np.abs(command.tensions - reference.tensions).max()
                                 / np.abs(reference.tensions).max()))
        compared += 1
    assert compared >= 30, compared
    assert worst <= 1e-9, worst


@pytest.mark.compiler
@pytest.mark.parametrize("name", ["default", "suspended8", "tight"])
def test_the_qp_is_the_oracles_and_its_tensions_are_optimal_on_it(cfg, name):
    """C's Hessian and gradient against the oracle's (assembled by stepping the error forward
    as affine maps, the projector from a pseudo-inverse) and the KKT conditions of the plan
    on the oracle's QP: stationary on the free tensions, multipliers of the right sign on
    those at a bound, within the bounds. The tight robot has bounds active."""
    robot = tight_constrained8() if name == "tight" else robot_file.load(name).robot
    law = make_controller("mpc", robot, cfg.estimate, cfg.gains, rate_hz=RATE_HZ)
    numpy_law = oracle.NumpyLaw("mpc", robot, cfg.gains)
    n, horizon = robot.n_cables, law.gains.mpc.horizon
    size = n * horizon
    rng = np.random.default_rng(5)
    bounded = 0
    for q, qd, desired in random_states(cfg, law, rng, 40):
        law.command(q, qd, desired)
        mpc = law.law.mpc
        hessian = np.array(mpc.hessian)[:size * size].reshape(size, size)
        gradient = np.array(mpc.gradient)[:size]
        plan, active = np.array(mpc.plan)[:size], np.array(mpc.active)[:size]
        rows = [tuple(part[j] for part in desired) for j in range(horizon)]
        wanted_h, wanted_g, lower, upper = numpy_law.mpc_qp(q, qd, rows, cfg.estimate, 1.0 / RATE_HZ)
        np.testing.assert_allclose(hessian, wanted_h, rtol=0, atol=1e-10 * np.abs(wanted_h).max())
        np.testing.assert_allclose(gradient, wanted_g, rtol=0, atol=1e-10 * np.abs(wanted_g).max())
        grad = wanted_h @ plan + wanted_g
        scale = np.abs(wanted_g).max() + np.abs(wanted_h).max() * np.abs(plan).max()
        assert np.all(plan >= lower) and np.all(plan <= upper)
        assert np.abs(grad[active == 0]).max(initial=0.0) <= 1e-9 * scale
        assert np.all(grad[active == -1] >= -1e-9 * scale) and np.all(grad[active == 1] <= 1e-9 * scale)
        bounded += int(active.any())
    if name == "tight":
        assert bounded >= 10, bounded  # 18 of the 40


def assert_matches_oracle(cfg, robot, period, duration=0.2):
    dt = 1e-3
    law = make_controller("mpc", robot, cfg.estimate, cfg.gains, rate_hz=1.0 / (period * dt))
    result = simulate(robot, law, cfg.trajectory, duration=duration, dt=dt)
    expected = oracle.run(oracle.NumpyLaw("mpc", robot, cfg.gains), robot, cfg.trajectory, result.q[0],
                          result.qd[0], result.estimate[0], len(result.times) - 1, dt, period)
    for field in ("q", "qd", "tensions"):
        actual, wanted = getattr(result, field), expected[field]
        assert np.abs(actual - wanted).max() <= 1e-9 * max(1.0, float(np.abs(wanted).max())), field
    assert np.array_equal(result.clamped, expected["clamped"])
    assert np.array_equal(result.feasible, expected["feasible"])
    assert result.stats["qp_fallbacks"] == 0
    return result


@pytest.mark.compiler
@pytest.mark.parametrize("name", ["default", "suspended8"])
@pytest.mark.parametrize("period", [1, 2])
def test_the_c_loop_agrees_with_the_oracle(cfg, name, period):
    result = assert_matches_oracle(cfg, robot_file.load(name).robot, period)
    assert result.feasible.all()  # no bound binds on the paper's path: inverse dynamics' run


@pytest.mark.compiler
def test_the_c_loop_agrees_with_the_oracle_where_bounds_bind(cfg):
    robot = tight_constrained8()
    result = assert_matches_oracle(cfg, robot, 1)
    at_bound = np.isclose(result.tensions, LOWER) | np.isclose(result.tensions, UPPER)
    assert at_bound.any(axis=1).mean() > 0.5


@pytest.mark.compiler
def test_what_mpc_cannot_run_is_refused_by_name(cfg):
    robot = cfg.robot
    with pytest.raises(ValueError, match="needs a sampled controller.*rate_hz"):
        make_controller("mpc", robot, cfg.estimate, cfg.gains)
    observed = dataclasses.replace(cfg.gains, observer=Observer(bandwidth_hz=10.0))
    with pytest.raises(ValueError, match="no disturbance observer"):
        make_controller("mpc", robot, cfg.estimate, observed, rate_hz=RATE_HZ)
    long = dataclasses.replace(cfg.gains, mpc=MpcGains(horizon=30))
    with pytest.raises(ValueError, match="mpc.horizon = 30 with 6 cables.*at most 26"):
        make_controller("mpc", robot, cfg.estimate, long, rate_hz=RATE_HZ)
    law = make_controller("mpc", robot, cfg.estimate, cfg.gains, rate_hz=RATE_HZ)
    q_d, qd_d, qdd_d = cfg.trajectory.evaluate(0.0)
    with pytest.raises(ValueError, match=r"q_d .* must have shape \(10, 6\)"):
        law.command(q_d, qd_d, (q_d, qd_d, qdd_d))


@pytest.mark.parametrize("fields, message", [
    ({"horizon": 0}, "mpc.horizon"), ({"horizon": 2.5}, "mpc.horizon must be a whole number"),
    ({"horizon": 51}, "mpc.horizon"), ({"weights": (1.0,) * 5}, "mpc.weights must be 6 numbers"),
    ({"weights": (1.0, -1.0, 1.0, 1.0, 1.0, 1.0)}, "mpc.weights"), ({"weights": (0.0,) * 6}, "all 0"),
    ({"null_space_weight": 0.0}, "mpc.null_space_weight"),
    ({"null_space_weight": 1e4}, "mpc.null_space_weight"),
])
def test_mpc_gains_are_checked_by_name(fields, message):
    with pytest.raises(ValueError, match=message):
        MpcGains(**fields)


def test_a_robot_file_sets_control_mpc_and_writes_it_back(cfg):
    data = tomllib.loads(robot_file.dump(cfg))
    data["control"]["mpc"] = {"horizon": 5, "weights": [1, 1, 1, 2, 2, 2], "null_space_weight": 1e-4}
    loaded = robot_file.loads(toml_text(data), "<test>", "mpc")
    assert loaded.gains.mpc == MpcGains(5, (1.0, 1.0, 1.0, 2.0, 2.0, 2.0), 1e-4)
    again = robot_file.loads(robot_file.dump(loaded), "<test>", "mpc")
    assert again.gains.mpc == loaded.gains.mpc
    data["control"]["mpc"] = {"horizon": 0}
    with pytest.raises(ValueError, match="control.mpc.horizon"):
        robot_file.loads(toml_text(data), "<test>", "mpc")
    data["control"]["mpc"] = {"horizn": 5}
    with pytest.raises(ValueError, match="horizn"):
        robot_file.loads(toml_text(data), "<test>", "mpc")


@pytest.mark.compiler
@pytest.mark.slow  # six runs of about a second
def test_the_example_study_shows_what_mpc_buys():
    """examples/mpc's claims: on the default robot inverse dynamics asks cables beyond their
    limits and mpc never does; on suspended8 clipped inverse dynamics runs away and mpc tracks."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).parents[2] / "examples" / "mpc" / "study.py"
    spec = importlib.util.spec_from_file_location("mpc_study", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    rows = {(r["robot"], r["law"]): r for r in module.study()}
    inverse, mpc = rows[("default", "inverse-dynamics (exact)")], rows[("default", "mpc (θ weight 1)")]
    assert inverse["beyond"] > 200 and inverse["tension_min"] < -20.0
    assert mpc["beyond"] == 0 and mpc["tension_min"] >= 0.0 and mpc["rms_deg"] < inverse["rms_deg"] / 5
    weighted = rows[("default", "mpc (θ weight 0.05)")]
    assert weighted["rms_mm"] < inverse["rms_mm"] and weighted["rms_deg"] < inverse["rms_deg"]
    clipped = rows[("suspended8", "inverse-dynamics (closed-form)")]
    tracked = rows[("suspended8", "mpc (θ weight 1)")]
    assert clipped["rms_mm"] > 100.0 and tracked["rms_mm"] < 2.0 and tracked["beyond"] == 0
    assert all(r["qp_fallbacks"] == 0 for r in rows.values())


@pytest.mark.compiler
def test_a_cable_known_broken_carries_nothing_and_the_rest_are_the_distributions():
    """suspended8 with cable 7 known broken: its tension is 0 (bounds [0, 0], its column of K
    zero), and with no bound active the other seven are the closed form's over them (the
    distribution with the cable left out), to 1e-9."""
    from cablesim.native import calls

    cfg = robot_file.load("suspended8")
    robot = cfg.robot
    law = make_controller("mpc", robot, cfg.estimate, cfg.gains, rate_hz=RATE_HZ)
    broken = np.zeros(robot.n_cables, dtype=np.uint8)
    broken[7] = 1
    rng = np.random.default_rng(8)
    compared = 0
    for q, qd, desired in random_states(cfg, law, rng, 600):
        rows = np.hstack(desired)
        status, tensions, wrench, feasible = law.law.mpc_command(q, qd, rows, law.period, cfg.estimate,
                                                                 broken)
        assert status == 0 and tensions[7] == 0.0
        active = np.array(law.law.mpc.active)[:robot.n_cables * law.gains.mpc.horizon]
        if (np.delete(active.reshape(-1, robot.n_cables), 7, axis=1) != 0).any():
            continue
        _, expected, met, _ = calls.distribute(robot.tension_method, robot.structure_matrix(q), wrench,
                                               robot.tension_lower, robot.tension_max, fixed=broken)
        assert feasible and met
        np.testing.assert_allclose(tensions, expected, rtol=0, atol=1e-9 * np.abs(expected).max())
        compared += 1
    assert compared >= 10, compared  # the other states have bounds active: seven cables, no margin


@pytest.mark.compiler
def test_a_qp_that_fails_falls_back_to_inverse_dynamics_clipped_and_is_counted(cfg):
    """Weights made negative behind the Python checks make the Hessian indefinite, so every QP
    fails: each period then holds inverse dynamics' command clipped into the limits, the run
    is inverse dynamics' on winches that clip the same (the same states, bit for bit), and
    every period is counted in qp_fallbacks."""
    robot = cfg.robot
    law = make_controller("mpc", robot, robot.params, cfg.gains, rate_hz=500.0)
    law.law.struct.mpc_weights[:] = [-1.0] * 6
    failed = simulate(robot, law, cfg.trajectory, duration=0.2)
    inverse = make_controller("inverse-dynamics", robot, robot.params, cfg.gains, rate_hz=500.0)
    reference = simulate(robot, inverse, cfg.trajectory, duration=0.2)
    assert failed.stats["qp_fallbacks"] == 101  # the samples of steps 0, 2, …, 200 (the last one too)
    np.testing.assert_array_equal(failed.q, reference.q)
    np.testing.assert_array_equal(failed.tensions, np.clip(reference.tensions, 0.0, robot.tension_max))


SWEEP = """
robot = "default"
controllers = ["inverse-dynamics", "mpc", "mpc-short"]
estimate = "table1"
runs = 1
seed = 3
duration = 0.2
[set]
"control.rate_hz" = 1000.0
[variants.mpc-short]
law = "mpc"
set = { "control.mpc.horizon" = 3 }
"""


@pytest.mark.compiler
def test_a_sweep_runs_mpc_and_its_variants_on_the_same_draw(tmp_path):
    """controllers = [..., "mpc"] and a variant of it that sets [control.mpc]: each run's row
    ok, the law unconstrained on the paper's path, so all three track alike."""
    from cablesim.experiments import sweep
    from cablesim.experiments.spec import load_spec

    path = tmp_path / "mpc.toml"
    path.write_text(SWEEP)
    spec = load_spec(path)
    rows = [sweep.run_row(spec, k) for k in range(3)]
    assert [row["controller"] for row in rows] == ["inverse-dynamics", "mpc", "mpc-short"]
    assert all(row["status"] == "ok" for row in rows), [row["cause"] for row in rows]
    assert rows[1]["qp_fallbacks"] == 0 and rows[2]["qp_fallbacks"] == 0
    errors = [row["rms_position_error_m"] for row in rows]
    np.testing.assert_allclose(errors[1:], errors[0], rtol=1e-9)
