"""Cable models: what one cable does between its platform anchor A and its base point B.

Three models, one per cable (:class:`CableModel`):

* ``rigid`` (the default): a massless, inextensible line. Its tension is whatever the
  controller asks; its length is the distance |B − A| (plus a pulley's arc). Every result
  of a robot of rigid cables is today's, bit for bit.
* ``elastic``: a massless linear spring of axial stiffness EA (N) and unstretched length
  L0. It pulls along the chord with t = EA (l − L0)/L0 while stretched (l > L0) and not at
  all while slack; an optional strain-rate damping c (N·s) adds c·l̇/L0 while stretched.
* ``catenary``: Irvine's elastic catenary (H. M. Irvine, *Cable Structures*, MIT Press
  1981, §2.2): a cable of axial stiffness EA and weight w per metre of unstretched length,
  hanging under its own weight between A and B. The tension differs at its two ends (by
  the weight of the cable between them) and the cable leaves the platform along the
  curve's tangent, not the chord.

The catenary in its vertical plane
----------------------------------
Put A at the origin, x horizontal towards B and z up: B is at (h, v), h ≥ 0 the
horizontal span and v the height of B above A. Let (H, V) be the force the support at B
exerts on the cable (H ≥ 0 horizontal, away from A; V up), s ∈ [0, L0] the unstretched
arc length from A and W = w·L0 the cable's weight. The tension vector at s is
T(s) = (H, V − W + w s), and integrating the stretched tangent (1 + |T|/EA) T/|T| gives
Irvine's closed form of the span::

    h = H L0/EA + (H/w) [asinh(V/H) − asinh((V − W)/H)]
    v = (V L0 − W L0/2)/EA + (1/w) [√(H² + V²) − √(H² + (V − W)²)]

The cable pulls the platform with (H, V − W), its tension there is τ_A = |(H, V − W)|
and at the base τ_B = |(H, V)|. This module evaluates both without the cancellation of
the differences as w → 0 (the identities asinh a − asinh b = asinh(a√(1+b²) − b√(1+a²))
and √p − √r = (p − r)/(√p + √r)), so that w = 0 is the elastic line exactly and a
vertical span (h = 0, H = 0) is the limit of the same expressions.

The law is written once, in C (``cablesim/native/csrc/catenary.c``: the span, the
flexibility, the Newton solve, the cable end and the length wound for a tension), and
called from here; the tests hold it
to an independent Python reference (``tests/catenary_reference.py``) and to closed
forms.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from cablesim import checks
from cablesim.native import calls, structs

__all__ = ["MODELS", "RIGID", "CableEnd", "CableModel", "cable_end", "cable_shape",
           "catenary_flexibility", "catenary_span", "solve_catenary", "unstretched_length"]

MODELS = ("rigid", "elastic", "catenary")


@dataclass(frozen=True)
class CableModel:
    """One cable's model: ``kind`` in :data:`MODELS`, the axial stiffness EA (N; elastic and
    catenary), the damping (N·s, of the strain rate; elastic) and the weight per metre of
    unstretched cable (N/m; catenary, 0 makes it the elastic line). A field the kind does
    not have keeps its default (EA = inf, damping = 0, weight = 0); :func:`make_model`
    checks them with the names of the fields."""

    kind: str = "rigid"
    axial_stiffness: float = math.inf
    damping: float = 0.0
    weight_per_metre: float = 0.0

    @property
    def rigid(self) -> bool:
        return self.kind == "rigid"

    def fields(self) -> dict[str, float | str]:
        """The robot file's fields of this model (none for a rigid cable)."""
        if self.rigid:
            return {}
        table: dict[str, float | str] = {"model": self.kind, "axial_stiffness": self.axial_stiffness}
        if self.kind == "elastic" and self.damping:
            table["damping"] = self.damping
        if self.kind == "catenary":
            table["weight_per_metre"] = self.weight_per_metre
        return table


RIGID = CableModel()

