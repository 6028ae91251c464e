"""The world: arena, robots and objects compiled into one MjModel, and the control loop.

``World.tick`` advances one control period:
    scenario.before_step -> per group: observation -> controller -> commands (gripper, LEDs,
    odometry, clipping, drift, track drive) -> mj_step x substeps (in C, sensors off) ->
    scenario.after_step.
Python runs once per group per tick, never per robot per physics step.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import mujoco
import numpy as np

import controllers
from swarm_mj import actuation, odometry, seeding
from swarm_mj.arena import ArenaLayout, build_arena
from swarm_mj.config import Config, SwarmConfig
from swarm_mj.control import GRIP_NONE, GRIP_OK, Command, Controller, Observation
from swarm_mj.geometry import Shapes
from swarm_mj.gripper import Grippers
from swarm_mj.robots import RobotType, object_spec, robot_spec, robot_type, yaw_quat
from swarm_mj.scenarios import Scenario, scenario_class
from swarm_mj.sensors import GroupSenses, proximity_mujoco

#: Colour of an LED ring whose LEDs are off (RGBA).
RING_OFF = np.array([0.9, 0.9, 0.9, 0.3])
#: Contacts' time constant (MuJoCo's default), s; never below one physics step.
CONTACT_TIMECONST = 0.02
#: Free space kept between robots (and objects) when placing them, m.
PLACEMENT_CLEARANCE = 0.02


@dataclass
class Group:
    """One swarm entry of the scenario: robots of one type, fidelity and controller.

    ``robots`` are global robot indices (rows of ``World.poses()``).
    """

    index: int
    label: str
    config: SwarmConfig
    rtype: RobotType
    robots: np.ndarray
    names: list[str]
    body_ids: np.ndarray
    qpos_adr: np.ndarray
    dof_adr: np.ndarray
    led_geoms: np.ndarray
    ring_geoms: np.ndarray
    drive: actuation.TrackDrive
    controller: Controller
    senses: GroupSenses
    rangefinders: np.ndarray
    rng_drift: np.random.Generator
    mu: np.ndarray = field(default=None)  # type: ignore[assignment]
    odometry: np.ndarray = field(default=None)  # type: ignore[assignment]
    grip_result: np.ndarray = field(default=None)  # type: ignore[assignment]
    led_rgb: np.ndarray = field(default=None)  # type: ignore[assignment]
    command: Command | None = None
    last_obs: Observation | None = None

    @property
    def n(self) -> int:
        return len(self.robots)

    @property
    def fidelity(self) -> str:
        return self.config.fidelity

    def resample_mu(self, rows: np.ndarray) -> None:
        """Pini 2013, Algorithm 1 (lines 8-10): new mu at start and at every grip."""
        if self.config.drift_mu is not None:
            self.mu[rows] = self.config.drift_mu
        else:
            self.mu[rows] = actuation.sample_mu(self.rng_drift, self.config.drift_sigma, len(rows))


@dataclass
class Objects:
    """The world's grippable objects. ``home`` are their start positions (sources)."""

    names: list[str]
    kinds: list[str]
    body_ids: np.ndarray
    qpos_adr: np.ndarray
    dof_adr: np.ndarray
    radius: np.ndarray
    height: np.ndarray
    colour: np.ndarray
    home: np.ndarray

    @property
    def n(self) -> int:
        return len(self.names)


