"""What the commands share: robot and run options, progress, provenance, the results table."""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import math
import shlex
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from cablesim import __version__
from cablesim.io import robot_file
from cablesim.io.datafile import read_trajectory
from cablesim.io.output import atomic_directory, check_target, write_atomically, write_json
from cablesim.model.patterns import require_spatial
from cablesim.model.trajectories import SampledTrajectory
from cablesim.sim import scenario
from cablesim.sim.simulator import SimulationResult

# The commands that take a robot of any motion pattern (the others run the 3R3T closed loop or its
# identification and planning).
PATTERN_COMMANDS = ("check", "workspace", "show")


class ProgressBar:
    """A one-line progress bar on stderr; plain lines when stderr is not a terminal (a log):
    one per tenth done once the work has taken :data:`QUIET_S`, so that a long run's log
    shows it is moving and a short one's holds only its "done" line."""

    QUIET_S = 10.0

    def __init__(self, label: str, width: int = 30) -> None:
        self.label, self.width = label, width
        self.interactive = sys.stderr.isatty()
        self.start = time.perf_counter()
        self.finished = False
        self.reported = 0  # tenths already in the log

    def __call__(self, fraction: float) -> None:
        if self.finished:
            return
        self.finished = fraction >= 1.0
        elapsed = time.perf_counter() - self.start
        if self.interactive:
            filled = int(self.width * fraction)
            bar = "#" * filled + "-" * (self.width - filled)
            sys.stderr.write(f"\r  {self.label:<28} [{bar}] {100 * fraction:5.1f}%")
            if fraction >= 1.0:
                sys.stderr.write(f"  {elapsed:.1f} s\n")
            sys.stderr.flush()
        elif fraction >= 1.0:
            print(f"  {self.label:<28} done in {elapsed:.1f} s", file=sys.stderr)
        elif int(10 * fraction) > self.reported and elapsed >= self.QUIET_S:
            self.reported = int(10 * fraction)
            print(f"  {self.label:<28} {100 * fraction:3.0f} % after {elapsed:.0f} s", file=sys.stderr,
                  flush=True)


def add_robot_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--robot", default=None, metavar="NAME|FILE",
                   help="built-in robot name (see `cablesim robots`) or robot TOML file "
                   "(default: the default robot)")


def add_out_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", required=True, metavar="DIR",
                   help="output folder: created, or replaced atomically if cablesim wrote it")


def add_cluster_options(p: argparse.ArgumentParser) -> None:
    """--scheduler and --workers: where a command's Dask tasks run."""
    p.add_argument("--scheduler", metavar="ADDRESS", default=None,
                   help="a running Dask scheduler, e.g. tcp://HOST:8786 (default: a local cluster)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="worker processes of the local cluster (default: one per core)")


def add_figures_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--no-figures", dest="figures", action="store_false",
                   help="write no figures, only the data and summary.json (its \"figures\" list is "
                   "empty); the figures take most of a short run's time")


