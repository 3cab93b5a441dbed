"""Trajectory-tracking controllers, written from docs/model.md (not the equations as printed).

Each controller is usable in any control loop: tell it the time and the measured state
and it returns cable tensions; adaptive ones keep their own parameter estimate ρ̂ and
update it from the measured acceleration::

    command = controller.command(t, q, qd)        # tensions for the cables
    ...apply command.tensions, measure qdd...
    controller.update(t, q, qd, qdd, dt)          # ρ̂ += dt · ρ̂̇, then projection

The laws (q̃ = q − q_d, all gain matrices diagonal):

* inverse dynamics (eq. 19 corrected): K u = M̂ v + ĉ + ĝ = Y(q, q̇, v) ρ̂ with
  v = q̈_d − K_D q̃̇ − K_P q̃; the error obeys q̃̈ + K_D q̃̇ + K_P q̃ = 0 when ρ̂ = ρ;
* the paper's adaptive law (eqs. 23-30 corrected): the same control, and
  ρ̂̇ = −Γ⁻¹ Φᵀ Bᵀ P_L ξ with Φ = M̂⁻¹ Y(q, q̇, q̈) (measured q̈), ξ = [q̃; q̃̇] and
  P_L the solution of Aᵀ P_L + P_L A = −Q;
* Slotine-Li: q̇_r = q̇_d − Λ q̃, s = q̃̇ + Λ q̃, K u = Y(q, q̇, q̇_r, q̈_r) ρ̂ − K_D s and
  ρ̂̇ = −Γ⁻¹ Yᵀ s, which needs the skew-consistent Coriolis matrix.

Adaptive estimates are kept in the set m̂ ≥ m_min, eig(Î) ≥ λ_min (parameter projection),
so M̂ stays invertible. Tensions come from the robot's tension distribution (the exact
solve for 6 cables); a negative tension is reported in the command, never dropped.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from cablesim import checks
from cablesim.config import ControlGains, check_gains
from cablesim.parameters import inertia_matrix
from cablesim.robot import CableRobot
from cablesim.tensions import distribute_tensions
from cablesim.trajectories import Trajectory

CONTROLLERS = ("inverse-dynamics", "adaptive", "slotine-li")


@dataclass(frozen=True)
class Command:
    """What a controller asks of the cables at one instant."""

    tensions: np.ndarray  # (n,) N; for 6 cables the exact solve, negative if a cable would push
    wrench: np.ndarray  # (6,) the generalised wrench K u the law asked for
    feasible: bool  # every tension within the robot's limits and K u = wrench

    @property
    def negative_cables(self) -> np.ndarray:
        """Indices of cables asked to push."""
        return np.flatnonzero(self.tensions < 0)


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
    make the error dynamics stable (then no such P_L exists)."""
    a = check_error_dynamics(kp, kd)
    q_diag = checks.finite_array("lyapunov_q", q_diagonal)
    if q_diag.shape != (len(a),) or np.any(q_diag <= 0):
        raise ValueError(f"lyapunov_q must be {len(a)} positive numbers (Q = diag), "
                         f"got {checks.short(q_diagonal)}")
    with warnings.catch_warnings():  # scipy warns, then perturbs, when A is nearly marginal
        warnings.simplefilter("error", RuntimeWarning)
        try:
            with np.errstate(over="raise", invalid="raise"):
                p = scipy.linalg.solve_continuous_lyapunov(a.T, -np.diag(q_diag))
        except (RuntimeWarning, FloatingPointError, np.linalg.LinAlgError) as error:
            raise ValueError(f"gains kp, kd and lyapunov_q give no usable solution P_L of "
                             f"Aᵀ P_L + P_L A = −Q ({error}); keep kd and kp within a few decades of "
                             "each other") from None
    return 0.5 * (p + p.T)


def project_estimate(estimate: np.ndarray, min_mass: float, min_inertia_eigenvalue: float) -> np.ndarray:
    """The nearest ρ̂ (Frobenius norm on Î) with m̂ ≥ min_mass and eig(Î) ≥ min_inertia_eigenvalue."""
    projected = estimate.copy()
    projected[0] = max(estimate[0], min_mass)
    values, vectors = np.linalg.eigh(inertia_matrix(estimate))
    if values[0] < min_inertia_eigenvalue:
        inertia = (vectors * np.maximum(values, min_inertia_eigenvalue)) @ vectors.T
        projected[1:4] = np.diag(inertia)
        projected[4:7] = inertia[0, 1], inertia[0, 2], inertia[1, 2]
    return projected


