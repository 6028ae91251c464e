"""Brutschy 2012: the switching rule (Eqs. 1-5), the controller's use of it, and the baselines."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from swarm_mj.controllers.interface_delay import (
    BLACK_BELOW,
    FLOOR_LIGHT_GREY,
    FLOOR_UNKNOWN,
    FLOOR_WHITE,
    HARVEST,
    STATES,
    STORE,
    SWITCHING,
    TO_INTERFACE_H,
    TO_INTERFACE_S,
    TO_NEST,
    TO_SOURCE,
    WAIT_H,
    WAIT_S,
    FixedAllocation,
    InterfaceDelay,
    cumulative_switch_probability,
    switch_probability,
)

from swarm_mj.config import ConfigError, load_config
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


def test_switch_probability_eq4_swapped_hand_computed():
    # swapped: r = d^_ji max(d^_ji, d^_ij) / d^_ij
    # own 5 s < other 10 s: r = 10 * 10 / 5 = 20 s; theta = 40 / 20 - 8 = -6 (printed: r = 5, theta = 0)
    assert switch_probability(40.0, 5.0, 10.0, 8, 1, 0.01, eq4="swapped") == pytest.approx(0.01 / (1 + np.exp(6)))
    # own 10 s > other 5 s: r = 5 s, theta = 0 -> gamma / 2 (printed: r = 20, theta = -6)
    assert switch_probability(40.0, 10.0, 5.0, 8, 1, 0.01, eq4="swapped") == pytest.approx(0.005)
    # the robot with the higher own delay switches earlier (Sect. 3.2.2's text, Fig. 3b)
    higher, lower = (switch_probability(40.0, a, b, 8, 1, 0.01, eq4="swapped") for a, b in ((10.0, 5.0), (5.0, 10.0)))
    assert higher > lower
    # equal delays: both readings agree
    equal = switch_probability(40.0, 7.0, 7.0, 8, 1, 0.01)
    assert switch_probability(40.0, 7.0, 7.0, 8, 1, 0.01, eq4="swapped") == equal
    with pytest.raises(ValueError, match="eq4 = 'both': allowed printed, swapped"):
        switch_probability(40.0, 7.0, 7.0, 8, 1, 0.01, eq4="both")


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


def _switch_cycles(ctrl: InterfaceDelay, n: int, dt: float, cycles: int = 300) -> np.ndarray:
    """Step ``n`` waiting robots for ``cycles`` control cycles: the cycle at which each switched
    (-1: never)."""
    switched_at = np.full(n, -1)
    for q in range(1, cycles + 1):
        ctrl.step(_waiting_obs(n, q * dt, dt))
        newly = (switched_at < 0) & (ctrl.state == STATES.index("switching"))
        switched_at[newly] = q
    return switched_at


def test_controller_switching_follows_eq_1():
    """Storers waiting in the interface with no harvester in sight: the fraction that has
    switched after q cycles matches Eq. 1's cumulative probability (Monte-Carlo, 20000 robots)."""
    n, dt = 20000, 0.2
    ctrl = InterfaceDelay(n, robot_type("sbot"), {"m": 8, "k": 1, "delay_init": [5.0, 5.0]}, np.random.default_rng(11))
    ctrl.state[:] = WAIT_S
    switched_at = _switch_cycles(ctrl, n, dt)
    for cycles in (100, 200, 300):
        expected = cumulative_switch_probability(cycles, 1 / dt, 5.0, 5.0, 8, 1, 0.01)
        measured = np.mean((switched_at > 0) & (switched_at <= cycles))
        sd = np.sqrt(expected * (1 - expected) / n)
        assert abs(measured - expected) < 4 * sd + 1e-3, (cycles, measured, expected)
    assert 0.2 < np.mean(switched_at > 0) < 0.95  # the test exercises the S-curve


@pytest.mark.parametrize("eq4", ["printed", "swapped"])
def test_controller_switching_follows_eq_1_with_unequal_delays(eq4):
    """Storers with d^_s = 4 s and d^_h = 2 s, waiting: the share switched after q cycles
    matches Eq. 1 under the chosen reading of Eq. 4 (and not under the other one)."""
    n, dt = 20000, 0.2
    params = {"m": 8, "k": 1, "delay_init": [0.0, 1.0], "eq4": eq4, "first_role": "store"}
    ctrl = InterfaceDelay(n, robot_type("sbot"), params, np.random.default_rng(12))
    ctrl.d_hat[:, HARVEST], ctrl.d_hat[:, STORE] = 2.0, 4.0
    ctrl.state[:] = WAIT_S
    switched_at = _switch_cycles(ctrl, n, dt)
    other = "printed" if eq4 == "swapped" else "swapped"
    for cycles in (150, 300):
        measured = np.mean((switched_at > 0) & (switched_at <= cycles))
        expected, wrong = (
            1.0 - np.prod(1.0 - switch_probability(np.arange(1, cycles + 1) * dt, 4.0, 2.0, 8, 1, 0.01, eq4=e))
            for e in (eq4, other)
        )
        sd = np.sqrt(expected * (1 - expected) / n)
        assert abs(measured - expected) < 4 * sd + 1e-3, (cycles, measured, expected)
        assert abs(measured - wrong) > 0.05, (cycles, measured, wrong)


