"""Typed access to parsed JSON, shared by every reader of the project.

One dialect, generalised from the scene schema: a *validator* takes ``(value, key_path)``,
returns the cleaned value (floats for numbers, tuples for lists) and raises :class:`Invalid`
naming the key path and what would have been accepted. Validators compose (:func:`record`,
:func:`list_of`, :func:`mapping_of`, :func:`optional`) — the scene layout is one tree of them —
and :func:`expect` runs one and re-raises :class:`Invalid` as the reader's own
:class:`~arc_editor.errors.InputFileError` subclass naming the file. The ``expect_*`` helpers
are :func:`expect` of one validator, for readers written as code rather than as a layout;
:func:`number_array` is the vectorised form for long numeric columns (one numpy conversion on
the happy path) and :func:`check_array` the check of an array read from an NPZ.

Why the care: JSON has one number type, but Python reads ``true`` as ``1`` (``bool`` is an
``int``), ``1e400`` as ``inf`` and a 400-digit integer as an ``int`` no float can hold, and
numpy turns ``[0.5, true]`` into ``[0.5, 1.0]`` without a word. A string is iterable, so
``"upright"`` would pass for a list of seven one-letter ids.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from itertools import chain
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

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


# --------------------------------------------------------------------------- describing values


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


# --------------------------------------------------------------------------- validators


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


# --------------------------------------------------------------------------- named errors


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


# --------------------------------------------------------------------------- arrays

_NUMBER_TYPES = frozenset({int, float})


def _field_of(field: str | FieldOf) -> FieldOf:
    if isinstance(field, str):
        return lambda index: f"{field}[{index}]"
    return field


def number_array(
    values: Any,
    path: FilePath,
    field: str | FieldOf,
    error: ErrorType,
    *,
    width: int | None = None,
    what: str = "numbers",
) -> NDArray[np.float64]:
    """``values`` as a float array, (N,) or (N, ``width``), every entry a finite JSON number.

    ``field`` is the column's key path (entries are ``field[i]``) or a function giving each
    entry's. One numpy conversion on the happy path; a per-entry search only to name the bad one.
    """
    field_of = _field_of(field)
    if not isinstance(values, list | tuple):
        column = field if isinstance(field, str) else ""
        raise error(path, column, f"a list with one entry per row (got {describe(values)})")
    n = len(values)
    expected = "a finite number" if width is None else f"a list of {width} finite {what}"
    shape = (n,) if width is None else (n, width)
    try:
        array = np.asarray(values)
    except (TypeError, ValueError, OverflowError):  # ragged rows
        array = None
    fast = array is not None and array.shape == shape and array.dtype.kind in "iuf"
    if fast:  # numpy reads [0.5, true] as [0.5, 1.0]: only ints and floats may pass
        entries = values if width is None else chain.from_iterable(values)
        fast = set(map(type, entries)) <= _NUMBER_TYPES
    if not fast:
        for index, entry in enumerate(values):
            if width is None:
                if not is_finite_number(entry):
                    raise error(path, field_of(index), f"{expected} (got {describe(entry)})")
                continue
            if not isinstance(entry, list | tuple):
                raise error(path, field_of(index), f"{expected} (got {describe(entry)})")
            if len(entry) != width:
                raise error(
                    path, field_of(index), f"{expected} (got {len(entry)}: {describe(entry)})"
                )
            if not all(is_finite_number(item) for item in entry):
                raise error(path, field_of(index), f"{expected} (got {describe(entry)})")
        array = np.asarray(values, dtype=float).reshape(shape)
    assert array is not None
    array = array.astype(np.float64, copy=False)
    finite = np.isfinite(array) if width is None else np.isfinite(array).all(axis=1)
    if not finite.all():
        index = int(np.argmin(finite))
        raise error(path, field_of(index), f"{expected} (got {describe(values[index])})")
    return array


def integer_array(
    values: Any,
    path: FilePath,
    field: str | FieldOf,
    error: ErrorType,
    *,
    minimum: int | None = None,
    maximum: int | None = None,
) -> NDArray[np.int64]:
    """``values`` as an int64 (N,) array of JSON integers within the inclusive bounds given."""
    field_of = _field_of(field)
    column = field if isinstance(field, str) else ""
    if not isinstance(values, list | tuple):
        raise error(path, column, f"a list of integers (got {describe(values)})")
    check = integer(minimum=minimum, maximum=maximum)
    if set(map(type, values)) <= {int}:
        array = np.asarray(values) if values else np.zeros(0, dtype=np.int64)
        if array.dtype.kind in "iu" and (
            (minimum is None or not len(array) or array.min() >= minimum)
            and (maximum is None or not len(array) or array.max() <= maximum)
        ):
            return array.astype(np.int64, copy=False)
    for index, entry in enumerate(values):
        expect(check, entry, path, field_of(index), error)
    raise error(path, column, "integers that fit in 64 bits")


def bool_array(
    values: Any, path: FilePath, field: str | FieldOf, error: ErrorType
) -> NDArray[np.bool_]:
    """``values`` as a bool (N,) array; every entry ``true`` or ``false`` (``"no"`` is not)."""
    field_of = _field_of(field)
    if not isinstance(values, list | tuple):
        column = field if isinstance(field, str) else ""
        raise error(path, column, f"a list of true/false (got {describe(values)})")
    if not set(map(type, values)) <= {bool}:
        for index, entry in enumerate(values):
            expect(boolean(), entry, path, field_of(index), error)
    return np.array(values, dtype=bool).reshape(len(values))


def check_array(
    array: Any,
    path: FilePath,
    field: str,
    error: ErrorType,
    *,
    shape: Sequence[int | None],
    kinds: str = "f",
    finite: bool = True,
) -> NDArray[Any]:
    """An array read from a file: ``shape`` (``None`` = any length) and a dtype kind in ``kinds``
    (``"iu"`` integers, ``"f"`` floats; ``"iuf"`` accepts both as floats); finite floats.

    Returns it as int64 (integer kinds only) or float64, so later code never meets float16,
    object or structured arrays.
    """
    wanted = " × ".join("N" if n is None else str(n) for n in shape)
    kind_name = "integers" if set(kinds) <= set("iu") else "numbers"
    expected = f"an array of {wanted} {kind_name}"
    if not isinstance(array, np.ndarray):
        raise error(path, field, f"{expected} (got {type(array).__name__})")
    if array.dtype.kind not in kinds or array.dtype.fields is not None:
        raise error(path, field, f"{expected} (got dtype {array.dtype})")
    if array.ndim != len(shape) or any(
        n is not None and got != n for got, n in zip(array.shape, shape, strict=True)
    ):
        raise error(path, field, f"{expected} (got shape {array.shape})")
    if set(kinds) <= set("iu"):
        if array.dtype.kind == "u" and array.size and array.max() > np.iinfo(np.int64).max:
            raise error(path, field, f"{expected} that fit in 64 bits")
        return array.astype(np.int64, copy=False)
    result = array.astype(np.float64, copy=False)
    if finite and not np.all(np.isfinite(result)):
        raise error(path, field, f"{expected}, all finite (found NaN or infinity)")
    return result