def _sample_poses(
    rng: np.random.Generator,
    layout: ArenaLayout,
    zone_name: str,
    n: int,
    radius: float,
    taken: np.ndarray,
    taken_radius: np.ndarray,
    where: str,
) -> np.ndarray:
    """n poses (x, y, yaw) in the zone, clear of the walls, of ``taken`` and of each other."""
    zone = layout.zone(zone_name)
    x0, y0, x1, y1 = zone.rect
    w, h = layout.size
    # the whole body inside the zone, and clear of the walls
    lo = np.array([max(x0 + radius, radius + 0.005), max(y0 + radius, radius + 0.005)])
    hi = np.array([min(x1 - radius, w - radius - 0.005), min(y1 - radius, h - radius - 0.005)])
    need = n * np.pi * (radius + PLACEMENT_CLEARANCE / 2) ** 2
    area = np.prod(np.maximum(hi - lo + 2 * radius, 0))
    if np.any(hi <= lo) or need > 0.6 * area:
        raise ValueError(
            f"{where}: {n} robots of radius {radius} m do not fit in zone {zone_name!r} "
            f"({x1 - x0:.2f} x {y1 - y0:.2f} m)"
        )
    pts = list(taken)
    radii = list(taken_radius)
    out = []
    attempts = 0
    while len(out) < n:
        attempts += 1
        if attempts > 2000 * n:
            raise ValueError(
                f"{where}: could place only {len(out)} of {n} robots in zone {zone_name!r} without overlap"
            )
        p = rng.uniform(lo, hi)
        if pts:
            dist = np.linalg.norm(np.asarray(pts) - p, axis=1)
            if np.any(dist < np.asarray(radii) + radius + PLACEMENT_CLEARANCE):
                continue
        pts.append(p)
        radii.append(radius)
        out.append((p[0], p[1], rng.uniform(-np.pi, np.pi)))
    return np.asarray(out)


