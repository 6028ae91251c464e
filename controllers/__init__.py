"""Robot behaviour. ``REGISTRY`` maps the names used in scenario files to controller classes."""

from __future__ import annotations

from controllers.constant import Constant
from controllers.interface_delay import InterfaceDelay
from controllers.random_walk import RandomWalk
from swarm_mj.control import Controller


def _variant(name: str, mode: str) -> type[Controller]:
    """InterfaceDelay with its ``mode`` fixed (the registry name says which variant)."""

    class Variant(InterfaceDelay):
        PARAMS = {**InterfaceDelay.PARAMS, "mode": mode}

    Variant.__name__ = Variant.__qualname__ = name
    Variant.__doc__ = f"The interface-delay controller with mode = {mode!r} (a Brutschy 2012 baseline)."
    return Variant


REGISTRY: dict[str, type[Controller]] = {
    "constant": Constant,
    "interface_delay": InterfaceDelay,
    "fixed_allocation": _variant("FixedAllocation", "fixed"),
    "single_group": _variant("SingleGroup", "single"),
    "random_walk": RandomWalk,
}

