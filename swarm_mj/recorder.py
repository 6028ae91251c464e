"""Rerun recordings. This module owns the entity-path tree:

    world/arena/floor, world/arena/walls     static geometry from the layout (interior walls
    world/arena/lights, world/arena/sources/<source>   included), logged once
    world/arena/zones/<zone>                 floor zones, at t = 0 and wherever they move
    world/robots                             every robot as one batch: its collision hull (a
                                             cylinder sized from its model, static), placed per
                                             sample; colour and label ("name: state") sent at
                                             the samples where a state changes; instance i is
                                             global robot i
    world/robots/heading                     an arrow on each hull along the robot's heading
    world/robots/<robot>/senses/<sense>      readings, with --record-senses
    world/trails                             per sample, each robot's step since the last sample
                                             (a 2-point strip); the blueprint shows the last
                                             TRAIL_SAMPLES samples of it, so each robot trails a
                                             line through its last TRAIL_SAMPLES positions
    world/objects                            object positions per sample
    world/odometry                           where each robot's odometry puts it, per sample
                                             (labelled with the robot's name, static)
    world/odometry_error                     a line from each robot to that estimate, per sample
    metrics/<name>                           the scenario's metrics, per sample
    events                                   grip, drop, transfer, task switch ... as a text log
    video                                    the rendered MP4, with --video

Samples are buffered and sent in batches with ``send_columns`` on the ``sim_time`` timeline: a
flush sends each entity once, whatever the number of robots (one entity per robot cost a send per
robot and flush, a third of a 1000-robot run's wall time, and slows the viewer).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pyarrow as pa
import rerun as rr
import rerun.blueprint as rrb
from rerun.encodings import Vec3DBatch

from swarm_mj.arena import WALL_RGB
from swarm_mj.world import World

TIMELINE = "sim_time"
#: Positions in a robot's trail (the viewer's visible time range on ``world/trails``).
TRAIL_SAMPLES = 30
FLUSH_SAMPLES = 200
#: Wall seconds between flushes to disk at the most (``--record-flush``).
FLUSH_SECONDS = 10.0

#: Colour of the odometry estimates and their error lines, RGB.
ODOMETRY_RGB = np.array([230, 60, 160], dtype=np.uint8)

#: Colours of controller states (by state index), RGBA.
PALETTE = np.array(
    [
        [31, 119, 180, 255],
        [255, 127, 14, 255],
        [44, 160, 44, 255],
        [214, 39, 40, 255],
        [148, 103, 189, 255],
        [140, 86, 75, 255],
        [227, 119, 194, 255],
        [127, 127, 127, 255],
        [188, 189, 34, 255],
        [23, 190, 207, 255],
    ],
    dtype=np.uint8,
)


def robot_path(name: str) -> str:
    return f"world/robots/{name}"


def _strips(points: np.ndarray) -> pa.Array:
    """(..., L, 3) points -> one line strip of L points per leading index, as Rerun's arrow type
    (its own converter loops in Python per strip)."""
    flat = np.ascontiguousarray(points, np.float32).reshape(-1, 3)
    L = points.shape[-2]
    k = len(flat) // L
    values = Vec3DBatch(flat).as_arrow_array()
    dtype = rr.components.LineStrip3DBatch._ARROW_DATATYPE
    return pa.ListArray.from_arrays(pa.array(np.arange(0, k * L + 1, L, dtype=np.int32)), values, type=dtype)


def blueprint(with_video: bool, sample_period: float) -> rrb.Blueprint:
    """The viewer's layout: the arena in 3D (``world/trails`` shown over the last TRAIL_SAMPLES
    samples, ``sample_period`` s apart, so its steps join into trails), metrics, events, video."""
    trail = rrb.VisibleTimeRanges(
        rrb.VisibleTimeRange(
            TIMELINE,
            # half a sample short of TRAIL_SAMPLES - 1 steps back: exactly TRAIL_SAMPLES - 1 steps
            start=rrb.TimeRangeBoundary.cursor_relative(seconds=-(TRAIL_SAMPLES - 1.5) * sample_period),
            end=rrb.TimeRangeBoundary.cursor_relative(),
        )
    )
    arena = rrb.Spatial3DView(origin="world", name="arena", overrides={"/world/trails": trail})
    side = [rrb.TimeSeriesView(origin="metrics", name="metrics"), rrb.TextLogView(origin="events", name="events")]
    if with_video:
        side.append(rrb.Spatial2DView(origin="video", name="video"))
    return rrb.Blueprint(
        rrb.Horizontal(arena, rrb.Vertical(*side), column_shares=[3, 2]),
        collapse_panels=True,
    )


class Recorder:
    """Writes one run's recording to ``path``.

    Args:
        world: the world being run (its static geometry is logged at once).
        path: the .rrd file (written as the run goes: the samples are sent every FLUSH_SAMPLES
            samples, and waited for on disk every ``flush_seconds`` of wall time).
        senses: also record each robot's sensor readings.
    """

    def __init__(
        self,
        world: World,
        path: Path,
        senses: bool = False,
        with_video: bool = False,
        flush_seconds: float = FLUSH_SECONDS,
    ):
        self.world = world
        self.flush_seconds = flush_seconds
        self._flushed_at = time.monotonic()
        self.senses = senses
        self.rec = rr.RecordingStream("swarm_mj", recording_id=f"seed-{world.seed}")
        self.rec.save(str(path))
        self.rec.send_blueprint(blueprint(with_video, world.config.run.sample_period))
        self.names = [n for g in world.groups for n in g.names]
        self._t: list[float] = []
        self._poses: list[np.ndarray] = []
        self._states: list[np.ndarray] = []
        self._objects: list[np.ndarray] = []
        self._odometry: list[np.ndarray] = []
        self._metrics: list[dict[str, float]] = []
        self._senses: list[dict[str, np.ndarray]] = []
        self._senses_t: list[float] = []
        self._last_xy: np.ndarray | None = None  # (N, 2) positions at the last sample sent, for trails
        self._last_state: np.ndarray | None = None  # (N,) states last sent
        self._layouts_sent = 0  # entries of world.layout_changes already logged
        self.events_sent = 0
        self._log_static()

    # --- static ------------------------------------------------------------------------------

    def _log_static(self) -> None:
        rec, lay = self.rec, self.world.layout
        w, h = lay.size
        g = lay.floor_grey
        rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        rec.log(
            "world/arena/floor",
            rr.Boxes3D(
                centers=[[w / 2, h / 2, -0.001]],
                half_sizes=[[w / 2, h / 2, 0.001]],
                colors=[[int(255 * g)] * 3],
                fill_mode="solid",
            ),
            static=True,
        )
        walls = lay.wall_boxes()
        rec.log(
            "world/arena/walls",
            rr.Boxes3D(
                centers=[c for _, c, _, _ in walls],
                half_sizes=[hs for _, _, hs, _ in walls],
                rotation_axis_angles=[rr.RotationAxisAngle(axis=[0, 0, 1], radians=yaw) for *_, yaw in walls],
                colors=[[int(255 * c) for c in WALL_RGB]],
                labels=[name for name, *_ in walls],
                show_labels=False,
                fill_mode="solid",
            ),
            static=True,
        )
        if lay.lights:
            rec.log(
                "world/arena/lights",
                rr.Points3D(
                    [lt.pos for lt in lay.lights],
                    radii=0.03,
                    colors=[[255, 230, 50]],
                    labels=["light"] * len(lay.lights),
                ),
                static=True,
            )
        for s in lay.sources:
            pts = s.object_positions()
            rec.log(
                f"world/arena/sources/{s.name}",
                rr.Points3D(np.column_stack([pts, np.zeros(len(pts))]), radii=0.01, colors=[[0, 200, 0]]),
                static=True,
            )
        radius = np.concatenate([np.full(g.n, g.rtype.body_radius) for g in self.world.groups])
        bottom, top = (np.concatenate([np.full(g.n, g.rtype.hull[k]) for g in self.world.groups]) for k in (0, 1))
        self._hull_mid, self._hull_top, self._radius = (bottom + top) / 2, top, radius
        rec.log("world/robots", rr.Cylinders3D(lengths=top - bottom, radii=radius, fill_mode="solid"), static=True)
        rec.log("world/robots/heading", rr.Arrows3D.from_fields(colors=[[20, 20, 20]]), static=True)
        # the robots' names on their odometry estimates (shown on hover: follow one robot's estimate)
        # (colours and radii here too: one value, every instance's, instead of N copies per sample)
        rec.log(
            "world/odometry",
            rr.Points3D.from_fields(labels=self.names, show_labels=False, radii=0.02, colors=[ODOMETRY_RGB]),
            static=True,
        )
        rec.log("world/odometry_error", rr.LineStrips3D.from_fields(colors=[ODOMETRY_RGB]), static=True)
        self._log_zones(0.0, lay)

    def _log_zones(self, t: float, layout) -> None:
        """The floor zones at simulated time ``t`` (on the timeline: a zone may move during a run)."""
        for z in layout.zones:
            x0, y0, x1, y1 = z.rect
            grey = int(255 * z.grey)
            self.rec.send_columns(
                f"world/arena/zones/{z.name}",
                indexes=[rr.TimeColumn(TIMELINE, duration=[t])],
                columns=rr.Boxes3D.columns(
                    centers=[[(x0 + x1) / 2, (y0 + y1) / 2, 0.0]],
                    half_sizes=[[(x1 - x0) / 2, (y1 - y0) / 2, 0.0005]],
                    colors=[[grey, grey, grey]],
                    fill_mode=["solid"],
                    labels=[z.name],
                ),
            )

    # --- per sample --------------------------------------------------------------------------

    def sample(
        self,
        t: float,
        poses: np.ndarray,
        states: np.ndarray,
        metrics: dict[str, float],
        senses: dict[str, dict[str, np.ndarray]] | None = None,
    ) -> None:
        """Buffer one sample; ``poses`` (N, 3), ``states`` (N,) int state indices, ``senses``
        {group label: {sense: (n, ...) readings}}."""
        self._t.append(t)
        self._poses.append(poses.copy())
        self._states.append(states.copy())
        self._objects.append(self.world.object_positions())
        self._odometry.append(self.world.odometry_estimates())
        self._metrics.append(dict(metrics))
        if self.senses and senses:  # the readings the controllers last acted on (none before the first tick)
            self._senses_t.append(t)
            self._senses.append({(g, k): np.asarray(v, float).copy() for g, s in senses.items() for k, v in s.items()})
        if time.monotonic() - self._flushed_at >= self.flush_seconds:
            self.flush()
        elif len(self._t) >= FLUSH_SAMPLES:
            self.flush(to_disk=False)

    def events(self, events: list[dict]) -> None:
        """Send events (dicts with t, robot, kind, detail) to the text log; ``events_sent`` counts
        every event sent so far."""
        self.events_sent += len(events)
        if not events:
            return
        times = np.array([e["t"] for e in events])
        text = [f"{e['robot']}: {e['kind']}" + (f" ({e['detail']})" if e.get("detail") else "") for e in events]
        self.rec.send_columns(
            "events",
            indexes=[rr.TimeColumn(TIMELINE, duration=times)],
            columns=rr.TextLog.columns(text=text, level=["INFO"] * len(text)),
        )

    def flush(self, to_disk: bool = True) -> None:
        """Send the buffered samples; ``to_disk``: and wait until the file holds them (the stream
        writes in the background either way: a flush every ``flush_seconds`` bounds what a killed
        run's recording loses)."""
        for t, layout in self.world.layout_changes[self._layouts_sent :]:
            self._log_zones(t, layout)
        self._layouts_sent = len(self.world.layout_changes)
        if not self._t:
            return
        rec = self.rec
        times = np.asarray(self._t)
        idx = [rr.TimeColumn(TIMELINE, duration=times)]
        poses = np.stack(self._poses)  # (T, N, 3)
        states = np.stack(self._states)  # (T, N)
        T, N = len(times), len(self.names)
        # trails: per sample each robot's step from its position at the sample before (the first
        # sample's a point); the blueprint's time range joins the last TRAIL_SAMPLES - 1 steps
        xy = poses[:, :, :2]
        prev = np.concatenate([(xy[:1] if self._last_xy is None else self._last_xy[None]), xy[:-1]])
        steps = np.stack([prev, xy], axis=2)  # (T, N, 2, 2)
        steps = np.concatenate([steps, np.full((T, N, 2, 1), 0.005)], axis=3)
        rec.send_columns(
            "world/trails",
            indexes=idx,
            columns=rr.LineStrips3D.columns(strips=_strips(steps)).partition([N] * T),
        )
        self._last_xy = xy[-1].copy()
        # every robot's hull at each sample; colours and labels at the samples where a state changes
        yaw = poses[:, :, 2].reshape(-1)
        centres = np.column_stack([poses[:, :, :2].reshape(-1, 2), np.tile(self._hull_mid, T)])
        quats = np.column_stack([np.zeros((T * N, 2)), np.sin(yaw / 2), np.cos(yaw / 2)])  # xyzw
        rec.send_columns(
            "world/robots",
            indexes=idx,
            columns=rr.Cylinders3D.columns(centers=centres, quaternions=quats).partition([N] * T),
        )
        reach = 1.3 * np.tile(self._radius, T)
        rec.send_columns(
            "world/robots/heading",
            indexes=idx,
            columns=rr.Arrows3D.columns(
                origins=np.column_stack([centres[:, :2], np.tile(self._hull_top, T)]),
                vectors=np.column_stack([reach * np.cos(yaw), reach * np.sin(yaw), np.zeros(T * N)]),
            ).partition([N] * T),
        )
        before = states[:1] + 1 if self._last_state is None else self._last_state[None]
        rows = np.flatnonzero((np.diff(np.concatenate([before, states]), axis=0) != 0).any(axis=1))
        if len(rows):
            st = states[rows]  # (R, N)
            rec.send_columns(
                "world/robots",
                indexes=[rr.TimeColumn(TIMELINE, duration=times[rows])],
                columns=rr.Cylinders3D.columns(
                    colors=PALETTE[st.reshape(-1) % len(PALETTE)],
                    labels=(np.array(self.names, dtype=object) + ": " + self.world.state_text(st)).ravel().tolist(),
                ).partition([N] * len(rows)),
            )
        self._last_state = states[-1].copy()
        objs = np.stack(self._objects)  # (T, M, 3)
        if objs.shape[1]:
            rec.send_columns(
                "world/objects",
                indexes=idx,
                columns=rr.Points3D.columns(positions=objs.reshape(-1, 3)).partition([objs.shape[1]] * T),
            )
        odo = np.stack(self._odometry)[:, :, :2]  # (T, N, 2)
        odo3 = np.concatenate([odo, np.full((T, N, 1), 0.01)], axis=2)
        rec.send_columns(
            "world/odometry",
            indexes=idx,
            columns=rr.Points3D.columns(positions=odo3.reshape(-1, 3)).partition([N] * T),
        )
        true3 = np.concatenate([poses[:, :, :2], np.full((T, N, 1), 0.01)], axis=2)
        rec.send_columns(
            "world/odometry_error",
            indexes=idx,
            columns=rr.LineStrips3D.columns(strips=_strips(np.stack([true3, odo3], axis=2))).partition([N] * T),
        )
        for key in sorted({k for m in self._metrics for k in m}):
            vals = np.array([m.get(key, np.nan) for m in self._metrics], dtype=float)
            rec.send_columns(f"metrics/{key}", indexes=idx, columns=rr.Scalars.columns(scalars=vals))
        if self._senses:
            labels = {g.label: g for g in self.world.groups}
            s_idx = [rr.TimeColumn(TIMELINE, duration=np.asarray(self._senses_t))]
            S = len(self._senses_t)
            for label, key in self._senses[0]:
                arr = np.stack([s[(label, key)] for s in self._senses])  # (S, n, ...)
                for j, name in enumerate(labels[label].names):
                    vals = arr[:, j].reshape(S, -1)
                    rec.send_columns(
                        f"{robot_path(name)}/senses/{key}",
                        indexes=s_idx,
                        columns=rr.Scalars.columns(scalars=vals.reshape(-1)).partition([vals.shape[1]] * S),
                    )
        self._t, self._poses, self._states, self._objects, self._metrics = [], [], [], [], []
        self._odometry = []
        self._senses, self._senses_t = [], []
        if to_disk:
            rec.flush()  # on disk: a killed run's recording is readable up to here
            self._flushed_at = time.monotonic()

    def video(self, path: Path, frame_times: list[float]) -> None:
        """Log the MP4 as a video asset, its frames placed on the sim_time timeline."""
        asset = rr.AssetVideo(path=str(path))
        self.rec.log("video", asset, static=True)
        stamps = asset.read_frame_timestamps_nanos()
        n = min(len(stamps), len(frame_times))
        self.rec.send_columns(
            "video",
            indexes=[rr.TimeColumn(TIMELINE, duration=np.asarray(frame_times[:n]))],
            columns=rr.VideoFrameReference.columns_nanos(stamps[:n]),
        )

    def close(self) -> None:
        self.flush()
        self.rec.flush()
        self.rec.disconnect()
