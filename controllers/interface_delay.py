"""Brutschy et al. 2012: task allocation to sequentially interdependent tasks from interface delays.

Harvesters fetch objects at the source (away from the light) and bring them to the task
interface (black floor), where they wait for a storer; storers wait in the interface, take the
object, bring it to the nest (towards the light) and come back (Fig. 7). While waiting in the
interface a robot may switch task with the probability of Eqs. 1-5; a switch costs c_s seconds.

Three variants share the state machine (``mode``):
    method: the paper's method (registered as "interface_delay");
    fixed:  a fixed allocation, ``n_store`` storers, no switching ("fixed_allocation");
    single: one group, every robot does both subtasks and pays c_s at the interface each time
            ("single_group"); it never transfers.

LED colours (what other robots' cameras see): harvester green, harvester carrying yellow,
storer blue, storer carrying cyan, switching red.

The state machine runs per robot in compiled code (``_step``, numba): one call per group and
control cycle, as ARGoS runs a controller's ControlStep per robot. Each robot's memory is one
record of ``MEMORY`` (``InterfaceDelay.memory``); the kernel reads the sensors from a ``Sensing``,
the parameters from a ``Params`` and writes the commands into an ``Outputs`` (named tuples).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np
from swarm_mj.controllers.behaviours import (
    YELLOW,
    goal_with_avoidance_one,
    is_object_mark,
    is_ring,
    light_one,
    nearest_mark,
    steer_one,
    wrap_one,
)

from swarm_mj.control import GRIP_NOTHING_IN_REACH, Command, Controller, Observation

HARVEST, STORE = 0, 1

(TO_SOURCE, HARVESTING, TO_INTERFACE_H, WAIT_H, TO_NEST, STORING, TO_INTERFACE_S, WAIT_S, SWITCHING) = range(9)
STATES = (
    "to_source",
    "harvesting",
    "to_interface_h",
    "wait_h",
    "to_nest",
    "storing",
    "to_interface_s",
    "wait_s",
    "switching",
)

MODE_METHOD, MODE_FIXED, MODE_SINGLE = range(3)
#: the ``mode`` param's values and their codes in the compiled state machine
MODE_CODE = {"method": MODE_METHOD, "fixed": MODE_FIXED, "single": MODE_SINGLE}
MODES = tuple(sorted(MODE_CODE, key=MODE_CODE.get))  # names by code
#: the ``first_role`` param's values: every robot a storer, every robot a harvester, or half and
#: half at random
FIRST_ROLES = ("store", "harvest", "random")
#: the ``eq4`` param's values: Eq. 4 as printed, or with its two delays swapped (the reading of
#: Sect. 3.2.2's text and Fig. 3b; see ``switch_probability``)
EQ4_READINGS = ("printed", "swapped")
#: the ``interface_search`` param's values: how a storer in the interface with no harvester in
#: sight searches: turning on the spot, or sweeping along the interface (turning at obstacles)
INTERFACE_SEARCHES = ("turn", "sweep")

LED_ORDER = ("harvester", "harvester_carrying", "storer", "storer_carrying", "switching")
LED = {
    "harvester": (0.0, 1.0, 0.0),
    "harvester_carrying": (1.0, 1.0, 0.0),
    "storer": (0.0, 0.0, 1.0),
    "storer_carrying": (0.0, 1.0, 1.0),
    "switching": (1.0, 0.0, 0.0),
}
LED_TABLE = np.array([LED[k] for k in LED_ORDER])

# Ground levels (Brutschy 2012, Sect. 5.1: interface black, source and nest grey, harvest white,
# store light grey); thresholds midway between the levels, wide enough for 10 % noise.
BLACK_BELOW = 0.25
GREY_RANGE = (0.35, 0.62)
WHITE_ABOVE = 0.87
LIGHT_GREY_RANGE = (0.62, 0.87)
#: Floor codes of the last floor crossed before a grey strip: the source lies beyond the white
#: harvest area, the nest beyond the light-grey store area.
FLOOR_UNKNOWN, FLOOR_WHITE, FLOOR_LIGHT_GREY = -1, 0, 1
#: Below this strength the light is taken as unseen (hidden by other robots).
LIGHT_SEEN = 0.01

#: One robot's memory (a record per robot; the controller's state arrays are views of its fields).
MEMORY = np.dtype(
    [
        ("state", np.int16),  # index into STATES
        ("role", np.int8),  # HARVEST or STORE
        ("wait", np.float64),  # seconds in the current wait / switch
        ("d_hat", np.float64, (2,)),  # average interface delay per subtask, s
        ("last_delay", np.float64),  # the delay of the subtask completed this cycle, else NaN
        ("last_floor", np.int8),  # FLOOR_* code of the last floor crossed
        ("light_memory", np.float64),  # last light bearing seen, in the odometry frame
        ("search_side", np.int8),  # +1 / -1: which way along the interface a storer sweeps
    ],
    align=True,
)


class Sensing(NamedTuple):
    """One control cycle's readings of a group (arrays, a row per robot), for ``_step``."""

    ground: np.ndarray
    light: np.ndarray
    proximity: np.ndarray
    yaw: np.ndarray
    holding: np.ndarray
    grip_result: np.ndarray
    blob_distance: np.ndarray
    blob_bearing: np.ndarray
    blob_colour: np.ndarray
    blob_valid: np.ndarray
    u: np.ndarray  # the method's uniform draw per robot


