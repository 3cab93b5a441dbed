"""Figures and the report folder of a wrench-feasible workspace analysis
(:mod:`cablesim.analysis.workspace` computes; this draws and writes)."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from cablesim import checks
from cablesim.analysis.workspace import (
    DEFAULT_RESOLUTION,
    WorkspaceResult,
    grid_axes,
    trajectory_margins,
    wrench_feasible_workspace,
)
from cablesim.io import output
from cablesim.model.geometry import Bounds
from cablesim.model.patterns import pattern
from cablesim.model.robot import CableRobot
from cablesim.report import plots
from cablesim.sim.scenario import RobotConfig

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure


# -------------------------------------------------------------------------- figures
def plot_slice(
    result: WorkspaceResult,
    path: str | Path,
    base_anchors: np.ndarray | None = None,
    trajectory_positions: np.ndarray | None = None,
    title: str | None = None,
) -> Path:
    """Draw a 2-D slice (one axis of ``result`` of length 1) as a PNG: the margin as a colour
    map (its colour bar as tall as the plot), the feasible border (margin = 0) as a contour,
    the base anchors projected onto the plane and, if given, a path (M, 3) projected onto
    it, to one scale in both directions (the figure sized to the slice); the legend below,
    clear of the axis labels. Returns the file's path."""
    with plots.style():
        return _slice_figure(result, path, base_anchors, trajectory_positions, title)


def plot_tension_slice(
    result: WorkspaceResult,
    path: str | Path,
    base_anchors: np.ndarray | None = None,
    trajectory_positions: np.ndarray | None = None,
) -> Path:
    """As :func:`plot_slice`, the largest tension of ``result.method`` (a result computed
    with a method) as the colour map, blank where the method finds no tensions, with the
    border of the wrench-feasible set for comparison. Returns the file's path."""
    if result.tension_peak is None:
        raise ValueError("plot_tension_slice needs a result computed with a method")
    with plots.style():
        return _slice_figure(result, path, base_anchors, trajectory_positions, None, peak=True)


def slice_frame(axes: tuple[np.ndarray, ...], first: int, second: int, base_anchors: np.ndarray | None
                ) -> tuple[Figure, Axes, list[tuple[float, float]]]:
    """(figure, its axes, the (low, high) limits of axes ``first`` and ``second``) for a slice
    of the grid ``axes`` (x, y, z): room left for anchors on the edge of the grid (the default
    bounds end at them), and the figure in the slice's shape (within 3:10 and 2:1), so that
    the plot at one scale fills it instead of floating in blank space."""
    limits = []
    for axis in (first, second):
        values = [axes[axis]] + ([base_anchors[:, axis]] if base_anchors is not None else [])
        low_end, high_end = min(v.min() for v in values), max(v.max() for v in values)
        pad = 0.04 * (high_end - low_end or 1.0)
        limits.append((low_end - pad, high_end + pad))
    shape = float(np.clip((limits[1][1] - limits[1][0]) / (limits[0][1] - limits[0][0]), 0.3, 2.0))
    figure = plots.new_figure((6.4, float(np.clip(1.7 + 4.6 * shape, 3.2, 8.0))))
    return figure, figure.add_subplot(), limits


