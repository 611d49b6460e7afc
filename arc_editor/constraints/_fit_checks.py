"""Shared checks and small maths of the templates' ``fitted`` rules (see
:mod:`~arc_editor.constraints.fit`): no package imports beyond the geometry helpers."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arc_editor.errors import ConstraintError
from arc_editor.geometry import normalize, perpendicular_basis, quat_from_axis_angle

FIT_SLACK = 1e-6
"""Added to a fitted angle (degrees) or radius (metres) so the frame the quantile picked passes
the template's test after rounding (the test compares cosines / squares, not the value)."""


def check_quantile(quantile: float) -> float:
    """``quantile`` as a float in (0, 1], or a :class:`ConstraintError` naming the option."""
    if isinstance(quantile, bool) or not isinstance(quantile, int | float):
        raise ConstraintError(None, "fit quantile", f"a number in (0, 1] (got {quantile!r})")
    if not (0.0 < float(quantile) <= 1.0):
        raise ConstraintError(None, "fit quantile", f"a number in (0, 1] (got {quantile})")
    return float(quantile)


def fit_poses(
    positions: ArrayLike, quaternions_wxyz: ArrayLike, constraint_id: str
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The labelled poses a fit uses: at least one, (N, 3) and (N, 4), finite, unit quaternions.

    A fit on no frame or on NaN would produce nonsense parameters silently, so both are errors
    naming the constraint.
    """
    field = f"labelled frames of constraint {constraint_id}"
    p = np.asarray(positions, dtype=float)
    q = np.asarray(quaternions_wxyz, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3 or q.shape != (p.shape[0], 4):
        raise ConstraintError(
            None, field, f"positions (N, 3) and quaternions (N, 4) (got {p.shape}, {q.shape})"
        )
    if len(p) == 0:
        raise ConstraintError(None, field, "at least one labelled frame to fit to (got none)")
    bad = ~(np.isfinite(p).all(axis=1) & np.isfinite(q).all(axis=1))
    if bad.any():
        raise ConstraintError(
            None,
            field,
            f"finite positions and quaternions ({int(bad.sum())} of {len(p)} frames are NaN or "
            f"infinite, first at index {int(np.argmax(bad))})",
        )
    norms = np.linalg.norm(q, axis=1)
    if np.any(norms == 0.0):
        raise ConstraintError(None, field, "non-zero quaternions")
    return p, q / norms[:, None]


def quaternion_between(u: ArrayLike, v: ArrayLike) -> NDArray[np.float64]:
    """The shortest rotation (w, x, y, z) turning direction ``u`` into direction ``v``.

    Axis :math:`u \\times v`, angle :math:`\\operatorname{atan2}(\\lVert u \\times v \\rVert,
    u \\cdot v)`; for opposite directions any perpendicular axis (half turn).
    """
    a = normalize(np.asarray(u, dtype=float))
    b = normalize(np.asarray(v, dtype=float))
    axis = np.cross(a, b)
    sin = float(np.linalg.norm(axis))
    angle = math.atan2(sin, float(a @ b))
    if sin < 1e-12:
        if angle < 1.0:
            return np.array([1.0, 0.0, 0.0, 0.0])
        axis, _ = perpendicular_basis(a)
    return np.asarray(quat_from_axis_angle(normalize(axis), angle), dtype=float)


def chordal_mean_quaternion(quaternions_wxyz: NDArray[np.float64]) -> NDArray[np.float64]:
    """The rotation minimising :math:`\\sum_i \\lVert R - R_i \\rVert_F^2`: the eigenvector of
    :math:`\\sum_i q_i q_i^T` with the largest eigenvalue (sign-invariant, so q and −q agree)."""
    _, vectors = np.linalg.eigh(quaternions_wxyz.T @ quaternions_wxyz)
    mean = vectors[:, -1]
    return mean if mean[0] >= 0.0 else -mean
