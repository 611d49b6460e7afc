"""Reconstruct a skill from its keyframes (thesis Alg. 3) and check the path between them.

For each active keyframe: draw ``reconstruction_samples`` configurations from its KDE (with
``reconstruction_max_draws``, more until that many are valid), discard those that violate its
constraints, leave the joint limits or collide with the scene, and keep the most likely survivor
(highest KDE log-density — deterministic, no "random one of the top 6"). An intermediate
keyframe with no survivor is skipped; a boundary keyframe with none fails the reconstruction
with the keyframe and the constraint that rejected most samples.

Between consecutive waypoints the path is interpolated linearly in joint space so that no joint
moves more than ``interpolation_step`` between two checked configurations. Each interpolated
configuration is checked against the constraints that both end keyframes share (a constraint
applied at both ends must hold in between) and against collisions; the fraction that passes is
the path's *compliance*. Joint interpolation is not constrained planning: a low compliance is
reported, not hidden (IPD-Relaxation replaces this step).

Collisions are exact (FCL: meshes as triangles, robot self-collision included) and, with
``certify`` (the default), each straight waypoint-to-waypoint line is also *certified*
(:mod:`arc_editor.robot.certify`): a contact between two checked states — a thin obstacle the
``interpolation_step`` steps over — marks the first state after it as colliding. The editor may
reconstruct with ``certify=False`` and certify off-thread
(:func:`arc_editor.robot.certify.certify_path`), so that an edit does not wait for it.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from arc_editor.constraints import ConstraintSet
from arc_editor.errors import LfdError
from arc_editor.lfd.joint_path import JointPath
from arc_editor.lfd.keyframe_model import (
    RECONSTRUCT,
    LearnedKeyframe,
    check_configurations,
    keyframe_seed,
)
from arc_editor.lfd.memo import IdentityMemo, signature
from arc_editor.lfd.parameters import LearningParameters
from arc_editor.robot import CollisionWorld, Sawyer
from arc_editor.robot.certify import MotionVerdict

if TYPE_CHECKING:
    from arc_editor.scene import Scene


class Waypoint(NamedTuple):
    """The configuration chosen for one keyframe."""

    keyframe: int
    kind: str
    q: NDArray[np.float64]
    position: NDArray[np.float64]
    quaternion_wxyz: NDArray[np.float64]
    log_likelihood: float
    valid_samples: int
    total_samples: int


class Reconstruction(NamedTuple):
    """Result of one seeded reconstruction."""

    success: bool
    reason: str
    seed: int
    waypoints: list[Waypoint]
    skipped: list[int]
    """Intermediate keyframes skipped because none of their samples was valid."""
    path: JointPath | None
    """The interpolated path with its tool poses and collisions (``None`` on failure)."""
    compliance: float
    """Fraction of the interpolated path that satisfies its segments' constraints (no collision)."""
    collisions: int


def choose_waypoint(
    keyframe: LearnedKeyframe,
    robot: Sawyer,
    constraints: ConstraintSet,
    params: LearningParameters,
    seed: int,
    scene: Scene | None,
    trial: int = 0,
) -> tuple[Waypoint | None, dict[str, int]]:
    """The most likely valid sample of ``keyframe``, or ``None`` with the rejection counts.

    ``reconstruction_samples`` are drawn; with ``reconstruction_max_draws`` more batches follow
    until that many are valid or the draws reach the cap (the most likely of N *valid* samples).
    The first batch is the same either way, so a keyframe whose first batch is all valid gets the
    same waypoint with and without the cap.

    Remembered per keyframe distribution, constraints and scene (:mod:`arc_editor.lfd.memo`):
    after an edit only the keyframes it relearnt are sampled again.
    """
    ids = sorted(keyframe.constraint_ids)
    key = (
        keyframe.index,
        tuple((cid, signature(constraints[cid])) for cid in ids),
        params.bandwidth,
        params.reconstruction_samples,
        params.reconstruction_max_draws,
        seed,
        trial,
        scene is None,
    )
    objects = (keyframe.kde_source, robot, *(() if scene is None else (scene,)))
    waypoint, violations = _WAYPOINTS.get(
        objects,
        key,
        lambda: _choose_waypoint(keyframe, robot, constraints, params, seed, scene, trial),
    )
    return waypoint, dict(violations)


