"""An independent NumPy closed loop, the oracle the C loop is held to.

Written from docs/model.md with the validated CableRobot methods (the generated NumPy
kernels) and cablesim.tensions.distribute (NumPy, numba for "exact", DAQP for "qp"), sharing no code with
cablesim/native/csrc: the three laws, the projection, and RK4 at every stage (the paper's loop)
or a controller sampled every ``control_period`` steps with its command held and ρ̂
advanced by ρ̂ ← Π(ρ̂ + T ρ̂̇); ρ̂ is not adapted from a command that missed its wrench or
was clipped (or, with gains.adaptation.saturation = "deficit", adapted with the error of the
wrench deficit removed), the robust modifications of gains.adaptation (leakage towards ρ₀,
the dead zone), composite adaptation of Slotine-Li (its filters built from M, C and g at unit
parameters, not from the momentum kernels), the disturbance observer (d̂ = W ρ̂ − τ_f of the
same filters at its bandwidth, subtracted from the law's wrench at each control sample), model
predictive control (its QP assembled by propagating the predicted error step by step as affine
maps of the tensions, the null-space projector from NumPy's pseudo-inverse, solved by DAQP),
and a step counts as clamped when a command is at or beyond a limit. Ideal
sensors and winches, no events. Slow (a Python call
per stage): runs of a fraction of a second.
"""

from __future__ import annotations

import math

import daqp
import numpy as np
import scipy.linalg

from cablesim.checks import DIVERGED_POSITION_ERROR_M, WRENCH_RTOL, bound_tolerance
from cablesim.failures import (
    ESTIMATE_SINGULAR,
    GIMBAL_LOCK,
    NOT_FINITE,
    STRUCTURE_SINGULAR,
    TOO_FAR,
)
from cablesim.model.cables import CableModel
from cablesim.model.parameters import RHO10, inertia_matrix
from cablesim.model.robot import CableRobot
from cablesim.tensions.distribute import distribute_tensions
from tests import catenary_reference


class Stop(Exception):
    def __init__(self, cause: int) -> None:
        self.cause = cause


class CompositeFilter:
    """Composite adaptation's filters (docs/model.md): τ_f = F[K clip(u)] and
    W = F[d/dt Y_p] + F[Y_r], F = λ_f/(s + λ_f) advanced over each period for its input's
    mean there (the momentum's difference quotient, the trapezoid of Y_r and of K clip(u)),
    Y_p ρ = M q̇ and Y_r ρ = g − Cᵀ q̇ assembled column by column from M, C, g at the unit
    parameter vectors."""

    def __init__(self, robot: CableRobot, bandwidth: float) -> None:
        self.robot, self.bandwidth = robot, bandwidth
        size = robot.model.size
        self.regressor, self.wrench = np.zeros((6, size)), np.zeros(6)
        self.last: tuple | None = None  # (Y_p, Y_r, clip(u), K clip(u)) at the last sample

    def columns(self, q, qd):
        robot, units = self.robot, np.eye(self.robot.model.size)
        momentum = np.column_stack([robot.mass_matrix(q, e) @ qd for e in units])
        remainder = np.column_stack([robot.gravity_vector(q, e) - robot.coriolis_matrix(q, qd, e).T @ qd
                                     for e in units])
        return momentum, remainder

    def sample(self, q, qd, tensions, period):
        self.advance(q, qd, period)
        self.hold(q, tensions)

    def advance(self, q, qd, period):
        """To the sample (q, q̇), for the command held since the last."""
        momentum, remainder = self.columns(q, qd)
        if self.last is not None:
            last_momentum, last_remainder, last_given, last_applied = self.last
            gain = -math.expm1(-self.bandwidth * period)
            self.regressor = (1 - gain) * self.regressor + gain * (
                (momentum - last_momentum) / period + 0.5 * (remainder + last_remainder))
            arrived = self.robot.structure_matrix(q) @ last_given
            self.wrench = (1 - gain) * self.wrench + gain * 0.5 * (last_applied + arrived)
        self.pending = momentum, remainder

    def hold(self, q, tensions):
        """The command held from the sample just advanced to."""
        robot = self.robot
        given = np.clip(tensions, robot.tension_min, robot.tension_max)
        self.last = *self.pending, given, robot.structure_matrix(q) @ given


