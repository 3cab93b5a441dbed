"""Figures of simulation results, and the one figure style every figure of cablesim uses.

Every figure writer in cablesim (this module, :mod:`cablesim.report.scene`, the workspace slices,
calibration, sweeps, ``tools/`` and the examples) builds its figure with :func:`new_figure`
or :func:`subplots` under :func:`styled` and writes it with :func:`save`: matplotlib's Agg
canvas directly (no pyplot, no global backend switch, so figures render headless, leave an
interactive session alone and skip pyplot's import), constrained layout, and
:data:`STYLE`: a paper's sizes, a grid, and tick labels without offsets or multipliers
(units are chosen so that the numbers read as they are, see :func:`scaled_unit`).
A command's figures are drawn at once in forked processes by :func:`write_all`.
"""

from __future__ import annotations

import contextlib
import functools
import json
import os
import signal
import sys
import textwrap
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar, cast

import numpy as np

from cablesim.io import output

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from cablesim.sim.simulator import SimulationResult

AXES = ("x", "y", "z")
ANGLES = ("θ1", "θ2", "θ3")

# The rcParams of every figure: a paper's font sizes, a light grid, and plain tick labels
# (no "+2.4e2" offset, no "×10⁻⁴" multiplier between 10⁻⁷ and 10⁹).
STYLE: dict[str, Any] = {
    "font.size": 9.0,
    "axes.titlesize": 9.5,
    "axes.labelsize": 9.0,
    "figure.titlesize": 11.0,
    "legend.fontsize": 8.0,
    "xtick.labelsize": 8.0,
    "ytick.labelsize": 8.0,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "grid.linewidth": 0.6,
    "lines.linewidth": 1.2,
    "legend.framealpha": 0.85,
    "legend.borderaxespad": 0.4,
    "axes.formatter.useoffset": False,
    "axes.formatter.limits": (-7, 9),
    "savefig.dpi": 110,
    "figure.dpi": 110,
}
DPI = STYLE["savefig.dpi"]
# Colours of the runs of a figure in order, the desired motion's style.
DESIRED: dict[str, Any] = {"color": "k", "ls": "--", "lw": 1.4}

F = TypeVar("F", bound=Callable[..., Any])


@contextlib.contextmanager
def style() -> Iterator[None]:
    """:data:`STYLE` in force: build, draw and save a figure inside it."""
    import matplotlib

    with matplotlib.rc_context(cast(Any, STYLE)):
        yield


def styled(writer: F) -> F:
    """A figure writer run under :func:`style`."""

    @functools.wraps(writer)
    def run(*args: Any, **kwargs: Any) -> Any:
        with style():
            return writer(*args, **kwargs)

    return run  # type: ignore[return-value]


