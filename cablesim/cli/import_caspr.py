"""`cablesim import caspr BODIES.xml CABLES.xml --out FILE.toml`: a robot file from CASPR's
model files (cablesim.caspr)."""

from __future__ import annotations

import argparse

from cablesim import caspr, config


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("import", help="write a robot file from another tool's model files",
                            description="Write a cablesim robot file from another tool's model files.")
    formats = p.add_subparsers(dest="format", required=True, metavar="FORMAT")
    q = formats.add_parser(
        "caspr", help="CASPR's body and cable XML of a single-link spatial robot",
        description="Read CASPR's body XML (one link_rigid on a SPATIAL_EULER_XYZ joint) and "
        "cable XML (one cable set of cable_ideal cables) and write a cablesim robot file whose "
        "comments say where each value came from, with a trajectory proposed inside the dynamic "
        "wrench-feasible workspace. Swivel pulleys (base_rotating_pulley) become the robot file's "
        "pulleys; anything the model cannot hold (screw-drive pulleys, more links, elastic cables, a "
        "model in millimetres) is refused by name. An existing --out is replaced only if this command "
        "wrote it; FIFOs, devices and folders are refused.",
    )
    q.add_argument("bodies", metavar="BODIES.xml", help="CASPR bodies file")
    q.add_argument("cables", metavar="CABLES.xml", help="CASPR cables file")
    q.add_argument("--cable-set", default=None, metavar="NAME",
                   help="the cable set to import (default: the file's default_cable_set)")
    q.add_argument("--name", default=None, help="the robot's name (default: from the bodies file's name)")
    q.add_argument("--out", required=True, metavar="FILE.toml", help="the robot file to write")
    q.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    text = caspr.import_caspr(args.bodies, args.cables, args.cable_set, name=args.name)
    path = caspr.write_robot_file(text, args.out)
    cfg = config.load(path)
    robot = cfg.robot
    print(f"Wrote {path}: {robot.name!r}, {robot.n_cables} cables, {robot.params[0]:g} kg, "
          f"tensions {robot.tension_min.min():g}..{robot.tension_max.max():g} N ({robot.tension_method})")
    if "\n[trajectory]" not in text:
        print("  no trajectory proposed; the file says why")
    print(f"  try: cablesim check {path}; cablesim simulate --robot {path} --controller adaptive --out run")
    return 0
