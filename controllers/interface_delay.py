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
"""

from __future__ import annotations

import numpy as np
from scipy.special import expit

from controllers.behaviours import goal_with_avoidance, light_direction, steer, wrap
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

#: States that head for the light (the others head away from it), and states standing still.
TOWARD_LIGHT = np.isin(np.arange(len(STATES)), (TO_INTERFACE_H, TO_NEST, WAIT_H))
STANDING = np.isin(np.arange(len(STATES)), (HARVESTING, STORING, WAIT_H, SWITCHING))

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


def _object_blobs(blobs) -> np.ndarray:
    """(n, k) blobs that are objects' colour marks: LED colours are pure (each channel 0 or 1),
    marks are not."""
    mid = (blobs.colour > 0.2) & (blobs.colour < 0.8)
    return blobs.valid & mid.any(axis=2)


def _nearest(blobs, mask: np.ndarray, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For each robot, whether a blob in ``mask`` is seen (and the robot is in ``rows``), and the
    nearest one's distance and bearing."""
    dist = np.where(mask, blobs.distance, np.inf)
    best = np.argmin(dist, axis=1)
    idx = np.arange(len(best))
    d = dist[idx, best]
    return rows & np.isfinite(d), d, blobs.bearing[idx, best]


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
    d, d_own, d_other = (np.asarray(x, float) for x in (d, d_own, d_other))
    r = d_own * np.maximum(d_own, d_other) / d_other  # Eqs. 4-5
    theta = (d / r - m) / k  # Eq. 3
    return gamma * expit(theta)  # Eq. 2: gamma / (1 + e^-theta), without overflow for small k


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
        p, n, dt = self.params, self.n, obs.dt
        rt = self.robot
        all_black = obs.ground.max(axis=1) < BLACK_BELOW
        # every ground sensor on grey: a border between black and white averages to grey too
        grey = np.all((obs.ground > GREY_RANGE[0]) & (obs.ground < GREY_RANGE[1]), axis=1)
        white = obs.ground.min(axis=1) > WHITE_ABOVE
        light_grey = np.all((obs.ground > LIGHT_GREY_RANGE[0]) & (obs.ground < LIGHT_GREY_RANGE[1]), axis=1)
        self.last_floor[white] = FLOOR_WHITE
        self.last_floor[light_grey] = FLOOR_LIGHT_GREY
        self.last_floor[all_black] = FLOOR_UNKNOWN
        # source and nest are both grey: what the robot crossed to get there tells them apart
        source = grey & (self.last_floor == FLOOR_WHITE)
        nest = grey & (self.last_floor == FLOOR_LIGHT_GREY)
        light, strength = light_direction(obs, rt)
        # a robot that loses sight of the light keeps its last bearing, turned by its odometry
        yaw = obs.odometry[:, 2]
        seen = strength > LIGHT_SEEN
        self.light_memory = np.where(seen, wrap(light + yaw), self.light_memory)
        light = np.where(seen, light, wrap(self.light_memory - yaw))
        holding = obs.holding
        s = self.state
        self.last_delay[:] = np.nan

        # transitions ------------------------------------------------------------------------
        # harvesters
        s[(s == TO_SOURCE) & source] = HARVESTING
        s[(s == HARVESTING) & holding] = TO_INTERFACE_H
        arrive_h = (s == TO_INTERFACE_H) & all_black
        s[arrive_h] = WAIT_H
        self.wait[arrive_h] = 0.0
        handed = (s == WAIT_H) & ~holding  # a storer took the object: subtask complete
        self._complete(handed, HARVEST)
        s[handed] = TO_SOURCE
        # storers
        s[(s == TO_NEST) & nest] = STORING
        s[(s == STORING) & ~holding] = TO_INTERFACE_S
        arrive_s = (s == TO_INTERFACE_S) & all_black
        s[arrive_s] = WAIT_S
        self.wait[arrive_s] = 0.0
        received = (s == WAIT_S) & holding
        self._complete(received, STORE)
        s[received] = TO_NEST
        # waiting, and switching
        waiting = (s == WAIT_H) | (s == WAIT_S)
        self.wait[waiting] += dt
        if p["mode"] == "single":
            switch = waiting.copy()  # one group: every arrival at the interface is a task switch
        elif p["mode"] == "method":
            own = self.d_hat[np.arange(n), self.role]
            other = self.d_hat[np.arange(n), 1 - self.role]
            prob = switch_probability(self.wait, own, other, p["m"], p["k"], p["gamma"])
            switch = waiting & (self.rng.random(n) < prob)
        else:
            switch = np.zeros(n, bool)
        if np.any(switch):
            self.role[switch] = 1 - self.role[switch]
            s[switch] = SWITCHING
            self.wait[switch] = 0.0
        switching = s == SWITCHING
        self.wait[switching] += dt * (~switch[switching])
        done = switching & (self.wait >= p["switch_cost"])
        s[done & (self.role == STORE) & holding] = TO_NEST
        s[done & (self.role == STORE) & ~holding] = WAIT_S
        s[done & (self.role == HARVEST) & holding] = WAIT_H
        s[done & (self.role == HARVEST) & ~holding] = TO_SOURCE
        self.wait[done] = 0.0

        # actions ----------------------------------------------------------------------------
        goal = np.where(TOWARD_LIGHT[s], light, wrap(light + np.pi))
        left, right = steer(goal_with_avoidance(goal, obs, rt), p["speed"])
        still = STANDING[s]
        # harvesters settle one second into the interface, and go back in if pushed out of it
        wait_h = s == WAIT_H
        moving_in = wait_h & ((all_black & (self.wait < p["settle_time"])) | white)
        still &= ~moving_in
        grip = s == HARVESTING
        release = s == STORING
        b = obs.blobs
        objects = _object_blobs(b)
        # harvesters in the source go for an object they see (physical objects); with none in
        # sight they grip where they are (abstract objects), and search when that finds nothing
        harvesting = s == HARVESTING
        if np.any(harvesting & objects.any(axis=1)):
            seen_o, d_o, b_o = _nearest(b, objects, harvesting)
            l_go, r_go = steer(b_o, 0.5 * p["speed"], turn_in_place=np.radians(30))
            left, right = np.where(seen_o, l_go, left), np.where(seen_o, r_go, right)
            still &= ~seen_o
            grip = (harvesting & ~seen_o) | (seen_o & (d_o <= p["object_reach"]))
        lost = harvesting & ~objects.any(axis=1) & (obs.grip_result == GRIP_NOTHING_IN_REACH)
        if np.any(lost):
            left, right = np.where(lost, -0.3 * p["speed"], left), np.where(lost, 0.3 * p["speed"], right)
            still &= ~lost
        # storers in the interface look for a waiting harvester (a yellow blob), or for the object
        # it holds (physical objects), and go to it
        searching = s == WAIT_S
        if np.any(searching):
            yellow = b.valid & (b.colour[..., 0] > 0.5) & (b.colour[..., 1] > 0.8) & (b.colour[..., 2] < 0.5)
            seen, d_best, bearing = _nearest(b, yellow, searching)
            reach = np.full(n, float(p["transfer_reach"]))
            # an object is worth going for only in a waiting harvester's gripper (next to a yellow blob)
            dist = np.where(b.valid, b.distance, 1e6)
            x, y = dist * np.cos(b.bearing), dist * np.sin(b.bearing)
            near = (x[:, :, None] - x[:, None, :]) ** 2 + (y[:, :, None] - y[:, None, :]) ** 2 < 0.2**2
            offered = objects & (near & yellow[:, None, :]).any(axis=2)
            seen_o, d_o, b_o = _nearest(b, offered, searching)
            d_best, bearing = np.where(seen_o, d_o, d_best), np.where(seen_o, b_o, bearing)
            reach = np.where(seen_o, p["object_reach"], reach)
            seen |= seen_o
            l_go, r_go = steer(bearing, 0.5 * p["speed"], turn_in_place=np.radians(30))
            close = seen & (d_best <= reach)
            left = np.where(seen, l_go, left)
            right = np.where(seen, r_go, right)
            # nobody in sight: stay in the interface, turning slowly; out of it: back in
            idle = searching & ~seen
            left = np.where(idle, -0.2 * p["speed"], left)
            right = np.where(idle, 0.2 * p["speed"], right)
            out_white, out_grey = idle & white, idle & light_grey
            if np.any(out_white | out_grey):
                back = np.where(out_white, light, wrap(light + np.pi))
                l_back, r_back = steer(goal_with_avoidance(back, obs, rt), 0.5 * p["speed"])
                left = np.where(out_white | out_grey, l_back, left)
                right = np.where(out_white | out_grey, r_back, right)
            still |= close
            grip = grip | close
        left = np.where(still, 0.0, left)
        right = np.where(still, 0.0, right)
        return Command(left=left, right=right, grip=grip, release=release, leds=self._leds(holding))

    def _complete(self, rows: np.ndarray, task: int) -> None:
        """Brutschy 2012, Sect. 3.2.2: d^ <- 0.2 d^ + 0.8 d when a subtask completes."""
        if np.any(rows):
            self.d_hat[rows, task] = 0.2 * self.d_hat[rows, task] + 0.8 * self.wait[rows]
            self.last_delay[rows] = self.wait[rows]

    def _leds(self, holding: np.ndarray) -> np.ndarray:
        """(n, 3) ring colours: role and load, red while switching (LED_TABLE rows)."""
        row = 2 * self.role.astype(int) + holding.astype(int)  # harvester, +carrying, storer, +carrying
        row = np.where(self.state == SWITCHING, 4, row)
        return LED_TABLE[row]
