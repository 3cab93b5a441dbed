"""The `cablesim` command line (also `python -m cablesim`)."""

from __future__ import annotations

import argparse
import contextlib
import json
import shutil
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from cablesim import config, plots
from cablesim.controllers import CONTROLLERS, make_controller
from cablesim.simulator import ENGINES, SimulationDiverged, SimulationResult, simulate

ESTIMATES = ("table1", "table2")

# The paper's section IV (DEFAULT_ROBOT.md): key -> (controller, initial estimate).
SCENARIOS = {
    "inverse_dynamics_exact": ("inverse-dynamics", "table1"),
    "adaptive_exact": ("adaptive", "table1"),
    "inverse_dynamics_uncertain": ("inverse-dynamics", "table2"),
    "adaptive_uncertain": ("adaptive", "table2"),
    "slotine_li_uncertain": ("slotine-li", "table2"),
}


class ProgressBar:
    """A one-line progress bar on stderr; plain lines when stderr is not a terminal."""

    def __init__(self, label: str, width: int = 30) -> None:
        self.label, self.width = label, width
        self.interactive = sys.stderr.isatty()
        self.start = time.perf_counter()
        self.finished = False

    def __call__(self, fraction: float) -> None:
        if self.finished:
            return
        self.finished = fraction >= 1.0
        if self.interactive:
            filled = int(self.width * fraction)
            bar = "#" * filled + "-" * (self.width - filled)
            sys.stderr.write(f"\r  {self.label:<28} [{bar}] {100 * fraction:5.1f}%")
            if fraction >= 1.0:
                sys.stderr.write(f"  {time.perf_counter() - self.start:.1f} s\n")
            sys.stderr.flush()
        elif fraction >= 1.0:
            print(f"  {self.label:<28} done in {time.perf_counter() - self.start:.1f} s", file=sys.stderr)


@contextlib.contextmanager
def atomic_directory(target: Path) -> Iterator[Path]:
    """A fresh folder beside ``target`` that replaces it only when the block succeeds;
    on failure it is removed, so no half-written results sit next to good ones."""
    target = target.resolve()
    target.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{target.name}.partial-", dir=target.parent))
    staging.chmod(0o755)  # mkdtemp makes it private; results are for sharing
    try:
        yield staging
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    previous = None
    if target.exists():
        previous = target.with_name(f".{target.name}.previous-{staging.name.rsplit('-', 1)[-1]}")
        target.rename(previous)
    staging.rename(target)
    if previous is not None:
        shutil.rmtree(previous, ignore_errors=True)


def _estimate(cfg: config.RobotConfig, which: str) -> np.ndarray:
    return cfg.robot.params if which == "table1" else cfg.estimate


def _run(cfg: config.RobotConfig, controller: str, estimate: str, duration: float | None,
         dt: float, engine: str, label: str) -> SimulationResult:
    law = make_controller(controller, cfg.robot, cfg.trajectory, _estimate(cfg, estimate), cfg.gains)
    result = simulate(law, duration=duration, dt=dt, engine=engine, progress=ProgressBar(label))
    result.initial_estimate = estimate
    return result


def _write_summary(path: Path, cfg: config.RobotConfig, dt: float, scenarios: dict, **extra) -> None:
    summary = {
        "robot": cfg.robot.describe() | {"source": cfg.source},
        "trajectory": cfg.trajectory.describe(),
        "dt_s": dt,
        "integrator": "RK4, control evaluated at every stage",
        "scenarios": scenarios,
        **extra,
    }
    path.write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")


