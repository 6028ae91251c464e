"""Same scenario, same seed, separate processes: byte-identical outputs (summary.json differs
only in its wall-clock fields and versions' order, so its data are compared instead)."""

from __future__ import annotations

import json
import subprocess
import sys

from conftest import ROOT

SCENARIO = ROOT / "runs" / "brutschy2012" / "physical.toml"  # full fidelity, physical objects, hand-overs


def _run(out) -> None:
    subprocess.run(
        [sys.executable, "-m", "swarm_mj.cli", "run", str(SCENARIO), "--out", str(out), "--quiet",
         "--duration", "60", "--seed", "3", "--set", "swarm.0.count=6"],
        cwd=ROOT, check=True,
    )  # fmt: skip


def test_separate_processes_write_the_same_bytes(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    _run(a)
    _run(b)
    for name in ("trajectories.parquet", "metrics.csv", "events.csv"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    sa, sb = (json.loads((d / "summary.json").read_text()) for d in (a, b))
    for key in ("wall_seconds", "real_time_factor"):
        sa.pop(key), sb.pop(key)
    assert sa == sb
