"""An ordered set of constraints (id → constraint) with optional named expressions, and its file.

File format (``constraints/*.json``)::

    {"schema": "arc-editor/constraints", "version": 1,
     "constraints": [{"id": "upright", "name": "keep the cup upright",
                      "template": "orientation", "params": {...}}, ...],
     "expressions": {"safe_pour": "upright and (over_bowl or not low)"}}

Every error names the file and the key path (``constraints[2].params.radius``).
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arc_editor.constraints._checks import check_id
from arc_editor.constraints.base import Constraint
from arc_editor.constraints.expression import Expression, parse_expression
from arc_editor.constraints.registry import constraint_from_json
from arc_editor.errors import ConstraintError
from arc_editor.fileio import atomic_write_json, read_json
from arc_editor.validation import describe

SCHEMA = "arc-editor/constraints"
VERSION = 1


def _within(exc: ConstraintError, path: str | Path | None, prefix: str) -> ConstraintError:
    field = prefix if not exc.field else f"{prefix}.{exc.field}" if prefix else exc.field
    return ConstraintError(path, field, exc.expected)


class ConstraintSet(Mapping[str, Constraint]):
    """Immutable ordered mapping of constraint id → :class:`Constraint`, plus named expressions.

    Expression names share the id namespace (an expression may not be named like a constraint)
    and may mention constraint ids only.
    """

    def __init__(
        self,
        constraints: Iterable[Constraint] = (),
        expressions: Mapping[str, Expression | str] | None = None,
    ) -> None:
        self._constraints: dict[str, Constraint] = {}
        for index, constraint in enumerate(constraints):
            if not isinstance(constraint, Constraint):
                raise ConstraintError(None, f"constraints[{index}]", "a Constraint")
            if constraint.id in self._constraints:
                raise ConstraintError(
                    None, f"constraints[{index}].id", f"a unique id ({constraint.id!r} repeats)"
                )
            self._constraints[constraint.id] = constraint
        self._expressions: dict[str, Expression] = {}
        for name, expression in (expressions or {}).items():
            field = f"expressions.{name}"
            try:
                check_id(name, field)
                tree = parse_expression(expression) if isinstance(expression, str) else expression
            except ConstraintError as exc:
                raise ConstraintError(None, field, exc.expected) from exc
            if name in self._constraints:
                raise ConstraintError(None, field, f"a name that is not a constraint id ({name!r})")
            unknown = sorted(tree.ids() - set(self._constraints))
            if unknown:
                raise ConstraintError(
                    None,
                    field,
                    f"only ids of this set's constraints (unknown: {', '.join(unknown)})",
                )
            self._expressions[name] = tree

    # ------------------------------------------------------------------ mapping

    def __getitem__(self, key: str) -> Constraint:
        return self._constraints[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._constraints)

    def __len__(self) -> int:
        return len(self._constraints)

    def __repr__(self) -> str:
        return f"ConstraintSet({list(self._constraints)}, expressions={list(self._expressions)})"

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, ConstraintSet):
            return NotImplemented
        return list(self.items()) == list(other.items()) and self.expressions == other.expressions

    __hash__ = None  # type: ignore[assignment]

    @property
    def expressions(self) -> dict[str, Expression]:
        return dict(self._expressions)

    def with_constraint(self, constraint: Constraint) -> ConstraintSet:
        """A copy with ``constraint`` replacing the one of the same id (in place) or appended."""
        items = dict(self._constraints)
        items[constraint.id] = constraint
        return ConstraintSet(items.values(), self._expressions)

    def without(self, constraint_id: str) -> ConstraintSet:
        """A copy without ``constraint_id`` (expressions mentioning it must go first)."""
        return ConstraintSet(
            (c for key, c in self._constraints.items() if key != constraint_id), self._expressions
        )

    # ------------------------------------------------------------------ evaluation

    def test_all(
        self, positions: ArrayLike, quaternions_wxyz: ArrayLike
    ) -> dict[str, NDArray[np.bool_]]:
        """Each constraint's vectorised test over N poses: id → bool array (N,)."""
        return {key: c.test(positions, quaternions_wxyz) for key, c in self._constraints.items()}

    def evaluate(
        self, expression: Expression | str, positions: ArrayLike, quaternions_wxyz: ArrayLike
    ) -> NDArray[np.bool_]:
        """An expression (tree, text, or the name of one of the set's expressions) over N poses."""
        if isinstance(expression, str):
            expression = self._expressions.get(expression) or parse_expression(expression)
        ids = expression.ids()
        truth = {key: self._constraints[key].test(positions, quaternions_wxyz) for key in ids}
        return expression.evaluate(truth)

    # ------------------------------------------------------------------ JSON

    def to_json(self) -> dict[str, Any]:
        return {
            "schema": SCHEMA,
            "version": VERSION,
            "constraints": [c.to_json() for c in self._constraints.values()],
            "expressions": {name: tree.to_text() for name, tree in self._expressions.items()},
        }

    @classmethod
    def from_json(cls, payload: Any, path: str | Path | None = None) -> ConstraintSet:
        """Parse a constraint-set document; errors name ``path`` and the key path."""
        if not isinstance(payload, Mapping):
            raise ConstraintError(path, "", "a JSON object with schema, version, constraints")
        if payload.get("schema") != SCHEMA:
            got = describe(payload.get("schema"))
            raise ConstraintError(path, "schema", f"{SCHEMA!r} (got {got})")
        version = payload.get("version")
        if type(version) is not int or version != VERSION:  # true == 1 in Python, not in JSON
            raise ConstraintError(path, "version", f"{VERSION} (got {describe(version)})")
        for key in payload:
            if key not in ("schema", "version", "constraints", "expressions"):
                raise ConstraintError(path, key, "one of schema, version, constraints, expressions")
        entries = payload.get("constraints")
        if not isinstance(entries, list):
            raise ConstraintError(
                path, "constraints", f"a list of constraints (got {describe(entries)})"
            )
        constraints: list[Constraint] = []
        seen: set[str] = set()
        for index, entry in enumerate(entries):
            try:
                constraint = constraint_from_json(entry)
            except ConstraintError as exc:
                raise _within(exc, path, f"constraints[{index}]") from exc
            if constraint.id in seen:
                raise ConstraintError(
                    path, f"constraints[{index}].id", f"a unique id ({constraint.id!r} repeats)"
                )
            seen.add(constraint.id)
            constraints.append(constraint)
        expressions = payload.get("expressions", {})
        if not isinstance(expressions, Mapping):
            raise ConstraintError(path, "expressions", "a JSON object of name → expression text")
        for name, text in expressions.items():
            if not isinstance(text, str):
                raise ConstraintError(
                    path, f"expressions.{name}", f"expression text (got {describe(text)})"
                )
        try:
            return cls(constraints, expressions)
        except ConstraintError as exc:
            raise _within(exc, path, "") from exc

    @classmethod
    def load(cls, path: str | Path) -> ConstraintSet:
        return cls.from_json(read_json(path, error=ConstraintError), path)

    def save(self, path: str | Path) -> Path:
        """Write the set atomically (temporary file + rename)."""
        return atomic_write_json(path, self.to_json())