class NumpyLaw:
    """inverse-dynamics, adaptive, slotine-li or pid (its tensions, the desired motion's
    feed-forward; its lengths are Winches.pid_targets), from the gains (docs/model.md)."""

    def __init__(self, name: str, robot: CableRobot, gains, reference=None) -> None:
        self.name, self.robot, self.gains = name, robot, gains  # "pid": the gains' pid, on length winches
        a = gains.adaptation
        self.composite = a.composite and name == "slotine-li"
        self.filter = CompositeFilter(robot, a.filter_bandwidth) if self.composite else None
        self.observer = CompositeFilter(robot, gains.observer.bandwidth) if gains.observer.on else None
        self.reference = reference  # ρ₀ of a leakage; run() sets the initial estimate if None
        self.adapts_unrealised = gains.adaptation.saturation == "deficit"
        if name == "adaptive":
            n = 6
            a = np.block([[np.zeros((n, n)), np.eye(n)], [-np.diag(gains.kp), -np.diag(gains.kd)]])
            p = scipy.linalg.solve_continuous_lyapunov(a.T, -np.diag(gains.lyapunov_q))
            self.bt_p = 0.5 * (p + p.T)[6:, :]

    def wrench(self, q, qd, desired, estimate):
        g, robot = self.gains, self.robot
        q_d, qd_d, qdd_d = desired
        if self.name == "pid":  # the desired motion's inverse dynamics, no feedback
            return robot.regressor(q_d, qd_d, qdd_d) @ estimate
        error, error_rate = q - q_d, qd - qd_d
        if self.name == "slotine-li":
            lam = g.slotine_lambda
            y = robot.slotine_li_regressor(q, qd, qd_d - lam * error, qdd_d - lam * error_rate)
            return y @ estimate - g.slotine_kd * (error_rate + lam * error)
        v = qdd_d - g.kd * error_rate - g.kp * error
        return robot.regressor(q, qd, v) @ estimate

    def rate(self, q, qd, qdd, desired, estimate, deficit=None):
        """ρ̂̇; ``deficit`` the wrench Δw = w − K clip(u) a command did not realise, whose
        steady-state error is taken out of the law's error (docs/model.md)."""
        g, robot = self.gains, self.robot
        q_d, qd_d, qdd_d = desired
        error, error_rate = q - q_d, qd - qd_d
        if self.name == "adaptive":
            mass = robot.mass_matrix(q, estimate)
            regressor = np.linalg.solve(mass, robot.regressor(q, qd, qdd))
            if deficit is not None:  # q̃_Δ = −K_P⁻¹ M̂⁻¹ Δw, from q̃̈ + K_D q̃̇ + K_P q̃ = Φ ρ̃ − M̂⁻¹ Δw
                error = error - (-np.linalg.solve(mass, deficit) / g.kp)
            law_error = self.bt_p @ np.concatenate([error, error_rate])
        elif self.name == "slotine-li":
            lam = g.slotine_lambda
            regressor = robot.slotine_li_regressor(q, qd, qd_d - lam * error, qdd_d - lam * error_rate)
            law_error = error_rate + lam * error
            if deficit is not None:  # s_Δ = −K_D⁻¹ Δw, from M ṡ + (C + K_D) s = Y ρ̃ − Δw
                law_error = law_error - (-deficit / g.slotine_kd)
        else:
            return np.zeros_like(estimate)
        a = g.adaptation
        size = float(np.linalg.norm(law_error))
        inside = bool(a.dead_zone and size <= a.dead_zone)
        if inside and not self.composite:
            return np.zeros_like(estimate)
        gradient = np.zeros_like(estimate) if inside else regressor.T @ law_error
        if self.composite:  # Wᵀ R (W ρ̂ − τ_f), R = r K_D⁻¹; the dead zone stops the tracking term only
            w = self.filter.regressor
            prediction = a.prediction_gain * (w @ estimate - self.filter.wrench) / g.slotine_kd
            gradient = gradient + w.T @ prediction
        leakage = 0.0 if inside else {"none": 0.0, "sigma": a.sigma, "e": a.nu * size}[a.modification]
        return -(g.gamma_inv * (gradient + leakage * (estimate - self.reference)))

    def deficit(self, q, qd, desired, estimate, tensions):
        """Δw = w − K clip(u): what the cables, at the law's robot's limits, did not give."""
        robot = self.robot
        given = np.clip(tensions, robot.tension_min, robot.tension_max)
        return self.wrench(q, qd, desired, estimate) - robot.structure_matrix(q) @ given

    def project(self, estimate):
        if estimate.size == 10:
            return self.project_pseudo_inertia(estimate)
        projected = estimate.copy()
        projected[0] = max(estimate[0], self.gains.min_mass)
        values, vectors = np.linalg.eigh(inertia_matrix(estimate))
        bound = self.gains.min_inertia_eigenvalue
        if values[0] < bound:
            inertia = (vectors * np.maximum(values, bound)) @ vectors.T
            projected[1:4] = np.diag(inertia)
            projected[4:7] = inertia[0, 1], inertia[0, 2], inertia[1, 2]
        return projected

    def project_pseudo_inertia(self, estimate):
        """ρ₁₀: the pseudo-inertia matrix, its mass row and column scaled by L = √(λ/m_min),
        with its eigenvalues clipped at λ (docs/model.md)."""
        bound = self.gains.min_inertia_eigenvalue
        scale = np.diag([1.0, 1.0, 1.0, math.sqrt(bound / self.gains.min_mass)])
        values, vectors = np.linalg.eigh(scale @ RHO10.pseudo_inertia(estimate) @ scale)
        if values[0] >= bound:
            return estimate.copy()
        unscale = np.linalg.inv(scale)
        clipped = (vectors * np.maximum(values, bound)) @ vectors.T
        return RHO10.from_pseudo_inertia(unscale @ clipped @ unscale)

    def observe(self, q, qd, estimate, period):
        """The disturbance observer advanced to the sample (q, q̇): d̂ = W ρ̂ − τ_f (zero without)."""
        if self.observer is None:
            return np.zeros(6)
        self.observer.advance(q, qd, period)
        return self.observer.regressor @ estimate - self.observer.wrench

    def mpc_qp(self, q, qd, horizon, estimate, period):
        """Model predictive control's QP (docs/model.md), ½ uᵀ H u + fᵀ u within the limits in
        the tensions u (n N): (H, f, lower, upper) with ``horizon`` the desired motions
        (q_d, q̇_d, q̈_d) at t + j·period. The residuals r_k of inverse dynamics' error
        dynamics as an affine map A u + b of u, built by stepping e, ė forward as affine
        maps, z_k held over each period."""
        robot, g = self.robot, self.gains
        mpc = g.mpc
        n, steps = robot.n_cables, mpc.horizon
        size = n * steps
        lower, upper = robot.tension_lower, robot.tension_max
        target = (np.zeros(n) if robot.tension_method == "min-2-norm"
                  else np.where(np.isfinite(upper), 0.5 * (lower + upper), lower))
        q_d, qd_d, _ = horizon[0]
        error, error_rate = np.zeros((6, size + 1)), np.zeros((6, size + 1))  # [map | constant]
        error[:, -1], error_rate[:, -1] = q - q_d, qd - qd_d
        rows, hessian, linear = [], np.zeros((size, size)), np.zeros(size)
        for k, (q_k, qd_k, qdd_k) in enumerate(horizon):
            at, at_rate = (q, qd) if k == 0 else (q_k, qd_k)
            K = robot.structure_matrix(at)
            mass = robot.mass_matrix(at, estimate)
            h = robot.regressor(at, at_rate, np.zeros(6)) @ estimate
            z = np.zeros((6, size + 1))  # z_k = M̂⁻¹ (K u_k − ĥ) − q̈_d
            z[:, n * k:n * (k + 1)] = np.linalg.solve(mass, K)
            z[:, -1] = -np.linalg.solve(mass, h) - qdd_k
            rows.append(z + g.kd[:, None] * error_rate + g.kp[:, None] * error)
            error = error + period * error_rate + 0.5 * period**2 * z
            error_rate = error_rate + period * z
            projector = np.eye(n) - np.linalg.pinv(K) @ K
            block = slice(n * k, n * (k + 1))
            hessian[block, block] += mpc.null_space_weight * projector.T @ projector
            linear[block] -= mpc.null_space_weight * projector.T @ projector @ target
        weights = np.tile(mpc.weights, steps)
        residual = np.vstack(rows)
        a, b = residual[:, :-1], residual[:, -1]
        hessian += a.T @ (weights[:, None] * a)
        linear += a.T @ (weights * b)
        return 0.5 * (hessian + hessian.T), linear, np.tile(lower, steps), np.tile(upper, steps)

    def mpc_command(self, q, qd, horizon, estimate, period):
        """(tensions, feasible) of model predictive control: its QP (:meth:`mpc_qp`) by DAQP,
        feasible if K u_0 meets inverse dynamics' wrench (WRENCH_RTOL)."""
        hessian, linear, lower, upper = self.mpc_qp(q, qd, horizon, estimate, period)
        size = linear.size
        u, _, exitflag, _ = daqp.solve(hessian, linear, np.zeros((0, size)), upper, lower,
                                       np.zeros(size, dtype=np.intc), primal_tol=1e-12)
        assert exitflag > 0, exitflag
        tensions = np.asarray(u)[:self.robot.n_cables]
        structure0 = self.robot.structure_matrix(q)
        wrench = self.wrench(q, qd, horizon[0], estimate)
        residual = np.linalg.norm(structure0 @ tensions - wrench)
        feasible = residual <= WRENCH_RTOL * (np.linalg.norm(wrench)
                                              + np.linalg.norm(structure0) * np.linalg.norm(tensions))
        return tensions, bool(feasible)

    def command(self, q, qd, desired, estimate, disturbance=None):
        """(tensions, feasible) by the robot's distribution, for the wrench less ``disturbance``."""
        robot = self.robot
        wrench = self.wrench(q, qd, desired, estimate)
        if disturbance is not None:
            wrench = wrench - disturbance
        if not np.all(np.isfinite(wrench)):
            raise Stop(NOT_FINITE)
        at = desired[0] if self.name == "pid" else q  # the PID's feed-forward holds the desired pose
        result = distribute_tensions(robot.structure_matrix(at), wrench, robot.tension_min,
                                     robot.tension_max, method=robot.tension_method)
        if result.singular:
            raise Stop(STRUCTURE_SINGULAR)
        return result.tensions, bool(result.feasible)


