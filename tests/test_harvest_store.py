"""The Brutschy 2012 harvest/store scenario on its own: robots at chosen poses, commands given
directly, and a scripted controller that reports the tasks a test sets."""

from __future__ import annotations

import numpy as np
import pytest

from swarm_mj.arena import brutschy2012
from swarm_mj.config import validate
from swarm_mj.control import GRIP_NONE, GRIP_NOTHING_IN_REACH, GRIP_OK, Command, Controller
from swarm_mj.scenarios.harvest_store import mean_absolute_error
from swarm_mj.world import World


class Scripted(Controller):
    """Stands still and reports the ``task`` the test writes (no delays)."""

    REPORTS = {"task": "0 harvest, 1 store", "last_delay": "s, nan: none"}

    def __init__(self, n, robot, params, rng):
        super().__init__(n, robot, params, rng)
        self.task = np.zeros(n, dtype=np.int8)
        self.last_delay = np.full(n, np.nan)

    def step(self, obs):
        return Command.stop(self.n)

    def report(self):
        return {"task": self.task, "last_delay": self.last_delay}


def harvest_world(poses, tasks=None, arena=None, **params) -> World:
    """s-bots at ``poses`` in the asymmetric arena (interface 1.25-1.75 m), a scripted controller."""
    data = {
        "run": {"control_period": 0.2, "sample_period": 1.0},
        "arena": arena or {"preset": "brutschy2012-asymmetric"},
        "swarm": [{"robot": "sbot", "count": len(poses), "fidelity": "fast", "start_poses": poses}],
        "scenario": {"kind": "harvest_store", **params},
    }
    world = World(validate(data))
    g = world.groups[0]
    g.controller = Scripted(g.n, g.rtype, {}, np.random.default_rng(0))
    g.controller.task[:] = tasks if tasks is not None else 0
    world.reset()  # the scenario reads the scripted tasks from the start
    return world


def grip(world: World, rows, seconds: float = 0.2) -> np.ndarray:
    """Robots ``rows`` ask to grip every tick for ``seconds``; the last grip results."""
    g = world.groups[0]
    mask = np.zeros(g.n, bool)
    mask[list(rows)] = True
    for _ in range(round(seconds / world.control_period)):
        world.actuate(g, Command(left=np.zeros(g.n), right=np.zeros(g.n), grip=mask))
        world.advance()
    return g.actuators.grip_result.copy()


def test_a_transfer_takes_transfer_time():
    world = harvest_world([[1.5, 1.0, 0.0], [1.5, 0.88, 1.57]], tasks=[0, 1])
    scen = world.scenario
    scen.abstract_holding[0] = True
    result = grip(world, [1])
    assert result[1] == GRIP_NONE and 1 in scen.pending  # started, not done
    result = grip(world, [1], seconds=1.6)  # t = 1.8 s < transfer_time = 2 s
    assert result[1] == GRIP_NONE and scen.abstract_holding[0]
    result = grip(world, [1], seconds=0.4)
    assert result[1] == GRIP_OK
    assert not scen.abstract_holding[0] and scen.abstract_holding[1]
    assert [e["kind"] for e in world.events] == ["transfer"]
    assert world.events[0]["detail"] == "from sbot_000"


def test_no_transfer_from_a_moving_robot_or_outside_the_interface():
    world = harvest_world([[1.5, 1.0, 0.0], [1.5, 0.88, 1.57]], tasks=[0, 1])
    world.scenario.abstract_holding[0] = True
    g = world.groups[0]
    world.actuate(g, Command(left=np.array([0.05, 0.0]), right=np.array([0.05, 0.0])))  # the giver moves
    world.advance()
    assert grip(world, [1])[1] == GRIP_NOTHING_IN_REACH
    far = harvest_world([[0.8, 1.0, 0.0], [0.8, 0.88, 1.57]], tasks=[0, 1])  # in the harvest area
    far.scenario.abstract_holding[0] = True
    assert grip(far, [1])[1] == GRIP_NOTHING_IN_REACH