class Params(NamedTuple):
    """The robot type's sensor geometry and the controller's parameters, for ``_step``."""

    sensor_dir: np.ndarray
    proximity_range: float
    mode: int  # MODE_*
    dt: float
    m: float
    k: float
    gamma: float
    switch_cost: float
    speed: float
    transfer_reach: float
    settle_time: float
    object_reach: float
    fold_switch_wait: bool
    eq4_swapped: bool
    search_sweep: bool


class Outputs(NamedTuple):
    """The commands ``_step`` writes, (n,) each."""

    left: np.ndarray
    right: np.ndarray
    grip: np.ndarray
    release: np.ndarray


@numba.vectorize(["float64(float64, float64, float64, float64, float64, float64)"], cache=True)
def _switch_probability(d, d_own, d_other, m, k, gamma):
    r = d_own * max(d_own, d_other) / d_other  # Eqs. 4-5 (the swapped reading: the caller swaps)
    theta = (d / r - m) / k  # Eq. 3
    # Eq. 2: gamma / (1 + e^-theta), without overflow for small k
    if theta >= 0:
        return gamma / (1.0 + math.exp(-theta))
    e = math.exp(theta)
    return gamma * e / (1.0 + e)


def switch_probability(d, d_own, d_other, m: float, k: float, gamma: float, eq4: str = "printed") -> np.ndarray:
    """Brutschy 2012, Eqs. 2-5: probability of switching from subtask i to j in one control cycle.

    Args:
        d: d_ij, the interface delay so far, s (control cycles / nu).
        d_own: the robot's average interface delay in its own subtask, d^_ij, s.
        d_other: its average interface delay in the other subtask, d^_ji, s.
        m: shift of the sigmoid; k: its steepness; gamma: the largest probability per cycle.
        eq4: "printed", r = d^_ij max(d^_ij, d^_ji) / d^_ji (Eq. 4 as printed), or "swapped",
            r = d^_ji max(d^_ji, d^_ij) / d^_ij. As printed, the robot whose own average delay is
            the higher gets the larger r and so switches *later*, which contradicts the text
            below Eq. 5 and Fig. 3b ("the robots are more likely to switch"); with the two
            delays swapped it gets r = d^_ji and switches earlier, and the group with the lower
            delay gets r = d^_ji^2 / d^_ij, "a low, although non-zero, probability".

    Returns:
        p_ij = gamma / (1 + exp(-theta)), theta = (d / r - m) / k.
    """
    if eq4 not in EQ4_READINGS:
        raise ValueError(f"eq4 = {eq4!r}: allowed {', '.join(EQ4_READINGS)}")
    if eq4 == "swapped":
        d_own, d_other = d_other, d_own
    return _switch_probability(d, d_own, d_other, float(m), float(k), float(gamma))