class Draws:
    """A stand-in for the controller's generator: ``random(n)`` returns the next row given."""

    def __init__(self, rows):
        self.rows = iter(rows)

    def random(self, size):
        return np.broadcast_to(np.asarray(next(self.rows), float), size).copy()


def _controller(n: int = 1, **params) -> InterfaceDelay:
    """A method controller, both start delays 5 s."""
    return InterfaceDelay(n, robot_type("sbot"), {"delay_init": [5.0, 5.0], **params}, np.random.default_rng(3))


def test_rings_show_role_load_and_switching():
    """Green harvester, yellow harvester carrying, blue storer, cyan storer carrying, red while
    switching whatever it carries."""
    ctrl = _controller(6)
    ctrl.role[:] = [HARVEST, HARVEST, STORE, STORE, HARVEST, STORE]
    ctrl.state[:] = [TO_SOURCE, TO_INTERFACE_H, TO_INTERFACE_S, TO_NEST, SWITCHING, SWITCHING]
    leds = ctrl._leds(np.array([False, True, False, True, True, False]))
    green, yellow, blue, cyan, red = (0, 1, 0), (1, 1, 0), (0, 0, 1), (0, 1, 1), (1, 0, 0)
    np.testing.assert_array_equal(leds, [green, yellow, blue, cyan, red, red])


def test_d_hat_is_updated_at_each_completed_subtask_by_hand():
    """Brutschy 2012, Sect. 3.2.2: d^ <- 0.2 d^ + 0.8 d when a subtask completes, d the interface
    delay just ended (control cycles x 0.2 s); the other subtask's d^ is left alone."""
    dt = 0.2
    ctrl = _controller(gamma=0.0)  # never switches
    ctrl.state[:] = WAIT_S
    for q in range(50):  # a storer waits 50 cycles (10 s) ...
        ctrl.step(_waiting_obs(1, q * dt, dt))
    assert ctrl.state[0] == WAIT_S and ctrl.wait[0] == pytest.approx(10.0)
    obs = _waiting_obs(1, 50 * dt, dt)
    obs.holding[:] = True  # ... then holds an object: the store subtask's delay is 10 s
    ctrl.step(obs)
    assert ctrl.state[0] == TO_NEST and ctrl.last_delay[0] == pytest.approx(10.0)
    np.testing.assert_allclose(ctrl.d_hat[0], [5.0, 0.2 * 5.0 + 0.8 * 10.0])  # (harvest, store)
    ctrl.step(obs)
    assert np.isnan(ctrl.last_delay[0])  # reported at the cycle of completion only
    # a harvester holding an object in the interface waits 25 cycles (5 s), then is relieved of it
    ctrl.role[:], ctrl.state[:], ctrl.wait[:] = HARVEST, WAIT_H, 0.0
    for _ in range(25):
        ctrl.step(obs)
    ctrl.step(_waiting_obs(1, 0.0, dt))
    assert ctrl.state[0] == TO_SOURCE and ctrl.last_delay[0] == pytest.approx(5.0)
    np.testing.assert_allclose(ctrl.d_hat[0], [0.2 * 5.0 + 0.8 * 5.0, 9.0])
    # a second store delay of 2 s: 0.2 * 9 + 0.8 * 2
    ctrl.role[:], ctrl.state[:], ctrl.wait[:] = STORE, WAIT_S, 0.0
    for _ in range(10):
        ctrl.step(_waiting_obs(1, 0.0, dt))
    ctrl.step(obs)
    np.testing.assert_allclose(ctrl.d_hat[0], [5.0, 0.2 * 9.0 + 0.8 * 2.0])


