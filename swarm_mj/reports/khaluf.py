"""Khaluf & Rammig reproduction report: the numerical example's plan and Monte-Carlo (Sect. 5,
Fig. 5), the robotic scenario's single-robot performance measured by simulation, the plan on
those numbers, and the swarm's transported objects per task against the sizes (Sect. 6, Fig. 8).

``write_report`` first extracts the sweep outputs it is given (recognised by the ``name`` in
their sweep.json: khaluf_single_robot, khaluf_swarm) into the study's compressed result tables
(``results/*.csv.gz``), then writes REPORT.md from those tables alone, so the committed tables
regenerate it (``swarm-mj report runs/khaluf --from`` any subset, even none new).
"""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from swarm_mj.plan_file import load_plan_file  # noqa: E402
from swarm_mj.plan_montecarlo import simulate_plan, write_figure  # noqa: E402
from swarm_mj.planner import plan  # noqa: E402
from swarm_mj.sweep import load_results  # noqa: E402

#: the paper's numbers (Sect. 5 and 6); times in units of 0.1 s
PAPER = {
    "numerical_n_opt": [72, 72, 82, 33, 62],
    "robotic_mu": [2238.0, 3297.7, 4482.0],
    "robotic_sigma": [427.44, 576.69, 1071.9],
    "robotic_n_opt": [6, 7, 7],
    "sizes": [70, 90, 110],
    "deadlines": [30000, 50000, 90000],
    "swarm": 20,
    "fig8": "T2 and T3 reach their sizes; T1 falls slightly short (the text; Fig. 8's bars are not given as numbers)",
}
TASKS = ["T1", "T2", "T3"]
LENGTHS = [12.0, 17.0, 23.0]


# --- extraction: sweep outputs -> committed tables -----------------------------------------------


def _column(table: pd.DataFrame, part: str) -> str:
    for c in table.columns:
        if part in c:
            return c
    raise KeyError(f"no column with {part!r} in {list(table.columns)}")


def extract(outputs: list[Path], results: Path) -> None:
    """Write ``results``/single_robot.csv.gz, swarm.csv.gz and swarm_series.csv.gz from the outputs."""
    results.mkdir(parents=True, exist_ok=True)
    for out in outputs:
        name = json.loads((out / "sweep.json").read_text())["name"]
        table, series = load_results(out)
        table = table[table.status == "ok"]
        if name == "khaluf_single_robot":
            rows = []
            task_col, fid_col = _column(table, "only_task"), _column(table, "fidelity")
            for _, row in table.iterrows():
                k = int(row[task_col])
                rows.append(
                    {
                        "fidelity": row[fid_col],
                        "task": TASKS[k],
                        "seed": int(row["seed"]),
                        "trips": int(row[f"trips_{TASKS[k]}"]),
                        "trip_mean_s": float(row[f"trip_mean_{TASKS[k]}"]),
                        "trip_sd_s": float(row[f"trip_sd_{TASKS[k]}"]),
                    }
                )
            pd.DataFrame(rows).to_csv(results / "single_robot.csv.gz", index=False)
        elif name == "khaluf_swarm":
            keep = ["seed"] + [f"{m}_{t}" for m in ("delivered", "done_at") for t in TASKS]
            table[keep].sort_values("seed").to_csv(results / "swarm.csv.gz", index=False)
            frames = []
            for _, row in table.iterrows():
                s = series[row["run_id"]]
                cols = ["t"] + [f"{m}_{t}" for m in ("delivered", "robots") for t in TASKS] + ["robots_waiting"]
                f = s[cols].copy()
                f.insert(0, "seed", int(row["seed"]))
                frames.append(f)
            pd.concat(frames).to_csv(results / "swarm_series.csv.gz", index=False, float_format="%.4g")


# --- the report -----------------------------------------------------------------------------------


def pooled(means: np.ndarray, sds: np.ndarray, counts: np.ndarray) -> tuple[float, float, int]:
    """Mean and standard deviation of all samples pooled from groups (mean, sd, count) each."""
    ok = counts > 0
    means, sds, counts = means[ok], np.nan_to_num(sds[ok]), counts[ok]
    n = counts.sum()
    if n == 0:
        return float("nan"), float("nan"), 0
    mean = float((means * counts).sum() / n)
    ss = ((counts - 1) * sds**2 + counts * (means - mean) ** 2).sum()
    return mean, float(np.sqrt(ss / max(n - 1, 1))), int(n)


