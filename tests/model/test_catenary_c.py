"""The catenary and the platform's statics in C (cablesim/native/csrc/catenary.c, statics.c)
against the independent Python reference (tests/catenary_reference.py,
tests/statics_reference.py) on thousands of random spans and on robots, against the
cable's own geometry (its tangents), and against a Newton-Euler balance of the platform
computed from the reference cable ends. The closed forms (Irvine's against the integrated
ODE, the parabola, the inextensible catenary, EA → ∞, w → 0) run on the C law through
tests/model/test_cables.py."""

import math

import numpy as np
import pytest

import cablesim
from cablesim.checks import CATENARY_SPAN_RTOL
from cablesim.io import robot_file
from cablesim.model import statics
from cablesim.model.cables import cable_end, catenary_span, make_model, solve_catenary, unstretched_length
from cablesim.native import calls, structs
from tests import catenary_reference as reference
from tests import statics_reference

KINDS = ("taut", "slack", "vertical", "near-vertical", "base-below")


def random_spans(kind, count, rng):
    """(h, v, L0, EA, w) of ``kind``: chords of 0.3 to 100 m, EA of 10³ to 10⁹ N, w of 0.01
    to 100 N/m; taut cables shorter than their chord by 10⁻⁶ to 1 %, slack ones up to 50 %
    longer, vertical and near-vertical (h = 10⁻⁹ to 10⁻³ of the chord) ones taut, hanging up
    or down, base below the platform at any length."""
    for _ in range(count):
        chord = 10 ** rng.uniform(-0.5, 2)
        angle = rng.uniform(-1.4, 1.4)
        h, v = chord * math.cos(angle), chord * math.sin(angle)
        stretch = 1 - 10 ** rng.uniform(-6, -2)
        if kind == "vertical":
            h, v = 0.0, chord * rng.choice([-1.0, 1.0])
        elif kind == "near-vertical":
            h, v = chord * 10 ** rng.uniform(-9, -3), chord * rng.choice([-1.0, 1.0])
        elif kind == "base-below":
            v = -abs(v)
            stretch = 1 + rng.uniform(-0.01, 0.5)
        elif kind == "slack":
            stretch = 1 + rng.uniform(0.0, 0.5)
        yield h, v, math.hypot(h, v) * stretch, 10 ** rng.uniform(3, 9), 10 ** rng.uniform(-2, 2)


@pytest.mark.parametrize("kind", KINDS)
def test_c_solves_every_span_as_the_python_reference(kind):
    rng = np.random.default_rng(KINDS.index(kind))
    worst, solved = 0.0, 0
    for h, v, L0, ea, w in random_spans(kind, 1000, rng):
        try:
            expected = reference.solve_catenary(h, v, L0, ea, w)
        except ValueError:  # a vertical cable hanging folded: C says so too
            with pytest.raises(ValueError, match="folds over"):
                solve_catenary(h, v, L0, ea, w)
            continue
        H, V, _ = solve_catenary(h, v, L0, ea, w)
        scale = math.hypot(expected[0], expected[1]) + w * L0
        worst = max(worst, abs(H - expected[0]) / scale, abs(V - expected[1]) / scale)
        solved += 1
    assert worst <= 1e-10
    assert solved >= (500 if kind == "vertical" else 1000)  # heavy short stretches fold


def test_c_cable_ends_in_space_match_the_python_reference():
    rng = np.random.default_rng(7)
    worst = 0.0
    for _ in range(2000):
        A = rng.uniform(-5, 5, 3)
        B = A + rng.normal(size=3) * 10 ** rng.uniform(-0.5, 1.5)
        chord = float(np.linalg.norm(B - A))
        kind = rng.choice(["catenary", "elastic"])
        fields = {"weight_per_metre": 10 ** rng.uniform(-2, 1.5)} if kind == "catenary" else {}
        model = make_model(kind, axial_stiffness=10 ** rng.uniform(3, 8), **fields)
        L0 = chord * (1 + rng.uniform(-0.01, 0.2))
        try:
            expected = reference.cable_end(model, A, B, L0)
        except ValueError:
            continue
        found = cable_end(model, A, B, L0)
        tension = expected.tension_base + 1e-300
        for name in ("force", "tension_platform", "tension_base", "horizontal", "vertical"):
            difference = np.nan_to_num(np.asarray(getattr(found, name)) - getattr(expected, name))
            worst = max(worst, float(np.abs(difference).max()) / tension)
        for name in ("direction", "direction_base"):
            worst = max(worst, float(np.abs(getattr(found, name) - getattr(expected, name)).max()))
        stiffness = np.abs(expected.stiffness).max() + 1e-300
        worst = max(worst, float(np.abs(found.stiffness - expected.stiffness).max()) / stiffness,
                    abs(found.axial - expected.axial) / stiffness)
        if kind == "catenary":
            flexibility = np.abs(expected.flexibility).max()
            worst = max(worst, float(np.abs(found.flexibility - expected.flexibility).max()) / flexibility)
    assert worst <= 1e-10


