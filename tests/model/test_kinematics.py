"""Cable lengths and length rates; forward kinematics from measured lengths."""

from __future__ import annotations

import numpy as np
import pytest

from cablesim import CableRobot, forward_kinematics, load, load_robot, robot_names
from cablesim.analysis.workspace import capacity_margin_batch, feasible_poses
from cablesim.model.geometry import default_bounds
from cablesim.model.kinematics import canonical_angles

# The built-in 3R3T robots; the other motion patterns' are tests/model/test_patterns.py's.
SPATIAL = [name for name in robot_names() if load_robot(name).pattern.spatial]


@pytest.fixture(params=[6, 8], ids=["n6", "n8"])
def robot(request, sample) -> CableRobot:
    a, b = sample.geometry(request.param)
    return CableRobot(a, b, sample.params(), tension_max=1000.0)


# ------------------------------------------------------------- lengths and rates
def test_length_rates_are_minus_k_transpose_qdot_by_virtual_work(robot, sample):
    q, qd = sample.pose(50), sample.velocity(50)
    K = robot.structure_matrix(q)
    expected = -np.einsum("kin,ki->kn", K, qd)
    np.testing.assert_allclose(robot.cable_velocities(q, qd), expected, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(robot.cable_velocities(q[7], qd[7]), expected[7], rtol=1e-12, atol=1e-12)


def test_length_rates_are_the_time_derivative_of_the_lengths(robot, sample, ref):
    """Central differences of the NumPy reference lengths along q + t q̇ (error O(h²))."""
    h = 1e-6
    for _ in range(10):
        q, qd = sample.pose(), sample.velocity()
        lengths = [ref.cable_lengths(q + s * h * qd, robot.platform_anchors, robot.base_anchors)
                   for s in (1, -1)]
        np.testing.assert_allclose(robot.cable_velocities(q, qd), (lengths[0] - lengths[1]) / (2 * h),
                                   rtol=1e-7, atol=1e-8)


def test_zero_length_cable_has_no_rate(sample):
    a, b = sample.geometry(6)
    robot = CableRobot(a, b, sample.params())
    q = np.zeros(6)
    q[:3] = b[2] - a[2]  # platform anchor 2 on its base anchor at Θ = 0
    with pytest.raises(ValueError, match="cable 2 has zero length"):
        robot.cable_velocities(q, np.ones(6))
    with pytest.raises(ValueError, match="cable 2 has zero length"):
        robot.cable_velocities(q[None], np.ones((1, 6)))


# ------------------------------------------------------------ forward kinematics
def rms(robot: CableRobot, q: np.ndarray, lengths: np.ndarray, ref) -> float:
    """The length residual from the NumPy reference geometry, not the code under test."""
    return float(np.sqrt(np.mean((ref.cable_lengths(q, robot.platform_anchors, robot.base_anchors)
                                  - lengths) ** 2)))


@pytest.mark.parametrize("name", SPATIAL)
def test_exact_lengths_give_the_pose_over_the_wrench_feasible_workspace(name, rng, ref):
    robot = load_robot(name)
    poses = feasible_poses(robot, 200, rng)
    lengths = np.array([ref.cable_lengths(q, robot.platform_anchors, robot.base_anchors) for q in poses])
    result = forward_kinematics(robot, lengths, warm_start=False)  # every pose from cold
    assert np.all(result.converged)
    np.testing.assert_allclose(result.q[:, :3], poses[:, :3], rtol=0, atol=1e-9)
    np.testing.assert_allclose(result.q[:, 3:], poses[:, 3:], rtol=0, atol=1e-9)
    assert np.all(result.residual < 1e-13 * np.max(lengths))  # rounding of the lengths
    single = forward_kinematics(robot, lengths[0])
    assert single.converged is True and isinstance(single.iterations, int)
    np.testing.assert_allclose(single.q, poses[0], rtol=0, atol=1e-9)


@pytest.mark.parametrize("name", SPATIAL)
def test_a_trajectory_is_warm_started_from_the_previous_pose(name):
    """The robot file's own trajectory at 100 Hz."""
    cfg = load(name)
    path = cfg.trajectory.evaluate(np.arange(0.0, cfg.trajectory.duration, 0.01))[0]
    lengths = cfg.robot.cable_lengths(path)
    warm = forward_kinematics(cfg.robot, lengths)
    assert np.all(warm.converged)
    np.testing.assert_allclose(warm.q, path, rtol=0, atol=1e-9)
    cold = forward_kinematics(cfg.robot, lengths, warm_start=False)
    assert np.mean(warm.iterations) < np.mean(cold.iterations) - 0.5


def test_a_warm_start_follows_a_path_outside_the_static_workspace():
    """A 1 cm-step circle low in the default robot's box, 15 % of it where the cables could
    not hold the platform at rest (a moving platform may be there): the warm start keeps
    the branch instead of jumping to another assembly mode that would pass as plausible."""
    robot = load_robot("default")
    box = np.array(default_bounds(robot))
    centre = box.mean(axis=1) - [0.0, 0.0, 0.25 * (box[2, 1] - box[2, 0])]
    t = np.linspace(0.0, 10.0, 1001)
    path = np.column_stack([centre[0] + 0.3 * np.cos(t), centre[1] + 0.3 * np.sin(t),
                            centre[2] + 0.1 * np.sin(2 * t), 0.1 * np.sin(3 * t),
                            0.1 * np.sin(2 * t), 0.2 * np.sin(t)])
    assert 0.1 < np.mean(capacity_margin_batch(robot, path) < 0) < 0.2
    result = forward_kinematics(robot, robot.cable_lengths(path))
    assert np.all(result.converged)
    np.testing.assert_allclose(result.q, path, rtol=0, atol=1e-9)


def test_initial_guesses_single_and_per_pose(ref):
    robot = load_robot("default")
    poses = np.array([[0.1, 0.0, 1.0, 0.05, 0.0, 0.1], [0.2, -0.1, 1.2, 0.0, 0.1, -0.1]])
    lengths = robot.cable_lengths(poses)
    for guess in (poses[0] + 0.01, poses + 0.01):
        result = forward_kinematics(robot, lengths, initial_guess=guess)
        np.testing.assert_allclose(result.q, poses, rtol=0, atol=1e-9)
    # A start in another assembly mode's basin falls back to the cold start.
    far = forward_kinematics(robot, lengths[0], initial_guess=[2.0, 2.0, 2.9, 2.5, 1.0, 2.0])
    np.testing.assert_allclose(far.q, poses[0], rtol=0, atol=1e-9)


def test_inconsistent_lengths_of_a_redundant_robot_are_flagged_with_their_residual(rng, ref):
    robot = load_robot("suspended8")
    poses = feasible_poses(robot, 20, rng)
    lengths = robot.cable_lengths(poses)
    lengths[:, 3] += 0.01  # one encoder 1 cm off: no pose has these lengths
    result = forward_kinematics(robot, lengths)
    assert not np.any(result.converged)
    for q, measured, residual in zip(result.q, lengths, result.residual, strict=True):
        assert residual == pytest.approx(rms(robot, q, measured, ref), rel=1e-9)
        # Least squares spreads the error: e √(1 − h) / √n with the cable's leverage h < 1.
        assert 1e-4 < residual < 0.01 / np.sqrt(8)
    # The same error accepted as noise: the least-squares pose, which fits the lengths
    # better than the true pose does (rms 1 cm / √8 there), and lies near it.
    tolerant = forward_kinematics(robot, lengths, max_residual=0.01)
    assert np.all(tolerant.converged)
    assert np.all(tolerant.residual < 0.01 / np.sqrt(8))
    assert np.max(np.abs(tolerant.q[:, :3] - poses[:, :3])) < 0.05


@pytest.mark.parametrize("name", SPATIAL)
@pytest.mark.parametrize("case", ["too short", "one too long"])
def test_lengths_no_pose_produces_are_not_converged(name, case, ref):
    robot = load_robot(name)
    home = np.array([0.1, 0.0, 1.2, 0.0, 0.0, 0.0])
    lengths = robot.cable_lengths(home)
    if case == "too short":
        lengths *= 0.05
    else:
        # |l_0 − l_j| ≤ |b_0 − b_j| + |a_0 − a_j| for every j (triangle inequality): break it.
        a, b = robot.platform_anchors, robot.base_anchors
        reach = np.linalg.norm(b - b[0], axis=1) + np.linalg.norm(a - a[0], axis=1)
        lengths[0] = np.max(lengths + reach) + 1.0
    result = forward_kinematics(robot, lengths)
    assert result.converged is False
    assert result.residual == pytest.approx(rms(robot, result.q, lengths, ref), rel=1e-9)
    assert result.residual > 0.01


def test_angles_come_back_canonical_and_the_same_rotation(sample, ref):
    q = sample.pose(200)
    q[:, 3:] = sample.rng.uniform(-7.0, 7.0, (200, 3))
    canonical = canonical_angles(q)
    assert np.all(np.abs(canonical[:, 4]) <= np.pi / 2)
    assert np.all((canonical[:, [3, 5]] > -np.pi) & (canonical[:, [3, 5]] <= np.pi))
    for original, mapped in zip(q, canonical, strict=True):
        np.testing.assert_allclose(ref.rotation(mapped), ref.rotation(original), atol=1e-12)
        np.testing.assert_array_equal(mapped[:3], original[:3])


def test_bad_input_is_named():
    robot = load_robot("default")
    lengths = robot.cable_lengths(np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0]))
    with pytest.raises(ValueError, match=r"lengths must have shape \(6,\) or \(N, 6\)"):
        forward_kinematics(robot, lengths[:5])
    with pytest.raises(ValueError, match="lengths must be finite"):
        forward_kinematics(robot, np.full(6, np.nan))
    with pytest.raises(ValueError, match=r"lengths must be ≥ 0 \(m\), but lengths\[2\] = -1.0"):
        forward_kinematics(robot, [1, 1, -1, 1, 1, 1])
    with pytest.raises(ValueError, match="max_residual must be a positive number"):
        forward_kinematics(robot, lengths, max_residual=0.0)
    with pytest.raises(ValueError, match=r"initial_guess must have shape \(6,\) or \(3, 6\)"):
        forward_kinematics(robot, np.tile(lengths, (3, 1)), initial_guess=np.zeros((2, 6)))
    with pytest.raises(ValueError, match=r"initial_guess must have shape \(6,\) or \(N, 6\)"):
        forward_kinematics(robot, lengths, initial_guess=np.zeros(5))


