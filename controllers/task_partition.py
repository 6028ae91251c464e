"""Pini et al. 2013: foot-bots that partition object transport by estimating its cost.

A robot searches for objects by random walk, approaches one it sees (LEDs blue, so that others
keep off it), waits the grip time and grips it; it carries the object towards the nest (the
three lights) while keeping an odometry estimate of the pick-up point, for the partition length
L_i it selected at the grip (or to the nest for L_np); it releases the object there and returns
to the estimate by odometry, ignoring objects on the way; there it performs a neighbourhood
search (a random walk kept within ``search_radius`` of the estimate) until it sees an object.
It gets lost (and random-walks again) when the search finds nothing for ``search_time`` s, or
when its estimated distance to the target has not decreased for ``unreachable_time`` s (Figs. 1
and 4; Sect. 4.2).

Algorithms (``algorithm``):
    cost_based: 𝕃 from the robot's D̂ (Eqs. 1-2), costs Ĉ_i updated at every grip (Eqs. 3-4),
        the next L_i chosen by epsilon-greedy (Sect. 3.3).
    fixed: one L for every robot and trip (``L``; "fixed X").
    never_partition: L_np on every trip (fixed with L = L_np).
    random_init: the first trip goes to the nest; D̂ + 10 % builds 𝕃; one L_i drawn then is kept
        for the rest of the run.

The odometry drift is the actuator's (Alg. 1, ``swarm_mj.actuation``): mu is redrawn at every
grip; the odometry the controller reads integrates the commanded speeds.

The state machine runs per robot in compiled code (``_step``, numba), one call per control
cycle for the group. Each robot's memory is one record of ``MEMORY``; the cost tables are rows
of ``TaskPartition.cost`` (index 0: L_np, index i >= 1: L_i = i Δ).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np
from swarm_mj.controllers.behaviours import BLUE, goal_with_avoidance_one, light_one, nearest_mark, steer_one, wrap_one

from swarm_mj.control import GRIP_NOTHING_IN_REACH, Command, Controller, Observation

(EXPLORE, APPROACH, GRIP_WAIT, TO_NEST, RETURN, SEARCH) = range(6)
STATES = ("explore", "approach", "grip_wait", "to_nest", "return", "search")

ALGORITHMS = ("cost_based", "fixed", "never_partition", "random_init")
COST_BASED, FIXED, NEVER, RANDOM_INIT = range(4)
#: How a new L_i's cost is initialised (``initial_cost_mode``).
INITIAL_COST_MODES = ("uniform", "known_mean", "first_measured")
UNIFORM, KNOWN_MEAN, FIRST_MEASURED = range(3)
#: Which L_i the index recomputed at the nest is (``nest_index``): the nearest to the distance
#: travelled, or the next shorter one (the longest L_i not beyond it).
NEST_INDEX_MODES = ("nearest", "shorter")
NEAREST, SHORTER = range(2)
#: What a trip with L_np that reached the nest updates (``np_update``): L_np itself, with the
#: distance travelled as its length in Eq. 4, or the index recomputed from that distance like any
#: trip's, with D̂ as L_np's length.
NP_UPDATE_MODES = ("own", "recomputed")
OWN, RECOMPUTED = range(2)
#: Where the drawn grip time starts (``grip_time_from``): when the robot has reached the object
#: (the wait is added after the approach), or when it perceived it (the approach is part of it).
GRIP_TIME_FROM = ("arrival", "perception")

#: Largest number of entries of a cost table (L_np and L_1 ... L_{MAX_L - 1}).
MAX_L = 64
#: The selected index that means "no selection this cycle" in ``MEMORY.selected``.
NO_SELECTION = -1

#: Nest: the mean of the ground sensors below this (the nest is black, the floor light grey).
NEST_BELOW = 0.3
#: An object mark within this distance of a blue LED ring is someone else's (m).
TAKEN_WITHIN = 0.22
#: Below this strength the light is taken as unseen.
LIGHT_SEEN = 1e-3
TURN_CRUISE = math.radians(60)
TURN_APPROACH = math.radians(20)
#: An approach that has not led to a grip after this long is given up (s) ...
APPROACH_TIMEOUT = 30.0
#: ... and objects are then ignored for this long (s), so the robot can leave.
IGNORE_AFTER_FAILURE = 10.0

#: One robot's memory (the controller's state arrays are views of its fields).
MEMORY = np.dtype(
    [
        ("state", np.int16),
        ("back_to", np.int16),  # where a failed approach returns: EXPLORE or SEARCH
        ("t_state", np.float64),  # s in the current state
        ("heading", np.float64),  # random-walk heading, odometry frame
        ("grip_wait", np.float64),  # the drawn grip time of the current grip, s
        ("unseen", np.float64),  # s the approached object has not been seen
        ("ignore", np.float64),  # s left during which objects are ignored (after a failed approach)
        ("target", np.float64, (2,)),  # the pick-up point, odometry frame
        ("best_dist", np.float64),  # smallest estimated distance to the target on this return
        ("since_progress", np.float64),  # s since best_dist last decreased
        ("d_hat", np.float64),  # D̂, the estimated source-nest distance, m
        ("n_L", np.int32),  # N of Eq. 1 (entries 0 .. N - 1 of the cost table are valid)
        ("sel", np.int32),  # the index selected at the last grip (0: L_np), -1: none yet
        ("chosen", np.int32),  # random_init: the index kept for the run, -1: not drawn yet
        ("theta_n", np.float64),  # navigation time of the current subtask, s
        ("theta_g", np.float64),  # approach-and-grip time, s
        ("theta_rw", np.float64),  # random-walk time after getting lost, s
        ("has_subtask", np.bool_),  # a subtask is under way (its cost is updated at the next grip)
        ("selected", np.int32),  # the index selected this cycle, NO_SELECTION otherwise
        ("new_from", np.int32),  # first new cost-table index this cycle (D̂ grew), -1 otherwise
        ("need_grip_time", np.bool_),  # a grip wait starts this cycle: the controller draws it
        ("lost", np.int32),  # times lost so far
        ("rw_time", np.float64),  # random walk so far, s (lost or searching before any object)
        ("t_seen", np.float64),  # s since the object approached or gripped now was perceived
        ("travelled", np.float64),  # the estimated distance from the pick-up point to the nest on this trip, m
        ("sel_updates", np.int32),  # cost_based: updates the selected entry had had when it was selected
        ("sel_fewest", np.bool_),  # cost_based: the selected entry had the fewest updates of the table
    ],
    align=True,
)


# --- the paper's equations, public --------------------------------------------------------------


@numba.njit(cache=True, nogil=True)
def partition_count(d_hat: float, delta: float) -> int:
    """Pini 2013, Eq. 1: N = ceil(D̂ / Δ), the number of entries of 𝕃 (L_np included); 1 when
    D̂ = 0 (𝕃 holds only L_np)."""
    if d_hat <= 0.0:
        return 1
    return max(int(math.ceil(d_hat / delta - 1e-9)), 1)


def partition_lengths(d_hat: float, delta: float = 0.5) -> np.ndarray:
    """Pini 2013, Eqs. 1-2: the partition lengths L_i = Δ i, i = 1 ... N - 1, of the set 𝕃 (m);
    L_np, the unpartitioned trip, completes the set."""
    return delta * np.arange(1, partition_count(float(d_hat), float(delta)))


@numba.njit(cache=True, nogil=True)
def subtask_cost(d_hat: float, length: float, theta_n: float, theta_g: float, theta_rw: float) -> float:
    """Pini 2013, Eq. 4: C̄ = D̂ / L_i (Θ_n + Θ_g) + Θ_rw, the cost (s) of the last subtask
    scaled to the whole task. ``length`` is L_i (m); for L_np it is D̂ (one subtask covers it)."""
    ratio = 1.0 if length <= 0.0 else d_hat / length
    return ratio * (theta_n + theta_g) + theta_rw


@numba.njit(cache=True, nogil=True)
def update_cost(c_prev: float, c_bar: float, alpha: float) -> float:
    """Pini 2013, Eq. 3: Ĉ_i = (1 - α) Ĉ'_i + α C̄."""
    return (1.0 - alpha) * c_prev + alpha * c_bar


