"""`cablesim design`: place a robot's anchors within mounting regions for a task (differential
evolution on Dask), resumable; the best design as a robot file, figures, summary.json."""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path
from typing import Any

from cablesim.cli import common
from cablesim.experiments import design as experiment
from cablesim.experiments.sweep import available_cores, check_address_form
from cablesim.io.output import check_target
from cablesim.planning.design import MIN_MEMBERS


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser(
        "design", help="optimise where the anchors go for a task (volume held, margin, tension)",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Move the base anchors (and platform anchors) of SPEC's robot within their mounting "
        "regions to maximise the feasible fraction or the smallest capacity margin over a task box, or "
        "to minimise the largest tension there, with a payload, by differential evolution; the "
        "candidates of each generation run on a local Dask cluster (one worker process per core), on the "
        "cluster at --scheduler, or here with --serial. Writes history.json after every generation (the "
        "same command resumes from it), then design.toml (the best design as a robot file), "
        "summary.json and figures. The result is never worse than the starting robot, and by default no "
        "cable touches another or runs through the platform at any task pose (interference_free). "
        "docs/design.md describes SPEC.",
        epilog="examples:\n"
        "  cablesim design anchors.toml --out anchors\n"
        "  cablesim design anchors.toml --out anchors --serial\n"
        "  cablesim design anchors.toml --out anchors --scheduler tcp://10.0.0.5:8786")
    p.add_argument("spec", metavar="SPEC", help="the design's TOML file")
    common.add_out_option(p)
    common.add_cluster_options(p)
    p.add_argument("--serial", action="store_true",
                   help="evaluate the candidates in this process, one after another (no Dask)")
    common.add_figures_option(p)
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    if args.workers is not None:
        cores = available_cores()
        if not 1 <= args.workers <= cores:
            raise ValueError(f"--workers must be between 1 and {cores} (the cores this process may use: "
                             f"one worker process per core), got {args.workers}")
    chosen = [name for name, given in (("--serial", args.serial), ("--scheduler", args.scheduler is not None),
                                       ("--workers", args.workers is not None)) if given]
    if len(chosen) > 1:
        raise ValueError(f"{' and '.join(chosen)} exclude each other: --serial runs here, --workers sizes "
                         "the local cluster, a cluster at --scheduler has its own workers")
    if args.scheduler is not None:
        check_address_form(args.scheduler)
    spec = experiment.load_design_spec(args.spec)
    inputs = ([args.spec] + ([spec.robot] if Path(spec.robot).is_file() else [])
              + common.named_inputs(spec.config))
    target = check_target(args.out, inputs)  # refused before any work
    experiment.read_history(target, spec)  # another spec's history: refused before any work
    provenance = common.provenance(args, spec.config, seed=spec.seed, spec_digest=spec.digest())
    problem = spec.problem
    members = max(MIN_MEMBERS, spec.population * len(problem.variables))
    progress = common.ProgressBar(f"design, {spec.generations} × {members}")
    try:
        result = experiment.run_design(spec, target, provenance, inputs, scheduler=args.scheduler,
                                       workers=args.workers, serial=args.serial, progress=progress)
    except BaseException:  # Ctrl-C, SIGTERM, a lost cluster: say what is kept, then stop as usual
        kept = experiment.read_history(target, spec)
        if kept is not None:
            print(f"\ncablesim: {kept.generation} of {spec.generations} generations are done and kept in "
                  f"{Path(args.out) / experiment.HISTORY_FILE}; the same command goes on from there",
                  file=sys.stderr)
        raise
    summary = experiment.summarise(spec, result)
    with common.results_folder(args, spec.config, inputs, provenance) as out:
        figures = []
        if args.figures:
            from cablesim.report.design import design_figures  # matplotlib: only with figures

            figures = [path.name for path in design_figures(result, out)]
        names = experiment.write_results(out, spec, result, summary, provenance, figures) + figures
    print(table(summary))
    design_file = Path(args.out) / experiment.DESIGN_FILE
    print(f"Wrote {Path(args.out)}/: {common.ROBOT_FILE} (the start), {', '.join(names)}; check the design "
          f"with `{shlex.join(['cablesim', 'check', str(design_file)])}`")
    return 0


def table(summary: dict[str, Any]) -> str:
    """The start against the best design: every measure, then the variables that moved."""
    objective = summary["objective"]
    rows = [f"{objective['name']} ({objective['sense']}, {objective['meaning']}): "
            f"{summary['generations']} generations, {summary['evaluations']:,} designs evaluated, stopped at "
            f"{'convergence' if summary['stopped'] == 'converged' else 'the last generation'}"]
    header = f"{'':<34} {'start':>12} {'best':>12}"
    rows += [header, "-" * len(header)]
    for key, label in (("feasible_fraction", "feasible fraction of the task"),
                       ("min_margin_N", "smallest capacity margin (N)"),
                       ("max_tension_N", "largest tension (N)"),
                       ("poses_without_tensions", "poses without tensions")):
        rows.append(f"{label:<34} {_cell(summary['start'][key]):>12} {_cell(summary['best'][key]):>12}")
    start, best = (summary[name]["interference"] for name in ("start", "best"))
    for key, label in (("interfering_poses", "interfering task poses"),
                       ("clearance_m", "smallest clearance (m)")):
        rows.append(f"{label:<34} {_cell(start[key]):>12} {_cell(best[key]):>12}")
    for variable in summary["variables"]:
        if variable["best_m"] != variable["start_m"]:
            rows.append(f"{variable['variable'] + ' (m)':<34} {variable['start_m']:>12.4f} "
                        f"{variable['best_m']:>12.4f}")
    for name, found in (("start", start), ("best", best)):
        if found["pose"] is not None:
            pose = found["pose"]
            state = "free" if found["free"] else "interferes"
            rows.append(f"{name}: {state}, closest {found['where']} at "
                        f"[{', '.join(f'{v:.4g}' for v in pose[:3])}] m, "
                        f"[{', '.join(f'{v:.4g}' for v in pose[3:])}]°")
    if not summary["interference_free"]:
        rows.append("interference_free = false: the search did not keep the cables apart")
    elif not best["free"]:
        rows.append("no interference-free design was found: the best is the one that interferes least")
    if not summary["improved"]:
        rows.append("no design beat the starting robot: design.toml is the start")
    return "\n".join(rows)


def _cell(value: float | int | None) -> str:
    if value is None:
        return "-"
    return str(value) if isinstance(value, int) else f"{value:.4g}"