def test_a_storer_that_stops_mid_transfer_frees_the_harvester():
    """Issue 12: a storer that switches to harvesting while its transfer is pending (and so
    stops gripping) no longer keeps the harvester reserved: another storer takes the object."""
    world = harvest_world([[1.5, 1.0, 0.0], [1.5, 0.88, 1.57], [1.5, 1.12, -1.57]], tasks=[0, 1, 1])
    world.scenario.abstract_holding[0] = True
    assert grip(world, [1])[1] == GRIP_NONE  # storer 1 starts a transfer ...
    world.groups[0].controller.task[1] = 0  # ... switches to harvesting and stops asking
    assert grip(world, [2])[2] == GRIP_NONE and world.scenario.pending == {2: (0, pytest.approx(2.2))}
    result = grip(world, [2], seconds=2.0)  # storer 2 asks for the same object: 2 s later it has it
    assert result[2] == GRIP_OK and world.scenario.abstract_holding[2] and not world.scenario.abstract_holding[1]
    kinds = [(e["robot"], e["kind"], e["detail"]) for e in world.events]
    assert kinds == [
        ("sbot_001", "transfer cancelled", "from sbot_000: the taker switched to harvest"),
        ("sbot_002", "transfer", "from sbot_000"),
    ]


def test_a_storer_that_stops_gripping_frees_the_harvester():
    """A storer that still reports storing but stops gripping for longer than transfer_grace
    (1 s) leaves its transfer: another storer can then start one; the first, asking again, does
    not get the object."""
    world = harvest_world([[1.5, 1.0, 0.0], [1.5, 0.88, 1.57], [1.5, 1.12, -1.57]], tasks=[0, 1, 1])
    scen = world.scenario
    assert scen.params["transfer_grace"] == 1.0
    assert grip(world, [1])[1] == GRIP_NOTHING_IN_REACH  # t = 0: nobody holds anything yet
    scen.abstract_holding[0] = True
    assert grip(world, [1], seconds=1.0)[1] == GRIP_NONE and 1 in scen.pending  # t = 0.2 .. 1.0 s
    # storer 1 stops gripping; storer 2 asks: the harvester stays reserved for 1 s more ...
    assert grip(world, [2], seconds=1.2)[2] == GRIP_NOTHING_IN_REACH  # t = 1.2 .. 2.2 s
    assert grip(world, [2])[2] == GRIP_NONE  # ... at t = 2.4 s storer 1's transfer is cancelled
    assert set(scen.pending) == {2}
    assert grip(world, [1, 2], seconds=1.8)[2] == GRIP_NONE  # t = 4.2 s < 2.4 + 2
    result = grip(world, [1, 2])  # t = 4.4 s: storer 2's transfer completes
    assert result[2] == GRIP_OK and result[1] == GRIP_NOTHING_IN_REACH and scen.abstract_holding[2]
    assert [e["detail"] for e in world.events if e["kind"] == "transfer cancelled"] == [
        "from sbot_000: the taker stopped gripping"
    ]


def test_a_gap_in_gripping_within_the_grace_keeps_the_transfer():
    world = harvest_world([[1.5, 1.0, 0.0], [1.5, 0.88, 1.57]], tasks=[0, 1])
    scen = world.scenario
    scen.abstract_holding[0] = True
    assert grip(world, [1])[1] == GRIP_NONE  # t = 0: started, done at 2 s
    grip(world, [], seconds=1.0)  # t = 0.2 .. 1.0 s: it does not grip
    assert grip(world, [1], seconds=0.8)[1] == GRIP_NONE and 1 in scen.pending  # t = 1.2 .. 1.8 s
    assert grip(world, [1])[1] == GRIP_OK  # t = 2 s, as if it had gripped throughout
    assert not any(e["kind"] == "transfer cancelled" for e in world.events)