def test_c_winds_the_same_lengths_for_a_tension_as_the_python_reference():
    rng = np.random.default_rng(11)
    worst, wound, refused = 0.0, 0, 0
    for _ in range(2000):
        A = rng.uniform(-5, 5, 3)
        B = A + rng.normal(size=3) * 10 ** rng.uniform(-0.5, 1.5)
        if rng.uniform() < 0.1:
            B[:2] = A[:2]  # vertical
        model = make_model("catenary", axial_stiffness=10 ** rng.uniform(3, 8),
                           weight_per_metre=10 ** rng.uniform(-2, 1.5))
        tension = 10 ** rng.uniform(-1, 4)
        try:
            expected = reference.unstretched_length(model, A, B, tension)
        except ValueError:  # too light a tension for the cable's weight: C refuses it too
            with pytest.raises(ValueError, match="cannot span"):
                unstretched_length(model, A, B, tension)
            refused += 1
            continue
        L0 = unstretched_length(model, A, B, tension)
        worst = max(worst, abs(L0 - expected) / expected)
        wound += 1
        # the round trip, to the force of the span's tolerance as a strain: EA · 2·10⁻¹³
        assert cable_end(model, A, B, L0).tension_platform == pytest.approx(
            tension, rel=1e-9, abs=2 * CATENARY_SPAN_RTOL * model.axial_stiffness)
    assert worst <= 1e-10
    assert wound > 1000 and refused > 0


def test_the_wound_lengths_rate_is_its_derivative_as_the_anchor_moves():
    # C's implicit derivative against central differences of C's length along the motion,
    # and the base tension against the cable end wound so.
    rng = np.random.default_rng(5)
    for _ in range(200):
        A, velocity = rng.uniform(-1, 1, 3), rng.normal(size=3)
        B = A + np.append(rng.uniform(-8, 8, 2), rng.uniform(1, 8))
        if rng.uniform() < 0.1:
            B[:2], velocity[:2] = A[:2], 0.0  # vertical, moving along it
        ea, w, tension = 10 ** rng.uniform(4, 7), 10 ** rng.uniform(-1, 1), 10 ** rng.uniform(1.5, 3)
        status, L0, rate, base = calls.wound_length(ea, w, A, B, tension, velocity)
        assert status == structs.STATICS["ok"]
        step = 1e-4
        ahead, behind = (calls.wound_length(ea, w, A + s * step * velocity, B, tension)[1] for s in (1, -1))
        assert rate == pytest.approx((ahead - behind) / (2 * step), rel=1e-6, abs=1e-9)
        end = cable_end(make_model("catenary", axial_stiffness=ea, weight_per_metre=w), A, B, L0)
        assert base == pytest.approx(end.tension_base, rel=1e-9, abs=2 * CATENARY_SPAN_RTOL * ea)
    # the elastic line: l EA/(EA + t), l̇ EA/(EA + t) with l̇ = −e·ȧ
    _, L0, rate, base = calls.wound_length(1e5, 0.0, np.zeros(3), [3.0, 0.0, 4.0], 100.0, [0.6, 0.0, 0.8])
    ratio = 1e5 / (1e5 + 100.0)
    assert (L0, rate, base) == pytest.approx((5.0 * ratio, -ratio, 100.0), rel=1e-15)


@pytest.mark.parametrize(("A", "B"), [([0.0, 0.0, 0.0], [12.0, 3.0, 4.0]),
                                      ([1.0, 2.0, 8.0], [6.0, -2.0, 0.5]),
                                      ([0.0, 0.0, 0.0], [1e-4, 0.0, 10.0])],
                         ids=["rising", "base-below", "near-vertical"])
