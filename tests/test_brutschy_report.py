"""The Brutschy 2012 report's result tables: regeneration from the committed tables, byte for
byte; extraction of sweep outputs (an output replaces the rows it ran again, keeps the others); S_2min and
the Fig. 9 crossover by hand."""

from __future__ import annotations

import importlib
import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from conftest import cli
from swarm_mj.controllers.interface_delay import INTERFACE_SEARCHES, switch_probability

from swarm_mj.registry import CONTROLLERS

b12 = importlib.import_module("swarm_mj.reports.brutschy2012")  # the package's name is the report function

STUDY = Path(__file__).resolve().parent.parent / "runs" / "brutschy2012"


def test_brutschy_report_regenerates_from_the_committed_tables(tmp_path):
    """runs/brutschy2012/REPORT.md is what `swarm-mj report runs/brutschy2012` writes from the
    tables committed beside it, byte for byte."""
    assert (STUDY / "results" / "runs.csv.gz").exists()
    study = tmp_path / "brutschy2012"
    shutil.copytree(STUDY, study)
    assert cli("report", study, "--figures", tmp_path / "figures") == 0
    assert (study / "REPORT.md").read_bytes() == (STUDY / "REPORT.md").read_bytes()
    assert (tmp_path / "figures" / "fig13_adaptivity.png").stat().st_size > 1000
    size = sum(p.stat().st_size for p in (STUDY / "results").iterdir())
    assert size < 5_000_000  # a few MB at most


def _fake_output(out: Path, seeds: list[int], ms: list[float], p: float, search: str | None = None) -> Path:
    """A finished fig11 sweep output without simulating: P = p + seed, R = 0.5 then 0.75, one
    switch every minute (the storers' ``search`` set in the grid where given)."""
    (out / "series").mkdir(parents=True)
    extra = {"swarm.0.params.interface_search": search} if search else {}
    points = [{"swarm.0.params.m": m, **extra} for m in ms]
    sweep = {"name": "fig11", "base": "asymmetric.toml", "keys": list(points[0]), "points": points}
    (out / "sweep.json").write_text(json.dumps({**sweep, "seeds": seeds, "metrics": ["objects_collected"]}))
    rows = []
    t = np.arange(0.0, 3600.0 + 1e-9, 5.0)
    for i, m in enumerate(ms):
        for s in seeds:
            rid = f"p{i:04d}-s{s:04d}"
            rows.append(
                {
                    "run_id": rid,
                    "point": i,
                    "seed": s,
                    "swarm.0.params.m": m,
                    **extra,
                    "objects_collected": p + s,
                    "allocation_ratio_final": 0.75,
                    "mae": 0.1,
                    "switches_total": 60.0,
                    "wall_seconds": 1.0,
                    "status": "ok",
                    "error": "",
                }
            )
            pd.DataFrame(
                {
                    "t": t,
                    "objects_collected": t / 10.0,
                    "allocation_ratio": np.where(t < 1800, 0.5, 0.75),
                    "switches": np.floor(t / 60.0),
                }
            ).to_parquet(out / "series" / f"{rid}.parquet")
    pd.DataFrame(rows).to_parquet(out / "runs.parquet")
    return out


def test_extract_replaces_the_runs_it_ran_again_and_keeps_the_others(tmp_path):
    study = tmp_path / "brutschy2012"
    shutil.copytree(STUDY, study)
    shutil.rmtree(study / "results", ignore_errors=True)
    first = _fake_output(tmp_path / "a", [1, 2, 3], [0.0, 8.0], 100.0)
    assert cli("report", study, "--from", first, "--figures", tmp_path / "f") == 0
    runs, series = b12.load_tables(study / "results")
    assert len(runs) == 6 and set(runs.m) == {0.0, 8.0} and set(runs.sweep) == {"fig11"}
    assert len(series) == 6 * 721
    # the conditions come from the base file: the asymmetric arena, 18 s-bots, k = 1
    assert set(runs.arena) == {"asymmetric"} and set(runs.N) == {18} and set(runs.k) == {1.0}
    # the same grid again at seeds 1, 2 and 4: those rows replaced or added, seed 3's kept
    second = _fake_output(tmp_path / "b", [1, 2, 4], [0.0, 8.0], 200.0)
    assert cli("report", study, "--from", second, "--figures", tmp_path / "f") == 0
    runs, series = b12.load_tables(study / "results")
    assert len(runs) == 8 and len(series) == 8 * 721
    by_seed = runs[runs.m == 8.0].set_index("seed").objects_collected
    assert by_seed.to_dict() == {1: 201.0, 2: 202.0, 3: 103.0, 4: 204.0}
    assert set(series.run_id) == set(runs.run_id)
    text = (study / "REPORT.md").read_text()
    assert "| Fig. 11, m = 8 |" in text and "| Table 1, asymmetric: R_opt | – | – | – | not run | – |" in text
    assert "swarm-mj sweep runs/brutschy2012/fig11.toml --out OUT/fig11 --repetitions 4 --grid " in text
    # a regeneration from the tables alone writes the same report
    before = (study / "REPORT.md").read_bytes()
    assert cli("report", study, "--figures", tmp_path / "f") == 0
    assert (study / "REPORT.md").read_bytes() == before
    # another grid of a sweep with series (a reduced design): its run ids name other conditions,
    # so it replaces the sweep's rows and series instead of mixing them
    third = _fake_output(tmp_path / "c", [1], [50.0], 300.0)
    b12.extract(study, [third], study / "results")
    runs, series = b12.load_tables(study / "results")
    assert list(runs.m) == [50.0] and list(runs.objects_collected) == [301.0]
    assert len(series) == 721 and set(series.run_id) == set(runs.run_id)


