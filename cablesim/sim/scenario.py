"""The scenario a robot file describes, built once: the robot (the plant's), the controller's
model of it, the plant with its sensors, actuators and events, the gains, the desired
motion, and the controller a run uses."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from cablesim.analysis.kinds import DEFAULT_CABLE_DIAMETER_M, ConvexShape, KindSettings
from cablesim.control.gains import (
    SENSOR_NOISE,
    ControlGains,
    dead_zone_for_noise,
    observer_noise_covariance,
    rates_for_model,
)
from cablesim.model.geometry import Bounds, default_bounds
from cablesim.model.parameters import about_center_of_mass, about_reference_point
from cablesim.model.patterns import require_spatial
from cablesim.model.robot import CableRobot
from cablesim.model.trajectories import Trajectory
from cablesim.sim.plant import LoopSettings, Plant

if TYPE_CHECKING:
    from cablesim.control.laws import Controller


@dataclass(frozen=True, eq=False)
class RobotConfig:
    """Everything a robot file says. Two configs are equal when they describe the same
    robot and scenario, wherever they were read from (``source`` is not compared)."""

    robot: CableRobot
    estimate: np.ndarray  # (7,) or (10,) initial parameter estimate ("table2"), the robot's model
    gains: ControlGains | None  # None: a motion pattern's robot, which no closed loop runs yet
    trajectory: Trajectory
    wrench_min: np.ndarray  # (6,) box of extra wrenches the workspace must also hold
    wrench_max: np.ndarray
    source: str  # where it was read from: a file's path or "built-in robot 'NAME'"
    description: str = ""
    provenance: str = ""  # the file's `source`: where the robot's numbers come from
    loop: LoopSettings = dataclasses.field(default_factory=LoopSettings)  # sensors, actuators, ...
    workspace_grid: Bounds | None = None  # [workspace] grid_min … grid_max; None: the robot's frame
    cable_diameter: float = DEFAULT_CABLE_DIAMETER_M  # [all_cables] diameter (m): cable-cable interference
    platform_shape: ConvexShape | None = None  # [platform] shape: cable-platform interference

    def kind_settings(self, method: str | None = None) -> KindSettings:
        """What the workspace kinds take from this file (:mod:`cablesim.analysis.kinds`): the
        wrench box, the cable diameter and the platform's shape, and ``method`` (None: the robot's)."""
        return KindSettings(self.wrench_min, self.wrench_max, method, self.cable_diameter,
                            self.platform_shape)

    @property
    def workspace_bounds(self) -> Bounds:
        """The box the workspace is computed on: [workspace] grid_min … grid_max, or the
        robot's frame, the base anchors' box down to the floor (geometry.default_bounds)."""
        return self.workspace_grid or default_bounds(self.robot)

    @cached_property
    def plant(self) -> Plant:
        """The robot with its sensors, actuators and events: what the controller drives."""
        return Plant(self.robot, self.loop.sensors, self.loop.actuators, self.loop.events, self.loop.limits)

    @cached_property
    def model_robot(self) -> CableRobot:
        """The controller's robot: the robot with the errors of [model_error]."""
        return self.loop.model_error.apply(self.robot)

    def with_robot(self, robot: CableRobot, estimate: np.ndarray) -> RobotConfig:
        """This scenario on ``robot`` (another platform, geometry or name) with the controllers
        starting from ``estimate``; the adaptation rates laid out for the robot's parameter
        model, as a robot file must give them."""
        if self.gains is None:  # a motion pattern's robot: no controller to lay out
            return dataclasses.replace(self, robot=robot, estimate=estimate)
        rates = rates_for_model(self.gains.gamma_inv, robot.params, robot.gravity)
        return dataclasses.replace(self, robot=robot, estimate=estimate,
                                   gains=dataclasses.replace(self.gains, gamma_inv=rates))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, RobotConfig):
            return NotImplemented
        a, b = self.robot, other.robot
        return (
            (a.name, a.gravity, a.tension_method, a.pattern.name) == (b.name, b.gravity, b.tension_method,
                                                                   b.pattern.name)
            and a.cable_models == b.cable_models
            and all(np.array_equal(getattr(a, f), getattr(b, f)) for f in
                    ("platform_anchors", "base_anchors", "params", "tension_min", "tension_max",
                     "pulley_radii", "pulley_axes"))
            and all(np.array_equal(getattr(self, f), getattr(other, f)) for f in
                    ("estimate", "wrench_min", "wrench_max"))
            and self.gains == other.gains
            and self.trajectory == other.trajectory
            and (self.description, self.provenance) == (other.description, other.provenance)
            and self.loop == other.loop
            and self.workspace_grid == other.workspace_grid
            and self.cable_diameter == other.cable_diameter
            and (self.platform_shape is None) == (other.platform_shape is None)
            and (self.platform_shape is None or other.platform_shape is None
                 or np.array_equal(self.platform_shape.vertices, other.platform_shape.vertices))
        )


