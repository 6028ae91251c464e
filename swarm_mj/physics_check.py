"""Physics that fails, fails loudly: MuJoCo's warnings, non-finite state and bodies where they
cannot be end a run with a ``PhysicsError`` instead of going on with wrong numbers.

MuJoCo meets a non-finite acceleration by resetting the state and carrying on (raising its
``mjWARN_BADQACC`` counter): robots would jump back to their start poses mid-run. After every
physics advance the warning counters and the state's finiteness are checked (a few microseconds);
at every sample the bodies are checked against the arena: a robot outside the walls (tunnelled),
a full-fidelity robot tipped past ``TIP_LIMIT_DEG``, a robot or object below the floor. Each is
an error, not a counted event: any of them makes the run's trajectories and metrics meaningless
from that moment on.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import mujoco
import numba
import numpy as np

if TYPE_CHECKING:
    from swarm_mj.world import World

#: A robot whose up axis tilts further than this from vertical has tipped over, degrees.
TIP_LIMIT_DEG = 60.0
#: A body whose centre is this far below the floor has fallen through it, m.
BELOW_FLOOR = 0.02
#: A robot's centre this far outside the arena's walls has tunnelled through them, m.
OUTSIDE = 0.01


class PhysicsError(RuntimeError):
    """The physics failed: the message names the simulated time, the bodies and what happened."""


def check_step(world: World, t_start: float) -> None:
    """PhysicsError if MuJoCo raised a warning or the state is not finite after the physics of the
    control period that started at ``t_start`` (s; MuJoCo's reset may have changed the clock)."""
    d = world.data
    counts = d.warning.number
    if not _healthy(counts, d.qpos, d.qvel):
        raise PhysicsError(_describe_step(world, counts, t_start))


@numba.njit(cache=True, nogil=True)
def _healthy(counts, qpos, qvel):
    """Whether no warning counter is raised and every entry of both state arrays is finite (one
    compiled call: numpy's ``any`` on the 7 counters alone cost more than this whole check)."""
    for c in counts:
        if c != 0:
            return False
    for a in (qpos, qvel):
        for v in a:
            if not math.isfinite(v):
                return False
    return True


@numba.njit(cache=True, nogil=True)
def _any_out_of_place(xpos, xmat, bodies, n_robots, width, height):
    """Whether ``check_bodies`` has something to report: of ``bodies`` (robots' root bodies first,
    ``n_robots`` of them, then objects'), a robot outside the walls or tipped over, or any below
    the floor (``check_bodies`` then says which)."""
    tip = math.cos(math.radians(TIP_LIMIT_DEG))
    for q in range(len(bodies)):
        b = bodies[q]
        if xpos[b, 2] < -BELOW_FLOOR:
            return True
        if q < n_robots:
            x, y = xpos[b, 0], xpos[b, 1]
            if x < -OUTSIDE or x > width + OUTSIDE or y < -OUTSIDE or y > height + OUTSIDE or xmat[b, 8] < tip:
                return True
    return False


def _describe_step(world: World, counts: np.ndarray, t_start: float) -> str:
    m, d = world.model, world.data
    parts = []
    for i in np.flatnonzero(counts):
        warning = mujoco.mjtWarning(int(i))
        info = int(d.warning.lastinfo[i])
        where = ""
        if warning in (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQVEL,
                       mujoco.mjtWarning.mjWARN_BADQPOS) and 0 <= info < m.nv:  # fmt: skip
            where = f" at dof {info} ({_body_owner(world, int(m.dof_bodyid[info]))})"
        elif warning == mujoco.mjtWarning.mjWARN_BADCTRL and 0 <= info < m.nu:
            joint = int(m.actuator_trnid[info, 0])
            where = f" at actuator {m.actuator(info).name!r} ({_body_owner(world, int(m.jnt_bodyid[joint]))})"
        parts.append(f"MuJoCo warning {warning.name}{where}")
    bad = np.flatnonzero(~np.isfinite(d.qvel)) if not np.isfinite(d.qvel).all() else []
    if len(bad):
        parts.append(f"non-finite velocity at dof {int(bad[0])} ({_body_owner(world, int(m.dof_bodyid[bad[0]]))})")
    period = f"{t_start:.3f}-{t_start + world.control_period:.3f} s"
    return f"physics failed in t = {period}: " + "; ".join(parts or ["non-finite state"])


def _body_owner(world: World, body: int) -> str:
    """The robot or object a body belongs to (its root), by name."""
    root = int(world.model.body_rootid[body])
    for g in world.groups:
        hits = np.flatnonzero(world.model.body_rootid[g.body_ids] == root)
        if len(hits):
            return g.names[int(hits[0])]
    hits = np.flatnonzero(world.model.body_rootid[world.objects.body_ids] == root)
    return world.objects.names[int(hits[0])] if len(hits) else world.model.body(body).name or f"body {body}"


def check_bodies(world: World) -> None:
    """PhysicsError if a robot is outside the arena's walls or tipped over, or a robot or object
    has fallen below the floor."""
    d = world.data
    w, h = world.layout.size
    if not _any_out_of_place(d.xpos, d.xmat, world.root_bodies, world.n_robots, float(w), float(h)):
        return
    problems = []
    for g in world.groups:
        pos = d.xpos[g.body_ids]
        up = d.xmat[g.body_ids][:, 8]  # z component of each body's z axis
        outside = (
            (pos[:, 0] < -OUTSIDE) | (pos[:, 0] > w + OUTSIDE) | (pos[:, 1] < -OUTSIDE) | (pos[:, 1] > h + OUTSIDE)
        )
        for i in np.flatnonzero(outside):
            problems.append(f"{g.names[i]} is outside the arena's walls at ({pos[i, 0]:.3f}, {pos[i, 1]:.3f}) m")
        for i in np.flatnonzero(up < math.cos(math.radians(TIP_LIMIT_DEG))):
            tilt = math.degrees(math.acos(max(-1.0, min(1.0, float(up[i])))))
            problems.append(f"{g.names[i]} has tipped over ({tilt:.0f} deg from upright)")
        for i in np.flatnonzero(pos[:, 2] < -BELOW_FLOOR):
            problems.append(f"{g.names[i]} is below the floor (z = {pos[i, 2]:.3f} m)")
    if world.objects.n:
        z = d.xpos[world.objects.body_ids, 2]
        for i in np.flatnonzero(z < -BELOW_FLOOR):
            problems.append(f"{world.objects.names[i]} is below the floor (z = {z[i]:.3f} m)")
    if problems:
        raise PhysicsError(f"physics failed at t = {world.time:.3f} s: " + "; ".join(problems[:5]))
