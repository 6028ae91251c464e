"""Scenario logic: the environment's side of an experiment (ARGoS loop functions).

A scenario spawns and replenishes objects, decides that an object reached the nest or that a
task's deadline passed, keeps the metrics and says when the experiment ends. It never decides
for a robot. Every phase takes the world and nothing else. Of a controller it reads only the
values the controller declares in ``REPORTS`` (``World.reported``).

Holding is the scenario's: ``holding`` says what each robot holds (by default, the physical
gripper's object; scenarios with abstract objects keep their own flags). The gripper reading
a controller sees, the trajectories' ``carrying`` column and the drift resampling at a grip all
come from it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from swarm_mj.control import GRIP_NOTHING_IN_REACH, GRIP_OK, check_known_keys

if TYPE_CHECKING:
    from swarm_mj.bodies import Group
    from swarm_mj.world import World


class Scenario:
    """Base scenario ("free"): nothing happens; metrics say how many robots hold an object and how
    spread out the swarm is.

    Subclasses set ``PARAMS`` (the accepted parameters and their defaults, described in a
    ``Params:`` docstring section) and override the phases they need.
    """

    PARAMS: dict[str, Any] = {}

    @classmethod
    def check_params(cls, params: dict[str, Any]) -> dict[str, Any]:
        """The full parameters (defaults filled in); ValueError on an unknown key or a bad value.
        Runs when the scenario file is read. Subclasses add their value checks."""
        check_known_keys(params, cls.PARAMS, f"scenario {cls.__name__}")
        return {**cls.PARAMS, **params}

    def __init__(self, params: dict[str, Any]):
        self.params = self.check_params(params)

    def initialize_episode(self, world: World) -> None:
        """Called once after the world is reset, before the first tick."""

    def before_step(self, world: World) -> None:
        """Called at each control tick before the controllers run."""

    def after_step(self, world: World) -> None:
        """Called at each control tick after the physics advanced one control period."""

    def metrics(self, world: World) -> dict[str, float]:
        """The scenario's metrics now (sampled every sample period into metrics.csv)."""
        xy = world.poses()[:, :2]
        return {
            "robots_holding": float(np.count_nonzero(self.holding(world))),
            "spread": float(np.sqrt(((xy - xy.mean(axis=0)) ** 2).sum(axis=1).mean())),
        }

    def final_metrics(self, world: World) -> dict[str, Any]:
        """The run's result (summary.json ``metrics``); by default the last sample's metrics."""
        return self.metrics(world)

    def holding(self, world: World) -> np.ndarray:
        """(N,) bool: whether each robot holds an object (abstract objects override this)."""
        return world.grippers.held >= 0

    def grip(self, world: World, group: Group, rows: np.ndarray) -> np.ndarray:
        """Robots ``rows`` of ``group`` ask to grip; returns a GRIP_* result per row.

        By default the physical gripper acts; scenarios with abstract objects override this.
        """
        return world.grip_physical(group, rows)

    def release(self, world: World, group: Group, rows: np.ndarray) -> None:
        """Robots ``rows`` of ``group`` open their grippers."""
        world.release_physical(group, rows)

    def is_finished(self, world: World) -> bool:
        return False


def grip_without_handover(world: World, group: Group, rows: np.ndarray) -> np.ndarray:
    """The physical gripper, but an object another robot holds is not taken (no hand-overs):
    a GRIP_* result per row of ``rows``."""
    robots = group.robots[rows]
    target = world.grippers.in_reach(robots)
    holder = world.grippers.holder
    taken = (target >= 0) & (holder[np.maximum(target, 0)] >= 0) & (holder[np.maximum(target, 0)] != robots)
    holding = world.grippers.held[robots] >= 0
    result = np.full(len(rows), GRIP_NOTHING_IN_REACH, dtype=np.int8)
    result[holding] = GRIP_OK
    ask = ~taken & ~holding
    if np.any(ask):
        result[ask] = world.grip_physical(group, rows[ask])
    return result
