"""`cablesim stiffness FILE --pose ...`: the platform at rest on elastic or sagging cables at
a pose, its stiffness and its lowest vibration modes (cablesim.model.statics); with --out,
the lowest frequency over the horizontal slice through that pose (cablesim.analysis.stiffness)."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from cablesim.cli import common


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("stiffness", help="the platform's vibration modes on elastic or sagging cables",
                            description="Wind each cable to the tension the robot's distribution gives "
                            "for the platform's weight at a pose, find the pose the platform rests at on "
                            "those lengths, and print its wound lengths, its tensions at the platform and "
                            "at the base, and its lowest vibration modes (frequency, damping ratio) from "
                            "the stiffness and mass matrices there. Every cable of the robot file must "
                            "have an elastic or catenary model (docs/cables.md).")
    p.add_argument("robot", metavar="NAME|FILE", help="robot TOML file or built-in robot name")
    p.add_argument("--pose", default=None, metavar="x,y,z,θ1,θ2,θ3",
                   help="platform pose: position in m, angles in degrees (default: the start of "
                   "the robot file's trajectory)")
    p.add_argument("--modes", type=int, default=6, choices=range(1, 7), metavar="1..6",
                   help="how many of the lowest modes to print (default: %(default)s)")
    p.add_argument("--out", default=None, metavar="DIR",
                   help="also map the lowest eigenfrequency over the x, y of the robot file's "
                   "[workspace] box at the pose's height and orientation into DIR "
                   "(stiffness_xy.png, stiffness.npz, summary.json)")
    p.add_argument("--resolution", type=int, default=21, metavar="R",
                   help="grid points per axis of the map (default: %(default)s)")
    common.add_figures_option(p)
    p.set_defaults(run=run)


def _pose_text(q: np.ndarray) -> str:
    return (f"[{', '.join(f'{v:.6g}' for v in q[:3])}] m, "
            f"[{', '.join(f'{math.degrees(v):.6g}' for v in q[3:])}]°")


def _row(values: np.ndarray, digits: int = 4) -> str:
    return ", ".join(f"{v:.{digits}g}" for v in values)


def run(args: argparse.Namespace) -> int:
    from cablesim.model import statics

    cfg, inputs = common.load_robot(args)
    if args.resolution < 2:
        raise ValueError(f"--resolution must be at least 2 grid points per axis, got {args.resolution}")
    if args.pose is None:
        q = cfg.trajectory.evaluate(0.0)[0]
    else:
        values = common.angles_deg("--pose", args.pose, count=6)
        q = np.array([*values[:3], *(math.radians(v) for v in values[3:])])
    analysis = statics.static_analysis(cfg.robot, q)
    found = analysis.equilibrium
    modes = analysis.modes
    moved = found.q - analysis.pose
    print(f"{cfg.robot.name}: the platform at rest on its cables")
    print(f"  pose asked          {_pose_text(analysis.pose)}")
    print(f"  rests at            {_pose_text(found.q)} (moved {1e3 * np.linalg.norm(moved[:3]):.3g} mm, "
          f"{math.degrees(float(np.abs(moved[3:]).max())):.3g}°)")
    print(f"  wound lengths (m)   {_row(analysis.lengths, 6)}")
    print(f"  tensions (N)        at the platform {_row(found.tensions_platform)}")
    print(f"                      at the base     {_row(found.tensions_base)}")
    print("  mode  frequency (Hz)  damping ratio")
    for k in range(args.modes):
        frequency = modes.frequencies_hz[k]
        text = "unstable" if math.isnan(frequency) else f"{frequency:.6g}"
        print(f"  {k + 1:>4}  {text:>14}  {modes.damping_ratios[k]:>13.4f}")
    if args.out is not None:
        from cablesim.report.stiffness import write_stiffness_report

        provenance = common.provenance(args, cfg, seed=None)
        with common.results_folder(args, cfg, inputs, provenance) as out:
            summary = write_stiffness_report(
                cfg, out, float(q[2]), q[3:], args.resolution, figures=args.figures,
                progress=common.ProgressBar(f"stiffness, {args.resolution}² grid"))
        print(json.dumps(summary, indent=2))
        print(f"Wrote {Path(args.out)}/")
    return 0
