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

import math
from typing import TYPE_CHECKING

import mujoco
import numba
import numpy as np

from swarm_mj.control import SENSE_NAMES, Blobs, Observation, RobotType
from swarm_mj.geometry import Shapes, cast_rings, light_readings, nearest_targets, wall_arguments

if TYPE_CHECKING:
    from swarm_mj.bodies import Group
    from swarm_mj.world import World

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
def _noisy(values, u, level, lo, hi, nothing, nothing_value):
    """In place: values * (1 + U(-level, level)) clipped to [lo, hi], the draws made from ``u``
    (uniform [0, 1) doubles, as ``Generator.uniform`` makes them: -level + 2 level u; None: no
    noise); entries equal to ``nothing`` (a sensor that sees nothing; nan: none) read
    ``nothing_value`` exactly."""
    flat = values.reshape(-1)
    low, span = -level, level - -level
    for i in range(len(flat)):
        if flat[i] == nothing:
            flat[i] = nothing_value
            continue
        v = flat[i] if u is None else flat[i] * (1.0 + (low + span * u.reshape(-1)[i]))
        flat[i] = min(max(v, lo), hi)
    return values


@_jit
def _blob_noise(dist, idx, z, sd, u, level):
    """In place, row by row over the blobs seen (idx >= 0), nearest first: a distance gets
    N(0, sd) added from ``z`` (standard normal draws, as ``Generator.normal`` makes them: 0 + sd z;
    None: none), then times (1 + U(-level, level)) from ``u`` (as ``_noisy``; None: none),
    clipped at 0."""
    q = 0
    low, span = -level, level - -level
    for i in range(dist.shape[0]):
        for j in range(dist.shape[1]):
            if idx[i, j] < 0:
                continue
            d = dist[i, j]
            if z is not None:
                d = d + (0.0 + sd * z[q])
            if u is not None:
                d = d * (1.0 + (low + span * u[q]))
            dist[i, j] = max(d, 0.0)
            q += 1


@_jit
def _blob_colour(idx, target_colour):
    """(n, k, 3) colours of the blobs seen (idx >= 0), zeros elsewhere."""
    n, k = idx.shape
    out = np.zeros((n, k, 3))
    for i in range(n):
        for j in range(k):
            if idx[i, j] >= 0:
                out[i, j] = target_colour[idx[i, j]]
    return out


@_jit
def _circles(poses, objects, robot_height, object_height, holder):
    """``SensorLayer.shapes``' circles: robots (in order), then objects: centres (K, 2), tops (K,)
    and owners (K,: a robot its own index, an object its holder)."""
    n, m = len(poses), len(objects)
    centres = np.empty((n + m, 2))
    heights = np.empty(n + m)
    owner = np.empty(n + m, np.int64)
    for i in range(n):
        centres[i, 0], centres[i, 1] = poses[i, 0], poses[i, 1]
        heights[i] = robot_height[i]
        owner[i] = i
    for j in range(m):
        centres[n + j, 0], centres[n + j, 1] = objects[j, 0], objects[j, 1]
        heights[n + j] = objects[j, 2] + object_height[j]
        owner[n + j] = holder[j]
    return centres, heights, owner


@_jit
def _camera_targets(poses, objects, led_rgb, led_height, object_height, object_colour):
    """``SensorLayer.camera_targets``: lit rings (robot order), then every object's mark."""
    n, m = len(poses), len(objects)
    lit = np.empty(n, np.int64)
    k = 0
    for i in range(n):
        if max(led_rgb[i, 0], led_rgb[i, 1], led_rgb[i, 2]) > 0:
            lit[k] = i
            k += 1
    pos = np.empty((k + m, 3))
    colour = np.empty((k + m, 3))
    owner = np.full(k + m, -1, np.int64)
    for j in range(k):
        i = lit[j]
        pos[j, 0], pos[j, 1], pos[j, 2] = poses[i, 0], poses[i, 1], led_height[i]
        colour[j] = led_rgb[i]
        owner[j] = i
    for j in range(m):
        pos[k + j, 0], pos[k + j, 1], pos[k + j, 2] = objects[j, 0], objects[j, 1], objects[j, 2] + object_height[j]
        colour[k + j] = object_colour[j]
    return pos, colour, owner


def _no_blobs(n: int, k: int) -> Blobs:
    """A camera that sees nothing: (n, k) slots, none valid."""
    return Blobs(np.full((n, k), np.inf), np.zeros((n, k)), np.zeros((n, k, 3)), np.zeros((n, k), bool))


