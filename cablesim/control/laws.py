"""Trajectory-tracking controllers, written from docs/model.md (not the equations as printed).

Each controller is usable in any control loop: tell it the time and the measured state
and it returns cable tensions; adaptive ones keep their own parameter estimate ρ̂ and
update it from the measured acceleration::

    command = controller.command(t, q, qd)        # tensions for the cables
    ...apply command.tensions, measure qdd...
    controller.update(t, q, qd, qdd, dt)          # ρ̂ ← Π(ρ̂ + dt · ρ̂̇): one controller period

The laws (q̃ = q − q_d, all gain matrices diagonal):

* inverse dynamics (eq. 19 corrected): K u = M̂ v + ĉ + ĝ = Y(q, q̇, v) ρ̂ with
  v = q̈_d − K_D q̃̇ − K_P q̃; the error obeys q̃̈ + K_D q̃̇ + K_P q̃ = 0 when ρ̂ = ρ;
* the paper's adaptive law (eqs. 23-30 corrected): the same control, and
  ρ̂̇ = −Γ⁻¹ Φᵀ Bᵀ P_L ξ with Φ = M̂⁻¹ Y(q, q̇, q̈) (measured q̈), ξ = [q̃; q̃̇] and
  P_L the solution of Aᵀ P_L + P_L A = −Q;
* Slotine-Li: q̇_r = q̇_d − Λ q̃, s = q̃̇ + Λ q̃, K u = Y(q, q̇, q̇_r, q̈_r) ρ̂ − K_D s and
  ρ̂̇ = −Γ⁻¹ Yᵀ s, which needs the skew-consistent Coriolis matrix.

Adaptive estimates are kept in a set of physically consistent platforms (parameter
projection, :func:`project_estimate`), so M̂ stays invertible: m̂ ≥ m_min and eig(Î) ≥ λ_min
for the 7 parameters of a platform posed at its centre of mass; for the 10 of one posed at
a reference point off it (m, m·c, Ī about the point), the pseudo-inertia matrix, scaled to
one unit, with eigenvalues ≥ λ_min, which implies m̂ ≥ m_min. Tensions come from the
robot's tension distribution (the exact solve for 6 cables); a negative tension is
reported in the command, never dropped.

The laws, the distribution and the projection are the C code of ``cablesim/native/csrc`` (built
on first use, see :mod:`cablesim.native.compiled`): the same functions the simulator runs, so a
controller gives the same tensions in a user's loop as in :func:`cablesim.sim.simulator.simulate`.
ρ̂ has one evolution, ρ̂̇ above: a controller that runs every dt (``rate_hz`` = 1/dt, or a
user's loop calling :meth:`Controller.update`) advances it by ρ̂ ← Π(ρ̂ + dt ρ̂̇), the
sampled law; the simulator's default controller, evaluated at every RK stage, integrates it
with the state by RK4, the limit dt → 0 of the same law.
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from cablesim import checks
from cablesim.control.gains import ControlGains, check_gains
from cablesim.control.stability import check_error_dynamics, lyapunov_matrix
from cablesim.failures import FAILURES, NOT_FINITE, OK
from cablesim.model import parameters
from cablesim.model.robot import CableRobot
from cablesim.model.trajectories import Trajectory
from cablesim.native import closed_loop

CONTROLLERS = tuple(closed_loop.LAWS)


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


def project_estimate(estimate: ArrayLike, min_mass: float, min_inertia_eigenvalue: float) -> np.ndarray:
    """The nearest admissible ρ̂ of the adaptive laws.

    ρ₇ = [m, Ixx, Iyy, Izz, Ixy, Ixz, Iyz]: m̂ ≥ min_mass and eig(Î) ≥ min_inertia_eigenvalue,
    nearest in the Frobenius norm of Î. ρ₁₀ = [m, m·cx, m·cy, m·cz, Ixx, ..., Iyz] about a
    reference point: the pseudo-inertia matrix J = [[Σ, h], [hᵀ, m]] (Σ = ½ tr(Ī) I₃ − Ī,
    h = m·c) with its last row and column scaled by L = √(min_inertia_eigenvalue/min_mass)
    has every eigenvalue ≥ min_inertia_eigenvalue, nearest in the Frobenius norm of the
    scaled J (its eigenvalues clipped). That set is convex, implies m̂ ≥ min_mass and holds
    only physically consistent platforms (Σ̂ about the centre of mass ⪰ λ_min I, hence the
    triangle inequalities); docs/model.md.
    """
    bounds = (("min_mass", min_mass, checks.MAX_MASS_KG, "kg"),
              ("min_inertia_eigenvalue", min_inertia_eigenvalue, checks.MAX_INERTIA_KG_M2, "kg·m²"))
    for name, value, high, unit in bounds:
        checks.in_range(name, checks.finite_scalar(name, value), 0.0, high, open_low=True, unit=unit)
    projected = parameters.check_params("estimate", estimate).copy()  # ρ₇ or ρ₁₀, for C to overwrite
    law = closed_loop.Law()
    law.n_params = projected.size
    law.min_mass, law.min_inertia_eigenvalue = float(min_mass), float(min_inertia_eigenvalue)
    closed_loop.lib().cs_project(ctypes.byref(law), projected.ctypes.data)
    return projected


def _acceleration(qdd: ArrayLike) -> np.ndarray:
    return np.ascontiguousarray(checks.vector("qdd", qdd, 6, "the measured acceleration"))


class ControllerError(ValueError):
    """A law could not be evaluated at the state given (a singular matrix, a non-finite value)."""


class Controller:
    """Common machinery: desired motion, estimate, the law's C struct.

    Args:
        robot: the controller's own model of the robot (geometry, tension limits and
            distribution); the plant it drives may differ (:class:`cablesim.loop.ModelError`).
        trajectory: the desired motion.
        estimate: ρ̂ at the start.
        gains: the gains of the laws.
        rate_hz: the rate the controller runs at in a simulation (zero-order hold between
            its samples); None evaluates it at every RK stage, the paper's loop.
    """

    name = "controller"
    adaptive = False

    def __init__(self, robot: CableRobot, trajectory: Trajectory, estimate: ArrayLike, gains: ControlGains,
                 rate_hz: float | None = None) -> None:
        if not isinstance(robot, CableRobot):
            raise TypeError(f"robot must be a CableRobot, got {checks.short(robot)}")
        if not isinstance(trajectory, Trajectory):
            raise TypeError(f"trajectory must be a Trajectory, got {checks.short(trajectory)}")
        check_gains("gains", gains)
        if self.adaptive and len(gains.gamma_inv) != robot.model.size:
            raise ValueError(
                f"gains.gamma_inv has {len(gains.gamma_inv)} adaptation rates, but robot {robot.name!r} "
                f"has the {robot.model.size} parameters [{', '.join(robot.model.names)}] of its "
                f"{robot.model.name} model: one rate per parameter (cablesim.control.gains.derive_gains "
                "makes "
                "them)")
        if rate_hz is not None and (isinstance(rate_hz, bool) or not isinstance(rate_hz, int | float)
                                    or not 0 < rate_hz < np.inf):
            raise ValueError(f"rate_hz must be a positive number of samples per second, or None; "
                             f"got {rate_hz!r}")
        self.robot = robot
        self.trajectory = trajectory
        self.gains = gains
        self.rate_hz = None if rate_hz is None else float(rate_hz)
        self._law = closed_loop.law(self.name, gains, self._prepare(), robot.model.size)
        self._model = closed_loop.robot(robot)
        # A positive mass always; an adaptive law projects Î into eig(Î) ≥ λ_min, any other
        # law needs Î positive definite for M̂ to be invertible. Neither needs a rigid body
        # (Table 2 is none).
        rho = parameters.check_params("estimate", estimate, robot.model.size).copy()
        mass = robot.model.mass_index
        checks.in_range(f"estimate[{mass}] (mass m̂)", rho[mass], 0.0, checks.MAX_MASS_KG, open_low=True,
                        unit="kg")
        self.estimate = (self.project(rho) if self.adaptive
                         else parameters.check_platform("estimate", rho, body=False))

    def _prepare(self) -> np.ndarray | None:
        """Check the gains for this law; Bᵀ P_L for the paper's law."""
        return None

    # ------------------------------------------------------------- the C calls
    def _inputs(self, t: float, q: ArrayLike, qd: ArrayLike) -> tuple[np.ndarray, tuple]:
        """[q, q̇, q_d, q̇_d, q̈_d] in one array, and the C arguments (law, model, then
        pointers to q, q̇ and the desired motion) that refer to it."""
        desired = np.concatenate(self.trajectory.evaluate(checks.finite_scalar("t", t)))
        q = checks.vector("q", q, 6, "the measured pose")
        qd = checks.vector("qd", qd, 6, "the measured velocity")
        state = np.ascontiguousarray(np.concatenate([q, qd, desired]))
        address = state.ctypes.data
        return state, (ctypes.byref(self._law), ctypes.byref(self._model.struct), address, address + 48,
                       address + 96)

    def _estimate(self, estimate: ArrayLike | None) -> np.ndarray:
        """A copy for C to read (and cs_update to overwrite): the own estimate or the one given."""
        return parameters.check_params("estimate", self.estimate if estimate is None else estimate,
                             self.robot.model.size).copy()

    def _status(self, status: int, t: float, state: np.ndarray, rho: np.ndarray,
                qdd: np.ndarray | None = None) -> None:
        """ControllerError naming the inputs unless the C call returned OK."""
        if status != OK:
            measured = f"q = {checks.short(state[:6].tolist())}, qd = {checks.short(state[6:12].tolist())}"
            if qdd is not None:
                measured += f", qdd = {checks.short(qdd.tolist())}"
            raise ControllerError(f"the {self.name} law cannot be evaluated at t = {t:g} s with {measured} "
                                  f"and estimate = {checks.short(rho.tolist())}: {FAILURES[status]}")

    def wrench(self, t: float, q: ArrayLike, qd: ArrayLike, estimate: ArrayLike | None = None) -> np.ndarray:
        """The generalised wrench K u the law asks for (6,)."""
        state, args = self._inputs(t, q, qd)
        rho, wrench = self._estimate(estimate), np.zeros(6)
        self._status(closed_loop.lib().cs_wrench(*args, rho.ctypes.data, wrench.ctypes.data), t, state, rho)
        return wrench

    def command(self, t: float, q: ArrayLike, qd: ArrayLike, estimate: ArrayLike | None = None) -> Command:
        """Tensions for the measured state (q, q̇) at time t, with ρ̂ = ``estimate``
        (default: the controller's own)."""
        state, args = self._inputs(t, q, qd)
        rho = self._estimate(estimate)
        tensions, wrench, feasible = np.zeros(self.robot.n_cables), np.zeros(6), ctypes.c_int64()
        self._status(closed_loop.lib().cs_command(*args, rho.ctypes.data, None, tensions.ctypes.data,
                                             wrench.ctypes.data, ctypes.addressof(feasible)), t, state, rho)
        return Command(tensions, wrench, bool(feasible.value))

    def estimate_rate(self, t: float, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike,
                      estimate: ArrayLike | None = None) -> np.ndarray:
        """ρ̂̇ at this state and measured acceleration; zero for a controller that does not adapt."""
        state, (law, model, q_p, qd_p, desired_p) = self._inputs(t, q, qd)
        acceleration = _acceleration(qdd)
        rho = self._estimate(estimate)
        rate = np.zeros_like(rho)
        self._status(closed_loop.lib().cs_estimate_rate(law, model, q_p, qd_p, acceleration.ctypes.data,
                                                        desired_p, rho.ctypes.data, rate.ctypes.data),
                     t, state, rho,
                     acceleration)
        return rate

    def update(self, t: float, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, dt: float) -> None:
        """Advance the own estimate over one controller period dt with the measured
        acceleration, ρ̂ ← Π(ρ̂ + dt ρ̂̇), the sampled law the simulator runs too."""
        state, (law, model, q_p, qd_p, desired_p) = self._inputs(t, q, qd)
        acceleration = _acceleration(qdd)
        dt = checks.finite_scalar("dt", dt)
        if dt <= 0:
            raise ValueError(f"dt must be a positive time step (s), got {dt}")
        if not self.adaptive:
            return
        rho, before = self._estimate(None), self.estimate
        status = closed_loop.lib().cs_update(law, model, q_p, qd_p, acceleration.ctypes.data, desired_p,
                                        rho.ctypes.data, dt)
        if status == NOT_FINITE:
            raise ValueError(f"t, q, qd, qdd and dt drive the estimate out of the finite range: "
                             f"{checks.short(rho.tolist())}; the estimate is unchanged")
        self._status(status, t, state, before, acceleration)
        self.estimate = rho

    def project(self, estimate: ArrayLike) -> np.ndarray:
        """The nearest admissible ρ̂ (see :func:`project_estimate`)."""
        projected = parameters.check_params("estimate", estimate, self.robot.model.size).copy()
        closed_loop.lib().cs_project(ctypes.byref(self._law), projected.ctypes.data)
        return projected