@numba.njit(cache=True, nogil=True)
def epsilon_greedy(costs: np.ndarray, count: int, epsilon: float, u_explore: float, u_pick: float) -> int:
    """Pini 2013, Sect. 3.3: with probability 1 - ε the index of the smallest cost among the
    first ``count`` entries, else one of them uniformly (``u_explore``, ``u_pick``: U[0, 1) draws)."""
    if u_explore < epsilon:
        return min(int(u_pick * count), count - 1)
    best = 0
    for i in range(1, count):
        if costs[i] < costs[best]:
            best = i
    return best


@numba.njit(cache=True, nogil=True)
def travelled_index(distance: float, d_hat: float, delta: float, shorter: bool = False) -> int:
    """Pini 2013, Sect. 3.2.2: the index of 𝕃 recomputed from the distance actually travelled
    when the robot reached the nest: L_np (0) when it is longer than every L_i (more than
    Δ (N - 1)), else the nearest L_i = Δ i; with ``shorter`` the next shorter one instead (the
    longest L_i not beyond the distance: the paper's "a smaller L_i"); at least L_1."""
    n = partition_count(d_hat, delta)
    if distance > delta * (n - 1):
        return 0
    offset = 1e-9 if shorter else 0.5
    return min(max(int(math.floor(distance / delta + offset)), 1), n - 1)


