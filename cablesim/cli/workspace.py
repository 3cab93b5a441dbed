"""`cablesim workspace`: the wrench-feasible workspace as slices, data and summary.json."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from cablesim.cli import common
from cablesim.io import strict
from cablesim.tensions.distribute import METHODS


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("workspace", help="wrench-feasible workspace: slices, data, summary.json",
                            description="Decide over a grid of positions at a fixed orientation "
                            "(the robot file's [workspace] grid_min … grid_max; by default the box of "
                            "its base anchors down to the floor) where the platform's static wrench "
                            "can be held with every tension within its limits, and with what capacity "
                            "margin (N).")
    common.add_robot_option(p)
    p.add_argument("--orientation", default="0,0,0", metavar="θ1,θ2,θ3",
                   help="platform orientation in degrees (default: %(default)s)")
    p.add_argument("--resolution", type=int, default=41, metavar="R",
                   help="grid points per axis (default: %(default)s)")
    p.add_argument("--method", default=None, metavar="NAME",
                   help="tension distribution whose largest tensions are mapped (tensions_xy.png, "
                   "summary.json): one of " + ", ".join(METHODS) + " (default: the robot file's)")
    p.add_argument("--trajectory", action="store_true",
                   help="also check every pose of the robot's trajectory and draw its path")
    common.add_out_option(p)
    common.add_figures_option(p)
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from cablesim.report import workspace  # scipy.spatial and friends: only for this command

    cfg, inputs = common.load_robot(args)
    orientation_deg = common.angles_deg("--orientation", args.orientation)
    if args.method is not None and args.method not in METHODS:
        raise ValueError(f"--method {args.method!r} is no tension distribution method: "
                         f"{strict.hint(args.method, METHODS)}")
    if args.method == "exact" and cfg.robot.n_cables != 6:
        raise ValueError(f'--method "exact" needs exactly 6 cables, robot {cfg.robot.name!r} has '
                         f"{cfg.robot.n_cables}")
    if args.resolution < 2:
        raise ValueError(f"--resolution must be at least 2 grid points per axis, got {args.resolution}")
    provenance = common.provenance(args, cfg, seed=None)
    with common.results_folder(args, cfg, inputs, provenance) as out:
        summary = workspace.write_workspace_report(
            cfg, out, orientation=[math.radians(v) for v in orientation_deg],
            resolution=args.resolution, trajectory=args.trajectory, figures=args.figures, method=args.method,
            progress=common.ProgressBar(f"workspace, {args.resolution}³ grid"),
        )
    print(json.dumps(summary, indent=2))
    print(f"Wrote {Path(args.out)}/")
    return 0
