"""The package's modules import one another as layers: no cycle, and the core never reaches up.

Every import counts — module level, inside functions and under ``TYPE_CHECKING`` — so no module
can lean on a late import to hide a circle (the old ``base ↔ gizmo ↔ registry`` and
``robot.collision ↔ scene`` ones). ``from package import name`` counts as the submodule ``name``
where there is one, else as the package (its ``__init__``).
"""

from __future__ import annotations

import ast
from pathlib import Path

import arc_editor

ROOT = Path(arc_editor.__file__).parent

CORE = (
    "arc_editor.constraints",
    "arc_editor.demos",
    "arc_editor.lfd",
    "arc_editor.planning",
    "arc_editor.robot",
    "arc_editor.scene",
    "arc_editor.teleop",
    "arc_editor.validation",
    "arc_editor.geometry",
)
"""Headless packages: they know nothing of the GUI, the command line or the benchmarks."""
ABOVE_THE_CORE = ("arc_editor.ui", "arc_editor.commands", "arc_editor.bench", "arc_editor.domains")
GUI_LIBRARIES = ("viser", "matplotlib")


def modules() -> dict[str, Path]:
    found = {}
    for path in sorted(ROOT.rglob("*.py")):
        parts = list(path.relative_to(ROOT.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        found[".".join(parts)] = path
    return found


def imported_names(path: Path) -> list[tuple[str, str | None]]:
    """Every ``(module, name)`` that ``path`` imports (``name`` None for ``import module``)."""
    names: list[tuple[str, str | None]] = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names.extend((alias.name, None) for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level > 0:
                raise AssertionError(f"{path}: relative import (the graph reads absolute ones)")
            names.extend((node.module or "", alias.name) for alias in node.names)
    return names


def import_graph() -> dict[str, set[str]]:
    known = modules()

    def owner(name: str) -> str:
        while name and name not in known:
            name = name.rpartition(".")[0]
        return name

    graph: dict[str, set[str]] = {}
    for module, path in known.items():
        targets = set()
        for imported, name in imported_names(path):
            if not imported.startswith("arc_editor"):
                continue
            full = f"{imported}.{name}" if name else imported
            targets.add(full if full in known else owner(imported))
        targets.discard(module)
        graph[module] = targets
    return graph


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


def within(module: str, packages: tuple[str, ...]) -> bool:
    return any(module == p or module.startswith(f"{p}.") for p in packages)


def test_the_package_imports_as_a_dag() -> None:
    graph = import_graph()
    assert len(graph) > 100 and "arc_editor.constraints.base" in graph
    assert not cycle(graph), " → ".join(cycle(graph))


def test_the_core_never_imports_the_gui_the_cli_or_the_benchmarks() -> None:
    graph = import_graph()
    upward = {
        module: sorted(t for t in targets if within(t, ABOVE_THE_CORE))
        for module, targets in graph.items()
        if within(module, CORE)
    }
    assert {m: t for m, t in upward.items() if t} == {}


def test_the_core_never_imports_a_gui_library() -> None:
    offenders = {
        module: sorted({name for name, _ in imported_names(path) if within(name, GUI_LIBRARIES)})
        for module, path in modules().items()
        if within(module, CORE)
    }
    assert {m: n for m, n in offenders.items() if n} == {}


def test_only_a_package_front_imports_its_own_package() -> None:
    """A submodule importing its own package's ``__init__`` would close a circle through it.

    The root package is exempt: its ``__init__`` imports nothing (it holds ``__version__``)."""
    graph = import_graph()
    assert graph["arc_editor"] == set()
    known = modules()
    inward = {
        module: package
        for module, targets in graph.items()
        for package in targets
        if package in known
        and package != "arc_editor"
        and known[package].name == "__init__.py"
        and module.startswith(f"{package}.")
    }
    assert inward == {}


def test_the_constraint_helpers_and_the_gizmo_sit_below_the_base_class() -> None:
    graph = import_graph()
    package = "arc_editor.constraints"
    inside = {t for t in graph[f"{package}._checks"] if t.startswith(package)}
    assert inside == set()
    assert {t for t in graph[f"{package}.gizmo"] if t.startswith(package)} == {f"{package}._checks"}
    assert f"{package}.registry" not in graph[f"{package}.base"]


def test_the_scene_sits_below_the_collision_backend() -> None:
    graph = import_graph()
    scene_modules = [m for m in graph if within(m, ("arc_editor.scene",))]
    assert all(not within(t, ("arc_editor.robot",)) for m in scene_modules for t in graph[m])


def test_a_cycle_is_found() -> None:
    assert cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert cycle({"a": {"b", "c"}, "b": {"c"}, "c": set()}) == []