@numba.njit(cache=True, nogil=True)
def partition_length(index: int, d_hat: float, delta: float = 0.5, travelled: float = -1.0) -> float:
    """The length (m) of entry ``index`` of a cost table, as Eq. 4's L_i: Δ i (Pini 2013, Eq. 2);
    for L_np (index 0; our reading) the distance ``travelled`` to the nest, at least Δ, so that
    D̂ / L scales the trip to the task as for an L_i, or D̂ (the ratio 1) when it is not known (< 0)."""
    if index > 0:
        return delta * index
    if travelled >= 0.0:
        return max(travelled, delta)
    return d_hat


# --- the controller -------------------------------------------------------------------------------


class Sensing(NamedTuple):
    """One control cycle's readings of a group (a row per robot), for ``_step``."""

    ground: np.ndarray
    light: np.ndarray
    proximity: np.ndarray
    odometry: np.ndarray
    holding: np.ndarray
    grip_result: np.ndarray
    blob_distance: np.ndarray
    blob_bearing: np.ndarray
    blob_colour: np.ndarray
    blob_valid: np.ndarray
    u: np.ndarray  # (n, 4) U[0, 1) draws: turn?, turn angle, explore?, pick


class Params(NamedTuple):
    """The robot type's sensor geometry and the controller's parameters, for ``_step``."""

    sensor_dir: np.ndarray
    proximity_range: float
    algorithm: int
    dt: float
    speed: float
    turn_probability: float
    max_turn: float
    search_radius: float
    search_time: float
    unreachable_time: float
    object_reach: float
    delta: float
    alpha: float
    epsilon: float
    fixed_L: float  # m; 0: L_np
    d_hat_margin: float  # random_init: D̂ = (1 + margin) d after the first trip
    initial_cost_mode: int  # UNIFORM, KNOWN_MEAN or FIRST_MEASURED
    ignore_objects_on_return: bool  # objects count only from the neighbourhood search on
    nest_index: int  # NEAREST or SHORTER
    np_update: int  # OWN or RECOMPUTED


class Outputs(NamedTuple):
    """The commands ``_step`` writes, (n,) each."""

    left: np.ndarray
    right: np.ndarray
    grip: np.ndarray
    release: np.ndarray
    blue: np.ndarray


