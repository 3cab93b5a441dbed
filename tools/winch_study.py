"""docs/cables.md's comparison: tracking on winches that wind length, with and without
elastic compensation, and on sagging cables with and without sag compensation.

    python tools/winch_study.py [--figure PATH] [--laws LAW ...]
    python tools/winch_study.py --sag

Each robot's trajectory is tracked by each law on length-controlled winches (the defaults
of cablesim.sim.plant.LENGTH_WINCH_DEFAULTS: a 5 cm drum of 4 kg reflected mass, a 20 Hz
position loop) over elastic cables of two stiffnesses, the law's tensions turned into
wound lengths with the controller's EA ("elastic") or as the rigid lengths ("none"),
beside today's rigid cables on tension sources. Inverse dynamics and the cable-space PID
run on the true platform (on the
paper's wrong estimate inverse dynamics does not track even on rigid cables), the adaptive
laws from the paper's Table 2; the PID commands lengths, so it has no tension-source run.
The PID's gains are designed for each robot, cable and drum as a robot file on length
winches that leaves them out gets them (cablesim.control.gains.design_pid_gains at the
trajectory's start).
Prints the Markdown table and draws the errors of one law on the first robot.

With --sag: the same drums on catenary cables (a 4 mm steel rope, SAG_CABLE), the law's
tensions wound as the rigid lengths ("none"), for an elastic line ("elastic") or on the
controller's catenary ("sag"), inverse dynamics on the true platform and Slotine-Li from
Table 2, beside rigid cables on tension sources.
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from cablesim.control.gains import design_pid_gains
from cablesim.control.laws import make_controller
from cablesim.failures import SimulationDiverged
from cablesim.io import robot_file
from cablesim.model.cables import CableModel, make_model
from cablesim.report import plots
from cablesim.sim.plant import Actuators, Plant
from cablesim.sim.simulator import SimulationResult, simulate

ROBOTS = ("default", "suspended8", "cogiro")
CABLES = (("Dyneema-like", 1e5), ("steel-like", 1e6))  # EA (N)
DAMPING = 50.0  # N·s of the strain rate, a light damping of the cables
LAWS = ("inverse-dynamics", "adaptive", "slotine-li", "pid")
FIXED = ("inverse-dynamics", "pid")  # the laws that do not adapt run on the true platform
FIGURE_ROBOT, FIGURE_LAW = "default", "slotine-li"
SAG_ROBOTS, SAG_LAWS = ("default", "cogiro"), ("inverse-dynamics", "slotine-li")
SAG_CABLE = {"axial_stiffness": 7.3e5, "weight_per_metre": 0.61}  # 4 mm 7x19 steel wire rope, N and N/m


def run(name: str, law: str, cables: CableModel | None, compensation: str | None
        ) -> SimulationResult | str:
    """One run with every cable ``cables`` on length winches (None: rigid cables on tension
    sources), or why it could not be made."""
    cfg = robot_file.load(name)
    robot, plant = cfg.robot, Plant(cfg.robot)
    if cables is None and law == "pid":
        return "n/a"
    if cables is not None:
        robot = robot.replace(cable_models=cables)
        plant = Plant(robot, actuators=Actuators(control="length", compensation=compensation))
    estimate = robot.params if law in FIXED else cfg.estimate
    gains = cfg.gains
    try:
        if law == "pid":
            drums = plant.actuators.drums(robot.n_cables)
            pid = design_pid_gains(robot, cfg.trajectory.evaluate(0.0)[0], drums)
            gains = dataclasses.replace(gains, pid=pid)
        return simulate(plant, make_controller(law, robot, estimate, gains), cfg.trajectory, dt=1e-3)
    except (ValueError, SimulationDiverged) as error:
        return str(error).split(";")[0]


def sag_study() -> list[str]:
    """The --sag table: rms / final position error per robot, law and compensation."""
    kinds = ("sag", "elastic", "none")
    lines = ["| robot | law | rigid, tension source | " + " | ".join(f"catenary, {k}" for k in kinds) + " |",
             "| --- | --- |" + " ---: |" * (1 + len(kinds))]
    for name in SAG_ROBOTS:
        for law in SAG_LAWS:
            sagging = make_model("catenary", **SAG_CABLE)
            results = [run(name, law, None, None)] + [run(name, law, sagging, k) for k in kinds]
            lines.append(f"| {name} | {law} | " + " | ".join(cell(r) for r in results) + " |")
            print(lines[-1], flush=True)
    return lines


def cell(result: SimulationResult | str) -> str:
    if isinstance(result, str):
        return result if result == "n/a" else f"refused: {result}"
    s = result.stats
    stopped = f" (stopped at {result.duration_s:.3g} s)" if result.stopped else ""
    return f"{1e3 * s['rms_position_error_m']:.3g} / {1e3 * s['final_position_error_m']:.3g}{stopped}"


def study(laws: tuple[str, ...] = LAWS) -> tuple[list[str], dict[str, SimulationResult]]:
    lines = ["| robot | law | rigid, tension source | " + " | ".join(
        f"{label} EA = {ea:.0e} N, {comp}" for label, ea in CABLES for comp in ("elastic", "none")) + " |",
        "| --- | --- |" + " ---: |" * (1 + 2 * len(CABLES))]
    shown: dict[str, SimulationResult] = {}
    for name in ROBOTS:
        for law in laws:
            results = {"rigid": run(name, law, None, None)}
            for label, ea in CABLES:
                for comp in ("elastic", "none"):
                    elastic = make_model("elastic", axial_stiffness=ea, damping=DAMPING)
                    results[f"{label}, {comp}"] = run(name, law, elastic, comp)
            lines.append(f"| {name} | {law} | " + " | ".join(cell(r) for r in results.values()) + " |")
            if (name, law) == (FIGURE_ROBOT, FIGURE_LAW):
                shown = {k: v for k, v in results.items() if isinstance(v, SimulationResult)}
            print(lines[-1], flush=True)
    return lines, shown


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--figure", type=Path, default=Path("docs/winches.png"))
    parser.add_argument("--laws", nargs="+", choices=LAWS, default=LAWS,
                        help="the rows to run (default: all)")
    parser.add_argument("--sag", action="store_true", help="the catenary cables' table instead")
    args = parser.parse_args()
    if args.sag:
        print("\nrms / final position error (mm)\n" + "\n".join(sag_study()))
        return
    lines, shown = study(tuple(args.laws))
    print("\nrms / final position error (mm)\n" + "\n".join(lines))
    if not shown:
        return
    path = plots.errors(list(shown.values()), list(shown), args.figure,
                        f"{FIGURE_LAW} on {FIGURE_ROBOT}: length winches on elastic cables")
    print(f"Wrote {path}")


if __name__ == "__main__":
    main()
