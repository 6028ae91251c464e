"""Pini et al. 2013 reproduction report: the basic properties (Figs. 7-9), the environment size
(Figs. 10-11), the source distance (Fig. 12), exploration against exploitation (Figs. 13-14) and
the fidelity check, each finding of the paper beside ours with the runs behind it.

``write_report`` first extracts the sweep outputs it is given (any of the ``runs/pini2013``
sweeps, recognised by the ``name`` in their sweep.json) into the study's compressed result
tables, ``results/runs.csv.gz`` (one row per run: the condition and the final metrics) and
``results/selections.csv.gz`` (how often each partition length was chosen per quarter of each
run); it then writes REPORT.md from those tables alone, so the committed tables regenerate it
(``swarm-mj report runs/pini2013``, no ``--from``). A run given again replaces its own row.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from swarm_mj import plots
from swarm_mj.config import read_toml, set_dotted, validate
from swarm_mj.sweep import load_results

plt = plots.plt

SIGMA_BAR = 0.0134
#: the algorithms in the order the figures show them
#: The paper's run length of a section's runs, simulated h (Sect. 5.4: 40 h, the change at 20 h).
PAPER_HOURS = {"fig13": 40.0}
ALGORITHMS = ["fixed", "never_partition", "random_init", "cost_based"]
RUN_COLUMNS = [
    "sweep",
    "case",
    "algorithm",
    "L",
    "epsilon",
    "alpha",
    "N",
    "sigma",
    "arena",
    "D",
    "duration_h",
    "fidelity",
    "seed",
    "objects_delivered",
    "objects_delivered_first_half",
    "objects_delivered_second_half",
    "transfers_per_object",
    "times_lost",
    "random_walk_time",
    *(f"{kind}_share_q{q}" for kind in ("untried", "fewest") for q in range(1, 5)),
    "wall_seconds",
]
#: the paper's findings, figure by figure (Sect. 5), as the text states them
PAPER = {
    "fig7_best_fixed": "for each N the best fixed L shrinks as sigma grows; for each sigma, as N grows",
    "fig7_never": "never partition is best or near best at low noise and small N, behind in large swarms",
    "fig7_cost": "cost-based performs well in most conditions (near the best fixed L), ahead of random_init",
    "fig8_9": "the selected L shifts lower with larger N; at 0.5 sigma_bar higher than at sigma_bar",
    "fig10_11": "cost-based performs well in both environments; the larger one gets lower L",
    "fig12": "D = 6 m: cost-based close to or below random_init",
    "fig13": "fixed 2.0 best before the change, never partition after it; at N = 10 eps = 0.3 beats eps = 0 "
    "after it; eps = 0.6 always below eps = 0.3",
    "long": "at 20 simulated h (Sect. 5.1): cost-based performs well (near the best fixed L), ahead of random_init",
    "fig14": "after the perception change eps = 0.3 and 0.6 move their peak to longer L (2.0 -> 3.5 m), eps = 0 not",
}
PAPER["long_best_fixed"] = f"at 20 simulated h: {PAPER['fig7_best_fixed']}"
PAPER["long_never"] = f"at 20 simulated h: {PAPER['fig7_never']}"


#: the readings tested against today's (sweep name: the reading, its sweep file, its setting, what it is);
#: a reading's sweep may run fixed L robots with it too (a reading that changes every robot), whose best
#: is then the reference of its cost-based robots
READINGS = {
    "pini2013_reading_initial_cost": (
        "initial costs on the measured scale",
        "reading_initial_cost.toml",
        'initial_cost_mode = "known_mean"',
        "a new L_i joins with the mean of the robot's measured costs (those updated at least once) plus its "
        "random draw in [0, 1) s, instead of the draw alone; the lengths that joined before any cost was measured "
        "(the whole table after the first trip) are lifted by the first measured C_bar",
    ),
    "pini2013_reading_regrip": (
        "objects taken again near the target",
        "reading_regrip.toml",
        "ignore_objects_on_return = false",
        "a returning robot takes objects again once within 0.5 m (search_radius) of its target, so it can take "
        "the object it has just dropped, instead of ignoring every object until its neighbourhood search at the "
        "target starts (within 0.1 m of it; Fig. 4); it changes every robot, but only cost-based robots ran it",
    ),
    "pini2013_reading_np_update": (
        "L_np trips recomputed",
        "reading_np_update.toml",
        'np_update = "recomputed"',
        "a trip with L_np that reached the nest updates the index recomputed from the distance travelled, like "
        "an L_i trip's, with D^ as L_np's length in Eq. 4 (the ratio 1), instead of L_np with the distance "
        "travelled as its length: once D^ exceeds the trips' length by Delta / 2, full trips update the longest "
        "L_i and L_np's cost is no longer updated (this project's reading until 2026-12-22)",
    ),
    "pini2013_reading_nest_index": (
        "the next shorter L_i at the nest",
        "reading_nest_index.toml",
        'nest_index = "shorter"',
        "the index recomputed at the nest (Sect. 3.2.2: 'the cost to be updated is that associated with a shorter "
        "sub-task (i.e. a smaller L_i)') is the longest L_i not beyond the distance travelled (at least L_1), "
        "instead of the nearest, which is the selected L_i itself when the nest came less than Delta / 2 before "
        "it; L_np either way when the distance exceeds every L_i; only cost-based robots recompute it",
    ),
    "pini2013_reading_grip_time": (
        "grip time from perception",
        "reading_grip_time.toml",
        'grip_time_from = "perception"',
        "the drawn grip time spans from the moment the object was perceived to the grip (Sect. 4.3: the samples "
        "record the time 'from the moment the object was perceived to the moment it was gripped'): the wait after "
        "reaching it is the draw less the approach since then, at least 0, instead of the whole draw after the "
        "approach; every robot grips, so fixed 1.5 and 2.0 ran with it too",
    ),
    "pini2013_reading_drift": (
        "Alg. 1 line 5 as a left speed > 0",
        "reading_drift.toml",
        'swarm drift_model = "left_forward"',
        "the drift also slows a left speed > 0 to v (1 - mu) (line 5 read as 'left speed > 0'), instead of "
        "changing a left speed < 0: driving straight, the drift per metre doubles; the world's physics, so a swarm "
        "setting beside drift_sigma (not a controller param), the same for every algorithm: fixed 1.0, 1.5 and 2.0 "
        "ran with it too (not fixed 0.5: with today's drift it delivers at most 0.4 of fixed 1.0)",
    ),
    "pini2013_reading_nest_release": (
        "release by the robot in the nest",
        "reading_nest_release.toml",
        'scenario nest_release = "object_or_robot"',
        "a release delivers when the object's or the releasing robot's centre is in the nest (Sect. 4.1: 'a robot "
        "releases an object within the nest'), instead of the object's alone: a robot on the patch facing out that "
        "took an object lying just outside it otherwise releases it at once, sees it and takes it again (a 0 m trip "
        "for its cost table); the world's rule, so fixed 0.5, 1.0 and 2.0 ran with it too",
    ),
    "pini2013_reading_first_measured": (
        "the first measured cost replaces the draw",
        "reading_first_measured.toml",
        'initial_cost_mode = "first_measured"',
        "an entry's first measured C_bar replaces its random initial cost instead of being averaged into it by "
        "Eq. 3 (alpha = 0.25: one update leaves a quarter of the cost, three 58 %, eight 90 %, so a greedy robot "
        "keeps trying the least-updated lengths); the random draws only order the untried entries (Sect. 3.2.2 "
        "gives neither the range of the random value nor what its first update does)",
    ),
    "pini2013_reading_combined": (
        "two controller readings together",
        "reading_combined.toml",
        'initial_cost_mode = "first_measured", nest_index = "shorter"',
        "the controller readings that raised the share of the best fixed L beyond the seeds' range in some "
        "condition and lowered it in none, one at a time (the first measured cost replacing the draw, the next "
        "shorter L_i at the nest), switched together; initial costs on the measured scale is the other value of "
        "the same setting; the readings of the world (grip time, Alg. 1) change every robot and are left out",
    ),
}
#: the readings of 'Where we differ' a sweep tests (sweep name: the bullet while it has no runs in the tables)
UNTESTED = {
    "pini2013_reading_nest_index": "The index recomputed at the nest is the nearest L_i; the paper's 'a smaller L_i' "
    "may mean the next shorter one.",
    "pini2013_reading_grip_time": "The grip wait (median 8 s) is added after the physical approach; the paper's "
    "samples span 'from the moment the object was perceived to the moment it was gripped'.",
    "pini2013_reading_drift": "Alg. 1 as printed changes only a right speed > 0 and a left speed < 0; if line 5 meant "
    "a left speed > 0, the drift per metre doubles (sigma_bar was calibrated on the authors' code).",
}


# --- extraction: sweep outputs -> committed tables -----------------------------------------------


def _condition(study: Path, sweep: dict, row: pd.Series) -> dict:
    """The run's condition (N, sigma, arena ...) from its sweep's base file and its overrides."""
    data = read_toml(study / sweep["base"])
    for key in sweep["keys"]:
        if key == "name":
            continue
        value = row[key]
        if isinstance(value, str) and value[:1] in "{[":
            value = json.loads(value)
        elif isinstance(value, np.generic):
            value = value.item()
        set_dotted(data, key, value)
    cfg = validate(data)
    s = cfg.swarm[0]
    p = {**s.controller_class.PARAMS, **s.params}
    layout = cfg.arena.layout()
    return {
        "sweep": sweep["name"],
        "case": row.get("name", p["algorithm"]),
        "algorithm": p["algorithm"],
        "L": float(p["L"]) if p["algorithm"] == "fixed" else float("nan"),
        "epsilon": float(p["epsilon"]),
        "alpha": float(p["alpha"]),
        "N": s.count,
        "sigma": s.drift_sigma,
        "arena": cfg.arena.preset,
        "D": float(layout.params.get("source_distance", float("nan"))),
        "duration_h": cfg.run.duration / 3600.0,
        "fidelity": s.fidelity,
        "seed": int(row["seed"]),
    }


def extract(study: Path, outputs: list[Path], results: Path) -> None:
    """Add the runs of ``outputs`` to ``results``/runs.csv.gz and selections.csv.gz; a run already
    there (same sweep, condition and seed) is replaced."""
    if not outputs:
        return
    results.mkdir(parents=True, exist_ok=True)
    runs_path, sel_path = results / "runs.csv.gz", results / "selections.csv.gz"
    runs = pd.read_csv(runs_path) if runs_path.exists() else pd.DataFrame(columns=RUN_COLUMNS)
    sels = pd.read_csv(sel_path) if sel_path.exists() else pd.DataFrame()
    identity = ["sweep", "case", "N", "sigma", "arena", "D", "duration_h", "fidelity", "seed"]
    for out in outputs:
        sweep = json.loads((Path(out) / "sweep.json").read_text())
        table, _ = load_results(Path(out))
        table = table[table.status == "ok"]
        rows, sel_rows = [], []
        for _, row in table.iterrows():
            cond = _condition(study, sweep, row)
            rows.append({**cond, **{c: float(row[c]) for c in RUN_COLUMNS if c in row and c not in cond}})
            for col in row.index:
                if col.startswith("selected_q") and np.isfinite(row[col]) and row[col] > 0:
                    q, key = col.removeprefix("selected_q").split("_", 1)
                    length = math.inf if key == "np" else int(key) / 100.0
                    sel_rows.append({**cond, "quarter": int(q), "L_sel": length, "count": int(row[col])})
        new = pd.DataFrame(rows, columns=RUN_COLUMNS)
        # the same run given again (same sweep, condition and seed) replaces the old row
        runs = pd.concat([_without(runs, new, identity), new])
        sels = pd.concat([_without(sels, new, identity), pd.DataFrame(sel_rows)])
    order = ["sweep", "case", "N", "sigma", "arena", "D", "fidelity", "seed"]
    text = ["sweep", "case", "algorithm", "arena", "fidelity"]
    runs, sels = (df.astype({c: float for c in df.columns if c not in text}) for df in (runs, sels))
    gz = {"method": "gzip", "mtime": 0}  # the same tables give the same bytes
    runs.sort_values(order).to_csv(runs_path, index=False, float_format="%.6g", compression=gz)
    sels.sort_values(order + ["quarter", "L_sel"]).to_csv(sel_path, index=False, float_format="%.6g", compression=gz)


def _not_run(sweep_file: str) -> str:
    """What a section says when its sweep has no runs in the tables."""
    sweep = f"swarm-mj sweep runs/pini2013/{sweep_file} --out OUT"
    return f"(not run: `{sweep}`, then `swarm-mj report runs/pini2013 --from OUT`)"


def _without(table: pd.DataFrame, new: pd.DataFrame, keys: list[str]) -> pd.DataFrame:
    """The rows of ``table`` whose ``keys`` match no row of ``new``."""
    if table.empty or new.empty:
        return table

    def canonical(df: pd.DataFrame) -> pd.MultiIndex:  # 4, 4.0 and "4.0" are one value, as the CSV writes it
        text = ("sweep", "case", "arena", "fidelity")
        cols = {k: df[k].astype(str) if k in text else pd.to_numeric(df[k]).map("{:.6g}".format) for k in keys}
        return pd.MultiIndex.from_frame(pd.DataFrame(cols))

    return table[~canonical(table).isin(canonical(new))]


# --- helpers ----------------------------------------------------------------------------------------


def _sigma_label(sigma: float) -> str:
    return "0" if sigma == 0 else f"{sigma / SIGMA_BAR:.2g} sigma_bar"


def _runs_note(t: pd.DataFrame) -> str:
    """What the rows are: conditions, seeds, duration, fidelity."""
    seeds = t.groupby(["case", "N", "sigma", "arena", "D", "fidelity", "duration_h"]).seed.nunique()
    hours = sorted(t.duration_h.unique())
    count = f"{seeds.min()}" if seeds.min() == seeds.max() else f"{seeds.min()}-{seeds.max()}"
    return (
        f"{len(t)} runs: {len(seeds)} conditions x {count} seeds, "
        f"{'/'.join(f'{h:g}' for h in hours)} simulated h each, {'/'.join(sorted(t.fidelity.unique()))} fidelity"
    )


def _medians(t: pd.DataFrame, by: list[str], value: str = "objects_delivered") -> pd.Series:
    return t.groupby(by)[value].median()


def _mean_selected(s: pd.DataFrame, d_np: float) -> float:
    """Mean selected length (m) of selection rows, L_np counted as ``d_np`` (the distance D)."""
    if s.empty:
        return float("nan")
    lengths = np.where(np.isfinite(s.L_sel), s.L_sel, d_np)
    return float(np.average(lengths, weights=s["count"]))


def _boxes(ax, t: pd.DataFrame, group: str, cases: list[str], title: str) -> None:
    """Box plots of delivered objects: one group of boxes per value of ``group``, one box per case."""
    groups = sorted(t[group].unique())
    width = 0.8 / max(len(cases), 1)
    for k, case in enumerate(cases):
        data = [t[(t[group] == g) & (t.case == case)].objects_delivered.to_numpy() for g in groups]
        pos = np.arange(len(groups)) + (k - (len(cases) - 1) / 2) * width
        keep = [i for i, d in enumerate(data) if len(d)]
        if not keep:
            continue
        bp = ax.boxplot(
            [data[i] for i in keep],
            positions=pos[keep],
            widths=width * 0.85,
            patch_artist=True,
            medianprops={"color": "black"},
        )
        for patch in bp["boxes"]:
            patch.set_facecolor(f"C{k}")
        ax.plot([], [], color=f"C{k}", lw=6, label=case)
    ax.set_xticks(range(len(groups)), [f"{g:g}" if isinstance(g, float) else str(g) for g in groups])
    ax.set_xlabel(group)
    ax.set_ylabel("objects delivered")
    ax.set_title(title, fontsize=9)


def _histograms(path: Path, s: pd.DataFrame, rows: list, row_key: str, quarters: list[int], title: str) -> None:
    """Share of selections of each L (rows x quarters), as the paper's Figs. 8, 9, 11 and 14."""
    lengths = sorted(s.L_sel.unique()) if len(s) else []
    labels = ["np" if not np.isfinite(v) else f"{v:g}" for v in lengths]
    fig, axes = plt.subplots(
        len(rows), len(quarters), figsize=(2.4 * len(quarters), 1.6 * len(rows) + 0.6), squeeze=False
    )
    for i, r in enumerate(rows):
        for j, q in enumerate(quarters):
            ax = axes[i, j]
            g = s[(s[row_key] == r) & (s.quarter == q)]
            counts = np.array([g[g.L_sel == v]["count"].sum() for v in lengths], float)
            share = counts / counts.sum() * 100 if counts.sum() else counts
            ax.bar(range(len(lengths)), share, color="0.4")
            ax.set_xticks(range(len(lengths)), labels, fontsize=6)
            ax.set_ylim(0, 100)
            ax.tick_params(labelsize=6)
            if i == 0:
                ax.set_title(f"quarter {q}", fontsize=8)
            if j == 0:
                shown = f"{row_key} = {r:g}" if isinstance(r, float | int | np.number) else str(r)
                ax.set_ylabel(f"{shown}\n% selected", fontsize=7)
    fig.suptitle(title, fontsize=9)
    plots.save(fig, path)


