"""Contacts: walls hold robots in, robots do not pass through each other."""

from __future__ import annotations

import numpy as np
from conftest import drive, make_world


def test_pushing_into_wall_stays_inside(robot_fidelity):
    robot, fidelity = robot_fidelity
    world = make_world(robot=robot, fidelity=fidelity, size=(2.0, 2.0), poses=[[1.7, 1.0, 0.0]])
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
