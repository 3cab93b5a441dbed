"""`cablesim identify`: the platform's dynamic parameters from a recorded run (a data file)."""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from cablesim.cli import common
from cablesim.identification import platform, plausibility
from cablesim.identification.dynamics import (
    DEFAULT_CUTOFF_HZ,
    METHODS,
    IdentificationResult,
    identify,
    nominal_params,
    parameter_scales,
)
from cablesim.io import datafile, output
from cablesim.io import robot_file as config
from cablesim.io.output import check_target
from cablesim.model.parameters import MODELS
from cablesim.model.robot import CableRobot
from cablesim.report import plots
from cablesim.sim import scenario


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser(
        "identify", help="the platform's mass, centre of mass and inertia from a recorded run",
        description="Identify the platform's dynamic parameters from a data file of poses (or "
        "cable lengths) and tensions (docs/data-files.md), e.g. one `simulate --record` wrote. "
        "Writes summary.json, the identified robot as a robot file, and figures of the "
        "measured against the predicted wrench.")
    common.add_robot_option(p)
    p.add_argument("--data", required=True, metavar="FILE.csv",
                   help="the run to identify from: t, tensions u1 … un and the pose or lengths l1 … ln")
    p.add_argument("--validate", default=None, metavar="FILE2.csv",
                   help="a second run to cross-validate on: the wrench it predicts against the measured")
    p.add_argument("--model", choices=list(MODELS), default="rho10",
                   help="rho10: mass, first moments (the centre of mass) and inertia about the robot's "
                   "reference point; rho7: mass and inertia, the pose at the centre of mass "
                   "(default: %(default)s)")
    p.add_argument("--method", choices=METHODS, default="wls",
                   help="ols, wls (each degree of freedom weighted by its residual) or physical "
                   "(wls over physically consistent platforms) (default: %(default)s)")
    p.add_argument("--cutoff", type=float, default=DEFAULT_CUTOFF_HZ, metavar="HZ",
                   help="cut-off of the zero-phase low-pass filter on poses and tensions "
                   "(default: %(default)s Hz)")
    common.add_out_option(p)
    common.add_figures_option(p)
    p.set_defaults(run=run)


def _read(path: str, robot: CableRobot) -> dict[str, Any]:
    """A data file as identify's arguments times, tensions and q (the poses, if the file
    has them) or lengths."""
    data = datafile.read_run(path, n_cables=robot.n_cables, require=("tensions",))
    if data.poses is None and data.lengths is None:
        raise datafile.DataFileError(path, "has neither poses (x … theta3) nor lengths (l1 … ln): "
                                     "identification needs one of them")
    if data.poses is not None and data.lengths is not None:  # what the file holds must agree
        try:
            plausibility.check_lengths(robot, data.poses, data.lengths)
        except ValueError as error:
            raise datafile.DataFileError(path, str(error)) from None
    motion = {"q": data.poses} if data.poses is not None else {"q": None, "lengths": data.lengths}
    return {"times": data.t, "tensions": data.tensions, **motion}


def _check_cutoff(cutoff: float, times: np.ndarray, source: str) -> None:
    """--cutoff must lie between 0 and the Nyquist frequency of the data's samples."""
    steps = np.diff(times)
    nyquist = 0.5 / float(np.median(steps)) if steps.size else math.inf
    if not (math.isfinite(cutoff) and 0 < cutoff < nyquist):
        raise ValueError(f"--cutoff must be a frequency above 0 and below {nyquist:g} Hz (the Nyquist "
                         f"frequency of the samples of {source}), got {cutoff:g} Hz")


def robot_file(cfg: scenario.RobotConfig, result: IdentificationResult, source: str, note: str = "") -> str:
    """The identified robot as a robot file: the identified platform (the robot file's value
    where the data could not identify one) as its [platform] and as its [estimate], so that
    every estimate a controller starts from is the identified one (`simulate --robot FILE`),
    and `simulate --robot ORIGINAL --estimate FILE` runs a controller on it against the
    original plant; the rest of the robot as it was."""
    robot = cfg.robot
    identified = platform.identified_robot(robot, result)
    notes = [f"The robot {robot.name!r} with the platform identified from {source}",
             f"(cablesim identify, model {result.model}, method {result.method}): [platform] and",
             "[estimate] both hold the identified platform. To run a controller on it against the",
             f"original robot: cablesim simulate --robot ORIGINAL --estimate {identified.name}.toml",
             *[f"{n} was not identifiable from the run: the robot file's value is kept."
               for n, ok in zip(result.names, result.identifiable, strict=True) if not ok],
             *([note] if note else [])]
    description = (f"{robot.name} with its platform identified from {source}: {identified.params[0]:.6g} kg "
                   f"(the robot file had {robot.params[0]:.6g} kg)")
    return config.dump(dataclasses.replace(
        cfg.with_robot(identified, identified.params), description=description,
        provenance=f"identified from {source}; {cfg.provenance}".rstrip("; ")), notes)


