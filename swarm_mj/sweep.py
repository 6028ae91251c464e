"""Sweeps: a grid of scenario variants times seeds, each run a Dask task.

A sweep file (TOML)::

    base = "asymmetric.toml"          # scenario file, relative to the sweep file
    repetitions = 10                  # seeds 1..10, or an explicit list [3, 7, 11]
    metrics = ["objects_collected"]   # final metrics to aggregate (default: all numeric)
    [grid]                            # dotted keys -> lists of values, crossed
    "swarm.0.params.m" = [0, 8, 50]
    [[cases]]                         # optional: named variants, each crossed with the grid
    name = "two groups"
    "swarm.0.controller" = "interface_delay"
    [[cases]]
    name = "N = 4"
    "swarm.0.count" = 4
    [cases.grid]                      # optional: a grid of this case only, crossed with [grid]
    "swarm.0.params.n_store" = [1, 2, 3]

A case's own grid gives designs that are not a product, such as every N_s of 1..N-1 for each
swarm size N; a ``--grid`` entry replaces the key in the file's grid and in every case's.

The results store in the output folder: ``sweep.json`` (the expanded sweep), ``runs/<id>.json``
and ``series/<id>.parquet`` written by each run as it finishes (so a killed sweep loses no
finished run), ``runs.parquet`` (one row per run) and ``summary.csv`` (the 1/25/50/75/99 %
quantiles of each metric per grid point). ``--resume`` runs only the runs without a result.
"""

from __future__ import annotations

import difflib
import itertools
import json
import math
import os
import time
import tomllib
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from swarm_mj import mujoco_log
from swarm_mj.config import Config, ConfigError, read_toml, set_dotted, validate
from swarm_mj.outlock import output_lock
from swarm_mj.registry import load_plugins, module_name
from swarm_mj.runner import json_default

