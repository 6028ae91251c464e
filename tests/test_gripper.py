"""Gripper: grip what is in reach, carry it, drop it where it is, hand it over."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import drive, make_world

from swarm_mj.control import GRIP_NOTHING_IN_REACH, GRIP_OK

OBJECT = {"footbot": "footbot_object", "sbot": "sbot_object"}


def _arena(robot: str, obj_x: float, obj_y: float = 2.5) -> dict:
    return {"size": [5.0, 5.0], "sources": [{"pos": [obj_x, obj_y], "count": 1, "object": OBJECT[robot]}]}


def _front_gap(world, robot_index: int = 0) -> np.ndarray:
    """Held object's position in the robot's frame (x forward, y left), m."""
    x, y, yaw = world.poses()[robot_index]
    ox, oy, _ = world.object_positions()[0]
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([c * (ox - x) + s * (oy - y), -s * (ox - x) + c * (oy - y)])


def test_grip_carry_turn_release(robot_fidelity):
    robot, fidelity = robot_fidelity
    jaw = make_world(robot=robot, fidelity=fidelity).grippers.gripper_local[0, 0]
    world = make_world(
        robot=robot,
        fidelity=fidelity,
        poses=[[1.0, 2.5, 0.0]],
        arena=_arena(robot, 1.0 + jaw + {"footbot": 0.04, "sbot": 0.03}[robot] + 0.015),
    )
    drive(world, 0.0, 0.0, 0.1, grip=np.array([True]))
    assert world.groups[0].actuators.grip_result[0] == GRIP_OK
    drive(world, 0.0, 0.0, 0.5)
    held_at = _front_gap(world)
    # 2 m straight, then 180 degrees on the spot
    drive(world, 0.1, 0.1, 20.0)
    np.testing.assert_allclose(_front_gap(world), held_at, atol=0.01)
    b = world.groups[0].rtype.wheel_separation
    t_half_turn = np.pi / (2 * 0.05 / b)
    drive(world, -0.05, 0.05, t_half_turn * 1.02)
    np.testing.assert_allclose(_front_gap(world), held_at, atol=0.01)
    assert abs(abs(world.poses()[0, 2]) - np.pi) < 0.25
    assert world.object_positions()[0, 0] < world.poses()[0, 0]  # it came round with the robot
    # release, back away: the object stays where it was dropped
    drive(world, 0.0, 0.0, 0.1, release=np.array([True]))
    drive(world, 0.0, 0.0, 1.0)
    dropped = world.object_positions()[0].copy()
    assert dropped[2] < 0.002  # on the floor
    drive(world, -0.1, -0.1, 5.0)
    np.testing.assert_allclose(world.object_positions()[0, :2], dropped[:2], atol=0.005)
    assert not world.grippers.held[0] >= 0


def test_nothing_in_reach(robot_fidelity):
    robot, fidelity = robot_fidelity
    world = make_world(robot=robot, fidelity=fidelity, poses=[[1.0, 2.5, 0.0]], arena=_arena(robot, 1.5))
    drive(world, 0.0, 0.0, 0.1, grip=np.array([True]))
    assert world.groups[0].actuators.grip_result[0] == GRIP_NOTHING_IN_REACH
    # behind the robot is not in reach either
    world = make_world(robot=robot, fidelity=fidelity, poses=[[1.0, 2.5, np.pi]], arena=_arena(robot, 1.12))
    drive(world, 0.0, 0.0, 0.1, grip=np.array([True]))
    assert world.groups[0].actuators.grip_result[0] == GRIP_NOTHING_IN_REACH


@pytest.mark.parametrize(
    "robot,fidelity", [("footbot", "full"), ("footbot", "fast"), ("sbot", "full"), ("sbot", "fast")]
)
def test_hand_over(robot, fidelity):
    probe = make_world(robot=robot, fidelity=fidelity)
    jaw = probe.grippers.gripper_local[0, 0]
    r_obj = {"footbot": 0.04, "sbot": 0.03}[robot]
    ox = 1.0 + jaw + r_obj + 0.002
    # robot B faces robot A across the object, its jaws just in reach of it
    bx = ox + r_obj + jaw + 0.01 + 0.005
    world = make_world(
        robot=robot, fidelity=fidelity, poses=[[1.0, 2.5, 0.0], [bx, 2.5, np.pi]], arena=_arena(robot, ox - 0.01)
    )
    g = world.groups[0]
    drive(world, 0.0, 0.0, 0.1, grip=np.array([True, False]))
    drive(world, 0.0, 0.0, 0.5)
    assert list(world.grippers.held) == [0, -1]
    drive(world, 0.0, 0.0, 0.1, grip=np.array([False, True]))
    assert g.actuators.grip_result[1] == GRIP_OK
    assert list(world.grippers.held) == [-1, 0]
    assert list(world.grippers.holder) == [1]
    # B backs off with it; A stays
    drive(world, np.array([0.0, -0.1]), np.array([0.0, -0.1]), 5.0)
    p = world.poses()
    assert p[1, 0] - bx > 0.45
    assert abs(p[0, 0] - 1.0) < 0.01
    assert np.linalg.norm(world.object_positions()[0, :2] - p[1, :2]) < 0.2


def test_grip_resamples_drift(robot_fidelity):
    """Pini 2013, Algorithm 1: mu is drawn again at every grip."""
    robot, fidelity = robot_fidelity
    probe = make_world(robot=robot, fidelity=fidelity)
    jaw = probe.grippers.gripper_local[0, 0]
    world = make_world(
        robot=robot,
        fidelity=fidelity,
        poses=[[1.0, 2.5, 0.0]],
        drift_sigma=0.0134,
        arena=_arena(robot, 1.0 + jaw + 0.05),
    )
    mu0 = world.groups[0].actuators.mu.copy()
    assert mu0[0] > 0
    drive(world, 0.0, 0.0, 0.1, grip=np.array([True]))
    assert world.groups[0].actuators.grip_result[0] == GRIP_OK
    assert world.groups[0].actuators.mu[0] != mu0[0]