class World:
    """A compiled arena with its robots and objects, stepping under their controllers.

    Args:
        config: the validated scenario.
        seed: overrides ``config.run.seed``.
    """

    def __init__(self, config: Config, seed: int | None = None):
        self.config = config
        self.seed = config.run.seed if seed is None else seed
        self.layout = config.arena.layout()
        run = config.run
        self.control_period = run.control_period
        self.substeps = run.substeps
        self.scenario: Scenario = scenario_class(config.scenario.kind)(config.scenario.params)

        spec = build_arena(self.layout)
        spec.option.timestep = run.physics_dt
        # sensors are evaluated by the sensor layer at the control tick, never inside mj_step
        spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_SENSOR

        # objects of the sources
        obj_names, obj_kinds, obj_home = [], [], []
        for source in self.layout.sources:
            for pos in source.object_positions():
                name = f"obj_{len(obj_names):03d}"
                frame = spec.worldbody.add_frame(pos=[pos[0], pos[1], 0.0])
                spec.attach(object_spec(source.object), prefix=f"{name}/", frame=frame)
                obj_names.append(name)
                obj_kinds.append(source.object)
                obj_home.append(pos)
        obj_home_arr = np.asarray(obj_home, dtype=float).reshape(-1, 2)

        # robots: poses first (placement is world truth, from the run's placement stream)
        rng_place = seeding.stream(self.seed, "placement")
        taken = obj_home_arr.copy()
        taken_r = [0.06] * len(obj_home)
        self._start_poses: list[np.ndarray] = []
        names_per_group: list[list[str]] = []
        for gi, sw in enumerate(config.swarm):
            rtype = robot_type(sw.robot)
            where = f"swarm.{gi}"
            if sw.start_poses is not None:
                poses = np.asarray(sw.start_poses, dtype=float)
            else:
                poses = _sample_poses(
                    rng_place,
                    self.layout,
                    sw.start_zone or "arena",
                    sw.count,
                    rtype.body_radius,
                    taken,
                    np.asarray(taken_r),
                    where,
                )
            taken = np.vstack([taken, poses[:, :2]])
            taken_r += [rtype.body_radius] * sw.count
            self._start_poses.append(poses)
            names = [f"{sw.label}_{i:03d}" for i in range(sw.count)]
            names_per_group.append(names)
            for name in names:
                frame = spec.worldbody.add_frame()
                spec.attach(robot_spec(sw.robot, sw.fidelity), prefix=f"{name}/", frame=frame)
                spec.add_equality(
                    name=f"{name}/grip",
                    type=mujoco.mjtEq.mjEQ_WELD,
                    objtype=mujoco.mjtObj.mjOBJ_BODY,
                    name1=f"{name}/{rtype.root}",
                    name2="world",
                    active=False,
                    data=[0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 1, 0],
                )
        try:
            self.model = spec.compile()
        except Exception as exc:
            raise ValueError(f"cannot compile the world: {exc}") from exc
        self.model.flg_surfacevel = 1
        if run.physics_dt > CONTACT_TIMECONST / 2:
            self._stiffen_planar_contacts(run.physics_dt)
        self.data = mujoco.MjData(self.model)
        self.spec = spec
        m = self.model

        ob = np.array([m.body(f"{n}/{k}").id for n, k in zip(obj_names, obj_kinds, strict=True)], dtype=int)
        # Objects at rest sleep (MuJoCo skips their contacts and dynamics until something touches,
        # grips or moves them: 20 foot-bots and 5 resting objects step 53 -> 35 us); robots never
        # do, as their drive (surface velocities, servo targets) would not wake them.
        m.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_SLEEP
        m.tree_sleep_policy[:] = mujoco.mjtSleepPolicy.mjSLEEP_NEVER
        m.tree_sleep_policy[m.body_treeid[ob]] = mujoco.mjtSleepPolicy.mjSLEEP_ALLOWED
        self.objects = Objects(
            names=obj_names,
            kinds=obj_kinds,
            body_ids=ob,
            qpos_adr=np.array([m.jnt_qposadr[m.body_jntadr[b]] for b in ob], dtype=int),
            dof_adr=np.array([m.jnt_dofadr[m.body_jntadr[b]] for b in ob], dtype=int),
            radius=np.array([m.geom_size[m.body_geomadr[b]][0] for b in ob]),
            height=np.array([2 * m.geom_size[m.body_geomadr[b]][1] for b in ob]),
            colour=np.array([m.geom_rgba[m.body_geomadr[b]][:3] for b in ob]).reshape(-1, 3),
            home=obj_home_arr,
        )

        self.groups: list[Group] = []
        start = 0
        for gi, sw in enumerate(config.swarm):
            rtype = robot_type(sw.robot)
            names = names_per_group[gi]
            body = np.array([m.body(f"{n}/{rtype.root}").id for n in names], dtype=int)
            left = right = np.zeros((len(names), 0), dtype=int)
            acts = np.zeros((len(names), 3), dtype=int)
            if sw.fidelity == "full":
                left = np.array([[m.geom(f"{n}/{g}").id for g in rtype.track_geoms[0]] for n in names], dtype=int)
                right = np.array([[m.geom(f"{n}/{g}").id for g in rtype.track_geoms[1]] for n in names], dtype=int)
            else:
                acts = np.array(
                    [[m.actuator(f"{n}/{a}").id for a in ("drive_x", "drive_y", "drive_yaw")] for n in names],
                    dtype=int,
                )
            leds = np.array([[m.geom(f"{n}/led_{k:02d}").id for k in range(rtype.n_leds)] for n in names], dtype=int)
            controller = controllers.controller_class(sw.controller)(
                sw.count, rtype, sw.params, seeding.stream(self.seed, f"controller/{gi}")
            )
            self.groups.append(
                Group(
                    index=gi,
                    label=sw.label,
                    config=sw,
                    rtype=rtype,
                    robots=np.arange(start, start + sw.count),
                    names=names,
                    body_ids=body,
                    qpos_adr=np.array([m.jnt_qposadr[m.body_jntadr[b]] for b in body], dtype=int),
                    dof_adr=np.array([m.jnt_dofadr[m.body_jntadr[b]] for b in body], dtype=int),
                    led_geoms=leds,
                    ring_geoms=np.array([m.geom(f"{n}/turret").id for n in names], dtype=int),
                    drive=actuation.TrackDrive(
                        m, sw.fidelity, rtype.wheel_separation, left, right, acts, run.control_period
                    ),
                    controller=controller,
                    senses=GroupSenses(
                        rtype,
                        np.arange(start, start + sw.count),
                        sw.sensors.noise_levels(),
                        sw.sensors.camera_range or rtype.camera_range,
                        sw.sensors.max_blobs,
                        seeding.stream(self.seed, f"sensors/{gi}"),
                    ),
                    rangefinders=np.array(
                        [[m.sensor(f"{n}/ir_{k:02d}").id for k in range(rtype.n_proximity)] for n in names], dtype=int
                    ),
                    rng_drift=seeding.stream(self.seed, f"drift/{gi}"),
                )
            )
            start += sw.count
        self.n_robots = start
        self._walls = self.layout.wall_segments()
        self._wall_boxes = np.array([w.corners() for w in self.layout.walls]).reshape(-1, 4, 2)
        self._lights = np.array([lt.pos for lt in self.layout.lights], float).reshape(-1, 3)
        self._light_intensity = np.array([lt.intensity for lt in self.layout.lights], float)
        self._robot_radius = np.concatenate([np.full(g.n, g.rtype.body_radius) for g in self.groups])
        self._robot_height = np.concatenate([np.full(g.n, g.rtype.height) for g in self.groups])
        self._led_height = np.concatenate([np.full(g.n, g.rtype.led_height) for g in self.groups])
        self._snapshot: tuple | None = None
        #: phase -> wall seconds, filled by tick when not None (swarm-mj bench)
        self.timing: dict[str, float] | None = None
        robot_bodies = np.concatenate([g.body_ids for g in self.groups])
        gripper_local = np.concatenate(
            [np.tile(m.site_pos[m.site(f"{g.names[0]}/gripper").id], (g.n, 1)) for g in self.groups]
        )
        self.grippers = Grippers(
            m,
            self.data,
            robot_bodies,
            welds=np.array([m.equality(f"{n}/grip").id for g in self.groups for n in g.names], dtype=int),
            gripper_local=gripper_local,
            reach=np.concatenate([np.full(g.n, g.rtype.gripper_reach) for g in self.groups]),
            object_bodies=self.objects.body_ids,
            object_radius=self.objects.radius,
        )
        self.reset()

    def _stiffen_planar_contacts(self, dt: float) -> None:
        """Contacts of planar (fast) robots and walls keep a one-step time constant at steps above
        10 ms, where MuJoCo ("refsafe") would soften every contact to two steps: at 20 ms two robots
        meeting head-on at 0.2 m/s then overlap 0.7 mm instead of 7.7 mm. Bodies with a free joint
        (objects, full-fidelity robots), the floor and the gripper welds keep two steps, which they
        need to stay stable."""
        m = self.model
        m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_REFSAFE
        free = m.jnt_type[m.body_jntadr[m.geom_bodyid]] == mujoco.mjtJoint.mjJNT_FREE
        free &= m.body_jntnum[m.geom_bodyid] > 0
        floor = m.geom_type == mujoco.mjtGeom.mjGEOM_PLANE
        m.eq_solref[:, 0] = np.maximum(m.eq_solref[:, 0], 2 * dt)
        m.geom_solref[:, 0] = np.where(
            free | floor, np.maximum(m.geom_solref[:, 0], 2 * dt), np.maximum(m.geom_solref[:, 0], dt)
        )

    # --- state ---------------------------------------------------------------------------------

    def reset(self) -> None:
        """Put robots at their start poses, objects at home, controllers and odometry at zero."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        self.grippers.reset()
        for g, poses in zip(self.groups, self._start_poses, strict=True):
            self.set_poses(g, poses)
            g.mu = np.zeros(g.n)
            g.resample_mu(np.arange(g.n))
            g.odometry = np.zeros((g.n, 3))
            g.grip_result = np.full(g.n, GRIP_NONE, dtype=np.int8)
            g.led_rgb = np.zeros((g.n, 3))
            m.geom_rgba[g.led_geoms, :3] = 0.0
            m.geom_rgba[g.ring_geoms] = RING_OFF
            g.controller.reset(None)
            g.drive.apply(d, np.zeros(g.n), np.zeros(g.n), np.zeros(g.n))
            g.command = None
            g.last_obs = None
        for k in range(self.objects.n):
            a = self.objects.qpos_adr[k]
            d.qpos[a : a + 7] = [*self.objects.home[k], 0.0, 1.0, 0.0, 0.0, 0.0]
        mujoco.mj_forward(m, d)
        self.ticks = 0
        self.physics_steps = 0
        self.events: list[dict] = []
        self.virtual_holding = np.zeros(self.n_robots, bool)
        self.scenario.initialize_episode(self)

    def set_poses(self, group: Group, poses: np.ndarray, rows: np.ndarray | None = None) -> None:
        """Teleport robots of ``group`` (rows, default all) to poses (k, 3): x, y, yaw."""
        rows = np.arange(group.n) if rows is None else np.asarray(rows)
        d = self.data
        adr = group.qpos_adr[rows]
        dof = group.dof_adr[rows]
        if group.fidelity == "full":
            d.qpos[adr[:, None] + np.arange(3)] = np.column_stack([poses[:, :2], np.zeros(len(rows))])
            d.qpos[adr[:, None] + np.arange(3, 7)] = yaw_quat(poses[:, 2])
            d.qvel[dof[:, None] + np.arange(6)] = 0.0
        else:
            d.qpos[adr[:, None] + np.arange(3)] = poses
            d.qvel[dof[:, None] + np.arange(3)] = 0.0

    @property
    def time(self) -> float:
        return float(self.data.time)

    def group_poses(self, group: Group) -> np.ndarray:
        """World truth: (n, 3) x, y (m), yaw (rad) of the group's robots."""
        q = self.data.qpos
        if group.fidelity == "fast":
            out = q[group.qpos_adr[:, None] + np.arange(3)].copy()
            out[:, 2] = np.angle(np.exp(1j * out[:, 2]))
            return out
        xyz = q[group.qpos_adr[:, None] + np.arange(3)]
        w, x, y, z = q[group.qpos_adr[:, None] + np.arange(3, 7)].T
        yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
        return np.column_stack([xyz[:, :2], yaw])

    def poses(self) -> np.ndarray:
        """World truth: (N, 3) poses of all robots, in global robot order."""
        return np.vstack([self.group_poses(g) for g in self.groups])

    def object_positions(self) -> np.ndarray:
        """World truth: (M, 3) object positions, m."""
        q = self.data.qpos
        return q[self.objects.qpos_adr[:, None] + np.arange(3)].copy()

    def robot_name(self, index: int) -> str:
        """Name of global robot ``index`` (e.g. "footbot_007")."""
        for g in self.groups:
            if g.robots[0] <= index <= g.robots[-1]:
                return g.names[index - g.robots[0]]
        raise IndexError(f"no robot {index}")

    def log_event(self, robot: int, kind: str, detail: str = "") -> None:
        """Record an event (grip, drop, hand-over, transfer, task switch...) at the current time."""
        self.events.append({"t": self.time, "robot": self.robot_name(robot), "kind": kind, "detail": detail})

    # --- the loop ------------------------------------------------------------------------------

    def shapes(self) -> tuple[np.ndarray, Shapes]:
        """World truth for the sensor layer, once per tick: all robot poses and the obstacles."""
        key = (self.ticks, self.physics_steps)
        if self._snapshot is None or self._snapshot[0] != key:
            poses = self.poses()
            objs = self.object_positions()
            shapes = Shapes(
                centres=np.vstack([poses[:, :2], objs[:, :2]]),
                radii=np.concatenate([self._robot_radius, self.objects.radius]),
                heights=np.concatenate([self._robot_height, objs[:, 2] + self.objects.height]),
                # an object in a gripper belongs to its holder: the holder's own senses skip it
                owner=np.concatenate([np.arange(self.n_robots), self.grippers.holder]),
                seg_a=self._walls[0],
                seg_b=self._walls[1],
                seg_height=self._walls[2],
                bounds=self.layout.size,
                boxes=self._wall_boxes,
            )
            self._snapshot = (key, poses, shapes)
        return self._snapshot[1], self._snapshot[2]

    def shapes_changed(self) -> None:
        """Scenario logic moved bodies within a tick: the next ``shapes`` call recomputes."""
        self._snapshot = None

    def camera_targets(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """What cameras can see: lit LED rings and object marks: positions (T, 3), colours, owners."""
        poses, _ = self.shapes()
        rgb = np.vstack([g.led_rgb for g in self.groups])
        lit = np.flatnonzero(rgb.max(axis=1) > 0)
        objs = self.object_positions()
        pos = np.vstack(
            [
                np.column_stack([poses[lit, :2], self._led_height[lit]]),
                np.column_stack([objs[:, :2], objs[:, 2] + self.objects.height]),
            ]
        )
        colour = np.vstack([rgb[lit], self.objects.colour])
        owner = np.concatenate([lit, np.full(self.objects.n, -1)])
        return pos, colour, owner

    def proximity_mujoco(self, group: Group) -> np.ndarray:
        """The group's proximity readings from MuJoCo's rangefinders (no noise), for checks."""
        return proximity_mujoco(self.model, self.data, group.rangefinders, group.rtype.proximity_range)

    def senses_now(self) -> dict[str, dict[str, np.ndarray]]:
        """Last observation's sensor readings per group label (for recordings)."""
        return {
            g.label: {
                "proximity": g.last_obs.proximity,
                "light": g.last_obs.light,
                "ground": g.last_obs.ground,
                "camera_distance": np.where(g.last_obs.blobs.valid, g.last_obs.blobs.distance, np.nan),
                "camera_bearing": np.where(g.last_obs.blobs.valid, g.last_obs.blobs.bearing, np.nan),
            }
            for g in self.groups
            if g.last_obs is not None
        }

    def observe(self, group: Group) -> Observation:
        """What the group's robots sense now."""
        poses, shapes = self.shapes()
        mine = poses[group.robots]
        s = group.senses
        targets, colours, owners = self.camera_targets()
        obs = Observation(
            t=self.time,
            dt=self.control_period,
            holding=self.holding(group.robots),
            grip_result=group.grip_result.copy(),
            odometry=group.odometry.copy(),
            proximity=s.proximity(mine, shapes),
            light=s.light(mine, shapes, self._lights, self._light_intensity),
            ground=s.ground(mine, self.layout),
            blobs=s.camera(mine, shapes, targets, colours, owners),
        )
        group.last_obs = obs
        return obs

    def holding(self, robots: np.ndarray) -> np.ndarray:
        """Whether ``robots`` hold an object: in the gripper, or abstract (scenario's flag)."""
        return (self.grippers.held[robots] >= 0) | self.virtual_holding[robots]

    def grip_physical(self, group: Group, rows: np.ndarray) -> np.ndarray:
        """Close the grippers of ``rows`` of ``group`` on the objects in reach (hand-overs included)."""
        grippers = self.grippers
        robots = group.robots[rows]
        was_free = grippers.held[robots] < 0
        holder_before = grippers.holder
        result = grippers.grip(robots)
        for r in robots[(result == GRIP_OK) & was_free]:
            obj = int(grippers.held[r])
            prev = holder_before[obj]
            if prev >= 0:
                self.log_event(int(r), "hand-over", f"{self.objects.names[obj]} from {self.robot_name(prev)}")
            else:
                self.log_event(int(r), "grip", self.objects.names[obj])
        return result

    def release_physical(self, group: Group, rows: np.ndarray) -> None:
        """Open the grippers of ``rows`` of ``group``; objects stay where they are."""
        grippers = self.grippers
        robots = group.robots[rows]
        for r in robots[grippers.held[robots] >= 0]:
            self.log_event(int(r), "drop", self.objects.names[grippers.held[r]])
        grippers.release(robots)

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
        """Change the floor zones during a run (same size and zone names), in renders too."""
        if layout.size != self.layout.size or [z.name for z in layout.zones] != [z.name for z in self.layout.zones]:
            raise ValueError("set_layout: the new layout must keep the arena size and the zone names")
        m = self.model
        for z in layout.zones:
            gid = m.geom(f"zone_{z.name}").id
            x0, y0, x1, y1 = z.rect
            m.geom_size[gid, :2] = [(x1 - x0) / 2, (y1 - y0) / 2]
            m.geom_pos[gid, :2] = [(x0 + x1) / 2, (y0 + y1) / 2]
            m.geom_rgba[gid, :3] = z.grey
        self.layout = layout

    def actuate(self, group: Group, cmd: Command) -> None:
        """Apply one tick's commands: gripper, LEDs, odometry, then track speeds."""
        n = group.n
        group.grip_result[:] = GRIP_NONE
        if cmd.release is not None and np.any(cmd.release):
            self.scenario.release(self, group, np.flatnonzero(np.asarray(cmd.release, bool)))
        if cmd.grip is not None and np.any(cmd.grip):
            rows = np.flatnonzero(np.asarray(cmd.grip, bool))
            was_free = ~self.holding(group.robots[rows])
            result = self.scenario.grip(self, group, rows)
            group.grip_result[rows] = result
            fresh = rows[(result == GRIP_OK) & was_free]
            if len(fresh):
                group.resample_mu(fresh)
        if cmd.leds is not None and not np.array_equal(cmd.leds, group.led_rgb):
            group.led_rgb[:] = np.broadcast_to(cmd.leds, (n, 3))
            self.model.geom_rgba[group.led_geoms, :3] = group.led_rgb[:, None, :]
            # the translucent ring glows in the LEDs' colour (what a render shows of the LEDs)
            lit = group.led_rgb.max(axis=1) > 0
            self.model.geom_rgba[group.ring_geoms] = np.where(
                lit[:, None], np.column_stack([group.led_rgb, np.full(n, 0.85)]), RING_OFF
            )
        if cmd.odometry_reset is not None and np.any(cmd.odometry_reset):
            group.odometry[np.asarray(cmd.odometry_reset, bool)] = 0.0
        vmax = group.rtype.max_speed
        left = actuation.clip_speeds(np.asarray(cmd.left, float), vmax)
        right = actuation.clip_speeds(np.asarray(cmd.right, float), vmax)
        group.odometry = odometry.integrate(
            group.odometry, left, right, group.rtype.wheel_separation, self.control_period
        )
        applied_l, applied_r = actuation.apply_drift(left, right, group.mu)
        yaw = self.data.qpos[group.qpos_adr + 2] if group.fidelity == "fast" else None
        group.drive.apply(self.data, applied_l, applied_r, yaw)
        group.command = cmd

    def tick(self) -> None:
        """Advance one control period."""
        if self.timing is not None:
            return self._tick_timed(self.timing)
        self.scenario.before_step(self)
        for g in self.groups:
            self.actuate(g, g.controller.step(self.observe(g)))
        self.advance()
        self.scenario.after_step(self)

    def _tick_timed(self, timing: dict[str, float]) -> None:
        """``tick`` with the wall time of each phase added to ``timing`` (for the benchmark)."""
        clock = time.perf_counter
        t0 = clock()
        self.scenario.before_step(self)
        t1 = clock()
        timing["scenario"] += t1 - t0
        for g in self.groups:
            t0 = clock()
            obs = self.observe(g)
            t1 = clock()
            cmd = g.controller.step(obs)
            t2 = clock()
            self.actuate(g, cmd)
            t3 = clock()
            timing["sensors"] += t1 - t0
            timing["controllers"] += t2 - t1
            timing["actuation"] += t3 - t2
        t0 = clock()
        self.advance()
        t1 = clock()
        self.scenario.after_step(self)
        t2 = clock()
        timing["physics"] += t1 - t0
        timing["scenario"] += t2 - t1

    def advance(self) -> None:
        """The physics of one control period: ``substeps`` calls of mj_step, in C."""
        mujoco.mj_step(self.model, self.data, self.substeps)
        self.physics_steps += self.substeps
        self.ticks += 1

    def run(self, duration: float) -> None:
        """Tick for ``duration`` simulated seconds (rounded to whole control periods)."""
        for _ in range(round(duration / self.control_period)):
            self.tick()
