"""The fast engine of :func:`cablesim.simulator.simulate`: the closed loop compiled
with numba over the generated single-state kernels.

A NumPy loop spends its time in call overhead (a 6 × 6 solve costs microseconds before
any arithmetic, and one RK stage needs a dozen such calls); compiled, one stage of the
adaptive loop takes a few microseconds. The laws are the same as in
:mod:`cablesim.controllers`, written out for the compiler; the reference engine is what
the tests hold this one to.

Compiled code is cached on disk, in a folder keyed by a hash of every source the
compiled loop is built from (this file and the generated kernels): numba itself keys
its cache on the file that defines a function only, and would go on running the old
kernels after ``make derive``.
"""

from __future__ import annotations

import numba
import numpy as np

from cablesim.checks import EULER_SINGULARITY_COS
from cablesim.controllers import (
    AdaptiveController,
    Controller,
    InverseDynamicsController,
    SlotineLiController,
)
from cablesim.failures import (
    DIVERGED_POSITION_ERROR_M,
    ESTIMATE_SINGULAR,
    GIMBAL_LOCK,
    NOT_FINITE,
    OK,
    STRUCTURE_SINGULAR,
    TOO_FAR,
    SimulationDiverged,
)
from cablesim.generated import dynamics as _dyn
from cablesim.jitcache import cache_folder
from cablesim.tensions import BOUND_RTOL

_previous_cache_dir = numba.config.CACHE_DIR  # type: ignore[attr-defined]
_cache = cache_folder(__file__)
if _cache is not None:
    # numba picks the cache location when a function is decorated: set it for this
    # module's functions only, then restore the user's setting.
    numba.config.CACHE_DIR = _cache  # type: ignore[attr-defined]
_jit = numba.njit(cache=True, nogil=True)
_structure_matrix = _jit(_dyn.structure_matrix)
_mass_matrix = _jit(_dyn.mass_matrix)
_coriolis_vector = _jit(_dyn.coriolis_vector)
_gravity_vector = _jit(_dyn.gravity_vector)
_regressor = _jit(_dyn.regressor)
_slotine_li_regressor = _jit(_dyn.slotine_li_regressor)

INVERSE_DYNAMICS, ADAPTIVE, SLOTINE_LI = 0, 1, 2
# The laws compiled here, by exact class: a subclass may override the law, so it is not one.
LAW_CODES = {InverseDynamicsController: INVERSE_DYNAMICS, AdaptiveController: ADAPTIVE,
             SlotineLiController: SLOTINE_LI}
EXACT, CLOSED_FORM = 0, 1  # tension distributions the engine compiles
METHOD_CODES = {"exact": EXACT, "closed-form": CLOSED_FORM}
CHUNK_STEPS = 500  # steps between progress reports


@_jit
def _matvec(a: np.ndarray, x: np.ndarray) -> np.ndarray:
    out = np.zeros(a.shape[0])
    for i in range(a.shape[0]):
        for j in range(a.shape[1]):
            out[i] += a[i, j] * x[j]
    return out


@_jit
def _transpose_matvec(a: np.ndarray, x: np.ndarray) -> np.ndarray:
    out = np.zeros(a.shape[1])
    for i in range(a.shape[0]):
        for j in range(a.shape[1]):
            out[j] += a[i, j] * x[i]
    return out


@_jit
def _closed_form(structure, wrench, lower, upper, bound_tol):
    """Pott's improved closed form, as :func:`cablesim.tensions.distribute_tensions` with
    method "closed-form" computes it: (tensions clipped into the limits, feasible)."""
    n = structure.shape[1]
    middle = 0.5 * (lower + upper)
    base, free = middle.copy(), np.ones(n)
    normal = np.zeros((6, 6))
    for i in range(6):
        for j in range(6):
            for k in range(n):
                normal[i, j] += structure[i, k] * structure[j, k]
    rhs = wrench - _matvec(structure, middle)
    u, feasible = base.copy(), False
    for solves in range(1, n - 4):
        try:
            x = np.linalg.solve(normal, rhs)
        except Exception:  # singular: the free cables cannot span every wrench
            break
        u = base + free * _transpose_matvec(structure, x)
        violation = np.maximum(lower - u, u - upper)
        worst = int(np.argmax(violation))
        if violation[worst] <= bound_tol:
            feasible = True
            break
        if solves == n - 5:  # only 6 cables were free: their tensions were unique
            break
        bound = lower[worst] if u[worst] < lower[worst] else upper[worst]
        base[worst], free[worst] = bound, 0.0
        for i in range(6):
            rhs[i] -= structure[i, worst] * (bound - middle[worst])
            for j in range(6):
                normal[i, j] -= structure[i, worst] * structure[j, worst]
    return np.minimum(np.maximum(u, lower), upper), feasible


