"""Figures and report folders of the workspace kinds (:mod:`cablesim.analysis.kinds`
computes; this draws and writes): slices of a kind on positions, the orientation workspace,
and the table of where each condition first breaks along a trajectory."""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from cablesim import checks
from cablesim.analysis import kinds
from cablesim.analysis.kinds import FirstFailure, KindResult, KindSettings, OrientationResult
from cablesim.analysis.workspace import DEFAULT_RESOLUTION, grid_axes
from cablesim.io import output
from cablesim.report import plots
from cablesim.report.workspace import anchors_centre, slice_frame
from cablesim.sim.scenario import RobotConfig

FIRST_FAILURE_FILE = "first_failure.csv"
SLICE_RESOLUTION = 101
"""Points per axis of the 2-D slices drawn by :func:`write_kind_report`."""
NOT_HELD_COLOUR = "#e6b8b8"


# -------------------------------------------------------------------------- figures
def _value_map(ax: Any, figure: Any, first: np.ndarray, second: np.ndarray, value: np.ndarray,
               held: np.ndarray, label: str) -> None:
    """The value where the condition holds as a colour map, a pale red where it does not, and
    the border between them in black; the colour bar as tall as the plot."""
    from matplotlib.colors import ListedColormap

    ax.pcolormesh(first, second, np.where(held, np.nan, 1.0).T, cmap=ListedColormap([NOT_HELD_COLOUR]),
                  shading="nearest")
    shown = np.where(held & np.isfinite(value), value, np.nan)
    if np.isfinite(shown).any():
        mesh = ax.pcolormesh(first, second, np.ma.masked_invalid(shown).T, cmap="viridis", shading="nearest")
        bar = figure.colorbar(mesh, cax=ax.inset_axes((1.04, 0.0, 0.045, 1.0)))
        bar.set_label(label)
    if held.any() and not held.all():
        ax.contour(first, second, held.T.astype(float), levels=[0.5], colors="k", linewidths=1.2)


def plot_kind_slice(result: KindResult, path: str | Path, base_anchors: np.ndarray | None = None,
                    trajectory_positions: np.ndarray | None = None) -> Path:
    """A 2-D slice of a kind (one axis of ``result`` of length 1) as a PNG: its value where it
    holds as a colour map, pale red where it does not, black the border; the base anchors and,
    if given, a path (M, 3) projected onto the plane, at one scale. Returns the file's path."""
    with plots.style():
        axes = (result.x, result.y, result.z)
        flat = [i for i, a in enumerate(axes) if a.size == 1]
        if len(flat) != 1:
            raise ValueError("plot_kind_slice needs a result with exactly one axis of a single point")
        normal = flat[0]
        first, second = (i for i in range(3) if i != normal)
        figure, ax, limits = slice_frame(axes, first, second, base_anchors)
        _value_map(ax, figure, axes[first], axes[second], np.squeeze(result.value, axis=normal),
                   np.squeeze(result.held, axis=normal), f"{result.value_name} ({result.unit})")
        if base_anchors is not None:
            ax.plot(base_anchors[:, first], base_anchors[:, second], "s", color="navy", ms=6,
                    label="base anchors (projected)")
        if trajectory_positions is not None:
            ax.plot(trajectory_positions[:, first], trajectory_positions[:, second], "-", color="magenta",
                    lw=2, label="trajectory (projected)")
        names = "xyz"
        ax.set_xlim(*limits[0])
        ax.set_ylim(*limits[1])
        ax.set_xlabel(f"{names[first]} (m)")
        ax.set_ylabel(f"{names[second]} (m)")
        ax.set_aspect("equal")
        degrees = np.degrees(result.orientation).round(1).tolist()
        ax.set_title(f"{result.robot}, {result.kind}: {names[normal]} = {float(axes[normal][0]):.6g} m, "
                     f"Θ = {degrees}°\n(pale red: does not hold; black: its border)", fontsize=9)
        ax.grid(False)
        if base_anchors is not None or trajectory_positions is not None:
            plots.legend_outside(figure, *ax.get_legend_handles_labels(), ncols=2)
        return plots.save(figure, path)


