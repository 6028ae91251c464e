"""Khaluf & Rammig's robotic scenario (runs/khaluf/robotic.toml): a task stops at its deadline
(light off, its floor marks black, no more deliveries counted), and a robot the plan does not
need stays in its bay of the robot repository."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from swarm_mj.controllers.khaluf_transport import GREY_CLOSED, bay_poses

from swarm_mj.config import load_config
from swarm_mj.world import World

ROBOTIC = Path(__file__).resolve().parent.parent / "runs" / "khaluf" / "robotic.toml"


def _world(*overrides: str) -> World:
    return World(load_config(ROBOTIC, ["swarm.0.count=2", *overrides]))


def test_task_deactivates_at_its_deadline():
    world = _world("scenario.deadlines=[2.0, 5000.0, 9000.0]")
    sc = world.scenario
    world.run(1.5)
    assert sc.active.all() and world.senses.light_intensity[0] > 0
    world.run(1.0)  # past T1's deadline (2 s)
    assert not sc.active[0] and sc.active[1] and sc.active[2]
    assert 2.0 <= sc.ended_at[0] < 2.2
    assert world.senses.light_intensity[0] == 0.0 and world.senses.light_intensity[1] > 0
    assert world.layout.zone("production_1").grey == GREY_CLOSED
    assert world.layout.zone("repository_1").grey == GREY_CLOSED
    assert world.layout.zone("production_2").grey == 0.5
    assert sc.metrics(world)["active_T1"] == 0.0
    assert any(e["kind"] == "task ended" and "T1 (deadline)" in e["detail"] for e in world.events)
    # an object released in the closed production area is not counted
    zone = world.layout.zone("production_1").rect
    obj = int(np.flatnonzero(sc.obj_task == 0)[0])
    world.move_object(obj, ((zone[0] + zone[2]) / 2, (zone[1] + zone[3]) / 2))
    world.grippers._attach(0, obj)
    sc.release(world, world.groups[0], np.array([0]))
    assert sc.delivered[0] == 0
    # the robot senses the closed production area as black under its ground sensors
    world.set_poses(world.groups[0], np.array([[(zone[0] + zone[2]) / 2, (zone[1] + zone[3]) / 2, 0.0]]), [0])
    world.shapes_changed()
    assert world.observe(world.groups[0]).ground[0].max() < 0.125


def test_delivery_counts_while_active():
    world = _world()
    sc = world.scenario
    zone = world.layout.zone("production_2").rect
    obj = int(np.flatnonzero(sc.obj_task == 1)[0])
    world.move_object(obj, ((zone[0] + zone[2]) / 2, (zone[1] + zone[3]) / 2))
    world.grippers._attach(1, obj)
    sc.release(world, world.groups[0], np.array([1]))
    assert sc.delivered.tolist() == [0, 1, 0]


def test_robot_not_needed_stays_in_the_repository():
    # robot 0..1: the plan needs nobody on any task in any period
    world = _world("swarm.0.params.allocation=[[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]")
    start = world.poses()
    assert np.allclose(start[:, :2], bay_poses(2)[:, :2])
    world.run(20.0)
    assert np.all(world.reported("task", 9) == -1)
    assert np.linalg.norm(world.poses()[:, :2] - start[:, :2], axis=1).max() < 0.02
    assert world.scenario.metrics(world)["robots_waiting"] == 2.0
    # the same robots with a task leave their bays
    world = _world("swarm.0.params.allocation=[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]")
    world.run(20.0)
    assert np.all(world.reported("task", 9) == 0)
    assert np.linalg.norm(world.poses()[:, :2] - start[:, :2], axis=1).min() > 0.5


def test_robots_sharing_a_loop_take_turns_at_the_object_repository():
    # four robots on T1's loop (12 m) meet at the object repository's mouth and in the production
    # area at every trip: the repository's traffic rule (one robot in it at a time, the next one
    # waiting on its threshold) keeps them from pushing each other, so the odometry that guides
    # the U-turns stays right (its map pose within 0.2 m of the truth) and each robot delivers
    # three objects in 900 s (one trip alone: about 220 s, the first from the bay)
    world = _world(
        "swarm.0.count=4",
        "swarm.0.params.only_task=0",
        "scenario.deadlines=[1e9, 1e9, 1e9]",
        "scenario.sizes=[1000, 1000, 1000]",
    )
    group, ctrl = world.groups[0], world.groups[0].controller
    worst = 0.0
    for _ in range(round(900.0 / world.control_period)):
        world.tick()
        estimate = ctrl._pose(group.last_obs.odometry)[:, :2]
        worst = max(worst, float(np.linalg.norm(estimate - world.group_poses(group)[:, :2], axis=1).max()))
    per_robot = {}
    for e in world.events:
        if e["kind"] == "delivery":
            per_robot[e["robot"]] = per_robot.get(e["robot"], 0) + 1
    assert worst < 0.2
    assert len(per_robot) == 4 and min(per_robot.values()) >= 3, per_robot