def reproduce(args: argparse.Namespace) -> None:
    cfg = config.load(args.robot)
    start = time.perf_counter()
    print(f"Reproducing the paper's section IV on robot {cfg.robot.name!r} -> {args.out}")
    results = {key: _run(cfg, controller, estimate, args.duration, args.dt, args.engine, key)
               for key, (controller, estimate) in SCENARIOS.items()}
    with atomic_directory(Path(args.out)) as out:
        for key, result in results.items():
            np.savez_compressed(out / f"{key}.npz", **result.arrays())  # type: ignore[arg-type]
        exact = [results["inverse_dynamics_exact"], results["adaptive_exact"]]
        inverse, adaptive = results["inverse_dynamics_uncertain"], results["adaptive_uncertain"]
        figures = [
            plots.tracking(exact, ["inverse dynamics", "adaptive"], out / "fig04.png",
                           "Fig. 4: no uncertainty (Table 1), inverse dynamics and adaptive"),
            plots.tracking([inverse], ["inverse dynamics"], out / "fig05.png",
                           "Fig. 5: inverse dynamics with Table 2: tracking"),
            plots.errors([inverse], ["inverse dynamics"], out / "fig06.png",
                         "Fig. 6: inverse dynamics with Table 2: tracking error"),
            plots.tracking([adaptive], ["adaptive"], out / "fig07.png",
                           "Fig. 7: adaptive control from Table 2: tracking"),
            plots.errors([adaptive, results["slotine_li_uncertain"]], ["adaptive", "Slotine-Li"],
                         out / "fig08.png", "Fig. 8: adaptive control from Table 2: tracking error"),
            plots.tensions(adaptive, out / "fig09.png", "Fig. 9: cable tensions, adaptive control",
                           (cfg.robot.tension_min, cfg.robot.tension_max)),
            plots.estimates(adaptive, cfg.robot.params, out / "fig10.png",
                            "Fig. 10: parameter estimates, adaptive control from Table 2"),
        ]
        _write_summary(out / "summary.json", cfg, args.dt,
                       {key: r.summary() for key, r in results.items()},
                       figures=[f.name for f in figures])
    print(_table(results))
    print(f"Done in {time.perf_counter() - start:.1f} s. Figures: "
          f"{Path(args.out) / 'fig04.png'} ... fig10.png; data and summary.json beside them.")


def simulate_command(args: argparse.Namespace) -> None:
    cfg = config.load(args.robot)
    key = f"{args.controller.replace('-', '_')}_{'exact' if args.estimate == 'table1' else 'uncertain'}"
    result = _run(cfg, args.controller, args.estimate, args.duration, args.dt, args.engine, key)
    with atomic_directory(Path(args.out)) as out:
        np.savez_compressed(out / f"{key}.npz", **result.arrays())  # type: ignore[arg-type]
        title = f"{args.controller} on {cfg.robot.name}, from {args.estimate}"
        figures = [
            plots.tracking([result], [args.controller], out / "tracking.png", title),
            plots.errors([result], [args.controller], out / "errors.png", title),
            plots.tensions(result, out / "tensions.png", title,
                           (cfg.robot.tension_min, cfg.robot.tension_max)),
            plots.estimates(result, cfg.robot.params, out / "estimates.png", title),
        ]
        _write_summary(out / "summary.json", cfg, args.dt, {key: result.summary()},
                       figures=[f.name for f in figures])
    print(_table({key: result}))
    print(f"Wrote {args.out}/: {', '.join(f.name for f in figures)}, {key}.npz, summary.json")


def workspace_command(args: argparse.Namespace) -> None:
    from cablesim import workspace

    cfg = config.load(args.robot)
    orientation = _angles(args.orientation)
    with atomic_directory(Path(args.out)) as out:
        summary = workspace.write_workspace_report(
            cfg, out, orientation=orientation, resolution=args.resolution, trajectory=args.trajectory,
            progress=ProgressBar(f"workspace, {args.resolution}³ grid"),
        )
    print(json.dumps(summary, indent=2))
    print(f"Wrote {args.out}/")


def robots_command(args: argparse.Namespace) -> None:
    for name in config.robot_names():
        robot = config.load(name).robot
        print(f"{name:<14} {robot.n_cables} cables, m = {robot.params[0]} kg, "
              f"tensions {robot.tension_min.min()}..{robot.tension_max.max()} N ({robot.tension_method})")


def _angles(text: str) -> tuple[float, float, float]:
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if len(values) != 3:
        raise ValueError(f"--orientation must be three angles θ1,θ2,θ3 in radians, got {text!r}")
    return values  # type: ignore[return-value]


def _table(results: dict[str, SimulationResult]) -> str:
    header = (f"{'scenario':<28} {'rms pos (m)':>12} {'final pos (m)':>13} {'min u (N)':>10} "
              f"{'max u (N)':>10} {'clamped':>8} {'infeasible':>10} {'m̂ (kg)':>8}")
    rows = [header, "-" * len(header)]
    for key, r in results.items():
        s = r.summary()
        rows.append(f"{key:<28} {s['rms_position_error_m']:>12.3e} {s['final_position_error_m']:>13.3e} "
                    f"{s['min_tension_N']:>10.2f} {s['max_tension_N']:>10.2f} {s['clamped_steps']:>8d} "
                    f"{s['infeasible_steps']:>10d} {s['final_params'][0]:>8.3f}")
    return "\n".join(rows)


