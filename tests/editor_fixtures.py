"""The editor controller the UI tests drive: the default scene, its built-in demos and skill."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from arc_editor.ui.controller import EditorController
from arc_editor.workspace import open_skill_editor, open_workspace


def make_controller(
    *,
    session: Path | None = None,
    scene_edit: Callable[[Any], Any] | None = None,
    teleop_dir: Path | None = None,
) -> EditorController:
    """A headless editor on the default scene (``scene_edit`` changes the scene first); with
    ``teleop_dir``, Teleop annotates with the skill's constraints and keeps recordings there (as
    ``serve`` does)."""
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
        teleop_constraints=editor.draft.constraints if teleop_dir is not None else None,
        demo_dir=teleop_dir,
        demo_origin="built-in",
    )
