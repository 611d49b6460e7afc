"""The shared validators and the bounded JSON reader, on their own (the readers' use of them is
covered by the corpus in ``test_bad_inputs.py``)."""

from __future__ import annotations

import gzip
import json
from pathlib import Path

import numpy as np
import pytest

from arc_editor import fileio
from arc_editor.errors import InputFileError
from arc_editor.validation import (
    Invalid,
    bool_array,
    check_array,
    expect_bool,
    expect_dict,
    expect_int,
    expect_list,
    expect_number,
    expect_str_list,
    integer_array,
    is_finite_number,
    number,
    number_array,
)

FILE = Path("file.json")


def error_of(call, *args, **kwargs) -> InputFileError:
    with pytest.raises(InputFileError) as caught:
        call(*args, **kwargs)
    assert caught.value.path == FILE
    return caught.value


def test_json_numbers_are_not_booleans_nulls_or_overflowing_integers() -> None:
    assert is_finite_number(1) and is_finite_number(2.5) and is_finite_number(10**300)
    for value in (True, False, None, "1", 10**400, float("nan"), float("inf"), [1]):
        assert not is_finite_number(value)
        assert error_of(expect_number, value, FILE, "a.b", InputFileError).field == "a.b"
    assert expect_number(float("inf"), FILE, "x", InputFileError, finite=False) == float("inf")
    assert expect_number(3, FILE, "x", InputFileError, minimum=0, maximum=3) == 3.0
    assert "from 0 to 1" in str(
        error_of(expect_number, 2, FILE, "x", InputFileError, maximum=1, minimum=0)
    )
    with pytest.raises(Invalid, match="positive"):
        number(positive=True)(0, "k")


def test_integers_lists_objects_booleans() -> None:
    assert expect_int(5, FILE, "n", InputFileError, minimum=0) == 5
    for value in (True, 5.0, "5", None):
        error_of(expect_int, value, FILE, "n", InputFileError)
    assert "≥ 0" in str(error_of(expect_int, -1, FILE, "n", InputFileError, minimum=0))
    assert expect_list([1], FILE, "l", InputFileError) == [1]
    for value in ("abc", {"a": 1}, None, (1,)):
        error_of(expect_list, value, FILE, "l", InputFileError)
    assert expect_dict({}, FILE, "d", InputFileError) == {}
    error_of(expect_dict, [], FILE, "d", InputFileError)
    assert expect_bool(False, FILE, "b", InputFileError) is False
    for value in (0, 1, "no", None):
        error_of(expect_bool, value, FILE, "b", InputFileError)


def test_a_string_is_not_a_list_of_ids() -> None:
    assert expect_str_list(["6", "upright"], FILE, "ids", InputFileError) == ["6", "upright"]
    assert error_of(expect_str_list, "upright", FILE, "ids", InputFileError).field == "ids"
    assert error_of(expect_str_list, ["a", 6], FILE, "ids", InputFileError).field == "ids[1]"
    assert error_of(expect_str_list, [""], FILE, "ids", InputFileError).field == "ids[0]"


def test_number_array_fast_path_and_the_entry_at_fault() -> None:
    rows = [[0.5, 1, 2.0], [3, 4, 5]]
    array = number_array(rows, FILE, "q", InputFileError, width=3)
    assert array.dtype == np.float64 and array.tolist() == [[0.5, 1.0, 2.0], [3.0, 4.0, 5.0]]
    # numpy would read each of these as numbers without a word
    for bad, field in (
        ([[0.5, True, 2.0], [3, 4, 5]], "q[0]"),
        ([[0.5, 1, 2.0], [3, 4, float("nan")]], "q[1]"),
        ([[0.5, 1, 2.0], [3, 4]], "q[1]"),
        ([[0.5, 1, 2.0], "345"], "q[1]"),
        ([[10**400, 1, 2.0], [3, 4, 5]], "q[0]"),
    ):
        assert error_of(number_array, bad, FILE, "q", InputFileError, width=3).field == field
    assert number_array([], FILE, "q", InputFileError, width=7).shape == (0, 7)
    assert error_of(number_array, [1.0, False], FILE, "t", InputFileError).field == "t[1]"
    assert error_of(number_array, "abc", FILE, "t", InputFileError).field == "t"
    field = error_of(number_array, [1.0, None], FILE, lambda i: f"frames[{i}].x", InputFileError)
    assert field.field == "frames[1].x"


def test_integer_and_bool_arrays() -> None:
    assert integer_array([0, 1, 1], FILE, "s", InputFileError, maximum=1).tolist() == [0, 1, 1]
    for bad, field in (([0, True], "s[1]"), ([0, 1.0], "s[1]"), ([0, 2], "s[1]"), ([-1], "s[0]")):
        error = error_of(integer_array, bad, FILE, "s", InputFileError, minimum=0, maximum=1)
        assert error.field == field
    assert error_of(integer_array, [2**70], FILE, "s", InputFileError).field == "s"
    assert bool_array([True, False], FILE, "h", InputFileError).tolist() == [True, False]
    assert error_of(bool_array, "no", FILE, "h", InputFileError).field == "h"
    assert error_of(bool_array, [True, 0], FILE, "h", InputFileError).field == "h[1]"


def test_check_array() -> None:
    ints = check_array(
        np.arange(3, dtype=np.int32), FILE, "a", InputFileError, shape=(3,), kinds="iu"
    )
    assert ints.dtype == np.int64
    floats = check_array(np.zeros((2, 7), np.float32), FILE, "b", InputFileError, shape=(None, 7))
    assert floats.dtype == np.float64
    for array, kinds in (
        (np.zeros((2, 6)), "f"),
        (np.zeros(3), "iu"),
        (np.array([1 + 2j]), "f"),
        (np.array([np.nan]), "f"),
        (np.zeros(2, dtype=[("x", "f8")]), "f"),
    ):
        shape = (None, 7) if array.ndim == 2 else (None,)
        error_of(check_array, array, FILE, "c", InputFileError, shape=shape, kinds=kinds)


def test_json_depth_ignores_brackets_in_strings() -> None:
    assert fileio.json_depth(b'{"a": "[[[[[[[[", "b": "\\"[[[["}') == 1
    assert fileio.json_depth(b"[[[]], [[[]]]]") == 4
    assert fileio.json_depth("") == 0
    nested = json.dumps({"text": "{" * 1000, "list": [[["x"]]]})
    assert fileio.parse_json(nested, FILE)["list"] == [[["x"]]]


def test_gunzip_joins_members_and_refuses_what_gzip_refuses() -> None:
    joined = gzip.compress(b'{"a": ', mtime=0) + gzip.compress(b"1}", mtime=0)
    assert fileio.gunzip(joined, FILE) == b'{"a": 1}'
    assert fileio.gunzip(gzip.compress(b"[]", mtime=0) + b"\x00" * 8, FILE) == b"[]"
    data = gzip.compress(b"x" * 1000, mtime=0)
    assert fileio.gunzip(data, FILE, max_bytes=1000) == b"x" * 1000
    with pytest.raises(InputFileError, match="more than"):
        fileio.gunzip(data, FILE, max_bytes=999)


def test_read_json_caps_are_keywords(tmp_path: Path) -> None:
    path = tmp_path / "a.json"
    path.write_text("[[[1]]]")
    assert fileio.read_json(path) == [[[1]]]
    with pytest.raises(InputFileError, match="3 levels deep"):
        fileio.read_json(path, max_depth=2)
    with pytest.raises(InputFileError, match="too large"):
        fileio.read_json(path, max_bytes=3)
