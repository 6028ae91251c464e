"""One run of a scenario, from a validated config to its output folder.

Outputs are written into a hidden folder beside the target and moved into place only when the
run has finished: an interrupted or failed run leaves nothing behind, and ``--force`` replaces
an earlier result only with a complete one.
"""

from __future__ import annotations

import glob
import json
import os
import shutil
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import TypeVar

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
from tqdm import tqdm

from swarm_mj import mujoco_log
from swarm_mj.config import Config
from swarm_mj.outlock import output_lock
from swarm_mj.physics_check import PhysicsError, check_bodies
from swarm_mj.sensors import last_readings
from swarm_mj.world import World

T = TypeVar("T")


class OutputExists(ValueError):
    """The output folder exists and is not empty (and --force was not given)."""


class RunFailed(RuntimeError):
    """The physics failed during the run; its outputs up to the last good sample are written,
    with ``status = "failed"`` and the reason in summary.json."""


@dataclass
class RunOptions:
    """How to run and what to write besides summary, metrics and trajectories."""

    out: Path
    record: bool = False
    record_senses: bool = False
    record_flush: float = 10.0
    video: bool = False
    video_fps: float = 5.0
    video_size: tuple[int, int] = (640, 480)
    video_window: tuple[float, float] | None = None
    video_follow: str | None = None
    video_ortho: bool = False
    force: bool = False
    quiet: bool = False


def package_versions() -> dict[str, str]:
    out = {}
    for name in ("swarm-mj", "mujoco", "numpy", "rerun-sdk", "pyarrow", "pandas", "mediapy"):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    out["python"] = sys.version.split()[0]
    return out


def check_output_dir(out: Path, force: bool) -> None:
    if out.exists() and (not out.is_dir() or any(out.iterdir())) and not force:
        raise OutputExists(f"output folder {out} exists and is not empty (use --force to replace it)")


def sample_stages(world: World, take: Callable[[dict[str, float]], T]) -> T:
    """One sample: the bodies' check, the scenario's metrics, then ``take(metrics)`` (what the
    run writes). With ``world.timer`` set each stage is charged to its own phase: "checks",
    "scenario" and "recording" (`swarm-mj bench`'s columns)."""
    clock = time.perf_counter
    t0 = clock()
    check_bodies(world)
    t1 = clock()
    metrics = world.scenario.metrics(world)
    t2 = clock()
    out = take(metrics)
    timer = world.timer
    if timer is not None:
        for name, seconds in (("checks", t1 - t0), ("scenario", t2 - t1), ("recording", clock() - t2)):
            timer[name] = timer.get(name, 0.0) + seconds
    return out


