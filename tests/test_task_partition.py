"""Pini 2013: the partition equations by hand, the controller's behaviours against geometry and
time, the drift it exists for, and the foraging scenario's source and nest."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import ROOT
from swarm_mj.controllers.task_partition import (
    APPROACH,
    EXPLORE,
    GRIP_WAIT,
    RETURN,
    SEARCH,
    TO_NEST,
    TaskPartition,
    epsilon_greedy,
    partition_count,
    partition_length,
    partition_lengths,
    subtask_cost,
    travelled_index,
    update_cost,
)

from swarm_mj.config import load_config, validate
from swarm_mj.control import GRIP_NONE, Blobs, Command, Observation
from swarm_mj.robots import robot_type
from swarm_mj.scenarios.partition_foraging import PartitionForaging
from swarm_mj.world import World

BASE = ROOT / "runs" / "pini2013" / "base.toml"


# --- Eqs. 1-4 and epsilon-greedy, by hand ---------------------------------------------------------


def test_partition_set_eqs_1_2():
    # D^ = 4 m, Delta = 0.5 m: N = 8, L_i = 0.5 ... 3.5 m (N - 1 values) and L_np
    assert partition_count(4.0, 0.5) == 8
    np.testing.assert_allclose(partition_lengths(4.0, 0.5), [0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5])
    # a hair over a multiple of Delta adds one value; D^ = 0 leaves only L_np
    assert partition_count(4.1, 0.5) == 9
    assert partition_count(0.0, 0.5) == 1
    assert len(partition_lengths(0.0)) == 0
    assert partition_count(0.3, 0.5) == 1  # D^ below Delta: still only L_np


def test_cost_eqs_3_4():
    # C_bar = D^ / L_i (Theta_n + Theta_g) + Theta_rw = 4 / 2 (30 + 10) + 50 = 130 s
    assert subtask_cost(4.0, 2.0, 30.0, 10.0, 50.0) == pytest.approx(130.0)
    # L_np: its length is the distance travelled to the nest (at least Delta), D^ when not known
    assert subtask_cost(4.0, partition_length(0, 4.0), 30.0, 10.0, 0.0) == pytest.approx(40.0)
    assert subtask_cost(4.0, partition_length(0, 4.0, 0.5, 2.0), 30.0, 10.0, 0.0) == pytest.approx(80.0)
    assert partition_length(0, 4.0, 0.5, 0.2) == 0.5 and partition_length(3, 4.0) == 1.5
    # C^_i = (1 - alpha) C^'_i + alpha C_bar = 0.75 * 100 + 0.25 * 130
    assert update_cost(100.0, 130.0, 0.25) == pytest.approx(107.5)
    assert update_cost(100.0, 130.0, 1.0) == pytest.approx(130.0)


def test_epsilon_greedy():
    costs = np.array([5.0, 3.0, 4.0, 0.1])
    assert epsilon_greedy(costs, 3, 0.0, 0.5, 0.9) == 1  # the cheapest of the first three
    assert epsilon_greedy(costs, 4, 0.0, 0.0, 0.9) == 3
    assert epsilon_greedy(costs, 1, 0.0, 0.5, 0.9) == 0  # only L_np known
    # explore (u_explore < epsilon): uniform over the table by u_pick
    assert epsilon_greedy(costs, 3, 0.3, 0.29, 0.7) == 2
    assert epsilon_greedy(costs, 3, 0.3, 0.31, 0.7) == 1
    rng = np.random.default_rng(1)
    picks = [epsilon_greedy(costs, 4, 0.6, rng.random(), rng.random()) for _ in range(4000)]
    share = np.bincount(picks, minlength=4) / len(picks)
    # 1 - eps + eps / 4 = 0.55 for the cheapest, eps / 4 = 0.15 each for the rest
    np.testing.assert_allclose(share, [0.15, 0.15, 0.15, 0.55], atol=0.025)


def test_index_from_the_distance_travelled():
    assert travelled_index(2.1, 4.0, 0.5) == 4  # L = 2.0 m
    assert travelled_index(2.3, 4.0, 0.5) == 5  # the nearest: 2.5 m
    assert travelled_index(3.9, 4.0, 0.5) == 0  # longer than L_7 = 3.5 m: L_np
    assert travelled_index(3.4, 4.0, 0.5) == 7
    assert travelled_index(4.2, 4.2, 0.5) == 0  # the whole D^ (L_8 = 4.0 m is shorter)
    assert travelled_index(0.1, 4.0, 0.5) == 1  # at least L_1
    # reading B (nest_index = "shorter"): the next shorter L_i, the longest not beyond the distance
    assert travelled_index(2.3, 4.0, 0.5, True) == 4  # 2.0 m, not the nearest 2.5 m
    assert travelled_index(2.4, 4.0, 0.5, True) == 4
    assert travelled_index(2.5, 4.0, 0.5, True) == 5  # exactly L_5
    assert travelled_index(3.4, 4.0, 0.5, True) == 6  # 3.0 m (the nearest: 3.5 m)
    assert travelled_index(3.9, 4.0, 0.5, True) == 0  # beyond every L_i: L_np either way
    assert travelled_index(0.1, 4.0, 0.5, True) == 1  # at least L_1


# --- the controller on synthetic readings ---------------------------------------------------------


def _observation(n: int, holding=False, t: float = 0.0) -> Observation:
    rt = robot_type("footbot")
    k = 4
    return Observation(
        t=t,
        dt=0.1,
        holding=np.full(n, holding),
        grip_result=np.full(n, GRIP_NONE, np.int8),
        odometry=np.zeros((n, 3)),
        proximity=np.full((n, rt.n_proximity), rt.proximity_range),
        light=np.zeros((n, rt.n_proximity)),
        ground=np.full((n, rt.n_ground), 0.8),
        blobs=Blobs(np.full((n, k), np.inf), np.zeros((n, k)), np.zeros((n, k, 3)), np.zeros((n, k), bool)),
    )


def _controller(**params) -> TaskPartition:
    return TaskPartition(1, robot_type("footbot"), params, np.random.default_rng(0))


def test_a_grip_updates_the_cost_of_the_last_subtask_and_selects_the_cheapest():
    c = _controller()
    m = c.memory
    m["state"][0], m["has_subtask"][0], m["d_hat"][0], m["n_L"][0], m["sel"][0] = GRIP_WAIT, True, 4.0, 8, 4
    m["theta_n"][0], m["theta_g"][0], m["theta_rw"][0] = 30.0, 10.0, 50.0
    c.cost[0, :8] = [90.0, 200.0, 200.0, 200.0, 100.0, 200.0, 200.0, 200.0]
    c.step(_observation(1, holding=True))
    assert c.cost[0, 4] == pytest.approx(0.75 * 100.0 + 0.25 * 130.0)  # Eqs. 3-4
    assert m["state"][0] == TO_NEST
    assert c.report()["selected_L"][0] == np.inf  # L_np (90) is now the cheapest
    assert m["theta_rw"][0] == 0.0 and m["theta_n"][0] == pytest.approx(0.1)  # a new subtask's clock


def test_the_nest_raises_d_hat_and_new_lengths_join_with_random_costs():
    c = _controller(initial_cost=[0.0, 1.0])
    m = c.memory
    m["state"][0], m["has_subtask"][0], m["sel"][0] = TO_NEST, True, 0
    m["target"][0] = [0.0, 4.2]  # the pick-up point, 4.2 m away
    obs = _observation(1, holding=True)
    obs.ground[:] = 0.0  # the black nest
    cmd = c.step(obs)
    assert cmd.release[0]
    assert m["d_hat"][0] == pytest.approx(4.2)
    assert m["n_L"][0] == 9  # ceil(4.2 / 0.5)
    assert m["state"][0] == RETURN
    assert np.all((c.cost[0, 1:9] >= 0.0) & (c.cost[0, 1:9] < 1.0))
    assert m["sel"][0] == 0  # 4.2 m travelled: L_np, the cost to update at the next grip


def _first_measurement(c: TaskPartition) -> None:
    """Robot 0 of ``c`` grips after an L_np trip of D^ = 4 m to the nest with 8 lengths known and
    none measured yet: C_bar = (30 + 10) + 50 = 90 s (Eq. 4, L_np: the ratio D^ / 4 m is 1)."""
    m = c.memory
    m["state"][0], m["has_subtask"][0], m["d_hat"][0], m["n_L"][0], m["sel"][0] = GRIP_WAIT, True, 4.0, 8, 0
    m["travelled"][0] = 4.0
    m["theta_n"][0], m["theta_g"][0], m["theta_rw"][0] = 30.0, 10.0, 50.0
    c.step(_observation(1, holding=True))


def test_initial_costs_uniform_or_on_the_measured_scale():
    # uniform (today): the other lengths keep their draws in [0, 1) s and L_np moves to 0.25 C_bar
    c = _controller()
    draws = c.cost[0, :8].copy()
    _first_measurement(c)
    np.testing.assert_array_equal(c.cost[0, 1:8], draws[1:])
    assert c.cost[0, 0] == pytest.approx(0.75 * draws[0] + 0.25 * 90.0)
    report = c.report()
    assert report["selected_L"][0] != np.inf  # an unmeasured length is the cheapest ...
    assert report["selected_untried"][0] == 1.0 and report["selected_fewest"][0] == 1.0  # ... so it is chosen
    # known_mean: the first measured cost lifts every unmeasured entry by C_bar (plus its draw)
    c = _controller(initial_cost_mode="known_mean")
    draws = c.cost[0, :8].copy()
    _first_measurement(c)
    np.testing.assert_allclose(c.cost[0, 1:8], 90.0 + draws[1:])
    assert c.cost[0, 0] == pytest.approx(0.75 * (90.0 + draws[0]) + 0.25 * 90.0)
    assert c.updates[0, 0] == 1 and not c.updates[0, 1:].any()
    # ... and a length joining later starts at the mean of the measured costs plus its draw
    m = c.memory
    c.cost[0, 3], c.updates[0, 3] = 130.0, 2
    mean = (c.cost[0, 0] + 130.0) / 2
    m["state"][0], m["sel"][0] = TO_NEST, 0
    m["target"][0] = [0.0, 4.7]  # D^ grows to 4.7 m: 10 entries
    obs = _observation(1, holding=True)
    obs.ground[:] = 0.0
    c.step(obs)
    assert m["n_L"][0] == 10
    assert np.all((c.cost[0, 8:10] >= mean) & (c.cost[0, 8:10] < mean + 1.0))
    with pytest.raises(ValueError, match="initial_cost_mode"):
        TaskPartition.check_params({"initial_cost_mode": "zero"}, 4)


def test_first_measured_replaces_the_draw_then_eq3_averages():
    """initial_cost_mode = "first_measured": an entry's first C_bar replaces its random draw
    (the others keep theirs); its second measurement is averaged in by Eq. 3."""
    c = _controller(initial_cost_mode="first_measured")
    draws = c.cost[0, :8].copy()
    _first_measurement(c)
    assert c.cost[0, 0] == 90.0
    np.testing.assert_array_equal(c.cost[0, 1:8], draws[1:])
    _first_measurement(c)  # the same trip again: Eq. 3 from 90 towards 90
    assert c.cost[0, 0] == pytest.approx(90.0)
    m = c.memory
    m["theta_n"][0], m["theta_g"][0], m["theta_rw"][0] = 30.0, 10.0, 10.0  # C_bar = 50 s
    m["state"][0], m["has_subtask"][0], m["sel"][0] = GRIP_WAIT, True, 0
    c.step(_observation(1, holding=True))
    assert c.cost[0, 0] == pytest.approx(0.75 * 90.0 + 0.25 * 50.0)
    assert c.updates[0, 0] == 3


def test_selection_reports_say_whether_the_choice_explored():
    """selected_untried / selected_fewest flag a cost-based choice of a length never updated, and
    of the length with the fewest updates; a choice of the best-measured length flags neither."""
    c = _controller(initial_cost_mode="first_measured")
    c.updates[0, :8] = [3, 1, 2, 2, 2, 2, 2, 2]
    c.cost[0, :8] = [200.0, 90.0, 80.0, 150.0, 150.0, 150.0, 150.0, 150.0]
    _first_measurement(c)  # L_np's C_bar of 90 s: Eq. 3 leaves it at 172.5; index 2 is cheapest
    report = c.report()
    assert report["selected_L"][0] == 1.0
    assert report["selected_untried"][0] == 0.0 and report["selected_fewest"][0] == 0.0
    c.updates[0, 2] = 1  # now index 2 has as few updates as index 1
    _first_measurement(c)
    assert c.report()["selected_fewest"][0] == 1.0
    fixed = _controller(algorithm="fixed", L=1.5)
    _first_measurement(fixed)
    assert np.isnan(fixed.report()["selected_untried"]).all()  # only cost_based robots choose by cost


def test_a_returning_robot_ignores_objects_until_its_search_unless_told_to_take_them_near_its_target():
    for ignore, expected in [(False, APPROACH), (True, RETURN)]:
        c = _controller(ignore_objects_on_return=ignore)
        m = c.memory
        m["state"][0] = RETURN
        m["target"][0] = [0.3, 0.0]  # 0.3 m ahead: within the search radius
        obs = _observation(1)
        obs.blobs.distance[0, 0], obs.blobs.colour[0, 0], obs.blobs.valid[0, 0] = 0.4, [0.5, 0.5, 0.5], True
        c.step(obs)
        assert m["state"][0] == expected
    # at the target the search starts, and from there on objects count again
    m["target"][0] = [0.05, 0.0]
    c.step(obs)
    assert m["state"][0] == SEARCH
    c.step(obs)
    assert m["state"][0] == APPROACH
    with pytest.raises(ValueError, match="ignore_objects_on_return"):
        TaskPartition.check_params({"ignore_objects_on_return": 1}, 4)


def _reach_nest(c: TaskPartition, d_hat: float, n_L: int, sel: int, distance: float) -> None:
    """Robot 0 of ``c``, carrying with index ``sel`` selected (D^ = ``d_hat``, ``n_L`` entries),
    reaches the nest ``distance`` m from its pick-up point."""
    m = c.memory
    m["state"][0], m["has_subtask"][0], m["d_hat"][0], m["n_L"][0], m["sel"][0] = TO_NEST, True, d_hat, n_L, sel
    m["target"][0] = [0.0, distance]
    obs = _observation(1, holding=True)
    obs.ground[:] = 0.0  # the black nest
    c.step(obs)


def test_the_index_recomputed_at_the_nest_is_the_nearest_or_the_next_shorter_length():
    # L_3 = 1.5 m selected, the nest reached after 1.4 m (D^ = 4 m): the nearest L_i is L_3 itself,
    # the next shorter one L_2 = 1.0 m (reading B)
    for mode, expected in [("nearest", 3), ("shorter", 2)]:
        c = _controller(nest_index=mode)
        m = c.memory
        _reach_nest(c, 4.0, 8, 3, 1.4)
        assert m["state"][0] == RETURN and m["d_hat"][0] == 4.0
        assert m["sel"][0] == expected, mode  # the cost the next grip updates
    with pytest.raises(ValueError, match="nest_index = 'floor': allowed nearest, shorter"):
        TaskPartition.check_params({"nest_index": "floor"}, 4)


def test_a_trip_with_l_np_updates_l_np_with_the_distance_it_travelled():
    """D^ = 4.3 m (table L_np, L_1 ... L_8 = 4.0 m), L_np selected, the nest reached after 3.9 m:
    "own" keeps L_np (index 0) and Eq. 4 scales by D^ / 3.9; "recomputed" (the old reading) credits
    the trip to L_8 = 4.0 m, the nearest L_i, so L_np is never updated by a full trip (the trap)."""
    for mode, index, length in [("own", 0, 3.9), ("recomputed", 8, 4.0)]:
        c = _controller(np_update=mode)
        m = c.memory
        _reach_nest(c, 4.3, 9, 0, 3.9)
        assert m["sel"][0] == index, mode
        assert m["travelled"][0] == pytest.approx(3.9)
        # the next grip: Eq. 4 with the trip's length, then Eq. 3 on the entry the trip updates
        m["state"][0], m["theta_n"][0], m["theta_g"][0], m["theta_rw"][0] = GRIP_WAIT, 100.0, 20.0, 0.0
        before = c.cost[0, index]
        c.step(_observation(1, holding=True))
        c_bar = 4.3 / length * (100.0 + 20.0)
        assert c.cost[0, index] == pytest.approx(0.75 * before + 0.25 * c_bar), mode
    # L_np selected but the object lost on the way: Eq. 4 with D^ (the ratio 1)
    c = _controller()
    m = c.memory
    m["state"][0], m["has_subtask"][0], m["d_hat"][0], m["n_L"][0], m["sel"][0] = GRIP_WAIT, True, 4.3, 9, 0
    m["travelled"][0], m["theta_n"][0] = -1.0, 60.0
    before = c.cost[0, 0]
    c.step(_observation(1, holding=True))
    assert c.cost[0, 0] == pytest.approx(0.75 * before + 0.25 * 60.0)
    # a short L_np trip (0.2 m) counts at least Delta: the ratio D^ / 0.5
    c = _controller()
    m = c.memory
    m["state"][0], m["has_subtask"][0], m["d_hat"][0], m["n_L"][0], m["sel"][0] = GRIP_WAIT, True, 4.0, 8, 0
    m["travelled"][0], m["theta_n"][0] = 0.2, 30.0
    before = c.cost[0, 0]
    c.step(_observation(1, holding=True))
    assert c.cost[0, 0] == pytest.approx(0.75 * before + 0.25 * 8.0 * 30.0)
    with pytest.raises(ValueError, match="np_update = 'max': allowed own, recomputed"):
        TaskPartition.check_params({"np_update": "max"}, 4)


def _approach_and_wait(mode: str, approach_steps: int, **params) -> tuple[float, float]:
    """One robot perceives an object 0.4 m ahead, approaches it for ``approach_steps`` cycles and
    reaches it; returns the grip wait it then draws and what today's draw would be (same stream)."""
    c = _controller(grip_time_from=mode, **params)
    m = c.memory
    obs = _observation(1)
    obs.blobs.distance[0, 0], obs.blobs.colour[0, 0], obs.blobs.valid[0, 0] = 0.4, [0.5, 0.5, 0.5], True
    for _ in range(approach_steps):
        c.step(obs)
        assert m["state"][0] == APPROACH
    obs.blobs.distance[0, 0] = 0.1  # within reach, straight ahead
    state = c.rng.bit_generator.state
    c.step(obs)
    assert m["state"][0] == GRIP_WAIT
    rng = np.random.default_rng()
    rng.bit_generator.state = state
    rng.random((1, 4))  # the cycle's draws for the kernel, then the grip time's
    med, sd, lo, hi = c.params["grip_time"]
    drawn = float(np.clip(med * np.exp(sd * rng.standard_normal(1)), lo, hi)[0])
    return float(m["grip_wait"][0]), drawn