def cumulative_switch_probability(
    cycles: int, nu: float, d_own, d_other, m: float, k: float, gamma: float
) -> np.ndarray:
    """Brutschy 2012, Eq. 1: P_ij, the probability of having switched within ``cycles`` control
    cycles of waiting (nu = control frequency, Hz)."""
    q = np.arange(1, cycles + 1)
    p = switch_probability(q / nu, d_own, d_other, m, k, gamma)
    return 1.0 - np.prod(1.0 - p)


class InterfaceDelay(Controller):
    """The harvester/storer controller of Brutschy 2012 (Fig. 7), batched over the group.

    Params:
        mode: "method", "fixed" or "single" (see the module docstring).
        m: the shift of Eq. 3's sigmoid (a higher m: a robot waits longer before it switches).
        k: the steepness of Eq. 3's sigmoid (a lower k: a steeper rise).
        gamma: Eq. 2's largest switching probability per control cycle.
        switch_cost: c_s, seconds a robot waits after switching.
        speed: cruise speed, m/s.
        first_role: every robot's subtask at the start: "harvest" (all harvesters, the default:
            the paper's simulated robots start in the nest, Sect. 5.1, which does not say their
            role; its real robots start as harvesters, Sect. 6 and Fig. 14a), "store" (all
            storers) or "random" (half and half at random; with an odd count the odd robot's
            role is drawn too). A fixed allocation is "store" with ``n_store``.
        n_store: storers at the start, the rest harvesters (with first_role "store" only; default:
            all).
        fold_switch_wait: whether a wait that ends in a switch updates d^ of the subtask left as a
            completed subtask's wait does (default false: the paper updates d^ "whenever a robot
            completes a subtask", Sect. 3.2.2, and a switch completes none; see ``_transitions``).
        eq4: "printed" (default) or "swapped": how r of Eq. 4 reads the two average delays (see
            ``switch_probability``).
        interface_search: how a storer waiting in the interface searches while it sees no
            harvester (the paper: it "search[es] for a harvester ready to transfer", Sect. 5.1):
            "sweep" (default: it drives along the interface, at right angles to the light, and
            turns back at an obstacle ahead; the side it starts with alternates between robots)
            or "turn" (it turns on the spot where it stopped, so a harvester beyond its camera's
            range stays unseen until another robot comes by: small swarms can deadlock).
        transfer_reach: centre distance at which a storer takes a harvester's object, m.
        delay_init: (low, high] of the uniform start values of the average delays, s.
        settle_time: s a harvester drives on into the interface before it stops to wait.
        object_reach: camera distance at which a robot grips an object it approaches, m.
    """

    STATES = STATES
    PARAMS = {
        "mode": "method",
        "m": 8.0,
        "k": 1.0,
        "gamma": 0.01,
        "switch_cost": 30.0,
        "speed": 0.1,
        "first_role": "harvest",
        "n_store": None,
        "fold_switch_wait": False,
        "eq4": "printed",
        "interface_search": "sweep",
        "transfer_reach": 0.14,
        "delay_init": [0.0, 10.0],
        "settle_time": 1.0,
        "object_reach": 0.115,
    }

    REPORTS = {
        "task": "the subtask each robot works on: 0 harvest, 1 store (Brutschy's g_h, g_s)",
        "last_delay": "the interface delay of the subtask completed this cycle, s (nan: none completed)",
    }

    @classmethod
    def check_params(cls, params, n):
        full = super().check_params(params, n)
        if full["mode"] not in MODE_CODE:
            raise ValueError(f"controller param mode = {full['mode']!r}: allowed {', '.join(MODES)}")
        if full["first_role"] not in FIRST_ROLES:
            raise ValueError(f"controller param first_role = {full['first_role']!r}: allowed {', '.join(FIRST_ROLES)}")
        n_store = full["n_store"]
        if n_store is not None and not 0 <= int(n_store) <= n:
            raise ValueError(f"controller param n_store = {n_store} must be in [0, {n}]")
        if n_store is not None and full["first_role"] != "store":
            raise ValueError(
                f"controller param n_store = {n_store} with first_role = {full['first_role']!r}: n_store "
                "(the first n_store robots store, the rest harvest) goes with first_role = 'store' only"
            )
        if not isinstance(full["fold_switch_wait"], bool):
            raise ValueError(f"controller param fold_switch_wait = {full['fold_switch_wait']!r}: allowed true, false")
        if full["eq4"] not in EQ4_READINGS:
            raise ValueError(f"controller param eq4 = {full['eq4']!r}: allowed {', '.join(EQ4_READINGS)}")
        if full["interface_search"] not in INTERFACE_SEARCHES:
            raise ValueError(
                f"controller param interface_search = {full['interface_search']!r}: allowed "
                + ", ".join(INTERFACE_SEARCHES)
            )
        return full

    def __init__(self, n, robot, params, rng):
        super().__init__(n, robot, params, rng)
        self.reset(None)

    @property
    def task(self) -> np.ndarray:
        """(n,) the subtask each robot works on: 0 harvest, 1 store (Brutschy's g_h, g_s)."""
        return self.role

    def report(self) -> dict[str, np.ndarray]:
        return {"task": self.role, "last_delay": self.last_delay}

    def reset(self, ids=None) -> None:
        n = self.n
        ids = np.arange(n) if ids is None else np.asarray(ids)
        if not hasattr(self, "memory"):
            self.memory = np.zeros(n, dtype=MEMORY)  # one record per robot, what _step updates
            # views of the records' fields: writes through them reach the state machine
            self.state = self.memory["state"]
            self.role = self.memory["role"]
            self.wait = self.memory["wait"]  # seconds in the current wait / switch
            self.d_hat = self.memory["d_hat"]  # average interface delay per subtask, s
            self.last_delay = self.memory["last_delay"]
            self.light_memory = self.memory["light_memory"]  # last light bearing seen, in the odometry frame
            self.last_floor = self.memory["last_floor"]
            self.search_side = self.memory["search_side"]
            self.last_delay[:] = np.nan
            self.last_floor[:] = FLOOR_UNKNOWN
        lo, hi = self.params["delay_init"]
        # U(lo, hi]: 1 - U[0, 1) lies in (0, 1]
        self.d_hat[ids] = lo + (hi - lo) * (1.0 - self.rng.random((len(ids), 2)))
        self.role[ids] = self._first_roles()[ids]
        self.state[ids] = np.where(self.role[ids] == STORE, TO_INTERFACE_S, TO_SOURCE)
        self.wait[ids] = 0.0
        self.last_delay[ids] = np.nan
        self.light_memory[ids] = 0.0
        self.last_floor[ids] = FLOOR_UNKNOWN
        self.search_side[ids] = np.where(ids % 2 == 0, 1, -1)

    def _first_roles(self) -> np.ndarray:
        """(n,) each robot's first subtask (``first_role``, ``n_store``); "random" draws from the
        controller's generator (after the start delays, which so stay the same for every
        first_role)."""
        n, first = self.n, self.params["first_role"]
        if first == "random":
            n_store = n // 2 + int(n % 2 == 1 and self.rng.random() < 0.5)
            roles = np.full(n, HARVEST, dtype=np.int8)
            roles[self.rng.permutation(n)[:n_store]] = STORE
            return roles
        n_store = 0 if first == "harvest" else n if self.params["n_store"] is None else int(self.params["n_store"])
        return np.where(np.arange(n) < n_store, STORE, HARVEST).astype(np.int8)

    # --- the state machine ------------------------------------------------------------------

    def step(self, obs: Observation) -> Command:
        p, n = self.params, self.n
        rt = self.robot
        b = obs.blobs
        # the method's draw for every robot and cycle (used where a robot waits)
        u = self.rng.random(n) if p["mode"] == "method" else np.zeros(n)
        out = Outputs(np.zeros(n), np.zeros(n), np.zeros(n, bool), np.zeros(n, bool))
        sense = Sensing(
            obs.ground,
            obs.light,
            obs.proximity,
            obs.odometry[:, 2].copy(),
            obs.holding,
            obs.grip_result,
            b.distance,
            b.bearing,
            b.colour,
            b.valid,
            u,
        )
        params = Params(
            rt.ir_dir,
            float(rt.proximity_range),
            MODE_CODE[p["mode"]],
            float(obs.dt),
            float(p["m"]),
            float(p["k"]),
            float(p["gamma"]),
            float(p["switch_cost"]),
            float(p["speed"]),
            float(p["transfer_reach"]),
            float(p["settle_time"]),
            float(p["object_reach"]),
            bool(p["fold_switch_wait"]),
            p["eq4"] == "swapped",
            p["interface_search"] == "sweep",
        )
        _step(sense, self.memory, params, out)
        left, right, grip, release = out
        return Command(left=left, right=right, grip=grip, release=release, leds=self._leds(obs.holding))

    def _leds(self, holding: np.ndarray) -> np.ndarray:
        """(n, 3) ring colours: role and load, red while switching (LED_TABLE rows)."""
        return _led_colours(self.role, np.asarray(holding, bool), self.state, LED_TABLE)