# The fields each kind takes, besides its kind.
KIND_FIELDS = {"rigid": (), "elastic": ("axial_stiffness", "damping"),
               "catenary": ("axial_stiffness", "weight_per_metre")}
FIELD_UNITS = {"axial_stiffness": "N", "damping": "N·s", "weight_per_metre": "N/m"}


def make_model(kind: object = "rigid", name: str = "cable", **fields: object) -> CableModel:
    """A checked :class:`CableModel`: ``kind`` one of :data:`MODELS`; EA required and in
    (0, MAX_FORCE_N] N for elastic and catenary; damping in [0, MAX_FORCE_N] N·s (elastic,
    optional); weight_per_metre required and in [0, MAX_FORCE_N] N/m (catenary). A field
    given as None is absent. ValueError names ``name``'s field, its value and the limit; a
    field the kind does not take is refused by name."""
    if not isinstance(kind, str) or kind not in MODELS:
        raise ValueError(f"{name}.model must be one of {', '.join(MODELS)}, got {checks.short(kind)}")
    given = {k: v for k, v in fields.items() if v is not None}
    unknown = sorted(set(given) - set(FIELD_UNITS))
    if unknown:
        raise TypeError(f"make_model got {', '.join(unknown)}; it takes {', '.join(FIELD_UNITS)}")
    for key in given:
        if key not in KIND_FIELDS[kind]:
            owners = [k for k, keys in KIND_FIELDS.items() if key in keys]
            raise ValueError(f"{name}.{key}: the {kind} model has no {key} (it belongs to "
                             f"{' and '.join(owners)})")
    values: dict[str, float] = {}
    for key, value in given.items():
        number = checks.finite_scalar(f"{name}.{key}", value)
        checks.in_range(f"{name}.{key}", number, 0.0, checks.MAX_FORCE_N,
                        open_low=key == "axial_stiffness", unit=FIELD_UNITS[key])
        values[key] = float(number)
    if kind != "rigid" and "axial_stiffness" not in values:
        raise ValueError(f"{name}.axial_stiffness: missing; the {kind} model needs its axial "
                         "stiffness EA (N), e.g. about 7.3e5 N for a 4 mm steel wire rope")
    if kind == "catenary" and "weight_per_metre" not in values:
        raise ValueError(f"{name}.weight_per_metre: missing; the catenary model needs the cable's "
                         "weight per metre (N/m), e.g. about 0.6 N/m for a 4 mm steel wire rope")
    return CableModel(kind, **values)


def models_for(value: object, n: int) -> tuple[CableModel, ...]:
    """n cable models from None (all rigid), one :class:`CableModel` (for every cable) or a
    sequence of n of them."""
    if value is None:
        return (RIGID,) * n
    if isinstance(value, CableModel):
        return (value,) * n
    if not isinstance(value, list | tuple) or not all(isinstance(m, CableModel) for m in value):
        raise TypeError(f"cable_models must be a CableModel or a sequence of them, got {checks.short(value)}")
    if len(value) != n:
        raise ValueError(f"cable_models must have one model per cable ({n}), got {len(value)}")
    return tuple(value)


# ---------------------------------------------------------------- the catenary, in its plane
# The law is C's (cablesim/native/csrc/catenary.c): these are its Python faces, with the
# failures said in the cable's terms.
def catenary_span(H: float, V: float, L0: float, ea: float, w: float) -> tuple[float, float]:
    """(h, v), where the cable of unstretched length L0 puts its far end B relative to A
    when B's support pulls it with (H, V) (Irvine's closed form, above)."""
    return calls.catenary_span(float(H), float(V), float(L0), float(ea), float(w))


def catenary_flexibility(H: float, V: float, L0: float, ea: float, w: float) -> np.ndarray:
    """∂(h, v)/∂(H, V) (2, 2), symmetric: the cable's compliance at B for fixed A and L0.
    ValueError where an end carries no tension (it is undefined there)."""
    status, flexibility = calls.catenary_flexibility(float(H), float(V), float(L0), float(ea), float(w))
    if status != structs.STATICS["ok"]:
        raise ValueError("the cable carries no tension at one end: its flexibility is undefined")
    return flexibility


