"""What a scenario file can name: controllers, scenario kinds, arena presets and robots, each
with its one-line description, its parameters (defaults and the docstring's words, units
included) and where it comes from (``swarm-mj list``)."""

from __future__ import annotations

import inspect
import re
from typing import Any

from swarm_mj.arena import PRESETS
from swarm_mj.registry import BUILT_IN, CONTROLLERS, SCENARIOS, Registry
from swarm_mj.robots import ROBOTS, robot_type

KINDS = ("controllers", "scenarios", "presets", "robots")
#: The end of a sentence: a full stop before a capital, not after an abbreviation ("Fig. 7").
_SENTENCE_END = re.compile(r"(?<!Fig)(?<!Figs)(?<!Sect)(?<!Eq)(?<!Eqs)(?<!al)(?<!e\.g)(?<!i\.e)\.\s+(?=[A-Z(])")
#: A parameter line of a docstring's ``Params:`` section: "name[, name...]: text".
_PARAM_LINE = re.compile(r"^\s*([A-Za-z_][\w]*(?:\s*,\s*[A-Za-z_][\w]*)*)\s*:\s*(.*)$")


def summary_line(obj: Any) -> str:
    """The first sentence of ``obj``'s docstring ("" without one)."""
    doc = (inspect.getdoc(obj) or "").strip()
    paragraph = " ".join(line.strip() for line in doc.split("\n\n")[0].splitlines())
    return _SENTENCE_END.split(paragraph, maxsplit=1)[0].rstrip(".")


def param_docs(cls: type) -> dict[str, str]:
    """The words of each parameter in the ``Params:`` sections (Google style) of ``cls``'s
    docstring and its base classes' (the nearest class's words win)."""
    out: dict[str, str] = {}
    for klass in reversed(cls.__mro__):
        out.update(_params_section(klass.__dict__.get("__doc__") or ""))
    return out


def _params_section(doc: str) -> dict[str, str]:
    lines = inspect.cleandoc(doc).splitlines()
    out: dict[str, str] = {}
    inside, last, indent = False, [], None
    for line in lines:
        if line.strip() in ("Params:", "Parameters:"):
            inside, indent = True, None
            continue
        if not inside:
            continue
        if not line.strip():
            if out:
                break
            continue
        here = len(line) - len(line.lstrip())
        match = _PARAM_LINE.match(line)
        if match and (indent is None or here <= indent):
            indent = here
            last = [n.strip() for n in match.group(1).split(",")]
            for name in last:
                out[name] = match.group(2).strip()
        elif last:  # a continuation line
            for name in last:
                out[name] = f"{out[name]} {line.strip()}"
    return out


def _registered(registry: Registry) -> list[dict[str, Any]]:
    rows = []
    for name, entry in sorted(registry.entries.items()):
        docs = param_docs(entry.cls)
        rows.append(
            {
                "name": name,
                "description": summary_line(entry.cls),
                "params": [
                    {"name": p, "default": default, "help": docs.get(p, "")} for p, default in entry.cls.PARAMS.items()
                ],
                "origin": entry.origin,
                "class": f"{entry.cls.__module__}.{entry.cls.__qualname__}",
            }
        )
    return rows


def _presets() -> list[dict[str, Any]]:
    rows = []
    for name, make in PRESETS.items():
        layout = make()
        w, h = layout.size
        zones = ", ".join(z.name for z in layout.zones)
        signature = inspect.signature(make)
        rows.append(
            {
                "name": name,
                "description": f"{w} x {h} m arena; zones: {zones or 'none'}; {len(layout.lights)} light(s), "
                f"{len(layout.sources)} source(s)",
                "params": [
                    {"name": p.name, "default": p.default, "help": "m (the arena's source_distance key)"}
                    for p in signature.parameters.values()
                    if p.name == "source_distance"
                ],
                "origin": BUILT_IN,
            }
        )
    return rows


def _robots() -> list[dict[str, Any]]:
    rows = []
    for name in sorted(ROBOTS):
        rt = robot_type(name)
        rows.append(
            {
                "name": name,
                "description": f"{rt.n_proximity} IR, {rt.n_ground} ground sensors, {rt.n_leds} LEDs, "
                f"body radius {rt.body_radius} m, {rt.mass:.2f} kg",
                "params": [
                    {"name": "wheel_separation", "default": rt.wheel_separation, "help": "m"},
                    {"name": "max_speed", "default": rt.max_speed, "help": "m/s"},
                    {"name": "proximity_range", "default": rt.proximity_range, "help": "m"},
                    {"name": "camera_range", "default": rt.camera_range, "help": "m"},
                    {"name": "gripper_reach", "default": rt.gripper_reach, "help": "m"},
                ],
                "origin": BUILT_IN,
            }
        )
    return rows


def catalog(kinds: tuple[str, ...] = KINDS) -> dict[str, list[dict[str, Any]]]:
    """Every name of each kind (controllers, scenarios, presets, robots) with its details."""
    make = {
        "controllers": lambda: _registered(CONTROLLERS),
        "scenarios": lambda: _registered(SCENARIOS),
        "presets": _presets,
        "robots": _robots,
    }
    return {kind: make[kind]() for kind in kinds}


def format_catalog(found: dict[str, list[dict[str, Any]]]) -> str:
    """The catalog as text: a heading per kind, a line per name, an indented line per parameter."""
    lines = []
    for kind, rows in found.items():
        lines.append(f"{kind}:")
        for row in rows:
            origin = "" if row["origin"] == BUILT_IN else f"  [{row['origin']}]"
            lines.append(f"  {row['name']}: {row['description']}{origin}")
            for p in row["params"]:
                help_text = f"  {p['help']}" if p["help"] else ""
                lines.append(f"      {p['name']} = {p['default']!r}{help_text}")
        lines.append("")
    return "\n".join(lines).rstrip() + "\n"
