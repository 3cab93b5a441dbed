"""`cablesim export c --robot NAME|FILE --out FILE.h`: a robot file's constants as a C
header that examples/c compiles against (cablesim.io.export_c)."""

from __future__ import annotations

import argparse

from cablesim.io import export_c


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("export", help="write a robot file for another program",
                            description="Write a robot file's constants for another program.")
    formats = p.add_subparsers(dest="format", required=True, metavar="FORMAT")
    q = formats.add_parser(
        "c", help="a C header of the robot, its estimate, gains and trajectory for examples/c",
        description="Write a C header with the robot's anchors, pulleys, tension limits and method, "
        "the true platform, the initial estimate, the adaptive law's gains as cablesim's controller "
        "uses them and the paper's trajectory: what examples/c/closed_loop.c compiles against "
        "(make ROBOT=FILE.h run). Robot files with another trajectory or a non-ideal loop are "
        "refused. An existing --out is replaced only if this command wrote it.",
    )
    q.add_argument("--robot", default=None, metavar="NAME|FILE", help="a built-in robot or a robot file "
                   "(default: the default robot)")
    q.add_argument("--out", required=True, metavar="FILE.h", help="the header to write")
    q.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    path = export_c.write_header(args.robot, args.out)
    print(f"Wrote {path}; build examples/c with it: make -C examples/c ROBOT={path.resolve()} run")
    return 0