def new_figure(figsize: tuple[float, float], dpi: float = DPI) -> Figure:
    """An empty figure on an Agg canvas, constrained layout."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=figsize, dpi=dpi, layout="constrained")
    FigureCanvasAgg(figure)
    return figure


def subplots(nrows: int = 1, ncols: int = 1, figsize: tuple[float, float] = (8.0, 5.0),
             **kwargs: Any) -> tuple[Figure, Any]:
    """:func:`new_figure` with a grid of axes, as ``pyplot.subplots``."""
    figure = new_figure(figsize)
    return figure, figure.subplots(nrows, ncols, **kwargs)


# Ticks on a linear axis at most (matplotlib's default packs up to ten into a tall panel):
# fewer labels to lay out, and as many as a printed figure can show.
MAX_TICKS = 6
# Lines of more points than this are drawn from at most 5 of every THIN_BUCKETS-th share
# of them (the first, and those at the least and largest x and y): the same pixels.
THIN_ABOVE, THIN_BUCKETS = 4000, 500
# PNG compression: level 1 writes in a third of the time for files about 10 % larger.
PNG_OPTIONS = {"compress_level": 1}


def _limits_note(results: Sequence[SimulationResult]) -> list[str]:
    """What each run that left its limits (the frame, the floor, a cable's length range, the
    orientation bound) did, for its figure."""
    lines = []
    for r in results:
        v = r.limit_violation
        if v is not None:
            what = "the run stopped there" if v["stopped"] else "the run went on"
            lines += textwrap.wrap(f"{r.controller}: at t = {v['time_s']:.3f} s {v['message']} ({what})",
                                   width=130)
    return lines


def save(figure: Figure, path: str | Path, results: Sequence[SimulationResult] = ()) -> Path:
    """Write ``figure`` as a PNG: a red note at the bottom for each of ``results`` that left
    its limits (the figure shows a run outside them); at most :data:`MAX_TICKS` ticks on a
    linear axis (no minor ticks on a log axis of more decades, whose major ticks skip
    decades; a log axis of two decades or more labelled by :func:`decade`), long lines
    thinned to what the pixels show (:func:`thin`), the layout computed once and then fixed
    (savefig would otherwise draw the whole figure without rendering, only to lay it out,
    before the draw it renders), written whole or not at all
    (:func:`cablesim.io.output.atomic_file`). Returns the path."""
    from matplotlib.layout_engine import ConstrainedLayoutEngine
    from matplotlib.ticker import AutoLocator, FuncFormatter, MaxNLocator, NullLocator

    path = Path(path)
    for ax in figure.axes:
        if ax.name == "3d":
            continue
        for axis in (ax.xaxis, ax.yaxis):
            if type(axis.get_major_locator()) is AutoLocator:
                axis.set_major_locator(MaxNLocator(MAX_TICKS, steps=[1, 2, 2.5, 5, 10]))
            elif axis.get_scale() == "log":
                low, high = sorted(axis.get_view_interval())
                if low > 0 and high / low > 10.0**MAX_TICKS:  # major ticks skip decades: no minor
                    axis.set_minor_locator(NullLocator())
                if low > 0 and high / low >= 100.0:  # decades as plain text, not mathtext
                    axis.set_major_formatter(FuncFormatter(decade))
        for line in ax.get_lines():
            thin(line)
    engine = figure.get_layout_engine()
    lines = _limits_note(results)
    height = (0.01 + 0.03 * len(lines)) if lines else 0.0  # of the figure, for the note
    if height and isinstance(engine, ConstrainedLayoutEngine):  # the layout leaves it free
        engine.set(rect=(0.0, height, 1.0, 1.0 - height))
    if engine is not None:
        engine.execute(figure)
        figure.set_layout_engine(None)  # None, not "none": savefig skips its layout draw
    if lines:  # in red, between the plots and a legend below them (which sits at the bottom)
        renderer = figure.canvas.get_renderer()  # type: ignore[attr-defined]
        to_figure = figure.transFigure.inverted()
        legends = [legend.get_window_extent(renderer).transformed(to_figure) for legend in figure.legends]
        bottom = max([box.y1 for box in legends if box.y0 < 0.5], default=0.0)
        figure.text(0.5, bottom + 0.005, "\n".join(lines), ha="center", va="bottom", color="tab:red",
                    fontsize=9)
    with output.atomic_file(path) as staging:  # no half-drawn PNG under the figure's name
        figure.savefig(staging, dpi=DPI, pil_kwargs=PNG_OPTIONS)
    return path


# Figure writers run at once in forked processes (Linux only: a forked child of a process
# that has loaded matplotlib starts drawing at once; macOS forbids fork after some system
# libraries, and a new interpreter would spend longer importing than drawing).
MAX_PROCESSES = 4


def write_all(writers: Sequence[Callable[[], Path]]) -> list[Path]:
    """Run ``writers`` (each draws and saves one figure, returning its path) and return the
    paths in order, on Linux spread over as many forked processes as there are free
    processors (at most :data:`MAX_PROCESSES`; writers ``k``, ``k + p``, ... in process
    ``k``, so list the slowest first). A writer that fails in a child raises here with the
    child's message; an interrupt stops the children."""
    free = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else 1
    processes = min(len(writers), MAX_PROCESSES, free)
    if processes < 2 or not sys.platform.startswith("linux"):
        return [write() for write in writers]
    import matplotlib.figure  # noqa: F401  loaded once, before the fork, for every child

    sys.stdout.flush()
    sys.stderr.flush()
    children: list[tuple[int, int]] = []  # (pid, read end of its pipe)
    paths: dict[int, Path] = {}
    try:
        for k in range(1, processes):
            read, write = os.pipe()
            pid = os.fork()
            if pid == 0:  # the child: draw its share, report, and leave without cleaning up
                os.close(read)
                report: dict[str, Any]
                try:
                    report = {"paths": {i: str(writers[i]()) for i in range(k, len(writers), processes)}}
                except BaseException as error:  # noqa: BLE001  reported to the parent
                    report = {"error": f"{type(error).__name__}: {error}"}
                os.write(write, json.dumps(report).encode())
                os._exit(0)
            os.close(write)
            children.append((pid, read))
        paths.update({i: writers[i]() for i in range(0, len(writers), processes)})
        failures: list[str] = []
        while children:
            pid, read = children[0]
            with os.fdopen(read, "rb") as pipe:
                text = pipe.read().decode(errors="replace")
            children.pop(0)
            os.waitpid(pid, 0)
            report = json.loads(text) if text else {"error": "a figure process ended without a report"}
            if "error" in report:
                failures.append(report["error"])
            else:
                paths.update({int(i): Path(path) for i, path in report["paths"].items()})
        if failures:
            raise RuntimeError("drawing a figure failed: " + "; ".join(failures))
    finally:  # interrupted or failed here: no child outlives the run
        for pid, read in children:
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGTERM)
                os.waitpid(pid, 0)
            with contextlib.suppress(OSError):
                os.close(read)
    return [paths[i] for i in range(len(writers))]