class TaskPartition(Controller):
    """The foraging robots of Pini et al. 2013 (see the module docstring), batched over a group.

    Params:
        algorithm: "cost_based", "fixed", "never_partition" or "random_init".
        L: m, the partition length of ``fixed`` (0 or "np": L_np).
        delta: Δ of Eqs. 1-2, m (Pini 2013: 0.5).
        alpha: α of Eq. 3 (0.25).
        epsilon: ε of the epsilon-greedy choice (0).
        initial_cost: [low, high) of the random cost (s) a new L_i joins with.
        initial_cost_mode: "uniform" (a new L_i joins with its random draw from initial_cost alone)
            or "known_mean" (with the mean of the robot's measured costs Ĉ, those updated at least
            once, plus its draw; the entries that joined before any cost was measured are lifted
            by the first measured C̄ of Eq. 4 when it comes): costs on the scale of measured ones;
            or "first_measured" (an entry's first measured C̄ replaces its random draw instead of
            being averaged into it by Eq. 3: the draws only order the untried entries).
        ignore_objects_on_return: true (Pini 2013, Fig. 4): a returning robot ignores every object
            until the neighbourhood search at the target starts (within 0.1 m of it); false: it
            takes objects again once within search_radius of its target.
        nest_index: the index recomputed at the nest from the distance travelled when the selected
            L_i was not reached (cost_based): "nearest" (the L_i nearest to it) or "shorter" (the
            next shorter L_i: the longest not beyond it, at least L_1); L_np either way when the
            distance exceeds every L_i.
        np_update: what a trip with L_np updates (cost_based): "own" (L_np, its length in Eq. 4
            the distance travelled to the nest, at least Δ, or D̂ if the nest was not reached) or
            "recomputed" (the index recomputed from the distance travelled like an L_i trip's;
            L_np's length D̂). With "recomputed" an L_np trip shorter than the longest L_i updates
            an L_i, so once D̂ exceeds the trips' length by Δ / 2, L_np's cost is never updated.
        grip_time_from: "arrival" (the drawn grip time is waited after the robot reached the
            object) or "perception" (the draw spans from the moment the object was perceived to
            the grip, as the paper's samples do: the wait after arriving is the draw less the time
            spent since then, at least 0).
        random_init_margin: random_init adds this fraction to its first D̂ (0.1).
        speed: cruise speed, m/s (0.1).
        turn_probability, max_turn_deg: random walk: a new direction within +- max_turn_deg of the
            current one with this probability per control step (0.05, 115).
        search_radius, search_time: neighbourhood search: radius (0.5 m) and how long it goes on
            without seeing an object (60 s).
        unreachable_time: s without getting closer to the target before giving up (30).
        object_reach: camera distance (m) from which the robot stops to grip an object.
        grip_time: the grip time distribution: lognormal with this median (s) and log-sd,
            clipped to [low, high] s: [median, sigma, low, high].
    """

    STATES = STATES
    PARAMS = {
        "algorithm": "cost_based",
        "L": 0.0,
        "delta": 0.5,
        "alpha": 0.25,
        "epsilon": 0.0,
        "initial_cost": [0.0, 1.0],
        "initial_cost_mode": "uniform",
        "ignore_objects_on_return": True,
        "nest_index": "nearest",
        "np_update": "own",
        "grip_time_from": "arrival",
        "random_init_margin": 0.1,
        "speed": 0.1,
        "turn_probability": 0.05,
        "max_turn_deg": 115.0,
        "search_radius": 0.5,
        "search_time": 60.0,
        "unreachable_time": 30.0,
        "object_reach": 0.135,
        "grip_time": [8.0, 0.5, 3.0, 30.0],
    }
    REPORTS = {
        "selected_L": "the partition length selected this cycle, m (inf: L_np; nan: none selected)",
        "table_size": "entries of the robot's cost table (N of Eq. 1, L_np included)",
        "lost": "times the robot got lost so far",
        "random_walk_time": "s the robot random-walked so far",
        "carrying": "whether the robot is on its way to drop an object (bool)",
        "selected_untried": "cost_based: the length selected this cycle had never been updated (Eq. 3) "
        "(1/0; nan: none selected, or another algorithm)",
        "selected_fewest": "cost_based: the length selected this cycle had the fewest updates of the "
        "robot's table (1/0; nan: none selected, or another algorithm)",
    }

    @classmethod
    def check_params(cls, params, n):
        full = super().check_params(params, n)
        if full["algorithm"] not in ALGORITHMS:
            raise ValueError(f"controller param algorithm = {full['algorithm']!r}: allowed {', '.join(ALGORITHMS)}")
        L = full["L"]
        if L == "np":
            full["L"] = 0.0
        elif not isinstance(L, int | float) or L < 0 or not math.isfinite(L):
            raise ValueError(f"controller param L = {L!r}: a length >= 0 m, or 'np' (0 is L_np as well)")
        for key in ("delta", "speed", "search_radius", "object_reach"):
            if not full[key] > 0:
                raise ValueError(f"controller param {key} = {full[key]!r} must be > 0")
        if not 0 < full["alpha"] <= 1:
            raise ValueError(f"controller param alpha = {full['alpha']!r} must be in (0, 1]")
        if not 0 <= full["epsilon"] <= 1:
            raise ValueError(f"controller param epsilon = {full['epsilon']!r} must be in [0, 1]")
        if full["initial_cost_mode"] not in INITIAL_COST_MODES:
            raise ValueError(
                f"controller param initial_cost_mode = {full['initial_cost_mode']!r}: "
                f"allowed {', '.join(INITIAL_COST_MODES)}"
            )
        if not isinstance(full["ignore_objects_on_return"], bool):
            raise ValueError(
                f"controller param ignore_objects_on_return = {full['ignore_objects_on_return']!r}: true or false"
            )
        for key, allowed in (
            ("nest_index", NEST_INDEX_MODES),
            ("np_update", NP_UPDATE_MODES),
            ("grip_time_from", GRIP_TIME_FROM),
        ):
            if full[key] not in allowed:
                raise ValueError(f"controller param {key} = {full[key]!r}: allowed {', '.join(allowed)}")
        lo, hi = full["initial_cost"]
        if not 0 <= lo < hi:
            raise ValueError(f"controller param initial_cost = {full['initial_cost']!r}: [low, high), 0 <= low < high")
        med, sd, glo, ghi = full["grip_time"]
        if not (med > 0 and sd >= 0 and 0 <= glo <= med <= ghi):
            raise ValueError(
                f"controller param grip_time = {full['grip_time']!r}: [median > 0, sigma >= 0, low <= median <= high]"
            )
        return full

    def __init__(self, n, robot, params, rng):
        super().__init__(n, robot, params, rng)
        self.reset(None)

    def reset(self, ids=None) -> None:
        n = self.n
        ids = np.arange(n) if ids is None else np.asarray(ids)
        if not hasattr(self, "memory"):
            self.memory = np.zeros(n, dtype=MEMORY)
            self.state = self.memory["state"]
            self.cost = np.zeros((n, MAX_L))
            self.updates = np.zeros((n, MAX_L), np.int32)  # how often each entry was updated (Eq. 3)
        m = self.memory
        for field in MEMORY.names:
            m[field][ids] = 0
        m["sel"][ids] = -1
        m["chosen"][ids] = -1
        m["selected"][ids] = NO_SELECTION
        m["new_from"][ids] = -1
        m["n_L"][ids] = 1
        m["best_dist"][ids] = np.inf
        m["travelled"][ids] = -1.0
        m["state"][ids] = EXPLORE
        self.cost[ids] = 0.0
        self.updates[ids] = 0
        self._init_costs(ids, 0)

    def _init_costs(self, rows: np.ndarray, first: np.ndarray | int) -> None:
        """Random costs for the cost-table entries from ``first`` on (Sect. 3.2.2: a new L_i
        joins with a random cost); with ``initial_cost_mode`` "known_mean" the draw is added to
        the mean of the row's measured costs (none measured yet: the draw alone, lifted at the
        first measurement in ``_gripped``)."""
        lo, hi = self.params["initial_cost"]
        known_mean = self.params["initial_cost_mode"] == "known_mean"
        first = np.broadcast_to(np.asarray(first), (len(rows),))
        for r, f in zip(rows, first, strict=True):
            self.cost[r, f:] = self.rng.uniform(lo, hi, MAX_L - f)
            if known_mean and self.updates[r, :f].any():
                self.cost[r, f:] += self.cost[r, :f][self.updates[r, :f] > 0].mean()

    @property
    def d_hat(self) -> np.ndarray:
        """(n,) D̂ of each robot, m: its estimate of the source-nest distance (Pini 2013,
        Sect. 3.2.1), 0 at the start, raised at the nest when the estimated distance to the
        pick-up point exceeds it."""
        return self.memory["d_hat"]

    def report(self) -> dict[str, np.ndarray]:
        return {name: self.reported(name) for name in self.REPORTS}

    def reported(self, name: str) -> np.ndarray:
        m = self.memory
        if name in ("selected_L", "selected_untried", "selected_fewest"):
            sel = m["selected"]
            if name == "selected_L":
                if not (sel != NO_SELECTION).any():  # most cycles: nobody selects
                    return np.full(len(sel), np.nan)
                length = np.where(sel == 0, np.inf, sel * self.params["delta"]).astype(float)
                if self.params["algorithm"] == "fixed" and self.params["L"] > 0:
                    length = np.where(sel > 0, float(self.params["L"]), length)
                return np.where(sel == NO_SELECTION, np.nan, length)
            counted = (sel != NO_SELECTION) & (self.params["algorithm"] == "cost_based")
            flag = m["sel_updates"] == 0 if name == "selected_untried" else m["sel_fewest"]
            return np.where(counted, flag, np.nan)
        if name == "table_size":
            return m["n_L"].astype(float)
        if name == "lost":
            return m["lost"].astype(float)
        if name == "random_walk_time":
            return m["rw_time"].copy()
        if name == "carrying":
            return m["state"] == TO_NEST
        raise KeyError(name)

    def step(self, obs: Observation) -> Command:
        p, n, rt = self.params, self.n, self.robot
        b = obs.blobs
        out = Outputs(np.zeros(n), np.zeros(n), np.zeros(n, bool), np.zeros(n, bool), np.zeros(n, bool))
        sense = Sensing(
            obs.ground,
            obs.light,
            obs.proximity,
            obs.odometry,
            obs.holding,
            obs.grip_result,
            b.distance,
            b.bearing,
            b.colour,
            b.valid,
            self.rng.random((n, 4)),
        )
        params = Params(
            rt.ir_dir,
            float(rt.proximity_range),
            ALGORITHMS.index(p["algorithm"]),
            float(obs.dt),
            float(p["speed"]),
            float(p["turn_probability"]),
            math.radians(float(p["max_turn_deg"])),
            float(p["search_radius"]),
            float(p["search_time"]),
            float(p["unreachable_time"]),
            float(p["object_reach"]),
            float(p["delta"]),
            float(p["alpha"]),
            float(p["epsilon"]),
            float(p["L"]),
            float(p["random_init_margin"]),
            INITIAL_COST_MODES.index(p["initial_cost_mode"]),
            bool(p["ignore_objects_on_return"]),
            NEST_INDEX_MODES.index(p["nest_index"]),
            NP_UPDATE_MODES.index(p["np_update"]),
        )
        _step(sense, self.memory, self.cost, self.updates, params, out)
        m = self.memory
        grown = np.flatnonzero(m["new_from"] >= 0)
        if len(grown):
            self._init_costs(grown, m["new_from"][grown])
        gripping = np.flatnonzero(m["need_grip_time"])
        if len(gripping):
            med, sd, lo, hi = p["grip_time"]
            drawn = np.clip(med * np.exp(sd * self.rng.standard_normal(len(gripping))), lo, hi)
            if p["grip_time_from"] == "perception":  # the approach since perceiving it is part of the draw
                drawn = np.maximum(drawn - m["t_seen"][gripping], 0.0)
            m["grip_wait"][gripping] = drawn
        leds = np.where(out.blue[:, None], np.array([0.0, 0.0, 1.0]), 0.0)
        return Command(left=out.left, right=out.right, grip=out.grip, release=out.release, leds=leds)


