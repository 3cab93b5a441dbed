"""The Python reference of the catenary cable, for the tests and the bench: Irvine's span and
flexibility, the Newton solve, the 3-D cable end and the wound length for a tension
(unstretched_length) as cablesim had them in Python before
the C port (cablesim/native/csrc/catenary.c is the law cablesim runs). Independent code: the
tests hold the C law to it on thousands of spans, as to the closed forms."""

from __future__ import annotations

import math

import numpy as np

from cablesim.checks import CATENARY_SPAN_RTOL
from cablesim.model.cables import CableEnd, CableModel

MAX_ITERATIONS = 60


def _asinhc(s: float) -> float:
    """asinh(s)/s, 1 at s = 0."""
    return 1.0 - s * s / 6.0 + 0.075 * s**4 if abs(s) < 1e-4 else math.asinh(s) / s


def _asinh_term(H: float, V: float, L0: float, w: float) -> float:
    """(asinh(V/H) − asinh((V − W)/H))/w, W = w L0, without cancellation; L0/√(H² + V²) at
    w = 0. Infinite for a vertical cable folded over (H = 0 with V and V − W of opposite
    signs)."""
    W = w * L0
    VA = V - W
    if V * VA > 0 or W == 0:
        tA, tB = math.hypot(H, VA), math.hypot(H, V)
        if W == 0:
            return L0 / tB if tB > 0 else math.inf
        D = V * tA + VA * tB
        return L0 * (2 * V - W) / D * _asinhc(W * (2 * V - W) / D)
    if H <= 0:
        return math.inf
    return (math.asinh(V / H) - math.asinh(VA / H)) / w


def catenary_span(H: float, V: float, L0: float, ea: float, w: float) -> tuple[float, float]:
    """(h, v), where the cable of unstretched length L0 puts its far end B relative to A
    when B's support pulls it with (H, V) (Irvine's closed form, above)."""
    W = w * L0
    tA, tB = math.hypot(H, V - W), math.hypot(H, V)
    h = H * (L0 / ea + _asinh_term(H, V, L0, w))
    v = (V * L0 - 0.5 * W * L0) / ea + (L0 * (2 * V - W) / (tA + tB) if tA + tB > 0 else 0.0)
    return h, v


def catenary_flexibility(H: float, V: float, L0: float, ea: float, w: float) -> np.ndarray:
    """∂(h, v)/∂(H, V) (2, 2), symmetric: the cable's compliance at B for fixed A and L0."""
    W = w * L0
    VA = V - W
    tA, tB = math.hypot(H, VA), math.hypot(H, V)
    if tA <= 0 or tB <= 0:
        raise ValueError("the cable carries no tension at one end: its flexibility is undefined")
    g = L0 * (tB - V * (2 * V - W) / (tA + tB)) / (tA * tB)  # (V/τ_B − (V − W)/τ_A)/w
    off = -H * L0 * (2 * V - W) / ((tA + tB) * tA * tB)
    return np.array([[L0 / ea + _asinh_term(H, V, L0, w) - g, off], [off, L0 / ea + g]])


def _vertical(v: float, L0: float, ea: float, w: float) -> tuple[float, float] | None:
    """(0, V) of a vertical span (h = 0) in closed form, or None where the cable is folded
    (an unstretched length longer than the cable can hang straight)."""
    W = w * L0
    if v > 0:  # B above A: the cable hangs from B, taut to A where V − W > 0
        V = ea * (v - L0) / L0 + 0.5 * W
        return (0.0, V) if V - W > 0 else None
    V = ea * (v + L0) / L0 + 0.5 * W  # B below A: hangs from A, V < 0
    return (0.0, V) if V < 0 else None


def _starts(h: float, v: float, L0: float, ea: float, w: float) -> list[tuple[float, float]]:
    """Starting (H, V) for Newton: the straight elastic line if it is stretched (with half
    the weight at each end), then Peyrot and Goulois' catenary estimate (J. Struct. Div.
    ASCE 105, 1979)."""
    chord = math.hypot(h, v)
    W = w * L0
    starts = []
    if chord > L0:
        t = ea * (chord - L0) / L0
        starts.append((t * h / chord, t * v / chord + 0.5 * W))
    lam = 0.2 if L0 * L0 <= chord * chord else math.sqrt(3.0 * ((L0 * L0 - v * v) / (h * h) - 1.0))
    lam = max(lam, 1e-6)
    starts.append((abs(w * h / (2 * lam)), 0.5 * w * (v * math.cosh(lam) / math.sinh(lam) + L0)))
    return starts