@numba.njit(cache=True, nogil=True)
def _led_colours(role, holding, state, table):
    """(n, 3) rows of ``table``: harvester, harvester carrying, storer, storer carrying (2 role +
    holding), or row 4 while switching."""
    out = np.empty((len(role), 3))
    for i in range(len(role)):
        row = 4 if state[i] == SWITCHING else 2 * int(role[i]) + int(holding[i])
        out[i] = table[row]
    return out


# --- the state machine, per robot (compiled) -----------------------------------------------------

TURN_APPROACH = math.radians(30)  # turn on the spot above this when approaching a blob
TURN_CRUISE = math.radians(60)


@numba.njit(cache=True, nogil=True)
def _step(sense, memory, params, out):
    """One control cycle of every robot: the Fig. 7 transitions, then the actions. Updates the
    robots' records (``memory``, MEMORY) in place and writes out's left, right, grip and release.

    Args:
        sense: Sensing, the group's readings; memory: (n,) MEMORY records; params: Params;
        out: Outputs, (n,) arrays.
    """
    for i in range(len(memory)):
        r = memory[i]
        all_black, white, light_grey, source, nest = _floor(sense.ground[i], r)
        light = _light(sense.light[i], sense.yaw[i], r, params.sensor_dir)
        r.last_delay = np.nan
        _transitions(r, all_black, source, nest, sense.holding[i], sense.u[i], params)
        _actions(i, r, all_black, white, light_grey, light, sense, params, out)


