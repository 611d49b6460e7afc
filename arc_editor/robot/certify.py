"""Certified joint-space motions: conservative advancement on FCL distances, no sampled steps.

A motion checked at samples ``step`` apart can step over an obstacle thinner than what a link
sweeps in one step (a 3 mm plate at 0.025 rad). Certification instead bounds how far any point of
the robot can move, and compares the bound with the exact FCL distance.

**The bound.** On the straight line :math:`q(t) = q_0 + t\\,\\Delta q`, :math:`t \\in [0, 1]`, a
point :math:`p` fixed on link :math:`k` has velocity
:math:`\\dot p = \\sum_{i \\le k} \\dot q_i\\, a_i \\times (p - o_i)`, a sum over the joints
upstream of the link (axis :math:`a_i` through anchor :math:`o_i`), so
:math:`\\lVert \\dot p \\rVert \\le \\sum_i |\\Delta q_i|\\, d(p, \\text{axis}_i)`. The distance
of :math:`p` from axis :math:`i` changes with the joints between :math:`i` and :math:`k`, but is
bounded for every configuration by the chain (triangle inequality): with :math:`i = j_0 < j_1 <
\\dots < j_m = J` the joints from :math:`i` to the link's own joint :math:`J`,

.. math::
    d(p, \\text{axis}_i) \\le r_{ik} = d(o_{j_1}, \\text{axis}_i)
        + \\sum_{l=1}^{m-1} \\lVert o_{j_{l+1}} - o_{j_l} \\rVert
        + \\max_{p \\in \\text{link } k} \\lVert p - o_J \\rVert,
    \\qquad r_{Jk} = \\max_{p \\in \\text{link } k} d(p, \\text{axis}_J),

each term a distance between two things fixed in one rigid body (hence a constant, taken from
the model at :math:`q = 0`). The maxima over the geometry are convex functions maximised at
extreme points: a box's corners, a cylinder's end circles (bounded by the end centres plus the
radius), a sphere's centre plus its radius. Integrating, between fractions :math:`t_a < t_b`
every point of link :math:`k` moves at most :math:`(t_b - t_a)\\, c_k` with
:math:`c_k = \\sum_i |\\Delta q_i|\\, r_{ik}`, and two links :math:`a, b` approach each other by at
most :math:`(t_b - t_a)(c_a + c_b)`.

**Certificate.** If link :math:`k` is :math:`D_a` from every obstacle at :math:`t_a` and
:math:`D_b` at :math:`t_b`, every :math:`t` in between is within :math:`(t - t_a) c_k` of the
first pose or :math:`(t_b - t) c_k` of the second; so :math:`D_a + D_b > (t_b - t_a) c_k` (for
every link and every self pair) proves the interval free. Otherwise the interval is split
(in :data:`SPLIT` equal parts: bisection) and searched left part first, so the first
penetrating configuration met is the first contact (to within the floor). Below ``min_step``
(rad, joint ∞-norm) an interval that still cannot be certified is given up; the search goes
on (the approach to a contact always ends in such an interval), and the motion is *colliding* —
``certain`` when a penetration was found after it, ``certain=False`` when none was (a graze
closer than the bound can resolve): conservative, never "free" wrongly.

A path (:meth:`Certifier.path`) is a polyline: a run of its motions is certified at once when
its ends' distances exceed the run's summed bound, since every point of it is within its path
length of either end.

python-fcl's ``continuousCollide`` is not used: it crashes on meshes and ignores rotations.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from typing import TYPE_CHECKING, NamedTuple

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from arc_editor.robot.fcl_world import Clearance, FclWorld
from arc_editor.robot.link_geometry import RobotLink

if TYPE_CHECKING:
    from arc_editor.robot.sawyer import Sawyer
    from arc_editor.scene.model import Scene

MIN_STEP = 1e-4
"""Smallest interval (rad, joint ∞-norm) bisection refines before it gives up and says
"colliding": a link then comes within about 0.1 mm of an obstacle (radii are ≲ 1.3 m)."""

RUN = 8
"""Motions :meth:`Certifier.path` first tries to certify at once (see there)."""

SPLIT = 2
"""Parts an interval that cannot be certified is split into: 2, bisection (measured: 4 parts,
three states per batch, evaluate more states than they save on the Domain III plans)."""

EXACT_WITHIN = 0.05
"""Pairs whose bounds (links' covering balls, obstacles' boxes) are farther apart than this (m)
use that bound as their distance instead of FCL's exact one (see :meth:`FclWorld.clearance`)."""