class Sampler:
    """Collects, every sample period, the scenario's metrics and every robot's pose.

    Held in memory, or, given ``trajectories_path`` and ``metrics_path``, written as the run
    goes: a Parquet row group and a CSV append every ``chunk`` samples, so that a long run's
    memory stays flat (``close`` writes the rest).
    """

    def __init__(
        self, world: World, trajectories_path: Path | None = None, metrics_path: Path | None = None, chunk: int = 1000
    ):
        self.world = world
        self.names = [n for g in world.groups for n in g.names]
        self.trajectories_path, self.metrics_path, self.chunk = trajectories_path, metrics_path, chunk
        self._writer: pq.ParquetWriter | None = None
        self._csv_header = True
        self.samples = 0
        self.last_metrics: dict[str, float] = {}
        self._clear()

    def _clear(self) -> None:
        self.t: list[float] = []
        self.metrics: list[dict[str, float]] = []
        self.poses: list[np.ndarray] = []
        self.odometry: list[np.ndarray] = []
        self.states: list[np.ndarray] = []
        self.carrying: list[np.ndarray] = []

    def sample(self, metrics: dict[str, float]) -> tuple[np.ndarray, np.ndarray, dict[str, float]]:
        """Take a sample now, with ``metrics`` the scenario's (``sample_stages`` computes them)."""
        w = self.world
        poses = w.poses()
        states = np.concatenate([g.controller.state for g in w.groups]).astype(int)
        self.t.append(w.time)
        self.metrics.append(metrics)
        self.poses.append(poses)
        self.odometry.append(np.vstack([g.actuators.odometry for g in w.groups]))
        self.states.append(states)
        self.carrying.append(np.asarray(w.scenario.holding(w), bool))
        self.samples += 1
        self.last_metrics = metrics
        if self.trajectories_path is not None and len(self.t) >= self.chunk:
            self.flush()
        return poses, states, metrics

    def flush(self) -> None:
        """Write the samples held so far to the files (streaming mode) and forget them."""
        if not self.t or self.trajectories_path is None:
            return
        table = self.trajectories()
        if self._writer is None:
            # dictionary pages for the dictionary columns only: trying them on the float columns
            # (pyarrow's default) took 3 of a 100-robot chunk's 4 ms and a fifth of the file
            dictionary = [f.name for f in table.schema if pa.types.is_dictionary(f.type)]
            self._writer = pq.ParquetWriter(self.trajectories_path, table.schema, use_dictionary=dictionary)
        self._writer.write_table(table)
        self.metrics_frame().to_csv(self.metrics_path, index=False, mode="w" if self._csv_header else "a",
                                    header=self._csv_header)  # fmt: skip
        self._csv_header = False
        self._clear()

    def close(self) -> None:
        """Write what is left (streaming mode)."""
        self.flush()
        if self._writer is not None:
            self._writer.close()
            self._writer = None

    def metrics_frame(self) -> pd.DataFrame:
        """The metrics held in memory (all of them, unless streaming)."""
        df = pd.DataFrame(self.metrics)
        df.insert(0, "t", np.round(self.t, 9))
        return df

    def trajectories(self) -> pa.Table:
        """The trajectories held in memory (all of them, unless streaming)."""
        T, N = len(self.t), len(self.names)
        poses, odom = np.stack(self.poses), np.stack(self.odometry)
        # dictionary columns built directly (as dictionary_encode builds them: values in order of
        # first appearance, int32 indices); converting T x N strings cost more than the rest
        codes, states = pd.factorize(self.world.state_text(np.stack(self.states)).ravel())
        return pa.table(
            {
                "t": np.repeat(np.round(self.t, 9), N),
                "robot": pa.DictionaryArray.from_arrays(
                    np.tile(np.arange(N, dtype=np.int32), T), pa.array(self.names, pa.string())
                ),
                "x": poses[:, :, 0].ravel(),
                "y": poses[:, :, 1].ravel(),
                "yaw": poses[:, :, 2].ravel(),
                "odom_x": odom[:, :, 0].ravel(),
                "odom_y": odom[:, :, 1].ravel(),
                "odom_yaw": odom[:, :, 2].ravel(),
                "state": pa.DictionaryArray.from_arrays(codes.astype(np.int32), pa.array(states, pa.string())),
                "carrying": np.stack(self.carrying).ravel(),
            }
        )


def simulate(
    world: World,
    sampler: Sampler,
    on_sample: Callable[[np.ndarray, np.ndarray, dict[str, float]], None] | None = None,
    on_tick: Callable[[float], None] | None = None,
    duration: float | None = None,
) -> None:
    """Run ``world`` for ``duration`` simulated seconds (default: the scenario's) from where it
    is, sampling every sample period, at the start and at the end. A ``PhysicsError`` (MuJoCo's
    warnings, non-finite state after a tick; a body where it cannot be at a sample) ends it: what
    was sampled before is all good.

    The one control loop of ``swarm-mj run``, ``sweep`` and ``bench``. With ``world.timer`` set,
    each sample's stages are timed as ``sample_stages`` says (``on_sample`` as "recording").

    Args:
        on_sample: called with (poses, states, metrics) after each sample.
        on_tick: called with the simulated time after each tick (and once at the start).
    """
    run_cfg = world.config.run
    ticks = round((run_cfg.duration if duration is None else duration) / run_cfg.control_period)
    per_sample = round(run_cfg.sample_period / run_cfg.control_period)

    def take(metrics: dict[str, float]) -> None:
        values = sampler.sample(metrics)
        if on_sample is not None:
            on_sample(*values)

    def take_sample() -> None:
        sample_stages(world, take)

    take_sample()
    if on_tick is not None:
        on_tick(world.time)
    for k in range(1, ticks + 1):
        world.tick()
        if on_tick is not None:
            on_tick(world.time)
        finished = world.scenario.is_finished(world)
        if k % per_sample == 0 or k == ticks or finished:
            take_sample()
        if finished:
            break


def summarize(
    config: Config, world: World, wall: float, mujoco_messages: list[str], failure: str = "", last_metrics=None
) -> dict:
    """The run's summary.json content; after a ``failure`` the final state is not to be trusted,
    and ``metrics`` are the last good sample's."""
    return {
        "scenario": config.model_dump(mode="json"),
        "seed": world.seed,
        "versions": package_versions(),
        "robots": world.n_robots,
        "sim_seconds": world.time,
        "wall_seconds": wall,
        "real_time_factor": world.time / wall if wall > 0 else float("inf"),
        "physics_steps": world.physics_steps,
        "status": "failed" if failure else "ok",
        "error": failure,
        "mujoco_messages": mujoco_messages,
        "metrics": last_metrics if failure else world.scenario.final_metrics(world),
    }


