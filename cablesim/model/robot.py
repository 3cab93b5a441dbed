"""The cable robot: geometry, platform parameters and its dynamics

    M(q, ρ) q̈ + c(q, q̇, ρ) + g(q, ρ) = K(q) u

in the generalised (Lagrange) form of ``docs/model.md``. Gravity lives on the
left (g = [0, 0, m·g, 0, 0, 0] when the pose is that of the centre of mass); u ≥ 0 are
the cable tensions, each pulling the platform from its anchor a_i towards the base
anchor b_i. The platform's ρ has 7 parameters (pose, anchors and inertia refer to the
centre of mass) or 10 (they refer to a reference point O off the centre of mass): see
:mod:`cablesim.model.parameters`.

Every method takes one state (q of shape (6,)) or a batch (q of shape (N, 6)), and
returns arrays with the batch axis first. The arithmetic is the generated code of
``generated/`` (installed as ``cablesim.generated``); this module validates inputs.

A robot of another motion pattern (``motion="3T"``, "2T", "1R2T", "2R3T":
:mod:`cablesim.model.patterns`) has the same methods on its own coordinates: q of its DOF
k entries, K of k rows, ρ of its parameter models (a point mass: [m]), the kernels of
``generated/motion_*``. Its anchors stay (n, 3); the components it does not use must be 0.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from types import ModuleType
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from cablesim import checks
from cablesim.checks import EXACT_CONDITION_LIMIT
from cablesim.generated import kinematics as _kin
from cablesim.model import parameters
from cablesim.model.cables import CableModel, models_for
from cablesim.model.parameters import ParameterModel, model_of
from cablesim.model.parameters import model as parameter_model
from cablesim.model.patterns import SPATIAL, Pattern, PatternModel, pattern
from cablesim.tensions.distribute import METHODS, distribute_tensions_batch

STANDARD_GRAVITY = 9.81
# The swivel axis of a point anchor (pulley radius 0), which has no wheel to turn: unused.
POINT_ANCHOR_AXIS = (0.0, 0.0, 1.0)


def _pick(single: Callable[..., np.ndarray], batch: Callable[..., np.ndarray], q: np.ndarray):
    """The kernel for q: one state's NumPy kernel (a ctypes call would cost more than it
    does), or for a batch the same kernel compiled when the C library is available."""
    return _fastest_batch(batch) if q.ndim == 2 else single


def _fastest_batch(batch: Callable[..., np.ndarray]) -> Callable[..., np.ndarray]:
    """The compiled form of the generated NumPy batch kernel ``batch``, or ``batch`` itself
    where no C library can be built (same arguments, same results to 1e-12)."""
    from cablesim.native import compiled  # ctypes and the build only for a batch

    if not compiled.available():
        return batch
    module = batch.__module__.rsplit(".", 1)[1]
    return compiled.batch(module, batch.__name__.removesuffix("_batch"))


class CableRobot:
    """A rigid platform hung from (or held by) n ≥ k cables, k the DOF of its motion pattern
    (6 for 3R3T).

    Args:
        platform_anchors: (n, 3) a_i in the body frame, relative to the platform's reference
            point: the centre of mass C for a 7-parameter ρ, the point O for a 10-parameter one (m).
        base_anchors: (n, 3) b_i in the world frame (m).
        params: the true platform: ρ = [m, Ixx, Iyy, Izz, Ixy, Ixz, Iyz] (kg, kg·m²), the
            inertia about C in the body frame, products as tensor entries; or ρ₁₀ = [m, m·cx,
            m·cy, m·cz, Ixx, Iyy, Izz, Ixy, Ixz, Iyz] about O (kg, kg·m, kg·m²), with the pose q
            that of O (see :mod:`cablesim.model.parameters`).
        gravity: gravitational acceleration along −z (m/s²).
        tension_min, tension_max: cable tension limits (N), scalars or (n,).
        tension_floor: the pretension (N), a scalar or (n,), that the distribution keeps
            every cable above (its ``floor``); at most tension_max. Unlike tension_min it
            is the controller's choice, not the hardware's limit.
        tension_method: how a wrench becomes tensions: "exact" (n = 6 only),
            "closed-form" (Pott's improved closed form), "qp", "min-2-norm", "min-1-norm",
            "min-inf-norm", "puncture" or "barycentre" (see
            :func:`cablesim.distribute_tensions`; each runs in Python and in the C loop, which
            runs barycentre for up to 8 cables); None picks "exact" for n = 6 and
            "closed-form" otherwise.
        pulley_radii: (n,) or a scalar, the radius (m) of a swivel pulley at each base
            anchor; 0 (the default) is a point anchor. Over a pulley, b_i is where the cable
            coming from the winch first touches the wheel, and the wheel turns about the
            swivel axis to face the platform anchor (see ``derive/model.py``): the length is
            the wrapped arc plus the segment, the tension pulls along the segment.
        pulley_axes: (n, 3) the swivel axis through each b_i, pointing back towards the
            winch (normalised here); needed for every radius > 0.
        cable_models: each cable's model (:mod:`cablesim.model.cables`): None (every cable
            rigid, today's results bit for bit), one :class:`CableModel` for every cable, or
            one per cable. Elastic and catenary cables need point anchors (no pulley); the
            dynamics and tension distribution treat every cable as rigid, the statics of
            :mod:`cablesim.model.statics` use the models.
        name: a label for reports and figures.
        motion: the motion pattern (:mod:`cablesim.model.patterns`): "3R3T" (the default),
            "2R3T", "1R2T", "3T" or "2T". Its DOF k sets the length of q and the rows of K, its
            parameter models the size of ρ; the anchor components it does not use must be 0.
            It needs n ≥ k cables: with n ≥ k + 1 the cables can hold the platform fully
            constrained, with n = k only gravity can close the wrench set (a suspended robot,
            :attr:`suspended_only`). Swivel pulleys and elastic or catenary cables are 3R3T's.

    Raises:
        ValueError: naming the field, the value and the limit (the pattern, and what it
            needs, for a robot of another pattern).
    """

    def __init__(
        self,
        platform_anchors: ArrayLike,
        base_anchors: ArrayLike,
        params: ArrayLike,
        gravity: float = STANDARD_GRAVITY,
        *,
        tension_min: ArrayLike = 0.0,
        tension_max: ArrayLike = np.inf,
        tension_floor: ArrayLike = 0.0,
        tension_method: str | None = None,
        pulley_radii: ArrayLike | None = None,
        pulley_axes: ArrayLike | None = None,
        cable_models: CableModel | Sequence[CableModel] | None = None,
        name: str = "custom",
        motion: str = SPATIAL,
    ) -> None:
        self.pattern: Pattern = pattern(motion)
        k = self.pattern.dof
        a = checks.anchors("platform_anchors", platform_anchors)
        b = checks.anchors("base_anchors", base_anchors)
        if a.shape != b.shape:
            raise ValueError(
                f"platform_anchors {a.shape} and base_anchors {b.shape} must have one row per "
                "cable each, the same number of rows"
            )
        if a.shape[0] < k:
            what = "a spatial cable robot" if self.pattern.spatial else f"a {self.pattern.name} robot"
            raise ValueError(
                f"platform_anchors and base_anchors have {a.shape[0]} rows, but {what} needs at "
                f"least {k} cables to control {k} degrees of freedom ({k + 1} to be fully "
                "constrained, or suspended with gravity closing the wrench set)"
            )
        if not self.pattern.spatial:
            problem = (self.pattern.anchor_problem("platform_anchors", a, self.pattern.platform_anchor_axes)
                       or self.pattern.anchor_problem("base_anchors", b, self.pattern.base_anchor_axes))
            if problem:
                raise ValueError(problem)
        twice = checks.coincident_cables(a, b)
        if twice:
            i, j = twice
            raise ValueError(
                f"cables {i} and {j} have coincident anchors (platform {a[i].tolist()}, base "
                f"{b[i].tolist()}): they are one cable twice, and K loses rank"
            )
        # Any positive definite inertia: the dynamics need no more (a test platform may be
        # no rigid body); robot files also demand the triangle inequalities of a body.
        self.params, self.model = self._platform(params)
        self.platform_anchors = a
        self.base_anchors = b
        # Each kernel's anchor arguments: the components the pattern uses, made once.
        self._anchor_arguments = self.pattern.anchor_arguments(a, b)
        self.gravity = float(checks.in_range(
            "gravity", checks.finite_scalar("gravity", gravity), 0.0, checks.MAX_GRAVITY, unit="m/s²"))
        if not isinstance(name, str):
            raise TypeError(f"name must be a string, got {checks.short(name)}")
        self.pulley_radii, self.pulley_axes = _pulleys(pulley_radii, pulley_axes, a.shape[0])
        if not self.pattern.spatial and np.any(self.pulley_radii > 0):
            i = int(np.argmax(self.pulley_radii > 0))
            raise ValueError(f"cable {i} runs over a swivel pulley (radius {self.pulley_radii[i]:g} m), but "
                             f"the {self.pattern.name} kernels take point anchors only (pulley radius 0)")
        # Which cables run over a pulley, and their [axis, radius] rows in cable order: the
        # pulley kernels' table. The point-anchor kernels take the other cables.
        self.on_pulley = self.pulley_radii > 0
        self.pulley_table = np.ascontiguousarray(np.column_stack(
            [self.pulley_axes, self.pulley_radii])[self.on_pulley])
        self._any_pulley = bool(np.any(self.on_pulley))  # asked on every kernel call
        self.cable_models = models_for(cable_models, a.shape[0])
        if not self.pattern.spatial and any(not m.rigid for m in self.cable_models):
            i = next(i for i, m in enumerate(self.cable_models) if not m.rigid)
            raise ValueError(f"cable {i} is {self.cable_models[i].kind}, but the elastic and catenary "
                             f"statics are 3R3T's so far: a {self.pattern.name} robot's cables are rigid")
        for i, model in enumerate(self.cable_models):
            if not model.rigid and self.on_pulley[i]:
                raise ValueError(f"cable {i} is {model.kind} and runs over a swivel pulley (radius "
                                 f"{self.pulley_radii[i]:g} m): the elastic and catenary models are "
                                 "for point anchors; give it pulley radius 0 or the rigid model")
        self.name = name
        n = a.shape[0]
        self.tension_min = tension_bound("tension_min", tension_min, n, allow_infinite=False)
        self.tension_max = tension_bound("tension_max", tension_max, n, allow_infinite=True)
        self.tension_floor = tension_bound("tension_floor", tension_floor, n, allow_infinite=False)
        if tension_method is not None and (not isinstance(tension_method, str)
                                           or tension_method not in METHODS):
            raise ValueError(f"tension_method must be one of {', '.join(METHODS)} or None, "
                             f"got {checks.short(tension_method)}")
        method = tension_method or default_tension_method(n, k)
        problem = tension_limits_problem(self.tension_min, self.tension_max, method, n, self.tension_floor,
                                         dof=k)
        if problem:
            raise ValueError(problem)
        self.tension_method = method

    def _platform(self, params: ArrayLike) -> tuple[np.ndarray, ParameterModel | PatternModel]:
        """(ρ, its model) of the robot's platform, checked for the robot's pattern."""
        if self.pattern.spatial:
            # Any positive definite inertia: the dynamics need no more (a test platform may be
            # no rigid body); robot files also demand the triangle inequalities of a body.
            rho = parameters.check_platform("params", params, body=False)
            return rho, model_of(rho)
        rho = checks.finite_array("params", params)
        models = self.pattern.models.values()
        model = next((m for m in models if rho.shape == (m.size,)), None)
        if model is None:
            listing = " or ".join(f"({m.size},): [{', '.join(m.names)}] ({m.reference_point})"
                                  for m in models)
            raise ValueError(f"params of a {self.pattern.name} robot must have shape {listing}; got "
                             f"shape {rho.shape}")
        problem = self.pattern.params_problem(model, rho)
        if problem:
            raise ValueError(problem)
        return rho, model

    def __repr__(self) -> str:
        motion = "" if self.pattern.spatial else f", motion={self.pattern.name!r}"
        return (f"CableRobot(name={self.name!r}, n_cables={self.n_cables}, params={self.params.tolist()}"
                f"{motion})")

    @property
    def dof(self) -> int:
        """k, the degrees of freedom of the robot's motion pattern: the length of q."""
        return self.pattern.dof

    @property
    def suspended_only(self) -> bool:
        """Whether the robot has as many cables as degrees of freedom (n = k): then only
        gravity, acting as one more cable, can make a pose wrench-feasible."""
        return self.n_cables == self.dof


    @property
    def tension_lower(self) -> np.ndarray:
        """(n,) the least tension the distribution may give each cable: its limit
        ``tension_min`` or its pretension ``tension_floor``, whichever is higher."""
        return np.maximum(self.tension_min, self.tension_floor)

    def _arguments(self) -> dict[str, Any]:
        """The constructor arguments that make this robot again."""
        return {"platform_anchors": self.platform_anchors, "base_anchors": self.base_anchors,
                "params": self.params, "gravity": self.gravity,
                "tension_min": self.tension_min, "tension_max": self.tension_max,
                "tension_floor": self.tension_floor, "tension_method": self.tension_method,
                "pulley_radii": self.pulley_radii, "pulley_axes": self.pulley_axes,
                "cable_models": self.cable_models, "name": self.name, "motion": self.pattern.name}

    def replace(self, **changes: Any) -> CableRobot:
        """A copy with some constructor arguments changed and every other one kept (anchors,
        platform, gravity, tension limits and method, pulleys, name), checked again as a new
        robot is: ``robot.replace(params=identified)``. A copy rebuilt field by field loses
        the fields it forgets (tension limits, pulleys)."""
        fields = self._arguments()
        unknown = sorted(set(changes) - set(fields))
        if unknown:
            raise TypeError(f"CableRobot.replace got {', '.join(unknown)}; it takes {', '.join(fields)}")
        return CableRobot(**(fields | changes))

    def __reduce__(self) -> tuple[Any, ...]:
        """Pickled as its constructor arguments (its kernels are modules, which do not
        pickle), so that a robot can go to another process: a Dask worker."""
        return (_rebuild, (self._arguments(),))

    @property
    def n_cables(self) -> int:
        return int(self.platform_anchors.shape[0])

    @property
    def has_pulleys(self) -> bool:
        """Whether some cable runs over a swivel pulley (radius > 0) at its base anchor."""
        return self._any_pulley

    @property
    def has_cable_models(self) -> bool:
        """Whether some cable is elastic or a catenary (not rigid)."""
        return any(not m.rigid for m in self.cable_models)

    def cable_table(self) -> list[dict[str, Any]]:
        """Each cable as a robot file describes it: its ``platform_anchor`` and
        ``base_anchor``, over a swivel pulley its ``pulley_radius`` and ``pulley_axis``
        (a point anchor has neither), and an elastic or catenary cable's ``model`` and its
        fields, as plain numbers."""
        return [{"platform_anchor": a.tolist(), "base_anchor": b.tolist(),
                 **({"pulley_radius": float(r), "pulley_axis": u.tolist()} if r > 0 else {}),
                 **m.fields()}
                for a, b, r, u, m in zip(self.platform_anchors, self.base_anchors, self.pulley_radii,
                                         self.pulley_axes, self.cable_models, strict=True)]

    @property
    def center_of_mass(self) -> np.ndarray:
        """c (3,), the centre of mass relative to the pose's reference point (body frame, m);
        zero for a 7-parameter platform."""
        return self.model.center_of_mass(self.params)

    # ------------------------------------------------------------------ checks
    def _params(self, params: ArrayLike | None, q: np.ndarray) -> np.ndarray:
        """ρ for a call with poses q: (k,) for any q, or (N, k) with a batch of N poses, k the
        size of the robot's parameter model."""
        if params is None:
            return self.params
        k = self.model.size
        what = f"[{', '.join(self.model.names)}]"
        if not self.pattern.spatial:
            what += f" of the {self.pattern.name} robot"
        rho = checks.vector_or_batch("params", params, k, what)
        if rho.ndim == 2 and (q.ndim != 2 or rho.shape[0] != q.shape[0]):
            expected = f"({k},) or ({q.shape[0]}, {k})" if q.ndim == 2 else f"({k},) for a single pose"
            raise ValueError(f"params must have shape {expected}, one set per pose; got {rho.shape}")
        return rho

    def _states(self, **named: ArrayLike) -> list[np.ndarray]:
        k = self.pattern.dof
        what = ("one value per degree of freedom" if self.pattern.spatial else
                f"one value per degree of freedom of the {self.pattern.name} pattern, "
                f"{self.pattern.describe_pose()}")
        arrays = [checks.vector_or_batch(name, v, k, what) for name, v in named.items()]
        if len(arrays) > 1 and any(a.ndim == 2 for a in arrays):
            checks.same_batch(tuple(named), tuple(arrays))
        return arrays

    # ------------------------------------------------------------- kinematics
    def rotation_matrix(self, q: ArrayLike) -> np.ndarray:
        """R(Θ), body to world: (3, 3) or (N, 3, 3); the identity for a point mass."""
        (q,) = self._states(q=q)
        if not self.pattern.has_orientation:
            return np.broadcast_to(np.eye(3), q.shape[:-1] + (3, 3)).copy()
        kinematics = self.pattern.kinematics
        if self.pattern.spatial:
            return _pick(kinematics.rotation_matrix, kinematics.rotation_matrix_batch, q)(q)
        return (kinematics.rotation_matrix_batch if q.ndim == 2 else kinematics.rotation_matrix)(q)

    def cable_vectors(self, q: ArrayLike) -> np.ndarray:
        """l_i from the platform anchor to where the cable leaves the base: b_i − c − R a_i
        for a point anchor, the segment to the leave point over a pulley: (n, 3) or (N, n, 3),
        the components a pattern does not use 0."""
        (q,) = self._states(q=q)
        vectors = self._per_cable((q,), "kinematics", "cable_vectors", rows=True)
        if vectors.shape[-1] == 3:
            return vectors
        out = np.zeros(vectors.shape[:-1] + (3,))
        out[..., list(self.pattern.base_anchor_axes)] = vectors
        return out

    def cable_lengths(self, q: ArrayLike) -> np.ndarray:
        """Cable lengths (m): |l_i|, plus the wrapped arc over a pulley: (n,) or (N, n)."""
        (q,) = self._states(q=q)
        return self._per_cable((q,), "kinematics", "cable_lengths", rows=True)[..., 0]

    def cable_velocities(self, q: ArrayLike, qd: ArrayLike) -> np.ndarray:
        """l̇_i (m/s), the rate at which each cable pays out: (n,) or (N, n).

        Virtual work makes this −Kᵀ q̇ with the generalised structure matrix K.
        """
        q, qd = self._states(q=q, qd=qd)
        return self._per_cable((q, qd), "kinematics", "cable_length_rates", rows=True)[..., 0]

    def pulley_wrap_angles(self, q: ArrayLike) -> np.ndarray:
        """β_i, the angle each cable wraps its pulley (rad; 0 for point anchors): (n,) or (N, n)."""
        (q,) = self._states(q=q)
        angles = np.zeros(q.shape[:-1] + (self.n_cables,))
        if self.has_pulleys:
            on = self.on_pulley
            fn = _pick(_kin.pulley_wrap_angles, _kin.pulley_wrap_angles_batch, q)
            with np.errstate(invalid="ignore"):
                angles[..., on] = fn(q, self.platform_anchors[on], self.base_anchors[on],
                                     self.pulley_table)[..., 0]
        return angles

    # --------------------------------------------------------------- dynamics
    def structure_matrix(self, q: ArrayLike) -> np.ndarray:
        """K(q) of the generalised form: (k, n) or (N, k, n), k the DOF; column i per unit tension."""
        (q,) = self._states(q=q)
        return self._per_cable((q,), "dynamics", "structure_matrix")

    def newton_euler_structure_matrix(self, q: ArrayLike) -> np.ndarray:
        """K_NE(q) = [e_i; a_i × Rᵀ e_i]: the wrench of a unit tension as world-frame force
        and body-frame moment about C (the generalised K is blkdiag(I3, Pᵀ) K_NE); a pattern's
        rows are its force components and moments (the generalised K where the forms coincide)."""
        (q,) = self._states(q=q)
        return self._per_cable((q,), "newton_euler", "structure_matrix")

    def _per_cable(self, states: tuple[np.ndarray, ...], module: str, name: str, rows: bool = False
                   ) -> np.ndarray:
        """The per-cable kernel ``name`` of the pattern's generated ``module`` at the states:
        for 3R3T the point kernel for point anchors and the pulley kernel (``pulley_<name>``)
        for cables over pulleys (radius 0 is a point anchor, bit for bit), merged in cable
        order. ``rows``: the kernel's cables are rows (n, k), else columns (k, n)."""
        kernels = getattr(self.pattern, module)
        point = (getattr(kernels, name), getattr(kernels, f"{name}_batch"))
        batched = states[0].ndim == 2
        if not self.pattern.spatial:  # no pulleys, NumPy kernels (the compiled ones are 3R3T's)
            with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                try:
                    out = point[batched](*states, *self._anchor_arguments)
                except (ZeroDivisionError, ValueError, OverflowError):  # x/0, sqrt of < 0, x**2 > max
                    self._undefined_cable(states[0])
            if not np.all(np.isfinite(out)):
                self._undefined_cable(states[0])
            return out
        pulley = (getattr(kernels, f"pulley_{name}"), getattr(kernels, f"pulley_{name}_batch"))
        a, b = self.platform_anchors, self.base_anchors
        if not (batched or self.has_pulleys):  # the control loop's case: no NumPy warnings to mute
            try:
                out = point[0](*states, a, b)
            except (ZeroDivisionError, ValueError, OverflowError):  # x/0, sqrt of < 0, x**2 > max
                self._undefined_cable(states[0])
            if not math.isfinite(out.sum()):
                self._undefined_cable(states[0])
            return out

        try:
            with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                point_kernel, pulley_kernel = (_pick(*point, states[0]), _pick(*pulley, states[0]))
                if not self.has_pulleys:
                    out = point_kernel(*states, a, b)
                else:
                    on = self.on_pulley
                    point_part = point_kernel(*states, a[~on], b[~on])
                    pulley_part = pulley_kernel(*states, a[on], b[on], self.pulley_table)
                    axis = (0 if rows else 1) + batched
                    shape = list(point_part.shape)
                    shape[axis] = self.n_cables
                    out = np.empty(shape)
                    np.moveaxis(out, axis, 0)[~on] = np.moveaxis(point_part, axis, 0)
                    np.moveaxis(out, axis, 0)[on] = np.moveaxis(pulley_part, axis, 0)
        except (ZeroDivisionError, ValueError, OverflowError):  # single-state kernels: x/0, sqrt of < 0
            out = np.full(1, np.nan)
        if not np.all(np.isfinite(out)):
            self._undefined_cable(states[0])
        return out

    def geometry_defined(self, q: ArrayLike) -> np.ndarray:
        """(N,) bool: at which poses of q (N, k) every cable's length and direction are
        defined (no anchor on its base point, none on a pulley's axis or inside its wheel)."""
        k = self.dof
        poses = checks.vector_or_batch("q", q, k, "one pose per row").reshape(-1, k)
        return ~np.any([where for where, _ in self._undefined_cables(poses)], axis=(0, 2))

    def _undefined_cable(self, q: np.ndarray) -> None:
        """Raise the reason a cable's geometry is undefined at some pose of q."""
        for where, reason in self._undefined_cables(q.reshape(-1, self.dof)):
            if np.any(where):
                cable = int(np.argwhere(where)[0, 1])
                raise ValueError(f"cable {cable} {reason}")
        # No anchor coincides, so the kernels overflowed: a pose beyond any robot's reach.
        raise ValueError(f"q = {checks.short(q.tolist())} puts a cable's length or direction out of the "
                         "floating-point range")

    def _undefined_cables(self, poses: np.ndarray) -> list[tuple[np.ndarray, str]]:
        """[(where (N, n) bool, why)] for each way a cable's geometry can be undefined."""
        poses = self.pattern.embed_pose(poses)  # the 6-DOF pose: anchors are (n, 3) in every pattern
        with np.errstate(over="ignore", invalid="ignore"):  # the overflow being diagnosed
            rotation = _pick(_kin.rotation_matrix, _kin.rotation_matrix_batch, poses)(poses)
            anchors = poses[:, None, :3] + np.einsum("kij,nj->kni", rotation,
                                                      self.platform_anchors)  # A_i (N, n, 3)
            reach = anchors - self.base_anchors
            axial = np.einsum("kni,ni->kn", reach, self.pulley_axes)
            radial = np.linalg.norm(reach - axial[..., None] * self.pulley_axes, axis=-1)
            distance = np.hypot(radial - self.pulley_radii, axial)
            length = np.linalg.norm(reach, axis=-1)
        on = self.on_pulley
        return [
            (~on & (length < 1e-12),
             "has zero length at this pose: its platform anchor sits on its base anchor and its "
             "direction is undefined"),
            (on & (radial < 1e-12),
             "has its platform anchor on its pulley's swivel axis, where the pulley's turn is undefined"),
            (on & (distance <= self.pulley_radii),
             "has its platform anchor inside its pulley's wheel"),
        ]

    def _kernel(self, name: str, q: np.ndarray, model: str | None = None) -> Callable[..., np.ndarray]:
        """The generated kernel ``name`` of the robot's parameter model (or of ``model``)."""
        return self._kernel_of((self.model if model is None else self._model_named(model)).kernels, name, q)

    def _kernel_of(self, kernels: ModuleType, name: str, q: np.ndarray) -> Callable[..., np.ndarray]:
        """The kernel ``name`` of the generated module ``kernels`` for q: one state's or the
        batch's (compiled for 3R3T where the C library is available; the compiled kernels
        are 3R3T's, a pattern's run in NumPy)."""
        if not self.pattern.spatial:
            return getattr(kernels, f"{name}_batch" if q.ndim == 2 else name)
        return _pick(getattr(kernels, name), getattr(kernels, f"{name}_batch"), q)

    def _model_named(self, name: str) -> ParameterModel | PatternModel:
        """The parameter model ``name`` of the robot's pattern ("rho7", "rho10" for 3R3T)."""
        if self.pattern.spatial:
            return parameter_model(name)
        if name not in self.pattern.models:
            raise ValueError(f"model of a {self.pattern.name} robot must be one of "
                             f"{', '.join(self.pattern.models)}, got {checks.short(name)}")
        return self.pattern.models[name]

    def mass_matrix(self, q: ArrayLike, params: ArrayLike | None = None) -> np.ndarray:
        """M(q, ρ), symmetric: (k, k) or (N, k, k), k the DOF."""
        (q,) = self._states(q=q)
        return self._kernel("mass_matrix", q)(q, self._params(params, q))

    def coriolis_vector(self, q: ArrayLike, qd: ArrayLike, params: ArrayLike | None = None) -> np.ndarray:
        """c(q, q̇, ρ) = C(q, q̇) q̇: (k,) or (N, k)."""
        q, qd = self._states(q=q, qd=qd)
        return self._kernel("coriolis_vector", q)(q, qd, self._params(params, q))

    def coriolis_matrix(self, q: ArrayLike, qd: ArrayLike, params: ArrayLike | None = None) -> np.ndarray:
        """C(q, q̇, ρ) with Ṁ − 2C skew-symmetric: (k, k) or (N, k, k), k the DOF."""
        q, qd = self._states(q=q, qd=qd)
        return self._kernel("coriolis_matrix", q)(q, qd, self._params(params, q))

    def gravity_vector(self, q: ArrayLike, params: ArrayLike | None = None) -> np.ndarray:
        """g(q, ρ): [0, 0, m·g, 0, 0, 0] about the centre of mass, plus the moment of the
        weight about O in the 10-parameter model: (k,) or (N, k)."""
        (q,) = self._states(q=q)
        return self._kernel("gravity_vector", q)(q, self._params(params, q), self.gravity)

    def regressor(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, model: str | None = None) -> np.ndarray:
        """Y(q, q̇, q̈) with Y ρ = M q̈ + c + g: (k, p) or (N, k, p), p the size of ρ in the
        robot's parameter model, or in ``model`` ("rho7", "rho10") if given."""
        q, qd, qdd = self._states(q=q, qd=qd, qdd=qdd)
        return self._kernel("regressor", q, model)(q, qd, qdd, self.gravity)

    def slotine_li_regressor(
        self, q: ArrayLike, qd: ArrayLike, qd_ref: ArrayLike, qdd_ref: ArrayLike, model: str | None = None
    ) -> np.ndarray:
        """Y(q, q̇, q̇_r, q̈_r) with Y ρ = M q̈_r + C q̇_r + g: (k, p) or (N, k, p), as
        :meth:`regressor`."""
        q, qd, qd_ref, qdd_ref = self._states(q=q, qd=qd, qd_ref=qd_ref, qdd_ref=qdd_ref)
        return self._kernel("slotine_li_regressor", q, model)(q, qd, qd_ref, qdd_ref, self.gravity)

    def mechanical_energy(self, q: ArrayLike, qd: ArrayLike, params: ArrayLike | None = None) -> np.ndarray:
        """[kinetic, potential] energy of the platform (J): (2,) or (N, 2)."""
        q, qd = self._states(q=q, qd=qd)
        return self._kernel("mechanical_energy", q)(q, qd, self._params(params, q), self.gravity)

    def newton_euler_wrench(self, q: ArrayLike, qd: ArrayLike | None = None, qdd: ArrayLike | None = None
                            ) -> np.ndarray:
        """The wrench the cables must apply, in the coordinates of K_NE (world-frame force,
        body-frame moment about the reference point): M_NE q̈ + c_NE + g_NE for a motion,
        the weight g_NE alone without q̇ and q̈ (defined at every orientation): (k,) or (N, k)."""
        (pose,) = self._states(q=q)
        kernels = self.model.newton_euler_kernels

        def kernel(name: str) -> Callable[..., np.ndarray]:
            return self._kernel_of(kernels, name, pose)

        gravity = kernel("gravity_vector")(pose, self.params, self.gravity)
        if qd is None or qdd is None:
            if qd is not None or qdd is not None:
                raise ValueError("newton_euler_wrench takes both qd and qdd (a motion) or neither (at rest)")
            return gravity
        q, qd, qdd = self._states(q=q, qd=qd, qdd=qdd)
        mass = kernel("mass_matrix")(q, self.params)
        coriolis = kernel("coriolis_vector")(q, qd, self.params)
        return np.einsum("...ij,...j->...i", mass, qdd) + coriolis + gravity

    def forward_dynamics(
        self, q: ArrayLike, qd: ArrayLike, tensions: ArrayLike, params: ArrayLike | None = None
    ) -> np.ndarray:
        """q̈ = M⁻¹ (K u − c − g): (k,) or (N, k). Tensions are taken as given (any sign)."""
        q, qd = self._states(q=q, qd=qd)
        u = checks.finite_array("tensions", tensions)
        expected = (q.shape[0], self.n_cables) if q.ndim == 2 else (self.n_cables,)
        if u.shape != expected:
            raise ValueError(f"tensions must have shape {expected} (one per cable), got {u.shape}")
        self._away_from_chart_singularity(q)
        rho = self._params(params, q)
        wrench = np.einsum("...ij,...j->...i", self.structure_matrix(q), u)
        rhs = wrench - self.coriolis_vector(q, qd, rho) - self.gravity_vector(q, rho)
        try:
            return np.linalg.solve(self.mass_matrix(q, rho), rhs[..., None])[..., 0]
        except np.linalg.LinAlgError as error:  # only a given ρ can: the robot's own is checked
            raise ValueError("params give a singular mass matrix: their mass and inertia must be "
                             "positive (definite)") from error

    def inverse_dynamics(
        self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, params: ArrayLike | None = None
    ) -> np.ndarray:
        """Tensions u with K u = M q̈ + c + g by the robot's ``tension_method``: (n,) or (N, n).

        Tensions that meet the wrench, or ValueError (what exact, feasible and singular mean:
        :mod:`cablesim.tensions.distribute`). "exact" (6 cables) returns the solve whatever
        its signs and the limits (check them: a negative tension is a cable that would have
        to push), and raises where K is singular. The other methods return tensions within
        the limits and above ``tension_floor``, and raise where they find none that are feasible.
        """
        q, qd, qdd = self._states(q=q, qd=qd, qdd=qdd)
        self._away_from_chart_singularity(q)
        rho = self._params(params, q)
        wrench = (
            np.einsum("...ij,...j->...i", self.mass_matrix(q, rho), qdd)
            + self.coriolis_vector(q, qd, rho)
            + self.gravity_vector(q, rho)
        )
        k = self.dof
        structures = self.structure_matrix(q).reshape(-1, k, self.n_cables)
        result = distribute_tensions_batch(structures, wrench.reshape(-1, k), self.tension_min,
                                           self.tension_max, method=self.tension_method,
                                           floor=self.tension_floor if self.tension_floor.any() else None)
        if np.any(result.singular):
            index = int(np.argmax(result.singular))
            raise ValueError(
                f"the structure matrix is singular at q = {q.reshape(-1, k)[index].tolist()} (1-norm "
                f"condition number {np.linalg.cond(structures[index], 1):.3g}, above "
                f"{EXACT_CONDITION_LIMIT:g}): the cables cannot produce every wrench there"
            )
        if self.tension_method != "exact" and not np.all(result.feasible):
            bad = int(np.flatnonzero(~result.feasible)[0])
            raise ValueError(
                f"no tensions within [{self.tension_lower.min():g}, "
                f"{self.tension_max.max():g}] N produce "
                f"the wrench {np.round(wrench.reshape(-1, k)[bad], 6).tolist()} that q, qd, qdd and "
                f"params ask for at state {bad} (q = {q.reshape(-1, k)[bad].tolist()}); the motion "
                "leaves the wrench-feasible workspace"
            )
        return result.tensions.reshape(wrench.shape[:-1] + (self.n_cables,))

    def _away_from_chart_singularity(self, q: np.ndarray) -> None:
        """Raise where the pattern's angles are at their chart's singularity (3R3T: cos θ2 = 0,
        2R3T: cos θ1 = 0, the tool axis horizontal along ±y), where M and K lose rank."""
        if self.pattern.spatial:
            checks.away_from_euler_singularity(q)
            return
        axis = self.pattern.singular_axis
        if axis is None:
            return
        index = self.pattern.pose_axes.index(axis)
        cosine = np.abs(np.cos(q[..., index]))
        if np.any(cosine < checks.EULER_SINGULARITY_COS):
            worst = int(np.argmin(cosine))
            angle = float(np.ravel(q[..., index])[worst])
            where = f" (state {worst} of the batch)" if q.ndim == 2 else ""
            name = self.pattern.coordinates[index]
            raise ValueError(f"q[{index}] = {name} = {angle:.6g} rad{where} of the {self.pattern.name} robot "
                             "is "
                             f"at its chart's singularity cos {name} = 0 (±{math.pi / 2:.6g}), where M and K "
                             f"lose rank; keep |{name}| < π/2")

    def describe(self) -> dict[str, Any]:
        pulleys = {"pulley_radii": self.pulley_radii.tolist()} if self.has_pulleys else {}
        models = {"cable_models": [m.fields() or {"model": "rigid"} for m in self.cable_models]
                  } if self.has_cable_models else {}
        motion = {} if self.pattern.spatial else {"motion": self.pattern.name}
        return {
            "name": self.name,
            **motion,
            "n_cables": self.n_cables,
            **pulleys,
            **models,
            "params": dict(zip(self.model.names, self.params.tolist(), strict=True)),
            "gravity": self.gravity,
            "tension_method": self.tension_method,
        }


def _rebuild(arguments: dict[str, Any]) -> CableRobot:
    """A pickled robot (:meth:`CableRobot.__reduce__`), checked again as a new robot is."""
    return CableRobot(**arguments)


def default_tension_method(n: int, dof: int = 6) -> str:
    """What a robot of n cables for dof degrees of freedom distributes with unless told: the
    exact solve for n = dof."""
    return "exact" if n == dof else "closed-form"


def tension_bound(name: str, value: ArrayLike, n: int, *, allow_infinite: bool) -> np.ndarray:
    """A tension limit (N) for each of n cables, from a number or (n,) of them: each in
    [0, MAX_FORCE_N], or inf (no limit) with ``allow_infinite``."""
    array = checks.finite_array(name, value, math.inf)  # NaN refused here, inf below
    if array.ndim == 0:
        array = np.full(n, float(array))
    elif array.shape != (n,):
        raise ValueError(f"{name} must be a number or have shape ({n},), one per cable; got shape "
                         f"{array.shape}")
    checks.in_range(name, array, 0.0, math.inf, unit="N")
    too_large = (array > checks.MAX_FORCE_N) & (np.isfinite(array) | (not allow_infinite))
    if too_large.any():
        i = int(np.argmax(too_large))
        allowed = " or inf for no limit" if allow_infinite else ""
        raise ValueError(f"{name}[{i}] must be at most {checks.MAX_FORCE_N:g} N{allowed}, got {array[i]:g} N")
    return array


def _pulleys(radii: ArrayLike | None, axes: ArrayLike | None, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(radii (n,), unit swivel axes (n, 3)); a point anchor (radius 0) gets POINT_ANCHOR_AXIS."""
    r = np.zeros(n) if radii is None else checks.finite_array("pulley_radii", radii)
    if r.ndim == 0:
        r = np.full(n, float(r))
    if r.shape != (n,) or np.any(r < 0):
        raise ValueError(f"pulley_radii must be {n} radii ≥ 0 (m), one per cable (0: a point "
                         f"anchor), got {np.asarray(radii).tolist()}")
    u = np.tile(POINT_ANCHOR_AXIS, (n, 1)) if axes is None else checks.anchors("pulley_axes", axes)
    if u.shape != (n, 3):
        raise ValueError(f"pulley_axes must have shape ({n}, 3), one swivel axis per cable, got {u.shape}")
    norms = np.linalg.norm(u, axis=1)
    bad = np.flatnonzero((r > 0) & (norms < 1e-9))
    if bad.size:
        i = int(bad[0])
        raise ValueError(f"pulley_axes[{i}] = {u[i].tolist()} must be a non-zero direction: the swivel "
                         f"axis of cable {i}'s pulley (radius {r[i]} m)")
    # Axes already of unit length (to 1e-12) are kept as they are, so that normalising is
    # idempotent and a robot written to a file reads back the same.
    scale = np.where((norms > 1e-9) & (np.abs(norms - 1.0) > 1e-12), norms, 1.0)
    unit = u / scale[:, None]
    return r, np.where(r[:, None] > 0, unit, POINT_ANCHOR_AXIS)


def tension_limits_problem(
    lower: np.ndarray, upper: np.ndarray, method: str, n: int, floor: np.ndarray,
    names: tuple[str, str, str, str] = ("tension_min", "tension_max", "tension_method", "tension_floor"),
    dof: int = 6,
) -> str | None:
    """What is wrong with tension limits, a distribution method and a pretension floor taken
    together, in the ``names`` of (lower, upper, method, floor); None if nothing."""
    low, up, how, pretension = names
    bad = np.flatnonzero(lower > upper)
    if bad.size:
        i = int(bad[0])
        return (f"{low}[{i}] = {lower[i]:g} N exceeds {up}[{i}] = {upper[i]:g} N; the lower limit "
                "must not exceed the upper")
    bad = np.flatnonzero(floor > upper)
    if bad.size:
        i = int(bad[0])
        return (f"{pretension}[{i}] = {floor[i]:g} N exceeds {up}[{i}] = {upper[i]:g} N; the pretension "
                "must not exceed the upper limit")
    if method == "exact" and n != dof:
        return f'{how} "exact" needs exactly {dof} cables (one per degree of freedom), this robot has {n}'
    if method == "barycentre" and not np.all(np.isfinite(upper)):
        return (f'{up} must be finite for {how} "barycentre": the distribution takes the centroid '
                'of the tensions within the limits, which an unbounded limit leaves undefined (or use '
                '"closed-form" or "puncture", which aim such a cable at its lower limit)')
    return None