SWEEP_KEYS = {"base", "repetitions", "metrics", "grid", "cases", "name"}
QUANTILES = (0.01, 0.25, 0.5, 0.75, 0.99)


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep: a point (its overrides) and a seed."""

    run_id: str
    point: int
    seed: int
    overrides: dict[str, Any]


@dataclass
class Sweep:
    name: str
    base_path: Path
    base: dict
    keys: list[str]
    points: list[dict[str, Any]]
    seeds: list[int]
    metrics: list[str] | None
    plugins: tuple[str, ...] = ()  # --plugin modules or files the base's names come from

    @property
    def runs(self) -> list[RunSpec]:
        return [
            RunSpec(f"p{p:04d}-s{seed:04d}", p, seed, values)
            for p, values in enumerate(self.points)
            for seed in self.seeds
        ]

    def describe(self) -> dict:
        return {
            "name": self.name,
            "base": str(self.base_path.name),
            "keys": self.keys,
            "points": self.points,
            "seeds": self.seeds,
            "metrics": self.metrics,
            **({"plugins": list(self.plugins)} if self.plugins else {}),
        }


class SweepError(ConfigError):
    """A sweep file that cannot be run (exit status 2)."""


def _check_grid(path: Path, where: str, grid: Any, base_config: Config, base_path: Path) -> None:
    """SweepError unless ``grid`` is a table of existing dotted keys -> non-empty lists."""
    if not isinstance(grid, dict):
        raise SweepError(f"sweep {path}: {where} must be a table of dotted keys -> lists (got {grid!r})")
    for key, values in grid.items():
        if not isinstance(values, list) or not values:
            raise SweepError(f"sweep {path}: {where}.{key} = {values!r} must be a non-empty list")
        if not _key_exists(base_config, key):
            raise SweepError(f"sweep {path}: {where} key {key!r} does not exist in the scenario {base_path.name}")


def _key_exists(config: Config, key: str) -> bool:
    """Whether dotted ``key`` names a setting of the scenario (defaults included)."""
    parts = key.split(".")
    node: Any = config.model_dump()
    for i, part in enumerate(parts):
        if isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                return False
            node = node[int(part)]
        elif isinstance(node, dict):
            if part not in node:
                # free-form tables: a controller's params and a scenario's parameters
                if parts[0] == "swarm" and i == 3 and parts[2] == "params":
                    ctrl = config.swarm[int(parts[1])].controller_class
                    return part in ctrl.PARAMS and i == len(parts) - 1
                if parts[0] == "scenario" and i == 1:
                    return part in config.scenario.scenario_class.PARAMS and i == len(parts) - 1
                return False
            node = node[part]
        else:
            return False
    return True


def load_sweep(
    path: Path | str,
    repetitions: int | list[int] | None = None,
    grid: list[str] = (),
    plugins: list[str] = (),
    only_cases: list[str] = (),
) -> Sweep:
    """Read and check a sweep file; errors name the key and what is allowed.

    Args:
        repetitions: replaces the file's repetitions (e.g. fewer seeds than a paper's 100): a
            count (seeds 1..R) or a list of seeds.
        grid: ``key=[v1, v2]`` assignments replacing (or adding) grid entries.
        plugins: the plugins (already loaded here) whose names the base may use; every run
            loads them too, on whichever worker it runs.
        only_cases: run only the ``[[cases]]`` of these names (a reduced design).
    """
    path = Path(path)
    data = read_toml(path)
    if repetitions is not None:
        data["repetitions"] = repetitions
    replaced = set()  # the --grid keys: they win over a case's own grid too
    for assignment in grid:
        key, sep, text = assignment.partition("=")
        try:
            values = tomllib.loads(f"v = {text}")["v"] if sep else None
        except tomllib.TOMLDecodeError:
            values = None
        if not isinstance(values, list):
            raise SweepError(f"--grid {assignment!r}: expected key=[value, ...]")
        data.setdefault("grid", {})[key.strip()] = values
        replaced.add(key.strip())
    unknown = set(data) - SWEEP_KEYS
    for key in sorted(unknown):
        close = difflib.get_close_matches(key, SWEEP_KEYS, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise SweepError(f"sweep {path}: unknown key {key!r}{hint} (allowed: {', '.join(sorted(SWEEP_KEYS))})")
    if not isinstance(data.get("base"), str) or not data["base"]:
        raise SweepError(f'sweep {path}: needs base = "scenario.toml" (got {data.get("base")!r})')
    if not isinstance(data.get("name", ""), str):
        raise SweepError(f"sweep {path}: name = {data['name']!r} must be a string")
    base_path = (path.parent / data["base"]).resolve()
    base = read_toml(base_path)
    try:
        base_config = validate(base)
    except ConfigError as exc:
        raise SweepError(f"sweep {path}: base {base_path.name}: {exc}") from None
    reps = data.get("repetitions", 1)
    if isinstance(reps, int) and not isinstance(reps, bool):
        if reps < 1:
            raise SweepError(f"sweep {path}: repetitions = {reps} must be >= 1")
        seeds = list(range(1, reps + 1))
    elif (
        isinstance(reps, list)
        and reps
        and all(isinstance(s, int) and s >= 0 for s in reps)
        and len(set(reps)) == len(reps)
    ):
        seeds = list(reps)
    else:
        raise SweepError(
            f"sweep {path}: repetitions = {reps!r} must be a count >= 1 or a non-empty list of distinct seeds >= 0"
        )
    grid = data.get("grid", {})
    _check_grid(path, "grid", grid, base_config, base_path)
    cases = data.get("cases", [{}]) or [{}]
    if not isinstance(cases, list) or not all(isinstance(c, dict) for c in cases):
        raise SweepError(f"sweep {path}: cases = {cases!r} must be a list of tables ([[cases]])")
    for i, case in enumerate(cases):  # every case, selected or not, with its index in the file
        own = case.get("grid", {})
        _check_grid(path, f"cases.{i}.grid", own, base_config, base_path)
        for key in case:
            if key not in ("name", "grid") and not _key_exists(base_config, key):
                raise SweepError(f"sweep {path}: cases.{i} key {key!r} does not exist in the scenario {base_path.name}")
        both = sorted(set(own) & set(case))
        if both:
            raise SweepError(f"sweep {path}: cases.{i} key {both[0]!r} is both a value of the case and in its grid")
    if only_cases:
        names = [c.get("name") for c in cases]
        missing = [n for n in only_cases if n not in names]
        if missing:
            shown = ", ".join(repr(n) for n in names if n is not None) or "none"
            raise SweepError(f"sweep {path}: --case {missing[0]!r} is not a case of the file (cases: {shown})")
        cases = [c for c in cases if c.get("name") in only_cases]
    points, case_keys = [], []
    for case in cases:
        fixed = {k: v for k, v in case.items() if k != "grid"}
        case_grid = {**grid, **{k: v for k, v in case.get("grid", {}).items() if k not in replaced}}
        for combo in itertools.product(*case_grid.values()):
            points.append({**fixed, **dict(zip(case_grid, combo, strict=True))})
        case_keys += [k for k in [*fixed, *case_grid] if k not in grid]
    keys = list(dict.fromkeys(case_keys + list(grid)))
    metrics = data.get("metrics")
    if metrics is not None and (not isinstance(metrics, list) or not all(isinstance(m, str) for m in metrics)):
        raise SweepError(f"sweep {path}: metrics = {metrics!r} must be a list of metric names")
    sweep = Sweep(data.get("name", path.stem), base_path, base, keys, points, seeds, metrics, tuple(plugins))
    for point in points:  # every point must be a valid scenario
        try:
            point_config(sweep, point, seeds[0])
        except ConfigError as exc:
            raise SweepError(f"sweep {path}: point {point}: {exc}") from None
    return sweep


def point_config(sweep: Sweep, overrides: dict[str, Any], seed: int) -> Config:
    data = json.loads(json.dumps(sweep.base))
    for key, value in overrides.items():
        if key == "name":
            continue
        set_dotted(data, key, value, origin="sweep")
    data.setdefault("run", {})["seed"] = seed
    return validate(data)


def execute(base: dict, overrides: dict[str, Any], seed: int, plugins: tuple[str, ...] = ()) -> dict:
    """One run, headless: returns its final metrics, metrics series, wall time, status.

    This is the Dask task; it never raises: a failure is a result with its error. ``plugins``
    are import names of plugin modules, importable where the task runs (files are uploaded to
    the workers by ``run_sweep``).
    """
    from swarm_mj.runner import Sampler, simulate
    from swarm_mj.world import World

    t0 = time.perf_counter()
    with mujoco_log.collect() as messages:
        try:
            load_plugins(list(plugins))
            sweep = Sweep("", Path("."), base, list(overrides), [overrides], [seed], None)
            config = point_config(sweep, overrides, seed)
            world = World(config)
            sampler = Sampler(world)
            simulate(world, sampler)
            metrics = world.scenario.final_metrics(world)
            return {
                "status": "ok",
                "error": "",
                "metrics": metrics,
                "series": sampler.metrics_frame(),
                "wall_seconds": time.perf_counter() - t0,
                "sim_seconds": world.time,
                "mujoco_messages": list(messages),
            }
        except Exception as exc:  # noqa: BLE001 - a failed run is recorded, the sweep goes on
            return {
                "status": "failed",
                "error": f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=3)}",
                "metrics": {},
                "series": None,
                "wall_seconds": time.perf_counter() - t0,
                "sim_seconds": 0.0,
                "mujoco_messages": list(messages),
            }


class Store:
    """The results folder of a sweep."""

    def __init__(self, out: Path):
        self.out = out
        self.runs_dir = out / "runs"
        self.series_dir = out / "series"

    def check(self, sweep: Sweep, resume: bool) -> None:
        """SweepError unless the folder is new or empty, or ``resume`` continues the same sweep."""
        meta = self.out / "sweep.json"
        if self.out.exists() and any(self.out.iterdir()):
            if not resume:
                raise SweepError(f"output folder {self.out} exists and is not empty (use --resume to continue it)")
            if not meta.is_file() or json.loads(meta.read_text()) != json.loads(json.dumps(sweep.describe())):
                raise SweepError(f"--resume: {self.out} holds a different sweep (sweep.json differs)")

    def prepare(self, sweep: Sweep, resume: bool) -> None:
        described = sweep.describe()
        meta = self.out / "sweep.json"
        self.check(sweep, resume)
        self.out.mkdir(parents=True, exist_ok=True)
        _atomic_write(meta, json.dumps(described, indent=2) + "\n")  # first: a killed start resumes
        self.runs_dir.mkdir(exist_ok=True)
        self.series_dir.mkdir(exist_ok=True)

    def done(self) -> set[str]:
        return {p.stem for p in self.runs_dir.glob("*.json")}

    def save(self, spec: RunSpec, result: dict) -> None:
        if result["series"] is not None:
            tmp = self.series_dir / f".{spec.run_id}.parquet.tmp"
            result["series"].to_parquet(tmp, index=False)
            os.replace(tmp, self.series_dir / f"{spec.run_id}.parquet")
        row = {
            "run_id": spec.run_id,
            "point": spec.point,
            "seed": spec.seed,
            "overrides": spec.overrides,
            **{k: v for k, v in result.items() if k != "series"},
        }
        _atomic_write(self.runs_dir / f"{spec.run_id}.json", json.dumps(row, default=json_default) + "\n")

    def table(self, sweep: Sweep) -> pd.DataFrame:
        rows = []
        for path in sorted(self.runs_dir.glob("*.json")):
            row = json.loads(path.read_text())
            flat = {"run_id": row["run_id"], "point": row["point"], "seed": row["seed"]}
            for key in sweep.keys:
                value = row["overrides"].get(key)
                flat[key] = json.dumps(value) if isinstance(value, list | dict) else value
            for key, value in row["metrics"].items():
                if isinstance(value, int | float | bool | str) or value is None:
                    flat[key] = value
            flat.update(wall_seconds=row["wall_seconds"], status=row["status"], error=row["error"])
            rows.append(flat)
        return pd.DataFrame(rows)

    def write_tables(self, sweep: Sweep) -> pd.DataFrame:
        table = self.table(sweep)
        _atomic_parquet(table, self.out / "runs.parquet")
        summary = summarize(table, sweep)
        tmp = self.out / ".summary.csv.tmp"
        summary.to_csv(tmp, index=False)
        os.replace(tmp, self.out / "summary.csv")
        return table


def metric_columns(table: pd.DataFrame, sweep: Sweep) -> list[str]:
    fixed = {"run_id", "point", "seed", "wall_seconds", "status", "error", *sweep.keys}
    numeric = [c for c in table.columns if c not in fixed and pd.api.types.is_numeric_dtype(table[c])]
    if sweep.metrics is not None:
        return [m for m in sweep.metrics if m in table.columns]
    return numeric


def summarize(table: pd.DataFrame, sweep: Sweep) -> pd.DataFrame:
    """Per grid point, the 1/25/50/75/99 % quantiles of each metric over its successful runs."""
    if table.empty:
        return pd.DataFrame()
    ok = table[table.status == "ok"]
    metrics = metric_columns(table, sweep)
    rows = []
    for point, runs in ok.groupby("point", sort=True):
        row = {"point": point, **{k: runs[k].iloc[0] for k in sweep.keys}, "runs": len(runs)}
        for m in metrics:
            values = runs[m].astype(float).to_numpy()
            for q in QUANTILES:
                row[f"{m}_q{int(round(q * 100)):02d}"] = float(np.quantile(values, q)) if len(values) else math.nan
        rows.append(row)
    return pd.DataFrame(rows)


def run_sweep(
    sweep: Sweep,
    out: Path,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    quiet: bool = False,
    security=None,
) -> pd.DataFrame:
    """Run every missing run of ``sweep`` on Dask and write the results store into ``out`` (one
    process per results folder: ``swarm_mj.outlock``). ``security``: a ``distributed.Security``
    for a ``tls://`` scheduler (default: Dask's own configuration)."""
    with output_lock(Path(out)):
        return _run_sweep(sweep, out, workers, scheduler, resume, quiet, security)


