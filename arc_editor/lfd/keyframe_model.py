"""Keyframe distributions: a Gaussian KDE in joint space per keyframe, relearnt and culled.

Relearning (thesis §2.3.3): draw ``relearn_samples`` from the keyframe's KDE over its
demonstration points, keep the samples whose forward kinematics satisfies every constraint of the
keyframe (and that lie within the joint limits), and refit the KDE on those. The fraction kept is
the keyframe's *feasibility*; a keyframe with none is reported ``infeasible`` with the constraint
that rejected most samples — never silently dropped.

Culling (thesis §2.3.4): an intermediate keyframe whose samples score a mean log-likelihood
above the (bandwidth-scaled) threshold under its predecessor's KDE adds nothing and is culled;
boundary keyframes are never culled.

Randomness: each keyframe draws from its own seed ``SeedSequence([seed, keyframe, purpose])`` so
a keyframe's result does not depend on how many others there are — an edit to one keyframe's
constraints leaves every other keyframe's samples unchanged.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, replace
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray
from sklearn.neighbors import KernelDensity

from arc_editor.constraints import ConstraintSet
from arc_editor.lfd.keyframes import KeyframeSpec
from arc_editor.lfd.memo import IdentityMemo
from arc_editor.lfd.parameters import LearningParameters
from arc_editor.robot import Sawyer

RELEARN, CULL, RECONSTRUCT = 1, 2, 3


def keyframe_seed(seed: int, keyframe: int, purpose: int, trial: int = 0) -> int:
    """A 32-bit seed for one keyframe and purpose, independent of every other keyframe."""
    return int(np.random.SeedSequence([seed, keyframe, purpose, trial]).generate_state(1)[0])


def fit_kde(points: NDArray[np.float64], bandwidth: float) -> KernelDensity:
    return KernelDensity(kernel="gaussian", bandwidth=bandwidth).fit(points)


def held_out_log_likelihood(groups: Sequence[NDArray[np.float64]], bandwidth: float) -> float:
    """Mean log-density of each group (e.g. one demonstration's points) under a KDE of the
    others: a bandwidth chosen by it generalises across demonstrations instead of replaying
    them. Groups that are empty, or have no others to fit on, are skipped (NaN if none is left).
    """
    scores = []
    for index, held in enumerate(groups):
        rest = [g for j, g in enumerate(groups) if j != index]
        if rest and len(held):
            scores.append(float(fit_kde(np.vstack(rest), bandwidth).score_samples(held).mean()))
    return float(np.mean(scores)) if scores else float("nan")


class Validity(NamedTuple):
    """Which configurations satisfy a keyframe's constraints, and what rejected the others."""

    valid: NDArray[np.bool_]
    violations: dict[str, int]
    """Per constraint id (and ``"joint_limits"``), how many configurations it rejected."""


def check_configurations(
    robot: Sawyer,
    constraints: ConstraintSet,
    constraint_ids: Iterable[str],
    qs: NDArray[np.float64],
) -> Validity:
    """Test configurations ``qs`` (N, 7) against joint limits and the given constraints."""
    qs = np.atleast_2d(qs)
    valid = robot.joint_limits.contains(qs)
    violations = {"joint_limits": int(np.sum(~valid))}
    ids = sorted(constraint_ids)
    if ids:
        positions, quats = robot.fk_pose(qs)
        for constraint_id in ids:
            ok = constraints[constraint_id].test(positions, quats)
            violations[constraint_id] = int(np.sum(~ok))
            valid &= ok
    return Validity(valid, violations)


@dataclass(eq=False)
class LearnedKeyframe:
    """One keyframe of a skill: its demonstration points and its (relearnt) distribution."""

    spec: KeyframeSpec
    constraint_ids: frozenset[str]
    """The constraints this keyframe must satisfy (the spec's, or the user's assignment)."""
    data: NDArray[np.float64]
    """Joint configurations of the demonstrations in this keyframe's window (M, 7)."""
    points: NDArray[np.float64] | None = None
    """What the KDE is fit on: the valid relearning samples, or ``data`` if unconstrained."""
    feasibility: float = 1.0
    status: str = "ok"
    """``"ok"``, ``"infeasible"`` (no sample satisfies its constraints) or ``"culled"``."""
    violations: dict[str, int] = field(default_factory=dict)
    _kde: KernelDensity | None = field(default=None, repr=False)

    @property
    def index(self) -> int:
        return self.spec.index

    @property
    def kind(self) -> str:
        return self.spec.kind

    @property
    def active(self) -> bool:
        return self.status == "ok"

    @property
    def kde_source(self) -> NDArray[np.float64]:
        """What the KDE is fit on (``points``, or ``data`` when there are none)."""
        return self.points if self.points is not None and len(self.points) else self.data

    def kde(self, bandwidth: float) -> KernelDensity:
        if self._kde is None or self._kde.bandwidth != bandwidth:
            self._kde = fit_kde(self.kde_source, bandwidth)
        return self._kde

    def worst_constraint(self) -> str:
        """The constraint that rejected the most relearning samples (for error messages)."""
        rejecting = {k: v for k, v in self.violations.items() if v > 0}
        return max(rejecting, key=lambda k: rejecting[k]) if rejecting else ""


def relearn(
    keyframe: LearnedKeyframe,
    robot: Sawyer,
    constraints: ConstraintSet,
    params: LearningParameters,
    seed: int,
) -> LearnedKeyframe:
    """Rejection-sample the keyframe's KDE against its constraints and refit on the survivors."""
    base = fit_kde(keyframe.data, params.bandwidth)
    samples = base.sample(
        params.relearn_samples, random_state=keyframe_seed(seed, keyframe.index, RELEARN)
    )
    validity = check_configurations(robot, constraints, keyframe.constraint_ids, samples)
    kept = samples[validity.valid]
    if not keyframe.constraint_ids and not params.relearn_unconstrained:
        kept = keyframe.data
    status = "ok" if len(kept) else "infeasible"
    return replace(
        keyframe,
        points=kept,
        feasibility=float(np.mean(validity.valid)),
        status=status,
        violations=validity.violations,
        _kde=None,
    )


def cull(
    keyframes: Sequence[LearnedKeyframe], params: LearningParameters, seed: int
) -> list[LearnedKeyframe]:
    """Mark intermediate keyframes too close to their (kept) predecessor as culled."""
    result: list[LearnedKeyframe] = []
    previous: LearnedKeyframe | None = None
    threshold = params.scaled_culling_threshold
    for keyframe in keyframes:
        if keyframe.status == "culled":
            keyframe = replace(keyframe, status="ok")
        if previous is not None and keyframe.kind == "intermediate" and keyframe.active:
            score = _cull_score(keyframe, previous, params, seed)
            if score > threshold:
                keyframe = replace(keyframe, status="culled", _kde=keyframe._kde)
        result.append(keyframe)
        if keyframe.active:
            previous = keyframe
    return result


_CULL_SCORES = IdentityMemo()
"""Culling scores per (keyframe, predecessor) distributions: an edit re-scores only the pairs
whose distributions it relearnt (:mod:`arc_editor.lfd.memo`)."""


def _cull_score(
    keyframe: LearnedKeyframe, previous: LearnedKeyframe, params: LearningParameters, seed: int
) -> float:
    """Mean log-likelihood of ``keyframe``'s samples under its predecessor's KDE."""

    def score() -> float:
        samples = keyframe.kde(params.bandwidth).sample(
            params.culling_samples, random_state=keyframe_seed(seed, keyframe.index, CULL)
        )
        return float(np.mean(previous.kde(params.bandwidth).score_samples(samples)))

    key = (params.bandwidth, params.culling_samples, seed, keyframe.index)
    return _CULL_SCORES.get((keyframe.kde_source, previous.kde_source), key, score)
