"""Fidelity levels: how a robot type becomes bodies in the physics, one object per level.

A level owns everything that differs between levels: the transform of the robot's spec, the
ids it drives (looked up by name once), reading and writing poses, the drive (applied track
speeds -> actuators) and the largest default physics step. Nothing outside this module compares
a level's name; adding a level (e.g. a kinematic one) is one new class in ``LEVELS``.

    full: a free body on tracks with moving-surface contacts (``geom surfacevel``); a track's
        surface speed is the side's commanded speed.
    fast: the same MJCF made planar (slide x, slide y, hinge yaw), without its track and caster
        geoms (same mass and inertia), driven by stiff velocity servos on the three joints: yaw rate
        (v_r - v_l)/b, and a world-frame velocity of (v_l + v_r)/2 along the heading at the middle
        of the control period (the exact chord of the arc; no side slip). Sites, collision hull
        and gripper are the same geometry as at full fidelity.
"""

from __future__ import annotations

import math

import mujoco
import numba
import numpy as np

from swarm_mj.control import RobotType

#: Time constant of the fast model's velocity servos, seconds.
FAST_SERVO_TAU = 0.02


def yaw_quat(yaw: np.ndarray | float) -> np.ndarray:
    """Quaternions (w, x, y, z) of rotations by ``yaw`` radians about z; shape (..., 4)."""
    yaw = np.asarray(yaw, dtype=float)
    q = np.zeros(yaw.shape + (4,))
    q[..., 0] = np.cos(yaw / 2)
    q[..., 3] = np.sin(yaw / 2)
    return q


