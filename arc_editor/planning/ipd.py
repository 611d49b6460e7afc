"""IPD-Relaxation (thesis Alg. 4): intersection points walked in reverse, then segment plans.

A skill with changing constraints is a sequential manifold planning problem. The transition
keyframes are visited from last to first; for each, a point is drawn from its distribution
and turned into an intersection point by the chosen method (:mod:`arc_editor.planning.omega`).
Our boundary keyframes already carry the constraints of *both* sides of their transition (the
both-sides rule; :mod:`arc_editor.lfd.keyframes`), which is the union ``set(upcomingC + k.C)``
that Alg. 4 assembles from one-sided keyframes. Consecutive points are then joined by a
constrained plan on the constraints in force between them — the intersection of the two
keyframes' sets — whose samples are drawn, with probability ``biased``, from the intermediate
keyframes' distributions of that segment (the rest uniform, for completeness). KF and
KF+resample points off the manifold are admitted with the relaxed tolerance and show in the
adherence to function; a KF point beyond it fails its segment (thesis §4.3.4).

A cancelled plan (:mod:`arc_editor.planning.cancel`) raises
:class:`~arc_editor.errors.PlanningCancelled` out of :func:`plan_ipd` — never a failed
:class:`IpdResult` — from whichever step it was in; nothing needs undoing.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from arc_editor.errors import PlanningError
from arc_editor.lfd.joint_path import JointPath, concatenate
from arc_editor.planning.cancel import CancelToken, token_or_never
from arc_editor.planning.cbirrt import Sampler
from arc_editor.planning.constrained import PLANNERS, PlanResult, plan_segment
from arc_editor.planning.omega import METHODS, intersection_point
from arc_editor.planning.space import PlanningKeyframe, PlanningProblem, PlanningSpace

SAMPLINGS = ("biased", "uniform")


class IpdSettings(NamedTuple):
    """The knobs of one IPD-Relaxation run (defaults: the thesis's Domain III values)."""

    method: str = "oo"
    sampling: str = "biased"
    biased_fraction: float = 0.8
    planner: str = "cbirrt"
    segment_time_limit: float = 10.0
    omega_tolerance: float = 0.075
    relaxed_distance: float = 0.15
    """How far (joint ∞-norm) an off-manifold end state may lie from its projection: the
    thesis's CBiRRT2 ε-tolerance (its relaxed tolerance is not given). With the CBiRRT2 q-step,
    0.35, resampled keyframe points (KF+resample) succeeded in 67–100 % of Domain III plans
    instead of 56–67 %."""
    max_attempts: int = 20
    shortcut_attempts: int = 40
    segment_iterations: int | None = None
    """An iteration budget per segment instead of the clock (CBiRRT sampler draws, then every
    shortcut attempt): the plan then depends on the seed alone, whatever the machine or the
    number of workers (the benchmarks' mode). ``None``: ``segment_time_limit`` (interactive)."""


class IpdResult(NamedTuple):
    """A whole plan, or the first reason it failed (never a partial path labelled success)."""

    success: bool
    reason: str
    path: JointPath
    """The joined dense path, per state its segment and whether that segment's constraints hold
    (for colouring by compliance); empty unless every segment succeeded."""
    nodes: list[NDArray[np.float64]]
    node_ids: list[frozenset[str]]
    segments: list[PlanResult]
    """The segment plans, up to the first that failed."""
    planning_time_s: float
    intersection_time_s: float
    node_keyframes: tuple[int, ...] = ()
    """The skill keyframe index of each node (as ``nodes``)."""
    node_kinds: tuple[str, ...] = ()
    """What each node is: ``"start"``, ``"intersection"`` (an intersection point of a
    transition keyframe, on every constraint of ``node_ids`` unless a KF or KF+resample point
    off them) or ``"end"``."""

    @property
    def samples(self) -> int:
        """Configurations drawn by the segment planners' samplers, over all segments."""
        return sum(segment.samples for segment in self.segments)

    @property
    def adherence_to_function(self) -> float:
        """A2F: fraction of the dense path satisfying its segment's constraints."""
        return self.path.compliance


def _check(settings: IpdSettings) -> None:
    if settings.method not in METHODS:
        raise PlanningError(f"method must be one of {METHODS}, got {settings.method!r}")
    if settings.sampling not in SAMPLINGS:
        raise PlanningError(f"sampling must be one of {SAMPLINGS}, got {settings.sampling!r}")
    if settings.planner not in PLANNERS:
        raise PlanningError(f"planner must be one of {PLANNERS}, got {settings.planner!r}")
    if settings.sampling == "biased" and settings.planner != "cbirrt":
        raise PlanningError("biased sampling needs the 'cbirrt' planner (OMPL samples uniformly)")
    if not 0.0 <= settings.biased_fraction <= 1.0:
        raise PlanningError(f"biased_fraction must be in [0, 1], got {settings.biased_fraction}")
    if settings.segment_time_limit <= 0:
        raise PlanningError("segment_time_limit must be positive")
    if settings.segment_iterations is not None and settings.segment_iterations < 1:
        raise PlanningError("segment_iterations must be at least 1 (or None: the clock)")


def _draw_from(keyframe: PlanningKeyframe) -> Callable[[np.random.Generator], NDArray[np.float64]]:
    def draw(rng: np.random.Generator) -> NDArray[np.float64]:
        return keyframe.kde.sample(1, random_state=int(rng.integers(2**31)))[0]

    return draw


def biased_sampler(
    space: PlanningSpace, keyframes: list[PlanningKeyframe], fraction: float
) -> Sampler:
    """With probability ``fraction`` a sample of one of ``keyframes`` (chosen uniformly), else
    uniform in the bounds."""

    def sample(rng: np.random.Generator) -> NDArray[np.float64]:
        if keyframes and rng.uniform() < fraction:
            keyframe = keyframes[int(rng.integers(len(keyframes)))]
            q = keyframe.kde.sample(1, random_state=int(rng.integers(2**31)))[0]
            return np.clip(q, space.lower, space.upper)
        return rng.uniform(space.lower, space.upper)

    return sample


def transition_keyframes(problem: PlanningProblem) -> list[PlanningKeyframe]:
    """The constrained boundary keyframes, in skill order (Alg. 4's ``isConstrained``)."""
    return [k for k in problem.keyframes if k.boundary and k.constraint_ids]


def _most_likely(keyframe: PlanningKeyframe) -> NDArray[np.float64]:
    scores = keyframe.kde.score_samples(keyframe.points)
    return keyframe.points[int(np.argmax(scores))]


def plan_ipd(
    problem: PlanningProblem,
    settings: IpdSettings | None = None,
    *,
    seed: int = 0,
    progress: Callable[[str, int, int], None] | None = None,
    cancel: CancelToken | None = None,
) -> IpdResult:
    """Run IPD-Relaxation on ``problem``; deterministic given ``seed`` (CBiRRT planner) when
    no clock runs out, always with ``settings.segment_iterations``.

    ``progress(stage, done, total)`` is called before each intersection point and segment (and
    once when each stage is done); a ``cancel`` cancelled there stops the plan before that step.

    Raises:
        PlanningError: bad settings, or keyframes needing constraints the space lacks.
        PlanningCancelled: ``cancel`` was cancelled before or during the plan.
    """
    token = token_or_never(cancel)
    token.check()
    settings = settings or IpdSettings()
    _check(settings)
    began = time.perf_counter()
    space = problem.space
    rng = np.random.default_rng(seed)
    if not problem.keyframes:
        raise PlanningError(f"{problem.name or 'the problem'} has no keyframes to plan through")
    known = space.constraint_ids()
    for keyframe in problem.keyframes:
        unknown = keyframe.constraint_ids - known
        if unknown:
            raise PlanningError(
                f"keyframe {keyframe.index} needs constraints {sorted(unknown)} that the space "
                f"does not define (known: {sorted(known)})"
            )
    transitions = transition_keyframes(problem)
    first, last = problem.keyframes[0], problem.keyframes[-1]
    if problem.goal is not None and transitions and transitions[-1] is last:
        transitions = transitions[:-1]  # the given goal takes the end keyframe's place
    if problem.start is not None and transitions and transitions[0] is first:
        transitions = transitions[1:]

    def empty(
        reason: str, nodes=None, ids=None, segments=None, t_points=0.0, keyframes=(), kinds=()
    ) -> IpdResult:
        return IpdResult(
            False,
            reason,
            JointPath.empty(space.dof),
            nodes or [],
            ids or [],
            segments or [],
            time.perf_counter() - began,
            t_points,
            tuple(keyframes),
            tuple(kinds),
        )

    # Alg. 4: intersection points, last transition first
    points: list[tuple[PlanningKeyframe, NDArray[np.float64]]] = []
    for done, keyframe in enumerate(reversed(transitions)):
        if progress:
            progress("intersection points", done, len(transitions))
        token.check()
        found = intersection_point(
            space,
            keyframe.constraint_ids,
            _draw_from(keyframe),
            method=settings.method,
            rng=rng,
            omega_tolerance=settings.omega_tolerance,
            relaxed_distance=settings.relaxed_distance,
            max_attempts=settings.max_attempts,
            cancel=token,
        )
        if not found.valid:
            return empty(
                f"keyframe {keyframe.index} ({'+'.join(sorted(keyframe.constraint_ids))}): "
                f"{found.reason}",
                t_points=time.perf_counter() - began,
            )
        points.insert(0, (keyframe, found.q))
    if progress and transitions:
        progress("intersection points", len(transitions), len(transitions))
    intersection_time = time.perf_counter() - began

    nodes: list[tuple[PlanningKeyframe, NDArray[np.float64]]] = []
    kinds: list[str] = []
    if problem.start is not None:
        nodes.append((first, np.asarray(problem.start, dtype=float)))
        kinds.append("start")
    elif not (transitions and transitions[0] is first):
        nodes.append((first, _most_likely(first)))
        kinds.append("start")
    nodes.extend(points)
    kinds.extend("intersection" for _ in points)
    if problem.goal is not None:
        nodes.append((last, np.asarray(problem.goal, dtype=float)))
        kinds.append("end")
    elif not (transitions and transitions[-1] is last):
        nodes.append((last, _most_likely(last)))
        kinds.append("end")
    node_keyframes = [k.index for k, _ in nodes]
    if len(nodes) < 2:
        return empty("the skill has a single keyframe: nothing to plan", t_points=intersection_time)

    segments: list[PlanResult] = []
    node_q = [q for _, q in nodes]
    node_ids = [k.constraint_ids for k, _ in nodes]
    for s, ((k_a, q_a), (k_b, q_b)) in enumerate(itertools.pairwise(nodes)):
        if progress:
            progress("segments", s, len(nodes) - 1)
        token.check()
        ids = k_a.constraint_ids & k_b.constraint_ids
        between = [
            k for k in problem.keyframes if not k.boundary and k_a.index < k.index < k_b.index
        ] or [k_a, k_b]
        sampler = (
            biased_sampler(space, between, settings.biased_fraction)
            if settings.sampling == "biased"
            else None
        )
        result = plan_segment(
            space,
            ids,
            q_a,
            q_b,
            planner=settings.planner,
            sampler=sampler,
            time_limit=settings.segment_time_limit,
            seed=int(rng.integers(2**31)),
            relaxed_distance=settings.relaxed_distance,
            shortcut_attempts=settings.shortcut_attempts,
            max_iterations=settings.segment_iterations,
            cancel=token,
        )
        segments.append(result)
        if not result.success:
            return empty(
                f"segment {s + 1}/{len(nodes) - 1} "
                f"({'+'.join(sorted(ids)) or 'unconstrained'}, keyframes {k_a.index}→{k_b.index}): "
                f"{result.reason}",
                node_q,
                node_ids,
                segments,
                intersection_time,
                node_keyframes,
                kinds,
            )
    if progress:
        progress("segments", len(nodes) - 1, len(nodes) - 1)
    token.check()
    return IpdResult(
        True,
        "",
        # a segment starts where the previous one ended
        concatenate([segment.path for segment in segments], joined=True),
        node_q,
        node_ids,
        segments,
        time.perf_counter() - began,
        intersection_time,
        tuple(node_keyframes),
        tuple(kinds),
    )
