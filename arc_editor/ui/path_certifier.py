"""The shown path's certification, run after the ghosts update so an edit never waits for it.

After every refresh the skill controller asks :meth:`PathCertifier.certify_if_new`: a
reconstruction not certified yet is certified on a worker
(:func:`~arc_editor.lfd.path_certificate.certify_reconstruction`, exact geometry, conservative
advancement). The verdict comes back as a command on the owner thread and is installed only if
that reconstruction is still the editor's (a newer edit supersedes it, and is certified in turn);
then the path is recoloured — a contact the interpolated states step over turns red — and a
colliding path earns a notification naming the first line and contact.
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import Future
from typing import Any

from arc_editor.lfd.editing import SkillEditor
from arc_editor.lfd.path_certificate import Certification, certify_reconstruction
from arc_editor.lfd.reconstruction import Reconstruction
from arc_editor.ui.owner import Owner

RUNNING_MESSAGE = "certifying the path (exact collision)…"


class PathCertifier:
    """Certification of the skill editor's reconstruction; every method on the owner thread."""

    def __init__(
        self,
        editor: Callable[[], SkillEditor],
        owner: Owner,
        *,
        notify: Callable[[str, str], None],
        certified: Callable[[], None],
    ) -> None:
        self._editor = editor
        self.owner = owner
        self.notify = notify
        self.certified = certified
        """Called when a verdict for the shown reconstruction is installed (recolour, publish)."""
        self._certification: Certification | None = None
        self._certifying: Reconstruction | None = None
        self._future: Future[Certification] | None = None

    @property
    def certification(self) -> Certification | None:
        """The verdict on the shown reconstruction, once it is in."""
        done, current = self._certification, self._editor().reconstruction
        return done if done is not None and done.source is current else None

    def shown_reconstruction(self) -> Reconstruction | None:
        """The reconstruction on screen: certified once its verdict is in, else as built."""
        done = self.certification
        return done.certified if done is not None else self._editor().reconstruction

    def pending(self) -> list[Future[Any]]:
        return [self._future] if self._future is not None and not self._future.done() else []

    def certify_if_new(self) -> None:
        editor = self._editor()
        current = editor.reconstruction
        if (
            current is None
            or current.path is None
            or editor.scene is None
            or current is self._certifying
            or self.certification is not None
        ):
            return
        self._certifying = current
        robot, scene = editor.robot, editor.scene
        self._future = self.owner.submit(
            lambda: certify_reconstruction(current, robot, scene), self._done, background=True
        )

    def _done(self, result: Certification | None, error: BaseException | None) -> None:
        if result is None:
            self._certifying = None
            self.notify("Certification failed", f"{type(error).__name__}: {error}")
            self.certified()
            return
        if result.source is not self._editor().reconstruction:
            return  # superseded: the reconstruction now shown is certified in turn
        self._certification, self._certifying = result, None
        if not result.free:
            self.notify("Path collides", result.summary())
        self.certified()

    def gui_state(self) -> dict[str, Any]:
        """What the Skill tab says of the shown path: none (no scene), running, free, colliding."""
        editor = self._editor()
        current = editor.reconstruction
        if current is None or current.path is None or editor.scene is None:
            return {"state": "none", "message": ""}
        done = self.certification
        if done is None:
            return {"state": "running", "message": RUNNING_MESSAGE}
        return {"state": "free" if done.free else "colliding", "message": done.summary()}
