"""Paths typed into the GUI stay inside the workspace (workspace_paths.confine)."""

from __future__ import annotations

from pathlib import Path

import pytest

from arc_editor.errors import ArcEditorError, PathOutsideWorkspaceError, WorkspacePathError
from arc_editor.workspace_paths import confine


@pytest.fixture
def root(tmp_path: Path) -> Path:
    workspace = tmp_path / "workspace"
    workspace.mkdir()
    return workspace


def test_relative_paths_are_relative_to_the_root(root: Path) -> None:
    assert confine("session.json", root) == root.resolve() / "session.json"
    assert confine("sub/dir/../s.json", root) == root.resolve() / "sub" / "s.json"
    assert confine("  spaced.json  ", root) == root.resolve() / "spaced.json"


def test_absolute_paths_inside_the_root_are_fine(root: Path) -> None:
    inside = root / "a" / "b.json"
    assert confine(str(inside), root) == inside.resolve()


def test_escapes_are_refused(root: Path) -> None:
    for typed in ("../outside.json", "a/../../outside.json", "/etc/passwd", str(root.parent)):
        with pytest.raises(PathOutsideWorkspaceError, match="outside the workspace"):
            confine(typed, root)


def test_sibling_with_the_root_as_prefix_is_outside(root: Path) -> None:
    sibling = root.parent / (root.name + "-other")
    with pytest.raises(PathOutsideWorkspaceError):
        confine(str(sibling / "x.json"), root)


def test_tilde_is_not_expanded(root: Path) -> None:
    assert confine("~/x.json", root) == root.resolve() / "~" / "x.json"


def test_symlink_escapes_are_refused(root: Path, tmp_path: Path) -> None:
    outside = tmp_path / "outside"
    outside.mkdir()
    (root / "link").symlink_to(outside, target_is_directory=True)
    (root / "dangling").symlink_to(tmp_path / "not-yet" / "file.json")
    with pytest.raises(PathOutsideWorkspaceError):
        confine("link/session.json", root)
    with pytest.raises(PathOutsideWorkspaceError):
        confine("dangling", root)
    (root / "inner").mkdir()
    (root / "ok").symlink_to(root / "inner", target_is_directory=True)
    assert confine("ok/s.json", root) == (root / "inner" / "s.json").resolve()


def test_a_symlinked_root_is_resolved(root: Path, tmp_path: Path) -> None:
    alias = tmp_path / "alias"
    alias.symlink_to(root, target_is_directory=True)
    assert confine("s.json", alias) == root.resolve() / "s.json"
    assert confine(str(root / "s.json"), alias) == root.resolve() / "s.json"


def test_symlink_loop_and_bad_input_are_named_errors(root: Path) -> None:
    (root / "loop").symlink_to(root / "loop")
    for typed in ("loop/x.json", "", "   ", "a\x00b"):
        with pytest.raises(WorkspacePathError):
            confine(typed, root)
    assert issubclass(WorkspacePathError, ArcEditorError)


def test_nothing_is_created(root: Path) -> None:
    confine("new/dir/file.json", root)
    assert list(root.iterdir()) == []
    missing = root / "missing-root"
    assert confine("x.json", missing) == missing.resolve() / "x.json"
    assert not missing.exists()
