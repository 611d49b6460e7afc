"""Orientation: a tool axis stays within a cone around its reference direction (free twist,
optionally bounded).

This is the project's **one** orientation definition, used by the classifier, the gizmo, the IK
assist and the planner alike. Let :math:`R` be the tool rotation, :math:`R_{ref}` the rotation of
``reference_quaternion_wxyz`` and :math:`a` the unit tool-frame ``axis``. The tool axis and its
reference, in the base frame, are :math:`u = R a` and :math:`r = R_{ref} a`.

**Cone (swing) angle** — the absolute geodesic angle between them, computed robustly (no
``arccos``, exact near 0 and π):

.. math::

    \\theta = \\operatorname{atan2}(\\lVert u \\times r \\rVert,\\; u \\cdot r) \\in [0, \\pi],
    \\qquad r_{cone} = \\theta - \\theta_{max} .

Under :math:`\\dot R = [\\omega]_\\times R`, :math:`\\dot u = \\omega \\times u` and

.. math::

    \\frac{\\partial \\theta}{\\partial \\omega} = -\\frac{u \\times r}{\\lVert u \\times r \\rVert}

(undefined at :math:`\\theta = 0` and :math:`\\pi`, where 0 is used).

**Twist** — the rotation about :math:`a` left once the swing is removed. Write the error
rotation :math:`q_e = \\bar q_{ref} \\otimes q = (w, v)` (:math:`R_e = R_{ref}^T R`), in the
hemisphere :math:`w \\ge 0`, and its swing–twist decomposition :math:`q_e = q_{swing} \\otimes
q_{twist}` with :math:`q_{twist} \\propto (w, (v \\cdot a)\\,a)`. With :math:`s = v \\cdot a`:

.. math::

    \\varphi = 2 \\operatorname{atan2}(|s|, w) \\in [0, \\pi],\\qquad
    r_{twist} = \\varphi - \\varphi_{max} .

The swing of this decomposition turns :math:`a` into :math:`R_e a` so its angle is exactly
:math:`\\theta` above: cone and twist split one rotation error without overlap. With
:math:`\\dot q_e = \\tfrac12 (0, \\omega_{ref}) \\otimes q_e`, :math:`\\omega_{ref} =
R_{ref}^T \\omega`:

.. math::

    \\frac{\\partial \\varphi}{\\partial \\omega} = R_{ref}\\,
        \\frac{\\operatorname{sign}(s)}{w^2 + s^2}\\big(w\\,(w\\,a + v \\times a) + s\\,v\\big).

Without ``max_twist_deg`` the twist is free and the residual is :math:`r_{cone}`; with it the
residual is :math:`\\max(r_{cone}, r_{twist})` (radians), so it is satisfied only when both are.

**Gizmo.** The cone is drawn at the tool, so only the gizmo's rotation matters: it *is*
``reference_quaternion_wxyz`` (the position is shown as the origin and ignored when moved).

**Hologram.** An open cone with its apex at the tool, axis :math:`r` and half-angle
:math:`\\theta_{max}`: the ring is :math:`o + L(\\cos\\theta_{max}\\,r +
\\sin\\theta_{max}(\\cos\\phi\\,e_1 + \\sin\\phi\\,e_2))` with slant length :math:`L`, so
:math:`\\operatorname{atan2}(\\text{radius}, \\text{axial length}) = \\theta_{max}` for any
angle in (0°, 180°); with ``max_twist_deg`` a flat fan of :math:`\\pm\\varphi_{max}` about
:math:`r` starting from the reference tool frame's perpendicular axis.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from typing import ClassVar, Self

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arc_editor.constraints._checks import (
    Axis,
    as_poses,
    axis_vector,
    check_angle_deg,
    check_axis,
    check_unit,
)
from arc_editor.constraints._fit_checks import (
    FIT_SLACK,
    check_quantile,
    chordal_mean_quaternion,
    fit_poses,
    quaternion_between,
)
from arc_editor.constraints.base import Constraint, Terms
from arc_editor.constraints.cairo_entry import CairoEntry
from arc_editor.constraints.gizmo import Slider, check_gizmo_pose, keep_quaternion, slider
from arc_editor.constraints.hologram import Cone, Fan, HologramPart, Polyline
from arc_editor.errors import ConstraintError
from arc_editor.geometry import (
    cross,
    perpendicular_basis,
    positive_w,
    quat_conjugate,
    quat_multiply,
    quat_to_matrix,
    rotate,
    vector_angle,
)

ANGLE_RANGE_DEG = (0.5, 179.5)
"""Slider range of ``max_angle_deg`` and ``max_twist_deg`` (validation needs 0 < angle < 180)."""
DEFAULT_ANGLE_DEG = 15.0
"""The cone half-angle of a new orientation constraint."""
DEFAULT_AXIS = "x"
"""The tool axis of a new orientation constraint: the cup axis of the built-in tasks."""
CONE_AXIS = "x"
"""The tool axis of cairo-lfd's ``ConeConstraint`` (chosen from the data, see
:meth:`OrientationConstraint.from_cairo`)."""
UPRIGHT_POSE_FIELD = "robots[0].init_args.upright_pose.orientation"
"""Where a cairo-lfd config keeps the orientation its ``OrientationConstraint`` refers to."""
CONE_LENGTH = 0.15
"""Slant length of the hologram's cone (m)."""
CONE_SEGMENTS = 48
FAN_RADIUS = 0.08
"""Radius of the hologram's twist fan (m)."""
FAN_MAX_SEGMENTS = 48
FAN_SEGMENT_DEG = 7.5
"""The twist fan has one segment per this many degrees (at least 2, at most the maximum)."""