# --- the state machine, per robot (compiled) -----------------------------------------------------


@numba.njit(cache=True, nogil=True)
def _step(sense, memory, cost, updates, params, out):
    """One control cycle of every robot: transitions, cost updates, then the actions. Updates the
    records (``memory``), cost tables and their update counts in place; writes ``out``."""
    for i in range(len(memory)):
        r = memory[i]
        r.selected = NO_SELECTION
        r.new_from = -1
        r.need_grip_time = False
        _transitions(i, r, cost[i], updates[i], sense, params, out)
        _account(r, params.dt)
        _actions(i, r, sense, params, out)


@numba.njit(cache=True, nogil=True)
def _free_object(i, sense):
    """Robot i's nearest object mark that no blue ring is next to (blob index, -1: none)."""
    return nearest_mark(
        sense.blob_distance[i],
        sense.blob_bearing[i],
        sense.blob_colour[i],
        sense.blob_valid[i],
        BLUE,
        TAKEN_WITHIN,
        False,
    )


@numba.njit(cache=True, nogil=True)
def _distance_to_target(r, odom):
    return math.hypot(r.target[0] - odom[0], r.target[1] - odom[1])


@numba.njit(cache=True, nogil=True)
def _set_state(r, s):
    r.state = s
    r.t_state = 0.0


