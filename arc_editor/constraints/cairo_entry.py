"""One constraint entry of a cairo-lfd ``config.json``, as a template's ``from_cairo`` reads it.

:mod:`arc_editor.constraints.cairo` parses the file and hands each entry to the template whose
:attr:`~arc_editor.constraints.base.Constraint.cairo_classes` names its ``class``; the template
reads its ``init_args`` through a :class:`CairoEntry`, whose errors name the file and the key path
(``constraints[2].init_args.threshold_angle``). cairo-lfd quaternions are (x, y, z, w) and are
returned as (w, x, y, z).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, NamedTuple, TypeVar

from arc_editor.errors import ConstraintError
from arc_editor.geometry import WXYZ_FROM_XYZW
from arc_editor.validation import describe, is_finite_number

T = TypeVar("T")


class CairoEntry(NamedTuple):
    """Field access into one cairo constraint entry with errors naming the key path.

    Attributes:
        cls_name: the entry's ``class`` (``"HeightConstraint"`` …).
        id: the entry's ``constraint_id`` as a string (``"1"``), the id it gets.
        args: the entry's ``init_args``.
        where: the key path of ``args`` (``constraints[0].init_args``).
        config: the whole parsed config (for fields outside the entry, e.g. the upright pose).
        path: the file, for errors (``None`` for in-memory data).
    """

    cls_name: str
    id: str
    args: Mapping[str, Any]
    where: str
    config: Mapping[str, Any]
    path: Path | None = None

    def field(self, key: str) -> str:
        """The key path of ``init_args[key]``: ``<where>.<key>``."""
        return f"{self.where}.{key}"

    def error(self, key: str, expected: str) -> ConstraintError:
        """A :class:`ConstraintError` about ``init_args[key]``."""
        return ConstraintError(self.path, self.field(key), expected)

    def get(self, key: str, expected: str) -> Any:
        """``init_args[key]``, raw (the constraint built from it validates it)."""
        if key not in self.args:
            raise self.error(key, f"{expected} (missing)")
        return self.args[key]

    def number(self, key: str, expected: str) -> float:
        """``init_args[key]`` as a finite number."""
        value = self.get(key, expected)
        if not is_finite_number(value):
            raise self.error(key, f"{expected} (got {describe(value)})")
        return float(value)

    def quaternion(self, key: str) -> tuple[float, ...]:
        """``init_args[key]``, an (x, y, z, w) quaternion, as raw (w, x, y, z)."""
        return self.wxyz(self.get(key, "a quaternion [x, y, z, w]"), self.field(key))

    def wxyz(self, value: Any, field: str) -> tuple[float, ...]:
        """An (x, y, z, w) quaternion found at ``field`` of the file, as raw (w, x, y, z) (the
        constraint built from it validates the numbers)."""
        if not isinstance(value, list | tuple) or len(value) != 4:
            raise ConstraintError(
                self.path, field, f"a quaternion [x, y, z, w] (got {describe(value)})"
            )
        return tuple(value[i] for i in WXYZ_FROM_XYZW)

    def wrap(self, build: Callable[[], T]) -> T:
        """``build()``, its :class:`ConstraintError` re-raised about this entry's arguments."""
        try:
            return build()
        except ConstraintError as exc:
            raise ConstraintError(self.path, self.where, f"{exc.field}: {exc.expected}") from exc
