"""Start-up: the editor serves the scene at once and learns the default skill in the background.

The skill learnt in the background must be the very skill learnt up front (same scene state),
the GUI must say "learning…" until it lands, a failed learning leaves a working viewer, and
``arc-editor serve`` prints its URL before the skill is in.
"""

from __future__ import annotations

import os
import queue
import subprocess
import threading
from collections.abc import Callable, Iterator
from typing import Any

import pytest
from browser import arc_editor_command, free_port
from editor_fixtures import make_controller

from arc_editor.errors import LfdError
from arc_editor.lfd.editing import SkillEditor
from arc_editor.ui.controller import EditorController
from arc_editor.ui.skill_nodes import GHOSTS_NODE
from arc_editor.workspace import Workspace, open_skill_editor, open_workspace

TIMEOUT_S = 120.0


def viewer(workspace: Workspace) -> EditorController:
    """What ``serve`` opens before the skill is in: the scene and demonstrations only."""
    return EditorController(
        workspace.robot, workspace.scene, workspace.demos, demo_origin="built-in"
    )


def learner(workspace: Workspace) -> Callable[[Callable[[str, int, int], None]], SkillEditor]:
    def build(progress: Callable[[str, int, int], None]) -> SkillEditor:
        editor = open_skill_editor(workspace, progress=progress)
        assert editor is not None
        return editor

    return build


@pytest.fixture
def learnt_later() -> Iterator[EditorController]:
    workspace = open_workspace()
    controller = viewer(workspace)
    learning = controller.learn_skill(learner(workspace), what="the built-in demonstrations")
    assert learning.wait(TIMEOUT_S) is True
    controller.skill.wait_idle()  # type: ignore[union-attr]
    yield controller
    controller.close()


def without_learning(state: dict[str, Any]) -> dict[str, Any]:
    return {**state, "gui": {k: v for k, v in state["gui"].items() if k != "learning"}}


def test_the_skill_learnt_in_the_background_is_the_one_learnt_up_front(
    learnt_later: EditorController,
) -> None:
    up_front = make_controller()
    try:
        assert up_front.skill is not None
        up_front.skill.wait_idle()
        later = learnt_later.owner.call(learnt_later.state.to_dict)
        assert without_learning(later) == up_front.owner.call(up_front.state.to_dict)
        assert later["gui"]["learning"]["running"] is False
        assert later["gui"]["learning"]["stage"] == "done"
    finally:
        up_front.close()


def test_the_gui_says_learning_with_progress_until_the_skill_lands() -> None:
    workspace = open_workspace()
    controller = viewer(workspace)
    release = threading.Event()
    reported = threading.Event()

    def build(progress: Callable[[str, int, int], None]) -> SkillEditor:
        progress("relearning", 3, 10)
        reported.set()
        assert release.wait(TIMEOUT_S)
        return learner(workspace)(lambda *args: None)

    try:
        learning = controller.learn_skill(build, what="the built-in demonstrations")
        assert reported.wait(TIMEOUT_S)
        controller.owner.drain()
        learning_state = controller.owner.call(lambda: dict(controller.state.gui["learning"]))
        assert learning_state["running"] is True and learning_state["error"] is None
        assert (learning_state["stage"], learning_state["done"], learning_state["total"]) == (
            "relearning",
            3,
            10,
        )
        assert controller.skill is None and GHOSTS_NODE not in controller.state
        release.set()
        assert learning.wait(TIMEOUT_S) is True
        assert controller.skill is not None and GHOSTS_NODE in controller.state
        assert controller.state.gui["skill"]["keyframes"], "the skill's GUI state is published"
    finally:
        release.set()
        controller.close()


def test_a_failed_learning_leaves_a_working_viewer() -> None:
    workspace = open_workspace()
    controller = viewer(workspace)

    def build(progress: Callable[[str, int, int], None]) -> SkillEditor:
        raise LfdError("no demonstration would be left to learn from")

    try:
        learning = controller.learn_skill(build, what="the built-in demonstrations")
        assert learning.wait(TIMEOUT_S) is False
        controller.owner.drain()
        assert controller.skill is None
        title, body = controller.notifications[-1]
        assert title == "Learning failed" and "no demonstration would be left" in body
        assert controller.state.gui["learning"]["error"] is not None
        controller.seek(10)  # the viewer still plays the demonstrations
        assert controller.state.gui["playback"]["frame"] == 10
    finally:
        controller.close()


def test_the_app_builds_the_skill_tabs_when_the_skill_lands() -> None:
    from arc_editor.ui.app import EditorApp

    workspace = open_workspace()
    controller = viewer(workspace)
    learning = controller.learn_skill(
        learner(workspace), what="the built-in demonstrations", start=False
    )
    app = EditorApp(controller, port=free_port())
    try:
        assert set(app.tabs) >= {"Skill", "Plan", "Scene"}
        assert app.panels is None and app._learning_widgets, "learning… placeholders shown"
        learning.start()
        assert learning.wait(TIMEOUT_S) is True
        app.sync()
        assert app.panels is not None and not app._learning_widgets
        assert app.panels.keyframe.options[1:], "the Keyframe dropdown lists the ghosts"
    finally:
        app.stop()


def test_serve_prints_its_url_before_the_skill_is_learnt() -> None:
    """The order of ``serve``'s lines: it answers (URL) first, then learns, then the skill lands."""
    process = subprocess.Popen(
        arc_editor_command(),
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )
    lines: queue.Queue[str] = queue.Queue()

    def reader() -> None:
        assert process.stdout is not None
        for line in process.stdout:
            lines.put(line)

    threading.Thread(target=reader, daemon=True).start()
    seen: list[str] = []
    try:
        while not any("skill learnt" in line for line in seen):
            seen.append(lines.get(timeout=TIMEOUT_S))
    finally:
        process.terminate()
        process.wait(timeout=10)
    order = [
        next(i for i, line in enumerate(seen) if marker in line)
        for marker in ("serving at http://", "learning the skill", "skill learnt")
    ]
    assert order == sorted(order), "".join(seen)
