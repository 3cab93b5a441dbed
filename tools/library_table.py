"""The README's table of the robots without a [control] table: each law from the robot's
default estimate on its default trajectory (RK4, 1 kHz), and its workspace.

    python tools/library_table.py

The workspace fraction is the share of a 20³ grid of the frame (cablesim.analysis.workspace's
default bounds) where the platform's weight can be held at Θ = 0; the tensions are the least
and the largest the robot's distribution method gave in the three runs. tests/test_readme.py holds
the README's table to what this prints.
"""

from __future__ import annotations

import sys
import tomllib

import numpy as np

from cablesim.analysis import workspace
from cablesim.control.laws import TENSION_LAWS, make_controller
from cablesim.io import robot_file
from cablesim.sim.simulator import simulate


def robots() -> list[str]:
    """The built-in robots the table lists: those whose file sets no gains, of the 3R3T motion
    pattern (no closed loop runs the others yet; the README lists them in a table of their own)."""
    return [name for name in robot_file.robot_names()
            if not {"control", "motion"} & set(tomllib.loads(robot_file.builtin_text(name)))]


def header() -> list[str]:
    """The table's heading and its alignment row."""
    laws = " | ".join(f"{law} rms" for law in TENSION_LAWS)
    return [f"| robot | cables | mass (kg) | workspace | tensions | {laws} |",
            "| --- | ---: | ---: | ---: | ---: |" + " ---: |" * len(TENSION_LAWS)]


def row(name: str) -> tuple[str, float, float]:
    """The table's row of robot ``name``, and the largest final position (m) and orientation
    (°) error of its laws."""
    cfg = robot_file.load(name)
    fraction = workspace.wrench_feasible_workspace(cfg.robot).summary()["feasible_fraction"]
    cells = []
    worst_position, worst_orientation = 0.0, 0.0
    least, most = np.inf, 0.0
    for law in TENSION_LAWS:
        controller = make_controller(law, cfg.robot, cfg.estimate, cfg.gains)
        summary = simulate(cfg.robot, controller, cfg.trajectory, record="summary").summary()
        cells.append(f"{1e3 * summary['rms_position_error_m']:.3f} mm, "
                     f"{np.degrees(summary['rms_orientation_error_rad']):.4f}°")
        worst_position = max(worst_position, summary["final_position_error_m"])
        worst_orientation = max(worst_orientation, float(np.degrees(summary["final_orientation_error_rad"])))
        least, most = min(least, summary["min_tension_N"]), max(most, summary["max_tension_N"])
    tensions = f"{least:.3g}..{most:.3g} N, {cfg.robot.tension_method}"
    line = (f"| {name} | {cfg.robot.n_cables} | {cfg.robot.params[0]:g} | {100 * fraction:.1f} % | "
            f"{tensions} | " + " | ".join(cells) + " |")
    return line, worst_position, worst_orientation


def pattern_robots() -> list[str]:
    """The built-in robots of other motion patterns than 3R3T: the README's second table."""
    return [name for name in robot_file.robot_names()
            if "motion" in tomllib.loads(robot_file.builtin_text(name))]


PATTERN_HEADER = ["| robot | motion | cables | mass (kg) | kind | workspace | path margin | tensions |",
                  "| --- | --- | ---: | ---: | --- | ---: | ---: | ---: |"]
# How the second table names each pattern: its name and a few words.
PATTERN_WORDS = {"3T": "a point mass", "2T": "a point mass in x-z", "1R2T": "a planar body in x-z",
                 "2R3T": "a tool axis"}


def pattern_row(name: str) -> str:
    """The second table's row of robot ``name``: its pattern, cables, mass, whether it is
    fully constrained at its home pose or suspended (cablesim check), the workspace share of
    a 20³ grid of its [workspace] box (20² of a planar robot's x-z plane) at its trajectory's
    first orientation, the least capacity margin of its trajectory's dynamic wrench, and the
    least and largest tensions of its distribution along it (201 samples)."""
    from cablesim.sim.check import check

    cfg = robot_file.load(name)
    robot = cfg.robot
    start = cfg.trajectory.evaluate(0.0)[0]
    theta = robot.pattern.embed_pose(start)[3:]
    fraction = workspace.wrench_feasible_workspace(robot, orientation=theta, resolution=20,
                                                   bounds=cfg.workspace_bounds).summary()["feasible_fraction"]
    kind = check(cfg)["constraint"].split(":")[0].removesuffix(" at the home pose")
    path = workspace.trajectory_margins(robot, cfg.trajectory, dynamic=True)
    q, qd, qdd = cfg.trajectory.evaluate(np.linspace(0.0, cfg.trajectory.duration, 201))
    u = robot.inverse_dynamics(q, qd, qdd)
    motion = robot.pattern.name
    return (f"| {name} | {motion}: {PATTERN_WORDS[motion]} | {robot.n_cables} | {robot.params[0]:g} | "
            f"{kind} | {100 * fraction:.1f} % | {path.margin_min_N:.3g} N | {u.min():.3g}..{u.max():.3g} N, "
            f"{robot.tension_method} |")


def main() -> int:
    print("\n".join(PATTERN_HEADER + [pattern_row(name) for name in pattern_robots()]) + "\n")
    print("\n".join(header()))
    worst_position, worst_orientation = 0.0, 0.0
    for name in robots():
        line, position, orientation = row(name)
        print(line)
        worst_position, worst_orientation = max(worst_position, position), max(worst_orientation, orientation)
    print(f"\nLargest final errors: {1e3 * worst_position:.3f} mm, {worst_orientation:.4f}°")
    return 0


if __name__ == "__main__":
    sys.exit(main())
