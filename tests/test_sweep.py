"""Sweeps on Dask: local cluster, resume after SIGKILL, an external scheduler, bad sweep files."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from conftest import ROOT, cli, free_port, stop_all

DATA = Path(__file__).resolve().parent / "data"
SWEEP = DATA / "tiny_sweep.toml"


def _comparable(table: pd.DataFrame) -> pd.DataFrame:
    return table.drop(columns=["wall_seconds"]).sort_values("run_id").reset_index(drop=True)


@pytest.fixture(scope="module")
def local(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("sweep") / "local"
    assert cli("sweep", SWEEP, "--out", out, "--workers", "2", "--quiet") == 0
    return out


def test_local_cluster_sweep(local):
    table = pd.read_parquet(local / "runs.parquet")
    assert len(table) == 4 and set(table.status) == {"ok"}
    assert sorted(table.seed.unique()) == [1, 2]
    summary = pd.read_csv(local / "summary.csv")
    assert len(summary) == 2
    assert list(summary["swarm.0.params.right"]) == [0.12, 0.2]
    for q in ("q01", "q25", "q50", "q75", "q99"):
        assert f"spread_{q}" in summary.columns
    assert (summary.runs == 2).all()
    # each run's metrics series is stored
    series = pd.read_parquet(local / "series" / "p0000-s0001.parquet")
    assert series.columns[0] == "t" and len(series) == 21
    # the grid point changes the result; the seed changes it too
    assert table.groupby("point").spread.mean().diff().abs().iloc[-1] > 1e-6
    assert table[table.point == 0].spread.nunique() == 2


def test_one_worker_gives_the_same_table(local, tmp_path):
    out = tmp_path / "one"
    assert cli("sweep", SWEEP, "--out", out, "--workers", "1", "--quiet") == 0
    pd.testing.assert_frame_equal(
        _comparable(pd.read_parquet(out / "runs.parquet")), _comparable(pd.read_parquet(local / "runs.parquet"))
    )
    # each run's series is the same file, byte for byte, whichever worker computed it
    for path in sorted((local / "series").glob("*.parquet")):
        assert (out / "series" / path.name).read_bytes() == path.read_bytes(), path.name


def _loaded(names: tuple[str, ...]) -> list[bool]:
    return [name in sys.modules for name in names]


def test_local_workers_start_with_the_simulator_loaded():
    """Local workers fork from a server that imported what a run needs, before any run (Dask's
    default starts each as a fresh interpreter that imports it all at its first run)."""
    from dask.distributed import Client

    from swarm_mj.registry import CONTROLLERS
    from swarm_mj.sweep import local_cluster

    names = ("distributed", "swarm_mj.world", "swarm_mj.runner", *CONTROLLERS.modules())
    assert "swarm_mj.controllers.task_partition" in names
    with local_cluster(2) as cluster, Client(cluster) as client:
        loaded = client.run(_loaded, names)
    assert len(loaded) == 2 and all(all(flags) for flags in loaded.values()), loaded


def test_killed_sweep_resumes_without_redoing_finished_runs(tmp_path):
    sweep = tmp_path / "sweep.toml"
    (tmp_path / "tiny.toml").write_text((DATA / "tiny.toml").read_text().replace("duration = 20.0", "duration = 60.0"))
    sweep.write_text(
        'base = "tiny.toml"\nrepetitions = 6\nmetrics = ["spread"]\n[grid]\n"swarm.0.params.right" = [0.12, 0.2]\n'
    )
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "swarm_mj.cli", "sweep", str(sweep), "--out", str(out), "--workers", "1", "--quiet"]
    proc = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)

    def n_done() -> int:
        return len(list((out / "runs").glob("*.json"))) if (out / "runs").exists() else 0

    deadline = time.monotonic() + 180
    while n_done() < 3 and time.monotonic() < deadline:
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    finished = {p.name: p.stat().st_mtime_ns for p in (out / "runs").glob("*.json")}
    assert 3 <= len(finished) < 12, len(finished)
    assert cli("sweep", sweep, "--out", out, "--resume", "--workers", "1", "--quiet") == 0
    after = {p.name: p.stat().st_mtime_ns for p in (out / "runs").glob("*.json")}
    assert len(after) == 12
    assert all(after[name] == mtime for name, mtime in finished.items()), "a finished run was redone"
    full = tmp_path / "full"
    assert cli("sweep", sweep, "--out", full, "--workers", "1", "--quiet") == 0
    pd.testing.assert_frame_equal(
        _comparable(pd.read_parquet(out / "runs.parquet")), _comparable(pd.read_parquet(full / "runs.parquet"))
    )
    pd.testing.assert_frame_equal(pd.read_csv(out / "summary.csv"), pd.read_csv(full / "summary.csv"))


def test_external_scheduler(local, tmp_path):
    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    dask = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
    procs = [
        subprocess.Popen(
            [*dask, "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
    ]
    try:
        time.sleep(2)
        procs.append(
            subprocess.Popen(
                [
                    sys.executable,
                    "-m",
                    "distributed.cli.dask_worker",
                    address,
                    "--nworkers",
                    "1",
                    "--nthreads",
                    "1",
                    "--no-dashboard",
                    "--host",
                    "127.0.0.1",
                ],
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
        )
        out = tmp_path / "remote"
        assert cli("sweep", SWEEP, "--out", out, "--scheduler", address, "--quiet") == 0
        pd.testing.assert_frame_equal(
            _comparable(pd.read_parquet(out / "runs.parquet")), _comparable(pd.read_parquet(local / "runs.parquet"))
        )
        # and each run's series is the same file, byte for byte, as the local cluster's
        for path in sorted((local / "series").glob("*.parquet")):
            assert (out / "series" / path.name).read_bytes() == path.read_bytes(), path.name
    finally:
        stop_all(procs)


@pytest.mark.parametrize(
    "text,message",
    [
        ('base = "tiny.toml"\nrepetitons = 2\n', "unknown key 'repetitons'; did you mean 'repetitions'"),
        (
            'base = "tiny.toml"\n[grid]\n"swarm.0.params.lefty" = [1, 2]\n',
            "grid key 'swarm.0.params.lefty' does not exist",
        ),
        ('base = "tiny.toml"\n[grid]\n"run.durashun" = [1, 2]\n', "grid key 'run.durashun' does not exist"),
        ('base = "tiny.toml"\n[grid]\n"run.duration" = []\n', "grid.run.duration = [] must be a non-empty list"),
        ('base = "tiny.toml"\nrepetitions = 0\n', "repetitions = 0 must be >= 1"),
        ('base = "tiny.toml"\n[grid]\n"run.duration" = [-5]\n', "run.duration: Input should be greater than 0"),
    ],
)
def test_bad_sweep_files_exit_2(tmp_path, capsys, text, message):
    (tmp_path / "tiny.toml").write_text((DATA / "tiny.toml").read_text())
    sweep = tmp_path / "bad.toml"
    sweep.write_text(text)
    out = tmp_path / "out"
    assert cli("sweep", sweep, "--out", out, "--quiet") == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.parametrize(
    "change,message",
    [
        (("params = { left = 0.1, right = 0.12 }", 'controller = "nope"'), "swarm.0.controller: controller = 'nope'"),
        (("right = 0.12", "rihgt = 0.12"), "swarm.0.params: controller Constant: unknown params ['rihgt']"),
        (
            ("right = 0.12 }", 'right = 0.12 }\n[scenario]\nkind = "free"\nr_opt = 1'),
            "scenario: scenario Scenario: unknown params ['r_opt']",
        ),
    ],
)
def test_bad_sweep_base_exits_2_naming_the_key(tmp_path, capsys, change, message):
    """A base that names an unknown controller, controller parameter or scenario key fails when
    the sweep is read, before any run (not as a table of failed runs)."""
    text = (DATA / "tiny.toml").read_text().replace(*change)
    assert text != (DATA / "tiny.toml").read_text()
    (tmp_path / "tiny.toml").write_text(text)
    sweep = tmp_path / "sweep.toml"
    sweep.write_text('base = "tiny.toml"\nrepetitions = 1\n')
    out = tmp_path / "out"
    assert cli("sweep", sweep, "--out", out, "--quiet") == 2
    err = capsys.readouterr().err
    assert "base tiny.toml" in err and message in err, err
    assert not out.exists()


def test_existing_results_need_resume(local, capsys):
    assert cli("sweep", SWEEP, "--out", local, "--quiet") == 2
    assert "use --resume" in capsys.readouterr().err
    described = json.loads((local / "sweep.json").read_text())
    assert described["seeds"] == [1, 2]


def test_plot_helpers(local, tmp_path):
    import matplotlib.pyplot as plt

    from swarm_mj import plots
    from swarm_mj.sweep import load_results

    table, series = load_results(local)
    fig, ax = plt.subplots()
    q = plots.quantile_band(ax, list(series.values()), "spread")
    assert q.shape == (3, 21) and np.all(q[0] <= q[1]) and np.all(q[1] <= q[2])
    plots.save(fig, tmp_path / "band.png")
    summary = pd.read_csv(local / "summary.csv")
    summary["seedless"] = 1
    fig, ax = plt.subplots()
    grid = plots.heat_map(ax, summary, "swarm.0.params.right", "seedless", "spread_q50")
    assert grid.shape == (1, 2)
    plots.save(fig, tmp_path / "heat.png")
    assert (tmp_path / "band.png").stat().st_size > 1000 and (tmp_path / "heat.png").stat().st_size > 1000


def test_repetitions_and_grid_overrides(tmp_path):
    from swarm_mj.sweep import load_sweep

    sweep = load_sweep(SWEEP, repetitions=3, grid=["swarm.0.params.right=[0.1, 0.15, 0.2]", "run.duration=[5]"])
    assert sweep.seeds == [1, 2, 3] and len(sweep.points) == 3 and len(sweep.runs) == 9
    assert all(p["run.duration"] == 5 for p in sweep.points)
    out = tmp_path / "out"
    assert (
        cli(
            "sweep",
            SWEEP,
            "--out",
            out,
            "--quiet",
            "--workers",
            "1",
            "--repetitions",
            "1",
            "--grid",
            "run.duration=[2]",
        )
        == 0
    )
    assert len(pd.read_parquet(out / "runs.parquet")) == 2
    assert cli("sweep", SWEEP, "--out", tmp_path / "bad", "--quiet", "--grid", "run.duration=5") == 2


def test_seeds_split_a_sweep_across_folders(tmp_path):
    """--seeds 2-3 in a second folder gives the rows seeds 2 and 3 have in one sweep of seeds 1..3."""
    common = ("--quiet", "--workers", "1", "--grid", "run.duration=[2]")
    assert cli("sweep", SWEEP, "--out", tmp_path / "all", "--repetitions", "3", *common) == 0
    assert cli("sweep", SWEEP, "--out", tmp_path / "first", "--seeds", "1", *common) == 0
    assert cli("sweep", SWEEP, "--out", tmp_path / "rest", "--seeds", "2-3", *common) == 0
    every = pd.read_parquet(tmp_path / "all" / "runs.parquet")
    parts = pd.concat([pd.read_parquet(tmp_path / d / "runs.parquet") for d in ("first", "rest")])
    assert sorted(parts["seed"]) == [1, 1, 2, 2, 3, 3]
    key = ["point", "seed"]
    pd.testing.assert_frame_equal(
        _comparable(parts).sort_values(key).reset_index(drop=True),
        _comparable(every).sort_values(key).reset_index(drop=True),
    )
    for bad in ("3-1", "a-b", "2,2", "-1", ""):
        assert cli("sweep", SWEEP, "--out", tmp_path / "bad", "--seeds", bad, *common) == 2, bad
    assert cli("sweep", SWEEP, "--out", tmp_path / "bad", "--seeds", "2", "--repetitions", "2", *common) == 2
    assert not (tmp_path / "bad").exists()


@pytest.mark.slow
def test_sweep_killed_at_random_moments_resumes_to_the_same_table(tmp_path):
    """Ten SIGKILLs at seeded random moments (during start-up, between runs, while writing):
    after each, --resume continues; the final table equals an uninterrupted sweep's, row for row."""
    (tmp_path / "tiny.toml").write_text((DATA / "tiny.toml").read_text().replace("duration = 20.0", "duration = 30.0"))
    sweep = tmp_path / "sweep.toml"
    sweep.write_text('base = "tiny.toml"\nrepetitions = 5\n[grid]\n"swarm.0.params.right" = [0.12, 0.2]\n')
    full = tmp_path / "full"
    assert cli("sweep", sweep, "--out", full, "--workers", "1", "--quiet") == 0
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "swarm_mj.cli", "sweep", str(sweep), "--out", str(out), "--workers", "1", "--quiet"]
    rng = np.random.default_rng(7)
    for _ in range(10):
        args = cmd + (["--resume"] if out.exists() else [])
        proc = subprocess.Popen(args, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(float(rng.uniform(0.5, 6.0)))
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        for path in (out / "runs").glob("*.json") if (out / "runs").exists() else ():
            json.loads(path.read_text())  # every stored run is complete, never half-written
    assert cli("sweep", sweep, "--out", out, "--resume", "--workers", "1", "--quiet") == 0
    pd.testing.assert_frame_equal(
        _comparable(pd.read_parquet(out / "runs.parquet")), _comparable(pd.read_parquet(full / "runs.parquet"))
    )


def test_only_named_cases_run(tmp_path):
    from swarm_mj.sweep import SweepError, load_sweep

    path = ROOT / "runs" / "pini2013" / "fig10_small.toml"
    sweep = load_sweep(path, repetitions=1, only_cases=["cost-based", "never partition"])
    assert {p["name"] for p in sweep.points} == {"cost-based", "never partition"}
    assert len(sweep.points) == 2 * 3  # the two cases times the grid's three swarm sizes
    with pytest.raises(SweepError, match="'greedy' is not a case"):
        load_sweep(path, only_cases=["greedy"])
    assert cli("sweep", path, "--out", tmp_path / "bad", "--quiet", "--case", "greedy") == 2
    assert not (tmp_path / "bad").exists()


def test_a_case_grid_is_crossed_with_that_case_only(tmp_path):
    """Fig. 8's design, N_s = 1..N-1 for each N, is not a product: each case (a swarm size) has
    its own grid, crossed with the file's; --grid replaces a key in both."""
    from swarm_mj.sweep import SweepError, load_sweep

    path = ROOT / "runs" / "brutschy2012" / "fig8.toml"
    sweep = load_sweep(path, repetitions=1)
    pairs = {(p["arena.preset"], p["swarm.0.count"], p["swarm.0.params.n_store"]) for p in sweep.points}
    expected = {
        (a, n, k)
        for a in ("brutschy2012-symmetric", "brutschy2012-asymmetric")
        for n in range(4, 31)
        for k in range(1, n)
    }
    assert pairs == expected and len(sweep.points) == len(expected) == 2 * 432
    assert all("grid" not in p for p in sweep.points)
    few = load_sweep(path, repetitions=1, only_cases=["N = 5"], grid=['arena.preset=["brutschy2012-asymmetric"]'])
    assert [(p["swarm.0.count"], p["swarm.0.params.n_store"]) for p in few.points] == [(5, k) for k in (1, 2, 3, 4)]
    one = load_sweep(path, repetitions=1, only_cases=["N = 5"], grid=["swarm.0.params.n_store=[2]"])
    assert sorted(p["swarm.0.params.n_store"] for p in one.points) == [2, 2]  # both arenas
    bad = tmp_path / "bad.toml"
    (tmp_path / "tiny.toml").write_text((DATA / "tiny.toml").read_text())
    for text, message in [
        (
            '[[cases]]\nname = "a"\n[cases.grid]\n"run.durashun" = [1]\n',
            "cases.0.grid key 'run.durashun' does not exist",
        ),
        ('[[cases]]\nname = "a"\n[cases.grid]\n"run.duration" = []\n', "cases.0.grid.run.duration = [] must be"),
        ('[[cases]]\nname = "a"\ngrid = 3\n', "cases.0.grid must be a table"),
        (
            '[[cases]]\nname = "a"\n"run.duration" = 2\n[cases.grid]\n"run.duration" = [3, 4]\n',
            "cases.0 key 'run.duration' is both a value of the case and in its grid",
        ),
    ]:
        bad.write_text('base = "tiny.toml"\n' + text)
        with pytest.raises(SweepError, match=message.replace("[", r"\[").replace(".", r"\.")):
            load_sweep(bad)
    # a bad case is named by its index in the file, whichever cases are selected
    bad.write_text('base = "tiny.toml"\n[[cases]]\nname = "a"\n[[cases]]\nname = "b"\n[cases.grid]\n"run.x" = [1]\n')
    with pytest.raises(SweepError, match=r"cases\.1\.grid key 'run\.x'"):
        load_sweep(bad, only_cases=["a"])
