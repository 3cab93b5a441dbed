"""The figure of the robust study (docs/sweep_robust.png) from the sweep's folder:

    cablesim sweep examples/sweep/robust.toml --out robust
    python examples/sweep/robust_figure.py robust docs/sweep_robust.png

or from several folders of sweeps on the same draws (the same robot, seed, runs, [set] and
[vary]; other controllers), whose controllers it draws together.

Per controller, against the pose noise σ: the median final position error, the median
|m̂ − m| at the end (m the plant's mass, platform and payload), and per controller the
share of failed runs and of runs that asked a cable to push.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

from cablesim.io import robot_file
from cablesim.report import plots

NOISE, PAYLOAD = "sensors.pose_noise_std.0", "events.0.mass"
EDGES_MM = np.linspace(0.0, 1.0, 11)
MASS_GOAL_KG = 0.5  # issue 24: the mass within 0.5 kg at σ = 1 mm


def column(rows: list[dict], key: str) -> np.ndarray:
    return np.array([np.nan if row[key] is None else row[key] for row in rows], dtype=float)


def binned_median(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    which = np.clip(np.digitize(x, EDGES_MM) - 1, 0, len(EDGES_MM) - 2)
    centres = 0.5 * (EDGES_MM[:-1] + EDGES_MM[1:])
    return centres, np.array([np.nanmedian(y[which == b]) if np.any(which == b) else np.nan
                              for b in range(len(centres))])


def same_draws(folders: list[Path]) -> tuple[list[dict], dict, list[str]]:
    """The rows, the first spec and the controllers of sweeps on the same draws."""
    rows, names, specs = [], [], []
    for folder in folders:
        spec = json.loads((folder / "summary.json").read_text())["spec"]
        shared = {key: spec[key] for key in ("robot", "estimate", "runs", "seed", "duration_s", "set",
                                             "vary")}
        if specs and shared != specs[0]:
            raise SystemExit(f"{folder}: not the draws of {folders[0]} ({shared} against {specs[0]})")
        specs.append(shared)
        rows += pq.read_table(folder / "rows.parquet").to_pylist()
        names += [c["name"] if isinstance(c, dict) else c for c in spec["controllers"]]
    return rows, json.loads((folders[0] / "summary.json").read_text())["spec"], names


@plots.styled
def main(folders: list[Path], out: Path) -> None:
    rows, spec, names = same_draws(folders)
    folder = folders[0]
    limit = spec["fail_if_above"]["final_position_error_m"]
    platform = robot_file.load(folder / "robot.toml").robot.params[0]
    fig, axes = plots.subplots(2, 2, figsize=(12.0, 8.5))
    (error_ax, mass_ax), (failed_ax, push_ax) = axes
    colours = plots.colours()
    failed, pushed = [], []
    for index, name in enumerate(names):
        mine = [row for row in rows if row["controller"] == name]
        noise = 1e3 * column(mine, NOISE)
        error = column(mine, "final_position_error_m")
        ok = np.array([row["status"] == "ok" for row in mine])
        mass = np.array([np.nan if row["final_params"] is None else row["final_params"][0] for row in mine])
        mass_error = np.abs(mass - (platform + column(mine, PAYLOAD)))
        colour = colours[index % len(colours)]
        style = "--" if "observer" in name else ":" if "@" in name else "-"  # (@1kHz lies on its law)
        error_ax.plot(*binned_median(noise, error), style, lw=2, color=colour, label=name)
        mass_ax.plot(*binned_median(noise, mass_error), style, lw=2, color=colour)
        failed.append(100 * np.mean(~ok))
        pushed.append(100 * np.mean(column(mine, "min_tension_N") < 0))
    error_ax.axhline(limit, color="k", ls=":", lw=1)
    error_ax.set(yscale="log", ylabel="final position error (m), median over the runs",
                 xlabel="pose noise σ on x, y and z (mm)")
    mass_ax.axhline(MASS_GOAL_KG, color="k", ls=":", lw=1)
    mass_ax.set(ylabel="final |m̂ − m| (kg), median over the runs",
                xlabel="pose noise σ on x, y and z (mm)")
    y = np.arange(len(names))
    failed_ax.barh(y, failed, color="tab:red")
    failed_ax.set(yticks=y, yticklabels=names, xlabel=f"failed runs (%): final error > {100 * limit:g} cm or "
                  "out of the frame", xlim=(0, 115))
    push_ax.barh(y, pushed, color="tab:gray")
    push_ax.set(yticks=y, yticklabels=names, xlabel="runs that asked a cable to push (%)", xlim=(0, 115))
    for ax in (failed_ax, push_ax):
        ax.invert_yaxis()
        for i, value in enumerate(failed if ax is failed_ax else pushed):
            ax.text(value + 1, i, f"{value:.1f} %", va="center", fontsize=8)
    handles, labels = error_ax.get_legend_handles_labels()
    mass_ax.legend(handles, labels, fontsize=8, loc="upper left")
    fig.suptitle(f"Robust, composite and observer variants from {spec['estimate']}: {spec['runs']} draws of "
                 f"pose noise and a 0-10 kg payload at 5 s, {spec['duration_s']:g} s each "
                 "(dashed: observer; dotted: sampled)",
                 fontsize=10)
    plots.save(fig, out)


if __name__ == "__main__":
    main([Path(arg) for arg in sys.argv[1:-1]], Path(sys.argv[-1]))
