"""Brutschy et al. 2012 reproduction report: Table 1 and Fig. 8 (fixed allocations), Fig. 9
(switching cost), Fig. 10 (m x k), Fig. 11 (m = 0, 8, 50), Fig. 12 (swarm size), Fig. 13
(adaptivity) and the real-robot set-up (Sect. 6), ours beside the paper's, with a status table.

``write_report`` first extracts the sweep outputs it is given (any of the ``runs/brutschy2012``
sweeps, recognised by the ``name`` in their sweep.json) into the study's compressed result
tables, ``results/runs.csv.gz`` (one row per run: its sweep, condition, seed and final metrics)
and ``results/series.csv.gz`` (P, R and the cumulative switches at every sample of the runs of
the fig11, fig11_first, fig11_readings, fig13, fig13_fold, fig13_first, fig13_eq4 and real_robots
sweeps); it then writes REPORT.md from those tables alone, so
the committed tables regenerate it (``swarm-mj report runs/brutschy2012``, no ``--from``).
An output replaces the committed rows of its sweep that it ran again (the same condition and
seed) and keeps the sweep's other rows, so a sweep can be extended by conditions or seeds (a
reduced grid or more repetitions) without running the committed runs again; in a sweep whose
series are kept, the output's run ids must name the same conditions as the committed ones.
"""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.stats import mannwhitneyu, spearmanr

from swarm_mj import plots
from swarm_mj.config import read_toml, set_dotted, validate
from swarm_mj.controllers.interface_delay import switch_probability
from swarm_mj.registry import CONTROLLERS
from swarm_mj.scenarios.harvest_store import mean_absolute_error
from swarm_mj.sweep import load_results, load_sweep

plt = plots.plt

N = 18
#: the paper's numbers (Sect. 5-6, Table 1)
PAPER = {
    "table1": {
        "symmetric": {"r_opt": "0.43/0.50/0.50/0.56/0.60", "p_max": "234.6/383.5/397.0/404.0/415.0"},
        "asymmetric": {"r_opt": "0.52/0.62/0.67/0.67/0.72", "p_max": "191.7/366.0/386.0/394.5/414.0"},
    },
    "p_max_median": {"symmetric": 397.0, "asymmetric": 386.0},
    "fig8": "the best fixed allocation ratio lies at the arena ratio (0.5 symmetric, 0.67 asymmetric)",
    "fig8_sizes": range(4, 31),  # N of Sect. 5.2.1's exhaustive search (each with N_s = 1..N-1)
    "fig9_crossover": 22.0,
    "fig11": {
        0: {"p_rel": (0.79, 0.81, 0.82), "mae": (0.103, 0.109, 0.118)},
        8: {"p_rel": (0.91, 0.95, 0.97), "mae": (0.053, 0.067, 0.078)},
        50: {"p_rel": (0.60, 0.68, 0.76), "mae": (0.179, 0.222, 0.276)},
    },
    "fig12": "P grows sub-linearly with N and falls at the high end; P/(N P_maxN) falls at large N",
    "fig13_p_rel": (0.90, 0.93, 0.95),
    "real_objects": 40,
    "real": "2 harvesters / 2 storers after an initial period of frequent switches; 40 objects in 90 min",
}
ARENA_RATIO = {"symmetric": 0.5, "asymmetric": 0.67, "asymmetric-mirrored": 0.33}
#: the text-literal asymmetric layout (3.0 m harvest side, 1.5 m store side; REPORT_NOTES)
MIRRORED = "asymmetric-mirrored"
#: the sweeps whose per-sample series the report needs (the curves and S_2min)
SERIES_SWEEPS = (
    "fig11",
    "fig11_first",
    "fig11_readings",
    "fig13",
    "fig13_fold",
    "fig13_first",
    "fig13_eq4",
    "real_robots",
)
SERIES_COLUMNS = ["sweep", "run_id", "t", "objects_collected", "allocation_ratio", "switches"]
METRICS = [
    "objects_collected",
    "allocation_ratio_final",
    "allocation_ratio_before_move",
    "mae",
    "mae_before",
    "mae_after",
    "switches_total",
    "wall_seconds",
]
RUN_COLUMNS = [
    "sweep",
    "run_id",
    "overrides",
    "case",
    "arena",
    "controller",
    "N",
    "n_store",
    "m",
    "k",
    "gamma",
    "switch_cost",
    "speed",
    "first_role",
    "fold_switch_wait",
    "eq4",
    "interface_search",
    "start_zone",
    "objects",
    "r_opt",
    "interface_move_time",
    "duration_min",
    "fidelity",
    "seed",
    "status",
    "error",
    *METRICS,
]
WINDOW = 120.0  # s, the paper's S_2min window
FLOAT_COLUMNS = [
    "n_store",
    "m",
    "k",
    "gamma",
    "switch_cost",
    "speed",
    "r_opt",
    "interface_move_time",
    "duration_min",
    *METRICS,
]


# --- extraction: sweep outputs -> committed tables -----------------------------------------------


def _value(value):
    if isinstance(value, str) and value[:1] in "{[":
        return json.loads(value)
    if isinstance(value, np.generic):
        return value.item()
    return value


def _condition(study: Path, sweep: dict, row: pd.Series) -> dict:
    """The run's condition (arena, controller, parameters ...) from its sweep's base file and its
    overrides (the sweep point)."""
    point = sweep["points"][int(row["point"])] if "point" in row else {k: _value(row[k]) for k in sweep["keys"]}
    data = read_toml(study / sweep["base"])
    for key, value in point.items():
        if key != "name":
            set_dotted(data, key, value)
    cfg = validate(data)
    s = cfg.swarm[0]
    p = {**s.controller_class.PARAMS, **s.params}
    sc = {**cfg.scenario.scenario_class.PARAMS, **cfg.scenario.params}
    preset = cfg.arena.preset or ""
    return {
        "sweep": sweep["name"],
        "run_id": row["run_id"],
        "overrides": json.dumps(point, sort_keys=True),
        "case": point.get("name", ""),
        "arena": preset.removeprefix("brutschy2012-"),
        "controller": s.controller,
        "N": s.count,
        "n_store": p.get("n_store") if p.get("n_store") is not None else np.nan,
        "m": float(p["m"]),
        "k": float(p["k"]),
        "gamma": float(p["gamma"]),
        "switch_cost": float(p["switch_cost"]),
        "speed": float(p["speed"]),
        "first_role": p["first_role"],
        "fold_switch_wait": bool(p["fold_switch_wait"]),
        "eq4": p["eq4"],
        "interface_search": p["interface_search"],
        "start_zone": s.start_zone or "",
        "objects": sc["objects"],
        "r_opt": float(sc["r_opt"]),
        "interface_move_time": np.nan if sc["interface_move_time"] is None else float(sc["interface_move_time"]),
        "duration_min": cfg.run.duration / 60.0,
        "fidelity": s.fidelity,
        "seed": int(row["seed"]),
    }


def extract(study: Path, outputs: list[Path], results: Path) -> None:
    """Add the runs of ``outputs`` to ``results``/runs.csv.gz and series.csv.gz (replacing the
    earlier rows of the same sweep, condition and seed; keeping the others, unless a sweep with
    series ran another grid, whose run ids name other conditions: then it replaces them all). Rows
    whose storers search otherwise than the default (``interface_search``), outside the sweep of
    that name, are dropped: no section reads them."""
    if not outputs:
        return
    results.mkdir(parents=True, exist_ok=True)
    runs_path, series_path = results / "runs.csv.gz", results / "series.csv.gz"
    runs, series = load_tables(results)
    for out in outputs:
        sweep = json.loads((Path(out) / "sweep.json").read_text())
        table, run_series = load_results(Path(out))
        rows, frames = [], []
        for _, row in table.iterrows():
            cond = _condition(study, sweep, row)
            ok = row["status"] == "ok"
            error = "" if ok else str(row.get("error", "")).strip().splitlines()[0][:120]
            metrics = {c: float(row[c]) if ok and c in row else np.nan for c in METRICS}
            rows.append({**cond, "status": row["status"], "error": error, **metrics})
            if sweep["name"] in SERIES_SWEEPS and row["run_id"] in run_series:
                f = run_series[row["run_id"]][SERIES_COLUMNS[2:]].copy()
                f["t"] = f["t"].round(6)  # sample times as the clock meant them (not 1199.999999999)
                f.insert(0, "run_id", row["run_id"])
                f.insert(0, "sweep", sweep["name"])
                frames.append(f)
        new = pd.DataFrame(rows, columns=RUN_COLUMNS)
        # the sweep's committed rows of other conditions or seeds stay; those the output ran again go
        key = set(zip(new.overrides, new.seed, strict=True))
        same = runs.sweep == sweep["name"]
        again = np.array([(o, s) in key for o, s in zip(runs.overrides, runs.seed, strict=True)], bool)
        kept = runs[same & ~again]
        if sweep["name"] in SERIES_SWEEPS and set(kept.run_id) & set(new.run_id):
            # another grid (a reduced design): its run ids name other conditions than the committed
            # rows of the same ids, whose series they would mix with: it replaces the sweep's rows
            kept = runs.iloc[0:0]
        dropped = set(runs[same].run_id) - set(kept.run_id)
        runs = pd.concat([runs[~same], kept, new])
        series = pd.concat(
            [series[(series.sweep != sweep["name"]) | ~series.run_id.isin(dropped | set(new.run_id))]]
            + ([pd.concat(frames)[SERIES_COLUMNS]] if frames else [])
        )
    # rows no section reads (another storers' search than the default's outside the search
    # section's own sweep, the default's inside it) leave the tables; the git history keeps them
    search = CONTROLLERS["interface_delay"].PARAMS["interface_search"]
    unread = _unread(runs, search)
    if unread.any():
        gone = runs[unread]
        print(
            f"dropped {len(gone)} rows whose storers search otherwise than the default ({search}): "
            + ", ".join(f"{k} {v}" for k, v in gone.sweep.value_counts().sort_index().items())
        )
        runs = runs[~unread]
        key = set(zip(gone.sweep, gone.run_id, strict=True)) - set(zip(runs.sweep, runs.run_id, strict=True))
        series = series[[k not in key for k in zip(series.sweep, series.run_id, strict=True)]]
    # numeric columns as numbers (an empty start frame would make them objects, written unrounded)
    runs = runs.astype({c: float for c in FLOAT_COLUMNS}).astype({"N": int, "seed": int})
    series = series.astype({c: float for c in SERIES_COLUMNS[2:]})
    gz = {"method": "gzip", "mtime": 0}  # the same tables give the same bytes
    runs = runs.sort_values(["sweep", "run_id", "overrides"], kind="stable")
    runs.to_csv(runs_path, index=False, float_format="%.6g", compression=gz)
    series = series.sort_values(["sweep", "run_id", "t"], kind="stable")
    series.to_csv(series_path, index=False, float_format="%.6g", compression=gz)


def _unread(runs: pd.DataFrame, search: str) -> pd.Series:
    """The rows no section reads: every section reads the default storers' ``search``, but the
    search section's own sweep (``interface_search``) the other one, to set beside it."""
    return (runs.interface_search == search) == (runs.sweep == "interface_search")


def load_tables(results: Path) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The committed tables (empty ones where none are)."""
    runs_path, series_path = results / "runs.csv.gz", results / "series.csv.gz"
    runs = pd.read_csv(runs_path) if runs_path.exists() else pd.DataFrame(columns=RUN_COLUMNS)
    series = pd.read_csv(series_path) if series_path.exists() else pd.DataFrame(columns=SERIES_COLUMNS)
    # columns added later: the committed runs before them all read Eq. 4 as printed, cruised at
    # the study files' 0.09 m/s and had their storers turn on the spot in the interface
    for col, value in (("speed", 0.09), ("eq4", "printed"), ("interface_search", "turn")):
        if col not in runs:
            runs[col] = value
    runs = runs[RUN_COLUMNS]
    for col in ("case", "first_role", "start_zone", "error", "interface_search"):
        runs[col] = ["" if pd.isna(v) else str(v) for v in runs[col]]
    return runs, series


# --- helpers ----------------------------------------------------------------------------------------


def q(values, qs=(0.25, 0.5, 0.75), fmt="{:.2f}") -> str:
    values = np.asarray(values, float)
    values = values[np.isfinite(values)]
    if len(values) == 0:
        return "–"
    return "/".join(fmt.format(v) for v in np.quantile(values, qs))


def _seeds(seeds) -> str:
    """Seeds as ranges: 1–15, 17–20."""
    s = sorted({int(x) for x in seeds})
    if not s:
        return "none"
    parts, start = [], s[0]
    for a, b in zip(s, s[1:] + [None], strict=True):
        if b != a + 1:
            parts.append(f"{start}" if start == a else f"{start}–{a}")
            start = b
    return ", ".join(parts)


def _plural(n: int, word: str) -> str:
    return f"{n} {word if n != 1 else word.removesuffix('s')}"


def _runs_note(t: pd.DataFrame, what: str = "conditions") -> str:
    """`sweep`: how many runs, conditions x seeds, minutes, fidelity."""
    seeds = t.groupby("overrides").seed.nunique()
    minutes = "/".join(f"{m:g}" for m in sorted(t.duration_min.unique()))
    sweeps = ", ".join(f"`{s}`" for s in sorted(t.sweep.unique()))
    per = _plural(seeds.min(), "seeds") if seeds.min() == seeds.max() else f"{seeds.min()}–{seeds.max()} seeds"
    return (
        f"{sweeps}: {_plural(len(t), 'runs')} ({_plural(len(seeds), what)} × {per}, seeds {_seeds(t.seed)}; "
        f"{minutes} min, {'/'.join(sorted(t.fidelity.unique()))})"
    )


def _verdict(held: int, total: int) -> str:
    if total == 0:
        return "not run"
    return "*reproduced*" if held == total else ("*partly*" if held > 0 else "*not reproduced*")


def _windows(s: pd.DataFrame, start: float = 0.0, end: float = np.inf) -> np.ndarray:
    """S_2min: the switches in each whole 2-min window of [start, end) of one run's series."""
    t, sw = s.t.to_numpy(float), s.switches.to_numpy(float)
    end = min(end, t[-1])
    edges = np.arange(start, end + 1e-9, WINDOW)
    if len(edges) < 2:
        return np.array([])
    idx = np.searchsorted(t, edges + 1e-9, side="right") - 1
    return np.diff(sw[np.clip(idx, 0, len(t) - 1)])


def _run_series(series: pd.DataFrame, runs: pd.DataFrame) -> list[pd.DataFrame]:
    """The series of ``runs`` (each of its own sweep), in the runs' order; runs without one left out."""
    keys = set(zip(runs.sweep, runs.run_id, strict=True))
    mine = series[[k in keys for k in zip(series.sweep, series.run_id, strict=True)]]
    by = {k: g for k, g in mine.groupby(["sweep", "run_id"])}
    return [by[k].reset_index(drop=True) for k in zip(runs.sweep, runs.run_id, strict=True) if k in by]


def _sweep_files(study: Path) -> dict[str, tuple[str, dict]]:
    """Sweep name -> (file name, its data) for the study's sweep files."""
    found = {}
    for path in sorted(study.glob("*.toml")):
        data = tomllib.loads(path.read_text())
        if isinstance(data.get("name"), str) and "base" in data:
            found[data["name"]] = (path.name, data)
    return found


def _command(study: Path, name: str, t: pd.DataFrame, files: dict) -> str:
    """The swarm-mj sweep command that makes the runs of sweep ``name`` in ``t``."""
    file, data = files.get(name, (f"{name}.toml", {}))
    args = [f"swarm-mj sweep runs/{study.name}/{file}", f"--out OUT/{name}"]
    seeds = sorted(t.seed.unique())
    reps = data.get("repetitions", 1)
    if seeds != list(range(1, len(seeds) + 1)):
        contiguous = seeds == list(range(seeds[0], seeds[-1] + 1))
        args.append(f"--seeds {seeds[0]}-{seeds[-1]}" if contiguous else f"--seeds {','.join(map(str, seeds))}")
    elif len(seeds) != reps:
        args.append(f"--repetitions {len(seeds)}")
    points = [json.loads(o) for o in t.overrides.unique()]
    grid = data.get("grid", {})
    case_names = [c.get("name") for c in data.get("cases", [])]
    used = sorted({p["name"] for p in points if "name" in p})
    if case_names and set(used) != set(case_names):
        args += [f"--case {json.dumps(c)}" for c in case_names if c in used]  # in the file's order
    cases = [c for c in data.get("cases", []) if not used or c.get("name") in used]
    keys = sorted({k for p in points for k in p} - {k for c in data.get("cases", []) for k in c})
    for key in keys:
        values = sorted({json.dumps(p[key]) for p in points if key in p}, key=lambda v: (len(v), v))
        values = sorted(values, key=lambda v: json.loads(v) if v[:1] not in '"tf' else v)
        # the file's values: its grid's, or those of the run cases' own grids
        planned = grid.get(key) if key in grid else [v for c in cases for v in c.get("grid", {}).get(key, [])]
        if set(values) != {json.dumps(v) for v in planned}:
            args.append(f"--grid '{key}=[{', '.join(values)}]'")
    return " ".join(args)


