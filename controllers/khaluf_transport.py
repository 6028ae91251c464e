"""Khaluf & Rammig, Sect. 6: transport robots that allocate themselves to time-constrained tasks
with the plan's probability matrices (Eq. 13), one object at a time.

The map a robot knows (its params: the track layout, its parking bay, the plan's periods and
matrices) and how it finds its way (``runs/khaluf/robotic.toml`` draws the layout):

- Tracks: on the tracks a robot transports with *light attraction + obstacle avoidance* (north
  lane, towards its arena's light at the production area) and fetches with *light repulsion +
  obstacle avoidance* (south lane, away from the light), as the paper says. Where its light is
  off (the task ended) it keeps the lane's direction from odometry.
- Ends of a track: it senses them on the floor: production area grey 0.5, object repository
  grey 0.25, either end black (0.0) once the environment has closed the task. At the repository
  it steers to the object's camera blob and grips it.
- Robot repository (the hub) and the turns at both ends: waypoints of the map, followed by
  odometry with obstacle avoidance. Odometry is re-anchored on the map at every landmark: the
  start in its own bay, the production area's edge (heading west on the north lane), the
  repository's edge (heading east on the south lane).
- Decisions (no synchronisation, as in the paper's robotic example): after each delivered object
  the robot draws its next task from the current period's row of ``allocation`` (the plan's
  N_i(pi_j) / N: the remainder is "not needed", and the robot waits in its bay); a robot waiting
  in its bay draws again when the next period starts. A task it found closed it never draws
  again: it waits instead.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from swarm_mj.controllers.behaviours import _goal_with_avoidance, goal_with_avoidance, light_direction, steer, wrap

from swarm_mj.control import Command, Controller, Observation

#: floor grey levels the robot recognises (the scenario paints them: see the run file)
GREY_PRODUCTION, GREY_REPOSITORY, GREY_CLOSED = 0.5, 0.25, 0.0

PARKED, TO_TRACK, OUT, FETCH, TURN_FULL, INB, TURN_EMPTY, RETURN, TO_BAY, BACK_UP = range(10)
#: grey of the "no entry" marks at the two lane mouths a robot must not enter (see the run file)
GREY_NO_ENTRY = 0.85
#: the LED ring every robot lights (what other robots' cameras see of it)
GREEN = np.array([0.0, 1.0, 0.0])


@dataclass
class _Tick:
    """One tick's readings of all robots (what ``step`` derives from the observation) and the
    outputs the per-state behaviours fill in, (n,) arrays each."""

    obs: Observation
    t: float
    odom: np.ndarray
    pose: np.ndarray  # (n, 3) map pose from odometry and the last anchor
    light_bearing: np.ndarray
    light_strength: np.ndarray
    inside: np.ndarray  # all ground sensors off the white floor
    grey: np.ndarray
    white: np.ndarray  # all ground sensors on the lanes' white floor
    no_entry: np.ndarray
    goal: np.ndarray
    speed: np.ndarray
    avoid: np.ndarray
    lane: np.ndarray
    arc: np.ndarray
    backing: np.ndarray
    grip: np.ndarray
    release: np.ndarray


def bay_poses(n: int, hub: tuple[float, float] = (3.0, 2.1)) -> np.ndarray:
    """(n, 3) parking bays of the robot repository (x, y m, yaw rad facing the wall): along its
    west wall, then its south and north walls, alternately, 0.25 m apart (at most 21)."""
    w, h = hub
    west = [(0.2, 0.3 + 0.25 * k, np.pi) for k in range(int((h - 0.45) / 0.25))]
    south = [(0.55 + 0.25 * k, 0.2, -np.pi / 2) for k in range(int((w - 0.9) / 0.25))]
    north = [(0.55 + 0.25 * k, h - 0.2, np.pi / 2) for k in range(int((w - 0.9) / 0.25))]
    bays = [b for trio in zip(south, west, north, strict=False) for b in trio]
    bays += west[len(bays) // 3 :] + south[len(bays) // 3 :]
    if n > len(bays):
        raise ValueError(f"{n} robots do not fit the robot repository's {len(bays)} bays")
    return np.asarray(bays[:n], float)


class KhalufTransport(Controller):
    """Transport robots of Khaluf & Rammig's robotic scenario (see the module docstring).

    Params:
        allocation: rows per period, one probability per task: P_i(pi_j) * (robots working in
            pi_j) / N, i.e. N_i(pi_j) / N; what a row leaves to 1 is "wait in the repository".
        period_ends: s, the end of each period (the tasks' deadlines, in order).
        only_task: -1 to follow the plan, or a task index every robot always works on (the
            single-robot measurement).
        lengths: m, each task's track from its production area to its object repository.
        band: m, width of one arena (two lanes and a median).
        hub: [w, h] m, the robot repository at the west end (its east edge at x = w).
        lanes_x: m, where the lanes start (the production areas lie between hub and lanes).
        end_depth: m, depth of each object repository beyond its lanes.
        pick_offset: m, the pick spot's distance beyond the lanes' end, on the north lane's axis.
        speed: cruise speed, m/s.
        lane_avoid: weight of the lane walls' repulsion in the lane keeping (higher weaves
            between the walls at the fast level, which turns exactly as commanded).
        light_gain: fraction of the heading error to the production area's light that corrects
            the odometry's heading each tick (one noisy reading never replaces it).
        repository_wait: m, how far into an object repository a robot waits while another is in
            it (one robot at a time).
    """

    STATES = ("parked", "to_track", "out", "fetch", "turn_full", "inbound", "turn_empty", "return", "to_bay", "back_up")
    PARAMS: dict[str, Any] = {
        "allocation": [[0.3, 0.35, 0.35], [0.0, 0.35, 0.35], [0.0, 0.0, 0.35]],
        "period_ends": [3000.0, 5000.0, 9000.0],
        "only_task": -1,
        "lengths": [12.0, 17.0, 23.0],
        "band": 0.7,
        "hub": [3.0, 2.1],
        "lanes_x": 3.6,
        "end_depth": 1.0,
        "pick_offset": 0.5,
        "speed": 0.125,
        "lane_avoid": 0.5,
        "light_gain": 0.1,
        "repository_wait": 0.15,
    }
    REPORTS = {"task": "the task the robot works on (0-based), -1 while it waits in the repository"}

    @classmethod
    def check_params(cls, params: dict[str, Any], n: int) -> dict[str, Any]:
        full = super().check_params(params, n)
        m = len(full["lengths"])
        alloc = np.asarray(full["allocation"], float)
        if alloc.ndim != 2 or alloc.shape != (len(full["period_ends"]), m):
            raise ValueError(
                f"controller KhalufTransport: allocation must be {len(full['period_ends'])} rows (periods) "
                f"of {m} probabilities (tasks), got shape {list(alloc.shape)}"
            )
        if np.any(alloc < 0) or np.any(alloc.sum(axis=1) > 1 + 1e-9):
            raise ValueError("controller KhalufTransport: allocation rows must be >= 0 and sum to <= 1")
        if not -1 <= int(full["only_task"]) < m:
            raise ValueError(f"controller KhalufTransport: only_task = {full['only_task']} must be -1 or 0..{m - 1}")
        if np.any(np.diff(full["period_ends"]) <= 0):
            raise ValueError("controller KhalufTransport: period_ends must increase")
        bay_poses(n, tuple(full["hub"]))
        return full

    def __init__(self, n, robot, params, rng):
        super().__init__(n, robot, params, rng)
        p = self.params
        self.bays = bay_poses(n, tuple(p["hub"]))
        self.alloc = np.asarray(p["allocation"], float)
        self.ends = np.asarray(p["period_ends"], float)
        self.m = len(p["lengths"])
        self.reset(None)

    # --- the map ------------------------------------------------------------------------------

    def _base(self, k: int) -> float:
        return self.params["band"] * k

    def _out_y(self, k: int) -> float:
        return self._base(k) + self.params["band"] / 4

    def _in_y(self, k: int) -> float:
        return self._base(k) + 3 * self.params["band"] / 4

    def _lanes_end(self, k: int) -> float:
        return self.params["lanes_x"] + self.params["lengths"][k]

    def _hub_line(self) -> float:
        return self.params["hub"][0] - 0.4

    def _enter_track(self, k: int) -> list[tuple[float, float]]:
        """Into production area k from the hub: on its floor the robot switches to fetching."""
        mid = self._base(k) + self.params["band"] / 2
        return [(self._hub_line(), mid), (self.params["lanes_x"] - 0.2, self._base(k) + self.params["band"] / 3)]

    def _leave_track(self, k: int) -> list[tuple[float, float]]:
        return [(self._hub_line(), self._base(k) + self.params["band"] / 2)]

    def _bay_exit(self, r: int) -> tuple[float, float]:
        x, y, yaw = self.bays[r]
        return (x - 0.45 * np.cos(yaw), y - 0.45 * np.sin(yaw))

    # --- state ----------------------------------------------------------------------------------

    def reset(self, ids=None) -> None:
        super().reset(ids)
        if not hasattr(self, "task"):
            self.task = np.full(self.n, -1)
            self.anchor_map = np.zeros((self.n, 3))
            self.anchor_odom = np.zeros((self.n, 3))
            self.closed = np.zeros((self.n, len(self.params["lengths"])), bool)
            self.path: list[list[tuple[float, float]]] = [[] for _ in range(self.n)]
            self.after = np.zeros(self.n, int)
            self.period_seen = np.full(self.n, -1)
            self.seen_white = np.zeros(self.n, bool)  # white floor seen since the lane was entered
            self.arc_target = np.zeros(self.n)
            self.back_until = np.zeros(self.n)
        rows = range(self.n) if ids is None else np.atleast_1d(ids)
        for r in rows:
            self.task[r] = -1
            self.anchor_map[r] = self.bays[r]
            self.anchor_odom[r] = 0.0
            self.closed[r] = False
            self.path[r] = []
            self.after[r] = PARKED
            self.period_seen[r] = -1
            self.state[r] = PARKED

    def _pose(self, odom: np.ndarray) -> np.ndarray:
        """(n, 3) map pose from odometry and the last anchor."""
        d = odom[:, :2] - self.anchor_odom[:, :2]
        rot = self.anchor_map[:, 2] - self.anchor_odom[:, 2]
        c, s = np.cos(rot), np.sin(rot)
        x = self.anchor_map[:, 0] + c * d[:, 0] - s * d[:, 1]
        y = self.anchor_map[:, 1] + s * d[:, 0] + c * d[:, 1]
        return np.column_stack([x, y, wrap(self.anchor_map[:, 2] + odom[:, 2] - self.anchor_odom[:, 2])])

    def _anchor(self, r: int, odom: np.ndarray, pose: tuple[float, float, float]) -> None:
        self.anchor_map[r] = pose
        self.anchor_odom[r] = odom[r]

    def _period(self, t: float) -> int:
        return int(np.searchsorted(self.ends, t, side="right"))

    def _draw(self, r: int, t: float) -> int:
        """The next task (Eq. 13's matrix of the current period), -1: not needed, wait."""
        if self.params["only_task"] >= 0:
            return int(self.params["only_task"])
        j = self._period(t)
        if j >= len(self.ends):
            return -1
        row = self.alloc[j]
        u = self.rng.random()
        k = int(np.searchsorted(np.cumsum(row), u, side="right"))
        if k >= self.m or self.closed[r, k]:
            return -1
        return k

    def _decide(self, r: int, t: float, pose: np.ndarray, at_track: int) -> None:
        """After a delivery (or finding the task closed) at track ``at_track``'s production area,
        or in the bay (at_track = -1): choose, and set the path there."""
        k = self._draw(r, t)
        self.period_seen[r] = self._period(t)
        start = self._leave_track(at_track) if at_track >= 0 else [self._bay_exit(r)]
        if k < 0:
            self.task[r] = -1
            if at_track < 0:
                self.state[r] = PARKED
                return
            self.path[r] = start + [self._bay_exit(r), tuple(self.bays[r, :2])]
            self.after[r], self.state[r] = PARKED, TO_BAY
            return
        self.task[r] = k
        if k == at_track:  # same track: an arc round into the south lane, then away from the light
            self._arc(r, 0.0, OUT)
            return
        else:
            self.path[r] = start + self._enter_track(k)
        self.after[r], self.state[r] = OUT, TO_TRACK

    # --- the step -------------------------------------------------------------------------------

    def step(self, obs: Observation) -> Command:
        c = self._sense(obs)
        for r in range(self.n):
            self._step_robot(r, c)
        return self._command(obs, c)

    def _sense(self, obs: Observation) -> _Tick:
        """What this tick's readings say, per robot, and the outputs' defaults."""
        n = self.n
        light_bearing, light_strength = light_direction(obs, self.robot)
        ground = obs.ground
        return _Tick(
            obs=obs,
            t=obs.t,
            odom=obs.odometry,
            pose=self._pose(obs.odometry),
            light_bearing=light_bearing,
            light_strength=light_strength,
            inside=ground.max(axis=1) < 0.75,  # all ground sensors off the white floor
            grey=ground.mean(axis=1),
            white=ground.min(axis=1) > 0.9,  # all ground sensors on the lanes' white floor
            no_entry=(ground.min(axis=1) > 0.78) & (ground.max(axis=1) < 0.92),
            goal=np.zeros(n),
            speed=np.full(n, self.params["speed"]),
            avoid=np.ones(n, bool),
            lane=np.zeros(n, bool),
            arc=np.zeros(n, bool),
            backing=np.zeros(n, bool),
            grip=np.zeros(n, bool),
            release=np.zeros(n, bool),
        )

    def _step_robot(self, r: int, c: _Tick) -> None:
        """One robot's behaviour this tick: the state machine, each state in its own method."""
        k = self.task[r]
        if self.state[r] == PARKED and self._parked(r, c):
            return
        if self._follow_map(r, c):
            return
        far = c.pose[r, 0] > self.params["lanes_x"] + 2.0
        if self.state[r] in (FETCH, TURN_FULL, TURN_EMPTY) and c.light_strength[r] > 0.05 and far:
            # at the repository the light's direction on the map is known: it corrects the heading
            self._light_heading(r, c)
            self._anchor(r, c.odom, tuple(c.pose[r]))
        if self._back_up(r, c, k):
            return
        s = self.state[r]
        if s == OUT and self._out(r, c, k):
            return
        s = self.state[r]
        if s == FETCH:
            self._fetch(r, c, k)
        elif s in (INB, RETURN):
            self._inbound(r, c, k)

    def _light_heading(self, r: int, c: _Tick) -> None:
        """Correct the heading estimate c.pose[r, 2] towards what the light's bearing says (the
        light's place on the map is known), by the fraction ``light_gain`` a tick: one noisy
        reading of a far light moves it little, a steady one pulls it in (a complementary filter)."""
        lx, ly = self.params["lanes_x"] - 0.55 - c.pose[r, 0], self._in_y(self.task[r]) - c.pose[r, 1]
        measured = np.arctan2(ly, lx) - c.light_bearing[r]
        c.pose[r, 2] = wrap(c.pose[r, 2] + self.params["light_gain"] * wrap(measured - c.pose[r, 2]))

    def _parked(self, r: int, c: _Tick) -> bool:
        """In the bay: draw again when a new period starts. True: nothing more to do this tick."""
        c.speed[r] = 0.0
        if self.period_seen[r] != self._period(c.t) and c.t < self.ends[-1]:
            self._decide(r, c.t, c.pose[r], -1)
            return self.state[r] == PARKED
        return True

    def _follow_map(self, r: int, c: _Tick) -> bool:
        """Hub, track entry and U-turns: waypoints and arcs of the map by odometry. True: done."""
        s = self.state[r]
        pose, grey = c.pose, c.grey
        if s == TO_TRACK and c.inside[r] and (0.375 < grey[r] < 0.75 or grey[r] < 0.125) and len(self.path[r]) <= 1:
            self.path[r] = []
            self.state[r] = s = OUT
            self.seen_white[r] = False
        if s in (TURN_FULL, TURN_EMPTY) and not self.path[r]:
            left_turn = (self.arc_target[r] - pose[r, 2]) % (2 * np.pi)
            if left_turn < 0.05 or left_turn > 2 * np.pi - 0.5:
                self.state[r] = s = self.after[r]
                self.seen_white[r] = False
            else:
                c.arc[r] = True
                return True
        if s not in (TO_TRACK, TO_BAY, TURN_FULL, TURN_EMPTY):
            return False
        wx, wy = self.path[r][0]
        dx, dy = wx - pose[r, 0], wy - pose[r, 1]
        if np.hypot(dx, dy) < 0.1:
            self.path[r].pop(0)
            if not self.path[r]:
                self.state[r] = self.after[r]
                self.seen_white[r] = False
                if self.after[r] == PARKED:
                    c.speed[r] = 0.0
                    return True
                s = self.state[r]
            else:
                wx, wy = self.path[r][0]
                dx, dy = wx - pose[r, 0], wy - pose[r, 1]
        if s in (TO_TRACK, TO_BAY, TURN_FULL, TURN_EMPTY):
            c.goal[r] = np.arctan2(dy, dx) - pose[r, 2]
            return True
        return False

    def _back_up(self, r: int, c: _Tick, k: int) -> bool:
        """Backing out of a lane mouth it must not enter, or finding itself on one. True: done."""
        s, t = self.state[r], c.t
        if s == BACK_UP:  # out of a lane mouth it must not enter, then try again
            c.speed[r] = 0.0
            if t >= self.back_until[r]:
                self.state[r] = self.after[r]
                self.seen_white[r] = False
            else:
                c.backing[r] = True
            return True
        near_production = c.pose[r, 0] < self.params["lanes_x"] + 2.0 if k >= 0 else True
        if c.no_entry[r] and ((s == OUT and near_production) or (s in (INB, RETURN) and not near_production)):
            self.after[r], self.state[r] = s, BACK_UP
            self.back_until[r] = t + 3.0
            c.backing[r] = True
            return True
        return False

    def _out(self, r: int, c: _Tick, k: int) -> bool:
        """Light repulsion + obstacle avoidance, east on the south lane, until the repository's
        floor (then FETCH: False) or a closed repository. True: done this tick."""
        p, pose, grey = self.params, c.pose, c.grey
        if c.white[r] and pose[r, 0] > p["lanes_x"] + 0.1:
            self.seen_white[r] = True
        if c.inside[r] and (0.125 < grey[r] < 0.375 or (grey[r] < 0.125 and self.seen_white[r])):
            if grey[r] < 0.125:  # the repository is closed: the task has ended
                self.closed[r, k] = True
                self._anchor(r, c.odom, (self._lanes_end(k), self._out_y(k), 0.0))
                self._arc(r, np.pi, RETURN)
                return True
            self._anchor(r, c.odom, (self._lanes_end(k), self._out_y(k), c.pose[r, 2]))
            self.state[r] = FETCH
            return False
        if not self.seen_white[r]:  # still in the production area: to the south lane
            tx = p["lanes_x"] - 0.1 if pose[r, 0] < p["lanes_x"] - 0.15 else p["lanes_x"] + 0.3
            gx, gy = tx - pose[r, 0], self._out_y(k) - pose[r, 1]
            c.goal[r] = np.arctan2(gy, gx) - pose[r, 2]
            return True
        seen = c.light_strength[r] > 1e-3
        c.goal[r] = c.light_bearing[r] + np.pi if seen else -pose[r, 2]
        c.lane[r] = True
        self._on_lane(r, c.odom, pose, self._out_y(k), c.light_bearing[r], c.light_strength[r])
        return True

    def _fetch(self, r: int, c: _Tick, k: int) -> None:
        """In the object repository: the object's blob, then grip (and the U-turn)."""
        p, pose, obs = self.params, c.pose, c.obs
        if obs.holding[r]:  # the object was on the pick spot: that fixes the position
            cs, sn = np.cos(pose[r, 2]), np.sin(pose[r, 2])
            x = self._lanes_end(k) + p["pick_offset"] - 0.16 * cs
            self._anchor(r, c.odom, (x, self._out_y(k) - 0.16 * sn, pose[r, 2]))
            self._arc(r, np.pi, INB)
            c.goal[r], c.speed[r] = 0.0, 0.0
            return
        if c.inside[r] and c.grey[r] < 0.125:
            self.closed[r, k] = True
            self._arc(r, np.pi, RETURN)
            return
        b = obs.blobs
        # the object on the pick spot (where the map has it), not one another robot carries
        dist = np.where(b.valid[r], b.distance[r], 9.0)
        ang = pose[r, 2] + b.bearing[r]
        bx = pose[r, 0] + dist * np.cos(ang) - self._lanes_end(k) - p["pick_offset"]
        by = pose[r, 1] + dist * np.sin(ang) - self._out_y(k)
        objs = b.valid[r] & (b.colour[r, :, 2] > 0.5) & (b.colour[r, :, 0] < 0.5) & (np.hypot(bx, by) < 0.35)
        if self._robot_in_repository(r, c, k):  # one robot at a time in the repository
            c.goal[r], c.speed[r] = 0.0, 0.0
            return
        if np.any(objs):
            i = int(np.flatnonzero(objs)[0])
            c.avoid[r] = b.distance[r, i] > 0.3
            c.goal[r] = b.bearing[r, i]
            c.speed[r] = min(p["speed"], 0.5 * max(b.distance[r, i] - 0.1, 0.0) + 0.02)
            c.grip[r] = b.distance[r, i] < 0.2
        else:  # not there yet (being replenished): wait on the lane's axis, facing east
            c.goal[r] = np.arctan2(self._out_y(k) - pose[r, 1], 0.3) - pose[r, 2]
            c.speed[r] = 0.0  # it waits where it found the repository: clear of the U-turn

    def _robot_in_repository(self, r: int, c: _Tick, k: int) -> bool:
        """Traffic rule at the object repository (one robot at a time in it): a robot that has just
        come in from the south lane waits at its threshold (``repository_wait`` m in) while its
        camera shows another robot's LED ring ahead (within 75 degrees: one at the pick spot or
        in its U-turn); the robot leaving on the north lane drops out of that cone abeam of it."""
        b = c.obs.blobs
        ring = b.valid[r] & (np.abs(b.colour[r] - GREEN).max(axis=1) < 0.1)
        ahead = ring & (np.abs(b.bearing[r]) < np.radians(75))
        if not np.any(ahead):
            return False
        return bool(c.pose[r, 0] < self._lanes_end(k) + self.params["repository_wait"] + 0.1)

    def _inbound(self, r: int, c: _Tick, k: int) -> None:
        """Light attraction + obstacle avoidance, west on the north lane, until the production
        area's floor: release the object there and decide what next."""
        p, pose, grey, white = self.params, c.pose, c.grey, c.white
        if white[r]:
            self.seen_white[r] = True
        end = (grey[r] < 0.125 and self.seen_white[r]) or 0.375 < grey[r] < 0.75
        if c.inside[r] and end:
            closed = grey[r] < 0.125
            self._anchor(r, c.odom, (p["lanes_x"], self._in_y(k), pose[r, 2]))
            if closed:
                self.closed[r, k] = True
            c.release[r] = bool(c.obs.holding[r])
            self._decide(r, c.t, pose[r], k)
            c.speed[r] = 0.0
            return
        seen = c.light_strength[r] > 1e-3
        c.goal[r] = c.light_bearing[r] if seen else np.pi - pose[r, 2]
        if not self.seen_white[r] and pose[r, 0] > self._lanes_end(k) - 0.3:
            # from the U-turn into the north lane's mouth, on its axis (the map)
            gx, gy = self._lanes_end(k) - 0.5 - pose[r, 0], self._in_y(k) - pose[r, 1]
            c.goal[r] = np.arctan2(gy, gx) - pose[r, 2]
            c.avoid[r] = False
        if not self.seen_white[r] and white[r]:  # off the repository floor: the north lane
            self._anchor(r, c.odom, (self._lanes_end(k) - 0.07, self._in_y(k), pose[r, 2]))
        c.lane[r] = self.seen_white[r]
        if c.lane[r]:
            self._on_lane(r, c.odom, pose, self._in_y(k), c.light_bearing[r], c.light_strength[r])

    def _command(self, obs: Observation, c: _Tick) -> Command:
        """Track speeds from the goal bearings (obstacle avoidance; lateral only on the lanes),
        the U-turn arcs and backing up; the gripper and the LED ring."""
        p, n, speed = self.params, self.n, c.speed
        bearing = wrap(c.goal)
        with_oa = goal_with_avoidance(bearing, obs, self.robot)
        lane = c.lane
        if np.any(lane):
            # on a one-robot-wide lane only the walls beside steer; a robot ahead is waited for
            ahead = np.abs(self.robot.proximity_angles) < np.radians(50)
            side = np.where(ahead[None, :], self.robot.proximity_range, obs.proximity)
            rng_ir = self.robot.proximity_range
            lateral = _goal_with_avoidance(
                np.ascontiguousarray(bearing),
                np.ascontiguousarray(side),
                self.robot.ir_dir,
                rng_ir,
                float(p["lane_avoid"]),
            )
            with_oa = np.where(lane, lateral, with_oa)
            # a robot ahead: its lit LED ring in the camera, close and in front (walls show none)
            b = obs.blobs
            close = (b.distance < 0.3) & (np.abs(b.bearing) < np.radians(35))
            robot_ahead = b.valid & (b.colour[:, :, 1] > 0.5) & close
            speed = np.where(lane & robot_ahead.any(axis=1), 0.0, speed)
        bearing = np.where(c.avoid, with_oa, bearing)
        left, right = steer(bearing, speed)
        # the U-turn arcs: radius band/4 (the tracks' speeds v (1 -+ b / (2 R)))
        ratio = self.robot.wheel_separation / (2 * p["band"] / 4)
        left = np.where(c.arc, p["speed"] * (1 - ratio) * 0.6, left)
        right = np.where(c.arc, p["speed"] * (1 + ratio) * 0.6, right)
        left = np.where(c.backing, -0.5 * p["speed"], left)
        right = np.where(c.backing, -0.5 * p["speed"], right)
        leds = np.tile(GREEN, (n, 1))  # green ring: what other robots' cameras see
        return Command(left=left, right=right, grip=c.grip, release=c.release, leds=leds)

    def _arc(self, r: int, target_yaw: float, after: int) -> None:
        """A left U-turn of radius band/4 (from one lane's axis to the other's) until the heading
        is ``target_yaw``; then state ``after``."""
        self.arc_target[r] = target_yaw
        self.after[r], self.state[r] = after, TURN_FULL if after == INB else TURN_EMPTY
        self.seen_white[r] = False

    def _on_lane(self, r, odom, pose, lane_y, light_bearing, light_strength) -> None:
        """On a lane the robot knows its y (the lane's axis, +-6 cm) and, while its light is on, its
        heading (the light's direction on the map): both re-anchor the odometry."""
        yaw = pose[r, 2]
        k = self.task[r]
        if light_strength > 0.02:
            measured = np.arctan2(self._in_y(k) - lane_y, self.params["lanes_x"] - 0.55 - pose[r, 0]) - light_bearing
            yaw = wrap(yaw + self.params["light_gain"] * wrap(measured - yaw))
        self._anchor(r, odom, (pose[r, 0], lane_y, yaw))
        pose[r, 1], pose[r, 2] = lane_y, yaw

    def _turn(self, k: int) -> list[tuple[float, float]]:
        """At a closed object repository: from the south lane's end over to the north lane's axis."""
        e = self._lanes_end(k)
        return [(e + 0.4, self._base(k) + self.params["band"] / 2), (e + 0.35, self._in_y(k))]

    def report(self) -> dict[str, np.ndarray]:
        return {"task": self.task.copy()}
