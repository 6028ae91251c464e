"""Robot types and objects: their MJCF, their constants, and how each attaches itself to an arena.

A robot type is one folder under ``models/`` holding ``<name>.xml``. Its kinematic constants
(wheel separation, maximum speed, ...) live in the MJCF's ``<custom><numeric>`` entries, so the
model file is their one source. ``attach_robot`` and ``attach_object`` add one robot (with its
gripper weld) or one object to an arena's spec, as dm_control's entities attach themselves; the
robot's fidelity level (``swarm_mj.fidelity``) transforms its spec first.
"""

from __future__ import annotations

import functools
from importlib import resources
from pathlib import Path

import mujoco
import numpy as np

from swarm_mj.arena import BODY_BIT
from swarm_mj.control import RobotType
from swarm_mj.fidelity import Level

#: Registered robot types: name -> model folder under models/.
ROBOTS: dict[str, str] = {"sbot": "sbot", "footbot": "footbot"}
#: Grippable object models: name -> model folder under models/.
OBJECTS: dict[str, str] = {"footbot_object": "footbot_object", "sbot_object": "sbot_object"}


def models_dir() -> Path:
    """The folder holding the MJCF models (``models/`` of the source tree)."""
    return Path(str(resources.files("swarm_mj.models")))


def model_path(folder: str) -> Path:
    """Path of ``models/<folder>/<folder>.xml``; a clear error when it is missing."""
    path = models_dir() / folder / f"{folder}.xml"
    if not path.is_file():
        raise FileNotFoundError(f"model file {path} does not exist (models/{folder}/{folder}.xml)")
    return path


def load_spec(path: Path) -> mujoco.MjSpec:
    """Parse an MJCF file into a spec; errors name the file."""
    try:
        return mujoco.MjSpec.from_file(str(path))
    except Exception as exc:  # mujoco raises ValueError with the parser's message
        raise ValueError(f"cannot load model {path}: {exc}") from exc


def _numeric(spec: mujoco.MjSpec, name: str, path: Path) -> float:
    numeric = spec.numeric(name)
    if numeric is None or len(numeric.data) == 0:
        raise ValueError(f'model {path} lacks <custom><numeric name="{name}">')
    return float(numeric.data[0])


def _hull(model: mujoco.MjModel, data: mujoco.MjData, path: Path) -> tuple[float, float]:
    """(bottom, top) of the collision hull, the cylinder geom ``chassis``, m above the floor."""
    try:
        geom = model.geom("chassis")
    except KeyError:
        raise ValueError(f'model {path} needs its collision hull as a geom named "chassis"') from None
    z, half = float(data.geom_xpos[geom.id][2]), float(geom.size[1])
    return z - half, z + half


@functools.cache
def robot_type(name: str) -> RobotType:
    """The constants of robot type ``name`` (cached)."""
    if name not in ROBOTS:
        raise KeyError(f"unknown robot {name!r}; allowed: {', '.join(sorted(ROBOTS))}")
    path = model_path(ROBOTS[name])
    spec = load_spec(path)
    root = spec.worldbody.first_body()
    if root is None:
        raise ValueError(f"model {path} has no body")
    model = spec.compile()
    body = model.body(root.name)
    geoms = [model.geom(i).name for i in range(model.ngeom)]
    sides = tuple(
        tuple(g for g in geoms if g.endswith(side) and (g.startswith("track_") or g.startswith("wheel_")))
        for side in ("_left", "_right")
    )
    if not sides[0] or not sides[1]:
        raise ValueError(f"model {path} needs geoms track_left and track_right")
    sites = [model.site(i).name for i in range(model.nsite)]
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    ir = sorted(s for s in sites if s.startswith("ir_"))
    ground = sorted(s for s in sites if s.startswith("ground_"))
    ir_dir = np.array([data.site(s).xmat.reshape(3, 3)[:2, 2] for s in ir]).reshape(-1, 2)
    return RobotType(
        name=name,
        root=root.name,
        wheel_separation=_numeric(spec, "wheel_separation", path),
        max_speed=_numeric(spec, "max_speed", path),
        body_radius=_numeric(spec, "body_radius", path),
        proximity_range=_numeric(spec, "proximity_range", path),
        camera_range=_numeric(spec, "camera_range", path),
        gripper_reach=_numeric(spec, "gripper_reach", path),
        mass=float(model.body_subtreemass[body.id]),
        yaw_inertia=float(body.inertia[2] + 0.0),
        track_geoms=sides,  # type: ignore[arg-type]
        n_proximity=len(ir),
        n_leds=sum(g.startswith("led_") for g in geoms),
        height=_numeric(spec, "height", path),
        hull=_hull(model, data, path),
        ir_pos=np.array([data.site(s).xpos for s in ir]).reshape(-1, 3),
        ir_dir=ir_dir / np.linalg.norm(ir_dir, axis=1, keepdims=True),
        ground_pos=np.array([data.site(s).xpos[:2] for s in ground]).reshape(-1, 2),
        camera_height=float(data.site("omni_camera").xpos[2]),
        led_height=float(data.geom("led_00").xpos[2]) if any(g == "led_00" for g in geoms) else 0.0,
        inertial=(
            float(model.body_mass[body.id]),
            tuple(model.body_ipos[body.id]),
            tuple(model.body_iquat[body.id]),
            tuple(model.body_inertia[body.id]),
        ),
    )


