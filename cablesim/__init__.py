"""cablesim: dynamics, control and analysis of cable-driven parallel robots.

The dynamics are derived symbolically (``derive/``) and emitted as NumPy code
(``cablesim.generated``); nothing here imports SymPy.
"""

import importlib
from typing import Any

from cablesim.calibration import CalibrationResult, calibrate
from cablesim.config import RobotFileError, load, load_robot, robot_names
from cablesim.identification.dynamics import IdentificationResult, identify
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

# Forward kinematics compiles with numba, whose import alone costs more than the rest of
# cablesim: loaded on first use of its names.
_LAZY = {"forward_kinematics": "cablesim.kinematics", "KinematicsResult": "cablesim.kinematics"}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'cablesim' has no attribute {name!r}")
