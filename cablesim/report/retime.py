"""The figure of a retimed path (`cablesim retime`): its speed along the path against the
limits, and the capacity margin of the motion written for `simulate`."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from cablesim.report import plots

if TYPE_CHECKING:
    from cablesim.planning.retime import Retimed


@plots.styled
def velocity_profile(retimed: Retimed, path: Path) -> Path:
    """Top: ṡ along the path (m/s of chord length against m of it) of the time-optimal
    timing, the maximum-velocity curve of its constraints (the tensions with the reserve,
    and the winches with a speed limit, whose own limit is drawn too), and the best uniform
    time scaling. Bottom: the dynamic capacity margin of the
    written trajectory over time (≥ 0: every tension it needs within the limits)."""
    figure, (top, bottom) = plots.subplots(2, 1, figsize=(9.0, 7.0), height_ratios=(3, 2))
    limit = np.where(np.isfinite(retimed.sd_max), retimed.sd_max, np.nan)
    shown = [retimed.sd, retimed.sd_uniform]
    winches = bool(np.isfinite(retimed.sd_max_winch).any())
    if np.isfinite(limit).any():  # TOPP-RA's feasible sets: every constraint, the reserve included
        top.plot(retimed.s, limit, color="tab:red", lw=1.0,
                 label=f"maximum-velocity curve (tensions{' and winches' if winches else ''})")
        shown.append(limit)
    if winches:
        winch = np.where(np.isfinite(retimed.sd_max_winch), retimed.sd_max_winch, np.nan)
        top.plot(retimed.s, winch, color="tab:orange", ls="--", lw=1.0,
                 label=f"limit of the winches ({retimed.cable_speed:g} m/s)")
        shown.append(winch)
    top.plot(retimed.s, retimed.sd_uniform, color="0.45", ls=":", lw=1.4,
             label=f"best uniform scaling ({retimed.uniform_duration:.3g} s)")
    top.plot(retimed.s, retimed.sd, color="k", lw=1.5, label=f"time-optimal ({retimed.duration:.3g} s)")
    # The tension limit can be far above the profile where the path is straight and slow:
    # show the profile and the binding stretch of the limit, not the limit's peaks.
    ceiling = 1.6 * max(float(np.nanmax(retimed.sd)), float(np.nanmax(retimed.sd_uniform)))
    peak = max(float(np.nanmax(line)) for line in shown)
    top.set(xlabel="path length s (m)", ylabel="speed along the path ṡ (m/s)",
            xlim=(float(retimed.s[0]), float(retimed.s[-1])), ylim=(0.0, min(ceiling, 1.05 * peak)))
    top.legend(loc="upper right")
    bottom.plot(retimed.check_times, retimed.check_margin, color="k", lw=1.0,
                label="dynamic capacity margin of the written trajectory")
    bottom.axhline(0.0, color="tab:red", ls="--", lw=1.0)
    bottom.set(xlabel="time (s)", ylabel="capacity margin (N)", xlim=(0.0, retimed.trajectory.duration))
    bottom.legend(loc="upper right")
    speed_up = retimed.uniform_duration / retimed.duration
    figure.suptitle(f"{retimed.robot}: the path in {retimed.duration:.4g} s, {speed_up:.3g}× faster than "
                    f"the best uniform time scaling ({retimed.uniform_duration:.4g} s)")
    return plots.save(figure, path)
