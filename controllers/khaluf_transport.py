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

from typing import Any

import numpy as np
from swarm_mj.controllers.behaviours import _goal_with_avoidance, goal_with_avoidance, light_direction, steer, wrap

from swarm_mj.control import Command, Controller, Observation

#: floor grey levels the robot recognises (the scenario paints them: see the run file)
GREY_PRODUCTION, GREY_REPOSITORY, GREY_CLOSED = 0.5, 0.25, 0.0

PARKED, TO_TRACK, OUT, FETCH, TURN_FULL, INB, TURN_EMPTY, RETURN, TO_BAY, BACK_UP = range(10)
#: grey of the "no entry" marks at the two lane mouths a robot must not enter (see the run file)
GREY_NO_ENTRY = 0.85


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
        p = self.params
        n = self.n
        odom = obs.odometry
        pose = self._pose(odom)
        light_bearing, light_strength = light_direction(obs, self.robot)
        ground = obs.ground
        inside = ground.max(axis=1) < 0.75  # all ground sensors off the white floor
        grey = ground.mean(axis=1)
        white = ground.min(axis=1) > 0.9  # all ground sensors on the lanes' white floor
        no_entry = (ground.min(axis=1) > 0.78) & (ground.max(axis=1) < 0.92)
        goal = np.zeros(n)
        speed = np.full(n, p["speed"])
        avoid = np.ones(n, bool)
        lane = np.zeros(n, bool)
        arc = np.zeros(n, bool)
        backing = np.zeros(n, bool)
        grip = np.zeros(n, bool)
        release = np.zeros(n, bool)
        t = obs.t
        for r in range(n):
            s = self.state[r]
            k = self.task[r]
            if s == PARKED:
                speed[r] = 0.0
                if self.period_seen[r] != self._period(t) and t < self.ends[-1]:
                    self._decide(r, t, pose[r], -1)
                    s = self.state[r]
                    if s == PARKED:
                        continue
                else:
                    continue
            if s == TO_TRACK and inside[r] and (0.375 < grey[r] < 0.75 or grey[r] < 0.125) and len(self.path[r]) <= 1:
                self.path[r] = []
                self.state[r] = s = OUT
                self.seen_white[r] = False
            if s in (TURN_FULL, TURN_EMPTY) and not self.path[r]:
                left_turn = (self.arc_target[r] - pose[r, 2]) % (2 * np.pi)
                if left_turn < 0.05 or left_turn > 2 * np.pi - 0.5:
                    self.state[r] = s = self.after[r]
                    self.seen_white[r] = False
                else:
                    arc[r] = True
                    continue
            if s in (TO_TRACK, TO_BAY, TURN_FULL, TURN_EMPTY):
                wx, wy = self.path[r][0]
                dx, dy = wx - pose[r, 0], wy - pose[r, 1]
                if np.hypot(dx, dy) < 0.1:
                    self.path[r].pop(0)
                    if not self.path[r]:
                        self.state[r] = self.after[r]
                        self.seen_white[r] = False
                        if self.after[r] == PARKED:
                            speed[r] = 0.0
                            continue
                        s = self.state[r]
                    else:
                        wx, wy = self.path[r][0]
                        dx, dy = wx - pose[r, 0], wy - pose[r, 1]
                if s in (TO_TRACK, TO_BAY, TURN_FULL, TURN_EMPTY):
                    goal[r] = np.arctan2(dy, dx) - pose[r, 2]
                    continue
            if s in (FETCH, TURN_FULL, TURN_EMPTY) and light_strength[r] > 0.05:
                # at the repository the light's direction on the map is known: it fixes the heading
                lx, ly = p["lanes_x"] - 0.55 - pose[r, 0], self._in_y(k) - pose[r, 1]
                yaw = np.arctan2(ly, lx) - light_bearing[r]
                self._anchor(r, odom, (pose[r, 0], pose[r, 1], yaw))
                pose[r, 2] = yaw
            if s == BACK_UP:  # out of a lane mouth it must not enter, then try again
                speed[r] = 0.0
                if t >= self.back_until[r]:
                    self.state[r] = self.after[r]
                    self.seen_white[r] = False
                else:
                    backing[r] = True
                continue
            near_production = pose[r, 0] < p["lanes_x"] + 2.0 if k >= 0 else True
            if no_entry[r] and ((s == OUT and near_production) or (s in (INB, RETURN) and not near_production)):
                self.after[r], self.state[r] = s, BACK_UP
                self.back_until[r] = t + 3.0
                backing[r] = True
                continue
            if s == OUT:  # light repulsion + obstacle avoidance, east on the south lane
                if white[r] and pose[r, 0] > p["lanes_x"] + 0.1:
                    self.seen_white[r] = True
                if inside[r] and (0.125 < grey[r] < 0.375 or (grey[r] < 0.125 and self.seen_white[r])):
                    if grey[r] < 0.125:  # the repository is closed: the task has ended
                        self.closed[r, k] = True
                        self._anchor(r, odom, (self._lanes_end(k), self._out_y(k), 0.0))
                        self._arc(r, np.pi, RETURN)
                        continue
                    self._anchor(r, odom, (self._lanes_end(k), self._out_y(k), 0.0))
                    self.state[r] = s = FETCH
                else:
                    if not self.seen_white[r]:  # still in the production area: to the south lane
                        tx = p["lanes_x"] - 0.1 if pose[r, 0] < p["lanes_x"] - 0.15 else p["lanes_x"] + 0.3
                        gx, gy = tx - pose[r, 0], self._out_y(k) - pose[r, 1]
                        goal[r] = np.arctan2(gy, gx) - pose[r, 2]
                        continue
                    seen = light_strength[r] > 1e-3
                    goal[r] = light_bearing[r] + np.pi if seen else -pose[r, 2]
                    lane[r] = True
                    self._on_lane(r, odom, pose, self._out_y(k), light_bearing[r], light_strength[r])
                    continue
            if s == FETCH:  # the object's blob, then grip
                if obs.holding[r]:  # the object was on the pick spot: that fixes the position
                    c, sn = np.cos(pose[r, 2]), np.sin(pose[r, 2])
                    x = self._lanes_end(k) + p["pick_offset"] - 0.16 * c
                    self._anchor(r, odom, (x, self._out_y(k) - 0.16 * sn, pose[r, 2]))
                    self._arc(r, np.pi, INB)
                    goal[r], speed[r] = 0.0, 0.0
                    continue
                if inside[r] and grey[r] < 0.125:
                    self.closed[r, k] = True
                    self._arc(r, np.pi, RETURN)
                    continue
                b = obs.blobs
                # the object on the pick spot (where the map has it), not one another robot carries
                dist = np.where(b.valid[r], b.distance[r], 9.0)
                ang = pose[r, 2] + b.bearing[r]
                bx = pose[r, 0] + dist * np.cos(ang) - self._lanes_end(k) - p["pick_offset"]
                by = pose[r, 1] + dist * np.sin(ang) - self._out_y(k)
                objs = b.valid[r] & (b.colour[r, :, 2] > 0.5) & (b.colour[r, :, 0] < 0.5) & (np.hypot(bx, by) < 0.35)
                if np.any(objs):
                    i = int(np.flatnonzero(objs)[0])
                    avoid[r] = b.distance[r, i] > 0.3
                    goal[r] = b.bearing[r, i]
                    speed[r] = min(p["speed"], 0.5 * max(b.distance[r, i] - 0.1, 0.0) + 0.02)
                    grip[r] = b.distance[r, i] < 0.2
                else:  # not there yet (being replenished): wait on the lane's axis, facing east
                    goal[r] = np.arctan2(self._out_y(k) - pose[r, 1], 0.3) - pose[r, 2]
                    speed[r] = 0.0  # it waits where it found the repository: clear of the U-turn
                continue
            if s in (INB, RETURN):  # light attraction + obstacle avoidance, west on the north lane
                if white[r]:
                    self.seen_white[r] = True
                end = (grey[r] < 0.125 and self.seen_white[r]) or 0.375 < grey[r] < 0.75
                if inside[r] and end:
                    closed = grey[r] < 0.125
                    self._anchor(r, odom, (p["lanes_x"], self._in_y(k), np.pi))
                    if closed:
                        self.closed[r, k] = True
                    release[r] = bool(obs.holding[r])
                    self._decide(r, t, pose[r], k)
                    speed[r] = 0.0
                    continue
                seen = light_strength[r] > 1e-3
                goal[r] = light_bearing[r] if seen else np.pi - pose[r, 2]
                if not self.seen_white[r] and pose[r, 0] > self._lanes_end(k) - 0.3:
                    # from the U-turn into the north lane's mouth, on its axis (the map)
                    gx, gy = self._lanes_end(k) - 0.5 - pose[r, 0], self._in_y(k) - pose[r, 1]
                    goal[r] = np.arctan2(gy, gx) - pose[r, 2]
                    avoid[r] = False
                if not self.seen_white[r] and white[r]:  # off the repository floor: the north lane
                    self._anchor(r, odom, (self._lanes_end(k) - 0.07, self._in_y(k), pose[r, 2]))
                lane[r] = self.seen_white[r]
                if lane[r]:
                    self._on_lane(r, odom, pose, self._in_y(k), light_bearing[r], light_strength[r])
        bearing = wrap(goal)
        with_oa = goal_with_avoidance(bearing, obs, self.robot)
        if np.any(lane):
            # on a one-robot-wide lane only the walls beside steer; a robot ahead is waited for
            ahead = np.abs(self.robot.proximity_angles) < np.radians(50)
            side = np.where(ahead[None, :], self.robot.proximity_range, obs.proximity)
            rng_ir = self.robot.proximity_range
            lateral = _goal_with_avoidance(
                np.ascontiguousarray(bearing), np.ascontiguousarray(side), self.robot.ir_dir, rng_ir, 2.0
            )
            with_oa = np.where(lane, lateral, with_oa)
            # a robot ahead: its lit LED ring in the camera, close and in front (walls show none)
            b = obs.blobs
            close = (b.distance < 0.3) & (np.abs(b.bearing) < np.radians(35))
            robot_ahead = b.valid & (b.colour[:, :, 1] > 0.5) & close
            speed = np.where(lane & robot_ahead.any(axis=1), 0.0, speed)
        bearing = np.where(avoid, with_oa, bearing)
        left, right = steer(bearing, speed)
        # the U-turn arcs: radius band/4 (the tracks' speeds v (1 -+ b / (2 R)))
        ratio = self.robot.wheel_separation / (2 * p["band"] / 4)
        left = np.where(arc, p["speed"] * (1 - ratio) * 0.6, left)
        right = np.where(arc, p["speed"] * (1 + ratio) * 0.6, right)
        left = np.where(backing, -0.5 * p["speed"], left)
        right = np.where(backing, -0.5 * p["speed"], right)
        leds = np.tile([0.0, 1.0, 0.0], (n, 1))  # green ring: what other robots' cameras see
        return Command(left=left, right=right, grip=grip, release=release, leds=leds)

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
            yaw = np.arctan2(self._in_y(k) - lane_y, self.params["lanes_x"] - 0.55 - pose[r, 0]) - light_bearing
        self._anchor(r, odom, (pose[r, 0], lane_y, yaw))
        pose[r, 1], pose[r, 2] = lane_y, yaw

    def _turn(self, k: int) -> list[tuple[float, float]]:
        """At a closed object repository: from the south lane's end over to the north lane's axis."""
        e = self._lanes_end(k)
        return [(e + 0.4, self._base(k) + self.params["band"] / 2), (e + 0.35, self._in_y(k))]

    def report(self) -> dict[str, np.ndarray]:
        return {"task": self.task.copy()}