def test_the_grip_wait_follows_the_approach_or_includes_it():
    # today ("arrival"): the whole draw is waited after reaching the object
    wait, drawn = _approach_and_wait("arrival", 30)
    assert wait == drawn and wait >= 3.0
    # reading B ("perception"): the draw spans from perceiving it (3.1 s of approach here) to the grip
    wait, drawn = _approach_and_wait("perception", 30)
    assert wait == pytest.approx(drawn - 3.1)
    # an approach longer than the draw (8 s exactly here): no wait at all
    wait, drawn = _approach_and_wait("perception", 100, grip_time=[8.0, 0.0, 3.0, 30.0])
    assert drawn == 8.0 and wait == 0.0
    wait, drawn = _approach_and_wait("perception", 50, grip_time=[8.0, 0.0, 3.0, 30.0])
    assert wait == pytest.approx(8.0 - 5.1)
    with pytest.raises(ValueError, match="grip_time_from = 'seen': allowed arrival, perception"):
        TaskPartition.check_params({"grip_time_from": "seen"}, 4)


@pytest.mark.parametrize("algorithm,L,expected", [("fixed", 1.5, 1.5), ("never_partition", 0.0, np.inf)])
def test_fixed_lengths(algorithm, L, expected):
    c = _controller(algorithm=algorithm, L=L)
    c.memory["state"][0] = GRIP_WAIT
    c.step(_observation(1, holding=True))
    assert c.report()["selected_L"][0] == expected