@numba.njit(cache=True, nogil=True)
def _floor(ground, r):
    """What one robot's ground sensors show: (all_black, white, light_grey, source, nest). Updates
    the robot's last floor crossed (``r.last_floor``)."""
    lo, hi = ground.min(), ground.max()
    all_black = hi < BLACK_BELOW
    # every ground sensor on grey: a border between black and white averages to grey too
    grey = lo > GREY_RANGE[0] and hi < GREY_RANGE[1]
    white = lo > WHITE_ABOVE
    light_grey = lo > LIGHT_GREY_RANGE[0] and hi < LIGHT_GREY_RANGE[1]
    if white:
        r.last_floor = FLOOR_WHITE
    if light_grey:
        r.last_floor = FLOOR_LIGHT_GREY
    if all_black:
        r.last_floor = FLOOR_UNKNOWN
    # source and nest are both grey: what the robot crossed to get there tells them apart
    source = grey and r.last_floor == FLOOR_WHITE
    nest = grey and r.last_floor == FLOOR_LIGHT_GREY
    return all_black, white, light_grey, source, nest


@numba.njit(cache=True, nogil=True)
def _light(readings, yaw, r, sensor_dir):
    """Bearing of the light (rad, robot frame) from one robot's light readings."""
    # a robot that loses sight of the light keeps its last bearing, turned by its odometry
    light, strength = light_one(readings, sensor_dir)
    if strength > LIGHT_SEEN:
        r.light_memory = wrap_one(light + yaw)
    else:
        light = wrap_one(r.light_memory - yaw)
    return light


