"""The figure and table of docs/model.md's "Adapting a centre of mass": the default robot
whose platform's centre of mass sits 5 cm off the point its anchors are measured from,
driven by each adaptive law adapting 7 parameters (a model that puts the centre of mass at
that point) or all 10 (m, m·c, Ī about the point).

    python tools/center_of_mass_figure.py [OUT_DIR]     (default: docs/)

Both from Table 2 (centre of mass at the reference point), the default robot's gains; the
10-parameter laws adapt the first moments at Γ⁻¹_h = Γ⁻¹_I (α/g)², the rule of
cablesim.control.gains (a first moment is excited by gravity where an inertia is by an angular
acceleration α). The paper's loop: control at every RK stage, ideal sensors, RK4 at 1 kHz.
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import numpy as np

from cablesim.control import gains
from cablesim.control.laws import make_controller
from cablesim.io import robot_file
from cablesim.model.parameters import RHO10, about_reference_point
from cablesim.model.robot import CableRobot
from cablesim.report import plots
from cablesim.sim.plant import ModelError
from cablesim.sim.simulator import SimulationResult, simulate

CENTER_OF_MASS = (0.02, -0.01, 0.05)  # m, body frame, from the reference point
LAWS = {"adaptive": "the paper's law", "slotine-li": "Slotine-Li"}


def runs() -> dict[tuple[str, int], SimulationResult]:
    """(law, parameters adapted) → its run on the offset platform."""
    cfg = robot_file.load()
    base = cfg.robot
    plant = CableRobot(base.platform_anchors, base.base_anchors,
                       about_reference_point(base.params, CENTER_OF_MASS), tension_min=base.tension_min,
                       tension_max=base.tension_max, tension_method=base.tension_method,
                       name="default, centre of mass off O")
    rates10 = gains.rates_for_model(cfg.gains.gamma_inv, plant.params, base.gravity)
    gains10 = dataclasses.replace(cfg.gains, gamma_inv=rates10)
    model7 = ModelError(center_of_mass=(0.0, 0.0, 0.0)).apply(plant)  # balanced at O: 7 parameters
    out = {}
    for name in LAWS:
        law7 = make_controller(name, model7, cfg.estimate, cfg.gains)
        law10 = make_controller(name, plant, about_reference_point(cfg.estimate, np.zeros(3)),
                                gains10)
        out[name, 7] = simulate(plant, law7, cfg.trajectory)
        out[name, 10] = simulate(plant, law10, cfg.trajectory)
    return out


@plots.styled
def figure(results: dict[tuple[str, int], SimulationResult], path: Path) -> list[str]:
    """Position and orientation error of the four runs, and ĉ = ĥ/m̂ of the two that adapt
    it; returns the table's lines."""
    fig, axes = plots.subplots(1, 3, figsize=(15.0, 4.4))
    colours = {"adaptive": "tab:blue", "slotine-li": "tab:orange"}
    lines = ["| law | parameters adapted | rms position error | final position error "
             "| final orientation error | final m̂ (kg) | final ĉ (mm) |",
             "| --- | --- | ---: | ---: | ---: | ---: | --- |"]
    for (name, size), result in results.items():
        style = "-" if size == 10 else ":"
        label = f"{LAWS[name]}, {size} parameters"
        t = result.times
        colour = colours[name]
        axes[0].semilogy(t, np.maximum(result.position_error, 1e-9), style, color=colour, lw=1.2, label=label)
        axes[1].semilogy(t, np.maximum(np.degrees(result.orientation_error), 1e-7), style, color=colour,
                         lw=1.2, label=label)
        s = result.summary()
        final = result.estimate[-1]
        if size == 10:
            center = RHO10.center_of_mass(result.estimate)
            for k, axis_name in enumerate("xyz"):
                axes[2].plot(t, 1e3 * center[:, k], ("-", "--", "-.")[k], color=colours[name], lw=1.2,
                             label=f"{LAWS[name]}: ĉ{axis_name}")
            shown_center = ", ".join(f"{1e3 * v:.1f}" for v in RHO10.center_of_mass(final))
        else:
            shown_center = "0 (assumed)"
        lines.append(f"| {LAWS[name]} | {size} | {1e3 * s['rms_position_error_m']:.3g} mm | "
                     f"{1e3 * s['final_position_error_m']:.3g} mm | "
                     f"{np.degrees(s['final_orientation_error_rad']):.3g}° | {final[0]:.4g} | "
                     f"{shown_center} |")
    for k, value in enumerate(CENTER_OF_MASS):
        axes[2].axhline(1e3 * value, color="k", lw=0.6, ls=("-", "--", "-.")[k])
    axes[0].set(xlabel="t (s)", ylabel="position error (m)", title="Position error", ylim=(1e-6, 10.0))
    axes[1].set(xlabel="t (s)", ylabel="orientation error (°)", title="Orientation error", ylim=(1e-4, 100.0))
    axes[2].set(xlabel="t (s)", ylabel="estimated centre of mass ĉ (mm)", ylim=(-40, 80),
                title="Centre of mass ĉ = ĥ/m̂ (black: true, 20, −10, 50 mm)")
    for ax in axes:
        ax.legend(loc="best")
    fig.suptitle("Default robot, centre of mass 5 cm off the reference point, from Table 2")
    plots.save(fig, path)
    return lines


def main() -> None:
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parent.parent / "docs"
    print("\n".join(figure(runs(), out / "center_of_mass_adaptation.png")))


if __name__ == "__main__":
    main()
