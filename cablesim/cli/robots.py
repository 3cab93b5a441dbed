"""`cablesim robots`: the built-in robots, and `--show NAME` to print one's file."""

from __future__ import annotations

import argparse

from cablesim.io import library, robot_file


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("robots", help="list the built-in robots, or print one's file",
                            description="List the built-in robots: cables, platform mass, frame "
                            "size (x × y × z), description and source. With --show NAME, print that "
                            "robot's TOML file: a starting point for a file of your own.")
    p.add_argument("--show", metavar="NAME", default=None, help="print the robot file of NAME")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    if args.show is not None:
        if args.show not in robot_file.robot_names():
            raise ValueError(f"--show: no built-in robot {args.show!r}; choose one of "
                             f"{', '.join(robot_file.robot_names())}")
        print(robot_file.builtin_text(args.show), end="")
        return 0
    print(library.table())
    return 0