def _switch_after(cycles: int, role: int, **params) -> InterfaceDelay:
    """A robot of ``role`` waiting in the interface whose draw lets it switch at cycle ``cycles``
    (u = 1 never switches, u = 0 always does)."""
    dt = 0.2
    ctrl = _controller(**params)
    ctrl.rng = Draws([1.0] * (cycles - 1) + [0.0])
    ctrl.role[:], ctrl.state[:] = role, (WAIT_H if role == HARVEST else WAIT_S)
    for q in range(cycles):
        obs = _waiting_obs(1, q * dt, dt)
        obs.holding[:] = role == HARVEST  # a waiting harvester holds its object, a storer none
        ctrl.step(obs)
    assert ctrl.state[0] == SWITCHING and ctrl.role[0] == 1 - role
    assert np.isnan(ctrl.last_delay[0])  # a switch completes no subtask
    return ctrl


@pytest.mark.parametrize("role", [HARVEST, STORE])
def test_a_wait_that_ends_in_a_switch_is_not_folded_into_d_hat_by_default(role):
    assert InterfaceDelay.PARAMS["fold_switch_wait"] is False
    ctrl = _switch_after(40, role)  # 40 cycles, 8 s
    np.testing.assert_allclose(ctrl.d_hat[0], [5.0, 5.0])


@pytest.mark.parametrize("role", [HARVEST, STORE])
def test_fold_switch_wait_folds_the_wait_into_the_subtask_left(role):
    ctrl = _switch_after(40, role, fold_switch_wait=True)  # 8 s, into d^ of the subtask left
    expected = np.array([5.0, 5.0])
    expected[role] = 0.2 * 5.0 + 0.8 * 8.0
    np.testing.assert_allclose(ctrl.d_hat[0], expected)


def test_first_role():
    rt, rng = robot_type("sbot"), np.random.default_rng
    assert InterfaceDelay.PARAMS["first_role"] == "harvest"
    assert FixedAllocation.PARAMS["first_role"] == "store"  # its n_store storers, the rest harvesters
    store = InterfaceDelay(6, rt, {"first_role": "store"}, rng(1))
    assert (store.role == STORE).all() and (store.state == TO_INTERFACE_S).all()
    harvest = InterfaceDelay(6, rt, {}, rng(1))
    assert (harvest.role == HARVEST).all() and (harvest.state == TO_SOURCE).all()
    np.testing.assert_array_equal(harvest.d_hat, store.d_hat)  # the same start delays
    some = InterfaceDelay(6, rt, {"first_role": "store", "n_store": 2}, rng(1))
    np.testing.assert_array_equal(some.role, [STORE, STORE, HARVEST, HARVEST, HARVEST, HARVEST])
    # random: half and half, which robots drawn from the seed; an odd robot either way
    draws = [InterfaceDelay(18, rt, {"first_role": "random"}, rng(s)).role.copy() for s in range(20)]
    assert all((d == STORE).sum() == 9 for d in draws)
    assert len({d.tobytes() for d in draws}) == 20
    np.testing.assert_array_equal(InterfaceDelay(18, rt, {"first_role": "random"}, rng(0)).role, draws[0])
    odd = {int((InterfaceDelay(7, rt, {"first_role": "random"}, rng(s)).role == STORE).sum()) for s in range(40)}
    assert odd == {3, 4}
    ctrl = InterfaceDelay(18, rt, {"first_role": "random"}, rng(5))
    ctrl.reset(None)  # a new episode draws anew, still half and half
    assert (ctrl.role == STORE).sum() == 9


@pytest.mark.parametrize(
    ("params", "message"),
    [
        ({"first_role": "nest"}, "first_role = 'nest': allowed store, harvest, random"),
        ({"first_role": "harvest", "n_store": 2}, "n_store = 2 with first_role = 'harvest'"),
        ({"first_role": "random", "n_store": 0}, "n_store = 0 with first_role = 'random'"),
        ({"fold_switch_wait": "yes"}, "fold_switch_wait = 'yes': allowed true, false"),
        ({"eq4": "text"}, "eq4 = 'text': allowed printed, swapped"),
        ({"interface_search": "spiral"}, "interface_search = 'spiral': allowed turn, sweep"),
    ],
)
def test_bad_first_role_and_fold_params_fail_naming_the_key(params, message):
    with pytest.raises(ValueError, match=message):
        InterfaceDelay.check_params(params, 6)


def test_bad_first_role_fails_when_the_scenario_is_read():
    with pytest.raises(ConfigError, match=r"swarm\.0\.params.*n_store = 3 with first_role = 'harvest'"):
        load_config(ASYM, ["swarm.0.params.first_role=harvest", "swarm.0.params.n_store=3"])


