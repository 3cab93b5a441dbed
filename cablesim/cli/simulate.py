"""`cablesim simulate`: one closed-loop run with figures, data and summary.json."""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from pathlib import Path

import numpy as np

from cablesim.cli import common
from cablesim.control import gains
from cablesim.control.laws import CONTROLLERS
from cablesim.io import datafile, output, robot_file
from cablesim.io.output import check_target
from cablesim.model.parameters import about_center_of_mass
from cablesim.sim import scenario
from cablesim.sim.scenario import controller_for
from cablesim.sim.simulator import SimulationResult, late_events, rigid_cable_notes, simulate

ESTIMATES = ("table1", "table2")


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("simulate", help="one closed-loop run with figures, data and summary.json",
                            description="Simulate one controller tracking the robot's trajectory. "
                            "The plant is the robot file's: its true parameters (Table 1 / "
                            "[platform]), [sensors], [actuators] and [[events]]; the controller runs on "
                            "its model ([model_error]) at [control] rate_hz, and --estimate picks what "
                            "it starts from (docs/loop.md).")
    common.add_robot_option(p)
    p.add_argument("--controller", choices=CONTROLLERS, required=True,
                   help="inverse-dynamics (computed torque, fixed estimate), adaptive (the paper's "
                   "law, corrected), slotine-li, pid (winches that wind length) or mpc (model "
                   "predictive control with the tension limits; needs [control] rate_hz)")
    mass = 100 * (1 - gains.ESTIMATE_MASS_SHARE)
    inertia = 100 * (gains.ESTIMATE_INERTIA_SHARE - 1)
    p.add_argument("--estimate", default="table2", metavar="table1|table2|FILE.toml",
                   help="table1: the true parameters (the model's, with [model_error]); table2: the "
                   "robot file's [estimate], or "
                   f"without one the platform with {mass:.0f} %% less mass and {inertia:.0f} %% more "
                   "inertia; FILE.toml: the [platform] of another robot file of the same cables, e.g. "
                   "the X-identified.toml of `cablesim identify`, so that the controller starts from "
                   "the identified platform and drives --robot's (default: %(default)s)")
    common.add_trajectory_option(p)
    common.add_out_option(p)
    common.add_run_options(p)
    common.add_figures_option(p)
    p.add_argument("--animate", metavar="FILE", default=None,
                   help="also write an animation of the run into --out, cables coloured by tension: "
                   "a plain file name ending in .gif, or .mp4 where ffmpeg is installed (written "
                   "with --no-figures too: it is asked for by name)")
    record = p.add_argument_group(
        "recording", "write the run as a data file (docs/data-files.md) for calibration and "
        "identification, as sensors would read it: seeded additive Gaussian noise")
    record.add_argument("--record", default=None, metavar="FILE.csv",
                        help="data file to write in the output folder: t, pose, applied tensions "
                        "and cable lengths at every step")
    record.add_argument("--position-noise", type=float, default=0.0, metavar="M",
                        help="standard deviation of the recorded positions (default: %(default)s)")
    record.add_argument("--angle-noise", type=float, default=0.0, metavar="DEG",
                        help="standard deviation of the recorded angles (default: %(default)s)")
    record.add_argument("--length-noise", type=float, default=0.0, metavar="M",
                        help="standard deviation of the recorded lengths (default: %(default)s)")
    record.add_argument("--tension-noise", type=float, default=0.0, metavar="N",
                        help="standard deviation of the recorded tensions (default: %(default)s)")
    p.set_defaults(run=run)  # --seed (common.add_run_options) seeds this noise too


def record_name(args: argparse.Namespace) -> str | None:
    """The file name of --record, checked before the run; the noise options with it."""
    noise = {"--position-noise": args.position_noise, "--angle-noise": args.angle_noise,
             "--length-noise": args.length_noise, "--tension-noise": args.tension_noise}
    for option, value in noise.items():
        if not (math.isfinite(value) and value >= 0):
            raise ValueError(f"{option} must be a standard deviation ≥ 0, got {value}")
    if args.record is None:
        given = [option for option, value in noise.items() if value]
        if given:
            raise ValueError(f"{', '.join(given)} only apply to a recording: add --record FILE.csv")
        return None
    name = Path(args.record).name
    if name != args.record or not name.endswith(".csv") or name.startswith("."):
        raise ValueError(f"--record must be a plain file name ending in .csv (it is written inside "
                         f"the output folder, beside the run's other files), got {args.record!r}")
    return name


