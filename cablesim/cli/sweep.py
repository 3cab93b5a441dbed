"""`cablesim sweep`: a Monte Carlo sweep on Dask (rows.parquet, summary.json, figures), or
with --replay K one of its runs as a `cablesim simulate` folder."""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

from cablesim import memory
from cablesim.cli import common, simulate
from cablesim.experiments import sweep as experiment
from cablesim.experiments.spec import SweepSpec, load_spec
from cablesim.io.output import OutputRefused, check_target
from cablesim.report import sweep as sweep_report


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser(
        "sweep", help="Monte Carlo sweep of robot-file fields on a Dask cluster",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Run every controller of SPEC on every draw of its varied robot-file fields, on a "
        "local Dask cluster (one worker process per core) or on the cluster at --scheduler, and "
        "write rows.parquet (one row per run), summary.json (quantiles per controller) and "
        "figures. A sweep that was stopped resumes where it was when run again with the same "
        "SPEC and --out. docs/sweeps.md describes SPEC.",
        epilog="examples:\n"
        "  cablesim sweep study.toml --out study\n"
        "  cablesim sweep study.toml --out study --scheduler tcp://10.0.0.5:8786\n"
        "  cablesim sweep study.toml --replay 17 --out replay-17   (run 17 as `cablesim simulate` would)")
    p.add_argument("spec", metavar="SPEC", help="the sweep's TOML file")
    common.add_out_option(p)
    common.add_cluster_options(p)
    p.add_argument("--replay", type=int, default=None, metavar="K",
                   help="rerun run K alone, here, into a `cablesim simulate` folder")
    common.add_figures_option(p)
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    if args.workers is not None:
        cores = experiment.available_cores()
        if not 1 <= args.workers <= cores:
            raise ValueError(f"--workers must be between 1 and {cores} (the cores this process may use: "
                             f"one worker process per core), got {args.workers}")
    if args.workers is not None and args.scheduler is not None:
        raise ValueError("--workers sizes the local cluster; a cluster at --scheduler has its own workers")
    if args.scheduler is not None:
        experiment.check_address_form(args.scheduler)
    spec = load_spec(args.spec, progress=common.ProgressBar("checking the draws"))
    inputs = ([args.spec] + ([spec.robot] if Path(spec.robot).is_file() else [])
              + common.named_inputs(spec.base_config()))
    target = check_target(args.out, inputs)  # refused before any run
    if args.replay is not None:
        if is_sweep_folder(target):
            raise OutputRefused(
                f"refusing to write the replay to {args.out!r}: it holds the results of a sweep "
                f"({experiment.ROWS_FILE}), which one run would replace; write the replay elsewhere, "
                f"e.g. --out replay-{args.replay}")
        return replay(args, spec, inputs)
    if args.scheduler is None:
        require_run_memory(spec, args.workers or experiment.available_cores())
    progress = common.ProgressBar(f"sweep, {spec.total_runs:,} runs")
    try:
        result = experiment.run_sweep(spec, target, scheduler=args.scheduler, workers=args.workers,
                                      progress=progress)
    except BaseException:  # Ctrl-C, SIGTERM, a lost cluster: say what is kept, then stop as usual
        kept = len(experiment.Checkpoint(target, spec.digest()).rows())
        if kept:
            print(f"\ncablesim: {kept:,} of {spec.total_runs:,} runs are done and kept; the same command "
                  "goes on from there", file=sys.stderr)
        raise
    provenance = common.provenance(args, spec.base_config(), seed=spec.seed, spec_digest=spec.digest())
    summary = experiment.summarise(result)
    with common.results_folder(args, spec.base_config(), inputs, provenance) as out:
        names = [path.name for path in sweep_report.sweep_figures(result, out)] if args.figures else []
        names = experiment.write_results(out, result, summary, provenance, names) + names
    experiment.Checkpoint(target, spec.digest()).remove()
    print(table(summary))
    if result.adopted:
        print(f"{result.adopted:,} runs were done by an earlier sweep of this spec; ran the other "
              f"{result.computed:,}", file=sys.stderr)
    print(f"Wrote {Path(args.out)}/: {', '.join(names)}")
    return 0