def plot_orientation(result: OrientationResult, path: str | Path) -> Path:
    """The orientation workspace as a PNG: one panel of θ1 × θ2 (degrees) per spin θ3, the
    value where the kind holds as a colour map, pale red where it does not. Returns the path."""
    with plots.style():
        count = result.theta3.size
        columns = min(count, 5)
        rows = math.ceil(count / columns)
        figure = plots.new_figure((2.9 * columns + 1.4, 3.0 * rows + 0.6))
        grid = figure.add_gridspec(rows, columns)
        first, second = np.degrees(result.theta1), np.degrees(result.theta2)
        finite = result.value[result.held & np.isfinite(result.value)]
        low, high = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
        mesh = None
        from matplotlib.colors import ListedColormap

        for k in range(count):
            ax = figure.add_subplot(grid[k // columns, k % columns])
            held = result.held[:, :, k]
            ax.pcolormesh(first, second, np.where(held, np.nan, 1.0).T,
                          cmap=ListedColormap([NOT_HELD_COLOUR]), shading="nearest")
            shown = np.where(held & np.isfinite(result.value[:, :, k]), result.value[:, :, k], np.nan)
            if np.isfinite(shown).any():
                mesh = ax.pcolormesh(first, second, np.ma.masked_invalid(shown).T, cmap="viridis",
                                     shading="nearest", vmin=low, vmax=high if high > low else low + 1.0)
            if held.any() and not held.all():
                ax.contour(first, second, held.T.astype(float), levels=[0.5], colors="k", linewidths=1.2)
            ax.set_aspect("equal")
            ax.set_xlabel("θ1 (degrees)")
            ax.set_ylabel("θ2 (degrees)")
            ax.set_title(f"θ3 = {math.degrees(result.theta3[k]):.4g}°: {held.mean():.0%} held", fontsize=9)
            ax.grid(False)
        if mesh is not None:  # on an inset of the last panel: exactly as tall as the panels
            bar = figure.colorbar(mesh, cax=ax.inset_axes((1.06, 0.0, 0.06, 1.0)))
            bar.set_label(f"{result.value_name} ({result.unit})")
        position = ", ".join(f"{v:.4f}".rstrip("0").rstrip(".") for v in result.position)
        figure.suptitle(f"{result.robot}, orientation workspace ({result.kind}) at [{position}] m; "
                        "pale red: does not hold", fontsize=10)
        return plots.save(figure, path)


# -------------------------------------------------------------------------- report folders
def _json_ready(summary: dict[str, Any]) -> dict[str, Any]:
    return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in summary.items()}


def write_kind_report(
    config: RobotConfig,
    out_dir: str | Path,
    kind: str,
    orientation: ArrayLike = (0.0, 0.0, 0.0),
    resolution: int = DEFAULT_RESOLUTION,
    trajectory: bool = True,
    progress: Callable[[float], None] | None = None,
    figures: bool = True,
    method: str | None = None,
) -> dict[str, Any]:
    """A kind of a robot file on its [workspace] grid into ``out_dir``: {kind}_xy.png,
    {kind}_xz.png, {kind}_yz.png (slices through the middle of the trajectory's extent, or the
    base anchors' centroid and the middle height; not with ``figures`` False), {kind}.npz (the
    grid, its value and held, the slices) and summary.json; with ``trajectory`` also
    :data:`FIRST_FAILURE_FILE`. ``method``: the tension method of ``static`` (None: the
    robot's). Returns the summary (:meth:`KindResult.summary` plus robot, orientation_rad,
    resolution, bounds_m, figures and, with ``trajectory``, first_failure)."""
    robot = config.robot
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    theta = checks.finite_array("orientation", orientation)
    settings = config.kind_settings(method)
    bounds = config.workspace_bounds
    result = kinds.kind_workspace(robot, kind, orientation=theta, settings=settings, resolution=resolution,
                                  bounds=bounds, progress=progress)
    summary: dict[str, Any] = {"robot": robot.name, "orientation_rad": theta.tolist(),
                               "resolution": int(resolution), "bounds_m": [list(b) for b in bounds],
                               **result.summary()}
    if kind == "interference":
        summary.update(cable_diameter_m=config.cable_diameter,
                       platform_shape=config.platform_shape is not None)
    if kind == "static":
        summary["method"] = settings.method or robot.tension_method
    data: dict[str, np.ndarray] = {"x": result.x, "y": result.y, "z": result.z, "value": result.value,
                                   "held": result.held, "orientation": theta,
                                   "base_anchors": robot.base_anchors}
    path_positions = None
    if trajectory:
        failures = write_first_failures(config, out, settings)
        summary["first_failure"] = [f.row() for f in failures]
        times = np.linspace(0.0, config.trajectory.duration, 400)
        path_positions = config.trajectory.evaluate(times)[0][:, :3]
        centre = 0.5 * (path_positions.min(axis=0) + path_positions.max(axis=0))
    else:
        centre = anchors_centre(robot, bounds)
    fine = grid_axes(bounds, SLICE_RESOLUTION)
    files = []
    for plane, normal in (("xy", 2), ("xz", 1), ("yz", 0)):
        axes = list(fine)
        axes[normal] = np.array([centre[normal]])
        cut = kinds.kind_workspace(robot, kind, axes[0], axes[1], axes[2], orientation=theta,
                                   settings=settings)
        if figures:
            name = f"{kind}_{plane}.png"
            plot_kind_slice(cut, out / name, robot.base_anchors, path_positions)
            files.append(name)
        data[f"slice_{plane}_value"] = np.squeeze(cut.value, axis=normal)
        data[f"slice_{plane}_level"] = np.array(centre[normal])
    summary["figures"] = files
    output.write_arrays(out / f"{kind}.npz", data)
    output.write_json(out / "summary.json", _json_ready(summary))
    return summary


def write_orientation_report(
    config: RobotConfig,
    out_dir: str | Path,
    kind: str = "wrench-feasible",
    position: ArrayLike | None = None,
    tilt: float = math.radians(30.0),
    spin: float = math.radians(30.0),
    resolution: int = 41,
    spins: int = 5,
    trajectory: bool = False,
    progress: Callable[[float], None] | None = None,
    figures: bool = True,
    method: str | None = None,
) -> dict[str, Any]:
    """The orientation workspace of a robot file at ``position`` (m; default: the middle of
    its trajectory's extent) into ``out_dir``: orientation.png (not with ``figures`` False),
    orientation.npz (the angles, value and held) and summary.json
    (:meth:`OrientationResult.summary` plus robot, tilt_deg, spin_deg and, with
    ``trajectory``, first_failure, also written as :data:`FIRST_FAILURE_FILE`). Angles in rad."""
    robot = config.robot
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    settings = config.kind_settings(method)
    if position is None:
        poses = config.trajectory.evaluate(np.linspace(0.0, config.trajectory.duration, 400))[0]
        position = 0.5 * (poses[:, :3].min(axis=0) + poses[:, :3].max(axis=0))
    theta1, theta2, theta3 = kinds.orientation_axes(tilt, spin, resolution, spins)
    result = kinds.orientation_workspace(robot, position, kind, theta1, theta2, theta3, settings, progress)
    summary: dict[str, Any] = {"robot": robot.name, "tilt_deg": math.degrees(tilt),
                               "spin_deg": math.degrees(spin), **result.summary()}
    if trajectory:
        summary["first_failure"] = [f.row() for f in write_first_failures(config, out, settings)]
    files = []
    if figures:
        plot_orientation(result, out / "orientation.png")
        files.append("orientation.png")
    summary["figures"] = files
    output.write_arrays(out / "orientation.npz", {"position": result.position, "theta1": result.theta1,
                                                  "theta2": result.theta2, "theta3": result.theta3,
                                                  "value": result.value, "held": result.held})
    output.write_json(out / "summary.json", _json_ready(summary))
    return summary


def first_failure_table(failures: list[FirstFailure]) -> str:
    """The first failures as CSV text, one row per condition (:meth:`FirstFailure.row`); empty
    cells where a condition never breaks."""
    rows = [f.row() for f in failures]
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=list(rows[0]), lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: "" if v is None else f"{v:.9g}" if isinstance(v, float) else v
                         for k, v in row.items()})
    return text.getvalue()


def write_first_failures(config: RobotConfig, out_dir: str | Path, settings: KindSettings | None = None
                         ) -> list[FirstFailure]:
    """:data:`FIRST_FAILURE_FILE` in ``out_dir``: where each condition first breaks along the
    robot file's trajectory (:func:`cablesim.analysis.kinds.first_failures`). Returns the rows."""
    failures = kinds.first_failures(config.robot, config.trajectory, settings or config.kind_settings())
    output.write_atomically(Path(out_dir) / FIRST_FAILURE_FILE, first_failure_table(failures))
    return failures
