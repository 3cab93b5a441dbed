"""`cablesim show`: the robot at a pose as a 3-D figure, with its cable lengths."""

from __future__ import annotations

import argparse
import math

import numpy as np

from cablesim.cli import common
from cablesim.io import output
from cablesim.model.patterns import SPATIAL, pattern
from cablesim.model.robot import CableRobot


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("show", help="draw the robot at a pose: frame, anchors, cables, platform",
                            description="Draw the robot at one pose, from the side and from above, "
                            "with its cable lengths; write the figure and summary.json.")
    common.add_robot_option(p)
    p.add_argument("--pose", default=None, metavar="x,y,z,θ1,θ2,θ3",
                   help="platform pose: position in m, angles in degrees, in the robot's motion "
                   "pattern's coordinates (x,z,θ2 for a planar body, x,y,z for a point mass; default: the "
                   "start of the robot file's trajectory)")
    common.add_out_option(p)
    common.add_figures_option(p)
    p.set_defaults(run=run)


def pose_option(text: str, robot: CableRobot | None = None) -> np.ndarray:
    """--pose x,y,z,θ1,θ2,θ3 (m, degrees) as q (m, rad); for a robot of another motion pattern,
    its own coordinates (a planar one's x,z,θ2)."""
    shape = robot.pattern if robot is not None else pattern(SPATIAL)
    values = common.angles_deg("--pose", text, count=shape.dof)
    return np.array([math.radians(v) if i in shape.angle_indices else v for i, v in enumerate(values)])


def run(args: argparse.Namespace) -> int:
    from cablesim.analysis.workspace import capacity_margin
    from cablesim.report.scene import draw_robot

    cfg, inputs = common.load_robot(args)
    robot = cfg.robot
    q = (pose_option(args.pose, robot) if args.pose is not None else cfg.trajectory.evaluate(0.0)[0])
    lengths = robot.cable_lengths(q)
    margin = capacity_margin(robot, q, cfg.wrench_min, cfg.wrench_max)
    provenance = common.provenance(args, cfg, seed=None)
    with common.results_folder(args, cfg, inputs, provenance) as out:
        figures = [draw_robot(robot, q, out / "robot.png").name] if args.figures else []
        output.write_json(out / "summary.json", {
            "provenance": provenance,
            "robot": robot.describe() | {"source": cfg.source},
            "pose": ({"position_m": q[:3].tolist(), "angles_deg": np.degrees(q[3:]).tolist()}
                     if robot.pattern.spatial else
                     {"coordinates": list(robot.pattern.coordinates),
                      "values": [math.degrees(v) if i in robot.pattern.angle_indices else float(v)
                                 for i, v in enumerate(q)]}),
            "cable_lengths_m": lengths.tolist(),
            "capacity_margin_N": margin if math.isfinite(margin) else None,
            "figures": figures,
        })
    for i, length in enumerate(lengths):
        print(f"l{i + 1} = {length:.6f} m")
    state = "inside" if margin >= 0 else "outside"
    print(f"capacity margin {margin:.4g} N: {state} the wrench-feasible workspace")
    print(f"Wrote {args.out}/: {', '.join([*figures, 'summary.json', common.ROBOT_FILE])}")
    return 0
