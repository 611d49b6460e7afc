"""Validators that compose: numbers, strings, vectors, lists, mappings and records (a file's
layout is one tree of them)."""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from arc_editor.validation.values import (
    Invalid,
    Validator,
    child,
    describe,
    is_finite_number,
    is_number,
    json_kind,
    shown,
)


def number(
    *,
    positive: bool = False,
    finite: bool = True,
    minimum: float | None = None,
    maximum: float | None = None,
    unit: str = "",
) -> Validator:
    """A number (JSON ints accepted, booleans not) → ``float``.

    ``finite`` refuses NaN and infinities (and integers beyond the float range); ``positive``
    requires > 0; ``minimum`` / ``maximum`` are inclusive bounds.
    """
    if positive:
        expected = "a positive number"
    elif minimum is None and maximum is None:
        expected = "a finite number" if finite else "a number"
    else:
        expected = in_range("a number", minimum, maximum)
    if unit:
        expected += f" ({unit})"

    def check(value: Any, path: str) -> float:
        if not is_number(value) or (finite and not is_finite_number(value)):
            raise Invalid(path, f"expected {expected}, got {shown(value)}")
        result = float(value) if is_finite_number(value) else _float_or_nan(value)
        if (
            (positive and not result > 0)
            or (minimum is not None and not result >= minimum)
            or (maximum is not None and not result <= maximum)
        ):
            raise Invalid(path, f"expected {expected}, got {value}")
        return result

    return check


def _float_or_nan(value: int | float) -> float:
    try:
        return float(value)
    except OverflowError:
        return math.inf if value > 0 else -math.inf


def in_range(
    what: str, low: float | None, high: float | None, *, exclusive_low: bool = False
) -> str:
    """How a bounded value is described in every error: ``an integer from 1 to 65535``,
    ``a number ≥ 0.0001``, ``a number > 0``."""
    if low is not None and high is not None and not exclusive_low:
        return f"{what} from {low:g} to {high:g}"
    if low is not None and high is not None:
        return f"{what} in ({low:g}, {high:g}]"
    if low is not None:
        return f"{what} {'>' if exclusive_low else '≥'} {low:g}"
    if high is not None:
        return f"{what} ≤ {high:g}"
    return what


def integer(*, minimum: int | None = None, maximum: int | None = None) -> Validator:
    """A JSON integer (``1``, not ``1.0`` or ``true``), within the inclusive bounds given."""
    expected = in_range("an integer", minimum, maximum)

    def check(value: Any, path: str) -> int:
        if not isinstance(value, int) or isinstance(value, bool):
            raise Invalid(path, f"expected {expected}, got {shown(value)}")
        if (minimum is not None and value < minimum) or (maximum is not None and value > maximum):
            got = str(value) if abs(value) < 10**30 else "an integer of that size"
            raise Invalid(path, f"expected {expected}, got {got}")
        return value

    return check


def string(
    *, pattern: str | None = None, what: str = "a non-empty string", non_empty: bool = False
) -> Validator:
    """A string; ``pattern`` (a regular expression) must match all of it."""
    compiled = re.compile(pattern) if pattern else None

    def check(value: Any, path: str) -> str:
        if not isinstance(value, str):
            raise Invalid(path, f"expected {what}, got {json_kind(value)}")
        if (compiled is not None and not compiled.fullmatch(value)) or (non_empty and not value):
            raise Invalid(path, f"expected {what}, got {describe(value)}")
        return value

    return check


def boolean() -> Validator:
    """``true`` or ``false`` (not 0/1, not ``"no"``: a typo should not toggle anything)."""

    def check(value: Any, path: str) -> bool:
        if not isinstance(value, bool):
            raise Invalid(path, f"expected true or false, got {shown(value)}")
        return value

    return check


def one_of(choices: Iterable[str]) -> Validator:
    """One string of a closed set (shape, kind, template)."""
    allowed = tuple(choices)
    listed = ", ".join(repr(c) for c in allowed)

    def check(value: Any, path: str) -> str:
        if not isinstance(value, str) or value not in allowed:
            got = describe(value) if isinstance(value, str) else json_kind(value)
            raise Invalid(path, f"expected one of {listed}, got {got}")
        return value

    return check


def vector(lengths: int | tuple[int, ...], *, positive: bool = False, what: str = "") -> Validator:
    """A list of ``lengths`` numbers → tuple of floats; ``positive`` requires every entry > 0."""
    allowed = (lengths,) if isinstance(lengths, int) else lengths
    count = " or ".join(str(n) for n in allowed)
    expected = f"a list of {count} {'positive ' if positive else ''}numbers"
    if what:
        expected += f" ({what})"

    def check(value: Any, path: str) -> tuple[float, ...]:
        if not isinstance(value, list | tuple) or len(value) not in allowed:
            got = f"{len(value)} values" if isinstance(value, list | tuple) else json_kind(value)
            raise Invalid(path, f"expected {expected}, got {got}")
        for item in value:
            if not is_finite_number(item) or (positive and item <= 0):
                raise Invalid(path, f"expected {expected}, got {shown(value)}")
        return tuple(float(item) for item in value)

    return check


