"""Named parts that scenario files refer to: controllers and scenario kinds.

One mechanism for all of them, the built-in ones included: a package registers its classes as
entry points in its own pyproject.toml::

    [project.entry-points."swarm_mj.controllers"]
    light_follower = "my_package.light:LightFollower"
    [project.entry-points."swarm_mj.scenarios"]
    near_light = "my_package.light:NearLight"

and a plugin that the user names on the command line (``--plugin MODULE_OR_FILE``: a module's
import name, or a ``.py`` file) registers the classes in its module-level dicts ``CONTROLLERS``
and ``SCENARIOS``. A scenario file only names things; it never names code to load. A name
registered twice is an error that names both origins. Each class is checked when it is
registered: the right base class, ``PARAMS`` a dict of parameter names to defaults, and (for
controllers) ``STATES`` names, ``REPORTS`` meanings as strings and ``SENSES`` among the senses.
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

from swarm_mj.control import SENSE_NAMES, Controller
from swarm_mj.scenarios.base import Scenario

#: The origin of the entries this package registers.
BUILT_IN = "built in"


class PluginError(ValueError):
    """A plugin or an installed package whose entries cannot be used; the message names it."""


@dataclass(frozen=True)
class Entry:
    """A registered class: its name in scenario files, the class, and where it comes from
    ("built in", "package NAME" or "plugin MODULE_OR_FILE")."""

    name: str
    cls: type
    origin: str


class Registry:
    """The ``what``s (e.g. "controller") registered under entry-point ``group``, plus plugins'.

    Behaves as a read-only mapping name -> class; entry points are loaded on first use.
    """

    def __init__(self, what: str, group: str, base: type, plugin_dict: str):
        self.what, self.group, self.base, self.plugin_dict = what, group, base, plugin_dict
        self._entries: dict[str, Entry] | None = None

    @property
    def entries(self) -> dict[str, Entry]:
        if self._entries is None:
            self._entries = {}
            for ep in sorted(metadata.entry_points(group=self.group), key=lambda e: e.name):
                dist = ep.dist.name if ep.dist is not None else "an unknown package"
                origin = BUILT_IN if dist == "swarm-mj" else f"package {dist}"
                try:
                    cls = ep.load()
                except Exception as exc:  # noqa: BLE001 - a broken package is named, not a traceback
                    raise PluginError(f"{origin}: entry point {ep.name} = {ep.value!r} fails: {exc}") from None
                self.add(ep.name, cls, origin)
        return self._entries

    def add(self, name: str, cls: type, origin: str) -> None:
        """Register ``cls`` as ``name``; PluginError on a clash or a class that cannot serve."""
        entries = self.entries  # the installed entries first, so that a plugin's clash shows
        where = f"{origin}: {self.what} {name!r}"
        if not isinstance(name, str) or not name:
            raise PluginError(f"{origin}: {self.what} names must be non-empty strings (got {name!r})")
        if not (isinstance(cls, type) and issubclass(cls, self.base)):
            raise PluginError(f"{where} must be a subclass of {self.base.__module__}.{self.base.__name__}")
        _check_schema(cls, where)
        if name in entries and entries[name].cls is not cls:
            raise PluginError(f"{self.what} {name!r} is defined twice: by {entries[name].origin} and by {origin}")
        entries[name] = Entry(name, cls, origin)

    def __getitem__(self, name: str) -> type:
        return self.entries[name].cls

    def __contains__(self, name: object) -> bool:
        return name in self.entries

    def __iter__(self):
        return iter(self.entries)

    def __len__(self) -> int:
        return len(self.entries)

    def values(self) -> list[type]:
        return [e.cls for e in self.entries.values()]

    def modules(self) -> list[str]:
        """The modules of the installed entry points, without importing them."""
        return sorted({ep.module for ep in metadata.entry_points(group=self.group)})

    def refresh(self) -> None:
        """Forget what was loaded (entry points are read again on next use)."""
        self._entries = None


def _check_schema(cls: type, where: str) -> None:
    params = getattr(cls, "PARAMS", None)
    if not isinstance(params, dict) or not all(isinstance(k, str) for k in params):
        raise PluginError(f"{where}: PARAMS must be a dict of parameter names to defaults (got {params!r})")
    if issubclass(cls, Controller):
        states = cls.STATES
        if not isinstance(states, tuple) or not states or not all(isinstance(s, str) for s in states):
            raise PluginError(f"{where}: STATES must be a non-empty tuple of state names (got {states!r})")
        reports = cls.REPORTS
        named = isinstance(reports, dict) and all(isinstance(k, str) and isinstance(v, str) for k, v in reports.items())
        if not named:
            raise PluginError(f"{where}: REPORTS must be a dict of value names to their meanings (got {reports!r})")
        senses = cls.SENSES
        if senses is not None and not (isinstance(senses, tuple) and set(senses) <= set(SENSE_NAMES)):
            allowed = ", ".join(SENSE_NAMES)
            raise PluginError(f"{where}: SENSES must be None (all) or a tuple of {allowed} (got {senses!r})")


CONTROLLERS = Registry("controller", "swarm_mj.controllers", Controller, "CONTROLLERS")
SCENARIOS = Registry("scenario kind", "swarm_mj.scenarios", Scenario, "SCENARIOS")

#: Plugins loaded in this process: the spec as given -> the module's import name.
_loaded: dict[str, str] = {}


def module_name(spec: str) -> str:
    """The import name a plugin spec loads under: a file's stem, or the module name itself."""
    return Path(spec).stem if _is_file(spec) else spec