# --- the sections --------------------------------------------------------------------------------


def _section_basic(t: pd.DataFrame, s: pd.DataFrame, figures: Path) -> tuple[list[str], dict[str, str]]:
    lines = ["## Sect. 5.1, Figs. 7-9: basic properties", ""]
    status: dict[str, str] = {}
    basic = t[t.sweep == "pini2013_basic"]
    if basic.empty:
        return lines + [_not_run("fig7.toml"), ""], status
    with_fixed = basic.groupby(["N", "sigma"]).case.transform(lambda c: c.str.startswith("fixed").any())
    basic = basic[with_fixed]  # the conditions with the references (the cost-based-only ones: Figs. 8-9)
    lines += [f"`fig7.toml`, {_runs_note(basic)}. Median objects delivered per condition:", ""]
    cases = [c for c in basic.case.unique()]
    fixed = sorted(c for c in cases if c.startswith("fixed"))
    order = fixed + [c for c in ("never partition", "random init", "cost-based") if c in cases]
    med = _medians(basic, ["N", "sigma", "case"])
    conds = sorted({(n, sg) for n, sg, _ in med.index})
    lines += ["| N | sigma | " + " | ".join(order) + " | best fixed L |", "|---|---|" + "---|" * (len(order) + 1)]
    best_L: dict[tuple, float] = {}
    best_case: dict[tuple, str] = {}
    for n, sg in conds:
        vals = [med.get((n, sg, c), float("nan")) for c in order]
        fixed_vals = {c: med.get((n, sg, c), float("nan")) for c in fixed}
        if fixed_vals and np.any(np.isfinite(list(fixed_vals.values()))):
            best_case[(n, sg)] = max(fixed_vals, key=lambda k: -np.inf if np.isnan(fixed_vals[k]) else fixed_vals[k])
            best_L[(n, sg)] = float(best_case[(n, sg)].split()[1])
        shown = " | ".join("" if np.isnan(v) else f"{v:.0f}" for v in vals)
        lines.append(f"| {n} | {_sigma_label(sg)} | {shown} | {best_L.get((n, sg), float('nan')):g} |")
    lines.append("")
    # Fig. 7 figure: the two noise levels of the paper
    sigmas = sorted(basic.sigma.unique())
    fig, axes = plt.subplots(len(sigmas), 1, figsize=(7, 3 * len(sigmas)), squeeze=False)
    for ax, sg in zip(axes[:, 0], sigmas, strict=True):
        sub = basic[basic.sigma == sg]
        best = {n: best_case[(n, sg)] for n in sub.N.unique() if (n, sg) in best_case}
        sub = sub.assign(case=[("best fixed" if best.get(n) == c else c) for n, c in zip(sub.N, sub.case, strict=True)])
        _boxes(
            ax, sub, "N", ["best fixed", "never partition", "random init", "cost-based"], f"sigma = {_sigma_label(sg)}"
        )
        ax.legend(fontsize=7)
    plots.save(fig, figures / "pini2013_fig7.png")
    lines += ["Figure `pini2013_fig7.png` (as the paper's Fig. 7: the best fixed L of each condition).", ""]

    # finding 1: the best fixed L against sigma and N; finding 2: never partition
    held, total, detail = _shrink_checks(best_L)
    status["fig7_best_fixed"] = _verdict(held, total, detail)
    held, total, never_detail = _never_partition_checks(med, fixed, order)
    status["fig7_never"] = _verdict(held, total, never_detail)
    # finding 3: cost-based against the best fixed and random_init
    within, ahead, total = 0, 0, 0
    for n, sg in conds:
        cb = med.get((n, sg, "cost-based"), float("nan"))
        if np.isnan(cb) or (n, sg) not in best_L:
            continue
        total += 1
        within += cb >= 0.9 * med[(n, sg, best_case[(n, sg)])]
        ahead += cb > med.get((n, sg, "random init"), np.inf)
    detail = (
        f"cost-based within 10 % of the best fixed L in {within} of {total} conditions, ahead of random_init in {ahead}"
    )
    status["fig7_cost"] = _verdict(int(within > total / 2) + int(ahead > total / 2), 2, detail)
    lines += [
        "Findings (the paper's text, Sect. 5.1):",
        "",
        f"- {PAPER['fig7_best_fixed']}: best fixed L per row above; {status['fig7_best_fixed']}.",
        f"- {PAPER['fig7_never']}: {never_detail}.",
        f"- {PAPER['fig7_cost']}: {detail}.",
        "",
    ]
    # Figs. 8-9: the cost-based selections
    cost = s[(s.sweep == "pini2013_basic") & (s.algorithm == "cost_based")]
    cost = cost.drop_duplicates(["sweep", "N", "sigma", "seed", "quarter", "L_sel"])
    fig_lines, held, total = [], 0, 0
    mean_q4: dict[tuple, float] = {}
    for sg in sorted(cost.sigma.unique()):
        sub = cost[cost.sigma == sg]
        ns = sorted(sub.N.unique())
        name = "fig8" if math.isclose(sg, SIGMA_BAR) else ("fig9" if math.isclose(sg, SIGMA_BAR / 2) else None)
        if name:
            _histograms(
                figures / f"pini2013_{name}.png",
                sub,
                ns,
                "N",
                [1, 2, 3, 4],
                f"cost-based, sigma = {_sigma_label(sg)}: share of each L selected per quarter",
            )
        for n in ns:
            q4 = sub[(sub.N == n) & (sub.quarter == 4)]
            mean_q4[(n, sg)] = _mean_selected(q4, 4.0)
            count, runs = int(q4["count"].sum()), q4.seed.nunique()
            fig_lines.append(f"| {n} | {_sigma_label(sg)} | {mean_q4[(n, sg)]:.2f} | {_mode(q4)} | {count} | {runs} |")
    lines += [
        "### Figs. 8-9: partition lengths the cost-based robots select",
        "",
        "Last quarter of the runs (L_np counted as D = 4 m in the mean); figures `pini2013_fig8.png` "
        "(sigma_bar) and `pini2013_fig9.png` (0.5 sigma_bar), each a row per N and a column per quarter.",
        "",
        "| N | sigma | mean L selected (m) | most selected | selections | runs |",
        "|---|---|---|---|---|---|",
        *fig_lines,
        "",
    ]
    for sg in {sg for _, sg in mean_q4}:
        ns = sorted(n for n, s_ in mean_q4 if s_ == sg)
        if len(ns) > 1:
            total += 1
            held += mean_q4[(ns[-1], sg)] < mean_q4[(ns[0], sg)]
    for n in {n for n, _ in mean_q4}:
        if (n, SIGMA_BAR) in mean_q4 and (n, SIGMA_BAR / 2) in mean_q4:
            total += 1
            held += mean_q4[(n, SIGMA_BAR / 2)] > mean_q4[(n, SIGMA_BAR)]
    status["fig8_9"] = _verdict(
        held, total, f"{held} of {total} comparisons (largest N lower than smallest; 0.5 sigma_bar above sigma_bar)"
    )
    lines += [f"{PAPER['fig8_9']}: {status['fig8_9']}.", ""]
    return lines, status


