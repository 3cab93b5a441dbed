"""cablesim: dynamics, control and analysis of cable-driven parallel robots.

The dynamics are derived symbolically (``derive/``) and emitted as NumPy code
(``cablesim.generated``); nothing here imports SymPy.
"""

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from cablesim.identification.calibration import CalibrationResult, calibrate
    from cablesim.identification.dynamics import IdentificationResult, identify
    from cablesim.io.robot_file import RobotFileError, load, load_robot, robot_names
    from cablesim.model.kinematics import KinematicsResult, forward_kinematics
    from cablesim.model.parameters import inertia_matrix
    from cablesim.model.robot import CableRobot
    from cablesim.planning.retime import Retimed, retime
    from cablesim.tensions.distribute import TensionResult, distribute_tensions, distribute_tensions_batch

__all__ = [
    "CableRobot",
    "CalibrationResult",
    "IdentificationResult",
    "KinematicsResult",
    "Retimed",
    "RobotFileError",
    "TensionResult",
    "calibrate",
    "distribute_tensions",
    "distribute_tensions_batch",
    "forward_kinematics",
    "identify",
    "inertia_matrix",
    "load",
    "load_robot",
    "retime",
    "robot_names",
]
__version__ = "0.1.0"

# Every name is loaded on first use, from the module that defines it: `cablesim --version`
# and `import cablesim` cost no NumPy, and forward kinematics (numba, whose import alone
# costs more than the rest of cablesim) only what uses it.
_HOMES = {
    "cablesim.identification.calibration": ("CalibrationResult", "calibrate"),
    "cablesim.io.robot_file": ("RobotFileError", "load", "load_robot", "robot_names"),
    "cablesim.identification.dynamics": ("IdentificationResult", "identify"),
    "cablesim.model.kinematics": ("KinematicsResult", "forward_kinematics"),
    "cablesim.model.parameters": ("inertia_matrix",),
    "cablesim.model.robot": ("CableRobot",),
    "cablesim.planning.retime": ("Retimed", "retime"),
    "cablesim.tensions.distribute": ("TensionResult", "distribute_tensions", "distribute_tensions_batch"),
}
_LAZY = {name: module for module, names in _HOMES.items() for name in names}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    try:  # a submodule, as `import cablesim` then `cablesim.io.robot_file` found it when it was eager
        return importlib.import_module(f"cablesim.{name}")
    except ModuleNotFoundError as error:
        if error.name != f"cablesim.{name}":
            raise
    raise AttributeError(f"module 'cablesim' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_LAZY])