def recorded(cfg, result: SimulationResult, args: argparse.Namespace) -> datafile.Run:
    """What the sensors read during the run: the pose, the tensions the winches pulled with
    and the cable lengths, with the noise asked for."""
    robot = cfg.robot
    angle = math.radians(args.angle_noise)
    return datafile.record(
        result.times, poses=result.q, tensions=result.applied, lengths=robot.cable_lengths(result.q),
        noise={"poses": [args.position_noise] * 3 + [angle] * 3, "lengths": args.length_noise,
               "tensions": args.tension_noise},
        seed=args.seed)


def animation_name(args: argparse.Namespace) -> str | None:
    """The file name of --animate, checked before the run."""
    if args.animate is None:
        return None
    name = Path(args.animate).name
    if name != args.animate or Path(name).suffix not in (".gif", ".mp4") or name.startswith("."):
        raise ValueError(f"--animate must be a plain file name ending in .gif or .mp4 (it is written "
                         f"inside the output folder), got {args.animate!r}")
    if Path(name).suffix == ".mp4":
        from cablesim.report import scene

        if not scene.can_write_mp4():
            raise ValueError(f"--animate {name}: writing MP4 needs ffmpeg, which is not installed "
                             "(not on PATH); install it or write a .gif")
    return name


def estimate_from(cfg, estimate: str) -> tuple[scenario.RobotConfig, str, list[str]]:
    """(cfg, "table1" or "table2", input files) for --estimate: a robot file's platform
    becomes cfg's [estimate] (then "table2"), so that the run's robot.toml redoes it."""
    if estimate in ESTIMATES:
        return cfg, estimate, []
    if not estimate.endswith(".toml"):
        raise ValueError(f"--estimate must be table1, table2 or a robot file (.toml), got {estimate!r}")
    other = robot_file.load(estimate)
    if other.robot.n_cables != cfg.robot.n_cables:
        raise ValueError(f"--estimate {estimate}: the robot {other.robot.name!r} has "
                         f"{other.robot.n_cables} cables, --robot {cfg.robot.name!r} "
                         f"{cfg.robot.n_cables}; give the file of this robot's platform")
    if not (np.allclose(other.robot.platform_anchors, cfg.robot.platform_anchors, atol=1e-6)
            and np.allclose(other.robot.base_anchors, cfg.robot.base_anchors, atol=1e-6)):
        print(f"note: --estimate {estimate} has other anchors than --robot; only its platform "
              "(mass, centre of mass, inertia) is used", file=sys.stderr)
    params = other.robot.params
    if params.size > cfg.robot.params.size:  # a robot file's estimate has no centre of mass of its own
        params, center = about_center_of_mass(params)
        print(f"note: --robot {cfg.robot.name!r} has its centre of mass at the reference point (7 "
              f"parameters): the estimate's centre of mass {np.round(center, 6).tolist()} m is dropped",
              file=sys.stderr)
    return dataclasses.replace(cfg, estimate=params), "table2", [estimate]


def run_one(cfg, controller: str, estimate: str, args: argparse.Namespace, label: str,
            keep_going: bool = False) -> SimulationResult:
    """One run of the robot file's trajectory on its plant (robot, sensors, actuators,
    events), by a controller on its model of the robot ([model_error]) at its rate, from the
    model's parameters (table1) or its [estimate] (table2). It stops where it leaves its
    limits unless ``keep_going``, --keep-going or the robot file's [simulation] keep_going."""
    law = controller_for(cfg, controller, estimate, args.dt)
    keep_going = keep_going or getattr(args, "keep_going", False)
    duration = cfg.trajectory.duration if args.duration is None else args.duration
    if duration > cfg.trajectory.duration:
        print(f"note: the trajectory ends at t = {cfg.trajectory.duration:g} s; the desired pose "
              f"holds its final value until --duration {duration:g} s", file=sys.stderr)
    notes = [*rigid_cable_notes(cfg.robot, cfg.plant.actuators.control), *late_events(cfg.plant, duration)]
    for note in notes:
        print(f"note: {note}", file=sys.stderr)
    result = simulate(cfg.plant, law, cfg.trajectory, duration=duration, dt=args.dt, seed=args.seed,
                      progress=common.ProgressBar(label), keep_going=keep_going or None)
    result.initial_estimate = estimate
    return result