def solve_catenary(h: float, v: float, L0: float, ea: float, w: float,
                   start: tuple[float, float] | None = None) -> tuple[float, float, int]:
    """(H, V, iterations): the end force at B of a cable of unstretched length L0, EA and
    weight w per metre (w > 0) whose ends are (h, v) apart (h ≥ 0), such that Irvine's
    span meets (h, v) to CATENARY_SPAN_RTOL (chord + L0).

    Newton on the two span equations with the symmetric flexibility as Jacobian, H kept
    positive, each step halved until the span error falls; from ``start`` (a neighbouring
    solution), then from :func:`_starts`. A vertical span is solved in closed form. Raises
    ValueError when no start converges, or for a vertical span the cable folds over."""
    if not (h >= 0 and L0 > 0 and ea > 0 and w > 0):
        raise ValueError(f"solve_catenary needs h ≥ 0, L0 > 0, EA > 0 and w > 0; got h = {h:g} m, "
                         f"L0 = {L0:g} m, EA = {ea:g} N, w = {w:g} N/m")
    if h == 0:
        vertical = _vertical(v, L0, ea, w)
        if vertical is None:
            raise ValueError(f"a vertical span of {v:g} m and unstretched length {L0:g} m: the cable "
                             "folds over (slack), its end forces are undefined")
        return vertical[0], vertical[1], 0
    tolerance = CATENARY_SPAN_RTOL * (math.hypot(h, v) + L0)
    total = 0
    for H, V in ([start] if start is not None else []) + _starts(h, v, L0, ea, w):
        H, V = max(H, 1e-12 * (abs(V) + w * L0)), V
        found, used = _newton(h, v, L0, ea, w, H, V, tolerance)
        total += used
        if found is not None:
            return found[0], found[1], total
    raise ValueError(f"no catenary found for a span of h = {h:g} m, v = {v:g} m with L0 = {L0:g} m, "
                     f"EA = {ea:g} N, w = {w:g} N/m (Newton did not converge from any start)")


def _newton(h: float, v: float, L0: float, ea: float, w: float, H: float, V: float,
            tolerance: float) -> tuple[tuple[float, float] | None, int]:
    def error(H: float, V: float) -> tuple[float, float, float]:
        x, z = catenary_span(H, V, L0, ea, w)
        return x - h, z - v, math.hypot(x - h, z - v)

    rx, rz, norm = error(H, V)
    for iteration in range(1, MAX_ITERATIONS + 1):
        if norm <= tolerance:
            return (H, V), iteration - 1
        if not math.isfinite(norm):
            return None, iteration
        try:
            (fhh, fhv), (_, fvv) = catenary_flexibility(H, V, L0, ea, w)
        except ValueError:
            return None, iteration
        det = fhh * fvv - fhv * fhv
        if not (math.isfinite(det) and det > 0):
            return None, iteration
        dH, dV = -(fvv * rx - fhv * rz) / det, -(fhh * rz - fhv * rx) / det
        step = 1.0 if H + dH > 0 else 0.5 * H / -dH  # at most halve H: it stays positive
        while step > 1e-12:
            nx, nz, new = error(H + step * dH, V + step * dV)
            if new < norm:
                H, V, rx, rz, norm = H + step * dH, V + step * dV, nx, nz, new
                break
            step *= 0.5
        else:
            return ((H, V), iteration) if norm <= 1e3 * tolerance else (None, iteration)
    return ((H, V), MAX_ITERATIONS) if norm <= tolerance else (None, MAX_ITERATIONS)


def _frame(A: np.ndarray, B: np.ndarray) -> tuple[float, float, np.ndarray]:
    """(h, v, ĥ): the horizontal span, the height of B over A and the horizontal unit vector
    from A towards B (x for a vertical span)."""
    d = B - A
    h = math.hypot(d[0], d[1])
    return h, float(d[2]), np.array([d[0] / h, d[1] / h, 0.0]) if h > 0 else np.array([1.0, 0.0, 0.0])


