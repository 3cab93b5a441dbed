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
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from cablesim import checks
from cablesim.checks import EXACT_CONDITION_LIMIT
from cablesim.generated import dynamics as _dyn
from cablesim.generated import kinematics as _kin
from cablesim.generated import newton_euler as _ne
from cablesim.model import parameters
from cablesim.model.cables import CableModel, models_for
from cablesim.model.parameters import ParameterModel, model_of
from cablesim.model.parameters import model as parameter_model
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
    """A rigid platform hung from (or held by) n ≥ 6 cables.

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
    ) -> None:
        a = checks.anchors("platform_anchors", platform_anchors)
        b = checks.anchors("base_anchors", base_anchors)
        if a.shape != b.shape:
            raise ValueError(
                f"platform_anchors {a.shape} and base_anchors {b.shape} must have one row per "
                "cable each, the same number of rows"
            )
        if a.shape[0] < 6:
            raise ValueError(
                f"platform_anchors and base_anchors have {a.shape[0]} rows, but a spatial cable "
                "robot needs at least 6 cables to control 6 degrees of freedom"
            )
        twice = checks.coincident_cables(a, b)
        if twice:
            i, j = twice
            raise ValueError(
                f"cables {i} and {j} have coincident anchors (platform {a[i].tolist()}, base "
                f"{b[i].tolist()}): they are one cable twice, and K loses rank"
            )
        # Any positive definite inertia: the dynamics need no more (a test platform may be
        # no rigid body); robot files also demand the triangle inequalities of a body.
        self.params = parameters.check_platform("params", params, body=False)
        self.platform_anchors = a
        self.base_anchors = b
        self.model: ParameterModel = model_of(self.params)
        self.gravity = float(checks.in_range(
            "gravity", checks.finite_scalar("gravity", gravity), 0.0, checks.MAX_GRAVITY, unit="m/s²"))
        if not isinstance(name, str):
            raise TypeError(f"name must be a string, got {checks.short(name)}")
        self.pulley_radii, self.pulley_axes = _pulleys(pulley_radii, pulley_axes, a.shape[0])
        # Which cables run over a pulley, and their [axis, radius] rows in cable order: the
        # pulley kernels' table. The point-anchor kernels take the other cables.
        self.on_pulley = self.pulley_radii > 0
        self.pulley_table = np.ascontiguousarray(np.column_stack(
            [self.pulley_axes, self.pulley_radii])[self.on_pulley])
        self._any_pulley = bool(np.any(self.on_pulley))  # asked on every kernel call
        self.cable_models = models_for(cable_models, a.shape[0])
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
        method = tension_method or default_tension_method(n)
        problem = tension_limits_problem(self.tension_min, self.tension_max, method, n, self.tension_floor)
        if problem:
            raise ValueError(problem)
        self.tension_method = method

    def __repr__(self) -> str:
        return f"CableRobot(name={self.name!r}, n_cables={self.n_cables}, params={self.params.tolist()})"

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
                "cable_models": self.cable_models, "name": self.name}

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
        rho = checks.vector_or_batch("params", params, k, f"[{', '.join(self.model.names)}]")
        if rho.ndim == 2 and (q.ndim != 2 or rho.shape[0] != q.shape[0]):
            expected = f"({k},) or ({q.shape[0]}, {k})" if q.ndim == 2 else f"({k},) for a single pose"
            raise ValueError(f"params must have shape {expected}, one set per pose; got {rho.shape}")
        return rho

    @staticmethod
    def _states(**named: ArrayLike) -> list[np.ndarray]:
        arrays = [checks.vector_or_batch(name, v, 6, "one value per degree of freedom")
                  for name, v in named.items()]
        if len(arrays) > 1 and any(a.ndim == 2 for a in arrays):
            checks.same_batch(tuple(named), tuple(arrays))
        return arrays

    # ------------------------------------------------------------- kinematics
    def rotation_matrix(self, q: ArrayLike) -> np.ndarray:
        """R(Θ), body to world: (3, 3) or (N, 3, 3)."""
        (q,) = self._states(q=q)
        return _pick(_kin.rotation_matrix, _kin.rotation_matrix_batch, q)(q)

    def cable_vectors(self, q: ArrayLike) -> np.ndarray:
        """l_i from the platform anchor to where the cable leaves the base: b_i − c − R a_i
        for a point anchor, the segment to the leave point over a pulley: (n, 3) or (N, n, 3)."""
        (q,) = self._states(q=q)
        return self._per_cable((q,), (_kin.cable_vectors, _kin.cable_vectors_batch),
                               (_kin.pulley_cable_vectors, _kin.pulley_cable_vectors_batch), rows=True)

    def cable_lengths(self, q: ArrayLike) -> np.ndarray:
        """Cable lengths (m): |l_i|, plus the wrapped arc over a pulley: (n,) or (N, n)."""
        (q,) = self._states(q=q)
        return self._per_cable((q,), (_kin.cable_lengths, _kin.cable_lengths_batch),
                               (_kin.pulley_cable_lengths, _kin.pulley_cable_lengths_batch),
                               rows=True)[..., 0]

    def cable_velocities(self, q: ArrayLike, qd: ArrayLike) -> np.ndarray:
        """l̇_i (m/s), the rate at which each cable pays out: (n,) or (N, n).

        Virtual work makes this −Kᵀ q̇ with the generalised structure matrix K.
        """
        q, qd = self._states(q=q, qd=qd)
        return self._per_cable((q, qd), (_kin.cable_length_rates, _kin.cable_length_rates_batch),
                               (_kin.pulley_cable_length_rates, _kin.pulley_cable_length_rates_batch),
                               rows=True)[..., 0]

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
        """K(q) of the generalised form: (6, n) or (N, 6, n); column i per unit tension."""
        (q,) = self._states(q=q)
        return self._per_cable((q,), (_dyn.structure_matrix, _dyn.structure_matrix_batch),
                               (_dyn.pulley_structure_matrix, _dyn.pulley_structure_matrix_batch))

    def newton_euler_structure_matrix(self, q: ArrayLike) -> np.ndarray:
        """K_NE(q) = [e_i; a_i × Rᵀ e_i]: the wrench of a unit tension as world-frame force
        and body-frame moment about C (the generalised K is blkdiag(I3, Pᵀ) K_NE)."""
        (q,) = self._states(q=q)
        return self._per_cable((q,), (_ne.structure_matrix, _ne.structure_matrix_batch),
                               (_ne.pulley_structure_matrix, _ne.pulley_structure_matrix_batch))

    def _per_cable(self, states: tuple[np.ndarray, ...], point: tuple[Callable, Callable],
                   pulley: tuple[Callable, Callable], rows: bool = False) -> np.ndarray:
        """A per-cable kernel at the states: the point kernel for point anchors, the pulley
        kernel for cables over pulleys (radius 0 is a point anchor, bit for bit), merged in
        cable order. ``rows``: the kernel's cables are rows (n, k), else columns (k, n)."""
        batched = states[0].ndim == 2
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
        """(N,) bool: at which poses of q (N, 6) every cable's length and direction are
        defined (no anchor on its base point, none on a pulley's axis or inside its wheel)."""
        poses = checks.vector_or_batch("q", q, 6, "one pose per row").reshape(-1, 6)
        return ~np.any([where for where, _ in self._undefined_cables(poses)], axis=(0, 2))

    def _undefined_cable(self, q: np.ndarray) -> None:
        """Raise the reason a cable's geometry is undefined at some pose of q."""
        for where, reason in self._undefined_cables(q.reshape(-1, 6)):
            if np.any(where):
                cable = int(np.argwhere(where)[0, 1])
                raise ValueError(f"cable {cable} {reason}")
        # No anchor coincides, so the kernels overflowed: a pose beyond any robot's reach.
        raise ValueError(f"q = {checks.short(q.tolist())} puts a cable's length or direction out of the "
                         "floating-point range")

    def _undefined_cables(self, poses: np.ndarray) -> list[tuple[np.ndarray, str]]:
        """[(where (N, n) bool, why)] for each way a cable's geometry can be undefined."""
        with np.errstate(over="ignore", invalid="ignore"):  # the overflow being diagnosed
            anchors = poses[:, None, :3] + np.einsum("kij,nj->kni", self.rotation_matrix(poses),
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
        kernels = (self.model if model is None else parameter_model(model)).kernels
        return _pick(getattr(kernels, name), getattr(kernels, f"{name}_batch"), q)

    def mass_matrix(self, q: ArrayLike, params: ArrayLike | None = None) -> np.ndarray:
        """M(q, ρ), symmetric: (6, 6) or (N, 6, 6)."""
        (q,) = self._states(q=q)
        return self._kernel("mass_matrix", q)(q, self._params(params, q))

    def coriolis_vector(self, q: ArrayLike, qd: ArrayLike, params: ArrayLike | None = None) -> np.ndarray:
        """c(q, q̇, ρ) = C(q, q̇) q̇: (6,) or (N, 6)."""
        q, qd = self._states(q=q, qd=qd)
        return self._kernel("coriolis_vector", q)(q, qd, self._params(params, q))

    def coriolis_matrix(self, q: ArrayLike, qd: ArrayLike, params: ArrayLike | None = None) -> np.ndarray:
        """C(q, q̇, ρ) with Ṁ − 2C skew-symmetric: (6, 6) or (N, 6, 6)."""
        q, qd = self._states(q=q, qd=qd)
        return self._kernel("coriolis_matrix", q)(q, qd, self._params(params, q))

    def gravity_vector(self, q: ArrayLike, params: ArrayLike | None = None) -> np.ndarray:
        """g(q, ρ): [0, 0, m·g, 0, 0, 0] about the centre of mass, plus the moment of the
        weight about O in the 10-parameter model: (6,) or (N, 6)."""
        (q,) = self._states(q=q)
        return self._kernel("gravity_vector", q)(q, self._params(params, q), self.gravity)

    def regressor(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, model: str | None = None) -> np.ndarray:
        """Y(q, q̇, q̈) with Y ρ = M q̈ + c + g: (6, k) or (N, 6, k), k the size of ρ in the
        robot's parameter model, or in ``model`` ("rho7", "rho10") if given."""
        q, qd, qdd = self._states(q=q, qd=qd, qdd=qdd)
        return self._kernel("regressor", q, model)(q, qd, qdd, self.gravity)

    def slotine_li_regressor(
        self, q: ArrayLike, qd: ArrayLike, qd_ref: ArrayLike, qdd_ref: ArrayLike, model: str | None = None
    ) -> np.ndarray:
        """Y(q, q̇, q̇_r, q̈_r) with Y ρ = M q̈_r + C q̇_r + g: (6, k) or (N, 6, k), as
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
        the weight g_NE alone without q̇ and q̈ (defined at every orientation): (6,) or (N, 6)."""
        (pose,) = self._states(q=q)
        kernels = self.model.newton_euler_kernels

        def kernel(name: str) -> Callable[..., np.ndarray]:
            return _pick(getattr(kernels, name), getattr(kernels, f"{name}_batch"), pose)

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
        """q̈ = M⁻¹ (K u − c − g): (6,) or (N, 6). Tensions are taken as given (any sign)."""
        q, qd = self._states(q=q, qd=qd)
        u = checks.finite_array("tensions", tensions)
        expected = (q.shape[0], self.n_cables) if q.ndim == 2 else (self.n_cables,)
        if u.shape != expected:
            raise ValueError(f"tensions must have shape {expected} (one per cable), got {u.shape}")
        checks.away_from_euler_singularity(q)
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
        checks.away_from_euler_singularity(q)
        rho = self._params(params, q)
        wrench = (
            np.einsum("...ij,...j->...i", self.mass_matrix(q, rho), qdd)
            + self.coriolis_vector(q, qd, rho)
            + self.gravity_vector(q, rho)
        )
        structures = self.structure_matrix(q).reshape(-1, 6, self.n_cables)
        result = distribute_tensions_batch(structures, wrench.reshape(-1, 6), self.tension_min,
                                           self.tension_max, method=self.tension_method,
                                           floor=self.tension_floor if self.tension_floor.any() else None)
        if np.any(result.singular):
            index = int(np.argmax(result.singular))
            raise ValueError(
                f"the structure matrix is singular at q = {q.reshape(-1, 6)[index].tolist()} (1-norm "
                f"condition number {np.linalg.cond(structures[index], 1):.3g}, above "
                f"{EXACT_CONDITION_LIMIT:g}): the cables cannot produce every wrench there"
            )
        if self.tension_method != "exact" and not np.all(result.feasible):
            bad = int(np.flatnonzero(~result.feasible)[0])
            raise ValueError(
                f"no tensions within [{self.tension_lower.min():g}, "
                f"{self.tension_max.max():g}] N produce "
                f"the wrench {np.round(wrench.reshape(-1, 6)[bad], 6).tolist()} that q, qd, qdd and "
                f"params ask for at state {bad} (q = {q.reshape(-1, 6)[bad].tolist()}); the motion "
                "leaves the wrench-feasible workspace"
            )
        return result.tensions.reshape(wrench.shape[:-1] + (self.n_cables,))

    def describe(self) -> dict[str, Any]:
        pulleys = {"pulley_radii": self.pulley_radii.tolist()} if self.has_pulleys else {}
        models = {"cable_models": [m.fields() or {"model": "rigid"} for m in self.cable_models]
                  } if self.has_cable_models else {}
        return {
            "name": self.name,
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


def default_tension_method(n: int) -> str:
    """What a robot of n cables distributes with unless told: the exact solve for 6."""
    return "exact" if n == 6 else "closed-form"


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
    if method == "exact" and n != 6:
        return f'{how} "exact" needs exactly 6 cables, this robot has {n}'
    if method == "barycentre" and not np.all(np.isfinite(upper)):
        return (f'{up} must be finite for {how} "barycentre": the distribution takes the centroid '
                'of the tensions within the limits, which an unbounded limit leaves undefined (or use '
                '"closed-form" or "puncture", which aim such a cable at its lower limit)')
    return None
