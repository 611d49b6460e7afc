"""CBiRRT2 (Berenson et al.): a bidirectional RRT whose every extension step is projected.

Why our own tree planner next to OMPL's: the issue asks for a planner whose *samples* can be
drawn from the demonstrations' intermediate keyframe distributions, and OMPL 2.0.1's Python
bindings expose no state-sampler allocator on state spaces (only valid-state samplers, used by
PRM, whose worker threads cannot call back into Python). The thesis's Domain III planner is
CBiRRT2 too. Each iteration draws :math:`q_{rand}` from the sampler, extends tree A towards it
and tree B towards A's new end (*connect*), swapping trees every iteration; an extension walks
in steps of ``step``, projecting each new state onto the constraints
(:func:`arc_editor.planning.projection.project_onto`) and stopping at a collision, a failed
projection or when it stops making progress. A path is found when the two ends meet. Every
loop (iterations, extension steps, shortcuts) first checks a cancel token
(:mod:`arc_editor.planning.cancel`), so a cancelled plan stops within one projected step.

Two budgets bound a search: the clock (``time_limit``, the interactive default: a plan answers in
bounded time) and an iteration count (``max_iterations``, the benchmarks': a trial's result then
depends on its seed alone, not on the machine's speed, its load or the number of workers).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from arc_editor.errors import PlanningError
from arc_editor.planning.cancel import CancelToken, token_or_never
from arc_editor.planning.metrics import path_length
from arc_editor.planning.projection import project_onto
from arc_editor.planning.space import PlanningSpace, densify

CHECK_SPACING = 0.5
"""Motions are collision- and constraint-checked every ``CHECK_SPACING`` × the space's
resolution: as densely as the final re-check of the settled path looks at them."""

Sampler = Callable[[np.random.Generator], NDArray[np.float64]]
"""Draws one configuration (not necessarily valid) for the planner to grow towards."""


class TreePath(NamedTuple):
    """Waypoints from start to goal, or why there are none."""

    found: bool
    waypoints: NDArray[np.float64]
    nodes: int
    reason: str
    samples: int = 0
    """How many configurations the sampler drew (0: the direct walk connected the ends)."""


class _Tree:
    """Nodes in a growing array with parent links (nearest neighbour by linear scan)."""

    def __init__(self, root: NDArray[np.float64]) -> None:
        self.nodes = np.empty((256, len(root)))
        self.nodes[0] = root
        self.parents = [-1]

    def __len__(self) -> int:
        return len(self.parents)

    def add(self, q: NDArray[np.float64], parent: int) -> int:
        n = len(self.parents)
        if n == len(self.nodes):
            self.nodes = np.vstack([self.nodes, np.empty_like(self.nodes)])
        self.nodes[n] = q
        self.parents.append(parent)
        return n

    def nearest(self, q: NDArray[np.float64], scale: NDArray[np.float64]) -> int:
        offsets = (self.nodes[: len(self.parents)] - q) / scale
        return int(np.argmin(np.einsum("ij,ij->i", offsets, offsets)))

    def branch(self, index: int) -> NDArray[np.float64]:
        chain = []
        while index >= 0:
            chain.append(self.nodes[index])
            index = self.parents[index]
        return np.array(chain)


def uniform_sampler(space: PlanningSpace) -> Sampler:
    """Uniform within the configuration bounds."""

    def sample(rng: np.random.Generator) -> NDArray[np.float64]:
        return rng.uniform(space.lower, space.upper)

    return sample


class ConstrainedExtender:
    """Projected straight-line steps on one segment's constraints, collision-checked densely."""

    def __init__(
        self,
        space: PlanningSpace,
        ids: frozenset[str],
        *,
        step: float,
        margin: float,
        cancel: CancelToken | None = None,
    ) -> None:
        self.space = space
        self.ids = ids
        self.step = float(step)
        self.margin = float(margin)
        self.scale = np.maximum(space.upper - space.lower, 1e-9)
        self.cancel = token_or_never(cancel)

    def _free(self, a: NDArray[np.float64], b: NDArray[np.float64]) -> bool:
        line = densify(np.vstack([a, b]), CHECK_SPACING * self.space.resolution)[1:]
        return not bool(np.any(self.space.collides(line)))

    def reaches(self, a: NDArray[np.float64], b: NDArray[np.float64]) -> bool:
        """Whether ``b`` is one free step from ``a`` (how a walk or two trees connect)."""
        return float(np.max(np.abs(b - a))) <= self.step and self._free(a, b)

    def extend(self, tree: _Tree, index: int, target: NDArray[np.float64]) -> int:
        """Grow ``tree`` from node ``index`` towards ``target``; the last node reached."""
        q = tree.nodes[index]
        for _ in range(200):
            self.cancel.check()
            offset = target - q
            distance = float(np.max(np.abs(offset)))
            if distance < 1e-9:
                return index
            moved = q + offset * min(1.0, self.step / distance)
            projected = project_onto(
                self.space,
                self.ids,
                moved,
                margin=self.margin,
                max_iterations=30,
                cancel=self.cancel,
            )
            if not projected.converged:
                return index
            new = projected.q
            if np.max(np.abs(target - new)) >= distance - 1e-6 * self.step:
                return index  # no progress: the manifold bends away from the target
            if np.max(np.abs(new - q)) > 2.0 * self.step or not self._free(q, new):
                return index
            index = tree.add(new, index)
            q = new
        return index