def test_random_init_goes_to_the_nest_first_then_keeps_one_length():
    c = _controller(algorithm="random_init")
    m = c.memory
    m["state"][0] = GRIP_WAIT
    c.step(_observation(1, holding=True))
    assert c.report()["selected_L"][0] == np.inf  # the first trip: to the nest
    m["target"][0] = [0.0, 4.0]
    obs = _observation(1, holding=True)
    obs.ground[:] = 0.0
    c.step(obs)
    assert m["d_hat"][0] == pytest.approx(4.4)  # D^ + 10 %
    kept = set()
    for _ in range(5):
        m["state"][0] = GRIP_WAIT
        c.step(_observation(1, holding=True))
        kept.add(float(c.report()["selected_L"][0]))
    assert len(kept) == 1


def test_bad_params_name_the_key():
    for params, key in [({"algorithm": "greedy"}, "algorithm"), ({"alpha": 0}, "alpha"), ({"L": -1}, "L")]:
        with pytest.raises(ValueError, match=key):
            TaskPartition.check_params(params, 4)


# --- behaviours in a world ------------------------------------------------------------------------


def _lone_robot(size=(5.0, 5.0), pose=(2.5, 2.5, 0.0), **params) -> World:
    data = {
        "run": {"control_period": 0.1},
        "arena": {"size": list(size), "floor_grey": 0.8},
        "swarm": [
            {
                "robot": "footbot",
                "fidelity": "fast",
                "count": 1,
                "start_poses": [list(pose)],
                "controller": "task_partition",
                "params": params,
            }
        ],
    }
    return World(validate(data), seed=3)


