"""`make identify-demo`: design an excitation for the default robot, simulate it with sensor
noise, identify the platform by each method, and compare with the truth.

    python tools/identify_demo.py [--out results/identify-demo]

Every step is the command line, each leaving its folder in OUT: ``excite/`` (the
trajectory), ``run/`` (inverse dynamics from Table 1 tracking it at 1 kHz, recorded with
0.1 mm and 0.1 mrad of pose noise and 0.5 N of tension noise), ``<model>-<method>/``
(identification), then ``table.md`` (the recovery table of README.md) and
``adaptive.png``: the adaptive laws on the paper's scenario, started from Table 2 and
from the identified platform.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

from cablesim.cli import main as cablesim
from cablesim.control.laws import make_controller
from cablesim.identification.dynamics import METHODS, nominal_params, parameter_scales
from cablesim.io import robot_file
from cablesim.model.parameters import MODELS
from cablesim.report import plots
from cablesim.sim.simulator import simulate

DURATION_S = 20.0
POSITION_NOISE_M = 1e-4
ANGLE_NOISE_DEG = math.degrees(1e-4)
TENSION_NOISE_N = 0.5
SEED = 1


def step(*argv: str) -> None:
    print("$ cablesim " + " ".join(argv), flush=True)
    if cablesim(list(argv)) != 0:
        raise SystemExit(f"cablesim {argv[0]} failed")


def recovery_table(out: Path, truth) -> str:
    """Markdown: each parameter's true value, then per method the error relative to the
    true value (to the parameter's scale where the truth is 0) and the reported σ alike."""
    lines = []
    for model in MODELS:
        true = nominal_params(truth, MODELS[model])
        scales = parameter_scales(truth, MODELS[model])
        header = " | ".join(f"{method}: error (σ)" for method in METHODS)
        lines += [f"**{model}**", "", f"| parameter | true | {header} |",
                  "| --- | ---: |" + " ---: |" * len(METHODS)]
        summaries = {m: json.loads((out / f"{model}-{m}" / "summary.json").read_text()) for m in METHODS}
        for k, name in enumerate(MODELS[model].names):
            base = abs(true[k]) if true[k] != 0 else scales[k]
            cells = []
            for method in METHODS:
                value, std = summaries[method]["params"][name], summaries[method]["std"][name]
                cells.append("not identified" if value is None else
                             f"{100 * (value - true[k]) / base:+.3f} % ({100 * std / base:.3f} %)")
            shown = f"{true[k]:g}" + ("" if true[k] != 0 else " †")
            lines.append(f"| {name} | {shown} | " + " | ".join(cells) + " |")
        conditions = ", ".join(f"{m} {summaries[m]['condition_number']:.3g}" for m in METHODS)
        lines += ["", f"condition numbers: {conditions}", ""]
    lines.append("† true value 0: error and σ in percent of the parameter's scale (the mass times "
                 "the platform's radius for a first moment, the largest principal moment for an "
                 "inertia).")
    return "\n".join(lines) + "\n"


@plots.styled
def adaptive_figure(out: Path, identified: np.ndarray) -> Path:
    """Position error of both adaptive laws on the robot's own scenario, from Table 2 and from
    the identified platform."""
    cfg = robot_file.load()
    fig, ax = plots.subplots(figsize=(9.0, 4.5))
    rows = []
    for law, colour in (("adaptive", "tab:blue"), ("slotine-li", "tab:orange")):
        for label, estimate, style in (("Table 2", cfg.estimate, "--"), ("identified", identified, "-")):
            result = simulate(cfg.robot, make_controller(law, cfg.robot, estimate, cfg.gains), cfg.trajectory)
            error = result.position_error
            ax.semilogy(result.times, np.maximum(error, 1e-12), style, color=colour,
                        label=f"{law}, from {label}")
            rows.append((law, label, float(np.sqrt(np.mean(error**2))), float(error.max())))
    ax.set(xlabel="time (s)", ylabel="position error |c − c_d| (m)",
           title="default robot, paper's scenario: adaptive control from Table 2 and from the "
                 "identified platform")
    ax.legend(fontsize=8)
    path = plots.save(fig, out / "adaptive.png")
    for law, label, rms, worst in rows:
        print(f"  {law:<11} from {label:<10}: rms {rms:.3g} m, max {worst:.3g} m")
    return path


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=Path("results/identify-demo"))
    out = parser.parse_args().out
    out.mkdir(parents=True, exist_ok=True)
    step("excite", "--duration", f"{DURATION_S:g}", "--out", str(out / "excite"))
    step("simulate", "--controller", "inverse-dynamics", "--estimate", "table1", "--trajectory",
         str(out / "excite" / "excitation.csv"), "--record", "run.csv", "--position-noise",
         f"{POSITION_NOISE_M:g}", "--angle-noise", repr(ANGLE_NOISE_DEG), "--tension-noise",
         f"{TENSION_NOISE_N:g}", "--seed", str(SEED), "--out", str(out / "run"))
    for model in MODELS:
        for method in METHODS:
            step("identify", "--data", str(out / "run" / "run.csv"), "--model", model, "--method", method,
                 "--out", str(out / f"{model}-{method}"))
    truth = robot_file.load().robot
    table = recovery_table(out, truth)
    (out / "table.md").write_text(table, encoding="utf-8")
    print(table)
    identified = json.loads((out / "rho7-wls" / "summary.json").read_text())["params"]
    figure = adaptive_figure(out, np.array(list(identified.values())))
    print(f"Wrote {out}/: table.md, {figure.name}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
