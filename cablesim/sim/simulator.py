"""Closed-loop simulation: a controller tracking a trajectory on a plant.

    result = simulate(plant, controller, trajectory)   # plant: a Plant, or a CableRobot alone

The plant is the true robot with its sensors, actuators and events
(:class:`cablesim.sim.plant.Plant`); the controller has its own robot model, which may differ
(:class:`cablesim.sim.plant.ModelError`). The controller holds no trajectory: ``simulate``
gives it the desired motion of ``trajectory`` at every evaluation.

Integration is fixed-step RK4 (1 kHz by default). By default the controller is evaluated
at every RK stage with the true state (the paper's loop) and ρ̂ is integrated with the
state; a controller with a rate runs every 1/rate s and holds its command in between
(docs/loop.md). The winches saturate every command into their range (the robot's tension
limits unless [actuators] says otherwise); every step in which a limit clamped a command is
counted.

The whole loop runs in C (``cablesim/native/csrc``, built on first use with the system's C
compiler, see :mod:`cablesim.native.compiled`), one call per chunk of steps so that progress is
reported and Ctrl-C stops a run within milliseconds. ``record="summary"`` keeps only the
statistics of :meth:`RunSummary.summary`, for sweeps.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal, overload

import numpy as np
from numpy.typing import ArrayLike

from cablesim import checks, memory
from cablesim.control.laws import LAW_CLASSES, Controller
from cablesim.control.stability import Mode, check_step_size
from cablesim.failures import LEFT_FRAME, LIMITS, OK, SimulationDiverged, limit_message
from cablesim.model import statics
from cablesim.model.cables import CableModel
from cablesim.model.robot import CableRobot
from cablesim.model.trajectories import Trajectory
from cablesim.native import calls
from cablesim.native.structs import MAX_PENDING
from cablesim.sim.plant import Actuators, CableBreak, ExternalWrench, Payload, Plant, first_step

TRAJECTORY_CHECK_STEP_S = 0.01  # the desired path is checked every 10 ms
ENGINE = "c"
CHUNK_STEPS = 500  # steps per call into C: progress and Ctrl-C between chunks
RECORDS = ("full", "summary")
Progress = Callable[[float], None]  # called with the fraction done, 0..1


@dataclass(kw_only=True)
class RunSummary:
    """What every run keeps: its statistics over the samples k = 0..K."""

    robot: str
    controller: str
    duration_s: float
    dt: float
    seed: int
    stats: dict
    wall_time_s: float = 0.0
    engine: str = ENGINE
    initial_estimate: str = "custom"  # "table1", "table2" or "custom": where ρ̂ started
    # The first sample outside the run's limits (cablesim.sim.plant.RunLimits), None if none:
    # {"time_s", "cause" (left-frame, cable-length, diverged), "code" (cablesim.failures),
    # "message", "stopped" (the run ended there; False when it kept going), "samples_outside"}.
    limit_violation: dict | None = None

    @property
    def stopped(self) -> bool:
        """Whether the run ended before its duration because it left its limits."""
        return self.limit_violation is not None and self.limit_violation["stopped"]

    def summary(self) -> dict:
        return {"controller": self.controller, "initial_estimate": self.initial_estimate,
                "duration_s": self.duration_s, **self.stats, "seed": self.seed,
                "limit_violation": self.limit_violation, "wall_time_s": self.wall_time_s}


@dataclass(kw_only=True)
class SimulationResult(RunSummary):
    """Samples at every step k = 0..K (times t_k = k·dt)."""

    times: np.ndarray  # (K+1,)
    q: np.ndarray  # (K+1, 6) the true state
    qd: np.ndarray  # (K+1, 6)
    q_desired: np.ndarray  # (K+1, 6)
    qd_desired: np.ndarray  # (K+1, 6)
    q_measured: np.ndarray  # (K+1, 6) the pose the controller used at t_k
    tensions: np.ndarray  # (K+1, n) commanded at t_k (before the winches saturate them)
    applied: np.ndarray  # (K+1, n) the tensions the winches pulled with at t_k
    clamped: np.ndarray  # (K+1,) bool: the step from t_k saturated a command at either limit in some RK stage
    feasible: np.ndarray  # (K+1,) bool: the command at t_k met its wrench within the tension limits
    estimate: np.ndarray  # (K+1, k) ρ̂ at t_k, k the size of the controller's ρ (7 or 10)
    disturbance: np.ndarray  # (K+1, 6) the disturbance observer's d̂ the command at t_k subtracted (0: none)
    wound: np.ndarray | None = None  # (K+1, n) winches that wind length: the drums' L0 (m) at t_k; else None
    wound_rate: np.ndarray | None = None  # (K+1, n) their L̇0 (m/s)

    @property
    def position_error(self) -> np.ndarray:
        """|c − c_d| (m) at every sample."""
        return np.linalg.norm(self.q[:, :3] - self.q_desired[:, :3], axis=1)

    @property
    def orientation_error(self) -> np.ndarray:
        """|Θ − Θ_d| (rad) at every sample."""
        return np.linalg.norm(self.q[:, 3:] - self.q_desired[:, 3:], axis=1)

    def arrays(self) -> dict[str, np.ndarray]:
        """The recorded data, for np.savez."""
        return {
            "times": self.times, "q": self.q, "qd": self.qd, "q_desired": self.q_desired,
            "qd_desired": self.qd_desired, "q_measured": self.q_measured, "tensions": self.tensions,
            "applied": self.applied, "clamped": self.clamped, "feasible": self.feasible,
            "estimate": self.estimate, "disturbance": self.disturbance, "position_error": self.position_error,
            "orientation_error": self.orientation_error,
            **{name: value for name, value in (("wound", self.wound), ("wound_rate", self.wound_rate))
               if value is not None},
        }


def pid_plant_problem(actuators: Actuators) -> str | None:
    """Why the cable-space PID cannot drive winches of ``actuators``, or None (simulate, and a
    sweep before its runs, ask this)."""
    if actuators.control != "length":
        return (f"the pid law commands wound lengths: it needs winches that wind length "
                f'([actuators] control = "length"), got control = "{actuators.control}"')
    if actuators.compensation == "sag":
        return ("the pid law compensates its cables' stretch only: give [actuators] compensation = "
                '"elastic" or "none", not "sag"')
    return None


def check_trajectory(robot: CableRobot, trajectory: Trajectory, duration: float) -> None:
    """Refuse a desired motion that crosses the Euler singularity or a pose where the
    structure matrix of ``robot`` loses rank: no controller can follow it there."""
    times = np.linspace(0.0, duration, max(2, int(duration / TRAJECTORY_CHECK_STEP_S) + 1))
    q_d, _, _ = trajectory.evaluate(times)
    cos_theta2 = np.cos(q_d[:, 4])
    # at gimbal lock on a sample, or through it between two (cos θ2 changes sign only there)
    gimbal_lock = ((np.abs(cos_theta2) < checks.EULER_SINGULARITY_COS)
                   | np.r_[False, cos_theta2[1:] * cos_theta2[:-1] < 0])
    if np.any(gimbal_lock):
        t = times[np.argmax(gimbal_lock)]
        raise ValueError(f"the trajectory reaches θ2 = ±π/2 by t = {t:.3f} s, where P(Θ) is singular")
    singular = np.linalg.svd(robot.structure_matrix(q_d), compute_uv=False)
    ratio = singular[:, -1] / singular[:, 0]
    if np.any(ratio < checks.PATH_SINGULAR_RATIO):
        k = int(np.argmin(ratio))
        raise ValueError(
            f"the trajectory leaves the region where the structure matrix is invertible: at "
            f"t = {times[k]:.3f} s (q = {np.round(q_d[k], 4).tolist()}) its singular values "
            f"span a ratio of {ratio[k]:.2g}; move the path away from that pose"
        )


def late_events(plant: Plant, duration: float) -> list[str]:
    """The plant's events that come after the end of a run of ``duration`` s: they never
    happen in it (a longer run would see them)."""
    return [f"the {_event_name(e)} at t = {e.time:g} s comes after the end of the run (t = {duration:g} s) "
            "and does not happen in it" for e in plant.events if e.time > duration + 1e-9]


def rigid_cable_notes(robot: CableRobot, control: str = "tension") -> list[str]:
    """A note if the robot file gives some cable an elastic or catenary model that a run
    with winches of ``control`` does not use: tension sources pull the commanded tensions
    whatever the cable, a run must not pass for one on stretching cables. Winches that wind
    length ("length") drive elastic and catenary cables in the plant: no note."""
    models = [(i, m.kind) for i, m in enumerate(robot.cable_models) if not m.rigid]
    if not models or control == "length":
        return []
    listed = ", ".join(f"{i} ({kind})" for i, kind in models)
    which = f"cables {listed} have" if len(models) > 1 else f"cable {listed} has"
    return [f"{which} a cable model that tension-source winches do not use: the plant and the "
            "controllers take every cable as rigid (docs/cables.md); `cablesim stiffness` and winches "
            'that wind length ([actuators] control = "length") use it']


def _event_name(event: object) -> str:
    if isinstance(event, CableBreak):
        return f"break of cable {event.cable}"
    if isinstance(event, Payload):
        return "payload release" if event.released else "payload pickup"
    return "external wrench"


def _steps_of(name: str, seconds: float, dt: float, *, at_least_one: bool = False) -> int:
    """A period or a latency in steps; ValueError if dt does not divide it."""
    steps = round(seconds / dt)
    if abs(steps * dt - seconds) > 1e-9 * max(seconds, dt) or (at_least_one and steps < 1):
        raise ValueError(f"{name} = {seconds:g} s is not a whole number of steps of dt = {dt:g} s; "
                         "choose a rate, latency or dt that fits")
    return steps


@overload
def simulate(plant: Plant | CableRobot, controller: Controller, trajectory: Trajectory, *,
             duration: float | None = ..., dt: float = ..., seed: int = ...,
             record: Literal["full"] = ..., progress: Progress | None = ...,
             initial_state: tuple[ArrayLike, ArrayLike] | None = ...,
             keep_going: bool | None = ...) -> SimulationResult: ...
@overload
def simulate(plant: Plant | CableRobot, controller: Controller, trajectory: Trajectory, *,
             duration: float | None = ..., dt: float = ..., seed: int = ...,
             record: Literal["summary"], progress: Progress | None = ...,
             initial_state: tuple[ArrayLike, ArrayLike] | None = ...,
             keep_going: bool | None = ...) -> RunSummary: ...


def simulate(
    plant: Plant | CableRobot,
    controller: Controller,
    trajectory: Trajectory,
    *,
    duration: float | None = None,
    dt: float = 1e-3,
    seed: int = 0,
    record: str = "full",
    progress: Progress | None = None,
    initial_state: tuple[ArrayLike, ArrayLike] | None = None,
    keep_going: bool | None = None,
) -> SimulationResult | RunSummary:
    """Track ``trajectory`` on ``plant`` with ``controller`` for ``duration`` s (default:
    the trajectory's) with RK4 steps of ``dt``, from ``initial_state`` = (q, q̇) (default: on
    the trajectory at t = 0). ``seed`` seeds the sensor noise; ``record`` is "full" (every
    sample, a :class:`SimulationResult`) or "summary" (a :class:`RunSummary`).

    A run that leaves the plant's limits (``plant.limits``: the robot's frame and floor,
    the cables' length range, an orientation error beyond 90°) stops at that sample: the
    results end there and ``limit_violation`` says when and why. ``keep_going`` (default:
    ``plant.limits.keep_going``) runs on to the end and still reports the first violation.
    A run that cannot go on (a non-finite state, a singular matrix, a position error above
    10 m) raises :class:`cablesim.failures.SimulationDiverged`."""
    start = time.perf_counter()
    if isinstance(plant, CableRobot):
        plant = Plant(plant)
    if not isinstance(plant, Plant):
        raise TypeError(f"plant must be a Plant or a CableRobot, got {type(plant).__name__}")
    if type(controller) not in LAW_CLASSES.values():
        raise TypeError(
            f"simulate runs the built-in laws ({', '.join(LAW_CLASSES)}) in C; a "
            f"{type(controller).__name__} may change them: run it in your own loop with its "
            "command() and update()")
    if not isinstance(trajectory, Trajectory):
        raise TypeError(f"trajectory must be a Trajectory, got {type(trajectory).__name__}")
    if record not in RECORDS:
        raise ValueError(f"record must be one of {', '.join(RECORDS)}, got {record!r}")
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or not 0 <= seed < 2**64:
        raise ValueError(f"seed must be an integer in [0, 2**64), got {seed!r}")
    robot, model = plant.robot, controller.robot
    if model.n_cables != robot.n_cables:
        raise ValueError(f"the controller's robot has {model.n_cables} cables, the plant {robot.n_cables}")
    if initial_state is None:
        q0, qd0, _ = trajectory.evaluate(0.0)
    else:
        q0 = checks.vector_or_batch("initial q", initial_state[0], 6, "the pose at t = 0")
        qd0 = checks.vector_or_batch("initial qd", initial_state[1], 6, "the velocity at t = 0")
        if q0.ndim != 1 or qd0.ndim != 1:
            raise ValueError("initial_state must be one pose (6,) and one velocity (6,)")
    duration = trajectory.duration if duration is None else float(duration)
    if not (math.isfinite(duration) and duration > 0):
        raise ValueError(f"duration must be a positive number of seconds, got {duration}")
    if not (math.isfinite(dt) and 0 < dt <= duration):
        raise ValueError(f"dt must be positive and at most the duration, got {dt}")
    steps = int(round(duration / dt))
    if abs(steps * dt - duration) > 1e-9 * duration:
        raise ValueError(
            f"dt = {dt:g} s does not divide the duration {duration:g} s ({duration / dt:.6g} steps); "
            f"use dt = {duration / max(steps, 1):.6g} s for {max(steps, 1)} steps"
        )
    if plant.sensors.kind != "ideal" and plant.sensors.latency_s >= duration:
        raise ValueError(f"sensors.latency_s = {plant.sensors.latency_s:g} s is not shorter than the run "
                         f"({duration:g} s): no sample would reach the controller; shorten the latency")
    n = robot.n_cables
    if record == "full":
        drums = 2 * n if plant.actuators.control == "length" else 0  # L0, L̇0
        per_step = 8 * (6 * 6 + 10 + 2 * n + drums) + 2  # poses, rates, d̂, ρ̂ (at most 10), tensions, flags
        memory.require((steps + 1) * per_step, f"recording {steps + 1:,} steps (duration {duration:g} s at "
                       f"dt = {dt:g} s)", "shorten the duration, raise dt or record a summary only")
    if controller.composite:  # its filters: one sample a control period
        controller.gains.adaptation.check_rate(controller.rate_hz)
    controller.observer.check_rate(controller.rate_hz)  # so are the observer's
    if controller.name == "pid" and (problem := pid_plant_problem(plant.actuators)):
        raise ValueError(problem)
    c_plant = _plant(plant, dt, model)
    if plant.actuators.control == "length":
        check_winch_step_size(plant, q0, dt)
        _check_catenaries_start(plant, controller, trajectory, q0, qd0)
    control_period_steps = 0 if controller.rate_hz is None else _steps_of(
        "the controller's period 1/rate_hz", 1.0 / controller.rate_hz, dt, at_least_one=True)
    sensors, events = _sensors(plant, control_period_steps, dt), _events(plant, dt)
    limits = plant.limits
    go_on = limits.keep_going if keep_going is None else bool(keep_going)
    frame, lengths = limits.box(robot), limits.lengths(n)
    box = None if frame is None else np.array(frame, dtype=float).T.ravel()  # x0, y0, z0, x1, y1, z1
    c_limits = calls.LimitsStruct(n, box, lengths, limits.max_orientation_error, go_on)
    check_trajectory(model, trajectory, duration)

    if controller.rate_hz is None:  # RK4 integrates the closed loop itself: it must be stable on it
        check_step_size(controller, trajectory, dt)

    times = np.arange(steps + 1) * dt
    arrays = (_allocate(steps, n, controller.robot.model.size, plant.actuators.control == "length")
              if record == "full" else {})
    desired_record: dict[str, Any] = {} if record == "summary" else {
        "q_desired": np.zeros((steps + 1, 6)), "qd_desired": np.zeros((steps + 1, 6))}
    last = steps  # the last sample recorded
    with calls.Run(c_plant, controller.law, sensors, events, c_limits,
                   control_period_steps=control_period_steps, steps=steps, dt=dt, seed=int(seed), q0=q0,
                   qd0=qd0, estimate0=controller.estimate, record=arrays) as run:
        for k_start in range(0, steps + 1, CHUNK_STEPS):
            k_stop = min(k_start + CHUNK_STEPS, steps + 1)
            q_d, qd_d, qdd_d = trajectory.evaluate(np.arange(2 * k_start, 2 * (k_stop + run.lookahead) + 1)
                                                   * (0.5 * dt))  # and the mpc horizon's beyond
            if desired_record:
                desired_record["q_desired"][k_start:k_stop] = q_d[:2 * (k_stop - k_start):2]
                desired_record["qd_desired"][k_start:k_stop] = qd_d[:2 * (k_stop - k_start):2]
            status, failed_step = run.advance(k_stop, np.hstack([q_d, qd_d, qdd_d]))
            if status in LIMITS:  # outside the run's limits: the results end at that sample
                last = failed_step
                break
            if status != OK:
                raise SimulationDiverged(float(times[failed_step]), status)
            if progress is not None:
                progress(k_stop / (steps + 1))
        summary = run.summary()
    violation: dict[str, Any] | None = None
    if summary["stop_code"] != OK:
        code = int(summary["stop_code"])
        violation = {
            "time_s": float(times[summary["stop_step"]]), "cause": LIMITS[code], "code": code,
            "message": limit_message(code, int(summary["stop_index"]), float(summary["stop_value"]), frame,
                                     lengths, limits.max_orientation_error),
            "stopped": not go_on, "samples_outside": int(summary["violations"])}
    common: dict[str, Any] = {
        "robot": robot.name, "controller": controller.name, "duration_s": float(times[last]), "dt": dt,
        "seed": int(seed), "stats": _statistics(summary, controller.robot.model.size),
        "wall_time_s": time.perf_counter() - start, "limit_violation": violation}
    if record == "summary":
        return RunSummary(**common)
    recorded: dict[str, Any] = {k: (v.astype(bool) if v.dtype == np.uint8 else v)[:last + 1]
                                for k, v in arrays.items()}
    if violation is not None and go_on and violation["code"] == LEFT_FRAME and frame is not None:
        axis = int(summary["stop_index"]) % 3  # how far out the run went, along the wall it crossed
        column = recorded["q"][:, axis]
        worst = int(np.argmax(column) if summary["stop_index"] >= 3 else np.argmin(column))
        violation["message"] += (f"; at worst {'xyz'[axis]} = {column[worst]:.4g} m at "
                                 f"t = {times[worst]:.3f} s, at the end {column[-1]:.4g} m")
    desired_record = {k: v[:last + 1] for k, v in desired_record.items()}
    return SimulationResult(**common, times=times[:last + 1], **desired_record, **recorded)


def _allocate(steps: int, n: int, n_params: int, drums: bool) -> dict[str, np.ndarray]:
    """The recorded arrays of a run, filled in place by the C loop; ``drums``: the drums'
    L0 and L̇0 of winches that wind length too."""
    wound = {"wound": np.zeros((steps + 1, n)), "wound_rate": np.zeros((steps + 1, n))} if drums else {}
    return {
        "q": np.zeros((steps + 1, 6)), "qd": np.zeros((steps + 1, 6)), "q_measured": np.zeros((steps + 1, 6)),
        "tensions": np.zeros((steps + 1, n)), "applied": np.zeros((steps + 1, n)),
        "estimate": np.zeros((steps + 1, n_params)), "disturbance": np.zeros((steps + 1, 6)),
        "clamped": np.zeros(steps + 1, dtype=np.uint8), "feasible": np.zeros(steps + 1, dtype=np.uint8),
        **wound,
    }


def _statistics(s: dict[str, Any], n_params: int) -> dict:
    samples = max(1, s["samples"])
    return {
        "rms_position_error_m": math.sqrt(s["sum_position_sq"] / samples),
        "max_position_error_m": s["max_position"],
        "final_position_error_m": s["final_position"],
        "rms_orientation_error_rad": math.sqrt(s["sum_orientation_sq"] / samples),
        "final_orientation_error_rad": s["final_orientation"],
        "min_tension_N": s["min_tension"],
        "max_tension_N": s["max_tension"],
        "clamped_steps": int(s["clamped_steps"]),
        "infeasible_steps": int(s["infeasible_steps"]),
        "adaptation_paused_steps": int(s["frozen_steps"]),
        "qp_fallbacks": int(s["qp_fallbacks"]),  # mpc: periods whose QP failed (inverse dynamics clipped)
        "final_params": s["final_estimate"][:n_params],
    }


def winch_modes(plant: Plant, q: ArrayLike) -> list[Mode]:
    """The fastest modes a plant of winches that wind length adds to the loop, linearised
    at pose q, for RK4's step: each drum on its cable (platform held: the reflected mass m
    = J/r² on the cable's stiffness EA/L0 plus its loop's m ω², damped by c/L0, the
    friction b/r² and the loop's 2 m ω) and the platform on its cables (the modes of
    :func:`cablesim.model.statics.static_analysis`, the winches held: stiffer, so faster,
    than on the drums' loops). L0 are the lengths that hold the platform at q with the
    distribution's tensions. ValueError where q is outside the wrench-feasible workspace."""
    robot, actuators = plant.robot, plant.actuators
    analysis = statics.static_analysis(robot, q)
    n = robot.n_cables
    masses = actuators.reflected_masses(n)
    bandwidths = actuators.drum("position_bandwidth_hz", n)
    frictions = actuators.drum("drum_friction", n) / actuators.drum("drum_radius", n) ** 2
    modes = []
    for i, (model, L0) in enumerate(zip(robot.cable_models, analysis.lengths, strict=True)):
        mass, omega = masses[i], 2 * math.pi * bandwidths[i]
        stiffness, damping = model.axial_stiffness / L0 + mass * omega**2, model.damping / L0 + frictions[i]
        for root in np.roots([mass, damping + 2 * mass * omega, stiffness]):
            modes.append(Mode(complex(root), f"the drum of cable {i} on its cable (EA/L0 = "
                                             f"{model.axial_stiffness / L0:.4g} N/m, J/r² = {mass:.4g} kg, "
                                             f"{bandwidths[i]:g} Hz loop)"))
    for k, (value, zeta) in enumerate(zip(analysis.modes.eigenvalues, analysis.modes.damping_ratios,
                                          strict=True)):
        if value <= 0:  # not a vibration (an unstable or free direction): not a step-size limit
            continue
        w = math.sqrt(value)
        root = w * (-zeta + np.emath.sqrt(zeta**2 - 1))
        modes.append(Mode(complex(root), f"platform mode {k} on its cables ({w / (2 * math.pi):.4g} Hz, "
                                         f"damping ratio {zeta:.3g})"))
    return modes


