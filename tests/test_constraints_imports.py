"""The modules of :mod:`arc_editor.constraints` import one another without a cycle.

Every import counts — module level, inside functions and under ``TYPE_CHECKING`` — so no module
can lean on a late import to hide a circle (the old ``base ↔ gizmo ↔ registry`` one).
"""

from __future__ import annotations

import ast
from pathlib import Path

import arc_editor.constraints

PACKAGE = "arc_editor.constraints"
ROOT = Path(arc_editor.constraints.__file__).parent


def module_name(path: Path) -> str:
    return PACKAGE if path.stem == "__init__" else f"{PACKAGE}.{path.stem}"


def imports_of(path: Path) -> set[str]:
    """The ``arc_editor.constraints`` modules ``path`` imports (``from package import name`` of a
    submodule counts as that submodule, of anything else as the package)."""
    found: set[str] = set()
    submodules = {p.stem for p in ROOT.glob("*.py")}
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name.startswith(PACKAGE))
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module == PACKAGE:
                for alias in node.names:
                    sub = alias.name in submodules
                    found.add(f"{PACKAGE}.{alias.name}" if sub else PACKAGE)
            elif node.module.startswith(f"{PACKAGE}."):
                found.add(node.module)
        elif isinstance(node, ast.ImportFrom) and node.level > 0:
            raise AssertionError(f"{path.name}: relative import (the graph reads absolute ones)")
    found.discard(module_name(path))
    return found


def import_graph() -> dict[str, set[str]]:
    return {module_name(path): imports_of(path) for path in sorted(ROOT.glob("*.py"))}


def cycle(graph: dict[str, set[str]]) -> list[str]:
    """One import cycle as a path that starts and ends at the same module, or ``[]``."""
    state: dict[str, str] = {}
    stack: list[str] = []

    def visit(name: str) -> list[str]:
        state[name] = "open"
        stack.append(name)
        for target in sorted(graph.get(name, ())):
            if state.get(target) == "open":
                return [*stack[stack.index(target) :], target]
            if target not in state and (found := visit(target)):
                return found
        stack.pop()
        state[name] = "done"
        return []

    for name in sorted(graph):
        if name not in state and (found := visit(name)):
            return found
    return []


def test_the_constraints_package_imports_as_a_dag() -> None:
    graph = import_graph()
    assert f"{PACKAGE}.base" in graph and f"{PACKAGE}.registry" in graph
    assert not cycle(graph), " → ".join(cycle(graph))


def test_only_the_package_front_imports_the_package() -> None:
    """A submodule importing ``arc_editor.constraints`` itself would close a circle through it."""
    graph = import_graph()
    assert [name for name, targets in graph.items() if PACKAGE in targets] == []


def test_the_shared_helpers_and_the_gizmo_sit_below_the_base_class() -> None:
    graph = import_graph()
    assert graph[f"{PACKAGE}._checks"] == set()
    assert graph[f"{PACKAGE}.gizmo"] == {f"{PACKAGE}._checks"}
    assert f"{PACKAGE}.registry" not in graph[f"{PACKAGE}.base"]


def test_a_cycle_is_found() -> None:
    assert cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert cycle({"a": {"b", "c"}, "b": {"c"}, "c": set()}) == []
