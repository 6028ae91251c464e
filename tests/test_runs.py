"""Every scenario, sweep and plan file under runs/ loads, and every scenario steps at small N
(after mujoco_menagerie's model_test: a file that cannot run is a defect)."""

from __future__ import annotations

import json
from pathlib import Path

import mujoco
import pytest
from conftest import cli

from swarm_mj.config import load_config, read_toml
from swarm_mj.sweep import load_sweep
from swarm_mj.world import World

RUNS = Path(__file__).resolve().parent.parent / "runs"
FILES = sorted(RUNS.rglob("*.toml"))
SWEEPS = [p for p in FILES if "base" in read_toml(p)]
PLANS = [p for p in FILES if "task" in read_toml(p)]  # task files of `swarm-mj plan`
SCENARIOS = [p for p in FILES if p not in SWEEPS and p not in PLANS]


def test_there_are_runs():
    assert len(SCENARIOS) >= 4 and len(SWEEPS) >= 7


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: str(p.relative_to(RUNS)))
def test_scenario_steps_at_small_n(path):
    raw = read_toml(path)
    overrides = [f"swarm.{i}.count={min(4, s['count'])}" for i, s in enumerate(raw["swarm"])]
    overrides += [f"swarm.{i}.params.n_store=0" for i, s in enumerate(raw["swarm"]) if "n_store" in s.get("params", {})]
    config = load_config(path, overrides)
    world = World(config)
    world.run(5.0)
    assert all(w.number == 0 for w in world.data.warning), [
        (mujoco.mjtWarning(i).name, w.number) for i, w in enumerate(world.data.warning) if w.number
    ]
    assert world.scenario.metrics(world)


@pytest.mark.parametrize("path", SWEEPS, ids=lambda p: str(p.relative_to(RUNS)))
def test_sweep_file_expands(path):
    sweep = load_sweep(path)
    assert sweep.runs and len({r.run_id for r in sweep.runs}) == len(sweep.runs)


@pytest.mark.parametrize("path", PLANS, ids=lambda p: str(p.relative_to(RUNS)))
def test_plan_file_plans(path, capsys):
    assert cli("plan", path, "--json") == 0
    assert json.loads(capsys.readouterr().out)["n_opt"]
