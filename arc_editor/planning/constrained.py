"""Plan one segment on its constraint manifold, re-check it, and say why when there is none.

Two planners grow the path between two states on the segment's constraints: ``"cbirrt"``
(:mod:`arc_editor.planning.cbirrt`, whose samples may come from the demonstrations) and
``"ompl"`` — OMPL's RRTConnect (or ``"ompl:RRT"``, ``"ompl:KPIECE1"``, …) on a
``ProjectedStateSpace`` + ``ConstrainedSpaceInformation``, the constraint set as one
``ob.Constraint`` whose inequality terms contribute their excess
beyond the bound plus a small margin, :math:`\\max(r_j + m, 0)`, so projected states satisfy
the constraints strictly rather than within OMPL's tolerance. OMPL samples uniformly only (its
Python bindings cannot install a state sampler on a state space).

End states off the constraints (intersection points taken straight from a keyframe
distribution, thesis §4.3.4) are admitted with a *relaxed tolerance*: when their projection onto
the segment's constraints lies within ``relaxed_distance`` (∞-norm in configuration space), the
planner runs from the projection and the straight bridge to the original state is kept in the
path — off the manifold, and counted as such by the compliance (A2F).

Every returned path is re-checked independently — densely interpolated at ``CHECK_SPACING`` ×
the space's resolution, each state against the constraints' own Boolean tests and the collision
world — before it is called a success; only the declared bridges may be off the constraints.
On the Sawyer the collision re-check is the *verdict*: every straight motion between the
path's states certified free with exact FCL geometry, self-collision included
(:meth:`SawyerSpace.colliding_motions`); the search itself uses MuJoCo's faster convex geoms.

A plan given a :class:`~arc_editor.planning.cancel.CancelToken` stops soon after it is cancelled
and raises :class:`~arc_editor.errors.PlanningCancelled`. OMPL's planners consult their
termination condition only once per iteration, and one RRTConnect iteration on a projected space
can run thousands of Python constraint evaluations, so the constraint and validity callbacks
check the token too: the exception raised inside them crosses OMPL's C++ loop (nanobind passes
it through intact) and ends ``solve`` at once.
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arc_editor.constraints.base import Constraint
from arc_editor.errors import PlanningError
from arc_editor.lfd.joint_path import JointPath
from arc_editor.planning.cancel import CancelToken, token_or_never
from arc_editor.planning.cbirrt import (
    CHECK_SPACING,
    Sampler,
    TreePath,
    plan_tree,
    shortcut,
    uniform_sampler,
)
from arc_editor.planning.projection import project_nearby, project_onto
from arc_editor.planning.space import PlanningSpace, SawyerSpace, densify
from arc_editor.robot import Sawyer

if TYPE_CHECKING:
    from arc_editor.scene import Scene

PLAN_MARGIN = 2e-3
"""How far inside their bounds projected states are pushed (in the terms' units: rad, m, px)."""

OMPL_PLANNERS = ("RRTConnect", "RRT", "KPIECE1", "BKPIECE1", "LBKPIECE1")
"""OMPL geometric planners usable here: single-threaded (PRM's roadmap threads cannot call the
Python constraint) and working on a constrained state space."""
PLANNERS = ("cbirrt", "ompl", *(f"ompl:{name}" for name in OMPL_PLANNERS))
"""``"ompl"`` is ``"ompl:RRTConnect"``."""


class PlanResult(NamedTuple):
    """A planned segment, or why there is none (never a partial path labelled success)."""

    success: bool
    reason: str
    path: JointPath
    """The densely interpolated path, all of segment 0, ``compliant`` where the segment's
    constraints hold (the re-check's tests); empty when no path was found."""
    planning_time_s: float
    compliance: float
    """Fraction of path states satisfying every constraint of the segment (no tolerance)."""
    relaxed_states: int = 0
    """States on bridges to off-manifold end states (relaxed tolerance)."""
    samples: int = 0
    """Configurations the planner's sampler drew (CBiRRT; 0 when the direct walk sufficed)."""
    constraint_ids: frozenset[str] = frozenset()
    """The constraints the segment was planned on."""


def _ompl(seed: int):  # imported lazily: OMPL prints and is heavy, and only planning needs it
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    ou.setLogLevel(ou.LogLevel.LOG_WARN)
    _seed_once(ou, seed)  # before any OMPL object exists: each planner starts its own RNG
    return ob, og, ou


_SEEDED: list[int] = []


def _seed_once(ou: object, seed: int) -> None:
    """Seed OMPL's process-wide RNG before its first use (it cannot be re-seeded afterwards:
    OMPL plans after the first one in a process are therefore not repeatable — an OMPL limit)."""
    if not _SEEDED:
        ou.RNG.setSeed(int(seed) + 1)  # type: ignore[attr-defined]  # OMPL rejects seed 0
        _SEEDED.append(seed)


def path_compliance(
    robot: Sawyer, constraints: Sequence[Constraint], qs: NDArray[np.float64], scene: Scene | None
) -> tuple[float, int]:
    """Fraction of states meeting every constraint's Boolean test, and colliding states
    (exact FCL geometry, self-collision included)."""
    if len(qs) == 0:
        return 0.0, 0
    space = SawyerSpace(robot, {c.id: c for c in constraints}, scene)
    holds = space.holds(space.constraint_ids(), qs)
    if space.world is None:
        return float(np.mean(holds)), 0
    return float(np.mean(holds)), int(np.sum(space.world.in_collision(np.atleast_2d(qs))))


def ompl_tree(
    space: PlanningSpace,
    ids: frozenset[str],
    start: NDArray[np.float64],
    goal: NDArray[np.float64],
    *,
    time_limit: float,
    seed: int,
    margin: float,
    planner: str = "RRTConnect",
    cancel: CancelToken | None = None,
) -> TreePath:
    """An OMPL planner (RRTConnect by default) on the projected state space of ``ids``.

    Raises:
        PlanningCancelled: ``cancel`` was cancelled (checked by the termination condition and in
            every constraint and validity callback).
    """
    token = token_or_never(cancel)
    token.check()
    ob, og, _ = _ompl(seed)
    terms = space.terms(ids, start).value.size

    class Excess(ob.Constraint):
        def __init__(self) -> None:
            super().__init__(space.dof, max(terms, 1), 1e-4)

        def function(self, x, out) -> None:
            token.check()
            values = space.terms(ids, np.asarray(x)).value
            out[:] = np.maximum(values + margin, 0.0) if values.size else 0.0

        def jacobian(self, x, out) -> None:
            token.check()
            values, rows = space.terms(ids, np.asarray(x))
            out[:, :] = 0.0
            if values.size:
                active = values + margin > 0.0
                out[active, :] = rows[active]

    ambient = ob.RealVectorStateSpace(space.dof)
    bounds = ob.RealVectorBounds(space.dof)
    for k in range(space.dof):
        bounds.setLow(k, float(space.lower[k]))
        bounds.setHigh(k, float(space.upper[k]))
    ambient.setBounds(bounds)
    constrained = ob.ProjectedStateSpace(ambient, Excess())
    information = ob.ConstrainedSpaceInformation(constrained)
    setup = og.SimpleSetup(information)

    def valid(state) -> bool:
        token.check()
        q = np.array([state[i] for i in range(space.dof)])
        return not bool(space.collides(q[None])[0])

    setup.setStateValidityChecker(valid)
    start_state, goal_state = information.allocState(), information.allocState()
    start_state.copy([float(v) for v in start])
    goal_state.copy([float(v) for v in goal])
    setup.setStartAndGoalStates(start_state, goal_state)
    setup.setPlanner(getattr(og, planner)(information))
    stop = ob.plannerOrTerminationCondition(
        ob.timedPlannerTerminationCondition(float(time_limit)),  # the limit solve(time) sets
        ob.PlannerTerminationCondition(lambda: token.cancelled),
    )
    solved = setup.solve(stop)
    token.check()  # a cancel seen by the termination condition alone ends solve unsolved
    if not solved or not setup.haveExactSolutionPath():
        return TreePath(
            False, np.zeros((0, space.dof)), 0, f"no path found within {time_limit:.1f} s"
        )
    setup.simplifySolution()
    path = setup.getSolutionPath()
    path.interpolate()
    waypoints = np.array(
        [[path.getState(k)[i] for i in range(space.dof)] for k in range(path.getStateCount())]
    )
    return TreePath(True, waypoints, path.getStateCount(), "")


def _fail(reason: str, began: float, dof: int, ids: frozenset[str], samples: int = 0) -> PlanResult:
    """No path: the reason, the time spent, an empty path."""
    return PlanResult(
        False, reason, JointPath.empty(dof), time.perf_counter() - began, 0.0, 0, samples, ids
    )


def _settle(
    space: PlanningSpace,
    ids: frozenset[str],
    waypoints: NDArray[np.float64],
    margin: float,
    cancel: CancelToken,
) -> NDArray[np.float64]:
    """Densify between on-manifold waypoints at half the resolution and project the in-between
    states back (a straight chord of a curved manifold leaves it by a little). A state moves by
    at most a quarter of the resolution, so consecutive states stay within one resolution; states
    that do not project stay as they are and the re-check reports them."""
    dense = densify(waypoints, CHECK_SPACING * space.resolution)
    settled = dense.copy()
    off = np.flatnonzero(~space.holds(ids, dense))
    for k in off:
        cancel.check()
        if k == 0 or k == len(dense) - 1:
            continue
        projected = project_onto(
            space, ids, dense[k], margin=margin, max_iterations=30, cancel=cancel
        )
        if (
            projected.converged
            and np.max(np.abs(projected.q - dense[k])) <= 0.25 * space.resolution
        ):
            settled[k] = projected.q
    return settled


def plan_segment(
    space: PlanningSpace,
    ids: Iterable[str],
    q_start: ArrayLike,
    q_goal: ArrayLike,
    *,
    planner: str = "cbirrt",
    sampler: Sampler | None = None,
    time_limit: float = 5.0,
    seed: int = 0,
    margin: float = PLAN_MARGIN,
    relaxed_distance: float = 0.0,
    step: float | None = None,
    shortcut_attempts: int = 40,
    shortcut_time: float = 5.0,
    max_iterations: int | None = None,
    cancel: CancelToken | None = None,
) -> PlanResult:
    """Plan from ``q_start`` to ``q_goal`` while the constraints ``ids`` hold.

    Deterministic given ``seed`` with the CBiRRT planner unless a clock runs out: the planning
    ``time_limit`` (then it is a failure) or the ``shortcut_time`` safety cap on the
    ``shortcut_attempts`` random shortcuts. ``max_iterations`` replaces both clocks by an
    iteration budget (CBiRRT: that many sampler draws, then every shortcut attempt), so the
    result depends on ``seed`` alone (the benchmarks' mode); OMPL, whose random generator is
    process-wide and cannot be re-seeded, still stops on ``time_limit``.

    Raises:
        PlanningError: an unknown planner or constraint id, states of the wrong size, or a
            ``max_iterations`` below 1.
        PlanningCancelled: ``cancel`` was cancelled before or during the plan (no result then).
    """
    token = token_or_never(cancel)
    token.check()
    began = time.perf_counter()
    ids = frozenset(ids)
    if planner not in PLANNERS:
        raise PlanningError(f"planner must be one of {PLANNERS}, got {planner!r}")
    if max_iterations is not None and max_iterations < 1:
        raise PlanningError(f"max_iterations must be at least 1, got {max_iterations}")
    if planner.startswith("ompl") and sampler is not None:
        raise PlanningError(
            "OMPL's Python bindings cannot take a biased state sampler; use planner 'cbirrt'"
        )
    ends = []
    for label, value in (("start", q_start), ("goal", q_goal)):
        q = np.asarray(value, dtype=float)
        if q.shape != (space.dof,) or not np.all(np.isfinite(q)):
            raise PlanningError(f"the {label} state must be {space.dof} finite numbers, got {q!r}")
        ends.append(q)
    start, goal = ends
    space.terms(ids, start)  # unknown ids raise here, before any work
    anchors = []
    for label, q in (("start", start), ("goal", goal)):
        if bool(space.collides(q[None])[0]):
            return _fail(f"the {label} state is in collision", began, space.dof, ids)
        if bool(space.holds(ids, q)[0]):
            anchors.append(q)
            continue
        if relaxed_distance <= 0.0:
            reason = f"the {label} state violates the segment's constraints"
            return _fail(reason, began, space.dof, ids)
        near = project_nearby(
            space,
            ids,
            q,
            tolerance=relaxed_distance,
            margin=margin,
            tolerance_name="relaxed tolerance",
            cancel=token,
        )
        if not near.ok:
            reason = f"the {label} state violates the segment's constraints and {near.reason}"
            return _fail(reason, began, space.dof, ids)
        anchors.append(near.q)
    rng = np.random.default_rng(seed)
    step = 2.0 * space.resolution if step is None else float(step)
    remaining = max(time_limit - (time.perf_counter() - began), 1e-3)
    budgeted = max_iterations is not None and not planner.startswith("ompl")
    if planner.startswith("ompl"):
        tree = ompl_tree(
            space,
            ids,
            anchors[0],
            anchors[1],
            time_limit=remaining,
            seed=seed,
            margin=margin,
            planner=planner.partition(":")[2] or "RRTConnect",
            cancel=token,
        )
    else:
        tree = plan_tree(
            space,
            ids,
            anchors[0],
            anchors[1],
            sampler=sampler or uniform_sampler(space),
            rng=rng,
            time_limit=None if budgeted else remaining,
            step=step,
            margin=margin,
            max_iterations=max_iterations,
            cancel=token,
        )
    if not tree.found:
        return _fail(tree.reason, began, space.dof, ids, tree.samples)
    waypoints = tree.waypoints
    if shortcut_attempts > 0 and planner == "cbirrt":
        waypoints = shortcut(
            space,
            ids,
            waypoints,
            rng=rng,
            step=step,
            margin=margin,
            attempts=shortcut_attempts,
            time_limit=None if budgeted else shortcut_time,
            cancel=token,
        )
    core = _settle(space, ids, waypoints, margin, token)
    core_hits = space.collides(core)
    if waypoints is not tree.waypoints and bool(np.any(core_hits)):
        # settling moved a shortcut's state into an obstacle: fall back to the tree's own path
        core = _settle(space, ids, tree.waypoints, margin, token)
        core_hits = space.collides(core)
    # straight bridges to off-manifold end states (relaxed tolerance), empty for on-manifold ones
    spacing = CHECK_SPACING * space.resolution
    no_bridge = np.zeros((0, space.dof))
    before = (
        no_bridge
        if np.array_equal(anchors[0], start)
        else densify(np.vstack([start, anchors[0]]), spacing)[:-1]
    )
    after = (
        no_bridge
        if np.array_equal(anchors[1], goal)
        else densify(np.vstack([anchors[1], goal]), spacing)[1:]
    )
    qs = np.vstack([before, core, after])
    holds = space.holds(ids, qs)
    hits = int(np.sum(core_hits)) + int(np.sum(space.collides(np.vstack([before, after]))))
    relaxed = len(before) + len(after)
    result = PlanResult(
        True,
        "",
        JointPath.single_segment(qs, holds),
        time.perf_counter() - began,
        float(np.mean(holds)),
        relaxed,
        tree.samples,
        ids,
    )
    if hits:
        return result._replace(success=False, reason=f"the re-check found {hits} colliding states")
    if isinstance(space, SawyerSpace):
        motions = space.colliding_motions(qs)
        if motions:
            index, first = motions[0]
            return result._replace(
                success=False,
                reason=f"the certified re-check found {len(motions)} colliding motions (first: "
                f"{first.link} against {first.obstacle} between states {index} and {index + 1})",
            )
    core_holds = holds[len(before) : len(before) + len(core)]
    if not core_holds.all():
        return result._replace(
            success=False,
            reason=f"the re-check found {1 - float(np.mean(core_holds)):.1%} of the planned states "
            "off the constraints",
        )
    return result
