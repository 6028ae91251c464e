"""Registries match their modules; every entry runs a few ticks, resets, and is seed-stable
(after VMAS tests/test_vmas.py)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import scenario

import controllers
from swarm_mj.config import validate
from swarm_mj.scenarios import REGISTRY as SCENARIOS
from swarm_mj.world import World


@pytest.mark.parametrize("name", sorted(controllers.REGISTRY))
def test_controller_runs_resets_and_repeats(name):
    def run():
        data = scenario(poses=None, count=3, start_zone="arena", size=(2.0, 2.0))
        data["swarm"][0]["controller"] = name
        world = World(validate(data))
        world.run(2.0)
        return world

    a = run()
    np.testing.assert_array_equal(a.poses(), run().poses())
    a.reset()
    assert a.ticks == 0 and a.time == 0.0


def test_unknown_controller_param():
    data = scenario(params={"lefty": 0.1})
    with pytest.raises(ValueError, match=r"unknown params \['lefty'\] \(allowed: left, right\)"):
        World(validate(data))


@pytest.mark.parametrize("kind", sorted(SCENARIOS))
def test_scenario_kinds_run(kind):
    data = scenario()
    data["scenario"] = {"kind": kind}
    World(validate(data)).run(1.0)
