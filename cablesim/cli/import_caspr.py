"""`cablesim import caspr BODIES.xml CABLES.xml --out FILE.toml`: a robot file from CASPR's
model files (cablesim.io.caspr)."""

from __future__ import annotations

import argparse
from pathlib import Path

from cablesim.io import caspr, datafile, output, robot_file
from cablesim.io.datafile import read_trajectory


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("import", help="write a robot file from another tool's model files",
                            description="Write a cablesim robot file from another tool's model files.")
    formats = p.add_subparsers(dest="format", required=True, metavar="FORMAT")
    q = formats.add_parser(
        "caspr", help="CASPR's body and cable XML of a single-link spatial robot",
        description="Read CASPR's body XML (one link_rigid on a SPATIAL_EULER_XYZ joint) and "
        "cable XML (one cable set of cable_ideal cables) and write a cablesim robot file whose "
        "comments say where each value came from, with a trajectory proposed inside the dynamic "
        "wrench-feasible workspace. The joint's range of x, y, z becomes the robot's frame ([simulation]) "
        "and workspace grid ([workspace]); swivel pulleys (base_rotating_pulley) become the robot file's "
        "pulleys; anything the model cannot hold (screw-drive pulleys, more links, elastic cables, a "
        "model in millimetres) is refused by name. An existing --out is replaced only if this command "
        "wrote it; FIFOs, devices and folders are refused.",
    )
    q.add_argument("bodies", metavar="BODIES.xml", help="CASPR bodies file")
    q.add_argument("cables", metavar="CABLES.xml", help="CASPR cables file")
    q.add_argument("--cable-set", default=None, metavar="NAME",
                   help="the cable set to import (default: the file's default_cable_set)")
    q.add_argument("--name", default=None, help="the robot's name (default: from the bodies file's name)")
    q.add_argument("--trajectory", default=None, metavar="ID",
                   help="follow CASPR's joint trajectory ID of <model>_trajectories.xml beside BODIES.xml "
                   "(quintic, cubic or linear spline), written as a table FILE_ID.csv beside --out, "
                   "instead of cablesim's proposal")
    q.add_argument("--out", required=True, metavar="FILE.toml", help="the robot file to write")
    q.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    trajectory, table = None, None
    if args.trajectory is not None:
        trajectory = caspr.read_trajectory(caspr.read_model(args.bodies, args.cables, args.cable_set),
                                           args.trajectory)
        table = Path(args.out).with_name(caspr.trajectory_file_name(args.out, args.trajectory))
    text = caspr.import_caspr(args.bodies, args.cables, args.cable_set, name=args.name, trajectory=trajectory,
                              trajectory_file=table.name if table else None)
    if trajectory is not None and table is not None:
        output.check_marked_target(args.out, caspr.MARKER, "`cablesim import caspr`", "robot file")
        comment = f"{caspr.MARKER}: CASPR's trajectory {args.trajectory!r} of {Path(trajectory.path).name}"
        output.write_marked_file(datafile.format_run(trajectory.run(), [comment.removeprefix("# ")]), table,
                                 caspr.MARKER, "`cablesim import caspr`", "trajectory file",
                                 check=read_trajectory, example="trajectory.csv")
        print(f"Wrote {table}: {len(trajectory.times)} poses over {trajectory.times[-1]:g} s")
    path = caspr.write_robot_file(text, args.out)
    cfg = robot_file.load(path)
    robot = cfg.robot
    print(f"Wrote {path}: {robot.name!r}, {robot.n_cables} cables, {robot.params[0]:g} kg, "
          f"tensions {robot.tension_min.min():g}..{robot.tension_max.max():g} N ({robot.tension_method})")
    if "\n[trajectory]" not in text:
        print("  no trajectory proposed; the file says why")
    print(f"  try: cablesim check {path}; cablesim simulate --robot {path} --controller adaptive --out run")
    return 0
