"""Arenas: rectangular floors with walls, grey floor zones, lights and object sources.

Coordinates: the arena's lower-left corner is the origin, x runs along the width, y along the
height, z up; metres. A layout is plain data (``ArenaLayout``); ``build_arena`` turns it into a
``mujoco.MjSpec`` to which robots and objects are then attached. Presets reproduce the studies'
arenas (``PRESETS``).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass, field

import mujoco
import numpy as np

from swarm_mj.geometry import floor_grey

#: Name of the arena's camera that looks straight down on the whole arena (videos use it).
OVERHEAD_CAMERA = "overhead"
#: A light's diffuse colour and its bulb's colour when on (RGB); the bulb's grey when off.
LIGHT_DIFFUSE = (0.1, 0.1, 0.08)
BULB_RGB = (1.0, 0.9, 0.2)
BULB_OFF_GREY = 0.15
#: Colour of the walls (RGB in [0, 1]), in renders and recordings.
WALL_RGB = (0.45, 0.3, 0.2)
#: Collision bits shared by every model: 1 floor, 2 bodies (robots, walls, objects).
FLOOR_BIT = 1
BODY_BIT = 2
#: Walls collide as boxes at most this long, m (see ``wall_pieces``).
WALL_PIECE = 1.0


@dataclass(frozen=True)
class Zone:
    """A rectangle of the floor with a grey level (0 black ... 1 white)."""

    name: str
    rect: tuple[float, float, float, float]  # x0, y0, x1, y1
    grey: float

    def contains(self, xy: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """Whether points (n, 2) lie inside the zone shrunk by ``margin``; shape (n,)."""
        x0, y0, x1, y1 = self.rect
        return (
            (xy[..., 0] >= x0 + margin)
            & (xy[..., 0] <= x1 - margin)
            & (xy[..., 1] >= y0 + margin)
            & (xy[..., 1] <= y1 - margin)
        )


@dataclass(frozen=True)
class Light:
    pos: tuple[float, float, float]
    intensity: float = 1.0


@dataclass(frozen=True)
class Source:
    """Objects placed around ``pos``: one at the centre, the rest on a ring of ``spacing``."""

    name: str
    pos: tuple[float, float]
    count: int = 5
    spacing: float = 0.17
    object: str = "footbot_object"

    def object_positions(self) -> np.ndarray:
        """(count, 2) positions of the source's objects, metres."""
        pts = [self.pos]
        ring = self.count - 1
        for i in range(ring):
            a = 2 * np.pi * i / max(ring, 1)
            pts.append((self.pos[0] + self.spacing * np.cos(a), self.pos[1] + self.spacing * np.sin(a)))
        return np.asarray(pts[: self.count], dtype=float)


@dataclass(frozen=True)
class Wall:
    """An interior wall: a box along the segment start -> end."""

    start: tuple[float, float]
    end: tuple[float, float]
    thickness: float = 0.05
    height: float = 0.2

    def corners(self) -> np.ndarray:
        """(4, 2) corners of the wall's footprint, in order round it."""
        a, b = np.asarray(self.start, float), np.asarray(self.end, float)
        d = b - a
        n = np.array([-d[1], d[0]]) / np.linalg.norm(d) * self.thickness / 2
        return np.array([a + n, b + n, b - n, a - n])


