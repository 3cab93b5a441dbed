"""`cablesim simulate`: one closed-loop run with figures, data and summary.json."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from cablesim import defaults, plots
from cablesim.cli import common
from cablesim.controllers import CONTROLLERS, make_controller
from cablesim.simulator import SimulationResult, simulate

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
                   "law, corrected) or slotine-li")
    mass = 100 * (1 - defaults.ESTIMATE_MASS_SHARE)
    inertia = 100 * (defaults.ESTIMATE_INERTIA_SHARE - 1)
    p.add_argument("--estimate", choices=ESTIMATES, default="table2",
                   help="table1: the true parameters (the model's, with [model_error]); table2: the "
                   "robot file's [estimate], or "
                   f"without one the platform with {mass:.0f} %% less mass and {inertia:.0f} %% more "
                   "inertia (default: %(default)s)")
    common.add_out_option(p)
    common.add_run_options(p)
    p.set_defaults(run=run)


def run_one(cfg, controller: str, estimate: str, args: argparse.Namespace, label: str) -> SimulationResult:
    """One run of the robot file's trajectory on its plant (robot, sensors, actuators,
    events), by a controller on its model of the robot ([model_error]) at its rate, from the
    model's parameters (table1) or its [estimate] (table2)."""
    model = cfg.model_robot
    initial = model.params if estimate == "table1" else cfg.estimate
    law = make_controller(controller, model, cfg.trajectory, initial, cfg.gains,
                          rate_hz=cfg.loop.control_rate_hz)
    duration = cfg.trajectory.duration if args.duration is None else args.duration
    if duration > cfg.trajectory.duration:
        print(f"note: the trajectory ends at t = {cfg.trajectory.duration:g} s; the desired pose "
              f"holds its final value until --duration {duration:g} s", file=sys.stderr)
    result = simulate(cfg.plant, law, duration=duration, dt=args.dt, seed=args.seed,
                      progress=common.ProgressBar(label))
    result.initial_estimate = estimate
    return result


def run(args: argparse.Namespace) -> int:
    cfg, inputs = common.load_robot(args)
    key = f"{args.controller.replace('-', '_')}_{'exact' if args.estimate == 'table1' else 'uncertain'}"
    result = run_one(cfg, args.controller, args.estimate, args, key)
    provenance = common.provenance(args, cfg, engine=result.engine, dt_s=args.dt, seed=args.seed)
    with common.results_folder(args, cfg, inputs, provenance) as out:
        np.savez_compressed(out / f"{key}.npz", **result.arrays())  # type: ignore[arg-type]
        title = f"{args.controller} on {cfg.robot.name}, from {args.estimate}"
        figures = [
            plots.tracking([result], [args.controller], out / "tracking.png", title),
            plots.errors([result], [args.controller], out / "errors.png", title),
            plots.tensions(result, out / "tensions.png", title,
                           (cfg.robot.tension_min, cfg.robot.tension_max)),
            plots.estimates(result, cfg.robot.params, out / "estimates.png", title),
        ]
        common.write_run_summary(out, provenance, cfg, args.dt, {key: result.summary()}, figures)
    print(common.results_table({key: result}))
    print(f"Wrote {Path(args.out)}/: {', '.join(f.name for f in figures)}, {key}.npz, summary.json")
    return 0
