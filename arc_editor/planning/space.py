"""What a planner needs to know about an agent: one protocol, two agents (Sawyer, 2D holonomic).

IPD-Relaxation, the segment planners and the metrics work on any :class:`PlanningSpace`: the
Sawyer in a scene with pose constraints (:class:`SawyerSpace`, thesis Domain III) or the planar
agent of Domain II (:mod:`arc_editor.domains.agent2d`). Constraints are referred to by id; each
space owns its constraint objects, which stay the single source of truth for the Boolean test
(``holds``) and for the residual terms with their Jacobians (``terms``: :math:`r(q) \\le 0`
where satisfied, one row per term).
"""

from __future__ import annotations

import itertools
import threading
from collections.abc import Iterable, Mapping
from typing import TYPE_CHECKING, NamedTuple, Protocol, TypeVar

import numpy as np
from numpy.typing import NDArray
from sklearn.neighbors import KernelDensity

from arc_editor.constraints.base import Constraint
from arc_editor.errors import PlanningError
from arc_editor.robot import CollisionWorld, Sawyer
from arc_editor.robot.certify import MotionVerdict

if TYPE_CHECKING:
    from arc_editor.scene import Scene

C = TypeVar("C")

__all__ = [
    "CandidateDistance",
    "PlanningError",
    "PlanningKeyframe",
    "PlanningProblem",
    "PlanningSpace",
    "SawyerSpace",
    "TermRows",
    "densify",
    "select_constraints",
]


class TermRows(NamedTuple):
    """Constraint terms :math:`r(q)` (k,) — satisfied where :math:`\\le 0` — and
    :math:`\\partial r / \\partial q` (k, dof)."""

    value: NDArray[np.float64]
    jacobian: NDArray[np.float64]


class CandidateDistance(NamedTuple):
    """Task-space distances of ``q`` to a keyframe candidate (position, orientation) and their
    q-gradients (2, dof): the keyframe terms of Omega Optimization (thesis eq. 4.6)."""

    value: NDArray[np.float64]
    gradient: NDArray[np.float64]


class PlanningSpace(Protocol):
    """An agent's configuration space with its constraints, obstacles and task space."""

    dof: int
    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    resolution: float
    """Largest configuration step of a dense path (paths are checked at this spacing)."""
    task_unit: str
    """Unit of :meth:`task_points` distances, for reports (``"m"``, ``"px"``)."""

    def constraint_ids(self) -> frozenset[str]: ...

    def terms(self, ids: Iterable[str], q: NDArray[np.float64]) -> TermRows: ...

    def holds(self, ids: Iterable[str], qs: NDArray[np.float64]) -> NDArray[np.bool_]: ...

    def collides(self, qs: NDArray[np.float64]) -> NDArray[np.bool_]: ...

    def task_points(self, qs: NDArray[np.float64]) -> NDArray[np.float64]: ...

    def candidate_distance(
        self, q: NDArray[np.float64], candidate: NDArray[np.float64]
    ) -> CandidateDistance: ...


class PlanningKeyframe(NamedTuple):
    """One keyframe of a learned skill as the planner sees it.

    ``constraint_ids`` is what the keyframe must satisfy (at a constraint transition, under the
    both-sides rule, the union of the sets before and after it); ``points`` are the
    demonstrations' configurations in its window (M, dof) and ``kde`` their distribution, from
    which intersection-point candidates (transition keyframes) and biased planner samples
    (intermediate keyframes) are drawn.
    """

    index: int
    boundary: bool
    constraint_ids: frozenset[str]
    points: NDArray[np.float64]
    kde: KernelDensity


class PlanningProblem(NamedTuple):
    """A sequential manifold planning problem: an agent and the keyframes of a skill.

    ``start``/``goal`` fix the end states (Domain II gives them); when ``None`` the first and
    last keyframes provide them like any other intersection point.
    """

    space: PlanningSpace
    keyframes: list[PlanningKeyframe]
    start: NDArray[np.float64] | None = None
    goal: NDArray[np.float64] | None = None
    name: str = ""


def select_constraints(constraints: Mapping[str, C], ids: Iterable[str]) -> list[C]:
    """The constraints named ``ids``, in id order; an unknown id is a :class:`PlanningError`."""
    chosen = []
    for name in sorted(ids):
        if name not in constraints:
            raise PlanningError(
                f"constraint {name!r} is not defined (known: {sorted(constraints)})"
            )
        chosen.append(constraints[name])
    return chosen


def densify(qs: NDArray[np.float64], resolution: float) -> NDArray[np.float64]:
    """Straight lines between consecutive states, no step longer than ``resolution`` (∞-norm)."""
    qs = np.asarray(qs, dtype=float)
    if len(qs) < 2:
        return qs.copy()
    pieces = [qs[:1]]
    for a, b in itertools.pairwise(qs):
        steps = max(1, int(np.ceil(np.max(np.abs(b - a)) / resolution)))
        t = np.linspace(0.0, 1.0, steps + 1)[1:, None]
        pieces.append(a + t * (b - a))
    return np.vstack(pieces)


