"""Editing a skill's constraints: drafts, undo/redo and rebuilds that may be superseded.

The editor separates the *draft* (the constraint set and per-keyframe constraint assignments the
user is shaping) from the *model* (the last skill successfully rebuilt from a draft). Edits change
the draft at once, so holograms and red flags follow the user live; **Send to Robot** rebuilds the
model from the draft in a background worker. A newer send supersedes a running one (its result is
dropped when it finishes); a failed rebuild leaves the last good model in place and reports why.

Everything here is core logic without viser; :mod:`arc_editor.ui` renders it.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Mapping
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from arc_editor.constraints import (
    ConstraintSet,
    HeightConstraint,
    OrientationConstraint,
    OverUnderConstraint,
)
from arc_editor.constraints.base import Constraint
from arc_editor.constraints.registry import TEMPLATES
from arc_editor.errors import ArcEditorError, LfdError
from arc_editor.lfd.reconstruction import Reconstruction
from arc_editor.lfd.skill import Skill
from arc_editor.robot import Sawyer


@dataclass(frozen=True)
class Draft:
    """What the user is editing: a constraint set and each keyframe's constraint ids."""

    constraints: ConstraintSet
    assignments: Mapping[int, frozenset[str]]

    @classmethod
    def of(cls, skill: Skill) -> Draft:
        return cls(skill.constraints, {k.index: k.constraint_ids for k in skill.keyframes})

    def to_json(self) -> dict[str, Any]:
        return {
            "constraints": self.constraints.to_json(),
            "assignments": {str(k): sorted(v) for k, v in sorted(self.assignments.items())},
        }

    @classmethod
    def from_json(cls, payload: Mapping[str, Any]) -> Draft:
        return cls(
            ConstraintSet.from_json(payload["constraints"]),
            {int(k): frozenset(v) for k, v in payload["assignments"].items()},
        )


@dataclass
class RebuildStatus:
    """What the GUI shows about rebuilding."""

    running: bool = False
    progress: float = 0.0
    message: str = ""
    generation: int = 0
    last_error: str = ""
    duration_s: float = 0.0
    """Wall time of the last installed rebuild (kept out of snapshots: it varies run to run)."""


Listener = Callable[[str], None]
"""Called with an event name: ``"draft"``, ``"model"``, ``"rebuild"``, ``"error"``."""