def plan_tree(
    space: PlanningSpace,
    ids: frozenset[str],
    start: NDArray[np.float64],
    goal: NDArray[np.float64],
    *,
    sampler: Sampler,
    rng: np.random.Generator,
    time_limit: float | None,
    step: float,
    margin: float,
    max_iterations: int | None = None,
    cancel: CancelToken | None = None,
) -> TreePath:
    """CBiRRT2 between two states already on the constraints and collision-free.

    The search stops after ``time_limit`` seconds or ``max_iterations`` sampler draws, whichever
    comes first; ``None`` drops that bound (one of them is needed).

    Raises:
        PlanningError: neither bound given, or a bound that is not positive.
        PlanningCancelled: ``cancel`` was cancelled (checked every iteration and step).
    """
    token = token_or_never(cancel)
    token.check()
    if time_limit is None and max_iterations is None:
        raise PlanningError("plan_tree needs a time_limit, a max_iterations or both")
    if max_iterations is not None and max_iterations < 1:
        raise PlanningError(f"max_iterations must be at least 1, got {max_iterations}")
    extender = ConstrainedExtender(space, ids, step=step, margin=margin, cancel=token)
    trees = (_Tree(np.asarray(start, float)), _Tree(np.asarray(goal, float)))
    a, b = 0, 1
    deadline = None if time_limit is None else time.perf_counter() + time_limit
    # try the direct connection first: segments on wide manifolds are often one straight walk
    reached = extender.extend(trees[0], 0, trees[1].nodes[0])
    if extender.reaches(trees[0].nodes[reached], goal):
        path = np.vstack([trees[0].branch(reached)[::-1], goal[None]])
        return TreePath(True, path, len(trees[0]) + 1, "")
    samples = 0
    while (max_iterations is None or samples < max_iterations) and (
        deadline is None or time.perf_counter() < deadline
    ):
        token.check()
        target = sampler(rng)
        samples += 1
        near = trees[a].nearest(target, extender.scale)
        end_a = extender.extend(trees[a], near, target)
        q_a = trees[a].nodes[end_a]
        near_b = trees[b].nearest(q_a, extender.scale)
        end_b = extender.extend(trees[b], near_b, q_a)
        q_b = trees[b].nodes[end_b]
        if extender.reaches(q_a, q_b):
            branch_a = trees[a].branch(end_a)[::-1]
            branch_b = trees[b].branch(end_b)
            path = (
                np.vstack([branch_a, branch_b])
                if a == 0
                else np.vstack([branch_b[::-1], branch_a[::-1]])
            )
            return TreePath(True, path, len(trees[0]) + len(trees[1]), "", samples)
        a, b = b, a
    within = (
        f"{samples} iterations"
        if max_iterations is not None and samples >= max_iterations
        else f"{time_limit:.1f} s"
    )
    return TreePath(
        False,
        np.zeros((0, space.dof)),
        len(trees[0]) + len(trees[1]),
        f"no path found within {within} ({len(trees[0]) + len(trees[1])} tree nodes)",
        samples,
    )