def tls_security(ca_file: Path | None, cert: Path | None, key: Path | None):
    """A ``distributed.Security`` from certificate files, or None (Dask's configuration then
    applies); SweepError naming the option of a missing file or an incomplete set."""
    given = {"--tls-ca-file": ca_file, "--tls-cert": cert, "--tls-key": key}
    if not any(given.values()):
        return None
    for flag, path in given.items():
        if path is None:
            raise SweepError(f"{flag} is needed too: a TLS cluster takes --tls-ca-file, --tls-cert and --tls-key")
        if not Path(path).is_file():
            raise SweepError(f"{flag} {path}: no such file")
    from distributed import Security

    return Security(
        tls_ca_file=str(ca_file), tls_client_cert=str(cert), tls_client_key=str(key), require_encryption=True
    )


def _connect(scheduler: str, security):
    """A Dask client of the cluster at ``scheduler``; SweepError saying why it cannot connect."""
    from dask.distributed import Client

    try:
        return Client(scheduler, timeout="30s", security=security)
    except Exception as exc:  # noqa: BLE001 - Dask raises many kinds; the user needs the reason
        hint = ""
        if scheduler.startswith("tls://"):
            hint = (
                "; a tls:// scheduler needs --tls-ca-file, --tls-cert and --tls-key (or Dask's "
                "distributed.comm.tls configuration) with certificates it trusts"
            )
        raise SweepError(f"cannot connect to the scheduler {scheduler}: {type(exc).__name__}: {exc}{hint}") from None


