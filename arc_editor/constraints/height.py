"""Height above / below a plane.

The plane is :math:`\\{x : x \\cdot n = h\\}` with unit normal ``axis`` :math:`n` (default
:math:`z`) and ``reference_height`` :math:`h` (metres, base frame). With :math:`s = +1` for
``"above"`` and :math:`s = -1` for ``"below"``:

.. math::

    r(p) = s\\,(h - p \\cdot n),\\qquad \\frac{\\partial r}{\\partial p} = -s\\,n,\\qquad
    \\frac{\\partial r}{\\partial \\omega} = 0 .

The residual is the signed distance (m) to the plane, ≤ 0 on the allowed side.
"""

from __future__ import annotations

import dataclasses
from typing import ClassVar, Literal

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

DIRECTIONS = ("above", "below")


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
