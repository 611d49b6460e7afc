"""Height above / below a plane.

The plane is :math:`\\{x : x \\cdot n = h\\}` with unit normal ``axis`` :math:`n` (default
:math:`z`) and ``reference_height`` :math:`h` (metres, base frame). With :math:`s = +1` for
``"above"`` and :math:`s = -1` for ``"below"``:

.. math::

    r(p) = s\\,(h - p \\cdot n),\\qquad \\frac{\\partial r}{\\partial p} = -s\\,n,\\qquad
    \\frac{\\partial r}{\\partial \\omega} = 0 .

The residual is the signed distance (m) to the plane, ≤ 0 on the allowed side.

**Gizmo.** The plane is shown at its point nearest the origin, :math:`h\\,n`, with local
:math:`+z = n` (the allowed side is the ``direction``, not the orientation). Moving the gizmo to
:math:`(p, R)` gives :math:`n' = R\\hat z` and :math:`h' = p \\cdot n'`: the plane through
:math:`p` with normal :math:`n'`.
"""

from __future__ import annotations

import dataclasses
from typing import ClassVar, Literal, Self

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arc_editor.constraints.base import (
    Axis,
    Constraint,
    Terms,
    as_poses,
    axis_vector,
    check_axis,
    check_choice,
    check_number,
)
from arc_editor.constraints.gizmo import (
    Slider,
    check_gizmo_pose,
    gizmo_z_axis,
    keep_axis,
    keep_number,
    slider,
)
from arc_editor.geometry import quaternion_z_to

DIRECTIONS = ("above", "below")
HEIGHT_RANGE = (-1.0, 1.5)
"""Slider range of ``reference_height`` (m): below the table to above the robot's reach."""


@dataclasses.dataclass(frozen=True, kw_only=True)
class HeightConstraint(Constraint):
    """The tool origin stays above (or below) ``reference_height`` along ``axis``."""

    template: ClassVar[str] = "height"
    reference_height: float
    direction: Literal["above", "below"] = "above"
    axis: Axis = "z"

    def _validate(self) -> None:
        self._set(
            "reference_height", check_number(self.reference_height, "params.reference_height")
        )
        self._set("direction", check_choice(self.direction, DIRECTIONS, "params.direction"))
        self._set("axis", check_axis(self.axis, "params.axis"))

    @property
    def sign(self) -> float:
        return 1.0 if self.direction == "above" else -1.0

    def terms(self, positions: NDArray[np.float64], quaternions_wxyz: NDArray[np.float64]) -> Terms:
        normal = axis_vector(self.axis)
        n = positions.shape[0]
        value = self.sign * (self.reference_height - positions @ normal)
        d_position = np.broadcast_to(-self.sign * normal, (n, 1, 3)).copy()
        return Terms(value[:, None], d_position, np.zeros((n, 1, 3)))

    def test(self, positions: ArrayLike, quaternions_wxyz: ArrayLike) -> NDArray[np.bool_]:
        p, _ = as_poses(positions, quaternions_wxyz)
        height = p @ axis_vector(self.axis)
        if self.direction == "above":
            return height >= self.reference_height
        return height <= self.reference_height

    def admitting(self, positions: ArrayLike, quaternions_wxyz: ArrayLike) -> str:
        """The plane height the highest (above) or lowest (below) pose needs, in metres."""
        p, _ = as_poses(positions, quaternions_wxyz)
        if len(p) == 0 or bool(self.test(p, quaternions_wxyz).any()):
            return ""
        height = p @ axis_vector(self.axis)
        if self.direction == "above":
            return f"reference_height ≤ {float(height.max()):.3f} m"
        return f"reference_height ≥ {float(height.min()):.3f} m"

    # ------------------------------------------------------------------ gizmo and sliders

    def gizmo_pose(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """:math:`(h\\,n,\\; q_{\\hat z \\to n})`."""
        normal = axis_vector(self.axis)
        return normal * self.reference_height, quaternion_z_to(normal)

    def gizmo_pose_near(
        self, anchor: ArrayLike | None
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The plane's point nearest ``anchor``: :math:`a - (a \\cdot n - h)\\,n`."""
        position, quaternion = self.gizmo_pose()
        if anchor is None:
            return position, quaternion
        normal = axis_vector(self.axis)
        point = np.asarray(anchor, dtype=float)
        return point - (point @ normal - self.reference_height) * normal, quaternion

    def with_gizmo_pose(self, position: ArrayLike, quaternion_wxyz: ArrayLike) -> Self:
        p, q = check_gizmo_pose(position, quaternion_wxyz)
        axis = keep_axis(self.axis, gizmo_z_axis(q))
        height = keep_number(self.reference_height, float(p @ axis_vector(axis)))
        return self.with_params(axis=axis, reference_height=height)

    def sliders(self) -> list[Slider]:
        return [
            slider("reference_height", "height", *HEIGHT_RANGE, 0.005, self.reference_height, "m")
        ]

    def choices(self) -> dict[str, tuple[str, ...]]:
        return {"direction": DIRECTIONS}