def require_run_memory(spec: SweepSpec, workers: int) -> None:
    """Refuse up front a sweep whose runs, one per worker of the local cluster at a time,
    would not fit in memory: each run keeps its full record (docs/sweeps.md), as
    simulate() estimates it."""
    steps = round(spec.duration / spec.dt)
    per_step = 8 * (6 * 5 + 10 + 2 * spec.base_config().robot.n_cables) + 2  # as simulate() counts
    memory.require((steps + 1) * per_step * workers,
                   f"{spec.source}: {workers} run(s) at once of {steps + 1:,} steps each (duration "
                   f"{spec.duration:g} s at dt = {spec.dt:g} s)",
                   "shorten the spec's duration, raise its dt or use fewer --workers")


def is_sweep_folder(target: Path) -> bool:
    """Whether ``target`` holds a finished sweep's results (cablesim's folder with rows)."""
    return (target / experiment.ROWS_FILE).exists() or (target / experiment.ROWS_FILE).is_symlink()


def table(summary: dict) -> str:
    width = max(18, *map(len, summary["controllers"]))  # a variant's name may be longer
    header = (f"{'controller':<{width}} {'runs':>6} {'failed':>7} {'median final (m)':>17} "
              f"{'p95 final (m)':>14} {'median rms (m)':>15} {'m̂ conv.* (s)':>13} {'converged':>11} "
              f"{'min u (N)':>10}")
    rows = [header, "-" * len(header)]
    for name, c in summary["controllers"].items():
        q = c["quantiles"]

        def cell(metric: str, quantile: str, fmt: str, q=q) -> str:
            return format(q[metric][quantile], fmt) if metric in q else "-".rjust(int(fmt.split(".")[0]))

        converged = f"{c['mass_converged']}/{c['mass_finished']}"
        rows.append(f"{name:<{width}} {c['runs']:>6} {100 * c['failure_rate']:>6.1f}% "
                    f"{cell('final_position_error_m', 'median', '17.3e')} "
                    f"{cell('final_position_error_m', 'p95', '14.3e')} "
                    f"{cell('rms_position_error_m', 'median', '15.3e')} "
                    f"{cell('mass_convergence_after_change_s', 'median', '13.3f')} {converged:>11} "
                    f"{cell('min_tension_N', 'min', '10.2f')}")
    tolerance = 100 * summary["mass_convergence_tolerance"]
    rows.append(f"* m̂ conv.: the median, over the converged runs only (`converged`: of the runs that "
                f"finished), of the time m̂ took to stay within {tolerance:g} % "
                "of the plant's mass, counted from the last payload event (from t = 0 without one)")
    return "\n".join(rows)


def replay(args: argparse.Namespace, spec: SweepSpec, inputs: list[str]) -> int:
    """Run K of the sweep as `cablesim simulate` runs it, with the draw's robot file."""
    k = args.replay
    if not 0 <= k < spec.total_runs:
        raise ValueError(f"--replay: the sweep has runs 0 to {spec.total_runs - 1}, not {k}")
    draw, controller = spec.run(k)
    cfg = spec.config(draw, controller)  # a variant's: its fields set, and robot.toml has them
    key = f"run{k}_{re.sub(r'[^0-9A-Za-z]', '_', controller)}"
    options = argparse.Namespace(duration=spec.duration, dt=spec.dt, seed=spec.noise_seed(draw))
    result = simulate.run_one(cfg, spec.law(controller), spec.estimate, options, key)
    provenance = common.provenance(args, cfg, engine=result.engine, dt_s=spec.dt, seed=options.seed,
                                   spec_seed=spec.seed, spec_digest=spec.digest())
    added = experiment.run_metrics(result.times, result.estimate[:, 0],
                                   experiment.plant_mass(cfg.plant, result.times))
    extra = {"sweep_run": {"spec": spec.source, "run": k, "draw": draw, "controller": controller,
                           "values": spec.values(draw), **added}}
    with common.results_folder(args, cfg, inputs, provenance) as out:  # robot.toml: the draw's robot
        names = simulate.write_run(out, cfg, result, spec.estimate, spec.dt, key, provenance, extra,
                                   figures=args.figures)
    print(common.results_table({key: result}))
    print(f"Wrote {Path(args.out)}/: {common.ROBOT_FILE}, {', '.join(names)}")
    report = common.limit_report(key, result)
    if report is not None:  # on stderr, once: the run left its limits (and stopped, or went on)
        print(f"cablesim: {report}", file=sys.stderr)
    return 1 if result.stopped else 0  # stopped: results written, but the run did not reach its end