# --- the sections --------------------------------------------------------------------------------


def fixed_allocations(runs: pd.DataFrame) -> dict:
    """Brutschy 2012, Sect. 5.2.1 (Table 1, Fig. 8): the fixed-allocation runs of one arena and
    swarm size N. Per seed the best allocation (the most objects collected, ties to the fewer
    storers), its R_opt = N_s / N and P_max; their medians (Table 1's R_opt and P_maxN); and the
    median P curve over N_s with its optimum."""
    runs = runs[np.isfinite(runs.objects_collected.to_numpy(float))].sort_values(["seed", "n_store"])
    n = float(runs.N.iloc[0]) if len(runs) else np.nan
    best = runs.loc[runs.groupby("seed").objects_collected.idxmax()]
    curve = runs.groupby("n_store").objects_collected.median()
    r = best.n_store.to_numpy(float) / n
    p = best.objects_collected.to_numpy(float)
    return {
        "r_opt_per_seed": r,
        "p_max_per_seed": p,
        "r_opt": float(np.median(r)) if len(r) else np.nan,
        "p_max": float(np.median(p)) if len(p) else np.nan,
        "curve": curve,
        "curve_r_opt": float(curve.idxmax()) / n if len(curve) else np.nan,
        "curve_p_max": float(curve.max()) if len(curve) else np.nan,
        "runs": runs,
    }


def table1(t: pd.DataFrame) -> dict:
    """Per arena (N = 18): ``fixed_allocations``."""
    return {arena: fixed_allocations(runs) for arena, runs in t.groupby("arena")}


def _near_ratio(r: float, ratio: float, n: int) -> bool:
    """Fig. 8's criterion: a best ratio within max(0.1, 1/N) of the arena ratio (one robot's share
    at small N)."""
    return abs(r - ratio) <= max(0.1, 1 / n) + 1e-9


def _section_table1(t: pd.DataFrame, figures: Path) -> tuple[list[str], dict, dict]:
    sub = t[t.sweep == "table1"]
    lines = ["## Table 1 and Fig. 8: fixed allocations (N = 18)", ""]
    mirrored, sub = sub[sub.arena == MIRRORED], sub[sub.arena != MIRRORED]
    if sub.empty:
        return lines + ["(not run: `swarm-mj sweep runs/brutschy2012/table1.toml`)", ""], {}, {}
    t1 = table1(sub)
    shown = {**t1, **table1(mirrored)}  # the text-literal layout is shown beside the others, not used
    lines += [
        f"{_runs_note(sub)}: arenas × fixed N_s. R_opt and P_max18 per seed: the fixed allocation N_s / N with the "
        "most objects collected in that seed's runs, and its P; the quantiles are over seeds (the paper's over "
        "its 100 runs). Our R_opt and P_max18 (used for P/P_max18 and the MAE in Figs. 11 and 13) are the "
        "medians over seeds.",
        "",
        "| arena | R_opt ours (1/25/50/75/99 %) | R_opt paper | P_max18 ours | P_max18 paper | "
        "optimum of the median curve | N_s run |",
        "|---|---|---|---|---|---|---|",
    ]
    qs = (0.01, 0.25, 0.5, 0.75, 0.99)
    fig, ax = plt.subplots(figsize=(6, 3.5))
    status, notes = {}, []
    for arena, res in sorted(t1.items()):
        ns = sorted(res["curve"].index)
        notes += _partial_seeds(arena, res["runs"])
        lines.append(
            f"| {arena} | {q(res['r_opt_per_seed'], qs)} | {PAPER['table1'][arena]['r_opt']} | "
            f"{q(res['p_max_per_seed'], qs, '{:.1f}')} | {PAPER['table1'][arena]['p_max']} | "
            f"R = {res['curve_r_opt']:.2f}, P = {res['curve_p_max']:.1f} | {ns[0]:g}–{ns[-1]:g} |"
        )
        scale = 1 / res["p_max"] if res["p_max"] > 0 else np.nan
        ax.plot(res["curve"].index / N, res["curve"].to_numpy() * scale, marker="o", label=f"{arena} (ours)")
        ax.axvline(ARENA_RATIO[arena], ls=":", color="0.5")
        runs = _runs_note(res["runs"], "allocations")
        r, p = res["r_opt"], res["p_max"]
        paper_p = PAPER["p_max_median"][arena]
        if arena == "asymmetric":
            ok_r, crit_r = 0.62 <= r <= 0.67, "median R_opt within 0.62–0.67"
        else:
            ok_r, crit_r = abs(r - 0.5) <= 0.06, "median R_opt within 0.50 ± 0.06"
        ok_p = abs(p / paper_p - 1) <= 0.05
        curve = res["curve"].sort_values(ascending=False)
        per_seed = pd.Series(np.rint(res["r_opt_per_seed"] * N)).value_counts().sort_index()
        top = [res["runs"][res["runs"].n_store == n].objects_collected for n in curve.index[:2]]
        p_top = mannwhitneyu(*top, alternative="two-sided").pvalue if min(map(len, top)) > 1 else np.nan
        reason_r = (
            f"the two best allocations of the median curve, N_s = {curve.index[0]:g} and {curve.index[1]:g}, "
            f"collect {curve.iloc[0]:.0f} and {curve.iloc[1]:.0f} ({curve.iloc[0] / curve.iloc[1] - 1:.1%} apart; "
            f"Mann–Whitney p {p_top:.2g} over the seeds, two-sided): one robot is 0.056 of R, and the per-seed "
            "optimum falls on "
            + ", ".join(f"N_s = {k:g} in {c} seed{'s' if c != 1 else ''}" for k, c in per_seed.items())
            + f" of {len(res['r_opt_per_seed'])}; the optimum of the median curve is R = {res['curve_r_opt']:.2f}"
        )
        other = [a for a in t1 if a != arena]
        reason_p = "the cruise speed (assumed, Calibration below) sets P"
        if other and t1[other[0]]["p_max"] > 0:
            ratio_ours = p / t1[other[0]]["p_max"]
            ratio_paper = paper_p / PAPER["p_max_median"][other[0]]
            reason_p += (
                f"; it was calibrated on the asymmetric arena, and our {arena}/{other[0]} ratio of P_max18 is "
                f"{ratio_ours:.2f} against the paper's {ratio_paper:.2f}: the parts of the task the paper does not "
                "specify (the storers' search of the interface, the 2 s transfer, crowding at the interface) cost "
                "our robots relatively more in this arena"
            )
        status[f"t1_{arena}_r"] = (
            f"Table 1, {arena}: R_opt",
            PAPER["table1"][arena]["r_opt"].split("/")[2] + " (median)",
            f"{r:.2f} (seeds: {q(res['r_opt_per_seed'], (0, 0.5, 1))} min/med/max)",
            runs,
            _verdict(int(ok_r), 1),
            crit_r,
            reason_r,
        )
        status[f"t1_{arena}_p"] = (
            f"Table 1, {arena}: P_max18",
            f"{paper_p:g} (median)",
            f"{p:.1f} ({p / paper_p - 1:+.1%})",
            runs,
            _verdict(int(ok_p), 1),
            f"median P_max18 within 5 % of {paper_p:g}",
            reason_p,
        )
    if MIRRORED in shown:
        res = shown[MIRRORED]
        scale = 1 / res["p_max"] if res["p_max"] > 0 else np.nan
        ax.plot(res["curve"].index / N, res["curve"].to_numpy() * scale, marker="o", ls="--", label=MIRRORED)
        ax.axvline(ARENA_RATIO[MIRRORED], ls=":", color="0.5")
        lines += _mirrored_rows(res)
        status["t1_layout"] = _layout_status(t1.get("asymmetric"), res)
    if notes:
        lines += [""] + notes
    ax.set_xlabel("allocation ratio R = N_s / N (fixed)")
    ax.set_ylabel("P / P_max18 (median over seeds)")
    ax.set_title("Fig. 8, the N = 18 row")
    ax.legend()
    plots.save(fig, figures / "table1_fixed_allocations.png")
    held = sum(_near_ratio(t1[a]["curve_r_opt"], ARENA_RATIO[a], N) for a in t1)
    detail = ", ".join(f"{a} {t1[a]['curve_r_opt']:.2f}" for a in sorted(t1))
    status["fig8"] = (
        "Fig. 8 (N = 18 row only)",
        PAPER["fig8"],
        f"best R of the median curve: {detail}",
        _runs_note(sub),
        "*partly*" if held > 0 else "*not reproduced*",
        "the best fixed ratio of the median curve within ± 0.1 of the arena ratio in both arenas; only N = 18 "
        "of the paper's N = 1–30 was run, so at best *partly*",
        f"{held} of {len(t1)} arenas meet the criterion at N = 18; Fig. 8's other rows (N ≠ 18) need the table1 "
        "sweep at other swarm sizes, not run within the budget",
    )
    lines += [
        "",
        "Figure `table1_fixed_allocations.png`: median P / P_max18 against the fixed ratio, the N = 18 row of "
        "Fig. 8 (dotted: the arena ratios). Median P per allocation:",
        "",
        "| N_s | R | " + " | ".join(sorted(shown)) + " |",
        "|---|---|" + "---|" * len(shown),
    ]
    for n in sorted(set().union(*[set(r["curve"].index) for r in shown.values()])):
        vals = " | ".join(f"{shown[a]['curve'][n]:.1f}" if n in shown[a]["curve"].index else "–" for a in sorted(shown))
        lines.append(f"| {n:g} | {n / N:.2f} | {vals} |")
    return lines + [""], status, t1


def _partial_seeds(arena: str, runs: pd.DataFrame) -> list[str]:
    """A line for the seeds of one arena that ran only some of its allocations (a neighbourhood
    of the optimum run at more seeds): their R_opt is the best of those they ran."""
    every = set(runs.n_store)
    ran = runs.groupby("seed").n_store.agg(lambda s: tuple(sorted(set(s))))
    partial = ran[ran.map(len) < len(every)]
    lines = []
    for allocations, seeds in partial.groupby(partial).groups.items():
        lines.append(
            f"In the {arena} arena, seeds {_seeds(seeds)} ran N_s = {_seeds(allocations)} only (the optimum's "
            "neighbourhood, at more seeds): their R_opt and P_max18 are the best of those allocations."
        )
    return lines


def _mirrored_rows(res: dict) -> list[str]:
    """The text-literal asymmetric layout's row below the Table 1 table."""
    qs = (0.01, 0.25, 0.5, 0.75, 0.99)
    return [
        f"| {MIRRORED} (the text's layout: 3.0 m harvest side, 1.5 m store side; arena ratio "
        f"{ARENA_RATIO[MIRRORED]:.2f}) | {q(res['r_opt_per_seed'], qs)} | – | {q(res['p_max_per_seed'], qs, '{:.1f}')} "
        f"| – | R = {res['curve_r_opt']:.2f}, P = {res['curve_p_max']:.1f} | "
        f"{min(res['curve'].index):g}–{max(res['curve'].index):g} |",
        "",
        f"{MIRRORED}: {_runs_note(res['runs'], 'allocations')}.",
    ]


def _layout_status(ours: dict | None, text: dict) -> tuple:
    """Which side of the asymmetric arena is the long one: the layout whose median R_opt is nearer
    the paper's Table 1 (0.67) (issue 12: run the text-literal layout and let the data settle it)."""
    paper = float(PAPER["table1"]["asymmetric"]["r_opt"].split("/")[2])
    r_text = text["r_opt"]
    ours_txt = "not run" if ours is None else f"{ours['r_opt']:.2f}"
    found = f"store side 3.0 m (our `brutschy2012-asymmetric`): R_opt {ours_txt}; harvest side 3.0 m (the text's, "
    found += f"`brutschy2012-{MIRRORED}`): R_opt {r_text:.2f}"
    runs = f"harvest side 3.0 m: {_runs_note(text['runs'], 'allocations')}"
    if ours is None:
        return ("Table 1, asymmetric: which side is long", f"R_opt {paper:.2f}", found, runs, "–", "", "")
    runs = f"store side 3.0 m: {_runs_note(ours['runs'], 'allocations')}; {runs}"
    ours_nearer = abs(ours["r_opt"] - paper) < abs(r_text - paper)
    why = (
        f"with the text's literal layout (harvest side 3.0 m, store side 1.5 m) the median R_opt over "
        f"{_plural(len(text['r_opt_per_seed']), 'seeds')} is {r_text:.2f} (its arena ratio e_s / (e_s + e_h) is "
        f"{ARENA_RATIO[MIRRORED]:.2f}); with the store side the long one it is {ours['r_opt']:.2f}. "
        + (
            f"The paper's R_opt of {paper:.2f} (and R converging to 0.67 in its Fig. 13) fits only the store side "
            "being the longer: the preset keeps that layout"
            if ours_nearer
            else f"The text's layout is the nearer to the paper's R_opt of {paper:.2f}: the preset should follow it"
        )
    )
    return (
        "Table 1, asymmetric: which side is long (ours: the text and Table 1 disagree)",
        f"R_opt {paper:.2f} (median); the text: harvest side 3.0 m, store side 1.5 m",
        found,
        runs,
        "–",
        "the layout whose median R_opt is nearer the paper's is the paper's; the preset keeps the nearer",
        why,
    )


def _fig9_medians(runs: pd.DataFrame) -> pd.DataFrame:
    """Median P per switching cost (rows) and controller (columns)."""
    return runs.groupby(["switch_cost", "controller"]).objects_collected.median().unstack()


def _crossover_holds(cross: float | None) -> bool:
    """Fig. 9's criterion: a crossover within 22 +- 4 s."""
    return cross is not None and abs(cross - PAPER["fig9_crossover"]) <= 4.0


def crossover(med: pd.DataFrame) -> float | None:
    """The switching cost where the median P of the method and of a single group are equal
    (linear interpolation between the grid points; the first crossing)."""
    if "interface_delay" not in med or "single_group" not in med:
        return None
    diff = (med["interface_delay"] - med["single_group"]).dropna()
    cs, d = diff.index.to_numpy(float), diff.to_numpy()
    for i in range(len(d) - 1):
        if d[i] <= 0 < d[i + 1] or d[i] < 0 <= d[i + 1]:
            return float(cs[i] + (cs[i + 1] - cs[i]) * (-d[i]) / (d[i + 1] - d[i]))
    return None


def _section_fig9(t: pd.DataFrame, figures: Path) -> tuple[list[str], dict]:
    sub = t[t.sweep == "fig9"]
    lines = ["## Fig. 9: switching cost, two groups (the method) against a single group", ""]
    if sub.empty:
        return lines + ["(not run: `swarm-mj sweep runs/brutschy2012/fig9.toml`)", ""], {}
    med = _fig9_medians(sub)
    cross = crossover(med)
    lines += [
        f"{_runs_note(sub)}. Crossover (the median P of the two swarms equal, interpolated): ours "
        f"{'none in the range run' if cross is None else f'{cross:.1f} s'}, paper ≈ {PAPER['fig9_crossover']:.0f} s.",
        "",
        "| c_s (s) | P method (25/50/75 %) | P single group (25/50/75 %) |",
        "|---|---|---|",
    ]
    for cs in med.index:
        g = sub[sub.switch_cost == cs]
        a = g[g.controller == "interface_delay"].objects_collected
        b = g[g.controller == "single_group"].objects_collected
        lines.append(f"| {cs:g} | {q(a, fmt='{:.0f}')} | {q(b, fmt='{:.0f}')} |")
    fig, ax = plt.subplots(figsize=(6, 3.5))
    for ctrl, label in (("interface_delay", "two groups (method)"), ("single_group", "single group")):
        g = sub[sub.controller == ctrl].groupby("switch_cost").objects_collected
        if g.ngroups:
            ax.fill_between(g.quantile(0.25).index, g.quantile(0.25), g.quantile(0.75), alpha=0.25)
            ax.plot(g.median().index, g.median(), marker="o", label=label)
    if cross is not None:
        ax.axvline(cross, ls=":", color="0.3")
    ax.set_xlabel("switching cost c_s (s)")
    ax.set_ylabel("P (objects in 60 min)")
    ax.legend()
    plots.save(fig, figures / "fig9_switching_cost.png")
    lines += ["", "Figure `fig9_switching_cost.png` (median and 25–75 %).", ""]
    if cross is None:
        verdict = "*not reproduced*"
    else:
        verdict = "*reproduced*" if _crossover_holds(cross) else "*partly*"
    status = {
        "fig9": (
            "Fig. 9: crossover",
            "≈ 22 s",
            "none in the range run" if cross is None else f"{cross:.1f} s",
            _runs_note(sub),
            verdict,
            "crossover within 22 ± 4 s (*partly*: a crossover outside it; the single group wins below it, "
            "the method above)",
        )
    }
    return lines, status