def check_winch_step_size(plant: Plant, q: ArrayLike, dt: float) -> None:
    """ValueError if RK4 with step ``dt`` is unstable on one of :func:`winch_modes` at q,
    naming the mode and the largest dt it allows."""
    modes = winch_modes(plant, q)
    worst = min(modes, key=Mode.longest_step)
    longest = worst.longest_step()
    if dt > longest:
        raise ValueError(f"dt = {dt:g} s is too long for RK4 on {worst.origin}: eigenvalue "
                         f"{worst.eigenvalue:.4g} 1/s needs dt ≤ {longest:.4g} s; use a smaller dt, or a "
                         "softer cable or a slower winch loop")


def _check_catenaries_start(plant: Plant, controller: Controller, trajectory: Trajectory, q0: np.ndarray,
                            qd0: np.ndarray) -> None:
    """ValueError naming a catenary of the plant that its drum cannot wind at t = 0 for the
    controller's first command (saturated) at q0: too low a tension for its weight."""
    if not any(m.kind == "catenary" for m in plant.robot.cable_models):
        return
    status, tensions, _, _ = controller.law.command(q0, qd0, np.hstack(trajectory.evaluate(0.0)),
                                                    controller.estimate)
    if status != OK:
        return  # the run reports it
    lower, upper = plant.actuators.limits(plant.robot)
    try:
        statics.unstretched_lengths(plant.robot, q0, np.clip(tensions, lower, upper))
    except ValueError as error:
        raise ValueError(f"the drums start at the lengths that give the first command's tensions at the "
                         f"initial pose, but {error}") from None


