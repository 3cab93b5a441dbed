"""A robot file as a C header for ``examples/c``: `cablesim export c --robot NAME|FILE --out FILE.h`.

The header holds the constants ``examples/c/closed_loop.c`` runs the paper's adaptive law
with: the robot (anchors, pulleys, tension limits and distribution method, gravity), the
true platform, the initial estimate, the gains exactly as cablesim's controller hands
them to the C loop (K_P, K_D, Bᵀ P_L, Γ⁻¹, the projection's bounds, the disturbance
observer's bandwidth: read back from the law's own C struct, so the example and the
simulator start from the same bits), and the paper's trajectory. Every number is written
with 17 significant digits, which C reads back to the same double.

Only what the example models is exported: a robot file whose loop is not the ideal one
([sensors], [actuators], [[events]], [model_error]) or whose trajectory is not the
paper's scenario, or whose adaptive law has robust modifications or composite adaptation
([control.adaptation]), or that sets model predictive control's [control.mpc], is refused by
name, rather than exported as a different experiment.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from cablesim.control.gains import Adaptation
from cablesim.control.laws import make_controller
from cablesim.io import output, robot_file
from cablesim.model.patterns import require_spatial
from cablesim.model.trajectories import PaperTrajectory
from cablesim.native.calls import c_method
from cablesim.native.structs import c_name
from cablesim.sim.plant import LoopSettings

# The first line of every header this command writes: only such a file may be overwritten.
MARKER = "/* Written by `cablesim export c`"
RATE_HZ = 1000.0  # the example's controller rate (closed_loop.c's DT)
# Significant digits of each constant: the gains come from a Lyapunov solve whose last bits
# depend on the machine's LAPACK, and the committed header must not (12 digits keep the
# example within 1e-9 of the simulator, tests/native/test_c_example.py).
DIGITS = 12


def _c_number(value: float) -> str:
    value = float(value)
    if math.isnan(value):
        raise ValueError("a constant is NaN")
    if math.isinf(value):
        return "INFINITY" if value > 0 else "-INFINITY"
    text = f"{value:.{DIGITS}g}"
    return text if any(c in text for c in ".eE") else text + ".0"


def _array(name: str, size: str, values: ArrayLike, per_line: int = 3) -> list[str]:
    flat = [_c_number(v) for v in np.asarray(values, dtype=float).ravel()]
    rows = [", ".join(flat[i:i + per_line]) + "," for i in range(0, len(flat), per_line)]
    return [f"static const double {name}[{size}] = {{", *(f"    {row}" for row in rows), "};"]


def _comment_text(text: str) -> str:
    """Text safe inside a C block comment: no comment end, no control characters."""
    return re.sub(r"[\x00-\x1f\x7f]", "?", text).replace("*/", "* /")


def header_text(robot: str | Path | None) -> str:
    """The C header of a robot (a built-in name, a robot file, or None for the default)."""
    cfg = robot_file.load(robot)
    require_spatial(cfg.robot.pattern, "the closed loop in C (export c)")
    assert cfg.gains is not None  # a 3R3T robot file always has them
    name = cfg.robot.name
    where = f"robot {name!r} ({cfg.source})"
    if not isinstance(cfg.trajectory, PaperTrajectory):
        raise ValueError(f"{where}: its [trajectory] is of kind {type(cfg.trajectory).__name__}; examples/c "
                         "follows the paper's scenario only ([trajectory] kind = \"paper\")")
    model_robot, ideal = cfg.model_robot, LoopSettings()
    same_model = (np.array_equal(model_robot.platform_anchors, cfg.robot.platform_anchors)
                  and np.array_equal(model_robot.base_anchors, cfg.robot.base_anchors)
                  and np.array_equal(model_robot.params, cfg.robot.params))
    if (cfg.loop.sensors, cfg.loop.actuators, cfg.loop.events) != (ideal.sensors, ideal.actuators,
                                                                   ideal.events) or not same_model:
        raise ValueError(f"{where}: it has [sensors], [actuators], [[events]] or [model_error] beyond the "
                         "ideal loop, which examples/c does not model; export a file without them")
    if cfg.robot.tension_floor.any():  # examples/c distributes and saturates within one TENSION_MIN
        raise ValueError(f"{where}: it has a [tensions] floor, which examples/c does not model; export a "
                         "file without it")
    if cfg.gains.adaptation != Adaptation():  # cs_law has their fields, the header does not
        raise ValueError(f"{where}: it sets [control.adaptation] (robust modifications or composite "
                         "adaptation), which examples/c does not model: it runs the paper's law as "
                         "published; export a file without them")
    if not cfg.gains.mpc.is_default:  # examples/c runs the adaptive law; cs_law's mpc fields stay unset
        raise ValueError(f"{where}: it sets [control.mpc], model predictive control, which examples/c does "
                         "not run: it runs the paper's adaptive law; export a file without it")
    law_fields = make_controller("adaptive", cfg.robot, cfg.estimate, cfg.gains, rate_hz=RATE_HZ).law.fields()
    robot_ = cfg.robot
    n, n_params = robot_.n_cables, robot_.model.size
    c_method(robot_.tension_method, n)  # the methods the C loop refuses, by name
    trajectory = cfg.trajectory
    lines = [
        f"{MARKER} from {_comment_text(cfg.source)}; regenerate rather than edit:",
        f" *   cablesim export c --robot {_comment_text(str(robot) if robot is not None else 'default')} "
        "--out FILE.h",
        f" * Robot {_comment_text(name)!s}: {n} cables, {robot_.params[0]:g} kg, tension method "
        f"{robot_.tension_method}, parameter model {robot_.model.name} ({n_params} parameters).",
        " * The constants of examples/c/closed_loop.c: the robot, the true platform, the initial",
        " * estimate, the adaptive law's gains as cablesim's controller passes them to the C loop",
        " * (cs_law), and the paper's trajectory. tests/native/test_c_example.py holds the example to",
        " * cablesim.sim.simulator.simulate with rate_hz = 1000 on the same robot file. */",
        "#ifndef CABLESIM_EXAMPLE_ROBOT_H",
        "#define CABLESIM_EXAMPLE_ROBOT_H",
        "",
        "#include <math.h> /* INFINITY */",
        "#include <stddef.h> /* NULL */",
        "",
        f"#define N_CABLES {n}",
        f"#define N_PARAMS {n_params}",
        f"#define TENSION_METHOD {c_name('', robot_.tension_method)}",
        f"#define HAS_PULLEYS {1 if robot_.has_pulleys else 0}",
        f"#define ESTIMATE_COLUMNS \"{','.join(robot_.model.names)}\"",
        "",
        "/* a_i (body frame, relative to the reference point of the pose) and b_i (world frame), m */",
        *_array("PLATFORM_ANCHORS", "N_CABLES * 3", robot_.platform_anchors),
        *_array("BASE_ANCHORS", "N_CABLES * 3", robot_.base_anchors),
    ]
    if robot_.has_pulleys:
        pulleys = np.column_stack([robot_.pulley_axes, robot_.pulley_radii])
        lines += ["/* [swivel axis (unit, towards the winch), radius (m)] of each base pulley; 0: a point */",
                  *_array("PULLEYS", "N_CABLES * 4", pulleys, 4)]
    lines += [
        "/* tension limits (N): the distribution aims within them, the winches saturate at them */",
        *_array("TENSION_MIN", "N_CABLES", robot_.tension_min, 6),
        *_array("TENSION_MAX", "N_CABLES", robot_.tension_max, 6),
        f"static const double BOUND_TOL = {_c_number(law_fields['bound_tol'])}; /* N */",
        f"static const double GRAVITY = {_c_number(robot_.gravity)}; /* m/s², along -z */",
        f"/* [{', '.join(robot_.model.names)}]: the true platform and the estimate adaptive control",
        " * starts from */",
        *_array("TRUE_PARAMS", "N_PARAMS", robot_.params, 7),
        *_array("INITIAL_ESTIMATE", "N_PARAMS", cfg.estimate, 7),
        "/* the adaptive law: diagonals of K_P and K_D, Bᵀ P_L (6 × 12, row-major), Γ⁻¹, the projection */",
        *_array("KP", "6", law_fields["kp"], 6),
        *_array("KD", "6", law_fields["kd"], 6),
        *_array("BT_P", "6 * 12", law_fields["bt_p"], 12),
        *_array("GAMMA_INV", "N_PARAMS", law_fields["gamma_inv"], 7),
        f"static const double MIN_MASS = {_c_number(law_fields['min_mass'])}, "
        f"MIN_INERTIA_EIGENVALUE = {_c_number(law_fields['min_inertia_eigenvalue'])};",
        "/* the disturbance observer's λ_O = 2π bandwidth_hz (rad/s) of [control.observer]; 0: none */",
        f"static const double OBSERVER_BANDWIDTH = {_c_number(law_fields['observer_bandwidth'])};",
        "",
        "/* The paper's trajectory: a minimum-jerk revolution of a horizontal circle, and",
        " * θ_k = A sin(2π f_k t) h(t) with a minimum-jerk fade-in h */",
        f"static const double DURATION = {_c_number(trajectory.duration)}, "
        f"RADIUS = {_c_number(trajectory.radius)}, AMPLITUDE_DEG = {_c_number(trajectory.amplitude_deg)}, "
        f"FADE_IN = {_c_number(trajectory.fade_in)};",
        *_array("CENTER", "3", trajectory.center),
        *_array("FREQUENCIES_HZ", "3", trajectory.frequencies_hz),
        "",
        "#endif",
    ]
    return "\n".join(lines) + "\n"


def write_header(robot: str | Path | None, out: str | Path) -> Path:
    """Write :func:`header_text` to ``out`` atomically; an existing file is replaced only if
    this command wrote it."""
    return output.write_marked_file(header_text(robot), out, MARKER, "`cablesim export c`", "C header",
                                    example="robot.h")