def _refusal(status: int, h: float, v: float, L0: float, ea: float, w: float) -> ValueError:
    """The error of a catenary solve that failed with C's ``status``."""
    if status == structs.STATICS["folded"]:
        return ValueError(f"a vertical span of {v:g} m and unstretched length {L0:g} m: the cable "
                          "folds over (slack), its end forces are undefined")
    if status == structs.STATICS["bad-input"]:
        return ValueError(f"solve_catenary needs h ≥ 0, L0 > 0, EA > 0 and w > 0, all finite; got "
                          f"h = {h:g} m, L0 = {L0:g} m, EA = {ea:g} N, w = {w:g} N/m")
    return ValueError(f"no catenary found for a span of h = {h:g} m, v = {v:g} m with L0 = {L0:g} m, "
                      f"EA = {ea:g} N, w = {w:g} N/m (Newton did not converge from any start)")


def solve_catenary(h: float, v: float, L0: float, ea: float, w: float,
                   start: tuple[float, float] | None = None) -> tuple[float, float, int]:
    """(H, V, iterations): the end force at B of a cable of unstretched length L0, EA and
    weight w per metre (w > 0) whose ends are (h, v) apart (h ≥ 0), such that Irvine's
    span meets (h, v) to CATENARY_SPAN_RTOL (chord + L0).

    Newton on the two span equations with the symmetric flexibility as Jacobian, H kept
    positive, each step halved until the span error falls; from ``start`` (a neighbouring
    solution), then from the stretched elastic line and Peyrot and Goulois' estimate
    (cs_catenary_solve). A vertical span is solved in closed form. Raises ValueError when
    no start converges, or for a vertical span the cable folds over."""
    args = (float(h), float(v), float(L0), float(ea), float(w))
    status, H, V, iterations = calls.catenary_solve(*args, start)
    if status != structs.STATICS["ok"]:
        raise _refusal(status, *args)
    return H, V, iterations


# ------------------------------------------------------------------ one cable in space
class CableEnd(NamedTuple):
    """What one cable does to the platform at its anchor A, at a pose and unstretched length.

    ``force`` (3,) on the platform (world frame, N), ``direction`` its unit vector (the
    cable's tangent at A; the chord for an elastic cable), ``tension_platform`` and
    ``tension_base`` the tension at A and at B (N), ``stiffness`` (3, 3) S = −∂force/∂A
    with B and L0 fixed (N/m, symmetric), ``axial`` = dᵀ S d along ``direction`` (N/m),
    ``horizontal``, ``vertical`` the catenary's (H, V) at B (NaN for an elastic cable),
    ``direction_base`` the unit tangent at B from B towards the cable, ``flexibility``
    ∂(h, v)/∂(H, V) (2, 2) in the cable's plane (NaN for an elastic cable)."""

    force: np.ndarray
    direction: np.ndarray
    tension_platform: float
    tension_base: float
    stiffness: np.ndarray
    axial: float
    horizontal: float
    vertical: float
    direction_base: np.ndarray
    flexibility: np.ndarray


def _frame(A: np.ndarray, B: np.ndarray) -> tuple[float, float, np.ndarray]:
    """(h, v, ĥ): the horizontal span, the height of B over A and the horizontal unit vector
    from A towards B (x for a vertical span)."""
    d = B - A
    h = math.hypot(d[0], d[1])
    return h, float(d[2]), np.array([d[0] / h, d[1] / h, 0.0]) if h > 0 else np.array([1.0, 0.0, 0.0])


