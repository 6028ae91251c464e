"""Two processes given the same --out: the second refuses at once, the first is undisturbed; a
lock left by a killed process is taken over."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

import pytest
from conftest import ROOT, cli

from swarm_mj.outlock import OutputBusy, lock_path, output_lock

SCENARIO = ROOT / "runs" / "examples" / "footbots.toml"


def test_a_second_run_on_the_same_out_refuses_and_the_first_finishes(tmp_path, capsys):
    out = tmp_path / "out"
    first = subprocess.Popen(
        [sys.executable, "-m", "swarm_mj.cli", "run", str(SCENARIO), "--out", str(out), "--quiet",
         "--duration", "20", "--set", "swarm.0.fidelity=fast"],
        cwd=ROOT, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 120
        while not lock_path(out).exists():
            assert first.poll() is None, first.stderr.read()
            assert time.monotonic() < deadline, "the first run never took its lock"
            time.sleep(0.05)
        assert cli("run", SCENARIO, "--out", out, "--quiet", "--force") == 2
        err = capsys.readouterr().err
        assert f"output folder {out} is in use by another swarm-mj process (pid {first.pid})" in err
        assert cli("sweep", ROOT / "tests" / "data" / "tiny_sweep.toml", "--out", out, "--quiet") == 2
        assert f"pid {first.pid}" in capsys.readouterr().err
    finally:
        assert first.wait(timeout=300) == 0, first.stderr.read()
    assert json.loads((out / "summary.json").read_text())["sim_seconds"] == pytest.approx(20.0)
    assert not lock_path(out).exists()


def test_a_dead_owners_lock_is_taken_over(tmp_path):
    out = tmp_path / "out"
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    lock_path(out).write_text(f"{dead.pid}\n")
    with output_lock(out):
        assert lock_path(out).read_text().strip() == str(os.getpid())
    assert not lock_path(out).exists()


def test_a_live_owners_lock_refuses(tmp_path):
    out = tmp_path / "out"
    with output_lock(out):
        lock_path(out).write_text(f"{os.getppid()}\n")  # pretend our parent holds it
        with pytest.raises(OutputBusy, match=f"pid {os.getppid()}"):
            with output_lock(out):
                pass


def test_a_killed_recording_run_leaves_no_dir_and_its_scratch_is_removed_next_time(tmp_path, capsys):
    import signal

    out = tmp_path / "out"
    proc = subprocess.Popen(
        [sys.executable, "-m", "swarm_mj.cli", "run", str(SCENARIO), "--out", str(out), "--quiet", "--record",
         "--duration", "600", "--set", "swarm.0.fidelity=fast", "--record-flush", "0.2"],
        cwd=ROOT, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    scratch = tmp_path / f".out.partial-{proc.pid}"
    deadline = time.monotonic() + 120
    while not (scratch / "recording.rrd").exists():
        assert proc.poll() is None and time.monotonic() < deadline, "the run never started recording"
        time.sleep(0.05)
    first = (scratch / "recording.rrd").stat().st_size
    while (scratch / "recording.rrd").stat().st_size < first + 50_000:  # samples flushed to disk
        assert proc.poll() is None and time.monotonic() < deadline, "the recording never grew"
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert not out.exists() and scratch.exists() and lock_path(out).exists()
    # the killed run's recording is readable up to its last flush (every 0.2 wall s here)
    import rerun.chunk as rc

    store = rc.RrdReader(scratch / "recording.rrd").stream().collect()
    poses = store.reader("sim_time", contents="/world/robots").to_pandas()
    assert len(poses) > 1 and poses.sim_time.max().total_seconds() > 0
    assert cli("run", SCENARIO, "--out", out, "--quiet", "--duration", "2") == 0
    assert f"removed {scratch}" in capsys.readouterr().err
    assert not scratch.exists() and not lock_path(out).exists() and (out / "summary.json").exists()