def test_the_report_reads_one_storers_search_and_the_tables_keep_only_it(tmp_path):
    """Every section reads the runs of the default ``interface_search``; rows of the other search
    leave the tables (outside the interface_search sweep, the comparison)."""
    default = CONTROLLERS["interface_delay"].PARAMS["interface_search"]
    other = next(s for s in INTERFACE_SEARCHES if s != default)
    study = tmp_path / "brutschy2012"
    shutil.copytree(STUDY, study)
    shutil.rmtree(study / "results", ignore_errors=True)
    first = _fake_output(tmp_path / "a", [1, 2, 3], [0.0, 8.0], 100.0, search=default)
    assert cli("report", study, "--from", first, "--figures", tmp_path / "f") == 0
    runs, series = b12.load_tables(study / "results")
    assert len(runs) == 6 and set(runs.interface_search) == {default} and len(series) == 6 * 721
    assert "--out OUT/fig11 " in (study / "REPORT.md").read_text()
    # the other search at seed 4: its rows go, the default's stay
    second = _fake_output(tmp_path / "b", [4], [0.0, 8.0], 200.0, search=other)
    assert cli("report", study, "--from", second, "--figures", tmp_path / "f") == 0
    runs, series = b12.load_tables(study / "results")
    assert len(runs) == 6 and set(runs.interface_search) == {default} and 204.0 not in set(runs.objects_collected)
    assert set(series.run_id) == set(runs.run_id) and len(series) == 6 * 721
    # committed rows of another sweep under the other search (from before a change of the default)
    # are dropped at the next extract, with their series; those of the interface_search sweep stay
    runs, series = b12.load_tables(study / "results")
    old = pd.concat(
        [runs.assign(sweep=name, interface_search=other) for name in ("fig11_readings", "interface_search")]
        # the interface_search sweep's rows of the default search: no section reads them either
        + [runs.assign(sweep="interface_search", interface_search=default, overrides="{}")]
    )
    pd.concat([runs, old]).to_csv(study / "results" / "runs.csv.gz", index=False)
    pd.concat([series, series.assign(sweep="fig11_readings")]).to_csv(study / "results" / "series.csv.gz", index=False)
    b12.extract(study, [first], study / "results")
    runs, series = b12.load_tables(study / "results")
    assert runs.groupby("sweep").interface_search.unique().map(list).to_dict() == {
        "fig11": [default],
        "interface_search": [other],
    }
    assert set(series.sweep) == {"fig11"}


def test_switches_per_two_minute_window_by_hand():
    t = np.arange(0.0, 600.0 + 1e-9, 5.0)
    # switches at 10 s, 130 s and 135 s, then none: cumulative counts sampled every 5 s
    switches = (t >= 10).astype(float) + (t >= 130) + (t >= 135)
    s = pd.DataFrame({"t": t, "switches": switches})
    assert list(b12._windows(s)) == [1.0, 2.0, 0.0, 0.0, 0.0]
    assert list(b12._windows(s, 120.0, 360.0)) == [2.0, 0.0]


def test_crossover_interpolates_between_grid_points():
    med = pd.DataFrame(
        {"interface_delay": [370.0, 370.0, 370.0], "single_group": [500.0, 400.0, 300.0]}, index=[10.0, 20.0, 30.0]
    )
    assert b12.crossover(med) == 23.0
    assert b12.crossover(med.assign(single_group=[300.0, 300.0, 300.0])) is None


def _hand_run(sweep: str, rid: str, fig: str, p: float, r: tuple[float, float], switches, **fields):
    """One hand-made run of a Fig. 11 or Fig. 13 sweep: its row (P = ``p``) and its series (P
    rising linearly, R = r[0] before 1800 s and r[1] after, the cumulative ``switches``)."""
    t = np.arange(0.0, 3600.0 + 1e-9, 5.0)
    row = {"sweep": sweep, "run_id": rid, "objects_collected": p, "mae": 0.1, "mae_before": 0.1, "mae_after": 0.1}
    row |= {"switches_total": 5.0, "duration_min": 60.0, "fidelity": "fast"}
    row |= {"interface_move_time": 1800.0 if fig == "fig13" else np.nan, **fields}
    frame = pd.DataFrame(
        {"sweep": sweep, "run_id": rid, "t": t, "objects_collected": p * t / 3600.0}
        | {"allocation_ratio": np.where(t < 1800, r[0], r[1]), "switches": switches(t)}
    )
    return row, frame