class MotionVerdict(NamedTuple):
    """The verdict on one straight joint-space motion ``q0 → q1``.

    ``free``: certified collision-free. Otherwise the first contact found: its fraction along
    the motion, configuration, robot link, obstacle (``self/<link>`` for a self-collision) and
    penetration depth; ``certain`` is ``False`` when bisection stopped at the floor without a
    penetration (the clearance there is below what the bound can resolve).
    """

    free: bool
    fraction: float | None = None
    q: NDArray[np.float64] | None = None
    link: str = ""
    obstacle: str = ""
    depth: float = 0.0
    certain: bool = True
    evaluations: int = 0
    clearance: float = float("inf")
    """Smallest distance seen at the evaluated configurations (m)."""


def _geometry_balls(link: RobotLink, xpos: NDArray, xmat: NDArray) -> list[tuple[NDArray, float]]:
    """Balls (world centre, radius) whose union covers the extreme points of the geom."""
    a, b, c = link.size
    rotation = xmat.reshape(3, 3)
    if link.kind == "box":
        corners = np.array(
            [[sx * a, sy * b, sz * c] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]
        )
        return [(xpos + rotation @ corner, 0.0) for corner in corners]
    if link.kind in ("cylinder", "capsule"):
        radius = a if link.kind == "cylinder" else 0.0
        extra = 0.0 if link.kind == "cylinder" else a
        ends = [xpos + rotation @ np.array([0.0, 0.0, s * b]) for s in (-1.0, 1.0)]
        return [(end, radius + extra) for end in ends]
    return [(xpos.copy(), a)]


def _line_distance(point: NDArray, anchor: NDArray, axis: NDArray) -> float:
    offset = point - anchor
    return float(np.linalg.norm(offset - np.dot(offset, axis) * axis))


def link_radii(robot: Sawyer, links: Sequence[RobotLink]) -> NDArray[np.float64]:
    """``r[i, k]``: a bound, valid in every configuration, on the distance of any point of link
    ``k`` from joint ``i``'s axis (0 when joint ``i`` does not move the link); see the module
    docstring for the derivation."""
    model = robot.model
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    anchors, axes = data.xanchor.copy(), data.xaxis.copy()
    radii = np.zeros((robot.dof, len(links)))
    for k, link in enumerate(links):
        chain = []  # joints from the root to the link, root first
        body = int(model.geom_bodyid[link.geom_id])
        while body > 0:
            for joint in range(model.body_jntnum[body]):
                chain.append(int(model.body_jntadr[body]) + joint)
            body = int(model.body_parentid[body])
        chain.reverse()
        if not chain:
            continue
        balls = _geometry_balls(link, data.geom_xpos[link.geom_id], data.geom_xmat[link.geom_id])
        own = chain[-1]
        reach = max(float(np.linalg.norm(c - anchors[own])) + rho for c, rho in balls)
        for position, joint in enumerate(chain):
            if joint >= robot.dof:
                continue
            if joint == own:
                radii[joint, k] = max(
                    _line_distance(c, anchors[own], axes[own]) + rho for c, rho in balls
                )
                continue
            following = chain[position + 1 :]
            bound = _line_distance(anchors[following[0]], anchors[joint], axes[joint])
            bound += sum(
                float(np.linalg.norm(anchors[b] - anchors[a]))
                for a, b in itertools.pairwise(following)
            )
            radii[joint, k] = bound + reach
    return radii


