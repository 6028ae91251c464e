"""Planar ray casting against the arena's shapes, compiled with numba.

Every obstacle of a swarm arena is a vertical prism standing on the floor: robots and objects
are upright cylinders (circles with a height), walls are boxes (segments with a height). A
horizontal ray at a sensor's height therefore meets exactly what its 2D projection meets, and a
sight line between two heights is blocked where its height at the crossing is below the
obstacle's top. This is what the proximity, light and camera senses cast against.

The circles are binned into a uniform grid once per tick (``ShapeGrid``), so a ring of rays
or a sight line tests only the circles near it: the cost grows with the robots, not with their
square. The kernels loop in compiled code (numba, cached on disk after the first call); Python
runs once per group and sense, never per robot or ray.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numba
import numpy as np

#: Smallest grid cell, m: about a robot's diameter plus its proximity range.
MIN_CELL = 0.25
#: From this many circles on they are binned; below, testing them all is cheaper: a sight line
#: across the Pini arena visits a few hundred cells, more than testing its 65 circles (20 robots,
#: 45 objects) one by one, and binning them cost 28 us a tick, more than every ring's rays.
GRID_FROM = 256


@dataclass
class ShapeGrid:
    """Circles binned into square cells: the circles of cell c are ``items[start[c]:start[c+1]]``."""

    lo: np.ndarray  # (2,) lower corner, m
    cell: float  # cell side, m
    nx: int
    ny: int
    start: np.ndarray  # (nx * ny + 1,)
    items: np.ndarray  # (K,) circle indices, cell by cell


@lru_cache(maxsize=64)
def _one_cell(k: int) -> ShapeGrid:
    """The grid of ``k`` circles not binned: one unbounded cell holding them all (the same for
    every tick; kernels only read it)."""
    return ShapeGrid(np.zeros(2), np.inf, 1, 1, np.array([0, k]), np.arange(k))


@dataclass
class Shapes:
    """The obstacles at one instant.

    Attributes:
        centres: (K, 2) circle centres, m.
        radii: (K,) circle radii, m.
        heights: (K,) circle tops, m.
        owner: (K,) robot index a circle belongs to (-1: an object).
        seg_a, seg_b: (S, 2) wall segment end points, m.
        seg_height: (S,) wall tops, m.
        bounds: (width, height) of the walled arena: points outside are inside a wall.
        boxes: (B, 4, 2) footprints of interior walls, corners in order.
        walls: the kernels' wall arguments (``wall_arguments`` of the five fields above) when the
            caller has them already: a world's walls do not move, so ``SensorLayer`` builds them
            once instead of every tick; None: built from the fields on first use.
    """

    centres: np.ndarray
    radii: np.ndarray
    heights: np.ndarray
    owner: np.ndarray
    seg_a: np.ndarray
    seg_b: np.ndarray
    seg_height: np.ndarray
    bounds: tuple[float, float] = (np.inf, np.inf)
    boxes: np.ndarray = field(default_factory=lambda: np.zeros((0, 4, 2)))
    walls: tuple | None = field(default=None, repr=False, compare=False)
    # the circle arguments, built on first use (by hand, not functools.cached_property: a fresh
    # Shapes every tick made its lock the larger part of building them)
    _circles: tuple | None = field(default=None, init=False, repr=False, compare=False)

    @property
    def grid(self) -> ShapeGrid:
        """The circles binned into cells at least twice the largest radius wide; up to
        ``GRID_FROM`` circles, one unbounded cell (every query tests every circle once)."""
        return ShapeGrid(*self.circle_args()[4:])

    def circle_args(self) -> tuple:
        """The circle arrays and their grid, in the order the kernels take them."""
        if self._circles is None:
            c = np.ascontiguousarray(self.centres, float).reshape(-1, 2)
            self._circles = (
                c,
                np.ascontiguousarray(self.radii, float),
                np.ascontiguousarray(self.heights, float),
                np.ascontiguousarray(self.owner, np.int64),
                *_grid_of(c, self.radii),
            )
        return self._circles

    def wall_args(self) -> tuple:
        """The wall arrays, in the order the kernels take them."""
        if self.walls is None:
            self.walls = wall_arguments(self.seg_a, self.seg_b, self.seg_height, self.bounds, self.boxes)
        return self.walls


def wall_arguments(seg_a, seg_b, seg_height, bounds, boxes) -> tuple:
    """Walls (``Shapes``' fields of the same names) in the order and types the kernels take them."""
    return (
        np.ascontiguousarray(seg_a, float).reshape(-1, 2),
        np.ascontiguousarray(seg_b, float).reshape(-1, 2),
        np.ascontiguousarray(seg_height, float),
        float(bounds[0]),
        float(bounds[1]),
        np.ascontiguousarray(boxes, float).reshape(-1, 4, 2),
    )


def _grid_of(c: np.ndarray, radii: np.ndarray) -> tuple:
    """``ShapeGrid``'s fields for circles at ``c`` (K, 2) with ``radii``."""
    if len(c) < GRID_FROM:
        g = _one_cell(len(c))
        return g.lo, g.cell, g.nx, g.ny, g.start, g.items
    cell = max(MIN_CELL, 2.0 * float(np.max(radii)))
    lo = c.min(axis=0) - 1e-6
    span = c.max(axis=0) - lo
    nx, ny = (int(v) for v in np.floor(span / cell) + 1)
    start, items = _bin(c, lo, cell, nx, ny)
    return lo, cell, nx, ny, start, items


# --- kernels -----------------------------------------------------------------------------------

_jit = numba.njit(cache=True, fastmath=False, nogil=True)


@_jit
def _bin(centres, lo, cell, nx, ny):
    k = len(centres)
    cell_of = np.empty(k, np.int64)
    count = np.zeros(nx * ny + 1, np.int64)
    for i in range(k):
        ix = min(max(int((centres[i, 0] - lo[0]) / cell), 0), nx - 1)
        iy = min(max(int((centres[i, 1] - lo[1]) / cell), 0), ny - 1)
        cell_of[i] = ix * ny + iy
        count[cell_of[i] + 1] += 1
    start = np.cumsum(count)
    fill = start[:-1].copy()
    items = np.empty(k, np.int64)
    for i in range(k):
        items[fill[cell_of[i]]] = i
        fill[cell_of[i]] += 1
    return start, items


@_jit
def _in_walls(x, y, width, height, boxes):
    if x < 0.0 or x > width or y < 0.0 or y > height:
        return True
    for b in range(len(boxes)):
        pos = True
        neg = True
        for c in range(4):
            ax, ay = boxes[b, c, 0], boxes[b, c, 1]
            bx, by = boxes[b, (c + 1) % 4, 0], boxes[b, (c + 1) % 4, 1]
            side = (bx - ax) * (y - ay) - (by - ay) * (x - ax)
            pos = pos and side >= 0.0
            neg = neg and side <= 0.0
        if pos or neg:
            return True
    return False


@_jit
def _ray_walls(ox, oy, ux, uy, seg_a, seg_b, which, count):
    """Distance along the ray (o, u) to the nearest of the wall segments ``which[:count]``, inf
    where none."""
    best = np.inf
    for q in range(count):
        s = which[q]
        ex, ey = seg_b[s, 0] - seg_a[s, 0], seg_b[s, 1] - seg_a[s, 1]
        ax, ay = seg_a[s, 0] - ox, seg_a[s, 1] - oy
        denom = ux * ey - uy * ex
        if abs(denom) <= 1e-12:
            continue
        t = (ax * ey - ay * ex) / denom
        v = (ax * uy - ay * ux) / denom
        if t >= 0.0 and 0.0 <= v <= 1.0 and t < best:
            best = t
    return best


@_jit
def _segment_distance(x, y, ax, ay, bx, by):
    """Distance from the point (x, y) to the segment a-b."""
    ex, ey = bx - ax, by - ay
    length2 = ex * ex + ey * ey
    f = 0.0 if length2 <= 0.0 else min(max(((x - ax) * ex + (y - ay) * ey) / length2, 0.0), 1.0)
    return math.hypot(x - (ax + f * ex), y - (ay + f * ey))


@_jit
def _walls_near(x, y, seg_a, seg_b, reach, out):
    """Writes to ``out`` the indices of the wall segments within ``reach`` of (x, y); returns
    their count."""
    count = 0
    for w in range(len(seg_a)):
        if _segment_distance(x, y, seg_a[w, 0], seg_a[w, 1], seg_b[w, 0], seg_b[w, 1]) <= reach:
            out[count] = w
            count += 1
    return count


@_jit
def _ray_circle(ox, oy, ux, uy, cx, cy, r):
    """Distance along the ray to the circle (0 from inside it), inf where it misses."""
    px, py = ox - cx, oy - cy
    b = ux * px + uy * py
    c = px * px + py * py - r * r
    if c <= 0.0:
        return 0.0
    disc = b * b - c
    if disc < 0.0:
        return np.inf
    t = -b - math.sqrt(disc)
    return t if t >= 0.0 else np.inf


@_jit
def _cells(x0, x1, lo, cell, n):
    """Index range [i0, i1) of the cells covering [x0, x1] along one axis (empty if outside)."""
    i0 = max(int(math.floor((x0 - lo) / cell)), 0)
    i1 = min(int(math.floor((x1 - lo) / cell)) + 1, n)
    return i0, i1


@_jit
def cast_rings(poses, ring_owner, sensor_pos, sensor_dir, max_range, circles, walls):
    """Distances along rings of horizontal rays, one ring per robot, to the nearest shape not its own.

    Args:
        poses: (N, 3) x, y, yaw of each ring's robot.
        ring_owner: (N,) robot index of each ring (its own circle is skipped).
        sensor_pos, sensor_dir: (k, 2) ray origins and unit directions in the robot frame.
        max_range: rays stop here.
        circles, walls: ``Shapes.circle_args()``, ``Shapes.wall_args()``.

    Returns:
        (N, k) distances, m; inf where nothing is within ``max_range``; 0 for a sensor inside an
        obstacle (pressed into a wall or another body).
    """
    centres, radii, _, owner, lo, cell, nx, ny, start, items = circles
    seg_a, seg_b, _, width, height, boxes = walls
    n, k = len(poses), len(sensor_pos)
    out = np.empty((n, k))
    rmax = radii.max() if len(radii) else 0.0
    ring = 0.0
    for j in range(k):
        ring = max(ring, math.hypot(sensor_pos[j, 0], sensor_pos[j, 1]))
    reach = max_range + ring + rmax
    # a wall farther than this from a robot's centre is beyond every ray's range (each reading
    # is inf past max_range), so its rays skip it: the same readings, bit for bit
    wall_reach = max_range + ring + 1e-6
    near = np.empty(len(radii), np.int64)  # the circles within reach of the current robot
    near_walls = np.empty(len(seg_a), np.int64)  # the segments within wall_reach of it
    # circles not binned (one cell): sorted by x, so each ring visits only those in its x-window
    # (widened by 1e-9 m so that rounding cannot drop one the distance test below keeps); the
    # nearest hit does not depend on the order the circles are tried
    one_cell = nx * ny == 1
    by_x = np.argsort(centres[:, 0]) if one_cell else items
    xs = centres[by_x, 0] if one_cell else centres[:0, 0]
    for i in range(n):
        x, y, c, s = poses[i, 0], poses[i, 1], math.cos(poses[i, 2]), math.sin(poses[i, 2])
        n_walls = _walls_near(x, y, seg_a, seg_b, wall_reach, near_walls)
        count = 0
        if one_cell:
            q0 = np.searchsorted(xs, x - reach - 1e-9)
            q1 = np.searchsorted(xs, x + reach + 1e-9, side="right")
            for q in range(q0, q1):
                m = by_x[q]
                dx, dy = centres[m, 0] - x, centres[m, 1] - y
                if owner[m] != ring_owner[i] and dx * dx + dy * dy <= reach * reach:
                    near[count] = m
                    count += 1
        else:
            ix0, ix1 = _cells(x - reach, x + reach, lo[0], cell, nx)
            iy0, iy1 = _cells(y - reach, y + reach, lo[1], cell, ny)
            for ix in range(ix0, ix1):
                for iy in range(iy0, iy1):
                    cid = ix * ny + iy
                    for q in range(start[cid], start[cid + 1]):
                        m = items[q]
                        dx, dy = centres[m, 0] - x, centres[m, 1] - y
                        if owner[m] != ring_owner[i] and dx * dx + dy * dy <= reach * reach:
                            near[count] = m
                            count += 1
        # no wall segment within wall_reach (> ring) of the centre: every sensor origin lies on
        # the centre's side of every wall, so it is inside a wall only if the centre is; and a
        # ring with neither a wall nor a circle in reach reads inf on every ray (bit for bit what
        # its rays would give)
        clear = n_walls == 0 and not _in_walls(x, y, width, height, boxes)
        if clear and count == 0:
            out[i, :] = np.inf
            continue
        for j in range(k):
            ox = x + c * sensor_pos[j, 0] - s * sensor_pos[j, 1]
            oy = y + s * sensor_pos[j, 0] + c * sensor_pos[j, 1]
            ux = c * sensor_dir[j, 0] - s * sensor_dir[j, 1]
            uy = s * sensor_dir[j, 0] + c * sensor_dir[j, 1]
            if not clear and _in_walls(ox, oy, width, height, boxes):
                out[i, j] = 0.0
                continue
            best = _ray_walls(ox, oy, ux, uy, seg_a, seg_b, near_walls, n_walls)
            for q in range(count):
                m = near[q]
                t = _ray_circle(ox, oy, ux, uy, centres[m, 0], centres[m, 1], radii[m])
                if t < best:
                    best = t
            out[i, j] = best if best <= max_range else np.inf
    return out


@_jit
def _walls_block(p, q, seg_a, seg_b, seg_height, which, count):
    """Whether the sight line p -> q (3D) crosses one of the wall segments ``which[:count]``
    below its top."""
    dx, dy = q[0] - p[0], q[1] - p[1]
    for w in range(count):
        s = which[w]
        ex, ey = seg_b[s, 0] - seg_a[s, 0], seg_b[s, 1] - seg_a[s, 1]
        ax, ay = seg_a[s, 0] - p[0], seg_a[s, 1] - p[1]
        denom = dx * ey - dy * ex
        if abs(denom) <= 1e-12:
            continue
        t = (ax * ey - ay * ex) / denom
        v = (ax * dy - ay * dx) / denom
        if 0.0 < t < 1.0 and 0.0 <= v <= 1.0 and p[2] + t * (q[2] - p[2]) <= seg_height[s]:
            return True
    return False


@_jit
def _circle_blocks(p, q, length, cx, cy, r, top):
    """Whether the sight line p -> q crosses the circle's footprint below its top."""
    ux, uy = (q[0] - p[0]) / length, (q[1] - p[1]) / length
    px, py = p[0] - cx, p[1] - cy
    b = ux * px + uy * py
    c = px * px + py * py - r * r
    disc = b * b - c
    if disc <= 0.0:
        return False
    root = math.sqrt(disc)
    t_in = min(max((-b - root) / length, 0.0), 1.0)
    t_out = min(max((-b + root) / length, 0.0), 1.0)
    if t_out <= t_in:
        return False
    dz = q[2] - p[2]
    return p[2] + min(t_in * dz, t_out * dz) <= top


@_jit
def _circles_block(p, q, skip_a, skip_b, circles):
    """Whether a circle not owned by ``skip_a`` or ``skip_b`` blocks the sight line p -> q: below
    ``GRID_FROM`` circles each one near the line's box is tested; from there the line is walked
    in steps of one cell, testing the 3 x 3 cells around each step (every circle within a
    radius of the line lies there, as a cell is at least two radii wide)."""
    centres, radii, heights, owner, lo, cell, nx, ny, start, items = circles
    length = math.hypot(q[0] - p[0], q[1] - p[1])
    if length < 1e-12 or len(radii) == 0:
        return False
    if nx * ny == 1:  # not binned: every circle near the line's box
        x0, x1 = min(p[0], q[0]), max(p[0], q[0])
        y0, y1 = min(p[1], q[1]), max(p[1], q[1])
        for m in range(len(radii)):
            cx, cy, r = centres[m, 0], centres[m, 1], radii[m]
            if cx + r < x0 or cx - r > x1 or cy + r < y0 or cy - r > y1:  # off the line's box
                continue
            if owner[m] != skip_a and owner[m] != skip_b and _circle_blocks(p, q, length, cx, cy, r, heights[m]):
                return True
        return False
    steps = int(math.ceil(length / cell))
    for h in range(steps + 1):
        f = h / steps if steps > 0 else 0.0
        sx, sy = p[0] + f * (q[0] - p[0]), p[1] + f * (q[1] - p[1])
        cx0 = int(math.floor((sx - lo[0]) / cell))
        cy0 = int(math.floor((sy - lo[1]) / cell))
        for ix in range(max(cx0 - 1, 0), min(cx0 + 2, nx)):
            for iy in range(max(cy0 - 1, 0), min(cy0 + 2, ny)):
                cid = ix * ny + iy
                for k in range(start[cid], start[cid + 1]):
                    m = items[k]
                    if owner[m] == skip_a or owner[m] == skip_b:
                        continue
                    if _circle_blocks(p, q, length, centres[m, 0], centres[m, 1], radii[m], heights[m]):
                        return True
    return False


@_jit
def light_readings(poses, eye_height, owner, sensor_dir, lights, intensity, circles, walls):
    """Per robot and sensor, the sum over lights in sight of I * max(0, cos incidence) / (1 + d^2).

    Args:
        poses: (N, 3) x, y, yaw; the eye is at (x, y, eye_height).
        owner: (N,) robot index of each robot (its own circle does not hide the light).
        sensor_dir: (k, 2) unit sensor directions in the robot frame.
        lights: (L, 3) positions, m; intensity: (L,).
        circles, walls: ``Shapes.circle_args()``, ``Shapes.wall_args()``.

    Returns:
        (N, k) readings before noise. Objects (owner -1) do not hide lights.
    """
    n, k, nl = len(poses), len(sensor_dir), len(lights)
    out = np.zeros((n, k))
    every_wall = np.arange(len(walls[0]))  # a light may be far: every segment is tested
    eye = np.empty(3)
    for i in range(n):
        eye[0], eye[1], eye[2] = poses[i, 0], poses[i, 1], eye_height
        c, s = math.cos(poses[i, 2]), math.sin(poses[i, 2])
        for j in range(nl):
            dx, dy, dz = lights[j, 0] - eye[0], lights[j, 1] - eye[1], lights[j, 2] - eye[2]
            d = math.sqrt(dx * dx + dy * dy + dz * dz)
            if _walls_block(
                eye, lights[j], walls[0], walls[1], walls[2], every_wall, len(every_wall)
            ) or _circles_block(eye, lights[j], owner[i], -1, circles):
                continue
            gain = intensity[j] / (1.0 + d * d)
            ux, uy = dx / max(d, 1e-9), dy / max(d, 1e-9)
            for m in range(k):
                nx = c * sensor_dir[m, 0] - s * sensor_dir[m, 1]
                ny = s * sensor_dir[m, 0] + c * sensor_dir[m, 1]
                cos = nx * ux + ny * uy
                if cos > 0.0:
                    out[i, m] += cos * gain
    return out


@_jit
def nearest_targets(poses, eye_height, owner, max_range, k, targets, target_owner, walls):
    """Per robot, the k nearest targets within ``max_range`` (planar distance) that walls do not
    hide from its eye at (x, y, eye_height), nearest first (ties: lower target index first),
    skipping its own.

    Returns:
        (N, k) target indices (-1: none), planar distances (inf: none) and bearings (rad, CCW
        from the robot's heading, in (-pi, pi]; 0: none).
    """
    seg_a, seg_b, seg_height = walls[0], walls[1], walls[2]
    n = len(poses)
    idx = np.full((n, k), -1, np.int64)
    dist = np.full((n, k), np.inf)
    bearing = np.zeros((n, k))
    r2 = max_range * max_range
    eye = np.empty(3)
    # a wall segment farther than max_range from the eye cannot cross a sight line to a target
    # within max_range: each eye tests only the segments nearer (the same answers, bit for bit)
    near_walls = np.empty(len(seg_a), np.int64)
    wall_reach = max_range + 1e-6
    for i in range(n):
        eye[0], eye[1], eye[2] = poses[i, 0], poses[i, 1], eye_height
        n_walls = _walls_near(eye[0], eye[1], seg_a, seg_b, wall_reach, near_walls)
        for t in range(len(targets)):
            if target_owner[t] == owner[i]:
                continue
            dx, dy = targets[t, 0] - eye[0], targets[t, 1] - eye[1]
            d2 = dx * dx + dy * dy
            if d2 > r2:
                continue
            d = math.sqrt(d2)
            if d >= dist[i, k - 1] or _walls_block(eye, targets[t], seg_a, seg_b, seg_height, near_walls, n_walls):
                continue
            slot = k - 1
            while slot > 0 and dist[i, slot - 1] > d:
                dist[i, slot] = dist[i, slot - 1]
                idx[i, slot] = idx[i, slot - 1]
                slot -= 1
            dist[i, slot] = d
            idx[i, slot] = t
        for slot in range(k):  # the bearings of the blobs kept
            t = idx[i, slot]
            if t < 0:
                break
            b = math.atan2(targets[t, 1] - eye[1], targets[t, 0] - eye[0]) - poses[i, 2]
            bearing[i, slot] = math.atan2(math.sin(b), math.cos(b))
    return idx, dist, bearing


@_jit
def floor_grey(points, rects, greys, floor):
    """Grey level of the floor at points (M, 2): the last zone (x0, y0, x1, y1) containing a
    point wins, ``floor`` outside every zone."""
    out = np.full(len(points), floor)
    for i in range(len(points)):
        x, y = points[i, 0], points[i, 1]
        for z in range(len(rects)):
            if rects[z, 0] <= x <= rects[z, 2] and rects[z, 1] <= y <= rects[z, 3]:
                out[i] = greys[z]
    return out