@numba.njit(cache=True, nogil=True)
def _get_lost(r):
    r.lost += 1
    _set_state(r, EXPLORE)


@numba.njit(cache=True, nogil=True)
def _transitions(i, r, cost, updates, sense, params, out):
    """Figs. 1 and 4: one robot's transitions; at a grip the cost update and the selection, at the
    nest the update of D̂."""
    odom = sense.odometry[i]
    s = r.state
    seen = _free_object(i, sense)
    if r.ignore > 0.0:
        r.ignore -= params.dt
    if (s == EXPLORE or s == SEARCH) and seen >= 0 and r.ignore <= 0.0:
        r.back_to = s
        _set_state(r, APPROACH)
        r.unseen = 0.0
        r.t_seen = 0.0
    elif s == RETURN:
        dist = _distance_to_target(r, odom)
        if dist < r.best_dist - 0.01:
            r.best_dist = dist
            r.since_progress = 0.0
        else:
            r.since_progress += params.dt
        if dist < params.search_radius and seen >= 0 and not params.ignore_objects_on_return:
            # near the target, objects count again
            r.back_to = SEARCH
            _set_state(r, APPROACH)
            r.unseen = 0.0
            r.t_seen = 0.0
        elif dist < 0.1:
            _set_state(r, SEARCH)
        elif r.since_progress >= params.unreachable_time:
            _get_lost(r)
    elif s == SEARCH and r.t_state >= params.search_time:
        _get_lost(r)
    elif s == APPROACH:
        if seen < 0:
            r.unseen += params.dt
            if r.unseen >= 1.0:
                _set_state(r, r.back_to)
        else:
            r.unseen = 0.0
            if sense.blob_distance[i, seen] <= params.object_reach and abs(sense.blob_bearing[i, seen]) < TURN_APPROACH:
                _set_state(r, GRIP_WAIT)
                r.need_grip_time = True
                r.grip_wait = 1e9  # until the controller draws it this cycle
        if r.state == APPROACH and r.t_state >= APPROACH_TIMEOUT:  # out of reach (by a wall, in a crowd)
            _set_state(r, r.back_to)
            r.ignore = IGNORE_AFTER_FAILURE
    elif s == GRIP_WAIT:
        if sense.holding[i]:
            _gripped(r, cost, updates, odom, sense.u[i], params)
        elif sense.grip_result[i] == GRIP_NOTHING_IN_REACH:
            _set_state(r, APPROACH)
            r.unseen = 0.0
    elif s == TO_NEST:
        dist = _distance_to_target(r, odom)
        nest = _mean(sense.ground[i]) < NEST_BELOW
        if nest:
            _at_nest(r, dist, sense.u[i], params)
            out.release[i] = True
            _start_return(r)
        elif r.sel > 0 and dist >= _length(r, params):
            out.release[i] = True
            _start_return(r)
        elif not sense.holding[i]:  # the object was lost on the way (pushed out of the jaws)
            _start_return(r)


