"""The abstract :class:`Constraint` every template derives from.

A constraint is a frozen dataclass whose fields *are* its parameters, in the units a person types
(metres, degrees in keys ending ``_deg``). Every template reduces to one method, :meth:`terms`,
which returns ``k`` scalar terms per pose together with their gradients:

.. math::

    r_j(p, q),\\quad \\frac{\\partial r_j}{\\partial p} \\in \\mathbb{R}^3,\\quad
    \\frac{\\partial r_j}{\\partial \\omega} \\in \\mathbb{R}^3

where :math:`\\partial r / \\partial \\omega` is the rate of change of the term under an
infinitesimal rotation :math:`\\dot R = [\\omega]_\\times R` with :math:`\\omega` in the base
frame. The residual is :math:`r = \\max_j r_j` (≤ 0 satisfied) and, with the robot's world
Jacobian :math:`J = [J_v; J_\\omega]` (6 × 7),

.. math::

    \\frac{\\partial r}{\\partial q} = \\frac{\\partial r_a}{\\partial p} J_v
        + \\frac{\\partial r_a}{\\partial \\omega} J_\\omega,\\qquad a = \\arg\\max_j r_j .

The residual is therefore continuous everywhere and differentiable wherever one term is strictly
largest (and the term itself is smooth, see each template).

**A template is one class.** Besides its terms it knows its defaults at a tool pose
(:meth:`Constraint.default_at`), its gizmo pose and sliders, its hologram as plain shapes
(:meth:`Constraint.hologram`, :mod:`~arc_editor.constraints.hologram`) and the cairo-lfd classes it
imports (:attr:`Constraint.cairo_classes`, :meth:`Constraint.from_cairo`). Adding one is its module
and a row of :data:`~arc_editor.constraints.registry.TEMPLATES`; nothing else names templates.
"""

from __future__ import annotations

import dataclasses
from abc import ABC, abstractmethod
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, ClassVar, NamedTuple, Self

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arc_editor.constraints._checks import (
    AXIS_NAMES,
    Axis,
    as_poses,
    axis_vector,
    check_id,
    fail,
    jsonable,
)
from arc_editor.constraints.gizmo import Slider, clamp_slider
from arc_editor.validation import describe

if TYPE_CHECKING:
    from arc_editor.constraints.cairo_entry import CairoEntry
    from arc_editor.constraints.hologram import HologramPart
    from arc_editor.robot import Sawyer

__all__ = ["AXIS_NAMES", "Axis", "Constraint", "Terms", "as_poses", "axis_vector"]
"""The axis and pose helpers of :mod:`~arc_editor.constraints._checks` are re-exported here for
code outside the package."""


class Terms(NamedTuple):
    """The terms of a residual for N poses: values (N, k), gradients (N, k, 3)."""

    value: NDArray[np.float64]
    d_position: NDArray[np.float64]
    d_omega: NDArray[np.float64]


# --------------------------------------------------------------------------- the base class