def run(args: argparse.Namespace) -> int:
    record = record_name(args)  # the options first: nothing is run for a misspelt one
    animation = animation_name(args)
    cfg, inputs = common.load_robot(args)
    cfg, estimate, estimate_files = estimate_from(cfg, args.estimate)
    inputs += estimate_files
    check_target(args.out, inputs)  # the --estimate file may not be in --out either
    kind = "exact" if estimate == "table1" else "from_file" if estimate_files else "uncertain"
    key = f"{args.controller.replace('-', '_')}_{kind}"
    result = run_one(cfg, args.controller, estimate, args, key)
    if estimate_files:
        result.initial_estimate = "custom"
    provenance = common.provenance(args, cfg, engine=result.engine, dt_s=args.dt, seed=args.seed)
    with common.results_folder(args, cfg, inputs, provenance) as out:
        written = write_run(out, cfg, result, args.estimate, args.dt, key, provenance,
                            figures=args.figures)
        if record:
            datafile.write_run(out / record, recorded(cfg, result, args), comments=[
                f"{provenance['command']}", f"robot: {cfg.source}",
                f"noise (1σ): positions {args.position_noise} m, angles {args.angle_noise} deg, "
                f"lengths {args.length_noise} m, tensions {args.tension_noise} N; seed {args.seed}"])
            written.append(record)
        if animation:
            from cablesim.report import scene

            title = f"{args.controller} on {cfg.robot.name}, from {args.estimate}"
            scene.animate_run(cfg.robot, result.times, result.q, result.tensions, out / animation,
                              title, progress=common.ProgressBar(f"animation, {scene.MAX_FRAMES} frames"))
            written.append(animation)
    print(common.results_table({key: result}))
    print(f"Wrote {Path(args.out)}/: {', '.join(written)}")
    report = common.limit_report(key, result)
    if report is not None:  # on stderr, once: the run left its limits (and stopped, or went on)
        print(f"cablesim: {report}", file=sys.stderr)
    return 1 if result.stopped else 0  # stopped: results written, but the run did not reach its end


def write_run(out: Path, cfg, result: SimulationResult, estimate: str, dt: float, key: str,
              provenance: dict, extra: dict | None = None, figures: bool = True) -> list[str]:
    """The folder of one run: its data, figures (unless ``figures`` is False) and
    summary.json (with ``extra`` added); the names of the files written."""
    output.write_arrays(out / f"{key}.npz", result.arrays())
    written = write_figures(out, cfg, result, estimate) if figures else []
    common.write_run_summary(out, provenance, cfg, dt, {key: result.summary()}, written, extra)
    return [f.name for f in written] + [f"{key}.npz", "summary.json"]


def write_figures(out: Path, cfg, result: SimulationResult, estimate: str) -> list[Path]:
    """tracking.png, errors.png, tensions.png and estimates.png of one run."""
    from cablesim.report import plots

    title = f"{result.controller} on {cfg.robot.name}, from {estimate}"
    return plots.write_all([  # the slowest first
        lambda: plots.tracking([result], [result.controller], out / "tracking.png", title),
        lambda: plots.errors([result], [result.controller], out / "errors.png", title),
        lambda: plots.tensions(result, out / "tensions.png", title,
                               (cfg.robot.tension_min, cfg.robot.tension_max)),
        lambda: plots.estimates(result, cfg.robot.params, out / "estimates.png", title,
                                cfg.plant.mass_history(result.times)),
    ])
