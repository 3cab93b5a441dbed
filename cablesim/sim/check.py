"""What ``cablesim check`` reports of a scenario: its numbers, and whether its home pose and
its whole path are wrench-feasible, before and after each of its events."""

from __future__ import annotations

from typing import Any

import numpy as np

from cablesim import checks
from cablesim.analysis import kinds, workspace
from cablesim.model.geometry import readable_degrees
from cablesim.model.robot import CableRobot
from cablesim.sim.plant import CableBreak, Payload
from cablesim.sim.scenario import RobotConfig
from cablesim.sim.simulator import rigid_cable_notes

CHECK_POSES = 10_001  # poses of the path that check() evaluates at most


# ---------------------------------------------------------------------------- checking
def check(cfg: RobotConfig) -> dict[str, Any]:
    """What ``cablesim check`` reports of a loaded robot file: its
    numbers, and whether its home pose (the trajectory's start) and its whole path are
    wrench-feasible, statically (gravity plus the wrench box, tensions within their
    limits; :mod:`cablesim.analysis.workspace`)."""
    model = cfg.robot
    shape = model.pattern
    home = cfg.trajectory.evaluate(0.0)[0]
    margin = workspace.capacity_margin(model, home, cfg.wrench_min, cfg.wrench_max)
    duration = cfg.trajectory.duration  # sampled as the workspace does, but never more than a limit
    count = min(int(duration / workspace.PATH_STEP_S) + 1, CHECK_POSES)
    path = workspace.trajectory_margins(model, cfg.trajectory, np.linspace(0.0, duration, max(count, 2)),
                                        cfg.wrench_min, cfg.wrench_max)
    try:
        rest = np.zeros(model.dof)
        hover = model.inverse_dynamics(home, rest, rest).tolist() if margin >= 0 else None
    except ValueError:  # a distribution that is not complete can miss a feasible pose
        hover = None
    phases: list[dict[str, Any]] = []  # the path after each payload and cable break, on the robot they leave
    for start, after_robot, what in _phases(cfg) if shape.spatial else ():  # a pattern's file has no events
        later = path.times >= start - 1e-9
        if not np.any(later):
            continue
        after = workspace.trajectory_margins(after_robot, cfg.trajectory, path.times[later], cfg.wrench_min,
                                             cfg.wrench_max)
        phases.append({"time_s": start, "event": what, "path_feasible": after.inside,
                       "min_margin_N": after.margin_min_N, "worst_time_s": after.worst_time})
    worst: dict[str, Any] = min([{"min_margin_N": path.margin_min_N, "worst_time_s": path.worst_time},
                                 *phases], key=lambda p: p["min_margin_N"])
    pattern_facts = {} if shape.spatial else {
        "motion": f"{shape.name}: {shape.summary}",
        "coordinates": list(shape.coordinates),  # of home_pose: m, angles in degrees
        "constraint": _constraint(model, home),
    }
    return {
        "name": model.name,
        "source": cfg.source,
        **pattern_facts,
        "cables": model.n_cables,
        "tension_method": model.tension_method,
        "mass_kg": float(model.params[0]),
        "tension_limits_N": [float(model.tension_min.min()), float(model.tension_max.max())],
        "tension_floor_N": float(model.tension_floor.max()),
        "trajectory": cfg.trajectory.describe()["kind"],
        "duration_s": float(cfg.trajectory.duration),
        "home_pose": [readable_degrees(float(v)) if i in shape.angle_indices else float(v)
                      for i, v in enumerate(home)],
        "home_feasible": bool(margin >= 0),
        "home_margin_N": float(margin),
        "home_tensions_N": hover,
        # the path as the robot file's events leave the robot: payloads and cable breaks
        "path_feasible": path.inside and all(p["path_feasible"] for p in phases),
        "path_min_margin_N": worst["min_margin_N"],
        "path_worst_time_s": worst["worst_time_s"],
        "path_feasible_without_events": path.inside,
        "events": phases,
        "warnings": _tension_warnings(model, hover) + (
            rigid_cable_notes(model, cfg.plant.actuators.control) if shape.spatial else []),
        "cable_models": _cable_models(model),
        "winches": _winches(cfg) if shape.spatial else "none: the closed loop runs 3R3T robots only so far",
        "control": _control(cfg),
        "interference": _interference(cfg),
    }


def _constraint(robot: CableRobot, home: np.ndarray) -> str:
    """Whether the robot is fully constrained at its home pose (its cables' wrenches span every
    direction positively: wrench closure) or suspended (gravity closes the wrench set)."""
    n, k = robot.n_cables, robot.dof
    count = f"{n} cables for {k} degrees of freedom"
    if robot.suspended_only:
        return f"suspended: {count}, fewer than the k + 1 = {k + 1} of a fully constrained robot"
    if kinds.closure_degree(robot, home[None])[1][0]:
        return f"fully constrained at the home pose: {count}, whose wrenches span every direction"
    return (f"suspended: {count}, but at the home pose their wrenches do not span every direction "
            "(gravity closes the wrench set)")


def _span(values: list[float], unit: str) -> str:
    """One value, or the least and the largest: "1e+05 N", "1e+05..2e+05 N"."""
    low, high = min(values), max(values)
    return f"{low:.3g} {unit}" if low == high else f"{low:.3g}..{high:.3g} {unit}"