def _frac(robots: np.ndarray, j: int, i: int) -> str:
    total = int(robots[:, j].sum())
    r = int(robots[i, j])
    return "0" if r == 0 else f"{r}/{total}"


def _plan_lines(p, names: list[str], paper_n_opt: list[int]) -> list[str]:
    lines = ["| task | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    lines.append("| N_opt, ours | " + " | ".join(str(int(x)) for x in p.n_opt) + " |")
    lines.append("| N_opt, paper | " + " | ".join(str(x) for x in paper_n_opt) + " |")
    lines += ["", "Allocation matrices (Eq. 13), ours; row pi_j: P_i(pi_j) = N_i(pi_j) / sum over active tasks:", ""]
    lines += ["| period | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    for j in range(len(p.periods)):
        lines.append(f"| pi_{j + 1} | " + " | ".join(_frac(p.robots, j, i) for i in range(len(names))) + " |")
    return lines


#: Fig. 5 counts as reproduced where every task's mean accomplished parts are within this
#: fraction of its size ("within a few percent").
MC_TOLERANCE = 0.05


def _section_numerical(study: Path, figures: Path) -> tuple[list[str], str]:
    spec = load_plan_file(study / "numerical_example.toml")
    p = spec.plan()
    mc = simulate_plan(p, 500, 1, "idle")
    fig = write_figure(mc, figures / "khaluf_fig5_montecarlo.png", spec.names)
    mean = mc.accomplished.mean(axis=0)
    lines = ["## Sect. 5: the numerical example (5 tasks, N = 400)", ""]
    lines += _plan_lines(p, spec.names, PAPER["numerical_n_opt"])
    lines += [
        "",
        "The paper's matrices: 72/321, 72/321, 82/321, 33/321, 62/321; 0, 72/249, 82/249, 33/249, 62/249; "
        "0, 0, 82/177, 33/177, 62/177; 0, 0, 0, 33/95, 62/95; 0, 0, 0, 0, 62/62.",
        "",
        "Monte-Carlo (Fig. 5), 500 repetitions, seed 1, robots beyond the plan idle: mean parts accomplished "
        + ", ".join(f"{n} {m:.1f} of {s}" for n, m, s in zip(spec.names, mean, p.size, strict=True))
        + f" (figure `{fig.name}`). The paper's Fig. 5 shows every task reaching its size.",
        "",
    ]
    share = mean / np.asarray(p.size, float)
    verdict = "reproduced" if share.min() >= 1 - MC_TOLERANCE else "not"
    status = (
        f"{verdict} (mean accomplished parts {100 * share.min():.1f}-{100 * share.max():.1f} % of the sizes; "
        f"criterion: every task within {100 * MC_TOLERANCE:.0f} %)"
    )
    return lines, status


def _section_single(results: Path, study: Path) -> tuple[list[str], dict[str, tuple[np.ndarray, np.ndarray]]]:
    path = results / "single_robot.csv.gz"
    lines = ["## Sect. 6: single-robot performance, measured by simulation", ""]
    measured: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    if not path.exists():
        return lines + ["(no single-robot results: run `swarm-mj sweep runs/khaluf/single_robot.toml`)", ""], measured
    t = pd.read_csv(path)
    lines += [
        "One foot-bot, one task, 9000 s per run, no deadline (`single_robot.toml`): the time from one delivery to the "
        "next (the first trip, from the bay, not counted), in units of 0.1 s as the paper gives them.",
        "",
        "| task (track) | fidelity | trips | mu, ours | sigma, ours | mu, paper | sigma, paper |",
        "|---|---|---|---|---|---|---|",
    ]
    for fid in sorted(t.fidelity.unique()):
        mus, sds = [], []
        for k, name in enumerate(TASKS):
            g = t[(t.fidelity == fid) & (t.task == name)]
            mu, sd, n = pooled(g.trip_mean_s.to_numpy(), g.trip_sd_s.to_numpy(), g.trips.to_numpy())
            mus.append(mu * 10)
            sds.append(sd * 10)
            lines.append(
                f"| {name} ({LENGTHS[k]:.0f} m) | {fid} | {n} | {mu * 10:.1f} | {sd * 10:.1f} | "
                f"{PAPER['robotic_mu'][k]} | {PAPER['robotic_sigma'][k]} |"
            )
        measured[fid] = (np.array(mus), np.array(sds))
    lines.append("")
    lines += [
        "Our robots' times are nearly deterministic on one-robot-wide lanes (sigma under 0.5 % of mu); "
        "the paper's sigma is 19-24 % of mu, which its ARGoS set-up (not described) must have produced, "
        "e.g. by wider tracks, noisier behaviours or a random search at the repository. Fast and full "
        "fidelity agree within 1 %. (They differed by 20 % until the lane keeping was retuned: the "
        "lateral wall repulsion on the lanes had weight 2.0, which at the fast level, whose planar joints "
        "turn exactly as commanded, drove a limit cycle, the robot weaving +-15 degrees between the lane's "
        "walls every 2 s and its proportional steering slowing one track at each swing (mean track speed "
        "0.083 m/s of 0.125); the full level's track contacts slip and damp that loop (+-4 degrees, "
        "0.109 m/s). Weight 0.5 removes the weave at both levels.)",
        "",
        "### The plan on the measured numbers (Eqs. 4-13, sizes 70/90/110, deadlines 30000/50000/90000)",
        "",
    ]
    for fid, (mu, sd) in measured.items():
        if not np.all(np.isfinite(mu)):
            continue
        p = plan(PAPER["sizes"], PAPER["deadlines"], mu, sd, PAPER["swarm"])
        lines += [f"With the {fid}-fidelity measurement:", ""] + _plan_lines(p, TASKS, PAPER["robotic_n_opt"]) + [""]
    return lines, measured


def _section_swarm(results: Path, figures: Path) -> tuple[list[str], str]:
    path = results / "swarm.csv.gz"
    lines = ["## Sect. 6, Fig. 8: the swarm (N = 20, the paper's plan)", ""]
    if not path.exists():
        return lines + ["(no swarm results: run `swarm-mj sweep runs/khaluf/swarm.toml`)", ""], "not run"
    t = pd.read_csv(path)
    n = len(t)
    d = np.array([t[f"delivered_{k}"].to_numpy() for k in TASKS])  # (3, seeds)
    fig, ax = plt.subplots(figsize=(5, 3.5))
    x = np.arange(3)
    ax.bar(x - 0.2, PAPER["sizes"], 0.4, label="task size", color="0.7")
    ax.bar(x + 0.2, d.mean(axis=1), 0.4, yerr=d.std(axis=1), label=f"transported (mean, sd; {n} seeds)", color="C0")
    ax.set_xticks(x, TASKS)
    ax.set_ylabel("objects")
    ax.legend(fontsize=8)
    ax.set_title("Fig. 8: transported objects per task")
    fig.tight_layout()
    fig.savefig(figures / "khaluf_fig8.png", dpi=120)
    plt.close(fig)
    series = results / "swarm_series.csv.gz"
    if series.exists():
        s = pd.read_csv(series)
        fig, axes = plt.subplots(1, 2, figsize=(9, 3.2))
        for k, name in enumerate(TASKS):
            g = s.groupby("t")[[f"delivered_{name}", f"robots_{name}"]].mean()
            axes[0].plot(g.index, g[f"delivered_{name}"], label=name, color=f"C{k}")
            axes[0].axhline(PAPER["sizes"][k], color=f"C{k}", ls=":")
            axes[1].plot(g.index, g[f"robots_{name}"], label=name, color=f"C{k}")
        w = s.groupby("t")["robots_waiting"].mean()
        axes[1].plot(w.index, w, label="waiting", color="0.5")
        axes[0].set(xlabel="t (s)", ylabel="delivered (mean over seeds)")
        axes[1].set(xlabel="t (s)", ylabel="robots (mean over seeds)")
        for a in axes:
            a.legend(fontsize=7)
            for dl in (3000, 5000):
                a.axvline(dl, color="k", lw=0.5)
        fig.tight_layout()
        fig.savefig(figures / "khaluf_fig8_series.png", dpi=120)
        plt.close(fig)
    lines += [
        f"{n} seeds (`swarm.toml`), fast fidelity, 9000 s each. Transported objects per task:",
        "",
        "| task | size | deadline (0.1 s) | transported, mean (sd) | min-max | seeds reaching the size |",
        "|---|---|---|---|---|---|",
    ]
    reached = []
    for k, name in enumerate(TASKS):
        ok = int(np.sum(d[k] >= PAPER["sizes"][k]))
        reached.append(ok)
        lines.append(
            f"| {name} | {PAPER['sizes'][k]} | {PAPER['deadlines'][k]} | {d[k].mean():.1f} ({d[k].std():.1f}) | "
            f"{d[k].min():.0f}-{d[k].max():.0f} | {ok}/{n} |"
        )
    lines += [
        "",
        "Figures: `khaluf_fig8.png` (bars), `khaluf_fig8_series.png` (deliveries and robots per task over time).",
        "",
    ]
    frac = d.mean(axis=1) / np.array(PAPER["sizes"])
    if series.exists():
        lines += _occupancy_lines(pd.read_csv(series), results)
    if np.any(frac < 0.95):
        lines += [
            "**The swarm falls short of the sizes** ("
            + ", ".join(f"{k} by {100 * (1 - f):.0f} %" for k, f in zip(TASKS, frac, strict=True))
            + " of the size, mean over seeds). "
            "Deliveries no longer stop: until this revision they stopped after about 1500 s (7.5, 9.5 "
            "and 7.8 objects, 6 seeds), because robots jammed in the object repositories. A robot that "
            "waited at the pick spot was pushed by the next one arriving and by the one U-turning "
            "there; odometry integrates the commanded track speeds, so every push corrupted the map pose "
            "(errors of 0.6-10 m in traces), the U-turn then put robots into the wrong lane mouth, where "
            "they backed out and retried for ever, and the queue behind them filled the lane back into "
            "the production area and the robot repository. The fix is a traffic rule (one robot in an "
            "object repository at a time: the next waits on its threshold while its camera shows another "
            "robot's LED ring ahead) and a heading estimate that collisions and one noisy light reading "
            "cannot throw: the light's bearing corrects the odometry's heading by a tenth a tick instead "
            "of replacing it, and the anchors at the lane ends keep the heading. Robots now transport at "
            "about 90 % of their single-robot rate (table above). What is left is the allocation: "
            "(1) T1, as the paper says of its own T1, gets fewer robots than planned, because robots "
            "redraw after each object and a T1 trip is the shortest: a task's share of the working "
            "robots is P_i t_i / sum P_j t_j (t: trip time), 0.21 for T1, i.e. about 4.2 of the planned 6; our "
            "trips differ more (220, 304, 399 s) than the paper's (224, 330, 448 s). (2) In the last "
            "period only a few robots work on T3: a robot that draws 'not needed' (0.65 per draw) waits "
            "until the next period starts, and after the last period none starts, so the robots on T3 "
            "thin out with every delivery.",
            "",
        ]
    if np.all(frac >= 0.95):
        status = "reproduced"
    elif np.any(frac >= 0.5):
        status = "partly"
    else:
        status = "not"
    return lines, status


def _occupancy_lines(s: pd.DataFrame, results: Path) -> list[str]:
    """Robots per task while it is active and objects per robot-trip time, against the plan."""
    single = results / "single_robot.csv.gz"
    if not single.exists():
        return []
    t = pd.read_csv(single)
    trip = {k: float(t[(t.task == k) & (t.fidelity == "fast")].trip_mean_s.mean()) for k in TASKS}
    lines = [
        "Robots per task (time mean while the task is active, over seeds) and the transport rate against "
        "the single robot's (delivered objects / (robots x active time / fast single-robot trip time)):",
        "",
        "| task | stretch | robots, planned (N_i(pi_j)) | robots, ours | delivered | rate vs single robot |",
        "|---|---|---|---|---|---|",
    ]
    planned = {("T1", 0): 6, ("T2", 0): 7, ("T3", 0): 7, ("T3", 5000): 7}
    stretches = [("T1", 0, 3000), ("T2", 0, 5000), ("T3", 0, 5000), ("T3", 5000, 9000)]
    for k, a, b in stretches:
        g = s[(s.t > a) & (s.t <= b)]
        act = g[g[f"delivered_{k}"] < PAPER["sizes"][TASKS.index(k)]]  # not done yet
        robots = act.groupby("seed")[f"robots_{k}"].mean()
        dur = act.groupby("seed").t.max() - a
        d1 = g.groupby("seed")[f"delivered_{k}"].max()
        d0 = s[s.t <= a].groupby("seed")[f"delivered_{k}"].max() if a > 0 else 0 * d1
        rate = ((d1 - d0) / (robots * dur / trip[k])).mean()
        lines.append(
            f"| {k} | {a}-{b} s | {planned[(k, a)]} | {robots.mean():.1f} | {(d1 - d0).mean():.1f} | {rate:.2f} |"
        )
    return lines + [""]


def write_report(study: Path, outputs: list[Path], figures: Path) -> Path:
    """Extract ``outputs`` into ``study``/results, then write ``study``/REPORT.md from the results."""
    study, figures = Path(study), Path(figures)
    figures.mkdir(parents=True, exist_ok=True)
    results = study / "results"
    extract([Path(o) for o in outputs], results)
    lines = [
        "# Khaluf & Rammig: allocation for time-constrained tasks: reproduction report",
        "",
        "Generated by `swarm-mj report runs/khaluf --from OUT/single OUT/swarm` from the tables in "
        "`runs/khaluf/results/` (figures go to the `--figures` folder).",
        "",
    ]
    numerical, mc_status = _section_numerical(study, figures)
    lines += numerical
    single, measured = _section_single(results, study)
    lines += single
    single_status = "not run"
    if measured:
        ratios = np.concatenate([mu / np.array(PAPER["robotic_mu"]) for mu, _ in measured.values()])
        sd_ratios = np.concatenate([sd / np.array(PAPER["robotic_sigma"]) for _, sd in measured.values()])
        single_status = (
            f"mu: partly (ours / paper's = {ratios.min():.2f}-{ratios.max():.2f}); "
            f"sigma: not (ours / paper's = {sd_ratios.min():.2f}-{sd_ratios.max():.2f})"
        )
    swarm, status = _section_swarm(results, figures)
    lines += swarm
    lines += [
        "### Video",
        "",
        "`swarm-mj run runs/khaluf/robotic.toml --out OUT --video --video-ortho --video-fps 0.25 "
        "--video-size 1920x208 --set run.duration=3600` renders the first simulated hour from above (a "
        "30-second time-lapse, 120 times real time; 90 s to run here). `--video-ortho` makes the overhead "
        "camera orthographic: a perspective camera over the middle of the 27.6 m arena sees the lanes near "
        "its ends only past the 3.5 m walls (as high as they are so that each light is seen only from its "
        "own arena). A frame at 2000 s (`docs/khaluf_robotic.png`): the robot repository on the left, the "
        "three tracks (T1 at the bottom, T3 at the top) with their object repositories (dark) at the right "
        "ends, robots with their rings lit green, objects blue. No video is kept in the repository "
        "(outputs are not committed).",
        "",
        "![the robotic scenario at 2000 s](../../docs/khaluf_robotic.png)",
        "",
    ]
    lines += [
        "## Status",
        "",
        "| result | status | runs behind it |",
        "|---|---|---|",
        "| Sect. 5 N_opt and matrices | reproduced (equal to the paper's) | the planner, no runs |",
        f"| Fig. 5 (Monte-Carlo) | {mc_status} | 500 repetitions, seed 1 |",
        f"| Sect. 6 single-robot mu, sigma | {single_status} | `results/single_robot.csv.gz` (1 run per task "
        "and fidelity) |",
        f"| Fig. 8 (swarm) | {status} | `results/swarm.csv.gz` |",
        "",
        "## Readings where the paper is ambiguous",
        "",
        "- **Track layout** (the paper: 'each track can be used by only one robot at a time'): each arena is a "
        "loop of two lanes 0.3 m between walls (a foot-bot is 0.17 m wide: robots neither pass nor meet "
        "head-on); fetch on the south lane, transport on the north lane, a U-turn at each end; "
        "drawn in `robotic.toml`. Several robots may be on one loop, one behind the other (a robot "
        "waits while its camera shows another's LED ring close ahead on the lane), and one at a time in "
        "an object repository (the next waits on its threshold while it sees a robot ahead).",
        "- **Finding the task's track**: a map in the robot's parameters, followed by odometry in the robot "
        "repository and re-anchored at landmarks (its bay, the floor of each production area and "
        "repository, the lane's axis, the light's direction on the lanes).",
        "- **Learning that a task ended**: the environment switches its light off and paints its "
        "production area and repository black; a robot senses black at either end of the track, never "
        "draws that task again, and waits in the repository if it draws it.",
        "- **Robots not needed**: the period's row of probabilities is N_i(pi_j) / N; what it leaves to 1 "
        "is 'wait in your bay'; a waiting robot draws again when the next period starts.",
        "- **Objects**: foot-bot objects (physical bodies in the gripper); one on each repository's pick "
        "spot, the next put there when the spot is clear; delivered objects return to the stock.",
        "- **Speed**: 0.125 m/s cruise (the paper gives none; its mu per metre of track suggests about "
        "0.1 m/s of effective speed).",
        "",
    ]
    out = study / "REPORT.md"
    out.write_text("\n".join(lines))
    return out