#: The robot's sites the physics keeps (the gripper's is where objects are held).
PHYSICS_SITES = ("gripper",)
#: Geom group of a robot's collision hull in the physics model (visible by default).
HULL_GROUP = 2


def robot_spec(name: str, level: Level, physics_only: bool = False) -> mujoco.MjSpec:
    """A fresh spec of robot ``name`` at fidelity ``level``, ready to attach to an arena; with
    ``physics_only``, without what only renders or cross-checks: geoms that collide with
    nothing, sites other than ``PHYSICS_SITES``, the MJCF sensors and the bodies they leave
    empty (the rendering shell: mj_step would place it every step, 6-11 % of a fast step; the
    same joints, trajectories bit for bit; its collision hull in the visible group ``HULL_GROUP``).

    A copy of the spec built once per process (loading and stripping it took 7 ms a robot, a
    quarter of a short sweep run); the compiled model is byte for byte the same."""
    return _robot_spec(name, level, physics_only).copy()


@functools.cache
def _robot_spec(name: str, level: Level, physics_only: bool) -> mujoco.MjSpec:
    rtype = robot_type(name)
    spec = load_spec(model_path(ROBOTS[name]))
    level.transform_spec(spec, rtype)
    if physics_only:
        for sensor in list(spec.sensors):
            spec.delete(sensor)
        for site in list(spec.sites):
            if site.name not in PHYSICS_SITES:
                spec.delete(site)
        for geom in list(spec.geoms):
            if geom.contype == 0 and geom.conaffinity == 0:
                spec.delete(geom)
            elif geom.contype & BODY_BIT:
                geom.group = HULL_GROUP
        # a body left with nothing (the rendering shell) would still be placed every step
        for body in list(spec.bodies)[1:]:
            if not (body.geoms or body.sites or body.joints or body.bodies or body.mass):
                spec.delete(body)
    return spec


def attach_robot(arena: mujoco.MjSpec, rtype: RobotType, level: Level, name: str, physics_only: bool = False) -> None:
    """Attach robot ``name`` (its bodies prefixed ``name/``; ``physics_only``: see ``robot_spec``)
    and its gripper weld ``name/grip`` (robot body -> world, inactive until it grips: see
    ``swarm_mj.gripper``)."""
    frame = arena.worldbody.add_frame()
    arena.attach(robot_spec(rtype.name, level, physics_only), prefix=f"{name}/", frame=frame)
    arena.add_equality(
        name=f"{name}/grip",
        type=mujoco.mjtEq.mjEQ_WELD,
        objtype=mujoco.mjtObj.mjOBJ_BODY,
        name1=f"{name}/{rtype.root}",
        name2="world",
        active=False,
        data=[0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 1, 0],
    )


def attach_object(arena: mujoco.MjSpec, kind: str, name: str, xy) -> None:
    """Attach object ``name`` of model ``kind`` standing at ``xy`` (m)."""
    frame = arena.worldbody.add_frame(pos=[xy[0], xy[1], 0.0])
    arena.attach(object_spec(kind), prefix=f"{name}/", frame=frame)


def object_spec(name: str) -> mujoco.MjSpec:
    """A fresh spec of the grippable object ``name``."""
    if name not in OBJECTS:
        raise KeyError(f"unknown object {name!r}; allowed: {', '.join(sorted(OBJECTS))}")
    return load_spec(model_path(OBJECTS[name]))
