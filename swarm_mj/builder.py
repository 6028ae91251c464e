"""Assembly: a validated scenario -> the compiled model, its id tables and every part of a world.

The arena builds its spec (``swarm_mj.arena``); objects and robots attach themselves to it
(``swarm_mj.robots``), each robot at its group's fidelity level (``swarm_mj.fidelity``) with its
gripper weld; the compiled model's ids are then looked up once per group.

The robots attach without what mj_step would place every step for nobody (``robots.robot_spec``
with ``physics_only``): their geoms that only render, their sensor sites and rangefinders (the
sensor layer casts from the robot type's sensor layout; MuJoCo's sensors are off in the step),
nor the rendering shell those geoms leave empty. That is a third of a fast foot-bot step, with
the same trajectories bit for bit; the robots' collision hulls are in the visible geom group,
so a viewer of the physics model (dm_control's) still shows them. ``scene_spec`` builds the
same world whole (the same joints, in the same order, and the shells), for renders and MuJoCo's
own rangefinders (``swarm_mj.scene``). The controllers and the scenario are the classes the
configuration resolved when the file was read.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from swarm_mj import mujoco_log, seeding
from swarm_mj.actuation import Actuators
from swarm_mj.arena import ArenaLayout, build_arena
from swarm_mj.bodies import Group, Objects
from swarm_mj.config import Config, SwarmConfig
from swarm_mj.control import SENSE_NAMES
from swarm_mj.gripper import Grippers
from swarm_mj.placement import sample_poses
from swarm_mj.robots import attach_object, attach_robot, robot_type
from swarm_mj.scenarios.base import Scenario
from swarm_mj.sensors import GroupSenses, SensorLayer

#: Contacts' time constant (MuJoCo's default), s; never below one physics step.
CONTACT_TIMECONST = 0.02
#: Clearance radius of an object at a source when robots are placed, m.
OBJECT_PLACEMENT_RADIUS = 0.06
#: Convergence tolerance of MuJoCo's convex collision (CCD); its default, 1e-6, gave two upright
#: s-bot chassis touching side by side a 67-mm penetration along a wrong normal, which tipped
#: one over (tests/test_contacts.py keeps the case).
CCD_TOLERANCE = 1e-7


@dataclass
class Assembly:
    """Everything a ``World`` is made of."""

    model: mujoco.MjModel
    data: mujoco.MjData
    layout: ArenaLayout
    groups: list[Group]
    objects: Objects
    grippers: Grippers
    senses: SensorLayer
    scenario: Scenario


def build(config: Config, seed: int) -> Assembly:
    """Build the world of ``config`` with run seed ``seed``; ValueError if it cannot be built."""
    mujoco_log.install()
    layout = config.arena.layout()
    spec = build_arena(layout)
    spec.option.timestep = config.run.physics_dt
    # sensors are evaluated by the sensor layer at the control tick, never inside mj_step
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_SENSOR
    # no body has more than a few colliding geoms: the mid-phase's bounding-volume trees cost more
    # than they prune (5 % of a full-fidelity step; the same contacts, bit for bit)
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_MIDPHASE
    spec.option.ccd_tolerance = CCD_TOLERANCE
    obj_names, obj_kinds, obj_home = _attach_objects(spec, layout)
    start_poses, names = _attach_robots(spec, config, layout, obj_home, seed)
    try:
        model = spec.compile()
    except Exception as exc:
        raise ValueError(f"cannot compile the world: {exc}") from exc
    model.flg_surfacevel = 1
    model.opt.disableflags |= _idle_stages(model)
    if config.run.physics_dt > CONTACT_TIMECONST / 2:
        _stiffen_planar_contacts(model, config.run.physics_dt)
    data = mujoco.MjData(model)
    objects = _objects(model, obj_names, obj_kinds, obj_home)
    _let_objects_sleep(model, objects)
    groups = []
    for gi, sw in enumerate(config.swarm):
        robots = np.arange(sum(g.n for g in groups), sum(g.n for g in groups) + sw.count)
        groups.append(_group(model, config, sw, gi, robots, names[gi], start_poses[gi], seed))
    return Assembly(
        model=model,
        data=data,
        layout=layout,
        groups=groups,
        objects=objects,
        grippers=_grippers(model, data, groups, objects),
        senses=SensorLayer(
            layout,
            robot_radius=np.concatenate([np.full(g.n, g.rtype.body_radius) for g in groups]),
            robot_height=np.concatenate([np.full(g.n, g.rtype.height) for g in groups]),
            led_height=np.concatenate([np.full(g.n, g.rtype.led_height) for g in groups]),
            object_radius=objects.radius,
            object_height=objects.height,
            object_colour=objects.colour,
        ),
        scenario=config.scenario.scenario_class(config.scenario.params),
    )


def _attach_objects(spec: mujoco.MjSpec, layout: ArenaLayout) -> tuple[list[str], list[str], np.ndarray]:
    """The sources' objects: names, model kinds and home positions (M, 2)."""
    names, kinds, home = [], [], []
    for source in layout.sources:
        for pos in source.object_positions():
            name = f"obj_{len(names):03d}"
            attach_object(spec, source.object, name, pos)
            names.append(name)
            kinds.append(source.object)
            home.append(pos)
    return names, kinds, np.asarray(home, dtype=float).reshape(-1, 2)