class Controller:
    """Common machinery: desired motion, estimate, tension distribution."""

    name = "controller"
    adaptive = False

    def __init__(
        self, robot: CableRobot, trajectory: Trajectory, estimate: ArrayLike, gains: ControlGains
    ) -> None:
        if not isinstance(robot, CableRobot):
            raise TypeError(f"robot must be a CableRobot, got {checks.short(robot)}")
        if not isinstance(trajectory, Trajectory):
            raise TypeError(f"trajectory must be a Trajectory, got {checks.short(trajectory)}")
        check_gains("gains", gains)
        self.robot = robot
        self.trajectory = trajectory
        self.gains = gains
        # A positive mass always; an adaptive law projects Î into eig(Î) ≥ λ_min, any other
        # law needs Î positive definite for M̂ to be invertible. Neither needs a rigid body
        # (Table 2 is none).
        rho = checks.params("estimate", estimate, robot.model.size)
        mass = robot.model.mass_index
        checks.in_range(f"estimate[{mass}] (mass m̂)", rho[mass], 0.0, checks.MAX_MASS_KG, open_low=True,
                        unit="kg")
        if self.adaptive and robot.model.first_moment_index is not None:
            raise ValueError(
                f"the {self.name} law adapts the 7 parameters of a platform posed at its centre of "
                f"mass; {robot.name!r} has its centre of mass at {robot.center_of_mass.tolist()} m "
                "from its reference point (10 parameters): use inverse-dynamics")
        if self.adaptive:
            self.estimate = project_estimate(rho, gains.min_mass, gains.min_inertia_eigenvalue)
        else:
            self.estimate = checks.platform("estimate", rho, body=False).copy()
        self._prepare()

    def _prepare(self) -> None:
        """Check the gains for this law and precompute what it needs from them."""

    def _estimate(self, estimate: ArrayLike | None) -> np.ndarray:
        return self.estimate if estimate is None else checks.params("estimate", estimate)

    def wrench(self, t: float, q: np.ndarray, qd: np.ndarray, estimate: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def estimate_rate(
        self, t: float, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, estimate: np.ndarray
    ) -> np.ndarray:
        """ρ̂̇ at this state; zero for a controller that does not adapt."""
        return np.zeros_like(estimate)

    def command(
        self, t: float, q: ArrayLike, qd: ArrayLike, estimate: ArrayLike | None = None
    ) -> Command:
        """Tensions for the measured state (q, q̇) at time t, with ρ̂ = ``estimate``
        (default: the controller's own)."""
        t = checks.finite_scalar("t", t)
        q = checks.vector("q", q, 6, "the measured pose")
        qd = checks.vector("qd", qd, 6, "the measured velocity")
        wrench = self.wrench(t, q, qd, self._estimate(estimate))
        robot = self.robot
        structure = robot.structure_matrix(q)
        if robot.tension_method == "exact":
            # The solve as it is: a negative tension is a cable asked to push, for the
            # plant (or the user) to see, not something to clip away here.
            try:
                tensions = np.linalg.solve(structure, wrench)
            except np.linalg.LinAlgError:  # still a LinAlgError (the engines catch it), now in words
                raise np.linalg.LinAlgError(
                    f"the structure matrix is singular at q = {np.round(q, 6).tolist()}: the cables "
                    "cannot produce every wrench there") from None
            within = np.all(tensions >= robot.tension_min) and np.all(tensions <= robot.tension_max)
            return Command(tensions, wrench, bool(within))
        result = distribute_tensions(
            structure, wrench, robot.tension_min, robot.tension_max, method=robot.tension_method
        )
        return Command(result.tensions, wrench, bool(result.feasible))

    def update(self, t: float, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, dt: float) -> None:
        """Advance the own estimate by dt with the measured acceleration (explicit Euler),
        then project it back into the admissible set."""
        t = checks.finite_scalar("t", t)
        q = checks.vector("q", q, 6, "the measured pose")
        qd = checks.vector("qd", qd, 6, "the measured velocity")
        qdd = checks.vector("qdd", qdd, 6, "the measured acceleration")
        dt = checks.finite_scalar("dt", dt)
        if dt <= 0:
            raise ValueError(f"dt must be a positive time step (s), got {dt}")
        if not self.adaptive:
            return
        advanced = self.estimate + dt * self.estimate_rate(t, q, qd, qdd, self.estimate)
        if not np.all(np.isfinite(advanced)):
            raise ValueError(f"t, q, qd, qdd and dt drive the estimate out of the finite range: "
                             f"{advanced.tolist()}; the estimate is unchanged")
        self.estimate = self.project(advanced)

    def project(self, estimate: np.ndarray) -> np.ndarray:
        return project_estimate(estimate, self.gains.min_mass, self.gains.min_inertia_eigenvalue)

    def _errors(self, t: float, q: np.ndarray, qd: np.ndarray):
        q_d, qd_d, qdd_d = self.trajectory.evaluate(t)
        return q - q_d, qd - qd_d, qdd_d


class InverseDynamicsController(Controller):
    """Computed torque with a fixed parameter estimate (eq. 19 corrected)."""

    name = "inverse-dynamics"

    def _prepare(self) -> None:
        check_error_dynamics(self.gains.kp, self.gains.kd)

    def wrench(self, t: float, q: np.ndarray, qd: np.ndarray, estimate: np.ndarray) -> np.ndarray:
        error, error_rate, qdd_d = self._errors(t, q, qd)
        v = qdd_d - self.gains.kd * error_rate - self.gains.kp * error
        return self.robot.regressor(q, qd, v) @ estimate


class AdaptiveController(InverseDynamicsController):
    """The paper's adaptive law (eqs. 23-30 corrected) with parameter projection."""

    name = "adaptive"
    adaptive = True

    def _prepare(self) -> None:
        self.lyapunov = lyapunov_matrix(self.gains.kp, self.gains.kd, self.gains.lyapunov_q)
        self._bt_p = self.lyapunov[6:, :]  # Bᵀ P_L with B = [0; I]

    def estimate_rate(
        self, t: float, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, estimate: np.ndarray
    ) -> np.ndarray:
        error, error_rate, _ = self._errors(t, q, qd)
        phi = np.linalg.solve(self.robot.mass_matrix(q, estimate), self.robot.regressor(q, qd, qdd))
        return -(self.gains.gamma_inv * (phi.T @ (self._bt_p @ np.concatenate([error, error_rate]))))


class SlotineLiController(Controller):
    """Slotine-Li adaptive control with the skew-consistent Coriolis matrix."""

    name = "slotine-li"
    adaptive = True

    def _prepare(self) -> None:
        for field in ("slotine_lambda", "slotine_kd"):
            values = np.asarray(getattr(self.gains, field))
            if values.shape != (6,) or np.any(values <= 0):
                raise ValueError(
                    f"{field} must be 6 positive numbers for the sliding surface to be stable, "
                    f"got {values.tolist()}"
                )

    def _reference(self, t: float, q: np.ndarray, qd: np.ndarray):
        q_d, qd_d, qdd_d = self.trajectory.evaluate(t)
        lam = self.gains.slotine_lambda
        error, error_rate = q - q_d, qd - qd_d
        return qd_d - lam * error, qdd_d - lam * error_rate, error_rate + lam * error

    def wrench(self, t: float, q: np.ndarray, qd: np.ndarray, estimate: np.ndarray) -> np.ndarray:
        qd_ref, qdd_ref, sliding = self._reference(t, q, qd)
        y = self.robot.slotine_li_regressor(q, qd, qd_ref, qdd_ref)
        return y @ estimate - self.gains.slotine_kd * sliding

    def estimate_rate(
        self, t: float, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, estimate: np.ndarray
    ) -> np.ndarray:
        qd_ref, qdd_ref, sliding = self._reference(t, q, qd)
        y = self.robot.slotine_li_regressor(q, qd, qd_ref, qdd_ref)
        return -(self.gains.gamma_inv * (y.T @ sliding))


_CLASSES: dict[str, type[Controller]] = {
    c.name: c for c in (InverseDynamicsController, AdaptiveController, SlotineLiController)
}


def make_controller(
    name: str, robot: CableRobot, trajectory: Trajectory, estimate: ArrayLike, gains: ControlGains
) -> Controller:
    """A controller by its command-line name: inverse-dynamics, adaptive or slotine-li."""
    if not isinstance(name, str) or name not in _CLASSES:
        raise ValueError(f"unknown controller {checks.short(name)}; name must be one of "
                         f"{', '.join(CONTROLLERS)}")
    return _CLASSES[name](robot, trajectory, estimate, gains)
