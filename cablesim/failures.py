"""Why a closed-loop run stops, in the robot's terms: the codes the C loop
(``cablesim/csrc/cablesim_loop.h``) reports, and what they mean."""

from __future__ import annotations

# A tracking error this large is no longer tracking: stop and say so.
DIVERGED_POSITION_ERROR_M = 10.0

OK, NOT_FINITE, TOO_FAR, GIMBAL_LOCK, STRUCTURE_SINGULAR, ESTIMATE_SINGULAR, MEASUREMENT_FAILED = range(7)
FAILURES = {
    NOT_FINITE: "the state left the finite range",
    TOO_FAR: f"the position error exceeded {DIVERGED_POSITION_ERROR_M:g} m",
    GIMBAL_LOCK: "θ2 reached ±90°, where the Euler-angle rates P(Θ) are singular",
    STRUCTURE_SINGULAR: "the structure matrix became singular: the cables cannot produce the wrench",
    ESTIMATE_SINGULAR: "the estimated mass matrix M̂ became singular",
    MEASUREMENT_FAILED: "forward kinematics found no pose for the measured cable lengths",
}


class SimulationDiverged(RuntimeError):
    """The closed loop blew up; the message says when and why, ``cause`` is the code."""

    def __init__(self, t: float, cause: int) -> None:
        self.time, self.cause = t, cause
        super().__init__(f"the simulation diverged at t = {t:.3f} s: {FAILURES[cause]}")
