"""Figures of a sweep: distributions per controller, failure rates, and each metric
against each varied field (the figure style of :mod:`cablesim.report.plots`)."""

from __future__ import annotations

import textwrap
from pathlib import Path
from typing import Any

import numpy as np

from cablesim.report.plots import colours, legend_outside, save, styled, subplots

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


@styled
def distributions(result: Any, path: Path) -> Path:
    """Histograms per controller of the final and rms position error, the convergence
    time of m̂ and the minimum tension, over the runs that finished."""
    from matplotlib.ticker import MaxNLocator

    fig, axes = subplots(2, 2, figsize=(11.0, 7.5))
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
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))  # counts: no tick at half a run
        ax.legend(loc="best")
    fig.suptitle(_title(result), fontsize=10)
    return save(fig, path)


@styled
def failures(result: Any, path: Path) -> Path:
    """Failure rate per controller, split by cause."""
    groups = _by_controller(result)
    causes = sorted({_cause(row) for row in result.rows if row["status"] != "ok"})
    fig, ax = subplots(figsize=(8.0, 4.5 + 0.25 * len(causes)))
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
    ax.set(xlabel="controller", ylabel="failed runs (%)")
    ax.set_title(_title(result), fontsize=10)
    if causes:  # below the axes (the bars may reach the top), clear of the axis label
        handles, labels = ax.get_legend_handles_labels()
        legend_outside(fig, handles, labels, where="lower center", ncols=1)
    else:
        ax.text(0.5, 0.6, "no run failed", ha="center", transform=ax.transAxes)
    ax.grid(False, axis="x")
    return save(fig, path)


CAUSE_CHARACTERS = 70  # of a failure's kind in the legend, cut at a word


def _cause(row: dict) -> str:
    return textwrap.shorten(failure_kind(row), CAUSE_CHARACTERS, placeholder=" …")


@styled
def sensitivity(result: Any, path: Path) -> Path:
    """Each metric against each varied field: every run, and the median per decile of
    the field for each controller."""
    from matplotlib.ticker import MaxNLocator

    fields = [v.path for v in result.spec.vary]
    fig, axes = subplots(len(METRICS), len(fields), figsize=(3.6 * len(fields) + 1.5, 10.0),
                         squeeze=False)
    groups = _by_controller(result)
    palette = colours()
    for j, (field, vary) in enumerate(zip(fields, result.spec.vary, strict=True)):
        for i, (column, label, log) in enumerate(METRICS):
            ax = axes[i, j]
            for c, (name, rows) in enumerate(groups.items()):
                have = [row for row in rows if row.get(column) is not None]
                x = np.array([row[field] for row in have], dtype=float)
                y = np.array([row[column] for row in have], dtype=float)
                if log:
                    y = np.maximum(y, LOG_FLOOR)
                colour = palette[c % len(palette)]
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
            ax.set_ylabel(label)
            ax.set_xlabel(field_label(field, vary.also))
            ax.xaxis.set_major_locator(MaxNLocator(4))
    handles, labels = axes[0, 0].get_legend_handles_labels()
    legend_outside(fig, handles, labels, where="lower center")
    fig.suptitle(_title(result) + "; dots: runs, lines: medians per decile of the field", fontsize=10)
    return save(fig, path)


