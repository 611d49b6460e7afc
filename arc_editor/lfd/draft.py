"""What the user is editing: a constraint set and each keyframe's constraint ids.

The *draft* changes at once with every edit (holograms and red flags follow it live); the model
is rebuilt from it on **Send to Robot** (:mod:`arc_editor.lfd.editing`). Saved inside sessions.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from arc_editor.constraints import ConstraintSet
from arc_editor.errors import InputFileError
from arc_editor.lfd.skill import Skill
from arc_editor.validation import expect_dict, expect_key, expect_str_list


class DraftError(InputFileError):
    """A saved draft is malformed or does not fit the skill it is saved with."""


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
    def from_json(cls, payload: Any, path: str | Path | None = None) -> Draft:
        """Parse a saved draft, checking every type (``"6": "upright"`` is not a list of ids)."""
        payload = expect_dict(
            payload, path, "draft", DraftError, what="an object with constraints and assignments"
        )
        constraints = ConstraintSet.from_json(
            expect_key(payload, "constraints", path, "draft", DraftError), path
        )
        raw = expect_dict(
            payload.get("assignments"),
            path,
            "draft.assignments",
            DraftError,
            what="an object: keyframe index → list of constraint ids",
        )
        assignments: dict[int, frozenset[str]] = {}
        for key, value in raw.items():
            where = f"draft.assignments.{key}"
            if not (key.isdecimal() and len(key) <= 9):
                raise DraftError(path, where, "a keyframe index (a whole number ≥ 0)")
            ids = expect_str_list(value, path, where, DraftError, what="a list of constraint ids")
            unknown = sorted(set(ids) - set(constraints))
            if unknown:
                raise DraftError(
                    path, where, f"ids of the draft's constraints (unknown: {', '.join(unknown)})"
                )
            assignments[int(key)] = frozenset(ids)
        return cls(constraints, assignments)

    def check_fits(self, skill: Skill, path: str | Path | None = None) -> None:
        """Raise :class:`DraftError` unless every keyframe the draft names exists in ``skill``."""
        indices = {k.index for k in skill.keyframes}
        unknown = sorted(set(self.assignments) - indices)
        if unknown:
            raise DraftError(
                path,
                f"draft.assignments.{unknown[0]}",
                f"a keyframe of the skill (it has {min(indices)}–{max(indices)}; "
                f"the draft names {', '.join(map(str, unknown[:5]))})",
            )
