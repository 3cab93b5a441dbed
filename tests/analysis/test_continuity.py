"""Tension steps along a path (cablesim.analysis.continuity): a jump of Pott's closed form
where the cable it fixes changes grows as the samples get denser; the QPs' rates converge."""

from __future__ import annotations

import numpy as np
import pytest

from cablesim.analysis.continuity import largest_step, tension_steps
from cablesim.io import robot_file
from cablesim.tensions.distribute import distribute_tensions_batch


def wrench_path(samples: int, start: float = 0.0, end: float = 1.0):
    """A fixed K of 8 cables and a wrench moving along a line for 1 s, feasible throughout
    within 10..100 N; found by search (seed 29): the closed form jumps near t = 0.44 s."""
    rng = np.random.default_rng(29)
    K = rng.normal(size=(6, 8))
    u0, u1 = rng.choice([10.5, 99.5], 8), rng.choice([10.5, 99.5], 8)
    t = np.linspace(start, end, samples)
    wrenches = (K @ (np.outer(1.0 - t, u0) + np.outer(t, u1)).T).T
    return t, np.broadcast_to(K, (samples, 6, 8)), wrenches


@pytest.mark.parametrize("method, jumps", [("closed-form", True), ("qp", False), ("min-2-norm", False)])
def test_a_jump_where_the_active_set_switches_is_found_and_a_continuous_method_has_none(method, jumps):
    rates = []
    for samples in (201, 2001):
        t, K, w = wrench_path(samples)
        result = distribute_tensions_batch(K, w, 10.0, 100.0, method=method)
        assert result.feasible.all()
        step = largest_step(t, result.tensions)
        rates.append(step.N_per_ms)
        if jumps:  # across the jump the closed form holds other cables at their bounds
            k = int(np.argmin(np.abs(t - step.at_time_s)))
            across = result.tensions[k:k + 2]
            at_bound = np.isclose(across, 10.0) | np.isclose(across, 100.0)
            assert not np.array_equal(at_bound[0], at_bound[1])
    growth = rates[1] / rates[0]
    assert (growth > 8.0) if jumps else (growth < 1.5), rates  # 10 times the samples


def test_tension_steps_along_a_robots_path_converge_for_the_qps():
    cfg = robot_file.load("constrained8")
    coarse, fine = (np.linspace(0.0, cfg.trajectory.duration, count) for count in (1001, 4001))
    methods = ("closed-form", "qp", "min-2-norm")
    steps = [tension_steps(cfg.robot, cfg.trajectory, times, methods) for times in (coarse, fine)]
    for method in methods:
        assert steps[1][method].N_per_ms == pytest.approx(steps[0][method].N_per_ms, rel=0.05)
    q, qd, qdd = cfg.trajectory.evaluate(fine)
    direct = largest_step(fine, cfg.robot.replace(tension_method="qp").inverse_dynamics(q, qd, qdd))
    assert steps[1]["qp"] == direct


def test_largest_step_refuses_times_that_do_not_increase():
    with pytest.raises(ValueError, match="times must be at least 2 increasing instants"):
        largest_step([0.0, 0.0], np.zeros((2, 8)))
    with pytest.raises(ValueError, match=r"tensions must have shape \(2, n\)"):
        largest_step([0.0, 1.0], np.zeros((3, 8)))
