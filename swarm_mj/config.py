"""Scenario configuration: one TOML file is one complete experiment, validated on load.

Unknown keys are errors (with the nearest valid key suggested); every error names the key, the
value and what is allowed. Names are resolved here, when the file is read: the robot, the
fidelity level, the controller and its parameters, the scenario kind and its parameters; the
world is then built from classes, never from names. ``load_config`` reads a file, applies
``--set`` overrides and validates; ``ConfigError`` carries the message a user sees.
"""

from __future__ import annotations

import difflib
import tomllib
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError, ValidationInfo, field_validator, model_validator

from swarm_mj import arena as arena_mod
from swarm_mj import schema
from swarm_mj.actuation import DRIFT_MODELS
from swarm_mj.control import Controller
from swarm_mj.fidelity import LEVELS, Level, default_physics_dt
from swarm_mj.registry import CONTROLLERS, SCENARIOS
from swarm_mj.robots import OBJECTS, ROBOTS
from swarm_mj.scenarios.base import Scenario
from swarm_mj.schema import model_at


class ConfigError(ValueError):
    """A scenario that cannot be run; the message says which key, which value, what is allowed."""


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=False)


class RunConfig(_Strict):
    duration: float = Field(60.0, gt=0, description="simulated seconds")
    seed: int = Field(0, ge=0)
    physics_dt: float | None = Field(
        None, gt=0, le=0.05, description="physics step, s (default: by fidelity, see fidelity.default_physics_dt)"
    )
    control_period: float = Field(0.1, gt=0, le=10.0, description="controller period, s")
    sample_period: float = Field(1.0, gt=0, description="metrics and trajectory sampling, s")

    @model_validator(mode="after")
    def _divisible(self) -> RunConfig:
        if self.physics_dt is not None:
            ratio = self.control_period / self.physics_dt
            if abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1:
                raise ValueError(
                    f"run.control_period = {self.control_period} must be a whole multiple of "
                    f"run.physics_dt = {self.physics_dt} (ratio {ratio:.4g})"
                )
        ratio = self.sample_period / self.control_period
        if abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1:
            raise ValueError(
                f"run.sample_period = {self.sample_period} must be a whole multiple of "
                f"run.control_period = {self.control_period}"
            )
        return self

    @property
    def substeps(self) -> int:
        return round(self.control_period / self.physics_dt)