def parser() -> argparse.ArgumentParser:
    top = argparse.ArgumentParser(
        prog="cablesim",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="examples:\n"
        "  cablesim reproduce --out results\n"
        "  cablesim simulate --controller adaptive --estimate table2 --out run1\n"
        "  cablesim simulate --robot suspended8 --controller slotine-li --out run2\n"
        "  cablesim workspace --trajectory --resolution 41 --out ws\n"
        "  cablesim COMMAND --help     (the options of one command)",
        description="Simulate and analyse cable-driven parallel robots. Every command works on\n"
        "the built-in default robot (6 cables, the seed paper's platform) unless --robot\n"
        "names another built-in robot (see `cablesim robots`) or a TOML file (format:\n"
        "cablesim/robots/default.toml).",
    )
    commands = top.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def robot_option(p: argparse.ArgumentParser) -> None:
        p.add_argument("--robot", default=None, metavar="NAME|FILE",
                       help="built-in robot name or robot TOML file (default: the default robot)")

    def run_options(p: argparse.ArgumentParser) -> None:
        p.add_argument("--duration", type=float, default=None, metavar="S",
                       help="simulated seconds (default: the trajectory's duration)")
        p.add_argument("--dt", type=float, default=1e-3, metavar="S", help="RK4 step (default 0.001)")
        p.add_argument("--engine", choices=ENGINES, default="auto",
                       help="fast (compiled; robots with exact or closed-form tensions), reference "
                       "(NumPy, any robot) or auto (default: fast where it applies)")

    p = commands.add_parser("reproduce", help="the paper's section IV: figures 4-10, data, summary.json",
                            description="Run the five scenarios of the paper's section IV "
                            "(inverse dynamics and adaptive control with exact and uncertain "
                            "parameters, plus Slotine-Li) and write fig04.png ... fig10.png, one "
                            ".npz per scenario and summary.json into --out.")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (replaced atomically)")
    robot_option(p)
    run_options(p)
    p.set_defaults(handler=reproduce)

    p = commands.add_parser("simulate", help="one closed-loop run with figures, data and summary.json",
                            description="Simulate one controller tracking the robot's trajectory. "
                            "The plant always uses the true parameters (Table 1 / [platform]); "
                            "--estimate picks what the controller starts from.")
    robot_option(p)
    p.add_argument("--controller", choices=CONTROLLERS, required=True,
                   help="inverse-dynamics (computed torque, fixed estimate), adaptive (the paper's "
                   "law, corrected) or slotine-li")
    p.add_argument("--estimate", choices=ESTIMATES, default="table2",
                   help="table1: the true parameters; table2: the robot file's [estimate] "
                   "(the paper's Table 2 by default)")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (replaced atomically)")
    run_options(p)
    p.set_defaults(handler=simulate_command)

    p = commands.add_parser("workspace", help="wrench-feasible workspace: slices, data, summary.json",
                            description="Decide over a grid of positions at a fixed orientation "
                            "where the platform's static wrench can be held with every tension "
                            "within its limits, and with what capacity margin (N).")
    robot_option(p)
    p.add_argument("--orientation", default="0,0,0", metavar="θ1,θ2,θ3", help="radians (default 0,0,0)")
    p.add_argument("--resolution", type=int, default=41, metavar="R", help="grid points per axis")
    p.add_argument("--trajectory", action="store_true",
                   help="also check every pose of the robot's trajectory and draw its path")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (replaced atomically)")
    p.set_defaults(handler=workspace_command)

    p = commands.add_parser("robots", help="list the built-in robots")
    p.set_defaults(handler=robots_command)
    return top


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        args.handler(args)
    except SimulationDiverged as error:
        print(f"cablesim: {error}", file=sys.stderr)
        return 1
    except ValueError as error:  # includes RobotFileError: bad input, said plainly
        print(f"cablesim: error: {error}", file=sys.stderr)
        return 2
    return 0
