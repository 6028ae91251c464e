"""Scenario kinds. ``REGISTRY`` maps the ``[scenario] kind`` of scenario files to classes."""

from __future__ import annotations

from swarm_mj.scenarios.base import Scenario
from swarm_mj.scenarios.harvest_store import HarvestStore

REGISTRY: dict[str, type[Scenario]] = {
    "free": Scenario,
    "harvest_store": HarvestStore,
}


def scenario_class(kind: str) -> type[Scenario]:
    if kind not in REGISTRY:
        raise KeyError(f"unknown scenario kind {kind!r}; allowed: {', '.join(sorted(REGISTRY))}")
    return REGISTRY[kind]