def test_a_pending_transfer_is_cancelled_between_ticks():
    """The scenario also drops a transfer its taker left when nobody else asks (before_step):
    a taker that stopped gripping for longer than transfer_grace, and one out of reach."""
    world = harvest_world([[1.5, 1.0, 0.0], [1.5, 0.88, 1.57]], tasks=[0, 1])
    scen = world.scenario
    scen.abstract_holding[0] = True
    assert grip(world, [1])[1] == GRIP_NONE and 1 in scen.pending  # at tick 0
    for _ in range(6):  # ticks 1 .. 6: the scripted controller stands still and does not grip
        world.tick()
    assert 1 in scen.pending  # no grip for the last tick and 1 s
    world.tick()
    assert 1 not in scen.pending  # cancelled at tick 7's start, nobody else asking
    assert grip(world, [1])[1] == GRIP_NONE and 1 in scen.pending  # it starts over
    g = world.groups[0]
    world.set_poses(g, np.array([[1.5, 0.6, 1.57]]), rows=[1])  # 0.4 m away
    world.shapes_changed()
    scen.before_step(world)
    assert scen.pending == {} and scen.abstract_holding[0]
    assert [e["detail"] for e in world.events if e["kind"] == "transfer cancelled"] == [
        "from sbot_000: the taker stopped gripping",
        "from sbot_000: out of reach",
    ]


def test_no_transfer_from_a_robot_that_reports_storing():
    """A harvester that switched to storing while it holds its object gives it to nobody: a
    pending transfer from it is cancelled and no new one starts."""
    world = harvest_world([[1.5, 1.0, 0.0], [1.5, 0.88, 1.57]], tasks=[0, 1])
    scen = world.scenario
    scen.abstract_holding[0] = True
    assert grip(world, [1])[1] == GRIP_NONE
    world.groups[0].controller.task[0] = 1  # the giver switches to storing
    assert grip(world, [1], seconds=2.4)[1] == GRIP_NOTHING_IN_REACH
    assert scen.pending == {} and scen.abstract_holding[0] and not scen.abstract_holding[1]
    assert [e["detail"] for e in world.events if e["kind"] == "transfer cancelled"] == [
        "from sbot_000: the giver switched to store"
    ]


def test_stored_physical_objects_return_to_the_source_when_there_is_room():
    arena = {
        "preset": "brutschy2012-asymmetric",
        "sources": [{"name": "objects", "pos": [0.15, 1.0], "count": 1, "object": "sbot_object"}],
    }
    world = harvest_world([[4.35, 1.0, 0.0], [0.6, 1.0, 0.0]], tasks=[1, 0], arena=arena, objects="physical")
    g = world.groups[0]
    home = world.objects.home[0]
    # the object in front of the storer in the nest: it grips, then releases it there
    world.move_object(0, (4.35 + 0.058 + 0.03 + 0.01, 1.0))
    world.advance()  # the grippers see bodies where the physics last put them
    assert grip(world, [0])[0] == GRIP_OK
    world.actuate(g, Command(left=np.zeros(2), right=np.zeros(2), release=np.array([True, False])))
    assert world.scenario.collected == 1 and world.scenario.returning == [0]
    assert world.object_positions()[0, 0] < 0  # stored: out of the arena
    # a robot stands on the object's home: it stays out until the place is free
    world.set_poses(g, np.array([[*home, 0.0]]), rows=[1])
    world.shapes_changed()
    world.tick()
    assert world.object_positions()[0, 0] < 0
    world.set_poses(g, np.array([[0.8, 1.0, 0.0]]), rows=[1])
    world.shapes_changed()
    world.tick()
    np.testing.assert_allclose(world.object_positions()[0, :2], home, atol=1e-3)
    assert world.scenario.returning == []
    kinds = [e["kind"] for e in world.events]
    assert kinds == ["grip", "drop", "store"]


def test_the_interface_moves_once_at_its_time():
    world = harvest_world([[4.3, 1.0, 0.0]], tasks=[1], arena={"preset": "brutschy2012-symmetric"},
                          interface_move_time=1.0, interface_move_to=1.5)  # fmt: skip
    before = world.layout.zone("interface").rect
    world.run(0.8)
    assert world.layout.zone("interface").rect == before and not world.layout_changes
    world.run(0.4)
    assert world.layout.zone("interface").rect == brutschy2012(1.5).zone("interface").rect
    assert [t for t, _ in world.layout_changes] == [pytest.approx(1.0)]
    world.run(2.0)
    assert len(world.layout_changes) == 1
    assert [e["kind"] for e in world.events] == ["interface moved"]
    # the ground sensors read the moved interface: black at x = 1.5 m now
    world.set_poses(world.groups[0], np.array([[1.5, 1.0, 0.0]]))
    world.shapes_changed()
    assert world.observe(world.groups[0]).ground.max() < 0.1