def _shrink_checks(best_L: dict[tuple, float]) -> tuple[int, int, str]:
    """Fig. 7's first finding on the best fixed L per (N, sigma): strictly shorter along each N over
    sigma and along each sigma over N, where a line has two points or more; (held, checks, detail)."""
    ns, sigmas = sorted({n for n, _ in best_L}), sorted({sg for _, sg in best_L})
    series = [[best_L[(n, sg)] for sg in sigmas if (n, sg) in best_L] for n in ns]
    series += [[best_L[(n, sg)] for n in ns if (n, sg) in best_L] for sg in sigmas]
    checks = [all(b < a for a, b in zip(ls, ls[1:], strict=False)) for ls in series if len(ls) > 1]
    held = sum(checks)
    return held, len(checks), f"{held} of {len(checks)} strictly shorter (each N over sigma, each sigma over N)"


def _never_partition_checks(med: pd.Series, fixed: list[str], cases: list[str]) -> tuple[int, int, str]:
    """Fig. 7's second finding from the medians per (N, sigma, case): never partition within 90 % of
    the best case at the smallest N and lowest noise above 0, and behind the best fixed L at the
    largest N at every sigma it ran; (held, checks, detail)."""
    ns, sigmas = sorted({n for n, _, _ in med.index}), sorted({sg for _, sg, _ in med.index})
    small, large = ns[0], ns[-1]
    low = min((sg for sg in sigmas if sg > 0), default=sigmas[0])
    never = "never partition"
    held, total, parts = 0, 0, []
    if (small, low, never) in med:
        best_small = max(med.get((small, low, c), -np.inf) for c in cases)
        near = med[small, low, never] >= 0.9 * best_small
        held, total = held + near, total + 1
        parts.append(
            f"never partition at N = {small}, sigma = {_sigma_label(low)}: {med[small, low, never]:.0f} against the "
            f"best {best_small:.0f} ({'near best' if near else 'not near best'}, criterion >= 90 %)"
        )
    ran = [sg for sg in sigmas if (large, sg, never) in med]
    if ran:
        behind = all(med[large, sg, never] < max(med.get((large, sg, c), -np.inf) for c in fixed) for sg in ran)
        held, total = held + behind, total + 1
        where = "every sigma" if len(ran) == len(sigmas) else ", ".join(_sigma_label(sg) for sg in ran)
        parts.append(f"at N = {large} {'behind' if behind else 'not behind'} the best fixed partition at {where}")
    return held, total, "; ".join(parts)


def _mode(q: pd.DataFrame) -> str:
    if q.empty:
        return "-"
    c = q.groupby("L_sel")["count"].sum()
    v = c.idxmax()
    return "np" if not np.isfinite(v) else f"{v:g}"


