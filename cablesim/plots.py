"""Figures of simulation results (matplotlib, Agg backend: no screen needed)."""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from cablesim.parameters import model_of
from cablesim.simulator import SimulationResult

AXES = ("x", "y", "z")
ANGLES = ("θ1", "θ2", "θ3")


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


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


def _save(fig, path: Path, results: Sequence[SimulationResult] = ()) -> Path:
    lines = _limits_note(results)
    if lines:  # in red under the plots: the figure shows a run outside its limits
        fig.text(0.5, 0.005, "\n".join(lines), ha="center", va="bottom", color="tab:red", fontsize=9)
        fig.tight_layout(rect=(0.0, 0.025 + 0.03 * len(lines), 1.0, 1.0))
    else:
        fig.tight_layout()
    fig.savefig(path, dpi=110)
    _pyplot().close(fig)
    return path


def tracking(results: Sequence[SimulationResult], labels: Sequence[str], path: Path, title: str) -> Path:
    """Desired and actual path seen from above, and x, y, z and the angles over time."""
    plt = _pyplot()
    fig = plt.figure(figsize=(11, 6.5))
    top = fig.add_subplot(1, 2, 1)
    reference = results[0]
    top.plot(reference.q_desired[:, 0], reference.q_desired[:, 1], "k--", lw=2, label="desired")
    for result, label in zip(results, labels, strict=True):
        top.plot(result.q[:, 0], result.q[:, 1], lw=1.2, label=label)
    top.set(xlabel="x (m)", ylabel="y (m)", title="path seen from above", aspect="equal")
    top.legend(loc="best", fontsize=8)
    for row, (index, name, unit, scale) in enumerate(
        [(0, "x", "m", 1.0), (1, "y", "m", 1.0), (2, "z", "m", 1.0), (3, "θ1..θ3", "deg", 180 / np.pi)]
    ):
        ax = fig.add_subplot(4, 2, 2 * row + 2)
        columns = [index] if index < 3 else [3, 4, 5]
        for column in columns:
            ax.plot(reference.times, scale * reference.q_desired[:, column], "k--", lw=1.5)
            for result in results:
                ax.plot(result.times, scale * result.q[:, column], lw=1)
        ax.set_ylabel(f"{name} ({unit})")
        if row == 3:
            ax.set_xlabel("time (s)")
    fig.suptitle(title)
    return _save(fig, path, results)


def errors(results: Sequence[SimulationResult], labels: Sequence[str], path: Path, title: str) -> Path:
    """Position and orientation errors over time, per axis and in norm (log scale)."""
    plt = _pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(11, 6.5), sharex=True)
    for result, label in zip(results, labels, strict=True):
        axes[0, 0].semilogy(result.times, np.maximum(result.position_error, 1e-12), label=label)
        axes[1, 0].semilogy(result.times, np.maximum(result.orientation_error, 1e-12), label=label)
    axes[0, 0].set(ylabel="|c − c_d| (m)", title="position error")
    axes[1, 0].set(ylabel="|Θ − Θ_d| (rad)", xlabel="time (s)", title="orientation error")
    last = results[-1]
    for k, name in enumerate(AXES):
        axes[0, 1].plot(last.times, 1e3 * (last.q[:, k] - last.q_desired[:, k]), label=name)
    for k, name in enumerate(ANGLES):
        axes[1, 1].plot(last.times, np.degrees(last.q[:, 3 + k] - last.q_desired[:, 3 + k]), label=name)
    axes[0, 1].set(ylabel="error (mm)", title=f"components, {labels[-1]}")
    axes[1, 1].set(ylabel="error (deg)", xlabel="time (s)")
    for ax in axes.flat:
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(title)
    return _save(fig, path, results)


def tensions(result: SimulationResult, path: Path, title: str,
             limits: tuple[np.ndarray, np.ndarray] | None = None) -> Path:
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(10, 5))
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
    ax.grid(True, alpha=0.3)
    ax.legend(ncol=4, fontsize=8)
    return _save(fig, path, [result])


def estimates(result: SimulationResult, true_params: np.ndarray, path: Path, title: str,
              true_mass: np.ndarray | None = None) -> Path:
    """ρ̂ over time against the true ρ (dashed); ``true_mass`` (one per sample): the plant's
    mass as payloads come and go, drawn as the step it is."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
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
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, ncol=2)
    fig.suptitle(title)
    return _save(fig, path, [result])


WRENCH_LABELS = ("f_x (N)", "f_y (N)", "f_z (N)", "τ_θ1 (N·m)", "τ_θ2 (N·m)", "τ_θ3 (N·m)")


def measured_and_predicted_wrench(times: np.ndarray, measured: np.ndarray, predicted: np.ndarray,
                                  path: Path, title: str) -> Path:
    """Each generalised wrench component measured (K u) against the identified model's
    prediction (Y ρ), with the residual below on the same scale."""
    plt = _pyplot()
    fig, axes = plt.subplots(6, 1, figsize=(10, 11), sharex=True)
    for k, ax in enumerate(axes):
        ax.plot(times, measured[:, k], color="k", lw=1.6, label="measured K u")
        ax.plot(times, predicted[:, k], color="tab:orange", lw=1.0, ls="--", label="predicted Y ρ")
        residual = predicted[:, k] - measured[:, k]
        ax.plot(times, residual + measured[:, k].min() - np.ptp(residual) - 0.05 * np.ptp(measured[:, k]),
                color="tab:red", lw=0.8, label="residual (offset below)")
        rms = float(np.sqrt(np.mean(residual**2)))
        ax.set_ylabel(WRENCH_LABELS[k], fontsize=8)
        ax.set_title(f"rms residual {rms:.3g} of rms {float(np.sqrt(np.mean(measured[:, k] ** 2))):.3g}",
                     fontsize=8, loc="right")
        ax.grid(True, alpha=0.3)
        ax.tick_params(labelsize=8)
    axes[0].legend(fontsize=8, ncol=3, loc="upper left")
    axes[-1].set_xlabel("time (s)")
    fig.suptitle(title)
    return _save(fig, path)


def identified_parameters(names: Sequence[str], params: np.ndarray, std: np.ndarray,
                          nominal: np.ndarray, scales: np.ndarray, path: Path, title: str) -> Path:
    """How far each identified parameter is from the robot file's, with its ±2σ bar, in
    percent of the parameter's physical scale; parameters the data could not identify are
    marked."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(10, 4.5))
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
    ax.set(ylabel="identified − robot file (% of scale)",
           title=f"{title}\nscales: the mass, mass × platform radius, largest principal moment")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path)


def excitation(times: np.ndarray, q: np.ndarray, tensions: np.ndarray, margin: np.ndarray,
               limits: tuple[np.ndarray, np.ndarray], path: Path, title: str) -> Path:
    """A designed excitation: positions, angles, the tensions it takes and its dynamic
    capacity margin over time."""
    plt = _pyplot()
    fig, axes = plt.subplots(4, 1, figsize=(10, 10), sharex=True)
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
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, ncol=6, loc="upper right")
    fig.suptitle(title, fontsize=10)
    return _save(fig, path)
