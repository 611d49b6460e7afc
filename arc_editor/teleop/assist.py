"""Constraint assist: a task constraint as a term of the teleoperation IK (mink).

Every constraint template (:mod:`arc_editor.constraints`) reduces to ``k`` scalar terms
:math:`r_j(p, R)` of the tool pose with gradients :math:`\\partial r_j/\\partial p` and
:math:`\\partial r_j/\\partial \\omega` (base frame; ``Constraint.terms``). Through the
**world-aligned** Jacobian of the tool site, :math:`J = [J_v; J_\\omega]` from
``mujoco.mj_jacSite`` (not mink's body-frame ``get_frame_jacobian``), each term's joint-space
gradient is

.. math::

    \\frac{\\partial r_j}{\\partial q} = \\frac{\\partial r_j}{\\partial p} J_v
        + \\frac{\\partial r_j}{\\partial \\omega} J_\\omega \\in \\mathbb{R}^{1 \\times n_v}.

Two IK forms come from the same object:

* :class:`ConstraintLimit` (hard, a ``mink.Limit``): every term is linearised,
  :math:`r_j(q \\oplus \\Delta q) \\approx r_j(q) + \\partial_q r_j\\, \\Delta q \\le m`, and
  only a fraction (the gain) of the remaining slack may be used per step, like mink's own limits.
* :class:`ConstraintTask` (soft, a ``mink.Task``): the violation :math:`\\max(r - m, 0)` is
  driven to zero with a cost.

:class:`ConstraintAssist` holds both forms of a set of constraints for the teleoperation IK,
and the Gauss–Newton correction back onto them after a step. Its forms share one
:class:`TermCache`: the tool pose, its Jacobian and every constraint's rows are evaluated once
per configuration, not once per use. A step used to evaluate them three or four times at two
configurations (the terms held before the step, the QP rows at the same ``q``, the correction
at the next ``q``, where the next step starts again): with the pouring constraints ≈ 0.34 ms
each time, most of the step.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from functools import partial
from typing import NamedTuple

import mink
import mujoco
import numpy as np
from numpy.typing import NDArray

from arc_editor.constraints.base import Constraint
from arc_editor.robot.sawyer import TOOL_FRAME, JointLimits

ASSIST_RECOVERY_RATE = 2.0
"""Fastest return into a violated constraint (m/s or rad/s). The assist is a linearisation:
when the tong drags the arm fast, second-order drift can exceed a slow recovery bound and the
violation creeps up while every QP is feasible (seen at ~1 mrad per step on the glue path with
0.2/s); 2/s out-recovers that drift and still stays far below the joint speed limits."""

CORRECTION_ITERATIONS = 2
"""Gauss–Newton corrections onto the assisted constraints after each step (see
:meth:`ConstraintAssist.correct`)."""

ASSIST_MARGIN = 1e-3
"""How far inside its bound the assist holds a constraint (1 mm or 0.057°), so that a held
constraint passes its own Boolean test rather than sitting on the boundary within solver noise."""

ASSIST_SOFT_COST = 10.0
"""Cost of a constraint's soft form, used when the hard assist is infeasible."""


class TermJacobians(NamedTuple):
    """The terms of a constraint at a configuration: values (k,) and joint gradients (k, nv)."""

    value: NDArray[np.float64]
    jacobian: NDArray[np.float64]

    @property
    def active(self) -> int:
        """Index of the largest term (the one the residual :math:`\\max_j r_j` equals)."""
        return int(np.argmax(self.value))


