"""The identified platform as a robot holds it: ρ from an identification (the robot's own
value where the data could not identify one), whether it is a rigid body, the fit a robot
file can hold, and the robot carrying it."""

from __future__ import annotations

from typing import Any

import numpy as np

from cablesim.identification.dynamics import IdentificationResult, identify, nominal_params
from cablesim.model import parameters
from cablesim.model.parameters import about_center_of_mass
from cablesim.model.robot import CableRobot

PHYSICAL = "physical"  # the method whose platforms are rigid bodies by construction


def identified_platform(robot: CableRobot, result: IdentificationResult) -> np.ndarray:
    """ρ as a robot file holds it: the identified parameters (``robot``'s where the data
    could not identify one), in the 7-parameter model when the centre of mass is at the
    reference point (as a robot file without center_of_mass reads back)."""
    params = result.identified_params(nominal_params(robot, result.parameter_model))
    central, center = about_center_of_mass(params)
    return central if not np.any(center) else params


def rigid_body_problem(robot: CableRobot, result: IdentificationResult) -> str | None:
    """Why the identified platform is no rigid body a robot file can hold; None if it is one."""
    params = result.identified_params(nominal_params(robot, result.parameter_model))
    if not params[0] > 0:
        return f"has mass {params[0]:g} kg"
    try:
        central, _ = about_center_of_mass(params)
    except ValueError:  # the inertia less the parallel-axis term of its centre of mass
        return "has no positive definite inertia about its centre of mass"
    return parameters.inertia_problem(central, body=True)


def rigid_body_fit(robot: CableRobot, result: IdentificationResult, **data: Any
                   ) -> tuple[IdentificationResult, str]:
    """The fit a robot file can hold, and why it is not ``result`` ("" if it is): an
    unconstrained fit whose platform is no rigid body (noise on a flat platform breaks
    I1 + I2 ≥ I3 half the time) is replaced by the physically consistent fit of the same
    ``data`` (:func:`identify`'s times, tensions and q or lengths)."""
    problem = rigid_body_problem(robot, result)
    if problem is None or result.method == PHYSICAL:
        return result, ""
    fit = identify(robot, **data, model=result.model, method=PHYSICAL, cutoff_hz=result.cutoff_hz)
    return fit, (f"The {result.method} estimate's platform {problem}: this file holds the physically "
                 f"consistent fit (method {PHYSICAL}).")


def identified_robot(robot: CableRobot, result: IdentificationResult) -> CableRobot:
    """``robot`` carrying the identified platform, named NAME-identified: its cables,
    pulleys, gravity, tension limits and method as they were."""
    return robot.replace(params=identified_platform(robot, result), name=f"{robot.name}-identified")
