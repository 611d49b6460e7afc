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
from typing import TYPE_CHECKING, Any

from arc_editor.errors import ArcEditorError

if TYPE_CHECKING:
    from arc_editor.lfd.editing import SkillEditor
    from arc_editor.ui.owner import Owner
    from arc_editor.ui.skill_controller import SkillController
    from arc_editor.ui.state import SceneState

Progress = Callable[[str, int, int], None]
Build = Callable[[Progress], "SkillEditor"]
"""Learns the skill on a worker (pure: frozen inputs, reports ``progress(stage, done, total)``)."""


class SkillLearning:
    """One background learning of the editor's skill; every method on the owner thread."""

    def __init__(
        self,
        owner: Owner,
        state: SceneState,
        build: Build,
        *,
        attach: Callable[[SkillEditor], SkillController | None],
        notify: Callable[[str, str], None],
        what: str,
        installed: Callable[[SkillController], None] | None = None,
    ) -> None:
        self.owner = owner
        self.state = state
        self.build = build
        self.attach = attach
        """Installs the learnt skill in the editor; ``None`` when it has one already."""
        self.notify = notify
        self.what = what
        """What is learnt from, as the GUI says it ("the built-in demonstrations")."""
        self.installed = installed
        """Runs right after the skill is installed (``serve`` resumes the session there)."""
        self.future: Future[bool] = Future()
        """Resolves to ``True`` once the skill is in the scene state, ``False`` if it failed."""
        self.running = False

    def start(self) -> Future[bool]:
        """Submit the learning job (once); the GUI says "learning…" until it lands."""
        owner = self.owner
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
        self.state.set_gui(
            learning={"running": self.running, "what": self.what, "error": None, **values}
        )

    def _done(self, editor: SkillEditor | None, error: BaseException | None) -> None:
        self.running = False
        skill = None if editor is None else self.attach(editor)
        if skill is None:
            reason = f"{type(error).__name__}: {error}" if editor is None else "it has a skill"
            self._publish(stage="failed", done=0, total=0, error=reason)
            self.notify("Learning failed", f"no skill from {self.what}: {reason}")
            self.future.set_result(False)
            return
        self._publish(stage="done", done=1, total=1)
        try:
            if self.installed is not None:
                self.installed(skill)
        except (OSError, ArcEditorError) as exc:
            self.notify("Session not resumed", str(exc))
        finally:
            self.future.set_result(True)

    def wait(self, timeout: float = 120.0) -> bool:
        """Block until the skill is installed or failed (scripts and tests; not the owner)."""
        return self.future.result(timeout)
