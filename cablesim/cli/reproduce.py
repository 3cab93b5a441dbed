"""`cablesim reproduce`: the paper's section IV, figures 4-10, data and summary.json."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from cablesim.cli import common
from cablesim.cli.simulate import run_one
from cablesim.io import output
from cablesim.sim.simulator import ENGINE

# The paper's section IV (DEFAULT_ROBOT.md): key -> (controller, initial estimate).
SCENARIOS = {
    "inverse_dynamics_exact": ("inverse-dynamics", "table1"),
    "adaptive_exact": ("adaptive", "table1"),
    "inverse_dynamics_uncertain": ("inverse-dynamics", "table2"),
    "adaptive_uncertain": ("adaptive", "table2"),
    "slotine_li_uncertain": ("slotine-li", "table2"),
}


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("reproduce", help="the paper's section IV: figures 4-10, data, summary.json",
                            description="Run the five scenarios of the paper's section IV "
                            "(inverse dynamics and adaptive control with exact and uncertain "
                            "parameters, plus Slotine-Li) and write fig04.png ... fig10.png, one "
                            ".npz per scenario and summary.json into --out.")
    common.add_out_option(p)
    common.add_robot_option(p)
    common.add_run_options(p)
    common.add_figures_option(p)
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    cfg, inputs = common.load_robot(args)
    start = time.perf_counter()
    print(f"Reproducing the paper's section IV on robot {cfg.robot.name!r} -> {args.out}")
    # The paper's figures show whole runs: each runs to its end, and a run that leaves its
    # limits (inverse dynamics from Table 2 sags 1.37 m, below the floor) is reported, in
    # the output, summary.json and on its figures.
    results = {key: run_one(cfg, controller, estimate, args, key, keep_going=True)
               for key, (controller, estimate) in SCENARIOS.items()}
    warnings = [line for key, r in results.items() if (line := common.limit_report(key, r)) is not None]
    provenance = common.provenance(args, cfg, engine=ENGINE, dt_s=args.dt, seed=args.seed)
    with common.results_folder(args, cfg, inputs, provenance) as out:
        for key, result in results.items():
            output.write_arrays(out / f"{key}.npz", result.arrays())
        figures = paper_figures(out, cfg, results) if args.figures else []
        common.write_run_summary(out, provenance, cfg, args.dt,
                                 {key: r.summary() for key, r in results.items()}, figures,
                                 {"warnings": warnings})
    print(common.results_table(results))
    for line in warnings:
        print(f"cablesim: {line}", file=sys.stderr)
    shown = f"Figures: {Path(args.out) / 'fig04.png'} ... fig10.png; data" if args.figures else "Data"
    print(f"Done in {time.perf_counter() - start:.1f} s. {shown} and summary.json beside them.")
    return 0


def paper_figures(out: Path, cfg, results: dict) -> list[Path]:
    """fig04.png ... fig10.png: the paper's figures 4 to 10 from the scenarios' results."""
    from cablesim.report import plots

    exact = [results["inverse_dynamics_exact"], results["adaptive_exact"]]
    inverse, adaptive = results["inverse_dynamics_uncertain"], results["adaptive_uncertain"]
    return plots.write_all([
        lambda: plots.tracking(exact, ["inverse dynamics", "adaptive"], out / "fig04.png",
                               "Fig. 4: no uncertainty (Table 1), inverse dynamics and adaptive"),
        lambda: plots.tracking([inverse], ["inverse dynamics"], out / "fig05.png",
                               "Fig. 5: inverse dynamics with Table 2: tracking"),
        lambda: plots.errors([inverse], ["inverse dynamics"], out / "fig06.png",
                             "Fig. 6: inverse dynamics with Table 2: tracking error"),
        lambda: plots.tracking([adaptive], ["adaptive"], out / "fig07.png",
                               "Fig. 7: adaptive control from Table 2: tracking"),
        lambda: plots.errors([adaptive, results["slotine_li_uncertain"]], ["adaptive", "Slotine-Li"],
                             out / "fig08.png", "Fig. 8: adaptive control from Table 2: tracking error"),
        lambda: plots.tensions(adaptive, out / "fig09.png", "Fig. 9: cable tensions, adaptive control",
                               (cfg.robot.tension_min, cfg.robot.tension_max)),
        lambda: plots.estimates(adaptive, cfg.robot.params, out / "fig10.png",
                                "Fig. 10: parameter estimates, adaptive control from Table 2",
                                cfg.plant.mass_history(adaptive.times)),
    ])