def cable_end(model: CableModel, A: np.ndarray, B: np.ndarray, L0: float,
              start: tuple[float, float] | None = None) -> CableEnd:
    """The cable of ``model`` and unstretched length L0 (m) from A to B (world, m) at rest:
    its force on the platform, tensions and end stiffness (:class:`CableEnd`). A catenary
    starts its solve from ``start`` (H, V) if given. Raises ValueError for a rigid cable
    (its tension is not a function of its length), L0 ≤ 0, or a catenary with no solution."""
    if model.rigid:
        raise ValueError("a rigid cable's tension is not a function of its length: give the cable "
                         "an elastic or catenary model")
    if not L0 > 0:
        raise ValueError(f"the unstretched length must be positive, got {L0:g} m")
    ea, w = model.axial_stiffness, model.weight_per_metre
    d = B - A
    length = float(np.linalg.norm(d))
    if not length > 0:
        raise ValueError(f"the cable's ends coincide at {np.round(A, 6).tolist()}: no direction")
    if model.kind == "elastic" or w == 0:
        e = d / length
        stretched = length > L0
        t = ea * (length - L0) / L0 if stretched else 0.0
        k = ea / L0 if stretched else 0.0
        S = k * np.outer(e, e) + (t / length) * (np.eye(3) - np.outer(e, e))
        return CableEnd(t * e, e, t, t, S, k, math.nan, math.nan, -e, np.full((2, 2), math.nan))
    h, v, hh = _frame(A, B)
    H, V, _ = solve_catenary(h, v, L0, ea, w, start)
    VA = V - w * L0
    tA = math.hypot(H, VA)
    flex = catenary_flexibility(H, V, L0, ea, w)
    G = np.linalg.inv(flex)
    plane = np.column_stack([hh, [0.0, 0.0, 1.0]])
    lateral = H / h if h > 0 else 1.0 / flex[0, 0]
    horizontal = np.diag([1.0, 1.0, 0.0]) - np.outer(hh, hh)
    S = plane @ G @ plane.T + lateral * horizontal
    S = 0.5 * (S + S.T)
    force = H * hh + np.array([0.0, 0.0, VA])
    direction = force / tA
    base = -(H * hh + np.array([0.0, 0.0, V])) / math.hypot(H, V)
    return CableEnd(force, direction, tA, math.hypot(H, V), S, float(direction @ S @ direction), H, V, base,
                    flex)


def unstretched_length(model: CableModel, A: np.ndarray, B: np.ndarray, tension: float) -> float:
    """L0 (m): the unstretched length the cable of ``model`` from A to B has when its
    tension at the platform end A is ``tension`` (N), the length a winch must wind. Rigid:
    the chord |B − A|; elastic: |B − A| EA/(EA + t); catenary: Newton on Irvine's two span
    equations and τ_A = t, from the line stretched by its mean tension, on its taut branch
    (the shorter of the lengths that give the tension).

    Raises ValueError for a negative tension, and for a catenary whose span it cannot hold
    with that tension (too low a tension for its weight across the span)."""
    chord = float(np.linalg.norm(B - A))
    if not (math.isfinite(tension) and tension >= 0):
        raise ValueError(f"the cable's tension must be finite and ≥ 0, got {tension:g} N")
    if model.rigid:
        return chord
    ea, w = model.axial_stiffness, model.weight_per_metre
    if model.kind == "elastic" or w == 0:
        return chord * ea / (ea + tension)
    h, v, _ = _frame(A, B)
    refuse = ValueError(
        f"a catenary of weight {w:g} N/m cannot span h = {h:.6g} m, v = {v:.6g} m with a tension of "
        f"{tension:g} N at the platform: its own weight over the span is {w * chord:.6g} N, the "
        "tension must be larger (or the cable shorter)")
    # Start from the straight line stretched by the mean tension, t + w v/2 (the cable's
    # weight over the rise adds to the tension towards B): from t alone, a hanging cable
    # heavier than its load starts folded, with no catenary to solve.
    L0 = chord * ea / (ea + max(tension + 0.5 * w * v, 0.0))
    try:
        H, V, _ = solve_catenary(h, v, L0, ea, w)
    except ValueError:
        raise refuse from None
    tolerance = CATENARY_SPAN_RTOL * (chord + L0)
    for _ in range(MAX_ITERATIONS):
        W = w * L0
        VA = V - W
        tA = math.hypot(H, VA)
        x, z = catenary_span(H, V, L0, ea, w)
        residual = np.array([x - h, z - v, tA - tension])
        if abs(residual[0]) + abs(residual[1]) <= tolerance and abs(residual[2]) <= CATENARY_SPAN_RTOL * (
                tension + W):
            return L0
        flex = catenary_flexibility(H, V, L0, ea, w)
        jac = np.array([
            [flex[0, 0], flex[0, 1], H / ea + H / tA],
            [flex[1, 0], flex[1, 1], VA / ea + VA / tA],
            [H / tA, VA / tA, -w * VA / tA],
        ])
        try:
            dH, dV, dL = np.linalg.solve(jac, -residual)
        except np.linalg.LinAlgError:
            raise refuse from None
        step = 1.0
        while (H + step * dH < 0 or L0 + step * dL <= 0) and step > 1e-12:
            step *= 0.5
        H, V, L0 = H + step * dH, V + step * dV, L0 + step * dL
        if h == 0:
            H = 0.0
    raise refuse
