"""The planning space of the Domain II agent, for the generic planners of
:mod:`arc_editor.planning`.

Collision objects are not used in Domain II (thesis §4.4.2.1): :meth:`AgentSpace.collides` is
always ``False``.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import numpy as np
from numpy.typing import NDArray

from arc_editor.domains.agent2d.constraints import (
    _TINY,
    HEADING_CHART_DEG,
    LineConstraint2D,
    domain2_constraints,
    heading_difference,
)
from arc_editor.errors import PlanningError
from arc_editor.planning.space import CandidateDistance, TermRows, select_constraints

WORLD_SIZE_PX = (1800.0, 1000.0)
"""Width and height of the cairo_2d_sim world (px)."""
RESOLUTION_PX = 10.0
"""Dense-path spacing: the thesis's extension distance 10 (∞-norm, so also 10° of heading)."""


class AgentSpace:
    """The :class:`~arc_editor.planning.space.PlanningSpace` of the Domain II agent.

    State :math:`q = (x, y, \\theta)`: x ∈ [0, 1800] px, y ∈ [0, 1000] px, θ ∈ [180, 540] deg
    (the heading chart :data:`~.constraints.HEADING_CHART_DEG`). No obstacles. The task space
    is (x, y) in px; :meth:`candidate_distance` is the (xy distance px, |wrapped heading
    difference| deg) pair.
    """

    dof = 3
    task_unit = "px"

    def __init__(
        self,
        constraints: Mapping[str, LineConstraint2D] | Iterable[LineConstraint2D] | None = None,
        *,
        resolution: float = RESOLUTION_PX,
        world_size: tuple[float, float] = WORLD_SIZE_PX,
    ) -> None:
        if constraints is None:
            constraints = domain2_constraints()
        if isinstance(constraints, Mapping):
            for key, constraint in constraints.items():
                if key != constraint.id:
                    raise PlanningError(f"constraint {constraint.id!r} is filed under {key!r}")
            self.constraints = dict(constraints)
        else:
            self.constraints = {}
            for constraint in constraints:
                if constraint.id in self.constraints:
                    raise PlanningError(f"constraint id {constraint.id!r} is given twice")
                self.constraints[constraint.id] = constraint
        if not resolution > 0:
            raise PlanningError(f"resolution must be positive, got {resolution!r}")
        self.resolution = float(resolution)
        self.lower = np.array([0.0, 0.0, HEADING_CHART_DEG[0]])
        self.upper = np.array([float(world_size[0]), float(world_size[1]), HEADING_CHART_DEG[1]])

    def constraint_ids(self) -> frozenset[str]:
        return frozenset(self.constraints)

    def _lookup(self, ids: Iterable[str]) -> list[LineConstraint2D]:
        return select_constraints(self.constraints, ids)

    def terms(self, ids: Iterable[str], q: NDArray[np.float64]) -> TermRows:
        """Every chosen constraint's rows (sorted by id), stacked."""
        chosen = self._lookup(ids)
        if not chosen:
            return TermRows(np.zeros(0), np.zeros((0, self.dof)))
        parts = [constraint.terms(q) for constraint in chosen]
        return TermRows(
            np.concatenate([p.value for p in parts]), np.vstack([p.jacobian for p in parts])
        )

    def holds(self, ids: Iterable[str], qs: NDArray[np.float64]) -> NDArray[np.bool_]:
        qs = np.atleast_2d(np.asarray(qs, dtype=float))
        ok = np.ones(len(qs), dtype=bool)
        for constraint in self._lookup(ids):
            if len(qs):
                ok &= constraint.test(qs)
        return ok

    def collides(self, qs: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Always ``False``: Domain II has no collision objects (thesis §4.4.2.1)."""
        return np.zeros(len(np.atleast_2d(qs)), dtype=bool)

    def task_points(self, qs: NDArray[np.float64]) -> NDArray[np.float64]:
        """(x, y) px of each state (N, 2)."""
        return np.atleast_2d(np.asarray(qs, dtype=float))[:, :2].copy()

    def candidate_distance(
        self, q: NDArray[np.float64], candidate: NDArray[np.float64]
    ) -> CandidateDistance:
        """(‖xy − xy_c‖ px, |wrap(θ − θ_c)| deg) and their gradients (2, 3).

        :math:`\\partial\\lVert\\Delta\\rVert/\\partial(x, y) = \\Delta/\\lVert\\Delta\\rVert`
        (zero at Δ = 0); :math:`\\partial|e|/\\partial\\theta = \\operatorname{sign}(e)`.
        """
        q = np.asarray(q, dtype=float).reshape(3)
        candidate = np.asarray(candidate, dtype=float).reshape(3)
        offset = q[:2] - candidate[:2]
        distance = float(np.linalg.norm(offset))
        gradient = np.zeros((2, 3))
        if distance > _TINY:
            gradient[0, :2] = offset / distance
        error = float(heading_difference(q[2], candidate[2]))
        gradient[1, 2] = 1.0 if error >= 0.0 else -1.0
        return CandidateDistance(np.array([distance, abs(error)]), gradient)
