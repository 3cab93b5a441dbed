"""cablesim: dynamics, control and analysis of cable-driven parallel robots.

The dynamics are derived symbolically (``derive/``) and emitted as NumPy code
(``cablesim.generated``); nothing here imports SymPy.
"""

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from cablesim.calibration import CalibrationResult, calibrate
    from cablesim.config import RobotFileError, load, load_robot, robot_names
    from cablesim.identification.dynamics import IdentificationResult, identify
    from cablesim.kinematics import KinematicsResult, forward_kinematics
    from cablesim.parameters import inertia_matrix
    from cablesim.robot import CableRobot
    from cablesim.tensions import TensionResult, distribute_tensions, distribute_tensions_batch

__all__ = [
    "CableRobot",
    "CalibrationResult",
    "IdentificationResult",
    "KinematicsResult",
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
    "robot_names",
]
__version__ = "0.1.0"

# Every name is loaded on first use, from the module that defines it: `cablesim --version`
# and `import cablesim` cost no NumPy, and forward kinematics (numba, whose import alone
# costs more than the rest of cablesim) only what uses it.
_LAZY = {
    "CalibrationResult": "cablesim.calibration", "calibrate": "cablesim.calibration",
    "RobotFileError": "cablesim.config", "load": "cablesim.config", "load_robot": "cablesim.config",
    "robot_names": "cablesim.config",
    "IdentificationResult": "cablesim.identification.dynamics",
    "identify": "cablesim.identification.dynamics",
    "KinematicsResult": "cablesim.kinematics", "forward_kinematics": "cablesim.kinematics",
    "inertia_matrix": "cablesim.parameters",
    "CableRobot": "cablesim.robot",
    "TensionResult": "cablesim.tensions", "distribute_tensions": "cablesim.tensions",
    "distribute_tensions_batch": "cablesim.tensions",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    try:  # a submodule, as `import cablesim` then `cablesim.config` found it when it was eager
        return importlib.import_module(f"cablesim.{name}")
    except ModuleNotFoundError as error:
        if error.name != f"cablesim.{name}":
            raise
    raise AttributeError(f"module 'cablesim' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_LAZY])