@numba.njit(cache=True, nogil=True)
def _transitions(r, all_black, source, nest, held, u, params):
    """Fig. 7's transitions of one robot (record ``r``), switching included; ``u`` is its draw."""
    s = r.state
    # harvesters
    if s == TO_SOURCE and source:
        s = HARVESTING
    if s == HARVESTING and held:
        s = TO_INTERFACE_H
    if s == TO_INTERFACE_H and all_black:
        s = WAIT_H
        r.wait = 0.0
    if s == WAIT_H and not held:  # a storer took the object: subtask complete
        _complete(r, HARVEST)
        s = TO_SOURCE
    # storers
    if s == TO_NEST and nest:
        s = STORING
    if s == STORING and not held:
        s = TO_INTERFACE_S
    if s == TO_INTERFACE_S and all_black:
        s = WAIT_S
        r.wait = 0.0
    if s == WAIT_S and held:
        _complete(r, STORE)
        s = TO_NEST
    # waiting, and switching
    waiting = s == WAIT_H or s == WAIT_S
    if waiting:
        r.wait += params.dt
    switch = False
    if waiting and params.mode == MODE_SINGLE:  # one group: every arrival at the interface is a task switch
        switch = True
    elif waiting and params.mode == MODE_METHOD:
        t = r.role
        own, other = (1 - t, t) if params.eq4_swapped else (t, 1 - t)
        switch = u < _switch_probability(r.wait, r.d_hat[own], r.d_hat[other], params.m, params.k, params.gamma)
    if switch:
        # The paper updates d^ "whenever a robot completes a subtask" (Sect. 3.2.2); a wait that
        # ends in a switch completes none (the harvester keeps its object, the storer got none)
        # and is a lower bound of the delay, not a delay: by default it is not folded in.
        if params.fold_switch_wait:
            _fold(r, r.role)
        r.role = 1 - r.role
        s = SWITCHING
        r.wait = 0.0
    elif s == SWITCHING:
        r.wait += params.dt
    if s == SWITCHING and r.wait >= params.switch_cost:
        if r.role == STORE:
            s = TO_NEST if held else WAIT_S
        else:
            s = WAIT_H if held else TO_SOURCE
        r.wait = 0.0
    r.state = s


@numba.njit(cache=True, nogil=True)
def _complete(r, task):
    """A subtask completed at the interface: fold its delay into d^ (``_fold``) and report it."""
    _fold(r, task)
    r.last_delay = r.wait


@numba.njit(cache=True, nogil=True)
def _fold(r, task):
    """Brutschy 2012, Sect. 3.2.2: d^_task <- 0.2 d^_task + 0.8 d, d the wait so far (``r.wait``)."""
    r.d_hat[task] = 0.2 * r.d_hat[task] + 0.8 * r.wait