def controller_for(cfg: RobotConfig, name: str, estimate: str, dt: float = 1e-3) -> Controller:
    """The controller ``name`` of a robot file: on the controller's model of the robot
    ([model_error]) at its rate, from the model's parameters ("table1") or the file's
    [estimate] ("table2"). It tracks what a run gives it: ``simulate(cfg.plant, law,
    cfg.trajectory, dt=dt)``; ``dt`` (s) matters only to a dead zone sized from the
    sensors (:func:`sensor_dead_zone`)."""
    from cablesim.control.laws import make_controller  # the laws load C: not for reading a file

    require_spatial(cfg.robot.pattern, "the closed loop (simulate, sweeps, export c)")
    assert cfg.gains is not None  # a 3R3T robot file always has them
    model = cfg.model_robot
    initial = model.params if estimate == "table1" else cfg.estimate
    # A model whose centre of mass is elsewhere than the platform's ([model_error]
    # center_of_mass) may have the other parameter model: the estimate and the adaptation
    # rates in its layout (a centre of mass the estimate lacks at the reference point).
    if initial.size > model.model.size:
        initial = about_center_of_mass(initial)[0]
    elif initial.size < model.model.size:
        initial = about_reference_point(initial, np.zeros(3))
    gains = dataclasses.replace(cfg.gains, gamma_inv=rates_for_model(cfg.gains.gamma_inv, model.params,
                                                                      model.gravity))
    if isinstance(gains.adaptation.dead_zone, str):
        zone = sensor_dead_zone(cfg, name, gains, dt)
        gains = dataclasses.replace(gains, adaptation=dataclasses.replace(gains.adaptation, dead_zone=zone))
    return make_controller(name, model, initial, gains, rate_hz=cfg.loop.control_rate_hz)


def sensor_dead_zone(cfg: RobotConfig, name: str, gains: ControlGains, dt: float) -> float:
    """The dead zone ``control.adaptation.dead_zone = "sensor-noise"`` stands for: for law
    ``name`` with ``gains``, :func:`cablesim.control.gains.dead_zone_for_noise` of the pose
    sensor's noise, through the kinematic observer sampling every 1/``sensors.rate_hz`` s
    (else the controller's period, else every step ``dt``), or without it for the "plant"
    estimator. 0 for inverse dynamics, which does not adapt. Raises ValueError for other
    sensors (encoders' noise reaches the pose through the kinematics: give a number)."""
    from cablesim.native.calls import observer_gains

    if name not in ("adaptive", "slotine-li"):
        return 0.0
    sensors = cfg.loop.sensors
    if sensors.kind != "pose":
        raise ValueError(f"control.adaptation.dead_zone = {SENSOR_NOISE!r} is sized from a pose sensor's "
                         f"noise (sensors.kind = 'pose'), but sensors.kind is {sensors.kind!r}; give the "
                         "zone as a number (in the units of the law's error, docs/model.md)")
    observer = None
    if sensors.estimator == "observer":
        rate = sensors.rate_hz or cfg.loop.control_rate_hz
        period = dt if rate is None else 1.0 / rate
        observer = observer_noise_covariance(period, observer_gains(period, sensors.estimator_bandwidth_hz))
    return dead_zone_for_noise(name, gains, sensors.pose_noise_std, observer=observer,
                               factor=gains.adaptation.dead_zone_factor)