def _slice_figure(result: WorkspaceResult, path: str | Path, base_anchors: np.ndarray | None,
                  trajectory_positions: np.ndarray | None, title: str | None, peak: bool = False
                  ) -> Path:
    from matplotlib.colors import TwoSlopeNorm

    axes = (result.x, result.y, result.z)
    flat = [i for i, a in enumerate(axes) if a.size == 1]
    if len(flat) != 1:
        raise ValueError("plot_slice needs a result with exactly one axis of a single point")
    normal = flat[0]
    first, second = (i for i in range(3) if i != normal)
    names = "xyz"
    margin = np.squeeze(result.margin, axis=normal)  # (len first, len second)
    finite = margin[np.isfinite(margin)]
    tension = None if result.tension_peak is None else np.squeeze(result.tension_peak, axis=normal)
    figure, ax, limits = slice_frame(axes, first, second, base_anchors)
    if peak and tension is not None:
        found = np.isfinite(tension)
        if found.any():
            mesh = ax.pcolormesh(axes[first], axes[second], np.ma.masked_invalid(tension).T,
                                 cmap="viridis", shading="nearest")
            bar = figure.colorbar(mesh, cax=ax.inset_axes((1.04, 0.0, 0.045, 1.0)))
            bar.set_label(f"largest tension, {result.method} (N)")
        if finite.size and finite.min() < 0.0 < finite.max():
            ax.contour(axes[first], axes[second], margin.T, levels=[0.0], colors="k", linewidths=1.5)
    elif finite.size:
        low, high = float(finite.min()), float(finite.max())
        crosses = low < 0.0 < high
        if crosses:  # red for infeasible, green for feasible, white at the border
            low = max(low, -high)  # deep outside (large negative bounds) saturates
        shown = np.clip(margin, low, high)
        norm = TwoSlopeNorm(vmin=low, vcenter=0.0, vmax=high) if crosses else None
        mesh = ax.pcolormesh(axes[first], axes[second], shown.T, cmap="RdYlGn", norm=norm,
                             shading="nearest")
        # On an inset of the axes, so that it is exactly as tall as the plot at one scale.
        bar = figure.colorbar(mesh, cax=ax.inset_axes((1.04, 0.0, 0.045, 1.0)))
        bar.set_label("capacity margin (N)")
        if crosses:
            ax.contour(axes[first], axes[second], shown.T, levels=[0.0], colors="k",
                       linewidths=1.5)
    if base_anchors is not None:
        ax.plot(base_anchors[:, first], base_anchors[:, second], "s", color="navy", ms=6,
                label="base anchors (projected)")
    if trajectory_positions is not None:
        ax.plot(trajectory_positions[:, first], trajectory_positions[:, second], "-",
                color="magenta", lw=2, label="trajectory (projected)")
    ax.set_xlim(*limits[0])
    ax.set_ylim(*limits[1])
    ax.set_xlabel(f"{names[first]} (m)")
    ax.set_ylabel(f"{names[second]} (m)")
    ax.set_aspect("equal")
    level = float(axes[normal][0])
    shape = pattern(result.motion)
    degrees = np.degrees(result.orientation).round(1).tolist()
    angles = [f"θ{axis - 2}" for axis in shape.pose_axes if axis >= 3]  # the pattern's own angles
    held = ", ".join(f"{angle} = {degrees[int(angle[1]) - 1]:g}°" for angle in angles)  # a pattern's own
    at = f", Θ = {degrees}°" if shape.spatial else f", {held}" if angles else ""
    where = f"{result.robot}: {names[normal]} = {level:.6g} m{at}"
    if peak:
        title = title or (f"{where}; the weight held by {result.method}\n(blank: it finds no tensions; "
                          "black: the wrench-feasible border)")
    moments = ("\n(capacity margin: torque margins in N·m count as N)" if shape.has_orientation
               else "\n(capacity margin of the force, N)")
    ax.set_title(title or f"{where}; black: feasible border{moments}", fontsize=9)
    ax.grid(False)
    if base_anchors is not None or trajectory_positions is not None:
        plots.legend_outside(figure, *ax.get_legend_handles_labels(), ncols=2)
    return plots.save(figure, path)


