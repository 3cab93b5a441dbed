"""Why a closed-loop run stops, in the robot's terms: the codes the C loop
(``cablesim/native/csrc/cablesim_loop.h``) reports, and what they mean."""

from __future__ import annotations

from cablesim.checks import DIVERGED_ORIENTATION_ERROR_DEG, DIVERGED_POSITION_ERROR_M

OK, NOT_FINITE, TOO_FAR, GIMBAL_LOCK, STRUCTURE_SINGULAR, ESTIMATE_SINGULAR, MEASUREMENT_FAILED = range(7)
# Where a run must stay (cablesim.sim.plant.RunLimits): the first sample outside stops it, with
# its results up to there, unless it keeps going (then the first is reported).
LEFT_FRAME, CABLE_LENGTH, ORIENTATION_DIVERGED = 7, 8, 9
LIMITS = {
    LEFT_FRAME: "left-frame",
    CABLE_LENGTH: "cable-length",
    ORIENTATION_DIVERGED: "diverged",
}
FAILURES = {
    NOT_FINITE: "the state left the finite range",
    TOO_FAR: f"the position error exceeded {DIVERGED_POSITION_ERROR_M:g} m",
    GIMBAL_LOCK: "θ2 reached ±90°, where the Euler-angle rates P(Θ) are singular",
    STRUCTURE_SINGULAR: "the structure matrix became singular: the cables cannot produce the wrench",
    ESTIMATE_SINGULAR: "the estimated mass matrix M̂ became singular",
    MEASUREMENT_FAILED: "forward kinematics found no pose for the measured cable lengths",
    LEFT_FRAME: "the platform left the robot's frame",
    CABLE_LENGTH: "a cable's length left its range",
    ORIENTATION_DIVERGED: f"the orientation error exceeded {DIVERGED_ORIENTATION_ERROR_DEG:g}°",
}

AXES = "xyz"


def limit_message(code: int, index: int, value: float, frame: tuple | None = None,
                  length_range: tuple | None = None, max_orientation: float | None = None) -> str:
    """What a sample outside the run's limits did, in the robot's terms: which wall, cable
    or angle, its value and the limit."""
    import math

    if code == LEFT_FRAME and frame is not None:
        axis, above = AXES[index % 3], index >= 3
        limit = frame[index % 3][1 if above else 0]  # frame: ((x0, x1), (y0, y1), (z0, z1))
        if axis != "z":
            wall = "the frame's side"
        elif above:
            wall = "the frame's top"
        else:
            wall = "the floor" if limit == 0.0 else "the frame's bottom"
        side = "above" if above else "below"
        return (f"the platform left the robot's frame: {axis} = {value:.4g} m, {side} "
                f"{wall} at {axis} = {limit:.4g} m")
    if code == CABLE_LENGTH and length_range is not None:
        low, high = length_range[0][index], length_range[1][index]
        return (f"cable {index}'s length left its range: {value:.4g} m, outside "
                f"[{low:.4g}, {high:.4g}] m")
    if code == ORIENTATION_DIVERGED and max_orientation is not None:
        return (f"the run diverged: the orientation error reached {math.degrees(value):.4g}°, beyond "
                f"{math.degrees(max_orientation):.4g}°")
    return FAILURES[code]


class SimulationDiverged(RuntimeError):
    """The closed loop blew up; the message says when and why, ``cause`` is the code."""

    def __init__(self, t: float, cause: int) -> None:
        self.time, self.cause = t, cause
        super().__init__(f"the simulation diverged at t = {t:.3f} s: {FAILURES[cause]}")
