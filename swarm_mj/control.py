"""What a controller sees and what it commands: the only interface between robots' behaviour and
the simulator (ARGoS's sensors and actuators, batched).

A controller drives one swarm group. Every array has the robot as first axis. A controller
never receives world positions, other robots' state or the arena: only the ``Observation``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from swarm_mj.robots import RobotType
from swarm_mj.sensors import Blobs

#: Result codes of the last gripper request, per robot (``Observation.grip_result``).
GRIP_NONE, GRIP_OK, GRIP_NOTHING_IN_REACH = 0, 1, -1


@dataclass
class Observation:
    """One control tick's readings for a group of n robots.

    Attributes:
        t: simulated time, s.
        dt: control period, s.
        holding: (n,) bool, whether the gripper holds an object (the gripper's own sensor).
        grip_result: (n,) int8, outcome of the previous tick's grip request
            (GRIP_OK, GRIP_NOTHING_IN_REACH, or GRIP_NONE when none was made).
        odometry: (n, 3) float, pose estimate (x m, y m, yaw rad) integrated from the commanded
            track speeds since the robot's last odometry reset, in the frame of that reset.
        proximity: (n, n_ir) float, distance seen by each IR sensor, m; the range when nothing.
        light: (n, n_ir) float, light intensity at each sensor, in [0, 1].
        ground: (n, n_ground) float, grey level under each ground sensor (0 black, 1 white).
        blobs: camera blobs (distance m, bearing rad, colour RGB, valid), nearest first.
    See ``swarm_mj.sensors`` for the conventions and noise.
    """

    t: float
    dt: float
    holding: np.ndarray
    grip_result: np.ndarray
    odometry: np.ndarray
    proximity: np.ndarray
    light: np.ndarray
    ground: np.ndarray
    blobs: Blobs

    @property
    def n(self) -> int:
        return len(self.holding)


@dataclass
class Command:
    """One control tick's commands for a group of n robots.

    Attributes:
        left, right: (n,) float, track speeds, m/s (clipped to the robot's maximum).
        grip: (n,) bool, grip the object in reach in front (taking it from another robot's
            gripper is a hand-over).
        release: (n,) bool, open the gripper; the object stays where it is.
        leds: (n, 3) float RGB in [0, 1] for the whole ring, or None to keep the colours.
        odometry_reset: (n,) bool, set the odometry pose to (0, 0, 0).
    """

    left: np.ndarray
    right: np.ndarray
    grip: np.ndarray | None = None
    release: np.ndarray | None = None
    leds: np.ndarray | None = None
    odometry_reset: np.ndarray | None = None

    @classmethod
    def stop(cls, n: int) -> Command:
        return cls(left=np.zeros(n), right=np.zeros(n))


class Controller:
    """Base class of batched controllers.

    Subclasses set ``STATES`` (names of the integer states they report, for recordings) and
    implement ``step``. ``params`` are the scenario's ``[swarm.params]``; unknown keys are errors.

    Args:
        n: number of robots in the group.
        robot: the group's robot type (its own constants: speeds, wheel separation, ranges).
        params: the controller's parameters.
        rng: the controller's own random generator (split from the run's seed).
    """

    STATES: tuple[str, ...] = ("default",)
    PARAMS: dict[str, Any] = {}

    def __init__(self, n: int, robot: RobotType, params: dict[str, Any], rng: np.random.Generator):
        unknown = set(params) - set(self.PARAMS)
        if unknown:
            allowed = ", ".join(sorted(self.PARAMS)) or "none"
            raise ValueError(f"controller {type(self).__name__}: unknown params {sorted(unknown)} (allowed: {allowed})")
        self.n = n
        self.robot = robot
        self.params = {**self.PARAMS, **params}
        self.rng = rng
        self.state = np.zeros(n, dtype=np.int16)

    def reset(self, ids: np.ndarray | None = None) -> None:
        """Reset the state of robots ``ids`` (None: all)."""
        self.state[slice(None) if ids is None else ids] = 0

    def step(self, obs: Observation) -> Command:
        raise NotImplementedError
