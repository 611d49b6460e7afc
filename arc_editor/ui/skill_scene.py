"""What the scene state shows of the skill being edited: ghosts, holograms, the path, the GUI.

:class:`SkillScene` is the drawing half of :class:`~arc_editor.ui.skill_controller.SkillController`
(which edits; this only draws what the editor holds): after every change ``refresh`` recomputes
the ghosts (:mod:`arc_editor.ui.skill_nodes`), the holograms of the selected keyframe or edited
constraint, and the path as certified so far. A running Send to Robot shows its ghosts early:
they need the new model's waypoints only, so they are drawn as soon as those are chosen
(``_rebuilt``, on the job's worker, then ``_show_rebuilt`` on the owner thread) while the path is
still being checked; the job's outcome then installs model and path together (staleness rules of
:class:`~arc_editor.lfd.editing.SkillEditor`). Every method runs on the owner thread unless it
says otherwise.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from arc_editor.lfd.editing import SkillEditor
from arc_editor.lfd.model_job import ModelJob
from arc_editor.lfd.reconstruction import Reconstruction
from arc_editor.lfd.skill import Skill
from arc_editor.ui.holograms import hologram_nodes
from arc_editor.ui.path_certifier import PathCertifier
from arc_editor.ui.preview_controller import PreviewController
from arc_editor.ui.skill_nodes import (
    PATH_NODE,
    SELECTION_NODE,
    Ghost,
    ghost_nodes,
    ghosts,
    ghosts_of,
    path_node,
)
from arc_editor.ui.skill_view import hologram_ids, skill_gui_state
from arc_editor.ui.state import SceneState
from arc_editor.ui.suggestions import SuggestionRuns

HOLOGRAM_ROOT = "/holograms"


class SkillScene:
    """The skill controller's drawing: the attributes below are the controller's."""

    editor: SkillEditor
    state: SceneState
    selected: int | None
    editing: str | None
    session_path: Path | None
    certifier: PathCertifier
    preview: PreviewController
    suggestions: SuggestionRuns
    list_changed: Callable[[], None]
    _table: list[Ghost]

    def ghost_table(self) -> list[Ghost]:
        return list(self._table)

    def drawn_keyframes(self) -> list[int]:
        return [g.keyframe for g in self._table]

    def framed_points(self, selected_only: bool = False) -> np.ndarray:
        """What a camera should show: the selected ghost (``selected_only``), else every ghost
        and the reconstructed path."""
        chosen = [g.position for g in self._table if g.keyframe == self.selected]
        if selected_only and chosen:
            return np.array(chosen)
        points = [g.position for g in self._table]
        path = self.editor.reconstruction.path if self.editor.reconstruction else None
        if path is not None:
            points.extend(path.position)
        return np.array(points).reshape(-1, 3) if points else np.zeros((1, 3))

    def _rebuilt(
        self, job: ModelJob, model: Skill, chosen: Reconstruction
    ) -> Callable[[], None] | None:
        """A running Send to Robot has its model and waypoints: on the job's worker (pure, it
        reads only the job), the new ghost table against the job's draft, and the owner command
        that draws it while the path is checked. The outcome then installs model and path (or,
        failed, redraws the model on screen). Only for rebuilds — a relearn may change the
        keyframes the selection and the table rows refer to, so it waits for its outcome."""
        if job.kind != "rebuild":
            return None
        table = ghosts_of(model, job.draft, job.robot, chosen)
        return lambda: self._show_rebuilt(job, model, chosen, table)

    def _show_rebuilt(
        self, job: ModelJob, model: Skill, chosen: Reconstruction, table: list[Ghost]
    ) -> None:
        """Draw a rebuild's ghosts if it is still the current job; red flags follow the draft,
        so a draft edited since the send gets them recomputed."""
        if not self.editor.is_current(job):
            return
        if self.editor.draft_revision != job.draft_revision:
            table = ghosts_of(model, self.editor.draft, self.editor.robot, chosen)
        self._put_ghosts(table)
        self._publish()

    # ------------------------------------------------------------------ redraw
    def refresh(self) -> None:
        """Recompute ghosts, holograms and the path from the editor into the scene state."""
        self._put_ghosts(ghosts(self.editor))
        if self.editing is not None and self.editing not in self.editor.draft.constraints:
            self.editing = None
        self._refresh_path()
        self._refresh_holograms()
        self.certifier.certify_if_new()
        self._publish()

    def _put_ghosts(self, table: list[Ghost]) -> None:
        self._table = table
        if self.selected is not None and self.selected not in self.drawn_keyframes():
            self.selected = None
        if SELECTION_NODE in self.state:
            self.state.remove(SELECTION_NODE)
        for node in ghost_nodes(self._table, self.selected):
            self.state.put(node)

    def _path_certified(self) -> None:
        """A certification came in for the path on screen: recolour it (owner thread)."""
        self._refresh_path()
        self._publish()

    def _refresh_path(self) -> None:
        self.state.put(path_node(self.certifier.shown_reconstruction()))
        if self.preview.showing_plan:  # the planned path is the preview: one path at a time
            self.state.update(PATH_NODE, visible=False)

    def _refresh_holograms(self) -> None:
        self.state.remove(HOLOGRAM_ROOT)
        selected = next((g for g in self._table if g.keyframe == self.selected), None)
        tool = selected.position if selected is not None else None
        if tool is None and self._table:
            tool = self._table[0].position
        for constraint_id in hologram_ids(self.editor.draft, self.selected, self.editing):
            constraint = self.editor.draft.constraints[constraint_id]
            for node in hologram_nodes(
                constraint, prefix=f"{HOLOGRAM_ROOT}/{constraint_id}", tool_position=tool
            ):
                self.state.put(node)

    def gui_state(self) -> dict[str, Any]:
        """What the Skill and Plan tabs show (:func:`~arc_editor.ui.skill_view.skill_gui_state`)."""
        return {
            **skill_gui_state(
                self.editor, self._table, self.selected, self.editing, self.session_path
            ),
            **self.preview.gui_state(),
            "certification": self.certifier.gui_state(),
            "suggestions": self.suggestions.gui_state(self.editor.draft.constraints),
        }

    def _publish(self) -> None:
        self.state.set_gui(skill=self.gui_state())
        self.list_changed()  # a relearn's start, end, undo or a rename may change the list
