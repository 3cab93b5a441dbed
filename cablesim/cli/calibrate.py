"""`cablesim calibrate`: anchors and encoder offsets from a data file of poses and lengths."""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from pathlib import Path

import numpy as np

from cablesim.cli import common
from cablesim.identification.calibration import ESTIMABLE, CalibrationResult
from cablesim.io import output
from cablesim.io import robot_file as config
from cablesim.io.output import check_target
from cablesim.sim import scenario

SELF_CALIBRATION_POSES = 50
"""Evenly spaced samples of a long run self-calibration uses by default: each pose adds 6
unknowns, and 8 cables give 2 equations per pose beyond them (25 poses for 56 anchors and
offsets less the 12 frame combinations; twice that leaves room for the noise)."""
CALIBRATED_FILE = "calibrated.toml"


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser(
        "calibrate", help="estimate anchors and encoder offsets from measured poses and lengths",
        description="Fit the robot's geometry to a data file (docs/data-files.md) of measured poses "
        f"and cable lengths, and write the calibrated robot file {CALIBRATED_FILE}, summary.json with the "
        "estimates and their standard deviations, and a figure of the residuals. Without "
        "measured poses (--self-calibrate) the poses are estimated from the lengths too.")
    common.add_robot_option(p)
    p.add_argument("--data", required=True, metavar="FILE.csv",
                   help="data file with lengths l1..ln and (unless --self-calibrate) the pose")
    p.add_argument("--estimate", default=",".join(ESTIMABLE), metavar="WHAT",
                   help=f"comma-separated, of {', '.join(ESTIMABLE)} (default: all)")
    p.add_argument("--self-calibrate", action="store_true",
                   help="ignore any pose columns: estimate the poses from the lengths as well")
    p.add_argument("--poses", type=int, default=None, metavar="N",
                   help="use N evenly spaced samples of the file (default: all; with --self-calibrate "
                   f"{SELF_CALIBRATION_POSES}, as each pose is estimated too)")
    p.add_argument("--noise", type=float, default=None, metavar="M",
                   help="standard deviation of the lengths (m) behind the reported standard "
                   "deviations (default: estimated from the residuals)")
    common.add_out_option(p)
    common.add_figures_option(p)
    p.set_defaults(run=run)


def calibrated_robot_file(cfg: scenario.RobotConfig, result: CalibrationResult, data: str) -> str:
    """The robot file of the calibrated robot (the rest of ``cfg`` unchanged), the encoder
    offsets as a comment: they belong to the encoders, not to the robot."""
    notes = [f"Calibrated by `cablesim calibrate` from {data}; estimated: "
             f"{', '.join(k for k in result.estimates if k != 'poses')} (see summary.json)."]
    if "length_offsets" in result.estimates:
        offsets = ", ".join(repr(float(v)) for v in result.estimates["length_offsets"])
        notes.append(f"Encoder zero offsets (m; a reading is the length plus its offset): [{offsets}]")
    return config.dump(dataclasses.replace(cfg, robot=result.robot), notes)


def estimates_table(result: CalibrationResult, robot) -> str:
    """Each cable's estimates, their corrections to the nominal robot and σ (mm)."""
    corrections = result.corrections(robot)
    labels = {"base_anchors": "b", "platform_anchors": "a", "length_offsets": "o"}
    rows = [f"{'':<5} {'estimate (m)':>30}   {'correction ± σ (mm)':<40}"]
    for i in range(robot.n_cables):
        for name in corrections:
            value, change, std = result.estimates[name][i], corrections[name][i], result.std[name][i]
            shown = ", ".join(f"{v:.5f}" for v in np.atleast_1d(value))
            delta = ", ".join(f"{1e3 * c:+.3g} ± {1e3 * e:.2g}" for c, e in
                              zip(np.atleast_1d(change), np.atleast_1d(std), strict=True))
            rows.append(f"{labels[name]}{i + 1:<4} {shown:>30}   {delta}")
    return "\n".join(rows)


def plot_residuals(result: CalibrationResult, path: Path, title: str) -> Path:
    """Bars of the RMS length residual of each cable before and after, on a log scale."""
    from cablesim.report import plots

    with plots.style():
        return _residuals_figure(result, path, title)


