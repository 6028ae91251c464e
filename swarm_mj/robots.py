"""Robot types: their MJCF, their constants, and the two fidelity levels.

A robot type is one folder under ``models/`` holding ``<name>.xml``. Its kinematic constants
(wheel separation, maximum speed, ...) live in the MJCF's ``<custom><numeric>`` entries, so the
model file is their one source.

Fidelity levels:
    full: a free body on tracks with moving-surface contacts (``geom surfacevel``); a track's
        surface speed is the side's commanded speed.
    fast: the same MJCF made planar (slide x, slide y, hinge yaw), without its track and caster
        geoms (same mass and inertia), driven by stiff velocity servos on the three joints: yaw rate
        (v_r - v_l)/b, and a world-frame velocity of (v_l + v_r)/2 along the heading at the middle
        of the control period (the exact chord of the arc; no side slip). Sites, collision hull
        and gripper are the same geometry as at full fidelity.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Literal

import mujoco
import numpy as np

Fidelity = Literal["full", "fast"]
FIDELITIES: tuple[str, ...] = ("full", "fast")

#: Registered robot types: name -> model folder under models/.
ROBOTS: dict[str, str] = {"sbot": "sbot", "footbot": "footbot"}
#: Grippable object models: name -> model folder under models/.
OBJECTS: dict[str, str] = {"footbot_object": "footbot_object", "sbot_object": "sbot_object"}

#: Time constant of the fast model's velocity servos, seconds.
FAST_SERVO_TAU = 0.02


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


@dataclass(frozen=True)
class RobotType:
    """Constants of one robot type, read from its MJCF.

    Attributes:
        name: registry name ("sbot", "footbot").
        root: name of the robot's root body in its MJCF.
        wheel_separation: b, metres (distance between the two sides' contact lines).
        max_speed: largest track speed, m/s; commands are clipped to +-max_speed.
        body_radius: radius of the collision hull, metres.
        proximity_range: IR rangefinder range, metres.
        camera_range: omnidirectional camera range, metres.
        gripper_reach: largest gap between the gripper and an object it can grip, metres.
        mass: total mass, kg.
        yaw_inertia: moment of inertia about the vertical axis through the centre, kg m^2.
        track_geoms: names of the left and right moving-surface geoms (s-bot: track and wheel).
        n_proximity: number of IR sensors (sites ``ir_00``...).
        n_leds: number of ring LEDs (geoms ``led_00``...).
        height: top of the robot (occludes light and camera sight lines), m.
        ir_pos: (n_proximity, 3) IR/light sensor positions in the robot frame, m.
        ir_dir: (n_proximity, 2) their horizontal viewing directions (unit).
        ground_pos: (n_ground, 2) ground sensor positions in the robot frame, m.
        camera_height: height of the omnidirectional camera, m.
        led_height: height of the LED ring, m.
        inertial: the root body's mass, centre of mass, inertia frame and principal inertia
            (what the fast model keeps when it drops the floor-contact geoms).
    """

    name: str
    root: str
    wheel_separation: float
    max_speed: float
    body_radius: float
    proximity_range: float
    camera_range: float
    gripper_reach: float
    mass: float
    yaw_inertia: float
    track_geoms: tuple[tuple[str, ...], tuple[str, ...]]
    n_proximity: int
    n_leds: int
    height: float
    ir_pos: np.ndarray
    ir_dir: np.ndarray
    ground_pos: np.ndarray
    camera_height: float
    led_height: float
    inertial: tuple[float, tuple[float, ...], tuple[float, ...], tuple[float, ...]]

    @property
    def proximity_angles(self) -> np.ndarray:
        """(n_proximity,) bearing of each IR sensor in the robot frame, rad (CCW from forward)."""
        return np.arctan2(self.ir_dir[:, 1], self.ir_dir[:, 0])

    @property
    def n_ground(self) -> int:
        return len(self.ground_pos)

    @property
    def path(self) -> Path:
        return model_path(ROBOTS[self.name])


def _numeric(spec: mujoco.MjSpec, name: str, path: Path) -> float:
    numeric = spec.numeric(name)
    if numeric is None or len(numeric.data) == 0:
        raise ValueError(f'model {path} lacks <custom><numeric name="{name}">')
    return float(numeric.data[0])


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


def robot_spec(name: str, fidelity: Fidelity) -> mujoco.MjSpec:
    """A fresh spec of robot ``name`` at the given fidelity, ready to attach to an arena."""
    if fidelity not in FIDELITIES:
        raise ValueError(f"fidelity {fidelity!r} is not one of {', '.join(FIDELITIES)}")
    rtype = robot_type(name)
    spec = load_spec(rtype.path)
    if fidelity == "fast":
        _make_planar(spec, rtype)
    return spec


def _make_planar(spec: mujoco.MjSpec, rtype: RobotType) -> None:
    """Turn the free, tracked robot into the planar, servo-driven one (in place)."""
    body = spec.body(rtype.root)
    for joint in list(body.joints):
        spec.delete(joint)
    body.add_joint(name="x", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0])
    body.add_joint(name="y", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 1, 0])
    body.add_joint(name="yaw", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, 1])
    # the floor-contact geoms (tracks, wheels, casters) go; the body keeps its full-fidelity mass
    # and inertia (fewer geoms: a step of 18 s-bots 27.9 -> 25.8 us)
    mass, ipos, iquat, inertia = rtype.inertial
    body.explicitinertial = True
    body.mass, body.ipos, body.iquat, body.inertia = mass, list(ipos), list(iquat), list(inertia)
    for geom in list(body.geoms):
        if geom.conaffinity & 1 and not geom.contype & 2:
            spec.delete(geom)
    kv_lin = rtype.mass / FAST_SERVO_TAU
    kv_yaw = rtype.yaw_inertia / FAST_SERVO_TAU
    # Joint transmissions: a site transmission in the body frame would cost a site Jacobian
    # (O(nv)) per actuator and step, which made 500 planar robots 6x slower (measured).
    for joint, kv in (("x", kv_lin), ("y", kv_lin), ("yaw", kv_yaw)):
        act = spec.add_actuator(name=f"drive_{joint}", trntype=mujoco.mjtTrn.mjTRN_JOINT, target=joint)
        act.set_to_velocity(kv=kv)


def object_spec(name: str) -> mujoco.MjSpec:
    """A fresh spec of the grippable object ``name``."""
    if name not in OBJECTS:
        raise KeyError(f"unknown object {name!r}; allowed: {', '.join(sorted(OBJECTS))}")
    return load_spec(model_path(OBJECTS[name]))


def yaw_quat(yaw: np.ndarray | float) -> np.ndarray:
    """Quaternions (w, x, y, z) of rotations by ``yaw`` radians about z; shape (..., 4)."""
    yaw = np.asarray(yaw, dtype=float)
    q = np.zeros(yaw.shape + (4,))
    q[..., 0] = np.cos(yaw / 2)
    q[..., 3] = np.sin(yaw / 2)
    return q