def run(args: argparse.Namespace) -> int:
    files = [args.data] + ([args.validate] if args.validate else [])
    check_target(args.out, files)  # first: a --out that holds the data is refused as that
    cfg, inputs = common.load_robot(args)
    robot = cfg.robot
    data = _read(args.data, robot)
    other = _read(args.validate, robot) if args.validate else None  # read up front, as --data
    _check_cutoff(args.cutoff, data["times"], args.data)
    result = identify(robot, **data, model=args.model, method=args.method, cutoff_hz=args.cutoff)
    file_result, note = platform.rigid_body_fit(robot, result, **data)
    validation = None
    if other is not None:
        validation = result.validate(**other)
    summary = result.summary() | {
        "data": str(args.data), "robot_params": dict(zip(result.names, nominal_params(
            robot, result.parameter_model).tolist(), strict=True))}
    if validation is not None:
        summary["cross_validation"] = {"data": str(args.validate)} | validation
    provenance = common.provenance(args, cfg, data=str(args.data), validate=args.validate)
    with common.results_folder(args, cfg, inputs + files, provenance) as out:
        figures = write_figures(out, args, robot, result, data, other) if args.figures else []
        identified = out / f"{robot.name}-identified.toml"
        output.write_atomically(identified, robot_file(cfg, file_result, Path(args.data).name, note))
        output.write_json(out / "summary.json", {"provenance": provenance} | summary
                          | {"robot_file": identified.name, "robot_file_method": file_result.method,
                             "figures": [f.name for f in figures]})
    print(_table(result))
    for warning in result.warnings:
        print(f"warning: {warning}", file=sys.stderr)
    if note:
        print(note)
    if validation is not None:
        relative = ", ".join(f"{d} {100 * r:.2g} %" for d, r in validation["relative_residual"].items())
        print(f"cross-validation on {args.validate}: residual / rms wrench {relative}")
    written = [identified.name, "summary.json"] + [f.name for f in figures]
    print(f"Wrote {Path(args.out)}/: {', '.join(written)}")
    return 0


def write_figures(out: Path, args: argparse.Namespace, robot: CableRobot, result: IdentificationResult,
                  data: dict[str, Any], other: dict[str, Any] | None) -> list[Path]:
    """wrench.png (and validation.png with --validate): the measured wrench against the
    identified model's; parameters.png: each parameter against the robot file's."""
    title = f"{robot.name}: {result.model}, {result.method}"
    figures = [plots.measured_and_predicted_wrench(
        *result.wrenches(**data), out / "wrench.png",
        f"{title}, identification run {Path(args.data).name}")]
    if other is not None:
        figures.append(plots.measured_and_predicted_wrench(
            *result.wrenches(**other), out / "validation.png",
            f"{title}, validation run {Path(args.validate).name}"))
    figures.append(plots.identified_parameters(
        result.names, result.params, result.std, nominal_params(robot, result.parameter_model),
        parameter_scales(robot, result.parameter_model), out / "parameters.png", title))
    return figures


def _table(result: IdentificationResult) -> str:
    rows = [f"{'parameter':<10} {'value':>14} {'std':>12} {'rel. std':>9}", "-" * 48]
    for name, value, std, relative in zip(result.names, result.params, result.std, result.relative_std,
                                          strict=True):
        shown = f"{value:>14.6g}" if math.isfinite(value) else f"{'not identified':>14}"
        share = f"{100 * relative:>8.2g}%" if math.isfinite(relative) else f"{'-':>9}"
        rows.append(f"{name:<10} {shown} {std:>12.3g} {share}")
    rows.append(f"rank {result.rank} of {len(result.names)}, condition number {result.condition_number:.4g}, "
                f"{result.samples} samples after decimation")
    return "\n".join(rows)
