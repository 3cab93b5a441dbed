"""The figure of the example study (docs/sweep_study.png) from the sweep's folder:

    cablesim sweep examples/sweep/study.toml --out study
    python examples/sweep/figure.py study docs/sweep_study.png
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
PICKUP_S = 5.0
QUIET_NOISE_M = 2e-4  # the payload panel: draws with little noise, where m̂ settles
BINS = 10


def binned(x: np.ndarray, y: np.ndarray, edges: np.ndarray, statistic=np.nanmedian
           ) -> tuple[np.ndarray, np.ndarray]:
    """Bin centres and the statistic of y in each bin of x (NaN where a bin is empty)."""
    which = np.clip(np.digitize(x, edges) - 1, 0, len(edges) - 2)
    centres = 0.5 * (edges[:-1] + edges[1:])
    return centres, np.array([statistic(y[which == b]) if np.any(which == b) else np.nan
                              for b in range(len(edges) - 1)])


def column(rows: list[dict], key: str) -> np.ndarray:
    return np.array([np.nan if row[key] is None else row[key] for row in rows], dtype=float)


@plots.styled
def main(folder: Path, out: Path) -> None:
    rows = pq.read_table(folder / "rows.parquet").to_pylist()
    spec = json.loads((folder / "summary.json").read_text())["spec"]
    limit = spec["fail_if_above"]["final_position_error_m"]
    platform = robot_file.load(folder / "robot.toml").robot.params[0]  # the mass before the pickup
    fig, axes = plots.subplots(2, 2, figsize=(11.0, 8.0))
    (error_ax, mass_ax), (failure_ax, payload_ax) = axes
    noise_edges = np.linspace(0.0, 1.0, BINS + 1)
    for name in spec["controllers"]:
        mine = [row for row in rows if row["controller"] == name]
        noise, payload = 1e3 * column(mine, NOISE), column(mine, PAYLOAD)
        error = column(mine, "final_position_error_m")
        mass_error = np.array([row["final_params"][0] for row in mine]) - (platform + payload)
        failed = np.array([row["status"] != "ok" for row in mine], dtype=float)
        points = error_ax.scatter(noise, error, s=5, alpha=0.35, lw=0)
        colour = points.get_facecolor()[0][:3]
        error_ax.plot(*binned(noise, error, noise_edges), lw=2, color=colour, label=f"{name}, median")
        mass_ax.scatter(noise, mass_error, s=5, alpha=0.35, lw=0, color=colour)
        mass_ax.plot(*binned(noise, mass_error, noise_edges), lw=2, color=colour, label=f"{name}, median")
        failure_ax.plot(*binned(noise, 100 * failed, noise_edges, np.mean), "o-", lw=2, color=colour,
                        label=f"{name}: {100 * failed.mean():.1f} % of all runs")
        quiet = noise < 1e3 * QUIET_NOISE_M
        learn = column(mine, "mass_convergence_time_s") - PICKUP_S
        payload_ax.scatter(payload[quiet], learn[quiet], s=8, alpha=0.6, lw=0, color=colour)
        payload_ax.plot(*binned(payload[quiet], learn[quiet], np.linspace(0, 10, 6)), lw=2, color=colour,
                        label=f"{name}, median")
    error_ax.axhline(limit, color="k", ls="--", lw=1, label=f"failed above {100 * limit:g} cm")
    error_ax.set(yscale="log", ylabel="final position error (m)")
    mass_ax.axhline(0.0, color="k", lw=1)
    mass_ax.set(ylabel="final m̂ − the plant's mass (kg)")
    failure_ax.set(ylabel=f"failed runs (%): final error > {100 * limit:g} cm", ylim=(-3, 103))
    for ax in (error_ax, mass_ax, failure_ax):
        ax.set_xlabel("pose noise σ on x, y and z (mm)")
    payload_ax.set(xlabel=f"payload picked up at t = {PICKUP_S:g} s (kg)",
                   ylabel="time to learn it (s): m̂ within 5 % to the end",
                   title=f"draws with σ < {1e3 * QUIET_NOISE_M:g} mm", yscale="log")
    for ax in axes.flat:
        ax.legend(fontsize=8)
    fig.suptitle(f"The paper's adaptive law and Slotine-Li, both from {spec['estimate']}: {spec['runs']} "
                 f"draws of pose noise and payload, {spec['duration_s']:g} s each", fontsize=10)
    plots.save(fig, out)


if __name__ == "__main__":
    main(Path(sys.argv[1]), Path(sys.argv[2]))
