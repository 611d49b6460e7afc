"""Suggest in the editor: suggestions from the demonstrations in training, run off the GUI thread.

**Suggest** runs :func:`~arc_editor.constraints.suggest.suggest_constraints` on the training
demonstrations on the owner's background lane (it takes 40–110 ms on the built-in pouring
demonstrations and grows with every demonstration added, so it never runs on the GUI thread).
Each run has a number; its result comes back as a command on the owner thread and is offered
only if it is the latest run and the demonstrations in training are still the ones it saw, so
two rapid clicks offer one result, the second's.

**Apply suggestion** needs the keyframes a suggestion covers: a demonstration's frame spans
become aligned steps through the skill's alignment indices (step :math:`s` of demo :math:`i` is
frame :math:`I_i[s]`), and a keyframe is covered when every step of its window, in every
demonstration that supports the suggestion, lies in a span — then every demonstration point of
the keyframe holds the suggested constraint, so relearning it under the constraint keeps samples.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from concurrent.futures import Future
from typing import Any, NamedTuple

import numpy as np

from arc_editor.constraints.base import Constraint
from arc_editor.constraints.constraint_set import ConstraintSet
from arc_editor.constraints.fit import short_value
from arc_editor.constraints.suggest import (
    Suggestion,
    SuggestOptions,
    closest_match,
    demo_names,
    span_mask,
    suggest_constraints,
)
from arc_editor.demos.model import Demonstration
from arc_editor.errors import LfdError
from arc_editor.lfd.editing import SkillEditor
from arc_editor.lfd.skill import Skill
from arc_editor.ui.owner import Owner

HIDDEN_PARAMS = frozenset({"reference_quaternion_wxyz"})
"""Parameters a dropdown label leaves out (a quaternion says nothing at a glance)."""


def covered_keyframes(
    skill: Skill, demos: Sequence[Demonstration], suggestion: Suggestion
) -> list[int]:
    """The keyframes whose aligned windows lie within the suggestion's frame spans (module
    docstring); ``demos`` are the skill's training demonstrations, in its alignment's order."""
    alignment = skill.alignment
    kept = [d for d in demos if d.n_frames >= 2]
    if len(kept) != len(demos) or len(demos) != len(alignment.indices):
        raise LfdError(
            f"the skill was learnt from {len(alignment.indices)} demonstrations, not the "
            f"{len(demos)} given: Suggest again after the relearn"
        )
    inside = []
    for name, demo, indices in zip(demo_names(demos), demos, alignment.indices, strict=True):
        spans = suggestion.frames.get(name)
        if spans:  # demos that do not support the suggestion do not vote
            inside.append(span_mask(spans, demo.n_frames)[indices])
    if not inside:
        return []
    steps_inside = np.all(np.array(inside), axis=0)
    return [k.index for k in skill.keyframes if bool(np.all(steps_inside[k.spec.steps]))]


def suggestion_params(suggestion: Suggestion) -> str:
    """The key parameters, e.g. ``axis x, max_angle_deg 5.255``."""
    return ", ".join(
        f"{k} {short_value(v)}"
        for k, v in suggestion.constraint.params().items()
        if v is not None and k not in HIDDEN_PARAMS
    )


def key_params(suggestion: Suggestion) -> str:
    """What a suggestion says in a few words (``tool x within 5.3°``); other templates list
    their parameters."""
    p = suggestion.constraint.params()
    template = suggestion.constraint.template
    if template == "orientation":
        return f"tool {p['axis']} within {p['max_angle_deg']:.1f}°"
    if template == "height":
        return f"{p['direction']} {p['axis']} = {p['reference_height']:.3f} m"
    if template == "over_under":
        x, y, _ = p["center"]
        return f"within {p['radius']:.3f} m of ({x:.2f}, {y:.2f}) across {p['axis']}"
    return suggestion_params(suggestion)


def suggestion_label(number: int, suggestion: Suggestion, match: str | None) -> str:
    """A dropdown entry: number, template, key parameters, support and its match in the draft."""
    matched = f"updates {match}" if match else "new"
    return (
        f"s{number} {suggestion.constraint.template}: {key_params(suggestion)} · "
        f"support {suggestion.support:.0%} · {matched}"
    )


class Applied(NamedTuple):
    """A suggestion put into the draft: under which id, on which keyframes, replacing what."""

    constraint_id: str
    keyframes: list[int]
    replaced: Constraint | None
    """The draft's constraint it updated (``None``: it was added under a fresh id)."""
    changed: bool