def scene_spec(config: Config) -> mujoco.MjSpec:
    """The world of ``config`` whole, as it looks (``swarm_mj.scene``): the arena, objects and robots
    of ``build`` in the same order, the robots with every geom, site and sensor of their models
    (where they stand is the physics state's, copied in)."""
    layout = config.arena.layout()
    spec = build_arena(layout)
    _attach_objects(spec, layout)
    for sw in config.swarm:
        rtype = robot_type(sw.robot)
        for name in robot_names(sw):
            attach_robot(spec, rtype, sw.level, name)
    return spec


def robot_names(sw: SwarmConfig) -> list[str]:
    """The names (attach prefixes) of a swarm entry's robots."""
    return [f"{sw.label}_{i:03d}" for i in range(sw.count)]


def _attach_robots(
    spec: mujoco.MjSpec, config: Config, layout: ArenaLayout, obj_home: np.ndarray, seed: int
) -> tuple[list[np.ndarray], list[list[str]]]:
    """Every group's robots, placed (world truth, from the run's placement stream) and attached
    without what only renders."""
    rng = seeding.stream(seed, "placement")
    taken, taken_r = obj_home.copy(), [OBJECT_PLACEMENT_RADIUS] * len(obj_home)
    poses_per_group, names_per_group = [], []
    for gi, sw in enumerate(config.swarm):
        rtype = robot_type(sw.robot)
        if sw.start_poses is not None:
            poses = np.asarray(sw.start_poses, dtype=float)
        else:
            zone = sw.start_zone or "arena"
            poses = sample_poses(
                rng, layout, zone, sw.count, rtype.body_radius, taken, np.asarray(taken_r), f"swarm.{gi}"
            )
        taken = np.vstack([taken, poses[:, :2]])
        taken_r += [rtype.body_radius] * sw.count
        names = robot_names(sw)
        for name in names:
            attach_robot(spec, rtype, sw.level, name, physics_only=True)
        poses_per_group.append(poses)
        names_per_group.append(names)
    return poses_per_group, names_per_group


def _stiffen_planar_contacts(model: mujoco.MjModel, dt: float) -> None:
    """Contacts of planar (fast) robots and walls keep a one-step time constant at steps above
    10 ms, where MuJoCo ("refsafe") would soften every contact to two steps: at 20 ms two robots
    meeting head-on at 0.2 m/s then overlap 0.7 mm instead of 7.7 mm. Bodies with a free joint
    (objects, full-fidelity robots), the floor and the gripper welds keep two steps, which they
    need to stay stable."""
    m = model
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_REFSAFE
    free = m.jnt_type[m.body_jntadr[m.geom_bodyid]] == mujoco.mjtJoint.mjJNT_FREE
    free &= m.body_jntnum[m.geom_bodyid] > 0
    floor = m.geom_type == mujoco.mjtGeom.mjGEOM_PLANE
    m.eq_solref[:, 0] = np.maximum(m.eq_solref[:, 0], 2 * dt)
    m.geom_solref[:, 0] = np.where(
        free | floor, np.maximum(m.geom_solref[:, 0], 2 * dt), np.maximum(m.geom_solref[:, 0], dt)
    )