def _darkest_quarter(s_tot: pd.Series) -> float:
    """Check (b)'s bound: the top of the darkest quarter of a map's grey scale, min + (max - min) / 4."""
    return float(s_tot.min() + 0.25 * (s_tot.max() - s_tot.min()))


def _fig10_checks(med: pd.DataFrame) -> tuple[list[tuple[str, str, bool]], dict]:
    """The four checks of the paper's reading of Fig. 10 (Sect. 5.4) on one arena's cell medians
    (columns m, k, mae, switches_total, p): the m-profile is, per m, the median over k of the
    cells' medians, the k-profile the same per k."""
    by_m = med.groupby("m")[["mae", "switches_total", "p"]].median()
    by_k = med.groupby("k")[["mae", "switches_total", "p"]].median()
    best_mae, best_p = float(by_m.mae.idxmin()), float(by_m.p.idxmax())
    dark = _darkest_quarter(med.switches_total)
    high_m = med[med.m >= 5]
    spread_m = by_m.max() - by_m.min()
    spread_k = by_k.max() - by_k.min()
    n_dark = int((high_m.switches_total <= dark).sum())
    spreads = ", ".join(
        f"{label} {spread_m[c]:{f}} against {spread_k[c]:{f}}"
        for c, label, f in (("mae", "MAE", ".3f"), ("switches_total", "S_tot", ".0f"), ("p", "P/P_max18", ".2f"))
    )
    checks = [
        (f"(a) MAE lowest at m = {best_mae:g}", f"(a) the lowest MAE at m = {best_mae:g}", 5 <= best_mae <= 15),
        (
            f"(b) {n_dark} of {len(high_m)} cells",
            f"(b) {n_dark} of the {len(high_m)} cells with m ≥ 5 have S_tot ≤ {dark:.0f} (the darkest quarter)",
            bool(len(high_m)) and n_dark == len(high_m),
        ),
        (f"(c) P highest at m = {best_p:g}", f"(c) the highest P/P_max18 at m = {best_p:g}", 5 <= best_p <= 15),
        (
            "(d) m > k" if bool((spread_m > spread_k).all()) else "(d) not m > k",
            f"(d) spread over m against over k: {spreads}",
            bool((spread_m > spread_k).all()),
        ),
    ]
    return checks, {"by_m": by_m, "by_k": by_k}


def _fig10_s_tot_at_zero_delay(med: pd.DataFrame, gamma: float) -> dict:
    """How one arena's S_tot over the cells with m >= 5 follows the switching probability per
    control cycle at zero interface delay, p(0) = gamma / (1 + e^(m/k)) (Brutschy 2012, Eqs. 2-3
    at d = 0, where r drops out): the Spearman rank correlation of the cells' median S_tot with
    p(0), and p(0) of the cells above the darkest quarter (check (b)'s failures) and below it."""
    dark = _darkest_quarter(med.switches_total)
    high_m = med[med.m >= 5]
    p0 = np.array([switch_probability(0.0, 1.0, 1.0, m, k, gamma) for m, k in zip(high_m.m, high_m.k, strict=True)])
    fail = (high_m.switches_total > dark).to_numpy()
    return {
        "rho": float(spearmanr(p0, high_m.switches_total).statistic),
        "cells": len(high_m),
        "p0_fail_min": float(p0[fail].min()) if fail.any() else np.nan,
        "p0_hold_max": float(p0[~fail].max()) if (~fail).any() else np.nan,
    }


def _section_fig10(t: pd.DataFrame, figures: Path, t1: dict) -> tuple[list[str], dict]:
    sub = t[t.sweep == "fig10"]
    lines = ["## Fig. 10: m × k", ""]
    if sub.empty:
        return lines + ["(not run: `swarm-mj sweep runs/brutschy2012/fig10.toml`)", ""], {}
    p_max = {arena: t1[arena]["p_max"] for arena in t1}
    lines += [
        f"{_runs_note(sub, 'cells')}: both arenas × shift m × steepness k, the medians of each cell as the paper's "
        "Fig. 10 (its grid: m = 0, 5, …, 50 × k = 0.01, 0.5, …, 5, 100 runs a cell; ours a part of it). The MAE is "
        "against the paper's R_opt (0.5 symmetric, 0.67 asymmetric: the sweep's `scenario.r_opt`), P/P_max18 "
        "against our Table 1 P_max18 of the arena "
        + ", ".join(f"({a}: {p:.1f})" for a, p in sorted(p_max.items()))
        + ". Heat maps as the paper's (darker is better): `fig10_<arena>_<metric>.png`.",
        "",
        "The paper's reading (Sect. 5.4): the MAE is low for m ∈ [5, 15] (and small k), S_tot is low for every "
        "m ≥ 5, P/P_max18 is good for m ∈ [5, 15], and m matters more than k, in both arenas. Our checks, per "
        "arena: (a) the m of the lowest MAE (median over k of the cells' medians) lies in [5, 15]; (b) every "
        "cell with m ≥ 5 has a median S_tot in the darkest quarter of the map (at most min + ¼ (max − min)); "
        "(c) the m of the highest P/P_max18 (likewise) lies in [5, 15]; (d) for each metric the spread "
        "(max − min) of the m-profile (median over k, per m) exceeds that of the k-profile (median over m, "
        "per k).",
        "",
    ]
    held, total, detail, failed, reasons = 0, 0, [], [], []
    for arena, g in sub.groupby("arena"):
        med = g.groupby(["m", "k"])[["mae", "switches_total", "objects_collected"]].median().reset_index()
        med["p"] = med.objects_collected / p_max[arena] if arena in p_max else np.nan
        for col, label, fmt, cmap in (
            ("mae", "MAE", "{:.3f}", "Greys_r"),
            ("switches_total", "S_tot", "{:.0f}", "Greys_r"),
            ("p", "P/P_max18", "{:.2f}", "Greys"),
        ):
            fig, ax = plt.subplots(figsize=(6, 4))
            table = plots.heat_map(ax, med, "k", "m", col, cmap=cmap, fmt=fmt)
            ax.set_title(f"{arena}: median {label}")
            plots.save(fig, figures / f"fig10_{arena}_{col}.png")
            lines += [
                f"**{arena}, median {label}** (rows m, columns k):",
                "",
                "| m \\ k | " + " | ".join(f"{k:g}" for k in table.columns) + " |",
                "|---|" + "---|" * len(table.columns),
            ]
            lines += [
                f"| {m:g} | " + " | ".join(fmt.format(v) if np.isfinite(v) else "–" for v in row) + " |"
                for m, row in table.iterrows()
            ]
            lines.append("")
        checks, prof = _fig10_checks(med)
        by_m = prof["by_m"]
        lines += [
            f"**{arena}, the m-profile** (per m, the median over k of the cells' medians):",
            "",
            "| m | MAE | S_tot | P/P_max18 |",
            "|---|---|---|---|",
        ]
        lines += [f"| {m:g} | {r.mae:.3f} | {r.switches_total:.0f} | {r.p:.3f} |" for m, r in by_m.iterrows()]
        lines.append("")
        inside = by_m[(by_m.index >= 5) & (by_m.index <= 15)]
        many = med[(med.m >= 5) & (med.switches_total > _darkest_quarter(med.switches_total))]
        # the seeds' scatter: per cell the range over its seeds, the median over the cells of 5 <= m <= 25
        rng = g.assign(p=g.objects_collected / p_max.get(arena, np.nan)).groupby(["m", "k"])[["mae", "p"]]
        scatter = (rng.max() - rng.min()).reset_index()
        scatter = scatter[(scatter.m >= 5) & (scatter.m <= 25)][["mae", "p"]].median()
        why = []
        for col, label, best, f in (
            ("mae", "MAE", by_m.mae.idxmin(), ".3f"),
            ("p", "P/P_max18", by_m.p.idxmax(), ".3f"),
        ):
            if len(inside) and not 5 <= best <= 15:
                ref = inside[col].idxmin() if col == "mae" else inside[col].idxmax()
                gap = abs(by_m.loc[best, col] - inside.loc[ref, col])
                why.append(
                    f"{arena} {label} {by_m.loc[best, col]:{f}} at m = {best:g} against {inside.loc[ref, col]:{f}} at "
                    f"m = {ref:g}, the best in [5, 15] (a gap of {gap:{f}}; a cell's 3 seeds span {scatter[col]:{f}}, "
                    "the median over the cells of 5 ≤ m ≤ 25)"
                )
        if len(many):
            zero = _fig10_s_tot_at_zero_delay(med, float(g.gamma.iloc[0]))
            why.append(
                f"{arena} S_tot {many.switches_total.min():.0f}–{many.switches_total.max():.0f} at "
                + ", ".join(f"m = {m:g}, k = {'/'.join(f'{k:g}' for k in c.k)}" for m, c in many.groupby("m"))
                + f" (over the {zero['cells']} cells with m ≥ 5 S_tot follows Eq. 2's p at zero delay, "
                f"γ / (1 + e^(m/k)), with Spearman ρ {zero['rho']:.2f}; the cells above the quarter have "
                f"p(0) ≥ {zero['p0_fail_min']:.2g} a cycle, the others ≤ {zero['p0_hold_max']:.2g})"
            )
        reasons += why
        held += sum(ok for *_, ok in checks)
        total += len(checks)
        detail.append(f"{arena}: " + ", ".join(f"{short} {'✓' if ok else '✗'}" for short, _, ok in checks))
        failed += [f"{arena} {text}" for _, text, ok in checks if not ok]
        lines += [
            f"- {arena}: " + "; ".join(f"{text} ({'holds' if ok else 'fails'})" for _, text, ok in checks) + ".",
            "",
        ]
    seeds = sub.groupby("overrides").seed.nunique()
    paper_m, paper_k = set(np.arange(0.0, 50.1, 5.0)), {0.01, *np.arange(0.5, 5.01, 0.5)}
    missing_m = sorted(paper_m - set(sub.m))
    missing_k = sorted(paper_k - set(sub.k))
    grid_note = (
        f"{seeds.min()}–{seeds.max()}" if seeds.min() != seeds.max() else f"{seeds.min()}"
    ) + f" seeds a cell (the paper's 100), on {sub.m.nunique()} × {sub.k.nunique()} of the paper's 11 × 11 cells"
    if missing_m or missing_k:
        grid_note += (
            " (not run: "
            + ", ".join(
                f"{name} = {', '.join(f'{v:g}' for v in vals)}"
                for name, vals in (("m", missing_m), ("k", missing_k))
                if vals
            )
            + ")"
        )
    status = {
        "fig10": (
            "Fig. 10: m × k",
            "MAE low for m ∈ [5, 15] and small k; S_tot low for m ≥ 5; P/P_max18 best for m ∈ [5, 15]; m matters "
            "more than k; both arenas",
            "; ".join(detail),
            _runs_note(sub, "cells"),
            _verdict(held, total),
            f"checks (a)–(d) of the Fig. 10 section in both arenas ({held} of {total} hold)",
            (
                "; ".join(reasons)
                + "; S_tot: with a large k the sigmoid of Eq. 2 is shallow (θ = −m / k at d = 0), so at a small m "
                "the robots switch at short delays already, where the paper's Fig. 10b is low for every m ≥ 5; "
                "Eq. 2 gives the paper's robots the same p(0), so the gap lies in how many control cycles they "
                "wait in the interface, or in Fig. 10b's grey scale, which the paper does not give; "
                f"{grid_note}"
            )
            if failed
            else "",
        )
    }
    return lines, status


def fig11_checks(stats: dict) -> tuple[dict, dict]:
    """Fig. 11's criteria from each m's ``p_rel``, ``mae`` and ``s2`` arrays: the medians (P/P_max18,
    MAE, S_2min) per m, and per m the checks that hold or fail: m = 8, each 25/50/75 % quantile of
    P/P_max18 and MAE within ± 0.05 of the paper's (6 checks); m = 50, median P/P_max18 lower and
    median MAE higher than m = 8's; m = 0, median P/P_max18 lower and median S_2min higher."""
    med = {
        m: (np.median(v["p_rel"]), np.median(v["mae"]), np.median(v["s2"]) if len(v["s2"]) else np.nan)
        for m, v in stats.items()
    }
    checks = {}
    if 8 in stats:
        v, ref = stats[8], PAPER["fig11"][8]
        checks[8] = []
        for key in ("p_rel", "mae"):
            ok = len(v[key]) and np.all(np.isfinite(v[key]))
            ours = np.quantile(v[key], (0.25, 0.5, 0.75)) if ok else np.full(3, np.nan)
            checks[8] += [bool(abs(o - p) <= 0.05) for o, p in zip(ours, ref[key], strict=True)]
        if 50 in stats:
            checks[50] = [bool(med[50][0] < med[8][0]), bool(med[50][1] > med[8][1])]
        if 0 in stats:
            checks[0] = [bool(med[0][0] < med[8][0]), bool(med[0][2] > med[8][2])]
    return med, checks


def fig13_checks(st: dict) -> list[bool]:
    """Fig. 13's criteria from ``_fig13_stats``: R rose towards 0.67 in >= 80 % of the runs, and
    the median P/P_max18 within 0.05 of the paper's 0.93."""
    p_rel = st["p_rel"]
    med_p = float(np.median(p_rel)) if len(p_rel) and np.all(np.isfinite(p_rel)) else np.nan
    return [st["share"] >= 0.8, bool(np.isfinite(med_p) and abs(med_p - PAPER["fig13_p_rel"][1]) <= 0.05)]


