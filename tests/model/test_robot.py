"""The CableRobot API: shapes, batches, round trips, the default robot, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cablesim import CableRobot, load_robot

HOME = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
BATCH = 5


def eight_cable_geometry() -> tuple[np.ndarray, np.ndarray]:
    """A fully suspended 8-8 robot: pairs of cables at 45 + 90k degrees, leaning apart."""
    k = np.repeat(np.arange(4), 2)
    sign = np.tile([-1.0, 1.0], 4)
    phi = np.radians(45 + 90 * k + 30 * sign)
    beta = np.radians(45 + 90 * k + 8 * sign)
    a = np.column_stack([0.5 * np.cos(phi), 0.5 * np.sin(phi), np.full(8, 0.1)])
    b = np.column_stack([2.5 * np.cos(beta), 2.5 * np.sin(beta), np.full(8, 3.0)])
    return a, b


@pytest.fixture(params=[6, 8], ids=["n6", "n8"])
def robot(request, sample) -> CableRobot:
    a, b = sample.geometry(request.param)
    return CableRobot(a, b, sample.params(), tension_max=1000.0)


@pytest.fixture
def states(sample):
    """A batch of poses near the middle of the workspace, velocities, accelerations."""
    q = sample.pose(BATCH)
    q[:, 3:] *= 0.5
    return q, sample.velocity(BATCH), sample.velocity(BATCH, scale=2.0)


def _calls(robot: CableRobot, q, qd, qdd, batched: bool):
    """method name -> (output, expected shape)."""
    n = robot.n_cables
    lead = (q.shape[0],) if batched else ()
    tensions = np.full(lead + (n,), 30.0)
    out = {
        "rotation_matrix": (robot.rotation_matrix(q), (3, 3)),
        "cable_vectors": (robot.cable_vectors(q), (n, 3)),
        "cable_lengths": (robot.cable_lengths(q), (n,)),
        "cable_velocities": (robot.cable_velocities(q, qd), (n,)),
        "structure_matrix": (robot.structure_matrix(q), (6, n)),
        "mass_matrix": (robot.mass_matrix(q), (6, 6)),
        "coriolis_vector": (robot.coriolis_vector(q, qd), (6,)),
        "coriolis_matrix": (robot.coriolis_matrix(q, qd), (6, 6)),
        "gravity_vector": (robot.gravity_vector(q), (6,)),
        "regressor": (robot.regressor(q, qd, qdd), (6, 7)),
        "slotine_li_regressor": (robot.slotine_li_regressor(q, qd, qd, qdd), (6, 7)),
        "mechanical_energy": (robot.mechanical_energy(q, qd), (2,)),
        "forward_dynamics": (robot.forward_dynamics(q, qd, tensions), (6,)),
    }
    return {name: (value, lead + shape) for name, (value, shape) in out.items()}


def test_shapes_single_and_batched(robot, states):
    q, qd, qdd = states
    for batched in (False, True):
        args = (q, qd, qdd) if batched else (q[0], qd[0], qdd[0])
        for name, (value, shape) in _calls(robot, *args, batched).items():
            assert isinstance(value, np.ndarray), name
            assert value.shape == shape, (name, batched)
            assert np.all(np.isfinite(value)), name


def test_batch_equals_single(robot, states):
    q, qd, qdd = states
    batch = _calls(robot, q, qd, qdd, batched=True)
    for k in range(BATCH):
        single = _calls(robot, q[k], qd[k], qdd[k], batched=False)
        for name, (value, _) in single.items():
            np.testing.assert_allclose(batch[name][0][k], value, rtol=1e-13, atol=1e-13,
                                       err_msg=name)


def test_batches_run_compiled_and_agree_with_the_numpy_kernels(robot, states, monkeypatch):
    """A batch through the public methods runs the C kernels when the library builds, with
    the NumPy kernels' results to 1e-12; without it (no compiler) the NumPy kernels."""
    from cablesim.native import compiled

    if not compiled.available():
        pytest.skip("no C compiler here: the batch methods run the NumPy kernels")
    q, qd, qdd = states
    original, ran = compiled.batch, set()
    monkeypatch.setattr(compiled, "batch", lambda module, name: ran.add(name) or original(module, name))
    fast = _calls(robot, q, qd, qdd, batched=True)
    assert {"mass_matrix", "coriolis_vector", "structure_matrix", "regressor", "slotine_li_regressor",
            "cable_lengths", "rotation_matrix"} <= ran
    monkeypatch.setattr(compiled, "available", lambda: False)
    ran.clear()
    pure = _calls(robot, q, qd, qdd, batched=True)
    assert not ran
    for name, (value, _) in pure.items():
        np.testing.assert_allclose(fast[name][0], value, rtol=1e-12, atol=1e-12, err_msg=name)