_WAYPOINTS = IdentityMemo()


def _choose_waypoint(
    keyframe: LearnedKeyframe,
    robot: Sawyer,
    constraints: ConstraintSet,
    params: LearningParameters,
    seed: int,
    scene: Scene | None,
    trial: int,
) -> tuple[Waypoint | None, dict[str, int]]:
    kde = keyframe.kde(params.bandwidth)
    stream = np.random.RandomState(keyframe_seed(seed, keyframe.index, RECONSTRUCT, trial))
    wanted = params.reconstruction_samples
    limit = max(wanted, params.reconstruction_max_draws or wanted)
    violations: dict[str, int] = {}
    found: list[NDArray[np.float64]] = []
    drawn = valid_count = 0
    while drawn < limit and valid_count < wanted:
        batch = min(wanted, limit - drawn)
        samples = kde.sample(batch, random_state=stream)
        drawn += batch
        valid = _valid(samples, robot, constraints, keyframe, scene, violations)
        found.append(samples[valid])
        valid_count += int(np.sum(valid))
    if not valid_count:
        return None, violations
    candidates = np.concatenate(found)[:wanted]
    best = most_likely_row(candidates, keyframe.kde_source, params.bandwidth)
    q = candidates[best]
    score = float(kde.score_samples(candidates[best : best + 1])[0])  # sklearn's, as reported
    position, quat = robot.fk_pose(q)
    return (
        Waypoint(
            keyframe.index,
            keyframe.kind,
            q,
            position,
            quat,
            score,
            len(candidates),
            drawn,
        ),
        violations,
    )


def _valid(
    samples: NDArray[np.float64],
    robot: Sawyer,
    constraints: ConstraintSet,
    keyframe: LearnedKeyframe,
    scene: Scene | None,
    violations: dict[str, int],
) -> NDArray[np.bool_]:
    """Which samples satisfy the keyframe's constraints and miss the scene; adds the rejection
    counts to ``violations``."""
    validity = check_configurations(robot, constraints, keyframe.constraint_ids, samples)
    valid = validity.valid.copy()
    for name, count in validity.violations.items():
        violations[name] = violations.get(name, 0) + count
    if scene is not None and np.any(valid):
        hits = np.zeros(len(samples), dtype=bool)
        hits[valid] = CollisionWorld.for_scene(robot, scene).in_collision(samples[valid])
        violations["collision"] = violations.get("collision", 0) + int(np.sum(hits))
        valid &= ~hits
    return valid


def most_likely_row(
    points: NDArray[np.float64], source: NDArray[np.float64], bandwidth: float
) -> int:
    """The row of ``points`` of highest log-density under a Gaussian KDE of ``source`` — the
    argmax of ``fit_kde(source, bandwidth).score_samples(points)`` without its constant, exact
    (sklearn's tree overrates points far from ``source`` once their density underflows). In
    numpy, one matrix product: sklearn's input checks and tree walk cost several times more,
    and every relearnt keyframe pays this before an edit's ghosts can be drawn."""
    points, source = np.asarray(points, dtype=float), np.asarray(source, dtype=float)
    # |x - s|² as |x|² + |s|² - 2 x·s: one matrix product instead of an (N, M, 7) array
    squared = (
        np.einsum("ij,ij->i", points, points)[:, None]
        + np.einsum("ij,ij->i", source, source)[None, :]
        - 2.0 * (points @ source.T)
    )
    exponent = np.maximum(squared, 0.0) / (-2.0 * bandwidth * bandwidth)
    peak = exponent.max(axis=1, keepdims=True)
    log_density = peak[:, 0] + np.log(np.exp(exponent - peak).sum(axis=1))
    return int(np.argmax(log_density))