def apply_offered(
    editor: SkillEditor, suggestion: Suggestion, demos: Sequence[Demonstration]
) -> Applied:
    """Put ``suggestion`` into the editor's draft as one undoable edit: it updates the draft's
    constraint it matches now (:func:`closest_match`, so applying it twice never duplicates it),
    else it is added under a fresh id; either way it joins the keyframes it covers."""
    keyframes = covered_keyframes(editor.model, demos, suggestion)
    if not keyframes:
        raise LfdError(
            f"no keyframe's window lies within the frames where {suggestion.constraint.template} "
            f"({suggestion_params(suggestion)}) holds: nothing to apply it to"
        )
    constraints = editor.draft.constraints
    match = closest_match(suggestion.constraint, constraints)
    constraint_id = match or editor.fresh_id(suggestion.constraint.template)
    constraint = dataclasses.replace(suggestion.constraint, id=constraint_id)
    changed = editor.put_constraint(constraint, keyframes)
    return Applied(constraint_id, keyframes, constraints[match] if match else None, changed)


class SuggestionRuns:
    """Suggest runs of one skill controller and the suggestions on offer; owner thread only."""

    def __init__(
        self,
        owner: Owner,
        *,
        training: Callable[[], list[Demonstration]],
        notify: Callable[[str, str], None],
        publish: Callable[[], None],
    ) -> None:
        self.owner = owner
        self.training = training
        """The demonstrations in training now (the editor's list)."""
        self.notify = notify
        self.publish = publish
        self.offered: tuple[Suggestion, ...] = ()
        self.demos: tuple[Demonstration, ...] = ()
        """The demonstrations the offered suggestions were found in."""
        self._run = 0
        self._futures: dict[int, Future[bool]] = {}

    @property
    def running(self) -> bool:
        return bool(self._futures)

    def start(self, config: ConstraintSet, options: SuggestOptions | None = None) -> Future[bool]:
        """Suggest from the demonstrations in training; the future resolves to ``True`` when
        this run's suggestions are offered, ``False`` when a newer run (or a change to the
        training demonstrations) made them stale or the run failed."""
        demos = tuple(self.training())
        if not demos:
            raise LfdError("no demonstration in training to suggest from")
        self._run += 1
        run = self._run
        future: Future[bool] = Future()
        for older in self._futures.values():
            older.set_result(False)  # its result will be dropped
        self._futures = {run: future}
        self.publish()
        self.owner.submit(
            lambda: suggest_constraints(demos, config=config, options=options),
            lambda result, error: self._done(run, demos, result, error),
            background=True,
        )
        return future

    def current(self) -> bool:
        """Whether the offered suggestions were found in the demonstrations training now."""
        return self._training_now(self.demos)

    def _training_now(self, demos: Sequence[Demonstration]) -> bool:
        now = self.training()
        return len(now) == len(demos) and all(a is b for a, b in zip(now, demos, strict=True))

    def _done(
        self,
        run: int,
        demos: tuple[Demonstration, ...],
        result: tuple[Suggestion, ...] | None,
        error: BaseException | None,
    ) -> None:
        future = self._futures.pop(run, None)
        if future is None:  # superseded: a newer run is on its way
            return
        stale = not self._training_now(demos)
        if result is None or stale:
            why = (
                "the demonstrations in training changed while it ran: Suggest again"
                if stale
                else f"{type(error).__name__}: {error}"
            )
            self.notify("Suggest failed", why)
            future.set_result(False)
            self.publish()
            return
        self.offered, self.demos = result, demos
        if result:
            self.notify(
                "Suggestions",
                f"{len(result)} found in {len(demos)} demonstrations — choose one under "
                "Suggestion, then Apply suggestion (Undo takes it back)",
            )
        else:
            self.notify(
                "No suggestions", "no constraint holds consistently over the demonstrations"
            )
        self.publish()
        future.set_result(True)

    def chosen(self, index: int) -> Suggestion:
        """Offered suggestion ``index`` (0-based), if still current for the training list."""
        if not 0 <= index < len(self.offered):
            raise LfdError(
                f"no suggestion s{index + 1}: {len(self.offered)} on offer (press Suggest first)"
            )
        if not self.current():
            raise LfdError(
                "the demonstrations in training changed since Suggest: Suggest again first"
            )
        return self.offered[index]

    def pending(self) -> list[Future[bool]]:
        return [f for f in self._futures.values() if not f.done()]

    def gui_state(self, config: ConstraintSet) -> dict[str, Any]:
        """What the Constraints folder shows: the offered suggestions, labelled against the
        draft's constraints now (a match may appear once one is applied); none once the
        demonstrations in training changed (they were found in others)."""
        offered = self.offered if self.current() else ()
        return {
            "running": self.running,
            "labels": [
                suggestion_label(n, s, closest_match(s.constraint, config))
                for n, s in enumerate(offered, start=1)
            ],
        }
