"""`cablesim calibration-poses`: design the poses to measure for calibration."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from cablesim.cli import common
from cablesim.identification.calibration import ESTIMABLE
from cablesim.io import datafile, output

POSES_FILE = "poses.csv"


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser(
        "calibration-poses", help="design the poses to measure for calibration",
        description="Choose poses in the wrench-feasible workspace that make the calibration of the "
        "anchors and encoder offsets well determined: of random feasible candidates, those that "
        "maximise the information (determinant of JᵀJ) of the calibration Jacobian, one by one. "
        f"Writes {POSES_FILE} (t = the pose's number, x … theta3 in the data-file layout): move the "
        "robot to each pose, measure it and the encoder lengths, add columns l1 … ln and run "
        "`cablesim calibrate --data`. Prints the condition number and the σ the poses promise against "
        "as many random poses.")
    common.add_robot_option(p)
    p.add_argument("--count", type=int, required=True, metavar="N", help="poses to measure")
    p.add_argument("--estimate", default=",".join(ESTIMABLE), metavar="WHAT",
                   help=f"what the calibration will estimate, comma-separated of {', '.join(ESTIMABLE)} "
                   "(default: all)")
    p.add_argument("--tilt", type=float, default=math.degrees(0.3), metavar="DEG",
                   help="largest |angle| of the candidates, in degrees (default: %(default).3g)")
    p.add_argument("--candidates", type=int, default=2000, metavar="C",
                   help="random feasible poses to choose from (default: %(default)s)")
    p.add_argument("--noise", type=float, default=1e-4, metavar="M",
                   help="standard deviation of the encoders (m) for the σ printed (default: %(default)s)")
    p.add_argument("--seed", type=int, default=0, help="seed of the candidates (default: %(default)s)")
    common.add_out_option(p)
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from cablesim.identification.calibration import design_poses

    cfg, inputs = common.load_robot(args)
    estimate = [e.strip() for e in args.estimate.split(",") if e.strip()]
    if not estimate or any(e not in ESTIMABLE for e in estimate):
        raise ValueError(f"--estimate must list some of {', '.join(ESTIMABLE)}, got {args.estimate!r}")
    if not (math.isfinite(args.tilt) and 0 < args.tilt < 90):
        raise ValueError(f"--tilt must be an angle in degrees between 0 and 90, got {args.tilt}")
    if not (math.isfinite(args.noise) and args.noise > 0):
        raise ValueError(f"--noise must be a positive standard deviation (m), got {args.noise}")
    design = design_poses(cfg.robot, args.count, np.random.default_rng(args.seed), estimate,
                          candidates=args.candidates, tilt=math.radians(args.tilt))
    provenance = common.provenance(args, cfg, seed=args.seed)
    summary = design.summary()
    with common.results_folder(args, cfg, inputs, provenance) as out:
        numbers = np.arange(1.0, args.count + 1)
        datafile.write_run(out / POSES_FILE, datafile.Run(t=numbers, poses=design.poses),
                           comments=[provenance["command"], f"robot: {cfg.source}",
                                     f"poses to measure for calibrating {', '.join(estimate)}: add the "
                                     "measured lengths as columns l1 … ln (and the measured poses in "
                                     "place of these), then cablesim calibrate --data FILE"])
        output.write_json(out / "summary.json", {"provenance": provenance, **summary,
                                                 "estimate": estimate, "poses_file": POSES_FILE})
    print(f"{args.count} of {args.candidates} feasible poses of {cfg.robot.name}: condition number of the "
          f"scaled calibration Jacobian {design.condition_number:.4g} (random poses "
          f"{design.random_condition_number:.4g})")
    for name, value in summary["median_std_per_noise"].items():
        random = summary["random_median_std_per_noise"][name]
        print(f"  {name}: median σ {1e3 * args.noise * value:.3g} mm at {1e3 * args.noise:g} mm of "
              f"encoder noise (random poses {1e3 * args.noise * random:.3g} mm)")
    print(f"Wrote {Path(args.out)}/: {POSES_FILE}, summary.json")
    return 0
