"""Platform parameter vectors ρ, in the two models the dynamics are generated for.

* ``"rho7"``: ρ = [m, Ixx, Iyy, Izz, Ixy, Ixz, Iyz]; the pose q is that of the centre of
  mass C, the inertia is about C (body frame, products as tensor entries).
* ``"rho10"``: ρ₁₀ = [m, m·cx, m·cy, m·cz, Ixx, Iyy, Izz, Ixy, Ixz, Iyz] about a platform
  reference point O: q is the pose of O, c the centre of mass relative to O in the body
  frame, the inertia about O. A robot whose centre of mass is off the point its anchors
  are measured from uses this model.

The size of ρ says its model; the layout (names, units, where m, m·c and Ī sit) is read
from ``cablesim.generated.parameters``, which ``derive/`` writes with the kernels, so
nothing here hard-codes it. The two are related by the parallel-axis theorem
I_O = I_C + m (|c|² I₃ − c cᵀ) (:func:`about_reference_point`,
:func:`about_center_of_mass`); with c = 0 a ρ₁₀ describes the same platform as the ρ₇ of
its mass and inertia, and the 10-parameter kernels give the 7-parameter ones' values.

Physical consistency (Wensing, Kim and Slotine, "Linear matrix inequalities for
physically consistent inertial parameter identification", IEEE RA-L 2018): a ρ is the
inertia of some mass distribution iff its pseudo-inertia matrix
J = [[Σ, h], [hᵀ, m]] (Σ = ½ tr(Ī) I₃ − Ī the second moment about O, h = m·c) is
positive semidefinite; J ≻ 0 implies m > 0, Ī_C ≻ 0 and the triangle inequalities
I_a ≤ I_b + I_c of the principal moments. A flat platform (the default robot's, whose
Izz = Ixx + Iyy) sits on the boundary: J is singular there.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import ModuleType

import numpy as np
from numpy.typing import ArrayLike

from cablesim import checks
from cablesim.generated import dynamics, dynamics_rho10, newton_euler, newton_euler_rho10
from cablesim.generated import parameters as _layout

_MODULES = {"dynamics": dynamics, "dynamics_rho10": dynamics_rho10, "newton_euler": newton_euler,
            "newton_euler_rho10": newton_euler_rho10}


@dataclass(frozen=True)
class ParameterModel:
    """One parameter model: the layout of its ρ and the generated kernels that take it."""

    name: str
    names: tuple[str, ...]
    units: tuple[str, ...]
    reference_point: str
    mass_index: int
    first_moment_index: tuple[int, int, int] | None
    inertia_index: tuple[tuple[int, ...], ...]
    kernels: ModuleType  # of the generalised form
    newton_euler_kernels: ModuleType  # of the Newton-Euler form

    @property
    def size(self) -> int:
        return len(self.names)

    def mass(self, params: ArrayLike) -> np.ndarray:
        """m: a float array of ρ's batch shape."""
        return np.asarray(params, dtype=float)[..., self.mass_index]

    def first_moment(self, params: ArrayLike) -> np.ndarray:
        """h = m·c (body frame): (..., 3); zero in the model about the centre of mass."""
        rho = np.asarray(params, dtype=float)
        if self.first_moment_index is None:
            return np.zeros(rho.shape[:-1] + (3,))
        return rho[..., list(self.first_moment_index)]

    def inertia(self, params: ArrayLike) -> np.ndarray:
        """Ī (..., 3, 3) about the reference point, body frame."""
        return np.asarray(params, dtype=float)[..., np.array(self.inertia_index)]

    def center_of_mass(self, params: ArrayLike) -> np.ndarray:
        """c = h/m (..., 3), relative to the reference point, body frame."""
        return self.first_moment(params) / self.mass(params)[..., None]

    def compose(self, mass: ArrayLike, first_moment: ArrayLike, inertia: ArrayLike) -> np.ndarray:
        """ρ from m (...), h (..., 3) and Ī (..., 3, 3) (symmetrised); ValueError if this model
        has no place for a non-zero first moment."""
        m = np.asarray(mass, dtype=float)
        h = np.asarray(first_moment, dtype=float)
        tensor = np.asarray(inertia, dtype=float)
        tensor = 0.5 * (tensor + np.swapaxes(tensor, -1, -2))
        rho = np.zeros(m.shape + (self.size,))
        rho[..., self.mass_index] = m
        if self.first_moment_index is None:
            if np.any(h != 0):
                raise ValueError(f"the {self.name} model has no first moment (its pose is that of the "
                                 f"centre of mass); a centre of mass off the reference point needs rho10")
        else:
            rho[..., list(self.first_moment_index)] = h
        for r, row in enumerate(self.inertia_index):
            for c, k in enumerate(row):
                rho[..., k] = tensor[..., r, c]
        return rho

    def pseudo_inertia(self, params: ArrayLike) -> np.ndarray:
        """J = [[½ tr(Ī) I₃ − Ī, h], [hᵀ, m]] (..., 4, 4); ρ is physical iff J ⪰ 0."""
        rho = np.asarray(params, dtype=float)
        inertia, h, m = self.inertia(rho), self.first_moment(rho), self.mass(rho)
        out = np.zeros(rho.shape[:-1] + (4, 4))
        out[..., :3, :3] = 0.5 * np.trace(inertia, axis1=-2, axis2=-1)[..., None, None] * np.eye(3) - inertia
        out[..., :3, 3] = h
        out[..., 3, :3] = h
        out[..., 3, 3] = m
        return out

    def from_pseudo_inertia(self, pseudo: ArrayLike) -> np.ndarray:
        """ρ of a pseudo-inertia matrix J (..., 4, 4): Ī = tr(Σ) I₃ − Σ, h, m."""
        j = np.asarray(pseudo, dtype=float)
        sigma = j[..., :3, :3]
        inertia = np.trace(sigma, axis1=-2, axis2=-1)[..., None, None] * np.eye(3) - sigma
        return self.compose(j[..., 3, 3], j[..., :3, 3], inertia)


