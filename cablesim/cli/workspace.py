"""`cablesim workspace`: a workspace kind (wrench-feasible by default, closure, static,
interference, or the orientation workspace at a position) as figures, data and summary.json,
and with --trajectory where each condition first breaks along a path."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from cablesim.analysis.kinds import KINDS, MAX_TILT_DEG
from cablesim.cli import common
from cablesim.io import strict
from cablesim.model.patterns import require_spatial
from cablesim.tensions.distribute import METHODS

ORIENTATION = "orientation"


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("workspace", help="workspace kinds: slices, data, summary.json",
                            description="Decide over a grid of positions at a fixed orientation "
                            "(the robot file's [workspace] grid_min … grid_max; by default the box of "
                            "its base anchors down to the floor) where the platform's static wrench "
                            "can be held with every tension within its limits, and with what capacity "
                            "margin (N); or, with --kind, where the cables' wrenches positively span every "
                            "direction (closure), the robot's tension method holds the weight (static), "
                            "no cable touches another or runs through the platform (interference), or "
                            "which orientations at a position satisfy one of these (orientation).")
    common.add_robot_option(p)
    p.add_argument("--orientation", default=None, metavar="θ1,θ2,θ3",
                   help="platform orientation in degrees (default: 0,0,0; for a robot of another motion "
                   "pattern with angles, the trajectory's first orientation)")
    p.add_argument("--resolution", type=int, default=41, metavar="R",
                   help="grid points per axis (default: %(default)s)")
    p.add_argument("--method", default=None, metavar="NAME",
                   help="tension distribution whose largest tensions are mapped (tensions_xy.png, "
                   "summary.json): one of " + ", ".join(METHODS) + " (default: the robot file's)")
    p.add_argument("--kind", default="wrench-feasible", metavar="KIND",
                   help=f"which workspace: one of {', '.join((*KINDS, ORIENTATION))} (default: %(default)s)")
    p.add_argument("--condition", default="wrench-feasible", metavar="KIND",
                   help=f"--kind orientation: the condition the orientations must satisfy, one of "
                   f"{', '.join(KINDS)} (default: %(default)s)")
    p.add_argument("--position", default=None, metavar="x,y,z",
                   help="--kind orientation: the platform's position in m (default: the middle of the "
                   "trajectory's extent)")
    p.add_argument("--tilt", type=float, default=30.0, metavar="DEG",
                   help=f"--kind orientation: θ1 and θ2 range over ±DEG, at most {MAX_TILT_DEG:g} (default: "
                   "%(default)s)")
    p.add_argument("--spin", type=float, default=30.0, metavar="DEG",
                   help="--kind orientation: θ3 ranges over ±DEG, 0 to 180 (default: %(default)s)")
    p.add_argument("--spins", type=int, default=5, metavar="N",
                   help="--kind orientation: values of θ3, one panel each (default: %(default)s)")
    p.add_argument("--trajectory", nargs="?", const="", default=None, metavar="FILE.csv",
                   help="also check every pose of the robot's trajectory (or of FILE.csv) and draw its "
                   "path, and write first_failure.csv: where each condition first breaks along it")
    common.add_out_option(p)
    common.add_figures_option(p)
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from cablesim.report import kinds, workspace  # scipy.spatial and friends: only for this command

    args.trajectory_file = args.trajectory or None  # --trajectory alone: the robot file's
    cfg, inputs = common.load_robot(args)
    if args.orientation is not None:
        orientation_deg = common.angles_deg("--orientation", args.orientation)
    elif cfg.robot.pattern.spatial:
        orientation_deg = (0.0, 0.0, 0.0)
    else:  # a pattern's own angles at its trajectory's start (a tool axis's workspace is tilted)
        orientation_deg = tuple(math.degrees(v) for v in
                                cfg.robot.pattern.embed_pose(cfg.trajectory.evaluate(0.0)[0])[3:])
    if args.method is not None and args.method not in METHODS:
        raise ValueError(f"--method {args.method!r} is no tension distribution method: "
                         f"{strict.hint(args.method, METHODS)}")
    if args.method == "exact" and cfg.robot.n_cables != cfg.robot.dof:
        raise ValueError(f'--method "exact" needs exactly {cfg.robot.dof} cables, robot {cfg.robot.name!r} '
                         f"has {cfg.robot.n_cables}")
    if args.resolution < 2:
        raise ValueError(f"--resolution must be at least 2 grid points per axis, got {args.resolution}")
    if args.kind not in (*KINDS, ORIENTATION):
        raise ValueError(f"--kind {args.kind!r} is no workspace kind: "
                         f"{strict.hint(args.kind, (*KINDS, ORIENTATION))}")
    if args.kind != "wrench-feasible":
        require_spatial(cfg.robot.pattern, f"--kind {args.kind}")  # its slices and grids are 6-DOF's
    if args.condition not in KINDS:
        raise ValueError(f"--condition {args.condition!r} is no condition: "
                         f"{strict.hint(args.condition, KINDS)}")
    if args.kind == ORIENTATION:
        if not 0 < args.tilt <= MAX_TILT_DEG:
            raise ValueError(f"--tilt must be in (0, {MAX_TILT_DEG:g}] degrees (θ2 = ±90° is the Euler "
                             f"singularity), got {args.tilt:g}")
        if not 0 <= args.spin <= 180:
            raise ValueError(f"--spin must be in [0, 180] degrees, got {args.spin:g}")
        if not 1 <= args.spins <= 12:
            raise ValueError(f"--spins must be 1 to 12 panels, got {args.spins}")
    position = None if args.position is None else common.angles_deg("--position", args.position)
    tracked = args.trajectory is not None
    provenance = common.provenance(args, cfg, seed=None)
    with common.results_folder(args, cfg, inputs, provenance) as out:
        if args.kind == "wrench-feasible":  # today's report, with the first failures beside it
            summary = workspace.write_workspace_report(
                cfg, out, orientation=[math.radians(v) for v in orientation_deg],
                resolution=args.resolution, trajectory=tracked, figures=args.figures, method=args.method,
                progress=common.ProgressBar(f"workspace, {args.resolution}³ grid"),
            )
            failures = kinds.write_first_failures(cfg, out, cfg.kind_settings(args.method)) if tracked else []
        elif args.kind == ORIENTATION:
            summary = kinds.write_orientation_report(
                cfg, out, args.condition, position, math.radians(args.tilt), math.radians(args.spin),
                args.resolution, args.spins if args.spin > 0 else 1, trajectory=tracked, figures=args.figures,
                method=args.method,
                progress=common.ProgressBar(f"orientations, {args.resolution}² × {args.spins}"))
            failures = []
        else:
            summary = kinds.write_kind_report(
                cfg, out, args.kind, orientation=[math.radians(v) for v in orientation_deg],
                resolution=args.resolution, trajectory=tracked, figures=args.figures, method=args.method,
                progress=common.ProgressBar(f"{args.kind}, {args.resolution}³ grid"))
            failures = []
    print(json.dumps(summary, indent=2))
    if failures:
        print(kinds.first_failure_table(failures), end="")
    print(f"Wrote {Path(args.out)}/")
    return 0
