"""Planar ray casting against the arena's shapes, batched in numpy.

Every obstacle of a swarm arena is a vertical prism standing on the floor: robots and objects
are upright cylinders (circles with a height), walls are boxes (segments with a height). A
horizontal ray at a sensor's height therefore meets exactly what its 2D projection meets, and a
sight line between two heights is blocked where its height at the crossing is below the
obstacle's top. This is what the proximity, light and camera senses cast against.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree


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

    def in_walls(self, points: np.ndarray) -> np.ndarray:
        """Whether points (..., 2) lie inside a wall (outside the arena or in an interior wall)."""
        w, h = self.bounds
        out = (points[..., 0] < 0) | (points[..., 0] > w) | (points[..., 1] < 0) | (points[..., 1] > h)
        for box in self.boxes:
            edge = np.roll(box, -1, axis=0) - box
            rel = points[..., None, :] - box
            side = edge[:, 0] * rel[..., 1] - edge[:, 1] * rel[..., 0]
            out |= np.all(side >= 0, axis=-1) | np.all(side <= 0, axis=-1)
        return out

    def tree(self) -> cKDTree:
        return cKDTree(self.centres) if len(self.centres) else cKDTree(np.zeros((0, 2)))


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def ray_segments(origin: np.ndarray, direction: np.ndarray, seg_a: np.ndarray, seg_b: np.ndarray) -> np.ndarray:
    """Distance along each ray to the nearest segment (inf where none).

    Args:
        origin: (R, 2) ray origins.
        direction: (R, 2) unit directions.
        seg_a, seg_b: (S, 2) segment end points.

    Returns:
        (R,) distances, m.
    """
    if len(seg_a) == 0 or len(origin) == 0:
        return np.full(len(origin), np.inf)
    e = (seg_b - seg_a)[None, :, :]  # (1, S, 2)
    ao = seg_a[None, :, :] - origin[:, None, :]  # (R, S, 2)
    u = direction[:, None, :]
    denom = _cross(u, e)  # (R, S)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = _cross(ao, e) / denom
        s = _cross(ao, u) / denom
    hit = (np.abs(denom) > 1e-12) & (t >= 0) & (s >= 0) & (s <= 1)
    return np.where(hit, t, np.inf).min(axis=1)


def ray_circles(origin: np.ndarray, direction: np.ndarray, centre: np.ndarray, radius: np.ndarray) -> np.ndarray:
    """Distance along rays to circles, element-wise: ray k against circle k (inf: missed).

    A ray starting inside a circle hits it at distance 0.
    """
    oc = origin - centre
    b = np.einsum("...i,...i->...", direction, oc)
    c = np.einsum("...i,...i->...", oc, oc) - radius**2
    disc = b * b - c
    root = np.sqrt(np.maximum(disc, 0.0))
    t = -b - root
    t = np.where(c <= 0, 0.0, t)
    return np.where((disc >= 0) & (t >= 0), t, np.inf)


def cast_rings(
    origins: np.ndarray,
    directions: np.ndarray,
    owner: np.ndarray,
    shapes: Shapes,
    max_range: float,
    tree: cKDTree | None = None,
) -> np.ndarray:
    """Distances along rings of rays, one ring per robot, to the nearest shape not its own.

    Args:
        origins: (N, k, 2) ray origins (the sensors), m.
        directions: (N, k, 2) unit ray directions.
        owner: (N,) robot index of each ring (its own circle is skipped).
        shapes: the obstacles.
        max_range: rays stop here; no hit reads inf.

    Returns:
        (N, k) distances, inf where nothing is within ``max_range``; 0 for a sensor inside an
        obstacle (pressed into a wall or another body).
    """
    n, k = origins.shape[:2]
    flat_o, flat_d = origins.reshape(-1, 2), directions.reshape(-1, 2)
    best = ray_segments(flat_o, flat_d, shapes.seg_a, shapes.seg_b).reshape(n, k)
    best[shapes.in_walls(origins)] = 0.0
    if len(shapes.centres):
        centre = origins.mean(axis=1)
        reach = max_range + np.linalg.norm(origins[:, 0] - centre, axis=1).max() + shapes.radii.max()
        rows, cols = pairs_within(centre, shapes.centres, reach, tree)
        keep = shapes.owner[cols] != owner[rows]
        rows, cols = rows[keep], cols[keep]
        if len(rows):
            t = ray_circles(
                origins[rows], directions[rows], shapes.centres[cols][:, None, :], shapes.radii[cols][:, None]
            )  # (P, k)
            np.minimum.at(best, rows, t)
    return np.where(best <= max_range, best, np.inf)


#: Below this many point pairs a dense distance matrix beats building k-d trees.
DENSE_PAIRS = 40_000


def pairs_within(
    a: np.ndarray, b: np.ndarray, radius: float, tree_b: cKDTree | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs (i, j) of points a[i], b[j] (each (k, 2)) closer than ``radius``: a dense
    distance matrix for small sets, k-d trees for large ones (the same pairs either way)."""
    if len(a) == 0 or len(b) == 0:
        return np.zeros(0, int), np.zeros(0, int)
    if len(a) * len(b) <= DENSE_PAIRS:
        d2 = ((a[:, None, :] - b[None, :, :]) ** 2).sum(axis=2)
        rows, cols = np.nonzero(d2 <= radius * radius)
        return rows, cols
    tree_b = cKDTree(b) if tree_b is None else tree_b
    sparse = cKDTree(a).sparse_distance_matrix(tree_b, radius, output_type="ndarray")
    return sparse["i"].astype(int), sparse["j"].astype(int)