# What a robot-file field is and its unit in the file (docs: `cablesim robots --show default`),
# for the axes of the sensitivity figure: (pattern of the dotted path, name, unit); {i} is a
# list index counted from 1, {c} the coordinate an index names.
FIELD_LABELS: tuple[tuple[str, str, str], ...] = (
    (r"platform\.mass", "platform mass", "kg"),
    (r"platform\.inertia\.(\w+)", "platform I_{w}", "kg·m²"),
    (r"platform\.center_of_mass\.(\d)", "platform centre of mass {c}", "m"),
    (r"estimate\.mass", "estimated mass m̂(0)", "kg"),
    (r"estimate\.inertia\.(\w+)", "estimated I_{w}", "kg·m²"),
    (r"estimate\.center_of_mass\.(\d)", "estimated centre of mass {c}", "m"),
    (r"cables\.(\d+)\.base_anchor\.(\d)", "cable {i} base anchor {c}", "m"),
    (r"cables\.(\d+)\.platform_anchor\.(\d)", "cable {i} platform anchor {c}", "m"),
    (r"cables\.(\d+)\.pulley_radius", "cable {i} pulley radius", "m"),
    (r"tensions\.min", "minimum tension", "N"),
    (r"tensions\.max", "maximum tension", "N"),
    (r"gravity", "gravity", "m/s²"),
    (r"sensors\.pose_noise_std\.(\d)", "pose noise σ {q}", "{pose}"),
    (r"sensors\.encoder_noise_std", "encoder noise σ", "m"),
    (r"sensors\.encoder_resolution", "encoder resolution", "m"),
    (r"sensors\.encoder_offset\.(\d+)", "encoder {i} offset", "m"),
    (r"sensors\.rate_hz", "sensor rate", "Hz"),
    (r"sensors\.latency_s", "sensor latency", "s"),
    (r"sensors\.estimator_bandwidth_hz", "observer bandwidth", "Hz"),
    (r"actuators\.time_constant_s", "winch time constant", "s"),
    (r"actuators\.rate_limit", "winch rate limit", "N/s"),
    (r"actuators\.min", "winch minimum", "N"),
    (r"actuators\.max", "winch maximum", "N"),
    (r"control\.rate_hz", "control rate", "Hz"),
    (r"control\.kp\.(\d)", "K_P {q}", "1/s²"),
    (r"control\.kd\.(\d)", "K_D {q}", "1/s"),
    (r"control\.slotine_lambda\.(\d)", "Λ {q}", "1/s"),
    (r"events\.(\d+)\.mass", "payload mass", "kg"),
    (r"events\.(\d+)\.time", "event time", "s"),
    (r"events\.(\d+)\.wrench\.(\d)", "external wrench {q}", "{wrench}"),
    (r"model_error\.mass", "model's mass", "kg"),
    (r"model_error\.center_of_mass\.(\d)", "model's centre of mass {c}", "m"),
    (r"trajectory\.radius", "trajectory radius", "m"),
    (r"trajectory\.duration", "trajectory duration", "s"),
)
POSE = ("x", "y", "z", "θ1", "θ2", "θ3")


def field_label(path: str, also: tuple[str, ...] = ()) -> str:
    """An axis label for a varied robot-file field: what it is, in words, and its unit in
    the robot file; a field that shares its value (``also``) names every coordinate it sets,
    e.g. "pose noise σ x, y, z (m)". A field not known here is labelled by its path."""
    import re

    for pattern, name, unit in FIELD_LABELS:
        match = re.fullmatch(pattern, path)
        if match is None:
            continue
        numbers = [int(g) for g in match.groups() if g.isdigit()]
        last = numbers[-1] if numbers else 0
        words = {"i": numbers[0] + 1 if numbers else "", "w": match.groups()[-1] if match.groups() else "",
                 "c": "xyz"[last] if last < 3 else str(last), "q": POSE[last] if last < 6 else str(last)}
        if "{c}" in name or "{q}" in name:  # every coordinate a shared value sets
            matches = [re.fullmatch(pattern, a) for a in also]
            coordinates = [last] + [int(m.groups()[-1]) for m in matches
                                    if m is not None and m.groups()[-1].isdigit()]
            key = "c" if "{c}" in name else "q"
            names = "xyz" if key == "c" else POSE
            words[key] = ", ".join(names[k] if k < len(names) else str(k) for k in coordinates)
        units = {"pose": "m" if last < 3 else "°", "wrench": "N" if last < 3 else "N·m"}
        return f"{name.format(**words)} ({units.get(unit.strip('{}'), unit)})"
    return path


def failure_kind(row: dict[str, Any]) -> str:
    """Why a run failed, without its numbers: runs that failed alike share it."""
    if row["status"] == "failed":  # "metric = value > limit; ...": the metrics, not the values
        return "above " + ", ".join(part.split(" = ")[0] for part in row["cause"].split("; "))
    return f"{row['status']}: {row['cause']}"