def cable_end(model: CableModel, A: np.ndarray, B: np.ndarray, L0: float,
              start: tuple[float, float] | None = None) -> CableEnd:
    """The cable of ``model`` and unstretched length L0 (m) from A to B (world, m) at rest:
    its force on the platform, tensions and end stiffness (:class:`CableEnd`, C's
    cs_solve_cable_end). A catenary starts its solve from ``start`` (H, V) if given. Raises
    ValueError for a rigid cable (its tension is not a function of its length), L0 ≤ 0, or
    a catenary with no solution."""
    if model.rigid:
        raise ValueError("a rigid cable's tension is not a function of its length: give the cable "
                         "an elastic or catenary model")
    if not L0 > 0:
        raise ValueError(f"the unstretched length must be positive, got {L0:g} m")
    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    if not float(np.linalg.norm(B - A)) > 0:
        raise ValueError(f"the cable's ends coincide at {np.round(A, 6).tolist()}: no direction")
    ea, w = model.axial_stiffness, _weight(model)
    status, end = calls.cable_end(ea, w, A, B, float(L0), start)
    if status != structs.STATICS["ok"]:
        h, v, _ = _frame(A, B)
        raise _refusal(status, h, v, float(L0), ea, w)
    return end_of(end)


def _weight(model: CableModel) -> float:
    """w as C takes it: 0 for the elastic line."""
    return model.weight_per_metre if model.kind == "catenary" else 0.0


def end_of(end: structs.CableEnd) -> CableEnd:
    """A :class:`CableEnd` from C's cs_cable_end."""
    return CableEnd(np.array(end.force), np.array(end.direction), end.tension_platform, end.tension_base,
                    np.array(end.stiffness).reshape(3, 3), end.axial, end.horizontal, end.vertical,
                    np.array(end.direction_base), np.array(end.flexibility).reshape(2, 2))


def unstretched_length(model: CableModel, A: np.ndarray, B: np.ndarray, tension: float) -> float:
    """L0 (m): the unstretched length the cable of ``model`` from A to B has when its
    tension at the platform end A is ``tension`` (N), the length a winch must wind. Rigid:
    the chord |B − A|; elastic: |B − A| EA/(EA + t); catenary: Newton on Irvine's two span
    equations and τ_A = t, from the line stretched by its mean tension, on its taut branch
    (the shorter of the lengths that give the tension; C's cs_unstretched_length).

    Raises ValueError for a negative tension, and for a catenary whose span it cannot hold
    with that tension (too low a tension for its weight across the span)."""
    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    chord = float(np.linalg.norm(B - A))
    if not (math.isfinite(tension) and tension >= 0):
        raise ValueError(f"the cable's tension must be finite and ≥ 0, got {tension:g} N")
    if model.rigid:
        return chord
    ea, w = model.axial_stiffness, _weight(model)
    status, length, _, _ = calls.wound_length(ea, w, A, B, float(tension))
    if status != structs.STATICS["ok"]:
        h, v, _ = _frame(A, B)
        raise ValueError(
            f"a catenary of weight {w:g} N/m cannot span h = {h:.6g} m, v = {v:.6g} m with a tension of "
            f"{tension:g} N at the platform: its own weight over the span is {w * chord:.6g} N, the "
            "tension must be larger (or the cable shorter)")
    return length


def cable_shape(model: CableModel, A: np.ndarray, B: np.ndarray, L0: float, points: int = 50
                ) -> np.ndarray:
    """(points, 3): the cable from A to B, at ``points`` equal steps of unstretched length
    (a catenary's curve; the straight chord for the other models)."""
    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    if model.kind != "catenary" or model.weight_per_metre == 0:
        return A + np.linspace(0.0, 1.0, points)[:, None] * (B - A)
    ea, w = model.axial_stiffness, model.weight_per_metre
    h, v, hh = _frame(A, B)
    H, V, _ = solve_catenary(h, v, L0, ea, w)
    VA = V - w * L0
    rows = [A]
    for s in np.linspace(0.0, L0, points)[1:]:
        x, z = catenary_span(H, VA + w * s, float(s), ea, w)  # the piece [0, s] ends at s
        rows.append(A + x * hh + np.array([0.0, 0.0, z]))
    rows[-1] = B
    return np.array(rows)
