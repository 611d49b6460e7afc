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

from arc_editor.validation.arrays import (
    bool_array,
    check_array,
    integer_array,
    number_array,
)
from arc_editor.validation.expect import (
    expect,
    expect_bool,
    expect_column,
    expect_dict,
    expect_int,
    expect_key,
    expect_list,
    expect_number,
    expect_str,
    expect_str_list,
)
from arc_editor.validation.validators import (
    Key,
    boolean,
    in_range,
    integer,
    list_of,
    mapping_of,
    number,
    numbers,
    object_of,
    one_of,
    optional,
    record,
    string,
    string_list,
    vector,
)
from arc_editor.validation.values import (
    ErrorType,
    FieldOf,
    FilePath,
    Invalid,
    Validator,
    child,
    describe,
    is_finite_number,
    is_number,
    json_kind,
    shown,
)

__all__ = [
    "ErrorType",
    "FieldOf",
    "FilePath",
    "Invalid",
    "Key",
    "Validator",
    "bool_array",
    "boolean",
    "check_array",
    "child",
    "describe",
    "expect",
    "expect_bool",
    "expect_column",
    "expect_dict",
    "expect_int",
    "expect_key",
    "expect_list",
    "expect_number",
    "expect_str",
    "expect_str_list",
    "in_range",
    "integer",
    "integer_array",
    "is_finite_number",
    "is_number",
    "json_kind",
    "list_of",
    "mapping_of",
    "number",
    "number_array",
    "numbers",
    "object_of",
    "one_of",
    "optional",
    "record",
    "shown",
    "string",
    "string_list",
    "vector",
]
