"""`cablesim check FILE`: validate a robot file and print what follows from it."""

from __future__ import annotations

import argparse

import numpy as np

from cablesim import config
from cablesim.tensions import distribute_tensions


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("check", help="validate a robot file, print every problem or its facts",
                            description="Read a robot file (or a built-in name) and print every "
                            "problem in it, or `ok` and the facts that follow: cable count, tension "
                            "method, mass, and whether the trajectory's first pose can be held "
                            "within the tension limits.")
    p.add_argument("robot", metavar="NAME|FILE", help="robot TOML file or built-in robot name")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    cfg = config.load(args.robot)
    robot = cfg.robot
    q0, _, _ = cfg.trajectory.evaluate(0.0)
    weight = robot.gravity_vector(q0)
    structure = robot.structure_matrix(q0)
    method = "qp" if robot.tension_method == "exact" else robot.tension_method
    home = distribute_tensions(structure, weight, robot.tension_min, robot.tension_max, method=method)
    print(f"{cfg.source}: ok")
    print(f"  cables            {robot.n_cables}")
    print(f"  tension method    {robot.tension_method}, limits "
          f"{robot.tension_min.min():g}..{robot.tension_max.max():g} N")
    print(f"  platform mass     {robot.params[0]:g} kg")
    print(f"  trajectory        {cfg.trajectory.describe()['kind']}, {cfg.trajectory.duration:g} s")
    verdict = "held within the limits" if home.feasible else "NOT held within the limits"
    print(f"  first pose        {np.round(q0[:3], 4).tolist()} m: static load {verdict} "
          f"(tensions {home.tensions.min():.3g}..{home.tensions.max():.3g} N)")
    return 0
