"""Running a validator on a file's value and re-raising :class:`~.values.Invalid` as the reader's
named error (file + key path + what is expected)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from arc_editor.validation.validators import (
    boolean,
    integer,
    list_value,
    number,
    object_of,
    string,
    string_list,
)
from arc_editor.validation.values import ErrorType, FilePath, Invalid, Validator, child


def expect(check: Validator, value: Any, path: FilePath, field: str, error: ErrorType) -> Any:
    """``check(value, field)``, with :class:`Invalid` re-raised as ``error`` naming ``path``."""
    try:
        return check(value, field)
    except Invalid as exc:
        raise error(path, exc.path, exc.expected) from None


def expect_key(
    mapping: Mapping[str, Any], key: str, path: FilePath, where: str, error: ErrorType
) -> Any:
    """``mapping[key]``, or ``error`` naming the missing key path ``where.key``."""
    try:
        return mapping[key]
    except KeyError:
        raise error(path, child(where, key), "missing required key") from None


def expect_dict(
    value: Any, path: FilePath, field: str, error: ErrorType, *, what: str = "an object"
) -> dict[str, Any]:
    """A JSON object (not a list, not null)."""
    return expect(object_of(what=what), value, path, field, error)


def expect_list(
    value: Any,
    path: FilePath,
    field: str,
    error: ErrorType,
    *,
    what: str = "a list",
    min_length: int = 0,
) -> list[Any]:
    """A JSON list (not a string, not an object) of at least ``min_length`` entries."""
    return expect(list_value(what=what, min_length=min_length), value, path, field, error)


def expect_str(
    value: Any,
    path: FilePath,
    field: str,
    error: ErrorType,
    *,
    what: str = "a string",
    non_empty: bool = False,
) -> str:
    """A JSON string."""
    return expect(string(what=what, non_empty=non_empty), value, path, field, error)


def expect_str_list(
    value: Any,
    path: FilePath,
    field: str,
    error: ErrorType,
    *,
    what: str = "a list of strings",
) -> list[str]:
    """A JSON list of non-empty strings (a bare string is refused, not split into letters)."""
    return expect(string_list(what=what), value, path, field, error)


def expect_number(
    value: Any,
    path: FilePath,
    field: str,
    error: ErrorType,
    *,
    finite: bool = True,
    minimum: float | None = None,
    maximum: float | None = None,
    positive: bool = False,
) -> float:
    """A JSON number as ``float`` (``true`` and ``null`` refused; NaN/inf unless not finite)."""
    check = number(finite=finite, minimum=minimum, maximum=maximum, positive=positive)
    return expect(check, value, path, field, error)


def expect_int(
    value: Any,
    path: FilePath,
    field: str,
    error: ErrorType,
    *,
    minimum: int | None = None,
    maximum: int | None = None,
) -> int:
    """A JSON integer (not ``1.0``, not ``true``) within the inclusive bounds given."""
    return expect(integer(minimum=minimum, maximum=maximum), value, path, field, error)


def expect_bool(value: Any, path: FilePath, field: str, error: ErrorType) -> bool:
    """``true`` or ``false`` (not 0/1, not ``"no"``)."""
    return expect(boolean(), value, path, field, error)


def expect_column(
    frames: Mapping[str, Any], key: str, n: int | None, path: FilePath, error: ErrorType
) -> list[Any]:
    """Column ``frames.<key>`` of a columnar file: a list with one entry per frame (``n``
    entries when the frame count is known), or ``error`` naming the key path."""
    column = expect_list(
        expect_key(frames, key, path, "frames", error),
        path,
        f"frames.{key}",
        error,
        what="a list with one entry per frame",
    )
    if n is not None and len(column) != n:
        raise error(path, f"frames.{key}", f"{n} entries, one per time stamp (got {len(column)})")
    return column
