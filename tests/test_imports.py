"""The layers' imports: no module of swarm_mj imports one that imports it back (directly or
through others), the core imports no registry, and the controller interface no implementation.

Imports are read from the source (module level and inside functions); those under
``if TYPE_CHECKING:`` are for type hints only and never run, so they do not count.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("swarm_mj", "controllers")
#: Modules that hold a registry of names (the core must not import them).
REGISTRIES = {"swarm_mj.registry"}
#: Folders installed inside the package's namespace (pyproject.toml package-dir).
INSTALLED_AS = {"controllers": "swarm_mj.controllers"}


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    parts = INSTALLED_AS.get(parts[0], parts[0]).split(".") + parts[1:]
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _is_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _imports(path: Path, modules: set[str]) -> set[str]:
    """The project modules ``path`` imports at run time."""
    found: set[str] = set()

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and _is_type_checking(node):
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module)
            found.update(f"{node.module}.{a.name}" for a in node.names)  # submodules imported by name
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(ast.parse(path.read_text()))
    return {m for m in found if m in modules}


def _graph() -> dict[str, set[str]]:
    paths = [p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py")]
    modules = {_module_name(p) for p in paths}
    return {_module_name(p): _imports(p, modules) - {_module_name(p)} for p in paths}


GRAPH = _graph()


def _reaches(start: str, target: str) -> list[str] | None:
    """A chain of imports from ``start`` to ``target``, or None."""
    stack, seen = [(start, [start])], {start}
    while stack:
        node, chain = stack.pop()
        for nxt in sorted(GRAPH.get(node, ())):
            if nxt == target:
                return chain + [nxt]
            if nxt not in seen:
                seen.add(nxt)
                stack.append((nxt, chain + [nxt]))
    return None


def _package_of(module: str) -> str:
    return module.rsplit(".", 1)[0]


@pytest.mark.parametrize("module", sorted(GRAPH))
def test_no_import_cycle(module):
    for imported in sorted(GRAPH[module]):
        # a package's __init__ importing its own submodules is how a package is made
        if _package_of(imported) == module or _package_of(module) == imported:
            continue
        back = _reaches(imported, module)
        assert back is None, f"{module} imports {imported}, which imports it back: {' -> '.join(back)}"


def test_the_graph_is_real():
    """The reader sees the imports a test relies on (so the tests above cannot pass vacuously)."""
    assert "swarm_mj.builder" in GRAPH["swarm_mj.world"]
    assert "swarm_mj.control" in GRAPH["swarm_mj.controllers.interface_delay"]
    assert "swarm_mj.registry" in GRAPH["swarm_mj.config"]
    assert "swarm_mj.world" not in GRAPH["swarm_mj.scenarios.base"]  # a TYPE_CHECKING import only
    assert _reaches("swarm_mj.world", "swarm_mj.fidelity") is not None


def test_world_imports_no_registry():
    assert not GRAPH["swarm_mj.world"] & REGISTRIES, GRAPH["swarm_mj.world"]
    assert not GRAPH["swarm_mj.builder"] & REGISTRIES, GRAPH["swarm_mj.builder"]


def test_the_controller_interface_imports_no_implementation():
    assert GRAPH["swarm_mj.control"] == set()
