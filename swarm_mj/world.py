"""The world: the assembled arena, robots and objects, their state, and the control loop.

``World.tick`` advances one control period through one list of phases:
    scenario.before_step -> per group: sensors (observation) -> controller (command) ->
    actuation (gripper via the scenario, LEDs, odometry, clipping, drift, drive) ->
    physics (mj_step x substeps, in C, sensors off) -> scenario.after_step.
Python runs once per group per phase, never per robot per physics step. With ``timer`` set, the
wall time of each phase is added to it under the phase's name (``swarm-mj bench``).
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable, Mapping

import mujoco
import numpy as np

from swarm_mj import odometry
from swarm_mj.arena import ArenaLayout, show_light, show_zones
from swarm_mj.bodies import Group
from swarm_mj.builder import build
from swarm_mj.config import Config
from swarm_mj.control import GRIP_NONE, GRIP_OK, Command, Controller, Observation
from swarm_mj.geometry import Shapes
from swarm_mj.physics_check import check_step
from swarm_mj.scene import Scene


class World:
    """A compiled arena with its robots and objects, stepping under their controllers.

    Args:
        config: the validated scenario (its names already resolved to classes).
        seed: overrides ``config.run.seed``.
        controllers: group index -> a function of the group that returns the controller to drive
            it instead of the configured one, in place before the first reset (``swarm_mj.env``'s
            stand-in for an outside policy).
    """

    def __init__(
        self,
        config: Config,
        seed: int | None = None,
        controllers: Mapping[int, Callable[[Group], Controller]] | None = None,
    ):
        self.config = config
        self.seed = config.run.seed if seed is None else seed
        parts = build(config, self.seed)
        self.model, self.data = parts.model, parts.data
        self.layout, self.groups, self.objects = parts.layout, parts.groups, parts.objects
        for index, make in (controllers or {}).items():
            self.groups[index].controller = make(self.groups[index])
        self.grippers, self.senses, self.scenario = parts.grippers, parts.senses, parts.scenario
        self.control_period = config.run.control_period
        self.substeps = config.run.substeps
        self.n_robots = sum(g.n for g in self.groups)
        #: phase name -> wall seconds, added to by ``tick`` when not None
        self.timer: dict[str, float] | None = None
        self._phases: list[tuple[str, Callable[[], None]]] = [("scenario", lambda: self.scenario.before_step(self))]
        #: group index -> position of its "controllers" phase in ``_phases`` (where ``swarm_mj.env``
        #: hands a group's decision to an outside policy)
        self.decision_phase: dict[int, int] = {}
        for g in self.groups:
            self.decision_phase[g.index] = len(self._phases) + 1
            self._phases += [
                ("sensors", functools.partial(self.observe, g)),
                ("controllers", functools.partial(self._decide, g)),
                ("actuation", functools.partial(self._actuate_decided, g)),
            ]
        self._phases += [("physics", self.advance), ("scenario", lambda: self.scenario.after_step(self))]
        self.reset()

    def reset(self) -> None:
        """Put robots at their start poses, objects at home, controllers and odometry at zero."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        self.grippers.reset()
        for g in self.groups:
            self.set_poses(g, g.start_poses)
            g.actuators.reset(m, d)
            g.controller.reset(None)
            g.command = g.last_obs = None
        for k in range(self.objects.n):
            a = self.objects.qpos_adr[k]
            d.qpos[a : a + 7] = [*self.objects.home[k], 0.0, 1.0, 0.0, 0.0, 0.0]
        mujoco.mj_forward(m, d)
        self.ticks = 0
        self.physics_steps = 0
        self._snapshot: tuple | None = None
        self.events: list[dict] = []
        #: (time, layout) each time the floor zones changed during the run (``set_layout``)
        self.layout_changes: list[tuple[float, ArenaLayout]] = []
        self.scenario.initialize_episode(self)
        mujoco.mj_kinematics(m, d)  # body positions after the scenario's placements (renders at t = 0)
        for g in self.groups:  # odometry starts where the robots stand now
            g.actuators.odometry_origin = self.group_poses(g)

    @functools.cached_property
    def scene(self) -> Scene:
        """The world as it looks (the full model, for renders): ``scene.sync()`` poses it."""
        return Scene(self)

    # --- world truth ---------------------------------------------------------------------------

    @property
    def time(self) -> float:
        return float(self.data.time)

    def set_poses(self, group: Group, poses: np.ndarray, rows: np.ndarray | None = None) -> None:
        """Teleport robots of ``group`` (rows, default all) to poses (k, 3): x, y, yaw, at rest."""
        rows = np.arange(group.n) if rows is None else np.asarray(rows)
        group.level.write_poses(self.data, group.qpos_adr[rows], group.dof_adr[rows], poses)

    def group_poses(self, group: Group) -> np.ndarray:
        """World truth: (n, 3) x, y (m), yaw (rad) of the group's robots."""
        return group.level.read_poses(self.data.qpos, group.qpos_adr)

    def poses(self) -> np.ndarray:
        """World truth: (N, 3) poses of all robots, in global robot order."""
        if len(self.groups) == 1:
            return self.group_poses(self.groups[0])
        return np.vstack([self.group_poses(g) for g in self.groups])

    def odometry_estimates(self) -> np.ndarray:
        """(N, 3) where each robot's odometry puts it in the world: its odometry pose composed
        with the world pose its odometry frame started from (for recordings and analysis)."""
        return np.vstack([odometry.in_world(g.actuators.odometry_origin, g.actuators.odometry) for g in self.groups])

    def object_positions(self) -> np.ndarray:
        """World truth: (M, 3) object positions, m."""
        return self.data.qpos[self.objects.xyz_adr]  # fancy indexing: a copy

    def shapes(self) -> tuple[np.ndarray, Shapes]:
        """All robot poses and the obstacles for the senses, computed once per tick."""
        key = (self.ticks, self.physics_steps)
        if self._snapshot is None or self._snapshot[0] != key:
            poses = self.poses()
            self._snapshot = (key, poses, self.senses.shapes(poses, self.object_positions(), self.grippers.holder))
        return self._snapshot[1], self._snapshot[2]

    def shapes_changed(self) -> None:
        """Scenario logic moved bodies within a tick: the next ``shapes`` call recomputes."""
        self._snapshot = None

    @functools.cached_property
    def root_bodies(self) -> np.ndarray:
        """Body ids of every robot's root body (global robot order), then every object's."""
        return np.concatenate([*(g.body_ids for g in self.groups), self.objects.body_ids]).astype(np.int64)

    @functools.cached_property
    def _state_table(self) -> np.ndarray:
        table = [list(g.controller.STATES) for g in self.groups for _ in g.names]
        width = max(len(t) for t in table)
        return np.array([t + [""] * (width - len(t)) for t in table], dtype=object)

    def state_text(self, states: np.ndarray) -> np.ndarray:
        """Names of state indices (..., N) of every robot (global order), by its controller's
        ``STATES``; an index the controller does not name reads as the number."""
        states = np.asarray(states)
        table = self._state_table
        known = states < table.shape[1]
        out = table[np.arange(table.shape[0]), np.where(known, states, 0)]
        for at in zip(*np.nonzero(~known), strict=True):
            out[at] = str(states[at])
        return out

    def robot_name(self, index: int) -> str:
        """Name of global robot ``index`` (e.g. "footbot_007")."""
        for g in self.groups:
            if g.robots[0] <= index <= g.robots[-1]:
                return g.names[index - g.robots[0]]
        raise IndexError(f"no robot {index}")

    def log_event(self, robot: int, kind: str, detail: str = "") -> None:
        """Record an event (grip, drop, hand-over, transfer, task switch...) at the current time."""
        self.events.append({"t": self.time, "robot": self.robot_name(robot), "kind": kind, "detail": detail})

    def reported(self, name: str, fill: float) -> np.ndarray:
        """(N,) the value ``name`` that controllers declare in ``REPORTS``; ``fill`` for robots whose
        controller does not report it."""
        return np.concatenate(
            [
                np.asarray(g.controller.reported(name)) if name in g.controller.REPORTS else np.full(g.n, fill)
                for g in self.groups
            ]
        )

    # --- changes the scenario makes --------------------------------------------------------------

    def grip_physical(self, group: Group, rows: np.ndarray) -> np.ndarray:
        """Close the grippers of ``rows`` of ``group`` on the objects in reach (hand-overs included)."""
        robots = group.robots[rows]
        was_free = self.grippers.held[robots] < 0
        holder_before = self.grippers.holder
        result = self.grippers.grip(robots)
        for r in robots[(result == GRIP_OK) & was_free]:
            obj = int(self.grippers.held[r])
            name, prev = self.objects.names[obj], holder_before[obj]
            if prev >= 0:
                self.log_event(int(r), "hand-over", f"{name} from {self.robot_name(prev)}")
            else:
                self.log_event(int(r), "grip", name)
        return result

    def release_physical(self, group: Group, rows: np.ndarray) -> None:
        """Open the grippers of ``rows`` of ``group``; objects stay where they are."""
        robots = group.robots[rows]
        for r in robots[self.grippers.held[robots] >= 0]:
            self.log_event(int(r), "drop", self.objects.names[self.grippers.held[r]])
        self.grippers.release(robots)

    def move_object(self, index: int, xy) -> None:
        """Put object ``index`` upright and at rest at ``xy`` (m), out of any gripper."""
        a, v = self.objects.qpos_adr[index], self.objects.dof_adr[index]
        holders = np.flatnonzero(self.grippers.held == index)
        if len(holders):
            self.grippers.release(holders)
        self.data.qpos[a : a + 7] = [xy[0], xy[1], 0.0, 1.0, 0.0, 0.0, 0.0]
        self.data.qvel[v : v + 6] = 0.0
        self.shapes_changed()

    def set_layout(self, layout: ArenaLayout) -> None:
        """Change the floor zones during a run (same size and zone names), in renders and recordings."""
        if layout.size != self.layout.size or [z.name for z in layout.zones] != [z.name for z in self.layout.zones]:
            raise ValueError("set_layout: the new layout must keep the arena size and the zone names")
        show_zones(self.model, self.data, layout)
        self.layout = layout
        self.layout_changes.append((self.time, layout))

    def switch_light(self, index: int, on: bool) -> None:
        """Switch the arena's light ``index`` on (its layout intensity) or off, for senses and renders."""
        self.senses.light_intensity[index] = self.layout.lights[index].intensity if on else 0.0
        show_light(self.model, index, on)

    # --- the loop ------------------------------------------------------------------------------

    def observe(self, group: Group) -> Observation:
        """Sensors phase: what the group's robots sense now (also kept as ``group.last_obs``)."""
        poses, shapes = self.shapes()
        objects = self.object_positions()
        groups = self.groups
        led_rgb = groups[0].actuators.led_rgb if len(groups) == 1 else np.vstack([g.actuators.led_rgb for g in groups])
        group.last_obs = self.senses.observe(
            group.senses,
            self.time,
            self.control_period,
            self.scenario.holding(self)[group.robots],
            group.actuators.grip_result,
            group.actuators.odometry,
            poses,
            shapes,
            self.senses.camera_targets(poses, objects, led_rgb),
            self.layout,
        )
        return group.last_obs

    def _decide(self, group: Group) -> None:
        group.command = group.controller.step(group.last_obs)

    def _actuate_decided(self, group: Group) -> None:
        self.actuate(group, group.command)

    def actuate(self, group: Group, cmd: Command) -> None:
        """Actuation phase: the gripper (as the scenario decides), then LEDs, odometry and tracks."""
        acts = group.actuators
        acts.grip_result[:] = GRIP_NONE
        if cmd.odometry_reset is not None and np.any(cmd.odometry_reset):
            rows = np.flatnonzero(np.asarray(cmd.odometry_reset, bool))
            acts.odometry_origin[rows] = self.group_poses(group)[rows]
        if cmd.release is not None and np.any(cmd.release):
            self.scenario.release(self, group, np.flatnonzero(np.asarray(cmd.release, bool)))
        if cmd.grip is not None and np.any(cmd.grip):
            rows = np.flatnonzero(np.asarray(cmd.grip, bool))
            was_free = ~self.scenario.holding(self)[group.robots[rows]]
            result = self.scenario.grip(self, group, rows)
            acts.grip_result[rows] = result
            fresh = rows[(result == GRIP_OK) & was_free]
            if len(fresh):
                acts.resample_mu(fresh)
        acts.apply(self.model, self.data, cmd)
        group.command = cmd

    def advance(self) -> None:
        """Physics phase: ``substeps`` calls of mj_step, in C; PhysicsError if MuJoCo warned or the
        state is not finite (``swarm_mj.physics_check``)."""
        t_start = self.time
        mujoco.mj_step(self.model, self.data, self.substeps)
        self.physics_steps += self.substeps
        self.ticks += 1
        check_step(self, t_start)

    def tick(self) -> None:
        """Advance one control period."""
        timer = self.timer
        if timer is None:
            for _, phase in self._phases:
                phase()
            return
        clock = time.perf_counter
        for name, phase in self._phases:
            t0 = clock()
            phase()
            timer[name] = timer.get(name, 0.0) + clock() - t0

    def run(self, duration: float) -> None:
        """Tick for ``duration`` simulated seconds (rounded to whole control periods)."""
        for _ in range(round(duration / self.control_period)):
            self.tick()