def _known(key: str, name: str, registry: dict, what: str) -> str:
    """ValueError unless ``name`` is registered: names the key, the nearest name and the others."""
    if len(registry) == 0:
        raise ValueError(f"{key} = {name!r}: nothing is registered (is swarm-mj installed? pip install -e .)")
    if name not in registry:
        close = difflib.get_close_matches(name, list(registry), n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ValueError(f"{key} = {name!r} is not {what}{hint}; allowed: {', '.join(sorted(registry))}")
    return name


class ZoneConfig(_Strict):
    name: str
    rect: tuple[float, float, float, float]
    grey: float = Field(ge=0.0, le=1.0)


class LightConfig(_Strict):
    pos: tuple[float, float, float]
    intensity: float = Field(1.0, gt=0)


class SourceConfig(_Strict):
    name: str = "source"
    pos: tuple[float, float]
    count: int = Field(5, ge=1, le=1000)
    spacing: float = Field(0.17, gt=0)
    object: str = "footbot_object"

    @model_validator(mode="after")
    def _known_object(self) -> SourceConfig:
        if self.object not in OBJECTS:
            raise ValueError(f"object = {self.object!r} is not a model; allowed: {', '.join(sorted(OBJECTS))}")
        return self


class WallConfig(_Strict):
    start: tuple[float, float]
    end: tuple[float, float]
    thickness: float = Field(0.05, gt=0, le=1.0)
    height: float = Field(0.2, gt=0, le=5.0)


class ArenaConfig(_Strict):
    preset: str | None = None
    size: tuple[float, float] | None = None
    zones: list[ZoneConfig] = []
    lights: list[LightConfig] = []
    sources: list[SourceConfig] = []
    walls: list[WallConfig] = []
    floor_grey: float = Field(1.0, ge=0.0, le=1.0)
    source_distance: float | None = Field(None, gt=0, description="Pini presets: D, metres")

    @model_validator(mode="after")
    def _preset_or_size(self) -> ArenaConfig:
        if self.preset is None and self.size is None:
            raise ValueError("arena needs a preset or a size = [w, h]")
        if self.preset is not None and self.preset not in arena_mod.PRESETS:
            close = difflib.get_close_matches(self.preset, arena_mod.PRESETS, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ValueError(
                f"arena.preset = {self.preset!r} is not a preset{hint}; allowed: {', '.join(arena_mod.PRESETS)}"
            )
        if self.source_distance is not None and not (self.preset or "").startswith("pini2013"):
            raise ValueError("arena.source_distance applies only to the pini2013 presets")
        return self

    def layout(self) -> arena_mod.ArenaLayout:
        """The arena this section describes: the preset, with any zones, lights and sources added."""
        if self.preset is not None:
            kwargs = {} if self.source_distance is None else {"source_distance": self.source_distance}
            base = arena_mod.PRESETS[self.preset](**kwargs)
            if self.size is not None and tuple(self.size) != base.size:
                raise ValueError(
                    f"arena.size = {list(self.size)} contradicts preset {self.preset!r} ({list(base.size)})"
                )
        else:
            base = arena_mod.ArenaLayout(size=tuple(self.size), floor_grey=self.floor_grey)  # type: ignore[arg-type]
        return arena_mod.ArenaLayout(
            size=base.size,
            zones=base.zones + tuple(arena_mod.Zone(z.name, z.rect, z.grey) for z in self.zones),
            lights=base.lights + tuple(arena_mod.Light(lt.pos, lt.intensity) for lt in self.lights),
            sources=base.sources
            + tuple(arena_mod.Source(s.name, s.pos, s.count, s.spacing, s.object) for s in self.sources),
            walls=base.walls + tuple(arena_mod.Wall(w.start, w.end, w.thickness, w.height) for w in self.walls),
            floor_grey=base.floor_grey,
            wall_height=base.wall_height,
            wall_thickness=base.wall_thickness,
            params=base.params,
        )


NOISE_PRESETS: dict[str, dict[str, float]] = {
    # relative uniform noise on proximity, light, ground and camera distance; gaussian camera distance (m)
    "none": {"proximity": 0.0, "light": 0.0, "ground": 0.0, "camera_distance": 0.0, "camera_distance_sd": 0.0},
    # Brutschy 2012, Sect. 4.4: 10 % uniform noise on the sensor readings
    "brutschy2012": {"proximity": 0.1, "light": 0.1, "ground": 0.1, "camera_distance": 0.1, "camera_distance_sd": 0.0},
    # Pini 2013, Sect. 4.3: +-5 % on ground, light and proximity; N(0, 0.02 m) on camera distances
    "pini2013": {"proximity": 0.05, "light": 0.05, "ground": 0.05, "camera_distance": 0.0, "camera_distance_sd": 0.02},
}


class SensorConfig(_Strict):
    """A swarm's senses. ``noise`` picks a preset; the other noise keys override it."""

    noise: str = "none"
    proximity: float | None = Field(None, ge=0.0, le=1.0, description="uniform relative noise")
    light: float | None = Field(None, ge=0.0, le=1.0)
    ground: float | None = Field(None, ge=0.0, le=1.0)
    camera_distance: float | None = Field(None, ge=0.0, le=1.0)
    camera_distance_sd: float | None = Field(None, ge=0.0, le=1.0, description="gaussian noise, m")
    camera_range: float | None = Field(None, gt=0.0, le=20.0, description="m; default: the robot's")
    max_blobs: int = Field(16, ge=1, le=256)

    @model_validator(mode="after")
    def _preset(self) -> SensorConfig:
        if self.noise not in NOISE_PRESETS:
            raise ValueError(f"noise = {self.noise!r} is not a preset; allowed: {', '.join(NOISE_PRESETS)}")
        return self

    def noise_levels(self) -> dict[str, float]:
        levels = dict(NOISE_PRESETS[self.noise])
        for key in levels:
            if getattr(self, key) is not None:
                levels[key] = getattr(self, key)
        return levels


class SwarmConfig(_Strict):
    name: str | None = None
    robot: str
    count: int = Field(ge=1, le=5000)
    fidelity: str = "full"
    start_zone: str | None = None
    start_poses: list[tuple[float, float, float]] | None = None
    controller: str = "constant"
    drift_sigma: float = Field(0.0, ge=0.0, le=1.0, description="Rayleigh sigma of the drift mu")
    drift_mu: float | None = Field(None, ge=-1.0, le=1.0, description="fixed drift mu (calibration)")
    drift_model: str = Field(
        "as_printed", description="Alg. 1's line 5: 'as_printed' (left speed < 0) or 'left_forward' (> 0)"
    )
    params: dict[str, Any] = {}
    sensors: SensorConfig = SensorConfig()

    @field_validator("robot")
    @classmethod
    def _robot(cls, name: str) -> str:
        return _known("robot", name, ROBOTS, "a robot")

    @field_validator("fidelity")
    @classmethod
    def _fidelity(cls, name: str) -> str:
        return _known("fidelity", name, LEVELS, "a fidelity level")

    @field_validator("drift_model")
    @classmethod
    def _drift_model(cls, name: str) -> str:
        if name not in DRIFT_MODELS:
            raise ValueError(f"drift_model = {name!r}: allowed {', '.join(DRIFT_MODELS)}")
        return name

    @field_validator("controller")
    @classmethod
    def _controller(cls, name: str) -> str:
        return _known("controller", name, CONTROLLERS, "a controller")

    @field_validator("params")
    @classmethod
    def _params(cls, params: dict[str, Any], info: ValidationInfo) -> dict[str, Any]:
        """The controller's own check of its parameters (once its name and the count are valid)."""
        if "controller" in info.data and "count" in info.data:
            CONTROLLERS[info.data["controller"]].check_params(params, info.data["count"])
        return params

    @model_validator(mode="after")
    def _check(self) -> SwarmConfig:
        if self.start_poses is not None and len(self.start_poses) != self.count:
            raise ValueError(f"start_poses has {len(self.start_poses)} poses for count = {self.count} robots")
        if self.start_poses is not None and self.start_zone is not None:
            raise ValueError("give start_zone or start_poses, not both")
        return self

    @property
    def label(self) -> str:
        return self.name or self.robot

    @property
    def level(self) -> Level:
        return LEVELS[self.fidelity]

    @property
    def controller_class(self) -> type[Controller]:
        return CONTROLLERS[self.controller]


class ScenarioConfig(BaseModel):
    """``kind`` names a registered scenario; every other key is that scenario's parameter."""

    model_config = ConfigDict(extra="allow")
    kind: str = "free"

    @model_validator(mode="after")
    def _check(self) -> ScenarioConfig:
        _known("kind", self.kind, SCENARIOS, "a scenario kind")
        self.scenario_class.check_params(self.params)
        return self

    @property
    def params(self) -> dict[str, Any]:
        return dict(self.model_extra or {})

    @property
    def scenario_class(self) -> type[Scenario]:
        return SCENARIOS[self.kind]


class Config(_Strict):
    run: RunConfig = RunConfig()
    arena: ArenaConfig
    swarm: list[SwarmConfig] = Field(min_length=1)
    scenario: ScenarioConfig = ScenarioConfig()

    @model_validator(mode="after")
    def _cross(self) -> Config:
        if self.run.physics_dt is None:
            self.run.physics_dt = default_physics_dt(self.run.control_period, [s.fidelity for s in self.swarm])
        layout = self.arena.layout()
        w, h = layout.size
        for i, s in enumerate(self.swarm):
            if s.start_zone is not None:
                try:
                    layout.zone(s.start_zone)
                except KeyError as exc:
                    raise ValueError(f"swarm.{i}.start_zone: {exc.args[0]}") from None
            for j, (x, y, _) in enumerate(s.start_poses or []):
                if not (0 < x < w and 0 < y < h):
                    raise ValueError(f"swarm.{i}.start_poses.{j} = [{x}, {y}] lies outside the {w} x {h} m arena")
        return self


# --- loading, overrides, messages -------------------------------------------------------------


def _fields_at(loc: tuple) -> list[str]:
    """Valid keys of the model at location ``loc`` (for suggestions)."""
    return list(getattr(model_at(Config, loc), "model_fields", {}))


def format_validation_error(exc: ValidationError) -> str:
    lines = []
    for err in exc.errors():
        loc = tuple(err["loc"])
        key = ".".join(str(p) for p in loc) or "(top level)"
        if err["type"] == "extra_forbidden":
            close = difflib.get_close_matches(str(loc[-1]), _fields_at(loc), n=1)
            hint = f"; did you mean {'.'.join(str(p) for p in loc[:-1] + (close[0],))!r}?" if close else ""
            allowed = ", ".join(_fields_at(loc))
            lines.append(f"{key}: unknown key{hint} (allowed here: {allowed})")
        else:
            msg = err["msg"].removeprefix("Value error, ")
            value = err.get("input")
            shown = "" if isinstance(value, dict) else f" (got {value!r})"
            lines.append(f"{key}: {msg}{shown}")
    return "invalid scenario:\n  " + "\n  ".join(lines)


def _parse_value(text: str) -> Any:
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text  # a bare string


def set_dotted(data: dict, key: str, value: Any, origin: str = "--set") -> None:
    """Set dotted ``key`` (lists by index: ``swarm.0.count``) in raw scenario data to ``value``."""
    parts = key.strip().split(".")
    node: Any = data
    for depth, part in enumerate(parts[:-1]):
        where = ".".join(parts[: depth + 1])
        if isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                raise ConfigError(f"{origin} {key}: {where} needs an index below {len(node)}")
            node = node[int(part)]
        else:
            node = node.setdefault(part, {})
        if not isinstance(node, dict | list):
            raise ConfigError(f"{origin} {key}: {where} is a value, not a table")
    last = parts[-1]
    if isinstance(node, list):
        if not last.isdigit() or int(last) >= len(node):
            raise ConfigError(f"{origin} {key}: index {last} out of range (list of {len(node)})")
        node[int(last)] = value
    else:
        node[last] = value


def apply_override(data: dict, assignment: str) -> None:
    """Apply ``dotted.key=value`` (the value in TOML syntax, or a bare string) to raw scenario data."""
    if "=" not in assignment:
        raise ConfigError(f"--set {assignment!r}: expected dotted.key=value")
    key, text = assignment.split("=", 1)
    set_dotted(data, key, _parse_value(text.strip()))


def validate(data: dict) -> Config:
    try:
        return Config.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(format_validation_error(exc)) from None
    except (ValueError, KeyError) as exc:
        raise ConfigError(f"invalid scenario: {exc}") from None


def read_toml(path: Path) -> dict:
    """A scenario (or sweep) file's raw data; ConfigError if it cannot be read as TOML."""
    return schema.read_toml(path, "scenario file", ConfigError)


def load_config(path: Path | str, overrides: list[str] = ()) -> Config:
    """Read, override and validate a scenario file."""
    data = read_toml(Path(path))
    for assignment in overrides:
        apply_override(data, assignment)
    return validate(data)


__all__ = [
    "Config",
    "ConfigError",
    "RunConfig",
    "ArenaConfig",
    "SwarmConfig",
    "ScenarioConfig",
    "load_config",
    "validate",
    "apply_override",
]
