"""Checks and small helpers shared by the constraint base class, the gizmo maths and templates.

Validation (:func:`fail` and the ``check_*`` functions) turns in-memory values into a
template's normalised parameters or a :class:`~arc_editor.errors.ConstraintError` naming the
field; axes are ``"x"``, ``"y"``, ``"z"`` or a unit 3-vector (:func:`axis_vector`). Nothing here
imports another :mod:`arc_editor.constraints` module, so both
:mod:`~arc_editor.constraints.base` and :mod:`~arc_editor.constraints.gizmo` can use it.
"""

from __future__ import annotations

import math
import re
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arc_editor.errors import ConstraintError
from arc_editor.geometry import UNIT_NORM_TOLERANCE, is_unit_norm
from arc_editor.validation import describe, is_finite_number

ID_PATTERN = re.compile(r"[A-Za-z0-9_]+")
"""Constraint ids: letters, digits, underscores (all-digit ids such as cairo-lfd's ``"1"`` too)."""

RESERVED_IDS = frozenset({"and", "or", "not"})
AXIS_NAMES: dict[str, tuple[float, float, float]] = {
    "x": (1.0, 0.0, 0.0),
    "y": (0.0, 1.0, 0.0),
    "z": (0.0, 0.0, 1.0),
}

Axis = str | tuple[float, float, float]


# --------------------------------------------------------------------------- validation helpers


def fail(field: str, expected: str) -> ConstraintError:
    """A :class:`ConstraintError` about ``field`` of in-memory data (no file yet)."""
    return ConstraintError(None, field, expected)


def check_id(value: Any, field: str = "id") -> str:
    if not isinstance(value, str) or not ID_PATTERN.fullmatch(value) or value in RESERVED_IDS:
        raise fail(
            field,
            "an identifier of letters, digits and underscores, not and/or/not "
            f"(got {describe(value)})",
        )
    return value


def check_number(value: Any, field: str) -> float:
    """A finite JSON number (``true``, ``null``, ``"1"``, NaN, ``1e400`` and integers beyond the
    float range are refused)."""
    if not is_finite_number(value):
        raise fail(field, f"a finite number (got {describe(value)})")
    return float(value)


def check_positive(value: Any, field: str, unit: str) -> float:
    number = check_number(value, field)
    if number <= 0.0:
        raise fail(field, f"a number > 0 {unit} (got {number})")
    return number


def check_angle_deg(value: Any, field: str) -> float:
    number = check_number(value, field)
    if not 0.0 < number < 180.0:
        raise fail(field, f"an angle in degrees strictly between 0 and 180 (got {number})")
    return number


def check_vector(value: Any, size: int, field: str) -> tuple[float, ...]:
    if not isinstance(value, list | tuple | np.ndarray):
        raise fail(field, f"a list of {size} numbers (got {describe(value)})")
    if isinstance(value, np.ndarray) and value.ndim != 1:
        raise fail(field, f"a list of {size} numbers (got an array of shape {value.shape})")
    if len(value) != size:
        raise fail(field, f"a list of {size} numbers (got {len(value)} values)")
    return tuple(check_number(item, f"{field}[{index}]") for index, item in enumerate(value))


def check_unit(value: Any, size: int, field: str, what: str) -> tuple[float, ...]:
    vector = check_vector(value, size, field)
    norm = math.sqrt(sum(item * item for item in vector))
    if not is_unit_norm(norm):
        raise fail(field, f"a unit {what} (norm 1 ± {UNIT_NORM_TOLERANCE}, got norm {norm:.6g})")
    return tuple(item / norm for item in vector)


def check_axis(value: Any, field: str) -> Axis:
    """``"x"``, ``"y"``, ``"z"`` (kept as the name) or a unit 3-vector (normalised)."""
    if isinstance(value, str) or not isinstance(value, list | tuple | np.ndarray):
        if not isinstance(value, str) or value not in AXIS_NAMES:
            raise fail(field, f'"x", "y", "z" or a unit vector [x, y, z] (got {describe(value)})')
        return value
    return check_unit(value, 3, field, "vector")  # type: ignore[return-value]


def check_choice(value: Any, choices: tuple[str, ...], field: str) -> str:
    if not isinstance(value, str) or value not in choices:
        raise fail(field, f"one of {', '.join(repr(c) for c in choices)} (got {describe(value)})")
    return str(value)


def axis_vector(axis: Axis) -> NDArray[np.float64]:
    return np.array(AXIS_NAMES[axis] if isinstance(axis, str) else axis, dtype=float)


def jsonable(value: Any) -> Any:
    if isinstance(value, tuple | list):
        return [jsonable(item) for item in value]
    return value


def as_poses(
    positions: ArrayLike, quaternions_wxyz: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Validate shapes: positions (N, 3) and quaternions (N, 4) → positions, unit quaternions."""
    p = np.asarray(positions, dtype=float)
    quats = np.asarray(quaternions_wxyz, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"positions must have shape (N, 3), got {p.shape}")
    if quats.shape != (p.shape[0], 4):
        raise ValueError(f"quaternions_wxyz must have shape ({p.shape[0]}, 4), got {quats.shape}")
    norms = np.linalg.norm(quats, axis=1, keepdims=True)
    if np.any(norms == 0.0) or not np.all(np.isfinite(quats)):
        raise ValueError("quaternions_wxyz must be finite and non-zero")
    return p, quats / norms