MODELS = {
    name: ParameterModel(
        name=name,
        names=_layout.NAMES[name],
        units=_layout.UNITS[name],
        reference_point=_layout.REFERENCE_POINTS[name],
        mass_index=_layout.MASS[name],
        first_moment_index=_layout.FIRST_MOMENT[name],
        inertia_index=_layout.INERTIA[name],
        kernels=_MODULES[_layout.MODULES[name]],
        newton_euler_kernels=_MODULES[_layout.NEWTON_EULER_MODULES[name]],
    )
    for name in _layout.MODELS
}
RHO7, RHO10 = MODELS["rho7"], MODELS["rho10"]


def model(name: str) -> ParameterModel:
    """The parameter model called ``name`` ("rho7" or "rho10")."""
    if name not in MODELS:
        raise ValueError(f"model must be one of {', '.join(MODELS)}, got {name!r}")
    return MODELS[name]


def model_of(params: ArrayLike, name: str = "params") -> ParameterModel:
    """The model of a ρ (or a batch of them, last axis) by its size."""
    size = np.shape(params)[-1] if np.ndim(params) else None
    for candidate in MODELS.values():
        if size == candidate.size:
            return candidate
    listing = "; ".join(f"{m.size} for {m.name} [{', '.join(m.names)}]" for m in MODELS.values())
    raise ValueError(f"{name} must have {listing}; got shape {np.shape(params)}")


def inertia_matrix(params: ArrayLike) -> np.ndarray:
    """Ī (3, 3) of a ρ of either model, about its reference point; products of inertia are
    tensor entries, not their negatives."""
    return model_of(params).inertia(params)


def about_reference_point(params: ArrayLike, center_of_mass: ArrayLike) -> np.ndarray:
    """ρ₁₀ about a reference point O of a platform given as ρ₇ (mass and inertia about its
    centre of mass) with its centre of mass at ``center_of_mass`` from O (body frame):
    h = m c, I_O = I_C + m (|c|² I₃ − c cᵀ)."""
    rho = np.asarray(params, dtype=float)
    if model_of(rho) is not RHO7:
        raise ValueError(f"params must be a ρ₇ [{', '.join(RHO7.names)}] about the centre of mass, "
                         f"got {rho.shape[-1]} entries")
    c = np.asarray(center_of_mass, dtype=float)
    m = RHO7.mass(rho)
    shift = m[..., None, None] * (np.einsum("...i,...i->...", c, c)[..., None, None] * np.eye(3)
                                  - c[..., :, None] * c[..., None, :])
    return RHO10.compose(m, m[..., None] * c, RHO7.inertia(rho) + shift)


