"""Vectorised checks for long numeric columns and arrays read from NPZ files."""

from __future__ import annotations

from collections.abc import Sequence
from itertools import chain
from typing import Any

import numpy as np
from numpy.typing import NDArray

from arc_editor.validation.expect import expect
from arc_editor.validation.validators import boolean, integer
from arc_editor.validation.values import ErrorType, FieldOf, FilePath, describe, is_finite_number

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
