"""cablesim: dynamics, control and analysis of cable-driven parallel robots.

The dynamics are derived symbolically (``derive/``) and emitted as NumPy code
(``cablesim.generated``); nothing here imports SymPy.
"""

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
