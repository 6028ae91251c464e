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
import numba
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


_jit = numba.njit(cache=True, nogil=True)


@_jit
def _sensor_points(poses, local):
    """Points (k, 2) in each robot's frame -> world points (n * k, 2), robot by robot."""
    n, k = len(poses), len(local)
    out = np.empty((n * k, 2))
    for i in range(n):
        c, s = np.cos(poses[i, 2]), np.sin(poses[i, 2])
        for j in range(k):
            out[i * k + j, 0] = poses[i, 0] + c * local[j, 0] - s * local[j, 1]
            out[i * k + j, 1] = poses[i, 1] + s * local[j, 0] + c * local[j, 1]
    return out


@_jit
def _noisy(values, draws, lo, hi, nothing, nothing_value):
    """In place: values * (1 + draws) (draws None: no noise) clipped to [lo, hi]; entries equal
    to ``nothing`` (a sensor that sees nothing; nan: none) read ``nothing_value`` exactly."""
    flat = values.reshape(-1)
    for i in range(len(flat)):
        if flat[i] == nothing:
            flat[i] = nothing_value
            continue
        v = flat[i] if draws is None else flat[i] * (1.0 + draws.reshape(-1)[i])
        flat[i] = min(max(v, lo), hi)
    return values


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

    def _draws(self, sense: str, shape) -> np.ndarray | None:
        """U(-a, a) draws of relative noise level a for one sense (None without noise)."""
        level = self.noise[sense]
        return self.rng.uniform(-level, level, size=shape) if level > 0 else None

    def proximity(self, poses: np.ndarray, shapes: Shapes) -> np.ndarray:
        rt = self.rtype
        dist = cast_rings(
            poses, self.robots, self._ir_xy, self._ir_dir, rt.proximity_range, shapes.circle_args(), shapes.wall_args()
        )
        return _noisy(dist, self._draws("proximity", dist.shape), 0.0, rt.proximity_range, np.inf, rt.proximity_range)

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
        return _noisy(out, self._draws("light", out.shape), 0.0, 1.0, np.nan, np.nan)

    def ground(self, poses: np.ndarray, layout) -> np.ndarray:
        rt = self.rtype
        grey = layout.grey_at(_sensor_points(poses, rt.ground_pos)).reshape(len(poses), rt.n_ground)
        return _noisy(grey, self._draws("ground", grey.shape), 0.0, 1.0, np.nan, np.nan)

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
        dist[valid] = _noisy(d, self._draws("camera_distance", d.shape), 0.0, np.inf, np.nan, np.nan)
        colour = np.where(valid[..., None], target_colour[idx], 0.0)
        return Blobs(dist, bearing, colour, valid)


def proximity_mujoco(model: mujoco.MjModel, data: mujoco.MjData, sensor_ids: np.ndarray, cutoff: float) -> np.ndarray:
    """The same proximity readings from the MJCF's rangefinder sensors (MuJoCo's own rays).

    Evaluates every position sensor of the model once (kinematics, then mj_sensorPos); kept for
    cross-checking the compiled casts (swarm_mj.geometry). ``sensor_ids``: (n, n_ir).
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