@dataclass(frozen=True)
class ArenaLayout:
    """Everything an arena is made of. ``floor_grey`` is the level outside every zone."""

    size: tuple[float, float]
    zones: tuple[Zone, ...] = ()
    lights: tuple[Light, ...] = ()
    sources: tuple[Source, ...] = ()
    walls: tuple[Wall, ...] = ()
    floor_grey: float = 1.0
    wall_height: float = 0.2
    wall_thickness: float = 0.05
    params: dict = field(default_factory=dict)  # the preset's own numbers, for scenarios and reports

    def __post_init__(self) -> None:
        w, h = self.size
        if not (w > 0 and h > 0):
            raise ValueError(f"arena.size = {list(self.size)}: both sides must be > 0 m")
        for z in self.zones:
            x0, y0, x1, y1 = z.rect
            if not (0 <= x0 < x1 <= w and 0 <= y0 < y1 <= h):
                raise ValueError(
                    f"arena zone {z.name!r}: rect = {list(z.rect)} must satisfy 0 <= x0 < x1 <= {w} "
                    f"and 0 <= y0 < y1 <= {h} (inside the {w} x {h} m arena)"
                )
            if not 0.0 <= z.grey <= 1.0:
                raise ValueError(f"arena zone {z.name!r}: grey = {z.grey} must be in [0, 1]")
        for s in self.sources:
            pts = s.object_positions()
            if np.any(pts < 0) or np.any(pts[:, 0] > w) or np.any(pts[:, 1] > h):
                raise ValueError(f"arena source {s.name!r} at {list(s.pos)}: its objects fall outside the arena")
        for i, wall in enumerate(self.walls):
            pts = np.array([wall.start, wall.end])
            if np.any(pts < 0) or np.any(pts[:, 0] > w) or np.any(pts[:, 1] > h) or np.allclose(*pts):
                raise ValueError(
                    f"arena wall {i}: start {list(wall.start)} and end {list(wall.end)} must be distinct "
                    f"points inside the {w} x {h} m arena"
                )
        names = [z.name for z in self.zones]
        if len(set(names)) != len(names):
            raise ValueError(f"arena zones have duplicate names: {names}")

    def zone(self, name: str) -> Zone:
        for z in self.zones:
            if z.name == name:
                return z
        if name == "arena":
            return Zone("arena", (0.0, 0.0, *self.size), self.floor_grey)
        raise KeyError(f"no zone named {name!r}; zones: {', '.join(['arena'] + [z.name for z in self.zones])}")

    def wall_boxes(self) -> list[tuple[str, list[float], list[float], float]]:
        """Every wall as a box: (name, centre (3,), half sizes (3,), yaw rad), m. The four
        boundary walls stand outside the arena's rectangle; interior walls follow their segments."""
        w, h = self.size
        t, wh = self.wall_thickness, self.wall_height
        boxes = [
            ("wall_south", [w / 2, -t / 2, wh / 2], [w / 2 + t, t / 2, wh / 2], 0.0),
            ("wall_north", [w / 2, h + t / 2, wh / 2], [w / 2 + t, t / 2, wh / 2], 0.0),
            ("wall_west", [-t / 2, h / 2, wh / 2], [t / 2, h / 2, wh / 2], 0.0),
            ("wall_east", [w + t / 2, h / 2, wh / 2], [t / 2, h / 2, wh / 2], 0.0),
        ]
        for i, wall in enumerate(self.walls):
            a, b = np.asarray(wall.start, float), np.asarray(wall.end, float)
            d = b - a
            centre = [*(a + b) / 2, wall.height / 2]
            boxes.append(
                (
                    f"wall_{i}",
                    centre,
                    [np.linalg.norm(d) / 2, wall.thickness / 2, wall.height / 2],
                    float(np.arctan2(d[1], d[0])),
                )
            )
        return boxes

    def wall_segments(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Walls as segments for sensing: (S, 2) starts, (S, 2) ends, (S,) heights, m.

        The boundary walls contribute their inner faces, interior walls their four sides.
        """
        w, h = self.size
        corners = [np.array([[0.0, 0.0], [w, 0.0], [w, h], [0.0, h]])]
        heights = [np.full(4, self.wall_height)]
        for wall in self.walls:
            corners.append(wall.corners())
            heights.append(np.full(4, wall.height))
        a = np.vstack(corners)
        b = np.vstack([np.roll(c, -1, axis=0) for c in corners])
        return a, b, np.concatenate(heights)

    def grey_at(self, xy: np.ndarray) -> np.ndarray:
        """Grey level of the floor at points (..., 2): the last zone containing a point wins."""
        flat = np.ascontiguousarray(xy, float).reshape(-1, 2)
        return floor_grey(flat, self._zone_rects, self._zone_greys, float(self.floor_grey)).reshape(xy.shape[:-1])

    @functools.cached_property
    def _zone_rects(self) -> np.ndarray:
        return np.array([z.rect for z in self.zones], float).reshape(-1, 4)

    @functools.cached_property
    def _zone_greys(self) -> np.ndarray:
        return np.array([z.grey for z in self.zones], float)


def wall_pieces(
    boxes: list[tuple[str, list[float], list[float], float]], piece: float = WALL_PIECE
) -> list[tuple[str, list[float], list[float], float]]:
    """Wall boxes (``ArenaLayout.wall_boxes``) cut along their length into equal boxes at most
    ``piece`` m long, named ``<wall>.<k>`` (a wall short enough keeps its name).

    MuJoCo's broad and narrow phases bound a geom by its bounding sphere: a 6-m wall's reaches
    3 m into the arena, so every robot within it went through a convex-convex test against the
    wall every step (the world body holds them all): 70 % of ``mj_collision`` at 1000 robots
    on the fast level. A piece in a static body of its own is paired only with what comes within
    half a metre of it. Contacts are those of the whole wall except at the seams, where a robot
    touching two pieces gets a contact from each.
    """
    out = []
    for name, centre, half, yaw in boxes:
        along = 0 if half[0] >= half[1] else 1  # the box's long horizontal axis
        n = max(1, int(np.ceil(2 * half[along] / piece - 1e-9)))
        angle = yaw + along * np.pi / 2
        axis = np.array([np.cos(angle), np.sin(angle), 0.0])
        size = list(half)
        size[along] = half[along] / n
        for k in range(n):
            offset = (2 * k + 1 - n) * size[along]
            pos = [float(v) for v in np.asarray(centre, float) + offset * axis]
            out.append((name if n == 1 else f"{name}.{k}", pos, list(size), yaw))
    return out


def build_arena(layout: ArenaLayout) -> mujoco.MjSpec:
    """The arena as an MjSpec: floor, zones (visual), walls (collision), lights."""
    w, h = layout.size
    spec = mujoco.MjSpec()
    spec.modelname = "arena"
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    # lighting sums to about 1 on a floor facing up, so grey levels render as themselves
    spec.visual.headlight.ambient = [0.45, 0.45, 0.45]
    spec.visual.headlight.diffuse = [0.3, 0.3, 0.3]
    spec.visual.headlight.specular = [0.0, 0.0, 0.0]
    spec.visual.global_.offwidth = 1920
    spec.visual.global_.offheight = 1920
    wb = spec.worldbody
    g = layout.floor_grey
    wb.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[w / 2 + 1, h / 2 + 1, 0.05],
        pos=[w / 2, h / 2, 0],
        rgba=[g, g, g, 1],
        contype=FLOOR_BIT,
        conaffinity=0,
        group=0,
    )
    # zones and light bulbs only render: in a body of their own (no joint, nothing colliding), so
    # the broadphase does not pair every robot with them through the world body
    decor = wb.add_body(name="decor")
    for i, z in enumerate(layout.zones):
        x0, y0, x1, y1 = z.rect
        decor.add_geom(
            name=f"zone_{z.name}",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[(x1 - x0) / 2, (y1 - y0) / 2, 0.0005],
            pos=[(x0 + x1) / 2, (y0 + y1) / 2, 0.0005 + 1e-5 * i],
            rgba=[z.grey, z.grey, z.grey, 1],
            contype=0,
            conaffinity=0,
            group=2,
        )
    for name, centre, half, yaw in wall_pieces(layout.wall_boxes()):
        wb.add_body(name=name).add_geom(
            name=name,
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=half,
            pos=centre,
            quat=[np.cos(yaw / 2), 0, 0, np.sin(yaw / 2)],
            rgba=[*WALL_RGB, 1],
            contype=BODY_BIT,
            conaffinity=BODY_BIT,
        )
    for i, light in enumerate(layout.lights):
        wb.add_light(
            name=f"light_{i}",
            pos=list(light.pos),
            dir=[0, 0, -1],
            diffuse=list(LIGHT_DIFFUSE),
            specular=[0.0, 0.0, 0.0],
        )
        decor.add_geom(
            name=f"light_{i}_bulb",
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=[0.02],
            pos=list(light.pos),
            rgba=[*BULB_RGB, 1],
            contype=0,
            conaffinity=0,
            group=2,
        )
    wb.add_light(
        name="sun",
        pos=[w / 2, h / 2, 5],
        dir=[0, 0, -1],
        type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
        diffuse=[0.25, 0.25, 0.25],
        specular=[0.0, 0.0, 0.0],
    )
    # Overhead camera framing the whole arena in a 4:3 frame (fovy 45 deg; the renderer refits it
    # to its frame's aspect)
    height = 0.5 * max(h, w * 3 / 4) / np.tan(np.radians(22.5)) * 1.06
    wb.add_camera(name=OVERHEAD_CAMERA, pos=[w / 2, h / 2, height], quat=[1, 0, 0, 0], fovy=45)
    return spec


def show_zones(model: mujoco.MjModel, data: mujoco.MjData, layout: ArenaLayout) -> None:
    """Move and recolour the compiled model's zone geoms to ``layout``'s zones (same names).

    The zones' body never moves, so MuJoCo does not recompute its geoms' world positions: they
    are written here too (renders read them)."""
    for z in layout.zones:
        gid = model.geom(f"zone_{z.name}").id
        x0, y0, x1, y1 = z.rect
        model.geom_size[gid, :2] = [(x1 - x0) / 2, (y1 - y0) / 2]
        model.geom_pos[gid, :2] = [(x0 + x1) / 2, (y0 + y1) / 2]
        model.geom_rgba[gid, :3] = z.grey
        body = model.geom_bodyid[gid]
        data.geom_xpos[gid] = data.xpos[body] + data.xmat[body].reshape(3, 3) @ model.geom_pos[gid]


def show_light(model: mujoco.MjModel, index: int, on: bool) -> None:
    """Switch the compiled model's light ``index`` and its bulb on or off (renders)."""
    model.light_diffuse[model.light(f"light_{index}").id] = LIGHT_DIFFUSE if on else 0.0
    model.geom_rgba[model.geom(f"light_{index}_bulb").id, :3] = BULB_RGB if on else BULB_OFF_GREY


# --- presets -----------------------------------------------------------------------------------

#: Grey levels of the Brutschy 2012 arena (the paper names colours, not levels: assumed).
BRUTSCHY_GREY = {"source": 0.5, "nest": 0.5, "interface": 0.0, "harvest": 1.0, "store": 0.75}


def brutschy2012(
    harvest_length: float, width: float = 4.5, height: float = 2.0, strip: float = 0.3, iface: float = 0.5
) -> ArenaLayout:
    """Brutschy 2012 simulation arena: source strip at x = 0, nest strip at x = width.

    The task interface (``iface`` = 0.5 m, black) is centred on the border between the harvest side
    (``harvest_length`` from the source wall) and the store side; source and nest are grey strips
    (``strip`` = 0.3 m) at the two ends; the harvest area is white, the store area light grey; a light by
    the nest wall, 0.4 m high, marks the nest (its position is not given: assumed). Zones do not
    overlap: "harvest" and "store" are the areas between the strips and the interface.
    """
    ix = harvest_length
    if not strip + iface / 2 <= ix <= width - strip - iface / 2:
        raise ValueError(f"harvest_length = {harvest_length}: must leave room for the source, nest and interface")
    zones = (
        Zone("source", (0.0, 0.0, strip, height), BRUTSCHY_GREY["source"]),
        Zone("harvest", (strip, 0.0, ix - iface / 2, height), BRUTSCHY_GREY["harvest"]),
        Zone("interface", (ix - iface / 2, 0.0, ix + iface / 2, height), BRUTSCHY_GREY["interface"]),
        Zone("store", (ix + iface / 2, 0.0, width - strip, height), BRUTSCHY_GREY["store"]),
        Zone("nest", (width - strip, 0.0, width, height), BRUTSCHY_GREY["nest"]),
    )
    store_length = width - harvest_length
    return ArenaLayout(
        size=(width, height),
        zones=zones,
        lights=(Light((width - 0.05, height / 2, 0.4), 1.0),),
        floor_grey=1.0,
        wall_height=0.1,
        params={"arena_ratio": store_length / width, "harvest_length": harvest_length, "store_length": store_length},
    )


#: Pini 2013 arena sizes: W (x, along the nest wall) by L (y, from the nest towards the source).
PINI_SIZES = {"pini2013": (6.7, 4.5), "pini2013-small": (4.5, 4.5), "pini2013-huge": (6.7, 10.0)}


def pini2013(size: tuple[float, float], source_distance: float = 4.0) -> ArenaLayout:
    """Pini 2013 arena: a 1.4 x 0.45 m black nest by the south wall, three lights behind it, a
    source of 5 objects (one centre, four at 0.17 m) ``source_distance`` (D) from the nest centre."""
    w, h = size
    nest = Zone("nest", (w / 2 - 0.7, 0.0, w / 2 + 0.7, 0.45), 0.0)
    src_y = 0.225 + source_distance
    if src_y + 0.17 + 0.1 > h:
        raise ValueError(
            f"arena.source_distance = {source_distance}: the source must lie inside the {w} x {h} m arena "
            f"(at most {h - 0.27 - 0.225:.2f} m)"
        )
    return ArenaLayout(
        size=(w, h),
        zones=(nest,),
        lights=tuple(Light((w / 2 + dx, 0.02, 0.4), 1.0) for dx in (-0.5, 0.0, 0.5)),
        sources=(Source("source", (w / 2, src_y), 5, 0.17, "footbot_object"),),
        floor_grey=0.8,
        params={"source_distance": source_distance},
    )


#: Preset name -> builder taking the preset's keyword parameters.
PRESETS: dict[str, Callable[..., ArenaLayout]] = {
    "brutschy2012-symmetric": lambda: brutschy2012(2.25),
    "brutschy2012-asymmetric": lambda: brutschy2012(1.5),
    "brutschy2012-asymmetric-mirrored": lambda: brutschy2012(3.0),
    # Sect. 6, the real robots' arena: 2.95 x 1.25 m, source, nest and interface 0.4 m wide; the
    # interface's position is not given (assumed: centred)
    "brutschy2012-real": lambda: brutschy2012(1.475, 2.95, 1.25, strip=0.4, iface=0.4),
    **{
        name: (lambda size=size, source_distance=4.0: pini2013(size, source_distance))
        for name, size in PINI_SIZES.items()
    },
}
