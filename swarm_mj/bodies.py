"""What the builder attached, as id tables: robot groups and the grippable objects."""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from swarm_mj.actuation import Actuators
from swarm_mj.control import Command, Controller, Observation, RobotType
from swarm_mj.fidelity import Level
from swarm_mj.sensors import GroupSenses


@dataclass
class Group:
    """One swarm entry of the scenario: robots of one type, fidelity level and controller.

    ``robots`` are global robot indices (rows of ``World.poses()``); ``command`` and
    ``last_obs`` are the tick's command and the readings it acted on.
    """

    index: int
    label: str
    rtype: RobotType
    level: Level
    robots: np.ndarray
    names: list[str]
    body_ids: np.ndarray
    qpos_adr: np.ndarray
    dof_adr: np.ndarray
    start_poses: np.ndarray
    controller: Controller
    senses: GroupSenses
    actuators: Actuators
    command: Command | None = None
    last_obs: Observation | None = None

    @property
    def n(self) -> int:
        return len(self.robots)


@dataclass
class Objects:
    """The world's grippable objects. ``home`` are their start positions (sources)."""

    names: list[str]
    kinds: list[str]
    body_ids: np.ndarray
    qpos_adr: np.ndarray
    dof_adr: np.ndarray
    radius: np.ndarray
    height: np.ndarray
    colour: np.ndarray
    home: np.ndarray

    @property
    def n(self) -> int:
        return len(self.names)

    @functools.cached_property
    def xyz_adr(self) -> np.ndarray:
        """(M, 3) qpos addresses of each object's position."""
        return self.qpos_adr[:, None] + np.arange(3)
