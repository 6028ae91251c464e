"""The robots' senses, batched over a group and evaluated once per control tick.

Conventions (the same everywhere):
    proximity: (n, n_ir) distance from each IR sensor to the nearest obstacle along its axis,
        metres; a sensor that sees nothing reads exactly its range.
    light: (n, n_ir) intensity in [0, 1] at each sensor (the IR ring doubles as light sensors):
        sum over lights of I * max(0, cos incidence) / (1 + d^2), d in metres, zero where walls
        or robots block the line to the light.
    ground: (n, n_ground) grey level under each ground sensor, 0 black ... 1 white.
    blobs: coloured blobs seen by the omnidirectional camera (other robots' lit LED rings and
        objects' colour marks), nearest first: distance (m), bearing (rad, CCW from forward,
        robot frame), colour (RGB in [0, 1]), valid mask; padded to ``max_blobs``.

Noise is drawn from the group's own stream of the run's generator: relative uniform noise
multiplies a reading by (1 + U(-a, a)) (readings of "nothing seen" stay exact), gaussian camera
noise adds N(0, sd) metres to blob distances.

Geometry is planar (see ``swarm_mj.geometry``): full-fidelity robots' small tilts are ignored.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from scipy.spatial import cKDTree

from swarm_mj.geometry import Shapes, blocked, cast_rings, pairs_within


@dataclass
class Blobs:
    """Camera blobs of n robots, padded to k per robot (see module docstring)."""

    distance: np.ndarray  # (n, k) m, inf where not valid
    bearing: np.ndarray  # (n, k) rad
    colour: np.ndarray  # (n, k, 3)
    valid: np.ndarray  # (n, k) bool

    @property
    def count(self) -> np.ndarray:
        return self.valid.sum(axis=1)


def _rotate(local: np.ndarray, poses: np.ndarray) -> np.ndarray:
    """Points/vectors (k, 2) in each robot frame -> world (n, k, 2) (without translation)."""
    c, s = np.cos(poses[:, 2])[:, None], np.sin(poses[:, 2])[:, None]
    x, y = local[None, :, 0], local[None, :, 1]
    return np.stack([c * x - s * y, s * x + c * y], axis=-1)


def relative_noise(
    rng: np.random.Generator, values: np.ndarray, level: float, mask: np.ndarray | None = None
) -> np.ndarray:
    """values * (1 + U(-level, level)) where ``mask`` (all by default)."""
    if level <= 0:
        return values
    noisy = values * (1.0 + rng.uniform(-level, level, size=values.shape))
    return noisy if mask is None else np.where(mask, noisy, values)


class GroupSenses:
    """Evaluates a group's senses from world truth (the sensor layer's side of the world).

    Args:
        rtype: the group's robot type (sensor layout, ranges).
        robots: (n,) global robot indices of the group.
        noise: noise levels (see ``SensorConfig.noise_levels``).
        camera_range: camera range, m; may be changed during a run.
        max_blobs: blobs kept per robot.
        rng: the group's sensor-noise generator.
    """

    def __init__(
        self,
        rtype,
        robots: np.ndarray,
        noise: dict[str, float],
        camera_range: float,
        max_blobs: int,
        rng: np.random.Generator,
    ):
        self.rtype = rtype
        self.robots = robots
        self.noise = noise
        self.camera_range = camera_range
        self.max_blobs = max_blobs
        self.rng = rng

    def proximity(self, poses: np.ndarray, shapes: Shapes, tree: cKDTree | None = None) -> np.ndarray:
        rt = self.rtype
        origins = poses[:, None, :2] + _rotate(rt.ir_pos[:, :2], poses)
        dirs = _rotate(rt.ir_dir, poses)
        dist = cast_rings(origins, dirs, self.robots, shapes, rt.proximity_range, tree)
        seen = np.isfinite(dist)
        dist = np.where(seen, dist, rt.proximity_range)
        dist = relative_noise(self.rng, dist, self.noise["proximity"], seen)
        return np.clip(dist, 0.0, rt.proximity_range)

    def light(self, poses: np.ndarray, shapes: Shapes, lights: np.ndarray, intensity: np.ndarray) -> np.ndarray:
        rt = self.rtype
        n, k = len(poses), rt.n_proximity
        out = np.zeros((n, k))
        if len(lights) == 0:
            return out
        z = rt.ir_pos[:, 2].mean()
        eye = np.column_stack([poses[:, :2], np.full(n, z)])  # (n, 3)
        to = lights[None, :, :] - eye[:, None, :]  # (n, L, 3)
        d = np.linalg.norm(to, axis=2)
        unit = to / np.maximum(d, 1e-9)[..., None]
        normals = _rotate(rt.ir_dir, poses)  # (n, k, 2)
        cos = np.einsum("nki,nli->nkl", normals, unit[..., :2])  # (n, k, L)
        p = np.repeat(eye, len(lights), axis=0)
        q = np.tile(lights, (n, 1))
        me = np.repeat(self.robots, len(lights))
        visible = ~blocked(p, q, shapes, me, np.full(len(p), -1)).reshape(n, len(lights))
        gain = intensity[None, :] * visible / (1.0 + d**2)  # (n, L)
        out = np.einsum("nkl,nl->nk", np.maximum(cos, 0.0), gain)
        out = relative_noise(self.rng, out, self.noise["light"])
        return np.clip(out, 0.0, 1.0)

    def ground(self, poses: np.ndarray, grey_at) -> np.ndarray:
        rt = self.rtype
        pts = poses[:, None, :2] + _rotate(rt.ground_pos, poses)
        grey = grey_at(pts)
        return np.clip(relative_noise(self.rng, grey, self.noise["ground"]), 0.0, 1.0)

    def camera(
        self,
        poses: np.ndarray,
        shapes: Shapes,
        targets: np.ndarray,
        target_colour: np.ndarray,
        target_owner: np.ndarray,
    ) -> Blobs:
        """Blobs from ``targets`` (T, 3 positions), skipping targets owned by the robot itself."""
        rt, k, n = self.rtype, self.max_blobs, len(poses)
        dist = np.full((n, k), np.inf)
        bearing = np.zeros((n, k))
        colour = np.zeros((n, k, 3))
        valid = np.zeros((n, k), bool)
        if len(targets) == 0:
            return Blobs(dist, bearing, colour, valid)
        rows, cols = pairs_within(poses[:, :2], targets[:, :2], self.camera_range)
        keep = target_owner[cols] != self.robots[rows]
        rows, cols = rows[keep], cols[keep]
        if len(rows):
            eye = np.column_stack([poses[rows, :2], np.full(len(rows), rt.camera_height)])
            hidden = blocked(eye, targets[cols], shapes, self.robots[rows], target_owner[cols], circles=False)
            rows, cols = rows[~hidden], cols[~hidden]
        if len(rows) == 0:
            return Blobs(dist, bearing, colour, valid)
        rel = targets[cols, :2] - poses[rows, :2]
        d = np.linalg.norm(rel, axis=1)
        b = np.angle(np.exp(1j * (np.arctan2(rel[:, 1], rel[:, 0]) - poses[rows, 2])))
        # nearest first, then keep k per robot
        order = np.lexsort((d, rows))
        rows, cols, d, b = rows[order], cols[order], d[order], b[order]
        first = np.searchsorted(rows, rows, side="left")
        rank = np.arange(len(rows)) - first
        ok = rank < k
        rows, cols, d, b, rank = rows[ok], cols[ok], d[ok], b[ok], rank[ok]
        if self.noise["camera_distance_sd"] > 0:
            d = d + self.rng.normal(0.0, self.noise["camera_distance_sd"], size=d.shape)
        d = np.maximum(relative_noise(self.rng, d, self.noise["camera_distance"]), 0.0)
        dist[rows, rank] = d
        bearing[rows, rank] = b
        colour[rows, rank] = target_colour[cols]
        valid[rows, rank] = True
        return Blobs(dist, bearing, colour, valid)


def proximity_mujoco(model: mujoco.MjModel, data: mujoco.MjData, sensor_ids: np.ndarray, cutoff: float) -> np.ndarray:
    """The same proximity readings from the MJCF's rangefinder sensors (MuJoCo's own rays).

    Evaluates every position sensor of the model once (kinematics, then mj_sensorPos); kept for
    cross-checking the numpy casts and for the benchmark. ``sensor_ids``: (n, n_ir).
    """
    saved = model.opt.disableflags
    model.opt.disableflags = saved & ~int(mujoco.mjtDisableBit.mjDSBL_SENSOR)
    try:
        mujoco.mj_kinematics(model, data)
        mujoco.mj_sensorPos(model, data)
    finally:
        model.opt.disableflags = saved
    raw = data.sensordata[model.sensor_adr[sensor_ids]]
    return np.where((raw < 0) | (raw > cutoff), cutoff, raw)