def blocked(
    p: np.ndarray, q: np.ndarray, shapes: Shapes, skip_a: np.ndarray, skip_b: np.ndarray, circles: bool = True
) -> np.ndarray:
    """Whether sight lines p -> q (3D points, (L, 3)) are blocked by walls or circles.

    A line is blocked where it crosses a shape's footprint below the shape's top. Circles owned
    by ``skip_a`` or ``skip_b`` (robot index per line, -1 for none) are ignored, so that a
    robot does not hide itself or its target.
    """
    out = np.zeros(len(p), bool)
    if len(p) == 0:
        return out
    d2 = q[:, :2] - p[:, :2]
    if len(shapes.seg_a):
        e = (shapes.seg_b - shapes.seg_a)[None]
        ap = shapes.seg_a[None] - p[:, None, :2]
        denom = _cross(d2[:, None, :], e)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = _cross(ap, e) / denom
            s = _cross(ap, d2[:, None, :]) / denom
        z = p[:, None, 2] + t * (q[:, None, 2] - p[:, None, 2])
        out |= ((np.abs(denom) > 1e-12) & (t > 0) & (t < 1) & (s >= 0) & (s <= 1) & (z <= shapes.seg_height[None])).any(
            axis=1
        )
    if circles and len(shapes.centres):
        length = np.linalg.norm(d2, axis=1)
        mid = 0.5 * (p[:, :2] + q[:, :2])
        rows, cols = pairs_within(mid, shapes.centres, 0.5 * length.max() + shapes.radii.max())
        keep = (shapes.owner[cols] != skip_a[rows]) & (shapes.owner[cols] != skip_b[rows])
        rows, cols = rows[keep], cols[keep]
        if len(rows):
            u = d2[rows] / np.maximum(length[rows], 1e-12)[:, None]
            oc = p[rows, :2] - shapes.centres[cols]
            b = np.einsum("pi,pi->p", u, oc)
            c = np.einsum("pi,pi->p", oc, oc) - shapes.radii[cols] ** 2
            disc = b * b - c
            root = np.sqrt(np.maximum(disc, 0))
            t_in = np.clip((-b - root) / np.maximum(length[rows], 1e-12), 0, 1)
            t_out = np.clip((-b + root) / np.maximum(length[rows], 1e-12), 0, 1)
            crosses = (disc > 0) & (t_out > t_in)
            dz = q[rows, 2] - p[rows, 2]
            z_low = p[rows, 2] + np.minimum(t_in * dz, t_out * dz)
            hit = crosses & (z_low <= shapes.heights[cols])
            np.logical_or.at(out, rows[hit], True)
    return out