def _section_fig11(
    t: pd.DataFrame, series: pd.DataFrame, figures: Path, r_opt: float, p_max: float | None
) -> tuple[list[str], dict]:
    sub = t[t.sweep == "fig11"]
    lines = ["## Fig. 11: shift m ∈ {0, 8, 50}, k = 1, asymmetric arena", ""]
    if sub.empty:
        return lines + ["(not run: `swarm-mj sweep runs/brutschy2012/fig11.toml`)", ""], {}
    pm = "none (Table 1 not run)" if p_max is None else f"{p_max:.1f}"
    lines += [
        f"{_runs_note(sub)}. P/P_max18 at 60 min with our P_max18 = {pm}; MAE (Eq. 6, R every 5 s) against our "
        f"R_opt = {r_opt:.2f}{'' if p_max else ' (the arena ratio: Table 1 not run)'} and against the paper's 0.67; "
        f"first role: {', '.join(f'{ROLE_START[r]} (`{r}`)' for r in sorted(set(sub.first_role)))}; "
        "S_2min: the switches in each 2-min window, pooled over "
        "the windows of all runs (the paper's box plots give no numbers); S_tot: all switches in 60 min.",
        "",
        "| m | P/P_max18 ours | paper | MAE ours (our R_opt) | MAE ours (0.67) | paper | S_2min ours "
        "(25/50/75 %, max) | S_tot ours | R at 5 / 10 min (median) | runs |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    fig, axes = plt.subplots(1, 3, figsize=(14, 3.5))
    stats, boxes = {}, []
    for i, (m, runs) in enumerate(sub.groupby("m")):
        stats[int(m)] = v = _fig11_stats(runs, series, r_opt, p_max)
        s, s2, early = v["series"], v["s2"], v["early"]
        ref = PAPER["fig11"].get(int(m), {})
        paper_p = "/".join(f"{x:.2f}" for x in ref.get("p_rel", ())) or "–"
        paper_mae = "/".join(f"{x:.3f}" for x in ref.get("mae", ())) or "–"
        s2_text = f"{q(s2, fmt='{:.0f}')}, {s2.max():.0f}" if len(s2) else "–"
        lines.append(
            f"| {m:g} | {q(v['p_rel'])} | {paper_p} | {q(v['mae'], fmt='{:.3f}')} | {q(runs.mae, fmt='{:.3f}')} | "
            f"{paper_mae} | {s2_text} | {q(runs.switches_total, fmt='{:.0f}')} | {early[0]:.2f} / {early[1]:.2f} | "
            f"{len(runs)} |"
        )
        boxes.append((f"m = {m:g}", s2))
        if s:
            plots.quantile_band(
                axes[0], s, "objects_collected", label=f"m = {m:g}", colour=f"C{i}", scale=1 / p_max if p_max else 1.0
            )
            plots.quantile_band(axes[1], s, "allocation_ratio", label=f"m = {m:g}", colour=f"C{i}")
    axes[0].set_ylabel("P / P_max18" if p_max else "P")
    axes[1].set_ylabel("R = N_s / N")
    axes[1].axhline(r_opt, ls=":", color="0.3")
    boxes = [(name, b) for name, b in boxes if len(b)]
    if boxes:
        axes[2].boxplot([b for _, b in boxes], tick_labels=[name for name, _ in boxes])
    axes[2].set_ylabel("S_2min")
    for ax in axes[:2]:
        ax.legend(fontsize=7)
    plots.save(fig, figures / "fig11_shift.png")
    lines += [
        "",
        "Figure `fig11_shift.png`: P/P_max18 and R over time (median, 1–99 %), and S_2min box plots, as the paper's "
        "Fig. 11.",
        "",
    ]
    status = {}
    note = _runs_note(sub)
    med, checked = fig11_checks(stats)
    if 8 in stats:
        v, ref = stats[8], PAPER["fig11"][8]
        checks = checked[8]
        status["fig11_m8"] = (
            "Fig. 11, m = 8",
            f"P/P_max18 {'/'.join(f'{x:.2f}' for x in ref['p_rel'])}, MAE {'/'.join(f'{x:.3f}' for x in ref['mae'])}",
            f"P/P_max18 {q(v['p_rel'])}, MAE {q(v['mae'], fmt='{:.3f}')}, S_2min median {med[8][2]:.0f}",
            note,
            _verdict(sum(checks), len(checks)),
            f"each 25/50/75 % quantile of P/P_max18 and MAE within ± 0.05 of the paper's ({sum(checks)} of "
            f"{len(checks)} hold)",
        )
    for m, label in ((50, "m = 50"), (0, "m = 0")):
        if m not in stats or 8 not in stats:
            continue
        v, ref, checks = stats[m], PAPER["fig11"][m], checked[m]
        if m == 50:
            crit = "median P/P_max18 lower and median MAE higher than m = 8's"
        else:
            crit = "median P/P_max18 lower and median S_2min higher than m = 8's (the paper's reading of Fig. 11a)"
        gap_ours, gap_paper = med[8][0] - med[m][0], PAPER["fig11"][8]["p_rel"][1] - ref["p_rel"][1]
        gap = f" (gap to m = 8 in median P/P_max18: {gap_ours:.2f}; the paper's: {gap_paper:.2f})"
        caveat = ""
        # the reason written for m = 50 is that of robots starting as storers
        why = REASONS[f"fig11_m{m}"] if m == 0 or set(sub.first_role) == {"store"} else "see the first-role section"
        if all(checks) and gap_ours < gap_paper / 2:
            caveat = (
                f"the ordering holds, but the gap to m = 8 ({gap_ours:.2f}) is less than half the paper's "
                f"({gap_paper:.2f}): {why}"
            )
        status[f"fig11_m{m}"] = (
            f"Fig. 11, {label}",
            f"P/P_max18 {'/'.join(f'{x:.2f}' for x in ref['p_rel'])}, MAE {'/'.join(f'{x:.3f}' for x in ref['mae'])}",
            f"P/P_max18 {q(v['p_rel'])}, MAE {q(v['mae'], fmt='{:.3f}')}, S_2min median {med[m][2]:.0f}{gap}",
            note,
            _verdict(sum(checks), len(checks)),
            crit,
            "" if all(checks) else why,
            caveat,
        )
    return lines, status


#: what one row of Fig. 8 is made of: an arena, a start zone, a run length and a swarm size
FIG8_GROUP = ["arena", "start_zone", "duration_min", "N"]


def fig8(t: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Brutschy 2012, Sect. 5.2.1 and Fig. 8, per arena, start zone, run length and swarm size N
    (``fixed_allocations``): ``cells``, per N_s the median P over seeds, R = N_s / N and the median
    P / P_maxN; ``sizes``, per N the best N_s of the median curve, P_maxN (the median over seeds
    of each seed's best, as Table 1's P_max18) and whether every N_s = 1..N-1 was run."""
    group = FIG8_GROUP
    cells, sizes = [], []
    for key, runs in t.groupby(group):
        res = fixed_allocations(runs)
        if not len(res["curve"]):
            continue
        n = int(key[3])
        seeds = runs.groupby("n_store").objects_collected.count()
        cell = pd.DataFrame({"n_store": res["curve"].index, "median": res["curve"].to_numpy(), "seeds": seeds})
        cell[group] = key
        cell["R"] = cell.n_store / n
        cell["p_rel"] = cell["median"] / res["p_max"] if res["p_max"] > 0 else np.nan
        cells.append(cell.reset_index(drop=True))
        best = float(res["curve"].idxmax())
        complete = set(res["curve"].index) == set(range(1, n))
        sizes.append(dict(zip(group, key, strict=True)) | {"best_n_store": best, "best_R": best / n})
        sizes[-1] |= {"p_max_n": res["p_max"], "complete": complete, "seeds": int(seeds.min())}
    return (pd.concat(cells, ignore_index=True) if cells else pd.DataFrame()), pd.DataFrame(sizes)


def _section_fig8(t: pd.DataFrame, figures: Path) -> tuple[list[str], dict, dict]:
    """Fig. 8 over the swarm sizes run; returns the lines, the status row and P_maxN of the
    asymmetric arena where every N_s of that N was run, by (start zone, minutes, N), for Fig. 12."""
    sub = t[(t.sweep == "fig8") & t.arena.isin(list(ARENA_RATIO))]
    lines = ["## Fig. 8: fixed allocations over the swarm size", ""]
    cells, sizes = fig8(sub)
    if sizes.empty:
        return lines + ["(not run: `swarm-mj sweep runs/brutschy2012/fig8.toml`)", ""], {}, {}
    lines += [
        f"{_runs_note(sub, 'allocations')}: the fixed allocations N_s of each N run, no switching, the robots "
        "starting in the store area (as in Fig. 12). P_maxN: the median over seeds of each seed's best "
        "allocation (as Table 1's P_max18); the best N_s is the optimum of the median curve. The best ratio "
        "should lie near the arena ratio at every N (the criterion allows max(0.1, 1/N), one robot's share at "
        "small N).",
        "",
        "| arena | N | N_s run | best N_s | best R | arena ratio | P_maxN | P / P_maxN at the allocation nearest "
        "the arena ratio | seeds |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    group = FIG8_GROUP
    held, failed = 0, []
    for row in sizes.itertuples():
        ratio = ARENA_RATIO[row.arena]
        these = cells[(cells[group] == pd.Series(row._asdict())[group]).all(axis=1)]
        near = these.iloc[int(np.argmin(np.abs(these.R.to_numpy() - ratio)))]
        ok = _near_ratio(row.best_R, ratio, row.N)
        held += ok
        if not ok:
            failed.append(f"{row.arena} N = {row.N} (best R {row.best_R:.2f})")
        ns = these.n_store
        run = (
            "all"
            if row.complete
            else f"{ns.min():g}–{ns.max():g}" + ("" if len(ns) == ns.max() - ns.min() + 1 else " (some)")
        )
        lines.append(
            f"| {row.arena} | {row.N} | {run} | {row.best_n_store:g} | {row.best_R:.2f} | {ratio:.2f} | "
            f"{row.p_max_n:.1f} | {near.p_rel:.2f} (N_s = {near.n_store:g}) | {row.seeds} |"
        )
    arenas = sorted(sizes.arena.unique())
    fig, axes = plt.subplots(1, len(arenas), figsize=(5 * len(arenas), 4), squeeze=False)
    for ax, arena in zip(axes[0], arenas, strict=True):
        for n, row in cells[cells.arena == arena].groupby("N"):
            edges = np.append(row.n_store.to_numpy() - 0.5, row.n_store.max() + 0.5) / n
            im = ax.pcolormesh(edges, [n - 0.5, n + 0.5], row.p_rel.to_numpy()[None, :], cmap="Greys", vmin=0, vmax=1)
        ax.axvline(ARENA_RATIO[arena], color="tab:red", lw=1)
        ax.set_xlim(0, 1)
        ax.set_xlabel("allocation ratio R = N_s / N (fixed)")
        ax.set_ylabel("N")
        ax.set_title(f"Fig. 8, {arena}: median P / P_maxN")
        plt.colorbar(im, ax=ax)
    plots.save(fig, figures / "fig8_fixed_allocations.png")
    done = {(r.arena, r.N) for r in sizes.itertuples() if r.complete}
    complete = {(a, n) for a in ("symmetric", "asymmetric") for n in PAPER["fig8_sizes"]} <= done
    verdict = _verdict(held, len(sizes)) if complete else ("*partly*" if held else "*not reproduced*")
    ran = "; ".join(f"{a} N = {', '.join(str(n) for n in sizes[sizes.arena == a].N)}" for a in arenas)
    reason = "; ".join(
        (
            [
                f"the best ratio lies elsewhere at {'; '.join(failed)}"
                + (
                    " (in small swarms the optimum is that of storers that turn on the spot and can wait out of "
                    "the harvesters' sight: the storers' search section)"
                    if (sub.interface_search == "turn").all()
                    else ""
                )
            ]
            if failed
            else []
        )
        + ([] if complete else [f"only {ran} of the paper's N = 4–30 in both arenas were run"])
    )
    best = "; ".join(
        f"{a}: " + ", ".join(f"N = {r.N} {r.best_R:.2f}" for r in sizes[sizes.arena == a].itertuples()) for a in arenas
    )
    status = {
        "fig8": (
            "Fig. 8",
            PAPER["fig8"],
            f"best R within max(0.1, 1/N) of the arena ratio at {held} of {len(sizes)} swarm sizes run ({best})",
            _runs_note(sub, "allocations"),
            verdict,
            "the best fixed ratio of the median curve within max(0.1, 1/N) of the arena ratio at every N run"
            + ("" if complete else "; not every N of the paper's design was run, so at best *partly*"),
            reason,
        )
    }
    lines += ["", "Figure `fig8_fixed_allocations.png` (as the paper's Fig. 8; red: the arena ratio).", ""]
    asym = sizes[(sizes.arena == "asymmetric") & sizes.complete]
    return lines, status, {(r.start_zone, r.duration_min, r.N): r.p_max_n for r in asym.itertuples()}


def _section_fig12(t: pd.DataFrame, figures: Path, p_max_n: dict) -> tuple[list[str], dict]:
    sub = t[t.sweep == "fig12"]
    lines = ["## Fig. 12: swarm size", ""]
    if sub.empty:
        return lines + ["(not run: `swarm-mj sweep runs/brutschy2012/fig12.toml`)", ""], {}
    g = sub.groupby("N").objects_collected
    med = g.median()
    per = med / med.index.to_numpy(float)
    # where Fig. 8 gives P_maxN: the relative swarm performance P / P_maxN (Sect. 4.2) and Fig. 12b's
    # individual relative performance P / (N P_maxN) as printed
    same = sub.groupby("N")[["start_zone", "duration_min"]].agg(lambda x: x.iloc[0] if x.nunique() == 1 else None)
    p_max = pd.Series({n: p_max_n.get((z, d, n), np.nan) for n, (z, d) in same.iterrows()}, dtype=float)
    p_rel = (med / p_max.reindex(med.index)).dropna()
    rel = p_rel / p_rel.index.to_numpy(float)
    relative = (
        f"; and at N = {', '.join(str(n) for n in rel.index)} (where Fig. 8's runs give P_maxN, the best fixed "
        "allocation of that N) the relative swarm performance P / P_maxN and Fig. 12b's individual relative "
        "performance P / (N P_maxN) as printed. The latter is P / P_maxN over N, so it falls with N unless "
        "P / P_maxN grows as fast as N: its fall is no test of interference, and the criterion reads the text's "
        "two claims from P / N (falls at large N) and P / P_maxN (low in small swarms, which 'have difficulties "
        "to attain the optimal allocation')"
        if len(rel)
        else " (P / P_maxN and Fig. 12b's P / (N P_maxN) need Fig. 8's P_maxN, not run)"
    )
    lines += [
        f"{_runs_note(sub, 'swarm sizes')}. Per-robot performance: P / N{relative}.",
        "",
        "| N | P (25/50/75 %) | P / N (median) | P / P_maxN | P / (N P_maxN) | runs |",
        "|---|---|---|---|---|---|",
    ]
    lines += [
        f"| {n} | {q(g.get_group(n), fmt='{:.0f}')} | {per[n]:.2f} | "
        + (f"{p_rel[n]:.2f} | {rel[n]:.4f}" if n in rel.index else "– | –")
        + f" | {g.get_group(n).size} |"
        for n in med.index
    ]
    fig, axes = plt.subplots(1, 3, figsize=(14, 3.5))
    axes[0].plot(med.index, med.to_numpy(), marker="o")
    axes[0].set_ylabel("P (median)")
    axes[1].plot(per.index, per.to_numpy(), marker="o")
    axes[1].set_ylabel("P / N (median)")
    axes[2].plot(rel.index, rel.to_numpy(), marker="o", label="P / (N P_maxN)")
    axes[2].set_ylabel("P / (N P_maxN) (median P)")
    twin = axes[2].twinx()
    twin.plot(p_rel.index, p_rel.to_numpy(), marker="s", color="tab:orange", label="P / P_maxN")
    twin.set_ylabel("P / P_maxN", color="tab:orange")
    for ax in axes:
        ax.set_xlabel("N")
        ax.axvline(18, color="0.7")
    plots.save(fig, figures / "fig12_swarm_size.png")
    peak = per.idxmax()
    falls = len(per) > 1 and peak < per.index.max() and per.iloc[-1] < per.max()
    caveat = ""
    if falls:
        # the peak is the largest of many medians of few runs: is the fall more than the seeds' scatter? And the
        # paper's P itself starts to decrease at the high end (Fig. 12a), which the criterion does not check
        top, last = (sub[sub.N == n].objects_collected.to_numpy(float) / n for n in (peak, per.index.max()))
        p_fall = mannwhitneyu(top, last, alternative="two-sided").pvalue if min(len(top), len(last)) > 1 else np.nan
        size = g.size()
        each = (
            f"{_plural(int(size.min()), 'runs')} each"
            if size.min() == size.max()
            else f"{size.min()}–{size.max()} runs"
        )
        notes = []
        if not p_fall < 0.05:
            notes.append(
                f"the fall from the peak ({per.max():.2f} at N = {peak}) to {per.iloc[-1]:.2f} at N = "
                f"{per.index.max()} is within the seeds' scatter (Mann–Whitney p {p_fall:.2g} over the runs of the "
                f"two sizes, two-sided), the peak being the highest of {_plural(len(per), 'medians')} of {each}"
            )
        if med.idxmax() == med.index.max():
            notes.append(
                f"P itself does not fall at the high end: the median P is largest ({med.max():.0f}) at N = "
                f"{med.index.max()}, the largest N run, where the paper's starts to decrease (Fig. 12a, "
                "interference)"
            )
        caveat = "; ".join(notes)
    ours = f"P / N peaks at N = {peak} ({per.max():.2f}), {per.iloc[-1]:.2f} at N = {per.index.max()}"
    checks, crit = [falls], "median P / N at the largest N below its peak at a smaller N"
    reason = ""
    if len(p_rel) > 1:
        checks.append(p_rel.iloc[0] < p_rel.median())
        if not checks[-1]:
            turn = (sub.interface_search == "turn").all()
            reason = (
                f"P / P_maxN at N = {p_rel.index[0]} is {p_rel.iloc[0]:.2f}"
                + (
                    ": the fixed allocations behind P_maxN collect less there than the method (their storers turn on "
                    "the spot and can wait out of the harvesters' sight: the storers' search section)"
                    if turn
                    else ""
                )
                + "; few seeds per N (the paper ran 100)"
            )
        ours += (
            f"; P / P_maxN at N = {', '.join(str(n) for n in p_rel.index)}: "
            + ", ".join(f"{v:.2f}" for v in p_rel)
            + "; P / (N P_maxN): "
            + ", ".join(f"{v:.4f}" for v in rel)
        )
        crit += (
            f"; P / P_maxN at the smallest N with a P_maxN (N = {p_rel.index[0]}) below its median over those N "
            "(our reading of Fig. 12b's low performance of small swarms)"
        )
    status = {
        "fig12": (
            "Fig. 12: swarm size",
            PAPER["fig12"],
            ours,
            _runs_note(sub, "swarm sizes") + (f"; P_maxN: `fig8` at {len(rel)} sizes" if len(rel) else ""),
            _verdict(sum(checks), len(checks)),
            crit,
            reason,
            caveat,
        )
    }
    return lines + ["", "Figure `fig12_swarm_size.png`.", ""], status


def _fig13_stats(sub: pd.DataFrame, series: pd.DataFrame, p_max: float | None) -> dict:
    """R before the move and at the end (means over the last ``span`` s of each), the runs whose R
    rose towards 0.67, S_2min before and after, P/P_max18, and the series."""
    s = _run_series(series, sub)
    move = float(sub.interface_move_time.iloc[0])
    end = float(sub.duration_min.iloc[0]) * 60.0
    span = min(600.0, move, end - move)
    pre, post, s2_pre, s2_post, rate = [], [], [], [], []
    for x in s:
        tt = x.t.to_numpy(float)
        p_at = [float(x.objects_collected[tt <= a + 1e-6].iloc[-1]) for a in (move - span, move, move + span)]
        rate.append((p_at[1] - p_at[0], p_at[2] - p_at[1]))
        pre.append(x.allocation_ratio[(tt >= move - span) & (tt < move)].mean())
        post.append(x.allocation_ratio[tt >= end - span].mean())
        s2_pre.append(_windows(x, 0.0, move))
        s2_post.append(_windows(x, move, end))
    pre, post = np.array(pre), np.array(post)
    towards = (post > pre) & (np.abs(post - 0.67) < np.abs(pre - 0.67))
    return {
        "series": s,
        "move": move,
        "span": span,
        "pre": pre,
        "post": post,
        "towards": towards,
        "share": float(np.mean(towards)) if len(towards) else 0.0,
        "n": len(towards),
        "s2_pre": np.concatenate(s2_pre) if s2_pre else np.array([]),
        "s2_post": np.concatenate(s2_post) if s2_post else np.array([]),
        "p_rel": sub.objects_collected.to_numpy(float) / p_max if p_max else np.full(len(sub), np.nan),
        "rate": np.array(rate).reshape(-1, 2),
        "sub": sub,
    }


def _section_fig13(t: pd.DataFrame, series: pd.DataFrame, figures: Path, p_max: float | None) -> tuple[list[str], dict]:
    sub = t[t.sweep == "fig13"]
    lines = ["## Fig. 13: adaptivity (the interface moves at 30 min, symmetric → asymmetric)", ""]
    if sub.empty:
        return lines + ["(not run: `swarm-mj sweep runs/brutschy2012/fig13.toml`)", ""], {}
    st = _fig13_stats(sub, series, p_max)
    fold = t[t.sweep == "fig13_fold"]
    sf = _fig13_stats(fold, series, p_max) if len(fold) else None
    span = st["span"] / 60
    lines += [f"{_runs_note(sub)}: the method as everywhere else (`fold_switch_wait = false`)."]
    if sf:
        lines += [
            "",
            f"{_runs_note(fold)}: the same with `fold_switch_wait = true` (a wait that ends in a switch updates "
            "d^ of the subtask left), a check of that reading.",
        ]
    lines += [
        "",
        f"R is averaged over the last {span:g} min before the move and the last {span:g} min of the run; "
        "S_2min pools the 2-min windows of all runs.",
        "",
        "| | ours (25/50/75 %) |" + (" fold_switch_wait = true |" if sf else "") + " paper |",
        "|---|---|" + ("---|" if sf else "") + "---|",
    ]
    pm = "–" if p_max is None else f"{p_max:.1f}"
    rows = [
        (f"R before the move (mean of the last {span:g} min)", lambda x: q(x["pre"]), "0.5 (R_opt)"),
        (f"R at the end (mean of the last {span:g} min)", lambda x: q(x["post"]), "0.67 (R_opt)"),
        ("runs whose R rose towards 0.67", lambda x: f"{x['share']:.0%} of {x['n']}", '("quickly adapts")'),
        (
            "MAE before / after the move",
            lambda x: f"{q(x['sub'].mae_before, fmt='{:.3f}')} / {q(x['sub'].mae_after, fmt='{:.3f}')}",
            "–",
        ),
        (
            "S_2min before / after the move",
            lambda x: f"{q(x['s2_pre'], fmt='{:.0f}')} / {q(x['s2_post'], fmt='{:.0f}')}",
            "(box plots)",
        ),
        (
            f"objects collected in the {span:g} min before / after the move",
            lambda x: f"{q(x['rate'][:, 0], fmt='{:.0f}')} / {q(x['rate'][:, 1], fmt='{:.0f}')}",
            "–",
        ),
        (
            f"P/P_max18 at 60 min (our P_max18 = {pm})",
            lambda x: q(x["p_rel"]),
            "/".join(f"{v:.2f}" for v in PAPER["fig13_p_rel"]),
        ),
    ]
    for label, f, paper in rows:
        lines.append(f"| {label} | {f(st)} |" + (f" {f(sf)} |" if sf else "") + f" {paper} |")
    lines.append("")
    fig, axes = plt.subplots(1, 3, figsize=(14, 3.5))
    for i, (x, label) in enumerate(((st, "fold_switch_wait = false"), (sf, "fold_switch_wait = true"))):
        if x and x["series"]:
            plots.quantile_band(
                axes[0],
                x["series"],
                "objects_collected",
                label=label,
                colour=f"C{i}",
                scale=1 / p_max if p_max else 1.0,
            )
            plots.quantile_band(axes[1], x["series"], "allocation_ratio", label=label, colour=f"C{i}")
    for ax in axes[:2]:
        ax.axvline(st["move"] / 60, ls=":", color="0.3")
        ax.legend(fontsize=7)
    axes[0].set_ylabel("P / P_max18" if p_max else "P")
    axes[1].set_ylabel("R = N_s / N")
    axes[1].axhline(0.5, ls=":", color="0.5")
    axes[1].axhline(0.67, ls=":", color="0.3")
    data = [(lab, b) for lab, b in (("before", st["s2_pre"]), ("after", st["s2_post"])) if len(b)]
    if data:
        axes[2].boxplot([b for _, b in data], tick_labels=[lab for lab, _ in data])
    axes[2].set_ylabel("S_2min (fold_switch_wait = false)")
    plots.save(fig, figures / "fig13_adaptivity.png")
    lines += ["Figure `fig13_adaptivity.png`: P/P_max18 and R (median, 1–99 %), S_2min before and after.", ""]
    p_rel = st["p_rel"]
    checks = fig13_checks(st)
    status = {
        "fig13": (
            "Fig. 13: adaptivity",
            "R → 0.67 after the move; P/P_max18 0.90/0.93/0.95",
            f"R rose towards 0.67 in {st['share']:.0%} of runs (end R {q(st['post'])}); P/P_max18 {q(p_rel)}",
            _runs_note(sub),
            _verdict(sum(checks), 2),
            f"R rises towards 0.67 in ≥ 80 % of runs (mean of the last {span:g} min after against before the "
            "move) and median P/P_max18 within 0.05 of 0.93",
        )
    }
    before, after = np.median(st["rate"][:, 0]), np.median(st["rate"][:, 1])
    fixed = t[(t.sweep == "table1") & (t.arena == "asymmetric") & (t.n_store == N // 2)]
    per_span = fixed.objects_collected.median() * span / 60 if len(fixed) else np.nan
    work = (
        f"the median run collects {after:.0f} objects in the {span:g} min after the move against {before:.0f} in the "
        f"{span:g} min before"
    )
    if len(fixed):
        work += (
            f"; a fixed allocation at R = 0.5 in the asymmetric arena collects {per_span:.0f} in {span:g} min "
            f"(Table 1, median P of N_s = {N // 2} scaled)"
        )
    reason = (
        f"R hardly follows the move (end R {q(st['post'])}); {work}. Likely reason for the allocation: Eqs. 3-5 as "
        "printed, which we implement, make the group with the higher average delay *less* ready to switch "
        "(r = d^_ij² / d^_ji grows with the robot's own d^_ij, so θ = (d / r − m) / k falls), whereas the "
        'paper\'s text says r makes those robots "switch already at small interface delays". After the move '
        "the harvesters wait longer, so their d^_h and r grow and they seldom switch (S_2min after the move "
        "above), and the storers, who find harvesters waiting, seldom wait long enough to switch either "
        "(the readings section tries Eq. 4 with its delays swapped)"
    )
    if sf:
        rose = sf["post"] > sf["pre"]
        past = int(np.sum(rose & ~sf["towards"]))  # rose, but ended above 0.67 and farther from it than before
        reason += (
            f"; with fold_switch_wait = true (`fig13_fold`) R rose towards 0.67 in {sf['share']:.0%} of "
            f"{sf['n']} runs"
            + (
                f" (R rose in {np.mean(rose):.0%}, but in {past} of them it ended above 0.67, farther from it than "
                f"before the move: end R {q(sf['post'])})"
                if past
                else ""
            )
            + f" and the median run collected {np.median(sf['rate'][:, 1]):.0f} objects in the {span:g} min after "
            f"the move{', but' if sf['share'] >= 0.8 else ';'} R before the move was {q(sf['pre'])} instead of 0.5"
        )
    end_r = _med(st["post"])
    caveat = ""
    if all(checks) and abs(end_r - 0.67) > 0.05:
        caveat = (
            f"R rose towards 0.67 in {st['share']:.0%} of the runs, but the median run ends at R = {end_r:.2f}, "
            f"{abs(0.67 - end_r):.2f} {'short of' if end_r < 0.67 else 'above'} it ({abs(0.67 - end_r) * N:.1f} "
            f"robots of {N}), where the paper's swarm "
            '"quickly adapts to the change in the environment by reaching an allocation that matches the new arena '
            'ratio" (Sect. 5.2.5)'
        )
    status["fig13"] = status["fig13"] + (reason, caveat)
    if sf:
        status["fig13"] = (
            status["fig13"][:2]
            + (status["fig13"][2] + f"; with fold_switch_wait = true {sf['share']:.0%} (end R {q(sf['post'])})",)
            + status["fig13"][3:]
        )
    return lines, status


#: the readings of the robots' first role (the controller's ``first_role``)
FIRST_ROLES = ("store", "harvest", "random")
FIRST_ROLE_TEXT = {"store": "all storers", "harvest": "all harvesters", "random": "half and half at random"}
ROLE_START = {
    "store": "every robot a storer, R = 1 at the start",
    "harvest": "every robot a harvester, R = 0",
    "random": "⌊N/2⌋ storers drawn at random, R = 0.5",
}


def _fig11_stats(runs: pd.DataFrame, series: pd.DataFrame, r_opt: float, p_max: float | None) -> dict:
    """Fig. 11 numbers of one condition (one m, one reading): P/P_max18, the MAE against our R_opt
    (from the series) and against 0.67, S_2min, the median R at 5 and 10 min, and the series."""
    s = _run_series(series, runs)
    return {
        "runs": runs,
        "series": s,
        "p_rel": runs.objects_collected.to_numpy(float) / p_max if p_max else np.full(len(runs), np.nan),
        "mae": np.array([mean_absolute_error(x.allocation_ratio, r_opt) for x in s]),
        "mae67": runs.mae.to_numpy(float),
        "s2": np.concatenate([_windows(x) for x in s]) if s else np.array([]),
        "early": [
            np.median([x.allocation_ratio[x.t <= minute * 60 + 1e-6].iloc[-1] for x in s]) if s else np.nan
            for minute in (5, 10)
        ],
        "switches": runs.switches_total.to_numpy(float),
    }


def _med(values) -> float:
    values = np.asarray(values, float)
    values = values[np.isfinite(values)]
    return float(np.median(values)) if len(values) else np.nan


def _section_first_role(
    t: pd.DataFrame, series: pd.DataFrame, r_opt: float, p_max: float | None, default: str
) -> tuple[list[str], dict]:
    """The three readings of the robots' first role side by side on Fig. 11's m = 50 and Fig. 13
    (the ``default``'s runs from fig11 and fig13, the others' from fig11_first and fig13_first),
    and which comes closest to the paper."""
    others = [r for r in FIRST_ROLES if r != default]
    lines = ["## The robots' first role: three readings on Fig. 11 (m = 50) and Fig. 13", ""]
    f11 = {default: t[(t.sweep == "fig11") & (t.m == 50)]}
    f11_8 = {default: t[(t.sweep == "fig11") & (t.m == 8)]}
    f13 = {default: t[t.sweep == "fig13"]}
    for role in others:
        f11[role] = t[(t.sweep == "fig11_first") & (t.m == 50) & (t.first_role == role)]
        f11_8[role] = t[(t.sweep == "fig11_first") & (t.m == 8) & (t.first_role == role)]
        f13[role] = t[(t.sweep == "fig13_first") & (t.first_role == role)]
    f11 = {r: g for r, g in f11.items() if len(g)}
    f11_8 = {r: g for r, g in f11_8.items() if len(g)}
    f13 = {r: g for r, g in f13.items() if len(g)}
    if len(f11) < 2 and len(f13) < 2:
        return lines + ["(not run: `swarm-mj sweep runs/brutschy2012/fig11_first.toml`, `fig13_first.toml`)", ""], {}
    lines += [
        "The paper places the robots at random in the nest (Sect. 5.1) and does not say their first role. "
        "The controller's `first_role` gives the readings the text allows: "
        + ", ".join(
            f"`{r}` ({ROLE_START[r]}" + ("; the default, used by every other section)" if r == default else ")")
            for r in FIRST_ROLES
        )
        + ". Everything else as in the Fig. 11 and Fig. 13 sections (same seeds, so the robots' start positions "
        "and first d^ are the same in each reading).",
        "",
    ]
    notes = [f"- {FIRST_ROLE_TEXT[r]} (`{r}`), Fig. 11 m = 50: {_runs_note(g)}" for r, g in f11.items()]
    if len(f11_8) > 1:
        notes += [f"- {FIRST_ROLE_TEXT[r]} (`{r}`), Fig. 11 m = 8: {_runs_note(g)}" for r, g in f11_8.items()]
    notes += [f"- {FIRST_ROLE_TEXT[r]} (`{r}`), Fig. 13: {_runs_note(g)}" for r, g in f13.items()]
    lines += ["Runs (the `fig11` rows: its m = 50 and m = 8 conditions):", "", *notes, ""]
    status = {}
    pm = "–" if p_max is None else f"{p_max:.1f}"
    dist11, dist13 = {}, {}
    st11, st_m = {}, {}
    for m in (50, 8):
        groups = {default: t[(t.sweep == "fig11") & (t.m == m)]}
        for role in others:
            groups[role] = t[(t.sweep == "fig11_first") & (t.m == m) & (t.first_role == role)]
        groups = {r: g for r, g in groups.items() if len(g)}
        if not groups or (m != 50 and len(groups) < 2):
            continue
        st = {r: _fig11_stats(g, series, r_opt, p_max) for r, g in groups.items()}
        ref = PAPER["fig11"][m]
        lines += [
            f"**Fig. 11, m = {m}**"
            + (" (the method's default m, a check that the first role does not move it)" if m == 8 else "")
            + f" (P/P_max18 with our P_max18 = {pm}; MAE against our R_opt = {r_opt:.2f} and against 0.67; "
            "25/50/75 %):",
            "",
            "| first role | P/P_max18 | MAE (our R_opt) | MAE (0.67) | S_2min (25/50/75 %, max) | S_tot | "
            "R at 5 / 10 min (median) | runs |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for r, v in st.items():
            s2 = f"{q(v['s2'], fmt='{:.0f}')}, {v['s2'].max():.0f}" if len(v["s2"]) else "–"
            lines.append(
                f"| {FIRST_ROLE_TEXT[r]} | {q(v['p_rel'])} | {q(v['mae'], fmt='{:.3f}')} | "
                f"{q(v['mae67'], fmt='{:.3f}')} | {s2} | {q(v['switches'], fmt='{:.0f}')} | "
                f"{v['early'][0]:.2f} / {v['early'][1]:.2f} | {len(v['runs'])} |"
            )
            if m == 50:
                dist11[r] = abs(_med(v["p_rel"]) - ref["p_rel"][1]) + abs(_med(v["mae"]) - ref["mae"][1])
        lines += [
            f"| paper | {'/'.join(f'{x:.2f}' for x in ref['p_rel'])} | {'/'.join(f'{x:.3f}' for x in ref['mae'])} "
            "| | (box plots) | | | 100 |",
            "",
        ]
        st_m[m] = st
        if m == 50:
            st11 = st
        else:
            lines += [
                f"m = 8: the largest difference from the default ({default}) in median P/P_max18 is "
                + f"{max(abs(_med(v['p_rel']) - _med(st[default]['p_rel'])) for v in st.values()):.2f}"
                + " and in median MAE "
                + f"{max(abs(_med(v['mae']) - _med(st[default]['mae'])) for v in st.values()):.3f}"
                + f" (the Fig. 11 m = 8 criterion, ± 0.05 of the paper's quantiles, is judged on {default} only).",
                "",
            ]
    st13 = {}
    if f13:
        st13 = {r: _fig13_stats(g, series, p_max) for r, g in f13.items()}
        span = next(iter(st13.values()))["span"] / 60
        lines += [
            f"**Fig. 13** (R: the mean of the last {span:g} min before the move and of the run; 25/50/75 %):",
            "",
            "| first role | R before the move | R at the end | runs whose R rose towards 0.67 | "
            f"objects in the {span:g} min before / after the move | P/P_max18 at 60 min | runs |",
            "|---|---|---|---|---|---|---|",
        ]
        for r, x in st13.items():
            lines.append(
                f"| {FIRST_ROLE_TEXT[r]} | {q(x['pre'])} | {q(x['post'])} | {x['share']:.0%} of {x['n']} | "
                f"{q(x['rate'][:, 0], fmt='{:.0f}')} / {q(x['rate'][:, 1], fmt='{:.0f}')} | {q(x['p_rel'])} | "
                f"{x['n']} |"
            )
            dist13[r] = (
                abs(_med(x["pre"]) - 0.5)
                + abs(_med(x["post"]) - 0.67)
                + abs(_med(x["p_rel"]) - PAPER["fig13_p_rel"][1])
                + max(0.0, 0.8 - x["share"])
            )
        lines += [
            '| paper | 0.5 (R_opt) | 0.67 (R_opt) | ("quickly adapts") | – | '
            + "/".join(f"{v:.2f}" for v in PAPER["fig13_p_rel"])
            + " | 100 |",
            "",
        ]
    lines += [
        "Closeness to the paper, the smaller the closer: for Fig. 11 m = 50 |median P/P_max18 − 0.68| + "
        "|median MAE (our R_opt) − 0.222|; for Fig. 13 |median R before − 0.5| + |median R at the end − 0.67| + "
        "|median P/P_max18 − 0.93| + the shortfall of the share of runs whose R rose from the 80 % the "
        "acceptance asks (0 at 80 % or more). A reading is *clearly* closer than the default when it is the closest on "
        "both figures with at most half the default's distance on each.",
        "",
        "| first role | distance, Fig. 11 m = 50 | distance, Fig. 13 | Fig. 11 m = 50 against the default: "
        "P/P_max18, MAE (Mann–Whitney p, two-sided) | Fig. 13 against the default: P/P_max18, end R "
        "(Mann–Whitney p, two-sided) |",
        "|---|---|---|---|---|",
    ]

    def _mw(a, b) -> str:
        a, b = np.asarray(a, float), np.asarray(b, float)
        a, b = a[np.isfinite(a)], b[np.isfinite(b)]
        return f"{mannwhitneyu(a, b).pvalue:.2g}" if len(a) > 1 and len(b) > 1 else "–"

    for r in FIRST_ROLES:
        if r in dist11 or r in dist13:
            d11 = f"{dist11[r]:.3f}" if r in dist11 else "–"
            d13 = f"{dist13[r]:.3f}" if r in dist13 else "–"
            p11 = p13 = "–"
            if r != default and r in st11 and default in st11:
                p11 = ", ".join(_mw(st11[r][k], st11[default][k]) for k in ("p_rel", "mae"))
            if r != default and r in st13 and default in st13:
                p13 = ", ".join(_mw(st13[r][k], st13[default][k]) for k in ("p_rel", "post"))
            lines.append(f"| {FIRST_ROLE_TEXT[r]} | {d11} | {d13} | {p11} | {p13} |")
    best11 = min(dist11, key=dist11.get) if dist11 else None
    best13 = min(dist13, key=dist13.get) if dist13 else None
    clear = (
        best11 is not None
        and best11 == best13
        and best11 != default
        and default in dist11
        and default in dist13
        and dist11[best11] <= dist11[default] / 2
        and dist13[best13] <= dist13[default] / 2
    )
    if clear:
        verdict = (
            f"`{best11}` ({FIRST_ROLE_TEXT[best11]}) is clearly closer to the paper on both figures; the default "
            f"stays `{default}` in this report until every section is re-run with it"
        )
    else:
        parts = []
        if best11:
            parts.append(f"Fig. 11 m = 50: `{best11}` ({FIRST_ROLE_TEXT[best11]})")
        if best13:
            parts.append(f"Fig. 13: `{best13}` ({FIRST_ROLE_TEXT[best13]})")
        verdict = (
            "closest to the paper: "
            + "; ".join(parts)
            + f"; no reading is clearly closer on both, so the default stays `{default}` ({FIRST_ROLE_TEXT[default]})"
        )
    # the figures' own checks per reading: Fig. 11 m = 8's six quantiles and m = 50's two orderings
    # against m = 8 (of the same first role), Fig. 13's two
    held = {}
    for r in FIRST_ROLES:
        s11 = {m: st_m[m][r] for m in (8, 50) if r in st_m.get(m, {})}
        c11 = [c for cs in fig11_checks(s11)[1].values() for c in cs] if len(s11) == 2 else []
        c13 = fig13_checks(st13[r]) if r in st13 else []
        if c11 or c13:
            held[r] = (sum(c11), len(c11), sum(c13), len(c13))
    if default in held:
        complete = [r for r in held if held[r][1::2] == held[default][1::2]]
        best = max(complete, key=lambda r: held[r][0] + held[r][2])
        each = ", ".join(f"`{r}` {h[0]}/{h[1]}, {h[2]}/{h[3]}" for r, h in held.items())
        more = best != default and sum(held[best][::2]) > sum(held[default][::2])
        checks = f"checks held (Fig. 11 m = 8 and 50, Fig. 13): {each}; " + (
            f"`{best}` holds more than the default, which stays `{default}` in this report until every section is "
            "re-run with it"
            if more
            else f"no reading holds more than the default, `{default}`"
        )
        verdict = checks + "; " + verdict
    beats = []
    for r in others:
        figs = [
            f
            for f, d in (("Fig. 11 m = 50", dist11), ("Fig. 13", dist13))
            if r in d and default in d and d[r] < d[default]
        ]
        if figs:
            beats.append(f"`{r}` on {' and '.join(figs)}")
    if beats:
        verdict += (
            "; closer than the default by these distances: "
            + ", ".join(beats)
            + " (whether by more than the seeds' scatter: the Mann–Whitney columns)"
        )
    lines += ["", verdict[0].upper() + verdict[1:] + ".", ""]
    ours, notes = [], {}
    if best11:
        each = "; ".join(f"{r} {_med(v['p_rel']):.2f}, {_med(v['mae']):.3f}" for r, v in st11.items())
        ours.append(f"Fig. 11 m = 50 (median P/P_max18, MAE): {each}; closest: {best11}")
        ran = [r for r in st11 if r != default]
        if ran:
            notes["fig11_m50"] = (
                "; first role "
                + ", ".join(
                    f"{r}: P/P_max18 {q(st11[r]['p_rel'])}, MAE {q(st11[r]['mae'], fmt='{:.3f}')}" for r in ran
                ),
                "; first role " + ", ".join(f"{r}: {_runs_note(st11[r]['runs'])}" for r in ran),
            )
    if best13:
        each = "; ".join(
            f"{r} {_med(x['pre']):.2f} → {_med(x['post']):.2f}, {x['share']:.0%}, {_med(x['p_rel']):.2f}"
            for r, x in st13.items()
        )
        ours.append(
            f"Fig. 13 (median R before → end, share of runs where R rose, median P/P_max18): {each}; closest: {best13}"
        )
        ran = [r for r in st13 if r != default]
        if ran:
            notes["fig13"] = (
                "; first role "
                + ", ".join(
                    f"{r}: R rose in {st13[r]['share']:.0%} (end R {q(st13[r]['post'])}), "
                    f"P/P_max18 {q(st13[r]['p_rel'])}"
                    for r in ran
                ),
                "; first role " + ", ".join(f"{r}: {_runs_note(st13[r]['sub'])}" for r in ran),
            )
    runs_txt = "; ".join(
        f"{fig}: " + ", ".join(f"`{r}` {_plural(len(g), 'runs')}" for r, g in d.items())
        for fig, d in (("Fig. 11 m = 50", f11), ("Fig. 13", f13))
        if d
    )
    status["first_role"] = (
        "first role (ours: the paper leaves it open)",
        "robots placed at random in the nest; first role not given (paper: Fig. 11 m = 50 P/P_max18 0.68, MAE "
        "0.222; Fig. 13 R → 0.67, P/P_max18 0.93)",
        "; ".join(ours),
        runs_txt,
        "–",
        f"the reading that holds the most of Fig. 11's (m = 8, 50) and Fig. 13's checks, and the closest by the "
        f"distances of the first-role section; the default ({default}) stays unless another holds more checks or is "
        "clearly closer on both figures",
        verdict,
        notes,
    )
    return lines, status


#: the method's readings the paper leaves open: (eq4, fold_switch_wait) -> name; the default first
READINGS = {
    ("printed", False): "Eq. 4 as printed (default)",
    ("printed", True): "as printed, fold",
    ("swapped", False): "Eq. 4 swapped",
    ("swapped", True): "swapped, fold",
}
#: the sweep of each figure's runs with a reading: the default's own, then the readings' sweeps
READING_SWEEPS = {
    "fig9": ("fig9", "fig9_eq4"),
    "fig11": ("fig11", "fig11_readings"),
    "fig13": ("fig13", "fig13_fold", "fig13_eq4"),
}


def _reading_runs(t: pd.DataFrame, fig: str, reading: tuple[str, bool], role: str) -> pd.DataFrame:
    """The runs of one figure with one reading of the method (every robot's first role ``role``,
    the default)."""
    eq4, fold = reading
    sweeps = READING_SWEEPS[fig][:1] if reading == ("printed", False) else READING_SWEEPS[fig][1:]
    return t[t.sweep.isin(sweeps) & (t.eq4 == eq4) & (t.fold_switch_wait == fold) & (t.first_role == role)]


def _section_readings(
    t: pd.DataFrame, series: pd.DataFrame, r_opt: float, p_max: float | None, role: str
) -> tuple[list[str], dict]:
    """The method's two open readings (Eq. 4's direction, a switch's wait folded into d^) on
    Fig. 11 (m = 0, 8, 50), Fig. 13 and Fig. 9 (the method's runs against fig9's single group),
    each against the figures' criteria."""
    lines = ["## The method's open readings: Eq. 4's direction and a switch's wait, on Figs. 11, 13 and 9", ""]
    found = {}
    single = t[(t.sweep == "fig9") & (t.controller == "single_group")]
    for reading in READINGS:
        f11 = _reading_runs(t, "fig11", reading, role)
        f13 = _reading_runs(t, "fig13", reading, role)
        f9 = _reading_runs(t, "fig9", reading, role)
        f9 = f9[f9.controller == "interface_delay"]
        if len(f11) or len(f13) or len(f9):
            found[reading] = (f11, f13, f9)
    if len(found) < 2:
        return lines + ["(not run: `swarm-mj sweep runs/brutschy2012/fig11_readings.toml`, `fig13_eq4.toml`)", ""], {}
    lines += [
        "Two parts of the method the paper leaves open, each a switch of the controller:",
        "",
        "- `eq4`: Eq. 4 as printed, r = d^_ij · max(d^_ij, d^_ji) / d^_ji, gives the robot whose own average "
        "delay is the higher the larger r, so it switches *later*; the text below Eq. 5 and Fig. 3b say those "
        'robots "switch already at small interface delays". `eq4 = "swapped"` reads Eq. 4 with the two delays '
        "swapped, r = d^_ji · max(d^_ji, d^_ij) / d^_ij: the robot with the higher own delay gets r = d^_ji "
        'and switches earlier, the one with the lower gets r = d^_ji² / d^_ij, "a low, although non-zero, '
        'probability of switching". Equal delays give the same r either way.',
        "- `fold_switch_wait`: whether a wait that ends in a switch updates d^ of the subtask left (the paper "
        'updates d^ "whenever a robot completes a subtask"; a switch completes none).',
        "",
        "Everything else as in the Fig. 11 and Fig. 13 sections (every robot first a harvester); the runs column "
        "gives each reading's seeds, and the notes above say which runs ran on earlier physics. "
        "Fig. 11's checks: m = 8's six quantiles within ± 0.05 of the paper's, m = 50's and m = 0's orderings "
        "against m = 8 (two each); Fig. 13's: R rose towards 0.67 in ≥ 80 % of the runs, median P/P_max18 "
        "within 0.05 of 0.93; Fig. 9's: the crossover with the single group (fig9's runs) within 22 ± 4 s. "
        "P/P_max18 with "
        + ("our P_max18" if p_max is None else f"our P_max18 = {p_max:.1f}")
        + f"; MAE against our R_opt = {r_opt:.2f}; medians, with 25/50/75 % where given.",
        "",
        "| reading | P/P_max18, m = 0 / 8 / 50 | MAE, m = 0 / 8 / 50 | S_2min median, m = 0 / 8 / 50 | "
        "Fig. 11 checks held | Fig. 13: R before → end | R rose towards 0.67 | Fig. 13: P/P_max18 | "
        "Fig. 13 checks held | Fig. 9 crossover | runs |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    held, adapt = {}, {}
    for reading, (f11, f13, f9) in found.items():
        stats = {}
        for m, g in f11.groupby("m"):
            stats[int(m)] = _fig11_stats(g, series, r_opt, p_max)
        med, checks11 = fig11_checks(stats)
        c11 = [c for m in (8, 50, 0) for c in checks11.get(m, [])]

        def per_m(i, fmt, med=med):
            return " / ".join(fmt.format(med[m][i]) if m in med else "–" for m in (0, 8, 50))

        st13 = _fig13_stats(f13, series, p_max) if len(f13) else None
        c13 = fig13_checks(st13) if st13 else []
        cross = crossover(_fig9_medians(pd.concat([f9, single]))) if len(f9) and len(single) else None
        c9 = [_crossover_holds(cross)] if len(f9) and len(single) else []
        held[reading] = (sum(c11), len(c11), sum(c13), len(c13), sum(c9), len(c9))
        adapt[reading] = (st13["share"], _med(st13["post"])) if st13 else None
        runs = [f"Fig. 11: {_runs_note(f11)}" if len(f11) else "", f"Fig. 13: {_runs_note(f13)}" if st13 else ""]
        runs.append(f"Fig. 9: {_runs_note(f9)}" if len(f9) else "")
        fig9_cell = ("none in the range run" if cross is None else f"{cross:.1f} s") if c9 else "–"
        lines.append(
            f"| {READINGS[reading]} | {per_m(0, '{:.2f}')} | {per_m(1, '{:.3f}')} | {per_m(2, '{:.0f}')} | "
            + (f"{sum(c11)} of {len(c11)}" if c11 else "–")
            + " | "
            + (
                f"{_med(st13['pre']):.2f} → {_med(st13['post']):.2f} | {st13['share']:.0%} of {st13['n']} | "
                f"{q(st13['p_rel'])} | {sum(c13)} of {len(c13)}"
                if st13
                else "– | – | – | –"
            )
            + f" | {fig9_cell} | {'; '.join(r for r in runs if r)} |"
        )
    lines += [
        "| paper | "
        + " / ".join(f"{PAPER['fig11'][m]['p_rel'][1]:.2f}" for m in (0, 8, 50))
        + " | "
        + " / ".join(f"{PAPER['fig11'][m]['mae'][1]:.3f}" for m in (0, 8, 50))
        + ' | (box plots) | | 0.5 → 0.67 | ("quickly adapts") | '
        + "/".join(f"{v:.2f}" for v in PAPER["fig13_p_rel"])
        + f" | | ≈ {PAPER['fig9_crossover']:.0f} s | 100 |",
        "",
    ]
    default = ("printed", False)

    def total(r):
        return held[r][0] + held[r][2] + held[r][4]

    complete = [r for r in held if held[r][1::2] == held[default][1::2]]
    best = max(complete, key=total) if complete else default
    each = "; ".join(
        f"{READINGS[r]}: "
        + ", ".join(
            f"{fig} {h[i]} of {h[i + 1]}" if h[i + 1] else f"{fig} not run"
            for i, fig in ((0, "Fig. 11"), (2, "Fig. 13"), (4, "Fig. 9"))
        )
        for r, h in held.items()
    )
    if best != default and total(best) > total(default):
        verdict = (
            f"{READINGS[best]} holds the most of the figures' checks ({each}); the default stays Eq. 4 as "
            "printed in this report until every section (Fig. 10 and the fidelity check among them) is re-run "
            "with it"
        )
    else:
        verdict = f"no reading holds more of the figures' checks than the default ({each}); it stays"
        tied = [r for r in complete if r != default and total(r) == total(default) and adapt.get(r)]
        if tied and adapt.get(default):
            verdict += "; as many as the default hold " + ", ".join(
                f"{READINGS[r]} (Fig. 13: R rose towards 0.67 in {adapt[r][0]:.0%} of the runs against the "
                f"default's {adapt[default][0]:.0%}, median end R {adapt[r][1]:.2f} against {adapt[default][1]:.2f})"
                for r in tied
            )
    lines += [verdict[0].upper() + verdict[1:] + ".", ""]
    status = {
        "readings": (
            "the method's open readings (ours: Eq. 4's direction, a switch's wait)",
            "Eq. 4 as printed; its text: the group with the higher delay switches earlier; d^ updated when a "
            "subtask completes",
            each,
            "; ".join(
                f"{READINGS[r]}: " + ", ".join(f"{_plural(len(g), 'runs')}" for g in fg if len(g))
                for r, fg in found.items()
            ),
            "–",
            "the reading that holds the most of Fig. 11's, Fig. 13's and Fig. 9's checks (the default stays unless "
            "another holds more)",
            verdict,
        )
    }
    return lines, status


def _section_search(t: pd.DataFrame, default: str) -> tuple[list[str], dict]:
    """The storers' search in the interface (``interface_search``): the runs of ``interface_search``
    (the reading other than the ``default``) against the default's runs of the same conditions,
    fixed allocations from fig8 and the method from fig12 (asymmetric arena, robots starting in the
    store area)."""
    sub = t[t.sweep == "interface_search"]
    lines = ["## The storers' search in the interface (ours: the paper leaves it open)", ""]
    if sub.empty:
        return lines + ["(not run: `swarm-mj sweep runs/brutschy2012/interface_search.toml`)", ""], {}
    other = "/".join(sorted(sub.interface_search.unique()))
    base = t[t.sweep.isin(["fig8", "fig12"]) & (t.arena == "asymmetric") & (t.start_zone == "store")]
    base = base[base.interface_search == default]
    lines += [
        "A storer waiting in the interface that sees no harvester turns on the spot where it stopped "
        '(`interface_search = "turn"`) or sweeps along the interface, turning back at an obstacle ahead '
        '(`"sweep"`); the paper says only that it searches (Sect. 5.1). Turning, a storer that stopped beyond '
        "its camera's 0.6 m from the harvesters waiting in the 2 m long interface stays there until another "
        f"robot comes by, which in a small swarm may be never. The default is {default} (every other section's "
        f"runs). {other.capitalize()}: {_runs_note(sub)}; {default}: the same conditions' runs of `fig8` (fixed) "
        "and `fig12` (the method). Median P (25/50/75 %):",
        "",
        "| controller | N | N_s | P, turn | runs | P, sweep | runs |",
        "|---|---|---|---|---|---|---|",
    ]
    keys = ["controller", "N", "n_store"]
    found = {}  # condition -> (turn runs, sweep runs)
    for key, g in sub.groupby(keys, dropna=False):
        ctrl, n, ns = key
        same = base[(base.controller == ctrl) & (base.N == n)]
        same = same[same.n_store == ns] if ctrl == "fixed_allocation" else same[same.sweep == "fig12"]
        found[key] = (same, g) if default == "turn" else (g, same)
        turn, swept = found[key]
        lines.append(
            f"| {ctrl} | {n} | {'–' if pd.isna(ns) else f'{ns:g}'} | {q(turn.objects_collected, fmt='{:.0f}')} | "
            f"{len(turn)} | {q(swept.objects_collected, fmt='{:.0f}')} | {len(swept)} |"
        )
    summary = []
    for n in sorted({k[1] for k in found if k[0] == "fixed_allocation"}):
        pair = [pd.concat([found[k][i] for k in found if k[0] == "fixed_allocation" and k[1] == n]) for i in (0, 1)]
        if all(len(x) for x in pair):
            a, b = (fixed_allocations(x) for x in pair)
            n_s = pair[1 if default == "turn" else 0].n_store
            summary.append(
                f"P_max{n} {a['p_max']:.0f} → {b['p_max']:.0f}, R_opt {a['r_opt']:.2f} → {b['r_opt']:.2f} ({other}: "
                f"N_s {n_s.min():g}–{n_s.max():g})"
            )
    for key, (turn, swept) in found.items():
        if key[0] == "interface_delay" and len(turn) and len(swept):
            summary.append(
                f"method N = {key[1]}: {_med(turn.objects_collected):.0f} → {_med(swept.objects_collected):.0f}"
            )
    lines += ["", "Turn → sweep, median P: " + "; ".join(summary) + ".", ""]
    if default == "turn":
        criterion = "a reading the paper leaves open: the default (turn) stays until every section is re-run with sweep"
        reading = (
            "sweeping along the interface, small swarms collect what turning on the spot leaves to chance "
            "(turn → sweep, median P: " + "; ".join(summary) + "); every other section's runs turn"
        )
    else:
        criterion = (
            "a reading the paper leaves open: the default (sweep) is the one under which small swarms do not deadlock"
        )
        reading = (
            "turning on the spot, small swarms deadlock where sweeping collects (turn → sweep, median P: "
            + "; ".join(summary)
            + "); every other section's runs sweep"
        )
    status = {
        "search": (
            "the storers' search in the interface (ours)",
            'storers "search for a harvester ready to transfer" (Sect. 5.1)',
            "turn → sweep, median P: " + "; ".join(summary),
            f"{other}: {_runs_note(sub)}; {default}: `fig8`, `fig12`",
            "–",
            criterion,
            reading,
        )
    }
    return lines, status


def _held_longest(x: pd.DataFrame, n: int) -> tuple[int, np.ndarray, np.ndarray, np.ndarray]:
    """One real-robot run's series: the storer count held longest over its last third, the share
    of the samples at each storer count over the whole run and over the last third, and the
    storer count at each sample."""
    end = float(x.t.iloc[-1])
    ns = np.rint(x.allocation_ratio.to_numpy(float) * n).astype(int)
    late = x.t.to_numpy(float) >= end - end / 3
    whole, last = np.bincount(ns, minlength=n + 1) / len(ns), np.bincount(ns[late], minlength=n + 1) / late.sum()
    return int(np.argmax(last)), whole, last, ns


def _real_speed(t: pd.DataFrame, speed: float) -> tuple[list[str], str, bool]:
    """The cruise-speed runs of the real-robot set-up (``real_robots_speed``): a table, a sentence
    on the speed nearest the paper's 40 objects against the one the run used, and whether the run
    used that speed."""
    cal = t[t.sweep == "real_robots_speed"]
    if cal.empty:
        return [], "", False
    lines = [
        f"Cruise speed ({_runs_note(cal)}): the paper does not give its s-bots' speed, only that they were slow and "
        "collected 40 objects in 90 min.",
        "",
        "| cruise speed (m/s) | objects in 90 min (min/median/max) | storers at the end (median) | switches (median) | "
        "runs |",
        "|---|---|---|---|---|",
    ]
    med = {}
    for v, g in cal.groupby("speed"):
        p = g.objects_collected.to_numpy(float)
        med[float(v)] = float(np.median(p))
        lines.append(
            f"| {v:g} | {p.min():.0f}/{np.median(p):.0f}/{p.max():.0f} | "
            f"{np.median(g.allocation_ratio_final * g.N):.1f} | {g.switches_total.median():.0f} | {len(g)} |"
        )
    best = min(med, key=lambda v: abs(np.log(max(med[v], 1.0) / PAPER["real_objects"])))
    text = (
        f"at {best:g} m/s the set-up collects a median {med[best]:.0f} objects in 90 min, the nearest of these speeds "
        f"to the paper's {PAPER['real_objects']}; the real-robot run cruises at {speed:g} m/s"
    )
    return lines + ["", text[0].upper() + text[1:] + ".", ""], text, bool(np.isclose(best, speed))


def _section_real_robots(t: pd.DataFrame, series: pd.DataFrame, figures: Path) -> tuple[list[str], dict]:
    sub = t[t.sweep == "real_robots"].sort_values("seed")
    lines = ["## Sect. 6: the real-robot set-up, simulated", ""]
    if sub.empty:
        return lines + ["(not run: `swarm-mj sweep runs/brutschy2012/real_robots_sweep.toml`)", ""], {}
    row = sub.iloc[0]
    n = int(row.N)
    storers = int(round(row.allocation_ratio_final * n))
    speed_lines, speed_text, calibrated = _real_speed(t, float(row.speed))
    lines += speed_lines
    s = _run_series(series, sub.iloc[:1])
    lines += [
        f"{_runs_note(sub)}; {row.objects} objects, first role {row.first_role}, start in the {row.start_zone} area, "
        f"cruise speed {row.speed:g} m/s, c_s = {row.switch_cost:g} s."
        + (f" The first run (seed {row.seed}), as the paper's single run:" if len(sub) > 1 else ""),
        "",
    ]
    held, all_store, s2_text, share_text, whole_22, p_thirds = storers, "–", "–", "", np.nan, ""
    if s:
        x = s[0]
        end = float(x.t.iloc[-1])
        full = x[x.allocation_ratio >= 1.0]
        all_store = f"first at {full.t.iloc[0] / 60:.1f} min" if len(full) else "never"
        w = _windows(x)
        third = max(len(w) // 3, 1)
        s2_text = (
            f"{w[:third].sum():.0f} in the first {third * WINDOW / 60:g} min, {w[-third:].sum():.0f} in the last "
            f"{third * WINDOW / 60:g} min"
        )
        held, whole, last, ns = _held_longest(x, n)
        lines += [
            "Share of the samples at each allocation (storers / harvesters):",
            "",
            "| storers | " + " | ".join(f"{k} / {n - k}" for k in range(n + 1)) + " |",
            "|---|" + "---|" * (n + 1),
            "| whole run | " + " | ".join(f"{v:.0%}" for v in whole) + " |",
            f"| last {end / 3 / 60:g} min | " + " | ".join(f"{v:.0%}" for v in last) + " |",
            "",
        ]
        share_text = f"; held longest over the last {end / 3 / 60:g} min: {held} / {n - held}"
        p_at = [float(x.objects_collected[x.t <= end * f + 1e-6].iloc[-1]) for f in (1 / 3, 2 / 3, 1.0)]
        p_thirds = f"{p_at[0]:.0f} / {p_at[1] - p_at[0]:.0f} / {p_at[2] - p_at[1]:.0f}"
        whole_22 = whole[n // 2] if n % 2 == 0 else np.nan
        lines += [
            f"Objects collected in each third of the run: {p_thirds}.",
            "",
        ]
        fig, axes = plt.subplots(1, 2, figsize=(10, 3.5))
        axes[0].plot(x.t / 60, x.objects_collected)
        axes[0].set_ylabel("P")
        axes[1].step(x.t / 60, ns, where="post")
        axes[1].set_ylabel("N_s (storers)")
        for ax in axes:
            ax.set_xlabel("time (min)")
        plots.save(fig, figures / "real_robots.png")
    lines += [
        f"{n} s-bots, {row.duration_min:g} min: {row.objects_collected:.0f} objects (paper: 40); at the end "
        f"{storers} storers / {n - storers} harvesters{share_text} (paper: 2 / 2 at the end); "
        f"{row.switches_total:.0f} switches ({s2_text}); the whole swarm storing: {all_store} (paper: Fig. 14d, "
        "the whole swarm switched to the store subtask, then back to 2 / 2). Figure `real_robots.png`: P and the "
        "number of storers over time.",
        "",
    ]
    objects = sub.objects_collected.to_numpy(float)
    p_med = float(np.median(objects))
    obj_ok = PAPER["real_objects"] / 2 <= p_med <= PAPER["real_objects"] * 2
    ours = (
        f"{storers} storers / {n - storers} harvesters at the end{share_text}; {row.switches_total:.0f} "
        f"switches; {row.objects_collected:.0f} objects"
    )
    if len(sub) > 1:
        helds = [_held_longest(x, n)[0] for x in _run_series(series, sub)]
        k = sum(h == n // 2 for h in helds)
        counts = ", ".join(f"{c} / {n - c} in {helds.count(c)}" for c in sorted(set(helds)))
        lines += [
            f"All {len(sub)} runs (seeds {_seeds(sub.seed)}): the allocation held longest over the last third "
            f"{counts}; objects {q(objects, fmt='{:.0f}')} (25/50/75 %); switches "
            f"{q(sub.switches_total, fmt='{:.0f}')}.",
            "",
        ]
        checks = [n == 4 and len(helds) == len(sub) and k >= len(sub) / 2, obj_ok]
        ours = (
            f"{n // 2} / {n - n // 2} held longest over the last third in {k} of {len(helds)} runs ({counts}); "
            f"objects {q(objects, fmt='{:.0f}')}; first run: {ours}"
        )
        crit = (
            "the allocation held longest over the last third of the run is 2 + 2 in at least half the runs, and the "
            "median objects within a factor 2 of 40"
        )
    else:
        checks = [held == 2 and n == 4, obj_ok]
        crit = (
            "the allocation held longest over the last third of the run is 2 + 2, and objects within a factor 2 of 40"
        )
    if not calibrated:
        why_p = (
            'objects: the real s-bots were slow ("due to the low wheel-speed") and ran 18 segments of 5 min '
            f"with recharges, ours cruise at {row.speed:g} m/s without stops, a speed not chosen for P"
        )
    else:
        why_p = (
            f"objects: the cruise speed was chosen for them ({speed_text}), so that check is met by construction; the "
            "real robots also ran 18 segments of 5 min with recharges, ours one uninterrupted run"
        )
    status = {
        "real": (
            "Sect. 6: real-robot set-up",
            PAPER["real"],
            ours,
            _runs_note(sub)
            + (
                f"; cruise speed: `real_robots_speed`, {_plural(len(t[t.sweep == 'real_robots_speed']), 'runs')}"
                if speed_text
                else ""
            ),
            _verdict(sum(checks), 2),
            crit,
            (
                f"{why_p}. Allocation: 4 robots, where one robot is 0.25 of R; the first run held 2 / 2 "
                f"{whole_22:.0%} of the samples and {held} / {n - held} longest over the last third, while the objects "
                "collected per third were" + ("" if not s else f" {p_thirds}")
            ),
            (
                f"the objects check is met by construction: the cruise speed was chosen for it ({speed_text}); the "
                "allocation is the test"
                if all(checks) and calibrated
                else ""
            ),
        )
    }
    return lines, status


def _section_fidelity(t: pd.DataFrame) -> tuple[list[str], dict]:
    sub = t[t.sweep == "fidelity_check"]
    lines = ["## Full against fast fidelity (the method, asymmetric arena)", ""]
    if sub.empty:
        return lines + ["(not run: `swarm-mj sweep runs/brutschy2012/fidelity_check.toml`)", ""], {}
    med = sub.groupby("fidelity")[["objects_collected", "allocation_ratio_final", "mae"]].median()
    runs = sub.groupby("fidelity").size()
    lines += [
        f"{_runs_note(sub, 'levels')}.",
        "",
        "| fidelity | P (25/50/75 %) | final R (25/50/75 %) | MAE (25/50/75 %) | S_tot (25/50/75 %) | runs |",
        "|---|---|---|---|---|---|",
    ]
    for f, g in sub.groupby("fidelity"):
        lines.append(
            f"| {f} | {q(g.objects_collected, fmt='{:.0f}')} | {q(g.allocation_ratio_final)} | "
            f"{q(g.mae, fmt='{:.3f}')} | {q(g.switches_total, fmt='{:.0f}')} | {runs[f]} |"
        )
    status = {}
    if {"full", "fast"} <= set(med.index):
        dp = abs(med.loc["full", "objects_collected"] / med.loc["fast", "objects_collected"] - 1)
        dr = abs(med.loc["full", "allocation_ratio_final"] - med.loc["fast", "allocation_ratio_final"])
        a, b = (sub[sub.fidelity == f] for f in ("full", "fast"))
        mw = ", ".join(
            f"{label} {mannwhitneyu(a[c], b[c], alternative='two-sided').pvalue:.2g}"
            for c, label in (
                ("objects_collected", "P"),
                ("allocation_ratio_final", "final R"),
                ("mae", "MAE"),
                ("switches_total", "S_tot"),
            )
        )
        n = int(sub.N.iloc[0])
        step = 1 / n  # R counts storers: it moves in steps of 1/N
        apart = round(dr / step)
        lines += [
            "",
            f"Median P differs by {dp:.1%}, median final R by {dr:.3f}"
            + (f" ({apart} storer{'s' if apart > 1 else ''} of {n}; R moves in steps of {step:.3f})" if apart else "")
            + f"; full against fast, Mann–Whitney p (two-sided): {mw}.",
            "",
        ]
        status["fidelity"] = (
            "fidelity check (ours)",
            "–",
            f"median P {dp:.1%} apart, final R {dr:.3f}",
            _runs_note(sub, "levels"),
            _verdict(int(dp <= 0.1) + int(dr <= 0.05), 2),
            "median P within 10 %, median final R within 0.05",
        )
        lines += _fidelity_fixed(t, med)
    return lines, status


def _fidelity_fixed(t: pd.DataFrame, method: pd.DataFrame) -> list[str]:
    """``fidelity_fixed``: the fixed allocations around the optimum at both levels, beside the
    method's median final R of each level (``method``: the fidelity check's medians by level)."""
    sub = t[t.sweep == "fidelity_fixed"]
    if sub.empty:
        return [
            "(the arena's own optimum at each level not run: `swarm-mj sweep runs/brutschy2012/fidelity_fixed.toml`)",
            "",
        ]
    n = int(sub.N.iloc[0])
    p = sub.groupby(["n_store", "fidelity"]).objects_collected.median().unstack("fidelity")
    lines = [
        "Is the difference the method's or the arena's? The fixed allocations around the optimum, no switching, "
        f"at both levels ({_runs_note(sub)}), median P:",
        "",
        "| N_s (R) | " + " | ".join(f"{f} P" for f in p.columns) + " |",
        "|---|" + "---|" * len(p.columns),
    ]
    for ns, row in p.iterrows():
        lines.append(f"| {ns:.0f} ({ns / n:.2f}) | " + " | ".join(f"{v:.0f}" for v in row) + " |")
    best = {f: float(p[f].idxmax()) for f in p.columns}
    lines += [
        "",
        "The best of these fixed allocations: "
        + ", ".join(f"{f} N_s = {ns:.0f} (R {ns / n:.2f})" for f, ns in best.items())
        + "; the method's median final R: "
        + ", ".join(f"{f} {method.loc[f, 'allocation_ratio_final']:.2f}" for f in p.columns if f in method.index)
        + ".",
    ]
    if {"full", "fast"} <= set(best) and {"full", "fast"} <= set(method.index):
        lines.append(_fidelity_fixed_reading(sub, p, best, method.allocation_ratio_final, n))
    return lines + [""]


def _fidelity_fixed_reading(
    sub: pd.DataFrame, p: pd.DataFrame, best: dict[str, float], r_method: pd.Series, n: int
) -> str:
    """What the fixed allocations of both levels say of the method's final R in each (``p``: median
    P by N_s and level, ``best``: each level's best N_s, ``r_method``: the method's median final R by level)."""
    if best["full"] != best["fast"]:
        more = best["full"] > best["fast"]
        agrees = more == (r_method["full"] > r_method["fast"])
        return f"Full 3D's own optimum lies at {'more' if more else 'fewer'} storers than the fast level's: " + (
            "the levels differ in the task's timing (how long a harvester and a storer take), and the method "
            "follows each level's arena."
            if agrees
            else "against the method's difference between the levels; the arena's timing does not explain it."
        )
    if r_method["full"] == r_method["fast"]:
        return "Both levels' fixed allocations peak at the same N_s, and the method ends at the same R in both."
    step = 1.0 if r_method["full"] > r_method["fast"] else -1.0
    ns, side = best["full"] + step, "more" if step > 0 else "fewer"
    if ns not in p.index:
        return f"Both levels' fixed allocations peak at the same N_s; one storer {side} was not run."
    cost = {f: 1 - p.loc[ns, f] / p.loc[best[f], f] for f in ("full", "fast")}
    a, b = (sub[(sub.n_store == ns) & (sub.fidelity == f)].objects_collected for f in ("full", "fast"))
    pval = mannwhitneyu(a, b, alternative="two-sided").pvalue
    said = (
        f"Both levels' fixed allocations peak at N_s = {best['full']:.0f}; one storer {side} (N_s = {ns:.0f}) costs "
        f"full 3D {cost['full']:.1%} of its peak and the fast level {cost['fast']:.1%} (P at N_s = {ns:.0f}, full "
        f"against fast: Mann–Whitney p {pval:.2g}, {len(a)} and {len(b)} runs)"
    )
    if cost["full"] < cost["fast"]:
        return (
            said + f": full 3D's optimum is flatter towards {side} storers, so the point where its robots' delays "
            f"balance, where the method settles, likely lies nearer {ns:.0f} storers of {n}. The levels differ in "
            "the task's timing on that side, which the method likely follows, rather than the switching being at fault."
        )
    return said + ": the arena's timing does not explain the method's difference between the levels."


#: the likely reasons, shown where a row is not reproduced and its section gives none
REASONS = {
    "fig9": "our transfer costs (the storers' camera search of the interface, the 2 s transfer, the interface "
    "delay) differ from the paper's, and they set where a single group stops winning; few seeds per point",
    "fig11_m0": "see the S_2min and P/P_max18 columns of the Fig. 11 section",
    "fig11_m8": "our P_max18 and R_opt come from few Table 1 seeds, which moves P/P_max18 and the MAE against our "
    "R_opt; the MAE against the paper's 0.67 is in the Fig. 11 table too",
    "fig11_m50": "with m = 50 the robots hardly switch, so the allocation stays near the one they start with: "
    "the paper does not say its robots' first role; ours start as harvesters (first_role = harvest), and the "
    "first-role section gives m = 50's numbers when they start as storers or half and half at random",
    "fig12": "few seeds per N (the paper ran 100)",
}
STATUS_ORDER = [
    ("t1_asymmetric_r", "Table 1, asymmetric: R_opt"),
    ("t1_asymmetric_p", "Table 1, asymmetric: P_max18"),
    ("t1_symmetric_r", "Table 1, symmetric: R_opt"),
    ("t1_symmetric_p", "Table 1, symmetric: P_max18"),
    ("t1_layout", "Table 1, asymmetric: which side is long (ours: the text and Table 1 disagree)"),
    ("fig8", "Fig. 8"),
    ("fig9", "Fig. 9: crossover"),
    ("fig10", "Fig. 10: m × k"),
    ("fig11_m0", "Fig. 11, m = 0"),
    ("fig11_m8", "Fig. 11, m = 8"),
    ("fig11_m50", "Fig. 11, m = 50"),
    ("fig12", "Fig. 12: swarm size"),
    ("fig13", "Fig. 13: adaptivity"),
    ("first_role", "first role (ours: the paper leaves it open)"),
    ("readings", "the method's open readings (ours: Eq. 4's direction, a switch's wait)"),
    ("search", "the storers' search in the interface (ours)"),
    ("real", "Sect. 6: real-robot set-up"),
    ("fidelity", "fidelity check (ours)"),
]


def _made(study: Path, t: pd.DataFrame) -> list[str]:
    """The commands behind the tables, one per sweep, and the run times."""
    files = _sweep_files(study)
    lines = [
        "## How these numbers were made",
        "",
        "The sweep files hold the paper's designs (100 seeds, the full grids); the runs behind this report are "
        "reduced. From the tables, the commands that made them (`OUT` any folder), then "
        f"`swarm-mj report runs/{study.name} --from OUT/...`:",
        "",
        "```bash",
    ]
    for name in sorted(t.sweep.unique()):
        sub = t[t.sweep == name]
        # conditions run at different seeds (a sweep extended in parts): one command per part
        seeds = sub.groupby("overrides").seed.agg(lambda x: tuple(sorted(set(x))))
        parts = sorted(set(seeds), key=lambda x: (-len(x), x))
        for i, part in enumerate(parts):
            command = _command(study, name, sub[sub.overrides.isin(seeds.index[seeds == part])], files)
            lines.append(command if i == 0 else command.replace(f"--out OUT/{name}", f"--out OUT/{name}_{i + 1}"))
    lines += ["```", ""]
    failed = t[t.status != "ok"]
    if len(failed):
        lines += [
            "Runs that failed (not in the results): "
            + "; ".join(f"`{r.sweep}` {r.run_id}: {r.error}" for r in failed.itertuples())
            + ".",
            "",
        ]
    t = t[t.status == "ok"]
    if len(t):
        wall = t.groupby(["sweep", "fidelity", "N"]).wall_seconds.median()
        lines += [
            "Median wall time per run (one worker, on a 2-core machine shared with other jobs): "
            + "; ".join(f"{s} ({f}, N = {n}) {w:.0f} s" for (s, f, n), w in wall.items())
            + ".",
            "",
            *_full_designs(study, t, files),
        ]
    return lines


#: single-threaded workers of the cluster the full designs' times are given for
CLUSTER_WORKERS = 100


def _full_designs(study: Path, t: pd.DataFrame, files: dict) -> list[str]:
    """How long each sweep file's full design (the paper's) takes: its runs times the median wall time of
    the runs of it in the tables (one worker), here with two workers and on a cluster."""

    def on_cluster(hours: float) -> str:
        minutes = 60 * hours / CLUSTER_WORKERS
        return f"{minutes:.0f} min" if minutes >= 1 else "under a minute"

    parts, total = [], 0.0
    for name, (file, _) in sorted(files.items()):
        sub = t[t.sweep == name]
        if sub.empty:
            continue
        n = len(load_sweep(study / file).runs)
        hours = n * sub.wall_seconds.median() / 3600
        total += hours
        parts.append(
            f"`{file}` {n} runs, {hours:.1f} h of one worker ({hours / 2:.1f} h here with two, "
            f"{on_cluster(hours)} on {CLUSTER_WORKERS})"
        )
    if not parts:
        return []
    return [
        "The full designs (every sweep file as it stands, the paper's seeds and grids), each at the median wall "
        "time of its runs above (sizes of N mixed, so a rough figure): "
        + "; ".join(parts)
        + f"; in all {total:.0f} h of one worker ({total / 2 / 24:.1f} days here, {on_cluster(total)} on "
        f"{CLUSTER_WORKERS}). On a Dask cluster (`swarm-mj sweep FILE --out OUT --scheduler tcp://HOST:8786`) "
        f"the runs are independent, so {CLUSTER_WORKERS} single-threaded workers take at best "
        f"1/{CLUSTER_WORKERS} of one worker's time.",
        "",
    ]


def write_report(study: Path, outputs: list[Path], figures: Path) -> Path:
    """Extract ``outputs`` into ``study``/results, then write ``study``/REPORT.md from the results."""
    study, figures = Path(study), Path(figures)
    figures.mkdir(parents=True, exist_ok=True)
    results = study / "results"
    extract(study, [Path(o) for o in outputs], results)
    everything, series = load_tables(results)
    search, role = (CONTROLLERS["interface_delay"].PARAMS[k] for k in ("interface_search", "first_role"))
    # one reading of the storers' search for every section; the search section sets the other against it
    everything = everything[~_unread(everything, search)]
    t = everything[everything.status == "ok"]
    t1_lines, st_t1, t1 = _section_table1(t, figures)
    # the asymmetric arena's R_opt and P_max18 for Figs. 11 and 13: ours from Table 1 where it was run
    asym = t1.get("asymmetric", {})
    r_opt, p_max = asym.get("r_opt", ARENA_RATIO["asymmetric"]), asym.get("p_max") or None
    fig8_lines, st_fig8, p_max_n = _section_fig8(t, figures)
    st_t1 = {k: v for k, v in st_t1.items() if k != "fig8" or not st_fig8}  # Fig. 8's own runs, where run
    sections = [
        (t1_lines, st_t1),
        (fig8_lines, st_fig8),
        _section_fig9(t, figures),
        _section_fig10(t, figures, t1),
        _section_fig11(t, series, figures, r_opt, p_max),
        _section_fig12(t, figures, p_max_n),
        _section_fig13(t, series, figures, p_max),
        _section_first_role(t, series, r_opt, p_max, role),
        _section_readings(t, series, r_opt, p_max, role),
        _section_search(t, search),
        _section_real_robots(t, series, figures),
        _section_fidelity(t),
    ]
    status = {k: v for _, st in sections for k, v in st.items()}
    if "first_role" in status:  # the other readings of the first role, beside the default's numbers
        *row, notes = status["first_role"]
        status["first_role"] = tuple(row)
        for key, (ours, runs) in notes.items():
            if key in status:
                status[key] = status[key][:2] + (status[key][2] + ours, status[key][3] + runs) + status[key][4:]
    lines = [
        "# Brutschy et al. 2012 in swarm_mj: reproduction report",
        "",
        f"Generated by `swarm-mj report runs/{study.name} [--from OUT/...]` from the tables in "
        f"`runs/{study.name}/results/` (`runs.csv.gz`: a row per run, its condition and final metrics; "
        "`series.csv.gz`: P, R and the switches at every sample of the Fig. 11, Fig. 13 and real-robot runs). "
        "Figures go to the `--figures` folder, named below. Quantiles are written 25/50/75 % (1/25/50/75/99 % "
        "where the paper does).",
        "",
        "## Status",
        "",
        "Each row: the paper's value, ours, the runs behind it, and the verdict with its criterion "
        "(*reproduced*: every check of the criterion holds; *partly*: some do; *not reproduced*: none; "
        "*not run*: no runs in the tables). The paper used 100 runs per condition; **ours are fewer** (the runs "
        "column), so a verdict is only as strong as those runs.",
        "",
        "| result | paper | ours | runs | verdict | criterion |",
        "|---|---|---|---|---|---|",
    ]
    for key, label in STATUS_ORDER:
        if key in status:
            name, paper, ours, runs, verdict, crit = status[key][:6]
            lines.append(f"| {name} | {paper} | {ours} | {runs} | {verdict} | {crit} |")
        else:
            lines.append(f"| {label} | – | – | – | not run | – |")
    lines.append("")
    failing = [(k, status[k]) for k, _ in STATUS_ORDER if k in status and status[k][4] not in ("*reproduced*", "–")]
    caveats = [(k, v) for k, v in ((k, status.get(k)) for k, _ in STATUS_ORDER) if v and len(v) > 7 and v[7]]
    if caveats:
        lines += ["Reproduced by the letter of the criterion, with a caveat:", ""]
        lines += [f"- **{v[0]}**: {v[7]}." for _, v in caveats]
        lines.append("")
    if failing:
        lines += ["Where a criterion is not met, the likely reason:", ""]
        lines += [
            f"- **{v[0]}** ({v[4]}): {v[6] if len(v) > 6 and v[6] else REASONS.get(k, 'see its section')}."
            for k, v in failing
        ]
        lines.append("")
    open_questions = [v for k, v in status.items() if v[4] == "–" and len(v) > 6 and v[6]]
    if open_questions:
        lines += ["Readings the paper leaves open, tried against its results:", ""]
        lines += [f"- **{v[0]}**: {v[6]}." for v in open_questions]
        lines.append("")
    lines += _made(study, everything)
    notes = study / "REPORT_NOTES.md"
    if notes.exists():
        lines += notes.read_text().rstrip("\n").splitlines() + [""]
    for section, _ in sections:
        lines += section
    out = study / "REPORT.md"
    out.write_text("\n".join(lines).rstrip("\n") + "\n")
    return out