def positive(expected: str) -> Callable[[str], float]:
    """An argparse type: a positive, finite number; its error says it ``expected`` that."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        if not (math.isfinite(value) and value > 0):
            raise argparse.ArgumentTypeError(f"expected {expected}, got {text!r}")
        return value

    return parse


positive_seconds = positive("a positive number of seconds")


def add_run_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--duration", type=positive_seconds, default=None, metavar="S",
                   help="simulated seconds (default: the trajectory's duration); past the "
                   "trajectory's end the desired pose holds its final value")
    p.add_argument("--dt", type=positive_seconds, default=1e-3, metavar="S",
                   help="RK4 step, must divide the duration (default: %(default)s)")
    p.add_argument("--force", action="store_true",
                   help="run even if the desired motion leaves the dynamic wrench-feasible workspace "
                   "(the tensions it needs, accelerations included, outside the limits)")
    p.add_argument("--seed", type=int, default=0,
                   help="seed of the noise of the robot's sensors (and of a --record), recorded in "
                   "summary.json (default: %(default)s)")
    p.add_argument("--keep-going", action="store_true",
                   help="run on to the end when the platform leaves the robot's frame or the floor, "
                   "a cable's length leaves its range or the orientation error exceeds 90° "
                   "([simulation] in the robot file); the first violation is still reported "
                   "(default: stop there, as [simulation] keep_going says)")


def add_trajectory_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--trajectory", dest="trajectory_file", default=None, metavar="FILE.csv",
                   help="follow the poses of this file (t, x … theta3 in the data-file layout: "
                   "waypoints or a sampled table, e.g. from `cablesim excite`) instead of the robot "
                   "file's trajectory")


def load_robot(args: argparse.Namespace) -> tuple[scenario.RobotConfig, list[str]]:
    """The robot file of --robot (with the trajectory of --trajectory FILE, where the command
    has it) and the input files of the run. A --out that may not be written, and (unless
    --force) a desired motion the cables cannot hold, are refused here, before any work is
    done."""
    cfg = robot_file.load(args.robot)
    if getattr(args, "command", None) not in PATTERN_COMMANDS:
        require_spatial(cfg.robot.pattern, f"`cablesim {getattr(args, 'command', '')}`")
    inputs = [args.robot] if args.robot is not None and Path(args.robot).is_file() else []
    inputs += named_inputs(cfg)  # the trajectory file a robot file names is an input too
    trajectory_file = getattr(args, "trajectory_file", None)
    if trajectory_file is not None:
        cfg = dataclasses.replace(cfg, trajectory=read_trajectory(trajectory_file))
        inputs.append(trajectory_file)
    if getattr(args, "out", None) is not None:
        check_target(args.out, inputs)
    if hasattr(args, "force") and not args.force:
        from cablesim.analysis.workspace import require_feasible_path

        require_feasible_path(cfg.robot, cfg.trajectory, args.duration)
    return cfg, inputs


def named_inputs(cfg: scenario.RobotConfig) -> list[str]:
    """The files a robot file names and the run reads through it: its trajectory file
    (``[trajectory] kind = "file"``). A --out holding one is refused like one holding the
    robot file itself."""
    source = getattr(cfg.trajectory, "source", "")
    return [source] if isinstance(cfg.trajectory, SampledTrajectory) and source else []


ROBOT_FILE = "robot.toml"


def provenance(args: argparse.Namespace, cfg: scenario.RobotConfig, **extra: Any) -> dict[str, Any]:
    """What redoing the run needs: version, command line, robot (its resolved file is
    :data:`ROBOT_FILE` in the folder), and whatever else the command adds (engine, seed)."""
    return {
        "cablesim_version": __version__,
        "command": shlex.join(["cablesim", *args.argv]),
        "robot": cfg.source,
        "robot_file": ROBOT_FILE,
        "created_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        **extra,
    }


@contextlib.contextmanager
def results_folder(args: argparse.Namespace, cfg: scenario.RobotConfig, inputs: list[str],
                   provenance: dict[str, Any]) -> Iterator[Path]:
    """The command's output folder (atomic, see :mod:`cablesim.io.output`), holding from the
    start the provenance marker and the robot as resolved (every default filled in), so
    that ``--robot OUT/robot.toml`` redoes the run."""
    with atomic_directory(args.out, provenance, inputs) as out:
        write_atomically(out / ROBOT_FILE, robot_file.dump(cfg))
        yield out


def angles_deg(option: str, text: str, count: int = 3) -> tuple[float, ...]:
    """Comma-separated numbers of an option, e.g. θ1,θ2,θ3 in degrees."""
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if len(values) != count or not all(math.isfinite(v) for v in values):
        raise ValueError(f"{option} must be {count} comma-separated finite numbers, got {text!r}")
    return values


def results_table(results: dict[str, SimulationResult]) -> str:
    header = (f"{'scenario':<28} {'rms pos (m)':>12} {'final pos (m)':>13} {'rms ori (°)':>11} "
              f"{'final ori (°)':>13} {'min u (N)':>10} {'max u (N)':>10} {'clamped':>8} "
              f"{'infeasible':>10} {'m̂ (kg)':>8}")
    rows = [header, "-" * len(header)]
    for key, r in results.items():
        s = r.summary()
        rows.append(
            f"{key:<28} {s['rms_position_error_m']:>12.3e} {s['final_position_error_m']:>13.3e} "
            f"{math.degrees(s['rms_orientation_error_rad']):>11.3e} "
            f"{math.degrees(s['final_orientation_error_rad']):>13.3e} "
            f"{s['min_tension_N']:>10.2f} {s['max_tension_N']:>10.2f} {s['clamped_steps']:>8d} "
            f"{s['infeasible_steps']:>10d} {s['final_params'][0]:>8.3f}"
        )
    return "\n".join(rows)  # a run that left its limits is reported on stderr (limit_report)


def limit_report(key: str, result: SimulationResult) -> str | None:
    """One line on a run that left its limits (cablesim.sim.plant.RunLimits), None if it did not."""
    v = result.limit_violation
    if v is None:
        return None
    if v["stopped"]:
        return (f"{key}: stopped at t = {v['time_s']:.3f} s ({v['cause']}): {v['message']}; the results "
                "end there (--keep-going runs on)")
    return (f"{key}: WARNING, from t = {v['time_s']:.3f} s ({v['cause']}): {v['message']} "
            f"({v['samples_outside']} samples outside the limits; the run went on)")


def write_run_summary(out: Path, provenance: dict[str, Any], cfg: scenario.RobotConfig, dt: float,
                      scenarios: dict[str, dict], figures: list[Path], extra: dict | None = None) -> None:
    """summary.json of a folder of simulation runs (``extra``: what a command adds)."""
    write_json(out / "summary.json", {
        "provenance": provenance,
        "robot": cfg.robot.describe() | {"source": cfg.source},
        "trajectory": cfg.trajectory.describe(),
        "dt_s": dt,
        "integrator": "RK4, control evaluated at every stage",
        "scenarios": scenarios,
        "figures": [f.name for f in figures],
        **(extra or {}),
    })