def test_real_robot_preset_arena_start_and_objects():
    """Sect. 6: a 2.95 x 1.25 m arena, source, nest and interface 0.4 m wide; 4 s-bots placed at
    random in the harvest area as harvesters; four physical objects in the source by the wall."""
    config = load_config("runs/brutschy2012/real_robots.toml")
    world = World(config)
    layout = world.layout
    assert layout.size == pytest.approx((2.95, 1.25))
    widths = {z.name: z.rect[2] - z.rect[0] for z in layout.zones}
    assert widths["source"] == pytest.approx(0.4) and widths["nest"] == pytest.approx(0.4)
    assert widths["interface"] == pytest.approx(0.4)
    g = world.groups[0]
    assert g.n == 4 and (g.controller.role == HARVEST).all() and (g.controller.state == TO_SOURCE).all()
    assert layout.zone("harvest").contains(world.group_poses(g)[:, :2]).all()
    assert g.controller.params["gamma"] == 0.013 and world.control_period == pytest.approx(0.15)
    assert world.scenario.params["objects"] == "physical" and world.objects.n == 4
    home = world.objects.home
    assert layout.zone("source").contains(home).all()
    assert (home[:, 0] < 0.2).all()  # near the west wall
    assert config.run.duration == 5400.0
    world.run(3.0)  # it runs: the harvesters head for the source
    assert world.scenario.metrics(world)["n_harvest"] == 4


def test_report_mae_of_a_hand_made_series(tmp_path):
    """The report's Fig. 11 MAE column (Eq. 6 over each run's R series, against R_opt) on a
    hand-made run: R = 0.5, 0.75, 1, 0.75 against R_opt = 0.5 gives (0 + 0.25 + 0.5 + 0.25) / 4."""
    from swarm_mj.reports.brutschy2012 import _section_fig11

    series = pd.DataFrame({"sweep": "fig11", "run_id": "r1", "t": [0.0, 5.0, 10.0, 15.0],
                           "allocation_ratio": [0.5, 0.75, 1.0, 0.75], "objects_collected": [0.0, 1.0, 2.0, 3.0],
                           "switches": [0.0, 1.0, 2.0, 4.0]})  # fmt: skip
    table = pd.DataFrame({"sweep": ["fig11"], "run_id": ["r1"], "overrides": ['{"swarm.0.params.m": 8}'], "m": [8.0],
                          "objects_collected": [3.0], "mae": [0.123], "switches_total": [4.0], "seed": [1],
                          "duration_min": [60], "fidelity": ["fast"], "first_role": ["harvest"]})  # fmt: skip
    lines, _ = _section_fig11(table, series, tmp_path, r_opt=0.5, p_max=3.0)
    row = next(line for line in lines if line.startswith("| 8 |")).split("|")
    assert row[4].strip() == "0.250/0.250/0.250"  # MAE ours (our R_opt), from the series
    assert row[5].strip() == "0.123/0.123/0.123"  # the run's own mae (summary.json)
    assert row[2].strip() == "1.00/1.00/1.00"  # P / P_max18


@pytest.mark.parametrize(
    ("state", "floor", "last", "expect"),
    [
        # the light ahead (bearing 0): "towards the light" drives straight on, "away" turns on the spot;
        # floor: one grey level, or (a, b) for half the ground sensors on each; last: the floor crossed before
        (TO_INTERFACE_H, 1.0, FLOOR_WHITE, "ahead"),  # white: on its way, towards the nest's light
        (TO_INTERFACE_H, (1.0, 0.0), FLOOR_WHITE, "ahead"),  # reaching the interface from the harvest side
        (TO_INTERFACE_H, 0.75, FLOOR_WHITE, "turn"),  # light grey: past the interface, back away from the light
        (TO_INTERFACE_H, (0.75, 0.0), FLOOR_LIGHT_GREY, "turn"),  # coming back: the border does not turn it again
        (TO_INTERFACE_H, 0.5, FLOOR_LIGHT_GREY, "turn"),  # in the nest
        (WAIT_H, 0.75, FLOOR_UNKNOWN, "turn"),  # waiting, the interface moved away: back to it
        (WAIT_H, 1.0, FLOOR_UNKNOWN, "ahead"),  # pushed out onto white: back in, towards the light
        (WAIT_H, BLACK_BELOW / 10, FLOOR_UNKNOWN, "still"),  # in the interface: waits
        (WAIT_H, (0.75, 0.0), FLOOR_UNKNOWN, "still"),  # half out of it, never left it: waits
        (TO_INTERFACE_S, 0.75, FLOOR_LIGHT_GREY, "turn"),  # light grey: on its way, away from the light
        (TO_INTERFACE_S, 1.0, FLOOR_LIGHT_GREY, "ahead"),  # white: past the interface, back towards the light
        (TO_INTERFACE_S, (1.0, 0.0), FLOOR_WHITE, "ahead"),  # coming back over the border
        (TO_INTERFACE_S, 0.5, FLOOR_WHITE, "ahead"),  # in the source
    ],
)
def test_a_robot_past_the_interface_turns_back(state, floor, last, expect):
    n, dt = 1, 0.2
    ctrl = InterfaceDelay(n, robot_type("sbot"), {"mode": "fixed"}, np.random.default_rng(1))
    ctrl.state[:] = state
    ctrl.role[:] = HARVEST if state in (TO_INTERFACE_H, WAIT_H) else STORE
    ctrl.wait[:] = 5.0  # settled
    ctrl.last_floor[:] = last
    obs = _waiting_obs(n, 10.0, dt)
    half = obs.ground.shape[1] // 2
    obs.ground[:, :half], obs.ground[:, half:] = (floor, floor) if np.isscalar(floor) else floor
    obs.holding[:] = state != TO_INTERFACE_S
    cmd = ctrl.step(obs)
    left, right = cmd.left[0], cmd.right[0]
    assert ctrl.state[0] == state
    if expect == "still":
        assert left == right == 0.0
    elif expect == "ahead":
        assert left > 0 and right > 0 and abs(left - right) < 0.1 * abs(left)
    else:
        assert left * right < 0