@dataclass
class SkillEditor:
    """One skill being edited; thread-safe, shared by every browser tab."""

    model: Skill
    robot: Sawyer
    scene: object | None = None
    reconstruction: Reconstruction | None = None
    draft: Draft = field(init=False)
    status: RebuildStatus = field(default_factory=RebuildStatus)
    listeners: list[Listener] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.draft = Draft.of(self.model)
        self._undo: list[Draft] = []
        self._redo: list[Draft] = []
        self._lock = threading.RLock()
        self._worker = ThreadPoolExecutor(max_workers=1, thread_name_prefix="arc-rebuild")
        self._requested = 0
        if self.reconstruction is None:
            self.reconstruction = self.model.reconstruct(self.robot, scene=self.scene)

    # ---------------------------------------------------------------- notifications
    def _emit(self, event: str) -> None:
        for listener in list(self.listeners):
            listener(event)

    # ---------------------------------------------------------------- draft edits
    def _change(self, draft: Draft) -> None:
        with self._lock:
            if draft == self.draft:
                return
            self._undo.append(self.draft)
            self._redo.clear()
            self.draft = draft
        self._emit("draft")

    def keyframe_indices(self) -> list[int]:
        return [k.index for k in self.model.keyframes]

    def _check_range(self, first: int, last: int) -> list[int]:
        indices = self.keyframe_indices()
        if first > last or first not in indices or last not in indices:
            raise LfdError(
                f"keyframe range {first}–{last} does not exist (keyframes are "
                f"{indices[0]}–{indices[-1]})"
            )
        return [i for i in indices if first <= i <= last]

    def add_constraint(
        self, template: str, constraint_id: str | None = None, *, near: int | None = None
    ) -> str:
        """Add a constraint of ``template`` placed at keyframe ``near``'s waypoint; returns its id.

        Defaults a person can start from: a height plane 5 cm below the waypoint (above), an
        orientation cone of 15° around the waypoint's orientation (tool x axis, the cup axis of
        the built-in tasks), an over-under cylinder of radius 5 cm around the waypoint.
        """
        if template not in TEMPLATES:
            raise LfdError(f"unknown constraint template {template!r}; known: {sorted(TEMPLATES)}")
        with self._lock:
            existing = set(self.draft.constraints)
            if constraint_id is None:
                number = 1
                while f"{template}_{number}" in existing:
                    number += 1
                constraint_id = f"{template}_{number}"
            if constraint_id in existing:
                raise LfdError(f"a constraint called {constraint_id!r} already exists")
            position, quaternion = self.waypoint_pose(near)
            constraint = default_constraint(template, constraint_id, position, quaternion)
            self._change(
                Draft(self.draft.constraints.with_constraint(constraint), self.draft.assignments)
            )
        return constraint_id

    def waypoint_pose(self, index: int | None) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Tool pose of keyframe ``index``'s waypoint (or the first waypoint) on screen."""
        reconstruction = self.reconstruction
        if reconstruction is not None and reconstruction.waypoints:
            for waypoint in reconstruction.waypoints:
                if index is None or waypoint.keyframe == index:
                    return waypoint.position, waypoint.quaternion_wxyz
        keyframe = self.model.keyframe(index) if index is not None else self.model.keyframes[0]
        position, quaternion = self.robot.fk_pose(keyframe.data.mean(axis=0))
        return position, quaternion

    def replace_constraint(self, constraint: Constraint) -> None:
        """Put an edited constraint (same id) into the draft."""
        with self._lock:
            if constraint.id not in self.draft.constraints:
                raise LfdError(f"no constraint {constraint.id!r} to edit")
            self._change(
                Draft(self.draft.constraints.with_constraint(constraint), self.draft.assignments)
            )

    def delete_constraint(self, constraint_id: str) -> None:
        """Remove a constraint from the set and from every keyframe it was applied to."""
        with self._lock:
            if constraint_id not in self.draft.constraints:
                raise LfdError(f"no constraint {constraint_id!r} to delete")
            assignments = {k: v - {constraint_id} for k, v in self.draft.assignments.items()}
            self._change(Draft(self.draft.constraints.without(constraint_id), assignments))

    def apply_constraint(self, constraint_id: str, first: int, last: int | None = None) -> None:
        """Apply ``constraint_id`` to keyframes ``first``…``last`` (inclusive)."""
        self._assign(constraint_id, first, first if last is None else last, add=True)

    def remove_constraint(self, constraint_id: str, first: int, last: int | None = None) -> None:
        """Stop applying ``constraint_id`` to keyframes ``first``…``last`` (inclusive)."""
        self._assign(constraint_id, first, first if last is None else last, add=False)

    def _assign(self, constraint_id: str, first: int, last: int, *, add: bool) -> None:
        with self._lock:
            if constraint_id not in self.draft.constraints:
                raise LfdError(f"no constraint {constraint_id!r}")
            targets = self._check_range(first, last)
            assignments = dict(self.draft.assignments)
            for index in targets:
                ids = assignments[index]
                assignments[index] = ids | {constraint_id} if add else ids - {constraint_id}
            self._change(Draft(self.draft.constraints, assignments))

    # ---------------------------------------------------------------- undo / redo
    @property
    def can_undo(self) -> bool:
        return bool(self._undo)

    @property
    def can_redo(self) -> bool:
        return bool(self._redo)

    def undo(self) -> bool:
        with self._lock:
            if not self._undo:
                return False
            self._redo.append(self.draft)
            self.draft = self._undo.pop()
        self._emit("draft")
        return True

    def redo(self) -> bool:
        with self._lock:
            if not self._redo:
                return False
            self._undo.append(self.draft)
            self.draft = self._redo.pop()
        self._emit("draft")
        return True

    def load_draft(self, draft: Draft) -> None:
        """Replace the draft (a loaded session); undoable like any edit."""
        unknown = sorted(set(draft.assignments) - set(self.keyframe_indices()))
        if unknown:
            raise LfdError(f"the draft assigns keyframes {unknown} that this skill does not have")
        self._change(draft)

    # ---------------------------------------------------------------- rebuild
    @property
    def dirty(self) -> bool:
        """Whether the draft differs from the model on screen."""
        return self.draft != Draft.of(self.model)

    def send_to_robot(self) -> Future[bool]:
        """Rebuild the model from the draft in the background; newer sends supersede older ones.

        The future resolves to ``True`` when this rebuild's result was installed, ``False`` when
        it was superseded or failed (then ``status.last_error`` says why).
        """
        with self._lock:
            self._requested += 1
            generation = self._requested
            draft = self.draft
            self.status.running = True
            self.status.progress = 0.0
            self.status.generation = generation
            self.status.message = "rebuilding…"
        self._emit("rebuild")
        return self._worker.submit(self._rebuild, draft, generation)

    def _rebuild(self, draft: Draft, generation: int) -> bool:
        def progress(stage: str, done: int, total: int) -> None:
            if generation == self._requested:
                self.status.progress = done / max(total, 1)
                self.status.message = f"{stage} {done}/{total}"
                self._emit("rebuild")

        if generation != self._requested:
            return False  # superseded before it started
        try:
            model = self.model
            changed = {
                index: ids
                for index, ids in draft.assignments.items()
                if model.keyframe(index).constraint_ids != ids
            }
            skill = model.rebuild(
                constraints=draft.constraints,
                assignments=changed,
                robot=self.robot,
                progress=progress,
            )
            reconstruction = skill.reconstruct(self.robot, scene=self.scene)
            if not reconstruction.success:
                raise LfdError(
                    f"the rebuilt skill cannot be reconstructed: {reconstruction.reason}"
                )
        except ArcEditorError as exc:
            return self._finish(generation, error=str(exc))
        except Exception as exc:
            return self._finish(generation, error=f"{type(exc).__name__}: {exc}")
        return self._finish(generation, model=skill, reconstruction=reconstruction)

    def _finish(
        self,
        generation: int,
        *,
        model: Skill | None = None,
        reconstruction: Reconstruction | None = None,
        error: str = "",
    ) -> bool:
        with self._lock:
            if generation != self._requested:
                return False  # a newer edit was sent meanwhile: drop this result
            self.status.running = False
            self.status.progress = 1.0
            if error:
                self.status.last_error = error
                self.status.message = "rebuild failed"
            else:
                self.model = model  # type: ignore[assignment]
                self.reconstruction = reconstruction
                self.status.last_error = ""
                timings = model.timings  # type: ignore[union-attr]
                self.status.duration_s = float(timings.get("rebuild_s", 0.0))
                relearnt = timings.get("relearnt_keyframes", 0)
                self.status.message = f"rebuilt ({relearnt} keyframes relearnt)"
        self._emit("error" if error else "model")
        return not error

    def relearn(self, demos: list[Any]) -> Future[bool]:
        """Learn the skill again from ``demos`` (e.g. with a kept teleoperated one) in the
        background, with the draft's constraints and the model's parameters and seed.

        The keyframes change, so the draft restarts from the new model and the undo history is
        cleared; a failure leaves everything as it was and reports why.
        """
        with self._lock:
            self._requested += 1
            generation = self._requested
            constraints = self.draft.constraints
            self.status.running = True
            self.status.message = f"learning from {len(demos)} demonstrations…"
        self._emit("rebuild")

        def job() -> bool:
            from arc_editor.lfd.skill import build_skill

            try:
                skill = build_skill(
                    demos,
                    constraints,
                    robot=self.robot,
                    params=self.model.params,
                    seed=self.model.seed,
                    scene_name=self.model.scene_name,
                )
                reconstruction = skill.reconstruct(self.robot, scene=self.scene)
                if not reconstruction.success:
                    raise LfdError(
                        f"the relearnt skill cannot be reconstructed: {reconstruction.reason}"
                    )
            except ArcEditorError as exc:
                return self._finish(generation, error=str(exc))
            with self._lock:
                self._undo.clear()
                self._redo.clear()
                self.draft = Draft.of(skill)
            return self._finish(generation, model=skill, reconstruction=reconstruction)

        return self._worker.submit(job)

    def wait(self, timeout: float = 60.0) -> None:
        """Block until every submitted rebuild has finished (for scripts and tests)."""
        self._worker.submit(lambda: None).result(timeout)

    def close(self) -> None:
        self._worker.shutdown(wait=True, cancel_futures=True)


def default_constraint(
    template: str,
    constraint_id: str,
    position: NDArray[np.float64],
    quaternion: NDArray[np.float64],
) -> Constraint:
    """A new constraint of ``template`` at a tool pose (see :meth:`SkillEditor.add_constraint`)."""
    if template == "height":
        return HeightConstraint(
            id=constraint_id, reference_height=float(position[2]) - 0.05, direction="above"
        )
    if template == "orientation":
        return OrientationConstraint(
            id=constraint_id,
            reference_quaternion_wxyz=tuple(float(v) for v in quaternion),
            max_angle_deg=15.0,
            axis="x",
        )
    if template == "over_under":
        return OverUnderConstraint(
            id=constraint_id, center=tuple(float(v) for v in position), radius=0.05
        )
    raise LfdError(f"no default for constraint template {template!r}")
