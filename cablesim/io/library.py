"""The built-in robots at a glance: one row per robot, for ``cablesim robots``."""

from __future__ import annotations

import tomllib
from dataclasses import dataclass

from cablesim.io import robot_file
from cablesim.model import geometry
from cablesim.model.patterns import SPATIAL, pattern

# The robots written for cablesim itself carry no `source` field.
OWN_SOURCE = "cablesim"


@dataclass(frozen=True)
class RobotRow:
    name: str
    cables: int
    mass_kg: float
    size_m: tuple[float, float, float]  # x × y × z of the frame (geometry.default_bounds)
    description: str
    source: str
    motion: str = SPATIAL  # the motion pattern (cablesim.model.patterns)

    def line(self) -> str:
        size = " × ".join(f"{s:.3g}" for s in self.size_m)
        motion = "" if self.motion == SPATIAL else f" ({self.motion})"
        return (f"{self.name:<21} {self.cables:>2} cables  {self.mass_kg:>8g} kg  {size + ' m':<20} "
                f"{self.description}{motion}\n{'':<23}source: {self.source}")


def rows() -> list[RobotRow]:
    """One row per built-in robot, in name order. Read by the robot-file reader's own
    [platform] and [[cables]] readers only: a listing needs no gains (whose Lyapunov
    solution imports SciPy), and every built-in file is validated whole by its tests."""
    found = []
    for name in robot_file.robot_names():
        data = tomllib.loads(robot_file.builtin_text(name))
        read = robot_file._Reader()
        motion = str(data.get("motion", SPATIAL))
        shape = pattern(motion)
        params = (read.platform(data, "platform", body=True, required=True) if shape.spatial
                  else robot_file._pattern_platform(read, data, shape))
        anchors = read.cables(data, shape.dof, motion)
        if read.problems or params is None or anchors is None:
            raise robot_file.RobotFileError(name, read.problems)
        size = tuple(high - low for low, high in geometry.anchor_bounds(anchors[1]))
        found.append(RobotRow(name, len(anchors[1]), float(params[0]), size,  # type: ignore[arg-type]
                              str(data.get("description", "")), str(data.get("source", OWN_SOURCE)), motion))
    return found


def table() -> str:
    """The rows as text, one robot per two lines."""
    return "\n".join(row.line() for row in rows())