@_jit
def _all_finite(*arrays):
    for a in arrays:
        if not np.all(np.isfinite(a)):
            return False
    return True


@_jit
def _stage(q, qd, est, row, desired, plant, law):
    """One evaluation of the closed loop at the desired sample ``row``: control,
    distribution, plant, adaptation. ``plant`` and ``law`` are the tuples of :func:`run`.
    Returns (status, q̈, ρ̂̇, commanded tensions, saturated, feasible); the checks come in
    the reference engine's order, so that both give the same verdict."""
    anchors_a, anchors_b, params, gravity, lower, upper, bound_tol, method = plant
    kind, kp, kd, bt_p, gamma_inv, lam, slotine_kd, _, _ = law
    n = anchors_a.shape[0]
    zero6, zero7, zeron = np.zeros(6), np.zeros(7), np.zeros(n)
    if not _all_finite(q, qd, est):
        return NOT_FINITE, zero6, zero7, zeron, False, False
    if abs(np.cos(q[4])) < EULER_SINGULARITY_COS:
        return GIMBAL_LOCK, zero6, zero7, zeron, False, False
    q_d, qd_d, qdd_d = desired[0][row], desired[1][row], desired[2][row]
    structure = _structure_matrix(q, anchors_a, anchors_b)
    error, error_rate = q - q_d, qd - qd_d
    y_ref, sliding = np.zeros((6, 7)), np.zeros(6)
    if kind == SLOTINE_LI:
        qd_ref, qdd_ref = qd_d - lam * error, qdd_d - lam * error_rate
        sliding = error_rate + lam * error
        y_ref = _slotine_li_regressor(q, qd, qd_ref, qdd_ref, gravity)
        wrench = _matvec(y_ref, est) - slotine_kd * sliding
    else:
        v = qdd_d - kd * error_rate - kp * error
        wrench = _matvec(_regressor(q, qd, v, gravity), est)
    if not _all_finite(wrench):  # the solves below refuse non-finite input
        return NOT_FINITE, zero6, zero7, zeron, False, False
    if method == EXACT:
        try:
            tensions = np.linalg.solve(structure, wrench)
        except Exception:  # noqa: BLE001 - numba raises a plain exception for a singular solve
            return STRUCTURE_SINGULAR, zero6, zero7, zeron, False, False
        feasible = np.all(tensions >= lower) and np.all(tensions <= upper)
    else:
        tensions, feasible = _closed_form(structure, wrench, lower, upper, bound_tol)
    applied = np.minimum(np.maximum(tensions, lower), upper)
    saturated = not np.all(applied == tensions)
    rhs = _matvec(structure, applied) - _coriolis_vector(q, qd, params) - _gravity_vector(q, params, gravity)
    qdd = np.linalg.solve(_mass_matrix(q, params), rhs)
    if not _all_finite(qdd):
        return NOT_FINITE, zero6, zero7, zeron, False, False
    if kind == ADAPTIVE:
        try:
            phi = np.linalg.solve(_mass_matrix(q, est), _regressor(q, qd, qdd, gravity))
        except Exception:  # noqa: BLE001
            return ESTIMATE_SINGULAR, zero6, zero7, zeron, False, False
        xi = np.concatenate((error, error_rate))
        rate = -gamma_inv * _transpose_matvec(phi, _matvec(bt_p, xi))
    elif kind == SLOTINE_LI:
        rate = -gamma_inv * _transpose_matvec(y_ref, sliding)
    else:
        rate = zero7
    return OK, qdd, rate, tensions, saturated, feasible


@_jit
def _project(est, min_mass, min_eigenvalue):
    est[0] = max(est[0], min_mass)
    inertia = np.array([[est[1], est[4], est[5]], [est[4], est[2], est[6]], [est[5], est[6], est[3]]])
    values, vectors = np.linalg.eigh(inertia)
    if values[0] < min_eigenvalue:
        clipped = np.maximum(values, min_eigenvalue)
        inertia = (vectors * clipped) @ vectors.T
        est[1], est[2], est[3] = inertia[0, 0], inertia[1, 1], inertia[2, 2]
        est[4], est[5], est[6] = inertia[0, 1], inertia[0, 2], inertia[1, 2]