def run(law: NumpyLaw, plant: CableRobot, trajectory, q0, qd0, estimate0, steps: int, dt: float,
        control_period: int = 0) -> dict:
    """The loop on ``plant`` (whose tension limits saturate the commands); returns the
    recorded samples, or {"failure": (step, cause)} when it stops."""
    lower, upper = plant.tension_min, plant.tension_max
    # "at a limit" within the tolerance cablesim.tensions.distribute allows its bounds (docs/loop.md)
    tol = bound_tolerance(lower, upper)
    adaptive = law.name not in ("inverse-dynamics", "mpc")
    h = 0.5 * dt
    out = {key: [] for key in ("q", "qd", "tensions", "estimate", "clamped", "feasible", "disturbance")}
    disturbance = np.zeros(6)
    q, qd, estimate = np.array(q0, float), np.array(qd0, float), np.array(estimate0, float)
    held: tuple | None = None
    if law.reference is None:
        law.reference = estimate.copy()

    def desired(t):
        return trajectory.evaluate(t)

    def stage(t, q, qd, est):
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd)) and np.all(np.isfinite(est))):
            raise Stop(NOT_FINITE)
        if abs(math.cos(q[4])) < 1e-6:
            raise Stop(GIMBAL_LOCK)
        # Python's float arithmetic raises on overflow where C goes on with inf: an
        # OverflowError is what C's checks make of an inf.
        try:
            tensions, feasible = held if control_period else law.command(q, qd, desired(t), est)
            applied = np.clip(tensions, lower, upper)
            qdd = plant.forward_dynamics(q, qd, applied)
        except OverflowError:
            raise Stop(NOT_FINITE) from None
        if not np.all(np.isfinite(qdd)):
            raise Stop(NOT_FINITE)
        rate = np.zeros_like(est)
        clipped = bool(np.any(applied != tensions))
        at_limit = bool(np.any((tensions <= lower + tol) | (tensions >= upper - tol)))
        # A command the cables did not realise (missed its wrench, or clipped) teaches nothing,
        # or with "deficit" saturation teaches with the deficit's error removed.
        realised = feasible and not clipped
        if adaptive and not control_period and (realised or law.adapts_unrealised):
            try:
                deficit = None if realised else law.deficit(q, qd, desired(t), est, tensions)
                rate = law.rate(q, qd, qdd, desired(t), est, deficit)
            except np.linalg.LinAlgError:
                raise Stop(ESTIMATE_SINGULAR) from None
            except OverflowError:  # an infinite rate: the next check of the estimate stops the run
                rate = np.full_like(est, math.inf)
        return qdd, rate, tensions, feasible, at_limit, clipped

    with np.errstate(over="ignore", invalid="ignore"):
        for k in range(steps + 1):
            t = k * dt
            try:
                if control_period and k % control_period == 0:
                    disturbance = law.observe(q, qd, estimate, control_period * dt)
                    if law.name == "mpc":  # the horizon: the desired motion a control period apart
                        period = control_period * dt
                        horizon = [desired(t + j * period) for j in range(law.gains.mpc.horizon)]
                        held = law.mpc_command(q, qd, horizon, estimate, period)
                    else:
                        held = law.command(q, qd, desired(t), estimate, disturbance)
                    if law.observer is not None:
                        law.observer.hold(q, held[0])
                qdd1, r1, tensions, feasible, c1, clipped = stage(t, q, qd, estimate)
                for key, value in (("q", q), ("qd", qd), ("tensions", tensions), ("estimate", estimate),
                                   ("feasible", feasible), ("disturbance", disturbance)):
                    out[key].append(np.copy(value))
                if k == steps:
                    out["clamped"].append(c1)
                    break
                qdd2, r2, _, _, c2, _ = stage(t + h, q + h * qd, qd + h * qdd1, estimate + h * r1)
                q3, qd3 = q + h * (qd + h * qdd1), qd + h * qdd2
                qdd3, r3, _, _, c3, _ = stage(t + h, q3, qd3, estimate + h * r2)
                q4, qd4 = q + dt * (qd + h * qdd2), qd + dt * qdd3
                qdd4, r4, _, _, c4, _ = stage(t + dt, q4, qd4, estimate + dt * r3)
                if law.composite and control_period and k % control_period == 0:
                    law.filter.sample(q, qd, held[0], control_period * dt)
                if adaptive and control_period and k % control_period == 0 and (
                        (realised := held[1] and not clipped) or law.adapts_unrealised):
                    # with an observer its compensation d̂ is a deficit of every command
                    deficit = (None if realised and law.observer is None
                               else law.deficit(q, qd, desired(t), estimate, held[0]))
                    rate = law.rate(q, qd, qdd1, desired(t), estimate, deficit)
                    estimate = law.project(estimate + control_period * dt * rate)
            except Stop as stop:
                return {"failure": (k, stop.cause)}
            out["clamped"].append(c1 or c2 or c3 or c4)
            q = q + dt / 6 * (qd + 2 * (qd + h * qdd1) + 2 * qd3 + qd4)
            qd = qd + dt / 6 * (qdd1 + 2 * qdd2 + 2 * qdd3 + qdd4)
            if not control_period:
                estimate = estimate + dt / 6 * (r1 + 2 * r2 + 2 * r3 + r4)
            if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd)) and np.all(np.isfinite(estimate))):
                return {"failure": (k + 1, NOT_FINITE)}
            if adaptive and not control_period:
                estimate = law.project(estimate)
            if np.linalg.norm(q[:3] - desired((k + 1) * dt)[0][:3]) > DIVERGED_POSITION_ERROR_M:
                return {"failure": (k + 1, TOO_FAR)}
    return {key: np.array(value) for key, value in out.items()}


