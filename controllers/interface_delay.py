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
control cycle, as ARGoS runs a controller's ControlStep per robot.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from controllers.behaviours import goal_with_avoidance_one, light_one, steer_one, wrap_one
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

MODES = ("method", "fixed", "single")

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


@numba.vectorize(["float64(float64, float64, float64, float64, float64, float64)"], cache=True)
def _switch_probability(d, d_own, d_other, m, k, gamma):
    r = d_own * max(d_own, d_other) / d_other  # Eqs. 4-5
    theta = (d / r - m) / k  # Eq. 3
    # Eq. 2: gamma / (1 + e^-theta), without overflow for small k
    if theta >= 0:
        return gamma / (1.0 + math.exp(-theta))
    e = math.exp(theta)
    return gamma * e / (1.0 + e)


def switch_probability(d, d_own, d_other, m: float, k: float, gamma: float) -> np.ndarray:
    """Brutschy 2012, Eqs. 2-5: probability of switching from subtask i to j in one control cycle.

    Args:
        d: d_ij, the interface delay so far, s (control cycles / nu).
        d_own: the robot's average interface delay in its own subtask, d^_ij, s.
        d_other: its average interface delay in the other subtask, d^_ji, s.
        m: shift of the sigmoid; k: its steepness; gamma: the largest probability per cycle.

    Returns:
        p_ij = gamma / (1 + exp(-theta)), theta = (d / r - m) / k, r = d^_ij max(d^_ij, d^_ji) / d^_ji.
    """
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
        m, k, gamma: the method's shift, steepness and largest per-cycle probability (Eqs. 2-3).
        switch_cost: c_s, seconds a robot waits after switching.
        speed: cruise speed, m/s.
        n_store: storers at the start (default: all: the robots start in the nest).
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
        "n_store": None,
        "transfer_reach": 0.14,
        "delay_init": [0.0, 10.0],
        "settle_time": 1.0,
        "object_reach": 0.115,
    }

    def __init__(self, n, robot, params, rng):
        super().__init__(n, robot, params, rng)
        if self.params["mode"] not in ("method", "fixed", "single"):
            raise ValueError(f"controller param mode = {self.params['mode']!r}: allowed method, fixed, single")
        n_store = self.params["n_store"]
        if n_store is not None and not 0 <= int(n_store) <= n:
            raise ValueError(f"controller param n_store = {n_store} must be in [0, {n}]")
        self.reset(None)

    @property
    def task(self) -> np.ndarray:
        """(n,) the subtask each robot works on: 0 harvest, 1 store (Brutschy's g_h, g_s)."""
        return self.role

    def reset(self, ids=None) -> None:
        n = self.n
        ids = np.arange(n) if ids is None else np.asarray(ids)
        if not hasattr(self, "role"):
            self.role = np.zeros(n, dtype=np.int8)
            self.wait = np.zeros(n)  # seconds in the current wait / switch
            self.d_hat = np.zeros((n, 2))  # average interface delay per subtask, s
            self.state = np.zeros(n, dtype=np.int16)
            self.last_delay = np.full(n, np.nan)
            self.light_memory = np.zeros(n)  # last light bearing seen, in the odometry frame
            self.last_floor = np.full(n, FLOOR_UNKNOWN, dtype=np.int8)
        n_store = n if self.params["n_store"] is None else int(self.params["n_store"])
        roles = np.where(np.arange(n) < n_store, STORE, HARVEST).astype(np.int8)
        self.role[ids] = roles[ids]
        lo, hi = self.params["delay_init"]
        # U(lo, hi]: 1 - U[0, 1) lies in (0, 1]
        self.d_hat[ids] = lo + (hi - lo) * (1.0 - self.rng.random((len(ids), 2)))
        self.state[ids] = np.where(self.role[ids] == STORE, TO_INTERFACE_S, TO_SOURCE)
        self.wait[ids] = 0.0
        self.last_delay[ids] = np.nan
        self.light_memory[ids] = 0.0
        self.last_floor[ids] = FLOOR_UNKNOWN

    # --- the state machine ------------------------------------------------------------------

    def step(self, obs: Observation) -> Command:
        p, n = self.params, self.n
        rt = self.robot
        b = obs.blobs
        # the method's draw for every robot and cycle (used where a robot waits)
        u = self.rng.random(n) if p["mode"] == "method" else np.zeros(n)
        left, right = np.zeros(n), np.zeros(n)
        grip, release = np.zeros(n, bool), np.zeros(n, bool)
        _step(
            self.state,
            self.role,
            self.wait,
            self.d_hat,
            self.last_delay,
            self.last_floor,
            self.light_memory,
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
            rt.ir_dir,
            float(rt.proximity_range),
            MODES.index(p["mode"]),
            float(obs.dt),
            float(p["m"]),
            float(p["k"]),
            float(p["gamma"]),
            float(p["switch_cost"]),
            float(p["speed"]),
            float(p["transfer_reach"]),
            float(p["settle_time"]),
            float(p["object_reach"]),
            left,
            right,
            grip,
            release,
        )
        return Command(left=left, right=right, grip=grip, release=release, leds=self._leds(obs.holding))

    def _leds(self, holding: np.ndarray) -> np.ndarray:
        """(n, 3) ring colours: role and load, red while switching (LED_TABLE rows)."""
        row = 2 * self.role.astype(int) + holding.astype(int)  # harvester, +carrying, storer, +carrying
        row = np.where(self.state == SWITCHING, 4, row)
        return LED_TABLE[row]


