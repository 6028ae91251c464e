"""Physics that fails, fails loudly: a blow-up ends the run with an error naming the time, the
robot and MuJoCo's warning; outputs up to the last good sample are kept with status "failed";
a sweep records the run as failed and goes on; bodies where they cannot be are errors too."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from conftest import DATA, ROOT, cli, make_world

from swarm_mj.physics_check import PhysicsError, check_bodies

NAN_DRIVER = DATA / "nan_driver.py"  # a controller bug: NaN track speeds from t = nan_after on

SCENARIO = """
[run]
duration = 5.0
sample_period = 0.5
[arena]
size = [2.0, 2.0]
[[swarm]]
robot = "footbot"
count = 2
fidelity = "{fidelity}"
start_zone = "arena"
controller = "nan_driver"
params = {{ nan_after = 1.0 }}
"""


@pytest.mark.parametrize("fidelity,warning", [("full", "mjWARN_BADQACC"), ("fast", "mjWARN_BADCTRL")])
def test_a_blow_up_fails_the_run_keeping_the_good_samples(tmp_path, capsys, fidelity, warning):
    scenario = tmp_path / "blow_up.toml"
    scenario.write_text(SCENARIO.format(fidelity=fidelity))
    out = tmp_path / "out"
    assert cli("run", scenario, "--plugin", NAN_DRIVER, "--out", out, "--quiet") == 1
    err = capsys.readouterr().err
    assert "physics failed in t = 1.000-1.100 s" in err and warning in err and "footbot_000" in err, err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed" and warning in summary["error"]
    assert all(m.startswith("MuJoCo: ") for m in summary["mujoco_messages"])
    metrics = pd.read_csv(out / "metrics.csv")
    traj = pd.read_parquet(out / "trajectories.parquet")
    assert metrics.t.max() == pytest.approx(1.0) and traj.t.max() == pytest.approx(1.0)
    assert np.isfinite(traj[["x", "y", "yaw"]].to_numpy()).all()
    # the robots drove before the blow-up (no reset to the start poses in what was kept)
    first, last = traj[traj.t == 0.0], traj[traj.t == 1.0]
    moved = np.hypot(last.x.to_numpy() - first.x.to_numpy(), last.y.to_numpy() - first.y.to_numpy())
    assert moved.min() > 0.05


def test_a_sweep_records_the_failed_run_and_goes_on(tmp_path):
    (tmp_path / "base.toml").write_text(SCENARIO.format(fidelity="fast"))
    sweep = tmp_path / "sweep.toml"
    sweep.write_text('base = "base.toml"\nrepetitions = 1\n[grid]\n"swarm.0.params.nan_after" = [1.0, 1000.0]\n')
    out = tmp_path / "sweep"
    assert cli("sweep", sweep, "--plugin", NAN_DRIVER, "--out", out, "--workers", "1", "--quiet") == 0
    table = pd.read_parquet(out / "runs.parquet").sort_values("point")
    assert table.status.tolist() == ["failed", "ok"]
    assert "physics failed in t = 1.000-1.100 s" in table.error.iloc[0]


def test_injected_nan_velocity_is_caught_at_the_tick():
    world = make_world(fidelity="full")
    world.run(0.5)
    world.data.qvel[0] = np.nan
    with pytest.raises(PhysicsError, match=r"physics failed in t = 0\.500-0\.600 s: .*footbot_000"):
        world.tick()


def test_a_robot_outside_the_walls_is_an_error():
    world = make_world(fidelity="fast", poses=[[1.0, 2.5, 0.0], [3.0, 2.5, 0.0]])
    check_bodies(world)  # fine where it started
    world.set_poses(world.groups[0], np.array([[-0.5, 2.5, 0.0]]), rows=[1])
    world.advance()
    with pytest.raises(PhysicsError, match=r"footbot_001 is outside the arena's walls at \(-0\.5"):
        check_bodies(world)


def test_a_tipped_robot_is_an_error():
    world = make_world(fidelity="full")
    adr = world.groups[0].qpos_adr[0]
    world.data.qpos[adr + 2] = 0.2
    world.data.qpos[adr + 3 : adr + 7] = [np.cos(np.pi / 4), np.sin(np.pi / 4), 0.0, 0.0]  # 90 deg roll
    world.advance()
    with pytest.raises(PhysicsError, match=r"footbot_000 has tipped over \(9\d deg"):
        check_bodies(world)


def test_a_normal_long_run_records_no_warning(tmp_path):
    out = tmp_path / "long"
    assert cli("run", ROOT / "runs/brutschy2012/asymmetric.toml", "--duration", "900", "--out", out, "--quiet") == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok" and summary["mujoco_messages"] == [] and summary["error"] == ""