@_jit
def _run_steps(k_start, k_stop, dt, state, desired, plant, law, adaptive,
               out_q, out_qd, out_tensions, out_clamped, out_feasible, out_estimate):
    """Steps k_start..k_stop-1 (recording each start sample); ``desired`` holds (q, q̇, q̈)
    of the trajectory at t_0, t_0 + dt/2, t_1, ... (row 2k is t_k). Returns (status, k):
    the step at which a failure of :mod:`cablesim.failures` happened."""
    min_mass, min_eigenvalue = law[7], law[8]
    q, qd, est = state[0:6].copy(), state[6:12].copy(), state[12:19].copy()
    steps = out_q.shape[0] - 1
    h = 0.5 * dt
    for k in range(k_start, k_stop):
        j = 2 * k
        status, qdd1, r1, tensions, c1, feasible = _stage(q, qd, est, j, desired, plant, law)
        if status != OK:
            return status, k
        out_q[k], out_qd[k], out_estimate[k], out_tensions[k] = q, qd, est, tensions
        out_feasible[k] = feasible
        if k == steps:
            out_clamped[k] = c1
            break
        v2 = qd + h * qdd1
        status, qdd2, r2, _, c2, _ = _stage(q + h * qd, v2, est + h * r1, j + 1, desired, plant, law)
        if status != OK:
            return status, k
        v3 = qd + h * qdd2
        status, qdd3, r3, _, c3, _ = _stage(q + h * v2, v3, est + h * r2, j + 1, desired, plant, law)
        if status != OK:
            return status, k
        v4 = qd + dt * qdd3
        status, qdd4, r4, _, c4, _ = _stage(q + dt * v3, v4, est + dt * r3, j + 2, desired, plant, law)
        if status != OK:
            return status, k
        out_clamped[k] = c1 or c2 or c3 or c4
        q = q + dt / 6 * (qd + 2 * v2 + 2 * v3 + v4)
        qd = qd + dt / 6 * (qdd1 + 2 * qdd2 + 2 * qdd3 + qdd4)
        est = est + dt / 6 * (r1 + 2 * r2 + 2 * r3 + r4)
        if not _all_finite(q, qd, est):  # before the projection, which needs a finite ρ̂
            return NOT_FINITE, k + 1
        if adaptive:
            _project(est, min_mass, min_eigenvalue)
        if np.linalg.norm(q[:3] - desired[0][j + 2, :3]) > DIVERGED_POSITION_ERROR_M:
            return TOO_FAR, k + 1
    state[0:6] = q
    state[6:12] = qd
    state[12:19] = est
    return OK, k_stop


numba.config.CACHE_DIR = _previous_cache_dir  # type: ignore[attr-defined]


def run(controller: Controller, q0: np.ndarray, qd0: np.ndarray, times: np.ndarray, dt: float,
        progress, out: dict[str, np.ndarray]) -> None:
    """Simulate from (q0, q̇0) on the grid ``times`` into the arrays ``out``
    (:func:`cablesim.simulator.simulate` allocates them)."""
    robot, gains = controller.robot, controller.gains
    kind = LAW_CODES[type(controller)]
    steps = len(times) - 1
    stage_times = np.arange(2 * steps + 1) * (0.5 * dt)
    # Bᵀ P_L of the paper's law, B = [0; I]; unused by the other laws.
    bt_p = np.zeros((6, 12))
    if isinstance(controller, AdaptiveController):
        bt_p = controller.lyapunov[6:, :].copy()
    state = np.concatenate([q0, qd0, controller.estimate])
    lower, upper = robot.tension_min, robot.tension_max
    bound_tol = BOUND_RTOL * max(float(upper.max()), -float(lower.min()))
    plant = (robot.platform_anchors, robot.base_anchors, robot.params, robot.gravity, lower, upper,
             bound_tol, METHOD_CODES[robot.tension_method])
    law = (kind, gains.kp, gains.kd, bt_p, gains.gamma_inv, gains.slotine_lambda, gains.slotine_kd,
           gains.min_mass, gains.min_inertia_eigenvalue)
    desired = controller.trajectory.evaluate(stage_times)
    for k_start in range(0, steps + 1, CHUNK_STEPS):
        status, k = _run_steps(
            k_start, min(k_start + CHUNK_STEPS, steps + 1), dt, state, desired, plant, law,
            controller.adaptive, out["q"], out["qd"], out["tensions"], out["clamped"],
            out["feasible"], out["estimate"],
        )
        if status != OK:
            raise SimulationDiverged(times[k], status)
        if progress is not None:
            progress(min(1.0, k / steps))