def interpolate(
    waypoints: Sequence[Waypoint], step: float
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Joint-space straight lines between waypoints, no joint moving more than ``step``."""
    qs: list[NDArray[np.float64]] = [waypoints[0].q[None, :]]
    segments: list[NDArray[np.int64]] = [np.zeros(1, dtype=np.int64)]
    for index in range(len(waypoints) - 1):
        start, end = waypoints[index].q, waypoints[index + 1].q
        count = max(1, int(np.ceil(np.max(np.abs(end - start)) / step)))
        fractions = np.arange(1, count + 1)[:, None] / count
        qs.append(start + fractions * (end - start))
        segments.append(np.full(count, index, dtype=np.int64))
    return np.vstack(qs), np.concatenate(segments)


def reconstruct(
    keyframes: Sequence[LearnedKeyframe],
    robot: Sawyer,
    constraints: ConstraintSet,
    params: LearningParameters,
    seed: int,
    scene: Scene | None = None,
    certify: bool = True,
) -> Reconstruction:
    """One reconstruction of the skill: waypoints per keyframe, then the checked path
    (certified between waypoints unless ``certify`` is off; module docstring)."""
    chosen = choose_waypoints(keyframes, robot, constraints, params, seed, scene)
    if not chosen.success:
        return chosen
    return with_checked_path(chosen, keyframes, robot, constraints, params, scene, certify)


def choose_waypoints(
    keyframes: Sequence[LearnedKeyframe],
    robot: Sawyer,
    constraints: ConstraintSet,
    params: LearningParameters,
    seed: int,
    scene: Scene | None = None,
) -> Reconstruction:
    """The first half of :func:`reconstruct`: every active keyframe's waypoint, path not checked
    yet (``path`` is ``None``, also on success). Whether the reconstruction succeeds is settled
    here, so the editor can draw the ghosts (they need waypoints, not the path) before
    :func:`with_checked_path` finishes it."""
    waypoints: list[Waypoint] = []
    skipped: list[int] = []
    for keyframe in keyframes:
        if not keyframe.active:
            if keyframe.status == "infeasible" and keyframe.kind == "boundary":
                return _failure(
                    seed,
                    waypoints,
                    skipped,
                    f"boundary keyframe {keyframe.index} is infeasible: no relearning sample "
                    f"satisfies its constraints (most rejections: "
                    f"{keyframe.worst_constraint() or 'none'})",
                )
            continue
        waypoint, violations = choose_waypoint(keyframe, robot, constraints, params, seed, scene)
        if waypoint is None:
            if keyframe.kind == "boundary":
                worst = max(violations, key=lambda k: violations[k]) if violations else "none"
                return _failure(
                    seed,
                    waypoints,
                    skipped,
                    f"boundary keyframe {keyframe.index}: none of "
                    f"{_draws(params)} samples is valid (most rejected by "
                    f"{worst}: {violations.get(worst, 0)})",
                )
            skipped.append(keyframe.index)
            continue
        waypoints.append(waypoint)
    if len(waypoints) < 2:
        return _failure(seed, waypoints, skipped, "fewer than two valid waypoints")
    return Reconstruction(True, "", seed, waypoints, skipped, None, 0.0, 0)


def with_checked_path(
    chosen: Reconstruction,
    keyframes: Sequence[LearnedKeyframe],
    robot: Sawyer,
    constraints: ConstraintSet,
    params: LearningParameters,
    scene: Scene | None = None,
    certify: bool = True,
) -> Reconstruction:
    """The second half of :func:`reconstruct`: the successful waypoints of
    :func:`choose_waypoints` with their checked path, compliance and collisions."""
    if not chosen.success:
        raise LfdError(f"no path through a failed reconstruction: {chosen.reason}")
    path = checked_path(chosen.waypoints, keyframes, robot, constraints, params, scene, certify)
    return chosen._replace(
        path=path,
        compliance=float(np.mean(path.compliant)),
        collisions=int(np.sum(path.collision)),
    )


def _draws(params: LearningParameters) -> int:
    """How many samples a keyframe with no valid one had drawn."""
    return max(params.reconstruction_samples, params.reconstruction_max_draws or 0)


def _collisions(
    robot: Sawyer,
    qs: NDArray[np.float64],
    segments: NDArray[np.int64],
    waypoints: Sequence[Waypoint],
    scene: Scene | None,
    certify: bool,
) -> NDArray[np.bool_]:
    """Per state, exact collision; with ``certify``, also the first state after a certified
    contact on its waypoint line that the states themselves step over."""
    if scene is None:
        return np.zeros(len(qs), dtype=bool)
    world = CollisionWorld.for_scene(robot, scene)
    collision = np.asarray(world.in_collision(qs), dtype=bool)
    if not certify:
        return collision
    return mark_certified_contacts(
        collision, segments, world.path_verdicts(np.array([w.q for w in waypoints]))
    )


def mark_certified_contacts(
    collision: NDArray[np.bool_], segments: NDArray[np.int64], verdicts: Sequence[MotionVerdict]
) -> NDArray[np.bool_]:
    """``collision`` (per state) with, for each waypoint line certified colliding whose states
    all miss the contact (a thin obstacle stepped over), the first state after it marked."""
    marked = np.array(collision, dtype=bool)
    for segment, verdict in enumerate(verdicts):
        steps = np.flatnonzero(segments == segment)
        if verdict.free or verdict.fraction is None or not len(steps) or marked[steps].any():
            continue
        # states of segment s are at fractions k / count, k = 1..count (interpolate)
        after = min(len(steps) - 1, int(np.ceil(verdict.fraction * len(steps))) - 1)
        marked[steps[max(after, 0)]] = True
    return marked


def checked_path(
    waypoints: Sequence[Waypoint],
    keyframes: Sequence[LearnedKeyframe],
    robot: Sawyer,
    constraints: ConstraintSet,
    params: LearningParameters,
    scene: Scene | None,
    certify: bool = True,
) -> JointPath:
    """Interpolate between waypoints and check every step against its segment's constraints
    and collisions (certified between waypoints with ``certify``).

    Each segment's states are checked once per (waypoint pair, shared constraints, scene)
    (:mod:`arc_editor.lfd.memo`): after an edit only the segments next to a waypoint it moved
    are checked again — the same states, so the same result as checking the whole path."""
    qs, segments = interpolate(waypoints, params.interpolation_step)
    if len(waypoints) < 2:
        positions, quats = robot.fk_pose(qs)
        collision = _collisions(robot, qs, segments, waypoints, scene, certify)
        return JointPath(qs, segments, ~collision, positions, quats, collision)
    by_index = {k.index: k for k in keyframes}
    pieces = [
        _checked_segment(
            robot,
            constraints,
            sorted(
                by_index[waypoints[segment].keyframe].constraint_ids
                & by_index[waypoints[segment + 1].keyframe].constraint_ids
            ),
            scene,
            waypoints[segment].q,
            waypoints[segment + 1].q,
            params.interpolation_step,
            first=segment == 0,
        )
        for segment in range(len(waypoints) - 1)
    ]
    positions, quats, collision, holds = (
        np.concatenate(part) for part in zip(*pieces, strict=True)
    )
    if certify and scene is not None:
        world = CollisionWorld.for_scene(robot, scene)
        verdicts = world.path_verdicts(np.array([w.q for w in waypoints]))
        collision = mark_certified_contacts(collision, segments, verdicts)
    return JointPath(qs, segments, ~collision & holds, positions, quats, collision)


_SEGMENTS = IdentityMemo()


def _checked_segment(
    robot: Sawyer,
    constraints: ConstraintSet,
    shared: list[str],
    scene: Scene | None,
    start: NDArray[np.float64],
    end: NDArray[np.float64],
    step: float,
    *,
    first: bool,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_]]:
    """Tool poses, collisions and constraint compliance of one segment's states (as
    :func:`interpolate` makes them; the first segment also has the path's start state)."""

    def check() -> tuple[Any, Any, Any, Any]:
        count = max(1, int(np.ceil(np.max(np.abs(end - start)) / step)))
        fractions = np.arange(1, count + 1)[:, None] / count
        states = start + fractions * (end - start)
        if first:
            states = np.vstack([start[None, :], states])
        positions, quats = robot.fk_pose(states)
        if scene is None:
            collision = np.zeros(len(states), dtype=bool)
        else:
            world = CollisionWorld.for_scene(robot, scene)
            collision = np.asarray(world.in_collision(states), dtype=bool)
        holds = np.ones(len(states), dtype=bool)
        for constraint_id in shared:
            holds &= np.asarray(constraints[constraint_id].test(positions, quats), dtype=bool)
        return positions, quats, collision, holds

    key = (
        tuple((cid, signature(constraints[cid])) for cid in shared),
        step,
        first,
        scene is None,
    )
    objects = (start, end, robot, *(() if scene is None else (scene,)))
    return _SEGMENTS.get(objects, key, check)


def _failure(
    seed: int, waypoints: list[Waypoint], skipped: list[int], reason: str
) -> Reconstruction:
    return Reconstruction(False, reason, seed, waypoints, skipped, None, 0.0, 0)