def catenary(ea, w):
    return CableModel("catenary", axial_stiffness=ea, weight_per_metre=w)


def anchor_jacobian(robot: CableRobot, q, a):
    """The world position p + R a of body point a and its Jacobian [I₃ | −R [a]× P] (3, 6)."""
    from cablesim.generated import kinematics

    R, P = robot.rotation_matrix(q), kinematics.euler_rate_matrix(q)
    skew = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    return q[:3] + R @ a, np.hstack([np.eye(3), -R @ skew @ P])


class Winches:
    """Winches that wind length on elastic or catenary cables (docs/cables.md), for
    :func:`run_winches`: the plant's EA and damping c per cable, the controller's EA of the
    compensation (None: the rigid length), the drum's radius r, inertia J, friction b, the
    position loop's bandwidth (Hz) and the torque limit; the plant's cables' weight w per
    metre (None: none sags) and the controller's w_c of sag compensation (None: none)."""

    def __init__(self, ea, damping, compensation, radius, inertia, friction, bandwidth, torque_max,
                 weight=None, compensation_weight=None):
        self.ea, self.damping = np.asarray(ea, float), np.asarray(damping, float)
        self.compensation = None if compensation is None else np.asarray(compensation, float)
        self.radius, self.inertia, self.friction = radius, inertia, friction
        self.bandwidth, self.torque_max = bandwidth, torque_max
        self.weight = np.zeros_like(self.ea) if weight is None else np.asarray(weight, float)
        self.compensation_weight = (None if compensation_weight is None
                                    else np.asarray(compensation_weight, float))

    def cable_forces(self, plant: CableRobot, q, qd, wound, wound_rate):
        """(tensions at the platform, at the drums, the cables' generalised force): the elastic
        cables' along their chords, each catenary's end force along its tangent there, its
        drum holding its base tension."""
        platform = self.cable_tensions(plant, q, qd, wound, wound_rate)
        generalised = plant.structure_matrix(q) @ np.where(self.weight > 0, 0.0, platform)
        base = platform.copy()
        for i in np.flatnonzero(self.weight > 0):
            A, J = anchor_jacobian(plant, q, plant.platform_anchors[i])
            end = catenary_reference.cable_end(catenary(self.ea[i], self.weight[i]), A,
                                               plant.base_anchors[i], wound[i])
            platform[i], base[i] = end.tension_platform, end.tension_base
            generalised += J.T @ end.force
        return platform, base, generalised

    def start(self, plant: CableRobot, q, tensions):
        """The drums' lengths at t = 0 for the (saturated) first command's tensions at q0."""
        wound = self.ea / (self.ea + tensions) * plant.cable_lengths(q)
        for i in np.flatnonzero(self.weight > 0):
            A, _ = anchor_jacobian(plant, q, plant.platform_anchors[i])
            wound[i] = catenary_reference.unstretched_length(catenary(self.ea[i], self.weight[i]), A,
                                                             plant.base_anchors[i], tensions[i])
        return wound

    def sag_targets(self, model: CableRobot, q, qd, tensions, target, target_rate):
        """Sag compensation: each cable whose model sags wound for the law's tension at the
        platform end on the model's catenary, its rate by the implicit function theorem on
        (span, τ_A) = (h, v, t), and its base tension as the motor's feed-forward."""
        feedforward = tensions.copy()
        if self.compensation is None or self.compensation_weight is None:
            return target, target_rate, feedforward
        target, target_rate = target.copy(), target_rate.copy()
        for i in np.flatnonzero(self.compensation_weight > 0):
            ea, w = self.compensation[i], self.compensation_weight[i]
            A, J = anchor_jacobian(model, q, model.platform_anchors[i])
            d = model.base_anchors[i] - A
            try:
                L0 = catenary_reference.unstretched_length(catenary(ea, w), A, model.base_anchors[i],
                                                           tensions[i])
            except ValueError:  # too light a tension for the model's catenary: wound as an elastic line
                continue
            h, v = math.hypot(d[0], d[1]), d[2]
            H, V, _ = catenary_reference.solve_catenary(h, v, L0, ea, w)
            VA, flex = V - w * L0, catenary_reference.catenary_flexibility(H, V, L0, ea, w)
            tA = math.hypot(H, VA)
            jacobian = np.array([[flex[0, 0], flex[0, 1], H / ea + H / tA],
                                 [flex[1, 0], flex[1, 1], VA / ea + VA / tA],
                                 [H / tA, VA / tA, -w * VA / tA]])
            moving = J @ qd
            span_rate = [-(d[:2] @ moving[:2]) / h if h > 0 else 0.0, -moving[2], 0.0]
            target[i], target_rate[i] = L0, np.linalg.solve(jacobian, span_rate)[2]
            feedforward[i] = math.hypot(H, V)
        return target, target_rate, feedforward

    def cable_tensions(self, plant: CableRobot, q, qd, wound, wound_rate):
        """t = EA (l − L0)/L0 + c (l̇ − L̇0)/L0 while stretched, clipped at 0; 0 while slack."""
        lengths = plant.cable_lengths(q)
        rates = -plant.structure_matrix(q).T @ qd  # l̇: a cable's pull shortens it
        stretched = lengths > wound
        t = (self.ea * (lengths - wound) + self.damping * (rates - wound_rate)) / wound
        return np.where(stretched, np.maximum(t, 0.0), 0.0)

    def targets(self, model: CableRobot, q, qd, tensions):
        """The commanded wound lengths and rates for the law's (saturated) tensions."""
        ratio = 1.0 if self.compensation is None else self.compensation / (self.compensation + tensions)
        return ratio * model.cable_lengths(q), ratio * (-model.structure_matrix(q).T @ qd)

    def pid_targets(self, law: NumpyLaw, q, qd, desired, integral, tensions):
        """The cable-space PID's commanded lengths, rates and d/dt ∫e (docs/cables.md): on
        e = l̂(q_d) − l̂(q), L0_c = ratio l̂(q_d) + k_P e + k_I clip(∫e, ±I_max) + k_D ė and
        L̇0_c = ratio l̂̇(q_d) + k_P ė + k_I d/dt ∫e, ∫e held where it is at ±I_max and e pushes
        it further."""
        model = law.robot
        kp, ki, kd, limit = law.gains.pid.per_cable(model.n_cables)
        q_d, qd_d, _ = desired
        ratio = 1.0 if self.compensation is None else self.compensation / (self.compensation + tensions)
        wanted = model.cable_lengths(q_d)
        wanted_rate = -model.structure_matrix(q_d).T @ qd_d
        error = wanted - model.cable_lengths(q)
        error_rate = wanted_rate - (-model.structure_matrix(q).T @ qd)
        held = ((integral >= limit) & (error > 0)) | ((integral <= -limit) & (error < 0))
        integral_rate = np.where(held, 0.0, error)
        target = ratio * wanted + kp * error + ki * np.clip(integral, -limit, limit) + kd * error_rate
        return target, ratio * wanted_rate + kp * error_rate + ki * integral_rate, integral_rate

    def drum_acceleration(self, tensions, target, target_rate, feedforward, wound, wound_rate):
        mass = self.inertia / self.radius**2
        omega = 2 * math.pi * self.bandwidth
        force = feedforward - mass * (omega**2 * (target - wound) + 2 * omega * (target_rate - wound_rate))
        torque = np.clip(self.radius * force, -self.torque_max, self.torque_max)
        return (tensions - torque / self.radius - self.friction / self.radius**2 * wound_rate) / mass


