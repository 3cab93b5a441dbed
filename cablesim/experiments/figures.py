"""Figures of a sweep: distributions per controller, failure rates, and each metric
against each varied field (matplotlib, Agg backend)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from cablesim.experiments.sweep import failure_kind
from cablesim.plots import _pyplot, _save

# (column, axis label, log scale) of the metrics every figure shows.
METRICS = (
    ("final_position_error_m", "final position error (m)", True),
    ("rms_position_error_m", "rms position error (m)", True),
    ("mass_convergence_after_change_s", "m̂ convergence after the last payload event, converged runs (s)",
     False),
    ("min_tension_N", "minimum tension (N)", False),
)
LOG_FLOOR = 1e-15  # errors of exactly 0 drawn at this value on log axes
MEDIAN_BINS = 10
# A linear metric whose runs span more than this ratio (|largest| over the median |value|,
# a law that ran away among ones that did not) is drawn on a symmetric log axis.
SYMLOG_SPREAD = 1e3


def _symlog(ax: Any, which: str, values: np.ndarray, threshold: float) -> None:
    """A symmetric log scale on the ``which`` ("x" or "y") axis of ``ax``, ticks a few decades
    apart."""
    from matplotlib.ticker import SymmetricalLogLocator

    getattr(ax, f"set_{which}scale")("symlog", linthresh=threshold)
    axis = getattr(ax, f"{which}axis")
    decades = np.log10(max(float(np.abs(values[np.isfinite(values)]).max()), threshold) / threshold)
    base = 10.0 ** max(1, int(np.ceil(decades / 4)))
    axis.set_major_locator(SymmetricalLogLocator(linthresh=threshold, base=base, subs=[1.0]))


def _linear_threshold(values: np.ndarray) -> float | None:
    """symlog's linear range for a linear metric that needs one, else None."""
    magnitude = np.abs(values[np.isfinite(values)])
    if magnitude.size == 0:
        return None
    typical = max(float(np.median(magnitude)), 1.0)
    return typical if magnitude.max() > SYMLOG_SPREAD * typical else None


def sweep_figures(result: Any, out: Path) -> list[Path]:
    """The figures of a :class:`~cablesim.experiments.sweep.SweepResult` in ``out``."""
    paths = [distributions(result, out / "distributions.png"), failures(result, out / "failures.png")]
    if result.spec.vary:
        paths.append(sensitivity(result, out / "sensitivity.png"))
    return paths


def _values(rows: list[dict], column: str) -> np.ndarray:
    return np.array([row[column] for row in rows if row.get(column) is not None], dtype=float)


def _by_controller(result: Any) -> dict[str, list[dict]]:
    return {name: [row for row in result.rows if row["controller"] == name]
            for name in result.spec.controllers}


def _title(result: Any) -> str:
    spec = result.spec
    return (f"{spec.runs:,} draws × {len(spec.controllers)} controllers, {spec.duration:g} s each "
            f"(estimate {spec.estimate}, seed {spec.seed})")


def distributions(result: Any, path: Path) -> Path:
    """Histograms per controller of the final and rms position error, the convergence
    time of m̂ and the minimum tension, over the runs that finished."""
    plt = _pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(11, 7.5))
    groups = _by_controller(result)
    for ax, (column, label, log) in zip(axes.flat, METRICS, strict=True):
        every = _values(result.rows, column)
        if log:
            every = np.maximum(every, LOG_FLOOR)
        if len(every) == 0:
            ax.text(0.5, 0.5, "no finished run has this metric", ha="center", va="center",
                    transform=ax.transAxes)
        elif log:
            low, high = np.log10(every.min()), np.log10(every.max())
            bins = np.logspace(low - 0.05, high + 0.05, 40)
            ax.set_xscale("log")
        elif (threshold := _linear_threshold(every)) is not None:
            # edges even in asinh(v / threshold), the shape of matplotlib's symlog axis
            edges = np.linspace(np.arcsinh(every.min() / threshold), np.arcsinh(every.max() / threshold), 41)
            bins = threshold * np.sinh(edges)
            bins[-1] += 1e-12 * max(1.0, abs(bins[-1]))
            _symlog(ax, "x", every, threshold)
        else:
            bins = np.linspace(every.min(), every.max() + 1e-12 * max(1.0, abs(every.max())), 40)
        for name, rows in groups.items():
            values = _values(rows, column)
            finished = sum(1 for row in rows if row["status"] in ("ok", "failed"))
            note = ""
            if column == "mass_convergence_after_change_s":
                note = f", {len(values)} of {finished} converged"
            if len(values) == 0:
                ax.plot([], [], label=f"{name}: none{note}")
                continue
            values = np.maximum(values, LOG_FLOOR) if log else values
            unit = label.rsplit("(", 1)[-1].rstrip(")")
            ax.hist(values, bins=bins, histtype="step", lw=1.6,
                    label=f"{name}: median {np.median(values):.3g} {unit}{note}")
        ax.set_xlabel(label)
        ax.set_ylabel("runs")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    fig.suptitle(_title(result), fontsize=10)
    return _save(fig, path)