@numba.njit(cache=True, nogil=True)
def _actions(i, r, all_black, white, light_grey, light, sense, params, out):
    """Robot i's commands in its (new) state: writes out.left/right/grip/release[i]."""
    s = r.state
    # Past the interface: a harvester bound for it (or waiting) on the store side, a storer bound
    # for it on the harvest side: the floor last crossed says which side a robot is on (Sect.
    # 5.1; it is kept over mixed readings at a border and over the grey strips, and forgotten on
    # black), so it turns back. This happens when the interface moves under the robots (Fig. 13)
    # or a robot is pushed across it; storers waiting do the same in ``_wait_s``.
    bound_h = s == TO_INTERFACE_H or s == WAIT_H
    past = (bound_h and r.last_floor == FLOOR_LIGHT_GREY) or (s == TO_INTERFACE_S and r.last_floor == FLOOR_WHITE)
    towards_light = s == TO_NEST or (bound_h and not past) or (s == TO_INTERFACE_S and past)
    goal = light if towards_light else wrap_one(light + np.pi)
    vl, vr = steer_one(_avoiding(i, goal, sense, params), params.speed, TURN_CRUISE)
    still = s == HARVESTING or s == STORING or s == WAIT_H or s == SWITCHING
    # harvesters settle one second into the interface, and go back in if pushed out of it
    if s == WAIT_H and ((all_black and r.wait < params.settle_time) or white or past):
        still = False
    gripping = s == HARVESTING
    out.release[i] = s == STORING
    best_o, best_y = _nearest(i, sense)
    if s == HARVESTING:
        vl, vr, still, gripping = _harvest(i, best_o, vl, vr, sense, params)
    if s == WAIT_S:
        vl, vr, still = _wait_s(i, r, best_y, white, light_grey, light, sense, params)
        gripping = still
    out.grip[i] = gripping
    out.left[i] = 0.0 if still else vl
    out.right[i] = 0.0 if still else vr


@numba.njit(cache=True, nogil=True)
def _avoiding(i, goal, sense, params):
    """Robot i's bearing towards ``goal`` around what its proximity ring sees."""
    return goal_with_avoidance_one(goal, sense.proximity[i], params.sensor_dir, params.proximity_range, 2.0)


@numba.njit(cache=True, nogil=True)
def _nearest(i, sense):
    """Robot i's nearest object mark and nearest yellow ring (blob indices, -1: none)."""
    best_o, best_y = -1, -1
    for j in range(sense.blob_distance.shape[1]):
        if not sense.blob_valid[i, j]:
            continue
        if is_object_mark(sense.blob_colour[i, j]):
            if best_o < 0 or sense.blob_distance[i, j] < sense.blob_distance[i, best_o]:
                best_o = j
        if is_ring(sense.blob_colour[i, j], YELLOW):
            if best_y < 0 or sense.blob_distance[i, j] < sense.blob_distance[i, best_y]:
                best_y = j
    return best_o, best_y


@numba.njit(cache=True, nogil=True)
def _offer(i, sense):
    """Robot i's nearest object mark within 0.2 m of a yellow ring (blob index, -1: none)."""
    return nearest_mark(
        sense.blob_distance[i], sense.blob_bearing[i], sense.blob_colour[i], sense.blob_valid[i], YELLOW, 0.2, True
    )


@numba.njit(cache=True, nogil=True)
def _harvest(i, best_o, vl, vr, sense, params):
    """Robot i harvesting: (left, right, still, gripping)."""
    # harvesters in the source go for an object they see (physical objects); with none in
    # sight they grip where they are (abstract objects), and search when that finds nothing
    still, gripping = True, True
    if best_o >= 0:
        vl, vr = steer_one(sense.blob_bearing[i, best_o], 0.5 * params.speed, TURN_APPROACH)
        still = False
        gripping = sense.blob_distance[i, best_o] <= params.object_reach
    elif sense.grip_result[i] == GRIP_NOTHING_IN_REACH:
        vl, vr = -0.3 * params.speed, 0.3 * params.speed
        still = False
    return vl, vr, still, gripping