class Drive:
    """Writes a group's applied track speeds (n,) m/s into the model, once per control tick."""

    def apply(self, model: mujoco.MjModel, data: mujoco.MjData, left: np.ndarray, right: np.ndarray) -> None:
        raise NotImplementedError

    def stop(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Zero drive (at reset)."""
        raise NotImplementedError


class Level:
    """One fidelity level. Subclasses set ``name`` and ``max_default_dt`` (the largest physics
    step the level runs at by default, s) and implement the methods."""

    name: str
    max_default_dt: float

    def transform_spec(self, spec: mujoco.MjSpec, rtype: RobotType) -> None:
        """Turn the robot's MJCF spec (as in models/) into this level's bodies, in place."""

    def drive(self, model: mujoco.MjModel, rtype: RobotType, names: list[str], period: float) -> Drive:
        """The drive of robots ``names`` (attach prefixes) in the compiled model."""
        raise NotImplementedError

    def read_poses(self, qpos: np.ndarray, adr: np.ndarray) -> np.ndarray:
        """World truth: (n, 3) x, y (m), yaw (rad) of the robots whose joints start at ``adr``."""
        raise NotImplementedError

    def write_poses(self, data: mujoco.MjData, adr: np.ndarray, dof: np.ndarray, poses: np.ndarray) -> None:
        """Teleport robots (qpos at ``adr``, dofs at ``dof``) to poses (k, 3), at rest."""
        raise NotImplementedError


# --- full: free bodies on moving-surface tracks -------------------------------------------------


class SurfaceDrive(Drive):
    """The surface velocity of each side's track (and wheel) geoms along their axis."""

    def __init__(self, left_geoms: np.ndarray, right_geoms: np.ndarray):
        self.left_geoms = left_geoms  # (n, k) geom ids
        self.right_geoms = right_geoms

    def apply(self, model, data, left, right) -> None:
        sv = model.geom_surfacevel
        sv[self.left_geoms, 2] = left[:, None]
        sv[self.right_geoms, 2] = right[:, None]

    def stop(self, model, data) -> None:
        model.geom_surfacevel[self.left_geoms, 2] = 0.0
        model.geom_surfacevel[self.right_geoms, 2] = 0.0


class Full(Level):
    name = "full"
    #: tracks on the floor need 10 ms (the contacts' 20 ms time constant is two steps)
    max_default_dt = 0.01

    def drive(self, model, rtype, names, period) -> Drive:
        left, right = (
            np.array([[model.geom(f"{n}/{g}").id for g in side] for n in names], dtype=int).reshape(len(names), -1)
            for side in rtype.track_geoms
        )
        return SurfaceDrive(left, right)

    def read_poses(self, qpos, adr) -> np.ndarray:
        xyz = qpos[adr[:, None] + np.arange(3)]
        w, x, y, z = qpos[adr[:, None] + np.arange(3, 7)].T
        yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
        return np.column_stack([xyz[:, :2], yaw])

    def write_poses(self, data, adr, dof, poses) -> None:
        data.qpos[adr[:, None] + np.arange(3)] = np.column_stack([poses[:, :2], np.zeros(len(adr))])
        data.qpos[adr[:, None] + np.arange(3, 7)] = yaw_quat(poses[:, 2])
        data.qvel[dof[:, None] + np.arange(6)] = 0.0


# --- fast: planar bodies on joint velocity servos -----------------------------------------------


class ServoDrive(Drive):
    """Joint servos get the yaw rate w = (v_r - v_l)/b and the velocity v = (v_l + v_r)/2 along the
    heading the robot will have half-way through the control period, so that over the period it
    moves along the chord of the kinematic arc."""

    def __init__(self, actuators: np.ndarray, yaw_adr: np.ndarray, b: float, period: float):
        self.actuators = actuators  # (n, 3) x, y, yaw servo ids
        self.yaw_adr = yaw_adr  # (n,) qpos address of each robot's yaw joint
        self.b = b
        self.period = period

    def apply(self, model, data, left, right) -> None:
        _servo_targets(data.ctrl, self.actuators, left, right, data.qpos[self.yaw_adr], self.b, self.period)

    def stop(self, model, data) -> None:
        data.ctrl[self.actuators] = 0.0


@numba.njit(cache=True, nogil=True)
def _servo_targets(ctrl, actuators, left, right, yaw, b, period):
    """Fast fidelity's joint velocity targets: v along the mid-period heading, and w."""
    for i in range(len(left)):
        v = 0.5 * (left[i] + right[i])
        w = (right[i] - left[i]) / b
        heading = yaw[i] + 0.5 * w * period
        ctrl[actuators[i, 0]] = v * math.cos(heading)
        ctrl[actuators[i, 1]] = v * math.sin(heading)
        ctrl[actuators[i, 2]] = w


@numba.njit(cache=True, nogil=True)
def _planar_poses(qpos, adr):
    """(n, 3) x, y and yaw wrapped to [-pi, pi] of the planar joints (x, y, yaw) at ``adr``."""
    out = np.empty((len(adr), 3))
    for i in range(len(adr)):
        out[i, 0] = qpos[adr[i]]
        out[i, 1] = qpos[adr[i] + 1]
        yaw = qpos[adr[i] + 2]
        out[i, 2] = math.atan2(math.sin(yaw), math.cos(yaw))
    return out


class Fast(Level):
    name = "fast"
    #: planar bodies touch only each other and the walls; at 20 ms (the contact time constant one
    #: step, see swarm_mj.builder) two robots meeting head-on overlap by at most 6 mm, at 50 ms by
    #: 14-24 mm (tests/test_contacts.py holds 5 mm at 0.2 m/s)
    max_default_dt = 0.02

    def transform_spec(self, spec, rtype) -> None:
        body = spec.body(rtype.root)
        for joint in list(body.joints):
            spec.delete(joint)
        body.add_joint(name="x", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0])
        body.add_joint(name="y", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 1, 0])
        body.add_joint(name="yaw", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, 1])
        # the floor-contact geoms (tracks, wheels, casters) go; the body keeps its full-fidelity
        # mass and inertia
        mass, ipos, iquat, inertia = rtype.inertial
        body.explicitinertial = True
        body.mass, body.ipos, body.iquat, body.inertia = mass, list(ipos), list(iquat), list(inertia)
        for geom in list(body.geoms):
            if geom.conaffinity & 1 and not geom.contype & 2:
                spec.delete(geom)
        kv_lin = rtype.mass / FAST_SERVO_TAU
        kv_yaw = rtype.yaw_inertia / FAST_SERVO_TAU
        # joint transmissions: a site transmission in the body frame would cost a site Jacobian
        # (O(nv)) per actuator and step
        for joint, kv in (("x", kv_lin), ("y", kv_lin), ("yaw", kv_yaw)):
            act = spec.add_actuator(name=f"drive_{joint}", trntype=mujoco.mjtTrn.mjTRN_JOINT, target=joint)
            act.set_to_velocity(kv=kv)

    def drive(self, model, rtype, names, period) -> Drive:
        acts = np.array(
            [[model.actuator(f"{n}/{a}").id for a in ("drive_x", "drive_y", "drive_yaw")] for n in names], dtype=int
        ).reshape(len(names), 3)
        yaw_adr = np.array([model.joint(f"{n}/yaw").qposadr[0] for n in names], dtype=int)
        return ServoDrive(acts, yaw_adr, rtype.wheel_separation, period)

    def read_poses(self, qpos, adr) -> np.ndarray:
        return _planar_poses(qpos, adr)

    def write_poses(self, data, adr, dof, poses) -> None:
        data.qpos[adr[:, None] + np.arange(3)] = poses
        data.qvel[dof[:, None] + np.arange(3)] = 0.0


#: The fidelity levels by the name scenario files use (``[[swarm]] fidelity``).
LEVELS: dict[str, Level] = {level.name: level for level in (Full(), Fast())}


def default_physics_dt(control_period: float, levels: list[str]) -> float:
    """The largest step that divides the control period and is at most the finest level's
    ``max_default_dt``: 0.01 s with any full-fidelity swarm, 0.02 s when all are fast."""
    limit = min(LEVELS[name].max_default_dt for name in levels)
    return control_period / math.ceil(control_period / limit - 1e-9)
