"""`cablesim excite`: design the run to record for identification."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from cablesim import memory
from cablesim.cli import common
from cablesim.identification.excitation import BAND_HZ, design_excitation
from cablesim.io import datafile, output
from cablesim.model.parameters import MODELS
from cablesim.report import plots

TRAJECTORY_FILE = "excitation.csv"


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser(
        "excite", help="design an excitation trajectory for identification",
        description="Design a band-limited Fourier-series trajectory (at most "
        f"{BAND_HZ:g} Hz) from and to rest at a home pose that makes the platform's parameters "
        "identifiable: it minimises the condition number of the stacked regressor (and keeps its "
        "smallest singular value large) within the dynamic wrench-feasible workspace and the frame a "
        "run must stay in ([simulation] frame_min, frame_max). Writes "
        f"{TRAJECTORY_FILE} (for `simulate --trajectory` and robot files), a figure and summary.json.")
    common.add_robot_option(p)
    p.add_argument("--duration", type=common.positive_seconds, required=True, metavar="S",
                   help="length of the run (s); whole periods of about 10 s")
    p.add_argument("--home", default=None, metavar="x,y,z,θ1,θ2,θ3",
                   help="where the motion starts and ends at rest: position in m, angles in degrees "
                   "(default: the middle of the robot file's trajectory, unrotated)")
    p.add_argument("--model", choices=list(MODELS), default="rho10",
                   help="the parameters to identify (default: %(default)s)")
    p.add_argument("--seed", type=int, default=0, help="seed of the optimiser's start (default: %(default)s)")
    common.add_out_option(p)
    common.add_figures_option(p)
    p.set_defaults(run=run)


def home_pose(args: argparse.Namespace, cfg) -> np.ndarray:
    """--home (m, degrees), or the middle of the robot file's trajectory, unrotated."""
    if args.home is not None:
        values = common.angles_deg("--home", args.home, count=6)
        return np.array([*values[:3], *(math.radians(v) for v in values[3:])])
    trajectory = cfg.trajectory
    q, _, _ = trajectory.evaluate(np.linspace(0.0, trajectory.duration, 401))
    return np.concatenate([0.5 * (q[:, :3].min(axis=0) + q[:, :3].max(axis=0)), np.zeros(3)])


# Memory per second of the designed run (measured: about 150 kB/s at 2000 s, from the
# sampled table, its file, the regressor and the figure's dynamic margins).
BYTES_PER_SECOND = 200e3


def run(args: argparse.Namespace) -> int:
    from cablesim.analysis.workspace import trajectory_margins

    memory.require(BYTES_PER_SECOND * args.duration, f"an excitation of --duration {args.duration:g} s",
                   "design a shorter one (whole periods of about 10 s; a few minutes identify a platform)")
    cfg, inputs = common.load_robot(args)
    robot = cfg.robot
    home = home_pose(args, cfg)
    excitation = design_excitation(robot, args.duration, home, model=args.model, seed=args.seed,
                                   compare_with=cfg.trajectory, frame=cfg.loop.limits.box(robot))
    designed = excitation.trajectory
    table = designed.sampled()
    provenance = common.provenance(args, cfg, seed=args.seed)
    summary = excitation.summary()
    with common.results_folder(args, cfg, inputs, provenance) as out:
        datafile.write_run(out / TRAJECTORY_FILE, datafile.Run(t=table.times, poses=table.poses), comments=[
            provenance["command"], f"robot: {cfg.source}",
            f"excitation for {args.model}: {designed.harmonics} harmonics of {1 / designed.period:g} Hz, "
            f"{designed.periods} period(s); condition number {excitation.condition_number:.4g}",
            "a trajectory file: simulate --trajectory FILE, or [trajectory] kind = \"file\" in a robot file"])
        figures = []
        if args.figures:
            times = np.linspace(0.0, designed.duration, int(round(designed.duration / 0.01)) + 1)
            margins = trajectory_margins(robot, designed, times=times, dynamic=True)
            q, qd, qdd = designed.evaluate(times)
            figures.append(plots.excitation(
                times, q, robot.inverse_dynamics(q, qd, qdd), margins.margin,
                (robot.tension_min, robot.tension_max), out / "excitation.png",
                f"excitation of {robot.name} for {args.model}: condition number "
                f"{excitation.condition_number:.3g} (robot file's trajectory "
                f"{excitation.robot_condition_number:.3g})").name)
        output.write_json(out / "summary.json", {
            "provenance": provenance, "robot": robot.describe(), "home": home.tolist(), **summary,
            "trajectory_file": TRAJECTORY_FILE, "figures": figures})
    print(f"condition number of the scaled regressor ({args.model}): robot file's trajectory "
          f"{excitation.robot_condition_number:.4g}, optimiser's start "
          f"{excitation.start_condition_number:.4g}, designed {excitation.condition_number:.4g}")
    print(f"smallest singular value per sample: start {excitation.start_sigma_min:.3g}, designed "
          f"{excitation.sigma_min:.3g}; dynamic capacity margin ≥ {excitation.margin_min_N:.3g} N")
    print(f"Wrote {Path(args.out)}/: {', '.join([TRAJECTORY_FILE, *figures, 'summary.json'])}")
    return 0