def run(config: Config, opts: RunOptions) -> dict:
    """Run ``config`` and write its outputs to ``opts.out``; returns the summary."""
    out = Path(opts.out)
    with output_lock(out), mujoco_log.collect() as messages:
        check_output_dir(out, opts.force)
        world = World(config)  # configuration errors surface before anything is written
        out.parent.mkdir(parents=True, exist_ok=True)
        _remove_stale_scratch(out)
        tmp = scratch_dir(out, os.getpid())
        shutil.rmtree(tmp, ignore_errors=True)
        tmp.mkdir()
        try:
            summary = _run_into(world, opts, tmp, messages)
            if out.exists():
                shutil.rmtree(out) if out.is_dir() else out.unlink()
            os.replace(tmp, out)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
    if summary["status"] != "ok":
        raise RunFailed(f"{summary['error']} (outputs up to the last good sample in {out})")
    return summary


def scratch_dir(out: Path, pid: int) -> Path:
    """Where process ``pid`` writes the outputs of ``out`` until the run is complete."""
    return out.parent / f".{out.name}.partial-{pid}"


def _remove_stale_scratch(out: Path) -> None:
    """Remove the scratch folders of earlier runs on ``out`` that were killed (we hold its lock,
    so no live run writes there), and say so on stderr."""
    for path in sorted(out.parent.glob(f".{glob.escape(out.name)}.partial-*")):
        shutil.rmtree(path, ignore_errors=True)
        print(f"swarm-mj run: removed {path}, left by an earlier run on {out} that was killed", file=sys.stderr)


def _run_into(world: World, opts: RunOptions, tmp: Path, messages: list[str]) -> dict:
    """Simulate ``world`` and write every output into the folder ``tmp``; the summary."""
    # the renderer's and Rerun's imports stay out of the run's wall time, like every other import
    if opts.video:
        from swarm_mj.render import VideoWriter
    if opts.record:
        from swarm_mj.recorder import Recorder
    recorder = video = None
    t0 = time.perf_counter()
    try:
        if opts.video:
            video = VideoWriter(
                world,
                tmp / "video.mp4",
                opts.video_fps,
                opts.video_size,
                opts.video_window,
                opts.video_follow,
                opts.video_ortho,
            )
        if opts.record:
            recorder = Recorder(
                world, tmp / "recording.rrd", opts.record_senses, with_video=opts.video, flush_seconds=opts.record_flush
            )
        sampler = Sampler(world, tmp / "trajectories.parquet", tmp / "metrics.csv")
        with _progress(world, opts.quiet, t0) as show:

            def on_sample(poses: np.ndarray, states: np.ndarray, metrics: dict[str, float]) -> None:
                if recorder is not None:
                    recorder.sample(world.time, poses, states, metrics, last_readings(world.groups))
                    recorder.events(world.events[recorder.events_sent :])
                show()

            try:
                simulate(world, sampler, on_sample, None if video is None else video.capture)
                failure = ""
            except PhysicsError as exc:
                failure = str(exc)
        sampler.close()
        pd.DataFrame(world.events, columns=["t", "robot", "kind", "detail"]).to_csv(tmp / "events.csv", index=False)
        if video is not None:
            video.close()
        if recorder is not None:
            if video is not None:
                recorder.video(tmp / "video.mp4", video.times)
            recorder.close()
    except BaseException:
        if video is not None:
            try:
                video.close()
            except Exception:  # noqa: BLE001 - cleaning up after the real error
                pass
        raise
    wall = time.perf_counter() - t0  # recording included
    summary = summarize(world.config, world, wall, messages, failure, sampler.last_metrics)
    (tmp / "summary.json").write_text(json.dumps(summary, indent=2, default=json_default) + "\n")
    return summary


@contextmanager
def _progress(world: World, quiet: bool, t0: float) -> Iterator[Callable[[], None]]:
    """A progress bar in simulated seconds (none when quiet or not on a terminal); yields its update."""
    quiet = quiet or not sys.stderr.isatty()
    bar = tqdm(
        total=round(world.config.run.duration, 6),
        unit="sim s",
        disable=quiet,
        dynamic_ncols=True,
        bar_format="{l_bar}{bar}| {n:.0f}/{total:.0f} sim s [{elapsed}<{remaining}{postfix}]",
    )

    def show() -> None:
        if not quiet:
            bar.set_postfix_str(f"{world.time / max(time.perf_counter() - t0, 1e-9):.1f}x real time")
            bar.update(world.time - bar.n)

    try:
        yield show
    finally:
        bar.close()


def json_default(value):
    """``json.dumps(default=...)`` for numpy scalars and arrays."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"cannot write {type(value).__name__} to JSON")
