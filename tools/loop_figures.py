"""The figures of docs/loop.md: what pose-measurement noise does to each adaptive law, and
what a 5 kg payload picked up at t = 5 s does to each law.

    python tools/loop_figures.py [OUT_DIR]     (default: docs/)

Default robot, the paper's trajectory, RK4 at 1 kHz.

* docs/loop_noise.png: both adaptive laws from Table 2, sampled at 1 kHz, measuring the
  pose with Gaussian noise of σ on each position coordinate (angles exact), or on each
  angle (positions exact); velocity and acceleration from the observer at 20 Hz. The
  paper's law adapts with the measured acceleration, Slotine-Li without it.
* docs/loop_payload.png: the paper's loop (control at every RK stage, ideal sensors);
  inverse dynamics from the true platform (m̂ = 15 kg), the adaptive laws from Table 2;
  5 kg attached at the centre of mass at t = 5 s, which no controller is told.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from cablesim.control.laws import make_controller
from cablesim.io import robot_file
from cablesim.report import plots
from cablesim.sim.plant import Payload, Plant, Sensors
from cablesim.sim.simulator import simulate

POSITION_NOISE_M = (0.0, 1e-4, 3e-4, 1e-3, 3e-3)  # σ of each position coordinate, angles exact
ANGLE_NOISE_DEG = (0.0, 1e-3, 3e-3, 1e-2, 3e-2)  # σ of each angle, positions exact
PAYLOAD_KG, PICK_UP_S = 5.0, 5.0
LAWS = {"adaptive": "the paper's law (uses the measured q̈)", "slotine-li": "Slotine-Li (does not)"}


@plots.styled
def noise_figure(path: Path) -> list[str]:
    """Rows: the two laws; columns: noise on the positions, noise on the angles. Each
    panel: the tracking error for each noise level. Returns the table of docs/loop.md."""
    cfg = robot_file.load()
    from matplotlib import colormaps

    fig, axes = plots.subplots(2, 2, figsize=(11.0, 7.0), sharex=True, sharey=True)
    colours = colormaps["viridis"](np.linspace(0.0, 0.85, len(POSITION_NOISE_M)))
    sweeps = [("position", [(f"{1e3 * s:g} mm", (s,) * 3 + (0.0,) * 3) for s in POSITION_NOISE_M]),
              ("angle", [(f"{a:g}°", (0.0,) * 3 + (math.radians(a),) * 3) for a in ANGLE_NOISE_DEG])]
    lines = ["| noise σ | law | final position error | final m̂ (kg) | final Îxx (kg·m²) |",
             "| --- | --- | ---: | ---: | ---: |"]
    for column, (kind, levels) in enumerate(sweeps):
        for row, (name, title) in enumerate(LAWS.items()):
            ax = axes[row, column]
            for (label, std), colour in zip(levels, colours, strict=True):
                sensors = Sensors(kind="pose", pose_noise_std=std)
                law = make_controller(name, cfg.robot, cfg.estimate, cfg.gains,
                                      rate_hz=1000.0)
                result = simulate(Plant(cfg.robot, sensors=sensors), law, cfg.trajectory)
                shown = "no noise" if not any(std) else f"σ = {label}"
                ax.semilogy(result.times, np.maximum(result.position_error, 1e-9), color=colour, lw=1,
                            label=shown)
                s = result.summary()
                if any(std):
                    lines.append(f"| {label} on each {kind} | {name} | {s['final_position_error_m']:.2g} m | "
                                 f"{s['final_params'][0]:.4g} | {s['final_params'][1]:.3g} |")
            ax.set_title(f"{title}: {kind} noise", fontsize=10)
        axes[0, column].legend(loc="lower left", fontsize=8, ncol=2)
        axes[1, column].set_xlabel("t (s)")
    for row in range(2):
        axes[row, 0].set_ylabel("|c − c_d| (m)")
    fig.suptitle("Pose measured with Gaussian noise, rates from the observer (20 Hz), control at 1 kHz, "
                 "from Table 2", fontsize=11)
    plots.save(fig, path)
    return lines


@plots.styled
def payload_figure(path: Path) -> list[str]:
    cfg = robot_file.load()
    plant = Plant(cfg.robot, events=(Payload(time=PICK_UP_S, mass=PAYLOAD_KG),))
    runs = {"inverse dynamics (m̂ = 15 kg)": make_controller("inverse-dynamics", cfg.robot, cfg.robot.params,
                                                            cfg.gains)}
    for name, title in LAWS.items():
        runs[title.split(" (")[0]] = make_controller(name, cfg.robot, cfg.estimate, cfg.gains)
    sag = PAYLOAD_KG * cfg.robot.gravity / (cfg.robot.params[0] * cfg.gains.kp[2])
    fig, axes = plots.subplots(3, 1, figsize=(9.0, 9.0), sharex=True)
    lines = []
    for (label, law), colour in zip(runs.items(), ("tab:red", "tab:blue", "tab:green"), strict=True):
        result = simulate(plant, law, cfg.trajectory)
        axes[0].plot(result.times, 1e3 * (result.q[:, 2] - result.q_desired[:, 2]), color=colour, label=label)
        axes[1].semilogy(result.times, np.maximum(result.position_error, 1e-12), color=colour, label=label)
        axes[2].plot(result.times, result.estimate[:, 0], color=colour, label=label)
        final = result.q[-1, 2] - result.q_desired[-1, 2]
        lines.append(f"{label}: final z error {final * 1e3:.3f} mm, final m̂ {result.estimate[-1, 0]:.3f} kg, "
                     f"max position error after the pick-up "
                     f"{result.position_error[result.times >= PICK_UP_S].max() * 1e3:.2f} mm")
    axes[0].axhline(-1e3 * sag, color="k", ls="--", lw=1,
                    label=f"−Δm g / (m̂ K_P) = −{1e3 * sag:.1f} mm")
    axes[0].set_ylabel("z − z_d (mm)")
    axes[1].set_ylabel("|c − c_d| (m)")
    axes[2].set_ylabel("m̂ (kg)")
    axes[2].axhline(cfg.robot.params[0] + PAYLOAD_KG, color="k", ls=":", lw=1, label="m + Δm = 20 kg")
    axes[2].set_xlabel("t (s)")
    for ax in axes:
        ax.axvline(PICK_UP_S, color="grey", lw=0.8)
        ax.legend(fontsize=8, loc="best")
    fig.suptitle(f"A {PAYLOAD_KG:g} kg payload picked up at t = {PICK_UP_S:g} s (no controller is told)")
    plots.save(fig, path)
    lines.append(f"predicted sag of inverse dynamics: {sag * 1e3:.3f} mm")
    return lines


def main(argv: list[str]) -> int:
    out = Path(argv[0]) if argv else Path(__file__).resolve().parent.parent / "docs"
    out.mkdir(parents=True, exist_ok=True)
    for line in noise_figure(out / "loop_noise.png") + payload_figure(out / "loop_payload.png"):
        print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
