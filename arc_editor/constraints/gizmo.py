"""What the editor's transform gizmo and sliders need from a constraint, and the shared maths.

Each template maps its parameters to one gizmo pose and back
(:meth:`~arc_editor.constraints.base.Constraint.gizmo_pose` /
:meth:`~arc_editor.constraints.base.Constraint.with_gizmo_pose`), so the GUI, the holograms and
the files agree on one geometry. Axes are shown as the gizmo's local :math:`+z`, turned onto
a unit axis :math:`n` by the shortest arc :func:`arc_editor.geometry.quaternion_z_to`.

Gizmo edits must not churn files: a value the gizmo reproduces within a tolerance (1e-6 for axis
directions, :data:`KEEP_TOLERANCE` for lengths and quaternions) keeps its old, exactly typed form.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arc_editor.constraints._checks import AXIS_NAMES, Axis, axis_vector, fail
from arc_editor.geometry import quat_to_matrix

AXIS_KEEP_TOLERANCE = 1e-6
"""A gizmo axis this close (max-norm) to the current or a named axis is stored as that axis."""
KEEP_TOLERANCE = 1e-9
"""A gizmo length (m) or quaternion component this close to the current one keeps it."""
MIN_QUATERNION_NORM = 1e-6
"""Quaternions shorter than this have no meaningful direction and are rejected."""


class Slider(NamedTuple):
    """One numeric parameter a person tunes with a GUI slider (``unit`` is for the label)."""

    param: str
    label: str
    min: float
    max: float
    step: float
    value: float
    unit: str


def slider(
    param: str, label: str, low: float, high: float, step: float, value: float, unit: str
) -> Slider:
    """A slider whose range also covers ``value``, so a valid file value is never out of range."""
    return Slider(param, label, min(low, value), max(high, value), step, value, unit)


def clamp_slider(sliders: list[Slider], param: str, value: Any) -> float:
    """``value`` clamped into the range of the slider for ``param``.

    Raises:
        ConstraintError: ``params.<param>`` is not a slider of this constraint, or ``value`` is
            not a finite number.
    """
    for item in sliders:
        if item.param == param:
            break
    else:
        names = ", ".join(s.param for s in sliders) or "none"
        raise fail(f"params.{param}", f"a slider parameter ({names})")
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
        raise fail(f"params.{param}", f"a finite number (got {value!r})")
    number = float(value)
    if not math.isfinite(number):
        raise fail(f"params.{param}", f"a finite number (got {number})")
    return min(max(number, item.min), item.max)


def check_gizmo_pose(
    position: ArrayLike, quaternion_wxyz: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """A finite position (3,) and a unit quaternion (4,) from a gizmo, or a ConstraintError.

    The GUI catches the error and ignores the degenerate pose with a warning.
    """
    p = np.asarray(position, dtype=float)
    q = np.asarray(quaternion_wxyz, dtype=float)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise fail("gizmo.position", f"3 finite numbers (got {p.tolist()})")
    if q.shape != (4,) or not np.all(np.isfinite(q)):
        raise fail("gizmo.quaternion_wxyz", f"4 finite numbers (got {q.tolist()})")
    norm = float(np.linalg.norm(q))
    if norm < MIN_QUATERNION_NORM:
        raise fail(
            "gizmo.quaternion_wxyz",
            f"a non-degenerate quaternion (norm ≥ {MIN_QUATERNION_NORM}, got {norm:.3g})",
        )
    return p, q / norm


def gizmo_z_axis(quaternion_wxyz: NDArray[np.float64]) -> NDArray[np.float64]:
    """:math:`R\\hat z`, the direction a gizmo's local +z points to."""
    return quat_to_matrix(quaternion_wxyz)[:, 2]


def keep_axis(current: Axis, new: NDArray[np.float64]) -> Axis:
    """``current`` if ``new`` reproduces it, else a named axis it matches, else the vector."""
    if np.max(np.abs(axis_vector(current) - new)) <= AXIS_KEEP_TOLERANCE:
        return current
    for name, vector in AXIS_NAMES.items():
        if np.max(np.abs(np.asarray(vector) - new)) <= AXIS_KEEP_TOLERANCE:
            return name
    unit = new / np.linalg.norm(new)
    return (float(unit[0]), float(unit[1]), float(unit[2]))


def keep_number(current: float, new: float) -> float:
    """``current`` if ``new`` is within :data:`KEEP_TOLERANCE` of it (float noise), else ``new``."""
    return current if abs(new - current) <= KEEP_TOLERANCE else float(new)


def keep_vector(current: tuple[float, ...], new: NDArray[np.float64]) -> tuple[float, ...]:
    return tuple(keep_number(c, float(n)) for c, n in zip(current, new, strict=True))


def keep_quaternion(
    current: tuple[float, float, float, float], new: NDArray[np.float64]
) -> tuple[float, float, float, float]:
    """``current`` if ``new`` is the same rotation (q or −q) within tolerance, else ``new``."""
    old = np.asarray(current)
    if min(np.max(np.abs(old - new)), np.max(np.abs(old + new))) <= KEEP_TOLERANCE:
        return current
    return (float(new[0]), float(new[1]), float(new[2]), float(new[3]))
