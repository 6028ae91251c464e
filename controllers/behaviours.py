"""Shared behaviours: light direction, obstacle avoidance, steering. They read only
an observation and the robot's own constants.

Each behaviour is a compiled per-robot function (numba; ``*_one``) that compiled controllers
call in their loops, with a batched numpy-facing wrapper over all robots for the others.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from swarm_mj.control import Observation, RobotType

_jit = numba.njit(cache=True, nogil=True)

#: Weight of the obstacles' repulsion against the unit goal vector (``goal_with_avoidance``).
AVOIDANCE_WEIGHT = 2.0
#: Steering turns on the spot beyond this bearing, rad (``steer``).
TURN_IN_PLACE = float(np.radians(60))


@_jit
def wrap_one(angle: float) -> float:
    """An angle wrapped to [-pi, pi]."""
    return math.atan2(math.sin(angle), math.cos(angle))


def wrap(angle: np.ndarray) -> np.ndarray:
    """Angles wrapped to [-pi, pi]."""
    angle = np.asarray(angle, float)
    return np.arctan2(np.sin(angle), np.cos(angle))


@_jit
def is_object_mark(colour: np.ndarray) -> bool:
    """Whether a camera blob's colour is an object's mark: LED colours are pure (each channel
    0 or 1), object marks are not."""
    for c in range(3):
        if 0.1 < colour[c] < 0.9:
            return True
    return False


#: Pure LED colours other robots' cameras tell apart (Brutschy: a carrying harvester; Pini: busy).
YELLOW = np.array([1.0, 1.0, 0.0])
BLUE = np.array([0.0, 0.0, 1.0])


@_jit
def is_ring(colour: np.ndarray, ring: np.ndarray) -> bool:
    """Whether a camera blob is a lit LED ring of colour ``ring`` (LED colours are pure)."""
    for c in range(3):
        if abs(colour[c] - ring[c]) > 0.1:
            return False
    return True


@_jit
def nearest_mark(
    distance: np.ndarray,
    bearing: np.ndarray,
    colour: np.ndarray,
    valid: np.ndarray,
    ring: np.ndarray,
    within: float,
    near: bool,
) -> int:
    """One robot's nearest object mark among its blobs ((k,) distance, bearing; (k, 3) colour;
    (k,) valid) that lies within ``within`` m of a ring of colour ``ring`` (``near``) or of none
    (not ``near``); its blob index, -1 if there is none."""
    best = -1
    for j in range(len(distance)):
        if not (valid[j] and is_object_mark(colour[j])):
            continue
        if best >= 0 and distance[j] >= distance[best]:
            continue
        xj, yj = distance[j] * math.cos(bearing[j]), distance[j] * math.sin(bearing[j])
        found = False
        for q in range(len(distance)):
            if valid[q] and is_ring(colour[q], ring):
                xq, yq = distance[q] * math.cos(bearing[q]), distance[q] * math.sin(bearing[q])
                if (xj - xq) ** 2 + (yj - yq) ** 2 < within**2:
                    found = True
                    break
        if found == near:
            best = j
    return best


@_jit
def light_one(light: np.ndarray, sensor_dir: np.ndarray) -> tuple[float, float]:
    """Bearing of the light (rad, robot frame) and the strength of the light vector: the vector
    sum of one robot's light readings along its sensors' unit directions (k, 2)."""
    vx = 0.0
    vy = 0.0
    for j in range(len(light)):
        vx += light[j] * sensor_dir[j, 0]
        vy += light[j] * sensor_dir[j, 1]
    return math.atan2(vy, vx), math.hypot(vx, vy)


@_jit
def _light_direction(light, sensor_dir):
    bearing, strength = np.empty(len(light)), np.empty(len(light))
    for i in range(len(light)):
        bearing[i], strength[i] = light_one(light[i], sensor_dir)
    return bearing, strength


def light_direction(obs: Observation, robot: RobotType) -> tuple[np.ndarray, np.ndarray]:
    """Bearing of the light (rad, robot frame) and the strength of the light vector, (n,) each
    (as an s-bot or foot-bot derives the light's direction from its ring)."""
    return _light_direction(obs.light, robot.ir_dir)


@_jit
def goal_with_avoidance_one(
    goal_bearing: float, proximity: np.ndarray, sensor_dir: np.ndarray, proximity_range: float, weight: float
) -> float:
    """Bearing of (unit goal vector + weight * repulsion) for one robot: each IR sensor pushes
    away from what it sees, harder the closer it is (closeness 1 - reading / range)."""
    gx = math.cos(goal_bearing)
    gy = math.sin(goal_bearing)
    for j in range(len(proximity)):
        closeness = min(max(1.0 - proximity[j] / proximity_range, 0.0), 1.0)
        gx -= weight * closeness * sensor_dir[j, 0]
        gy -= weight * closeness * sensor_dir[j, 1]
    return math.atan2(gy, gx)


@_jit
def _goal_with_avoidance(goal_bearing, proximity, sensor_dir, proximity_range, weight):
    out = np.empty(len(goal_bearing))
    for i in range(len(out)):
        out[i] = goal_with_avoidance_one(goal_bearing[i], proximity[i], sensor_dir, proximity_range, weight)
    return out


def goal_with_avoidance(
    goal_bearing: np.ndarray, obs: Observation, robot: RobotType, weight: float = AVOIDANCE_WEIGHT
) -> np.ndarray:
    """Bearings (n,) that head for the goal bearings, around the obstacles the proximity ring sees."""
    goal = np.ascontiguousarray(np.broadcast_to(np.asarray(goal_bearing, float), (len(obs.proximity),)))
    return _goal_with_avoidance(goal, obs.proximity, robot.ir_dir, robot.proximity_range, float(weight))


@_jit
def steer_one(bearing: float, speed: float, turn_in_place: float) -> tuple[float, float]:
    """Track speeds (left, right) that head for ``bearing`` (rad, robot frame): turn on the spot
    when it is more than ``turn_in_place`` off, else drive forward steering proportionally."""
    bearing = wrap_one(bearing)
    if abs(bearing) > turn_in_place:
        turn = speed if bearing > 0 else (-speed if bearing < 0 else 0.0)
        return -turn, turn
    gain = min(max(bearing / (math.pi / 2), -1.0), 1.0)
    return min(speed * (1.0 - gain), speed), min(speed * (1.0 + gain), speed)


@_jit
def _steer(bearing, speed, turn_in_place):
    left = np.empty(len(bearing))
    right = np.empty(len(bearing))
    for i in range(len(bearing)):
        left[i], right[i] = steer_one(bearing[i], speed[i], turn_in_place)
    return left, right


def steer(
    bearing: np.ndarray, speed: float | np.ndarray, turn_in_place: float = TURN_IN_PLACE
) -> tuple[np.ndarray, np.ndarray]:
    """Track speeds (left, right), (n,) each, for bearings (n,); see ``steer_one``."""
    bearing = np.ascontiguousarray(bearing, float)
    speed = np.ascontiguousarray(np.broadcast_to(np.asarray(speed, float), bearing.shape))
    return _steer(bearing, speed, float(turn_in_place))