def _weight(model: CableModel) -> float:
    """w (N/m) of a catenary, 0 for an elastic line."""
    return model.weight_per_metre if model.kind == "catenary" else 0.0


def _plant(plant: Plant, dt: float, model: CableRobot) -> calls.PlantStruct:
    """The true robot with its platform at t = 0 and its winches; winches that wind length
    take their compensation's EA from the controller's robot ``model``."""
    actuators = plant.actuators
    if actuators.time_constant_s and actuators.time_constant_s < dt:
        raise ValueError(f"actuators.time_constant_s = {actuators.time_constant_s:g} s is shorter than "
                         f"the step dt = {dt:g} s, which RK4 cannot integrate; use a smaller dt, or 0 for "
                         "no lag")
    lower, upper = actuators.limits(plant.robot)
    winches = None
    if actuators.control == "length":
        compensation, compensation_weight = None, None
        if actuators.compensation in ("elastic", "sag"):
            rigid = [i for i, m in enumerate(model.cable_models) if m.rigid]
            if rigid:
                raise ValueError(f"actuators.compensation = {actuators.compensation!r} needs the "
                                 f"controller's EA, but its robot's cable {rigid[0]} is rigid: give "
                                 'compensation = "none" or the controller elastic or catenary cables')
            compensation = np.array([m.axial_stiffness for m in model.cable_models])
        if actuators.compensation == "sag":
            compensation_weight = np.array([_weight(m) for m in model.cable_models])
        cables = plant.robot.cable_models
        weights = np.array([_weight(m) for m in cables])
        drums = {field: actuators.drum(key, plant.robot.n_cables) for field, key in (  # one per cable
            ("radius", "drum_radius"), ("inertia", "drum_inertia"), ("friction", "drum_friction"),
            ("bandwidth", "position_bandwidth_hz"), ("torque_max", "torque_max"))}
        winches = calls.LengthWinches(
            np.array([m.axial_stiffness for m in cables]), np.array([m.damping for m in cables]),
            compensation, **drums, weight_per_metre=weights if weights.any() else None,
            compensation_weight=compensation_weight)
    # 10 parameters with a centre of mass off the reference point
    return calls.PlantStruct(plant.robot, plant.initial_params(), lower, upper, actuators.time_constant_s,
                             actuators.rate_limit, winches)


