"""`cablesim retime`: the fastest timing of a path within the tension and winch speed limits."""

from __future__ import annotations

import argparse
import math
import shlex
from pathlib import Path

from cablesim.cli import common
from cablesim.io import datafile, output
from cablesim.planning.retime import DEFAULT_GRID, MAX_GRID, MIN_GRID

TRAJECTORY_FILE = "retimed.csv"
FIGURE_FILE = "velocity.png"
# Distributions that may find no tensions where some exist (cablesim.tensions.distribute).
INCOMPLETE_METHODS = ("closed-form", "puncture")


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser(
        "retime", help="time-optimal timing of a path within the tension and winch speed limits",
        description="Find the fastest timing of the robot's path (the poses of its trajectory, or of "
        "--trajectory FILE, without their timing), from rest to rest, that keeps every tension within "
        "its limits (and the robot file's wrench box held) and every winch within --cable-speed: "
        "TOPP-RA with the facets of the available-wrench polytope as its constraints. Writes "
        f"{TRAJECTORY_FILE} (for `simulate --trajectory` and robot files), {FIGURE_FILE} (the speed "
        "along the path against its limits) and summary.json, with the speed-up over the best uniform "
        "time scaling of the trajectory.")
    common.add_robot_option(p)
    common.add_trajectory_option(p)
    p.add_argument("--cable-speed", type=common.positive("a positive winch speed in m/s"), default=None,
                   metavar="M/S",
                   help="largest winch speed |dl/dt| of every cable (m/s; default: none, robot files "
                   "have no winch speed limit)")
    p.add_argument("--grid", type=int, default=DEFAULT_GRID, metavar="N",
                   help=f"points along the path where the limits are kept, {MIN_GRID} to {MAX_GRID:,} "
                   "(default: %(default)s)")
    p.add_argument("--samples", type=int, default=None, metavar="N",
                   help="rows of the written trajectory, at equal times (default: --grid, or more to "
                   "sample every 2 ms)")
    common.add_out_option(p)
    common.add_figures_option(p)
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from cablesim.planning.retime import retime

    cfg, inputs = common.load_robot(args)
    assert cfg.gains is not None  # common.load_robot refuses the robots of other motion patterns here
    robot = cfg.robot
    retimed = retime(robot, cfg.trajectory, cable_speed=args.cable_speed, grid=args.grid,
                     samples=args.samples, wrench_min=cfg.wrench_min, wrench_max=cfg.wrench_max,
                     progress=common.ProgressBar(f"retime, {args.grid:,} points"))
    provenance = common.provenance(args, cfg, seed=None)
    summary = retimed.summary()
    table = retimed.trajectory
    with common.results_folder(args, cfg, inputs, provenance) as out:
        datafile.write_run(out / TRAJECTORY_FILE, datafile.Run(t=table.times, poses=table.poses), comments=[
            provenance["command"], f"robot: {cfg.source}",
            f"time-optimal timing of the path: {retimed.duration:.6g} s (best uniform time scaling "
            f"{retimed.uniform_duration:.6g} s), smallest dynamic capacity margin "
            f"{retimed.margin_min_N:.4g} N",
            "a trajectory file: simulate --trajectory FILE, or [trajectory] kind = \"file\" in a robot file"])
        figures = []
        if args.figures:
            from cablesim.report.retime import velocity_profile  # matplotlib: only with figures

            figures.append(velocity_profile(retimed, out / FIGURE_FILE).name)
        output.write_json(out / "summary.json", {
            "provenance": provenance, "robot": robot.describe() | {"source": cfg.source},
            "trajectory": cfg.trajectory.describe(), **summary,
            "trajectory_file": TRAJECTORY_FILE, "figures": figures})
    print(f"time-optimal: {retimed.duration:.4g} s for {summary['path_length_m']:.4g} m of path "
          f"({retimed.rounds} plan(s), reserve up to {summary['reserve_max_N']:.3g} N); best uniform time "
          f"scaling {retimed.uniform_duration:.4g} s: {summary['speed_up_over_uniform_scaling']:.3g}× faster")
    if retimed.margin_min_N < 0:
        print(f"warning: the written motion leaves the tension limits by up to {-retimed.margin_min_N:.3g} N "
              "(dynamic capacity margin); `simulate` refuses it without --force; a finer --grid helps")
    if not retimed.within_limits and retimed.margin_min_N >= 0:
        print(f"warning: the written motion runs a winch at {retimed.max_cable_speed:.4g} m/s, past "
              f"--cable-speed {args.cable_speed:g}; a finer --grid helps")
    period = 2 * math.pi / math.sqrt(float(cfg.gains.kp.min()))  # the tracking loop's slowest mode
    if retimed.duration < period:
        print(f"warning: the motion lasts {retimed.duration:.3g} s, less than the period {period:.3g} s of "
              "the slowest mode of the robot's tracking gains (2π/√kp): a law with these gains will not "
              "follow it where its model is off; the limits allow it (a light platform on high ratings), "
              "--cable-speed or lower [tensions] max slow it down")
    if robot.tension_method in INCOMPLETE_METHODS:
        print("note: the timing rides the limits of the tensions that exist; the robot's "
              f"{robot.tension_method} distribution is not complete and may find none near them: follow "
              'it with [tensions] method = "qp" (or an LP method) in the robot file')
    robot_option = [] if args.robot is None else ["--robot", args.robot]
    follow = shlex.join(["cablesim", "simulate", *robot_option, "--trajectory",
                         str(Path(args.out) / TRAJECTORY_FILE), "--out", "DIR"])
    print(f"Wrote {Path(args.out)}/: {', '.join([TRAJECTORY_FILE, *figures, 'summary.json'])}; follow it "
          f"with `{follow}`")
    return 0
