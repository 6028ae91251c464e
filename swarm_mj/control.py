"""What a controller sees and what it commands: the only interface between robots' behaviour and
the simulator (ARGoS's sensors and actuators, batched).

A controller drives one swarm group. Every array has the robot as first axis. A controller
never receives world positions, other robots' state or the arena: only the ``Observation`` and
its robot type's constants (``RobotType``). What it tells the environment beyond its commands
are the values it declares in ``REPORTS`` (read by scenarios, e.g. which task a robot works on).

This module imports no implementation module: sensors, actuation and the world import it.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass
from typing import Any

import numpy as np

#: Result codes of the last gripper request, per robot (``Observation.grip_result``).
GRIP_NONE, GRIP_OK, GRIP_NOTHING_IN_REACH = 0, 1, -1


@dataclass(frozen=True)
class RobotType:
    """Constants of one robot type, read from its MJCF (``swarm_mj.robots.robot_type``).

    Attributes:
        name: registry name ("sbot", "footbot").
        root: name of the robot's root body in its MJCF.
        wheel_separation: b, metres (distance between the two sides' contact lines).
        max_speed: largest track speed, m/s; commands are clipped to +-max_speed.
        body_radius: radius of the collision hull (the ``chassis`` geom), metres.
        proximity_range: IR rangefinder range, metres.
        camera_range: omnidirectional camera range, metres.
        gripper_reach: largest gap between the gripper and an object it can grip, metres.
        mass: total mass, kg.
        yaw_inertia: moment of inertia about the vertical axis through the centre, kg m^2.
        track_geoms: names of the left and right moving-surface geoms (s-bot: track and wheel).
        n_proximity: number of IR sensors (sites ``ir_00``...).
        n_leds: number of ring LEDs (geoms ``led_00``...).
        height: top of the robot (occludes light and camera sight lines), m.
        hull: (bottom, top) heights of the collision hull above the floor, m.
        ir_pos: (n_proximity, 3) IR/light sensor positions in the robot frame, m.
        ir_dir: (n_proximity, 2) their horizontal viewing directions (unit).
        ground_pos: (n_ground, 2) ground sensor positions in the robot frame, m.
        camera_height: height of the omnidirectional camera, m.
        led_height: height of the LED ring, m.
        inertial: the root body's mass, centre of mass, inertia frame and principal inertia
            (what the fast model keeps when it drops the floor-contact geoms).
    """

    name: str
    root: str
    wheel_separation: float
    max_speed: float
    body_radius: float
    proximity_range: float
    camera_range: float
    gripper_reach: float
    mass: float
    yaw_inertia: float
    track_geoms: tuple[tuple[str, ...], tuple[str, ...]]
    n_proximity: int
    n_leds: int
    height: float
    hull: tuple[float, float]
    ir_pos: np.ndarray
    ir_dir: np.ndarray
    ground_pos: np.ndarray
    camera_height: float
    led_height: float
    inertial: tuple[float, tuple[float, ...], tuple[float, ...], tuple[float, ...]]

    @property
    def proximity_angles(self) -> np.ndarray:
        """(n_proximity,) bearing of each IR sensor in the robot frame, rad (CCW from forward)."""
        return np.arctan2(self.ir_dir[:, 1], self.ir_dir[:, 0])

    @property
    def n_ground(self) -> int:
        return len(self.ground_pos)


@dataclass
class Blobs:
    """Camera blobs of n robots, padded to k per robot, nearest first."""

    distance: np.ndarray  # (n, k) m, inf where not valid
    bearing: np.ndarray  # (n, k) rad, CCW from forward, robot frame
    colour: np.ndarray  # (n, k, 3) RGB in [0, 1]
    valid: np.ndarray  # (n, k) bool

    @property
    def count(self) -> np.ndarray:
        return self.valid.sum(axis=1)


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


def check_known_keys(params: dict[str, Any], allowed: dict[str, Any], what: str) -> None:
    """Raise ValueError naming unknown keys of ``params``, the nearest allowed one and the rest."""
    unknown = sorted(set(params) - set(allowed))
    if not unknown:
        return
    close = difflib.get_close_matches(unknown[0], list(allowed), n=1)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    names = ", ".join(sorted(allowed)) or "none"
    raise ValueError(f"{what}: unknown params {unknown}{hint} (allowed: {names})")


#: The senses an ``Observation`` holds (``Controller.SENSES`` picks among them).
SENSE_NAMES = ("proximity", "light", "ground", "camera")


class Controller:
    """Base class of batched controllers.

    Subclasses set ``STATES`` (names of the integer states they report, for recordings),
    ``PARAMS`` (accepted parameters and their defaults), ``REPORTS`` (the named per-robot
    values ``report`` returns, with their meaning) and implement ``step``. ``check_params``
    runs when the scenario file is read, so a bad parameter fails before any run.

    ``SENSES`` names the senses ``step`` reads, of ``SENSE_NAMES`` (None: all). The senses it
    does not name are not cast (an observable's "not needed", as dm_control's): their readings
    are nan (the camera: no blobs). Their noise stream moves on as their draws would move it,
    so a group's noise, and every trajectory, is the same whichever senses its controller reads.

    Args:
        n: number of robots in the group.
        robot: the group's robot type (its own constants: speeds, wheel separation, ranges).
        params: the controller's parameters (already checked by ``check_params``).
        rng: the controller's own random generator (split from the run's seed).
    """

    STATES: tuple[str, ...] = ("default",)
    PARAMS: dict[str, Any] = {}
    REPORTS: dict[str, str] = {}
    SENSES: tuple[str, ...] | None = None

    @classmethod
    def check_params(cls, params: dict[str, Any], n: int) -> dict[str, Any]:
        """The full parameters (defaults filled in) for a group of ``n`` robots; ValueError on
        an unknown key or a bad value. Subclasses add their value checks."""
        check_known_keys(params, cls.PARAMS, f"controller {cls.__name__}")
        return {**cls.PARAMS, **params}

    def __init__(self, n: int, robot: RobotType, params: dict[str, Any], rng: np.random.Generator):
        self.n = n
        self.robot = robot
        self.params = self.check_params(params, n)
        self.rng = rng
        self.state = np.zeros(n, dtype=np.int16)

    def reset(self, ids: np.ndarray | None = None) -> None:
        """Reset the state of robots ``ids`` (None: all)."""
        self.state[slice(None) if ids is None else ids] = 0

    def step(self, obs: Observation) -> Command:
        raise NotImplementedError

    def report(self) -> dict[str, np.ndarray]:
        """The values declared in ``REPORTS`` now, each (n,): what scenarios may read."""
        return {}

    def reported(self, name: str) -> np.ndarray:
        """One value of ``REPORTS`` now, (n,) (what ``World.reported`` reads, every tick for some
        scenarios): by default picked from ``report``; a controller whose reports cost time
        computes just the one asked for."""
        return self.report()[name]
