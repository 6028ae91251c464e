"""Contacts: walls hold robots in, robots do not pass through each other."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from conftest import drive, make_world

from swarm_mj.arena import WALL_PIECE, wall_pieces


@pytest.mark.parametrize("y", [1.0, 0.5], ids=["at a seam", "mid-piece"])
def test_pushing_into_wall_stays_inside(robot_fidelity, y):
    """The east wall of a 2-m arena collides as two 1-m pieces: at their seam (y = 1) the robot
    touches both and stops where it stops against one."""
    robot, fidelity = robot_fidelity
    world = make_world(robot=robot, fidelity=fidelity, size=(2.0, 2.0), poses=[[1.7, y, 0.0]])
    r = world.groups[0].rtype.body_radius
    for _ in range(10):
        drive(world, 0.2, 0.2, 1.0)
        x, y, _ = world.poses()[0]
        assert x + r <= 2.0 + 0.005, f"chassis crossed the east wall: x + r = {x + r:.4f}"
    assert x + r > 2.0 - 0.01  # it did reach the wall


def test_head_on_robots_do_not_overlap(robot_fidelity):
    robot, fidelity = robot_fidelity
    world = make_world(robot=robot, fidelity=fidelity, poses=[[1.5, 2.5, 0.0], [3.5, 2.5, np.pi]])
    r = world.groups[0].rtype.body_radius
    closest = np.inf
    for _ in range(150):
        drive(world, 0.2, 0.2, 0.1)
        p = world.poses()
        closest = min(closest, np.linalg.norm(p[0, :2] - p[1, :2]))
    assert closest >= 2 * r - 0.005, f"robots overlap: centres {closest:.4f} m apart, 2r = {2 * r}"
    assert closest < 2 * r + 0.01  # they met


def test_resting_object_sleeps_and_is_pushed(robot_fidelity):
    """Objects at rest sleep (MuJoCo skips them); a robot driving into one wakes and pushes it."""
    robot, fidelity = robot_fidelity
    arena = {"size": [3.0, 3.0], "sources": [{"pos": [2.0, 1.5], "count": 1, "object": f"{robot}_object"}]}
    world = make_world(robot=robot, fidelity=fidelity, poses=[[1.0, 1.5, 0.0]], arena=arena)
    drive(world, 0.0, 0.0, 3.0)
    tree = world.model.body_treeid[world.objects.body_ids[0]]
    assert world.data.tree_asleep[tree] >= 0, "the resting object should be asleep"
    robot_tree = world.model.body_treeid[world.groups[0].body_ids[0]]
    assert world.data.tree_asleep[robot_tree] < 0, "robots never sleep"
    before = world.object_positions()[0].copy()
    drive(world, 0.2, 0.2, 8.0)
    assert world.object_positions()[0][0] - before[0] > 0.2  # pushed ahead of the robot


def test_wall_pieces_tile_each_wall():
    """Pieces are equal, at most WALL_PIECE long, and cover their wall end to end, whether the
    wall's box is long along its x (any yaw) or its y (the west and east walls)."""
    boxes = [
        ("w", [1.0, 2.0, 0.1], [1.3, 0.025, 0.1], 0.7),
        ("v", [0.0, 1.0, 0.1], [0.025, 1.3, 0.1], 0.0),
        ("short", [0.0, 0.0, 0.1], [0.4, 0.02, 0.1], 0.0),
    ]
    pieces = wall_pieces(boxes)
    assert [p[0] for p in pieces] == ["w.0", "w.1", "w.2", "v.0", "v.1", "v.2", "short"]
    for (name, centre, half, yaw), axis, along in (
        (boxes[0], np.array([np.cos(0.7), np.sin(0.7), 0.0]), 0),
        (boxes[1], np.array([0.0, 1.0, 0.0]), 1),
    ):
        ends = []
        for _, c, h, y in (p for p in pieces if p[0].startswith(f"{name}.")):
            assert y == yaw and h[2] == half[2] and h[1 - along] == half[1 - along]
            assert 2 * h[along] <= WALL_PIECE
            ends += [np.asarray(c) - h[along] * axis, np.asarray(c) + h[along] * axis]
        np.testing.assert_allclose(ends[0], np.asarray(centre) - half[along] * axis, atol=1e-12)
        np.testing.assert_allclose(ends[-1], np.asarray(centre) + half[along] * axis, atol=1e-12)
        for a, b in zip(ends[1:-1:2], ends[2:-1:2], strict=True):  # each piece starts where the last ends
            np.testing.assert_allclose(a, b, atol=1e-12)
    assert pieces[-1] == boxes[2]


def test_walls_are_pieces_in_static_bodies_of_their_own():
    """The world body keeps only the floor: no robot is paired with a wall it is not near."""
    world = make_world(size=(5.0, 3.0), poses=[[1.0, 1.0, 0.0]])
    m = world.model
    world_geoms = range(m.body_geomadr[0], m.body_geomadr[0] + m.body_geomnum[0])
    assert [m.geom_type[g] for g in world_geoms] == [mujoco.mjtGeom.mjGEOM_PLANE]
    walls = [g for g in range(m.ngeom) if m.geom(g).name.startswith("wall_")]
    assert len(walls) == 2 * 6 + 2 * 3  # 5.1 m south/north walls in 6 pieces, 3 m west/east in 3
    for g in walls:
        body = m.geom_bodyid[g]
        assert m.body_geomnum[body] == 1 and m.body_weldid[body] == 0 and m.body_jntnum[body] == 0
        assert 2 * m.geom_size[g, :2].max() <= WALL_PIECE  # along x (south, north) or y (west, east)


def test_touching_cylinders_get_no_deep_contact():
    """Two s-bot chassis upright and touching side by side, as they stood when one tipped over
    in a Brutschy run (seed 3, t = 1453.08 s, full fidelity): at MuJoCo's default CCD tolerance
    (1e-6) the pair got a 67-mm penetration along a wrong normal; at the world's, none."""
    world = make_world(robot="sbot")
    m = world.model
    chassis = m.geom_size[m.geom("sbot_000/chassis").id][:2]
    poses = [  # geom centres and orientations, as the run had them
        ([1.3189423702550178, 0.510751824744967, 0.05492775050646396],
         [0.2284815396692703, -1.2036196777294234e-05, -7.021216868394713e-07, 0.9735482452785774]),
        ([1.4232227512184739, 0.4599382824169581, 0.054927657134274346],
         [0.2770827300001028, 1.1769639730933423e-05, 3.5780008573854783e-06, 0.9608460649783416]),
    ]  # fmt: skip

    def depths(tolerance: float) -> list[float]:
        spec = mujoco.MjSpec()
        spec.option.ccd_tolerance = tolerance
        for pos, quat in poses:
            body = spec.worldbody.add_body(pos=pos, quat=quat)
            body.add_freejoint()
            body.add_geom(type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[*chassis, 0.0])
        model = spec.compile()
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        return [data.contact.dist[k] for k in range(data.ncon)]

    assert min(depths(m.opt.ccd_tolerance)) > -1e-4  # touching: at most a hair's depth
    assert min(depths(1e-6)) < -0.05  # the case still shows MuJoCo's failure at its default