def _verdict(held: int, total: int, detail: str) -> str:
    if total == 0:
        return "not run"
    word = "reproduced" if held == total else ("partly" if held > 0 else "not reproduced")
    return f"{word} ({detail})"


def _reference_section(
    t: pd.DataFrame, sweeps: list[str], group: str, title: str, figure: Path
) -> tuple[list[str], pd.Series, float]:
    """A section's table of median objects delivered per (``group``, N, case), a row per run
    length where the sweeps ran more than one, and its box plots; returns the lines, the medians of
    the longest runs (the checks use those) and that length, h."""
    sub = t[t.sweep.isin(sweeps)]
    lines = [title, ""]
    if sub.empty:
        return lines + ["(not run)", ""], pd.Series(dtype=float), float("nan")
    hours = sorted(sub.duration_h.unique())
    longest = float(hours[-1])
    judged = f"; the checks and figures below use the {longest:g}-h runs" if len(hours) > 1 else ""
    lines += [f"{', '.join(f'`{w}`' for w in sweeps)}: {_runs_note(sub)}{judged}. Median objects delivered:", ""]
    cases = [c for c in ("fixed 1.0", "fixed 2.0", "fixed 3.0", "never partition", "random init", "cost-based")]
    cases = [c for c in cases if c in set(sub.case)]
    by_hours = _medians(sub, ["duration_h", group, "N", "case"])
    keys = sorted({(h, g, n) for h, g, n, _ in by_hours.index})
    head = "| hours " if len(hours) > 1 else ""
    lines += [f"{head}| {group} | N | " + " | ".join(cases) + " |", "|---" * (2 + bool(head) + len(cases)) + "|"]
    for h, g, n in keys:
        cells = " | ".join(f"{by_hours[h, g, n, c]:.0f}" if (h, g, n, c) in by_hours else "–" for c in cases)
        lines.append((f"| {h:g} " if head else "") + f"| {g} | {n} | {cells} |")
    lines.append("")
    sub = sub[sub.duration_h == longest]
    groups = sorted(sub[group].unique())
    fig, axes = plt.subplots(len(groups), 1, figsize=(7, 3 * len(groups)), squeeze=False)
    for ax, g in zip(axes[:, 0], groups, strict=True):
        _boxes(ax, sub[sub[group] == g], "N", cases, f"{group} = {g}")
        ax.legend(fontsize=7)
    plots.save(fig, figure)
    return lines, by_hours.xs(longest, level="duration_h"), longest


def _section_environment(t: pd.DataFrame, s: pd.DataFrame, figures: Path) -> tuple[list[str], dict[str, str]]:
    lines, med, longest = _reference_section(
        t,
        ["pini2013_fig10_small", "pini2013_fig10_huge"],
        "arena",
        "## Sect. 5.2, Figs. 10-11: the size of the environment",
        figures / "pini2013_fig10.png",
    )
    status: dict[str, str] = {}
    if med.empty:
        return lines, status
    held, total, mean_q4 = 0, 0, {}
    for (arena, n), _ in med.groupby(level=[0, 1]):
        cb = med.get((arena, n, "cost-based"), float("nan"))
        refs = [
            med.get((arena, n, c), float("nan")) for c in ("fixed 1.0", "fixed 2.0", "fixed 3.0", "never partition")
        ]
        best = np.nanmax(refs) if np.any(np.isfinite(refs)) else float("nan")
        if np.isfinite(cb) and np.isfinite(best):
            total += 1
            held += cb >= 0.9 * best
    sel = s[
        s.sweep.isin(["pini2013_fig10_small", "pini2013_fig10_huge"])
        & (s.algorithm == "cost_based")
        & (s.duration_h == longest)
    ]
    rows = []
    for arena in sorted(sel.arena.unique()):
        for n in sorted(sel.N.unique()):
            q4 = sel[(sel.arena == arena) & (sel.N == n) & (sel.quarter == 4)]
            mean_q4[(arena, n)] = _mean_selected(q4, 4.0)
            rows.append(f"| {arena} | {n} | {mean_q4[(arena, n)]:.2f} | {_mode(q4)} |")
    if len(sel):
        _histograms(
            figures / "pini2013_fig11.png",
            sel.assign(row=sel.arena + " N=" + sel.N.astype(str)),
            sorted((sel.arena + " N=" + sel.N.astype(str)).unique()),
            "row",
            [4],
            "cost-based, last quarter: share of each L selected",
        )
    lower = [
        mean_q4[("pini2013-huge", n)] < mean_q4[("pini2013-small", n)]
        for n in sorted(sel.N.unique())
        if ("pini2013-huge", n) in mean_q4 and ("pini2013-small", n) in mean_q4
    ]
    lines += [
        "Figure `pini2013_fig10.png`. Cost-based selections in the last quarter (figure `pini2013_fig11.png`):",
        "",
        "| arena | N | mean L selected (m; L_np as 4 m) | most selected |",
        "|---|---|---|---|",
        *rows,
        "",
    ]
    detail = (
        f"{longest:g}-h runs: cost-based within 10 % of the best reference in {held} of {total} conditions; "
        f"the huge arena's mean L lower than the small one's for {sum(lower)} of {len(lower)} N"
    )
    parts = ([held > total / 2] if total else []) + ([sum(lower) > len(lower) / 2] if lower else [])
    status["fig10_11"] = _verdict(sum(parts), len(parts), detail)
    lines += [f"{PAPER['fig10_11']}: {detail}.", ""]
    return lines, status


def _section_distance(t: pd.DataFrame, figures: Path) -> tuple[list[str], dict[str, str]]:
    lines, med, _ = _reference_section(
        t, ["pini2013_fig12"], "D", "## Sect. 5.3, Fig. 12: the source-to-nest distance", figures / "pini2013_fig12.png"
    )
    status: dict[str, str] = {}
    if med.empty:
        return lines, status
    close = []
    for (d, n), _ in med.groupby(level=[0, 1]):
        if d == 6.0:
            cb, ri = med.get((d, n, "cost-based"), np.nan), med.get((d, n, "random init"), np.nan)
            if np.isfinite(cb) and np.isfinite(ri):
                close.append((n, cb, ri, cb <= 1.1 * ri))
    detail = "; ".join(f"N = {n}: cost-based {cb:.0f}, random_init {ri:.0f}" for n, cb, ri, _ in close)
    held = sum(c[3] for c in close)
    text = f"{held} of {len(close)} N at most 10 % above random_init (close to it or below) ({detail})"
    status["fig12"] = _verdict(held, len(close), text)
    lines += ["Figure `pini2013_fig12.png`.", "", f"{PAPER['fig12']}: {status['fig12']}.", ""]
    return lines, status


