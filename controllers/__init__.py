"""Robot behaviour. ``REGISTRY`` maps the names used in scenario files to controller classes."""

from __future__ import annotations

from controllers.constant import Constant
from swarm_mj.control import Controller

REGISTRY: dict[str, type[Controller]] = {
    "constant": Constant,
}


def controller_class(name: str) -> type[Controller]:
    if name not in REGISTRY:
        raise KeyError(f"unknown controller {name!r}; allowed: {', '.join(sorted(REGISTRY))}")
    return REGISTRY[name]