class InverseDynamicsController(Controller):
    """Computed torque with a fixed parameter estimate (eq. 19 corrected)."""

    name = "inverse-dynamics"

    def _prepare(self) -> np.ndarray | None:
        check_error_dynamics(self.gains.kp, self.gains.kd)
        return None


class AdaptiveController(Controller):
    """The paper's adaptive law (eqs. 23-30 corrected) with parameter projection."""

    name = "adaptive"
    adaptive = True

    def _prepare(self) -> np.ndarray | None:
        self.lyapunov = lyapunov_matrix(self.gains.kp, self.gains.kd, self.gains.lyapunov_q)
        return self.lyapunov[6:, :]  # Bᵀ P_L with B = [0; I]


class SlotineLiController(Controller):
    """Slotine-Li adaptive control with the skew-consistent Coriolis matrix."""

    name = "slotine-li"
    adaptive = True

    def _prepare(self) -> np.ndarray | None:
        for field in ("slotine_lambda", "slotine_kd"):
            values = np.asarray(getattr(self.gains, field))
            if values.shape != (6,) or np.any(values <= 0):
                raise ValueError(
                    f"{field} must be 6 positive numbers for the sliding surface to be stable, "
                    f"got {values.tolist()}"
                )
        return None


LAW_CLASSES: dict[str, type[Controller]] = {
    c.name: c for c in (InverseDynamicsController, AdaptiveController, SlotineLiController)
}


def make_controller(
    name: str, robot: CableRobot, trajectory: Trajectory, estimate: ArrayLike, gains: ControlGains,
    rate_hz: float | None = None,
) -> Controller:
    """A controller by its command-line name: inverse-dynamics, adaptive or slotine-li."""
    if not isinstance(name, str) or name not in LAW_CLASSES:
        raise ValueError(f"unknown controller {checks.short(name)}; name must be one of "
                         f"{', '.join(CONTROLLERS)}")
    return LAW_CLASSES[name](robot, trajectory, estimate, gains, rate_hz)