def test_batched_params(robot, states, sample):
    """params (N, 7): one platform per state, as an estimator running on a batch uses."""
    q, qd, qdd = states
    params = np.array([sample.params() for _ in range(BATCH)])
    mass = robot.mass_matrix(q, params)
    coriolis = robot.coriolis_vector(q, qd, params)
    gravity = robot.gravity_vector(q, params)
    for k in range(BATCH):
        np.testing.assert_allclose(mass[k], robot.mass_matrix(q[k], params[k]), rtol=1e-14)
        np.testing.assert_allclose(coriolis[k], robot.coriolis_vector(q[k], qd[k], params[k]),
                                   rtol=1e-14)
        np.testing.assert_allclose(gravity[k], robot.gravity_vector(q[k], params[k]), rtol=1e-14)


def test_inverse_dynamics_shapes(states, sample):
    a, b = sample.geometry(6)
    six = CableRobot(a, b, sample.params())
    q, qd, qdd = states
    assert six.inverse_dynamics(q[0], qd[0], qdd[0]).shape == (6,)
    assert six.inverse_dynamics(q, qd, qdd).shape == (BATCH, 6)
    eight = CableRobot(*eight_cable_geometry(), sample.params(), tension_min=1.0,
                       tension_max=1000.0)
    slow = (0.1 * qd, 0.1 * qdd)
    q_near = np.column_stack([0.2 * q[:, :2], np.full(BATCH, 1.0), 0.1 * q[:, 3:]])
    assert eight.inverse_dynamics(q_near[0], slow[0][0], slow[1][0]).shape == (8,)
    assert eight.inverse_dynamics(q_near, *slow).shape == (BATCH, 8)


def test_regressor_times_params(robot, states, sample):
    q, qd, qdd = states
    for params in (robot.params, sample.params()):
        for k in range(BATCH):
            expected = (robot.mass_matrix(q[k], params) @ qdd[k]
                        + robot.coriolis_vector(q[k], qd[k], params)
                        + robot.gravity_vector(q[k], params))
            np.testing.assert_allclose(robot.regressor(q[k], qd[k], qdd[k]) @ params, expected,
                                       rtol=1e-12, atol=1e-12 * np.abs(expected).max())


def test_slotine_li_regressor_times_params(robot, states, sample):
    q, qd, qdd = states
    qd_ref = sample.velocity(BATCH)
    expected = (np.einsum("nij,nj->ni", robot.mass_matrix(q), qdd)
                + np.einsum("nij,nj->ni", robot.coriolis_matrix(q, qd), qd_ref)
                + robot.gravity_vector(q))
    got = robot.slotine_li_regressor(q, qd, qd_ref, qdd) @ robot.params
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max())


def test_inverse_then_forward_round_trip(states):
    robot = load_robot()
    q, qd, qdd = states
    q = np.column_stack([0.2 * q[:, :2], 1.0 + 0.2 * (q[:, 2] - 1.0), 0.3 * q[:, 3:]])
    tensions = robot.inverse_dynamics(q, qd, qdd)
    np.testing.assert_allclose(robot.forward_dynamics(q, qd, tensions), qdd, rtol=1e-9, atol=1e-9)
    for k in range(BATCH):
        single = robot.inverse_dynamics(q[k], qd[k], qdd[k])
        np.testing.assert_allclose(single, tensions[k], rtol=1e-12)
    # and the other way: forward then inverse gives back the tensions
    u = np.full((BATCH, 6), 40.0) + np.arange(6)
    np.testing.assert_allclose(robot.inverse_dynamics(q, qd, robot.forward_dynamics(q, qd, u)), u,
                               rtol=1e-9)


def test_forward_dynamics_is_m_inverse_of_wrench(robot, states):
    q, qd, _ = states
    u = np.linspace(10.0, 60.0, robot.n_cables)
    for k in range(BATCH):
        rhs = (robot.structure_matrix(q[k]) @ u - robot.coriolis_vector(q[k], qd[k])
               - robot.gravity_vector(q[k]))
        np.testing.assert_allclose(robot.mass_matrix(q[k]) @ robot.forward_dynamics(q[k], qd[k], u),
                                   rhs, rtol=1e-10, atol=1e-10 * np.abs(rhs).max())