def run_winches(law: NumpyLaw, plant: CableRobot, winches: Winches, trajectory, q0, qd0, estimate0,
                steps: int, dt: float, control_period: int = 0) -> dict:
    """The paper's loop (control at every RK stage, ideal sensors) on winches that wind
    length: the state [q, q̇, ρ̂, L0, L̇0] (and the integrals ∫e of the "pid" law, from 0),
    the drums starting at rest at the lengths that give the first command's tensions at q0.
    ``control_period`` > 0 (laws that do not adapt): a controller sampled every that many
    steps, its tensions and commanded lengths and rates (the pid's from its ∫e, then
    ∫e ← ∫e + T d/dt ∫e after the step, not a state) held over the period T.
    Returns the recorded samples (q, qd, estimate, wound and wound_rate, tensions commanded,
    applied, and the pid's integral) or {"failure": (step, cause)}."""
    lower, upper = plant.tension_min, plant.tension_max
    n = plant.n_cables
    adaptive = law.name in ("adaptive", "slotine-li")
    if adaptive and control_period:
        raise ValueError("the oracle samples only laws that do not adapt on length winches")
    q0, qd0 = np.array(q0, float), np.array(qd0, float)
    if law.reference is None:
        law.reference = np.array(estimate0, float)
    first, _ = law.command(q0, qd0, trajectory.evaluate(0.0), np.asarray(estimate0, float))
    pid = law.name == "pid"
    wound = winches.start(plant, q0, np.clip(first, lower, upper))
    x = np.concatenate([q0, qd0, estimate0, wound, np.zeros(n),
                        np.zeros(n if pid and not control_period else 0)])
    held: tuple = ()  # a sampled controller's (commanded, feasible, target, target rate, d/dt ∫e,
    #                   the motors' feed-forward)
    sampled_integral = np.zeros(n)
    p = len(estimate0)

    def split(x):
        return (x[:6], x[6:12], x[12:12 + p], x[12 + p:12 + p + n], x[12 + p + n:12 + p + 2 * n],
                x[12 + p + 2 * n:])

    def derivative(t, x):
        q, qd, est, wound, wound_rate, integral = split(x)
        if not np.all(np.isfinite(x)):
            raise Stop(NOT_FINITE)
        desired = trajectory.evaluate(t)
        applied, base, generalised = winches.cable_forces(plant, q, qd, wound, wound_rate)
        integral_rate = np.zeros(0)
        if control_period:  # the sample's command, lengths and motors' feed-forward, held
            commanded, feasible, target, target_rate, _, feedforward = held
        else:
            commanded, feasible = law.command(q, qd, desired, est)
            feedforward = np.clip(commanded, lower, upper)
        limited = np.clip(commanded, lower, upper)
        if control_period:
            pass
        elif pid:
            target, target_rate, integral_rate = winches.pid_targets(law, q, qd, desired, integral, limited)
        else:
            target, target_rate = winches.targets(law.robot, q, qd, limited)
            target, target_rate, feedforward = winches.sag_targets(law.robot, q, qd, limited, target,
                                                                   target_rate)
        drums = winches.drum_acceleration(base, target, target_rate, feedforward, wound, wound_rate)
        qdd = np.linalg.solve(plant.mass_matrix(q), generalised - plant.coriolis_vector(q, qd)
                              - plant.gravity_vector(q))
        rate = np.zeros(p)
        if adaptive and feasible and np.all(limited == commanded):
            rate = law.rate(q, qd, qdd, desired, est)
        return np.concatenate([qd, qdd, rate, wound_rate, drums, integral_rate]), commanded, applied

    out = {key: [] for key in ("q", "qd", "estimate", "wound", "wound_rate", "tensions", "applied",
                               "integral")}
    h = 0.5 * dt
    with np.errstate(over="ignore", invalid="ignore"):
        for k in range(steps + 1):
            t = k * dt
            try:
                if control_period and k % control_period == 0:
                    q, qd, est, *_ = split(x)
                    desired = trajectory.evaluate(t)
                    commanded, feasible = law.command(q, qd, desired, est)
                    limited = np.clip(commanded, lower, upper)
                    if pid:
                        targets = winches.pid_targets(law, q, qd, desired, sampled_integral, limited)
                        held = (commanded, feasible, *targets, limited)
                    else:
                        target, target_rate = winches.targets(law.robot, q, qd, limited)
                        target, target_rate, feedforward = winches.sag_targets(law.robot, q, qd, limited,
                                                                               target, target_rate)
                        held = (commanded, feasible, target, target_rate, np.zeros(n), feedforward)
                k1, commanded, applied = derivative(t, x)
                q, qd, est, wound, wound_rate, integral = split(x)
                if control_period:
                    integral = sampled_integral
                for key, value in (("q", q), ("qd", qd), ("estimate", est), ("wound", wound),
                                   ("wound_rate", wound_rate), ("tensions", commanded), ("applied", applied),
                                   ("integral", integral)):
                    out[key].append(np.copy(value))
                if k == steps:
                    break
                k2 = derivative(t + h, x + h * k1)[0]
                k3 = derivative(t + h, x + h * k2)[0]
                k4 = derivative(t + dt, x + dt * k3)[0]
            except Stop as stop:
                return {"failure": (k, stop.cause)}
            x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            if control_period and k % control_period == 0:
                sampled_integral = sampled_integral + control_period * dt * held[4]
            if adaptive:
                x[12:12 + p] = law.project(x[12:12 + p])
    return {key: np.array(value) for key, value in out.items()}
