"""Project a configuration onto the set satisfying a constraint set (damped pseudo-inverse).

The residuals and their gradients come from the constraint objects themselves (their IK forms,
:meth:`arc_editor.constraints.base.Constraint.ik_terms`) — no separately hand-written TSRs. Only
violated terms count (an inequality contributes its excess beyond the bound). Each iteration

.. math::

    \\Delta q = -J^\\top (J J^\\top + \\lambda^2 I)^{-1}\\, r_+,

with :math:`\\lambda^2` on the diagonal only (the lab's code added it to every entry), the step
capped at ``step_limit`` per joint, and the result clipped into the URDF joint limits (not
wrapped to :math:`[-\\pi, \\pi)`).

A point is accepted only where the constraints' own Boolean tests hold, and :func:`project`
keeps it off the bounds: a configuration exactly on a bound passes or fails a test by the last
bit of rounding, and that bit can differ between evaluating it alone and in a batch (with numpy
2.4.6 a 3-term ``(N, 3) @ (3,)`` dot product rounds differently for one row than for twenty), so
a point accepted on the bound could be rejected by the same test later. :func:`project` pushes
the terms to ``≤ -margin`` with a default :data:`PROJECTION_MARGIN` above its tolerance.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arc_editor.constraints.base import Constraint
from arc_editor.planning.cancel import CancelToken, token_or_never
from arc_editor.planning.space import PlanningSpace, SawyerSpace
from arc_editor.robot import Sawyer

PROJECTION_MARGIN = 2e-4
"""Default depth (in the terms' units: rad, m) :func:`project` pushes points inside their bounds:
twice its default tolerance, so even a point accepted within tolerance lies ≥ 1e-4 inside every
bound, far beyond rounding, and its Boolean verdict cannot depend on how it is evaluated."""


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
    space = SawyerSpace(robot, {c.id: c for c in constraints})
    rows = space.terms(space.constraint_ids(), q)
    return rows.value, rows.jacobian


def project(
    robot: Sawyer,
    constraints: Sequence[Constraint],
    q0: ArrayLike,
    *,
    tolerance: float = 1e-4,
    max_iterations: int = 100,
    damping: float = 1e-3,
    step_limit: float = 0.2,
    margin: float = PROJECTION_MARGIN,
) -> ProjectionResult:
    """Move ``q0`` into the constraint set (terms ``≤ -margin``); reports failure instead of
    returning a bad point. Keep ``margin`` above ``tolerance``: then a converged point lies at
    least ``margin - tolerance`` inside every bound (see the module doc)."""
    space = SawyerSpace(robot, {c.id: c for c in constraints})
    return project_onto(
        space,
        space.constraint_ids(),
        q0,
        tolerance=tolerance,
        max_iterations=max_iterations,
        damping=damping,
        step_limit=step_limit,
        margin=margin,
    )


def project_onto(
    space: PlanningSpace,
    ids: Iterable[str],
    q0: ArrayLike,
    *,
    tolerance: float = 1e-4,
    max_iterations: int = 100,
    damping: float = 1e-3,
    step_limit: float | None = None,
    margin: float = 0.0,
    cancel: CancelToken | None = None,
) -> ProjectionResult:
    """Move ``q0`` onto the constraints ``ids`` of ``space`` (terms pushed to ``≤ -margin``).

    Converged means every term is within ``tolerance`` of ``-margin`` (or below) *and* the
    constraints' own Boolean tests hold: the IK forms share the zero sets of the tests, but the
    verdict is the tests'. With ``margin`` above ``tolerance`` a converged point lies inside every
    bound, not on one, where the verdict would hang on rounding (module doc). The step is capped
    per coordinate at ``step_limit`` (default four times the space's resolution).

    Raises:
        PlanningCancelled: ``cancel`` was cancelled (checked before every iteration).
    """
    token = token_or_never(cancel)
    cap = 4.0 * space.resolution if step_limit is None else step_limit
    ids = frozenset(ids)
    q = np.clip(np.asarray(q0, dtype=float), space.lower, space.upper)
    violation = float("inf")
    for iteration in range(max_iterations + 1):
        token.check()
        values, jacobian = space.terms(ids, q)
        values = values + margin
        violation = float(values.max()) if values.size else -np.inf
        if violation <= tolerance:
            if bool(space.holds(ids, q)[0]):
                return ProjectionResult(q, True, iteration, violation, "")
            if violation <= 0.0:  # no term left to push, yet a test fails: do not accept
                return ProjectionResult(
                    q, False, iteration, violation, "terms satisfied but a constraint test fails"
                )
        if iteration == max_iterations:
            break
        active = values > 0.0
        rows, excess = jacobian[active], values[active]
        gram = rows @ rows.T + damping**2 * np.eye(len(excess))
        step = -rows.T @ np.linalg.solve(gram, excess)
        if not np.all(np.isfinite(step)):
            return ProjectionResult(q, False, iteration, violation, "singular projection step")
        q = np.clip(q + np.clip(step, -cap, cap), space.lower, space.upper)
    return ProjectionResult(
        q,
        False,
        max_iterations,
        violation,
        f"not converged after {max_iterations} iterations (largest violation {violation:.3g})",
    )


class NearbyPoint(NamedTuple):
    """The projection of a point onto constraints, if it lies close enough and is free."""

    ok: bool
    q: NDArray[np.float64]
    """The projection when ``ok``, else the point itself."""
    reason: str
    """Why not, completing "the point …" (empty when ``ok``)."""


def project_nearby(
    space: PlanningSpace,
    ids: Iterable[str],
    q: NDArray[np.float64],
    *,
    tolerance: float,
    margin: float,
    tolerance_name: str = "tolerance",
    cancel: CancelToken | None = None,
) -> NearbyPoint:
    """Project ``q`` onto the constraints ``ids``; accept it if it moved at most ``tolerance``
    (joint ∞-norm) and the projection is collision-free — the omega test of intersection points
    and the relaxed tolerance of off-manifold end states."""
    projected = project_onto(space, ids, q, margin=margin, cancel=cancel)
    if not projected.converged:
        return NearbyPoint(False, q, f"does not project onto the constraints ({projected.reason})")
    gap = float(np.max(np.abs(projected.q - q)))
    if gap > tolerance:
        return NearbyPoint(
            False,
            q,
            f"is {gap:.3g} from the constraints, beyond the {tolerance_name} {tolerance:.3g}",
        )
    if bool(space.collides(projected.q[None])[0]):
        return NearbyPoint(False, q, "projects into a collision")
    return NearbyPoint(True, projected.q, "")
