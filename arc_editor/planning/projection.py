"""Project a configuration onto the set satisfying a constraint set (damped pseudo-inverse).

The residuals and their gradients come from the constraint objects themselves (their IK forms,
:meth:`arc_editor.constraints.base.Constraint.ik_terms`) — no separately hand-written TSRs. Only
violated terms count (an inequality contributes its excess beyond the bound). Each iteration

.. math::

    \\Delta q = -J^\\top (J J^\\top + \\lambda^2 I)^{-1}\\, r_+,

with :math:`\\lambda^2` on the diagonal only (the lab's code added it to every entry), the step
capped at ``step_limit`` per joint, and the result clipped into the URDF joint limits (not
wrapped to :math:`[-\\pi, \\pi)`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arc_editor.constraints.base import Constraint
from arc_editor.robot import Sawyer


class ProjectionResult(NamedTuple):
    """Where the projection ended and whether every constraint holds there."""

    q: NDArray[np.float64]
    converged: bool
    iterations: int
    violation: float
    """Largest remaining term value (≤ 0 when every constraint holds)."""
    reason: str


def constraint_rows(
    robot: Sawyer, constraints: Sequence[Constraint], q: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """All IK-form terms (k,) of ``constraints`` at ``q`` and their q-Jacobian (k, 7)."""
    position, quaternion = robot.fk_pose(q)
    jacobian = robot.jacobian(q)
    values, rows = [], []
    for constraint in constraints:
        terms = constraint.ik_terms(position[None], quaternion[None])
        values.append(terms.value[0])
        rows.append(terms.d_position[0] @ jacobian[:3] + terms.d_omega[0] @ jacobian[3:])
    if not values:
        return np.zeros(0), np.zeros((0, robot.dof))
    return np.concatenate(values), np.vstack(rows)


def _all_hold(robot: Sawyer, constraints: Sequence[Constraint], q: NDArray[np.float64]) -> bool:
    position, quaternion = robot.fk_pose(q)
    return all(bool(c.test(position[None], quaternion[None])[0]) for c in constraints)


def project(
    robot: Sawyer,
    constraints: Sequence[Constraint],
    q0: ArrayLike,
    *,
    tolerance: float = 1e-4,
    max_iterations: int = 100,
    damping: float = 1e-3,
    step_limit: float = 0.2,
) -> ProjectionResult:
    """Move ``q0`` onto the constraint set; reports failure instead of returning a bad point."""
    limits = robot.joint_limits
    q = limits.clip(np.asarray(q0, dtype=float))
    violation = float("inf")
    for iteration in range(max_iterations + 1):
        values, jacobian = constraint_rows(robot, constraints, q)
        violation = float(values.max()) if values.size else -np.inf
        if violation <= 0.0 or (violation <= tolerance and _all_hold(robot, constraints, q)):
            # IK forms share the zero sets; within tolerance, the constraints' own tests decide
            return ProjectionResult(q, True, iteration, violation, "")
        if iteration == max_iterations:
            break
        active = values > 0.0
        rows, excess = jacobian[active], values[active]
        gram = rows @ rows.T + damping**2 * np.eye(len(excess))
        step = -rows.T @ np.linalg.solve(gram, excess)
        if not np.all(np.isfinite(step)):
            return ProjectionResult(q, False, iteration, violation, "singular projection step")
        q = limits.clip(q + np.clip(step, -step_limit, step_limit))
    return ProjectionResult(
        q,
        False,
        max_iterations,
        violation,
        f"not converged after {max_iterations} iterations (largest violation {violation:.3g})",
    )
