"""Plan one segment on its constraint manifold with OMPL (projected state space + RRTConnect).

The constraint set becomes one ``ob.Constraint``: OMPL's constraints are equalities, so each
inequality term contributes its excess beyond its bound, :math:`\\max(r_j + m, 0)`, with a small
margin :math:`m` so projected states satisfy the constraints strictly rather than within OMPL's
tolerance. Residuals and Jacobians come from the constraint objects' IK forms
(:func:`arc_editor.planning.projection.constraint_rows`). Validity = no collision with the
scene. Every returned path is re-checked independently — densely interpolated, each state
against the constraints' own Boolean tests and the collision world — before it is called a
success.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arc_editor.constraints.base import Constraint
from arc_editor.planning.projection import constraint_rows
from arc_editor.robot import Sawyer

PLAN_MARGIN = 2e-3
"""How far inside their bounds projected states are pushed (rad or m)."""


class PlanResult(NamedTuple):
    """A planned segment, or why there is none (never a partial path labelled success)."""

    success: bool
    reason: str
    q: NDArray[np.float64]
    """The densely interpolated path (N, 7); empty when planning failed."""
    planning_time_s: float
    compliance: float
    """Fraction of path states satisfying every constraint (no tolerance)."""


def _ompl():  # imported lazily: OMPL prints and is heavy, and only planning needs it
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    ou.setLogLevel(ou.LogLevel.LOG_WARN)
    return ob, og, ou


_SEEDED: list[int] = []


def _seed_once(ou: object, seed: int) -> None:
    """Seed OMPL's process-wide RNG before its first use (it cannot be re-seeded afterwards:
    plans after the first one in a process are therefore not repeatable — an OMPL limit)."""
    if not _SEEDED:
        ou.RNG.setSeed(int(seed) + 1)  # type: ignore[attr-defined]  # OMPL rejects seed 0
        _SEEDED.append(seed)


def path_compliance(
    robot: Sawyer, constraints: Sequence[Constraint], qs: NDArray[np.float64], scene: object | None
) -> tuple[float, int]:
    """Fraction of states meeting every constraint's Boolean test, and colliding states."""
    if len(qs) == 0:
        return 0.0, 0
    positions, quaternions = robot.fk_pose(qs)
    ok = np.ones(len(qs), dtype=bool)
    for constraint in constraints:
        ok &= constraint.test(positions, quaternions)
    collisions = int(np.sum(robot.in_collision(qs, scene))) if scene is not None else 0
    return float(np.mean(ok)), collisions


def plan_segment(
    robot: Sawyer,
    constraints: Sequence[Constraint],
    q_start: ArrayLike,
    q_goal: ArrayLike,
    *,
    scene: object | None = None,
    time_limit: float = 5.0,
    seed: int = 0,
    margin: float = PLAN_MARGIN,
) -> PlanResult:
    """Plan from ``q_start`` to ``q_goal`` while every constraint holds (RRTConnect)."""
    ob, og, ou = _ompl()
    start_q = np.asarray(q_start, dtype=float)
    goal_q = np.asarray(q_goal, dtype=float)
    for label, q in (("start", start_q), ("goal", goal_q)):
        compliance, hits = path_compliance(robot, constraints, q[None, :], scene)
        if compliance < 1.0:
            return PlanResult(
                False,
                f"the {label} state violates the segment's constraints",
                np.zeros((0, 7)),
                0.0,
                0.0,
            )
        if hits:
            return PlanResult(
                False, f"the {label} state is in collision", np.zeros((0, 7)), 0.0, 0.0
            )
    terms = constraint_rows(robot, constraints, start_q)[0].size

    class Excess(ob.Constraint):
        def __init__(self) -> None:
            super().__init__(robot.dof, max(terms, 1), 1e-4)

        def function(self, x, out) -> None:
            values, _ = constraint_rows(robot, constraints, np.asarray(x))
            out[:] = np.maximum(values + margin, 0.0) if values.size else 0.0

        def jacobian(self, x, out) -> None:
            values, rows = constraint_rows(robot, constraints, np.asarray(x))
            out[:, :] = 0.0
            if values.size:
                active = values + margin > 0.0
                out[active, :] = rows[active]

    space = ob.RealVectorStateSpace(robot.dof)
    bounds = ob.RealVectorBounds(robot.dof)
    for joint in range(robot.dof):
        bounds.setLow(joint, float(robot.joint_limits.lower[joint]))
        bounds.setHigh(joint, float(robot.joint_limits.upper[joint]))
    space.setBounds(bounds)
    constraint = Excess()
    constrained = ob.ProjectedStateSpace(space, constraint)
    information = ob.ConstrainedSpaceInformation(constrained)
    setup = og.SimpleSetup(information)

    def valid(state) -> bool:
        q = np.array([state[i] for i in range(robot.dof)])
        return scene is None or not robot.in_collision(q, scene)

    setup.setStateValidityChecker(valid)
    start, goal = information.allocState(), information.allocState()
    start.copy([float(v) for v in start_q])
    goal.copy([float(v) for v in goal_q])
    setup.setStartAndGoalStates(start, goal)
    setup.setPlanner(og.RRTConnect(information))
    _seed_once(ou, seed)
    began = time.perf_counter()
    solved = setup.solve(float(time_limit))
    elapsed = time.perf_counter() - began
    if not solved or not setup.haveExactSolutionPath():
        return PlanResult(
            False, f"no path found within {time_limit:.1f} s", np.zeros((0, 7)), elapsed, 0.0
        )
    setup.simplifySolution()
    path = setup.getSolutionPath()
    path.interpolate()
    qs = np.array(
        [[path.getState(k)[i] for i in range(robot.dof)] for k in range(path.getStateCount())]
    )
    compliance, hits = path_compliance(robot, constraints, qs, scene)
    if hits:
        return PlanResult(
            False, f"the re-check found {hits} colliding states", qs, elapsed, compliance
        )
    if compliance < 1.0:
        return PlanResult(
            False,
            f"the re-check found {1 - compliance:.1%} of states off the constraints",
            qs,
            elapsed,
            compliance,
        )
    return PlanResult(True, "", qs, elapsed, compliance)