@pytest.mark.slow
def test_no_harvester_is_stranded_past_a_moved_interface():
    """Fig. 13's move (at 600 s here): harvesters waiting in the old interface, or on their way
    to it beyond the new one, find the new one. Before the robots turned back on the store
    side's floor, 4 of 7 such harvesters stood on the store side 300 s after the move (seed 1)."""
    config = load_config("runs/brutschy2012/adaptivity.toml", ["run.duration=900", "scenario.interface_move_time=600"])
    world = World(config)
    simulate(world, Sampler(world))
    ctrl = world.groups[0].controller
    bound = np.isin(ctrl.state, [TO_INTERFACE_H, WAIT_H])
    x = world.poses()[:, 0]
    interface = next(z for z in world.layout.zones if z.name == "interface").rect
    assert bound.sum() >= 4  # harvesters to check
    # none beyond the interface: a robot whose ground sensors (0.03 m from its centre) all read the
    # store side's floor turns back; one half out of the interface may wait there
    assert np.all(x[bound] < interface[2] + 0.03), np.sort(x[bound])


def _run(overrides: list[str]) -> tuple[World, pd.DataFrame]:
    config = load_config(ASYM, overrides)
    world = World(config)
    sampler = Sampler(world)
    simulate(world, sampler)
    return world, sampler.metrics_frame()


@pytest.mark.slow
def test_a_sweeping_storer_finds_harvesters_out_of_its_sight():
    """Six robots, one storer (seed 4): the harvesters wait 0.3-1.1 m along the interface, the
    storer stops 0.76 m from the nearest, beyond its camera's 0.6 m. Turning on the spot it never
    sees them (no transfer in 600 s); sweeping along the interface it finds them again and again."""
    small = ["run.seed=4", "run.duration=600", "swarm.0.count=6", "swarm.0.controller=fixed_allocation"]
    small += ["swarm.0.params.n_store=1", "swarm.0.start_zone=store"]
    transfers = {}
    for search in ("turn", "sweep"):
        world, metrics = _run([*small, f"swarm.0.params.interface_search={search}"])
        transfers[search] = sum(e["kind"] == "transfer" for e in world.events)
    assert transfers["turn"] == 0 and transfers["sweep"] >= 5, transfers


@pytest.mark.slow
def test_too_many_storers_end_with_fewer():
    world, metrics = _run(["run.duration=600", "swarm.0.params.first_role=store", "swarm.0.params.n_store=16"])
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
    # at least one of each: how many hand-overs 600 s hold depends on the CPU (an Intel Xeon ran
    # 2 or more, an AMD EPYC 1: runs agree bit for bit for the first one to two minutes only)
    assert kinds.get("grip", 0) >= 3 and kinds.get("hand-over", 0) >= 1 and kinds.get("store", 0) >= 2, kinds
    assert world.scenario.collected == kinds["store"]
    # every object is somewhere sensible: in a gripper, in the arena, or waiting to go back
    pos = world.object_positions()
    inside = (pos[:, 0] >= 0) & (pos[:, 0] <= 4.5) & (pos[:, 1] >= 0) & (pos[:, 1] <= 2.0)
    assert np.all(inside | np.isin(np.arange(world.objects.n), world.scenario.returning))