@dataclasses.dataclass(frozen=True, kw_only=True)
class Constraint(ABC):
    """A geometric condition on the tool pose (``right_hand`` in the base frame).

    Attributes:
        id: identifier used in demonstrations' applied sets and in expressions.
        name: a human-readable label (free text, may be empty).
    """

    id: str
    name: str = ""
    template: ClassVar[str]
    """The template's name in files (``"height"``, ``"orientation"``, ``"over_under"``)."""
    cairo_classes: ClassVar[tuple[str, ...]] = ()
    """The cairo-lfd constraint classes :meth:`from_cairo` imports (none by default)."""

    def __post_init__(self) -> None:
        check_id(self.id)
        if not isinstance(self.name, str):
            raise fail("name", f"a string (got {describe(self.name)})")
        self._validate()

    def _set(self, field: str, value: Any) -> None:
        """Normalise a field while validating (the dataclass is frozen)."""
        object.__setattr__(self, field, value)

    @abstractmethod
    def _validate(self) -> None:
        """Check and normalise the parameters, raising ``ConstraintError("params.<key>", …)``."""

    @abstractmethod
    def terms(self, positions: NDArray[np.float64], quaternions_wxyz: NDArray[np.float64]) -> Terms:
        """The residual terms and gradients for positions (N, 3) and unit quaternions (N, 4)."""

    def ik_terms(
        self, positions: NDArray[np.float64], quaternions_wxyz: NDArray[np.float64]
    ) -> Terms:
        """The terms in the form a linearising IK or planner should use (same zero sets).

        Each IK term is ≤ 0 exactly where the corresponding :meth:`terms` entry is, with the
        same units and slope at the boundary, but smooth where the geodesic form has a kink
        (a norm or an angle measured from an axis): a QP step that moves tangentially around
        such a cone would otherwise drift outward by second-order terms at every step.
        By default the terms themselves.
        """
        return self.terms(positions, quaternions_wxyz)

    @abstractmethod
    def test(self, positions: ArrayLike, quaternions_wxyz: ArrayLike) -> NDArray[np.bool_]:
        """Whether each pose satisfies the constraint, (N,) — computed without the residual."""

    def admitting(self, positions: ArrayLike, quaternions_wxyz: ArrayLike) -> str:
        """The loosest change of this constraint's own parameters that would admit the best of
        these poses (e.g. ``max_angle_deg ≥ 31.2``), for a person deciding what to edit; ``""``
        if some pose already satisfies it or the template cannot say."""
        return ""

    # ------------------------------------------------------------------ residuals

    def residual(self, positions: ArrayLike, quaternions_wxyz: ArrayLike) -> NDArray[np.float64]:
        """Signed residual (N,), metres or radians: ≤ 0 satisfied, > 0 the amount of violation."""
        p, quats = as_poses(positions, quaternions_wxyz)
        return self.terms(p, quats).value.max(axis=1)

    def pose_gradient(
        self, positions: ArrayLike, quaternions_wxyz: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Residual (N,), ∂r/∂p (N, 3) and ∂r/∂ω (N, 3) of the active (largest) term."""
        p, quats = as_poses(positions, quaternions_wxyz)
        terms = self.terms(p, quats)
        active = terms.value.argmax(axis=1)
        rows = np.arange(len(active))
        return (
            terms.value[rows, active],
            terms.d_position[rows, active],
            terms.d_omega[rows, active],
        )

    def residual_q(self, robot: Sawyer, q: ArrayLike) -> float:
        """Residual of the tool pose at joint configuration ``q`` (7,)."""
        position, quat = robot.fk_pose(np.asarray(q, dtype=float))
        return float(self.residual(position[None], quat[None])[0])

    def ik_rows(
        self,
        position: NDArray[np.float64],
        quaternion_wxyz: NDArray[np.float64],
        world_jacobian: NDArray[np.float64],
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        r"""IK terms (k,) at one tool pose and their joint Jacobian (k, n) by the chain rule
        :math:`\partial r/\partial q = \partial r/\partial p\, J_v + \partial r/\partial
        \omega\, J_\omega` through a world-aligned (6, n) Jacobian (rows v, ω) — the one place
        the teleop assist and the planners get their constraint rows from."""
        terms = self.ik_terms(position[None], quaternion_wxyz[None])
        rows = terms.d_position[0] @ world_jacobian[:3] + terms.d_omega[0] @ world_jacobian[3:]
        return terms.value[0].copy(), rows

    def jacobian_q(self, robot: Sawyer, q: ArrayLike) -> NDArray[np.float64]:
        """∂ residual / ∂q (7,) through the world Jacobian (see the module docstring)."""
        q = np.asarray(q, dtype=float)
        position, quat = robot.fk_pose(q)
        _, d_position, d_omega = self.pose_gradient(position[None], quat[None])
        jac = robot.jacobian(q)
        return d_position[0] @ jac[:3] + d_omega[0] @ jac[3:]

    # ------------------------------------------------------------------ gizmo and sliders

    @abstractmethod
    def gizmo_pose(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Position (3,) and quaternion (4,) (w, x, y, z) the editor's transform gizmo shows."""

    def gizmo_pose_near(
        self, anchor: ArrayLike | None
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """A gizmo pose placed as close to ``anchor`` (the selected tool position) as possible.

        Only the degrees of freedom the constraint ignores move: :meth:`with_gizmo_pose` of the
        result gives back this same constraint. By default the pose is :meth:`gizmo_pose`.
        """
        del anchor
        return self.gizmo_pose()

    @abstractmethod
    def with_gizmo_pose(self, position: ArrayLike, quaternion_wxyz: ArrayLike) -> Self:
        """The constraint moved to a gizmo pose; inverse of :meth:`gizmo_pose`.

        Raises:
            ConstraintError: ``gizmo.position`` / ``gizmo.quaternion_wxyz`` for NaN, inf or a
                degenerate (near-zero) quaternion.
        """

    @abstractmethod
    def sliders(self) -> list[Slider]:
        """The numeric parameters a person tunes, with ranges that cover the current values."""

    def choices(self) -> dict[str, tuple[str, ...]]:
        """Parameters chosen from a fixed set of strings (none unless a template says so)."""
        return {}

    def with_slider(self, param: str, value: Any) -> tuple[Self, float]:
        """The constraint with slider ``param`` set to ``value`` clamped into its range.

        Returns the clamped value too, so the GUI shows what was actually applied.
        """
        clamped = clamp_slider(self.sliders(), param, value)
        return self.with_params(**{param: clamped}), clamped

    # ------------------------------------------------------------------ defaults and hologram

    @classmethod
    @abstractmethod
    def default_at(
        cls,
        constraint_id: str,
        position: NDArray[np.float64],
        quaternion_wxyz: NDArray[np.float64],
    ) -> Self:
        """A new constraint a person can start from, placed at a tool pose (3,), (4,)."""

    @abstractmethod
    def hologram(
        self, tool_position: NDArray[np.float64] | None, extent: float
    ) -> list[HologramPart]:
        """The shapes that draw this constraint, in the base frame.

        Args:
            tool_position: the selected keyframe's finite tool position (m), or ``None``; a
                template places its shapes near it where its own parameters leave them free.
            extent: a finite length > 0 (m) for shapes the parameters leave unbounded.
        """

    # ------------------------------------------------------------------ cairo-lfd import

    @classmethod
    def from_cairo(cls, entry: CairoEntry) -> Self:
        """The constraint for one cairo-lfd entry whose class is in :attr:`cairo_classes`.

        Raises:
            ConstraintError: naming the entry's key path, for a missing or malformed argument.
        """
        raise NotImplementedError(f"the {cls.template} template imports no cairo-lfd class")

    # ------------------------------------------------------------------ parameters and JSON

    @classmethod
    def param_names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in dataclasses.fields(cls) if f.name not in ("id", "name"))

    @classmethod
    def required_params(cls) -> tuple[str, ...]:
        return tuple(
            f.name
            for f in dataclasses.fields(cls)
            if f.name not in ("id", "name")
            and f.default is dataclasses.MISSING
            and f.default_factory is dataclasses.MISSING
        )

    def params(self) -> dict[str, Any]:
        """The editable parameters as plain JSON types (lists, floats, strings, ``None``)."""
        return {key: jsonable(getattr(self, key)) for key in self.param_names()}

    def with_params(self, **changes: Any) -> Self:
        """A validated copy with some parameters (or ``id``/``name``) changed."""
        unknown = sorted(set(changes) - {*self.param_names(), "id", "name"})
        if unknown:
            raise fail(f"params.{unknown[0]}", f"one of {', '.join(self.param_names())}")
        return dataclasses.replace(self, **changes)

    @classmethod
    def from_params(cls, id: str, params: Mapping[str, Any], name: str = "") -> Self:
        """Build from a parameter mapping, rejecting unknown and missing keys."""
        if not isinstance(params, Mapping):
            raise fail("params", f"a JSON object of parameters (got {describe(params)})")
        known = cls.param_names()
        for key in params:
            if key not in known:
                raise fail(
                    f"params.{key}",
                    f"a parameter of the {cls.template} template: {', '.join(known)}",
                )
        for key in cls.required_params():
            if key not in params:
                raise fail(f"params.{key}", f"the required parameter {key!r} (missing)")
        return cls(id=id, name=name, **params)

    def to_json(self) -> dict[str, Any]:
        payload: dict[str, Any] = {"id": self.id}
        if self.name:
            payload["name"] = self.name
        payload["template"] = self.template
        payload["params"] = self.params()
        return payload
