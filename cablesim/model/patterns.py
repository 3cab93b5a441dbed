"""Motion patterns (Pott's 3R3T, 2R3T, 1R2T, 3T, 2T): which coordinates a robot's cables
control, and the generated kernels that take them.

A pattern keeps a subset of the 6-DOF pose q = [x, y, z, θ1, θ2, θ3] (its ``pose_axes``)
and holds the others at 0, so q₆ = E q with E a constant selection matrix; its anchors
keep some components of a_i and b_i (the others are 0), and each of its parameter models
embeds in a 6-DOF one as ρ₆ = Π ρ (``docs/model.md``, "Motion patterns"). The tables are
read from ``cablesim.generated.motion_*/pattern.py``, which ``derive/patterns.py`` writes
with the kernels; nothing here repeats them. :func:`pattern` is the one place that maps a
pattern's name to its record and kernels.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from functools import cache
from types import ModuleType

import numpy as np
from numpy.typing import ArrayLike

from cablesim import checks
from cablesim.generated import dynamics as _dynamics
from cablesim.generated import kinematics as _kinematics
from cablesim.generated import newton_euler as _newton_euler
from cablesim.model.parameters import MODELS as SPATIAL_MODELS
from cablesim.model.parameters import ParameterModel, about_center_of_mass

SPATIAL = "3R3T"
# Every pattern by name, the spatial one first; the others' generated package (motion_<lower>).
NAMES = (SPATIAL, "2R3T", "1R2T", "3T", "2T")
AXIS_NAMES = ("x", "y", "z")


@dataclass(frozen=True)
class PatternModel:
    """A pattern's parameter model: the layout of its ρ, its kernels, and its embedding
    ρ₆ = Π ρ into the 6-DOF model ``base``, through which mass and centre of mass are read.
    It offers the parts of :class:`ParameterModel` a robot reads (name, names, units,
    reference point, size, mass, centre of mass, kernels)."""

    name: str
    names: tuple[str, ...]
    units: tuple[str, ...]
    reference_point: str
    kernels: ModuleType
    newton_euler_kernels: ModuleType
    base: ParameterModel
    embedding: np.ndarray = field(repr=False)  # Π (base.size, size)

    @property
    def size(self) -> int:
        return len(self.names)

    @property
    def mass_index(self) -> int:
        return self.names.index("m")

    def embed(self, params: ArrayLike) -> np.ndarray:
        """ρ₆ = Π ρ (..., base.size), the same platform in the 6-DOF model."""
        return np.asarray(params, dtype=float) @ self.embedding.T

    def mass(self, params: ArrayLike) -> np.ndarray:
        return np.asarray(params, dtype=float)[..., self.mass_index]

    def center_of_mass(self, params: ArrayLike) -> np.ndarray:
        """c = h/m (..., 3), relative to the reference point, body frame."""
        return self.base.center_of_mass(self.embed(params))


@dataclass(frozen=True)
class Pattern:
    """One motion pattern: its coordinates, anchors, parameter models and kernels.

    ``kinematics`` and ``dynamics`` are the generated modules of the generalised form (K, and
    for the first model M, c, C, g, regressors, energy); the spatial pattern's kernels also
    take swivel pulleys, which the others do not. ``singular_axis`` is the index in the 6-DOF
    pose of the angle whose cosine must not vanish (the chart's singularity), if any.
    """

    name: str
    summary: str
    coordinates: tuple[str, ...]
    pose_axes: tuple[int, ...]
    platform_anchor_axes: tuple[int, ...]
    base_anchor_axes: tuple[int, ...]
    models: dict[str, ParameterModel | PatternModel]
    kinematics: ModuleType
    dynamics: ModuleType
    newton_euler: ModuleType
    singular_axis: int | None

    @property
    def spatial(self) -> bool:
        return self.name == SPATIAL

    @property
    def dof(self) -> int:
        return len(self.pose_axes)

    @property
    def has_orientation(self) -> bool:
        return any(axis >= 3 for axis in self.pose_axes)

    @property
    def angle_indices(self) -> tuple[int, ...]:
        """The indices in q of the angles (rad; degrees where a person types them)."""
        return tuple(i for i, axis in enumerate(self.pose_axes) if axis >= 3)

    @property
    def selection(self) -> np.ndarray:
        """E (6, dof) with q₆ = E q."""
        out = np.zeros((6, self.dof))
        out[list(self.pose_axes), range(self.dof)] = 1.0
        return out

    def embed_pose(self, q: ArrayLike) -> np.ndarray:
        """q₆ = E q: (..., 6), the pattern's pose in the 6-DOF pose."""
        array = np.asarray(q, dtype=float)
        out = np.zeros(array.shape[:-1] + (6,))
        out[..., list(self.pose_axes)] = array
        return out

    def restrict_pose(self, q6: ArrayLike) -> np.ndarray:
        """The pattern's coordinates of a 6-DOF pose (..., 6): the inverse of :meth:`embed_pose`
        on the poses the pattern reaches (the others' coordinates are dropped)."""
        return np.asarray(q6, dtype=float)[..., list(self.pose_axes)]

    def describe_pose(self) -> str:
        return f"[{', '.join(self.coordinates)}]"

    def anchor_problem(self, name: str, anchors: np.ndarray, used: tuple[int, ...]) -> str | None:
        """Why (n, 3) anchors do not fit the pattern (a component it does not use is not 0),
        naming the pattern, the cable and the component; None if they fit."""
        unused = [axis for axis in range(3) if axis not in used]
        bad = np.argwhere(anchors[:, unused] != 0.0) if unused else np.empty((0, 2), dtype=int)
        if not bad.size:
            return None
        cable, column = (int(v) for v in bad[0])
        axis = unused[column]
        keeps = (f"only [{', '.join(AXIS_NAMES[a] for a in used)}]" if used
                 else "none (the cables meet at one point)")
        return (f"{name}[{cable}] = {anchors[cable].tolist()} has {AXIS_NAMES[axis]} = "
                f"{anchors[cable, axis]:g} m, but a {self.name} robot ({self.summary}) uses "
                f"{keeps} of its {name.replace('_', ' ')}: the {AXIS_NAMES[axis]} component must be 0")

    def anchor_arguments(self, platform_anchors: np.ndarray, base_anchors: np.ndarray
                         ) -> tuple[np.ndarray, ...]:
        """The anchors as the pattern's per-cable kernels take them: (a_r, b_r), or (b_r,)
        where the cables meet at one point; contiguous, the columns of the used components."""
        base = np.ascontiguousarray(base_anchors[:, list(self.base_anchor_axes)])
        if not self.platform_anchor_axes:
            return (base,)
        return np.ascontiguousarray(platform_anchors[:, list(self.platform_anchor_axes)]), base

    def cable_dimension(self) -> int:
        """How many components the pattern's cable vectors have (those of its base anchors)."""
        return len(self.base_anchor_axes)

    def params_problem(self, model: ParameterModel | PatternModel, rho: np.ndarray) -> str | None:
        """Why ρ of a pattern's model is no platform the dynamics can use: mass in (0, max],
        the centre of mass within the length limit, the inertia about the centre of mass
        positive in each moment the pattern uses; None if it is. The spatial pattern's are
        checked by :func:`cablesim.model.parameters.check_platform`."""
        assert isinstance(model, PatternModel)
        m = float(rho[model.mass_index])
        if not 0.0 < m <= checks.MAX_MASS_KG:
            return (f"params[{model.mass_index}] (mass m) of the {self.name} robot must be in "
                    f"(0, {checks.MAX_MASS_KG:g}] kg, got {m:g}")
        full = model.embed(rho)
        c = model.center_of_mass(rho)
        if np.any(np.abs(c) > checks.MAX_LENGTH_M):
            return (f"params of the {self.name} robot put the centre of mass {c.tolist()} m beyond "
                    f"±{checks.MAX_LENGTH_M:g} m of its reference point")
        central = about_center_of_mass(full)[0] if model.base.size != 7 else full
        for index, name in enumerate(model.names):
            if not name.startswith("I"):
                continue
            rows = np.flatnonzero(model.embedding[:, index])  # the ρ₇/ρ₁₀ moments it sets
            moments = [central[1 + (row - (model.base.size - 6))] for row in rows]
            value = float(rho[index])
            if value > checks.MAX_INERTIA_KG_M2 or min(moments) <= 0.0:
                about = "" if model.base.size == 7 else ", less the parallel-axis term of its centre of mass,"
                return (f"params[{index}] ({name}) of the {self.name} robot{about} must be a moment of "
                        f"inertia in (0, {checks.MAX_INERTIA_KG_M2:g}] kg·m², got {value:g} "
                        f"(about the centre of mass: {min(moments):g})")
        return None


def _spatial() -> Pattern:
    return Pattern(
        name=SPATIAL,
        summary="a rigid body in space: q = [x, y, z, θ1, θ2, θ3]",
        coordinates=("x", "y", "z", "θ1", "θ2", "θ3"),
        pose_axes=(0, 1, 2, 3, 4, 5),
        platform_anchor_axes=(0, 1, 2),
        base_anchor_axes=(0, 1, 2),
        models=dict(SPATIAL_MODELS),
        kinematics=_kinematics,
        dynamics=_dynamics,
        newton_euler=_newton_euler,
        singular_axis=4,
    )


def _generated(name: str) -> Pattern:
    package = f"cablesim.generated.motion_{name.lower()}"
    table = importlib.import_module(f"{package}.pattern")

    def module(stem: str) -> ModuleType:
        return importlib.import_module(f"{package}.{stem}")

    models: dict[str, ParameterModel | PatternModel] = {}
    for key in table.MODELS:
        kernels = module(table.MODULES[key])
        newton_euler = table.NEWTON_EULER_MODULES[key]
        models[key] = PatternModel(
            name=key, names=tuple(table.NAMES[key]), units=tuple(table.UNITS[key]),
            reference_point=table.REFERENCE_POINTS[key], kernels=kernels,
            newton_euler_kernels=kernels if newton_euler is None else module(newton_euler),
            base=SPATIAL_MODELS[table.BASE_MODELS[key]],
            embedding=np.array(table.EMBEDDINGS[key], dtype=float))
    first = table.MODELS[0]
    # The chart is singular where the cosine of the first of two angles vanishes (2R3T's θ1).
    angles = [axis for axis in table.POSE_AXES if axis >= 3]
    return Pattern(
        name=table.NAME, summary=table.SUMMARY, coordinates=tuple(table.COORDINATES),
        pose_axes=tuple(table.POSE_AXES), platform_anchor_axes=tuple(table.PLATFORM_ANCHOR_AXES),
        base_anchor_axes=tuple(table.BASE_ANCHOR_AXES), models=models,
        kinematics=module("kinematics"), dynamics=module(table.MODULES[first]),
        newton_euler=models[first].newton_euler_kernels,
        singular_axis=angles[0] if len(angles) > 1 else None)


def require_spatial(shape: Pattern, what: str) -> None:
    """Raise, naming the pattern, where a robot of a pattern other than 3R3T reaches what is
    3R3T's alone so far (``what``: "the closed loop (simulate, sweeps, export c)", ...)."""
    if not shape.spatial:
        raise ValueError(f"{what} runs 3R3T robots only so far; a {shape.name} robot ({shape.summary}) "
                         "is not one")


@cache
def pattern(name: str) -> Pattern:
    """The motion pattern called ``name`` (one of :data:`NAMES`, case as written there)."""
    if not isinstance(name, str) or name not in NAMES:
        raise ValueError(f"motion must be one of {', '.join(NAMES)}, got {checks.short(name)}")
    return _spatial() if name == SPATIAL else _generated(name)
