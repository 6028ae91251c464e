"""Scenario logic: the environment's side of an experiment (ARGoS loop functions).

A scenario spawns and replenishes objects, decides that an object reached the nest or that a
task's deadline passed, keeps the metrics and says when the experiment ends. It never decides
for a robot. Every phase takes the world and nothing else.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from swarm_mj.world import World


class Scenario:
    """Base scenario: nothing happens, no metrics. ``PARAMS`` lists the accepted parameters."""

    PARAMS: dict[str, Any] = {}

    def __init__(self, params: dict[str, Any]):
        unknown = set(params) - set(self.PARAMS)
        if unknown:
            allowed = ", ".join(sorted(self.PARAMS)) or "none"
            raise ValueError(f"scenario {type(self).__name__}: unknown keys {sorted(unknown)} (allowed: {allowed})")
        self.params = {**self.PARAMS, **params}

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
            "robots_holding": float(np.count_nonzero(world.grippers.held >= 0)),
            "spread": float(np.sqrt(((xy - xy.mean(axis=0)) ** 2).sum(axis=1).mean())),
        }

    def final_metrics(self, world: World) -> dict[str, Any]:
        """The run's result (summary.json ``metrics``); by default the last sample's metrics."""
        return self.metrics(world)

    def grip(self, world: World, group, rows: np.ndarray) -> np.ndarray:
        """Robots ``rows`` of ``group`` ask to grip; returns a GRIP_* result per row.

        By default the physical gripper acts; scenarios with abstract objects override this.
        """
        return world.grip_physical(group, rows)

    def release(self, world: World, group, rows: np.ndarray) -> None:
        """Robots ``rows`` of ``group`` open their grippers."""
        world.release_physical(group, rows)

    def carrying(self, world: World) -> np.ndarray:
        """(N,) bool: whether each robot carries an object (abstract objects override this)."""
        return world.grippers.held >= 0

    def is_finished(self, world: World) -> bool:
        return False