def test_the_tangents_at_both_ends_are_the_shapes(A, B):
    # The curve's first and last 10⁻⁶ of unstretched length (Irvine's span of those pieces,
    # as cable_shape draws it) point along the tangents.
    model = make_model("catenary", axial_stiffness=1e5, weight_per_metre=3.0)
    A, B = np.array(A), np.array(B)
    L0 = 1.01 * np.linalg.norm(B - A)
    end = cable_end(model, A, B, L0)
    across = np.append((B - A)[:2] / np.linalg.norm((B - A)[:2]), 0.0)

    def point(s):  # the cable at unstretched arc length s from A
        x, z = catenary_span(end.horizontal, end.vertical - 3.0 * L0 + 3.0 * s, s, 1e5, 3.0)
        return A + x * across + [0.0, 0.0, z]

    first, last = point(1e-6 * L0) - A, point((1 - 1e-6) * L0) - B
    assert end.direction == pytest.approx(first / np.linalg.norm(first), abs=1e-5)
    assert end.direction_base == pytest.approx(last / np.linalg.norm(last), abs=1e-5)
    assert end.force == pytest.approx(end.tension_platform * end.direction, rel=1e-14)
    # The base's support pulls the cable with (H, V): the cable pulls it back along its tangent.
    pull = end.horizontal * np.append((B - A)[:2] / np.linalg.norm((B - A)[:2]), 0.0)
    assert -end.tension_base * end.direction_base == pytest.approx(pull + [0.0, 0.0, end.vertical], rel=1e-13)


@pytest.mark.parametrize("v", [10.0, -10.0])
@pytest.mark.parametrize("L0", [10.1, 12.0, 30.0])
def test_a_slack_cable_hanging_almost_vertically_folds_as_two_hanging_strands(L0, v):
    # h → 0 with L0 > |v|: two vertical strands from the fold, the upper one s_B of unstretched
    # length, stretched by its own weight: s_B − s_A + w (s_B² − s_A²)/2EA = v, s_A + s_B = L0, and
    # V = w s_B. (Python's reference overflows here: cosh of Peyrot and Goulois' λ ≈ 10⁹; C
    # takes its coth as 1/tanh.)
    ea, w = 1e5, 3.0
    s_b = 0.5 * (L0 + v / (1 + w * L0 / (2 * ea)))
    H, V, _ = solve_catenary(1e-9, v, L0, ea, w)
    assert V == pytest.approx(w * s_b, rel=1e-9)
    assert 0 < H < 1e-9


def test_c_says_why_it_has_no_catenary():
    ok, bad, folded = (structs.STATICS[k] for k in ("ok", "bad-input", "folded"))
    assert calls.catenary_solve(10.0, 2.0, 11.0, 1e5, 1.0)[0] == ok
    for h, v, L0, ea, w in ((-1.0, 2.0, 3.0, 1e5, 1.0), (1.0, 2.0, 0.0, 1e5, 1.0), (1.0, 2.0, 3.0, 1e5, 0.0),
                            (1.0, math.nan, 3.0, 1e5, 1.0), (1.0, 2.0, 3.0, -1.0, 1.0)):
        assert calls.catenary_solve(h, v, L0, ea, w)[0] == bad
    assert calls.catenary_solve(0.0, 5.0, 8.0, 1e5, 1.0)[0] == folded  # hangs longer than its span
    assert calls.catenary_solve(0.0, -5.0, 8.0, 1e5, 1.0)[0] == folded
    assert calls.cable_end(1e5, 1.0, np.ones(3), np.ones(3), 1.0)[0] == bad  # the ends coincide
    assert calls.catenary_flexibility(0.0, 0.0, 1.0, 1e5, 0.0)[0] == bad  # no tension anywhere


# ------------------------------------------------------------------ forward kinematics with sag
POSE = np.array([0.1, -0.05, 1.2, 0.05, -0.03, 0.1])


def newton_euler_balance(robot, q, ends):
    """Σ forces + weight and Σ moments about the centre of mass (world frame) from the
    anchors' world positions: the platform's balance without the q-coordinates."""
    R = robot.rotation_matrix(q)
    c = q[:3] + R @ robot.center_of_mass
    forces = np.array([e.force for e in ends])
    anchors = q[:3] + robot.platform_anchors @ R.T
    weight = np.array([0.0, 0.0, -robot.params[0] * robot.gravity])
    return forces.sum(axis=0) + weight, np.cross(anchors - c, forces).sum(axis=0)