def _first_role_tables(f11: dict, f13: dict, default: str = "store") -> tuple[pd.DataFrame, pd.DataFrame]:
    """Runs and series of the first-role comparison by hand: per reading, Fig. 11 m = 50 runs
    (P, constant R) and Fig. 13 runs (P, R before and after the move at 1800 s), 3 seeds each;
    the ``default``'s in fig11 and fig13, the others' in fig11_first and fig13_first."""
    rows, frames = [], []
    for fig, table in (("fig11", f11), ("fig13", f13)):
        for role, (p, r_pre, r_post) in table.items():
            sweep = fig if role == default else f"{fig}_first"
            for seed in (1, 2, 3):
                row, frame = _hand_run(
                    sweep, f"{role}-s{seed}", fig, p, (r_pre, r_post), lambda t: 0.0,
                    overrides=json.dumps({"first_role": role}), m=50.0 if fig == "fig11" else 8.0,
                    first_role=role, seed=seed,
                )  # fmt: skip
                rows.append(row)
                frames.append(frame)
    return pd.DataFrame(rows), pd.concat(frames)


def test_first_role_section_names_the_closest_reading_and_keeps_the_default():
    # Fig. 11 m = 50 (P_max18 400, R_opt 0.6): harvest hits the paper's 0.68 and MAE 0.222;
    # Fig. 13: random holds 0.5 before the move and reaches 0.67 with P/P_max18 0.93
    f11 = {"store": (360.0, 0.6, 0.6), "harvest": (272.0, 0.378, 0.378), "random": (360.0, 0.6, 0.6)}
    f13 = {"store": (300.0, 0.5, 0.5), "harvest": (300.0, 0.5, 0.5), "random": (372.0, 0.5, 0.67)}
    t, series = _first_role_tables(f11, f13)
    lines, status = b12._section_first_role(t, series, 0.6, 400.0, "store")
    text = "\n".join(lines)
    assert "| all harvesters | 0.68/0.68/0.68 | 0.222/0.222/0.222 |" in text
    assert "| half and half at random | 0.50/0.50/0.50 | 0.67/0.67/0.67 | 100% of 3 |" in text
    verdict = status["first_role"][6]
    assert "Fig. 11 m = 50: `harvest`" in verdict and "Fig. 13: `random`" in verdict
    assert "the default stays `store`" in verdict and "clearly" in verdict
    assert status["first_role"][4] == "–"
    # one reading far closer on both figures: said to be clearly closer (the default is not changed here)
    f13["harvest"] = f13["random"]
    t, series = _first_role_tables(f11, f13)
    _, status = b12._section_first_role(t, series, 0.6, 400.0, "store")
    verdict = status["first_role"][6]
    assert "; `harvest` (all harvesters) is clearly closer to the paper on both" in verdict
    # Fig. 13's two checks (R rose in 80 %, P/P_max18 0.93) hold for harvest and random, not store (no m = 8 runs)
    assert verdict.startswith("checks held (Fig. 11 m = 8 and 50, Fig. 13): `store` 0/0, 0/2, `harvest` 0/0, 2/2, ")
    assert "`harvest` holds more than the default, which stays `store`" in verdict
    # the same runs with harvest the default (its runs in fig11 and fig13): it is the closest and stays
    t, series = _first_role_tables(f11, f13, default="harvest")
    lines, status = b12._section_first_role(t, series, 0.6, 400.0, "harvest")
    assert "`harvest` (every robot a harvester, R = 0; the default, used by every other section)" in "\n".join(lines)
    assert status["first_role"][6].endswith(
        "no reading is clearly closer on both, so the default stays `harvest` (all harvesters)"
    )


