"""Trajectory-tracking controllers, written from docs/model.md (not the equations as printed).

Each controller is usable in any control loop: give it the measured state and the desired
motion ``desired = (q_d, q̇_d, q̈_d)``, three arrays of 6 (what ``trajectory.evaluate(t)``
returns), and it returns cable tensions; adaptive ones keep their own parameter estimate ρ̂
and update it from the measured acceleration. A controller holds no trajectory: the loop
that runs it decides what it tracks::

    desired = trajectory.evaluate(t)
    command = controller.command(q, qd, desired)        # tensions for the cables
    ...apply command.tensions, measure qdd...
    controller.update(q, qd, qdd, desired, dt)          # ρ̂ ← Π(ρ̂ + dt · ρ̂̇): one controller period

The laws (q̃ = q − q_d, all gain matrices diagonal):

* inverse dynamics (eq. 19 corrected): K u = M̂ v + ĉ + ĝ = Y(q, q̇, v) ρ̂ with
  v = q̈_d − K_D q̃̇ − K_P q̃; the error obeys q̃̈ + K_D q̃̇ + K_P q̃ = 0 when ρ̂ = ρ;
* the paper's adaptive law (eqs. 23-30 corrected): the same control, and
  ρ̂̇ = −Γ⁻¹ Φᵀ Bᵀ P_L ξ with Φ = M̂⁻¹ Y(q, q̇, q̈) (measured q̈), ξ = [q̃; q̃̇] and
  P_L the solution of Aᵀ P_L + P_L A = −Q;
* the cable-space PID (docs/cables.md), for winches that wind length only: the model's
  tensions of the desired motion (Y(q_d, q̇_d, q̈_d) ρ̂ distributed at q_d) as feed-forward,
  and a PID on each cable's length error e = l̂(q_d) − l̂(q) in the commanded wound lengths
  (:class:`PidController`, gains :class:`cablesim.control.gains.PidGains`);
* model predictive control (:class:`MpcController`, docs/model.md): each control period a
  QP over a horizon of N periods in the tensions u_0..u_{N−1}, bounded by the robot's
  limits, on the residual of inverse dynamics' error dynamics predicted along the desired
  path, with the tensions' null-space part aimed where the distribution aims: inverse
  dynamics' command whenever no bound is active (gains :class:`cablesim.control.gains.MpcGains`);
* Slotine-Li: q̇_r = q̇_d − Λ q̃, s = q̃̇ + Λ q̃, K u = Y(q, q̇, q̇_r, q̈_r) ρ̂ − K_D s and
  ρ̂̇ = −Γ⁻¹ Yᵀ s, which needs the skew-consistent Coriolis matrix; with composite
  adaptation (gains.adaptation.composite) ρ̂̇ = −Γ⁻¹ (Yᵀ s + Wᵀ R (W ρ̂ − τ_f)), the
  prediction error of the model filtered without q̈ (docs/model.md).

Adaptive estimates are kept in a set of physically consistent platforms (parameter
projection, :func:`project_estimate`), so M̂ stays invertible: m̂ ≥ m_min and eig(Î) ≥ λ_min
for the 7 parameters of a platform posed at its centre of mass; for the 10 of one posed at
a reference point off it (m, m·c, Ī about the point), the pseudo-inertia matrix, scaled to
one unit, with eigenvalues ≥ λ_min, which implies m̂ ≥ m_min. Tensions come from the
robot's tension distribution (the exact solve for 6 cables); a negative tension is
reported in the command, never dropped.

The laws, the distribution and the projection are the C code of ``cablesim/native/csrc``
(built on first use, called through :mod:`cablesim.native.calls`): the same functions the
simulator runs, so a controller gives the same tensions in a user's loop as in
:func:`cablesim.sim.simulator.simulate`. ρ̂ has one evolution, ρ̂̇ above: a controller that
runs every dt (``rate_hz`` = 1/dt, or a user's loop calling :meth:`Controller.update`)
advances it by ρ̂ ← Π(ρ̂ + dt ρ̂̇), the sampled law; the simulator's default controller,
evaluated at every RK stage, integrates it with the state by RK4, the limit dt → 0 of the
same law.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from cablesim import checks
from cablesim.control.gains import ControlGains, check_gains
from cablesim.control.stability import check_error_dynamics, lyapunov_matrix
from cablesim.failures import FAILURES, NOT_FINITE, OK
from cablesim.model import parameters
from cablesim.model.patterns import require_spatial
from cablesim.model.robot import CableRobot
from cablesim.native import calls, structs

CONTROLLERS = tuple(structs.LAWS)
DESIRED = (("q_d", "the desired pose"), ("qd_d", "the desired velocity"),
           ("qdd_d", "the desired acceleration"))


@dataclass(frozen=True)
class Command:
    """What a controller asks of the cables at one instant."""

    tensions: np.ndarray  # (n,) N; for 6 cables the exact solve, negative if a cable would push
    wrench: np.ndarray  # (6,) the generalised wrench K u the law asked for
    feasible: bool  # every tension within the robot's limits and K u = wrench
    disturbance: np.ndarray | None = None  # (6,) d̂ of a disturbance observer, taken out of wrench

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
    return calls.project(parameters.check_params("estimate", estimate), min_mass, min_inertia_eigenvalue)


def desired_motion(desired: Sequence[ArrayLike]) -> np.ndarray:
    """[q_d, q̇_d, q̈_d] (18,) of ``desired`` = (q_d, q̇_d, q̈_d): three arrays of 6, as a
    tuple (``trajectory.evaluate(t)``), a list or one (3, 6) array."""
    if (isinstance(desired, str | bytes) or not isinstance(desired, Sequence | np.ndarray)
            or len(desired) != 3):
        raise ValueError("desired must be (q_d, qd_d, qdd_d), three arrays of 6 as trajectory.evaluate(t) "
                         f"returns them, got {checks.short(desired)}")
    return np.concatenate([checks.vector(f"desired[{i}] ({name})", part, 6, what)
                           for i, (part, (name, what)) in enumerate(zip(desired, DESIRED, strict=True))])


def _acceleration(qdd: ArrayLike) -> np.ndarray:
    return checks.vector("qdd", qdd, 6, "the measured acceleration")


class ControllerError(ValueError):
    """A law could not be evaluated at the state given (a singular matrix, a non-finite value)."""


class Controller:
    """Common machinery: estimate, gains, the law in C.

    Args:
        robot: the controller's own model of the robot (geometry, tension limits and
            distribution); the plant it drives may differ (:class:`cablesim.sim.plant.ModelError`).
        estimate: ρ̂ at the start.
        gains: the gains of the laws.
        rate_hz: the rate the controller runs at in a simulation (zero-order hold between
            its samples); None evaluates it at every RK stage, the paper's loop.
    """

    name = "controller"
    adaptive = False

    def __init__(self, robot: CableRobot, estimate: ArrayLike, gains: ControlGains,
                 rate_hz: float | None = None) -> None:
        if not isinstance(robot, CableRobot):
            raise TypeError(f"robot must be a CableRobot, got {checks.short(robot)}")
        # Every closed loop (simulate, sweeps, the stability check) has a controller.
        require_spatial(robot.pattern, "the closed loop (simulate, sweeps, export c)")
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
        self.gains = gains
        self.rate_hz = None if rate_hz is None else float(rate_hz)
        # the law in C on the controller's robot: what the calls below and the simulator run
        adaptation = gains.adaptation
        if isinstance(adaptation.dead_zone, str):
            raise ValueError(f"gains.adaptation.dead_zone = {adaptation.dead_zone!r} is sized from a run's "
                             "sensors: cablesim.sim.scenario.controller_for does it for a robot file, or "
                             "give the zone as a number (cablesim.control.gains.dead_zone_for_noise)")
        self.composite = adaptation.composite and self.adaptive  # inverse dynamics does not adapt
        if self.composite:
            if self.name != "slotine-li":
                raise ValueError(f"gains.adaptation.composite = true is composite adaptation of Slotine-Li; "
                                 f"the {self.name} law has none: use slotine-li or composite = false")
            if self.rate_hz is not None:
                adaptation.check_rate(self.rate_hz)
        composite = ({"filter_bandwidth": adaptation.filter_bandwidth,
                      "prediction_gain": adaptation.prediction_gain} if self.composite else {})
        # the disturbance observer runs in the simulator's loop (and calls.Law's calls)
        self.observer = gains.observer
        if self.rate_hz is not None:
            self.observer.check_rate(self.rate_hz)
        self.law = calls.Law(self.name, robot, n_params=robot.model.size, kp=gains.kp, kd=gains.kd,
                             bt_p=self._prepare(), gamma_inv=gains.gamma_inv,
                             slotine_lambda=gains.slotine_lambda, slotine_kd=gains.slotine_kd,
                             min_mass=gains.min_mass, min_inertia_eigenvalue=gains.min_inertia_eigenvalue,
                             modification=adaptation.modification, leakage=adaptation.leakage,
                             dead_zone=adaptation.dead_zone, saturation=adaptation.saturation,
                             pid=self._pid(), mpc=self._mpc(), **composite,
                             observer_bandwidth=self.observer.bandwidth)
        # A positive mass always; an adaptive law projects Î into eig(Î) ≥ λ_min, any other
        # law needs Î positive definite for M̂ to be invertible. Neither needs a rigid body
        # (Table 2 is none).
        rho = parameters.check_params("estimate", estimate, robot.model.size).copy()
        mass = robot.model.mass_index
        checks.in_range(f"estimate[{mass}] (mass m̂)", rho[mass], 0.0, checks.MAX_MASS_KG, open_low=True,
                        unit="kg")
        self.estimate = (self.project(rho) if self.adaptive
                         else parameters.check_platform("estimate", rho, body=False))
        self.law.set_reference(self.estimate)  # ρ₀ of a leakage: the estimate the controller starts from

    def _prepare(self) -> np.ndarray | None:
        """Check the gains for this law; Bᵀ P_L for the paper's law."""
        return None

    def _pid(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
        """The PID law's gains per cable; None for the others."""
        return None

    def _mpc(self) -> tuple[int, tuple[float, ...], float] | None:
        """Model predictive control's (horizon, weights, null-space weight); None for the others."""
        return None

    def _inputs(self, q: ArrayLike, qd: ArrayLike, desired: Sequence[ArrayLike], estimate: ArrayLike | None
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """q, q̇, [q_d, q̇_d, q̈_d] and ρ̂ (the own estimate, or the one given), checked."""
        rho = self.estimate if estimate is None else estimate
        return (checks.vector("q", q, 6, "the measured pose"),
                checks.vector("qd", qd, 6, "the measured velocity"), desired_motion(desired),
                parameters.check_params("estimate", rho, self.robot.model.size))

    def _status(self, status: int, q: np.ndarray, qd: np.ndarray, desired: np.ndarray, rho: np.ndarray,
                qdd: np.ndarray | None = None) -> None:
        """ControllerError naming the inputs unless the C call returned OK."""
        if status != OK:
            measured = f"q = {checks.short(q.tolist())}, qd = {checks.short(qd.tolist())}"
            if qdd is not None:
                measured += f", qdd = {checks.short(qdd.tolist())}"
            raise ControllerError(f"the {self.name} law cannot be evaluated with {measured}, desired q_d = "
                                  f"{checks.short(desired[:6].tolist())} and estimate = "
                                  f"{checks.short(rho.tolist())}: {FAILURES[status]}")

    def wrench(self, q: ArrayLike, qd: ArrayLike, desired: Sequence[ArrayLike],
               estimate: ArrayLike | None = None) -> np.ndarray:
        """The generalised wrench K u (6,) the law asks for at the measured state (q, q̇) to
        follow ``desired`` = (q_d, q̇_d, q̈_d), with ρ̂ = ``estimate`` (default: the own)."""
        q, qd, motion, rho = self._inputs(q, qd, desired, estimate)
        status, wrench = self.law.wrench(q, qd, motion, rho)
        self._status(status, q, qd, motion, rho)
        return wrench

    def command(self, q: ArrayLike, qd: ArrayLike, desired: Sequence[ArrayLike],
                estimate: ArrayLike | None = None, *, dt: float | None = None) -> Command:
        """Tensions for the measured state (q, q̇) to follow ``desired`` = (q_d, q̇_d, q̈_d),
        with ρ̂ = ``estimate`` (default: the controller's own). A controller with a
        disturbance observer (gains.observer) is sampled: call it once per sample with the
        sample period ``dt`` (s), the same at every call, and hold the command until the
        next; the observer is advanced to this sample, its d̂ taken out of the law's wrench
        (``Command.disturbance``), and the command's tensions held in it, as the simulator
        does (ValueError without ``dt``)."""
        q, qd, motion, rho = self._inputs(q, qd, desired, estimate)
        disturbance = None
        if self.observer.on:
            if dt is None:
                raise ValueError("a controller with a disturbance observer (gains.observer) is sampled: "
                                 "pass the sample period, command(q, qd, desired, dt=...)")
            dt = checks.finite_scalar("dt", dt)
            if dt <= 0:
                raise ValueError(f"dt must be a positive sample period (s), got {dt}")
            status, disturbance = self.law.sample_disturbance(q, qd, rho, dt)
            self._status(status, q, qd, motion, rho)
        status, tensions, wrench, feasible = self.law.command(q, qd, motion, rho, disturbance)
        self._status(status, q, qd, motion, rho)
        if disturbance is not None:
            self._status(self.law.hold_disturbance(q, tensions), q, qd, motion, rho)
        return Command(tensions, wrench, feasible, disturbance)

    def estimate_rate(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, desired: Sequence[ArrayLike],
                      estimate: ArrayLike | None = None) -> np.ndarray:
        """ρ̂̇ at this state, measured acceleration and desired motion; zero for a controller
        that does not adapt. Composite adaptation adds the prediction error of its filters
        as they stand (advanced by :meth:`update`; zero before two samples)."""
        q, qd, motion, rho = self._inputs(q, qd, desired, estimate)
        acceleration = _acceleration(qdd)
        status, rate = self.law.estimate_rate(q, qd, acceleration, motion, rho)
        self._status(status, q, qd, motion, rho, acceleration)
        return rate

    def estimate_rate_unrealised(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike,
                                 desired: Sequence[ArrayLike], tensions: ArrayLike,
                                 estimate: ArrayLike | None = None) -> np.ndarray:
        """ρ̂̇ after a command ``tensions`` (n,) that the cables did not realise: zero unless
        gains.adaptation.saturation is "deficit", which removes the error of the wrench
        deficit w − K clip(tensions) from the law's error (docs/model.md)."""
        q, qd, motion, rho = self._inputs(q, qd, desired, estimate)
        acceleration = _acceleration(qdd)
        u = checks.vector("tensions", tensions, self.robot.n_cables, "the command's tensions")
        status, rate = self.law.estimate_rate_unrealised(q, qd, acceleration, motion, rho, u)
        self._status(status, q, qd, motion, rho, acceleration)
        return rate

    def update(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, desired: Sequence[ArrayLike],
               dt: float, unrealised: ArrayLike | None = None, tensions: ArrayLike | None = None) -> None:
        """Advance the own estimate over one controller period dt with the measured
        acceleration, ρ̂ ← Π(ρ̂ + dt ρ̂̇), the sampled law the simulator runs too. After a
        command the cables did not realise (not ``feasible``, or clipped by a winch) pass
        its tensions as ``unrealised``: the estimate is then left alone, or with
        gains.adaptation.saturation = "deficit" adapted with the deficit's error removed,
        as the simulator does. Composite adaptation (gains.adaptation.composite) first
        advances its filters to this sample, so it needs the command's ``tensions`` (or
        ``unrealised``) at every sample, realised or not, and the same dt each time (the
        filters' period); ValueError without them. With a disturbance observer
        (gains.observer) a realised command adapts with its d̂ taken out as a wrench deficit
        (docs/model.md), so its ``tensions`` are needed too."""
        q, qd, motion, rho = self._inputs(q, qd, desired, None)
        acceleration = _acceleration(qdd)
        dt = checks.finite_scalar("dt", dt)
        if dt <= 0:
            raise ValueError(f"dt must be a positive time step (s), got {dt}")
        if unrealised is not None:
            unrealised = checks.vector("unrealised", unrealised, self.robot.n_cables,
                                       "the command's tensions")
        if not self.adaptive:
            return
        held = unrealised if tensions is None else checks.vector(
            "tensions", tensions, self.robot.n_cables, "the command's tensions")
        if (self.composite or self.observer.on) and held is None:
            what = "composite adaptation filters" if self.composite else "the observer's d̂ is a deficit of"
            raise ValueError(f"{what} the wrench of the command held from this sample: pass its "
                             "tensions (tensions=command.tensions, or unrealised=)")
        if self.composite and held is not None:
            status = self.law.sample_filter(q, qd, held, dt)
            self._status(status, q, qd, motion, rho, acceleration)
        if self.observer.on and unrealised is not None and self.gains.adaptation.saturation != "deficit":
            return  # frozen, as in the simulator: the C update would take the deficit form
        # With an observer a realised command adapts with d̂, its compensation, as its deficit.
        deficit = held if self.observer.on and unrealised is None else unrealised
        status, updated = self.law.update(q, qd, acceleration, motion, rho, dt, deficit)
        if status == NOT_FINITE:
            raise ValueError(f"q, qd, qdd, desired and dt drive the estimate out of the finite range: "
                             f"{checks.short(updated.tolist())}; the estimate is unchanged")
        self._status(status, q, qd, motion, rho, acceleration)
        self.estimate = updated

    def project(self, estimate: ArrayLike) -> np.ndarray:
        """The nearest admissible ρ̂ (see :func:`project_estimate`)."""
        return self.law.project(parameters.check_params("estimate", estimate, self.robot.model.size))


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


class PidController(Controller):
    """The controller most labs run on winches that wind length: a PID on each cable's length
    error e = l̂(q_d) − l̂(q) (the controller's robot at the desired and the measured pose)
    in the commanded wound length, with the model's tensions of the desired motion as
    feed-forward (:meth:`command`: Y(q_d, q̇_d, q̈_d) ρ̂ distributed at q_d, the same tensions
    whatever the measured state) and elastic compensation of the wound length
    (:meth:`wound_lengths`, cs_pid_lengths; gains :class:`cablesim.control.gains.PidGains`).
    At every RK stage (``rate_hz`` None) its integrals ∫e are states of the loop; sampled at
    ``rate_hz`` it holds the lengths of each sample over its period T (zero-order hold, like
    the other sampled laws) and advances ∫e ← ∫e + T d/dt ∫e after it. It runs only on
    winches that wind length; a tension source has no length to command, and
    :func:`cablesim.sim.simulator.simulate` refuses the pair by name."""

    name = "pid"

    def _pid(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
        return self.gains.pid.per_cable(self.robot.n_cables)

    def wound_lengths(self, q: ArrayLike, qd: ArrayLike, desired: Sequence[ArrayLike], integral: ArrayLike,
                      tensions: ArrayLike, compensation: ArrayLike | None = None
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(L0_c, L̇0_c, d/dt ∫e), each (n,): the wound lengths and rates to command at the
        measured state (q, q̇) for ``desired`` = (q_d, q̇_d, q̈_d), with the integrals ∫e
        (n,) of the loop, the feed-forward ``tensions`` (n, as saturated by the winches) and
        the cables' EA_c (n, N) of the compensation (None: none); d/dt ∫e is e, or 0 where
        anti-windup holds ∫e (PidGains)."""
        q, qd, motion, _ = self._inputs(q, qd, desired, None)
        n = self.robot.n_cables
        held = checks.vector("integral", integral, n, "the integrals of the length errors")
        u = checks.vector("tensions", tensions, n, "the feed-forward tensions")
        ea = None if compensation is None else checks.in_range(
            "compensation", checks.vector("compensation", compensation, n, "the cables' EA"), 0.0, np.inf,
            open_low=True, unit="N")
        status, target, rate, integral_rate = self.law.pid_lengths(q, qd, motion, held, ea, u)
        self._status(status, q, qd, motion, self.estimate)
        return target, rate, integral_rate


class MpcController(Controller):
    """Model predictive control with the tension limits as constraints (docs/model.md): each
    control period of T = 1/``rate_hz`` a QP over the next N periods (``gains.mpc``) in the
    tensions u_0..u_{N−1} within the robot's limits (the floor included), the model linearised
    about the desired path (M̂, ĥ = c + g and K at the measured state for the first period, at
    the desired poses after), the cost the residual of inverse dynamics' error dynamics
    q̃̈ + K_D q̃̇ + K_P q̃ integrated over the horizon plus a small weight on the tensions'
    null-space part. With no bound active over the horizon its command is inverse dynamics'
    (the same kp, kd and distribution target: the middle of the limits, 0 under
    "min-2-norm"), by construction and to rounding; with bounds active it gives what the
    cables can, weighing what each period's shortfall does to the error after it. It is
    sampled only (a QP per control period, the horizon's step): ``rate_hz`` is required; no
    disturbance observer. The QP (cs_boxqp) is warm-started from
    the last period's plan; if it fails, the command is inverse dynamics' clipped into the
    limits (counted by the simulator as ``qp_fallbacks``)."""

    name = "mpc"

    def _prepare(self) -> np.ndarray | None:
        check_error_dynamics(self.gains.kp, self.gains.kd)
        problem = self.gains.mpc.run_problem(self.robot.n_cables, self.rate_hz, self.gains.observer)
        if problem:
            raise ValueError(problem)
        return None

    def _mpc(self) -> tuple[int, tuple[float, ...], float] | None:
        mpc = self.gains.mpc
        return mpc.horizon, mpc.weights, mpc.null_space_weight

    @property
    def period(self) -> float:
        """T, the control period and the horizon's step (s)."""
        assert self.rate_hz is not None  # _prepare refuses a law without
        return 1.0 / self.rate_hz

    def horizon_times(self, t: float) -> np.ndarray:
        """The times t + j T, j = 0..N−1, at which :meth:`command` takes the desired motion."""
        return float(t) + self.period * np.arange(self.gains.mpc.horizon)

    def command(self, q: ArrayLike, qd: ArrayLike, desired: Sequence[ArrayLike],
                estimate: ArrayLike | None = None, *, dt: float | None = None) -> Command:
        """Tensions for the measured state (q, q̇) to follow ``desired`` = (q_d, q̇_d, q̈_d) over
        the horizon: three arrays (N, 6) at :meth:`horizon_times` (``trajectory.evaluate(
        controller.horizon_times(t))``), once per control period (``dt``, if given, must be
        it: the horizon's step). ``wrench`` is inverse dynamics' at (q, q̇), ``feasible``
        whether the tensions give it. The plan warm-starts the next call."""
        if dt is not None and checks.finite_scalar("dt", dt) != self.period:
            raise ValueError(f"dt = {dt:g} s is not the mpc law's control period 1/rate_hz = "
                             f"{self.period:g} s, the step of its horizon")
        horizon = self.gains.mpc.horizon
        if (isinstance(desired, str | bytes) or not isinstance(desired, Sequence | np.ndarray)
                or len(desired) != 3):
            raise ValueError("desired must be (q_d, qd_d, qdd_d) over the horizon, as "
                             "trajectory.evaluate(controller.horizon_times(t)) returns them")
        parts = []
        for part, (name, what) in zip(desired, DESIRED, strict=True):
            values = checks.finite_array(name, part)
            if values.shape != (horizon, 6):
                raise ValueError(f"{name} ({what}) must have shape ({horizon}, 6), one row per period of the "
                                 f"horizon (trajectory.evaluate(controller.horizon_times(t))), got shape "
                                 f"{values.shape}")
            parts.append(values)
        rows = np.hstack(parts)
        q, qd, _, rho = self._inputs(q, qd, (rows[0, :6], rows[0, 6:12], rows[0, 12:]), estimate)
        status, tensions, wrench, feasible = self.law.mpc_command(q, qd, rows, self.period, rho)
        self._status(status, q, qd, rows[0], rho)
        return Command(tensions, wrench, feasible)


LAW_CLASSES: dict[str, type[Controller]] = {
    c.name: c for c in (InverseDynamicsController, AdaptiveController, SlotineLiController, PidController,
                        MpcController)
}
# The laws that give tensions for any winch at every RK stage: the PID commands wound lengths
# (length winches only), mpc needs a control rate (a QP per period).
TENSION_LAWS = ("inverse-dynamics", "adaptive", "slotine-li")


def make_controller(
    name: str, robot: CableRobot, estimate: ArrayLike, gains: ControlGains, rate_hz: float | None = None,
) -> Controller:
    """A controller by its command-line name: inverse-dynamics, adaptive, slotine-li, pid or mpc."""
    if not isinstance(name, str) or name not in LAW_CLASSES:
        raise ValueError(f"unknown controller {checks.short(name)}; name must be one of "
                         f"{', '.join(CONTROLLERS)}")
    return LAW_CLASSES[name](robot, estimate, gains, rate_hz)