def _is_file(spec: str) -> bool:
    return spec.endswith(".py") or Path(spec).is_file()


def load_plugin(spec: str) -> str:
    """Import plugin ``spec`` (a module name or a ``.py`` file) and register its ``CONTROLLERS``
    and ``SCENARIOS``; returns its module's import name. Loading the same plugin again does
    nothing. PluginError (naming the plugin) if it cannot be imported or registered."""
    if spec in _loaded:
        return _loaded[spec]
    origin = f"plugin {spec}"
    name = module_name(spec)
    try:
        if _is_file(spec):
            path = Path(spec)
            if not path.is_file():
                raise PluginError(f"{origin}: no such file")
            module = sys.modules.get(name)
            if module is None or Path(getattr(module, "__file__", "")).resolve() != path.resolve():
                found = importlib.util.spec_from_file_location(name, path)
                module = importlib.util.module_from_spec(found)
                sys.modules[name] = module
                try:
                    found.loader.exec_module(module)
                except BaseException:
                    del sys.modules[name]
                    raise
        else:
            module = importlib.import_module(spec)
    except PluginError:
        raise
    except ModuleNotFoundError as exc:
        raise PluginError(f"{origin}: cannot import it ({exc}); give an importable module or a .py file") from None
    except Exception as exc:  # noqa: BLE001 - the plugin's own error, named
        raise PluginError(f"{origin}: importing it failed: {type(exc).__name__}: {exc}") from None
    found_any = False
    for registry in (CONTROLLERS, SCENARIOS):
        table = getattr(module, registry.plugin_dict, None)
        if table is None:
            continue
        if not isinstance(table, dict):
            raise PluginError(f"{origin}: {registry.plugin_dict} must be a dict of names to classes")
        found_any = True
        for entry_name, cls in table.items():
            registry.add(entry_name, cls, origin)
    if not found_any:
        raise PluginError(f"{origin} defines neither CONTROLLERS nor SCENARIOS (dicts of names to classes)")
    _loaded[spec] = name
    return name


def load_plugins(specs: list[str]) -> list[str]:
    """``load_plugin`` for each spec, in order; their modules' import names."""
    return [load_plugin(spec) for spec in specs]
