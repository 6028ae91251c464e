"""One seed, one run: identical positions for the same seed, different for another."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import scenario

from swarm_mj.config import validate
from swarm_mj.world import World


def _run(seed: int, fidelity: str) -> np.ndarray:
    data = scenario(
        robot="footbot",
        fidelity=fidelity,
        poses=None,
        count=8,
        start_zone="arena",
        size=(2.0, 2.0),
        drift_sigma=0.0134,
        params={"left": 0.1, "right": 0.08},
    )
    data["run"]["seed"] = seed
    world = World(validate(data))
    world.run(60.0)
    return world.poses()


@pytest.mark.parametrize("fidelity", ["full", "fast"])
def test_same_seed_same_run(fidelity):
    a, b, c = _run(1, fidelity), _run(1, fidelity), _run(2, fidelity)
    np.testing.assert_array_equal(a, b)
    assert np.abs(a - c).max() > 0.05


def test_streams_are_independent_of_each_other():
    from swarm_mj import seeding

    x = seeding.stream(5, "drift/0").random(3)
    np.testing.assert_array_equal(x, seeding.stream(5, "drift/0").random(3))
    assert not np.array_equal(x, seeding.stream(5, "drift/1").random(3))
    assert not np.array_equal(x, seeding.stream(6, "drift/0").random(3))


def test_a_jammed_placement_begins_again():
    """Random sequential placement can leave no room for the last robots of a crowded zone: 18
    s-bots in the Brutschy adaptivity nest jam at seed 16 (17 placed). The placement begins again
    from an empty zone; the seeds that never jammed draw exactly what they drew before."""
    from conftest import ROOT

    from swarm_mj.config import load_config
    from swarm_mj.placement import PLACEMENT_CLEARANCE

    world = World(load_config(ROOT / "runs" / "brutschy2012" / "adaptivity.toml", ["run.seed=16"]))
    poses, r = world.poses(), world.groups[0].rtype.body_radius
    assert len(poses) == 18
    gaps = np.linalg.norm(poses[:, None, :2] - poses[None, :, :2], axis=2) + np.eye(18) * 9
    assert gaps.min() >= 2 * r + PLACEMENT_CLEARANCE - 1e-9
    x0, y0, x1, y1 = world.layout.zone("nest").rect
    assert np.all((poses[:, 0] >= x0 + r) & (poses[:, 0] <= x1 - r) & (poses[:, 1] >= y0 + r) & (poses[:, 1] <= y1 - r))