def test_static_platform_falls_with_no_tension(robot):
    qdd = robot.forward_dynamics(HOME, np.zeros(6), np.zeros(robot.n_cables))
    np.testing.assert_allclose(qdd, [0, 0, -robot.gravity, 0, 0, 0], atol=1e-14)


# ---------------------------------------------------------------- default robot
def test_default_robot_home_pose():
    """DEFAULT_ROBOT.md: at c = (0, 0, 1), Θ = 0 every cable is 2.916 m and holds 37.64 N."""
    robot = load_robot()
    assert robot.n_cables == 6
    np.testing.assert_allclose(robot.params, [15.0, 1.25, 0.75, 2.0, 0.0, 0.0, 0.0])
    assert robot.gravity == 9.81
    np.testing.assert_allclose(robot.cable_lengths(HOME), 2.916, atol=5e-4)
    np.testing.assert_allclose(robot.inverse_dynamics(HOME, np.zeros(6), np.zeros(6)), 37.64,
                               atol=5e-3)


def test_default_robot_anchors_follow_the_formula():
    """a_i = 0.5·(cos φ, sin φ, 0) + (0, 0, 0.1), φ = 90 + 120k ∓ 55°; b_i with 2.5, 3, ∓ 5°."""
    robot = load_robot()
    a, b = [], []
    for k in range(3):
        for sign in (-1, 1):
            phi = math.radians(90 + 120 * k + sign * 55)
            beta = math.radians(90 + 120 * k + sign * 5)
            a.append([0.5 * math.cos(phi), 0.5 * math.sin(phi), 0.1])
            b.append([2.5 * math.cos(beta), 2.5 * math.sin(beta), 3.0])
    np.testing.assert_allclose(robot.platform_anchors, a, rtol=0, atol=1e-12)
    np.testing.assert_allclose(robot.base_anchors, b, rtol=0, atol=1e-12)
    # and the rounded table of DEFAULT_ROBOT.md
    table_a = [(0.4096, 0.2868), (-0.4096, 0.2868), (-0.4532, 0.2113),
               (-0.0436, -0.4981), (0.0436, -0.4981), (0.4532, 0.2113)]
    table_b = [(0.2179, 2.4905), (-0.2179, 2.4905), (-2.2658, -1.0565),
               (-2.0479, -1.4339), (2.0479, -1.4339), (2.2658, -1.0565)]
    np.testing.assert_allclose(robot.platform_anchors[:, :2], table_a, atol=5e-5)
    np.testing.assert_allclose(robot.base_anchors[:, :2], table_b, atol=5e-5)


def test_default_robot_cables_lean_alternately():
    """Neighbouring cables lean in opposite tangential directions (yaw authority)."""
    robot = load_robot()
    lean = []
    for a, b in zip(robot.platform_anchors, robot.base_anchors, strict=True):
        tangent = np.array([-a[1], a[0], 0.0]) / np.linalg.norm(a[:2])
        lean.append(np.sign((b - a) @ tangent))
    assert lean == [-1.0, 1.0] * 3 or lean == [1.0, -1.0] * 3
    yaw_row = robot.structure_matrix(HOME)[5]
    assert np.ptp(np.sign(yaw_row)) == 2


def test_cable_lengths_match_geometry(robot, sample, ref):
    for _ in range(5):
        q = sample.pose()
        expected = ref.cable_lengths(q, robot.platform_anchors, robot.base_anchors)
        np.testing.assert_allclose(robot.cable_lengths(q), expected, rtol=1e-13)


# ------------------------------------------------------------------ eight cables
@pytest.mark.parametrize("method", [None, "closed-form", "qp"])
def test_eight_cables_distribute_within_limits(method, states, sample):
    lower, upper = 5.0, 400.0
    params = np.array([15.0, 1.25, 0.75, 2.0, 0.05, -0.03, 0.02])
    robot = CableRobot(*eight_cable_geometry(), params, tension_min=lower, tension_max=upper,
                       tension_method=method)
    assert robot.tension_method == (method or "closed-form")
    q, qd, qdd = states
    q = np.column_stack([0.2 * q[:, :2], np.full(BATCH, 1.0), 0.1 * q[:, 3:]])
    qd, qdd = 0.2 * qd, 0.3 * qdd
    tensions = robot.inverse_dynamics(q, qd, qdd)
    assert np.all(tensions >= lower - 1e-9) and np.all(tensions <= upper + 1e-9)
    for k in range(BATCH):
        wrench = (robot.mass_matrix(q[k]) @ qdd[k] + robot.coriolis_vector(q[k], qd[k])
                  + robot.gravity_vector(q[k]))
        np.testing.assert_allclose(robot.structure_matrix(q[k]) @ tensions[k], wrench, rtol=1e-8,
                                   atol=1e-8 * np.abs(wrench).max())
        np.testing.assert_allclose(robot.forward_dynamics(q[k], qd[k], tensions[k]), qdd[k],
                                   atol=1e-7)


