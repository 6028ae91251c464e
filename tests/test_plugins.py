"""Controllers and scenarios from outside swarm_mj: the README's example as a --plugin file and as
an installed package's entry points (same trajectories), plugin errors, `swarm-mj list`, and
sweeps with --plugin on a local cluster and on a scheduler/worker pair."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
from conftest import cli, free_port, stop_all, wait_for_port

from swarm_mj.registry import CONTROLLERS, SCENARIOS

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()


def readme_example(name: str) -> str:
    """The code block that follows ``<!-- example: NAME -->`` in the README."""
    match = re.search(rf"<!-- example: {re.escape(name)} -->\n```\w*\n(.*?)```", README, re.S)
    assert match, f"README has no example {name}"
    return match.group(1)


@pytest.fixture
def example(tmp_path) -> Path:
    folder = tmp_path / "mine"
    folder.mkdir()
    (folder / "light_follower.py").write_text(readme_example("light_follower.py"))
    (folder / "light.toml").write_text(readme_example("light.toml").replace("duration = 120.0", "duration = 8.0"))
    return folder


def test_readme_example_as_a_plugin_file_and_as_an_installed_package(example, tmp_path):
    plugin_out, package_out = tmp_path / "plugin", tmp_path / "package"
    assert cli("run", example / "light.toml", "--plugin", example / "light_follower.py", "--out", plugin_out,
               "--quiet") == 0  # fmt: skip
    # the same file as an installed package: a module and its dist-info with entry points
    site = tmp_path / "site"
    (site / "light_follower-1.0.dist-info").mkdir(parents=True)
    (site / "light_follower.py").write_text(readme_example("light_follower.py"))
    (site / "light_follower-1.0.dist-info" / "METADATA").write_text(
        "Metadata-Version: 2.1\nName: light-follower\nVersion: 1.0\n"
    )
    (site / "light_follower-1.0.dist-info" / "entry_points.txt").write_text(
        "[swarm_mj.controllers]\nlight_follower = light_follower:LightFollower\n\n"
        "[swarm_mj.scenarios]\nnear_light = light_follower:NearLight\n"
    )
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(site), os.environ.get("PYTHONPATH", "")])}
    listed = subprocess.run(
        [sys.executable, "-m", "swarm_mj.cli", "list", "controllers", "--json"], env=env, capture_output=True,
        text=True, check=True,
    )  # fmt: skip
    entry = next(e for e in json.loads(listed.stdout)["controllers"] if e["name"] == "light_follower")
    assert entry["origin"] == "package light-follower"
    helps = {p["name"]: p["help"] for p in entry["params"]}
    assert helps == {"speed": "cruise speed, m/s.", "gain": "turn rate per radian of bearing, 1/s."}
    command = ["run", str(example / "light.toml"), "--out", str(package_out), "--quiet"]
    subprocess.run([sys.executable, "-m", "swarm_mj.cli", *command], env=env, check=True, cwd=tmp_path)
    a = pd.read_parquet(plugin_out / "trajectories.parquet")
    b = pd.read_parquet(package_out / "trajectories.parquet")
    pd.testing.assert_frame_equal(a, b)
    assert a.x.iloc[-8:].mean() > a.x.iloc[:8].mean() + 0.2  # they head for the light (x = 3.4 m)
    metrics = pd.read_csv(plugin_out / "metrics.csv")
    assert metrics.brightness.iloc[-1] > metrics.brightness.iloc[0]  # the scenario reads the reports


PLUGIN_ERRORS = {
    "bad_schema.py": (
        "from swarm_mj.control import Controller\n"
        "class Bad(Controller):\n    PARAMS = ['speed']\n"
        "CONTROLLERS = {'bad': Bad}\n",
        r"plugin .*bad_schema\.py: controller 'bad': PARAMS must be a dict",
    ),
    "clash.py": (
        "from swarm_mj.control import Controller\n"
        "class Walk(Controller):\n    pass\n"
        "CONTROLLERS = {'random_walk': Walk}\n",
        r"controller 'random_walk' is defined twice: by built in and by plugin .*clash\.py",
    ),
    "raises.py": (
        "raise RuntimeError('no licence found')\n",
        r"plugin .*raises\.py: importing it failed: RuntimeError: no licence",
    ),
    "empty.py": ("x = 1\n", r"plugin .*empty\.py defines neither CONTROLLERS nor SCENARIOS"),
    "not_a_class.py": ("CONTROLLERS = {'f': print}\n", r"plugin .*not_a_class\.py: controller 'f' must be a subclass"),
}  # fmt: skip


@pytest.mark.parametrize("name", sorted(PLUGIN_ERRORS))
def test_bad_plugins_exit_2_naming_the_plugin(name, example, tmp_path, capsys):
    text, message = PLUGIN_ERRORS[name]
    plugin = tmp_path / name
    plugin.write_text(text)
    out = tmp_path / "out"
    assert cli("run", example / "light.toml", "--plugin", plugin, "--out", out, "--quiet") == 2
    err = capsys.readouterr().err
    assert re.search(message, err), err
    assert not out.exists() and not list(tmp_path.glob(".out*"))


def test_a_missing_plugin_exits_2(example, tmp_path, capsys):
    assert cli("run", example / "light.toml", "--plugin", "no_such_module_xyz", "--out", tmp_path / "o") == 2
    assert "plugin no_such_module_xyz: cannot import it" in capsys.readouterr().err
    assert cli("run", example / "light.toml", "--plugin", tmp_path / "gone.py", "--out", tmp_path / "o") == 2
    assert "gone.py: no such file" in capsys.readouterr().err


def test_list_json_matches_the_registries(capsys):
    assert cli("list", "--json") == 0
    found = json.loads(capsys.readouterr().out)
    for kind, reg in (("controllers", CONTROLLERS), ("scenarios", SCENARIOS)):
        assert [e["name"] for e in found[kind]] == sorted(reg)
        for e in found[kind]:
            cls = reg[e["name"]]
            assert [p["name"] for p in e["params"]] == list(cls.PARAMS)
            assert [p["default"] for p in e["params"]] == [json.loads(json.dumps(v)) for v in cls.PARAMS.values()]
            assert e["origin"] == "built in" and e["description"]
            assert all(p["help"] for p in e["params"]), f"{e['name']}: a parameter lacks its Params: words"
    from swarm_mj.arena import PRESETS
    from swarm_mj.robots import ROBOTS

    assert [e["name"] for e in found["presets"]] == list(PRESETS)
    assert [e["name"] for e in found["robots"]] == sorted(ROBOTS)
    assert cli("list", "presets") == 0
    assert "pini2013-huge: 6.7 x 10.0 m arena" in capsys.readouterr().out


def _sweep_files(example: Path) -> Path:
    sweep = example / "sweep.toml"
    sweep.write_text('base = "light.toml"\nrepetitions = 2\n[grid]\n"swarm.0.params.gain" = [1.0, 2.0]\n')
    return sweep


def test_sweep_with_a_plugin_on_a_local_cluster(example, tmp_path):
    out = tmp_path / "sweep"
    assert cli("sweep", _sweep_files(example), "--plugin", example / "light_follower.py", "--out", out,
               "--workers", "2", "--quiet") == 0  # fmt: skip
    table = pd.read_parquet(out / "runs.parquet")
    assert len(table) == 4 and (table.status == "ok").all(), table.error.tolist()
    assert json.loads((out / "sweep.json").read_text())["plugins"] == [str(example / "light_follower.py")]


def test_sweep_with_a_plugin_on_a_scheduler_and_worker(example, tmp_path):
    """The worker runs in another folder and never sees the plugin's file: Dask ships it."""
    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    elsewhere = tmp_path / "worker_home"
    elsewhere.mkdir()
    bin_dir = Path(sys.executable).parent
    procs = [subprocess.Popen([str(bin_dir / "dask"), "scheduler", "--host", "127.0.0.1", "--port", str(port),
                               "--no-dashboard"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]  # fmt: skip
    try:
        wait_for_port(port, "the scheduler")
        procs.append(
            subprocess.Popen(
                [
                    str(bin_dir / "dask"),
                    "worker",
                    address,
                    "--nthreads",
                    "1",
                    "--nworkers",
                    "1",
                    "--no-dashboard",
                    "--host",
                    "127.0.0.1",
                ],
                cwd=elsewhere,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )  # fmt: skip
        )
        out = tmp_path / "remote"
        assert cli("sweep", _sweep_files(example), "--plugin", example / "light_follower.py", "--out", out,
                   "--scheduler", address, "--quiet") == 0  # fmt: skip
        remote = pd.read_parquet(out / "runs.parquet")
        assert (remote.status == "ok").all(), remote.error.tolist()
        local = tmp_path / "local"
        assert cli("sweep", _sweep_files(example), "--plugin", example / "light_follower.py", "--out", local,
                   "--workers", "1", "--quiet") == 0  # fmt: skip
        cols = ["run_id", "near_light", "brightness"]
        pd.testing.assert_frame_equal(
            remote[cols].sort_values("run_id").reset_index(drop=True),
            pd.read_parquet(local / "runs.parquet")[cols].sort_values("run_id").reset_index(drop=True),
        )
    finally:
        stop_all(procs)


def test_a_sweep_with_a_bad_plugin_exits_2(example, tmp_path, capsys):
    plugin = tmp_path / "raises.py"
    plugin.write_text("raise RuntimeError('broken')\n")
    out = tmp_path / "sweep"
    assert cli("sweep", _sweep_files(example), "--plugin", plugin, "--out", out, "--quiet") == 2
    assert "raises.py: importing it failed: RuntimeError: broken" in capsys.readouterr().err
    assert not out.exists()
