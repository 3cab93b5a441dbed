"""The cable models against physics: Irvine's closed form against a numerical integration
of the cable's equilibrium, the parabola and the inextensible catenary as limits, the
elastic line as w → 0 and the rigid chord as EA → ∞, the end stiffness against finite
differences, and the checks of every field."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_bvp, solve_ivp
from scipy.optimize import fsolve

from cablesim.model.cables import (
    RIGID,
    cable_end,
    cable_shape,
    catenary_flexibility,
    catenary_span,
    make_model,
    models_for,
    solve_catenary,
    unstretched_length,
)

EA, W = 7.3e5, 0.61  # a 4 mm steel wire rope (docs/cables.md)


def integrate(H, V, L0, ea, w):
    """The cable's equilibrium as an ODE in unstretched arc length s from A: dT/ds = w ẑ
    (its weight), dX/ds = (1 + |T|/EA) T/|T| (the stretched tangent), from T(0) = (H, V − wL0)
    at A. Returns (x, z) at s = L0 and T there (the force at B)."""
    def rhs(s, y):
        tx, tz = y[2], y[3]
        tau = math.hypot(tx, tz)
        stretch = 1.0 + tau / ea
        return [stretch * tx / tau, stretch * tz / tau, 0.0, w]

    sol = solve_ivp(rhs, (0.0, L0), [0.0, 0.0, H, V - w * L0], rtol=1e-12, atol=1e-12, method="DOP853")
    return sol.y[:2, -1], sol.y[2:, -1]


# Spans: a sagging one, a taut one, base below the platform, a long slack loop, steep.
CASES = [(14.0, 5.0, 15.5), (14.0, 5.0, 14.9), (10.0, -3.0, 11.0), (8.0, 2.0, 14.0), (1.0, 12.0, 12.05)]


@pytest.mark.parametrize(("h", "v", "L0"), CASES)
def test_irvines_closed_form_matches_the_integrated_equilibrium(h, v, L0):
    H, V, _ = solve_catenary(h, v, L0, EA, W)
    end, force = integrate(H, V, L0, EA, W)
    assert end == pytest.approx([h, v], abs=1e-8)
    assert force == pytest.approx([H, V], rel=1e-12)  # the weight hangs between the ends


@pytest.mark.parametrize(("h", "v", "L0"), CASES)
def test_a_shooting_solver_on_the_ode_finds_the_same_end_forces(h, v, L0):
    H, V, _ = solve_catenary(h, v, L0, EA, W)
    start = np.array([H, V]) * 1.05
    shot = fsolve(lambda p: integrate(p[0], p[1], L0, EA, W)[0] - [h, v], start, xtol=1e-13)
    assert shot == pytest.approx([H, V], rel=1e-7)


@pytest.mark.parametrize(("h", "v", "L0"), CASES)
def test_a_boundary_value_solve_of_the_ode_finds_the_same_end_forces(h, v, L0):
    # The shape X(s) with both ends fixed and the end force (H, V) as unknown parameters,
    # from a straight line and the weight shared equally: nothing from the closed form.
    def rhs(s, y, p):
        tx, tz = p[0] + 0.0 * s, p[1] - W * L0 + W * s
        tau = np.hypot(tx, tz)
        return np.vstack([(1 + tau / EA) * tx / tau, (1 + tau / EA) * tz / tau])

    def ends(ya, yb, p):
        return np.array([ya[0], ya[1], yb[0] - h, yb[1] - v])

    s = np.linspace(0.0, L0, 200)
    line = np.vstack([s / L0 * h, s / L0 * v])
    guess = [W * L0, 0.5 * W * L0 + W * L0 * v / max(h, 1.0)]
    solved = solve_bvp(rhs, ends, s, line, p=guess, tol=1e-10, max_nodes=100000)
    assert solved.success
    H, V, _ = solve_catenary(h, v, L0, EA, W)
    assert solved.p == pytest.approx([H, V], rel=1e-9)


def test_the_flexibility_is_the_derivative_of_the_span():
    for h, v, L0 in CASES:
        H, V, _ = solve_catenary(h, v, L0, EA, W)
        F = catenary_flexibility(H, V, L0, EA, W)
        step = 1e-6 * math.hypot(H, V)
        fd = np.column_stack([(np.array(catenary_span(H + dh, V + dv, L0, EA, W))
                               - catenary_span(H - dh, V - dv, L0, EA, W)) / (2 * step)
                              for dh, dv in ((step, 0.0), (0.0, step))])
        assert F == pytest.approx(fd, rel=1e-6, abs=1e-12 * np.abs(F).max())
        assert F[0, 1] == F[1, 0]


def test_the_shape_is_the_integrated_curve():
    model = make_model("catenary", axial_stiffness=1e4, weight_per_metre=W)  # stretches visibly
    A, B = np.array([0.5, -0.3, 1.0]), np.array([9.0, 4.0, 6.0])
    L0 = 1.02 * np.linalg.norm(B - A)
    end = cable_end(model, A, B, L0)
    h, v = np.linalg.norm((B - A)[:2]), (B - A)[2]
    H, V, _ = solve_catenary(h, v, L0, 1e4, W)
    s = np.linspace(0.0, L0, 41)

    def rhs(_, y):
        tau = math.hypot(y[2], y[3])
        return [(1 + tau / 1e4) * y[2] / tau, (1 + tau / 1e4) * y[3] / tau, 0.0, W]

    path = solve_ivp(rhs, (0.0, L0), [0.0, 0.0, H, V - W * L0], t_eval=s, rtol=1e-12, atol=1e-12,
                     method="DOP853").y
    across = (B - A)[:2] / h
    expected = A + np.column_stack([path[0] * across[0], path[0] * across[1], path[1]])
    shape = cable_shape(model, A, B, L0, points=41)
    assert np.abs(shape - expected).max() < 1e-8
    assert end.force == pytest.approx([H * across[0], H * across[1], V - W * L0], rel=1e-12)


def test_small_sag_is_the_parabola():
    # Level span h, sag d ≪ h: H = w h²/(8 d) and L = h + 8 d²/(3 h) (Irvine 1981, §1.2).
    h, d, w = 10.0, 0.05, 1.0
    L0 = h + 8 * d * d / (3 * h)
    H, V, _ = solve_catenary(h, 0.0, L0, 1e14, w)
    assert H == pytest.approx(w * h * h / (8 * d), rel=1e-4)
    assert V == pytest.approx(w * L0 / 2, rel=1e-12)  # half the weight at each end
    model = make_model("catenary", axial_stiffness=1e14, weight_per_metre=w)
    mid = cable_shape(model, np.zeros(3), np.array([h, 0.0, 0.0]), L0, points=101)[50]
    assert mid == pytest.approx([h / 2, 0.0, -d], abs=1e-5)


@pytest.mark.parametrize(("h", "v"), [(20.0, 0.0), (20.0, 7.0), (5.0, -15.0)])
def test_inextensible_limit_is_the_classical_catenary(h, v):
    # For EA → ∞: L² − v² = (2 a sinh(h / 2a))², a = H/w (the catenary through both ends).
    L0 = 1.1 * math.hypot(h, v)
    H, _, _ = solve_catenary(h, v, L0, 1e15, W)
    a = H / W
    assert L0 * L0 - v * v == pytest.approx((2 * a * math.sinh(h / (2 * a))) ** 2, rel=1e-9)


def test_a_weightless_catenary_is_the_elastic_line():
    A, B = np.array([0.3, -0.2, 1.0]), np.array([5.0, 2.0, 6.0])
    elastic = make_model("elastic", axial_stiffness=EA)
    L0 = 0.999 * np.linalg.norm(B - A)
    line = cable_end(elastic, A, B, L0)
    for w in (1e-6, 1e-9):
        sagging = cable_end(make_model("catenary", axial_stiffness=EA, weight_per_metre=w), A, B, L0)
        assert sagging.force == pytest.approx(line.force, rel=10 * w)
        assert sagging.stiffness == pytest.approx(line.stiffness, rel=1e3 * w, abs=1e3 * w * line.axial)
        assert sagging.tension_base - sagging.tension_platform == pytest.approx(
            w * L0 * (B - A)[2] / np.linalg.norm(B - A), rel=1e-3)  # the weight along the chord
    zero = cable_end(make_model("catenary", axial_stiffness=EA, weight_per_metre=0.0), A, B, L0)
    assert np.array_equal(zero.force, line.force)


def test_infinite_stiffness_gives_the_rigid_lengths():
    A, B = np.array([0.0, 0.0, 0.0]), np.array([3.0, 4.0, 12.0])
    chord = 13.0
    assert unstretched_length(RIGID, A, B, 500.0) == chord
    for ea in (1e9, 1e12):
        elastic = unstretched_length(make_model("elastic", axial_stiffness=ea), A, B, 500.0)
        assert chord - elastic == pytest.approx(chord * 500.0 / ea, rel=1e-6)
        light = make_model("catenary", axial_stiffness=ea, weight_per_metre=1e-6)
        assert unstretched_length(light, A, B, 500.0) == pytest.approx(chord, abs=10 * chord * 500.0 / ea)


@pytest.mark.parametrize("kind", ["elastic", "catenary"])
@pytest.mark.parametrize("B", [[6.0, -3.0, 8.0], [1e-7, 0.0, 9.0], [0.0, 0.0, 9.0], [7.0, 1.0, -2.0]])
def test_unstretched_length_gives_back_its_tension(kind, B):
    model = make_model(kind, axial_stiffness=EA, **({"weight_per_metre": W} if kind == "catenary" else {}))
    A = np.array([0.2, 0.1, 0.5])
    B = A + B  # B[:2] = 0: a vertical span
    for tension in (5.0, 200.0, 4000.0):
        L0 = unstretched_length(model, A, B, tension)
        end = cable_end(model, A, B, L0)
        assert end.tension_platform == pytest.approx(tension, rel=1e-9)


@pytest.mark.parametrize("kind", ["elastic", "catenary"])
@pytest.mark.parametrize("B", [[6.0, -3.0, 8.0], [1e-6, 2e-6, 9.0], [0.0, 0.0, 9.0], [7.0, 1.0, -2.0],
                               [12.0, 0.0, 1.0]])
def test_end_stiffness_is_the_derivative_of_the_end_force(kind, B):
    model = make_model(kind, axial_stiffness=1e4, **({"weight_per_metre": 2.0} if kind == "catenary" else {}))
    A = np.array([0.2, 0.1, 0.5])
    B = A + B  # B[:2] = 0: a vertical span
    L0 = unstretched_length(model, A, B, 30.0)
    end = cable_end(model, A, B, L0)
    step = 1e-6
    fd = np.column_stack([-(cable_end(model, A + step * e, B, L0).force
                            - cable_end(model, A - step * e, B, L0).force) / (2 * step) for e in np.eye(3)])
    assert end.stiffness == pytest.approx(fd, rel=1e-5, abs=1e-6 * np.abs(end.stiffness).max())
    assert np.allclose(end.stiffness, end.stiffness.T)
    assert end.axial == pytest.approx(end.direction @ end.stiffness @ end.direction)


def test_a_catenary_leaves_the_platform_along_its_tangent():
    model = make_model("catenary", axial_stiffness=EA, weight_per_metre=W)
    A, B = np.zeros(3), np.array([12.0, 5.0, 4.0])
    L0 = 1.01 * np.linalg.norm(B)
    end = cable_end(model, A, B, L0)
    shape = cable_shape(model, A, B, L0, points=20001)
    tangent = (shape[1] - shape[0]) / np.linalg.norm(shape[1] - shape[0])
    assert tangent == pytest.approx(end.direction, abs=1e-3)
    chord = B / np.linalg.norm(B)
    assert np.degrees(np.arccos(chord @ end.direction)) > 1.0  # not the chord
    assert shape[-1] == pytest.approx(B)
    assert end.tension_base > end.tension_platform  # the base carries the cable's weight


def test_an_elastic_cable_pulls_only_while_stretched():
    model = make_model("elastic", axial_stiffness=1e3, damping=2.0)
    A, B = np.zeros(3), np.array([0.0, 0.0, 2.0])
    assert cable_end(model, A, B, 2.5).tension_platform == 0.0
    assert np.all(cable_end(model, A, B, 2.5).stiffness == 0.0)
    stretched = cable_end(model, A, B, 1.6)
    assert stretched.tension_platform == pytest.approx(1e3 * 0.4 / 1.6)
    assert stretched.axial == pytest.approx(1e3 / 1.6)


@pytest.mark.parametrize("B", [[0.0, 0.0, 3.0], [1.2, -0.8, 2.5]])
def test_a_mass_on_one_elastic_cable_bounces_and_swings_at_its_closed_form_frequencies(B):
    # A point mass m hanging from one cable (its weight a constant force): m δẍ = −S δx, so
    # the eigenvalues of S/m are the spring's ω² = EA/(L0 m) along the cable and the
    # pendulum's ω² = g/l across it, l the stretched length.
    ea, m, g = 5e4, 3.0, 9.81
    B = np.array(B)
    model = make_model("elastic", axial_stiffness=ea)
    A = B - [0.0, 0.0, np.linalg.norm(B)]  # right below B: the cable holds m g straight up
    L0 = unstretched_length(model, A, B, m * g)
    end = cable_end(model, A, B, L0)
    assert end.force == pytest.approx([0.0, 0.0, m * g], rel=1e-12)
    omega2 = np.linalg.eigvalsh(end.stiffness / m)
    length = np.linalg.norm(B - A)
    assert omega2 == pytest.approx(sorted([g / length, g / length, ea / (L0 * m)]), rel=1e-12)


def test_model_fields_are_checked_by_name():
    with pytest.raises(ValueError, match=r"cables\[2\]\.axial_stiffness must be in \(0, 1e\+15\] N, got 0"):
        make_model("elastic", "cables[2]", axial_stiffness=0.0)
    with pytest.raises(ValueError, match=r"c\.weight_per_metre must be in \[0, 1e\+15\] N/m, got -1"):
        make_model("catenary", "c", axial_stiffness=1e5, weight_per_metre=-1.0)
    with pytest.raises(ValueError, match=r"c\.damping must be in \[0, 1e\+15\] N·s"):
        make_model("elastic", "c", axial_stiffness=1e5, damping=-0.5)
    with pytest.raises(ValueError, match="the elastic model has no weight_per_metre"):
        make_model("elastic", "c", axial_stiffness=1e5, weight_per_metre=1.0)
    with pytest.raises(ValueError, match="c.model must be one of rigid, elastic, catenary"):
        make_model("spring", "c")
    with pytest.raises(ValueError, match="c.axial_stiffness: missing"):
        make_model("catenary", "c", weight_per_metre=1.0)
    with pytest.raises(ValueError, match="one model per cable"):
        models_for([RIGID] * 3, 6)


def test_a_span_the_cable_cannot_hold_is_refused_clearly():
    model = make_model("catenary", axial_stiffness=EA, weight_per_metre=50.0)
    with pytest.raises(ValueError, match="cannot span h = 20 m, v = 0 m with a tension of 1 N"):
        unstretched_length(model, np.zeros(3), np.array([20.0, 0.0, 0.0]), 1.0)
    with pytest.raises(ValueError, match="folds over"):
        solve_catenary(0.0, 5.0, 8.0, EA, W)
    with pytest.raises(ValueError, match="rigid cable's tension is not a function"):
        cable_end(RIGID, np.zeros(3), np.ones(3), 1.0)
    with pytest.raises(ValueError, match="the cable's ends coincide"):
        cable_end(make_model("elastic", axial_stiffness=EA), np.ones(3), np.ones(3), 1.0)


def test_a_hanging_cable_heavier_than_its_load_is_wound_to_its_closed_form_length():
    """Vertical, B 2 m above A, 40 N/m against 19.6 N at A: l = L0 + (t L0 + w L0²/2)/EA."""
    ea, w, t, span = 2e5, 40.0, 19.62, 2.0
    model = make_model("catenary", axial_stiffness=ea, weight_per_metre=w)
    L0 = unstretched_length(model, np.zeros(3), np.array([0.0, 0.0, span]), t)
    assert L0 == pytest.approx((-(ea + t) + math.sqrt((ea + t) ** 2 + 2 * w * ea * span)) / w, rel=1e-12)