class SawyerSpace:
    """The Sawyer's joint space in a scene, with pose constraints on the ``right_hand`` frame.

    ``terms`` are the constraints' IK forms (same zero sets as their Boolean tests) chained
    through the world Jacobian by :meth:`Constraint.ik_rows`, as the teleop assist does;
    ``collides`` uses the scene's collision world (:meth:`CollisionWorld.for_scene`, got once
    here; none without a scene) through MuJoCo's convex geoms for the scene and FCL for
    self-collision — the search's inner loop, faster than the exact scene check;
    :meth:`colliding_motions` is the *verdict* a finished plan is re-checked
    with (exact FCL geometry, self-collision, certified between states); the task space is the
    tool position in metres.
    """

    task_unit = "m"
    candidate_scale = (0.05, 0.25)
    """Omega Optimization's length scales of the candidate terms: 5 cm, ≈14°."""

    def __init__(
        self,
        robot: Sawyer,
        constraints: Mapping[str, Constraint],
        scene: Scene | None = None,
        *,
        resolution: float = 0.05,
    ) -> None:
        self.robot = robot
        self.constraints = dict(constraints)
        self.scene = scene
        self.world = None if scene is None else CollisionWorld.for_scene(robot, scene)
        self.dof = robot.dof
        self.lower = np.asarray(robot.joint_limits.lower, dtype=float)
        self.upper = np.asarray(robot.joint_limits.upper, dtype=float)
        self.resolution = float(resolution)
        self._chosen: dict[frozenset[str], list[Constraint]] = {}
        self._last = threading.local()

    def constraint_ids(self) -> frozenset[str]:
        return frozenset(self.constraints)

    def _lookup(self, ids: Iterable[str]) -> list[Constraint]:
        if not isinstance(ids, frozenset):
            return select_constraints(self.constraints, ids)
        chosen = self._chosen.get(ids)
        if chosen is None:
            chosen = self._chosen[ids] = select_constraints(self.constraints, ids)
        return chosen

    def terms(self, ids: Iterable[str], q: NDArray[np.float64]) -> TermRows:
        chosen = self._lookup(ids)
        if not chosen:
            return TermRows(np.zeros(0), np.zeros((0, self.dof)))
        q = np.asarray(q, dtype=float)
        position, quaternion, jacobian = self.robot.fk_pose_jacobian(q)
        self._last.pose = (q.tobytes(), position, quaternion)
        values, rows = [], []
        for constraint in chosen:
            value, row = constraint.ik_rows(position, quaternion, jacobian)
            values.append(value)
            rows.append(row)
        return TermRows(np.concatenate(values), np.vstack(rows))

    def holds(self, ids: Iterable[str], qs: NDArray[np.float64]) -> NDArray[np.bool_]:
        qs = np.atleast_2d(qs)
        ok = np.ones(len(qs), dtype=bool)
        chosen = self._lookup(ids)
        if chosen and len(qs):
            positions, quaternions = self._poses(qs)
            for constraint in chosen:
                ok &= constraint.test(positions, quaternions)
        return ok

    def _poses(self, qs: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Tool poses of ``qs`` (N, 7); one configuration that :meth:`terms` was just asked
        about on this thread reuses its pose (a projection tests where it has converged)."""
        last = getattr(self._last, "pose", None)
        if len(qs) == 1 and last is not None and last[0] == np.asarray(qs[0], float).tobytes():
            return last[1][None], last[2][None]
        return self.robot.fk_pose(qs)

    def collides(self, qs: NDArray[np.float64]) -> NDArray[np.bool_]:
        qs = np.atleast_2d(qs)
        if self.world is None or len(qs) == 0:
            return np.zeros(len(qs), dtype=bool)
        hull = np.atleast_1d(np.asarray(self.world.in_collision_hull(qs), dtype=bool))
        return hull | np.atleast_1d(np.asarray(self.world.self_collision(qs), dtype=bool))

    def colliding_motions(self, qs: NDArray[np.float64]) -> list[tuple[int, MotionVerdict]]:
        """The certified verdicts on the straight motions between consecutive states of ``qs``
        that collide, with each one's segment index (empty: the whole path is certified free).
        A single state is checked as a motion of length zero."""
        qs = np.atleast_2d(qs)
        if self.world is None or len(qs) == 0:
            return []
        if len(qs) == 1:
            qs = np.vstack([qs, qs])
        verdicts = self.world.path_verdicts(qs)
        return [(index, v) for index, v in enumerate(verdicts) if not v.free]

    def task_points(self, qs: NDArray[np.float64]) -> NDArray[np.float64]:
        positions, _ = self.robot.fk_pose(np.atleast_2d(qs))
        return positions

    def candidate_distance(
        self, q: NDArray[np.float64], candidate: NDArray[np.float64]
    ) -> CandidateDistance:
        """Tool distance (m) and geodesic angle (rad) to the candidate's pose, with gradients.

        For the angle :math:`\\theta` of :math:`E = R R_c^\\top` and a world angular velocity
        :math:`\\omega`, :math:`\\dot\\theta = a^\\top \\omega` with :math:`a` the unit axis of
        :math:`E`, so :math:`\\partial\\theta/\\partial q = a^\\top J_\\omega`.
        """
        transforms = self.robot.fk(np.vstack([q, candidate]))
        jacobian = self.robot.jacobian(q)
        offset = transforms[0, :3, 3] - transforms[1, :3, 3]
        distance = float(np.linalg.norm(offset))
        d_position = (offset / distance) @ jacobian[:3] if distance > 1e-12 else np.zeros(self.dof)
        relative = transforms[0, :3, :3] @ transforms[1, :3, :3].T
        cos_angle = np.clip((np.trace(relative) - 1.0) / 2.0, -1.0, 1.0)
        angle = float(np.arccos(cos_angle))
        axis = np.array(
            [
                relative[2, 1] - relative[1, 2],
                relative[0, 2] - relative[2, 0],
                relative[1, 0] - relative[0, 1],
            ]
        )
        norm = np.linalg.norm(axis)
        d_angle = (axis / norm) @ jacobian[3:] if norm > 1e-9 else np.zeros(self.dof)
        return CandidateDistance(np.array([distance, angle]), np.vstack([d_position, d_angle]))
