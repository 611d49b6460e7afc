"""Editing a skill's constraints: drafts, undo/redo, and rebuilds as jobs with generations.

The editor separates the *draft* (:mod:`arc_editor.lfd.draft`: the constraint set and
per-keyframe constraint assignments the user is shaping) from the *model* (the last skill
successfully rebuilt from a draft). Edits change the draft at once, so holograms and red flags
follow the user live; **Send to Robot** rebuilds the model from the draft as a job.

A :class:`SkillEditor` is not thread-safe on purpose: it belongs to one owner (the editor's
command thread, :mod:`arc_editor.ui.owner`) that alone calls its methods. Jobs never touch it:
:meth:`SkillEditor.begin_rebuild` / :meth:`SkillEditor.begin_relearn` hand out a
:class:`~arc_editor.lfd.model_job.ModelJob` (a snapshot: generation, draft, model),
:func:`~arc_editor.lfd.model_job.run_model_job` runs it anywhere (pure: same inputs, same skill),
and :meth:`SkillEditor.finish` installs its outcome only if it is still current:

- a newer Send, a relearn or a loaded session supersedes a running job (its generation is stale):
  its result changes nothing;
- a relearn (which replaces the keyframes, hence the draft) also stands down if the draft was
  edited while it ran, so the edit is never lost; the demonstration change it was for is then
  not applied (and the editor says so);
- a failed job leaves the last good model in place and reports why.

The editor also owns the session's demonstration list (:class:`~arc_editor.demos.demo_set.DemoSet`):
naming, adding and removing a demonstration the skill is not learnt from change the list at once;
changing which demonstrations train (ticking one in or out, removing one that trains) is a relearn
whose job carries the list it learns from, installed together with the model it produced. While it
runs, :attr:`SkillEditor.listed_demos` shows the list asked for.

Undo covers drafts, the demonstration list and relearns: every history entry carries the list,
and a relearn's carries the model it replaced.

Everything here is core logic without viser; :mod:`arc_editor.ui` renders it.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from arc_editor.constraints import ConstraintSet
from arc_editor.constraints.base import Constraint
from arc_editor.constraints.registry import TEMPLATES
from arc_editor.demos.demo_set import DemoEntry, DemoSet
from arc_editor.demos.model import Demonstration
from arc_editor.errors import LfdError
from arc_editor.lfd.draft import Draft
from arc_editor.lfd.model_job import (
    ModelJob,
    ModelOutcome,
    RebuildStatus,
    relearn_summary,
)
from arc_editor.lfd.reconstruction import Reconstruction
from arc_editor.lfd.skill import Skill
from arc_editor.robot import Sawyer

if TYPE_CHECKING:
    from arc_editor.scene import Scene


@dataclass(frozen=True)
class Revision:
    """One undo/redo entry: a draft and the demonstration list, and the model they belong to
    when a relearn replaced it."""

    draft: Draft
    demos: DemoSet
    model: Skill | None = None
    reconstruction: Reconstruction | None = None


@dataclass
class SkillEditor:
    """One skill being edited. Owner-confined: call it from one thread only."""

    model: Skill
    robot: Sawyer
    scene: Scene | None = None
    reconstruction: Reconstruction | None = None
    demos: DemoSet = field(default_factory=DemoSet)
    """The session's demonstrations; ``in_training`` is what :attr:`model` was learnt from."""
    draft: Draft = field(init=False)
    status: RebuildStatus = field(default_factory=RebuildStatus)

    def __post_init__(self) -> None:
        self.draft = Draft.of(self.model)
        self.pending_demos: DemoSet | None = None
        """The list the running relearn learns from (``None`` when none runs)."""
        self._undo: list[Revision] = []
        self._redo: list[Revision] = []
        self.generation = 0
        """Increases with every model job started and every model installed from outside (a
        loaded session): a job's outcome is current only while this equals its generation."""
        self.draft_revision = 0
        """Increases with every change of the draft (edits, undo, redo, loads, relearns)."""
        if self.reconstruction is None:
            # an edit must not wait for certification: the UI certifies the path off-thread
            # (arc_editor.robot.certify.certify_path) and recolours it when done
            self.reconstruction = self.model.reconstruct(
                self.robot, scene=self.scene, certify=False
            )

    # ---------------------------------------------------------------- draft edits
    def _change(self, draft: Draft) -> bool:
        if draft == self.draft:
            return False
        self._undo.append(Revision(self.draft, self.demos))
        self._redo.clear()
        self.draft = draft
        self.draft_revision += 1
        return True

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

        The template chooses its own starting values there (its ``default_at``)."""
        if not isinstance(template, str) or template not in TEMPLATES:
            raise LfdError(f"unknown constraint template {template!r}; known: {sorted(TEMPLATES)}")
        existing = set(self.draft.constraints)
        if constraint_id is None:
            constraint_id = self.fresh_id(template)
        if constraint_id in existing:
            raise LfdError(f"a constraint called {constraint_id!r} already exists")
        position, quaternion = self.waypoint_pose(near)
        constraint = TEMPLATES[template].default_at(constraint_id, position, quaternion)
        self._change(
            Draft(self.draft.constraints.with_constraint(constraint), self.draft.assignments)
        )
        return constraint_id

    def fresh_id(self, template: str) -> str:
        """The first ``<template>_<n>`` no constraint of the draft uses."""
        number = 1
        while f"{template}_{number}" in self.draft.constraints:
            number += 1
        return f"{template}_{number}"

    def put_constraint(self, constraint: Constraint, keyframes: Sequence[int]) -> bool:
        """Add ``constraint`` (or replace the one with its id) and apply it to ``keyframes``, as
        ONE undo step (a suggestion applied: Undo restores constraints and assignments at once);
        ``False`` when the draft already says exactly this."""
        indices = set(self.keyframe_indices())
        unknown = sorted(set(keyframes) - indices)
        if unknown:
            raise LfdError(
                f"no keyframe {unknown[0]} (keyframes are {min(indices)}–{max(indices)})"
            )
        assignments = dict(self.draft.assignments)
        for index in keyframes:
            assignments[index] = assignments.get(index, frozenset()) | {constraint.id}
        return self._change(Draft(self.draft.constraints.with_constraint(constraint), assignments))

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
        if constraint.id not in self.draft.constraints:
            raise LfdError(f"no constraint {constraint.id!r} to edit")
        self._change(
            Draft(self.draft.constraints.with_constraint(constraint), self.draft.assignments)
        )

    def replace_constraints(self, constraints: ConstraintSet) -> bool:
        """Put a whole edited set (the same ids, e.g. fitted to labels) into the draft as one
        undo step; ``False`` when nothing changed."""
        if set(constraints) != set(self.draft.constraints):
            raise LfdError("a replacement constraint set must keep the draft's constraint ids")
        return self._change(Draft(constraints, self.draft.assignments))

    def delete_constraint(self, constraint_id: str) -> None:
        """Remove a constraint from the set and from every keyframe it was applied to."""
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

    def _step(self, source: list[Revision], target: list[Revision]) -> bool:
        if not source:
            return False
        entry = source.pop()
        if entry.model is not None:  # a relearn: the model goes back (or forth) with the draft
            target.append(Revision(self.draft, self.demos, self.model, self.reconstruction))
            self.model, self.reconstruction = entry.model, entry.reconstruction
            self._supersede("superseded: the model was undone or redone")
        else:
            target.append(Revision(self.draft, self.demos))
            if self.pending_demos is not None and entry.demos != self.demos:
                self._supersede("superseded: the demonstration list was undone or redone")
        self.draft, self.demos = entry.draft, entry.demos
        self.draft_revision += 1
        return True

    def undo(self) -> bool:
        return self._step(self._undo, self._redo)

    def redo(self) -> bool:
        return self._step(self._redo, self._undo)

    # ---------------------------------------------------------------- model jobs
    @property
    def dirty(self) -> bool:
        """Whether the draft differs from the model on screen."""
        return self.draft != Draft.of(self.model)

    def _begin(self, kind: str, message: str, demos: Sequence[Any] = ()) -> ModelJob:
        self.generation += 1
        self.status.running = True
        self.status.progress = 0.0
        self.status.message = message
        return ModelJob(
            kind,
            self.generation,
            self.draft_revision,
            self.draft,
            self.model,
            self.robot,
            self.scene,
            tuple(demos),
        )

    def begin_rebuild(self) -> ModelJob:
        """Start a Send to Robot: the job to run; any job still running is superseded (a
        running relearn's demonstration change is then not applied)."""
        self.pending_demos = None
        return self._begin("rebuild", "rebuilding…")

    def begin_relearn(self, demos: DemoSet | None = None) -> ModelJob:
        """Start learning the skill again from the list ``demos`` (default: the list as it is)
        — its entries ``in_training`` — with the draft's constraints and the model's
        parameters and seed. Installed, the model and the list replace the current ones."""
        target = self.listed_demos if demos is None else demos
        training = target.training()
        if not training:
            raise LfdError(
                "no demonstration would be left to learn from: keep at least one in training"
            )
        self.pending_demos = target
        return self._begin("relearn", f"learning from {len(training)} demonstrations…", training)

    # ---------------------------------------------------------------- demonstration list
    @property
    def listed_demos(self) -> DemoSet:
        """The list as the user sees it: the running relearn's while one runs."""
        return self.pending_demos if self.pending_demos is not None else self.demos

    def _list_change(self, change: Callable[[DemoSet], DemoSet]) -> None:
        """A change that does not alter what trains: applied at once, one undo step."""
        changed = change(self.demos)
        pending = change(self.pending_demos) if self.pending_demos is not None else None
        if changed == self.demos and pending == self.pending_demos:
            return
        self._undo.append(Revision(self.draft, self.demos))
        self._redo.clear()
        self.demos, self.pending_demos = changed, pending

    def add_demo(
        self, demo: Demonstration, *, origin: str = "recorded", file: Path | None = None
    ) -> str:
        """List a new demonstration (not in training yet); returns its key."""
        key = self.demos.next_key(*(s for s in (self.pending_demos,) if s is not None))
        entry = DemoEntry(key, demo, demo.name, False, origin, file)
        self._list_change(lambda demos: demos.with_added(entry))
        return key

    def rename_demo(self, key: str, name: str) -> None:
        self.listed_demos.renamed(key, name)  # checks the name before anything changes
        self._list_change(lambda demos: demos.renamed(key, name) if key in demos.keys else demos)

    def set_demo_training(self, key: str, in_training: bool) -> ModelJob | None:
        """Tick a demonstration in or out of training: the relearn to run, or ``None`` when
        nothing changes."""
        listed = self.listed_demos
        if listed.get(key).in_training == bool(in_training):
            return None
        return self.begin_relearn(listed.with_training(key, in_training))

    def remove_demo(self, key: str) -> ModelJob | None:
        """Take a demonstration off the list (its file stays on disk). One that trains is
        removed by a relearn without it (returned); any other at once (``None``)."""
        listed = self.listed_demos
        if listed.get(key).in_training:
            return self.begin_relearn(listed.without(key))
        self._list_change(lambda demos: demos.without(key) if key in demos.keys else demos)
        return None

    def is_current(self, job: ModelJob) -> bool:
        return job.generation == self.generation

    def progress(self, job: ModelJob, stage: str, done: int, total: int) -> None:
        """A job's progress report (on the owner thread); a stale job's is ignored."""
        if self.is_current(job):
            self.status.progress = done / max(total, 1)
            self.status.message = f"{stage} {done}/{total}"

    def finish(self, outcome: ModelOutcome) -> str:
        """Install a finished job's outcome if still current; returns what happened:
        ``"installed"``, ``"failed"``, ``"superseded"`` or ``"edited"`` (a relearn that stood
        down because the draft changed while it ran)."""
        job = outcome.job
        if not self.is_current(job):
            return "superseded"
        self.status.running = False
        self.status.progress = 1.0
        target = self.pending_demos
        if job.kind == "relearn":
            self.pending_demos = None  # whatever happens below, the list is settled
        if outcome.error:
            self.status.last_error = outcome.error
            self.status.message = f"{job.kind} failed"
            return "failed"
        if job.kind == "relearn" and self.draft_revision != job.draft_revision:
            self.status.message = "relearn dropped: the skill was edited while it ran"
            return "edited"
        model, reconstruction = outcome.model, outcome.reconstruction
        assert model is not None
        if job.kind == "relearn":
            assert target is not None
            self._undo.append(Revision(self.draft, self.demos, self.model, self.reconstruction))
            self._redo.clear()
            self.status.message = relearn_summary(job.model, model, self.demos, target)
            self.draft = Draft.of(model)
            self.demos = target
            self.draft_revision += 1
        else:
            relearnt = model.timings.get("relearnt_keyframes", 0)
            self.status.message = f"rebuilt ({relearnt} keyframes relearnt)"
        self.model = model
        self.reconstruction = reconstruction
        self.status.last_error = ""
        self.status.duration_s = float(model.timings.get("rebuild_s", outcome.duration_s))
        return "installed"

    def install(
        self,
        model: Skill,
        reconstruction: Reconstruction,
        draft: Draft,
        demos: DemoSet | None = None,
    ) -> None:
        """Replace model, reconstruction, draft and (when given) the demonstration list at once
        (a loaded session): a fresh history, and every job still running is superseded."""
        draft.check_fits(model)
        self.model, self.reconstruction, self.draft = model, reconstruction, draft
        if demos is not None:
            self.demos = demos
        self._undo.clear()
        self._redo.clear()
        self.draft_revision += 1
        self.status = RebuildStatus()
        self._supersede("")

    def _supersede(self, message: str) -> None:
        """Every job started so far is stale: its outcome will change nothing, so its progress
        ends here (a superseding job that starts at once shows its own)."""
        self.generation += 1
        self.pending_demos = None
        if self.status.running:
            self.status.running = False
            self.status.progress = 1.0
            self.status.message = message