def about_center_of_mass(params: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """(ρ₇ about the centre of mass, c) of a ρ of either model: the inverse of
    :func:`about_reference_point` (a ρ₇ comes back with c = 0)."""
    rho = np.asarray(params, dtype=float)
    source = model_of(rho)
    m, c = source.mass(rho), source.center_of_mass(rho)
    shift = m[..., None, None] * (np.einsum("...i,...i->...", c, c)[..., None, None] * np.eye(3)
                                  - c[..., :, None] * c[..., None, :])
    return RHO7.compose(m, np.zeros_like(c), source.inertia(rho) - shift), c


def is_physical(params: ArrayLike, tolerance: float = 0.0) -> np.ndarray:
    """Whether the pseudo-inertia matrix's smallest eigenvalue is ≥ −tolerance (per ρ)."""
    rho = np.asarray(params, dtype=float)
    return np.linalg.eigvalsh(model_of(rho).pseudo_inertia(rho))[..., 0] >= -tolerance


def check_params(name: str, value: ArrayLike, size: int | None = None) -> np.ndarray:
    """One ρ (any values) of the parameter model of ``size`` entries, or of either model
    (7 or 10) when ``size`` is None."""
    array = checks.finite_array(name, value)
    allowed = [m for m in MODELS.values() if size is None or m.size == size]
    if array.ndim != 1 or array.shape[0] not in [m.size for m in allowed]:
        listing = " or ".join(f"({m.size},): [{', '.join(m.names)}]" for m in allowed)
        raise ValueError(f"{name} must have shape {listing}, got shape {array.shape}")
    return array


def check_platform(name: str, value: ArrayLike, *, body: bool) -> np.ndarray:
    """ρ (either model) of a platform the dynamics can use: positive mass, the inertia about
    the centre of mass positive definite, both within the limits, and the centre of mass
    within the length limit of its reference point; with ``body`` also the triangle
    inequalities of a rigid body."""
    rho = check_params(name, value)
    model = model_of(rho)
    mass = model.mass_index
    checks.in_range(f"{name}[{mass}] (mass m)", rho[mass], 0.0, checks.MAX_MASS_KG, open_low=True, unit="kg")
    first = min(i for row in model.inertia_index for i in row)
    names = ", ".join(model.names[first:first + 6])
    about = ""
    if model.first_moment_index is not None:
        moments = list(model.first_moment_index)
        checks.in_range(f"{name}[{moments[0]}:{moments[-1] + 1}]/m (centre of mass)",
                        model.center_of_mass(rho),
                 -checks.MAX_LENGTH_M, checks.MAX_LENGTH_M, unit="m")
        about = f", less the parallel-axis term of the centre of mass {name}[1:4]/m,"
    central, _ = about_center_of_mass(rho)
    problem = inertia_problem(central, body=body)
    if problem:
        raise ValueError(f"{name}[{first}:{first + 6}] (inertia {names}){about} {problem}")
    return rho


def inertia_problem(rho: np.ndarray, *, body: bool) -> str | None:
    """Why ρ[1:7] is no inertia tensor the dynamics can use (or, with ``body``, no rigid
    body's), as the end of a sentence; None if it is fine."""
    _, ixx, iyy, izz, ixy, ixz, iyz = (float(v) for v in rho)
    if max(abs(v) for v in (ixx, iyy, izz, ixy, ixz, iyz)) > checks.MAX_INERTIA_KG_M2:
        return f"must stay within ±{checks.MAX_INERTIA_KG_M2:g} kg·m², got {[ixx, iyy, izz, ixy, ixz, iyz]}"
    tensor = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    moments = np.linalg.eigvalsh(tensor)
    listing = ", ".join(f"{m:.6g}" for m in moments)
    if moments[0] <= 0:
        return (f"must form a positive definite tensor; its principal moments (eigenvalues) "
                f"are {listing} kg·m²")
    if body and moments[0] + moments[1] < moments[2] * (1 - checks.TRIANGLE_RTOL):
        return (f"is no rigid body's: its principal moments {listing} kg·m² break the triangle "
                f"inequality I1 + I2 ≥ I3 ({moments[0] + moments[1]:.6g} < {moments[2]:.6g})")
    return None
