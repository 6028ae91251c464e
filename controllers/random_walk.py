"""Random walk with obstacle avoidance (Pini 2013, Sect. 4.3): straight at cruise speed; with a
probability per control step the robot turns to a new heading drawn uniformly within
+-max_turn of the current one; obstacles seen by the proximity ring push it aside."""

from __future__ import annotations

import numpy as np
from swarm_mj.controllers.behaviours import goal_with_avoidance, random_walk_turns, steer, wrap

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
        p = self.params
        yaw = obs.odometry[:, 2]
        self.heading = random_walk_turns(self.rng, self.heading, p["turn_probability"], np.radians(p["max_turn_deg"]))
        bearing = goal_with_avoidance(wrap(self.heading - yaw), obs, self.robot)
        left, right = steer(bearing, p["speed"])
        return Command(left=left, right=right)