@numba.njit(cache=True, nogil=True)
def _mean(x):
    return x.sum() / len(x)


@numba.njit(cache=True, nogil=True)
def _length(r, params):
    """The length (m) the robot carries the object for on this trip (index r.sel > 0)."""
    if params.algorithm == FIXED:
        return params.fixed_L
    return params.delta * r.sel


@numba.njit(cache=True, nogil=True)
def _start_return(r):
    _set_state(r, RETURN)
    r.best_dist = np.inf
    r.since_progress = 0.0


@numba.njit(cache=True, nogil=True)
def _gripped(r, cost, updates, odom, u, params):
    """A grip marks a new subtask: Eq. 3-4's update for the last one, then the choice of L."""
    a = params.algorithm
    if a == COST_BASED and r.has_subtask and r.sel >= 0:
        c_bar = subtask_cost(r.d_hat, _subtask_length(r, params), r.theta_n, r.theta_g, r.theta_rw)
        if params.initial_cost_mode == KNOWN_MEAN and not updates.any():
            # the first measured cost: the entries that joined with their draw alone move to its scale
            for j in range(len(cost)):
                cost[j] += c_bar
        if params.initial_cost_mode == FIRST_MEASURED and updates[r.sel] == 0:
            cost[r.sel] = c_bar  # the first measurement replaces the random draw
        else:
            cost[r.sel] = update_cost(cost[r.sel], c_bar, params.alpha)
        updates[r.sel] += 1
    if a == COST_BASED:
        r.sel = epsilon_greedy(cost, r.n_L, params.epsilon, u[2], u[3])
        r.sel_updates = updates[r.sel]
        r.sel_fewest = updates[r.sel] == updates[: r.n_L].min()
    elif a == FIXED:
        r.sel = 0 if params.fixed_L <= 0.0 else 1
    elif a == NEVER:
        r.sel = 0
    else:  # random_init: L_np until D̂ is known, then the index drawn at the nest
        r.sel = 0 if r.chosen < 0 else r.chosen
    r.selected = r.sel
    r.target[0] = odom[0]
    r.target[1] = odom[1]
    r.travelled = -1.0  # the nest not reached yet
    r.theta_n = 0.0
    r.theta_g = 0.0
    r.theta_rw = 0.0
    r.has_subtask = True
    _set_state(r, TO_NEST)


