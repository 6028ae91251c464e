"""Grippers: grip the object in reach, release it where it is, hand it over.

Each robot owns one weld equality (robot body -> object body), inactive while the gripper is
open. Gripping points the weld at the chosen object and writes the holding pose (the object
just in front of the jaws, lifted 1 cm) into ``eq_data``; releasing deactivates it, and the
object falls the centimetre and rests where it is. Hand-over: a robot that grips an object
held by another takes it, and the other's gripper opens.

This is the actuator side: it reads world truth (positions) to decide what is in reach, as a
real gripper's mechanics would; controllers only learn the outcome through their readings.
"""

from __future__ import annotations

import mujoco
import numba
import numpy as np

from swarm_mj.control import GRIP_NOTHING_IN_REACH, GRIP_OK

#: Height of a held object's base above the floor, m.
HOLD_LIFT = 0.01
#: Gap between the jaws' front and a held object, m.
HOLD_GAP = 0.002


@numba.njit(cache=True, nogil=True)
def _holder(held, m):
    """(m,) the robot holding each object (-1: none) from each robot's held object (-1: none)."""
    out = np.full(m, -1, np.int64)
    for r in range(len(held)):
        if held[r] >= 0:
            out[held[r]] = r
    return out


def _quat_conj(q: np.ndarray) -> np.ndarray:
    return q * np.array([1.0, -1.0, -1.0, -1.0])


class Grippers:
    """All grippers of a world (robots indexed globally, objects by index).

    Args:
        model, data: the world's model and data.
        robot_bodies: (N,) body id of each robot.
        welds: (N,) equality id of each robot's weld.
        gripper_local: (N, 3) gripper site position in the robot's body frame, m.
        reach: (N,) largest gap between the jaws and an object's surface, m.
        object_bodies: (M,) body id of each object.
        object_radius: (M,) radius of each object, m.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        robot_bodies: np.ndarray,
        welds: np.ndarray,
        gripper_local: np.ndarray,
        reach: np.ndarray,
        object_bodies: np.ndarray,
        object_radius: np.ndarray,
    ):
        self.model, self.data = model, data
        self.robot_bodies = robot_bodies
        self.welds = welds
        self.gripper_local = gripper_local
        self.reach = reach
        self.object_bodies = object_bodies
        self.object_radius = object_radius
        self.held = np.full(len(robot_bodies), -1)  # object index held by each robot, -1: none

    def reset(self) -> None:
        self.data.eq_active[self.welds] = 0
        self.held[:] = -1

    @property
    def holder(self) -> np.ndarray:
        """(M,) robot index holding each object, -1 where none does."""
        return _holder(self.held, len(self.object_bodies))

    def in_reach(self, robots: np.ndarray) -> np.ndarray:
        """Nearest object in reach in front of each of ``robots`` (object index, -1: none)."""
        if len(self.object_bodies) == 0 or len(robots) == 0:
            return np.full(len(robots), -1)
        d = self.data
        pos = d.xpos[self.robot_bodies[robots]]  # (k, 3)
        mat = d.xmat[self.robot_bodies[robots]].reshape(-1, 3, 3)
        jaws = pos + np.einsum("kij,kj->ki", mat, self.gripper_local[robots])
        heading = mat[:, :2, 0]
        obj = d.xpos[self.object_bodies][:, :2]  # (M, 2)
        rel = obj[None, :, :] - jaws[:, None, :2]  # (k, M, 2)
        gap = np.linalg.norm(rel, axis=2) - self.object_radius[None, :]
        ahead = np.einsum("kmi,ki->km", obj[None, :, :] - pos[:, None, :2], heading) > 0
        ok = (gap <= self.reach[robots, None]) & ahead
        gap = np.where(ok, gap, np.inf)
        best = np.argmin(gap, axis=1)
        return np.where(np.isfinite(gap[np.arange(len(robots)), best]), best, -1)

    def grip(self, robots: np.ndarray) -> np.ndarray:
        """Grip with ``robots`` (global indices); returns GRIP_OK or GRIP_NOTHING_IN_REACH each.

        A robot already holding an object keeps it (GRIP_OK). Requests are served in index order,
        so two robots reaching for one object: the later takes it from the earlier (hand-over).
        """
        robots = np.asarray(robots, dtype=int)
        result = np.full(len(robots), GRIP_NOTHING_IN_REACH, dtype=np.int8)
        free = self.held[robots] < 0
        result[~free] = GRIP_OK
        targets = self.in_reach(robots[free])
        for r, o in zip(robots[free], targets, strict=True):
            if o < 0:
                continue
            others = np.flatnonzero(self.held == o)
            if len(others):
                self.release(others)
            self._attach(int(r), int(o))
        result[free] = np.where(targets >= 0, GRIP_OK, GRIP_NOTHING_IN_REACH)
        return result

    def _attach(self, r: int, o: int) -> None:
        m, d = self.model, self.data
        eq = self.welds[r]
        body_r, body_o = self.robot_bodies[r], self.object_bodies[o]
        rel_quat = np.empty(4)
        mujoco.mju_mulQuat(rel_quat, _quat_conj(d.xquat[body_r]), d.xquat[body_o])
        # keep only the relative yaw: the object stands upright in the jaws
        yaw = 2 * np.arctan2(rel_quat[3], rel_quat[0])
        hold = self.gripper_local[r].copy()
        hold[0] += self.object_radius[o] + HOLD_GAP
        hold[2] = HOLD_LIFT
        m.eq_obj2id[eq] = body_o
        m.eq_data[eq, :] = 0.0
        m.eq_data[eq, 3:6] = hold
        m.eq_data[eq, 6:10] = [np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)]
        m.eq_data[eq, 10] = 1.0  # torquescale
        d.eq_active[eq] = 1
        self.held[r] = o

    def release(self, robots: np.ndarray) -> None:
        """Open the grippers of ``robots``; held objects stay where they are."""
        robots = np.asarray(robots, dtype=int)
        self.data.eq_active[self.welds[robots]] = 0
        self.held[robots] = -1