def failures(result: Any, path: Path) -> Path:
    """Failure rate per controller, split by cause."""
    plt = _pyplot()
    groups = _by_controller(result)
    causes = sorted({_cause(row) for row in result.rows if row["status"] != "ok"})
    fig, ax = plt.subplots(figsize=(8, 4.5 + 0.25 * len(causes)))
    names = list(groups)
    bottom = np.zeros(len(names))
    ax.bar(names, bottom)  # one place per controller, failed or not
    for cause in causes:
        share = np.array([100 * sum(1 for r in groups[n] if r["status"] != "ok" and _cause(r) == cause)
                          / len(groups[n]) for n in names])
        ax.bar(names, share, bottom=bottom, label=cause)
        bottom += share
    for i, name in enumerate(names):
        count = sum(1 for r in groups[name] if r["status"] != "ok")
        ax.text(i, bottom[i], f"{bottom[i]:.1f} % ({count} of {len(groups[name])})", ha="center",
                va="bottom", fontsize=9)
    ax.set_ylim(0, max(5.0, 1.15 * bottom.max()))
    ax.set_ylabel("failed runs (%)")
    ax.set_title(_title(result), fontsize=10)
    if causes:  # below the bars, which may reach the top
        ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.08), frameon=False)
    else:
        ax.text(0.5, 0.6, "no run failed", ha="center", transform=ax.transAxes)
    ax.grid(alpha=0.3, axis="y")
    return _save(fig, path)


def _cause(row: dict) -> str:
    return failure_kind(row)[:70]


def sensitivity(result: Any, path: Path) -> Path:
    """Each metric against each varied field: every run, and the median per decile of
    the field for each controller."""
    from matplotlib.ticker import MaxNLocator

    plt = _pyplot()
    fields = [v.path for v in result.spec.vary]
    fig, axes = plt.subplots(len(METRICS), len(fields), figsize=(3.6 * len(fields) + 1.5, 10),
                             squeeze=False)
    groups = _by_controller(result)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for j, field in enumerate(fields):
        for i, (column, label, log) in enumerate(METRICS):
            ax = axes[i, j]
            for c, (name, rows) in enumerate(groups.items()):
                have = [row for row in rows if row.get(column) is not None]
                x = np.array([row[field] for row in have], dtype=float)
                y = np.array([row[column] for row in have], dtype=float)
                if log:
                    y = np.maximum(y, LOG_FLOOR)
                colour = colours[c % len(colours)]
                ax.scatter(x, y, s=4, alpha=0.35, color=colour, lw=0)
                if len(x) >= 2 * MEDIAN_BINS:
                    edges = np.quantile(x, np.linspace(0, 1, MEDIAN_BINS + 1))
                    which = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, MEDIAN_BINS - 1)
                    centre = [np.median(x[which == b]) for b in range(MEDIAN_BINS) if np.any(which == b)]
                    median = [np.median(y[which == b]) for b in range(MEDIAN_BINS) if np.any(which == b)]
                    ax.plot(centre, median, color=colour, lw=2, label=name)
                else:
                    ax.plot([], [], color=colour, lw=2, label=name)
            if log:
                ax.set_yscale("log")
            elif (threshold := _linear_threshold(every := _values(result.rows, column))) is not None:
                _symlog(ax, "y", every, threshold)
            if j == 0:
                ax.set_ylabel(label, fontsize=9)
            if i == len(METRICS) - 1:
                ax.set_xlabel(field, fontsize=9)
            ax.grid(alpha=0.3)
            ax.tick_params(labelsize=8)
            ax.xaxis.set_major_locator(MaxNLocator(4))
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(_title(result) + "; lines: medians per decile of the field", fontsize=10)
    return _save(fig, path)
