"""The closed loop's C functions (``cablesim/native/csrc/cablesim_loop.h``) as typed Python
calls on NumPy arrays and plain values: the laws (:class:`Law`), the projection of an
estimate, tension distribution, the sensors' forward kinematics, observer gains and noise,
and whole runs (:class:`Run`).

The structs C reads hold raw pointers into NumPy arrays: each handle here keeps the arrays
its struct points to alive as long as it lives. Every call checks the shapes of the arrays
it passes (a wrong shape would make C read or write past one); what the numbers mean is
for the callers to check, in their users' terms. A call returns C's status code
(:mod:`cablesim.failures`) beside its results, for the caller to explain.
"""

from __future__ import annotations

import ctypes
import math
from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple, Protocol

import numpy as np
from numpy.typing import ArrayLike

from cablesim import checks
from cablesim.checks import bound_tolerance
from cablesim.native import structs
from cablesim.native.structs import lib


class RobotFields(Protocol):
    """What the loop reads of a robot (a :class:`cablesim.model.robot.CableRobot`)."""

    @property
    def n_cables(self) -> int: ...
    @property
    def platform_anchors(self) -> np.ndarray: ...
    @property
    def base_anchors(self) -> np.ndarray: ...
    @property
    def has_pulleys(self) -> bool: ...
    @property
    def pulley_axes(self) -> np.ndarray: ...
    @property
    def pulley_radii(self) -> np.ndarray: ...
    @property
    def tension_min(self) -> np.ndarray: ...
    @property
    def tension_max(self) -> np.ndarray: ...
    @property
    def tension_lower(self) -> np.ndarray: ...
    @property
    def gravity(self) -> float: ...
    @property
    def tension_method(self) -> str: ...


def _array(name: str, value: ArrayLike, shape: tuple[int, ...], dtype: Any = float) -> np.ndarray:
    """``value`` as a C-contiguous array of ``shape`` for C to read or write."""
    array = np.ascontiguousarray(value, dtype=dtype)
    if array.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got shape {array.shape}")
    return array


def _pointer(array: np.ndarray | None) -> int | None:
    """The address of a C-contiguous array's data (None for NULL)."""
    return None if array is None else array.ctypes.data


class _Held:
    """A struct and the arrays its pointers refer to."""

    def __init__(self, struct: Any) -> None:
        self.struct = struct
        self._keep: list[Any] = []

    def hold(self, array: np.ndarray) -> int:
        self._keep.append(array)
        return array.ctypes.data


class RobotStruct(_Held):
    """cs_robot of a robot: its geometry, tension limits and distribution method; the
    tension limits count as met within ``bound_tol`` (default: cablesim.checks.bound_tolerance)."""

    def __init__(self, robot: RobotFields, bound_tol: float | None = None) -> None:
        super().__init__(structs.Robot())
        n = robot.n_cables
        if n > structs.MAX_CABLES:
            raise ValueError(f"the C loop runs robots of up to {structs.MAX_CABLES} cables, this one has {n}")
        s = self.struct
        # The loop's distribution keeps the pretension floor: it is the lower limit it aims above.
        lower = _array("tension_min", robot.tension_lower, (n,))
        upper = _array("tension_max", robot.tension_max, (n,))
        s.n = n
        s.platform_anchors = self.hold(_array("platform_anchors", robot.platform_anchors, (n, 3)))
        s.base_anchors = self.hold(_array("base_anchors", robot.base_anchors, (n, 3)))
        if robot.has_pulleys:  # [axis, radius] per cable, radius 0 for a point anchor, as CableRobot has them
            s.pulleys = self.hold(_array("pulleys", np.column_stack([robot.pulley_axes, robot.pulley_radii]),
                                         (n, 4)))
        s.tension_min, s.tension_max = self.hold(lower), self.hold(upper)
        s.gravity = robot.gravity
        s.method = c_method(robot.tension_method, n)
        s.bound_tol = bound_tolerance(lower, upper) if bound_tol is None else bound_tol
        self.n_cables = n


def c_method(method: str, n: int) -> int:
    """The C loop's code for a distribution method over n cables; the barycentre of more
    than BARYCENTRE_MAX_CABLES cables is refused by name."""
    if method not in structs.METHODS:
        raise ValueError(f"the C loop cannot distribute tensions by method {checks.short(method)}; it runs "
                         f"{', '.join(structs.METHODS)}")
    if method == "barycentre" and n > structs.BARYCENTRE_MAX_CABLES:
        raise ValueError(f"the C loop distributes tensions by method 'barycentre' for up to "
                         f"{structs.BARYCENTRE_MAX_CABLES} cables (a polygon of feasible tensions at most), "
                         f"this robot has {n}: use it in Python (cablesim.distribute_tensions), or in the "
                         'loop "qp", as continuous and complete, aiming at the middle of the limits')
    return structs.METHODS[method]


def _law_struct(n_params: int, min_mass: float, min_inertia_eigenvalue: float) -> Any:
    if n_params not in (7, 10):
        raise ValueError(f"an estimate has 7 or 10 parameters, got {n_params}")
    law = structs.Law()
    law.n_params = n_params
    law.min_mass, law.min_inertia_eigenvalue = float(min_mass), float(min_inertia_eigenvalue)
    return law


def project(estimate: ArrayLike, min_mass: float, min_inertia_eigenvalue: float) -> np.ndarray:
    """cs_project: the nearest admissible ρ̂ (7 or 10 parameters) of the adaptive laws."""
    projected = np.array(estimate, dtype=float)  # a copy, for C to overwrite
    if projected.ndim != 1:
        raise ValueError(f"estimate must be one vector of 7 or 10 parameters, got shape {projected.shape}")
    lib().cs_project(ctypes.byref(_law_struct(projected.size, min_mass, min_inertia_eigenvalue)),
                     projected.ctypes.data)
    return projected