def test_eight_cables_infeasible_wrench_raises():
    robot = CableRobot(*eight_cable_geometry(), np.array([15.0, 1.25, 0.75, 2.0, 0.0, 0.0, 0.0]),
                       tension_min=5.0, tension_max=400.0)
    falling_faster_than_gravity = np.array([0.0, 0.0, -20.0, 0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="wrench"):
        robot.inverse_dynamics(HOME, np.zeros(6), falling_faster_than_gravity)


# ------------------------------------------------------------------- bad input
def _default():
    return load_robot()


def _at_singularity():
    q = HOME.copy()
    q[4] = math.pi / 2
    return q


ZERO = np.zeros(6)
BAD_CALLS = [
    pytest.param(lambda r: r.mass_matrix(np.zeros(5)), r"\bq\b.*shape", id="q-shape"),
    pytest.param(lambda r: r.mass_matrix(np.zeros((2, 3, 6))), r"\bq\b.*shape", id="q-3d"),
    pytest.param(lambda r: r.mass_matrix(HOME, np.ones(6)), r"params.*shape", id="params-shape"),
    pytest.param(lambda r: r.coriolis_vector(HOME, np.zeros(7)), r"\bqd\b.*shape", id="qd-shape"),
    pytest.param(lambda r: r.regressor(HOME, ZERO, np.zeros(4)), r"\bqdd\b.*shape", id="qdd-shape"),
    pytest.param(lambda r: r.coriolis_vector(np.zeros((3, 6)), np.zeros((2, 6))), r"\bq\b.*\bqd\b",
                 id="batch-sizes"),
    pytest.param(lambda r: r.forward_dynamics(HOME, ZERO, np.zeros(5)), r"tensions.*shape",
                 id="tensions-shape"),
    pytest.param(lambda r: r.forward_dynamics(np.tile(HOME, (2, 1)), np.zeros((2, 6)),
                                              np.zeros((3, 6))), r"tensions", id="tensions-batch"),
    pytest.param(lambda r: r.mass_matrix(np.r_[np.nan, HOME[1:]]), r"\bq\b.*finite", id="q-nan"),
    pytest.param(lambda r: r.coriolis_vector(HOME, np.r_[ZERO[:5], np.inf]), r"\bqd\b.*finite",
                 id="qd-inf"),
    pytest.param(lambda r: r.inverse_dynamics(HOME, ZERO, np.r_[np.nan, ZERO[1:]]),
                 r"\bqdd\b.*finite", id="qdd-nan"),
    pytest.param(lambda r: r.forward_dynamics(HOME, ZERO, np.r_[np.inf, np.zeros(5)]),
                 r"tensions.*finite", id="tensions-inf"),
    pytest.param(lambda r: r.mass_matrix(HOME, np.r_[np.nan, np.ones(6)]), r"params.*finite",
                 id="params-nan"),
    pytest.param(lambda r: r.forward_dynamics(_at_singularity(), ZERO, np.zeros(6)),
                 r"q\[4\].*θ2.*singular", id="forward-euler-singularity"),
    pytest.param(lambda r: r.inverse_dynamics(_at_singularity(), ZERO, ZERO),
                 r"q\[4\].*θ2.*singular", id="inverse-euler-singularity"),
    pytest.param(lambda r: r.inverse_dynamics(np.vstack([HOME, _at_singularity()]),
                                              np.zeros((2, 6)), np.zeros((2, 6))),
                 r"q\[4\].*state 1", id="inverse-euler-singularity-batch"),
    pytest.param(lambda r: r.structure_matrix(np.r_[r.base_anchors[0] - r.platform_anchors[0],
                                                    0.0, 0.0, 0.0]),
                 r"cable 0.*zero length", id="zero-length-cable"),
]


@pytest.mark.parametrize(("call", "message"), BAD_CALLS)
def test_bad_calls_raise_value_error_naming_the_argument(call, message):
    with pytest.raises(ValueError, match=message):
        call(_default())


@pytest.mark.parametrize("call", [
    pytest.param(lambda r: r.mass_matrix(HOME, np.ones((2, 7))), id="single-q-batch-params"),
    pytest.param(lambda r: r.coriolis_vector(HOME, ZERO, np.ones((2, 7))), id="coriolis"),
    pytest.param(lambda r: r.gravity_vector(HOME, np.ones((2, 7))), id="gravity"),
    pytest.param(lambda r: r.mass_matrix(np.tile(HOME, (2, 1)), np.ones((3, 7))),
                 id="batch-size-mismatch"),
])
def test_params_batch_must_match_q(call):
    with pytest.raises(ValueError, match="params"):
        call(_default())


def _anchors():
    r = _default()
    return r.platform_anchors, r.base_anchors, r.params


BAD_ROBOTS = [
    pytest.param(lambda a, b, p: CableRobot(a[:, :2], b, p), r"platform_anchors.*shape",
                 id="platform-anchors-shape"),
    pytest.param(lambda a, b, p: CableRobot(a, b[:, :2], p), r"base_anchors.*shape",
                 id="base-anchors-shape"),
    pytest.param(lambda a, b, p: CableRobot(a[:5], b, p), r"platform_anchors.*base_anchors",
                 id="anchor-rows-differ"),
    pytest.param(lambda a, b, p: CableRobot(np.r_[a[:5], [[np.nan, 0, 0]]], b, p),
                 r"platform_anchors.*finite", id="anchor-nan"),
    pytest.param(lambda a, b, p: CableRobot(a[:5], b[:5], p), r"at least 6 cables",
                 id="fewer-than-6-cables"),
    pytest.param(lambda a, b, p: CableRobot(a[[0, 0, 1, 2, 3, 4]], b[[0, 0, 1, 2, 3, 4]], p),
                 r"cables 0 and 1.*coincident", id="coincident-anchors"),
    pytest.param(lambda a, b, p: CableRobot(a, b, p[:6]), r"params.*shape", id="params-shape"),
    pytest.param(lambda a, b, p: CableRobot(a, b, np.r_[-1.0, p[1:]]), r"params.*mass",
                 id="negative-mass"),
    pytest.param(lambda a, b, p: CableRobot(a, b, [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]),
                 r"params.*positive definite", id="table2-minus-convention-singular"),
    pytest.param(lambda a, b, p: CableRobot(a, b, p, gravity=np.inf), r"gravity.*finite",
                 id="gravity-inf"),
    pytest.param(lambda a, b, p: CableRobot(a, b, p, tension_min=-1.0), r"tension_min",
                 id="negative-tension-min"),
    pytest.param(lambda a, b, p: CableRobot(a, b, p, tension_min=10.0, tension_max=5.0),
                 r"tension_min.*tension_max", id="min-above-max"),
    pytest.param(lambda a, b, p: CableRobot(a, b, p, tension_max=np.ones(5)), r"tension_max.*shape",
                 id="tension-max-shape"),
    pytest.param(lambda a, b, p: CableRobot(a, b, p, tension_method="simplex"), r"tension_method",
                 id="unknown-method"),
    pytest.param(lambda a, b, p: CableRobot(np.r_[a, a[:2] * 0.5], np.r_[b, b[:2] * 0.9], p,
                                            tension_max=1000.0, tension_method="exact"),
                 r"exact.*6 cables",
                 id="exact-needs-6"),
]


@pytest.mark.parametrize(("make", "message"), BAD_ROBOTS)
def test_bad_robots_raise_value_error(make, message):
    with pytest.raises(ValueError, match=message):
        make(*_anchors())


def test_fewer_than_six_cables_names_the_argument():
    a, b, p = _anchors()
    with pytest.raises(ValueError, match="anchors"):
        CableRobot(a[:5], b[:5], p)


def test_singular_structure_matrix_for_inverse_dynamics():
    """All platform anchors at the centre of mass: no cable makes a moment, K has rank 3."""
    _, b, p = _anchors()
    robot = CableRobot(np.zeros((6, 3)), b, p)
    assert np.linalg.matrix_rank(robot.structure_matrix(HOME)) == 3
    with pytest.raises(ValueError, match="singular"):
        robot.inverse_dynamics(HOME, ZERO, ZERO)
    with pytest.raises(ValueError, match="singular"):
        robot.inverse_dynamics(np.tile(HOME, (3, 1)), np.zeros((3, 6)), np.zeros((3, 6)))


def test_singular_structure_matrix_one_platform_point():
    """All cables attached at one point off C: K = [I; [a]×] E has rank 3."""
    _, b, p = _anchors()
    robot = CableRobot(np.tile([0.0, 0.0, 0.1], (6, 1)), b, p)
    with pytest.raises(ValueError, match="singular"):
        robot.inverse_dynamics(HOME, ZERO, ZERO)


def test_newton_euler_structure_matrix_maps_to_the_generalised_one():
    """K = blkdiag(I3, Pᵀ) K_NE, single and batched."""
    from cablesim.generated.kinematics import euler_rate_matrix

    robot = _default()
    rng = np.random.default_rng(7)
    poses = HOME + 0.1 * rng.normal(size=(5, 6))
    batch = robot.newton_euler_structure_matrix(poses)
    for q, k_ne in zip(poses, batch, strict=True):
        np.testing.assert_allclose(robot.newton_euler_structure_matrix(q), k_ne, rtol=1e-13)
        k = robot.structure_matrix(q)
        np.testing.assert_allclose(k[:3], k_ne[:3], rtol=1e-13)
        np.testing.assert_allclose(k[3:], euler_rate_matrix(q).T @ k_ne[3:], rtol=1e-12, atol=1e-14)


def test_replace_keeps_every_field_it_is_not_given():
    robot = load_robot("suspended8").replace(  # pulleys, per-cable limits, closed-form distribution
        pulley_radii=np.full(8, 0.05), pulley_axes=np.tile([0.0, 0.0, 1.0], (8, 1)),
        tension_min=np.linspace(1.0, 8.0, 8), tension_method="closed-form")
    assert robot.has_pulleys and robot.tension_min[7] == 8.0
    heavier = robot.params.copy()
    heavier[0] *= 2
    copy = robot.replace(params=heavier, name="heavier")
    assert copy.name == "heavier" and copy.params[0] == 2 * robot.params[0]
    for field in ("platform_anchors", "base_anchors", "tension_min", "tension_max", "pulley_radii",
                  "pulley_axes"):
        np.testing.assert_array_equal(getattr(copy, field), getattr(robot, field), err_msg=field)
    assert (copy.gravity, copy.tension_method) == (robot.gravity, robot.tension_method)
    with pytest.raises(TypeError, match="takes platform_anchors"):
        robot.replace(mass=3.0)
    with pytest.raises(ValueError, match="gravity"):
        robot.replace(gravity=-1.0)


def test_a_robot_pickles_as_the_robot_it_is():
    """What a Dask worker gets (its kernels are modules, which do not pickle): every field,
    and the same structure matrix and dynamics."""
    import pickle

    from cablesim.model.cables import CableModel

    robot = load_robot("suspended8").replace(
        pulley_radii=np.r_[0.05, np.zeros(7)], pulley_axes=np.tile([0.0, 0.0, 1.0], (8, 1)),
        tension_min=np.linspace(1.0, 8.0, 8), tension_floor=10.0, tension_method="qp",
        cable_models=[CableModel(), *[CableModel("elastic", axial_stiffness=1e5)] * 7], name="copied")
    copy = pickle.loads(pickle.dumps(robot))
    for field in ("platform_anchors", "base_anchors", "params", "tension_min", "tension_max", "tension_floor",
                  "pulley_radii", "pulley_axes"):
        np.testing.assert_array_equal(getattr(copy, field), getattr(robot, field), err_msg=field)
    assert (copy.gravity, copy.tension_method, copy.name, copy.cable_models) == (
        robot.gravity, robot.tension_method, robot.name, robot.cable_models)
    q = np.array([0.1, -0.2, 1.4, 0.05, -0.03, 0.2])
    np.testing.assert_array_equal(copy.structure_matrix(q), robot.structure_matrix(q))
    np.testing.assert_array_equal(copy.mass_matrix(q), robot.mass_matrix(q))


def test_inverse_dynamics_names_the_floor_as_the_lower_limit_it_could_not_meet():
    robot = load_robot("suspended8").replace(tension_method="min-2-norm", tension_floor=300.0)
    with pytest.raises(ValueError, match=r"no tensions within \[300, 500\] N"):
        robot.inverse_dynamics([0.0, 0.0, 1.5, 0.0, 0.0, 0.0], np.zeros(6), np.zeros(6))