def _residuals_figure(result: CalibrationResult, path: Path, title: str) -> Path:
    from cablesim.report import plots

    before, after = result.rms_per_cable(after=False), result.rms_per_cable()
    cables = np.arange(1, before.size + 1)
    figure, ax = plots.subplots(figsize=(7.5, 4.2))
    floor = 1e-16  # a residual at rounding level still gets a visible bar
    both = np.maximum(np.concatenate([before, after]), floor)
    if both.max() / both.min() >= 100:  # decades apart: a log axis in m
        factor, unit = 1.0, "m"
        ax.set_yscale("log")
    else:  # within two decades a log axis shows no decade at all: bars from 0, in a unit that reads
        factor, unit = plots.scaled_unit(both)
    ax.bar(cables - 0.2, np.maximum(before, floor) / factor, 0.4, label="nominal geometry", color="tab:red")
    ax.bar(cables + 0.2, np.maximum(after, floor) / factor, 0.4, label="calibrated", color="tab:green")
    ax.set(xlabel="cable", ylabel=f"RMS length residual over the poses ({unit})", xticks=cables)
    ax.set_title(title, fontsize=9)
    ax.grid(False, axis="x")
    handles, labels = ax.get_legend_handles_labels()
    plots.legend_outside(figure, handles, labels)  # below: the bars may fill the axes
    return plots.save(figure, path)


def run(args: argparse.Namespace) -> int:
    from cablesim.identification.calibration import calibrate
    from cablesim.io.datafile import read_run

    if args.noise is not None and not (math.isfinite(args.noise) and args.noise > 0):
        raise ValueError(f"--noise must be a standard deviation of the lengths > 0 m, got {args.noise:g}")
    check_target(args.out, [args.data])  # first: a --out that holds the data is refused as that
    cfg, inputs = common.load_robot(args)
    estimate = [e.strip() for e in args.estimate.split(",") if e.strip()]
    unknown = [e for e in estimate if e not in ESTIMABLE]
    if unknown or not estimate:
        raise ValueError(f"--estimate must list some of {', '.join(ESTIMABLE)}, got {args.estimate!r}")
    run_data = read_run(args.data, n_cables=cfg.robot.n_cables,
                        require=["lengths"] if args.self_calibrate else ["lengths", "poses"])
    inputs = [*inputs, args.data]
    check_target(args.out, inputs)  # before the work: --out must not hold the data file
    lengths, poses = run_data.lengths, None if args.self_calibrate else run_data.poses
    assert lengths is not None
    wanted = args.poses if args.poses is not None else SELF_CALIBRATION_POSES if args.self_calibrate else None
    if wanted is not None and wanted < 1:
        raise ValueError(f"--poses must be a positive number of poses, got {wanted}")
    used = np.arange(run_data.n_samples)
    if wanted is not None and run_data.n_samples > wanted:
        used = np.unique(np.linspace(0, run_data.n_samples - 1, wanted).round().astype(int))
        why = " (it estimates every pose too; --poses N for another count)" if args.self_calibrate else ""
        print(f"note: the calibration uses {used.size} evenly spaced of the {run_data.n_samples} "
              f"samples{why}", file=sys.stderr)
    result = calibrate(cfg.robot, None if poses is None else poses[used], lengths[used], estimate,
                       noise=args.noise)
    provenance = common.provenance(args, cfg, data=str(args.data), seed=None)
    with common.results_folder(args, cfg, inputs, provenance) as out:
        robot_file = out / CALIBRATED_FILE
        output.write_atomically(robot_file, calibrated_robot_file(cfg, result, str(args.data)))
        title = (f"{cfg.robot.name}: {'self-' if result.self_calibration else ''}calibration from "
                 f"{used.size} poses")
        figures = [plot_residuals(result, out / "residuals.png", title).name] if args.figures else []
        output.write_json(out / "summary.json", {
            "provenance": provenance, **result.summary(), "samples_used": used.tolist()
            if used.size < run_data.n_samples else "all", "figures": figures,
            "calibrated_robot_file": robot_file.name})
    summary = result.summary()
    print(f"{'self-' if result.self_calibration else ''}calibration of {cfg.robot.name} from "
          f"{used.size} poses: rank {result.rank} of {result.n_parameters} parameters")
    print(f"RMS length residual {summary['rms_before_m']:.3e} m before, {summary['rms_after_m']:.3e} m after")
    print(estimates_table(result, cfg.robot))
    for name in result.unidentifiable:
        print(f"  not identifiable: {name}")
    for weak in result.weak:
        std = f"{weak['std']:.3g} m" if weak["std"] >= 1 else f"{1e3 * weak['std']:.3g} mm"
        print(f"  weakly determined: {weak['combination']} (σ {std})")
    for warning in result.warnings:
        print(f"warning: {warning}", file=sys.stderr)
    print(f"Wrote {args.out}/: {CALIBRATED_FILE} (the calibrated robot), "
          f"{''.join(f'{name}, ' for name in figures)}summary.json, {common.ROBOT_FILE} (the robot as given)")
    return 0