# --- the state machine, per robot (compiled) -----------------------------------------------------

TURN_APPROACH = math.radians(30)  # turn on the spot above this when approaching a blob
TURN_CRUISE = math.radians(60)


@numba.njit(cache=True, nogil=True)
def _is_object(colour) -> bool:
    """An object's colour mark: LED colours are pure (each channel 0 or 1), marks are not."""
    for c in range(3):
        if 0.2 < colour[c] < 0.8:
            return True
    return False


@numba.njit(cache=True, nogil=True)
def _is_yellow(colour) -> bool:
    """A waiting harvester's ring (harvester carrying: yellow)."""
    return colour[0] > 0.5 and colour[1] > 0.8 and colour[2] < 0.5


@numba.njit(cache=True, nogil=True)
def _step(
    state, role, wait, d_hat, last_delay, last_floor, light_memory,
    ground, light_readings, proximity, yaw, holding, grip_result,
    blob_distance, blob_bearing, blob_colour, blob_valid, u,
    sensor_dir, proximity_range, mode, dt, m, k, gamma, switch_cost,
    speed, transfer_reach, settle_time, object_reach,
    left, right, grip, release,
):  # fmt: skip
    """One control cycle of every robot: the Fig. 7 transitions, then the actions. Updates the
    robots' state arrays in place and writes left, right, grip and release."""
    n, nb = len(state), blob_distance.shape[1]
    for i in range(n):
        lo, hi = ground[i].min(), ground[i].max()
        all_black = hi < BLACK_BELOW
        # every ground sensor on grey: a border between black and white averages to grey too
        grey = lo > GREY_RANGE[0] and hi < GREY_RANGE[1]
        white = lo > WHITE_ABOVE
        light_grey = lo > LIGHT_GREY_RANGE[0] and hi < LIGHT_GREY_RANGE[1]
        if white:
            last_floor[i] = FLOOR_WHITE
        if light_grey:
            last_floor[i] = FLOOR_LIGHT_GREY
        if all_black:
            last_floor[i] = FLOOR_UNKNOWN
        # source and nest are both grey: what the robot crossed to get there tells them apart
        source = grey and last_floor[i] == FLOOR_WHITE
        nest = grey and last_floor[i] == FLOOR_LIGHT_GREY
        # a robot that loses sight of the light keeps its last bearing, turned by its odometry
        light, strength = light_one(light_readings[i], sensor_dir)
        if strength > LIGHT_SEEN:
            light_memory[i] = wrap_one(light + yaw[i])
        else:
            light = wrap_one(light_memory[i] - yaw[i])
        held = holding[i]
        s = state[i]
        last_delay[i] = np.nan

        # transitions ------------------------------------------------------------------------
        # harvesters
        if s == TO_SOURCE and source:
            s = HARVESTING
        if s == HARVESTING and held:
            s = TO_INTERFACE_H
        if s == TO_INTERFACE_H and all_black:
            s = WAIT_H
            wait[i] = 0.0
        if s == WAIT_H and not held:  # a storer took the object: subtask complete
            _complete(d_hat, last_delay, wait, i, HARVEST)
            s = TO_SOURCE
        # storers
        if s == TO_NEST and nest:
            s = STORING
        if s == STORING and not held:
            s = TO_INTERFACE_S
        if s == TO_INTERFACE_S and all_black:
            s = WAIT_S
            wait[i] = 0.0
        if s == WAIT_S and held:
            _complete(d_hat, last_delay, wait, i, STORE)
            s = TO_NEST
        # waiting, and switching
        waiting = s == WAIT_H or s == WAIT_S
        if waiting:
            wait[i] += dt
        switch = False
        if waiting and mode == 2:  # one group: every arrival at the interface is a task switch
            switch = True
        elif waiting and mode == 0:
            r = role[i]
            switch = u[i] < _switch_probability(wait[i], d_hat[i, r], d_hat[i, 1 - r], m, k, gamma)
        if switch:
            role[i] = 1 - role[i]
            s = SWITCHING
            wait[i] = 0.0
        elif s == SWITCHING:
            wait[i] += dt
        if s == SWITCHING and wait[i] >= switch_cost:
            if role[i] == STORE:
                s = TO_NEST if held else WAIT_S
            else:
                s = WAIT_H if held else TO_SOURCE
            wait[i] = 0.0
        state[i] = s

        # actions ----------------------------------------------------------------------------
        goal = light if (s == TO_INTERFACE_H or s == TO_NEST or s == WAIT_H) else wrap_one(light + np.pi)
        bearing = goal_with_avoidance_one(goal, proximity[i], sensor_dir, proximity_range, 2.0)
        vl, vr = steer_one(bearing, speed, TURN_CRUISE)
        still = s == HARVESTING or s == STORING or s == WAIT_H or s == SWITCHING
        # harvesters settle one second into the interface, and go back in if pushed out of it
        if s == WAIT_H and ((all_black and wait[i] < settle_time) or white):
            still = False
        gripping = s == HARVESTING
        release[i] = s == STORING
        # the nearest object mark, the nearest yellow ring, and the nearest object next to one
        best_o, best_y, best_offer = -1, -1, -1
        for j in range(nb):
            if not blob_valid[i, j]:
                continue
            if _is_object(blob_colour[i, j]):
                if best_o < 0 or blob_distance[i, j] < blob_distance[i, best_o]:
                    best_o = j
            if _is_yellow(blob_colour[i, j]):
                if best_y < 0 or blob_distance[i, j] < blob_distance[i, best_y]:
                    best_y = j
        if s == HARVESTING:
            # harvesters in the source go for an object they see (physical objects); with none in
            # sight they grip where they are (abstract objects), and search when that finds nothing
            if best_o >= 0:
                vl, vr = steer_one(blob_bearing[i, best_o], 0.5 * speed, TURN_APPROACH)
                still = False
                gripping = blob_distance[i, best_o] <= object_reach
            elif grip_result[i] == GRIP_NOTHING_IN_REACH:
                vl, vr = -0.3 * speed, 0.3 * speed
                still = False
        if s == WAIT_S:
            # storers in the interface look for a waiting harvester (a yellow blob), or for the
            # object it holds (physical objects: an object mark within 0.2 m of a yellow blob)
            for j in range(nb):
                if not (blob_valid[i, j] and _is_object(blob_colour[i, j])):
                    continue
                if best_offer >= 0 and blob_distance[i, j] >= blob_distance[i, best_offer]:
                    continue
                xj = blob_distance[i, j] * math.cos(blob_bearing[i, j])
                yj = blob_distance[i, j] * math.sin(blob_bearing[i, j])
                for q in range(nb):
                    if blob_valid[i, q] and _is_yellow(blob_colour[i, q]):
                        xq = blob_distance[i, q] * math.cos(blob_bearing[i, q])
                        yq = blob_distance[i, q] * math.sin(blob_bearing[i, q])
                        if (xj - xq) ** 2 + (yj - yq) ** 2 < 0.2**2:
                            best_offer = j
                            break
            target, reach = best_y, transfer_reach
            if best_offer >= 0:
                target, reach = best_offer, object_reach
            if target >= 0:
                vl, vr = steer_one(blob_bearing[i, target], 0.5 * speed, TURN_APPROACH)
                if blob_distance[i, target] <= reach:
                    still = True
                    gripping = True
            elif white or light_grey:  # out of the interface: back in
                back = light if white else wrap_one(light + np.pi)
                vl, vr = steer_one(
                    goal_with_avoidance_one(back, proximity[i], sensor_dir, proximity_range, 2.0),
                    0.5 * speed,
                    TURN_CRUISE,
                )
            else:  # nobody in sight: stay in the interface, turning slowly
                vl, vr = -0.2 * speed, 0.2 * speed
        grip[i] = gripping
        left[i] = 0.0 if still else vl
        right[i] = 0.0 if still else vr


@numba.njit(cache=True, nogil=True)
def _complete(d_hat, last_delay, wait, i, task):
    """Brutschy 2012, Sect. 3.2.2: d^ <- 0.2 d^ + 0.8 d when a subtask completes."""
    d_hat[i, task] = 0.2 * d_hat[i, task] + 0.8 * wait[i]
    last_delay[i] = wait[i]
