"""The figure and table of the centre-of-mass study (docs/center_of_mass_study.png) from the
two sweeps' folders:

    cablesim sweep examples/center_of_mass/adapt7.toml --out com7
    cablesim sweep examples/center_of_mass/adapt10.toml --out com10
    python examples/center_of_mass/figure.py com7 com10 docs/center_of_mass_study.png
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

from cablesim.model.parameters import RHO10
from cablesim.report import plots

CENTER = [f"platform.center_of_mass.{k}" for k in range(3)]
EDGES_MM = np.array([0.0, 15.0, 30.0, 45.0, 60.0, 90.0])  # |c| bins; the cube's corner is at 87 mm
LAWS = {"adaptive": "the paper's law", "slotine-li": "Slotine-Li"}


def binned(x: np.ndarray, y: np.ndarray, statistic=np.median) -> tuple[np.ndarray, np.ndarray]:
    """Bin centres (mm) and the statistic of the non-NaN y in each |c| bin (NaN where none)."""
    which = np.clip(np.digitize(x, EDGES_MM) - 1, 0, len(EDGES_MM) - 2)
    centres = 0.5 * (EDGES_MM[:-1] + EDGES_MM[1:])
    values = [y[(which == b) & ~np.isnan(y)] for b in range(len(EDGES_MM) - 1)]
    return centres, np.array([statistic(v) if v.size else np.nan for v in values])


def counts(x: np.ndarray) -> list[int]:
    """Draws in each |c| bin."""
    return np.histogram(np.clip(x, EDGES_MM[0], EDGES_MM[-1]), EDGES_MM)[0].tolist()


@plots.styled
def main(seven: Path, ten: Path, out: Path) -> None:
    fig, (failure_ax, tilt_ax, center_ax) = plots.subplots(1, 3, figsize=(15.0, 4.6))
    lines = ["| law | parameters adapted | failed (final error > 1 cm) | median final orientation error "
             "(runs that did not fail) | median final \\|ĉ − c\\| in x, y |",
             "| --- | --- | ---: | ---: | ---: |"]
    for folder, size, style in ((seven, 7, ":"), (ten, 10, "-")):
        rows = pq.read_table(folder / "rows.parquet").to_pylist()
        limit = json.loads((folder / "summary.json").read_text())["spec"]["fail_if_above"]
        for colour, name in zip(("tab:blue", "tab:orange"), LAWS, strict=True):
            mine = [row for row in rows if row["controller"] == name]
            center = np.array([[row[k] for k in CENTER] for row in mine])
            distance = 1e3 * np.linalg.norm(center, axis=1)
            failed = np.array([row["status"] != "ok" for row in mine], dtype=float)
            tilt = np.degrees([np.nan if row["final_orientation_error_rad"] is None or row["status"] != "ok"
                               else row["final_orientation_error_rad"] for row in mine])
            label = f"{LAWS[name]}, {size} parameters"
            failure_ax.plot(*binned(distance, 100 * failed, np.mean), "o" + style, color=colour, lw=2,
                            label=f"{label} (failed in {100 * failed.mean():.1f} % of all draws)")
            tilt_ax.semilogy(*binned(distance, tilt), "o" + style, color=colour, lw=2, label=label)
            learned = "assumed 0"
            if size == 10:
                estimate = np.array([row["final_params"] for row in mine])
                miss = 1e3 * np.linalg.norm(RHO10.center_of_mass(estimate)[:, :2] - center[:, :2], axis=1)
                miss[failed > 0] = np.nan
                center_ax.semilogy(*binned(distance, miss), "o" + style, color=colour, lw=2, label=label)
                learned = f"{np.nanmedian(miss):.2g} mm"
            lines.append(f"| {LAWS[name]} | {size} | {100 * failed.mean():.1f} % ({int(failed.sum())} of "
                         f"{len(mine)}) | {np.nanmedian(tilt):.3g}° | {learned} |")
    for centre, count in zip(0.5 * (EDGES_MM[:-1] + EDGES_MM[1:]), counts(distance), strict=True):
        failure_ax.annotate(f"{count}", (centre, -5), ha="center", va="center", fontsize=7, color="0.4")
    failure_ax.set(xlabel="|c|, centre of mass from the reference point (mm)", ylabel="failed runs (%)",
                   title=f"Failed: final position error > {1e3 * limit['final_position_error_m']:g} mm\n"
                   "(grey: draws in each bin)", ylim=(-10, 105))
    tilt_ax.set(xlabel="|c| (mm)", ylabel="final orientation error (°)",
                title="Final orientation error, median of runs that did not fail")
    center_ax.set(xlabel="|c| (mm)", ylabel="|ĉ − c| in x, y (mm)",
                  title="Centre of mass learned: |ĉ − c| in x, y, median")
    # One legend below the panels: each line is the same law and model in every panel.
    plots.legend_outside(fig, *failure_ax.get_legend_handles_labels(), ncols=2)
    fig.suptitle("Default robot from Table 2, centre of mass uniform in a 10 cm cube about the reference "
                 "point (500 draws, both laws on each)", fontsize=10)
    plots.save(fig, out)
    print("\n".join(lines))


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit("usage: python examples/center_of_mass/figure.py SWEEP7_DIR SWEEP10_DIR OUT.png")
    main(Path(sys.argv[1]), Path(sys.argv[2]), Path(sys.argv[3]))