SUPERSCRIPTS = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")


def decade(value: float, position: int | None = None) -> str:
    """The label of a log axis' tick at a power of ten, 10⁻³, in plain text (matplotlib's
    default, mathtext, costs a parse per label); nothing between the powers."""
    if not value > 0:
        return ""
    exponent = float(np.log10(value))
    if abs(exponent - round(exponent)) > 1e-9:
        return ""
    return "10" + str(int(round(exponent))).translate(SUPERSCRIPTS)


def thin(line: Any) -> None:
    """Keep, of a line (no markers) of more than :data:`THIN_ABOVE` points, the first point
    of each of :data:`THIN_BUCKETS` runs of consecutive points and the points of least and
    largest x and y in the run: at a pixel or less per run, the line looks the same (peaks
    and dips included) and draws several times faster."""
    if line.get_marker() not in ("None", "", " ", None):
        return
    x, y = (np.asarray(v, dtype=float) for v in line.get_data(orig=True))
    n = x.size
    if n <= THIN_ABOVE or y.shape != x.shape or not (np.isfinite(x).all() and np.isfinite(y).all()):
        return
    size = -(-n // THIN_BUCKETS)
    whole = (n // size) * size
    starts = np.arange(0, whole, size)
    keep: list[np.ndarray] = [np.arange(0, n, size), np.arange(whole, n), np.array([n - 1])]
    for values in (x, y):
        runs = values[:whole].reshape(-1, size)
        keep += [starts + runs.argmin(axis=1), starts + runs.argmax(axis=1)]
    chosen = np.unique(np.concatenate(keep))
    line.set_data(x[chosen], y[chosen])


def colours() -> list[str]:
    """The colour cycle of :data:`STYLE`, for runs that keep one colour across panels."""
    import matplotlib

    return list(matplotlib.rcParams["axes.prop_cycle"].by_key()["color"])


LENGTH_UNITS = ((1.0, "m"), (1e-3, "mm"), (1e-6, "µm"), (1e-9, "nm"), (1e-12, "pm"))
ANGLE_UNITS = ((1.0, "rad"), (1e-3, "mrad"), (1e-6, "µrad"), (1e-9, "nrad"), (1e-12, "prad"))


def scaled_unit(values: np.ndarray, units: Sequence[tuple[float, str]] = LENGTH_UNITS
                ) -> tuple[float, str]:
    """(factor, unit) of ``units`` (largest first) in which the largest magnitude of
    ``values`` reads between 1 and 1000: plot ``values / factor`` against ``unit``."""
    finite = np.abs(np.asarray(values, dtype=float))
    finite = finite[np.isfinite(finite)]
    largest = float(finite.max()) if finite.size else 0.0
    for factor, unit in units:
        if largest >= factor:
            return factor, unit
    return units[-1] if largest > 0 else units[0]


def legend_outside(figure: Figure, handles: Sequence[Any], labels: Sequence[str],
                   where: str = "lower center", ncols: int | None = None) -> Any:
    """One legend for the whole figure, outside every axes (``where``: "lower center",
    "center right"...; not "upper center", where the figure's title is), for lines that
    mean the same in every panel."""
    return figure.legend(handles, labels, loc=cast(Any, f"outside {where}"),
                         ncols=ncols if ncols is not None else min(len(labels), 6), frameon=False)


@styled
def tracking(results: Sequence[SimulationResult], labels: Sequence[str], path: Path, title: str) -> Path:
    """Desired and actual path seen from above (equal scales), and each of x, y, z and
    θ1, θ2, θ3 over time in a panel of its own; one colour per run in every panel, the
    desired motion dashed, one legend for all."""
    figure = new_figure((12.0, 6.8))
    grid = figure.add_gridspec(3, 3, width_ratios=(1.3, 1.0, 1.0))
    top = figure.add_subplot(grid[:, 0])
    reference = results[0]
    palette = colours()
    top.plot(reference.q_desired[:, 0], reference.q_desired[:, 1], **DESIRED)
    for k, result in enumerate(results):
        top.plot(result.q[:, 0], result.q[:, 1], color=palette[k % len(palette)])
    top.set(xlabel="x (m)", ylabel="y (m)", title="path seen from above", aspect="equal")
    first = None
    for column, names, unit, scale in ((1, AXES, "m", 1.0), (2, ANGLES, "°", 180 / np.pi)):
        for row, name in enumerate(names):
            index = 3 * (column - 1) + row
            ax = figure.add_subplot(grid[row, column], sharex=first)
            first = first or ax
            ax.plot(reference.times, scale * reference.q_desired[:, index], **DESIRED)
            for k, result in enumerate(results):
                ax.plot(result.times, scale * result.q[:, index], color=palette[k % len(palette)])
            ax.set_ylabel(f"{name} ({unit})")
            if row == 2:
                ax.set_xlabel("time (s)")
            else:
                ax.tick_params(labelbottom=False)
    handles = top.get_lines()
    legend_outside(figure, handles, ["desired", *labels])
    figure.suptitle(title)
    return save(figure, path, results)


@styled
def errors(results: Sequence[SimulationResult], labels: Sequence[str], path: Path, title: str) -> Path:
    """Position and orientation errors over time, in norm (log scale, every run) and per
    axis (the last run), each in the unit its size reads best in."""
    figure, axes = subplots(2, 2, figsize=(11.0, 6.5), sharex=True)
    for result, label in zip(results, labels, strict=True):
        axes[0, 0].semilogy(result.times, np.maximum(result.position_error, 1e-12), label=label)
        axes[1, 0].semilogy(result.times, np.maximum(result.orientation_error, 1e-12), label=label)
    axes[0, 0].set(ylabel="|c − c_d| (m)", title="position error")
    axes[1, 0].set(ylabel="|Θ − Θ_d| (rad)", xlabel="time (s)", title="orientation error")
    last = results[-1]
    position = last.q[:, :3] - last.q_desired[:, :3]
    angle = last.q[:, 3:] - last.q_desired[:, 3:]
    factor, unit = scaled_unit(position, LENGTH_UNITS)
    for k, name in enumerate(AXES):
        axes[0, 1].plot(last.times, position[:, k] / factor, label=name)
    angle_factor, angle_unit = scaled_unit(angle, ANGLE_UNITS)
    for k, name in enumerate(ANGLES):
        axes[1, 1].plot(last.times, angle[:, k] / angle_factor, label=name)
    axes[0, 1].set(ylabel=f"c − c_d ({unit})", title=f"components, {labels[-1]}")
    axes[1, 1].set(ylabel=f"Θ − Θ_d ({angle_unit})", xlabel="time (s)")
    for ax in axes.flat:
        ax.legend(loc="best")
    figure.suptitle(title)
    return save(figure, path, results)


@styled
def tensions(result: SimulationResult, path: Path, title: str,
             limits: tuple[np.ndarray, np.ndarray] | None = None) -> Path:
    figure, ax = subplots(figsize=(10.0, 5.0))
    for i in range(result.tensions.shape[1]):
        ax.plot(result.times, result.tensions[:, i], lw=1, label=f"u{i + 1}")
    ax.axhline(0.0, color="k", lw=0.8)
    if limits is not None:
        lower, upper = float(np.min(limits[0])), float(np.max(limits[1]))
        ax.axhline(lower, color="r", ls=":", lw=1, label=f"lower limit {lower:g} N")
        if upper < 3 * max(result.tensions.max(), 1e-300):
            ax.axhline(upper, color="r", ls="--", lw=1, label=f"upper limit {upper:g} N")
        else:  # drawing it would flatten the tensions into a line at the bottom
            ax.plot([], [], color="r", ls="--", lw=1, label=f"upper limit {upper:g} N (off the chart)")
    clamped, infeasible = int(result.clamped.sum()), int(np.count_nonzero(~result.feasible))
    ax.set(xlabel="time (s)", ylabel="tension (N)",
           title=f"{title}\n(min {result.tensions.min():.2f} N, steps at a tension limit {clamped}, "
           f"steps whose wrench the cables could not give {infeasible})")
    # Outside the axes, on the right: inside, the cables' lines run under it.
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), ncols=1 + result.tensions.shape[1] // 13)
    return save(figure, path, [result])


@styled
def estimates(result: SimulationResult, true_params: np.ndarray, path: Path, title: str,
              true_mass: np.ndarray | None = None) -> Path:
    """ρ̂ over time against the true ρ (dashed); ``true_mass`` (one per sample): the plant's
    mass as payloads come and go, drawn as the step it is."""
    from cablesim.model.parameters import model_of

    figure, axes = subplots(1, 2, figsize=(11.0, 4.5))
    model = model_of(true_params)
    mass = model.mass_index
    axes[0].plot(result.times, result.estimate[:, mass], label="m̂")
    if true_mass is None:
        axes[0].axhline(true_params[mass], color="k", ls="--", label="true m")
    else:
        axes[0].step(result.times, true_mass, where="post", color="k", ls="--", label="true m")
    axes[0].set(xlabel="time (s)", ylabel="mass (kg)", title="mass estimate")
    others = [k for k in range(model.size) if k != mass]
    for k in others:
        (line,) = axes[1].plot(result.times, result.estimate[:, k], label=model.names[k])
        axes[1].axhline(true_params[k], color=line.get_color(), ls="--", lw=0.8)
    units = " and ".join(dict.fromkeys(model.units[k] for k in others))
    what = "first moment and inertia" if model.first_moment_index is not None else "inertia"
    axes[1].set(xlabel="time (s)", ylabel=f"{what} ({units})", title=f"{what} estimates (dashed: true)")
    axes[0].legend(loc="best")
    axes[1].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
    figure.suptitle(title)
    return save(figure, path, [result])


WRENCH_LABELS = ("f_x (N)", "f_y (N)", "f_z (N)", "τ_θ1 (N·m)", "τ_θ2 (N·m)", "τ_θ3 (N·m)")


@styled
def measured_and_predicted_wrench(times: np.ndarray, measured: np.ndarray, predicted: np.ndarray,
                                  path: Path, title: str) -> Path:
    """Each generalised wrench component measured (K u) against the identified model's
    prediction (Y ρ), with the residual below on the same scale."""
    figure, axes = subplots(6, 1, figsize=(10.0, 11.0), sharex=True)
    for k, ax in enumerate(axes):
        ax.plot(times, measured[:, k], color="k", lw=1.6, label="measured K u")
        ax.plot(times, predicted[:, k], color="tab:orange", lw=1.0, ls="--", label="predicted Y ρ")
        residual = predicted[:, k] - measured[:, k]
        ax.plot(times, residual + measured[:, k].min() - np.ptp(residual) - 0.05 * np.ptp(measured[:, k]),
                color="tab:red", lw=0.8, label="residual (offset below)")
        rms = float(np.sqrt(np.mean(residual**2)))
        ax.set_ylabel(WRENCH_LABELS[k])
        ax.set_title(f"rms residual {rms:.3g} of rms {float(np.sqrt(np.mean(measured[:, k] ** 2))):.3g}",
                     fontsize=8, loc="right")
    legend_outside(figure, axes[0].get_lines(), [line.get_label() for line in axes[0].get_lines()])
    axes[-1].set_xlabel("time (s)")
    figure.suptitle(title)
    return save(figure, path)


@styled
def identified_parameters(names: Sequence[str], params: np.ndarray, std: np.ndarray,
                          nominal: np.ndarray, scales: np.ndarray, path: Path, title: str) -> Path:
    """How far each identified parameter is from the robot file's, with its ±2σ bar, in
    percent of the parameter's physical scale; parameters the data could not identify are
    marked."""
    figure, ax = subplots(figsize=(10.0, 4.5))
    x = np.arange(len(names))
    known = np.isfinite(params)
    ax.axhline(0.0, color="k", lw=1.5, label="robot file")
    ax.errorbar(x[known], 100 * (params - nominal)[known] / scales[known],
                yerr=200 * std[known] / scales[known], fmt="o", color="tab:blue", capsize=4,
                label="identified ± 2σ")
    for k in np.flatnonzero(~known):
        ax.annotate("not identifiable", (x[k], 0.0), textcoords="offset points", xytext=(0, 8),
                    ha="center", fontsize=8, color="tab:red", rotation=90)
    ax.set_xticks(x, names)
    ax.set_xlim(-0.5, len(names) - 0.5)  # the ticks alone end the axis at the last note's centre
    ax.set(xlabel="parameter", ylabel="identified − robot file (% of scale)",
           title=f"{title}\nscales: the mass, mass × platform radius, largest principal moment")
    ax.legend(loc="best")
    return save(figure, path)


@styled
def excitation(times: np.ndarray, q: np.ndarray, tensions: np.ndarray, margin: np.ndarray,
               limits: tuple[np.ndarray, np.ndarray], path: Path, title: str) -> Path:
    """A designed excitation: positions, angles, the tensions it takes and its dynamic
    capacity margin over time."""
    figure, axes = subplots(4, 1, figsize=(10.0, 10.0), sharex=True)
    for k, name in enumerate(AXES):
        axes[0].plot(times, q[:, k], label=name)
    axes[0].set(ylabel="position (m)")
    for k, name in enumerate(ANGLES):
        axes[1].plot(times, np.degrees(q[:, 3 + k]), label=name)
    axes[1].set(ylabel="angle (°)")
    for i in range(tensions.shape[1]):
        axes[2].plot(times, tensions[:, i], lw=0.9, label=f"u{i + 1}")
    lower, upper = limits
    axes[2].axhline(float(lower.min()), color="r", ls="--", lw=1, label="limits")
    if np.isfinite(upper.max()) and upper.max() < 2 * tensions.max():
        axes[2].axhline(float(upper.max()), color="r", ls="--", lw=1)
    axes[2].set(ylabel="tension (N)")
    axes[3].plot(times, margin, color="k", label="dynamic capacity margin")
    axes[3].axhline(0.0, color="r", ls="--", lw=1)
    axes[3].set(ylabel="capacity margin (N)", xlabel="time (s)")
    for ax in axes:  # outside on the right: a designed excitation fills its panels
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), ncols=1 + len(ax.get_lines()) // 9)
    figure.suptitle(title, fontsize=10)
    return save(figure, path)
