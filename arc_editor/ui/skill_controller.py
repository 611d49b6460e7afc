"""The skill-editing half of the editor: selection, constraint edits, model jobs, sessions.

Every GUI event of the Keyframes, Constraints and Session folders is one method here (the
Preview folder's are :attr:`SkillController.preview`, a
:class:`~arc_editor.ui.preview_controller.PreviewController`);
headless scripts and tests call the same methods. All of them run on the editor's owner thread
(:mod:`arc_editor.ui.owner`: the ``@owned`` methods wait for it when called from elsewhere), which
alone touches the :class:`~arc_editor.lfd.editing.SkillEditor`, the selection, the preview and the
scene state. After each call the scene state holds the ghosts, the selected keyframe's holograms,
the preview path and the GUI's status (drawn by :class:`~arc_editor.ui.skill_scene.SkillScene`,
which it extends; a Send to Robot's ghosts come before its path).

Background work — Send to Robot (rebuild), relearn (:attr:`SkillController.jobs`,
:mod:`arc_editor.ui.model_jobs`), Plan, and the path's certification
(:attr:`SkillController.certifier`, :mod:`arc_editor.ui.path_certifier`) — runs as jobs on frozen
inputs; their outcomes come back as commands and are installed only when still current
(generations in :class:`~arc_editor.lfd.editing.SkillEditor` and
:class:`~arc_editor.planning.plan_job.PlanRunner`, identity for certification).
A newer Plan cancels the running one; a model change cancels a running plan and marks a shown
plan *stale*. Sessions are saved and loaded as transactions (:mod:`arc_editor.lfd.session`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from concurrent.futures import Future
from pathlib import Path
from typing import Any

from numpy.typing import ArrayLike

from arc_editor.constraints.fit import FitReport, fit_constraints
from arc_editor.constraints.suggest import SuggestOptions
from arc_editor.demos.model import Demonstration
from arc_editor.errors import ArcEditorError, LfdError
from arc_editor.lfd.editing import SkillEditor
from arc_editor.lfd.model_job import ModelOutcome
from arc_editor.lfd.session import SessionWriter, load_session
from arc_editor.ui.model_jobs import ModelJobs
from arc_editor.ui.owner import Owner, owned
from arc_editor.ui.path_certifier import PathCertifier
from arc_editor.ui.preview_controller import PreviewController
from arc_editor.ui.skill_nodes import Ghost
from arc_editor.ui.skill_scene import HOLOGRAM_ROOT, SkillScene
from arc_editor.ui.skill_view import (
    fit_summary,
    no_path_notice,
    suggestion_notice,
    verdict_notice,
)
from arc_editor.ui.state import SceneState
from arc_editor.ui.suggestions import Applied, SuggestionRuns, apply_offered

__all__ = ["HOLOGRAM_ROOT", "SkillController"]


class SkillController(SkillScene):
    """Skill editing on top of a shared scene state (see :class:`EditorController`)."""

    def __init__(
        self,
        editor: SkillEditor,
        state: SceneState,
        owner: Owner,
        *,
        session_path: str | Path | None = None,
        notify: Callable[[str, str], None] | None = None,
        list_changed: Callable[[], None] | None = None,
    ) -> None:
        self.editor = editor
        self.list_changed = list_changed or (lambda: None)
        """Called after every publish: the demonstration list may have changed (the
        controller redraws tool paths and playback; a no-op when it did not)."""
        self.state = state
        self.owner = owner
        self.session_path = Path(session_path) if session_path else None
        self.notify = notify or (lambda title, body: None)
        self.selected: int | None = None
        self.editing: str | None = None
        self.warnings: list[str] = []
        self._table: list[Ghost] = []
        self._writer = SessionWriter()
        self.jobs = ModelJobs(
            lambda: self.editor,
            owner,
            publish=self._publish,
            notify=self.notify,
            finished=self._show_verdict,
            rebuilt=self._rebuilt,
        )
        self.certifier = PathCertifier(
            lambda: self.editor, owner, notify=self.notify, certified=self._path_certified
        )
        self.preview = PreviewController(
            lambda: self.editor, state, owner, notify=self.notify, publish=self._publish
        )
        self.suggestions = SuggestionRuns(
            owner,
            training=lambda: self.editor.demos.training(),
            notify=self.notify,
            publish=self._publish,
        )
        self.refresh()

    # ------------------------------------------------------------------ after every change
    def _draft_changed(self) -> None:
        self.refresh()
        self.autosave()

    def _model_changed(self) -> None:
        """A new model is on screen: the preview follows it (see :class:`PreviewController`);
        one without a path (undone to, or loaded) says why."""
        self.preview.model_changed()
        self._draft_changed()
        no_path = no_path_notice(self.editor)
        if no_path is not None:
            self.notify(*no_path)

    # ------------------------------------------------------------------ keyframes
    # ghost_table, drawn_keyframes, framed_points: see SkillScene
    @owned
    def select_keyframe(self, index: int | None) -> None:
        if index is not None and index not in self.editor.keyframe_indices():
            raise LfdError(f"no keyframe {index}")
        self.selected = index
        self.refresh()

    # ------------------------------------------------------------------ constraints
    @owned
    def add_constraint(self, template: str) -> str:
        constraint_id = self.editor.add_constraint(template, near=self.selected)
        self.editing = constraint_id
        self._draft_changed()
        return constraint_id

    @owned
    def edit_constraint(self, constraint_id: str | None) -> None:
        """Choose the constraint whose hologram and sliders the Constraints folder shows."""
        if constraint_id is not None and constraint_id not in self.editor.draft.constraints:
            raise LfdError(f"no constraint {constraint_id!r}")
        self.editing = constraint_id
        self.refresh()

    @owned
    def set_slider(self, constraint_id: str, param: str, value: float) -> float:
        """Set a numeric parameter (clamped into its slider range); returns the value used."""
        constraint = self._constraint(constraint_id)
        if not math.isfinite(float(value)):
            self._warn(f"ignored non-finite {param} = {value} for {constraint_id}")
            return float(constraint.params()[param])
        updated, used = constraint.with_slider(param, float(value))
        self.editor.replace_constraint(updated)
        self._draft_changed()
        return used

    @owned
    def fit_to_labels(self) -> FitReport:
        """Fit every labelled constraint to the labelled frames of the demonstrations in training
        (:func:`~arc_editor.constraints.fit.fit_constraints`) and put the result into the draft
        as one undoable edit; the notification shows the proposal (frames admitted before and
        after, the changed values). Send to Robot then rebuilds with it."""
        report = fit_constraints(self.editor.draft.constraints, self.editor.demos.training())
        changed = [e for e in report.entries if e.fitted and e.new_params != e.old_params]
        if not changed:
            reasons = "; ".join(
                f"{e.constraint_id}: {e.note or 'already fits'}" for e in report.entries
            )
            self.notify("Nothing to fit", reasons or "the skill has no constraints")
            return report
        self.editor.replace_constraints(report.constraints)
        self.notify("Fitted to labels", fit_summary(changed))
        self._draft_changed()
        return report

    @owned
    def suggest(self, options: SuggestOptions | None = None) -> Future[bool]:
        """Suggest constraints from the demonstrations in training, off the GUI thread
        (:mod:`arc_editor.ui.suggestions`); only the latest run's suggestions are offered."""
        return self.suggestions.start(self.editor.draft.constraints, options)

    @owned
    def apply_suggestion(self, index: int) -> Applied:
        """Put offered suggestion ``index`` into the draft — added, or updating the constraint
        it matches — on the keyframes it covers, as one undoable edit."""
        applied = apply_offered(self.editor, self.suggestions.chosen(index), self.suggestions.demos)
        constraint = self.editor.draft.constraints[applied.constraint_id]
        self.notify(*suggestion_notice(applied, constraint))
        if applied.changed:
            self.editing = applied.constraint_id
            self._draft_changed()
        return applied

    @owned
    def set_choice(self, constraint_id: str, param: str, value: str) -> None:
        constraint = self._constraint(constraint_id)
        self.editor.replace_constraint(constraint.with_params(**{param: value}))
        self._draft_changed()

    @owned
    def move_constraint(
        self, constraint_id: str, position: ArrayLike, quaternion_wxyz: ArrayLike
    ) -> bool:
        """Apply a transform-gizmo pose; NaN or degenerate poses are ignored with a warning."""
        constraint = self._constraint(constraint_id)
        try:
            moved = constraint.with_gizmo_pose(position, quaternion_wxyz)
        except ArcEditorError as exc:
            self._warn(f"ignored gizmo pose for {constraint_id}: {exc}")
            return False
        self.editor.replace_constraint(moved)
        self._draft_changed()
        return True

    @owned
    def apply_constraint(self, constraint_id: str, first: int, last: int | None = None) -> None:
        self.editor.apply_constraint(constraint_id, first, last)
        self._draft_changed()

    @owned
    def remove_constraint(self, constraint_id: str, first: int, last: int | None = None) -> None:
        self.editor.remove_constraint(constraint_id, first, last)
        self._draft_changed()

    @owned
    def delete_constraint(self, constraint_id: str) -> None:
        self.editor.delete_constraint(constraint_id)
        if self.editing == constraint_id:
            self.editing = None
        self._draft_changed()

    def _constraint(self, constraint_id: str) -> Any:
        constraint = self.editor.draft.constraints.get(constraint_id)
        if constraint is None:
            raise LfdError(f"no constraint {constraint_id!r}")
        return constraint

    def _warn(self, message: str) -> None:
        self.warnings.append(message)
        self.notify("Ignored", message)

    # ------------------------------------------------------------------ undo / redo
    @owned
    def undo(self) -> bool:
        return self._history(self.editor.undo)

    @owned
    def redo(self) -> bool:
        return self._history(self.editor.redo)

    def _history(self, step: Callable[[], bool]) -> bool:
        model = self.editor.model
        if not step():
            return False
        if self.editor.model is not model:  # a relearn undone or redone: jobs are stale
            self.jobs.drop()
            self._model_changed()
        else:
            self._draft_changed()
        return True

    # ------------------------------------------------------------------ model jobs
    @owned
    def send_to_robot(self) -> Future[bool]:
        """Rebuild the model from the draft in the background; newer sends supersede older ones.

        The future resolves to ``True`` when this rebuild's result was installed, ``False`` when
        it was superseded or failed (then ``editor.status.last_error`` says why).
        """
        return self.jobs.start(self.editor.begin_rebuild())

    @owned
    def relearn(self) -> Future[bool]:
        """Learn the skill again from the listed demonstrations in training, in the background
        (see :meth:`send_to_robot`)."""
        return self.jobs.start(self.editor.begin_relearn())

    # ------------------------------------------------------------------ demonstrations
    @owned
    def keep_demo(
        self, demo: Demonstration, file: Path | None, *, origin: str = "recorded"
    ) -> Future[bool]:
        """A kept recording (or an added file, ``origin="imported"``): listed at once (one undo
        step), then ticked into training (a relearn, another undo step) — a failed relearn
        leaves it listed, out of training."""
        key = self.editor.add_demo(demo, origin=origin, file=file)
        self._draft_changed()
        return self.jobs.start_or_done(self.editor.set_demo_training(key, True))

    @owned
    def set_demo_training(self, key: str, in_training: bool) -> Future[bool]:
        """Tick a demonstration in or out of training: a relearn in the background."""
        return self.jobs.start_or_done(self.editor.set_demo_training(key, in_training))

    @owned
    def rename_demo(self, key: str, name: str) -> None:
        self.editor.rename_demo(key, name)
        self._draft_changed()

    @owned
    def remove_demo(self, key: str) -> Future[bool]:
        """Take a demonstration off the list (never its file): at once, or by a relearn
        without it when it trains."""
        job = self.editor.remove_demo(key)
        if job is None:
            self._draft_changed()
        return self.jobs.start_or_done(job)

    def _show_verdict(self, outcome: ModelOutcome, verdict: str) -> None:
        job = outcome.job
        notice = verdict_notice(outcome, verdict, self.editor.status.message)
        if notice is not None:
            self.notify(*notice)
        if verdict == "installed":
            self.selected = None if job.kind == "relearn" else self.selected
            self._model_changed()
        elif verdict in ("failed", "edited"):
            self.refresh()

    def wait_idle(self, timeout: float = 120.0) -> None:
        """Block until no rebuild, relearn or plan is running (scripts and tests)."""
        while True:
            futures = self.owner.call(
                lambda: [
                    *self.jobs.pending(),
                    *self.preview.pending(),
                    *self.certifier.pending(),
                    *self.suggestions.pending(),
                ]
            )
            futures = [f for f in futures if not f.done()]
            if not futures:
                return
            for future in futures:
                future.result(timeout)
            self.owner.drain(timeout)

    # ------------------------------------------------------------------ sessions
    @owned
    def save(self, path: str | Path | None = None) -> Path:
        """Write the session (model + draft) atomically; returns the session file.

        The file saved to becomes the autosave target: every later edit is written there too.
        """
        target = Path(path) if path else self.session_path
        if target is None:
            raise ArcEditorError("no session file: give a path to save to")
        written = self._writer.save(target, self.editor.model, self.editor.draft, self.editor.demos)
        self.session_path = target
        return written

    @owned
    def load(self, path: str | Path) -> None:
        """Open a saved session: parsed and checked completely first, then model, draft, path
        and generation are swapped at once. A bad file raises and changes nothing."""
        loaded = load_session(
            path, self.editor.robot, self.editor.scene, known_demos=self.editor.demos
        )
        self.editor.install(loaded.model, loaded.reconstruction, loaded.draft, loaded.demos)
        self.jobs.drop()
        # Autosaves from here on go to the loaded file, never over the previous session.
        self.session_path = loaded.path
        self.selected = None
        self.editing = None
        self._model_changed()
        if loaded.missing:
            self.notify(
                "Demonstrations missing",
                f"{loaded.path}: {len(loaded.missing)} listed demonstration(s) did not load and "
                "are left out — " + "; ".join(loaded.missing),
            )

    def autosave(self) -> None:
        if self.session_path is None:
            return
        try:
            self.save(self.session_path)
        except (OSError, ArcEditorError) as exc:
            self.notify("Autosave failed", str(exc))