class GroupSenses:
    """Evaluates a group's senses from world truth (the sensor layer's side of the world).

    Args:
        rtype: the group's robot type (sensor layout, ranges).
        robots: (n,) global robot indices of the group.
        noise: noise levels (see ``SensorConfig.noise_levels``).
        camera_range: camera range, m; may be changed during a run.
        max_blobs: blobs kept per robot.
        rng: the group's sensor-noise generator.
        reads: the senses the group's controller reads (``Controller.SENSES``); the others are
            not cast, read nan (the camera: no blobs), and move their noise stream on as their draws would.
    """

    def __init__(
        self,
        rtype: RobotType,
        robots: np.ndarray,
        noise: dict[str, float],
        camera_range: float,
        max_blobs: int,
        rng: np.random.Generator,
        reads: tuple[str, ...] = SENSE_NAMES,
    ):
        self.rtype = rtype
        self.reads = frozenset(reads)
        self.robots = robots
        self.noise = noise
        self.camera_range = camera_range
        self.max_blobs = max_blobs
        self.rng = rng
        # the IR ring (also the light sensors) in the robot frame, as the kernels take it
        self._ir_xy = np.ascontiguousarray(rtype.ir_pos[:, :2])
        self._ir_dir = np.ascontiguousarray(rtype.ir_dir)
        self._ir_height = float(rtype.ir_pos[:, 2].mean())
        self._buffers: dict[str, np.ndarray] = {}

    def _buffer(self, name: str, shape: tuple[int, ...]) -> np.ndarray:
        """A scratch array of ``shape`` for draws that are used at once and never kept, from a
        buffer per ``name`` reused each tick (drawing into it makes the numbers a fresh array
        would get, at half the cost)."""
        size = math.prod(shape)
        buf = self._buffers.get(name)
        if buf is None or len(buf) < size:
            buf = self._buffers[name] = np.empty(size)
        return buf[:size].reshape(shape)

    def _draws(self, sense: str, shape: tuple[int, ...]) -> np.ndarray | None:
        """The uniform [0, 1) doubles of one sense's relative noise (``_noisy`` makes U(-a, a) of
        them, as ``Generator.uniform`` would); None without noise."""
        return self.rng.random(out=self._buffer(sense, shape)) if self.noise[sense] > 0 else None

    def _unread(self, sense: str, shape: tuple[int, int]) -> np.ndarray:
        """A sense the controller does not read: nan, and its noise stream moved on as its draws
        would move it (PCG64 draws one 64-bit word per uniform double, so ``advance`` skips them
        without making them: 24,000 draws a tick at 1000 robots)."""
        if self.noise[sense] > 0:
            n = shape[0] * shape[1]
            if isinstance(self.rng.bit_generator, np.random.PCG64):
                self.rng.bit_generator.advance(n)
            else:
                self._draws(sense, shape)
        return np.full(shape, np.nan)

    def proximity(self, poses: np.ndarray, shapes: Shapes) -> np.ndarray:
        rt = self.rtype
        if "proximity" not in self.reads:
            return self._unread("proximity", (len(poses), rt.n_proximity))
        dist = cast_rings(
            poses, self.robots, self._ir_xy, self._ir_dir, rt.proximity_range, shapes.circle_args(), shapes.wall_args()
        )
        u = self._draws("proximity", dist.shape)
        return _noisy(dist, u, self.noise["proximity"], 0.0, rt.proximity_range, np.inf, rt.proximity_range)

    def light(self, poses: np.ndarray, shapes: Shapes, lights: np.ndarray, intensity: np.ndarray) -> np.ndarray:
        rt = self.rtype
        if len(lights) == 0:
            return np.zeros((len(poses), rt.n_proximity))
        if "light" not in self.reads:
            return self._unread("light", (len(poses), rt.n_proximity))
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
        return _noisy(out, self._draws("light", out.shape), self.noise["light"], 0.0, 1.0, np.nan, np.nan)

    def ground(self, poses: np.ndarray, layout) -> np.ndarray:
        rt = self.rtype
        if "ground" not in self.reads:
            return self._unread("ground", (len(poses), rt.n_ground))
        grey = layout.grey_at(_sensor_points(poses, rt.ground_pos)).reshape(len(poses), rt.n_ground)
        return _noisy(grey, self._draws("ground", grey.shape), self.noise["ground"], 0.0, 1.0, np.nan, np.nan)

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
        read = "camera" in self.reads
        noisy = self.noise["camera_distance_sd"] > 0 or self.noise["camera_distance"] > 0
        if len(targets) == 0 or k == 0 or not (read or noisy):
            return _no_blobs(n, k)
        idx, dist, bearing = nearest_targets(
            poses, rt.camera_height, self.robots, float(self.camera_range), k, targets, target_owner, shapes.wall_args()
        )
        valid = idx >= 0
        seen = int(np.count_nonzero(valid))  # the draws, in the order made: row by row, nearest first
        sd = self.noise["camera_distance_sd"]
        z = self.rng.standard_normal(out=self._buffer("camera_distance_sd", (seen,))) if sd > 0 else None
        _blob_noise(dist, idx, z, sd, self._draws("camera_distance", (seen,)), self.noise["camera_distance"])
        if not read:  # cast only for its noise draws, whose number is the blobs seen
            return _no_blobs(n, k)
        colour = _blob_colour(idx, np.ascontiguousarray(target_colour, float))
        return Blobs(dist, bearing, colour, valid)


