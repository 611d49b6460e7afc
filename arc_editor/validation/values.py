"""The vocabulary of validation: validators' types, :class:`Invalid`, and how a bad value is
described in an error message (JSON words, short renderings)."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

from arc_editor.errors import InputFileError

Validator = Callable[[Any, str], Any]
"""``check(value, key_path) -> cleaned value``; raises :class:`Invalid`."""

FieldOf = Callable[[int], str]
"""Maps an entry index to the key path of that entry (``lambda i: f"frames[{i}].q"``)."""

ErrorType = type[InputFileError]
FilePath = str | Path | None


class Invalid(Exception):  # noqa: N818 - an outcome of validation, re-raised as a named error
    """A value does not fit its layout: ``path`` is the key path, ``expected`` the fix."""

    def __init__(self, path: str, expected: str) -> None:
        super().__init__(f"{path}: {expected}")
        self.path = path
        self.expected = expected


def child(path: str, key: str | int) -> str:
    """The key path of ``key`` inside ``path`` (``obstacles`` + 2 → ``obstacles[2]``)."""
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path else key


def json_kind(value: Any) -> str:
    """A JSON type name for error messages (people read JSON, not Python)."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, int | float):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, list | tuple):
        return "a list"
    if isinstance(value, dict):
        return "an object"
    return type(value).__name__


def shown(value: Any) -> str:
    """A short rendering of a bad value: short lists, strings and numbers as written, the rest
    by JSON type."""
    if isinstance(value, list | tuple) and len(value) <= 8:
        text = str(list(value))
        return text if len(text) <= 80 else json_kind(value)
    if isinstance(value, str) and len(value) <= 40:
        return repr(value)
    if is_number(value):
        if isinstance(value, int) and not is_finite_number(value):
            return "an integer too large for a float"
        text = repr(value)
        return text if len(text) <= 40 else json_kind(value)
    return json_kind(value)


def describe(value: Any, limit: int = 60) -> str:
    """A short ``repr`` of a bad value for an error message (cut at ``limit`` characters)."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def is_number(value: Any) -> bool:
    """JSON numbers only: ``bool`` is an ``int`` subclass in Python but not a number here."""
    return isinstance(value, int | float) and not isinstance(value, bool)


def is_finite_number(value: Any) -> bool:
    """A JSON number that is a finite float (``1e400`` → inf and 400-digit integers are not)."""
    if not is_number(value):
        return False
    try:
        return math.isfinite(value)
    except OverflowError:  # an int beyond the float range
        return False
