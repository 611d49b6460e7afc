"""The Skill tab's state as plain data: what the GUI mirrors and snapshot tests compare.

Pure functions of the skill editor and the selection (no viser, no scene state), so the
controller stays about commands and this stays about what they look like.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from arc_editor.constraints.base import Constraint
from arc_editor.constraints.fit import FitEntry, parameter_changes, short_value
from arc_editor.lfd.draft import Draft
from arc_editor.lfd.editing import SkillEditor
from arc_editor.lfd.model_job import ModelOutcome
from arc_editor.ui.skill_nodes import Ghost
from arc_editor.ui.suggestions import HIDDEN_PARAMS as HIDDEN
from arc_editor.ui.suggestions import Applied


def hologram_ids(draft: Draft, selected: int | None, editing: str | None) -> list[str]:
    """The constraints whose holograms are drawn: the selected keyframe's, then the one being
    edited (once)."""
    ids: list[str] = []
    if selected is not None:
        ids += sorted(draft.assignments.get(selected, frozenset()) & set(draft.constraints))
    if editing is not None and editing in draft.constraints and editing not in ids:
        ids.append(editing)
    return ids


def skill_gui_state(
    editor: SkillEditor,
    table: list[Ghost],
    selected_index: int | None,
    editing: str | None,
    session_path: Path | None,
) -> dict[str, Any]:
    """Selection, constraints, ghost states, history, rebuild status and the demonstration list."""
    selected = next((g for g in table if g.keyframe == selected_index), None)
    status = editor.status
    return {
        "selected": selected_index,
        "selected_info": keyframe_sentence(editor, selected) if selected is not None else "",
        "editing": editing,
        "constraints": list(editor.draft.constraints),
        "keyframes": [g.keyframe for g in table],
        "red": [g.keyframe for g in table if g.red],
        "skipped": [g.keyframe for g in table if g.state == "skipped"],
        "dirty": editor.dirty,
        "can_undo": editor.can_undo,
        "can_redo": editor.can_redo,
        "session": str(session_path.resolve()) if session_path else None,
        "path": path_state(editor),
        "rebuild": {
            "running": status.running,
            "progress": status.progress,
            "message": status.message,
            "error": status.last_error,
        },
    }


ADD_DEMO_HINT = "Scene tab → Demonstrations → Add file"


def failing_boundary(editor: SkillEditor) -> int | None:
    """The boundary keyframe the reconstruction stopped at (``None``: it did not fail there).

    A reconstruction stops at the first boundary keyframe without a waypoint — one that cannot
    be skipped — so that is the first such (culled ones are never part of the path)."""
    reconstruction = editor.reconstruction
    if reconstruction is None or reconstruction.success:
        return None
    reached = {w.keyframe for w in reconstruction.waypoints}
    for keyframe in editor.model.keyframes:
        if (
            keyframe.kind == "boundary"
            and keyframe.status != "culled"
            and (keyframe.index not in reached)
        ):
            return keyframe.index
    return None


def path_state(editor: SkillEditor) -> dict[str, Any]:
    """Whether the skill has a path and, if not, why and where it stops."""
    reconstruction = editor.reconstruction
    if reconstruction is None:
        return {"success": False, "reason": "not reconstructed", "failing": None}
    return {
        "success": bool(reconstruction.success),
        "reason": "" if reconstruction.success else reconstruction.reason,
        "failing": failing_boundary(editor),
    }


def rejections(editor: SkillEditor, index: int) -> str:
    """``0 of 200 relearning samples satisfy its constraints (upright rejects all 200)``."""
    keyframe = editor.model.keyframe(index)
    samples = editor.model.params.relearn_samples
    valid = len(keyframe.points) if keyframe.points is not None else 0
    counts = sorted(keyframe.violations.items(), key=lambda item: (-item[1], item[0]))
    why = ", ".join(
        f"{cid} rejects {'all ' if n == samples else ''}{n}" for cid, n in counts if n > 0
    )
    return f"{valid} of {samples} relearning samples satisfy its constraints" + (
        f" ({why})" if why else ""
    )


def keyframe_sentence(editor: SkillEditor, ghost: Ghost) -> str:
    """The keyframe panel's sentence (:meth:`Ghost.describe`), told as the whole skill sees it:
    a boundary keyframe without samples is why there is no path (it cannot be skipped), and a
    keyframe after it is not reached rather than skipped."""
    failing = failing_boundary(editor)
    if failing is None or ghost.state == "culled" or ghost.has_waypoint:
        return ghost.describe()
    head = (
        f"keyframe **{ghost.keyframe}** ({ghost.kind}), constraints: "
        f"{', '.join(ghost.constraints) or 'none'}"
    )
    if ghost.keyframe == failing:
        keyframe = editor.model.keyframe(ghost.keyframe)
        if keyframe.status == "infeasible":
            cause = rejections(editor, ghost.keyframe)
        else:
            cause = editor.reconstruction.reason if editor.reconstruction else "no valid sample"
        needs = "; ".join(ghost.advice) or "a looser constraint"
        return (
            f"{head} — **infeasible boundary**: {cause}, so the skill has **no path** (a "
            f"boundary keyframe cannot be skipped). Add a demonstration that holds it "
            f"({ADD_DEMO_HINT}), loosen the constraint ({needs}) or remove it from this "
            "keyframe, then Send to Robot."
        )
    return (
        f"{head} — **not reached**: the skill has no path, it stops at boundary keyframe "
        f"**{failing}** (select it to see why)."
    )


def no_path_notice(editor: SkillEditor) -> tuple[str, str] | None:
    """The notification a model without a path earns when it comes on screen (undone to, or
    loaded: a rebuild or relearn without a path fails instead, with the reason)."""
    failing = failing_boundary(editor)
    if failing is None:
        return None
    keyframe = editor.model.keyframe(failing)
    if keyframe.status == "infeasible":
        cause = f"boundary keyframe {failing} is infeasible: {rejections(editor, failing)}"
    else:
        cause = editor.reconstruction.reason if editor.reconstruction else ""
    return "No path", f"{cause} — add a demonstration that holds it ({ADD_DEMO_HINT}) and relearn"


def verdict_notice(outcome: ModelOutcome, verdict: str, message: str) -> tuple[str, str] | None:
    """The notification (title, body) a finished model job earns, if any: failures and dropped
    relearns always, an installed relearn its summary (``message``), a rebuild nothing (the
    status line says it)."""
    job = outcome.job
    what = "Relearn" if job.kind == "relearn" else "Rebuild"
    if verdict == "failed":
        relearn = job.kind == "relearn"
        unchanged = " (the demonstrations in training are unchanged)" if relearn else ""
        return f"{what} failed", outcome.error + unchanged
    if verdict == "edited":
        return (
            "Relearn dropped",
            "the skill was edited while it relearnt, and your edit is kept; the change "
            "to the demonstrations in training was not applied — tick it again to relearn",
        )
    if verdict == "installed" and job.kind == "relearn":
        return "Relearnt", message
    return None


def fit_summary(entries: Sequence[FitEntry]) -> str:
    """One line per fitted constraint: labelled frames admitted before → after, changed values."""
    lines = [
        f"{entry.constraint_id}: admits {entry.admitted_current} → {entry.admitted_fitted} of "
        f"{entry.labelled_frames} labelled frames ({parameter_changes(entry)})"
        for entry in entries
    ]
    return "; ".join(lines) + " — Send to Robot to rebuild, Undo to take it back"


def keyframe_ranges(keyframes: Sequence[int]) -> str:
    """``0–9, 12`` for keyframes 0…9 and 12."""
    parts: list[str] = []
    ordered = sorted(keyframes)
    start = previous = ordered[0] if ordered else 0
    for index in [*ordered[1:], None]:
        if index is not None and index == previous + 1:
            previous = index
            continue
        parts.append(str(start) if start == previous else f"{start}–{previous}")
        if index is not None:
            start = previous = index
    return ", ".join(parts) if ordered else "none"


def suggestion_notice(applied: Applied, constraint: Constraint) -> tuple[str, str]:
    """The notification an applied suggestion earns: what was added or updated, where."""
    where = f"on keyframes {keyframe_ranges(applied.keyframes)}"
    if not applied.changed:
        return "Already applied", f"{applied.constraint_id} already says this {where}"
    new = constraint.params()
    if applied.replaced is None:
        values = ", ".join(
            f"{k} {short_value(v)}" for k, v in new.items() if v is not None and k not in HIDDEN
        )
        what = f"added {applied.constraint_id} ({constraint.template}: {values})"
    else:
        old = applied.replaced.params()
        changes = ", ".join(
            f"{k} {short_value(old.get(k))} → {short_value(v)}"
            for k, v in new.items()
            if old.get(k) != v and k not in HIDDEN
        )
        if any(old.get(k) != new.get(k) for k in HIDDEN):
            changes = ", ".join(part for part in (changes, "reference re-fitted") if part)
        what = f"updated {applied.constraint_id} ({changes})"
    return (
        "Suggestion applied",
        f"{what} {where} — Send to Robot to rebuild, Undo to take it back",
    )
