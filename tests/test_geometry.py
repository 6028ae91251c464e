"""The compiled casting kernels against brute force (every ray against every circle, in numpy),
on crowds large enough that the circle grid has many cells and long sight lines cross many."""

from __future__ import annotations

import numpy as np
import pytest

from swarm_mj.geometry import Shapes, cast_rings, light_readings, nearest_targets

SIZE = 12.0


def crowd(seed: int, n: int = 400) -> Shapes:
    rng = np.random.default_rng(seed)
    w = SIZE
    corners = np.array([[0, 0], [w, 0], [w, w], [0, w]], float)
    return Shapes(
        centres=rng.uniform(0.2, w - 0.2, (n, 2)),
        radii=rng.uniform(0.03, 0.09, n),
        heights=rng.uniform(0.05, 0.3, n),
        owner=np.where(rng.random(n) < 0.8, np.arange(n), -1),
        seg_a=corners,
        seg_b=np.roll(corners, -1, axis=0),
        seg_height=np.full(4, 0.2),
        bounds=(w, w),
    )


def brute_rings(poses, owner, pos, dirs, max_range, shapes):
    c, s = np.cos(poses[:, 2])[:, None], np.sin(poses[:, 2])[:, None]
    o = np.stack(
        [poses[:, None, 0] + c * pos[:, 0] - s * pos[:, 1], poses[:, None, 1] + s * pos[:, 0] + c * pos[:, 1]], -1
    )
    u = np.stack([c * dirs[:, 0] - s * dirs[:, 1], s * dirs[:, 0] + c * dirs[:, 1]], -1)
    oc = o[:, :, None, :] - shapes.centres[None, None]  # (n, k, K, 2)
    b = np.einsum("nki,nkji->nkj", u, oc)
    cc = np.einsum("nkji,nkji->nkj", oc, oc) - shapes.radii**2
    disc = b * b - cc
    t = -b - np.sqrt(np.maximum(disc, 0))
    t = np.where(cc <= 0, 0.0, np.where((disc >= 0) & (t >= 0), t, np.inf))
    t = np.where(shapes.owner[None, None, :] == owner[:, None, None], np.inf, t)
    best = t.min(axis=2)
    # walls: the square's sides
    for a, e in zip(shapes.seg_a, shapes.seg_b - shapes.seg_a, strict=True):
        ao = a - o
        den = u[..., 0] * e[1] - u[..., 1] * e[0]
        with np.errstate(divide="ignore", invalid="ignore"):
            tw = (ao[..., 0] * e[1] - ao[..., 1] * e[0]) / den
            sw = (ao[..., 0] * u[..., 1] - ao[..., 1] * u[..., 0]) / den
        best = np.minimum(best, np.where((np.abs(den) > 1e-12) & (tw >= 0) & (sw >= 0) & (sw <= 1), tw, np.inf))
    best = np.where(best <= max_range, best, np.inf)
    # a sensor origin outside the walled square is inside a wall: 0
    outside = (o < 0).any(axis=-1) | (o > SIZE).any(axis=-1)
    return np.where(outside, 0.0, best)


@pytest.mark.parametrize("seed, n", [(0, 400), (1, 400), (2, 400), (3, 40)])
def test_rings_match_brute_force(seed, n):
    """On the circle grid (400 circles) and without it (40: every circle tested)."""
    shapes = crowd(seed, n)
    rng = np.random.default_rng(100 + seed)
    robots = np.flatnonzero(shapes.owner >= 0)[:120]
    poses = np.column_stack([shapes.centres[robots], rng.uniform(-np.pi, np.pi, len(robots))])
    angles = np.radians(7.5 + 15 * np.arange(24))
    dirs = np.column_stack([np.cos(angles), np.sin(angles)])
    pos = 0.06 * dirs
    got = cast_rings(poses, robots, pos, dirs, 0.3, shapes.circle_args(), shapes.wall_args())
    want = brute_rings(poses, robots, pos, dirs, 0.3, shapes)
    assert shapes.grid.nx * shapes.grid.ny > 1000 if n == 400 else shapes.grid.nx * shapes.grid.ny == 1
    assert np.isfinite(want).mean() > (0.1 if n == 400 else 0.01)  # dense enough for hits
    np.testing.assert_allclose(got, want, atol=1e-12)