def site_pose(
    configuration: mink.Configuration, frame: str = TOOL_FRAME
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Position (3,) and unit quaternion (4,) (w, x, y, z; w ≥ 0) of site ``frame``."""
    site = configuration.model.site(frame).id
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, configuration.data.site_xmat[site])
    if quat[0] < 0.0:
        quat = -quat
    return configuration.data.site_xpos[site].copy(), quat


def world_site_jacobian(
    configuration: mink.Configuration, frame: str = TOOL_FRAME
) -> NDArray[np.float64]:
    """World-aligned Jacobian (6, nv) of site ``frame``: rows :math:`(v, \\omega)` in the base
    frame, from ``mujoco.mj_jacSite`` on the configuration's own model and data.

    The data is current after :meth:`mink.Configuration.update` (``mj_kinematics`` +
    ``mj_comPos``), which is all ``mj_jacSite`` needs.
    """
    model, data = configuration.model, configuration.data
    jac = np.zeros((6, model.nv))
    mujoco.mj_jacSite(model, data, jac[:3], jac[3:], model.site(frame).id)
    return jac


def term_jacobians(
    configuration: mink.Configuration, constraint: Constraint, frame: str = TOOL_FRAME
) -> TermJacobians:
    """Every term :math:`r_j` of ``constraint`` at the configuration and
    :math:`\\partial r_j / \\partial q` (see the module docstring)."""
    return terms_at(configuration, [constraint], frame)[0]


def terms_at(
    configuration: mink.Configuration, constraints: Sequence[Constraint], frame: str = TOOL_FRAME
) -> list[TermJacobians]:
    """:func:`term_jacobians` of each constraint, from one tool pose and one Jacobian."""
    position, quat = site_pose(configuration, frame)
    jacobian = world_site_jacobian(configuration, frame)
    return [TermJacobians(*c.ik_rows(position, quat, jacobian)) for c in constraints]


class TermCache:
    """The terms of a set of constraints at the configuration last asked about, recomputed
    only when the configuration (its object or its ``q``) changed.

    ``mink.Configuration.update`` is the only way the IK moves ``q``, and it refreshes the
    kinematics the terms read, so ``q`` is a sufficient key.
    """

    def __init__(self, constraints: Sequence[Constraint], frame: str = TOOL_FRAME) -> None:
        self.constraints = list(constraints)
        self.frame = frame
        self.evaluations = 0
        """How many times the terms were computed (not served from the cache)."""
        self._data: object | None = None
        self._q = b""
        self._terms: list[TermJacobians] = []

    def at(self, configuration: mink.Configuration) -> list[TermJacobians]:
        """The terms of every constraint at ``configuration`` (treat as read-only)."""
        q = configuration.data.qpos.tobytes()  # bit-exact key, cheaper than array_equal
        if configuration.data is not self._data or q != self._q:
            self._terms = terms_at(configuration, self.constraints, self.frame)
            self._data, self._q = configuration.data, q
            self.evaluations += 1
        return self._terms

    def term(self, index: int, configuration: mink.Configuration) -> TermJacobians:
        """The terms of constraint ``index`` at ``configuration``."""
        return self.at(configuration)[index]


Evaluator = Callable[[mink.Configuration], TermJacobians]
"""Where a limit or task gets its constraint's terms (:func:`term_jacobians` or a
:class:`TermCache`)."""


def residual_jacobian(
    configuration: mink.Configuration, constraint: Constraint, frame: str = TOOL_FRAME
) -> tuple[float, NDArray[np.float64]]:
    """Residual :math:`r = \\max_j r_j` (≤ 0 satisfied) and its gradient
    :math:`\\partial r/\\partial q` (nv,), that of the active term."""
    return _active(term_jacobians(configuration, constraint, frame))


def _active(terms: TermJacobians) -> tuple[float, NDArray[np.float64]]:
    active = terms.active
    return float(terms.value[active]), terms.jacobian[active].copy()


class ConstraintLimit(mink.Limit):
    """Hard inequality that keeps a constraint satisfied (mink ``Limit``).

    For each term :math:`r_j` of the constraint, with margin :math:`m`, gain :math:`\\alpha`
    and a bounded recovery :math:`\\rho` (residual units per second):

    .. math::

        \\partial_q r_j(q)\\, \\Delta q \\le
            \\max\\big(\\alpha\\,(m - r_j(q)),\\; -\\rho\\, \\Delta t\\big).

    Inside the set (:math:`r_j < m`) a term may approach its bound by a fraction
    :math:`\\alpha` of the slack per step; outside it (:math:`r_j > m`, e.g. assist switched
    on while the tool violates the constraint) the step must *reduce* :math:`r_j`, by
    :math:`\\alpha` of the violation but never more than :math:`\\rho\\,\\Delta t`, so the
    requirement stays reachable under the joint velocity limits. One row per term (not only
    the active one), so that a step cannot fix one term while breaking another.

    Attributes:
        constraint: the task constraint (any template).
        frame: the MuJoCo site of the tool.
        gain: :math:`\\alpha \\in (0, 1]`.
        margin: :math:`m`, in the constraint's units (metres or radians); negative keeps the
            tool strictly inside.
        recovery_rate: :math:`\\rho`, the fastest required return into the set.
        evaluate: where the terms come from (default :func:`term_jacobians`; the assist's
            :class:`TermCache`).
    """

    def __init__(
        self,
        constraint: Constraint,
        *,
        frame: str = TOOL_FRAME,
        gain: float = 0.5,
        margin: float = 0.0,
        recovery_rate: float = 0.2,
        evaluate: Evaluator | None = None,
    ) -> None:
        if not 0.0 < gain <= 1.0:
            raise mink.LimitDefinitionError(f"{type(self).__name__} gain must be in (0, 1]")
        if recovery_rate <= 0.0:
            raise mink.LimitDefinitionError(f"{type(self).__name__} recovery_rate must be > 0")
        self.constraint = constraint
        self.frame = frame
        self.gain = gain
        self.margin = margin
        self.recovery_rate = recovery_rate
        self.evaluate: Evaluator = evaluate or partial(
            term_jacobians, constraint=constraint, frame=frame
        )

    def compute_qp_inequalities(
        self, configuration: mink.Configuration, dt: float
    ) -> mink.Constraint:
        r"""Rows :math:`G = \partial_q r_j` and bounds :math:`h` as in the class docstring.

        Args:
            configuration: Robot configuration :math:`q`.
            dt: Integration timestep in [s] (bounds the recovery per step).

        Returns:
            Pair :math:`(G, h)`, G of shape (k, nv) and h of shape (k,).
        """
        terms = self.evaluate(configuration)
        h = np.maximum(self.gain * (self.margin - terms.value), -self.recovery_rate * dt)
        return mink.Constraint(G=terms.jacobian, h=h)


class ConstraintTask(mink.Task):
    """Soft form of a constraint: penalise the violation beyond the margin (mink ``Task``).

    .. math::

        e(q) = \\max\\big(r(q) - m,\\; 0\\big),\\qquad
        J(q) = \\begin{cases} \\partial_q r & e > 0 \\\\ 0 & \\text{otherwise} \\end{cases}

    so the task contributes :math:`c^2 \\lVert J \\Delta q + \\alpha e \\rVert^2` only while the
    constraint is violated: it pulls the tool back without fighting the tong inside the set.
    """

    def __init__(
        self,
        constraint: Constraint,
        *,
        cost: float = 1.0,
        frame: str = TOOL_FRAME,
        margin: float = 0.0,
        gain: float = 1.0,
        lm_damping: float = 0.0,
        evaluate: Evaluator | None = None,
    ) -> None:
        super().__init__(cost=np.array([float(cost)]), gain=gain, lm_damping=lm_damping)
        self.constraint = constraint
        self.frame = frame
        self.margin = margin
        self.evaluate: Evaluator = evaluate or partial(
            term_jacobians, constraint=constraint, frame=frame
        )
        """Where the terms come from (as :attr:`ConstraintLimit.evaluate`)."""

    def compute_error(self, configuration: mink.Configuration) -> np.ndarray:
        """Violation :math:`e(q)` (1,)."""
        residual, _ = _active(self.evaluate(configuration))
        return np.array([max(residual - self.margin, 0.0)])

    def compute_jacobian(self, configuration: mink.Configuration) -> np.ndarray:
        """Jacobian :math:`J(q)` (1, nv): the residual gradient while violated, else zero."""
        residual, gradient = _active(self.evaluate(configuration))
        if residual - self.margin <= 0.0:
            return np.zeros((1, configuration.model.nv))
        return gradient[None]


class ConstraintAssist:
    """The assist of a set of constraints: each as a hard :class:`ConstraintLimit` held
    :data:`ASSIST_MARGIN` inside its bound, its soft :class:`ConstraintTask` fallback, and
    :meth:`correct` after a step.

    Attributes:
        constraints: the constraints held (any template).
        cache: the terms of all of them at the last configuration, shared by the forms.
        limits: one ``ConstraintLimit`` per constraint (recovery :data:`ASSIST_RECOVERY_RATE`).
        tasks: one ``ConstraintTask`` per constraint (cost :data:`ASSIST_SOFT_COST`).
    """

    def __init__(self, constraints: Sequence[Constraint] = ()) -> None:
        items = list(constraints)
        for item in items:
            if not isinstance(item, Constraint):
                raise TypeError(f"constraints must be Constraint objects, got {item!r}")
        self.constraints = items
        self.cache = TermCache(items)
        self.limits = [
            ConstraintLimit(
                c,
                margin=-ASSIST_MARGIN,
                recovery_rate=ASSIST_RECOVERY_RATE,
                evaluate=partial(self.cache.term, i),
            )
            for i, c in enumerate(items)
        ]
        self.tasks = [
            ConstraintTask(
                c,
                cost=ASSIST_SOFT_COST,
                margin=-ASSIST_MARGIN,
                evaluate=partial(self.cache.term, i),
            )
            for i, c in enumerate(items)
        ]

    def __bool__(self) -> bool:
        return bool(self.constraints)

    def held(self, configuration: mink.Configuration) -> list[NDArray[np.bool_]]:
        """Per constraint, which of its terms hold (:math:`r_j \\le 0`) at the configuration."""
        return [terms.value <= 0.0 for terms in self.cache.at(configuration)]

    def correct(
        self,
        configuration: mink.Configuration,
        held_before: list[NDArray[np.bool_]],
        joint_limits: JointLimits,
        dt: float,
    ) -> None:
        """Pull the arm back onto the constraints after the linearised step (in place).

        The QP bounds each term to first order only; with a tight cone (5°) and a fast tong,
        the second-order change of a step can exceed the bound and a violation creeps up
        while every QP is feasible. :data:`CORRECTION_ITERATIONS` Gauss–Newton steps on the
        violated terms, :math:`\\Delta q = -J^+ (r + \\text{margin})` (minimum norm, per-step
        joint change capped by the velocity limits over ``dt``), remove it; the joint limits
        are kept by clipping. Only terms that held before the step (``held_before``, from
        :meth:`held`) are corrected: a constraint switched on while violated still returns at
        the bounded recovery rate, without a jump.
        """
        dof = len(joint_limits.lower)
        cap = joint_limits.velocity * dt
        for _ in range(CORRECTION_ITERATIONS):
            at = self.cache.at(configuration)
            masks = [
                (terms.value > -ASSIST_MARGIN / 2) & held
                for terms, held in zip(at, held_before, strict=True)
            ]
            if not any(mask.any() for mask in masks):
                return  # most steps: nothing to correct, no stacking (38 → 30 µs, load 3.8)
            jacobian = np.vstack([t.jacobian[m, :dof] for t, m in zip(at, masks, strict=True)])
            residual = np.concatenate(
                [t.value[m] + ASSIST_MARGIN for t, m in zip(at, masks, strict=True)]
            )
            step = -np.linalg.lstsq(jacobian, residual, rcond=None)[0]
            step = np.clip(step, -cap, cap)
            q = configuration.q.copy()
            q[:dof] = joint_limits.clip(q[:dof] + step)
            configuration.update(q)