def test_neighbourhood_search_stays_within_its_radius_and_gives_up_at_60_s():
    world = _lone_robot()
    c = world.groups[0].controller
    c.memory["state"][0] = SEARCH
    c.memory["target"][0] = [0.0, 0.0]  # where the robot is (odometry starts at its pose)
    start = world.poses()[0, :2].copy()
    dist, states = [], []
    for _ in range(700):
        world.tick()
        dist.append(np.linalg.norm(world.poses()[0, :2] - start))
        states.append(int(c.state[0]))
    states = np.asarray(states)
    searching = np.flatnonzero(states == SEARCH)
    # no drift: odometry is the truth; the edge turns it back (the turn takes a few cm)
    assert max(dist[: len(searching)]) < 0.5 + 0.1
    assert max(dist[: len(searching)]) > 0.35  # and it does explore the disc
    assert len(searching) == pytest.approx(600, abs=2)  # 60 s without an object, then lost
    assert states[-1] == EXPLORE and c.memory["lost"][0] == 1


def test_a_robot_driving_into_a_wall_gives_up_after_30_s():
    world = _lone_robot(pose=(2.5, 4.0, np.pi / 2))  # facing the north wall, 1 m away
    c = world.groups[0].controller
    c.memory["state"][0] = RETURN
    c.memory["target"][0] = [3.0, 0.0]  # 3 m ahead in its odometry frame: beyond the wall
    c.memory["best_dist"][0] = np.inf
    touched, lost_at = None, None
    for k in range(1, 800):
        world.tick()
        y = world.poses()[0, 1]
        if touched is None and y > 4.8:  # at the wall (avoidance holds it a few cm off)
            touched = k * 0.1
        if c.state[0] == EXPLORE:
            lost_at = k * 0.1
            break
    assert touched is not None and lost_at is not None
    assert lost_at - touched == pytest.approx(30.0, abs=2.0)
    assert c.memory["lost"][0] == 1


