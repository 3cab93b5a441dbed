"""The closed loop beyond the ideal robot: the plant (a robot with its sensors, actuators
and the events of a run) and the controller's own robot model (docs/loop.md).

Data flow: robot file → :class:`~cablesim.robot.CableRobot` → controller
(:mod:`cablesim.controllers`, its own robot) → :class:`Plant` and
:func:`cablesim.simulator.simulate` → results. The models run in C
(``cablesim/csrc``, through :mod:`cablesim.loop.native`).
"""

from cablesim.loop.models import (
    Actuators,
    CableBreak,
    Event,
    ExternalWrench,
    LoopSettings,
    ModelError,
    Payload,
    Plant,
    RunLimits,
    Sensors,
)

__all__ = ["Actuators", "CableBreak", "Event", "ExternalWrench", "LoopSettings", "ModelError", "Payload",
           "Plant", "RunLimits", "Sensors"]
