"""Start poses: robots placed at random in a zone, clear of the walls, the objects and each other."""

from __future__ import annotations

import numpy as np

from swarm_mj.arena import ArenaLayout

#: Free space kept between robots (and objects) when placing them, m.
PLACEMENT_CLEARANCE = 0.02


def sample_poses(
    rng: np.random.Generator,
    layout: ArenaLayout,
    zone_name: str,
    n: int,
    radius: float,
    taken: np.ndarray,
    taken_radius: np.ndarray,
    where: str,
) -> np.ndarray:
    """n poses (x m, y m, yaw rad) in the zone, clear of the walls, of ``taken`` (k, 2) circles of
    ``taken_radius`` (k,) and of each other; ``where`` names the scenario key in errors."""
    zone = layout.zone(zone_name)
    x0, y0, x1, y1 = zone.rect
    w, h = layout.size
    # the whole body inside the zone, and clear of the walls
    lo = np.array([max(x0 + radius, radius + 0.005), max(y0 + radius, radius + 0.005)])
    hi = np.array([min(x1 - radius, w - radius - 0.005), min(y1 - radius, h - radius - 0.005)])
    need = n * np.pi * (radius + PLACEMENT_CLEARANCE / 2) ** 2
    area = np.prod(np.maximum(hi - lo + 2 * radius, 0))
    if np.any(hi <= lo) or need > 0.6 * area:
        raise ValueError(
            f"{where}: {n} robots of radius {radius} m do not fit in zone {zone_name!r} "
            f"({x1 - x0:.2f} x {y1 - y0:.2f} m)"
        )
    for _ in range(RESTARTS):
        out = _place(rng, lo, hi, n, radius, taken, taken_radius)
        if out is not None:
            return out
    raise ValueError(
        f"{where}: could not place {n} robots in zone {zone_name!r} without overlap ({RESTARTS} tries); "
        "use a larger zone or fewer robots"
    )


#: Placements begun again from an empty zone when one jams (random sequential placement can
#: leave no room for the last robots even where a packing exists), before giving up.
RESTARTS = 10


def _place(rng, lo, hi, n, radius, taken, taken_radius) -> np.ndarray | None:
    """One random sequential placement; None if it jams (2000 draws per robot without room)."""
    pts = list(taken)
    radii = list(taken_radius)
    out = []
    attempts = 0
    while len(out) < n:
        attempts += 1
        if attempts > 2000 * n:
            return None
        p = rng.uniform(lo, hi)
        if pts:
            dist = np.linalg.norm(np.asarray(pts) - p, axis=1)
            if np.any(dist < np.asarray(radii) + radius + PLACEMENT_CLEARANCE):
                continue
        pts.append(p)
        radii.append(radius)
        out.append((p[0], p[1], rng.uniform(-np.pi, np.pi)))
    return np.asarray(out)