def _run_sweep(
    sweep: Sweep, out: Path, workers: int | None, scheduler: str | None, resume: bool, quiet: bool, security
) -> pd.DataFrame:
    from dask.distributed import Client, as_completed
    from tqdm import tqdm

    store = Store(out)
    store.check(sweep, resume)  # before connecting: a refused sweep writes nothing
    cluster = None
    if scheduler:
        client = _connect(scheduler, security)
    else:
        cluster = local_cluster(workers or os.cpu_count() or 1)
        client = Client(cluster)
    failures = 0
    try:
        store.prepare(sweep, resume)
        todo = [r for r in sweep.runs if r.run_id not in store.done()]
        plugins = _ship_plugins(client, sweep.plugins)
        bar = tqdm(
            total=len(sweep.runs), initial=len(sweep.runs) - len(todo), unit="run", disable=quiet, dynamic_ncols=True
        )
        futures = {
            client.submit(
                execute, sweep.base, r.overrides, r.seed, plugins, pure=False, key=f"{sweep.name}-{r.run_id}"
            ): r
            for r in todo
        }
        for future in as_completed(futures):
            spec = futures[future]
            result = future.result()
            store.save(spec, result)
            failures += result["status"] != "ok"
            bar.set_postfix_str(f"{failures} failed")
            bar.update(1)
        bar.close()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return store.write_tables(sweep)