def _joint_adr(model: mujoco.MjModel, bodies: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """qpos and dof addresses of each body's first joint."""
    joints = model.body_jntadr[bodies]
    return model.jnt_qposadr[joints].astype(int), model.jnt_dofadr[joints].astype(int)


def _objects(model: mujoco.MjModel, names: list[str], kinds: list[str], home: np.ndarray) -> Objects:
    bodies = np.array([model.body(f"{n}/{k}").id for n, k in zip(names, kinds, strict=True)], dtype=int)
    geoms = model.body_geomadr[bodies]
    qpos_adr, dof_adr = _joint_adr(model, bodies)
    return Objects(
        names=names,
        kinds=kinds,
        body_ids=bodies,
        qpos_adr=qpos_adr,
        dof_adr=dof_adr,
        radius=model.geom_size[geoms, 0].copy(),
        height=2 * model.geom_size[geoms, 1],
        colour=model.geom_rgba[geoms, :3].copy().reshape(-1, 3),
        home=home,
    )


def _idle_stages(model: mujoco.MjModel) -> int:
    """Disable bits of the step's stages that ``model`` gives nothing to compute: springs and
    dampers (with no gravity compensation or fluid forces either: the two bits off skip every
    passive force), friction loss, limits and control clamping. MuJoCo would loop over every
    joint, tendon and actuator each step to find nothing; the trajectories are the same bit
    for bit (4-13 % of a fast physics step)."""
    bits = mujoco.mjtDisableBit
    flags = 0
    no_fluid = model.opt.density == 0 and model.opt.viscosity == 0
    if no_fluid and not model.body_gravcomp.any() and model.nflex == 0:
        if not (model.jnt_stiffness.any() or model.tendon_stiffness.any()):
            flags |= bits.mjDSBL_SPRING
        if not (model.dof_damping.any() or model.tendon_damping.any()):
            flags |= bits.mjDSBL_DAMPER
    if not (model.dof_frictionloss.any() or model.tendon_frictionloss.any()):
        flags |= bits.mjDSBL_FRICTIONLOSS
    if not (model.jnt_limited.any() or model.tendon_limited.any()):
        flags |= bits.mjDSBL_LIMIT
    if not model.actuator_ctrllimited.any():
        flags |= bits.mjDSBL_CLAMPCTRL
    return int(flags)


def _let_objects_sleep(model: mujoco.MjModel, objects: Objects) -> None:
    """Objects at rest sleep (MuJoCo skips their contacts and dynamics until something touches,
    grips or moves them); robots never do, as their drive (surface velocities, servo targets)
    would not wake them."""
    model.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_SLEEP
    model.tree_sleep_policy[:] = mujoco.mjtSleepPolicy.mjSLEEP_NEVER
    model.tree_sleep_policy[model.body_treeid[objects.body_ids]] = mujoco.mjtSleepPolicy.mjSLEEP_ALLOWED


def _group(
    model: mujoco.MjModel,
    config: Config,
    sw: SwarmConfig,
    gi: int,
    robots: np.ndarray,
    names: list[str],
    start_poses: np.ndarray,
    seed: int,
) -> Group:
    """Group ``gi``: its ids in the compiled model, its controller, senses and actuators."""
    rtype, level, period = robot_type(sw.robot), sw.level, config.run.control_period
    body = np.array([model.body(f"{n}/{rtype.root}").id for n in names], dtype=int)
    qpos_adr, dof_adr = _joint_adr(model, body)
    return Group(
        index=gi,
        label=sw.label,
        rtype=rtype,
        level=level,
        robots=robots,
        names=names,
        body_ids=body,
        qpos_adr=qpos_adr,
        dof_adr=dof_adr,
        start_poses=start_poses,
        controller=sw.controller_class(sw.count, rtype, sw.params, seeding.stream(seed, f"controller/{gi}")),
        senses=GroupSenses(
            rtype,
            robots,
            sw.sensors.noise_levels(),
            sw.sensors.camera_range or rtype.camera_range,
            sw.sensors.max_blobs,
            seeding.stream(seed, f"sensors/{gi}"),
            SENSE_NAMES if sw.controller_class.SENSES is None else sw.controller_class.SENSES,
        ),
        actuators=Actuators(
            rtype,
            level.drive(model, rtype, names, period),
            len(names),
            sw.drift_sigma,
            sw.drift_mu,
            seeding.stream(seed, f"drift/{gi}"),
            period,
            sw.drift_model,
        ),
    )


def _grippers(model: mujoco.MjModel, data: mujoco.MjData, groups: list[Group], objects: Objects) -> Grippers:
    return Grippers(
        model,
        data,
        np.concatenate([g.body_ids for g in groups]),
        welds=np.array([model.equality(f"{n}/grip").id for g in groups for n in g.names], dtype=int),
        gripper_local=np.concatenate(
            [np.tile(model.site_pos[model.site(f"{g.names[0]}/gripper").id], (g.n, 1)) for g in groups]
        ),
        reach=np.concatenate([np.full(g.n, g.rtype.gripper_reach) for g in groups]),
        object_bodies=objects.body_ids,
        object_radius=objects.radius,
    )
