"""The swarm-mj command: outputs, recordings read back, videos read back, bad input, interrupts."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from importlib import metadata
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from conftest import cli, default_sigint

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "runs" / "examples" / "footbots.toml"


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "scenario.toml"
    path.write_text(text)
    return path


MINIMAL = """
[run]
duration = 3.0
sample_period = 0.5
[arena]
size = [2.0, 2.0]
[[swarm]]
robot = "footbot"
count = 3
start_zone = "arena"
params = { left = 0.1, right = 0.12 }
"""


@pytest.fixture(scope="module")
def recorded(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("run") / "out"
    assert (
        cli(
            "run",
            EXAMPLE,
            "--out",
            out,
            "--quiet",
            "--record",
            "--video",
            "--video-fps",
            "2",
            "--video-size",
            "320x240",
        )
        == 0
    )
    return out


def test_run_writes_every_file(recorded):
    for name in ("summary.json", "metrics.csv", "trajectories.parquet", "events.csv", "recording.rrd", "video.mp4"):
        assert (recorded / name).is_file(), name
    summary = json.loads((recorded / "summary.json").read_text())
    for key in (
        "scenario",
        "seed",
        "versions",
        "sim_seconds",
        "wall_seconds",
        "real_time_factor",
        "physics_steps",
        "metrics",
    ):
        assert key in summary, key
    assert summary["sim_seconds"] == pytest.approx(30.0)
    assert summary["physics_steps"] == 3000
    assert summary["versions"]["mujoco"] == metadata.version("mujoco")
    metrics = pd.read_csv(recorded / "metrics.csv")
    assert metrics.columns[0] == "t"
    assert abs(len(metrics) - 30.0 / 0.5) <= 1
    traj = pd.read_parquet(recorded / "trajectories.parquet")
    assert list(traj.columns) == ["t", "robot", "x", "y", "yaw", "odom_x", "odom_y", "odom_yaw", "state", "carrying"]
    assert len(traj) == len(metrics) * 10
    assert not list(recorded.parent.glob(".*partial*"))


def test_recording_holds_the_trajectories(recorded):
    import rerun.chunk as rc

    traj = pd.read_parquet(recorded / "trajectories.parquet")
    store = rc.RrdReader(recorded / "recording.rrd").stream().collect()
    df = store.reader("sim_time", contents="/world/robots").to_pandas()
    robots = sorted(traj.robot.unique())
    assert len(robots) == 10
    col, quat = "/world/robots:Cylinders3D:centers", "/world/robots:Cylinders3D:quaternions"
    rows = df[col].notna().to_numpy()
    times = df["sim_time"].dt.total_seconds().to_numpy()[rows]
    xyz = np.stack([np.stack(v) for v in df.loc[rows, col]])  # (T, N, 3): instance i is robot i
    q = np.stack([np.stack(v) for v in df.loc[rows, quat]])
    assert xyz.shape[1] == len(robots)
    for i, name in enumerate(robots):  # names sort in robot order here (one group)
        mine = traj[traj.robot == name].sort_values("t")
        np.testing.assert_allclose(times, mine.t.to_numpy(), atol=1e-6)
        np.testing.assert_allclose(xyz[:, i, :2], mine[["x", "y"]].to_numpy(), atol=1e-5)
        yaw = 2 * np.arctan2(q[:, i, 2], q[:, i, 3])
        np.testing.assert_allclose(np.angle(np.exp(1j * (yaw - mine.yaw.to_numpy()))), 0, atol=1e-5)
    # trails: per sample one 2-point strip per robot, in robot order, from its position at the
    # sample before to its position now (the first sample's a point); the viewer joins them
    trails = store.reader("sim_time", contents="/world/trails").to_pandas()
    col = "/world/trails:LineStrips3D:strips"
    sent = trails[trails[col].notna()]
    steps = np.stack([np.stack([np.stack(s) for s in row]) for row in sent[col]])  # (T, N, 2, 3)
    np.testing.assert_allclose(sent.sim_time.dt.total_seconds(), times, atol=1e-6)
    np.testing.assert_allclose(steps[:, :, 1, :2], xyz[:, :, :2], atol=1e-5)
    np.testing.assert_allclose(steps[1:, :, 0, :2], xyz[:-1, :, :2], atol=1e-5)
    np.testing.assert_allclose(steps[0, :, 0, :2], xyz[0, :, :2], atol=1e-5)
    final = traj[traj.t == traj.t.max()].set_index("robot").loc[robots]
    # colours and labels (sent with the first sample and where a state changes) name each robot's state
    labelled = df[df["/world/robots:Cylinders3D:labels"].notna()]
    assert labelled.sim_time.iloc[0].total_seconds() == 0.0
    for t, labels in zip(
        labelled.sim_time.dt.total_seconds(), labelled["/world/robots:Cylinders3D:labels"], strict=True
    ):
        at = traj[np.isclose(traj.t, t)].set_index("robot").loc[robots]
        assert list(labels) == [f"{n}: {s}" for n, s in zip(robots, at.state, strict=True)]
    assert len(labelled["/world/robots:Cylinders3D:colors"].iloc[0]) == len(robots)
    # headings: an arrow per robot along its yaw
    heads = store.reader("sim_time", contents="/world/robots/heading").to_pandas()
    vec = np.stack(heads["/world/robots/heading:Arrows3D:vectors"].dropna().iloc[-1])
    np.testing.assert_allclose(np.arctan2(vec[:, 1], vec[:, 0]), final.yaw.to_numpy(), atol=1e-5)


def test_recording_blueprint_joins_the_last_trail_samples(recorded):
    """The file's blueprint shows ``world/trails`` over a time range reaching TRAIL_SAMPLES - 1
    sample periods back (half a period short), so its steps join into a trail through the last
    TRAIL_SAMPLES positions; the rest of the arena stays at the cursor."""
    import rerun.blueprint as rrb
    import rerun.chunk as rc

    from swarm_mj.config import load_config
    from swarm_mj.recorder import TRAIL_SAMPLES, blueprint

    reader = rc.RrdReader(recorded / "recording.rrd")
    (store,) = reader.blueprints()
    columns = [str(c) for c in reader.stream(store=store).collect().schema()]
    assert any("overrides/world/trails" in c and "VisibleTimeRanges:ranges" in c for c in columns)
    period = load_config(EXAMPLE).run.sample_period
    (arena,) = [v for v in blueprint(True, period).root_container.contents if isinstance(v, rrb.Spatial3DView)]
    assert list(arena.visualizer_overrides) == ["/world/trails"]
    (window,) = arena.visualizer_overrides["/world/trails"].ranges.as_arrow_array().to_pylist()
    assert window["timeline"] == "sim_time" and window["range"]["end"] == 0
    back = -window["range"]["start"] / 1e9
    samples = np.arange(0, 100) * period  # the samples of a run, the cursor at the last
    shown = samples[samples >= samples[-1] - back]
    assert len(shown) == TRAIL_SAMPLES - 1  # steps: TRAIL_SAMPLES positions


def test_recording_shows_where_odometry_puts_each_robot(recorded):
    """world/odometry: each robot's start pose composed with its odometry, beside its true pose
    (the drift of footbots.toml makes the two part)."""
    import rerun.chunk as rc

    traj = pd.read_parquet(recorded / "trajectories.parquet")
    store = rc.RrdReader(recorded / "recording.rrd").stream().collect()
    df = store.reader("sim_time", contents="/world/odometry").to_pandas()
    col = "/world/odometry:Points3D:positions"
    rows = df[df[col].notna()]
    robots = sorted(traj.robot.unique())
    last = np.stack(rows[col].iloc[-1])[:, :2]
    start = traj[traj.t == traj.t.min()].set_index("robot").loc[robots]
    end = traj[traj.t == traj.t.max()].set_index("robot").loc[robots]
    yaw0 = start.yaw.to_numpy() - start.odom_yaw.to_numpy()  # the odometry frame's heading
    c, s = np.cos(yaw0), np.sin(yaw0)
    x0 = start.x.to_numpy() - (c * start.odom_x - s * start.odom_y).to_numpy()
    y0 = start.y.to_numpy() - (s * start.odom_x + c * start.odom_y).to_numpy()
    expected = np.column_stack(
        [
            x0 + c * end.odom_x.to_numpy() - s * end.odom_y.to_numpy(),
            y0 + s * end.odom_x.to_numpy() + c * end.odom_y.to_numpy(),
        ]
    )
    np.testing.assert_allclose(last, expected, atol=2e-3)
    error = np.linalg.norm(last - end[["x", "y"]].to_numpy(), axis=1)
    assert np.median(error) > 0.01  # drift: the estimate is not the truth
    # each estimate carries its robot's name: one robot's can be followed in the viewer
    static = store.reader(None, contents="/world/odometry").to_pandas()
    assert list(static["/world/odometry:Points3D:labels"].dropna().iloc[0]) == robots
    # in the estimates' colour (RGBA packed in a u32), one value for every instance (the viewer repeats it)
    rgba = (230 << 24) | (60 << 16) | (160 << 8) | 255
    for path, arch in (("/world/odometry", "Points3D"), ("/world/odometry_error", "LineStrips3D")):
        fixed = store.reader(None, contents=path).to_pandas()
        assert list(fixed[f"{path}:{arch}:colors"].dropna().iloc[0]) == [rgba]


def _read_video(path: Path) -> tuple[list[np.ndarray], dict]:
    import imageio_ffmpeg

    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    w, h = meta["size"]
    return [np.frombuffer(f, np.uint8).reshape(h, w, 3) for f in reader], meta


def test_video_reads_back(recorded):
    frames, meta = _read_video(recorded / "video.mp4")
    assert meta["size"] == (320, 240)
    assert abs(len(frames) - 30.0 * 2) <= 1
    assert all(f.std() > 10 for f in frames), "blank frame"
    diffs = [np.abs(a.astype(int) - b).mean() for a, b in zip(frames[::10], frames[10::10], strict=False)]
    assert min(diffs) > 0.05, "frames do not change"


def test_video_window_and_follow(tmp_path):
    out = tmp_path / "out"
    assert (
        cli(
            "run",
            _write(tmp_path, MINIMAL),
            "--out",
            out,
            "--quiet",
            "--video",
            "--video-fps",
            "4",
            "--video-window",
            "1:2",
            "--video-follow",
            "footbot_001",
            "--video-size",
            "160x120",
        )
        == 0
    )
    frames, meta = _read_video(out / "video.mp4")
    assert abs(len(frames) - 4) <= 1 and meta["size"] == (160, 120)


def test_same_seed_same_trajectories(tmp_path):
    scenario = _write(tmp_path, MINIMAL.replace("[[swarm]]", "[[swarm]]\ndrift_sigma = 0.0134"))
    for name in ("a", "b"):
        assert cli("run", scenario, "--out", tmp_path / name, "--quiet", "--seed", "7") == 0
    a = pd.read_parquet(tmp_path / "a" / "trajectories.parquet")
    b = pd.read_parquet(tmp_path / "b" / "trajectories.parquet")
    pd.testing.assert_frame_equal(a, b)
    assert cli("run", scenario, "--out", tmp_path / "c", "--quiet", "--seed", "8") == 0
    c = pd.read_parquet(tmp_path / "c" / "trajectories.parquet")
    assert not np.allclose(a.x.to_numpy(), c.x.to_numpy())


def test_overrides(tmp_path):
    out = tmp_path / "out"
    assert (
        cli(
            "run",
            _write(tmp_path, MINIMAL),
            "--out",
            out,
            "--quiet",
            "--duration",
            "1",
            "--set",
            "swarm.0.count=2",
            "--set",
            "run.sample_period=0.2",
        )
        == 0
    )
    summary = json.loads((out / "summary.json").read_text())
    assert summary["robots"] == 2 and summary["scenario"]["run"]["sample_period"] == 0.2


@pytest.mark.parametrize(
    "text,args,message",
    [
        ("[run\nduration = 3", [], "not valid TOML"),
        (
            MINIMAL.replace("duration = 3.0", "durration = 3.0"),
            [],
            "run.durration: unknown key; did you mean 'run.duration'",
        ),
        (MINIMAL, ["--set", "run.physics_dt=-1"], "run.physics_dt: Input should be greater than 0"),
        (MINIMAL.replace("size = [2.0, 2.0]", 'preset = "pini2031"'), [], "arena.preset = 'pini2031' is not a preset"),
        (MINIMAL.replace('robot = "footbot"', 'robot = "kilobot"'), [], "robot = 'kilobot' is not a robot"),
        (MINIMAL, ["--set", "swarm.0.count=400"], "do not fit"),
        (MINIMAL, ["--set", "swarm.0.controller=nope"], "controller = 'nope' is not a controller"),
        (MINIMAL, ["--set", "swarm.3.count=1"], "swarm.3 needs an index below 1"),
    ],
)
def test_bad_input_exits_2_and_leaves_nothing(tmp_path, capsys, text, args, message):
    out = tmp_path / "out"
    assert cli("run", _write(tmp_path, text), "--out", out, "--quiet", *args) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()
    assert [p.name for p in tmp_path.iterdir()] == ["scenario.toml"]


def test_existing_output_needs_force(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("finished results")
    scenario = _write(tmp_path, MINIMAL)
    assert cli("run", scenario, "--out", out, "--quiet") == 2
    assert "exists and is not empty" in capsys.readouterr().err
    assert (out / "keep.txt").read_text() == "finished results"
    assert cli("run", scenario, "--out", out, "--quiet", "--force") == 0
    assert (out / "summary.json").is_file() and not (out / "keep.txt").exists()


def test_sigint_leaves_no_output(tmp_path):
    out = tmp_path / "out"
    scenario = _write(tmp_path, MINIMAL.replace("duration = 3.0", "duration = 100000.0"))
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen(
        [sys.executable, "-m", "swarm_mj.cli", "run", str(scenario), "--out", str(out), "--quiet"],
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        preexec_fn=default_sigint,
    )
    deadline = time.monotonic() + 120
    while not list(tmp_path.glob(".out.partial-*")) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert list(tmp_path.glob(".out.partial-*")), "the run never started"
    time.sleep(0.5)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode != 0
    assert "interrupted" in err
    assert not out.exists()
    assert not list(tmp_path.glob(".out.partial-*"))


def test_view_without_display(recorded, capsys, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert cli("view", recorded / "recording.rrd") == 0
    assert "recording.rrd" in capsys.readouterr().out


def test_record_senses_puts_readings_in_the_recording(tmp_path):
    import rerun.chunk as rc

    out = tmp_path / "out"
    assert cli("run", _write(tmp_path, MINIMAL), "--out", out, "--quiet", "--record-senses") == 0
    store = rc.RrdReader(out / "recording.rrd").stream().collect()
    df = store.reader("sim_time", contents="/world/robots/footbot_000/senses/**").to_pandas()
    prox = df["/world/robots/footbot_000/senses/proximity:Scalars:scalars"].dropna()
    assert len(prox) == 6  # 3 s at 0.5 s: the readings acted on, from the first tick on
    assert all(len(np.stack(v).ravel()) == 24 for v in prox)
    assert "/world/robots/footbot_000/senses/ground:Scalars:scalars" in df.columns
    # recording senses does not change the run
    plain = tmp_path / "plain"
    assert cli("run", _write(tmp_path, MINIMAL), "--out", plain, "--quiet") == 0
    pd.testing.assert_frame_equal(
        pd.read_parquet(out / "trajectories.parquet"), pd.read_parquet(plain / "trajectories.parquet")
    )


def test_bench_writes_json(tmp_path):
    out = tmp_path / "bench.json"
    assert cli("bench", "--quick", "--case", "scale-18", "--fidelity", "fast", "--json", out) == 0
    results = json.loads(out.read_text())
    assert len(results) == 1
    r = results[0]
    for key in ("case", "fidelity", "robots", "real_time_factor", "us_per_step", "share", "machine"):
        assert key in r
    # the machine names numpy's vector level: CPUs of one model name can differ there (speed, last bits)
    from numpy._core._multiarray_umath import __cpu_features__

    from swarm_mj.bench import SIMD_LEVELS

    level = r["machine"]["simd"]
    assert level in SIMD_LEVELS and __cpu_features__[level]
    assert not any(__cpu_features__.get(newer) for newer in SIMD_LEVELS[SIMD_LEVELS.index(level) + 1 :])
    assert set(r["share"]) >= {"physics", "sensors", "controllers", "scenario", "checks", "recording"}
    # the timed phases cover the loop: what no phase accounts for is a small remainder
    timed = {k: v for k, v in r["share"].items() if k != "other"}
    assert all(0 < v < 1 for v in timed.values()), timed
    assert sum(timed.values()) <= 1.0 + 1e-9 and r["share"]["other"] < 0.1, r["share"]
    assert timed["physics"] > timed["controllers"] and r["robots"] == 18
    assert cli("bench", "--case", "scale-7") == 2
