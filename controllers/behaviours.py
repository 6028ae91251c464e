"""Shared behaviours, batched over robots: light direction, obstacle avoidance, steering,
random walk. They read only an observation and the robot's own constants."""

from __future__ import annotations

import numpy as np

from swarm_mj.control import Observation
from swarm_mj.robots import RobotType


def wrap(angle: np.ndarray) -> np.ndarray:
    """Angles wrapped to (-pi, pi]."""
    return np.angle(np.exp(1j * np.asarray(angle)))


def light_direction(obs: Observation, robot: RobotType) -> tuple[np.ndarray, np.ndarray]:
    """Bearing of the light (rad, robot frame) and the strength of the light vector, (n,) each.

    The vector sum of the light readings along the sensors' directions (as an s-bot or foot-bot
    derives the light's direction from its ring).
    """
    vx = obs.light @ robot.ir_dir[:, 0]  # the sensors' unit directions: cos, sin of their bearings
    vy = obs.light @ robot.ir_dir[:, 1]
    return np.arctan2(vy, vx), np.hypot(vx, vy)


def avoidance(obs: Observation, robot: RobotType) -> np.ndarray:
    """(n, 2) repulsion vector in the robot frame from the proximity readings (0 when clear):
    each sensor pushes away from what it sees, harder the closer it is."""
    closeness = np.clip(1.0 - obs.proximity / robot.proximity_range, 0.0, 1.0)
    return -(closeness @ robot.ir_dir)


def steer(
    bearing: np.ndarray, speed: float | np.ndarray, turn_in_place: float = np.radians(60)
) -> tuple[np.ndarray, np.ndarray]:
    """Track speeds that head for ``bearing`` (rad, robot frame): turn on the spot when it is
    more than ``turn_in_place`` off, else drive forward steering proportionally."""
    bearing = wrap(bearing)
    speed = np.asarray(speed, float)  # scalar or (n,): broadcasts against bearing
    gain = np.clip(bearing / (np.pi / 2), -1.0, 1.0)
    left = speed * (1.0 - gain)
    right = speed * (1.0 + gain)
    spin = np.abs(bearing) > turn_in_place
    left = np.where(spin, -speed * np.sign(bearing), np.minimum(left, speed))
    right = np.where(spin, speed * np.sign(bearing), np.minimum(right, speed))
    return left, right


def goal_with_avoidance(
    goal_bearing: np.ndarray, obs: Observation, robot: RobotType, weight: float = 2.0
) -> np.ndarray:
    """Bearing of (unit goal vector + weight * repulsion): head for the goal, around obstacles."""
    rep = avoidance(obs, robot)
    gx = np.cos(goal_bearing) + weight * rep[:, 0]
    gy = np.sin(goal_bearing) + weight * rep[:, 1]
    return np.arctan2(gy, gx)


def random_walk_turns(rng: np.random.Generator, heading: np.ndarray, probability: float, max_turn: float) -> np.ndarray:
    """New headings: with ``probability`` per robot and tick, turn by U(-max_turn, max_turn)."""
    turn = rng.random(len(heading)) < probability
    return np.where(turn, wrap(heading + rng.uniform(-max_turn, max_turn, len(heading))), heading)
