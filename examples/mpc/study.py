"""What model predictive control buys when the tension limits bind: a fast point-to-point
move that asks the cables for more than they can give, run by inverse dynamics and by the
mpc law (same kp, kd, the true platform as estimate, 1 kHz control), on the default robot
and suspended8. Prints one row per run: RMS and largest position error, RMS orientation
error, the steps whose command reached a limit (clamped), those beyond one (clipped by the
winches: a cable asked to push or to pull past its winch) and the commanded tensions' range.

    python examples/mpc/study.py            # about 10 s

examples/mpc/README.md has its numbers and what they show.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from cablesim.control.gains import MpcGains
from cablesim.control.laws import make_controller
from cablesim.io import robot_file
from cablesim.model.robot import CableRobot
from cablesim.model.trajectories import MinimumJerkMove
from cablesim.sim.simulator import SimulationResult, simulate

RATE_HZ = 1000.0
SETTLE_S = 0.3  # after the move, at rest at its goal
# robot, the move along x (m) and its duration (s); mpc's residual weights on θ1..θ3 besides the default 1
CASES = (("default", 0.5, 0.8, (1.0, 0.05)), ("suspended8", 0.6, 0.5, (1.0,)))
# inverse dynamics over these distributions besides the robot's own: the robot's method's share
ALSO_METHODS = {"suspended8": ("qp",)}


def move(cfg: robot_file.RobotConfig, dx: float, duration: float) -> MinimumJerkMove:
    """From the robot's trajectory's first pose, dx along x in ``duration`` s, at rest at both ends."""
    start = cfg.trajectory.evaluate(0.0)[0]
    goal = start.copy()
    goal[0] += dx
    return MinimumJerkMove(tuple(start), tuple(goal), duration)


def with_method(robot: CableRobot, method: str) -> CableRobot:
    """The robot with another tension distribution."""
    return CableRobot(robot.platform_anchors, robot.base_anchors, robot.params, tension_min=robot.tension_min,
                      tension_max=robot.tension_max, tension_method=method, name=robot.name)


def row(result: SimulationResult, lower: np.ndarray, upper: np.ndarray) -> dict:
    beyond = np.any((result.tensions < lower) | (result.tensions > upper), axis=1)
    return {"rms_mm": 1e3 * result.stats["rms_position_error_m"],
            "max_mm": 1e3 * result.stats["max_position_error_m"],
            "rms_deg": float(np.degrees(result.stats["rms_orientation_error_rad"])),
            "clamped": result.stats["clamped_steps"], "beyond": int(beyond.sum()),
            "tension_min": float(result.tensions.min()), "tension_max": float(result.tensions.max()),
            "qp_fallbacks": result.stats["qp_fallbacks"]}


def study() -> list[dict]:
    """Each case run by inverse dynamics and by mpc (each weight on the orientation residual)."""
    rows = []
    for name, dx, duration, orientation_weights in CASES:
        cfg = robot_file.load(name)
        robot = cfg.robot
        trajectory = move(cfg, dx, duration)
        runs = [(f"inverse-dynamics ({robot.tension_method})", robot, cfg.gains)]
        runs += [(f"inverse-dynamics ({method})", with_method(robot, method), cfg.gains)
                 for method in ALSO_METHODS.get(name, ())]
        runs += [(f"mpc (θ weight {w:g})", robot,
                  dataclasses.replace(cfg.gains, mpc=MpcGains(weights=(1.0,) * 3 + (w,) * 3)))
                 for w in orientation_weights]
        for label, plant, gains in runs:
            law = make_controller(label.split()[0], plant, plant.params, gains, rate_hz=RATE_HZ)
            result = simulate(plant, law, trajectory, duration=duration + SETTLE_S, dt=1.0 / RATE_HZ)
            rows.append({"robot": name, "move": f"{dx:g} m in {duration:g} s", "law": label,
                         **row(result, plant.tension_lower, plant.tension_max)})
    return rows


def main() -> None:
    print(f"{'robot':<11} {'move':<15} {'law':<30} {'RMS mm':>8} {'max mm':>8} {'RMS θ °':>8} "
          f"{'clamped':>8} {'beyond':>7}  tensions N")
    for r in study():
        print(f"{r['robot']:<11} {r['move']:<15} {r['law']:<30} {r['rms_mm']:8.3f} {r['max_mm']:8.3f} "
              f"{r['rms_deg']:8.3f} {r['clamped']:8d} {r['beyond']:7d}  "
              f"{r['tension_min']:.1f}..{r['tension_max']:.1f}")


if __name__ == "__main__":
    main()
