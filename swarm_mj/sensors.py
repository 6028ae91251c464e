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

Geometry is planar (see ``swarm_mj.geometry``, whose compiled kernels do the casting): full-
fidelity robots' small tilts are ignored.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from swarm_mj.geometry import Shapes, cast_rings, light_readings, nearest_targets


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
        # the IR ring (also the light sensors) in the robot frame, as the kernels take it
        self._ir_xy = np.ascontiguousarray(rtype.ir_pos[:, :2])
        self._ir_dir = np.ascontiguousarray(rtype.ir_dir)
        self._ir_height = float(rtype.ir_pos[:, 2].mean())

    def proximity(self, poses: np.ndarray, shapes: Shapes) -> np.ndarray:
        rt = self.rtype
        dist = cast_rings(
            poses, self.robots, self._ir_xy, self._ir_dir, rt.proximity_range, shapes.circle_args(), shapes.wall_args()
        )
        seen = np.isfinite(dist)
        dist = np.where(seen, dist, rt.proximity_range)
        dist = relative_noise(self.rng, dist, self.noise["proximity"], seen)
        return np.clip(dist, 0.0, rt.proximity_range)

    def light(self, poses: np.ndarray, shapes: Shapes, lights: np.ndarray, intensity: np.ndarray) -> np.ndarray:
        rt = self.rtype
        if len(lights) == 0:
            return np.zeros((len(poses), rt.n_proximity))
        out = light_readings(
            poses,
            self._ir_height,
            self.robots,
            self._ir_dir,
            lights,
            intensity,
            shapes.circle_args(),
            shapes.wall_args(),
        )
        out = relative_noise(self.rng, out, self.noise["light"])
        return np.clip(out, 0.0, 1.0)

    def ground(self, poses: np.ndarray, layout) -> np.ndarray:
        rt = self.rtype
        pts = poses[:, None, :2] + _rotate(rt.ground_pos, poses)
        grey = layout.grey_at(pts)
        return np.clip(relative_noise(self.rng, grey, self.noise["ground"]), 0.0, 1.0)

    def camera(
        self,
        poses: np.ndarray,
        shapes: Shapes,
        targets: np.ndarray,
        target_colour: np.ndarray,
        target_owner: np.ndarray,
    ) -> Blobs:
        """Blobs from ``targets`` (T, 3 positions), skipping targets owned by the robot itself;
        walls hide targets, robots do not."""
        rt, k, n = self.rtype, self.max_blobs, len(poses)
        if len(targets) == 0 or k == 0:
            return Blobs(np.full((n, k), np.inf), np.zeros((n, k)), np.zeros((n, k, 3)), np.zeros((n, k), bool))
        idx, dist, bearing = nearest_targets(
            poses, rt.camera_height, self.robots, float(self.camera_range), k, targets, target_owner, shapes.wall_args()
        )
        valid = idx >= 0
        d = dist[valid]  # row by row, nearest first: the order noise is drawn in
        if self.noise["camera_distance_sd"] > 0:
            d = d + self.rng.normal(0.0, self.noise["camera_distance_sd"], size=d.shape)
        dist[valid] = np.maximum(relative_noise(self.rng, d, self.noise["camera_distance"]), 0.0)
        colour = np.where(valid[..., None], target_colour[idx], 0.0)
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
