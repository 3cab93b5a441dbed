"""`cablesim check FILE`: validate a robot file and print what follows from it."""

from __future__ import annotations

import argparse

from cablesim.io import robot_file
from cablesim.sim import check


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("check", help="validate a robot file, print every problem or its facts",
                            description="Read a robot file (or a built-in name) and print every "
                            "problem in it, or `ok` and the facts that follow: cable count, tension "
                            "method, mass, and whether the trajectory's first pose and its whole path "
                            "can be held statically within the tension limits (with the wrench box).")
    p.add_argument("robot", metavar="NAME|FILE", help="robot TOML file or built-in robot name")
    p.set_defaults(run=run)


def _held(feasible: bool) -> str:
    return "held within the limits" if feasible else "NOT held within the limits"


def run(args: argparse.Namespace) -> int:
    facts = check.check(robot_file.load(args.robot))
    low, high = facts["tension_limits_N"]
    print(f"{facts['source']}: ok")
    print(f"  name              {facts['name']}")
    if "motion" in facts:  # a motion pattern other than 3R3T
        print(f"  motion            {facts['motion']}")
        print(f"  constraint        {facts['constraint']}")
    print(f"  cables            {facts['cables']}")
    floor = f" above a floor of {facts['tension_floor_N']:g} N" if facts["tension_floor_N"] > 0 else ""
    print(f"  tension method    {facts['tension_method']}{floor}, limits {low:g}..{high:g} N")
    print(f"  platform mass     {facts['mass_kg']:g} kg")
    print(f"  cable models      {facts['cable_models']}")
    print(f"  winches           {facts['winches']}")
    print(f"  control           {facts['control']}")
    print(f"  interference      {facts['interference']}")
    print(f"  trajectory        {facts['trajectory']}, {facts['duration_s']:g} s")
    tensions = facts["home_tensions_N"]
    spread = f"; tensions {min(tensions):.3g}..{max(tensions):.3g} N" if tensions else ""
    if "coordinates" in facts:
        values = ", ".join(f"{v:.4g}" for v in facts["home_pose"])
        pose = f"[{', '.join(facts['coordinates'])}] = [{values}] (m, degrees)"
    else:
        x, y, z, *angles = facts["home_pose"]
        pose = f"[{x:.4g}, {y:.4g}, {z:.4g}] m, [{', '.join(f'{a:.4g}' for a in angles)}]°"
    print(f"  first pose        {pose}: "
          f"static load {_held(facts['home_feasible'])} (margin {facts['home_margin_N']:.3g} N{spread})")
    path = ("held within the limits at every pose" if facts["path_feasible"]
            else "NOT held within the limits at some poses")
    events = " with the file's events" if facts["events"] else ""
    print(f"  path              {path}{events} (smallest margin {facts['path_min_margin_N']:.3g} N, "
          f"at t = {facts['path_worst_time_s']:g} s)")
    for phase in facts["events"]:
        held = "held" if phase["path_feasible"] else "NOT held"
        print(f"    from t = {phase['time_s']:g} s  {phase['event']}: the rest of the path {held} "
              f"(smallest margin {phase['min_margin_N']:.3g} N, at t = {phase['worst_time_s']:g} s)")
    for warning in facts["warnings"]:
        print(f"  warning           {warning}")
    return 0