class SensorLayer:
    """The senses of every group of a world: the static geometry they are cast against, and the
    assembly of each group's ``Observation`` from the world's truth at a control tick.

    Args:
        layout: the arena (walls and lights; the floor is read from the layout given to
            ``observe``, which may change during a run).
        robot_radius, robot_height, led_height: (N,) per robot, m (global robot order).
        object_radius, object_height: (M,) per object, m; object_colour: (M, 3) their marks.
    """

    def __init__(
        self,
        layout,
        robot_radius: np.ndarray,
        robot_height: np.ndarray,
        led_height: np.ndarray,
        object_radius: np.ndarray,
        object_height: np.ndarray,
        object_colour: np.ndarray,
    ):
        self.walls = layout.wall_segments()
        self.wall_boxes = np.array([w.corners() for w in layout.walls]).reshape(-1, 4, 2)
        self.bounds = layout.size
        self.lights = np.array([lt.pos for lt in layout.lights], float).reshape(-1, 3)
        self.light_intensity = np.array([lt.intensity for lt in layout.lights], float)
        self.robot_radius, self.robot_height, self.led_height = robot_radius, robot_height, led_height
        self.object_radius, self.object_height, self.object_colour = object_radius, object_height, object_colour
        self._radii = np.concatenate([robot_radius, object_radius]).astype(float)  # robots', then objects'
        self._walls = wall_arguments(*self.walls, self.bounds, self.wall_boxes)  # the kernels' walls, built once

    def shapes(self, poses: np.ndarray, objects: np.ndarray, holder: np.ndarray) -> Shapes:
        """What senses are cast against: robots at ``poses`` (N, 3), objects at (M, 3) (an object
        in a gripper belongs to its ``holder``, whose own senses skip it), and the walls."""
        centres, heights, owner = _circles(poses, objects, self.robot_height, self.object_height, holder)
        return Shapes(
            centres=centres,
            radii=self._radii,
            heights=heights,
            owner=owner,
            seg_a=self.walls[0],
            seg_b=self.walls[1],
            seg_height=self.walls[2],
            bounds=self.bounds,
            boxes=self.wall_boxes,
            walls=self._walls,
        )

    def camera_targets(
        self, poses: np.ndarray, objects: np.ndarray, led_rgb: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """What cameras can see: lit LED rings and object marks: positions (T, 3), colours, owners."""
        return _camera_targets(poses, objects, led_rgb, self.led_height, self.object_height, self.object_colour)

    def observe(
        self,
        senses: GroupSenses,
        t: float,
        dt: float,
        holding: np.ndarray,
        grip_result: np.ndarray,
        odometry: np.ndarray,
        poses: np.ndarray,
        shapes: Shapes,
        targets: tuple[np.ndarray, np.ndarray, np.ndarray],
        layout,
    ) -> Observation:
        """One group's readings: ``poses`` (N, 3) of every robot, the group's own ``holding``,
        ``grip_result`` and ``odometry`` (copied: a controller cannot change the world's)."""
        mine = poses[senses.robots]
        return Observation(
            t=t,
            dt=dt,
            holding=holding,
            grip_result=grip_result.copy(),
            odometry=odometry.copy(),
            proximity=senses.proximity(mine, shapes),
            light=senses.light(mine, shapes, self.lights, self.light_intensity),
            ground=senses.ground(mine, layout),
            blobs=senses.camera(mine, shapes, *targets),
        )


def readings(obs: Observation) -> dict[str, np.ndarray]:
    """An observation's sensor readings by name, as recordings keep them (camera: nan where no blob)."""
    return {
        "proximity": obs.proximity,
        "light": obs.light,
        "ground": obs.ground,
        "camera_distance": np.where(obs.blobs.valid, obs.blobs.distance, np.nan),
        "camera_bearing": np.where(obs.blobs.valid, obs.blobs.bearing, np.nan),
    }


def last_readings(groups) -> dict[str, dict[str, np.ndarray]]:
    """The readings each group last acted on, by group label (groups not yet observed left out)."""
    return {g.label: readings(g.last_obs) for g in groups if g.last_obs is not None}


def proximity_mujoco(world: World, group: Group) -> np.ndarray:
    """The proximity readings of ``group`` from the MJCF's rangefinder sensors (MuJoCo's own rays),
    without noise: (n, n_ir), m; kept for cross-checking the compiled casts (swarm_mj.geometry).

    The physics model has no rangefinders (``robots.robot_spec``): they are evaluated once on
    the world's scene (the full model, ``swarm_mj.scene``) posed from the world's state."""
    scene = world.scene
    scene.sync()
    model, data = scene.model, scene.data
    saved = model.opt.disableflags
    model.opt.disableflags = saved & ~int(mujoco.mjtDisableBit.mjDSBL_SENSOR)
    try:
        mujoco.mj_sensorPos(model, data)
    finally:
        model.opt.disableflags = saved
    ids = np.array([[model.sensor(f"{n}/ir_{k:02d}").id for k in range(group.rtype.n_proximity)] for n in group.names])
    raw = data.sensordata[model.sensor_adr[ids]]
    cutoff = group.rtype.proximity_range
    return np.where((raw < 0) | (raw > cutoff), cutoff, raw)