def test_odometry_estimate_of_the_pick_up_point_diverges_as_algorithm_1_predicts():
    """A robot that drives 'straight' (as it commands) for 4 m with mu = 0.02 ends on the arc of
    radius b (1 + mu / 2) / mu; its odometry puts it 4 m straight ahead. The error of its estimate
    of the point it left is the distance between the two."""
    mu, v, t = 0.02, 0.1, 40.0
    data = {
        "run": {"control_period": 0.1},
        "arena": {"size": [8.0, 8.0]},
        "swarm": [
            {"robot": "footbot", "count": 1, "fidelity": "fast", "start_poses": [[1.0, 2.0, 0.0]], "drift_mu": mu},
        ],
    }
    world = World(validate(data))
    g = world.groups[0]
    b = g.rtype.wheel_separation
    for _ in range(round(t / 0.1)):
        world.actuate(g, Command(left=np.array([v]), right=np.array([v])))
        world.advance()
    true_disp = world.poses()[0, :2] - [1.0, 2.0]
    odo_disp = g.actuators.odometry[0, :2]
    radius = b * (1 + mu / 2) / mu
    theta = v * (1 + mu / 2) * t / radius
    arc = np.array([radius * np.sin(theta), radius * (1 - np.cos(theta))])
    predicted = np.linalg.norm(arc - [v * t, 0.0])
    assert np.linalg.norm(true_disp - odo_disp) == pytest.approx(predicted, rel=0.05)
    assert predicted > 1.0  # about a metre over 4 m: what partitioning is for