def _section_exploration(t: pd.DataFrame, s: pd.DataFrame, figures: Path) -> tuple[list[str], dict[str, str]]:
    sub = t[t.sweep == "pini2013_fig13"]
    lines = ["## Sect. 5.4, Figs. 13-14: exploration against exploitation", ""]
    status: dict[str, str] = {}
    if sub.empty:
        return lines + [_not_run("fig13.toml"), ""], status
    sub = sub.assign(case=[c for c in sub.case])
    hours = sorted(sub.duration_h.unique())
    longest = hours[-1]
    judged = f"the checks and figures below use the {longest:g}-h runs" + (
        f" (the paper's {PAPER_HOURS['fig13']:g} h)" if longest == PAPER_HOURS["fig13"] else ""
    )
    if len(hours) > 1:
        judged += ", the shorter runs are shown beside them"
    lines += [
        f"`fig13.toml`: {_runs_note(sub)}; the camera range grows from 0.5 to 1.2 m at half time; {judged}. "
        "Median objects delivered in each half (the seeds' range in brackets):",
        "",
        "| hours | N | case | first half | second half | runs |",
        "|---|---|---|---|---|---|",
    ]

    def spread(x: pd.Series) -> str:
        return f"{x.median():.0f}" + (f" ({x.min():.0f}-{x.max():.0f})" if len(x) > 1 else "")

    for (h, n, case), g in sub.groupby(["duration_h", "N", "case"]):
        lines.append(
            f"| {h:g} | {n} | {case} | {spread(g.objects_delivered_first_half)} | "
            f"{spread(g.objects_delivered_second_half)} | {len(g)} |"
        )
    lines.append("")
    sub = sub[sub.duration_h == longest]
    first = sub.groupby(["N", "case"]).objects_delivered_first_half.median()
    second = sub.groupby(["N", "case"]).objects_delivered_second_half.median()
    checks, compared = [], []  # compared: (N, what, half, (case, case)) for the seeds' ranges
    for n in sorted(sub.N.unique()):
        f, sc = first[n], second[n]
        if "fixed 2.0" in f.index:
            checks.append((f"N = {n}: fixed 2.0 best of the references in the first half", f.idxmax() == "fixed 2.0"))
        if {"never partition", "fixed 2.0"} <= set(sc.index):
            checks.append(
                (
                    f"N = {n}: never partition ahead of fixed 2.0 in the second half",
                    sc["never partition"] > sc["fixed 2.0"],
                )
            )
        if {"cost-based eps 0", "cost-based eps 0.3"} <= set(sc.index) and n == 10:
            checks.append(
                (
                    f"N = {n}: eps = 0.3 ahead of eps = 0 in the second half",
                    sc["cost-based eps 0.3"] > sc["cost-based eps 0"],
                )
            )
            compared.append((n, f"N = {n}: eps = 0.3 against eps = 0", "second", ("eps 0.3", "eps 0")))
        if {"cost-based eps 0.3", "cost-based eps 0.6"} <= set(sc.index):
            checks.append(
                (
                    f"N = {n}: eps = 0.6 below eps = 0.3 in both halves",
                    bool(sc["cost-based eps 0.6"] < sc["cost-based eps 0.3"])
                    and bool(f["cost-based eps 0.6"] < f["cost-based eps 0.3"]),
                )
            )
            for half in ("first", "second"):
                compared.append((n, f"N = {n}: eps = 0.6 against eps = 0.3", half, ("eps 0.6", "eps 0.3")))
    detail = f"{longest:g}-h runs: " + "; ".join(f"{what}: {'yes' if ok else 'no'}" for what, ok in checks)
    status["fig13"] = _verdict(sum(ok for _, ok in checks), len(checks), detail)
    lines += [f"{PAPER['fig13']}: {status['fig13']}.", ""]
    if compared:
        lines += ["The epsilon comparisons against the seeds' scatter (each case's range over its seeds):", ""]
    for n, what, half, pair in compared:
        col = sub[sub.N == n].groupby("case")[f"objects_delivered_{half}_half"]
        lo, hi = col.min(), col.max()
        a, b = (f"cost-based {c}" for c in pair)
        apart = lo[a] > hi[b] or lo[b] > hi[a]
        lines.append(
            f"- {what}, {half} half: {lo[a]:.0f}-{hi[a]:.0f} against {lo[b]:.0f}-{hi[b]:.0f} "
            f"({'apart' if apart else 'overlapping: not settled by these seeds'})"
        )
    if compared:
        lines.append("")
    ns = sorted(sub.N.unique())
    cases = sorted(sub.case.unique())
    fig, axes = plt.subplots(len(ns), 2, figsize=(10, 3 * len(ns)), squeeze=False)
    for i, n in enumerate(ns):
        for j, half in enumerate(("objects_delivered_first_half", "objects_delivered_second_half")):
            g = sub[sub.N == n].assign(objects_delivered=lambda d, h=half: d[h], one="all")
            _boxes(axes[i, j], g, "one", cases, f"N = {n}, {'first' if j == 0 else 'second'} half")
    axes[0, 0].legend(fontsize=6)
    plots.save(fig, figures / "pini2013_fig13.png")
    sel = s[(s.sweep == "pini2013_fig13") & (s.algorithm == "cost_based") & (s.duration_h == longest)]
    rows, held, total = [], 0, 0
    for n in sorted(sel.N.unique()):
        g = sel[sel.N == n]
        _histograms(
            figures / f"pini2013_fig14_N{n}.png",
            g,
            sorted(g.epsilon.unique()),
            "epsilon",
            [2, 4],
            f"N = {n}, {longest:g} h: share of each L selected in the second and last quarters",
        )
        for eps in sorted(g.epsilon.unique()):
            q2 = _mean_selected(g[(g.epsilon == eps) & (g.quarter == 2)], 4.0)
            q4 = _mean_selected(g[(g.epsilon == eps) & (g.quarter == 4)], 4.0)
            moved = q4 > q2 + 0.25
            rows.append(f"| {n} | {eps:g} | {q2:.2f} | {q4:.2f} | {'yes' if moved else 'no'} |")
            total += 1
            held += moved if eps > 0 else not moved
    lines += [
        "Figure `pini2013_fig13.png`; selections (figures `pini2013_fig14_N*.png`):",
        "",
        "| N | epsilon | mean L, 2nd quarter (m) | mean L, last quarter | moved longer (> +0.25 m) |",
        "|---|---|---|---|---|",
        *rows,
        "",
    ]
    status["fig14"] = _verdict(
        held, total, f"{longest:g}-h runs: {held} of {total} (eps > 0 moved longer, eps = 0 did not)"
    )
    lines += [f"{PAPER['fig14']}: {status['fig14']}.", ""]
    return lines, status