def numbers(*, what: str = "") -> Validator:
    """A list of finite numbers of any length → tuple of floats (length checked by the caller)."""
    expected = "a list of numbers" + (f" ({what})" if what else "")

    def check(value: Any, path: str) -> tuple[float, ...]:
        if not isinstance(value, list | tuple) or not all(is_finite_number(v) for v in value):
            raise Invalid(path, f"expected {expected}, got {shown(value)}")
        return tuple(float(item) for item in value)

    return check


def _entries(count: int) -> str:
    return f"{count} entry" if count == 1 else f"{count} entries"


def list_of(item: Validator, *, min_length: int = 0, what: str = "a list") -> Validator:
    """A JSON list whose every entry passes ``item`` → tuple; at least ``min_length`` entries."""

    def check(value: Any, path: str) -> tuple[Any, ...]:
        if not isinstance(value, list | tuple):
            raise Invalid(path, f"expected {what}, got {json_kind(value)}")
        if len(value) < min_length:
            raise Invalid(
                path, f"expected {what} of at least {_entries(min_length)}, got {len(value)}"
            )
        return tuple(item(entry, child(path, index)) for index, entry in enumerate(value))

    return check


def mapping_of(item: Validator, *, key: Validator | None = None) -> Validator:
    """A JSON object of arbitrary keys (checked by ``key``) whose values pass ``item``."""

    def check(value: Any, path: str) -> dict[str, Any]:
        if not isinstance(value, dict):
            raise Invalid(path, f"expected an object, got {json_kind(value)}")
        out = {}
        for entry_key, entry in value.items():
            entry_path = child(path, entry_key)
            if key is not None:
                key(entry_key, entry_path)
            out[entry_key] = item(entry, entry_path)
        return out

    return check


_REQUIRED = object()


@dataclass(frozen=True)
class Key:
    """One key of a :func:`record`: its validator and, if optional, its default."""

    check: Validator
    default: Any = _REQUIRED

    @property
    def required(self) -> bool:
        """Whether the key must be present."""
        return self.default is _REQUIRED


def record(
    keys: Mapping[str, Key], *, what: str = "an object", allow_unknown: bool = False
) -> Validator:
    """A JSON object with exactly ``keys``: unknown keys and missing required keys are errors.

    Returns a dict with every key, defaults filled in. Unknown keys are rejected (not ignored)
    because a misspelt ``"enabeld": false`` would otherwise silently keep an obstacle enabled;
    ``allow_unknown`` keeps them out of the result instead (for files another component extends).
    """
    known = ", ".join(keys)

    def check(value: Any, path: str) -> dict[str, Any]:
        if not isinstance(value, dict):
            raise Invalid(path, f"expected {what}, got {json_kind(value)}")
        if not allow_unknown:
            for entry_key in value:
                if entry_key not in keys:
                    raise Invalid(child(path, entry_key), f"unknown key; known keys here: {known}")
        out = {}
        for entry_key, spec in keys.items():
            if entry_key in value:
                out[entry_key] = spec.check(value[entry_key], child(path, entry_key))
            elif spec.required:
                raise Invalid(child(path, entry_key), "missing required key")
            else:
                out[entry_key] = spec.default
        return out

    return check


def optional(check: Validator) -> Validator:
    """``null`` or a value passing ``check``."""

    def wrapped(value: Any, path: str) -> Any:
        return None if value is None else check(value, path)

    return wrapped


def string_list(*, what: str = "a list of strings", non_empty: bool = True) -> Validator:
    """A JSON list of strings → list (``"ab"`` is refused, not read as ``["a", "b"]``)."""

    def check(value: Any, path: str) -> list[str]:
        if not isinstance(value, list | tuple):
            raise Invalid(path, f"expected {what}, got {shown(value)}")
        for index, entry in enumerate(value):
            if not isinstance(entry, str) or (non_empty and not entry):
                raise Invalid(child(path, index), f"expected {what}, got {shown(entry)}")
        return list(value)

    return check


def object_of(*, what: str = "an object") -> Validator:
    """Any JSON object (its keys checked elsewhere) → the dict itself."""

    def check(value: Any, path: str) -> dict[str, Any]:
        if not isinstance(value, dict):
            raise Invalid(path, f"expected {what}, got {json_kind(value)}")
        return value

    return check


def list_value(*, what: str = "a list", min_length: int = 0) -> Validator:
    """Any JSON list (its entries checked elsewhere) → the list itself."""

    def check(value: Any, path: str) -> list[Any]:
        if not isinstance(value, list):
            raise Invalid(path, f"expected {what}, got {json_kind(value)}")
        if len(value) < min_length:
            raise Invalid(
                path, f"expected {what} of at least {_entries(min_length)}, got {len(value)}"
            )
        return value

    return check