def _sensors(plant: Plant, control_period_steps: int, dt: float) -> calls.SensorsStruct:
    """What the controller measures, its periods and latency in steps."""
    sensors, n = plant.sensors, plant.robot.n_cables
    period = latency = 0
    if sensors.kind != "ideal":
        period = control_period_steps or 1
        if sensors.rate_hz is not None:
            period = _steps_of("the sensors' period 1/rate_hz", 1.0 / sensors.rate_hz, dt, at_least_one=True)
        latency = _steps_of("sensors.latency_s", sensors.latency_s, dt)
        if latency // period + 2 > MAX_PENDING:
            raise ValueError(f"sensors.latency_s = {sensors.latency_s:g} s holds more than "
                             f"{MAX_PENDING} samples on their way; shorten it or lower the rate")
    return calls.SensorsStruct(
        sensors.kind, n_cables=n, period_steps=period, latency_steps=latency, estimator=sensors.estimator,
        pose_noise_std=sensors.pose_noise_std, resolution=sensors.encoder_resolution,
        length_noise_std=sensors.encoder_noise_std, length_offsets=sensors.offsets(n),
        bandwidth=sensors.estimator_bandwidth_hz)


def _events(plant: Plant, dt: float) -> list[Any]:
    """The plant's events, each at the first step boundary at or after its time."""
    events = []
    for event in plant.events:
        step = first_step(event.time, dt)
        if isinstance(event, Payload):
            events.append(calls.payload(step, event.time, event.delta(plant.parameter_count)))
        elif isinstance(event, ExternalWrench):
            end = first_step(event.time + event.duration, dt) if math.isfinite(event.duration) else None
            frequency = 2 * math.pi * event.frequency_hz if event.shape == "sine" else 0.0
            events.append(calls.external_wrench(step, event.time, event.wrench, end, frequency,
                                                math.radians(event.phase_deg)))
        elif isinstance(event, CableBreak):
            detected = first_step(event.time + event.detection_delay_s, dt) if event.detected else None
            events.append(calls.cable_break(step, event.time, event.cable, detected))
    return events
