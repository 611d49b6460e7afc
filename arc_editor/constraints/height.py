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

**Hologram.** A thin square of side ``extent`` on the plane (under/over the tool when its position
is known: the gizmo pose nearest the tool), its outline, and arrows from the plane toward the
allowed side (:math:`+n` for ``"above"``, :math:`-n` for ``"below"``).
"""

from __future__ import annotations

import dataclasses
from typing import ClassVar, Literal, Self

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arc_editor.constraints._checks import (
    Axis,
    as_poses,
    axis_vector,
    check_axis,
    check_choice,
    check_number,
)
from arc_editor.constraints._fit_checks import check_quantile, fit_poses
from arc_editor.constraints.base import Constraint, Terms
from arc_editor.constraints.cairo_entry import CairoEntry
from arc_editor.constraints.gizmo import (
    Slider,
    check_gizmo_pose,
    gizmo_z_axis,
    keep_axis,
    keep_number,
    slider,
)
from arc_editor.constraints.hologram import Arrows, Box, HologramPart, Polyline
from arc_editor.geometry import quat_to_matrix, quaternion_z_to
from arc_editor.validation import describe

DIRECTIONS = ("above", "below")
HEIGHT_RANGE = (-1.0, 1.5)
"""Slider range of ``reference_height`` (m): below the table to above the robot's reach."""
DEFAULT_DROP = 0.05
"""A new height plane lies this far (m) below the tool."""
PLANE_THICKNESS = 0.002
"""Thickness of the hologram's square (m)."""
ARROW_LENGTH_FRACTION = 0.2
"""Hologram arrow length as a fraction of ``extent``."""


@dataclasses.dataclass(frozen=True, kw_only=True)
class HeightConstraint(Constraint):
    """The tool origin stays above (or below) ``reference_height`` along ``axis``."""

    template: ClassVar[str] = "height"
    cairo_classes: ClassVar[tuple[str, ...]] = ("HeightConstraint", "PlanarConstraint")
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

    # ------------------------------------------------------------------ fit to labels

    fit_margin_unit: ClassVar[str] = "m"
    """:meth:`fitted`'s margin is in metres."""

    def fitted(
        self,
        positions: ArrayLike,
        quaternions_wxyz: ArrayLike,
        *,
        quantile: float,
        margin: float,
        refit_reference: bool = False,
    ) -> Self:
        """The plane at the given (labelled) poses' extreme, moved ``margin`` metres outward.

        With heights :math:`z_i = p_i \\cdot n`: ``"above"`` → :math:`h = \\min_i z_i - m`,
        ``"below"`` → :math:`h = \\max_i z_i + m`, so every frame is admitted. The extreme, not
        a quantile (the issue's rule: a height bound the demonstrations kept is a hard floor),
        so ``quantile`` is only checked; the normal and the direction are kept
        (``refit_reference`` has nothing more to move).
        """
        p, _ = fit_poses(positions, quaternions_wxyz, self.id)
        check_quantile(quantile)
        height = p @ axis_vector(self.axis)
        if self.direction == "above":
            return self.with_params(reference_height=float(height.min()) - margin)
        return self.with_params(reference_height=float(height.max()) + margin)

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

    # ------------------------------------------------------------------ defaults and hologram

    @classmethod
    def default_at(
        cls,
        constraint_id: str,
        position: NDArray[np.float64],
        quaternion_wxyz: NDArray[np.float64],
    ) -> Self:
        """A plane :data:`DEFAULT_DROP` (5 cm) below the tool along z; the tool is above it."""
        return cls(
            id=constraint_id,
            reference_height=float(position[2]) - DEFAULT_DROP,
            direction="above",
        )

    def hologram(
        self, tool_position: NDArray[np.float64] | None, extent: float
    ) -> list[HologramPart]:
        """Square ``plane`` and its ``outline`` on the plane, ``arrows`` to the allowed side."""
        position, quat = self.gizmo_pose_near(tool_position)
        normal = axis_vector(self.axis)
        rotation = quat_to_matrix(quat)
        e1, e2 = rotation[:, 0], rotation[:, 1]
        half = extent / 2.0
        corners = [
            position + sx * half * e1 + sy * half * e2
            for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))
        ]
        length = ARROW_LENGTH_FRACTION * extent
        offsets = [(0.0, 0.0), (-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)]
        starts = np.array([position + half * (ox * e1 + oy * e2) for ox, oy in offsets])
        arrows = np.stack([starts, starts + self.sign * length * normal], axis=1)
        return [
            Box("plane", position, quat, (extent, extent, PLANE_THICKNESS)),
            Polyline("outline", np.array([*corners, corners[0]])),
            Arrows("arrows", arrows, length),
        ]

    # ------------------------------------------------------------------ cairo-lfd import

    @classmethod
    def from_cairo(cls, entry: CairoEntry) -> Self:
        """cairo-lfd's ``HeightConstraint`` and ``PlanarConstraint``.

        ``HeightConstraint(reference_height, threshold_distance)``
            → above ``reference_height + threshold_distance`` along z, named ``above_table``. On
            ``cup_pour_repair`` (0.0 + 0.25) every frame labelled ``1`` of the constrained demo
            is at z ≥ 0.253 m (0 of 298 frames violate), and the label drops when z falls below
            0.25.
        ``PlanarConstraint(reference_position, threshold_distance, direction, axis)``
            → along ``axis``: ``"positive"`` → above ``reference_position +
            threshold_distance``, ``"negative"`` → below ``reference_position −
            threshold_distance`` (the threshold treated as for ``HeightConstraint``; the only
            real config has threshold 0, so the sign convention of a non-zero threshold is not
            checked by data), named ``clearance``. ``ipd_pouring`` (z ≥ 0.15): 0 of 2,121
            labelled frames violate.
        """
        if entry.cls_name == "HeightConstraint":
            ref = entry.number("reference_height", "the reference height (m)")
            threshold = entry.number("threshold_distance", "the threshold distance (m)")
            return entry.wrap(
                lambda: cls(
                    id=entry.id,
                    name="above_table",
                    reference_height=ref + threshold,
                    direction="above",
                )
            )
        ref = entry.number("reference_position", "the plane position along the axis (m)")
        threshold = entry.number("threshold_distance", "the threshold distance (m)")
        direction = entry.get("direction", '"positive" or "negative"')
        if direction not in ("positive", "negative"):
            raise entry.error("direction", f'"positive" or "negative" (got {describe(direction)})')
        axis = entry.args.get("axis", "z")
        above = direction == "positive"
        return entry.wrap(
            lambda: cls(
                id=entry.id,
                name="clearance",
                reference_height=ref + threshold if above else ref - threshold,
                direction="above" if above else "below",
                axis=axis,
            )
        )