@numba.njit(cache=True, nogil=True)
def _sweep_goal(i, side, light, white, light_grey, sense, params):
    """A sweeping storer's goal bearing along the interface on ``side`` (at 45 degrees back in
    when it is off the interface's floor) and its bearing around what the proximity ring sees."""
    along = wrap_one(light + side * 0.5 * np.pi)
    goal = along
    if white:  # the interface lies towards the light
        goal = wrap_one(along - side * 0.25 * np.pi)
    elif light_grey:  # ... away from it
        goal = wrap_one(along + side * 0.25 * np.pi)
    return goal, _avoiding(i, goal, sense, params)


@numba.njit(cache=True, nogil=True)
def _wait_s(i, r, best_y, white, light_grey, light, sense, params):
    """Robot i (record r) waiting as a storer: (left, right, close), close: it stops and grips."""
    # storers in the interface look for a waiting harvester (a yellow blob), or for the
    # object it holds (physical objects: an object mark within 0.2 m of a yellow blob)
    best_offer = _offer(i, sense)
    target, reach = best_y, params.transfer_reach
    if best_offer >= 0:
        target, reach = best_offer, params.object_reach
    close = False
    if target >= 0:
        vl, vr = steer_one(sense.blob_bearing[i, target], 0.5 * params.speed, TURN_APPROACH)
        close = sense.blob_distance[i, target] <= reach
    elif params.search_sweep:
        # nobody in sight: along the interface (at right angles to the light), the other way at an
        # obstacle ahead; out of it, at 45 degrees back in, so the goal is never right behind
        side = r.search_side
        along = wrap_one(light + side * 0.5 * np.pi)
        gx, gy = math.cos(along), math.sin(along)
        for j in range(len(sense.proximity[i])):
            ahead = params.sensor_dir[j, 0] * gx + params.sensor_dir[j, 1] * gy > 0.7
            if ahead and sense.proximity[i, j] < 0.5 * params.proximity_range:
                side = -side
                r.search_side = side
                break
        goal, bearing = _sweep_goal(i, side, light, white, light_grey, sense, params)
        if abs(goal) < 0.5 * np.pi and abs(bearing) > 0.5 * np.pi:
            # the way ahead is blocked (a wall the goal leads into at 45 degrees, nearer than the
            # obstacle check sees): the other way, else the robot turns on the spot for ever
            side = -side
            r.search_side = side
            goal, bearing = _sweep_goal(i, side, light, white, light_grey, sense, params)
        if abs(bearing) > 0.5 * np.pi:  # behind: turn the same way every cycle (no dithering about +-180 deg)
            bearing = side * abs(bearing)
        vl, vr = steer_one(bearing, 0.5 * params.speed, TURN_CRUISE)
    elif white or light_grey:  # out of the interface: back in
        back = light if white else wrap_one(light + np.pi)
        vl, vr = steer_one(_avoiding(i, back, sense, params), 0.5 * params.speed, TURN_CRUISE)
    else:  # nobody in sight: stay in the interface, turning slowly
        vl, vr = -0.2 * params.speed, 0.2 * params.speed
    return vl, vr, close


class FixedAllocation(InterfaceDelay):
    """The interface-delay state machine with a fixed allocation: ``n_store`` storers, no
    switching (a Brutschy 2012 baseline)."""

    PARAMS = {**InterfaceDelay.PARAMS, "mode": "fixed", "first_role": "store"}


class SingleGroup(InterfaceDelay):
    """The interface-delay state machine as one group: every robot does both subtasks and pays
    c_s at the interface each time, never transferring (a Brutschy 2012 baseline)."""

    PARAMS = {**InterfaceDelay.PARAMS, "mode": "single"}
