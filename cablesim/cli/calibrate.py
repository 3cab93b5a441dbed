"""`cablesim calibrate`: anchors and encoder offsets from a data file of poses and lengths."""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

import numpy as np

from cablesim import config
from cablesim.calibration import ESTIMABLE, CalibrationResult
from cablesim.cli import common
from cablesim.output import atomic_directory, check_target

SELF_CALIBRATION_POSES = 200  # evenly spaced samples of a long run (each pose is estimated too)
ANCHOR_LINE = re.compile(r"^(\s*)(platform_anchor|base_anchor)(\s*=\s*)\[[^\]]*\](.*)$")


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser(
        "calibrate", help="estimate anchors and encoder offsets from measured poses and lengths",
        description="Fit the robot's geometry to a data file (docs/data-files.md) of measured poses "
        "and cable lengths, and write the calibrated robot file, summary.json with the "
        "estimates and their standard deviations, and a figure of the residuals. Without "
        "measured poses (--self-calibrate) the poses are estimated from the lengths too.")
    common.add_robot_option(p)
    p.add_argument("--data", required=True, metavar="FILE.csv",
                   help="data file with lengths l1..ln and (unless --self-calibrate) the pose")
    p.add_argument("--estimate", default=",".join(ESTIMABLE), metavar="WHAT",
                   help=f"comma-separated, of {', '.join(ESTIMABLE)} (default: all)")
    p.add_argument("--self-calibrate", action="store_true",
                   help="ignore any pose columns: estimate the poses from the lengths as well")
    p.add_argument("--noise", type=float, default=None, metavar="M",
                   help="standard deviation of the lengths (m) behind the reported standard "
                   "deviations (default: estimated from the residuals)")
    common.add_out_option(p)
    p.set_defaults(run=run)


def calibrated_robot_file(text: str, result: CalibrationResult, data: str) -> str:
    """The robot file ``text`` with the calibrated anchors written into its [[cables]]
    tables, line by line, everything else (comments included) kept; the encoder offsets
    as a comment (they belong to the encoders, not to the robot)."""
    values = {"platform_anchor": result.robot.platform_anchors, "base_anchor": result.robot.base_anchors}
    index, inside, lines = -1, False, []
    for line in text.splitlines():
        stripped = line.strip()
        if stripped.startswith("[[cables]]"):
            index, inside = index + 1, True
        elif stripped.startswith("["):
            inside = False
        match = ANCHOR_LINE.match(line)
        if inside and match:
            indent, key, equals, rest = match.groups()
            line = f"{indent}{key}{equals}[{', '.join(repr(float(v)) for v in values[key][index])}]{rest}"
        lines.append(line)
    header = [f"# Calibrated by `cablesim calibrate` from {data}; estimated: "
              f"{', '.join(k for k in result.estimates if k != 'poses')} (see its summary.json)."]
    if "length_offsets" in result.estimates:
        offsets = ", ".join(repr(float(v)) for v in result.estimates["length_offsets"])
        header.append(f"# Encoder zero offsets (m; a reading is the length plus its offset): [{offsets}]")
    return "\n".join(header + lines) + "\n"


def plot_residuals(result: CalibrationResult, path: Path, title: str) -> Path:
    """Bars of the RMS length residual of each cable before and after, on a log scale."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    before, after = result.rms_per_cable(after=False), result.rms_per_cable()
    cables = np.arange(1, before.size + 1)
    figure = Figure(figsize=(7.5, 4.2), dpi=110, layout="constrained")
    FigureCanvasAgg(figure)
    ax = figure.add_subplot()
    floor = 1e-16  # a residual at rounding level still gets a visible bar
    ax.bar(cables - 0.2, np.maximum(before, floor), 0.4, label="nominal geometry", color="tab:red")
    ax.bar(cables + 0.2, np.maximum(after, floor), 0.4, label="calibrated", color="tab:green")
    ax.set(yscale="log", xlabel="cable", ylabel="RMS length residual over the poses (m)", xticks=cables)
    ax.set_title(title, fontsize=9)
    ax.grid(axis="y", which="major", alpha=0.3)
    ax.legend(fontsize=8)
    figure.savefig(path)
    return path


def run(args: argparse.Namespace) -> int:
    from cablesim.calibration import calibrate
    from cablesim.datafile import read_run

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
    used = np.arange(run_data.n_samples)
    if args.self_calibrate and run_data.n_samples > SELF_CALIBRATION_POSES:
        used = np.linspace(0, run_data.n_samples - 1, SELF_CALIBRATION_POSES).round().astype(int)
        print(f"note: self-calibration uses {SELF_CALIBRATION_POSES} evenly spaced of the "
              f"{run_data.n_samples} samples (it estimates every pose too)", file=sys.stderr)
    result = calibrate(cfg.robot, None if poses is None else poses[used], lengths[used], estimate,
                       noise=args.noise)
    builtin = args.robot is None or args.robot in config.robot_names()
    text = (config.builtin_text(args.robot or "default") if builtin
            else Path(args.robot).read_text(encoding="utf-8"))
    provenance = common.provenance(args, cfg, data=str(args.data), seed=None)
    with atomic_directory(args.out, provenance, inputs) as out:
        robot_file = out / "robot.toml"
        robot_file.write_text(calibrated_robot_file(text, result, str(args.data)), encoding="utf-8")
        written = config.load(robot_file).robot  # every command must accept it, with these anchors
        if not (np.array_equal(written.base_anchors, result.robot.base_anchors)
                and np.array_equal(written.platform_anchors, result.robot.platform_anchors)):
            raise ValueError(f"{cfg.source} keeps its anchors in a form `cablesim calibrate` cannot "
                             "rewrite: write each as `platform_anchor = [x, y, z]` on one line")
        title = (f"{cfg.robot.name}: {'self-' if result.self_calibration else ''}calibration from "
                 f"{used.size} poses")
        figure = plot_residuals(result, out / "residuals.png", title)
        common.write_json(out / "summary.json", {
            "provenance": provenance, **result.summary(), "samples_used": used.tolist()
            if used.size < run_data.n_samples else "all", "figures": [figure.name],
            "robot_file": robot_file.name})
    summary = result.summary()
    print(f"{'self-' if result.self_calibration else ''}calibration of {cfg.robot.name} from "
          f"{used.size} poses: rank {result.rank} of {result.n_parameters} parameters")
    print(f"RMS length residual {summary['rms_before_m']:.3e} m before, {summary['rms_after_m']:.3e} m after")
    for name in result.unidentifiable:
        print(f"  not identifiable: {name}")
    print(f"Wrote {args.out}/: robot.toml, residuals.png, summary.json")
    return 0
