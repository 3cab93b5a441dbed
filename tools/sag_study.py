"""docs/cables.md's sag study: what the cables' weight does to CoGiRo and FAST.

    python tools/sag_study.py [--resolution R] [--figure PATH]

Each robot gets catenary cables (the models below: CASPR's files give no cables' mass or
stiffness) and is compared, on a horizontal slice through its trajectory's start, with the
same cables weightless (elastic lines of the same EA), by cablesim.analysis.sag: where its
weight is held within the limits, how much its largest tension rises, how much longer or
shorter its winches must wind, and how far the platform sinks if the winches wind the
weightless lengths. Prints the table in Markdown and draws the figure.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from cablesim.analysis.sag import SagSlice, sag_slice
from cablesim.cli.common import ProgressBar
from cablesim.io import robot_file
from cablesim.model.cables import make_model
from cablesim.report import plots

# (robot, EA in N, weight per metre in N/m, where the numbers come from, the slice's half
# width in x and y (m; None: the robot file's workspace box))
CABLES = (
    ("cogiro", 7.3e5, 0.61, "4 mm 7x19 steel wire rope: E·A ≈ 105 GPa × 6.9 mm², 62 g/m", None),
    ("fast", 2.7e8, 137.0, "a 50 mm-class steel strand (assumed; sized for the file's 1.2 MN limit): "
     "E·A ≈ 160 GPa × 1700 mm², 14 kg/m", 90.0),  # its weight is held within ~70 m of the axis
)


def study(resolution: int) -> list[tuple[str, str, SagSlice]]:
    slices = []
    for name, ea, w, source, half_width in CABLES:
        cfg = robot_file.load(name)
        robot = cfg.robot.replace(cable_models=make_model("catenary", axial_stiffness=ea, weight_per_metre=w))
        z = float(cfg.trajectory.evaluate(0.0)[0][2])
        bounds = cfg.workspace_bounds
        if half_width is not None:
            bounds = ((-half_width, half_width), (-half_width, half_width), bounds[2])
        cut = sag_slice(robot, bounds, z, resolution=resolution,
                        progress=ProgressBar(f"{name}, {resolution}² grid"))
        slices.append((name, source, cut))
    return slices


def table(slices: list[tuple[str, str, SagSlice]]) -> list[str]:
    lines = ["| robot | cables | z (m) | held, weightless / sagging | largest tension rise | "
             "wound length change | sink on weightless lengths |",
             "| --- | --- | ---: | ---: | ---: | ---: | ---: |"]
    for name, source, cut in slices:
        s = cut.summary()
        held = f"{s['rigid_held']} / {s['held']} of {s['points']}"
        rise = f"{100 * s['tension_rise_median']:.3g} % median, {100 * s['tension_rise_max']:.3g} % at most"
        sink = f"{1e3 * s['sink_median_m']:.3g} mm median, {1e3 * s['sink_max_m']:.3g} mm at most"
        lines.append(f"| {name} | {source} | {cut.z:.4g} | {held} | {rise} | "
                     f"up to {1e3 * s['length_correction_max_m']:.3g} mm | {sink} |")
    return lines


def figure(slices: list[tuple[str, str, SagSlice]], path: Path) -> Path:
    with plots.style():
        fig = plots.new_figure((9.6, 3.4 * len(slices) + 0.6))
        for row, (name, _, cut) in enumerate(slices):
            panels = ((cut.tension_rise, "largest tension rise (%)", 100),
                      (cut.sink, "sink on weightless lengths (mm)", 1e3))
            for col, (values, label, scale) in enumerate(panels):
                ax = fig.add_subplot(len(slices), 2, 2 * row + col + 1)
                shown = np.ma.masked_invalid(np.where(cut.rigid_held, values, np.nan) * scale)
                mesh = ax.pcolormesh(cut.x, cut.y, shown, cmap="viridis", shading="nearest")
                bar = fig.colorbar(mesh, cax=ax.inset_axes((1.04, 0.0, 0.045, 1.0)))
                bar.set_label(label, fontsize=8)
                lost = cut.rigid_held & ~cut.held
                if lost.any():
                    yy, xx = np.nonzero(lost)
                    ax.plot(cut.x[xx], cut.y[yy], "x", color="crimson", ms=5, label="held only weightless")
                    ax.legend(loc="lower left", fontsize=7)
                ax.set_aspect("equal")
                ax.set_title(f"{name}, z = {cut.z:.4g} m", fontsize=9)
                ax.set_xlabel("x (m)")
                ax.set_ylabel("y (m)")
                ax.grid(False)
        fig.suptitle("What the cables' weight does, where the weightless cables hold the weight "
                     "(blank: they do not)", fontsize=10)
        return plots.save(fig, path)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--resolution", type=int, default=15)
    parser.add_argument("--figure", type=Path, default=Path("docs/sag.png"))
    args = parser.parse_args()
    slices = study(args.resolution)
    print("\n".join(table(slices)))
    print(f"Wrote {figure(slices, args.figure)}")


if __name__ == "__main__":
    main()
