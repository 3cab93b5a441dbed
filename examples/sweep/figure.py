"""The figure of the example study (docs/sweep_study.png) from a sweep's rows.parquet:

    cablesim sweep examples/sweep/study.toml --out study
    python examples/sweep/figure.py study docs/sweep_study.png
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

from cablesim.plots import _pyplot, _save

NOISE, PAYLOAD = "sensors.pose_noise_std.0", "events.0.mass"
BINS = 5


def binned(x: np.ndarray, y: np.ndarray, edges: np.ndarray, statistic=np.median
           ) -> tuple[np.ndarray, np.ndarray]:
    """Bin centres and the statistic of y in each bin of x."""
    which = np.clip(np.digitize(x, edges) - 1, 0, len(edges) - 2)
    centres = 0.5 * (edges[:-1] + edges[1:])
    return centres, np.array([statistic(y[which == b]) if np.any(which == b) else np.nan
                              for b in range(len(edges) - 1)])


def main(folder: Path, out: Path) -> None:
    rows = pq.read_table(folder / "rows.parquet").to_pylist()
    summary = json.loads((folder / "summary.json").read_text())
    limit = summary["spec"]["fail_if_above"]["final_position_error_m"]
    plt = _pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(11, 8))
    for name in summary["spec"]["controllers"]:
        mine = [r for r in rows if r["controller"] == name]
        noise = 1e3 * np.array([r[NOISE] for r in mine])
        payload = np.array([r[PAYLOAD] for r in mine])
        error = np.array([r["final_position_error_m"] if r["final_position_error_m"] is not None else np.inf
                          for r in mine])
        failed = np.array([r["status"] != "ok" for r in mine])
        shown = np.minimum(error, 1.0)  # a diverged run drawn at 1 m
        for ax, x, edges in ((axes[0, 0], noise, np.linspace(0, 1, BINS + 1)),
                             (axes[0, 1], payload, np.linspace(0, 10, BINS + 1))):
            points = ax.scatter(x, shown, s=5, alpha=0.35, lw=0)
            centres, median = binned(x, shown, edges)
            ax.plot(centres, median, lw=2, color=points.get_facecolor()[0][:3], label=f"{name} (median)")
        for ax, x, edges in ((axes[1, 0], noise, np.linspace(0, 1, BINS + 1)),
                             (axes[1, 1], payload, np.linspace(0, 10, BINS + 1))):
            centres, share = binned(x, 100.0 * failed, edges, np.mean)
            ax.plot(centres, share, "o-", lw=2, label=f"{name}: {100 * failed.mean():.1f} % in all")
    for ax in axes[0]:
        ax.axhline(limit, color="k", ls="--", lw=1, label=f"failure: {100 * limit:g} cm")
        ax.set_yscale("log")
        ax.set_ylabel("final position error (m)")
    for ax in axes[1]:
        ax.set_ylabel(f"failed runs (%), final error > {100 * limit:g} cm")
        ax.set_ylim(bottom=0)
    for ax in axes[:, 0]:
        ax.set_xlabel("pose noise σ on x, y and z (mm)")
    for ax in axes[:, 1]:
        ax.set_xlabel("payload picked up at t = 5 s (kg)")
    for ax in axes.flat:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    spec = summary["spec"]
    fig.suptitle(f"{spec['runs']} draws of pose noise (0-1 mm) and payload (0-10 kg), both laws from "
                 f"{spec['estimate']}, {spec['duration_s']:g} s each", fontsize=10)
    _save(fig, out)


if __name__ == "__main__":
    main(Path(sys.argv[1]), Path(sys.argv[2]))
