"""Validation helpers shared by the demonstration readers.

Every check raises :class:`DemonstrationError` naming the file and the frame (``frames[12].q``),
so a user can find the bad value without a debugger. The numeric columns go through the shared
:func:`arc_editor.validation.number_array` (vectorised happy path; booleans, ``null``, huge
integers and NaN refused); what is left here is specific to demonstrations.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from arc_editor.errors import DemonstrationError
from arc_editor.geometry import is_unit_norm
from arc_editor.validation import FieldOf, describe, is_number, number_array

__all__ = [
    "FieldOf",
    "check_times",
    "check_unit_quaternions",
    "constraint_ids",
    "demo_name",
    "describe",
    "is_number",
    "number_column",
    "vector_column",
]


def number_column(values: Sequence[Any], path: Path, field_of: FieldOf) -> NDArray[np.float64]:
    """``values`` as a float (N,) array; every entry must be a finite JSON number."""
    return number_array(values, path, field_of, DemonstrationError)


def vector_column(
    rows: Sequence[Any], width: int, path: Path, field_of: FieldOf, what: str = "numbers"
) -> NDArray[np.float64]:
    """``rows`` as a float (N, width) array; each row a list of ``width`` finite numbers."""
    return number_array(rows, path, field_of, DemonstrationError, width=width, what=what)


def check_unit_quaternions(quats: NDArray[np.float64], path: Path, field_of: FieldOf) -> None:
    """Reject quaternions that are not unit length (a corrupt recording, not a rounding error:
    the real data is unit within 1e-15)."""
    with np.errstate(over="ignore"):  # 1e300 components: an inf norm, refused below
        norms = np.linalg.norm(quats, axis=1)
    bad = np.flatnonzero(~is_unit_norm(norms))
    if bad.size:
        index = int(bad[0])
        raise DemonstrationError(
            path, field_of(index), f"a unit quaternion (got norm {norms[index]:.6g})"
        )


def check_times(times: NDArray[np.float64], path: Path, field_of: FieldOf) -> None:
    """Time may repeat (the 2D recordings repeat ~37 % of their stamps) but never go backwards."""
    backwards = np.flatnonzero(np.diff(times) < 0)
    if backwards.size:
        index = int(backwards[0]) + 1
        raise DemonstrationError(
            path,
            field_of(index),
            f"a time stamp not before the previous frame's ({float(times[index - 1])!r} s), "
            f"got {float(times[index])!r} s",
        )


def constraint_ids(
    value: Any, path: Path, field: str, cache: dict[tuple[Any, ...], frozenset[str]]
) -> frozenset[str]:
    """A list of constraint ids (ints or strings) as a frozenset of strings.

    ``cache`` maps the raw id tuple to its set: a demonstration has only a handful of distinct
    sets, so the frames share a few frozensets instead of building a thousand.
    """
    if not isinstance(value, list):
        raise DemonstrationError(path, field, f"a list of constraint ids (got {describe(value)})")
    # Types are checked before the cache lookup: 1 == 1.0 == True as dict keys.
    for item in value:
        kind = type(item)
        if not (kind is int or (kind is str and item)):
            raise DemonstrationError(
                path,
                field,
                f"a list of constraint ids, integers or strings (got {describe(value)})",
            )
    key = tuple(value)
    ids = cache.get(key)
    if ids is None:
        ids = cache[key] = frozenset(str(item) for item in value)
    return ids


def demo_name(path: Path) -> str:
    """The file name without ``.json`` / ``.json.gz``: ``raw_demonstration10``."""
    name = path.name
    for suffix in (".gz", ".json"):
        name = name.removesuffix(suffix)
    return name
