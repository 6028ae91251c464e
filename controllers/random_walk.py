"""Random walk with obstacle avoidance (Pini 2013, Sect. 4.3): straight at cruise speed; with a
probability per control step the robot turns to a new heading drawn uniformly within
+-max_turn of the current one; obstacles seen by the proximity ring push it aside."""

from __future__ import annotations

import numba
import numpy as np
from swarm_mj.controllers.behaviours import (
    AVOIDANCE_WEIGHT,
    TURN_IN_PLACE,
    goal_with_avoidance_one,
    steer_one,
    wrap_one,
)

from swarm_mj.control import Command, Controller, Observation


class RandomWalk(Controller):
    """Random walk with obstacle avoidance (Pini 2013, Sect. 4.3).

    Params:
        speed: cruise speed, m/s (Pini 2013: 0.1).
        turn_probability: chance per control step of a new heading (Pini 2013: 0.05).
        max_turn_deg: the new heading lies within +- this of the current one, degrees (Pini 2013: 115).
    """

    STATES = ("walking",)
    PARAMS = {"speed": 0.1, "turn_probability": 0.05, "max_turn_deg": 115.0}
    SENSES = ("proximity",)

    def reset(self, ids=None) -> None:
        super().reset(ids)
        if not hasattr(self, "heading"):
            self.heading = np.zeros(self.n)  # target heading in the odometry frame
        self.heading[slice(None) if ids is None else ids] = 0.0

    def step(self, obs: Observation) -> Command:
        p, rt = self.params, self.robot
        # per robot whether it turns, then a turn for each (drawn whether it turns or not)
        turn_u, angle_u = self.rng.random(self.n), self.rng.random(self.n)
        left, right = _step(
            self.heading,
            np.ascontiguousarray(obs.odometry[:, 2]),
            turn_u,
            angle_u,
            float(p["turn_probability"]),
            float(np.radians(p["max_turn_deg"])),
            obs.proximity,
            rt.ir_dir,
            float(rt.proximity_range),
            float(p["speed"]),
            TURN_IN_PLACE,
        )
        return Command(left=left, right=right)


@numba.njit(cache=True, nogil=True)
def _step(heading, yaw, turn_u, angle_u, probability, max_turn, proximity, ir_dir, proximity_range, speed, turn_in):
    """One control step of every robot, in place on ``heading`` (the odometry frame): with
    ``probability`` (``turn_u`` < it) a new heading within +-max_turn (U(-max_turn, max_turn) from
    ``angle_u`` as ``Generator.uniform`` makes it), then the track speeds towards it around what
    the proximity ring sees (``behaviours.goal_with_avoidance_one``, ``steer_one``)."""
    n = len(heading)
    left, right = np.empty(n), np.empty(n)
    for i in range(n):
        if turn_u[i] < probability:
            heading[i] = wrap_one(heading[i] + (-max_turn + (max_turn - -max_turn) * angle_u[i]))
        goal = wrap_one(heading[i] - yaw[i])
        bearing = goal_with_avoidance_one(goal, proximity[i], ir_dir, proximity_range, AVOIDANCE_WEIGHT)
        left[i], right[i] = steer_one(bearing, speed, turn_in)
    return left, right
