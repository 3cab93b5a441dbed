"""The figure and report folder of a lowest-frequency map
(:mod:`cablesim.analysis.stiffness` computes; this draws and writes)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from cablesim.analysis.stiffness import UNSTABLE, FrequencyMap, lowest_frequency_map
from cablesim.io import output
from cablesim.report import plots
from cablesim.sim.scenario import RobotConfig


def plot_frequency_map(fmap: FrequencyMap, path: str | Path, base_anchors: np.ndarray | None = None) -> Path:
    """The lowest eigenfrequency over the slice as a colour map (Hz, blank where the weight is
    not held, hatched-grey where the rest is unstable), with contour lines and the base
    anchors projected onto the plane, to one scale in both directions. Returns the path."""
    with plots.style():
        x, y = fmap.x, fmap.y
        span = (x[-1] - x[0]) or 1.0
        shape = float(np.clip((y[-1] - y[0]) / span, 0.3, 2.0))
        figure = plots.new_figure((6.4, float(np.clip(1.9 + 4.6 * shape, 3.4, 8.0))))
        ax = figure.add_subplot()
        found = np.isfinite(fmap.lowest_hz)
        if found.any():
            mesh = ax.pcolormesh(x, y, np.ma.masked_invalid(fmap.lowest_hz), cmap="viridis",
                                 shading="nearest")
            bar = figure.colorbar(mesh, cax=ax.inset_axes((1.04, 0.0, 0.045, 1.0)))
            bar.set_label("lowest eigenfrequency (Hz)")
            values = fmap.lowest_hz[found]
            if found.sum() >= 4 and values.max() > values.min():
                lines = ax.contour(x, y, fmap.lowest_hz, levels=6, colors="w", linewidths=0.8)
                ax.clabel(lines, fmt="%.3g", fontsize=7)
        unstable = fmap.reason == UNSTABLE
        if unstable.any():
            ax.pcolormesh(x, y, np.ma.masked_where(~unstable, np.ones_like(fmap.lowest_hz)),
                          cmap="Greys", vmin=0.0, vmax=2.0, shading="nearest")
        if base_anchors is not None:
            ax.plot(base_anchors[:, 0], base_anchors[:, 1], "s", color="crimson", ms=6,
                    label="base anchors (projected)")
            plots.legend_outside(figure, *ax.get_legend_handles_labels(), ncols=1)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        degrees = np.degrees(fmap.orientation).round(1).tolist()
        ax.set_title(f"{fmap.robot}: z = {fmap.z:.4g} m, Θ = {degrees}°; the platform at rest on its "
                     f"cables\n(blank: weight not held{'; grey: unstable' if unstable.any() else ''})",
                     fontsize=9)
        ax.grid(False)
        return plots.save(figure, path)


def write_stiffness_report(config: RobotConfig, out_dir: str | Path, z: float,
                           orientation: ArrayLike = (0.0, 0.0, 0.0), resolution: int = 21,
                           progress: Callable[[float], None] | None = None, figures: bool = True
                           ) -> dict[str, Any]:
    """The lowest-frequency map of a robot file's robot over the x, y of its workspace box
    at height ``z``: stiffness_xy.png (not with ``figures`` False), stiffness.npz (the grid,
    the frequencies, why a point has none, the lowest mode's translational share) and
    summary.json (:meth:`FrequencyMap.summary` plus robot, height, orientation, resolution).
    Returns the summary."""
    fmap = lowest_frequency_map(config.robot, config.workspace_bounds, z, orientation, resolution, progress)
    out = Path(out_dir)
    summary: dict[str, Any] = {"robot": fmap.robot, "z_m": fmap.z,
                               "orientation_rad": fmap.orientation.tolist(),
                               "resolution": int(resolution), **fmap.summary()}
    files = []
    if figures:
        plot_frequency_map(fmap, out / "stiffness_xy.png", config.robot.base_anchors)
        files.append("stiffness_xy.png")
    summary["figures"] = files
    output.write_arrays(out / "stiffness.npz", {
        "x": fmap.x, "y": fmap.y, "z": np.array(fmap.z), "orientation": fmap.orientation,
        "lowest_hz": fmap.lowest_hz, "reason": fmap.reason, "lowest_translation": fmap.lowest_translation})
    output.write_json(out / "summary.json", summary)
    return summary
