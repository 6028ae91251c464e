"""Brutschy 2012: the switching rule (Eqs. 1-5), the controller's use of it, and the baselines."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from swarm_mj.controllers.interface_delay import (
    BLACK_BELOW,
    STATES,
    WAIT_S,
    InterfaceDelay,
    cumulative_switch_probability,
    switch_probability,
)

from swarm_mj.config import load_config
from swarm_mj.control import GRIP_NONE, Observation
from swarm_mj.robots import robot_type
from swarm_mj.runner import Sampler, simulate
from swarm_mj.sensors import Blobs
from swarm_mj.world import World

ASYM = "runs/brutschy2012/asymmetric.toml"


def test_switch_probability_hand_computed():
    # d^_ij <= d^_ji: r = d^_ij = 5 s; theta = (40 / 5 - 8) / 1 = 0 -> p = gamma / 2
    assert switch_probability(40.0, 5.0, 10.0, m=8, k=1, gamma=0.01) == pytest.approx(0.005)
    # d^_ij > d^_ji: r = 10 * 10 / 5 = 20 s; theta = (40 / 20 - 8) = -6 -> p = 0.01 / (1 + e^6)
    assert switch_probability(40.0, 10.0, 5.0, m=8, k=1, gamma=0.01) == pytest.approx(0.01 / (1 + np.exp(6)))
    # steepness: theta = (60 / 5 - 8) / 2 = 2
    assert switch_probability(60.0, 5.0, 10.0, m=8, k=2, gamma=0.01) == pytest.approx(0.01 / (1 + np.exp(-2)))
    # vectorised, and bounded by gamma
    p = switch_probability(np.array([0.0, 1e4]), np.array([5.0, 5.0]), np.array([5.0, 5.0]), 8, 1, 0.01)
    assert p[0] == pytest.approx(0.01 / (1 + np.exp(8))) and p[1] == pytest.approx(0.01)


def _waiting_obs(n: int, t: float, dt: float) -> Observation:
    rt = robot_type("sbot")
    k = 16
    return Observation(
        t=t,
        dt=dt,
        holding=np.zeros(n, bool),
        grip_result=np.full(n, GRIP_NONE, np.int8),
        odometry=np.zeros((n, 3)),
        proximity=np.full((n, rt.n_proximity), rt.proximity_range),
        light=np.zeros((n, rt.n_proximity)),
        ground=np.full((n, rt.n_ground), BLACK_BELOW / 10),
        blobs=Blobs(np.full((n, k), np.inf), np.zeros((n, k)), np.zeros((n, k, 3)), np.zeros((n, k), bool)),
    )


def test_controller_switching_follows_eq_1():
    """Storers waiting in the interface with no harvester in sight: the fraction that has
    switched after q cycles matches Eq. 1's cumulative probability (Monte-Carlo, 20000 robots)."""
    n, dt = 20000, 0.2
    ctrl = InterfaceDelay(n, robot_type("sbot"), {"m": 8, "k": 1, "delay_init": [5.0, 5.0]}, np.random.default_rng(11))
    ctrl.state[:] = WAIT_S
    switched_at = np.full(n, -1)
    for q in range(1, 301):  # 60 s
        ctrl.step(_waiting_obs(n, q * dt, dt))
        newly = (switched_at < 0) & (ctrl.state == STATES.index("switching"))
        switched_at[newly] = q
    for cycles in (100, 200, 300):
        expected = cumulative_switch_probability(cycles, 1 / dt, 5.0, 5.0, 8, 1, 0.01)
        measured = np.mean((switched_at > 0) & (switched_at <= cycles))
        sd = np.sqrt(expected * (1 - expected) / n)
        assert abs(measured - expected) < 4 * sd + 1e-3, (cycles, measured, expected)
    assert 0.2 < np.mean(switched_at > 0) < 0.95  # the test exercises the S-curve


def _run(overrides: list[str]) -> tuple[World, pd.DataFrame]:
    config = load_config(ASYM, overrides)
    world = World(config)
    sampler = Sampler(world)
    simulate(world, sampler)
    return world, sampler.metrics_frame()


@pytest.mark.slow
def test_too_many_storers_end_with_fewer():
    world, metrics = _run(["run.duration=600", "swarm.0.params.n_store=16"])
    assert metrics.n_store.iloc[0] == 16
    assert metrics.n_store.iloc[-1] <= 13
    assert metrics.objects_collected.iloc[-1] > 10


@pytest.mark.slow
def test_fixed_allocation_never_switches():
    world, metrics = _run(["run.duration=600", "swarm.0.controller=fixed_allocation", "swarm.0.params.n_store=12"])
    assert (metrics.n_store == 12).all() and metrics.switches.iloc[-1] == 0
    assert metrics.objects_collected.iloc[-1] > 10
    assert any(e["kind"] == "transfer" for e in world.events)


@pytest.mark.slow
def test_single_group_never_transfers():
    world, metrics = _run(["run.duration=600", "swarm.0.controller=single_group"])
    kinds = {e["kind"] for e in world.events}
    assert "transfer" not in kinds and "store" in kinds
    assert metrics.objects_collected.iloc[-1] > 5


@pytest.mark.slow
def test_physical_objects_are_harvested_handed_over_and_stored():
    config = load_config("runs/brutschy2012/physical.toml", ["run.duration=600"])
    world = World(config)
    sampler = Sampler(world)
    simulate(world, sampler)
    kinds = pd.Series([e["kind"] for e in world.events]).value_counts()
    assert kinds.get("grip", 0) >= 3 and kinds.get("hand-over", 0) >= 2 and kinds.get("store", 0) >= 2, kinds
    assert world.scenario.collected == kinds["store"]
    # every object is somewhere sensible: in a gripper, in the arena, or waiting to go back
    pos = world.object_positions()
    inside = (pos[:, 0] >= 0) & (pos[:, 0] <= 4.5) & (pos[:, 1] >= 0) & (pos[:, 1] <= 2.0)
    assert np.all(inside | np.isin(np.arange(world.objects.n), world.scenario.returning))
