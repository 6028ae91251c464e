"""The Brutschy 2012 report from small sweeps: every section and figure is produced."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from conftest import cli

STUDY = Path(__file__).resolve().parent.parent / "runs" / "brutschy2012"


@pytest.mark.slow
def test_report_from_small_sweeps(tmp_path):
    study = tmp_path / "brutschy2012"
    shutil.copytree(STUDY, study)
    (study / "REPORT.md").unlink(missing_ok=True)
    outs = []
    for name, extra in (
        ("table1", ["--grid", "swarm.0.params.n_store=[6, 12]"]),
        ("fig9", ["--grid", "swarm.0.params.switch_cost=[0, 30]"]),
        ("fig11", []),
        ("fig13", ["--grid", "scenario.interface_move_time=[30.0]"]),
    ):
        out = tmp_path / "out" / name
        assert (
            cli(
                "sweep",
                study / f"{name}.toml",
                "--out",
                out,
                "--quiet",
                "--workers",
                "1",
                "--repetitions",
                "1",
                "--grid",
                "run.duration=[60]",
                *extra,
            )
            == 0
        )
        outs.append(out)
    figures = tmp_path / "figures"
    assert cli("report", study, "--from", *outs, "--figures", figures) == 0
    text = (study / "REPORT.md").read_text()
    for heading in ("## Table 1", "## Fig. 9", "## Fig. 11", "## Fig. 13"):
        assert heading in text
    assert "0.91/0.95/0.97" in text  # the paper's numbers stand beside ours
    for png in ("table1_fixed_allocations.png", "fig9_switching_cost.png", "fig11_shift.png", "fig13_adaptivity.png"):
        assert (figures / png).stat().st_size > 1000


def test_report_rejects_unknown_study_and_unfinished_outputs(tmp_path, capsys):
    assert cli("report", tmp_path / "nostudy", "--from", tmp_path) == 2
    assert "no report for study 'nostudy'" in capsys.readouterr().err
    assert cli("report", STUDY, "--from", tmp_path) == 2
    assert "not a finished sweep output" in capsys.readouterr().err
    bare = tmp_path / "pini2013"  # a study without committed tables, and no --from
    bare.mkdir()
    assert cli("report", bare) == 2
    assert "has no results/ tables yet" in capsys.readouterr().err
    assert not (bare / "REPORT.md").exists()


PINI = STUDY.parent / "pini2013"


def test_pini_report_regenerates_from_the_committed_tables(tmp_path):
    """runs/pini2013/REPORT.md is what `swarm-mj report runs/pini2013` writes from the tables
    committed beside it, byte for byte."""
    study = tmp_path / "pini2013"
    shutil.copytree(PINI, study)
    assert cli("report", study, "--figures", tmp_path / "figures") == 0
    assert (study / "REPORT.md").read_bytes() == (PINI / "REPORT.md").read_bytes()
    assert (tmp_path / "figures" / "pini2013_fig7.png").stat().st_size > 1000


@pytest.mark.slow
def test_pini_report_from_small_sweeps(tmp_path):
    study = tmp_path / "pini2013"
    shutil.copytree(PINI, study)
    shutil.rmtree(study / "results", ignore_errors=True)
    (study / "REPORT.md").unlink(missing_ok=True)
    outs = []
    for name, extra in (
        ("fig10_small", ["--case", "cost-based", "--case", "never partition"]),
        ("fig13", ["--grid", "scenario.camera_change=[[60.0, 1.2]]", "--grid", "run.duration=[120.0]"]),
    ):
        out = tmp_path / "out" / name
        args = ["--repetitions", "1", "--grid", "swarm.0.count=[4]", "--workers", "1", "--quiet"]
        if name != "fig13":
            args += ["--grid", "run.duration=[120.0]"]
        assert cli("sweep", study / f"{name}.toml", "--out", out, *args, *extra) == 0
        outs.append(out)
    figures = tmp_path / "figures"
    assert cli("report", study, "--from", *outs, "--figures", figures) == 0
    text = (study / "REPORT.md").read_text()
    for heading in (
        "## Status",
        "## Sect. 5.2",
        "## Sect. 5.4",
        "| Fig. 14: exploration, selected L |",
        "## Readings tested",
    ):
        assert heading in text
    runs = __import__("pandas").read_csv(study / "results" / "runs.csv.gz")
    assert set(runs.sweep) == {"pini2013_fig10_small", "pini2013_fig13"} and len(runs) == 2 + 6
    # an output given again replaces its own runs: the same tables, the same report
    tables = [(study / "results" / f).read_bytes() for f in ("runs.csv.gz", "selections.csv.gz")]
    assert cli("report", study, "--from", outs[1], "--figures", figures) == 0
    assert [(study / "results" / f).read_bytes() for f in ("runs.csv.gz", "selections.csv.gz")] == tables
    assert (study / "REPORT.md").read_text() == text
    assert (figures / "pini2013_fig10.png").stat().st_size > 1000
    assert (figures / "pini2013_fig13.png").stat().st_size > 1000


def test_pini_report_pairs_cost_based_with_the_best_fixed_length():
    """'Where we differ' reads each condition's cost-based runs beside its best fixed L's (by the
    median delivered), and a lost robot's random walk as a share of N times the run's length."""
    import pandas as pd

    from swarm_mj.reports.pini2013 import _cost_and_best_fixed, _walk_share

    row = {"sweep": "s", "N": 2, "sigma": 0.0134, "arena": "a", "D": 4.0, "duration_h": 1.0, "fidelity": "fast"}
    runs = pd.DataFrame(
        [
            {**row, "algorithm": "fixed", "case": "fixed 0.5", "objects_delivered": 10, "random_walk_time": 720.0},
            {**row, "algorithm": "fixed", "case": "fixed 1.0", "objects_delivered": 30, "random_walk_time": 1440.0},
            {**row, "algorithm": "fixed", "case": "fixed 1.0", "objects_delivered": 20, "random_walk_time": 2160.0},
            {
                **row,
                "algorithm": "cost_based",
                "case": "cost-based",
                "objects_delivered": 5,
                "random_walk_time": 3600.0,
            },
            {**row, "N": 4, "algorithm": "fixed", "case": "fixed 0.5", "objects_delivered": 9, "random_walk_time": 0.0},
        ]
    )
    keys = ["sweep", "N", "sigma", "arena", "D", "duration_h", "fidelity"]
    pairs = _cost_and_best_fixed(runs[runs.algorithm == "cost_based"], runs[runs.algorithm == "fixed"], keys)
    assert len(pairs) == 1  # N = 4 has no cost-based runs
    cost, best = pairs[0]
    assert list(best.case.unique()) == ["fixed 1.0"] and len(best) == 2  # median 25 beats 10
    assert _walk_share(cost) == pytest.approx(3600.0 / (2 * 3600.0))
    assert _walk_share(best) == pytest.approx(1800.0 / (2 * 3600.0))  # the median of 1440 and 2160


def test_pini_environment_section_judges_the_longest_runs(tmp_path):
    """Figs. 10-11 with runs of two lengths: the table has a row per length, the checks and the
    selections use the longest only (here the 20-h runs hold both checks, the 2-h runs neither)."""
    import pandas as pd

    from swarm_mj.reports.pini2013 import _section_environment

    runs, sel = [], []
    for hours, good in ((2.0, False), (20.0, True)):
        for arena, sweep, L in (
            ("pini2013-small", "pini2013_fig10_small", 3.0),
            ("pini2013-huge", "pini2013_fig10_huge", 2.0),
        ):
            row = {"sweep": sweep, "arena": arena, "N": 4, "sigma": 0.0134, "D": 4.0, "duration_h": hours}
            row |= {"fidelity": "fast", "seed": 1}
            runs += [
                *(
                    [{**row, "case": "never partition", "algorithm": "never_partition", "objects_delivered": 50}]
                    * (not good)
                ),
                {**row, "case": "fixed 2.0", "algorithm": "fixed", "objects_delivered": 100},
                {**row, "case": "cost-based", "algorithm": "cost_based", "objects_delivered": 95 if good else 60},
            ]
            # the huge arena's L lower than the small one's in the 20-h runs only
            length = L if good else 5.0 - L
            sel.append({**row, "algorithm": "cost_based", "quarter": 4, "L_sel": length, "count": 10})
    lines, status = _section_environment(pd.DataFrame(runs), pd.DataFrame(sel), tmp_path)
    text = "\n".join(lines)
    # never partition ran in the 2-h runs only: a dash in the 20-h rows
    assert "| 2 | pini2013-huge | 4 | 100 | 50 | 60 |" in text and "| 20 | pini2013-huge | 4 | 100 | – | 95 |" in text
    assert "the checks and figures below use the 20-h runs" in text
    assert status["fig10_11"].startswith(
        "reproduced (20-h runs: cost-based within 10 % of the best reference in 2 of 2"
    )
    assert "| pini2013-huge | 4 | 2.00 |" in text
    # without the 20-h runs the same tables fail both checks
    two = pd.DataFrame(runs).query("duration_h == 2.0")
    _, status2 = _section_environment(two, pd.DataFrame(sel).query("duration_h == 2.0"), tmp_path)
    assert status2["fig10_11"].startswith(
        "not reproduced (2-h runs: cost-based within 10 % of the best reference in 0 of 2"
    )


def test_pini_long_section_checks_best_fixed_and_never_partition():
    """Fig. 7's first two findings at 20 h, from hand-made runs: the best fixed L per (N, sigma)
    among the lengths each condition ran, strictly shorter over sigma and over N; never partition
    near the best at the smallest N and lowest noise, behind at the largest N where it ran."""
    import pandas as pd

    from swarm_mj.reports.pini2013 import _long_references, _never_partition_checks, _shrink_checks

    low, bar = 0.00268, 0.0134
    # (N, sigma) -> {case: objects}; best fixed: 2.0 / 1.0 at N = 4, 1.5 / 0.5 at N = 20
    design = {
        (4, low): {"fixed 1.0": 90, "fixed 2.0": 120, "fixed 3.0": 100, "never partition": 110},
        (4, bar): {"fixed 0.5": 60, "fixed 1.0": 80, "fixed 1.5": 70},
        (20, low): {"fixed 1.0": 400, "fixed 1.5": 450, "fixed 2.0": 430, "never partition": 300},
        (20, bar): {"fixed 0.5": 380, "fixed 1.0": 350, "fixed 1.5": 300},
    }
    runs = [
        {"sweep": "pini2013_long", "N": n, "sigma": sg, "duration_h": 20.0, "case": case, "objects_delivered": v}
        for (n, sg), cases in design.items()
        for case, v in cases.items()
    ]
    lines, status = _long_references(pd.DataFrame(runs))
    text = "\n".join(lines)
    assert "N = 4, 0.2 sigma_bar: 2 m (of 1-3 m)" in text and "N = 20, 1 sigma_bar: 0.5 m (of 0.5-1.5 m)" in text
    assert status["long_best_fixed"].startswith("reproduced (20-h runs: 4 of 4 strictly shorter")
    # never partition: 110 of the best 120 at N = 4 (near), 300 against 450 at N = 20 (behind), at
    # the one sigma it ran there
    assert status["long_never"] == (
        "reproduced (20-h runs: never partition at N = 4, sigma = 0.2 sigma_bar: 110 against the best 120 "
        "(near best, criterion >= 90 %); at N = 20 behind the best fixed partition at 0.2 sigma_bar)"
    )
    # one condition out of order: N = 20 at low noise best at 2.5, longer than N = 4's 2.0
    assert _shrink_checks({(4, low): 2.0, (4, bar): 1.0, (20, low): 2.5, (20, bar): 0.5})[:2] == (3, 4)
    # never partition far below the best at small N, ahead of every fixed L at large N: 0 of 2
    med = pd.Series(
        {
            (4, low, "fixed 2.0"): 120,
            (4, low, "never partition"): 80,
            (20, low, "fixed 2.0"): 300,
            (20, low, "never partition"): 310,
        }
    )
    assert _never_partition_checks(med, ["fixed 2.0"], ["fixed 2.0", "never partition"])[:2] == (0, 2)
