"""The README's table of the robots without a [control] table: each law from the robot's
default estimate on its default trajectory (RK4, 1 kHz), and its workspace.

    python tools/library_table.py

The workspace fraction is the share of a 20³ grid of the frame (cablesim.analysis.workspace's
default bounds) where the platform's weight can be held at Θ = 0.
"""

from __future__ import annotations

import sys
import tomllib

import numpy as np

from cablesim.analysis import workspace
from cablesim.control.laws import CONTROLLERS, make_controller
from cablesim.io import robot_file
from cablesim.sim.simulator import simulate


def main() -> int:
    names = [name for name in robot_file.robot_names()
             if "control" not in tomllib.loads(robot_file.builtin_text(name))]
    laws = " | ".join(f"{law} rms" for law in CONTROLLERS)
    print(f"| robot | cables | mass (kg) | workspace | {laws} |")
    print("| --- | ---: | ---: | ---: |" + " ---: |" * len(CONTROLLERS))
    worst_position, worst_orientation = 0.0, 0.0
    for name in names:
        cfg = robot_file.load(name)
        fraction = workspace.wrench_feasible_workspace(cfg.robot).summary()["feasible_fraction"]
        cells = []
        for law in CONTROLLERS:
            controller = make_controller(law, cfg.robot, cfg.estimate, cfg.gains)
            result = simulate(cfg.robot, controller, cfg.trajectory, record="summary")
            summary = result.summary()
            cells.append(f"{1e3 * summary['rms_position_error_m']:.3f} mm, "
                         f"{np.degrees(summary['rms_orientation_error_rad']):.4f}°")
            worst_position = max(worst_position, summary["final_position_error_m"])
            final_orientation = float(np.degrees(summary["final_orientation_error_rad"]))
            worst_orientation = max(worst_orientation, final_orientation)
        print(f"| {name} | {cfg.robot.n_cables} | {cfg.robot.params[0]:g} | {100 * fraction:.1f} % | "
              + " | ".join(cells) + " |")
    print(f"\nLargest final errors: {1e3 * worst_position:.3f} mm, {worst_orientation:.4f}°")
    return 0


if __name__ == "__main__":
    sys.exit(main())