def _readings_tables(f11: dict, f13: dict, f9: dict | None = None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Runs and series of the method-readings comparison by hand, 3 seeds each: per reading
    (eq4, fold), Fig. 11 runs per m (P, constant R, one switch every ``every`` min) and Fig. 13
    runs (P, R before and after the move at 1800 s); ``f9``: per reading the method's P at c_s =
    10, 30 s, beside a single group collecting 400 and 300 (no series)."""
    rows, frames = [], []
    cases = [("fig11", r, m, v) for r, by_m in f11.items() for m, v in by_m.items()]
    cases += [("fig13", r, 8.0, v) for r, v in f13.items()]
    for fig, (eq4, fold), m, (p, r_pre, r_post, every) in cases:
        default = (eq4, fold) == ("printed", False)
        sweep = fig if default else {"fig11": "fig11_readings", "fig13": "fig13_eq4"}[fig]
        for seed in (1, 2, 3):
            row, frame = _hand_run(
                sweep, f"{eq4}-{fold}-{m:g}-s{seed}", fig, p, (r_pre, r_post),
                (lambda t, every=every: np.floor(t / (60.0 * every))) if every else (lambda t: 0.0),
                overrides=json.dumps({"eq4": eq4, "fold": fold, "m": m}), m=m, first_role="store", eq4=eq4,
                fold_switch_wait=fold, seed=seed,
            )  # fmt: skip
            rows.append(row | {"controller": "interface_delay"})
            frames.append(frame)
    f9 = {("single", False): (400.0, 300.0)} | (f9 or {})
    for (eq4, fold), ps in f9.items():
        single = eq4 == "single"
        sweep = "fig9" if single or (eq4, fold) == ("printed", False) else "fig9_eq4"
        for cs, p in zip((10.0, 30.0), ps, strict=True):
            for seed in (1, 2, 3):
                rows.append(
                    {"sweep": sweep, "run_id": f"{eq4}-{cs:g}-s{seed}", "overrides": json.dumps({"eq4": eq4, "cs": cs})}
                    | {"controller": "single_group" if single else "interface_delay", "switch_cost": cs, "seed": seed}
                    | {"objects_collected": p, "eq4": "printed" if single else eq4, "fold_switch_wait": fold}
                    | {"first_role": "store", "duration_min": 60.0, "fidelity": "fast"}
                )
    return pd.DataFrame(rows), pd.concat(frames)


def test_readings_section_counts_each_readings_checks():
    # P_max18 400, R_opt 0.6. The default meets Fig. 11 (m = 8 at the paper's 0.95 and MAE 0.067,
    # m = 50 and m = 0 below it, m = 0 switching more) but not Fig. 13; the swapped reading meets
    # both, except m = 0's switches.
    good11 = {0.0: (324.0, 0.709, 0.709, 1), 8.0: (380.0, 0.667, 0.667, 0), 50.0: (272.0, 0.822, 0.822, 0)}
    f11 = {("printed", False): good11, ("swapped", False): {**good11, 0.0: (324.0, 0.709, 0.709, 0)}}
    f13 = {("printed", False): (300.0, 0.5, 0.5, 0), ("swapped", False): (372.0, 0.5, 0.67, 0)}
    t, series = _readings_tables(f11, f13)
    lines, status = b12._section_readings(t, series, 0.6, 400.0, "store")
    text = "\n".join(lines)
    assert "| Eq. 4 as printed (default) | 0.81 / 0.95 / 0.68 | 0.109 / 0.067 / 0.222 | 2 / 0 / 0 | 10 of 10 |" in text
    assert "| 0.50 → 0.50 | 0% of 3 | 0.75/0.75/0.75 | 0 of 2 |" in text
    assert "| Eq. 4 swapped | 0.81 / 0.95 / 0.68 | 0.109 / 0.067 / 0.222 | 0 / 0 / 0 | 9 of 10 |" in text
    assert "| 0.50 → 0.67 | 100% of 3 | 0.93/0.93/0.93 | 2 of 2 |" in text
    verdict = status["readings"][6]
    assert verdict.startswith("Eq. 4 swapped holds the most of the figures' checks")
    assert "the default stays Eq. 4 as printed" in verdict and status["readings"][4] == "–"
    # the default ahead: it stays, and a reading run on one figure only is not counted
    f13[("swapped", False)] = f13[("printed", False)]
    f13[("printed", True)] = (372.0, 0.5, 0.67, 0)
    t, series = _readings_tables(f11, f13)
    _, status = b12._section_readings(t, series, 0.6, 400.0, "store")
    assert status["readings"][6].startswith("no reading holds more of the figures' checks than the default")
    assert "as printed, fold: Fig. 11 not run, Fig. 13 2 of 2" in status["readings"][6]
    # a tie on the checks: said, with Fig. 13's adaptation beside the default's
    f11[("swapped", False)] = good11
    f13[("printed", False)] = f13[("swapped", False)] = (372.0, 0.5, 0.6, 0)
    t, series = _readings_tables(f11, f13)
    _, status = b12._section_readings(t, series, 0.6, 400.0, "store")
    assert (
        "as many as the default hold Eq. 4 swapped (Fig. 13: R rose towards 0.67 in 100% of the runs against "
        in (status["readings"][6])
    )
    # Fig. 9: the method against fig9's single group (400 at c_s = 10 s, 300 at 30 s). The default crosses at
    # 10 + 20 * 50 / 100 = 20 s (within 22 +- 4), swapped at 10 + 20 * 10 / 20 = 20 s too, then at
    # 10 + 20 * 90 / 100 = 28 s (beyond)
    f9 = {("printed", False): (350.0, 350.0), ("swapped", False): (390.0, 310.0)}
    lines, status = b12._section_readings(*_readings_tables(f11, f13, f9), 0.6, 400.0, "store")
    assert [line.split(" | ")[-2] for line in lines if line.startswith("| Eq. 4")] == ["20.0 s", "20.0 s"]
    assert "Eq. 4 as printed (default): Fig. 11 10 of 10, Fig. 13 2 of 2, Fig. 9 1 of 1" in status["readings"][2]
    f9[("swapped", False)] = (310.0, 310.0)
    lines, status = b12._section_readings(*_readings_tables(f11, f13, f9), 0.6, 400.0, "store")
    assert [line.split(" | ")[-2] for line in lines if line.startswith("| Eq. 4 swapped")] == ["28.0 s"]
    assert "Eq. 4 swapped: Fig. 11 10 of 10, Fig. 13 2 of 2, Fig. 9 0 of 1" in status["readings"][2]


def _fig10_cells(mae_best_m: float = 10.0, k_effect: float = 0.0) -> pd.DataFrame:
    """Fig. 10 cell medians by hand: the MAE and P best at ``mae_best_m``, S_tot 400 at m = 0 and
    10 elsewhere, ``k_effect`` added per unit of k to the MAE."""
    cells = []
    for m in (0.0, 5.0, 10.0, 15.0, 25.0, 50.0):
        for k in (0.01, 1.0, 2.0, 3.0, 4.0, 5.0):
            dist = abs(m - mae_best_m) / 50.0
            cells.append(
                {
                    "m": m,
                    "k": k,
                    "mae": 0.05 + 0.1 * dist + k_effect * k,
                    "switches_total": 400.0 if m == 0 else 10.0,
                    "p": 0.95 - 0.3 * dist,
                }
            )
    return pd.DataFrame(cells)


def test_fig10_checks_by_hand():
    checks, profiles = b12._fig10_checks(_fig10_cells())
    assert [ok for *_, ok in checks] == [True, True, True, True]
    assert profiles["by_m"].mae.idxmin() == 10.0
    # the optimum at m = 25: (a) and (c) fail; k moving the MAE more than m: (d) fails
    assert [ok for *_, ok in b12._fig10_checks(_fig10_cells(25.0))[0]] == [False, True, False, True]
    assert [ok for *_, ok in b12._fig10_checks(_fig10_cells(k_effect=0.1))[0]][3] is False
    # one cell with m >= 5 switching as often as m = 0: (b) fails
    cells = _fig10_cells()
    cells.loc[(cells.m == 5.0) & (cells.k == 5.0), "switches_total"] = 300.0
    assert [ok for *_, ok in b12._fig10_checks(cells)[0]][1] is False


def _fig12_runs(per_robot: dict[int, list[float]]) -> pd.DataFrame:
    """Fig. 12 runs by hand: per swarm size N, the runs' P / N."""
    rows = [
        {
            "sweep": "fig12",
            "run_id": f"p{n:04d}-s{seed:04d}",
            "overrides": json.dumps({"swarm.0.count": n}),
            "N": n,
            "seed": seed,
            "objects_collected": v * n,
            "duration_min": 60.0,
            "start_zone": "store",
            "fidelity": "fast",
            "interface_search": "sweep",
        }
        for n, values in per_robot.items()
        for seed, v in enumerate(values, 1)
    ]
    return pd.DataFrame(rows)


def test_fig12_caveats_by_hand(tmp_path):
    # P / N peaks at N = 20 and falls at N = 30 beyond the seeds' scatter (5 runs each, all of N = 30's below all
    # of N = 20's: Mann-Whitney p 0.008), but P itself still grows to N = 30: the criterion holds, with a caveat
    t = _fig12_runs({10: [15.0] * 5, 20: [21.0, 21.5, 22.0, 22.5, 23.0], 30: [18.0, 18.2, 18.5, 18.8, 19.0]})
    _, status = b12._section_fig12(t, tmp_path, NO_P_MAX_N)
    assert status["fig12"][4] == "*reproduced*"
    caveat = status["fig12"][7]
    assert caveat.startswith("P itself does not fall at the high end: the median P is largest (555) at N = 30")
    # 3 runs a size (p 0.1 at best) and P falling at N = 30: only the scatter is said
    t = _fig12_runs({10: [15.0] * 3, 20: [21.0, 22.0, 23.0], 30: [14.0, 14.5, 15.0]})
    _, status = b12._section_fig12(t, tmp_path, NO_P_MAX_N)
    caveat = status["fig12"][7]
    assert "within the seeds' scatter (Mann–Whitney p 0.1" in caveat and "3 runs each" in caveat
    assert "P itself" not in caveat
    # no fall: not reproduced, no caveat
    t = _fig12_runs({10: [15.0] * 3, 20: [16.0] * 3, 30: [17.0] * 3})
    _, status = b12._section_fig12(t, tmp_path, NO_P_MAX_N)
    assert status["fig12"][4] == "*not reproduced*" and status["fig12"][7] == ""


NO_P_MAX_N: dict = {}


def _fig8_runs(curves: dict[int, list[float]], arena: str = "asymmetric") -> pd.DataFrame:
    """Fig. 8 runs by hand: per swarm size N, P of N_s = 1..N-1 (3 seeds each, P - 1, P, P + 1)."""
    rows = [
        {
            "sweep": "fig8",
            "run_id": f"{arena}-n{n}-k{k}-s{seed}",
            "overrides": json.dumps(
                {"name": f"N = {n}", "swarm.0.count": n, "swarm.0.params.n_store": k}
                | {"arena.preset": f"brutschy2012-{arena}", "swarm.0.controller": "fixed_allocation"}
                | {"swarm.0.start_zone": "store"}
            ),
            "arena": arena,
            "N": n,
            "n_store": float(k),
            "seed": seed,
            "objects_collected": p + seed - 2,
            "duration_min": 60.0,
            "start_zone": "store",
            "fidelity": "fast",
            "interface_search": "sweep",
        }
        for n, ps in curves.items()
        for k, p in enumerate(ps, 1)
        for seed in (1, 2, 3)
    ]
    return pd.DataFrame(rows)


def test_fig8_p_max_n_and_the_best_ratio_by_hand(tmp_path):
    # N = 4: best N_s = 3 (R 0.75, within 1/4 of 0.67); N = 10: best N_s = 4 (R 0.40, beyond 0.1) and N_s = 7
    # (R 0.7) the nearest to 0.67; N = 12: a tie of N_s = 8 and 9 goes to the fewer storers (R 0.67)
    curve10 = [10.0, 20.0, 30.0, 100.0, 60.0, 40.0, 80.0, 50.0, 30.0]
    curve12 = [10.0] * 7 + [90.0, 90.0, 50.0, 40.0]
    t = _fig8_runs({4: [10.0, 40.0, 50.0], 10: curve10, 12: curve12})
    cells, sizes = b12.fig8(t)
    row = cells[(cells.N == 10) & (cells.n_store == 7)].iloc[0]
    assert row["median"] == 80.0 and row.p_rel == 0.8 and row.R == 0.7 and row.seeds == 3
    assert sizes.set_index("N").p_max_n.to_dict() == {4: 50.0, 10: 100.0, 12: 90.0} and sizes.complete.all()
    lines, status, p_max_n = b12._section_fig8(t, tmp_path)
    assert p_max_n == {("store", 60.0, 4): 50.0, ("store", 60.0, 10): 100.0, ("store", 60.0, 12): 90.0}
    text = "\n".join(lines)
    assert "| asymmetric | 10 | all | 4 | 0.40 | 0.67 | 100.0 | 0.80 (N_s = 7) | 3 |" in text
    assert "| asymmetric | 12 | all | 8 | 0.67 | 0.67 | 90.0 | 1.00 (N_s = 8) | 3 |" in text
    name, _, ours, _, verdict, crit, reason = status["fig8"]
    assert ours.startswith("best R within max(0.1, 1/N) of the arena ratio at 2 of 3 swarm sizes run")
    assert verdict == "*partly*" and "at best *partly*" in crit
    assert reason.startswith("the best ratio lies elsewhere at asymmetric N = 10 (best R 0.40)")
    assert (tmp_path / "fig8_fixed_allocations.png").stat().st_size > 1000
    # every N of both arenas run and at the arena ratio: reproduced; one size off: partly
    both = pd.concat(
        _fig8_runs({n: [100.0 if k == round(r * n) else 50.0 for k in range(1, n)] for n in range(4, 31)}, a)
        for a, r in (("asymmetric", 0.67), ("symmetric", 0.5))
    )
    assert b12._section_fig8(both, tmp_path)[1]["fig8"][4] == "*reproduced*"
    off = both[~((both.arena == "symmetric") & (both.N == 20) & (both.n_store == 10))]
    assert b12._section_fig8(off, tmp_path)[1]["fig8"][4] == "*partly*"
    # the command that makes these runs: the cases run, the arena, and a reduced N_s where it was reduced
    files = b12._sweep_files(STUDY)
    base = "swarm-mj sweep runs/brutschy2012/fig8.toml --out OUT/fig8 --repetitions 3"
    cases = '--case "N = 4" --case "N = 10" --case "N = 12"'
    arena = """--grid 'arena.preset=["brutschy2012-asymmetric"]'"""
    assert b12._command(STUDY, "fig8", t, files) == f"{base} {cases} {arena}"
    few = t[t.n_store.isin([1.0, 2.0]) & (t.seed > 1)]
    reduced = f"{base.replace('--repetitions 3', '--seeds 2-3')} {cases} {arena} --grid 'swarm.0.params.n_store=[1, 2]'"
    assert b12._command(STUDY, "fig8", few, files) == reduced
    # an N whose N_s were not all run gives no P_maxN to Fig. 12
    assert b12._section_fig8(t[(t.N != 10) | (t.n_store > 1)], tmp_path)[2].keys() == {
        ("store", 60.0, 4),
        ("store", 60.0, 12),
    }
    # Fig. 12 reads P_maxN: P / P_maxN at N = 4 (0.56) below its median over N = 4, 10, 12 (0.8) holds
    f12 = _fig12_runs({4: [7.0] * 3, 10: [9.0] * 3, 12: [6.0] * 3})
    lines, status = b12._section_fig12(f12, tmp_path, p_max_n)
    assert "| 4 | 28/28/28 | 7.00 | 0.56 | 0.1400 | 3 |" in lines
    assert (
        status["fig12"][4] == "*reproduced*"
        and "P / P_maxN at the smallest N with a P_maxN (N = 4)" in status["fig12"][5]
    )
    # small swarms at their best allocation: the second check fails
    f12 = _fig12_runs({4: [12.5] * 3, 10: [9.0] * 3, 12: [6.0] * 3})
    assert b12._section_fig12(f12, tmp_path, p_max_n)[1]["fig12"][4] == "*partly*"


def test_the_asymmetric_layout_nearer_the_papers_r_opt_is_named(tmp_path):
    def res(r):
        return {"r_opt": r, "r_opt_per_seed": np.full(20, r), "runs": _fig8_runs({18: [1.0] * 17})}

    row = b12._layout_status(res(0.61), res(0.33))
    assert row[4] == "–" and "R_opt 0.61" in row[2] and "R_opt 0.33" in row[2]
    assert row[6].endswith("fits only the store side being the longer: the preset keeps that layout")
    assert "median R_opt over 20 seeds is 0.33" in row[6]
    row = b12._layout_status(res(0.40), res(0.65))
    assert row[6].endswith("the preset should follow it")


def _real_tables(runs: list[tuple[int, float, list[int]]], speeds: dict[float, list[float]]):
    """Real-robot runs by hand: (seed, objects, storers in each third of 90 min), and the
    cruise-speed runs: speed -> objects per seed."""
    rows, frames = [], []
    t = np.arange(0.0, 5400.0 + 1e-9, 6.0)
    common = {"N": 4, "duration_min": 90.0, "fidelity": "full", "objects": "physical", "first_role": "harvest"}
    common |= {"start_zone": "harvest", "switch_cost": 30.0, "switches_total": 6.0}
    for seed, p, thirds in runs:
        rid = f"p0000-s{seed:04d}"
        ns = np.select([t < 1800, t < 3600], thirds[:2], thirds[2])
        rows.append({"sweep": "real_robots", "run_id": rid, "overrides": "{}", "seed": seed, "speed": 0.02} | common)
        rows[-1] |= {"objects_collected": p, "allocation_ratio_final": thirds[2] / 4}
        frames.append(
            pd.DataFrame(
                {"sweep": "real_robots", "run_id": rid, "t": t, "objects_collected": p * t / 5400.0}
                | {"allocation_ratio": ns / 4.0, "switches": 0.0}
            )
        )
    for i, (v, ps) in enumerate(speeds.items()):
        for seed, p in enumerate(ps, 1):
            rows.append(
                {"sweep": "real_robots_speed", "run_id": f"p{i:04d}-s{seed:04d}", "overrides": json.dumps({"v": v})}
                | common
                | {"seed": seed, "speed": v, "objects_collected": p, "allocation_ratio_final": 0.5}
            )
    return pd.DataFrame(rows), pd.concat(frames)


def test_real_robot_section_with_a_speed_calibration_and_several_seeds(tmp_path):
    # 0.02 m/s collects 44 (median), the nearest to 40; 2 + 2 held over the last third in 2 of 3 runs
    runs = [(1, 44.0, [4, 3, 2]), (2, 38.0, [1, 2, 3]), (3, 50.0, [2, 2, 2])]
    speeds = {0.01: [20.0, 22.0, 25.0], 0.02: [41.0, 44.0, 47.0], 0.045: [95.0, 101.0, 99.0]}
    t, series = _real_tables(runs, speeds)
    lines, status = b12._section_real_robots(t, series, tmp_path)
    text = "\n".join(lines)
    assert "| 0.02 | 41/44/47 | 2.0 | 6 | 3 |" in text
    assert "At 0.02 m/s the set-up collects a median 44 objects in 90 min, the nearest" in text
    assert "the real-robot run cruises at 0.02 m/s" in text
    assert "2 / 2 in 2, 3 / 1 in 1" in text
    name, paper, ours, runs_text, verdict, crit, why, caveat = status["real"]
    assert verdict == "*reproduced*" and "in at least half the runs" in crit
    assert ours.startswith("2 / 2 held longest over the last third in 2 of 3 runs")
    assert "by construction" in why and "`real_robots_speed`, 9 runs" in runs_text
    assert caveat.startswith("the objects check is met by construction")
    # one run in three holding 2 + 2: the allocation check fails
    runs[2] = (3, 50.0, [3, 3, 3])
    t, series = _real_tables(runs, speeds)
    _, status = b12._section_real_robots(t, series, tmp_path)
    assert status["real"][4] == "*partly*" and status["real"][7] == ""
    # a run without its series cannot count towards 2 + 2
    runs[2] = (3, 50.0, [2, 2, 2])
    t, series = _real_tables(runs, speeds)
    _, status = b12._section_real_robots(t, series[series.run_id != "p0000-s0002"], tmp_path)
    assert status["real"][4] == "*partly*"


def test_search_section_sets_each_sweep_condition_beside_the_turning_runs():
    # fixed N = 4 (fig8, turn: P 10 at every N_s; sweep: 40 at N_s = 2) and the method at N = 18
    # (fig12, turn 380; sweep 390)
    turn = _fig8_runs({4: [10.0, 10.0, 10.0]})
    sweep = _fig8_runs({4: [20.0, 40.0, 30.0]}).assign(sweep="interface_search", interface_search="sweep")
    method = [
        {"sweep": name, "run_id": f"{name}-{seed}", "overrides": "{}", "controller": "interface_delay", "N": 18}
        | {"n_store": np.nan, "seed": seed, "objects_collected": p, "arena": "asymmetric", "start_zone": "store"}
        | {"duration_min": 60.0, "fidelity": "fast"}
        for name, p in (("fig12", 380.0), ("interface_search", 390.0))
        for seed in (1, 2, 3)
    ]
    t = pd.concat([turn.assign(controller="fixed_allocation"), sweep.assign(controller="fixed_allocation")])
    t = pd.concat([t, pd.DataFrame(method)], ignore_index=True)
    t["interface_search"] = np.where(t.sweep == "interface_search", "sweep", "turn")
    lines, status = b12._section_search(t, "turn")
    assert "| fixed_allocation | 4 | 2 | 10/10/10 | 3 | 40/40/40 | 3 |" in lines
    assert "| interface_delay | 18 | – | 380/380/380 | 3 | 390/390/390 | 3 |" in lines
    assert (
        status["search"][2]
        == "turn → sweep, median P: P_max4 10 → 40, R_opt 0.25 → 0.50 (sweep: N_s 1–3); method N = 18: 380 → 390"
    )
    assert status["search"][4] == "–"
    # the other way round (the default sweeps, interface_search.toml turns): turn still comes first
    # (the same runs, each keeping its search, the sweeps' names swapped)
    mirrored = t.assign(
        sweep=np.where(t.sweep == "interface_search", np.where(t.N == 18, "fig12", "fig8"), "interface_search")
    )
    lines, status = b12._section_search(mirrored, "sweep")
    assert "| fixed_allocation | 4 | 2 | 10/10/10 | 3 | 40/40/40 | 3 |" in lines
    assert "| interface_delay | 18 | – | 380/380/380 | 3 | 390/390/390 | 3 |" in lines
    assert (
        status["search"][2]
        == "turn → sweep, median P: P_max4 10 → 40, R_opt 0.25 → 0.50 (turn: N_s 1–3); method N = 18: 380 → 390"
    )


def test_table1_names_the_seeds_that_ran_only_the_optimums_neighbourhood():
    from swarm_mj.reports.brutschy2012 import _partial_seeds, fixed_allocations

    full = [dict(seed=s, n_store=n, N=18, objects_collected=100 + n) for s in (1, 2) for n in range(1, 18)]
    # seeds 6-7 ran N_s 10-14 only; their best there is N_s = 11 (not the design's best, 17)
    near = [dict(seed=s, n_store=n, N=18, objects_collected=200 - abs(n - 11)) for s in (6, 7) for n in range(10, 15)]
    assert _partial_seeds("asymmetric", pd.DataFrame(full)) == []
    (line,) = _partial_seeds("asymmetric", pd.DataFrame(full + near))
    assert "seeds 6–7 ran N_s = 10–14 only" in line
    res = fixed_allocations(pd.DataFrame(full + near))
    assert list(res["r_opt_per_seed"] * 18) == [17, 17, 11, 11]


def _fixed_levels(peaks: dict[str, int]) -> pd.DataFrame:
    """fidelity_fixed runs by hand: per level, P of N_s = 10..14 falling 10 a storer away from its peak (2 seeds)."""
    rows = [
        {
            "sweep": "fidelity_fixed",
            "run_id": f"{level}-{ns}-s{seed}",
            "overrides": json.dumps({"swarm.0.fidelity": level, "swarm.0.params.n_store": ns}),
            "N": 18,
            "n_store": float(ns),
            "fidelity": level,
            "seed": seed,
            "objects_collected": 380.0 - 10 * abs(ns - peak) + seed,
            "duration_min": 60.0,
        }
        for level, peak in peaks.items()
        for ns in range(10, 15)
        for seed in (1, 2)
    ]
    return pd.DataFrame(rows)


def test_fidelity_fixed_names_each_levels_optimum_and_what_it_says():
    method = pd.DataFrame({"allocation_ratio_final": [0.72, 0.67]}, index=["full", "fast"])
    text = "\n".join(b12._fidelity_fixed(_fixed_levels({"full": 13, "fast": 12}), method))
    assert "fast N_s = 12 (R 0.67), full N_s = 13 (R 0.72)" in text
    assert "the method's median final R: fast 0.67, full 0.72" in text
    assert "the method follows each level's arena" in text
    assert "| 13 (0.72) | 372 | 382 |" in text  # medians of two seeds: 370 + 1.5 (fast), 380 + 1.5 (full)
    # the same peak, and one storer more costs both levels alike: the arena does not explain the method's R
    same = _fixed_levels({"full": 12, "fast": 12})
    text = "\n".join(b12._fidelity_fixed(same, method))
    assert "peak at N_s = 12; one storer more (N_s = 13) costs full 3D 2.6% of its peak and the fast level 2.6%" in text
    assert "does not explain" in text and "follows" not in text
    # full 3D loses less at 13 storers (where its method ends): its flatter optimum is the likely reason
    same.loc[(same.fidelity == "full") & (same.n_store == 13), "objects_collected"] += 8
    text = "\n".join(b12._fidelity_fixed(same, method))
    assert "costs full 3D 0.5% of its peak and the fast level 2.6%" in text
    assert "flatter towards more storers" in text and "likely follows" in text
    assert "not run" in b12._fidelity_fixed(_fixed_levels({"full": 13}).iloc[0:0], method)[0]


def test_fig10_s_tot_against_the_switching_probability_at_zero_delay():
    # S_tot rising with p(0) = gamma / (1 + e^(m/k)) in every cell with m >= 5: rho 1; the cells
    # above check (b)'s quarter are those with the largest p(0)
    cells = _fig10_cells()
    high = cells.m >= 5
    p0 = pd.Series([switch_probability(0.0, 1.0, 1.0, m, k, 0.01) for m, k in zip(cells.m, cells.k, strict=True)])
    assert p0[(cells.m == 5) & (cells.k == 5)].item() == pytest.approx(0.01 / (1.0 + np.e))
    cells.loc[high, "switches_total"] = 10.0 + 10.0 * p0[high].rank(method="min")  # ties where p(0) underflows
    zero = b12._fig10_s_tot_at_zero_delay(cells, 0.01)
    assert zero["cells"] == 30 and zero["rho"] == pytest.approx(1.0)
    dark = cells.switches_total.min() + 0.25 * (cells.switches_total.max() - cells.switches_total.min())
    fail = high & (cells.switches_total > dark)
    assert zero["p0_fail_min"] == pytest.approx(p0[fail].min())
    assert zero["p0_hold_max"] == pytest.approx(p0[high & ~fail].max())
    assert zero["p0_hold_max"] < zero["p0_fail_min"]
    # S_tot falling with p(0) instead: rho -1
    cells.loc[high, "switches_total"] = 400.0 - 10.0 * p0[high].rank(method="min")
    assert b12._fig10_s_tot_at_zero_delay(cells, 0.01)["rho"] == pytest.approx(-1.0)