class Law:
    """cs_law of a control law with its gains, and the controller's robot (cs_robot) it
    runs on: what the law's C calls take.

    Args:
        kind: "inverse-dynamics", "adaptive", "slotine-li", "pid" or "mpc".
        robot: the controller's model of the robot.
        n_params: the size of the estimate, 7 or 10 (the robot's parameter model).
        kp, kd: (6,) v = q̈_d − K_D q̃̇ − K_P q̃.
        bt_p: (6, 12) Bᵀ P_L of the paper's law, None for the others.
        gamma_inv: the adaptation rates, one per parameter for an adaptive law.
        slotine_lambda, slotine_kd: (6,) Slotine-Li's Λ and K_D.
        min_mass, min_inertia_eigenvalue: the projection's admissible set.
        modification, leakage, dead_zone, saturation: the robust modifications of the
            adaptive laws (cablesim_loop.h, docs/model.md): "none", "sigma" or "e" with its
            σ or ν, the dead zone on |ε| (0: none), "freeze" or "deficit"; ρ₀ is set by
            :meth:`set_reference`.
        filter_bandwidth, prediction_gain: composite adaptation of Slotine-Li (cs_filter):
            λ_f (rad/s) and the weight r of R = r K_D⁻¹; None: off. The law then holds its
            filters (:attr:`filter`, from zero), advanced by :meth:`sample_filter`, which
            every rate and update reads.
        observer_bandwidth: λ_O (rad/s) of the disturbance observer (cs_disturbance_sample),
            0: none. Its filters (:attr:`observed`, from zero) are advanced by
            :meth:`sample_disturbance` and :meth:`hold_disturbance`.
        pid: the cable-space PID's (k_P, k_I, k_D, I_max), each (n,): dimensionless, 1/s,
            s and m·s (cs_law's pid_*); for kind "pid" only.
        mpc: model predictive control's (horizon N, weights W (6,), null-space weight ν)
            (cs_law's mpc_*); for kind "mpc" only. The law then holds its plan
            (:attr:`mpc`, cs_mpc), the warm start of :meth:`mpc_command`'s next QP.
    """

    def __init__(self, kind: str, robot: RobotFields, *, n_params: int, kp: ArrayLike, kd: ArrayLike,
                 bt_p: ArrayLike | None, gamma_inv: ArrayLike, slotine_lambda: ArrayLike,
                 slotine_kd: ArrayLike, min_mass: float, min_inertia_eigenvalue: float,
                 modification: str = "none", leakage: float = 0.0, dead_zone: float = 0.0,
                 saturation: str = "freeze", filter_bandwidth: float | None = None,
                 prediction_gain: float | None = None, observer_bandwidth: float = 0.0,
                 pid: tuple[ArrayLike, ArrayLike, ArrayLike, ArrayLike] | None = None,
                 mpc: tuple[int, ArrayLike, float] | None = None) -> None:
        s = _law_struct(n_params, min_mass, min_inertia_eigenvalue)
        s.observer_bandwidth = float(observer_bandwidth)
        if (filter_bandwidth is None) != (prediction_gain is None):
            raise ValueError("composite adaptation needs both filter_bandwidth and prediction_gain, got "
                             f"{filter_bandwidth!r} and {prediction_gain!r}")
        if filter_bandwidth is not None and prediction_gain is not None:
            s.composite = 1
            s.filter_bandwidth, s.prediction_gain = float(filter_bandwidth), float(prediction_gain)
        s.modification, s.saturation = structs.MODIFICATIONS[modification], structs.SATURATIONS[saturation]
        s.leakage, s.dead_zone = float(leakage), float(dead_zone)
        s.kind = structs.LAWS[kind]
        s.kp[:], s.kd[:] = _array("kp", kp, (6,)), _array("kd", kd, (6,))
        s.bt_p[:] = np.zeros(72) if bt_p is None else _array("bt_p", bt_p, (6, 12)).ravel()
        rates = np.ascontiguousarray(gamma_inv, dtype=float)
        if rates.ndim != 1 or rates.size > structs.MAX_PARAMS:
            raise ValueError(f"gamma_inv must be a vector of at most {structs.MAX_PARAMS} rates, got shape "
                             f"{rates.shape}")
        s.gamma_inv[:rates.size] = rates
        s.lambda_[:] = _array("slotine_lambda", slotine_lambda, (6,))
        s.slotine_kd[:] = _array("slotine_kd", slotine_kd, (6,))
        n = robot.n_cables
        if (kind == "pid") != (pid is not None):
            raise ValueError(f"the pid gains belong to kind 'pid', got kind {kind!r} with pid = {pid!r}")
        if pid is not None:
            for field, value in zip(("pid_kp", "pid_ki", "pid_kd", "pid_integral_limit"), pid, strict=True):
                getattr(s, field)[:n] = _array(field, value, (n,))
        if (kind == "mpc") != (mpc is not None):
            raise ValueError(f"the mpc settings belong to kind 'mpc', got kind {kind!r} with mpc = {mpc!r}")
        self.mpc = None
        if mpc is not None:
            s.mpc_horizon, s.mpc_null_space_weight = int(mpc[0]), float(mpc[2])
            s.mpc_weights[:] = _array("mpc_weights", mpc[1], (6,))
            self.mpc = structs.Mpc()
        self.struct = s
        self.filter = structs.Filter()
        self.observed = structs.Filter()
        self.robot = RobotStruct(robot)
        self.n_params, self.n_cables = n_params, robot.n_cables

    def set_reference(self, estimate: ArrayLike) -> None:
        """ρ₀, where a leakage pulls ρ̂ (n_params,)."""
        self.struct.reference[:self.n_params] = _array("reference", estimate, (self.n_params,))

    def _state(self, q: ArrayLike, qd: ArrayLike, desired: ArrayLike, estimate: ArrayLike
               ) -> tuple[Any, Any, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        return (ctypes.byref(self.struct), ctypes.byref(self.robot.struct), _array("q", q, (6,)),
                _array("qd", qd, (6,)), _array("desired", desired, (18,)),
                _array("estimate", estimate, (self.n_params,)))

    def wrench(self, q: ArrayLike, qd: ArrayLike, desired: ArrayLike, estimate: ArrayLike
               ) -> tuple[int, np.ndarray]:
        """cs_wrench: (status, the generalised wrench K u (6,) the law asks for) at the
        measured state, for the desired motion [q_d, q̇_d, q̈_d] (18,) and ρ̂ = estimate."""
        law, robot, q, qd, desired, estimate = self._state(q, qd, desired, estimate)
        wrench = np.zeros(6)
        status = lib().cs_wrench(law, robot, q.ctypes.data, qd.ctypes.data, desired.ctypes.data,
                                 estimate.ctypes.data, wrench.ctypes.data)
        return status, wrench

    def command(self, q: ArrayLike, qd: ArrayLike, desired: ArrayLike, estimate: ArrayLike,
                disturbance: ArrayLike | None = None) -> tuple[int, np.ndarray, np.ndarray, bool]:
        """cs_command: (status, tensions (n,), wrench (6,), feasible) as :meth:`wrench`
        takes them, the tensions distributed by the robot's method over every cable; with a
        ``disturbance`` d̂ (6,), cs_command_compensated: for the law's wrench less d̂."""
        law, robot, q, qd, desired, estimate = self._state(q, qd, desired, estimate)
        tensions, wrench, feasible = np.zeros(self.n_cables), np.zeros(6), ctypes.c_int64()
        d = None if disturbance is None else _array("disturbance", disturbance, (6,))
        status = lib().cs_command_compensated(law, robot, q.ctypes.data, qd.ctypes.data, desired.ctypes.data,
                                              estimate.ctypes.data, _pointer(d), None, tensions.ctypes.data,
                                              wrench.ctypes.data, ctypes.addressof(feasible))
        return status, tensions, wrench, bool(feasible.value)

    def sample_disturbance(self, q: ArrayLike, qd: ArrayLike, estimate: ArrayLike, period: float
                           ) -> tuple[int, np.ndarray]:
        """cs_disturbance_sample: the observer's filters advanced to the sample (q, q̇) over
        ``period`` s; (status, d̂ (6,) for the model ρ̂ = estimate)."""
        q, qd = _array("q", q, (6,)), _array("qd", qd, (6,))
        rho, disturbance = _array("estimate", estimate, (self.n_params,)), np.zeros(6)
        status = lib().cs_disturbance_sample(ctypes.byref(self.struct), ctypes.byref(self.robot.struct),
                                             ctypes.byref(self.observed), q.ctypes.data, qd.ctypes.data,
                                             rho.ctypes.data, float(period), disturbance.ctypes.data)
        return status, disturbance

    def hold_disturbance(self, q: ArrayLike, tensions: ArrayLike) -> int:
        """cs_disturbance_hold: the command ``tensions`` (n,) held from the last sample (q)."""
        q, u = _array("q", q, (6,)), _array("tensions", tensions, (self.n_cables,))
        return lib().cs_disturbance_hold(ctypes.byref(self.struct), ctypes.byref(self.robot.struct),
                                         ctypes.byref(self.observed), q.ctypes.data, u.ctypes.data)

    def estimate_rate(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, desired: ArrayLike,
                      estimate: ArrayLike) -> tuple[int, np.ndarray]:
        """cs_estimate_rate: (status, ρ̂̇) at the measured state and acceleration qdd (6,)."""
        law, robot, q, qd, desired, estimate = self._state(q, qd, desired, estimate)
        qdd, rate = _array("qdd", qdd, (6,)), np.zeros(self.n_params)
        status = lib().cs_estimate_rate(law, robot, q.ctypes.data, qd.ctypes.data, qdd.ctypes.data,
                                        desired.ctypes.data, estimate.ctypes.data, ctypes.byref(self.filter),
                                        rate.ctypes.data)
        return status, rate

    def estimate_rate_unrealised(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, desired: ArrayLike,
                                 estimate: ArrayLike, tensions: ArrayLike) -> tuple[int, np.ndarray]:
        """cs_estimate_rate_unrealised: (status, ρ̂̇) after a command ``tensions`` (n,) the
        cables did not realise."""
        law, robot, q, qd, desired, estimate = self._state(q, qd, desired, estimate)
        qdd, rate = _array("qdd", qdd, (6,)), np.zeros(self.n_params)
        u = _array("tensions", tensions, (self.n_cables,))
        status = lib().cs_estimate_rate_unrealised(law, robot, q.ctypes.data, qd.ctypes.data, qdd.ctypes.data,
                                                   desired.ctypes.data, estimate.ctypes.data, u.ctypes.data,
                                                   ctypes.byref(self.filter), rate.ctypes.data)
        return status, rate

    def update(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, desired: ArrayLike, estimate: ArrayLike,
               dt: float, unrealised: ArrayLike | None = None) -> tuple[int, np.ndarray]:
        """cs_update: (status, Π(ρ̂ + dt ρ̂̇)), the sampled law over one period dt (s); with
        ``unrealised``, the tensions (n,) of a command the cables did not realise,
        cs_update_unrealised."""
        law, robot, q, qd, desired, estimate = self._state(q, qd, desired, estimate)
        qdd, updated = _array("qdd", qdd, (6,)), estimate.copy()  # for C to overwrite
        if unrealised is None:
            status = lib().cs_update(law, robot, q.ctypes.data, qd.ctypes.data, qdd.ctypes.data,
                                     desired.ctypes.data, ctypes.byref(self.filter), updated.ctypes.data,
                                     float(dt))
        else:
            u = _array("tensions", unrealised, (self.n_cables,))
            status = lib().cs_update_unrealised(law, robot, q.ctypes.data, qd.ctypes.data, qdd.ctypes.data,
                                                desired.ctypes.data, u.ctypes.data, ctypes.byref(self.filter),
                                                updated.ctypes.data, float(dt))
        return status, updated

    def sample_filter(self, q: ArrayLike, qd: ArrayLike, tensions: ArrayLike, period: float) -> int:
        """cs_filter_sample: advance a composite law's filters to the sample (q, q̇), the
        command ``tensions`` (n,) held from it, ``period`` (s) the sample period; status."""
        q, qd = _array("q", q, (6,)), _array("qd", qd, (6,))
        u = _array("tensions", tensions, (self.n_cables,))
        return lib().cs_filter_sample(ctypes.byref(self.struct), ctypes.byref(self.robot.struct),
                                      ctypes.byref(self.filter), q.ctypes.data, qd.ctypes.data, u.ctypes.data,
                                      float(period))

    def filtered(self) -> tuple[np.ndarray, np.ndarray, int]:
        """A composite law's filters now: (W (6, n_params), τ_f (6,), samples taken)."""
        f = self.filter
        return (np.array(f.regressor)[:6 * self.n_params].reshape(6, self.n_params), np.array(f.wrench),
                int(f.samples))

    def pid_lengths(self, q: ArrayLike, qd: ArrayLike, desired: ArrayLike, integral: ArrayLike,
                    compensation: ArrayLike | None, tensions: ArrayLike
                    ) -> tuple[int, np.ndarray, np.ndarray, np.ndarray]:
        """cs_pid_lengths: (status, L0_c, L̇0_c, d/dt ∫e), each (n,), of the PID law at the
        measured state for the desired motion (18,), its integrals ∫e (n,), the controller's
        EA_c (n,) or None (no compensation) and the saturated feed-forward tensions (n,)."""
        q, qd = _array("q", q, (6,)), _array("qd", qd, (6,))
        desired = _array("desired", desired, (18,))
        n = self.n_cables
        held, u = _array("integral", integral, (n,)), _array("tensions", tensions, (n,))
        ea = None if compensation is None else _array("compensation", compensation, (n,))
        target, rate, integral_rate = np.zeros(n), np.zeros(n), np.zeros(n)
        status = lib().cs_pid_lengths(ctypes.byref(self.struct), ctypes.byref(self.robot.struct),
                                      q.ctypes.data, qd.ctypes.data, desired.ctypes.data, held.ctypes.data,
                                      _pointer(ea), u.ctypes.data, target.ctypes.data, rate.ctypes.data,
                                      integral_rate.ctypes.data)
        return status, target, rate, integral_rate

    def mpc_command(self, q: ArrayLike, qd: ArrayLike, desired: ArrayLike, period: float, estimate: ArrayLike,
                    known_broken: ArrayLike | None = None) -> tuple[int, np.ndarray, np.ndarray, bool]:
        """cs_mpc_command: (status, tensions (n,), the inverse-dynamics wrench (6,), feasible)
        of model predictive control at the measured state, ``desired`` (N, 18) the desired
        motion at t + j·period, j = 0..N−1; the law's plan (:attr:`mpc`) warm-starts the
        next call."""
        if self.mpc is None:
            raise ValueError("mpc_command is the mpc law's; this law is not")
        q, qd = _array("q", q, (6,)), _array("qd", qd, (6,))
        rows = _array("desired", desired, (int(self.struct.mpc_horizon), 18))
        rho = _array("estimate", estimate, (self.n_params,))
        broken = (None if known_broken is None
                  else _array("known_broken", known_broken, (self.n_cables,), np.uint8))
        u, wrench, feasible = np.zeros(self.n_cables), np.zeros(6), ctypes.c_int64()
        status = lib().cs_mpc_command(ctypes.byref(self.struct), ctypes.byref(self.robot.struct),
                                      q.ctypes.data, qd.ctypes.data, rows.ctypes.data, 18, float(period),
                                      rho.ctypes.data, _pointer(broken), ctypes.byref(self.mpc),
                                      u.ctypes.data, wrench.ctypes.data, ctypes.addressof(feasible))
        return status, u, wrench, bool(feasible.value)

    def fields(self) -> dict[str, Any]:
        """The numbers C reads of this law and its robot, as C holds them (for a header that
        starts a C program from the same bits): kp, kd (6,), bt_p (6, 12), gamma_inv
        (n_params,), min_mass, min_inertia_eigenvalue, observer_bandwidth (rad/s, 0: none) and
        the robot's bound_tol."""
        s = self.struct
        return {"kp": np.array(s.kp), "kd": np.array(s.kd), "bt_p": np.array(s.bt_p).reshape(6, 12),
                "gamma_inv": np.array(s.gamma_inv)[:self.n_params], "min_mass": s.min_mass,
                "min_inertia_eigenvalue": s.min_inertia_eigenvalue,
                "observer_bandwidth": s.observer_bandwidth, "bound_tol": self.robot.struct.bound_tol}

    def project(self, estimate: ArrayLike) -> np.ndarray:
        """cs_project with this law's admissible set."""
        projected = _array("estimate", estimate, (self.n_params,)).copy()
        lib().cs_project(ctypes.byref(self.struct), projected.ctypes.data)
        return projected


def distribute(method: str, structure: ArrayLike, wrench: ArrayLike, lower: ArrayLike, upper: ArrayLike,
               fixed: ArrayLike | None = None, weights: ArrayLike | None = None
               ) -> tuple[int, np.ndarray, bool, int]:
    """cs_distribute: (status, tensions (n,), feasible, iterations) for K (6, n) and w (6,)
    within [lower, upper] (n,) by ``method``, the cables marked in ``fixed`` (n,) left out;
    ``weights`` (n,) are min-2-norm's (None: all 1); ``iterations`` are the method's solves,
    active-set or simplex steps (the linear programs: their pivots and their second stage's)."""
    K = np.ascontiguousarray(structure, dtype=float)
    if K.ndim != 2 or K.shape[0] != 6:
        raise ValueError(f"structure must have shape (6, n), got shape {K.shape}")
    n = K.shape[1]
    w = _array("wrench", wrench, (6,))
    lo, up = _array("lower", lower, (n,)), _array("upper", upper, (n,))
    mask = None if fixed is None else _array("fixed", fixed, (n,), np.uint8)
    weight = None if weights is None else _array("weights", weights, (n,))
    u, feasible, iterations = np.zeros(n), ctypes.c_int64(), ctypes.c_int64()
    status = lib().cs_distribute(c_method(method, n), n, K.ctypes.data, w.ctypes.data, lo.ctypes.data,
                                 up.ctypes.data, _pointer(weight), bound_tolerance(lo, up), _pointer(mask),
                                 u.ctypes.data, ctypes.addressof(feasible), ctypes.addressof(iterations))
    return status, u, bool(feasible.value), int(iterations.value)


class BoxQpResult(NamedTuple):
    """What cs_boxqp returns: the optimum, its bounds' multipliers μ = H x + g (0 on the free
    variables), the working set (−1 at lo, +1 at hi, 0 free), the working sets solved, and
    whether it solved (False: H_FF not positive definite, or the iteration cap)."""

    x: np.ndarray
    multipliers: np.ndarray
    active: np.ndarray
    iterations: int
    solved: bool


def boxqp(hessian: ArrayLike, gradient: ArrayLike, lower: ArrayLike, upper: ArrayLike,
          active: ArrayLike | None = None, start: ArrayLike | None = None) -> BoxQpResult:
    """cs_boxqp: min ½ xᵀ H x + gᵀ x s.t. lower ≤ x ≤ upper (H (d, d) positive definite,
    d ≤ MPC_MAX_VARIABLES), warm-started from the working set ``active`` (d,) and the point
    ``start`` (d,) (None: all free, from 0 clipped)."""
    H = np.ascontiguousarray(hessian, dtype=float)
    if H.ndim != 2 or H.shape[0] != H.shape[1] or not 1 <= H.shape[0] <= structs.MPC_MAX_VARIABLES:
        raise ValueError(f"hessian must be square of size 1 to {structs.MPC_MAX_VARIABLES}, got shape "
                         f"{H.shape}")
    d = H.shape[0]
    g, lo, hi = (_array(name, value, (d,)) for name, value in (("gradient", gradient), ("lower", lower),
                                                                ("upper", upper)))
    working = np.zeros(d, np.int64) if active is None else _array("active", active, (d,), np.int64).copy()
    x = np.zeros(d) if start is None else _array("start", start, (d,)).copy()
    multipliers, work, iterations = np.zeros(d), np.zeros(d * d + 2 * d), ctypes.c_int64()
    status = lib().cs_boxqp(d, H.ctypes.data, g.ctypes.data, lo.ctypes.data, hi.ctypes.data,
                            working.ctypes.data, x.ctypes.data, multipliers.ctypes.data, work.ctypes.data,
                            ctypes.addressof(iterations))
    return BoxQpResult(x, multipliers, working, int(iterations.value), status == 0)


def forward_kinematics(robot: RobotFields, lengths: ArrayLike, start: ArrayLike) -> tuple[int, np.ndarray]:
    """cs_forward_kinematics: (status, the pose whose cable lengths are nearest to
    ``lengths`` (n,)), by Gauss-Newton from ``start`` (6,), as the encoder sensor finds it."""
    c_robot = RobotStruct(robot)
    measured = _array("lengths", lengths, (c_robot.n_cables,))
    q = _array("start", start, (6,)).copy()  # for C to overwrite
    status = lib().cs_forward_kinematics(ctypes.byref(c_robot.struct), measured.ctypes.data, q.ctypes.data)
    return status, q


def observer_gains(period: float, bandwidth: float) -> np.ndarray:
    """cs_observer_gains: the observer's (g, h, k) for a sample period (s) and bandwidth (Hz)."""
    gains = np.zeros(3)
    lib().cs_observer_gains(float(period), float(bandwidth), gains.ctypes.data)
    return gains


def normal_numbers(seed: int, count: int) -> np.ndarray:
    """cs_normal_numbers: ``count`` standard normals from the generator the runs use."""
    out = np.zeros(count)
    lib().cs_normal_numbers(seed, count, out.ctypes.data)
    return out


# ------------------------------------------------------------------------ a whole run
class LengthWinches(NamedTuple):
    """cs_winches of winches that wind length on elastic or catenary cables (cablesim_loop.h
    gives the law): the plant's EA (n,) N and damping (n,) N·s, the controller's EA_c (n,) N
    of the elastic compensation (None: the rigid length), and the drums' radius (m), inertia
    (kg·m²), viscous friction (N·m·s/rad), position-loop bandwidth (Hz) and torque limit
    (N·m), each one number for every drum or one per cable (n,); the plant's cables' weight w
    (n,) N/m (None: all elastic) and the controller's w_c (n,) N/m of sag compensation (None:
    none)."""

    axial_stiffness: ArrayLike
    damping: ArrayLike
    compensation: ArrayLike | None
    radius: ArrayLike
    inertia: ArrayLike
    friction: ArrayLike
    bandwidth: ArrayLike
    torque_max: ArrayLike
    weight_per_metre: ArrayLike | None = None
    compensation_weight: ArrayLike | None = None


class PlantStruct(_Held):
    """cs_plant: the true robot with its platform at t = 0 (``params``, 7 or 10) and its
    winches (tension range, first-order lag in s, rate limit in N/s; ``winches``: drums that
    wind length, None: tension sources)."""

    def __init__(self, robot: RobotFields, params: ArrayLike, saturation_min: ArrayLike,
                 saturation_max: ArrayLike, time_constant: float, rate_limit: float,
                 winches: LengthWinches | None = None) -> None:
        super().__init__(structs.Plant())
        n = robot.n_cables
        lower = _array("saturation_min", saturation_min, (n,))
        upper = _array("saturation_max", saturation_max, (n,))
        # "at a winch's limit" within the tolerance of the winches' range
        self.robot = RobotStruct(robot, bound_tol=bound_tolerance(lower, upper))
        rho = np.ascontiguousarray(params, dtype=float)
        if rho.shape not in ((7,), (10,)):
            raise ValueError(f"params must have shape (7,) or (10,), got shape {rho.shape}")
        s = self.struct
        s.robot, s.n_params, s.params = self.robot.struct, rho.size, self.hold(rho)
        s.saturation_min, s.saturation_max = self.hold(lower), self.hold(upper)
        s.time_constant, s.rate_limit = float(time_constant), float(rate_limit)
        if winches is not None:
            w = s.winches
            w.control = structs.CONTROLS["length"]
            w.axial_stiffness = self.hold(_array("axial_stiffness", winches.axial_stiffness, (n,)))
            w.damping = self.hold(_array("damping", winches.damping, (n,)))
            w.compensation = (None if winches.compensation is None
                              else self.hold(_array("compensation", winches.compensation, (n,))))
            for field in ("radius", "inertia", "friction", "bandwidth", "torque_max"):  # one or one per cable
                value = np.asarray(getattr(winches, field), dtype=float)
                value = np.full(n, value) if value.ndim == 0 else value
                setattr(w, field, self.hold(_array(field, value, (n,))))
            for field in ("weight_per_metre", "compensation_weight"):
                value = getattr(winches, field)
                setattr(w, field, None if value is None else self.hold(_array(field, value, (n,))))
        self.n_cables, self.n_params = n, rho.size

    def elastic_tensions(self, q: ArrayLike, qd: ArrayLike, wound: ArrayLike, wound_rate: ArrayLike
                         ) -> tuple[int, np.ndarray]:
        """cs_elastic_tensions: (status, the elastic cables' tensions (n,)) at q, q̇ (6,)
        with wound lengths L0 and rates L̇0 (n,)."""
        n = self.n_cables
        arrays = [_array("q", q, (6,)), _array("qd", qd, (6,)), _array("wound", wound, (n,)),
                  _array("wound_rate", wound_rate, (n,))]
        tensions = np.zeros(n)
        status = lib().cs_elastic_tensions(ctypes.byref(self.struct), *(a.ctypes.data for a in arrays), None,
                                           tensions.ctypes.data)
        return status, tensions


class SensorsStruct(_Held):
    """cs_sensors: what the controller measures, a sample every ``period_steps`` arriving
    ``latency_steps`` later (see cablesim_loop.h for each field)."""

    def __init__(self, kind: str, *, n_cables: int, period_steps: int = 0, latency_steps: int = 0,
                 estimator: str, pose_noise_std: ArrayLike, resolution: float, length_noise_std: float,
                 length_offsets: ArrayLike, bandwidth: float) -> None:
        super().__init__(structs.Sensors())
        s = self.struct
        s.kind, s.estimator = structs.SENSORS[kind], structs.ESTIMATORS[estimator]
        s.period_steps, s.latency_steps = period_steps, latency_steps
        s.pose_noise_std[:] = _array("pose_noise_std", pose_noise_std, (6,))
        s.resolution, s.length_noise_std, s.bandwidth = resolution, length_noise_std, bandwidth
        s.length_offsets = self.hold(_array("length_offsets", length_offsets, (n_cables,)))


def payload(step: int, time: float, delta: ArrayLike) -> Any:
    """cs_event: Δρ (the plant's model) added to the platform at the start of ``step``."""
    added = np.asarray(delta, dtype=float)
    if added.shape not in ((7,), (10,)):
        raise ValueError(f"a payload's Δρ must have shape (7,) or (10,), got shape {added.shape}")
    event = _event("payload", step, time)
    event.params[:added.size] = added
    return event


def external_wrench(step: int, time: float, wrench: ArrayLike, end_step: int | None, frequency: float,
                    phase: float) -> Any:
    """cs_event: a world-frame wrench at C from ``step`` until ``end_step`` (None: the run's
    end), wrench · sin(frequency (t − time) + phase) for a frequency (rad/s), else a step."""
    event = _event("wrench", step, time)
    event.wrench[:] = _array("wrench", wrench, (6,))
    event.end_step = structs.NEVER if end_step is None else end_step
    event.frequency, event.phase = frequency, phase
    return event


def cable_break(step: int, time: float, cable: int, detected_step: int | None) -> Any:
    """cs_event: ``cable`` breaks at ``step``; the controller knows from ``detected_step``
    on (None: never)."""
    event = _event("cable-break", step, time)
    event.cable = cable
    event.detected_step = structs.NEVER if detected_step is None else detected_step
    return event


def _event(kind: str, step: int, time: float) -> Any:
    event = structs.Event()
    event.kind, event.step, event.time = structs.EVENTS[kind], step, time
    event.end_step = event.detected_step = structs.NEVER
    return event


class LimitsStruct(_Held):
    """cs_limits: the box [x0, y0, z0, x1, y1, z1] the platform's reference point stays in
    (None: not checked), each cable's length range (None: not checked), the largest
    orientation error (rad), and whether a run goes on past the first violation."""

    def __init__(self, n_cables: int, frame: ArrayLike | None, lengths: tuple[ArrayLike, ArrayLike] | None,
                 max_orientation_error: float, keep_going: bool) -> None:
        super().__init__(structs.Limits())
        s = self.struct
        if frame is not None:
            s.frame = self.hold(_array("frame", frame, (6,)))
        if lengths is not None:
            s.length_min = self.hold(_array("length_min", lengths[0], (n_cables,)))
            s.length_max = self.hold(_array("length_max", lengths[1], (n_cables,)))
        s.max_orientation_error, s.keep_going = max_orientation_error, int(keep_going)


class Run:
    """A run of the closed loop in C (cs_run_new, cs_run_steps, cs_run_free): the plant,
    the controller's law, its sensors, the events (sorted by step) and the limits, from
    (q0, qd0) with ρ̂ = estimate0, ``steps`` RK4 steps of ``dt`` s, the controller sampled
    every ``control_period_steps`` (0: at every RK stage). ``record`` maps some of
    :data:`cablesim.native.structs.RECORDED` to the arrays each sample is written into
    ((steps + 1, 6) for q, qd, q_measured; (steps + 1, n) for tensions and applied;
    (steps + 1, n_params) for estimate; (steps + 1,) uint8 for clamped and feasible;
    (steps + 1, 6) for disturbance, the observer's d̂; (steps + 1, n) for wound and
    wound_rate, the drums' L0 and L̇0 of winches that wind length).
    Use it in a ``with`` block: the C state is freed on leaving it."""

    def __init__(self, plant: PlantStruct, law: Law, sensors: SensorsStruct, events: Sequence[Any],
                 limits: LimitsStruct, *, control_period_steps: int, steps: int, dt: float, seed: int,
                 q0: ArrayLike, qd0: ArrayLike, estimate0: ArrayLike,
                 record: Mapping[str, np.ndarray]) -> None:
        if law.n_cables != plant.n_cables:
            raise ValueError(f"the controller's robot has {law.n_cables} cables, the plant {plant.n_cables}")
        n, samples = plant.n_cables, steps + 1
        shapes = {"q": (samples, 6), "qd": (samples, 6), "q_measured": (samples, 6), "tensions": (samples, n),
                  "applied": (samples, n), "estimate": (samples, law.n_params), "clamped": (samples,),
                  "feasible": (samples,), "disturbance": (samples, 6), "wound": (samples, n),
                  "wound_rate": (samples, n)}
        for name, array in record.items():
            dtype = np.uint8 if name in ("clamped", "feasible") else np.float64
            if (name not in shapes or array.shape != shapes[name] or array.dtype != dtype
                    or not array.flags.c_contiguous):
                raise ValueError(f"record[{name!r}] must be a C-contiguous {np.dtype(dtype).name} array of "
                                 f"shape {shapes.get(name)}, got {array.dtype} {array.shape}")
        s = structs.Setup()
        s.plant, s.model, s.law = plant.struct, law.robot.struct, law.struct
        s.sensors, s.limits = sensors.struct, limits.struct
        table = (structs.Event * max(1, len(events)))(*events)
        s.events, s.n_events = ctypes.addressof(table), len(events)
        s.control_period_steps, s.steps, s.dt, s.seed = control_period_steps, steps, dt, seed
        initial = [_array("q0", q0, (6,)), _array("qd0", qd0, (6,)),
                   _array("estimate0", estimate0, (law.n_params,))]
        s.q0, s.qd0, s.estimate0 = (array.ctypes.data for array in initial)
        self._keep = (plant, law, sensors, limits, table, initial, record)  # what the pointers refer to
        self._record = structs.Record(**{name: _pointer(record.get(name)) for name in structs.RECORDED})
        self._summary = structs.Summary()
        self._k, self._steps = 0, steps
        # the steps beyond each chunk whose desired motion model predictive control's horizon reads
        self.lookahead = ((int(law.struct.mpc_horizon) - 1) * control_period_steps
                          if law.struct.kind == structs.LAWS["mpc"] else 0)
        self._run = lib().cs_run_new(ctypes.byref(s))
        if not self._run:
            raise MemoryError("the C loop could not allocate its state")

    def __enter__(self) -> Run:
        return self

    def __exit__(self, *exception: object) -> None:
        self.close()

    def close(self) -> None:
        if self._run:
            lib().cs_run_free(self._run)
            self._run = None

    def advance(self, k_stop: int, desired: ArrayLike) -> tuple[int, int]:
        """Steps from the current step to ``k_stop`` − 1 (each start sample recorded; k =
        steps is the last sample, with no step after it), given [q_d, q̇_d, q̈_d] at the
        stage times t_k, t_k + dt/2, t_{k+1}, …: (2 (k_stop − k + lookahead) + 1, 18), the
        :attr:`lookahead` steps beyond for model predictive control's horizon. Returns
        (status, the step whose start time a failure or a limit is reported at)."""
        if not self._run:
            raise RuntimeError("the run is closed")
        if not self._k < k_stop <= self._steps + 1:
            raise ValueError(f"k_stop must be in ({self._k}, {self._steps + 1}], got {k_stop}")
        rows = _array("desired", desired, (2 * (k_stop - self._k + self.lookahead) + 1, 18))
        failed = ctypes.c_int64()
        status = lib().cs_run_steps(self._run, k_stop, rows.ctypes.data, ctypes.byref(self._record),
                                    ctypes.byref(self._summary), ctypes.addressof(failed))
        self._k = k_stop
        return status, int(failed.value)

    def summary(self) -> dict[str, Any]:
        """cs_summary so far: every field by its name, numbers and (final_estimate) a list."""
        values = {name: getattr(self._summary, name) for name, *_ in structs.Summary._fields_}
        return {name: list(value) if isinstance(value, ctypes.Array) else value
                for name, value in values.items()}


# ------------------------------------------------------------ cables as they are: statics
def catenary_span(H: float, V: float, L0: float, ea: float, w: float) -> tuple[float, float]:
    """cs_catenary_span: Irvine's span (h, v) (m) of a cable whose far end's support pulls
    it with (H, V) (N)."""
    span = (ctypes.c_double * 2)()
    lib().cs_catenary_span(H, V, L0, ea, w, ctypes.addressof(span))
    return span[0], span[1]


def catenary_flexibility(H: float, V: float, L0: float, ea: float, w: float) -> tuple[int, np.ndarray]:
    """cs_catenary_flexibility: (status, ∂(h, v)/∂(H, V) (2, 2))."""
    flexibility = np.zeros((2, 2))
    status = lib().cs_catenary_flexibility(H, V, L0, ea, w, flexibility.ctypes.data)
    return status, flexibility


def catenary_solve(h: float, v: float, L0: float, ea: float, w: float,
                   start: tuple[float, float] | None = None) -> tuple[int, float, float, int]:
    """cs_catenary_solve: (status, H, V, Newton steps) of a catenary spanning (h, v) (m),
    from ``start`` (H, V) if given."""
    force = (ctypes.c_double * 2)()
    first = None if start is None else ctypes.addressof((ctypes.c_double * 2)(*start))
    iterations = ctypes.c_int64()
    status = lib().cs_catenary_solve(h, v, L0, ea, w, first, ctypes.addressof(force),
                                     ctypes.byref(iterations))
    return status, force[0], force[1], int(iterations.value)


def cable_end(ea: float, w: float, a: ArrayLike, b: ArrayLike, L0: float,
              start: tuple[float, float] | None = None) -> tuple[int, structs.CableEnd]:
    """cs_solve_cable_end: (status, the cs_cable_end) of a cable of EA (N) and weight w (N/m,
    0: the elastic line) and unstretched length L0 (m) from a to b (3,) (world, m)."""
    A, B = _array("a", a, (3,)), _array("b", b, (3,))
    first = None if start is None else ctypes.addressof((ctypes.c_double * 2)(*start))
    end = structs.CableEnd()
    status = lib().cs_solve_cable_end(ea, w, A.ctypes.data, B.ctypes.data, L0, first, ctypes.byref(end))
    return status, end


def wound_length(ea: float, w: float, a: ArrayLike, b: ArrayLike, tension: float,
                 a_rate: ArrayLike | None = None) -> tuple[int, float, float, float]:
    """cs_wound_length: (status, the unstretched length L0 (m) that gives the cable of EA (N)
    and weight w (N/m, 0: the elastic line) from a to b (3,) the tension (N) at a, its rate
    (m/s) as a moves at ``a_rate`` (3,) (NaN without), the tension at b (N))."""
    A, B = _array("a", a, (3,)), _array("b", b, (3,))
    rate = None if a_rate is None else _array("a_rate", a_rate, (3,))
    length, length_rate, base = ctypes.c_double(), ctypes.c_double(math.nan), ctypes.c_double()
    status = lib().cs_wound_length(ea, w, A.ctypes.data, _pointer(rate), B.ctypes.data, tension,
                                   ctypes.byref(length), None if rate is None else ctypes.byref(length_rate),
                                   ctypes.byref(base))
    return status, float(length.value), float(length_rate.value), float(base.value)


class StaticsStruct(_Held):
    """cs_statics: a robot's platform of ``mass`` (kg) with its centre of mass ``centre``
    (3,) (body frame, m) hanging on cables of EA ``axial_stiffness`` (n,) (N) and weight
    ``weight_per_metre`` (n,) (N/m, 0 for an elastic line)."""

    def __init__(self, robot: RobotFields, axial_stiffness: ArrayLike, weight_per_metre: ArrayLike,
                 mass: float, centre: ArrayLike) -> None:
        super().__init__(structs.Statics())
        self.robot = RobotStruct(robot)
        n = self.n_cables = self.robot.n_cables
        s = self.struct
        s.robot = self.robot.struct
        s.axial_stiffness = self.hold(_array("axial_stiffness", axial_stiffness, (n,)))
        s.weight_per_metre = self.hold(_array("weight_per_metre", weight_per_metre, (n,)))
        s.mass = float(mass)
        s.centre[:] = _array("centre", centre, (3,))

    def _starts(self, starts: ArrayLike | None) -> np.ndarray | None:
        return None if starts is None else _array("starts", starts, (self.n_cables, 2))

    def platform(self, q: ArrayLike, lengths: ArrayLike, starts: ArrayLike | None = None
                 ) -> tuple[int, int, Any, np.ndarray, np.ndarray, np.ndarray]:
        """cs_platform_statics: (status, the failing cable or −1, the n cs_cable_end, the net
        generalised force (6,), the stiffness K_s (6, 6) and its elastic part (6, 6)) at pose q
        (6,) on unstretched ``lengths`` (n,), catenaries started from ``starts`` (n, 2) (H, V)."""
        n = self.n_cables
        pose, L0, first = _array("q", q, (6,)), _array("lengths", lengths, (n,)), self._starts(starts)
        ends = (structs.CableEnd * n)()
        wrench, total, elastic = np.zeros(6), np.zeros((6, 6)), np.zeros((6, 6))
        cable = ctypes.c_int64()
        status = lib().cs_platform_statics(ctypes.byref(self.struct), pose.ctypes.data, L0.ctypes.data,
                                           _pointer(first), ctypes.addressof(ends), wrench.ctypes.data,
                                           total.ctypes.data, elastic.ctypes.data, ctypes.byref(cable))
        return status, int(cable.value), ends, wrench, total, elastic

    def equilibrium(self, lengths: ArrayLike, start: ArrayLike, starts: ArrayLike | None = None
                    ) -> tuple[int, np.ndarray, Any, int, float, int]:
        """cs_equilibrium: (status, the pose reached (6,), its n cs_cable_end, Newton steps,
        the net force left, the failing cable or −1) for unstretched ``lengths`` (n,) from the
        pose ``start`` (6,), catenaries first started from ``starts`` (n, 2) (H, V)."""
        n = self.n_cables
        L0, first = _array("lengths", lengths, (n,)), self._starts(starts)
        q = _array("start", start, (6,)).copy()  # for C to overwrite
        ends = (structs.CableEnd * n)()
        iterations, residual, cable = ctypes.c_int64(), ctypes.c_double(), ctypes.c_int64()
        status = lib().cs_equilibrium(ctypes.byref(self.struct), L0.ctypes.data, _pointer(first),
                                      q.ctypes.data, ctypes.addressof(ends), ctypes.byref(iterations),
                                      ctypes.byref(residual), ctypes.byref(cable))
        return status, q, ends, int(iterations.value), float(residual.value), int(cable.value)