@pytest.mark.parametrize("n", [400, 100])
def test_rings_by_the_walls_match_brute_force(n):
    """Robots along the walls, some with sensors through them (0) and the rest with walls in
    reach, beside robots in the open with nothing near (inf on every ray): with the grid and
    without it."""
    shapes = crowd(7, n)
    rng = np.random.default_rng(7)
    robots = np.flatnonzero(shapes.owner >= 0)[:60]
    # a third 0.02-0.1 m from a wall (the ring's sensors sit 0.06 m out), the rest where they are
    gap = rng.uniform(0.02, 0.1, len(robots))
    side = rng.integers(0, 4, len(robots))
    xy = shapes.centres[robots].copy()
    by_wall = np.arange(len(robots)) % 3 == 0
    xy[by_wall & (side == 0), 0] = gap[by_wall & (side == 0)]
    xy[by_wall & (side == 1), 0] = SIZE - gap[by_wall & (side == 1)]
    xy[by_wall & (side == 2), 1] = gap[by_wall & (side == 2)]
    xy[by_wall & (side == 3), 1] = SIZE - gap[by_wall & (side == 3)]
    shapes.centres[robots] = xy
    poses = np.column_stack([xy, rng.uniform(-np.pi, np.pi, len(robots))])
    angles = np.radians(7.5 + 15 * np.arange(24))
    dirs = np.column_stack([np.cos(angles), np.sin(angles)])
    pos = 0.06 * dirs
    got = cast_rings(poses, robots, pos, dirs, 0.3, shapes.circle_args(), shapes.wall_args())
    want = brute_rings(poses, robots, pos, dirs, 0.3, shapes)
    assert (want == 0).any(axis=1).sum() >= 5  # some rings reach through a wall
    assert np.isinf(want).all(axis=1).sum() >= 5  # and some see nothing at all
    np.testing.assert_allclose(got, want, atol=1e-12)


def brute_hidden(eyes, light, owner, shapes):
    p, q = eyes, np.broadcast_to(light, eyes.shape)
    d = q[:, :2] - p[:, :2]
    length = np.linalg.norm(d, axis=1)
    u = d / length[:, None]
    oc = p[:, None, :2] - shapes.centres[None]
    b = np.einsum("ni,nji->nj", u, oc)
    c = np.einsum("nji,nji->nj", oc, oc) - shapes.radii**2
    disc = b * b - c
    root = np.sqrt(np.maximum(disc, 0))
    t_in = np.clip((-b - root) / length[:, None], 0, 1)
    t_out = np.clip((-b + root) / length[:, None], 0, 1)
    dz = (q[:, 2] - p[:, 2])[:, None]
    z_low = p[:, 2, None] + np.minimum(t_in * dz, t_out * dz)
    hit = (disc > 0) & (t_out > t_in) & (z_low <= shapes.heights[None])
    skip = (shapes.owner[None] == owner[:, None]) | (shapes.owner[None] == -1)
    return (hit & ~skip).any(axis=1)


@pytest.mark.parametrize("seed, n", [(0, 400), (1, 400), (2, 50), (3, 150)])
def test_long_sight_lines_match_brute_force(seed, n):
    """Light across the whole crowd: a robot reads the light exactly where brute force finds
    no circle (other than itself and objects) between its eye and the light; 400 circles walk
    the grid, 150 and 50 (not binned) test each circle near the line."""
    shapes = crowd(seed, n)
    robots = np.flatnonzero(shapes.owner >= 0)
    poses = np.column_stack([shapes.centres[robots], np.zeros(len(robots))])
    light = np.array([[SIZE / 2, 0.05, 0.4]])
    dirs = np.array([[0.0, -1.0]])  # one sensor facing the light's wall
    got = light_readings(poses, 0.1, robots, dirs, light, np.ones(1), shapes.circle_args(), shapes.wall_args())
    eyes = np.column_stack([poses[:, :2], np.full(len(robots), 0.1)])
    hidden = brute_hidden(eyes, light[0], robots, shapes)
    assert (0.2 if n == 400 else 0.02) < hidden.mean() < 0.95  # blocked and clear lines: the test can tell
    np.testing.assert_array_equal(got[:, 0] == 0.0, hidden)