def write_workspace_report(
    config: RobotConfig,
    out_dir: str | Path,
    orientation: ArrayLike = (0.0, 0.0, 0.0),
    resolution: int = DEFAULT_RESOLUTION,
    trajectory: bool = True,
    progress: Callable[[float], None] | None = None,
    figures: bool = True,
    method: str | None = None,
) -> dict[str, Any]:
    """Workspace of a robot file into ``out_dir``: workspace_xy.png, workspace_xz.png,
    workspace_yz.png (slices through the middle of the trajectory's extent, or the base anchors'
    centroid and the middle height; not with ``figures`` False), tensions_xy.png (the largest
    tension of ``method``, by default the robot's own distribution method, on the xy slice),
    workspace.npz (the grid, its margin, the method's largest tensions and the slices) and
    summary.json, on the grid of the file's [workspace] box (by default the robot's frame).
    The file's wrench box applies to the margin. Returns the summary.

    summary.json holds :meth:`WorkspaceResult.summary` plus robot, orientation_rad,
    resolution, bounds_m and, with ``trajectory``, trajectory_inside,
    trajectory_margin_min_N and trajectory_worst_time_s (the dynamic wrench M q̈ + c + g
    of the desired motion at the trajectory's own poses, sampled every :data:`PATH_STEP_S`).
    """
    robot = config.robot
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    theta = checks.finite_array("orientation", orientation)
    bounds = config.workspace_bounds
    box_min, box_max = config.wrench_min, config.wrench_max
    method = method or robot.tension_method
    result = wrench_feasible_workspace(robot, orientation=theta, wrench_min=box_min,
                                       wrench_max=box_max, resolution=resolution, bounds=bounds,
                                       progress=progress, method=method)
    shape = robot.pattern
    planar = 1 not in shape.pose_axes  # a slice of the vertical x-z plane, the robot's own
    summary: dict[str, Any] = {"robot": robot.name, "orientation_rad": theta.tolist(),
                               "resolution": int(resolution), "bounds_m": [list(b) for b in bounds],
                               **result.summary()}
    if not shape.spatial:
        summary["motion"] = shape.name
    if planar:  # its volume is 0: the area of its plane instead
        summary["feasible_area_m2"] = result.feasible_area()
    data: dict[str, np.ndarray] = {
        "x": result.x, "y": result.y, "z": result.z, "margin": result.margin,
        "tension_peak": result.tension_peak if result.tension_peak is not None else np.empty(0),
        "feasible": result.feasible, "orientation": theta, "base_anchors": robot.base_anchors,
        "wrench_min": box_min, "wrench_max": box_max,
    }
    path_positions = None
    if trajectory:
        check = trajectory_margins(robot, config.trajectory, wrench_min=box_min, wrench_max=box_max,
                                   dynamic=True)
        path_positions = shape.embed_pose(check.q)[:, :3]
        centre = 0.5 * (path_positions.min(axis=0) + path_positions.max(axis=0))
        summary.update(trajectory_inside=check.inside,
                       trajectory_check="dynamic wrench M q̈ + c + g of the desired motion",
                       trajectory_margin_min_N=_json_number(check.margin_min_N),
                       trajectory_worst_time_s=check.worst_time)
        data.update(trajectory_times=check.times, trajectory_q=check.q,
                    trajectory_margin=check.margin)
    else:
        centre = anchors_centre(robot, bounds)
    fine = grid_axes(bounds, SLICE_RESOLUTION)
    files = []
    planes = (("xz", 1),) if planar else (("xy", 2), ("xz", 1), ("yz", 0))
    if planar:
        centre[1] = 0.0
    tension_plane = planes[0][0]  # where the method's largest tensions are drawn
    for plane, normal in planes:
        axes = list(fine)
        axes[normal] = np.array([centre[normal]])
        cut = wrench_feasible_workspace(robot, axes[0], axes[1], axes[2], orientation=theta,
                                        wrench_min=box_min, wrench_max=box_max,
                                        method=method if plane == tension_plane else None)
        if figures:
            name = f"workspace_{plane}.png"
            plot_slice(cut, out / name, robot.base_anchors, path_positions)
            files.append(name)
            if cut.tension_peak is not None:
                plot_tension_slice(cut, out / f"tensions_{plane}.png", robot.base_anchors, path_positions)
                files.append(f"tensions_{plane}.png")
        if cut.tension_peak is not None:
            data[f"slice_{plane}_tension_peak"] = np.squeeze(cut.tension_peak, axis=normal)
        data[f"slice_{plane}_margin"] = np.squeeze(cut.margin, axis=normal)
        data[f"slice_{plane}_level"] = np.array(centre[normal])
    summary["figures"] = files
    output.write_arrays(out / "workspace.npz", data)
    output.write_json(out / "summary.json", summary)
    return summary


def anchors_centre(robot: CableRobot, bounds: Bounds) -> np.ndarray:
    """Where the slices cross without a trajectory: under the base anchors' centroid, at the
    middle height of the grid."""
    return np.array([robot.base_anchors[:, 0].mean(), robot.base_anchors[:, 1].mean(),
                     0.5 * (bounds[2][0] + bounds[2][1])])


SLICE_RESOLUTION = 101
"""Points per axis of the 2-D slices drawn by :func:`write_workspace_report`."""


def _json_number(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None
