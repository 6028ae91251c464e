"""``swarm-mj plan``: the worked examples' files, the JSON it prints, the Monte-Carlo and its
figure, and bad task files and options (exit 2, a message naming the task and key, no output)."""

from __future__ import annotations

import json
import re
import tomllib
from pathlib import Path

import pytest
from conftest import cli

from swarm_mj.plan_file import load_plan_file

KHALUF = Path(__file__).resolve().parent.parent / "runs" / "khaluf"

TASK = {"size": 1000, "deadline": 30, "mu": 2.0, "sigma": 0.2}


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "tasks.toml"
    path.write_text(text)
    return path


def tasks_file(tmp_path: Path, *tasks: dict, swarm_size: object = 400, extra: str = "") -> Path:
    def value(v: object) -> str:
        return json.dumps(v) if isinstance(v, str) else str(v).lower() if isinstance(v, bool) else str(v)

    body = "".join("\n[[task]]\n" + "".join(f"{k} = {value(v)}\n" for k, v in t.items()) for t in tasks)
    return write(tmp_path, f"swarm_size = {value(swarm_size)}\n{body}{extra}")


def plan_json(capsys, *args) -> dict:
    assert cli("plan", *args, "--json") == 0
    return json.loads(capsys.readouterr().out)


TASK_FILES = sorted(p for p in KHALUF.glob("*.toml") if "task" in tomllib.loads(p.read_text()))


def test_the_task_files_are_found():
    assert {p.name for p in TASK_FILES} >= {"numerical_example.toml", "robotic_paper.toml"}


@pytest.mark.parametrize("path", TASK_FILES, ids=lambda p: p.name)
def test_every_khaluf_task_file_plans(path):
    tasks = load_plan_file(path)
    assert tasks.plan().fits.all()


def test_numerical_example_json(capsys):
    out = plan_json(capsys, KHALUF / "numerical_example.toml")
    assert set(out) == {"periods", "n_opt", "robots", "matrices"}
    assert out["periods"] == [30, 60, 60, 100, 250]
    assert out["n_opt"] == [72, 72, 82, 33, 62]
    assert out["robots"][4] == [62] * 5 and out["robots"][0] == [72, 0, 0, 0, 0]
    assert out["matrices"][0] == pytest.approx([72 / 321, 72 / 321, 82 / 321, 33 / 321, 62 / 321], rel=1e-14)
    assert out["matrices"][3] == pytest.approx([0, 0, 0, 33 / 95, 62 / 95], rel=1e-14)


def test_robotic_example_json(capsys):
    out = plan_json(capsys, KHALUF / "robotic_paper.toml")
    assert out["n_opt"] == [6, 7, 7]
    assert out["robots"] == [[6, 0, 0], [7, 7, 0], [7, 7, 7]]
    expected = [[6 / 20, 7 / 20, 7 / 20], [0, 7 / 14, 7 / 14], [0, 0, 1]]
    assert [row == pytest.approx(e, rel=1e-14) for row, e in zip(out["matrices"], expected, strict=True)] == [True] * 3


def test_text_output_shows_the_papers_fractions(capsys):
    assert cli("plan", KHALUF / "numerical_example.toml") == 0
    out = capsys.readouterr().out
    for text in ("pi_5 = 250", "72/321", "62/249", "33/95", "62/62", "<= 400: met"):
        assert text in out


def test_tasks_in_any_order_and_equal_deadlines(tmp_path, capsys):
    path = tasks_file(
        tmp_path,
        {"name": "late", "size": 40, "deadline": 20, "mu": 1.0, "sigma": 0.0},
        {"name": "early", "size": 30, "deadline": 10, "mu": 1.0, "sigma": 0.0},
        {"name": "early_too", "size": 20, "deadline": 10, "mu": 1.0, "sigma": 0.0},
        swarm_size=5,
    )
    out = plan_json(capsys, path)
    assert out["periods"] == [10, 10]
    assert out["n_opt"] == [2, 3, 2]
    # pi_1: early (first in the file among equal deadlines) 3, early_too 2, late none (lack 2 x 10);
    # pi_2: late 2 + 2 make-up
    assert out["robots"] == [[0, 4], [3, 0], [2, 0]]
    assert out["matrices"] == [[0.0, 0.6, 0.4], [1.0, 0.0, 0.0]]


def test_monte_carlo_command_repeats_and_writes_its_figure(tmp_path, capsys):
    figure = tmp_path / "fig5.png"
    args = ("plan", KHALUF / "numerical_example.toml", "--monte-carlo", "8", "--seed", "3", "--json")
    assert cli(*args, "--figure", figure) == 0
    first = json.loads(capsys.readouterr().out)["monte_carlo"]
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert cli(*args) == 0
    assert json.loads(capsys.readouterr().out)["monte_carlo"] == first
    assert first["repetitions"] == 8 and first["seed"] == 3 and first["size"] == [1000, 2000, 3000, 4000, 5000]
    assert all(0.9 < m / s <= 1.0 for m, s in zip(first["mean"], first["size"], strict=True))