@dataclasses.dataclass(frozen=True, kw_only=True)
class OrientationConstraint(Constraint):
    """Tool axis within ``max_angle_deg`` of its reference; twist optionally within bound."""

    template: ClassVar[str] = "orientation"
    cairo_classes: ClassVar[tuple[str, ...]] = (
        "UprightConstraint",
        "OrientationConstraint",
        "ConeConstraint",
    )
    reference_quaternion_wxyz: tuple[float, float, float, float]
    max_angle_deg: float
    axis: Axis = "z"
    max_twist_deg: float | None = None

    def _validate(self) -> None:
        self._set(
            "reference_quaternion_wxyz",
            check_unit(
                self.reference_quaternion_wxyz, 4, "params.reference_quaternion_wxyz", "quaternion"
            ),
        )
        self._set("axis", check_axis(self.axis, "params.axis"))
        self._set("max_angle_deg", check_angle_deg(self.max_angle_deg, "params.max_angle_deg"))
        if self.max_twist_deg is not None:
            self._set("max_twist_deg", check_angle_deg(self.max_twist_deg, "params.max_twist_deg"))

    @property
    def max_angle(self) -> float:
        """Cone half-angle in radians."""
        return math.radians(self.max_angle_deg)

    @property
    def max_twist(self) -> float | None:
        return None if self.max_twist_deg is None else math.radians(self.max_twist_deg)

    @functools.cached_property
    def reference_axis(self) -> NDArray[np.float64]:
        """:math:`r = R_{ref} a` in the base frame, read-only. Computed once per constraint
        (the fields are frozen): the teleop assist asks for it at every IK step."""
        axis = np.asarray(rotate(self.reference_quaternion_wxyz, axis_vector(self.axis)))
        axis.setflags(write=False)
        return axis

    def _error_quaternion(self, quats: NDArray[np.float64]) -> NDArray[np.float64]:
        return positive_w(quat_multiply(quat_conjugate(self.reference_quaternion_wxyz), quats))

    def angles(
        self, positions: ArrayLike, quaternions_wxyz: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Cone angle θ and twist φ (N,) in radians, as defined in the module docstring."""
        _, quats = as_poses(positions, quaternions_wxyz)
        theta = vector_angle(rotate(quats, axis_vector(self.axis)), self.reference_axis)
        error = self._error_quaternion(quats)
        phi = 2.0 * np.arctan2(np.abs(error[:, 1:] @ axis_vector(self.axis)), error[:, 0])
        return theta, phi

    def _twist_term(
        self, quaternions_wxyz: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Twist term :math:`\varphi - \varphi_{max}` (N,) and its ∂/∂ω (N, 3)."""
        assert self.max_twist is not None
        a = axis_vector(self.axis)
        error = self._error_quaternion(quaternions_wxyz)
        w, v = error[:, 0], error[:, 1:]
        s = v @ a
        phi = 2.0 * np.arctan2(np.abs(s), w)
        denom = np.where(w * w + s * s > 0.0, w * w + s * s, 1.0)
        g_ref = (np.sign(s) / denom)[:, None] * (
            w[:, None] * (w[:, None] * a + cross(v, a)) + s[:, None] * v
        )
        r_ref = quat_to_matrix(np.asarray(self.reference_quaternion_wxyz))
        return phi - self.max_twist, g_ref @ r_ref.T

    def _assemble(
        self,
        cone: NDArray[np.float64],
        d_cone: NDArray[np.float64],
        quaternions_wxyz: NDArray[np.float64],
    ) -> Terms:
        values, grads = [cone], [d_cone]
        if self.max_twist is not None:
            twist, d_twist = self._twist_term(quaternions_wxyz)
            values.append(twist)
            grads.append(d_twist)
        d_omega = np.stack(grads, axis=1)
        return Terms(np.stack(values, axis=1), np.zeros_like(d_omega), d_omega)

    def terms(self, positions: NDArray[np.float64], quaternions_wxyz: NDArray[np.float64]) -> Terms:
        tool_axis = rotate(quaternions_wxyz, axis_vector(self.axis))
        ref = self.reference_axis
        swing = cross(tool_axis, ref)
        sin = np.linalg.norm(swing, axis=1)
        theta = np.arctan2(sin, tool_axis @ ref)
        d_theta = -swing / np.where(sin > 0.0, sin, 1.0)[:, None]
        return self._assemble(theta - self.max_angle, d_theta, quaternions_wxyz)

    def ik_terms(
        self, positions: NDArray[np.float64], quaternions_wxyz: NDArray[np.float64]
    ) -> Terms:
        """Cone term in cosine form: :math:`(\\cos\theta_{max} - u\\cdot r)/\\sin\theta_{max}`.

        Zero exactly on the cone, slope 1 in θ there, and :math:`u \\cdot r` is linear in the
        tool axis, so a linearised step that swings the axis around the reference does not
        drift outward (:math:`\\partial/\\partial\\omega = -(u \times r)/\\sin\theta_{max}`).
        The twist term is kept. Computed without the geodesic cone term, which it replaces:
        the projection loop of every planner step asks for these rows.
        """
        tool_axis = rotate(quaternions_wxyz, axis_vector(self.axis))
        ref = self.reference_axis
        scale = math.sin(self.max_angle)
        cone = (math.cos(self.max_angle) - tool_axis @ ref) / scale
        return self._assemble(cone, -cross(tool_axis, ref) / scale, quaternions_wxyz)

    def test(self, positions: ArrayLike, quaternions_wxyz: ArrayLike) -> NDArray[np.bool_]:
        """cos θ ≥ cos θ_max and |s| ≤ tan(φ_max / 2)·w — the same sets as the residual ≤ 0."""
        _, quats = as_poses(positions, quaternions_wxyz)
        a = axis_vector(self.axis)
        ok = rotate(quats, a) @ self.reference_axis >= math.cos(self.max_angle)
        if self.max_twist is not None:
            error = self._error_quaternion(quats)
            ok &= np.abs(error[:, 1:] @ a) <= math.tan(self.max_twist / 2.0) * error[:, 0]
        return ok

    def admitting(self, positions: ArrayLike, quaternions_wxyz: ArrayLike) -> str:
        """The cone (and twist) angle the pose nearest to the cone needs, in degrees."""
        if bool(self.test(positions, quaternions_wxyz).any()):
            return ""
        theta, phi = self.angles(positions, quaternions_wxyz)
        best = int(np.argmin(theta))
        needs = [f"max_angle_deg ≥ {math.degrees(theta[best]):.1f}"]
        if self.max_twist is not None and phi[best] > self.max_twist:
            needs.append(f"max_twist_deg ≥ {math.degrees(phi[best]):.1f}")
        return " and ".join(needs)

    # ------------------------------------------------------------------ fit to labels

    fit_margin_unit: ClassVar[str] = "deg"
    """:meth:`fitted`'s margin is in degrees."""

    def fitted(
        self,
        positions: ArrayLike,
        quaternions_wxyz: ArrayLike,
        *,
        quantile: float,
        margin: float,
        refit_reference: bool = False,
    ) -> Self:
        """The cone (and twist) angle covering ``quantile`` of the given (labelled) poses.

        With the frames' cone angles :math:`\\theta_i` (and twists :math:`\\varphi_i`),
        :math:`\\theta_{max} = Q_q(\\theta) + m` where :math:`Q_q` is the empirical quantile
        taking an observed value (numpy's ``"higher"``), so at least a fraction ``quantile`` of
        the frames is admitted even with margin :math:`m = 0` (plus :data:`FIT_SLACK` against
        rounding); the twist bound likewise, if set.
        Angles are clamped to :data:`ANGLE_RANGE_DEG`.

        ``refit_reference`` first moves the reference: the tool axis's reference becomes the
        normalised mean :math:`\\bar u` of the frames' tool axes :math:`u_i = R_i a`, by the
        shortest rotation :math:`r \\to \\bar u` applied to :math:`R_{ref}` (so the twist
        origin turns with it); with a twist bound the whole reference becomes the chordal mean
        rotation (the principal eigenvector of :math:`\\sum_i q_i q_i^T`).
        """
        _, quats = fit_poses(positions, quaternions_wxyz, self.id)
        level = check_quantile(quantile)
        fit = self
        if refit_reference:
            if self.max_twist_deg is None:
                mean_axis = rotate(quats, axis_vector(self.axis)).mean(axis=0)
                turn = quaternion_between(self.reference_axis, mean_axis)
                reference = quat_multiply(turn, np.asarray(self.reference_quaternion_wxyz))
            else:
                reference = chordal_mean_quaternion(quats)
            fit = fit.with_params(
                reference_quaternion_wxyz=tuple(float(v) for v in positive_w(reference))
            )
        theta, phi = fit.angles(positions, quats)
        low, high = ANGLE_RANGE_DEG

        def bound(angles: NDArray[np.float64]) -> float:
            top = float(np.quantile(np.degrees(angles), level, method="higher"))
            return float(np.clip(top + margin + FIT_SLACK, low, high))

        changes: dict[str, float] = {"max_angle_deg": bound(theta)}
        if fit.max_twist_deg is not None:
            changes["max_twist_deg"] = bound(phi)
        return fit.with_params(**changes)

    # ------------------------------------------------------------------ gizmo and sliders

    def gizmo_pose(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        return np.zeros(3), np.asarray(self.reference_quaternion_wxyz, dtype=float)

    def gizmo_pose_near(
        self, anchor: ArrayLike | None
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The cone is drawn on the end-effector, so its gizmo sits at ``anchor``."""
        position, quaternion = self.gizmo_pose()
        return (position if anchor is None else np.asarray(anchor, dtype=float)), quaternion

    def with_gizmo_pose(self, position: ArrayLike, quaternion_wxyz: ArrayLike) -> Self:
        _, q = check_gizmo_pose(position, quaternion_wxyz)
        return self.with_params(
            reference_quaternion_wxyz=keep_quaternion(self.reference_quaternion_wxyz, q)
        )

    def sliders(self) -> list[Slider]:
        items = [
            slider("max_angle_deg", "cone angle", *ANGLE_RANGE_DEG, 0.5, self.max_angle_deg, "°")
        ]
        if self.max_twist_deg is not None:
            items.append(
                slider("max_twist_deg", "twist", *ANGLE_RANGE_DEG, 0.5, self.max_twist_deg, "°")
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
        """A cone of :data:`DEFAULT_ANGLE_DEG` (15°) around the tool's orientation, about the
        tool axis :data:`DEFAULT_AXIS` (x), free twist."""
        return cls(
            id=constraint_id,
            reference_quaternion_wxyz=tuple(float(v) for v in quaternion_wxyz),
            max_angle_deg=DEFAULT_ANGLE_DEG,
            axis=DEFAULT_AXIS,
        )

    def hologram(
        self, tool_position: NDArray[np.float64] | None, extent: float
    ) -> list[HologramPart]:
        """The ``cone`` and its ``rim`` at the tool (the origin without one), the twist ``fan``."""
        apex, _ = self.gizmo_pose_near(tool_position)
        axis = self.reference_axis
        axis = axis / np.linalg.norm(axis)
        e1, e2 = perpendicular_basis(axis)
        phi = np.linspace(0.0, 2.0 * np.pi, CONE_SEGMENTS + 1)  # closed ring: last = first
        ring_dirs = np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2
        alpha = self.max_angle
        rim = apex + CONE_LENGTH * (math.cos(alpha) * axis + math.sin(alpha) * ring_dirs)
        parts: list[HologramPart] = [Cone("cone", apex, rim), Polyline("rim", rim)]
        if self.max_twist is not None:
            # twist φ turns the reference tool frame about a, i.e. the world frame about r
            tool_axis = axis_vector(self.axis)
            start_local, _ = perpendicular_basis(tool_axis / np.linalg.norm(tool_axis))
            start = quat_to_matrix(np.asarray(self.reference_quaternion_wxyz)) @ start_local
            side = np.cross(axis, start)
            segments = math.ceil(2.0 * self.max_twist / math.radians(FAN_SEGMENT_DEG))
            count = max(2, min(FAN_MAX_SEGMENTS, segments))
            angles = np.linspace(-self.max_twist, self.max_twist, count + 1)
            arc = apex + FAN_RADIUS * (
                np.cos(angles)[:, None] * start + np.sin(angles)[:, None] * side
            )
            parts.append(Fan("fan", apex, arc))
        return parts

    # ------------------------------------------------------------------ cairo-lfd import

    @classmethod
    def from_cairo(cls, entry: CairoEntry) -> Self:
        """cairo-lfd's ``OrientationConstraint``, ``UprightConstraint`` and ``ConeConstraint``.

        ``OrientationConstraint(threshold_angle, axis)`` / ``UprightConstraint(threshold_angle,
        axis)``
            → the reference orientation ``robots[0].init_args.upright_pose.orientation``
            (x, y, z, w), tool ``axis`` ("x"/"y"/"z"), ``max_angle_deg = threshold_angle``, free
            twist, named ``upright``. On ``cup_pour_repair`` the config says 5° while the
            recording behaved like ~20° (see
            :func:`~arc_editor.constraints.cairo.label_consistency`): most labelled frames
            violate the 5° constraint. The threshold is imported unchanged — fixing it is an edit
            the user makes and sees.
        ``ConeConstraint(threshold_angle, reference_orientation)``
            → around ``reference_orientation`` (x, y, z, w) with tool axis :data:`CONE_AXIS` =
            ``"x"``, named ``upright``. The config names no axis; over the nine ``ipd_pouring``
            demonstrations the fraction of frames labelled ``1`` that pass our 15° test (recorded
            poses) is x: 3811/4197 = 90.8 %, y: 3674/4197 = 87.5 %, z: 3406/4197 = 81.2 %, so the
            lab's cone used the tool x axis (the same axis as its ``OrientationConstraint``).
        """
        angle = entry.get("threshold_angle", "the threshold angle (degrees)")
        if entry.cls_name == "ConeConstraint":
            axis = CONE_AXIS
            reference = entry.quaternion("reference_orientation")
        else:
            axis = entry.get("axis", '"x", "y" or "z"')
            reference = _upright_orientation(entry)
        return entry.wrap(
            lambda: cls(
                id=entry.id,
                name="upright",
                reference_quaternion_wxyz=reference,
                axis=axis,
                max_angle_deg=angle,
            )
        )


def _upright_orientation(entry: CairoEntry) -> tuple[float, ...]:
    """The config's upright pose orientation, (x, y, z, w) in the file, as raw (w, x, y, z)."""
    try:
        orientation = entry.config["robots"][0]["init_args"]["upright_pose"]["orientation"]
    except (KeyError, IndexError, TypeError) as exc:
        raise ConstraintError(
            entry.path, UPRIGHT_POSE_FIELD, "the upright pose an OrientationConstraint refers to"
        ) from exc
    return entry.wxyz(orientation, UPRIGHT_POSE_FIELD)
