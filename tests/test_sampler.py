"""Outputs written as the run goes: a streaming sampler's files equal what the in-memory one
holds, in several Parquet row groups and CSV appends."""

from __future__ import annotations

import pandas as pd
import pyarrow.parquet as pq
from conftest import ROOT

from swarm_mj.config import load_config
from swarm_mj.runner import Sampler, simulate
from swarm_mj.world import World


def test_streamed_outputs_equal_the_in_memory_ones(tmp_path):
    config = load_config(ROOT / "runs" / "brutschy2012" / "asymmetric.toml", ["run.duration=200", "swarm.0.count=6"])
    held = Sampler(World(config))
    simulate(held.world, held)
    streamed = Sampler(World(config), tmp_path / "t.parquet", tmp_path / "m.csv", chunk=7)
    simulate(streamed.world, streamed)
    streamed.close()
    assert held.samples == streamed.samples == 41  # 0, 5, ..., 200 s
    assert pq.ParquetFile(tmp_path / "t.parquet").num_row_groups == 6  # 41 samples in chunks of 7
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "t.parquet"), held.trajectories().to_pandas())
    expected = tmp_path / "expected.csv"
    held.metrics_frame().to_csv(expected, index=False)
    assert (tmp_path / "m.csv").read_bytes() == expected.read_bytes()
    assert streamed.metrics == [] and streamed.last_metrics == held.metrics[-1]  # nothing held back
