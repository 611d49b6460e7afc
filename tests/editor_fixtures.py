"""The editor controller the UI tests drive: the default scene, its built-in demos and skill."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from arc_editor.ui.controller import EditorController
from arc_editor.workspace import open_skill_editor, open_workspace


def make_controller(
    *, session: Path | None = None, scene_edit: Callable[[Any], Any] | None = None
) -> EditorController:
    """A headless editor on the default scene (``scene_edit`` changes the scene first)."""
    workspace = open_workspace()
    if scene_edit is not None:
        workspace.scene = scene_edit(workspace.scene)
    editor = open_skill_editor(workspace)
    return EditorController(
        workspace.robot,
        workspace.scene,
        workspace.demos,
        skill_editor=editor,
        session_path=session,
    )