def _cable_models(model: CableRobot) -> str:
    """Each kind of cable the file gives, with its EA and weight per metre."""
    parts = []
    for kind in ("rigid", "elastic", "catenary"):
        chosen = [m for m in model.cable_models if m.kind == kind]
        if not chosen:
            continue
        text = f"{len(chosen)} {kind}"
        if kind != "rigid":
            text += f", EA {_span([m.axial_stiffness for m in chosen], 'N')}"
        if kind == "catenary":
            text += f", {_span([m.weight_per_metre for m in chosen], 'N/m')}"
        parts.append(text)
    return "; ".join(parts)


def _winches(cfg: RobotConfig) -> str:
    """The winches as the plant has them: tension sources (with their lag) or drums."""
    a = cfg.plant.actuators
    if a.control == "tension":
        lag = f" behind a {a.time_constant_s:g} s lag" if a.time_constant_s else ""
        return f"tension sources{lag}"
    return (f"drums that wind length (radius {_shown(a.drum_radius)} m, {_shown(a.drum_inertia)} kg·m², "
            f"position loop {_shown(a.position_bandwidth_hz)} Hz, torque up to {_shown(a.torque_max)} N·m), "
            f"compensation {a.compensation}")


def _shown(value: float | tuple[float, ...] | None) -> str:
    """One number, or one per cable as a list, to 3 digits."""
    if isinstance(value, tuple):
        return f"[{', '.join(f'{v:.3g}' for v in value)}]"
    return f"{value:.3g}"


def _control(cfg: RobotConfig) -> str:
    """The controller's rate and what the file adds to the laws."""
    gains = cfg.gains
    if gains is None:
        return "none: the closed loop runs 3R3T robots only so far"
    rate = cfg.loop.control_rate_hz
    parts = [f"sampled at {rate:g} Hz" if rate is not None else "at every RK stage"]
    adaptation = gains.adaptation
    if adaptation.modification != "none":
        parts.append(f"{adaptation.modification}-modification")
    if adaptation.dead_zone:
        parts.append(f"dead zone {adaptation.dead_zone}")
    if adaptation.saturation != "freeze":
        parts.append(f"saturation {adaptation.saturation}")
    if adaptation.composite:
        parts.append(f"composite adaptation at {adaptation.filter_hz:g} Hz")
    if gains.observer.on:
        parts.append(f"disturbance observer at {gains.observer.bandwidth_hz:g} Hz")
    if cfg.loop.actuators.control == "length" or not gains.pid.is_default:  # designed or set: the numbers
        pid = gains.pid
        parts.append("cable-space PID " + ", ".join(f"{key} = {_shown(getattr(pid, key))}"
                                                    for key in ("kp", "ki", "kd", "integral_limit")))
    mpc = gains.mpc
    if not mpc.is_default:  # what --controller mpc runs (sampled only)
        parts.append(f"mpc horizon {mpc.horizon} periods"
                     + ("" if rate is not None else " (mpc needs [control] rate_hz)"))
    return ", ".join(parts)


def _interference(cfg: RobotConfig) -> str:
    shape = cfg.platform_shape
    platform = f"a platform of {len(shape.vertices)} vertices" if shape is not None else "no platform shape"
    return f"cables {1e3 * cfg.cable_diameter:.3g} mm thick, {platform}"


def _tension_warnings(model: CableRobot, hover: list[float] | None) -> list[str]:
    """A warning if the home tensions sit far above the platform's weight."""
    weight = float(model.params[0]) * model.gravity
    if hover is None or weight <= 0.0 or max(hover) <= checks.TENSIONS_ABOVE_WEIGHT * weight:
        return []
    advice = ('; method = "min-2-norm" in [tensions] gives the smallest tensions (with floor = '
              "a pretension in N)" if model.tension_method != "min-2-norm" else
              "; they are set by tensions.min")
    return [f"{model.name}: the home tensions {min(hover):.3g}..{max(hover):.3g} N are up to "
            f"{max(hover) / weight:.3g} times the platform's weight ({weight:.3g} N): the "
            f"{model.tension_method} distribution follows the limits "
            f"{model.tension_min.min():g}..{model.tension_max.max():g} N, not the load{advice}"]


def _phases(cfg: RobotConfig) -> list[tuple[float, CableRobot, str]]:
    """After each payload or cable break of the robot file (in time order): its time, the
    robot it leaves (the platform with the payloads on it, the broken cables giving no
    tension) and what happened. External wrenches are the wrench box's to hold."""
    robot, plant = cfg.robot, cfg.plant
    params = plant.initial_params()
    lower, upper = robot.tension_min.copy(), robot.tension_max.copy()
    phases = []
    for event in plant.events:  # sorted by time
        if isinstance(event, Payload):
            params = params + event.delta(params.size)
            what = (f"payload of {event.mass:g} kg {'released' if event.released else 'attached'} "
                    f"(platform {params[0]:g} kg)")
        elif isinstance(event, CableBreak):
            lower[event.cable] = upper[event.cable] = 0.0
            what = f"cable {event.cable} breaks"
        else:
            continue
        after = robot.replace(params=params, tension_min=lower.copy(), tension_max=upper.copy())
        phases.append((float(event.time), after, what))
    return phases
