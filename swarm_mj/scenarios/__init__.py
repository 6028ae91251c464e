"""Scenario kinds. ``REGISTRY`` maps the ``[scenario] kind`` of scenario files to classes."""

from __future__ import annotations

from swarm_mj.scenarios.base import Scenario
from swarm_mj.scenarios.harvest_store import HarvestStore

REGISTRY: dict[str, type[Scenario]] = {
    "free": Scenario,
    "harvest_store": HarvestStore,
}