def test_nearest_targets_sorted_within_range():
    shapes = crowd(3)
    rng = np.random.default_rng(7)
    poses = np.column_stack([rng.uniform(1, SIZE - 1, (50, 2)), rng.uniform(-np.pi, np.pi, 50)])
    targets = np.column_stack([shapes.centres, shapes.heights])
    owners = np.arange(len(targets))  # robot i owns target i
    idx, dist, bearing = nearest_targets(poses, 0.2, np.arange(50), 1.0, 5, targets, owners, shapes.wall_args())
    for i in range(50):
        d = np.linalg.norm(targets[:, :2] - poses[i, :2], axis=1)
        d[i] = np.inf  # its own
        want = np.argsort(d, kind="stable")[:5]
        want = want[d[want] <= 1.0]
        assert list(idx[i, : len(want)]) == list(want)
        assert np.all(idx[i, len(want) :] == -1)
        rel = targets[want, :2] - poses[i, :2]
        np.testing.assert_allclose(dist[i, : len(want)], d[want], atol=1e-12)
        np.testing.assert_allclose(
            bearing[i, : len(want)], np.angle(np.exp(1j * (np.arctan2(rel[:, 1], rel[:, 0]) - poses[i, 2]))), atol=1e-12
        )


def test_nearest_targets_behind_walls_match_brute_force():
    """Interior walls hide targets: robots near them and far from them, against a brute force
    over every wall segment (each eye tests only the segments within its range)."""
    rng = np.random.default_rng(11)
    w = SIZE
    boxes = []
    for cx, cy, length in ((3.0, 3.0, 4.0), (8.0, 7.0, 3.0), (6.0, 10.0, 5.0)):
        boxes.append(
            [
                [cx - length / 2, cy - 0.05],
                [cx + length / 2, cy - 0.05],
                [cx + length / 2, cy + 0.05],
                [cx - length / 2, cy + 0.05],
            ]
        )
    corners = [np.array([[0, 0], [w, 0], [w, w], [0, w]], float)] + [np.array(b, float) for b in boxes]
    seg_a = np.vstack(corners)
    seg_b = np.vstack([np.roll(c, -1, axis=0) for c in corners])
    seg_height = np.concatenate([np.full(4, 0.2), np.full(12, 0.1)])
    n = 300
    # robots within 0.6 m of a wall's line, and anywhere
    xy = rng.uniform(0.3, w - 0.3, (n, 2))
    near = np.arange(n) % 2 == 0
    which = rng.integers(0, 3, n)
    for b, (cx, cy, length) in enumerate(((3.0, 3.0, 4.0), (8.0, 7.0, 3.0), (6.0, 10.0, 5.0))):
        rows = near & (which == b)
        xy[rows, 0] = cx + rng.uniform(-length / 2, length / 2, rows.sum())
        xy[rows, 1] = cy + np.where(rng.random(rows.sum()) < 0.5, -1, 1) * rng.uniform(0.1, 0.6, rows.sum())
    poses = np.column_stack([xy, rng.uniform(-np.pi, np.pi, n)])
    targets = np.column_stack([xy, np.full(n, 0.05)])  # LED rings below the interior walls' tops
    owners = np.arange(n)
    shapes = Shapes(np.zeros((0, 2)), np.zeros(0), np.zeros(0), np.zeros(0, int), seg_a, seg_b, seg_height, (w, w))
    eye, k, reach = 0.08, 6, 1.0
    idx, dist, _ = nearest_targets(poses, eye, owners, reach, k, targets, owners, shapes.wall_args())
    hidden_somewhere = 0
    for i in range(n):
        d = np.linalg.norm(targets[:, :2] - xy[i], axis=1)
        d[i] = np.inf
        # sight line eye -> target against every segment: crossing at 0 < t < 1, 0 <= v <= 1, below the top
        p, q = xy[i], targets[:, :2]
        dxy = q - p
        e = seg_b - seg_a
        a = seg_a[None] - p  # (1, S, 2)
        den = dxy[:, None, 0] * e[None, :, 1] - dxy[:, None, 1] * e[None, :, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (a[..., 0] * e[None, :, 1] - a[..., 1] * e[None, :, 0]) / den
            v = (a[..., 0] * dxy[:, None, 1] - a[..., 1] * dxy[:, None, 0]) / den
        z = eye + t * (targets[:, None, 2] - eye)
        blocked = ((np.abs(den) > 1e-12) & (t > 0) & (t < 1) & (v >= 0) & (v <= 1) & (z <= seg_height[None])).any(1)
        hidden_somewhere += int((blocked & (d <= reach)).any())
        d = np.where(blocked, np.inf, d)
        want = np.argsort(d, kind="stable")[:k]
        want = want[d[want] <= reach]
        assert list(idx[i, : len(want)]) == list(want), i
        assert np.all(idx[i, len(want) :] == -1)
        np.testing.assert_allclose(dist[i, : len(want)], d[want], atol=1e-12)
    assert hidden_somewhere >= 50  # the walls do hide targets from many robots