def _chord_holds(
    space: PlanningSpace, ids: frozenset[str], a: NDArray[np.float64], b: NDArray[np.float64]
) -> bool:
    line = densify(np.vstack([a, b]), CHECK_SPACING * space.resolution)
    return bool(space.holds(ids, line).all()) and not bool(space.collides(line).any())


def string_pull(
    space: PlanningSpace,
    ids: frozenset[str],
    waypoints: NDArray[np.float64],
    tries: int = 6,
    *,
    cancel: CancelToken | None = None,
) -> NDArray[np.float64]:
    """Greedy straight chords: from each kept waypoint jump to the farthest later one whose chord
    stays on the constraints and free (trying the last, then ever closer ones, ``tries`` times)."""
    token = token_or_never(cancel)
    if len(waypoints) < 3:
        return waypoints
    kept, i, n = [waypoints[0]], 0, len(waypoints)
    while i < n - 1:
        span, nxt = n - 1 - i, i + 1
        for _ in range(tries):
            token.check()
            j = i + span
            if j <= i + 1:
                break
            if _chord_holds(space, ids, waypoints[i], waypoints[j]):
                nxt = j
                break
            span //= 2
        kept.append(waypoints[nxt])
        i = nxt
    return np.array(kept)


def shortcut(
    space: PlanningSpace,
    ids: frozenset[str],
    waypoints: NDArray[np.float64],
    *,
    rng: np.random.Generator,
    step: float,
    margin: float,
    attempts: int = 40,
    time_limit: float | None = 1.0,
    cancel: CancelToken | None = None,
) -> NDArray[np.float64]:
    """Random shortcuts: replace the part between two waypoints by a projected walk if the walk
    reaches the later one and is shorter (the thesis smooths for 5 s; we bound the effort).
    ``time_limit`` caps the clock too; ``None`` leaves only ``attempts`` (the result then depends
    on ``rng`` alone).

    Raises:
        PlanningCancelled: ``cancel`` was cancelled (a cancelled plan keeps no half-smoothed path).
    """
    token = token_or_never(cancel)
    extender = ConstrainedExtender(space, ids, step=step, margin=margin, cancel=token)
    path = string_pull(space, ids, np.asarray(waypoints, dtype=float), cancel=token)
    deadline = None if time_limit is None else time.perf_counter() + time_limit
    for _ in range(attempts):
        token.check()
        if len(path) < 3 or (deadline is not None and time.perf_counter() > deadline):
            break
        i, j = sorted(rng.choice(len(path), size=2, replace=False))
        if j - i < 2:
            continue
        if _chord_holds(space, ids, path[i], path[j]):
            walk = path[[i, j]]  # inside an inequality's region a straight chord often holds
        else:
            tree = _Tree(path[i])
            end = extender.extend(tree, 0, path[j])
            if not extender.reaches(tree.nodes[end], path[j]):
                continue
            walk = tree.branch(end)[::-1]
            if np.max(np.abs(walk[-1] - path[j])) > 1e-9:
                walk = np.vstack([walk, path[j][None]])
        if path_length(walk) < path_length(path[i : j + 1]) - 1e-9:
            path = np.vstack([path[:i], walk, path[j + 1 :]])
    return path
