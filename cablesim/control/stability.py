"""Stability of the loop a law closes: the error dynamics and their Lyapunov matrix, the
closed loop's modes, and the step size RK4 needs for them (:func:`check_step_size`
refuses a step that makes RK4 unstable on the fastest mode: the error loops, Slotine-Li's
sliding variable, and the adaptation loops with the excitation of the path, naming dt,
the mode and the gains behind it)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from cablesim import checks
from cablesim.model.parameters import ParameterModel

if TYPE_CHECKING:
    from cablesim.control.laws import Controller
    from cablesim.model.trajectories import Trajectory


# ------------------------------------------------------------------------ step size
# RK4 applied to ẋ = λx multiplies x by R(λ dt) each step.
def rk4_amplification(z: complex) -> complex:
    return 1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24


@dataclass(frozen=True)
class Mode:
    """An eigenvalue of the linearised closed loop and what sets it."""

    eigenvalue: complex  # 1/s
    origin: str

    def longest_step(self) -> float:
        """The largest dt with |R(λ dt)| ≤ 1 (bisection; RK4's region meets a ray into the
        left half-plane in one segment from the origin)."""
        lam = self.eigenvalue
        if lam.real > 0 or lam == 0:  # not damped by the loop: no step makes it decay
            return math.inf
        # an undamped oscillation (real part 0): RK4 keeps it bounded up to |λ dt| = 2√2
        low, high = 0.0, 3.0 / abs(lam)  # the region ends within |z| < 2.97
        for _ in range(60):
            middle = 0.5 * (low + high)
            stable = abs(rk4_amplification(lam * middle)) <= 1
            low, high = (middle, high) if stable else (low, middle)
        return low


NAMES = ("x", "y", "z", "θ1", "θ2", "θ3")


def closed_loop_modes(controller: Controller, trajectory: Trajectory) -> list[Mode]:
    """Eigenvalues of the controller's closed loop on the true platform tracking
    ``trajectory``, linearised at its start: each degree of freedom's error loop (for
    inverse dynamics and the paper's law with its gains scaled by M̂/M of the controller's
    estimate), Slotine-Li's sliding surface and sliding variable, and, for the adaptive
    laws, each loop with its parameter estimate adapting (frozen coefficients: the mass
    excited by gravity plus the path's largest vertical acceleration, Ixx, Iyy, Izz by its
    largest angular acceleration about x, y, z, about the true parameters)."""
    robot, gains = controller.robot, controller.gains
    q0, _, _ = trajectory.evaluate(0.0)
    _, _, qdd = trajectory.evaluate(np.linspace(0.0, trajectory.duration, 201))
    excitation = np.max(np.abs(qdd), axis=0)
    excitation[:3] += robot.gravity
    mass_matrix = robot.mass_matrix(q0)
    m_d = np.diag(mass_matrix)
    modes: list[Mode] = []

    def add(matrix: np.ndarray, origin: str) -> None:
        modes.extend(Mode(complex(v), origin) for v in np.linalg.eigvals(np.atleast_2d(matrix)))

    # The estimated parameter each degree of freedom excites most: m for z, Ixx, Iyy, Izz
    # (where the robot's parameter model keeps them).
    layout = robot.model
    assert isinstance(layout, ParameterModel)  # a controller's robot is 3R3T (Controller refuses others)
    adapting = {2: layout.mass_index, **{3 + k: layout.inertia_index[k][k] for k in range(3)}}
    if controller.name in ("inverse-dynamics", "adaptive"):
        ratio = np.diag(robot.mass_matrix(q0, controller.estimate)) / m_d
        for i, name in enumerate(NAMES):
            kp, kd = gains.kp[i], gains.kd[i]
            add(np.array([[0.0, 1.0], [-ratio[i] * kp, -ratio[i] * kd]]),
                f"error loop of {name} from kp[{i}] = {kp:.4g}, kd[{i}] = {kd:.4g}")
    if controller.name == "adaptive":
        p = controller.lyapunov  # type: ignore[attr-defined]
        for i, j in adapting.items():
            gamma, b = float(gains.gamma_inv[j]), excitation[i] / m_d[i]
            add(np.array([[0.0, 1.0, 0.0], [-gains.kp[i], -gains.kd[i], b],
                          [-gamma * b * p[i, 6 + i], -gamma * b * p[6 + i, 6 + i], 0.0]]),
                f"error loop of {NAMES[i]} with estimate {j} adapting, from gamma_inv[{j}] = "
                f"{gamma:.4g}, lyapunov_q[{i}] = {gains.lyapunov_q[i]:.4g}, lyapunov_q[{6 + i}] = "
                f"{gains.lyapunov_q[6 + i]:.4g} (excitation {excitation[i]:.3g})")
    if controller.name == "slotine-li":
        for i, name in enumerate(NAMES):
            lam = gains.slotine_lambda[i]
            add(np.array([-lam]), f"sliding surface of {name} from slotine_lambda[{i}] = {lam:.4g}")
        add(-np.linalg.solve(mass_matrix, np.diag(gains.slotine_kd)),
            f"sliding variable from slotine_kd = {[float(f'{v:.4g}') for v in gains.slotine_kd]} "
            "over the platform's mass matrix")
        for i, j in adapting.items():
            gamma, kd, a = float(gains.gamma_inv[j]), float(gains.slotine_kd[i]), excitation[i]
            add(np.array([[-gains.slotine_lambda[i], 1.0, 0.0], [0.0, -kd / m_d[i], a / m_d[i]],
                          [0.0, -gamma * a, 0.0]]),
                f"sliding variable of {NAMES[i]} with estimate {j} adapting, from gamma_inv[{j}] = "
                f"{gamma:.4g}, slotine_kd[{i}] = {kd:.4g} (excitation {a:.3g})")
    return modes


def check_step_size(controller: Controller, trajectory: Trajectory, dt: float) -> None:
    """ValueError if RK4 with step ``dt`` is unstable on a mode of the loop the controller
    closes tracking ``trajectory``."""
    modes = closed_loop_modes(controller, trajectory)
    if not modes:
        return
    worst = min(modes, key=Mode.longest_step)
    longest = worst.longest_step()
    if dt > longest:
        lam = worst.eigenvalue
        shown = f"{lam.real:.4g}" if abs(lam.imag) < 1e-9 * abs(lam) else f"{lam:.4g}"
        raise ValueError(
            f"dt = {dt:g} s is too long for RK4 on the fastest closed-loop mode of {controller.name} "
            f"on {controller.robot.name!r}: λ = {shown} 1/s, the {worst.origin}; RK4 is stable while "
            f"|1 + z + z²/2 + z³/6 + z⁴/24| ≤ 1 for z = λ·dt (|λ|·dt ≤ 2.79 for a real λ), so use "
            f"dt ≤ {longest:.3g} s or smaller gains"
        )


def error_dynamics_matrix(kp: np.ndarray, kd: np.ndarray) -> np.ndarray:
    """A of ξ̇ = A ξ, ξ = [q̃; q̃̇], for q̃̈ + K_D q̃̇ + K_P q̃ = 0 (eq. 29)."""
    n = len(kp)
    return np.block([[np.zeros((n, n)), np.eye(n)], [-np.diag(kp), -np.diag(kd)]])


def check_error_dynamics(kp: ArrayLike, kd: ArrayLike) -> np.ndarray:
    """A of the error dynamics, or ValueError if the gains do not make it stable."""
    kp, kd = checks.finite_array("kp", kp), checks.finite_array("kd", kd)
    if kp.ndim != 1 or kp.shape != kd.shape:
        raise ValueError(f"kp and kd must be vectors of one length, got shapes {kp.shape} and {kd.shape}")
    # Each axis is s² + kd s + kp: stable exactly when kp > 0 and kd > 0 (Routh-Hurwitz),
    # a test that, unlike the eigenvalues of A, does not round stiff gains (kd² ≫ kp) to 0.
    unstable = np.flatnonzero((kp <= 0) | (kd <= 0))
    if unstable.size:
        i = int(unstable[0])
        raise ValueError(
            f"gains kp[{i}] = {kp[i]:g}, kd[{i}] = {kd[i]:g} do not make q̃̈ + K_D q̃̇ + K_P q̃ = 0 "
            "stable, so the Lyapunov equation has no positive definite solution; use positive kp "
            "and kd"
        )
    return error_dynamics_matrix(kp, kd)


def lyapunov_matrix(kp: ArrayLike, kd: ArrayLike, q_diagonal: ArrayLike) -> np.ndarray:
    """P_L with Aᵀ P_L + P_L A = −Q, positive definite; ValueError if the gains do not
    make the error dynamics stable (then no such P_L exists).

    With diagonal K_P, K_D and Q the equation falls apart into one 2 × 2 equation per degree
    of freedom, [[0, 1], [−k, −d]]ᵀ P + P [[0, 1], [−k, −d]] = −diag(q₁, q₂), whose solution
    is p₁₂ = q₁/(2k), p₂₂ = (p₁₂ + q₂/2)/d, p₁₁ = d p₁₂ + k p₂₂ (a closed form: no general
    solver, and no SciPy to import for it)."""
    a = check_error_dynamics(kp, kd)
    n = len(a) // 2
    q_diag = checks.finite_array("lyapunov_q", q_diagonal)
    if q_diag.shape != (len(a),) or np.any(q_diag <= 0):
        raise ValueError(f"lyapunov_q must be {len(a)} positive numbers (Q = diag), "
                         f"got {checks.short(q_diagonal)}")
    k, d = -np.diag(a[n:, :n]), -np.diag(a[n:, n:])
    q1, q2 = q_diag[:n], q_diag[n:]
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow is refused below
        p12 = q1 / (2 * k)
        p22 = (p12 + q2 / 2) / d
        p11 = d * p12 + k * p22
        usable = np.all(np.isfinite([p11, p12, p22])) and np.all(p11 > 0) and np.all(p11 * p22 > p12**2)
    if not usable:
        raise ValueError("gains kp, kd and lyapunov_q give no usable solution P_L of Aᵀ P_L + P_L A = −Q "
                         "(it overflows or is not positive definite); keep kd and kp within a few decades "
                         "of each other")
    return np.block([[np.diag(p11), np.diag(p12)], [np.diag(p12), np.diag(p22)]])