def local_cluster(n_workers: int):
    """A Dask ``LocalCluster`` of ``n_workers`` single-threaded processes on this machine,
    forked from ``start_worker_server``'s server."""
    import dask
    from dask.distributed import LocalCluster

    with dask.config.set({"distributed.worker.multiprocessing-method": start_worker_server()}):
        return LocalCluster(
            n_workers=n_workers, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=40
        )


def start_worker_server() -> str:
    """Start (once per process) the forkserver that a local cluster's workers are forked from,
    importing what a run needs while this process goes on; returns the multiprocessing method
    for Dask's configuration. Call it early: the imports overlap with reading the sweep.

    Dask's default, ``spawn``, starts every worker as a fresh interpreter that imports Dask, then
    this command's main module, then at its first run the simulator and the controllers: about
    2.5 s of every sweep that a second worker does not share out. A forked worker starts with
    all of it loaded, from a server that has no threads to fork. Where there is no forkserver
    (Windows), workers spawn as Dask's default has them."""
    import multiprocessing
    from multiprocessing import forkserver

    from swarm_mj.registry import CONTROLLERS, SCENARIOS

    if "forkserver" not in multiprocessing.get_all_start_methods():
        return "spawn"

    preload = ["distributed", "swarm_mj.cli", "swarm_mj.sweep", "swarm_mj.world", "swarm_mj.runner"]
    multiprocessing.get_context("forkserver").set_forkserver_preload(
        preload + CONTROLLERS.modules() + SCENARIOS.modules()
    )
    forkserver.ensure_running()
    return "forkserver"


def _ship_plugins(client, plugins: tuple[str, ...]) -> tuple[str, ...]:
    """Upload plugin files to every worker (Dask's ``Client.upload_file``: present and future
    workers get the file and import it); the import names the runs load. A plugin given as a
    module name must be installed on the workers."""
    for spec in plugins:
        if spec.endswith(".py") or Path(spec).is_file():
            client.upload_file(str(spec))
    return tuple(module_name(spec) for spec in plugins)


def _atomic_write(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def _atomic_parquet(df: pd.DataFrame, path: Path) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    df.to_parquet(tmp, index=False)
    os.replace(tmp, path)


def load_results(out: Path) -> tuple[pd.DataFrame, dict[str, pd.DataFrame]]:
    """A finished sweep's runs table and each run's metrics series (by run id)."""
    table = pd.read_parquet(out / "runs.parquet")
    series = {p.stem: pd.read_parquet(p) for p in sorted((out / "series").glob("*.parquet"))}
    return table, series


__all__ = ["Sweep", "SweepError", "load_sweep", "run_sweep", "execute", "summarize", "load_results"]
