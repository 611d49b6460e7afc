"""Over-under: the tool stays within a cylinder (e.g. centred over a bowl).

With ``center`` :math:`c`, unit ``axis`` :math:`n`, ``radius`` :math:`\\rho` and
:math:`d = p - c`, the distance to the axis line and the height along it are

.. math::

    d_\\perp = d - (d \\cdot n)\\,n,\\qquad \\delta = \\lVert d_\\perp \\rVert,\\qquad
    h = d \\cdot n .

Terms (metres): :math:`r_1 = \\delta - \\rho` with :math:`\\partial r_1/\\partial p =
d_\\perp / \\delta` (undefined on the axis itself, where 0 is used); optionally
:math:`r_2 = h_{min} - h` (:math:`-n`) and :math:`r_3 = h - h_{max}` (:math:`+n`), with
``height_min``/``height_max`` measured along the axis from ``center``. The residual is their
maximum; none depends on the orientation (:math:`\\partial r/\\partial \\omega = 0`).

**Gizmo.** Shown at :math:`c` with local :math:`+z = n`; moving it to :math:`(p, R)` gives
:math:`c' = p`, :math:`n' = R\\hat z` (heights stay measured from the centre along the axis).

**Hologram.** A cylinder of the validity radius about the axis through the centre, spanning
``height_min`` … ``height_max`` (or ``extent`` where a bound is unset), and its axis line.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import ClassVar, Self

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arc_editor.constraints._checks import (
    Axis,
    as_poses,
    axis_vector,
    check_axis,
    check_number,
    check_positive,
    check_vector,
    fail,
)
from arc_editor.constraints._fit_checks import FIT_SLACK, check_quantile, fit_poses
from arc_editor.constraints.base import Constraint, Terms
from arc_editor.constraints.cairo_entry import CairoEntry
from arc_editor.constraints.gizmo import (
    Slider,
    check_gizmo_pose,
    gizmo_z_axis,
    keep_axis,
    keep_vector,
    slider,
)
from arc_editor.constraints.hologram import Cylinder, HologramPart, Polyline
from arc_editor.geometry import quaternion_z_to

RADIUS_RANGE = (0.005, 0.5)
"""Slider range of ``radius`` (m)."""
HEIGHT_RANGE = (-1.0, 1.0)
"""Slider range of ``height_min`` / ``height_max`` (m along the axis from the centre)."""
HEIGHT_STEP = 0.005
DEFAULT_RADIUS = 0.05
"""The radius (m) of a new over-under cylinder."""


@dataclasses.dataclass(frozen=True, kw_only=True)
class OverUnderConstraint(Constraint):
    """The tool origin stays within ``radius`` of the line through ``center`` along ``axis``."""

    template: ClassVar[str] = "over_under"
    cairo_classes: ClassVar[tuple[str, ...]] = ("OverUnderConstraint",)
    center: tuple[float, float, float]
    radius: float
    axis: Axis = "z"
    height_min: float | None = None
    height_max: float | None = None

    def _validate(self) -> None:
        self._set("center", check_vector(self.center, 3, "params.center"))
        self._set("radius", check_positive(self.radius, "params.radius", "m"))
        self._set("axis", check_axis(self.axis, "params.axis"))
        for key in ("height_min", "height_max"):
            value = getattr(self, key)
            if value is not None:
                self._set(key, check_number(value, f"params.{key}"))
        if (
            self.height_min is not None
            and self.height_max is not None
            and self.height_min >= self.height_max
        ):
            raise fail("params.height_max", f"a number > height_min = {self.height_min}")

    def _offsets(
        self, positions: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        normal = axis_vector(self.axis)
        d = positions - np.asarray(self.center)
        h = d @ normal
        return normal, d - h[:, None] * normal, h

    def _assemble(
        self,
        radial: NDArray[np.float64],
        d_radial: NDArray[np.float64],
        normal: NDArray[np.float64],
        h: NDArray[np.float64],
    ) -> Terms:
        values, grads = [radial], [d_radial]
        if self.height_min is not None:
            values.append(self.height_min - h)
            grads.append(np.broadcast_to(-normal, d_radial.shape))
        if self.height_max is not None:
            values.append(h - self.height_max)
            grads.append(np.broadcast_to(normal, d_radial.shape))
        d_position = np.stack(grads, axis=1)
        return Terms(np.stack(values, axis=1), d_position, np.zeros_like(d_position))

    def terms(self, positions: NDArray[np.float64], quaternions_wxyz: NDArray[np.float64]) -> Terms:
        normal, perp, h = self._offsets(positions)
        distance = np.linalg.norm(perp, axis=1)
        safe = np.where(distance > 0.0, distance, 1.0)
        return self._assemble(distance - self.radius, perp / safe[:, None], normal, h)

    def ik_terms(
        self, positions: NDArray[np.float64], quaternions_wxyz: NDArray[np.float64]
    ) -> Terms:
        """Radial term in squared form :math:`(|p_\\perp|^2 - \rho^2) / (2\rho)`.

        Zero on the cylinder with slope 1 there, smooth everywhere (gradient
        :math:`p_\\perp/\rho`), so tangential steps along the cylinder do not drift outward.
        """
        normal, perp, h = self._offsets(positions)
        radial = (np.einsum("ij,ij->i", perp, perp) - self.radius**2) / (2 * self.radius)
        return self._assemble(radial, perp / self.radius, normal, h)

    def test(self, positions: ArrayLike, quaternions_wxyz: ArrayLike) -> NDArray[np.bool_]:
        p, _ = as_poses(positions, quaternions_wxyz)
        _, perp, h = self._offsets(p)
        inside = np.einsum("ij,ij->i", perp, perp) <= self.radius**2
        if self.height_min is not None:
            inside &= h >= self.height_min
        if self.height_max is not None:
            inside &= h <= self.height_max
        return inside

    def admitting(self, positions: ArrayLike, quaternions_wxyz: ArrayLike) -> str:
        """The radius the pose nearest to the axis needs (within the height bounds), metres."""
        p, _ = as_poses(positions, quaternions_wxyz)
        if len(p) == 0 or bool(self.test(p, quaternions_wxyz).any()):
            return ""
        _, perp, _ = self._offsets(p)
        return f"radius ≥ {float(np.linalg.norm(perp, axis=1).min()):.3f} m"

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
        """Centre and radius from the given (labelled) positions.

        The centre always moves across the axis to the mean of the positions there (the issue's
        rule: a region is fitted by where the tool was, so ``refit_reference`` adds nothing),
        keeping its coordinate along the axis (the height bounds are measured from it):
        :math:`c' = c + \\overline{d_\\perp}` with :math:`d_\\perp` as in the module docstring.
        The radius is :math:`\\rho = Q_q(\\delta') + m`, the empirical quantile (an observed
        value) of the distances :math:`\\delta'` to the new axis plus ``margin`` metres (plus
        :data:`FIT_SLACK`), at least :data:`RADIUS_RANGE`'s lower end. Height bounds are kept.
        """
        p, _ = fit_poses(positions, quaternions_wxyz, self.id)
        level = check_quantile(quantile)
        _, perp, _ = self._offsets(p)
        center = np.asarray(self.center) + perp.mean(axis=0)
        fit = self.with_params(center=tuple(float(v) for v in center))
        _, perp, _ = fit._offsets(p)
        distance = np.linalg.norm(perp, axis=1)
        radius = float(np.quantile(distance, level, method="higher")) + margin + FIT_SLACK
        return fit.with_params(radius=max(radius, RADIUS_RANGE[0]))

    # ------------------------------------------------------------------ gizmo and sliders

    def gizmo_pose(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """:math:`(c,\\; q_{\\hat z \\to n})`."""
        return np.asarray(self.center, dtype=float), quaternion_z_to(axis_vector(self.axis))

    def with_gizmo_pose(self, position: ArrayLike, quaternion_wxyz: ArrayLike) -> Self:
        p, q = check_gizmo_pose(position, quaternion_wxyz)
        return self.with_params(
            center=keep_vector(self.center, p), axis=keep_axis(self.axis, gizmo_z_axis(q))
        )

    def sliders(self) -> list[Slider]:
        """Radius, and the set height bounds; each bound stops one step short of the other so a
        clamped slider value always keeps ``height_min < height_max``."""
        items = [slider("radius", "radius", *RADIUS_RANGE, 0.005, self.radius, "m")]
        low, high = HEIGHT_RANGE
        if self.height_min is not None:
            top = high if self.height_max is None else self.height_max - HEIGHT_STEP
            items.append(
                slider("height_min", "min height", low, top, HEIGHT_STEP, self.height_min, "m")
            )
        if self.height_max is not None:
            bottom = low if self.height_min is None else self.height_min + HEIGHT_STEP
            items.append(
                slider("height_max", "max height", bottom, high, HEIGHT_STEP, self.height_max, "m")
            )
        return items

    # ------------------------------------------------------------------ defaults and hologram

    @classmethod
    def default_at(
        cls,
        constraint_id: str,
        position: NDArray[np.float64],
        quaternion_wxyz: NDArray[np.float64],
    ) -> Self:
        """A vertical cylinder of :data:`DEFAULT_RADIUS` (5 cm) around the tool, unbounded."""
        return cls(
            id=constraint_id, center=tuple(float(v) for v in position), radius=DEFAULT_RADIUS
        )

    def hologram(
        self, tool_position: NDArray[np.float64] | None, extent: float
    ) -> list[HologramPart]:
        """The ``cylinder`` between the height bounds and its ``axis`` line."""
        center, quat = self.gizmo_pose()
        normal = axis_vector(self.axis)
        low, high = self.height_min, self.height_max
        if low is None and high is None:
            low, high = -extent / 2.0, extent / 2.0
        elif low is None:
            low = high - extent  # type: ignore[operator]
        elif high is None:
            high = low + extent
        assert low is not None and high is not None
        middle = center + 0.5 * (low + high) * normal
        return [
            Cylinder("cylinder", middle, quat, self.radius, high - low),
            Polyline("axis", np.array([center + low * normal, center + high * normal])),
        ]

    # ------------------------------------------------------------------ cairo-lfd import

    @classmethod
    def from_cairo(cls, entry: CairoEntry) -> Self:
        """cairo-lfd's ``OverUnderConstraint(threshold_distance, reference_pose.position, axis)``.

        → ``center = reference_pose.position``, ``radius = threshold_distance``, the axis, no
        height bounds, named ``over_receptacle`` (``above_item_id``/``below_item_id`` and the
        reference orientation are not geometric conditions and are dropped).
        """
        radius = entry.get("threshold_distance", "the radius (m)")
        pose = entry.get("reference_pose", "the reference pose with a position")
        if not isinstance(pose, Mapping) or "position" not in pose:
            raise entry.error("reference_pose.position", "[x, y, z] in m")
        axis = entry.args.get("axis", "z")
        return entry.wrap(
            lambda: cls(
                id=entry.id,
                name="over_receptacle",
                center=pose["position"],
                radius=radius,
                axis=axis,
            )
        )