# --- the scenario ---------------------------------------------------------------------------------


def _pini_world(**over) -> World:
    sets = [f"{k}={v}" for k, v in over.items()]
    return World(
        load_config(BASE, ["swarm.0.count=1", "swarm.0.controller=constant", "swarm.0.params={}", *sets]), seed=1
    )


def _grip_object(world: World, obj: int, at) -> None:
    """Put robot 0 at ``at`` (x, y, yaw) with object ``obj`` just in front, and grip it."""
    g = world.groups[0]
    world.set_poses(g, np.array([at]))
    x, y, yaw = at
    world.move_object(obj, (x + 0.13 * np.cos(yaw), y + 0.13 * np.sin(yaw)))
    import mujoco

    mujoco.mj_forward(world.model, world.data)
    world.actuate(g, Command(left=np.zeros(1), right=np.zeros(1), grip=np.array([True])))
    assert world.grippers.held[0] == obj


def test_an_object_released_in_the_nest_is_counted_once_and_removed():
    world = _pini_world()
    sc = world.scenario
    obj = int(sc.stock[0])  # a spare
    _grip_object(world, obj, (3.35, 0.35, -np.pi / 2))  # in the nest, facing the wall
    g = world.groups[0]
    world.actuate(g, Command(left=np.zeros(1), right=np.zeros(1), release=np.array([True])))
    assert sc.delivered == 1
    assert obj in sc.stock
    assert np.all(world.object_positions()[obj, :2] < 0)  # off the arena
    world.actuate(g, Command(left=np.zeros(1), right=np.zeros(1), release=np.array([True])))
    world.advance()
    assert sc.delivered == 1
    # released outside the nest, it stays where it is and is not counted
    _grip_object(world, obj, (3.35, 2.0, 0.0))
    world.actuate(g, Command(left=np.zeros(1), right=np.zeros(1), release=np.array([True])))
    world.advance()
    assert sc.delivered == 1 and sc.metrics(world)["objects_on_floor"] == 1
    assert world.object_positions()[obj, 1] == pytest.approx(2.0, abs=0.03)