@numba.njit(cache=True, nogil=True)
def _at_nest(r, dist, u, params):
    """Sect. 3.2.1-3.2.2 at the nest: raise D̂ if it underestimates the distance to the pick-up
    point (new L_i join the table), and recompute the index from the distance travelled."""
    a = params.algorithm
    if a == RANDOM_INIT:
        if r.chosen < 0:
            r.d_hat = (1.0 + params.d_hat_margin) * dist
            r.n_L = min(partition_count(r.d_hat, params.delta), MAX_L)
            r.chosen = min(int(u[3] * r.n_L), r.n_L - 1)
        return
    if dist > r.d_hat:
        r.d_hat = dist
        n_new = min(partition_count(r.d_hat, params.delta), MAX_L)
        if n_new > r.n_L:
            r.new_from = r.n_L
        r.n_L = n_new
    r.travelled = dist
    if a == COST_BASED and (r.sel > 0 or params.np_update == RECOMPUTED):
        r.sel = min(travelled_index(dist, r.d_hat, params.delta, params.nest_index == SHORTER), r.n_L - 1)


@numba.njit(cache=True, nogil=True)
def _subtask_length(r, params):
    """L_i of Eq. 4 for the subtask that ends at this grip (index r.sel): Δ i; for L_np the
    distance travelled to the nest (np_update "own", at least Δ; D̂ when the nest was not
    reached) or D̂ ("recomputed": the ratio is 1)."""
    return partition_length(r.sel, r.d_hat, params.delta, r.travelled if params.np_update == OWN else -1.0)


@numba.njit(cache=True, nogil=True)
def _account(r, dt):
    """Θ_n, Θ_g, Θ_rw of the current subtask (Sect. 3.2.2), and the state's clock."""
    s = r.state
    r.t_state += dt
    if s == EXPLORE:
        r.rw_time += dt
        if r.has_subtask:
            r.theta_rw += dt
    elif s == APPROACH or s == GRIP_WAIT:
        r.theta_g += dt
        r.t_seen += dt
    else:
        r.theta_n += dt


@numba.njit(cache=True, nogil=True)
def _walk_heading(r, yaw, u, params):
    """The random walk's heading: with turn_probability a new one within +-max_turn of the
    current direction of motion."""
    if u[0] < params.turn_probability:
        r.heading = wrap_one(yaw + (2.0 * u[1] - 1.0) * params.max_turn)
    return r.heading


@numba.njit(cache=True, nogil=True)
def _actions(i, r, sense, params, out):
    """Robot i's commands in its (new) state."""
    s = r.state
    odom = sense.odometry[i]
    yaw = odom[2]
    u = sense.u[i]
    speed = params.speed
    out.blue[i] = s == APPROACH or s == GRIP_WAIT or s == TO_NEST
    if s == GRIP_WAIT:
        out.grip[i] = r.t_state >= r.grip_wait
        out.left[i] = 0.0
        out.right[i] = 0.0
        return
    if s == APPROACH:
        j = _free_object(i, sense)
        if j < 0:
            out.left[i] = 0.0
            out.right[i] = 0.0
            return
        d = sense.blob_distance[i, j]
        v = min(speed, 0.5 * max(d - 0.1, 0.0) + 0.02)
        goal = sense.blob_bearing[i, j]
        if d > 0.3:  # far from it, around the others; close, straight at it
            goal = goal_with_avoidance_one(goal, sense.proximity[i], params.sensor_dir, params.proximity_range, 2.0)
        vl, vr = steer_one(goal, v, TURN_APPROACH)
        out.left[i] = vl
        out.right[i] = vr
        return
    if s == TO_NEST:
        light, strength = light_one(sense.light[i], params.sensor_dir)
        goal = light if strength > LIGHT_SEEN else _walk_heading(r, yaw, u, params) - yaw
    elif s == RETURN:
        goal = math.atan2(r.target[1] - odom[1], r.target[0] - odom[0]) - yaw
    elif s == SEARCH:
        dx, dy = r.target[0] - odom[0], r.target[1] - odom[1]
        to_centre = math.atan2(dy, dx)
        if math.hypot(dx, dy) > params.search_radius and math.cos(r.heading - to_centre) < 0.5:
            r.heading = wrap_one(to_centre + (2.0 * u[1] - 1.0) * math.radians(45.0))
        goal = _walk_heading(r, yaw, u, params) - yaw
    else:
        goal = _walk_heading(r, yaw, u, params) - yaw
    bearing = goal_with_avoidance_one(
        wrap_one(goal), sense.proximity[i], params.sensor_dir, params.proximity_range, 2.0
    )
    vl, vr = steer_one(bearing, speed, TURN_CRUISE)
    out.left[i] = vl
    out.right[i] = vr
