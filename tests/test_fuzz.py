"""Fuzzed scenario and sweep files: every generated file either loads (and builds) or is refused
with exit status 2 and a message naming a key; never a traceback, and nothing is left in or
beside --out. A scenario file is data: no value makes the program import or open anything that
is not registered. More examples: ``pytest tests/test_fuzz.py --hypothesis-profile=long``."""

from __future__ import annotations

import math

import pytest
from conftest import cli
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from swarm_mj.config import ConfigError, validate

settings.register_profile("long", max_examples=2000, deadline=None)
FUZZ = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])

SPECIAL_FLOATS = st.sampled_from([math.nan, math.inf, -math.inf, 0.0, -0.0, -1.0, 1e300, -1e-300, 1e-9])
SCALARS = st.one_of(
    st.integers(-10**6, 10**9), st.floats(allow_nan=True, allow_infinity=True), SPECIAL_FLOATS,
    st.text(max_size=12), st.booleans(), st.none(),
)  # fmt: skip
NAMES = st.sampled_from(
    ["os.system", "../../x", "__import__('os')", "subprocess:run", "/etc/passwd", "controllers.constant", "", "🦀"]
)
VALUES = st.recursive(
    SCALARS | NAMES,
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=8), inner, max_size=3),
    max_leaves=8,
)

KEYS = {
    "run": ["duration", "seed", "physics_dt", "control_period", "sample_period", "durashun"],
    "arena": ["preset", "size", "zones", "lights", "sources", "walls", "floor_grey", "source_distance", "swarm"],
    "swarm": ["robot", "count", "fidelity", "start_zone", "start_poses", "controller", "drift_sigma", "drift_mu",
              "drift_model", "params", "sensors", "run"],
    "scenario": ["kind", "r_opt", "objects", "transfer_time", "interface_move_time", "os"],
}  # fmt: skip
GOOD = {
    "run": {"duration": 1.0, "control_period": 0.1},
    "arena": {"size": [2.0, 2.0]},
    "swarm": {"robot": "footbot", "count": 2, "start_zone": "arena", "fidelity": "fast"},
    "scenario": {"kind": "free"},
}


@st.composite
def scenarios(draw) -> dict:
    """A valid scenario with a few of its values replaced, keys added or tables moved."""
    data = {k: dict(v) for k, v in GOOD.items()}
    for _ in range(draw(st.integers(0, 3))):  # none: a valid file, which must run
        table = draw(st.sampled_from(sorted(KEYS)))
        key = draw(st.sampled_from(KEYS[table]))
        value = draw(VALUES | NAMES if key in ("robot", "controller", "kind", "preset", "fidelity") else VALUES)
        data[table][key] = value
    shape = draw(st.integers(0, 9))  # mostly a list of one swarm; sometimes none, a bare table, two
    data["swarm"] = {0: [], 1: data["swarm"], 2: [data["swarm"], data["swarm"]]}.get(shape, [data["swarm"]])
    if draw(st.integers(0, 4)) == 0:
        data[draw(st.sampled_from(["extra", "swarms", "Run"]))] = draw(VALUES)
    return data


def _toml(value) -> str:
    """A TOML literal for ``value`` (nan and inf included, as TOML allows)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf") if math.isinf(value) else repr(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value if v is not None) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{_toml(str(k))} = {_toml(v)}" for k, v in value.items() if v is not None) + " }"
    return '""'


def _file(data: dict) -> str:
    lines = []
    for table, body in data.items():
        if table == "swarm" and isinstance(body, list):
            for entry in body:
                lines.append("[[swarm]]")
                lines += [f"{_toml(k)} = {_toml(v)}" for k, v in entry.items() if v is not None]
        elif isinstance(body, dict):
            lines.append(f"[{_toml(table)}]")
            lines += [f"{_toml(k)} = {_toml(v)}" for k, v in body.items() if v is not None]
        elif body is not None:
            lines.insert(0, f"{_toml(table)} = {_toml(body)}")
    return "\n".join(lines) + "\n"


@FUZZ
@given(scenarios())
def test_validation_accepts_or_names_a_key(data):
    try:
        validate(data)
    except ConfigError as exc:
        text = str(exc)
        assert text.startswith("invalid scenario") and ("." in text or ":" in text), text
        assert "Traceback" not in text


@FUZZ
@given(scenarios())
def test_fuzzed_files_run_or_exit_2_leaving_nothing(tmp_path_factory, data):
    tmp = tmp_path_factory.mktemp("fuzz")
    path = tmp / "scenario.toml"
    path.write_text(_file(data))
    out = tmp / "out"
    code = cli("run", path, "--out", out, "--quiet", "--duration", "0.2")
    assert code in (0, 2)
    if code == 2:
        assert not out.exists()
    assert not list(tmp.glob(".out.partial*"))


@pytest.mark.parametrize("key", ["swarm.0.controller", "swarm.0.robot", "scenario.kind", "arena.preset",
                                 "swarm.0.fidelity", "arena.sources.0.object"])  # fmt: skip
@pytest.mark.parametrize("name", ["os.system", "../../x", "subprocess:run", "/etc/passwd", "controllers.constant"])
def test_names_are_looked_up_never_imported_or_opened(tmp_path, capsys, key, name):
    text = _file({k: dict(v) for k, v in GOOD.items()} | {"swarm": [dict(GOOD["swarm"])]})
    path = tmp_path / "s.toml"
    path.write_text(text)
    source = "--set arena.sources=[{pos=[1.0,1.0]}]".split(" ", 1)[1] if "sources" in key else None
    args = ["run", path, "--out", tmp_path / "o", "--quiet", "--set", f'{key}="{name}"']
    if source:
        args[4:4] = ["--set", source]
    assert cli(*args) == 2
    err = capsys.readouterr().err
    assert repr(name) in err and "allowed" in err, err


@FUZZ
@given(
    st.dictionaries(
        st.sampled_from(["base", "repetitions", "metrics", "grid", "cases", "name", "repetitons"]), VALUES, max_size=5
    )
)
def test_fuzzed_sweep_files_exit_2_or_expand(tmp_path_factory, sweep):
    from swarm_mj.sweep import load_sweep

    tmp = tmp_path_factory.mktemp("sweep")
    (tmp / "base.toml").write_text(_file({k: dict(v) for k, v in GOOD.items()} | {"swarm": [dict(GOOD["swarm"])]}))
    sweep = {"base": "base.toml", **sweep} if "base" not in sweep else sweep
    (tmp / "sweep.toml").write_text("\n".join(f"{_toml(k)} = {_toml(v)}" for k, v in sweep.items() if v is not None))
    try:
        loaded = load_sweep(tmp / "sweep.toml")
    except ConfigError as exc:
        assert str(exc), exc
        return
    assert loaded.runs


@pytest.mark.parametrize("command", ["run", "sweep", "plan"])
def test_a_file_that_is_not_utf8_exits_2(tmp_path, capsys, command):
    path = tmp_path / "bad.toml"
    path.write_bytes(b'base = "x.toml"\n[run]\nduration = 1.0\n# \xff\xfe\n')
    args = [command, path] + (["--out", tmp_path / "out", "--quiet"] if command != "plan" else [])
    assert cli(*args) == 2
    assert "is not UTF-8 text" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
