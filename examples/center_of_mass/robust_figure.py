"""The figure of the robust centre-of-mass study (docs/center_of_mass_robust.png) from the
sweep's folder, or from several folders of sweeps on the same draws:

    cablesim sweep examples/center_of_mass/robust10.toml --out robust10
    python examples/center_of_mass/robust_figure.py robust10 docs/center_of_mass_robust.png

Per controller: the share of failed runs and of runs that asked a cable to push, the final
position error, and how far the learnt centre of mass ĉ = (m·c)^/m̂ ends from the draw's, on
each axis (the runs that finished).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from cablesim.report import plots

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "sweep"))
from robust_figure import column, same_draws  # noqa: E402  (the sweep example's reader)

CENTRE = tuple(f"platform.center_of_mass.{axis}" for axis in range(3))
GOAL_MM = 2.0  # issue 24: the centre of mass within 2 mm in x, y and z


@plots.styled
def main(folders: list[Path], out: Path) -> None:
    rows, spec, names = same_draws(folders)
    limit = spec["fail_if_above"]["final_position_error_m"]
    fig, axes = plots.subplots(2, 2, figsize=(12.0, 8.5))
    (failed_ax, error_ax), (push_ax, centre_ax) = axes
    y = np.arange(len(names))
    failed, pushed, errors, offsets = [], [], [], []
    for name in names:
        mine = [row for row in rows if row["controller"] == name]
        ok = np.array([row["status"] == "ok" for row in mine])
        failed.append(100 * np.mean(~ok))
        pushed.append(100 * np.mean(column(mine, "min_tension_N") < 0))
        errors.append(1e3 * column(mine, "final_position_error_m")[ok])
        final = np.array([row["final_params"] for row, good in zip(mine, ok, strict=True) if good])
        final = final.reshape(-1, 10)
        true = np.column_stack([column(mine, key)[ok] for key in CENTRE])
        offsets.append(1e3 * np.abs(final[:, 1:4] / final[:, :1] - true))
    for ax, values, colour in ((failed_ax, failed, "tab:red"), (push_ax, pushed, "tab:gray")):
        ax.barh(y, values, color=colour)
        for i, value in enumerate(values):
            ax.text(value + 1, i, f"{value:.1f} %", va="center", fontsize=8)
        ax.set(yticks=y, yticklabels=names, xlim=(0, 115))
        ax.invert_yaxis()
    failed_ax.set_xlabel(f"failed runs (%): final error > {100 * limit:g} cm or out of the frame")
    push_ax.set_xlabel("runs that asked a cable to push (%)")
    error_ax.boxplot([e if e.size else [np.nan] for e in errors], orientation="horizontal", positions=y,
                     widths=0.6,
                     whis=(5, 95), showfliers=False)
    error_ax.set(yticks=y, yticklabels=[""] * len(names), xscale="log",
                 xlabel="final position error (mm), runs that finished: quartiles, 5-95 %")
    error_ax.invert_yaxis()
    width = 0.27
    for axis, (label, colour) in enumerate((("x", "tab:blue"), ("y", "tab:orange"), ("z", "tab:green"))):
        medians = [np.median(o[:, axis]) if len(o) else np.nan for o in offsets]
        high = [np.percentile(o[:, axis], 95) if len(o) else np.nan for o in offsets]
        position = y + (axis - 1) * width
        centre_ax.barh(position, medians, height=width, color=colour, label=label)
        centre_ax.plot(high, position, "|", color="k", ms=6)
    centre_ax.axvline(GOAL_MM, color="k", ls=":", lw=1)
    centre_ax.set(yticks=y, yticklabels=[""] * len(names), xlim=(0, None),
                  xlabel="|ĉ − c| (mm), runs that finished: median bars, 95th percentile ticks")
    centre_ax.invert_yaxis()
    centre_ax.legend(fontsize=8, ncol=3, loc="lower center", bbox_to_anchor=(0.5, 1.0))
    fig.suptitle(f"10 parameters adapted from {spec['estimate']}, the centre of mass up to 5 cm off the "
                 f"reference point: {spec['runs']} draws, {spec['duration_s']:g} s each", fontsize=10)
    plots.save(fig, out)


if __name__ == "__main__":
    main([Path(arg) for arg in sys.argv[1:-1]], Path(sys.argv[-1]))
