"""Registries match their modules; every entry runs a few ticks, resets, and is seed-stable
(after VMAS tests/test_vmas.py)."""

from __future__ import annotations

import importlib
import inspect
import pkgutil

import numpy as np
import pytest
from conftest import ROOT, scenario

from swarm_mj import controllers, scenarios
from swarm_mj.config import ConfigError, read_toml, validate
from swarm_mj.control import Controller
from swarm_mj.registry import BUILT_IN, CONTROLLERS, SCENARIOS
from swarm_mj.scenarios.base import Scenario
from swarm_mj.world import World


def _classes_in(package, base: type) -> set[type]:
    """Every subclass of ``base`` defined in the modules of ``package``."""
    found = set()
    for info in pkgutil.iter_modules(package.__path__):
        module = importlib.import_module(f"{package.__name__}.{info.name}")
        for _, obj in inspect.getmembers(module, inspect.isclass):
            if issubclass(obj, base) and obj.__module__ == module.__name__:
                found.add(obj)
    return found


def test_every_controller_class_is_registered():
    defined = _classes_in(controllers, Controller)
    assert len(defined) >= 5, "no controller classes found"
    assert defined == set(CONTROLLERS.values()), "every controller module's class is registered, and only those"
    assert all(e.origin == BUILT_IN for e in CONTROLLERS.entries.values())
    for name, cls in CONTROLLERS.entries.items():
        cls = cls.cls
        assert cls.__doc__, f"controller {name!r} has no docstring"
        assert all(isinstance(v, str) and v for v in cls.REPORTS.values()), f"{name}: REPORTS needs meanings"


def test_every_scenario_class_is_registered():
    defined = _classes_in(scenarios, Scenario) | {Scenario}
    assert defined == set(SCENARIOS.values())


def test_reports_match_declarations():
    """A controller's report holds exactly the names it declares, one value per robot."""
    for name in sorted(CONTROLLERS):
        data = scenario(poses=None, count=3, start_zone="arena", size=(2.0, 2.0))
        data["swarm"][0]["controller"] = name
        world = World(validate(data))
        world.run(0.5)
        report = world.groups[0].controller.report()
        assert set(report) == set(world.groups[0].controller.REPORTS), name
        for key, value in report.items():
            assert np.shape(value) == (3,), (name, key)


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
def test_controller_runs_resets_and_repeats(name):
    def run():
        data = scenario(poses=None, count=3, start_zone="arena", size=(2.0, 2.0))
        data["swarm"][0]["controller"] = name
        world = World(validate(data))
        start = world.poses().copy()
        world.run(2.0)
        return world, start

    a, start = run()
    np.testing.assert_array_equal(a.poses(), run()[0].poses())
    a.reset()
    assert a.ticks == 0 and a.time == 0.0
    np.testing.assert_allclose(a.poses(), start, atol=1e-9)


def test_unknown_controller_param_fails_when_read():
    data = scenario(params={"lefty": 0.1})
    with pytest.raises(ConfigError, match=r"swarm\.0\.params: .*unknown params \['lefty'\]; did you mean 'left'\?"):
        validate(data)


#: One working set-up per scenario kind: (arena, swarm entry, scenario table, metric keys).
KIND_SETUPS = {
    "free": (
        {"size": [2.0, 2.0]},
        {"robot": "footbot", "count": 3, "start_zone": "arena", "controller": "random_walk"},
        {},
        {"robots_holding", "spread"},
    ),
    "khaluf_transport": (
        read_toml(ROOT / "runs" / "khaluf" / "robotic.toml")["arena"],
        {
            "robot": "footbot",
            "count": 3,
            "start_zone": "robot_repository",
            "controller": "khaluf_transport",
            "fidelity": "fast",
        },
        {},
        None,  # delivered_T1.. per task: checked in tests/test_khaluf_scenario.py
    ),
    "partition_foraging": (
        read_toml(ROOT / "runs" / "pini2013" / "base.toml")["arena"],
        {"robot": "footbot", "count": 4, "start_zone": "start", "controller": "task_partition", "fidelity": "fast"},
        {},
        {"objects_delivered", "robots_carrying", "objects_on_floor", "stock"},
    ),
    "harvest_store": (
        {"preset": "brutschy2012-asymmetric"},
        {"robot": "sbot", "count": 6, "start_zone": "nest", "controller": "interface_delay", "fidelity": "fast"},
        {"r_opt": 0.67},
        {"objects_collected", "n_harvest", "n_store", "allocation_ratio", "switches"},
    ),
}


def test_every_scenario_kind_has_a_setup():
    assert set(KIND_SETUPS) == set(SCENARIOS)


@pytest.mark.parametrize("kind", sorted(KIND_SETUPS))
def test_scenario_kinds_run(kind):
    arena, swarm, params, keys = KIND_SETUPS[kind]
    data = {"run": {"control_period": 0.2}, "arena": arena, "swarm": [swarm], "scenario": {"kind": kind, **params}}
    world = World(validate(data))
    world.run(20.0)
    metrics = world.scenario.metrics(world)
    assert keys is None or set(metrics) == keys
    assert all(np.isfinite(v) for v in metrics.values()), metrics
    assert set(world.scenario.final_metrics(world)) >= (keys or set(metrics))
    if kind == "harvest_store":  # every robot reports a task, and storers started in the nest
        assert metrics["n_harvest"] + metrics["n_store"] == swarm["count"]


def test_a_new_fidelity_level_is_one_class(monkeypatch):
    """A level registered in fidelity.LEVELS is usable by name, with its own default step."""
    from swarm_mj import fidelity

    class FineFast(fidelity.Fast):
        name = "fast-fine"
        max_default_dt = 0.005

    monkeypatch.setitem(fidelity.LEVELS, FineFast.name, FineFast())
    data = scenario(fidelity="fast-fine", params={"left": 0.1, "right": 0.1})
    config = validate(data)
    assert config.run.physics_dt == pytest.approx(0.005) and config.run.substeps == 20
    world = World(config)
    world.run(1.0)
    assert world.groups[0].level.name == "fast-fine"
    assert world.poses()[0, 0] == pytest.approx(1.1, abs=0.01)  # 0.1 m/s for 1 s from x = 1.0