def reference_ends(robot, q, lengths):
    R = robot.rotation_matrix(q)
    return [reference.cable_end(m, q[:3] + R @ a, b, L0)
            for m, a, b, L0 in zip(robot.cable_models, robot.platform_anchors, robot.base_anchors, lengths,
                                   strict=True)]


def start(name):
    """The pose the robot file's trajectory starts at, a little turned."""
    return robot_file.load(name).trajectory.evaluate(0.0)[0] + [0.0, 0.0, 0.0, 0.02, -0.01, 0.03]


def sagging(name, ea, w):
    robot = robot_file.load(name).robot
    return robot.replace(cable_models=make_model("catenary", axial_stiffness=ea, weight_per_metre=w))


CASES = {"default, EA = 1e5 N, w = 2 N/m": ("default", 1e5, 2.0),
         "suspended8, steel rope": ("suspended8", 7.3e5, 0.61),
         "cogiro, steel rope": ("cogiro", 7.3e5, 0.61)}


@pytest.mark.parametrize("case", CASES)
def test_forward_kinematics_with_sag_matches_the_python_reference_and_balances(case):
    robot = sagging(*CASES[case])
    q = POSE if case.startswith("default") else start(CASES[case][0])
    rigid = robot.inverse_dynamics(q, np.zeros(6), np.zeros(6))
    lengths = statics.unstretched_lengths(robot, q, rigid)
    found = statics.equilibrium(robot, lengths, q)
    expected = statics_reference.equilibrium(robot, lengths, q)
    assert found.q == pytest.approx(expected.q, abs=1e-9)
    assert 1e-7 < np.abs(found.q - q).max()  # the catenaries' tangents moved it off the pose
    force, moment = newton_euler_balance(robot, found.q, reference_ends(robot, found.q, lengths))
    weight = robot.params[0] * robot.gravity
    assert np.abs(force).max() <= 1e-9 * weight
    assert np.abs(moment).max() <= 1e-9 * weight
    rounding = 64 * np.finfo(float).eps * sum(m.axial_stiffness for m in robot.cable_models)
    assert found.residual <= 1e-10 * (weight + found.tensions_platform.max()) + rounding


def test_a_warm_start_finds_the_same_pose_in_fewer_steps():
    robot = sagging("suspended8", 7.3e5, 0.61)
    q0 = start("suspended8")
    lengths = statics.unstretched_lengths(robot, q0, robot.inverse_dynamics(q0, np.zeros(6), np.zeros(6)))
    before = statics.equilibrium(robot, lengths, q0)
    wound = lengths + 1e-3 * np.sin(np.arange(robot.n_cables))  # the winches moved a millimetre
    cold = statics.equilibrium(robot, wound, q0)
    warm = statics.equilibrium(robot, wound, before.q, previous=before)
    assert warm.q == pytest.approx(cold.q, abs=1e-10)
    assert warm.q == pytest.approx(statics_reference.equilibrium(robot, wound, before.q).q, abs=1e-9)
    assert warm.iterations <= cold.iterations


def test_c_says_why_it_finds_no_equilibrium():
    elastic = cablesim.load_robot().replace(cable_models=make_model("elastic", axial_stiffness=1e5))
    with pytest.raises(ValueError, match="no static equilibrium found"):
        statics.equilibrium(elastic, 3 * elastic.cable_lengths(POSE), POSE)  # every cable slack
    robot = sagging("default", 1e5, 2.0)
    q = POSE.copy()
    R = robot.rotation_matrix(q)
    below = robot.base_anchors[0] - R @ robot.platform_anchors[0]  # cable 0's base right above it
    q[:3] = below - [0.0, 0.0, 2.0]
    with pytest.raises(ValueError, match="cable 0: a vertical span of 2 m .* folds over"):
        statics.equilibrium(robot, np.full(6, 5.0), q)


def test_elastic_and_catenary_cables_mix():
    base = cablesim.load_robot()
    models = [make_model("elastic", axial_stiffness=2e5)] * 3 + [make_model("catenary", axial_stiffness=1e5,
                                                                            weight_per_metre=2.0)] * 3
    robot = base.replace(cable_models=models)
    lengths = statics.unstretched_lengths(robot, POSE, robot.inverse_dynamics(POSE, np.zeros(6), np.zeros(6)))
    found = statics.equilibrium(robot, lengths, POSE)
    assert found.q == pytest.approx(statics_reference.equilibrium(robot, lengths, POSE).q, abs=1e-9)
    assert np.isnan(found.ends[0].horizontal) and found.ends[5].horizontal > 0