def test_feasible_poses_are_feasible_and_within_the_tilt(rng):
    robot = load_robot("fast")  # feasible at well under 1 % of its workspace box
    poses = feasible_poses(robot, 50, rng, tilt=0.2)
    assert poses.shape == (50, 6) and np.all(np.abs(poses[:, 3:]) <= 0.2)
    assert np.all(capacity_margin_batch(robot, poses) >= 0)
    with pytest.raises(ValueError, match="only 0 of 100 random poses"):
        feasible_poses(robot, 5, rng, tilt=3.0, max_candidates=100)


FK_SCRIPT = """
import numpy as np
import cablesim
robot = cablesim.load_robot("suspended8")
q0 = np.array([0.2, -0.1, 1.5, 0.05, -0.03, 0.1])
lengths = np.linalg.norm(robot.cable_vectors(q0), axis=1)  # not the cable_lengths kernel
found = cablesim.forward_kinematics(robot, lengths, max_residual=1.0)
print(repr(float(np.max(np.abs(found.q - q0)))))
print(repr(found.residual))  # from the compiled kernels
print(repr(float(np.sqrt(np.mean((robot.cable_lengths(found.q) - lengths) ** 2)))))  # NumPy's
"""


@pytest.mark.slow
def test_editing_the_generated_lengths_reaches_the_compiled_solver(tmp_path):
    """Like the fast engine's cache (tests/native/test_engine_cache.py): the compiled solver is
    rebuilt when the generated kernels change."""
    import os
    import shutil
    import subprocess
    import sys
    from pathlib import Path

    import cablesim
    from cablesim import generated

    package = tmp_path / "pkg" / "cablesim"
    shutil.copytree(Path(cablesim.__file__).parent, package,
                    ignore=shutil.ignore_patterns("__pycache__", "generated"))
    shutil.copytree(Path(generated.__file__).parent, package / "generated",
                    ignore=shutil.ignore_patterns("__pycache__"))
    env = {**os.environ, "PYTHONPATH": str(tmp_path / "pkg"), "XDG_CACHE_HOME": str(tmp_path / "cache")}
    env.pop("NUMBA_CACHE_DIR", None)

    def run() -> list[float]:
        done = subprocess.run([sys.executable, "-c", FK_SCRIPT], env=env, capture_output=True,
                              text=True, timeout=600, cwd=tmp_path)
        assert done.returncode == 0, done.stderr
        return [float(line) for line in done.stdout.split()]

    pose_error, _, _ = run()
    assert pose_error < 1e-9
    kernel = package / "generated" / "kinematics.py"
    text = kernel.read_text()
    single = text.index("def cable_lengths(")
    line = text.index("        out[i, 0] = ", single)
    kernel.write_text(text[:line] + "        out[i, 0] = 1.001*" + text[line + len("        out[i, 0] = "):])
    pose_error, compiled, numpy_residual = run()
    assert pose_error > 1e-4  # the solver now fits the edited lengths ...
    assert compiled == pytest.approx(numpy_residual, rel=1e-9)  # ... those of the edited kernel
