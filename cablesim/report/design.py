"""The figures of a design optimisation (`cablesim design`): the objective's history, and the
best design's workspace against the starting design's, through the task box."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from cablesim.analysis.workspace import wrench_feasible_workspace
from cablesim.model.geometry import anchor_bounds
from cablesim.planning.design import OBJECTIVES
from cablesim.report import plots

if TYPE_CHECKING:
    from cablesim.planning.design import DesignResult, Interference

HISTORY_FIGURE = "objective.png"
WORKSPACE_FIGURE = "workspace.png"
SLICE_POINTS = 81
"""Points per axis of the workspace slices."""
START_STYLE = {"color": "0.45", "ls": "--", "lw": 1.3}
BEST_COLOUR = "tab:green"


def _label(result: DesignResult) -> str:
    sense, unit, what = OBJECTIVES[result.problem.objective]
    return f"{what}{f' ({unit})' if unit else ''}"


@plots.styled
def objective_history(result: DesignResult, path: Path) -> Path:
    """The objective of the best member and the population's median, generation by
    generation (0: the initial population), against the starting design's; a design that
    interferes has no objective to draw (a gap, and no line for an interfering start)."""
    problem = result.problem
    history = result.state.history
    generations = np.array([g.generation for g in history])
    best = np.array([_finite(problem.objective_value(g.best_loss)) for g in history])
    median = np.array([_finite(problem.objective_value(g.median_loss)) for g in history])
    figure, ax = plots.subplots(figsize=(7.0, 4.2))
    ax.plot(generations, median, color="0.55", lw=1.0, marker=".", label="population median")
    ax.plot(generations, best, color=BEST_COLOUR, lw=1.6, marker="o", ms=3.5, label="best design")
    start = result.start_objective
    if start is not None:
        ax.axhline(start, **START_STYLE, label=f"starting design ({start:.4g})")
    ax.set(xlabel="generation", ylabel=_label(result),
           xlim=(0, max(1, int(generations.max()))))
    sense = OBJECTIVES[problem.objective][0]
    final = result.best_objective
    ax.set_title(f"{problem.robot.name}: {len(problem.variables)} design variables, "
                 f"{history[-1].evaluations:,} designs evaluated; {sense}d "
                 f"{'to ' + format(final, '.4g') if final is not None else ''}", fontsize=9)
    ax.legend(loc="best")
    return plots.save(figure, path)


def _finite(value: float | None) -> float:
    return math.nan if value is None else value


@plots.styled
def workspace_comparison(result: DesignResult, path: Path) -> Path:
    """The wrench-feasible workspace (payload and wrench box included) of the starting and
    the best design on two slices through the task box's centre, horizontal (xy) and
    vertical (xz), at the task's first orientation: the best design's feasible area
    filled, both borders, the task box, both designs' base anchors and their mounting
    regions projected onto the slice."""
    problem = result.problem
    start, best = problem.loaded(result.start_robot), problem.loaded(result.best_robot)
    task = problem.task
    centre = 0.5 * (task.min + task.max)
    anchors = np.vstack([start.base_anchors, best.base_anchors])
    frame = np.array(anchor_bounds(anchors))
    regions = problem.base_regions
    low = np.min([frame[:, 0], task.min, *(r.min for r in regions)], axis=0)
    high = np.max([frame[:, 1], task.max, *(r.max for r in regions)], axis=0)
    figure, axes = plots.subplots(1, 2, figsize=(11.0, 5.0))
    handles: dict[str, object] = {}
    for ax, (plane, normal) in zip(axes, (("xy", 2), ("xz", 1)), strict=True):
        first, second = (i for i in range(3) if i != normal)
        grid = [np.linspace(low[i], high[i], SLICE_POINTS) for i in range(3)]
        grid[normal] = np.array([centre[normal]])
        margins = []
        for robot in (start, best):
            cut = wrench_feasible_workspace(robot, grid[0], grid[1], grid[2],
                                            orientation=task.orientations[0],
                                            wrench_min=problem.wrench_min, wrench_max=problem.wrench_max)
            margins.append(np.squeeze(cut.margin, axis=normal).T)
        u, v = grid[first], grid[second]
        if np.nanmax(margins[1]) >= 0:  # the same level set as the border drawn below
            ax.contourf(u, v, np.nan_to_num(margins[1], neginf=-1e300), levels=[0.0, np.inf],
                        colors=[BEST_COLOUR], alpha=0.25)
        for margin, style, name in ((margins[0], START_STYLE, "start"),
                                    (margins[1], {"color": BEST_COLOUR, "lw": 1.8}, "best")):
            if np.nanmin(margin) < 0 < np.nanmax(margin):
                ax.contour(u, v, margin, levels=[0.0], colors=[style["color"]],
                           linestyles=[style.get("ls", "-")], linewidths=[style["lw"]])
            handles[f"{name} design: feasible border"] = ax.plot([], [], **style)[0]
        box = [task.min[first], task.max[first], task.min[second], task.max[second]]
        handles["task box"] = ax.plot([box[0], box[1], box[1], box[0], box[0]],
                                      [box[2], box[2], box[3], box[3], box[2]], color="k", lw=1.4)[0]
        for region in regions:
            r = [region.min[first], region.max[first], region.min[second], region.max[second]]
            handles["mounting regions (projected)"] = ax.plot(
                [r[0], r[1], r[1], r[0], r[0]], [r[2], r[2], r[3], r[3], r[2]], color="tab:blue", ls=":",
                lw=1.2)[0]
        b, c = start.base_anchors, best.base_anchors
        handles["start: base anchors (projected)"] = ax.plot(b[:, first], b[:, second], "s", mfc="none",
                                                             mec="0.35", ms=7)[0]
        handles["best: base anchors (projected)"] = ax.plot(c[:, first], c[:, second], "s", color="navy",
                                                            ms=4.5)[0]
        names = "xyz"
        pad = [0.04 * (high[i] - low[i]) for i in (first, second)]  # anchors on the frame's edge
        ax.set(xlabel=f"{names[first]} (m)", ylabel=f"{names[second]} (m)", aspect="equal",
               xlim=(low[first] - pad[0], high[first] + pad[0]),
               ylim=(low[second] - pad[1], high[second] + pad[1]),
               title=f"{plane} slice at {names[normal]} = {centre[normal]:.4g} m")
        ax.grid(False)
    plots.legend_outside(figure, list(handles.values()), list(handles), ncols=3)
    degrees = np.degrees(task.orientations[0]).round(2).tolist()
    start_value, best_value = result.start_objective, result.best_objective
    cables = "; ".join(f"{name} {_interference(problem.interference(robot), problem.task.pose_count)}"
                       for name, robot in (("start", result.start_robot), ("best", result.best_robot)))
    figure.suptitle(f"{problem.robot.name}: wrench-feasible workspace at Θ = {degrees}° with a "
                    f"{problem.payload:g} kg payload; {problem.objective} {_text(start_value)} → "
                    f"{_text(best_value)}\n{cables}")
    return plots.save(figure, path)


def _interference(found: Interference, poses: int) -> str:
    """``free (cables 1 and 2 closest, 83.2 mm clear)`` or ``18/192 poses interfere (...)``."""
    if found.clearance_m is None:
        return "nothing to compare"
    state = "free" if found.free else f"{found.interfering_poses}/{poses} poses interfere"
    return f"{state} ({found.where} closest, {1000 * found.clearance_m:.3g} mm clear)"


def _text(value: float | None) -> str:
    return "none" if value is None else f"{value:.4g}"


def design_figures(result: DesignResult, out: Path) -> list[Path]:
    """Both figures into ``out``."""
    return [objective_history(result, out / HISTORY_FIGURE),
            workspace_comparison(result, out / WORKSPACE_FIGURE)]