def test_a_robot_in_the_nest_releasing_an_object_just_outside_it_delivers_with_object_or_robot():
    """A robot on the patch (its centre 0.1 m inside the nest's edge at y = 0.45 m) facing out
    holds an object 0.13 m ahead, outside the nest: "object" leaves it on the floor, where the
    robot would see and take it again; "object_or_robot" delivers it (Sect. 4.1: "a robot
    releases an object within the nest")."""
    for mode, delivered in (("object", 0), ("object_or_robot", 1)):
        world = _pini_world(**{"scenario.nest_release": f'"{mode}"'})
        sc = world.scenario
        obj = int(sc.stock[0])
        _grip_object(world, obj, (3.35, 0.35, np.pi / 2))
        assert world.object_positions()[obj, 1] > 0.45  # outside the patch
        g = world.groups[0]
        world.actuate(g, Command(left=np.zeros(1), right=np.zeros(1), release=np.array([True])))
        world.advance()
        assert sc.delivered == delivered, mode
        assert sc.metrics(world)["objects_on_floor"] == 1 - delivered
    with pytest.raises(ValueError, match="nest_release = 'robot': allowed object, object_or_robot"):
        PartitionForaging.check_params({"nest_release": "robot"})


def test_the_source_refills_a_position_its_object_left():
    world = _pini_world()
    sc = world.scenario
    slot = 1
    obj = int(sc.slot_obj[slot])
    stock = len(sc.stock)
    sx, sy = sc.slot_pos[slot]
    _grip_object(world, obj, (sx - 0.13, sy, 0.0))
    g = world.groups[0]
    for _ in range(40):  # back away 0.4 m with it
        world.actuate(g, Command(left=np.full(1, -0.1), right=np.full(1, -0.1)))
        world.advance()
        sc.before_step(world)
    new = int(sc.slot_obj[slot])
    assert new >= 0 and new != obj
    assert len(sc.stock) == stock - 1
    np.testing.assert_allclose(world.object_positions()[new, :2], sc.slot_pos[slot], atol=1e-6)


def test_a_short_cost_based_run_forages_and_logs_its_choices(tmp_path):
    cfg = load_config(BASE, ["swarm.0.count=6", "run.duration=900"])
    world = World(cfg, seed=2)
    mu = world.groups[0].actuators.mu
    changes = np.zeros(6, int)
    for _ in range(9000):
        before = mu.copy()
        world.tick()
        changes += mu != before
    out = world.scenario.final_metrics(world)
    assert out["objects_delivered"] >= 3
    partitions = [e for e in world.events if e["kind"] == "partition"]
    grips = [e for e in world.events if e["kind"] == "grip"]
    assert len(partitions) == len(grips) == out["selections"]
    # the first choice of every robot is L_np: its table holds nothing else yet
    first = {}
    for e in partitions:
        first.setdefault(e["robot"], e["detail"])
    assert all(d.startswith("L=np n=1") for d in first.values())
    # mu is redrawn at each grip (Alg. 1, lines 8-10), and only then
    per_robot = np.array([sum(e["robot"] == name for e in grips) for name in world.groups[0].names])
    np.testing.assert_array_equal(changes, per_robot)