class _Point(NamedTuple):
    """A configuration on a motion: its fraction, its distances, whether it penetrates."""

    t: float
    clearance: Clearance
    colliding: bool


class Certifier:
    """Certifies motions in one :class:`FclWorld` (radii computed once)."""

    def __init__(self, world: FclWorld, min_step: float = MIN_STEP) -> None:
        self.world = world
        self.min_step = float(min_step)
        self.radii = link_radii(world.robot, world.links)
        pairs = np.array(world.self_pairs, dtype=int).reshape(-1, 2)
        self._pair_a, self._pair_b = pairs[:, 0], pairs[:, 1]

    def _covered(self, a: _Point, b: _Point, speeds: NDArray, pair_speeds: NDArray) -> bool:
        span = b.t - a.t
        links = a.clearance.link_scene + b.clearance.link_scene > span * speeds
        pairs = a.clearance.pairs + b.clearance.pairs > span * pair_speeds
        return bool(np.all(links) and np.all(pairs))

    def _verdict(
        self, q: NDArray, t: float, evaluations: int, lowest: float, penetrating: bool
    ) -> MotionVerdict:
        """Colliding at ``q``: its deepest contact; at the onset of a contact (FCL's distance
        says penetrating, its contact query finds none yet) or where the floor was reached
        without a penetration, the nearest pair, ``certain`` saying which."""
        contacts = self.world.contacts(q)
        if contacts:
            deepest = contacts[0]
            return MotionVerdict(
                False,
                t,
                q,
                deepest.robot_link,
                deepest.obstacle,
                deepest.depth,
                True,
                evaluations,
                lowest,
            )
        clearance = self.world.clearance(q)
        return MotionVerdict(
            False, t, q, clearance.link, clearance.obstacle, 0.0, penetrating, evaluations, lowest
        )

    def motion(self, q0: ArrayLike, q1: ArrayLike) -> MotionVerdict:
        """Certify the straight line ``q0 → q1`` (see the module docstring)."""
        start, end = np.asarray(q0, dtype=float), np.asarray(q1, dtype=float)
        first, last = self._points(np.vstack([start, end]))
        return self._motion(start, end, first, last, evaluations=2)

    def _motion(
        self, start: NDArray, end: NDArray, first: _Point, last: _Point, evaluations: int = 0
    ) -> MotionVerdict:
        """Certify ``start → end`` from its ends' known distances (bisection)."""
        delta = end - start
        speeds = np.abs(delta) @ self.radii  # (L,) c_k
        pair_speeds = speeds[self._pair_a] + speeds[self._pair_b]
        first, last = first._replace(t=0.0), last._replace(t=1.0)
        lowest = min(first.clearance.nearest, last.clearance.nearest)
        if first.colliding:
            return self._verdict(start, 0.0, evaluations, lowest, True)
        total = float(np.max(np.abs(delta))) if delta.size else 0.0
        stack = [(first, last)]  # intervals still to certify, leftmost on top
        unresolved: _Point | None = None  # the first interval given up at the floor
        while stack:
            a, b = stack.pop()
            if not b.colliding and self._covered(a, b, speeds, pair_speeds):
                continue
            if (b.t - a.t) * total <= self.min_step:
                if b.colliding:  # a penetration, every earlier interval certified or given up
                    q = start + b.t * delta
                    return self._verdict(q, b.t, evaluations, lowest, True)
                # grazing, or just before a contact: go on, a penetration may follow
                unresolved = unresolved or a
                continue
            # split in SPLIT equal parts, their inner points' distances in one batch
            ts = a.t + (b.t - a.t) * np.arange(1, SPLIT) / SPLIT
            inner = [
                point._replace(t=float(t))
                for point, t in zip(self._points(start + ts[:, None] * delta), ts, strict=True)
            ]
            evaluations += len(inner)
            lowest = min(lowest, *(p.clearance.nearest for p in inner))
            bounds = [a, *inner, b]
            for left, right in reversed(list(itertools.pairwise(bounds))):
                stack.append((left, right))
        if unresolved is not None:
            q = start + unresolved.t * delta
            return self._verdict(q, unresolved.t, evaluations, lowest, False)
        return MotionVerdict(True, evaluations=evaluations, clearance=lowest)

    def _points(self, qs: NDArray) -> list[_Point]:
        """The distances of each state of ``qs``, computed in one batch."""
        return [
            _Point(0.0, c, bool(np.any(c.link_scene <= 0.0) or np.any(c.pairs <= 0.0)))
            for c in self.world.clearances(qs, exact_within=EXACT_WITHIN)
        ]

    def path(self, qs: ArrayLike) -> list[MotionVerdict]:
        """One verdict per consecutive pair of ``qs`` (N, 7).

        A run of motions is certified at once when its ends' distances exceed the run's summed
        bound (every point of a polyline is within its path length of either end). Runs of
        :data:`RUN` motions are tried first, their end states' distances computed in one batch;
        the states inside a run that fails are computed in one batch too, each of its motions
        is tried alone, and the ones that still fail are bisected (:meth:`motion`).
        """
        qs = np.atleast_2d(np.asarray(qs, dtype=float))
        count = len(qs) - 1
        if count < 1:
            return []
        speeds = np.abs(np.diff(qs, axis=0)) @ self.radii  # (S, L): c_k of each motion
        prefix = np.vstack([np.zeros((1, speeds.shape[1])), np.cumsum(speeds, axis=0)])
        ends = [*range(0, count, RUN), count]
        points = dict(zip(ends, self._points(qs[ends]), strict=True))
        verdicts: list[MotionVerdict | None] = [None] * count
        for first, last in itertools.pairwise(ends):
            if self._run_covered(points[first], points[last], prefix[last] - prefix[first]):
                lowest = min(points[first].clearance.nearest, points[last].clearance.nearest)
                verdicts[first:last] = [MotionVerdict(True, clearance=lowest)] * (last - first)
                continue
            inner = list(range(first + 1, last))
            if inner:
                points.update(zip(inner, self._points(qs[inner]), strict=True))
            for index in range(first, last):
                a, b = points[index], points[index + 1]
                if self._run_covered(a, b, speeds[index]):
                    verdicts[index] = MotionVerdict(
                        True, clearance=min(a.clearance.nearest, b.clearance.nearest)
                    )
                else:
                    verdicts[index] = self._motion(qs[index], qs[index + 1], a, b)
        return [v for v in verdicts if v is not None]

    def _run_covered(self, a: _Point, b: _Point, run: NDArray) -> bool:
        """Whether ``a`` and ``b``'s distances certify a polyline of per-link bound ``run``."""
        if a.colliding or b.colliding:
            return False
        links = a.clearance.link_scene + b.clearance.link_scene > run
        pairs = a.clearance.pairs + b.clearance.pairs > run[self._pair_a] + run[self._pair_b]
        return bool(np.all(links) and np.all(pairs))


def certifier(world: FclWorld) -> Certifier:
    """The certifier of ``world``, built once and kept on it (its radii depend on the robot)."""
    found = world.__dict__.get("_certifier")
    if found is None:
        found = Certifier(world)
        world.__dict__["_certifier"] = found  # a benign race: two equal certifiers
    return found


def certify_motion(
    robot: Sawyer, scene: Scene | None, q0: ArrayLike, q1: ArrayLike
) -> MotionVerdict:
    """The certified verdict on ``q0 → q1`` among ``scene`` (self-collision included)."""
    return certifier(FclWorld.for_scene(robot, scene)).motion(q0, q1)


def certify_path(robot: Sawyer, scene: Scene | None, qs: ArrayLike) -> list[MotionVerdict]:
    """Per segment of ``qs`` (N, 7), its certified verdict: what an editor calls off-thread
    after the ghosts update, to recolour the path when done (pure, thread-safe)."""
    return certifier(FclWorld.for_scene(robot, scene)).path(qs)
