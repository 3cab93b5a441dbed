"""Cable lengths and length rates; forward kinematics from measured lengths."""

from __future__ import annotations

import numpy as np
import pytest

from cablesim import CableRobot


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