def test_mae_and_switch_windows_from_the_reported_tasks():
    world = harvest_world([[4.3, 0.3, 0.0], [4.3, 1.0, 0.0], [4.3, 1.7, 0.0]], tasks=[1, 1, 0],
                          switch_window=2.0, ratio_period=1.0, r_opt=0.5)  # fmt: skip
    ctrl = world.groups[0].controller
    world.run(1.0)
    ctrl.task[2] = 1  # R: 2/3 -> 1 at t = 1 s (one switch)
    world.run(2.0)
    ctrl.task[0] = 0  # R: 1 -> 2/3 at t = 3 s (one switch)
    world.run(2.0)
    final = world.scenario.final_metrics(world)
    ratios = np.array([r for _, r in world.scenario.ratios])
    assert len(ratios) == 6  # t = 0 .. 5 s, every ratio_period
    assert final["mae"] == pytest.approx(mean_absolute_error(ratios, 0.5))
    assert final["mae"] == pytest.approx(np.mean(np.abs(ratios - 0.5)))
    assert final["switches_total"] == 2
    assert final["switches_per_window"] == [1, 1, 0]  # windows [0, 2), [2, 4), [4, 6) s
    assert [e["kind"] for e in world.events] == ["task switch", "task switch"]
    assert final["allocation_ratio_final"] == pytest.approx(2 / 3)


def test_mean_absolute_error_by_hand():
    """Brutschy 2012, Eq. 6 on hand-made series."""
    assert mean_absolute_error(np.array([0.5, 0.7, 0.6]), 0.6) == pytest.approx((0.1 + 0.1 + 0.0) / 3)
    # N = 18: R_t = 12/18, 18/18, 9/18, 12/18 against R_opt = 0.67
    ratios = np.array([12, 18, 9, 12]) / 18
    assert mean_absolute_error(ratios, 0.67) == pytest.approx((0.00333333 + 0.33 + 0.17 + 0.00333333) / 4)
    # one R_opt per sample (the interface moves between the second and the third sample)
    assert mean_absolute_error(np.array([0.5, 0.6, 0.6, 0.7]), np.array([0.5, 0.5, 0.7, 0.7])) == pytest.approx(0.2 / 4)
    assert np.isnan(mean_absolute_error(np.array([]), 0.6))


def test_mae_before_and_after_the_interface_moves_by_hand():
    """Fig. 13's MAE: R sampled every second, R_opt 0.5 before the move at 2.5 s, 1.0 after it."""
    world = harvest_world([[4.3, 0.3, 0.0], [4.3, 1.0, 0.0], [4.3, 1.7, 0.0]], tasks=[1, 1, 0],
                          arena={"preset": "brutschy2012-symmetric"}, ratio_period=1.0, r_opt=0.5,
                          interface_move_time=2.5, interface_move_to=1.5, r_opt_after=1.0)  # fmt: skip
    world.run(3.6)
    world.groups[0].controller.task[2] = 1  # R: 2/3 -> 1 at t = 3.6 s
    world.run(1.6)
    final = world.scenario.final_metrics(world)
    t, ratios = np.array(world.scenario.ratios).T
    np.testing.assert_allclose(t, [0.2, 1.0, 2.0, 3.0, 4.0, 5.0], atol=1e-6)
    np.testing.assert_allclose(ratios, [2 / 3, 2 / 3, 2 / 3, 2 / 3, 1.0, 1.0])
    assert final["mae_before"] == pytest.approx(1 / 6)  # |2/3 - 1/2| at 0.2, 1 and 2 s
    assert final["mae_after"] == pytest.approx((1 / 3 + 0 + 0) / 3)  # |2/3 - 1| at 3 s, then 0
    assert final["mae"] == pytest.approx((3 / 6 + 1 / 3) / 6)
    assert final["allocation_ratio_before_move"] == pytest.approx(2 / 3)


def test_unknown_objects_mode_fails_when_read():
    with pytest.raises(ValueError, match="objects = 'virtual': allowed abstract, physical"):
        harvest_world([[4.3, 1.0, 0.0]], objects="virtual")
    with pytest.raises(ValueError, match="transfer_grace = -1.0: must be >= 0 s"):
        harvest_world([[4.3, 1.0, 0.0]], transfer_grace=-1.0)