def _section_long(t: pd.DataFrame, s: pd.DataFrame) -> tuple[list[str], dict[str, str]]:
    """Fig. 7's cost-based finding at the paper's run length (and any longer or shorter runs of
    ``fig7_long.toml``): whole runs, halves, and the ratios to the best fixed L and random_init."""
    sub = t[t.sweep == "pini2013_long"]
    lines = ["## Fig. 7 at the paper's run length: does the cost-based algorithm catch up?", ""]
    if sub.empty:
        return lines + [_not_run("fig7_long.toml"), ""], {}
    lines += [
        f"`fig7_long.toml`: {_runs_note(sub)}. Objects delivered, median over seeds:",
        "",
        "| hours | N | sigma | case | whole run | first half | second half | times lost | runs |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    keys = ["duration_h", "N", "sigma"]
    for (h, n, sg, case), g in sub.groupby([*keys, "case"]):
        lines.append(
            f"| {h:g} | {n} | {_sigma_label(sg)} | {case} | {g.objects_delivered.median():.0f} | "
            f"{g.objects_delivered_first_half.median():.0f} | {g.objects_delivered_second_half.median():.0f} | "
            f"{g.times_lost.median():.0f} | {len(g)} |"
        )
    rows = []
    for (h, n, sg), g in sub.groupby(keys):
        whole = g.groupby("case").objects_delivered.median()
        second = g.groupby("case").objects_delivered_second_half.median()
        fixed = [c for c in whole.index if c.startswith("fixed")]
        if not fixed:
            continue
        best = whole[fixed].idxmax()
        # "cost-based" is today's reading; other cost-based cases (a reading run at this length) are
        # measured the same way but do not count towards the check.
        for case in sorted(set(g[g.algorithm == "cost_based"].case), key=lambda c: c != "cost-based"):
            rows.append(
                dict(
                    h=h,
                    n=n,
                    sg=sg,
                    case=case,
                    whole=whole[case] / whole[best],
                    second=second[case] / second[best],
                    rand=whole.get("random init", float("nan")),
                    cb=whole[case],
                    best=best,
                )
            )
    longest = max((r["h"] for r in rows), default=None)
    checks = []
    lines.append("")
    for r in rows:
        who = "" if r["case"] == "cost-based" else f" ({r['case']}, a reading: not in the check)"
        text = (
            f"{r['h']:g} h, N = {r['n']}, {_sigma_label(r['sg'])}{who}: {r['whole']:.2f} of the best fixed L run "
            f"({r['best']}) over the whole run ({r['second']:.2f} in the second half)"
        )
        if np.isfinite(r["rand"]):
            text += f", cost-based {r['cb']:.0f} against random_init {r['rand']:.0f}"
        if "sweep" in s:
            q4 = s[(s.sweep == "pini2013_long") & (s.case == r["case"]) & (s.quarter == 4)]
            q4 = q4[(q4.duration_h == r["h"]) & (q4.N == r["n"]) & (q4.sigma == r["sg"])]
            if not q4.empty:
                text += f"; the cost-based robots' most selected L in the last quarter: {_mode(q4)} m"
        lines.append(f"- {text}.")
        if r["h"] == longest and r["case"] == "cost-based":
            checks += [r["whole"] >= 0.9] + ([r["cb"] > r["rand"]] if np.isfinite(r["rand"]) else [])
    held = sum(checks)
    detail = (
        f"at {longest:g} h: {held} of {len(checks)} checks hold (whole run >= 0.90 of the best fixed L; ahead of "
        "random_init), per condition above"
        if checks
        else "no condition with cost-based and a fixed L"
    )
    lines += ["", f"{PAPER['long']}: {_verdict(held, len(checks), detail)}.", ""]
    references, status = _long_references(sub)
    return lines + references, {"long": _verdict(held, len(checks), detail), **status}


def _long_references(sub: pd.DataFrame) -> tuple[list[str], dict[str, str]]:
    """Fig. 7's first two findings (the best fixed L, never partition) from the longest runs of
    ``fig7_long.toml``, with the fixed lengths each condition ran: the lines and their verdicts."""
    status: dict[str, str] = {}
    runs = sub[sub.duration_h == sub.duration_h.max()]
    h = float(runs.duration_h.iloc[0])
    fixed = sorted(c for c in set(runs.case) if c.startswith("fixed"))
    cases = fixed + [c for c in ("never partition", "random init", "cost-based") if c in set(runs.case)]
    med = _medians(runs[runs.case.isin(cases)], ["N", "sigma", "case"])
    best_L, shown = {}, []
    for (n, sg), g in runs.groupby(["N", "sigma"]):
        case, _ = _best_fixed(g[g.case.isin(fixed)])
        if case is None:
            continue
        best_L[(n, sg)] = float(case.split()[1])
        ran = sorted(float(c.split()[1]) for c in set(g.case) if c in fixed)
        shown.append(f"N = {n}, {_sigma_label(sg)}: {best_L[(n, sg)]:g} m (of {ran[0]:g}-{ran[-1]:g} m)")
    held, total, detail = _shrink_checks(best_L)
    status["long_best_fixed"] = _verdict(held, total, f"{h:g}-h runs: {detail}")
    held, total, never = _never_partition_checks(med, fixed, cases)
    status["long_never"] = _verdict(held, total, f"{h:g}-h runs: {never}" if total else "")
    return [
        f"The best fixed L of the {h:g}-h runs, among the fixed lengths each condition ran: {'; '.join(shown)}.",
        "",
        f"- {PAPER['fig7_best_fixed']}: {status['long_best_fixed']}.",
        f"- {PAPER['fig7_never']}: {status['long_never']}.",
        "",
    ], status


def _learning_lines(t: pd.DataFrame) -> list[str]:
    """How much of the cost-based robots' choosing is still exploring, per quarter of the run: the
    share of choices of a length never updated yet, and of the length with the fewest updates."""
    cols = [f"{kind}_share_q{q}" for kind in ("untried", "fewest") for q in range(1, 5)]
    have = t[(t.algorithm == "cost_based") & t[cols].notna().any(axis=1)] if set(cols) <= set(t) else t.iloc[:0]
    if have.empty:
        return []
    lines = [
        "- How long they explore, measured per quarter of each run (a quarter of 2 h is 30 min, of 20 h 5 h; "
        "median over seeds): the share of choices of a length never updated by Eq. 3 ('untried'), and of the "
        "length with the fewest updates of the robot's table ('fewest'). With near-zero initial costs and "
        "alpha = 0.25 an entry's estimate is (1 - 0.75^k) of its cost after k updates, so a greedy robot "
        "prefers the least-updated lengths until every entry has had about eight:",
        "",
        "  | sweep | case | hours | N | sigma | untried q1-q4 | fewest q1-q4 | runs |",
        "  |---|---|---|---|---|---|---|---|",
    ]
    for (sweep, case, h, n, sg), g in have.groupby(["sweep", "case", "duration_h", "N", "sigma"]):
        med = g[cols].median()
        untried = " / ".join(f"{med[f'untried_share_q{q}']:.2f}" for q in range(1, 5))
        fewest = " / ".join(f"{med[f'fewest_share_q{q}']:.2f}" for q in range(1, 5))
        lines.append(f"  | {sweep} | {case} | {h:g} | {n} | {_sigma_label(sg)} | {untried} | {fewest} | {len(g)} |")
    return lines + [""]


def _section_differences(t: pd.DataFrame, s: pd.DataFrame, tested: list[str], long: str) -> list[str]:
    """Where the cost-based robots fall behind, what the tables say about why, and what is untested."""
    lines = ["## Where we differ, and the likely reasons", ""]
    ran, every = set(t.sweep), t
    t = t[~t.sweep.isin(list(READINGS))]  # today's reading only (the others: 'Readings tested')
    s = s[~s.sweep.isin(list(READINGS))] if "sweep" in s else s
    cost = t[t.algorithm == "cost_based"]
    fixed = t[t.algorithm == "fixed"]
    if cost.empty or fixed.empty:
        return lines + ["(needs cost-based and fixed runs)", ""]
    keys = ["sweep", "N", "sigma", "arena", "D", "duration_h", "fidelity"]
    pairs = _cost_and_best_fixed(cost, fixed, keys)
    with np.errstate(divide="ignore", invalid="ignore"):  # a best fixed L never lost: no ratio for that case
        ratio = np.array([c.times_lost.median() / np.float64(f.times_lost.median()) for c, f in pairs], float)
    ratio = ratio[np.isfinite(ratio)]
    walk_cb, walk_best = (np.array([_walk_share(runs[i]) for runs in pairs]) for i in (0, 1))
    sel = s[(s.algorithm == "cost_based") & (s.quarter == 4)]
    total = sel["count"].sum()
    beyond = sel[np.isfinite(sel.L_sel) & (sel.L_sel >= sel.D.fillna(4.0))]["count"].sum()
    share_np = sel[~np.isfinite(sel.L_sel)]["count"].sum() / total if total else float("nan")
    cb_med = cost.groupby(keys).objects_delivered.median()
    best_med = fixed.groupby(keys + ["case"]).objects_delivered.median().groupby(level=keys).max()
    paired = cb_med.index.intersection(best_med.index)
    share = (cb_med[paired] / best_med[paired]).to_numpy(float)
    lines += [
        f"The cost-based robots deliver less than the best fixed L in {int((share < 1).sum())} of the {len(share)} "
        f"conditions with both (sweep, N, sigma, arena, hours), and at least 0.90 of it in {int((share >= 0.9).sum())} "
        "(the paper: near it in most). What the tables say:",
        "",
        "- They get lost more: the median times lost of cost-based over the best fixed L's, per condition (case): "
        + (
            f"{ratio.min():.2f}-{ratio.max():.2f} (median {np.median(ratio):.2f}; {len(ratio)} cases)."
            if ratio.size
            else "no case where the best fixed L's robots got lost (no ratio)."
        ),
        "- So they spend more of their time on the random walk of a lost robot (random_walk_time over N times the "
        "run's length, median per condition): "
        + (
            f"cost-based {np.median(walk_cb):.2f} (conditions {np.min(walk_cb):.2f}-{np.max(walk_cb):.2f}), the best "
            f"fixed L {np.median(walk_best):.2f} ({np.min(walk_best):.2f}-{np.max(walk_best):.2f}), over "
            f"{len(walk_cb)} conditions. An instrumented run (2026-12-24: N = 20, sigma_bar, 2 h, every subtask's "
            "Eq. 4 terms logged) shows where: a cost-based robot that takes a dropped object mid-way and carries it "
            "a short L returns to a spot no robot upstream keeps supplied, searches there in vain and gets lost, "
            "where in a swarm of one fixed L the robot upstream drops its objects at that spot; so in a mixed "
            "swarm a short L costs more than it would if every robot chose it."
            if len(walk_cb)
            else "no condition with both."
        ),
        f"- In the last quarter {share_np:.0%} of their choices are L_np and {beyond / total if total else 0:.1%} "
        "are lengths at or beyond D (a trip with one always reaches the nest first and updates a shorter L_i, so "
        "the entry keeps its random initial cost: a trap of Eqs. 1-2 with the index recomputed at the nest, open "
        "once D^ overestimates D).",
        f"- Time to learn: our Fig. 7 runs last 2 h, the paper's 20 h; at its length (section 'Fig. 7 at the "
        f"paper's run length'): {long}.",
        *_fidelity_lines(t),
        *_learning_lines(every),
        "- Two departures from the paper found by a review (2026-12-22) are fixed in every run of these tables: a "
        "trip with L_np updated the index recomputed from its distance, so once D^ (a running maximum of noisy "
        "estimates) exceeded the trips' length by Delta / 2, full trips updated the longest L_i and L_np's cost froze "
        '(reading `np_update = "recomputed"`); and returning robots took objects near the target, where Fig. 4 '
        "has them ignore objects on the way (reading `ignore_objects_on_return = false`).",
        "- What remains (read from the code and one 27-min probe run; the shares above measure its first part): "
        "Eq. 3 from near-zero random costs leaves an entry a quarter of its cost after one update, so a greedy "
        "robot tries every entry several times before its estimates hold; and a trip that reaches the nest updates "
        "the entry of the distance it travelled, so the entry of a long L is updated only by trips that start at "
        "least L from the nest, while the entry of L_1 takes the last leg of every trip that reaches the nest "
        "within 1.5 Delta of its grip, whatever L was chosen, with the crowding at the nest in its Theta_n (scaled "
        "by D^ / L_1 in Eq. 4), so the shortest length looks dearer than a robot carrying it would find it (a "
        "review's instrumented run, 2026-12-22). A robot with one fixed L keeps no table and is immune to all of it.",
        "",
        "Readings tested (section 'Readings tested'), each against today's in the conditions of Fig. 7's runs:",
        "",
        *(tested or ["- (none in the tables)"]),
        "",
    ]
    untested = [f"- {text}" for key, text in UNTESTED.items() if key not in ran]
    if untested:
        lines += ["Untested readings that may matter (each needs its sweep run: section 'Readings tested'):", ""]
        lines += untested + [""]
    return lines


def _cost_and_best_fixed(cost: pd.DataFrame, fixed: pd.DataFrame, keys: list[str]) -> list[tuple]:
    """Per condition (``keys``) with both: (its cost-based runs, the runs of its best fixed L,
    ``_best_fixed``)."""
    pairs = []
    for k, rows in fixed.groupby(keys):
        c = cost[(cost[keys] == pd.Series(k, index=keys)).all(axis=1)]
        if len(c):
            pairs.append((c, _best_fixed(rows)[1]))
    return pairs


def _walk_share(runs: pd.DataFrame) -> float:
    """The median share of robot time in the random walk of a lost robot: random_walk_time over
    N times the run's length."""
    return float((runs.random_walk_time / (runs.N * runs.duration_h * 3600.0)).median())


def _fidelity_lines(t: pd.DataFrame) -> list[str]:
    """Whether the fast level makes the cost-based robots' gap: Fig. 7's measure at both levels."""
    sub = t[t.sweep == "pini2013_fidelity"]
    of_best = _of_best_by_level(sub)
    if set(of_best) != {"full", "fast"}:
        return []
    ratios = _fast_over_full(sub)
    fixed = [r for c, r in ratios.items() if c.startswith("fixed")]
    full, fast = of_best["full"][0], of_best["fast"][0]
    effect = "widens the gap" if fast < full else "does not widen the gap"
    return [
        f"- The fast level: in the fidelity check (section 'Fidelity check') cost-based delivers {full:.2f} of the "
        f"best fixed L in full 3D and {fast:.2f} at the fast level; the fixed lengths deliver "
        f"{min(fixed):.2f}-{max(fixed):.2f} as much at the fast level as in full 3D, cost-based "
        f"{ratios['cost-based']:.2f}: the fast level {effect}"
        + (", but the gap is there in full 3D too." if full < 0.9 else ".")
    ]


def _conds(conds: list[tuple]) -> str:
    """' (N = 4, 0.2 sigma_bar; ...)' for conditions (N, sigma); '' for none."""
    return f" ({'; '.join(f'N = {n}, {_sigma_label(sg)}' for n, sg in conds)})" if conds else ""


def _best_fixed(fixed: pd.DataFrame) -> tuple[str | None, pd.DataFrame]:
    """The fixed case of the highest median delivered, and its rows (None, empty: no fixed runs)."""
    if fixed.empty:
        return None, fixed
    case = fixed.groupby("case").objects_delivered.median().idxmax()
    return case, fixed[fixed.case == case]


def _section_readings(t: pd.DataFrame) -> tuple[list[str], list[str]]:
    """Each reading tested against today's cost-based robots and the best fixed L, per condition (the best
    fixed L of Fig. 7's runs, or of the reading's own fixed runs where its sweep has them); and a line per
    reading for 'Where we differ'."""
    lines = ["## Readings tested", ""]
    basic = t[t.sweep == "pini2013_basic"]
    present = [k for k in READINGS if (t.sweep == k).any()]
    if not present:
        return lines + [_not_run(f) for _, f, _, _ in READINGS.values()] + [""], []
    basic = basic[basic.seed.isin(set(t[t.sweep.isin(present)].seed))]  # today's at the readings' seeds only
    own_fixed = [k for k in present if (t[t.sweep == k].algorithm == "fixed").any()]
    lines += [
        "Readings of 'Where we differ' (and of 'Readings where the paper is silent'), each switched by a setting "
        "whose default is today's, one at a time (the last: several together), each run in the conditions and "
        "seeds of `fig7.toml`'s reduced runs (whose cost-based rows at the same seeds are today's reading and whose "
        "fixed rows give today's best fixed L):",
        "",
    ]
    for key in READINGS:
        what, sweep_file, param, definition = READINGS[key]
        ran = f"{_runs_note(t[t.sweep == key])}" if key in present else _not_run(sweep_file)
        lines.append(f"- **{what}** (`{sweep_file}`, `{param}`): {definition}. {ran}.")
    lines += [
        "",
        "Median per condition; 'of best fixed': the median over the best fixed L's median (criterion for 'near': "
        ">= 0.90). A reading whose sweep runs fixed L robots too (it changes every robot: "
        + (", ".join(READINGS[k][0] for k in own_fixed) or "none in the tables")
        + ") is measured against the best of those ('best fixed, <reading>' rows), the others against today's "
        "(their fixed L robots ran with today's readings; objects taken again near the target would move them too). "
        "With 2 seeds a condition's difference smaller than its seeds' range is not a finding.",
        "",
        "| N | sigma | case | delivered | seeds' range | of best fixed | times lost | transfers per object | runs |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    conds = sorted({(n, sg) for k in present for n, sg in zip(t[t.sweep == k].N, t[t.sweep == k].sigma, strict=True)})
    ratios: dict[str, list[tuple]] = {"cost-based": []}
    refs: dict[str, list[tuple]] = {}  # a reading's own best fixed per condition: (n, sigma, case, median)
    today_best: dict[tuple, tuple] = {}
    spans: dict[tuple, tuple] = {}  # (reading, n, sigma): the seeds' lowest and highest share of the best fixed
    for n, sg in conds:
        here = basic[(basic.N == n) & (basic.sigma == sg)]
        best_case, best_rows = _best_fixed(here[here.algorithm == "fixed"])
        best = best_rows.objects_delivered.median() if best_case else float("nan")
        today_best[(n, sg)] = (best_case, best)
        rows = [
            (f"best fixed ({best_case})", None, best_rows, best),
            ("cost-based (today)", "cost-based", here[here.case == "cost-based"], best),
        ]
        for key in present:
            sub = t[(t.sweep == key) & (t.N == n) & (t.sigma == sg)]
            ref = best
            case, own = _best_fixed(sub[sub.algorithm == "fixed"])
            if case:
                ref = own.objects_delivered.median()
                refs.setdefault(key, []).append((n, sg, case.split(",")[0], ref))
                rows.append((f"best fixed, {READINGS[key][0]} ({case.split(',')[0]})", None, own, ref))
            rows.append((f"cost-based, {READINGS[key][0]}", key, sub[sub.algorithm == "cost_based"], ref))
        for label, key, g, ref in rows:
            if g.empty:
                continue
            med = g.objects_delivered.median()
            ratio = med / ref
            if key:
                ratios.setdefault(key, []).append((n, sg, ratio))
                spans[(key, n, sg)] = (g.objects_delivered.min() / ref, g.objects_delivered.max() / ref)
            lines.append(
                f"| {n} | {_sigma_label(sg)} | {label} | {med:.0f} | {g.objects_delivered.min():.0f}-"
                f"{g.objects_delivered.max():.0f} | {ratio:.2f} | {g.times_lost.median():.0f} | "
                f"{g.transfers_per_object.median():.2f} | {len(g)} |"
            )
    today = {(n, sg): r for n, sg, r in ratios["cost-based"]}
    summary, tested, most = [], [], 0
    for key in present:
        rs = ratios.get(key, [])
        within = sum(r >= 0.9 for *_, r in rs)
        better = sum(r > today.get((n, sg), np.inf) for n, sg, r in rs)
        here = [(n, sg) for n, sg, _ in rs if ("cost-based", n, sg) in spans]
        above = [c for c in here if spans[(key, *c)][0] > spans[("cost-based", *c)][1]]
        below = [c for c in here if spans[(key, *c)][1] < spans[("cost-based", *c)][0]]
        paired = [(today[(n, sg)], r) for n, sg, r in rs if (n, sg) in today]
        change = "; ".join(
            f"N = {n}, {_sigma_label(sg)} {today.get((n, sg), np.nan):.2f} -> {r:.2f}" for n, sg, r in rs
        )
        own = ""
        if key in refs:
            own = (
                " (the reading's own best fixed L: "
                + "; ".join(
                    f"N = {n}, {_sigma_label(sg)} {case} {med:.0f}, today {today_best[(n, sg)][0]} "
                    f"{today_best[(n, sg)][1]:.0f}"
                    for n, sg, case, med in refs[key]
                )
                + ")"
            )
        text = (
            f"{READINGS[key][0]}: of the best fixed L{own}, {change}; a higher share than today in {better} of "
            f"{len(paired)} conditions (every seed above every seed of today's in {len(above)}{_conds(above)}, below "
            f"in {len(below)}{_conds(below)}); within 10 % of the best fixed L in {within} of {len(rs)} (today: "
            f"{sum(r >= 0.9 for r, _ in paired)})"
        )
        summary.append(f"- {text}.")
        tested.append(f"- {READINGS[key][2]} ({text}).")
        most = max(most, within)
    lines += ["", "What each reading changed (today -> reading B, delivered over the best fixed L's, medians):", ""]
    lines += summary + [""]
    if tested:
        reach = "none" if most == 0 else f"at most {most}"
        tested.append(
            f"- In all: the readings tested bring the cost-based robots within 10 % of the best fixed L in {reach} "
            f"of the {len(conds)} conditions, one reading (or combination) at a time."
        )
    return lines, tested


def _fast_over_full(sub: pd.DataFrame) -> dict[str, float]:
    """The fidelity check's rows ``sub``: per case run at both levels, the median delivered at the fast
    level over the median in full 3D (cases in order)."""
    med = sub.groupby(["case", "fidelity"]).objects_delivered.median().unstack()
    if not {"fast", "full"} <= set(med.columns):
        return {}
    return (med.fast / med.full).dropna().to_dict()


def _of_best_by_level(sub: pd.DataFrame) -> dict[str, tuple[float, str]]:
    """Fig. 7's measure at each fidelity level of the fidelity check's rows ``sub``: {level: (median
    delivered of cost-based over the best fixed L's, that fixed case)}, for the levels with both."""
    out = {}
    for fid in ("full", "fast"):
        here = sub[sub.fidelity == fid]
        case, rows = _best_fixed(here[here.algorithm == "fixed"])
        cost = here[here.case == "cost-based"]
        if case and not cost.empty:
            out[fid] = (cost.objects_delivered.median() / rows.objects_delivered.median(), case)
    return out


def _section_fidelity(t: pd.DataFrame) -> tuple[list[str], str]:
    sub = t[t.sweep == "pini2013_fidelity"]
    lines = ["## Fidelity check: full 3D against the fast level", ""]
    if sub.empty:
        return lines + [_not_run("fidelity_check.toml"), ""], "not run"
    lines += [
        f"`fidelity_check.toml`: {_runs_note(sub)}.",
        "",
        "| case | fidelity | delivered, median | seeds' range | times lost, median | runs | wall s per simulated h |",
        "|---|---|---|---|---|---|---|",
    ]
    med = {}
    for (case, fid), g in sub.groupby(["case", "fidelity"]):
        med[(case, fid)] = g.objects_delivered.median()
        lines.append(
            f"| {case} | {fid} | {med[(case, fid)]:.0f} | {g.objects_delivered.min():.0f}-"
            f"{g.objects_delivered.max():.0f} | {g.times_lost.median():.0f} | {len(g)} | "
            f"{(g.wall_seconds / g.duration_h).median():.0f} |"
        )
    ratios = _fast_over_full(sub)
    within = ratios and all(abs(r - 1) <= 0.15 for r in ratios.values())
    verdict = "within 15 %" if within else "differ by more than 15 %"
    detail = ", ".join(f"{c} {r:.2f}" for c, r in ratios.items())
    apart = []  # cases whose seeds' ranges at the two levels do not overlap
    for c in sorted({c for c, _ in med}):
        fast = sub[(sub.case == c) & (sub.fidelity == "fast")].objects_delivered
        full = sub[(sub.case == c) & (sub.fidelity == "full")].objects_delivered
        if len(fast) and len(full) and (fast.max() < full.min() or fast.min() > full.max()):
            apart.append(f"{c} (fast {'below' if fast.max() < full.min() else 'above'})")
    lines += ["", f"Fast / full medians of delivered objects: {detail} ({verdict})."]
    if apart:
        lines.append(f"The seeds' ranges of the two levels do not overlap for {', '.join(apart)}.")
    of_best = _of_best_by_level(sub)
    if of_best:
        text = "; ".join(f"{fid} {r:.2f} ({best} best)" for fid, (r, best) in of_best.items())
        lines.append(f"Cost-based over the best fixed L run, at each level: {text}.")
    lines.append("")
    return lines, f"{verdict} (fast / full = {detail})"


def write_report(study: Path, outputs: list[Path], figures: Path) -> Path:
    """Extract ``outputs`` into ``study``/results, then write ``study``/REPORT.md from the results."""
    study, figures = Path(study), Path(figures)
    figures.mkdir(parents=True, exist_ok=True)
    results = study / "results"
    extract(study, [Path(o) for o in outputs], results)
    runs_path = results / "runs.csv.gz"
    t = pd.read_csv(runs_path) if runs_path.exists() else pd.DataFrame(columns=RUN_COLUMNS)
    sel_path = results / "selections.csv.gz"
    s = pd.read_csv(sel_path) if sel_path.exists() else pd.DataFrame(columns=["sweep", "quarter", "L_sel", "count"])
    basic, st_basic = _section_basic(t, s, figures)
    env, st_env = _section_environment(t, s, figures)
    dist, st_dist = _section_distance(t, figures)
    expl, st_expl = _section_exploration(t, s, figures)
    long, st_long = _section_long(t, s)
    fid, st_fid = _section_fidelity(t)
    readings, tested = _section_readings(t)
    status = {**st_basic, **st_env, **st_dist, **st_expl, **st_long}
    rows = [
        ("Fig. 7: best fixed L", "fig7_best_fixed"),
        ("Fig. 7: never partition", "fig7_never"),
        ("Fig. 7: cost-based", "fig7_cost"),
        ("Figs. 8-9: selected L", "fig8_9"),
        ("Figs. 10-11: environment size", "fig10_11"),
        ("Fig. 12: D = 6 m", "fig12"),
        ("Fig. 13: exploration, objects", "fig13"),
        ("Fig. 14: exploration, selected L", "fig14"),
        ("Fig. 7 at 20 h: best fixed L", "long_best_fixed"),
        ("Fig. 7 at 20 h: never partition", "long_never"),
        ("Fig. 7 at 20 h: cost-based", "long"),
    ]
    lines = [
        "# Pini et al. 2013: autonomous task partitioning by cost estimation: reproduction report",
        "",
        "Generated by `swarm-mj report runs/pini2013 [--from OUT/...]` from the tables in `runs/pini2013/results/` "
        "(`runs.csv.gz`: a row per run; `selections.csv.gz`: the partition lengths chosen per quarter of each run). "
        "Figures go to the `--figures` folder.",
        "",
        "## Status",
        "",
        "Each row: the paper's finding (Sect. 5's text; its figures give no numbers), ours, and the verdict "
        "(*reproduced*: every comparison holds; *partly*: some do; *not reproduced*: none). The runs behind each "
        "row are given in its section. **Our designs are reduced** (fewer seeds, swarm sizes, noise levels and "
        "simulated hours than the paper's 20 h x 20 seeds; each section says which), so a verdict is as strong as "
        "those runs.",
        "",
        "| figure | paper | ours |",
        "|---|---|---|",
    ]
    for label, key in rows:
        lines.append(f"| {label} | {PAPER[key]} | {status.get(key, 'not run')} |")
    lines += [f"| fidelity check | (ours) | {st_fid} |", ""]
    differences = _section_differences(t, s, tested, st_long.get("long", "not run"))
    lines += basic + long + env + dist + expl + fid + differences + readings
    lines += [
        "## Readings where the paper is silent or ambiguous",
        "",
        "- **Grip time** (the paper draws it from 80 samples of real foot-bots it does not list): after the "
        "robot reaches the object it waits a time drawn per grip from a lognormal distribution with median 8 s "
        "and log-sd 0.5, clipped to [3, 30] s (mean about 9 s). Our choice: a few seconds to align the turret "
        "and close the gripper, with a long tail for fumbled grips; the draw spanning from the moment the object "
        "was perceived (`grip_time_from = \"perception\"`) is tested in 'Readings tested'.",
        "- **Start**: the paper starts the robots inside the nest; its 1.4 x 0.45 m patch holds at most 13 "
        "foot-bots placed at random, so every N starts in the 2.0 x 0.8 m area in front of it.",
        "- **Theta_n, Theta_g, Theta_rw** (Eq. 4): per subtask (grip to grip), Theta_rw is the time spent in "
        "random walk after getting lost, Theta_g the time from seeing an object to gripping it (approach and "
        "grip time), Theta_n the rest (carrying, dropping, returning, neighbourhood search).",
        "- **L_np in Eq. 4**: its length is the distance travelled to the nest, at least Delta (D^ if the nest "
        "was not reached), so D^ / L scales the trip's cost to the whole task as for an L_i; with D^ as its "
        "length (the ratio 1: `np_update = \"recomputed\"`, tested in 'Readings tested') L_np looks cheaper by "
        "D^'s overestimate.",
        "- **The index recomputed at the nest** (a trip whose L_i exceeded the distance to the nest): L_np when "
        "the distance travelled exceeds every L_i (Delta (N - 1)), else the nearest L_i; the next shorter one "
        "(`nest_index = \"shorter\"`) is tested in 'Readings tested'. A trip with L_np updates L_np (Sect. 3.2.2 "
        "recomputes the index because 'the value L_i selected ... exceeds the distance between the robot and the "
        "nest', which L_np never does).",
        "- **Objects on the way back**: a returning robot ignores every object until its neighbourhood search at "
        "the target starts, within 0.1 m of it (Fig. 4; taking them again within 0.5 m, "
        "`ignore_objects_on_return = false`, is tested in 'Readings tested').",
        "- **Random initial costs**: uniform in [0, 1) s, far below any measured cost, so that a robot tries "
        "every new length before it relies on its estimates (the paper does not give the range); costs on the "
        "measured scale (`initial_cost_mode = \"known_mean\"`) are tested in 'Readings tested'.",
        "- **Objects taken by others**: an object mark within 0.22 m of a blue LED ring (a robot approaching or "
        "carrying) is ignored; an approach that does not end in a grip within 30 s is given up and objects are "
        "ignored for 10 s.",
        "- **Odometry drift** as Alg. 1 is printed: only a right speed > 0 and a left speed < 0 are changed; mu "
        'is redrawn at every grip; line 5 as a left speed > 0 (the swarm\'s `drift_model = "left_forward"`) is '
        "tested in 'Readings tested'.",
        "- **Spare objects**: the source refills from a stock of 40 objects kept off the arena; delivered objects "
        "return to it.",
        "- **Delivery**: a released object is delivered when its centre lies in the nest patch (Sect. 4.1: 'a robot "
        "releases an object within the nest'); when the releasing robot's centre may be there instead "
        '(`nest_release = "object_or_robot"`, found by a review: a robot on the patch facing out took an object '
        "lying just outside it and released it again at once) is tested in 'Readings tested'.",
        "",
    ]
    out = study / "REPORT.md"
    out.write_text("\n".join(lines))
    return out
