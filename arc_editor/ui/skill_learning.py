"""The start-up skill, learnt in the background so the editor answers at once.

``arc-editor serve`` shows the scene (robot, table, objects, demonstrations) as soon as it has
loaded them, and learns the default skill on a job worker (:meth:`Owner.submit`): learning the
built-in skill takes seconds that the first view does not need. Its progress is in the scene
state's GUI (``gui["learning"]``), which the app mirrors into a progress bar; when the job ends,
its result comes back as a command on the owner thread and
:meth:`~arc_editor.ui.controller.EditorController.attach_skill` installs it — only if the editor
is still running and has no skill yet (nothing else can give it one, but a result is never
installed over a skill). A failed learning is a notification; the editor stays a viewer.
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import Future
from pathlib import Path
from typing import TYPE_CHECKING, Any

from arc_editor.errors import ArcEditorError

if TYPE_CHECKING:
    from arc_editor.lfd.editing import SkillEditor
    from arc_editor.ui.controller import EditorController
    from arc_editor.ui.skill_controller import SkillController

Progress = Callable[[str, int, int], None]
Build = Callable[[Progress], "SkillEditor"]
"""Learns the skill on a worker (pure: frozen inputs, reports ``progress(stage, done, total)``)."""


class SkillLearning:
    """One background learning of the editor's skill; every method on the owner thread."""

    def __init__(
        self,
        controller: EditorController,
        build: Build,
        *,
        what: str,
        session_path: str | Path | None = None,
        installed: Callable[[SkillController], None] | None = None,
    ) -> None:
        self.controller = controller
        self.build = build
        self.what = what
        """What is learnt from, as the GUI says it ("the built-in demonstrations")."""
        self.session_path = session_path
        self.installed = installed
        """Runs right after the skill is installed (``serve`` resumes the session there)."""
        self.future: Future[bool] = Future()
        """Resolves to ``True`` once the skill is in the scene state, ``False`` if it failed."""
        self.running = False

    def start(self) -> Future[bool]:
        """Submit the learning job (once); the GUI says "learning…" until it lands."""
        owner = self.controller.owner
        if not owner.on_owner_thread:
            return owner.call(self.start)
        if self.running or self.future.done():
            return self.future
        self.running = True
        self._publish(stage="starting", done=0, total=0)

        def progress(stage: str, done: int, total: int) -> None:
            owner.post(lambda: self._progress(stage, done, total))

        owner.submit(lambda: self.build(progress), self._done)
        return self.future

    def _progress(self, stage: str, done: int, total: int) -> None:
        if self.running:
            self._publish(stage=stage, done=done, total=total)

    def _publish(self, **values: Any) -> None:
        self.controller.state.set_gui(
            learning={"running": self.running, "what": self.what, "error": None, **values}
        )

    def _done(self, editor: SkillEditor | None, error: BaseException | None) -> None:
        controller = self.controller
        self.running = False
        if editor is None or controller.skill is not None:
            reason = f"{type(error).__name__}: {error}" if editor is None else "a skill was opened"
            self._publish(stage="failed", done=0, total=0, error=reason)
            controller.notify("Learning failed", f"no skill from {self.what}: {reason}")
            self.future.set_result(False)
            return
        controller.attach_skill(editor, self.session_path)
        self._publish(stage="done", done=1, total=1)
        try:
            if self.installed is not None and controller.skill is not None:
                self.installed(controller.skill)
        except (OSError, ArcEditorError) as exc:
            controller.notify("Session not resumed", str(exc))
        finally:
            self.future.set_result(True)

    def wait(self, timeout: float = 120.0) -> bool:
        """Block until the skill is installed or failed (scripts and tests; not the owner)."""
        return self.future.result(timeout)