def test_monte_carlo_settings_come_from_the_file(tmp_path, capsys):
    path = tasks_file(tmp_path, TASK, extra="\n[monte_carlo]\nrepetitions = 3\nseed = 9\nsurplus = 'work'\n")
    mc = plan_json(capsys, path, "--monte-carlo")["monte_carlo"]
    assert (mc["repetitions"], mc["seed"], mc["surplus"]) == (3, 9, "work")
    mc = plan_json(capsys, path, "--monte-carlo", "--seed", "2", "--surplus", "idle")["monte_carlo"]
    assert (mc["repetitions"], mc["seed"], mc["surplus"]) == (3, 2, "idle")
    assert cli("plan", path, "--monte-carlo") == 0
    assert "Monte-Carlo (Fig. 5): 3 repetitions, seed 9" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("task", "message"),
    [
        ({k: v for k, v in TASK.items() if k != "mu"}, r"task\.1\.mu \(task 'T2'\): missing; required: a number > 0"),
        (
            TASK | {"size": 0},
            r"task\.1\.size \(task 'T2'\): .*greater than or equal to 1 \(got 0\); allowed: an integer 1\.\.",
        ),
        (TASK | {"size": 2.5}, r"task\.1\.size.*\(got 2\.5\)"),
        (TASK | {"sigma": -0.1}, r"task\.1\.sigma .*greater than or equal to 0 \(got -0\.1\)"),
        (TASK | {"deadline": 0}, r"task\.1\.deadline .*greater than 0 \(got 0\)"),
        (TASK | {"mu": "fast"}, r"task\.1\.mu .*valid number.*\(got 'fast'\)"),
        (TASK | {"mu": True}, r"task\.1\.mu .*not true/false"),
        (TASK | {"deadline": 1, "sigma": 0.0}, r"task\.1 .*deadline = 1 is too short .*mu = 2, sigma = 0"),
        (TASK | {"sgima": 0.2}, r"task\.1\.sgima .*unknown key; did you mean 'task\.1\.sigma'\?"),
        (TASK | {"name": "T1"}, r"task\.1\.name = 'T1' repeats the name of task\.0"),
    ],
    ids=["missing", "size-0", "size-float", "sigma", "deadline", "mu-text", "mu-bool", "too-short", "typo", "dup"],
)
def test_bad_task_exits_2_naming_task_and_key(tmp_path, capsys, task, message):
    path = tasks_file(tmp_path, TASK | {"name": "T1"}, task | ({"name": "T2"} if "name" not in task else {}))
    assert cli("plan", path, "--json", "--monte-carlo", "2", "--figure", tmp_path / "f.png") == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.startswith("swarm-mj plan: invalid task file:")
    assert re.search(message, captured.err), captured.err
    assert len(captured.err.strip().splitlines()) == 2  # one problem, one line
    assert not (tmp_path / "f.png").exists()


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("swarm_size = 0\n[[task]]\nsize = 1\ndeadline = 1\nmu = 1\nsigma = 0\n", r"swarm_size: .*\(got 0\)"),
        ("swarm_size = 10\n", r"task: missing; required: one \[\[task\]\] table"),
        ("swarm_size = 10\ntask = []\n", r"task: List should have at least 1 item"),
        ("swarm = 10\n[[task]]\nsize = 1\ndeadline = 1\nmu = 1\nsigma = 0\n", r"swarm: unknown key; did you mean"),
        ("swarm_size = 10\n[[task]\n", r"is not valid TOML"),
        ("swarm_size = 10\n[[task]]\nsize = 1\ndeadline = 1\nmu = 1\nsigma = 0\n[monte_carlo]\nseed = -1\n",
         r"monte_carlo\.seed: .*\(got -1\)"),
    ],
    ids=["swarm-0", "no-task", "empty-task", "typo", "toml", "mc-seed"],
)  # fmt: skip
def test_bad_file_exits_2(tmp_path, capsys, text, message):
    assert cli("plan", write(tmp_path, text)) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and re.search(message, captured.err), captured.err


def test_missing_file_exits_2(tmp_path, capsys):
    assert cli("plan", tmp_path / "none.toml") == 2
    assert "task file" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (["--monte-carlo", "many"], r"--monte-carlo 'many': not an integer; allowed: an integer 1\.\."),
        (["--monte-carlo", "0"], r"--monte-carlo 0: .*greater than or equal to 1"),
        (["--monte-carlo", "2", "--seed", "-1"], r"--seed -1: .*greater than or equal to 0"),
        (["--seed", "1"], r"--seed apply to the Monte-Carlo: add --monte-carlo"),
        (["--figure", "x.png"], r"--figure apply to the Monte-Carlo"),
        (["--monte-carlo", "2", "--figure", "no/such/folder/x.png"], r"--figure .*not a folder"),
    ],
)
def test_bad_options_exit_2(tmp_path, capsys, options, message):
    assert cli("plan", tasks_file(tmp_path, TASK), *options) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and re.search(message, captured.err), captured.err
