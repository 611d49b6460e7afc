"""Keyframe-only intersection points (thesis §4.3.4 KF) and the resampled variant, on a toy
2-DOF space whose keyframe "distribution" hands out scripted samples, so every draw is counted.

The square [0, 1]² has two half-plane constraints, ``low`` (y ≤ 0.5) and ``right`` (x ≥ 0.5),
and one round obstacle; the transition keyframe between them needs both.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
import pytest
from numpy.typing import NDArray

from arc_editor.planning.ipd import IpdSettings, plan_ipd
from arc_editor.planning.omega import METHOD_LABELS, METHODS, intersection_point
from arc_editor.planning.space import PlanningKeyframe, PlanningProblem, TermRows

OBSTACLE = (np.array([0.2, 0.8]), 0.05)
RELAXED = 0.1
ON = (0.6, 0.4)
"""On both constraints."""
NEAR = (0.45, 0.55)
"""0.05 off each constraint: within the relaxed tolerance."""
FAR = (0.2, 0.95)
"""0.3 and 0.45 off: beyond it."""
INSIDE_OBSTACLE = (0.2, 0.8)


class ToySpace:
    """Just enough of a :class:`~arc_editor.planning.space.PlanningSpace` for the planners."""

    dof = 2
    lower = np.zeros(2)
    upper = np.ones(2)
    resolution = 0.02
    task_unit = "u"
    candidate_scale = (1.0, 1.0)

    def constraint_ids(self) -> frozenset[str]:
        return frozenset({"low", "right"})

    def terms(self, ids: Iterable[str], q: NDArray[np.float64]) -> TermRows:
        rows = {"low": (q[1] - 0.5, [0.0, 1.0]), "right": (0.5 - q[0], [-1.0, 0.0])}
        chosen = [rows[i] for i in sorted(ids)]
        return TermRows(
            np.array([v for v, _ in chosen]), np.array([g for _, g in chosen]).reshape(-1, 2)
        )

    def holds(self, ids: Iterable[str], qs: NDArray[np.float64]) -> NDArray[np.bool_]:
        qs = np.atleast_2d(qs)
        ok = np.ones(len(qs), dtype=bool)
        ids = set(ids)
        if "low" in ids:
            ok &= qs[:, 1] <= 0.5
        if "right" in ids:
            ok &= qs[:, 0] >= 0.5
        return ok

    def collides(self, qs: NDArray[np.float64]) -> NDArray[np.bool_]:
        centre, radius = OBSTACLE
        return np.linalg.norm(np.atleast_2d(qs) - centre, axis=1) < radius

    def task_points(self, qs: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.asarray(qs, dtype=float)


class ScriptedDraws:
    """A keyframe distribution that returns its samples in order and counts the draws."""

    def __init__(self, *samples: tuple[float, float]) -> None:
        self.samples = [np.array(s, dtype=float) for s in samples]
        self.draws = 0

    def __call__(self, rng: np.random.Generator) -> NDArray[np.float64]:
        sample = self.samples[min(self.draws, len(self.samples) - 1)]
        self.draws += 1
        return sample.copy()

    def sample(self, n: int, random_state: int | None = None) -> NDArray[np.float64]:
        """The ``KernelDensity.sample`` the planner calls."""
        return np.vstack([self(np.random.default_rng(random_state)) for _ in range(n)])


def point(method: str, draws: ScriptedDraws):
    return intersection_point(
        ToySpace(),
        {"low", "right"},
        draws,
        method=method,
        rng=np.random.default_rng(0),
        omega_tolerance=0.075,
        relaxed_distance=RELAXED,
    )


def test_every_method_has_a_label() -> None:
    assert set(METHOD_LABELS) == set(METHODS)
    assert METHOD_LABELS["kf"] == "KF" and METHOD_LABELS["kf+resample"] == "KF+resample"


@pytest.mark.parametrize("sample", [NEAR, FAR])
def test_keyframe_only_takes_its_one_sample_as_it_is(sample: tuple[float, float]) -> None:
    draws = ScriptedDraws(sample, ON)
    found = point("kf", draws)
    assert draws.draws == 1  # never resampled, however far off the constraints
    assert found.valid and not found.on_manifold and found.attempts == 1
    np.testing.assert_array_equal(found.q, sample)  # not projected or optimised either


def test_keyframe_only_on_the_constraints_is_on_the_manifold() -> None:
    draws = ScriptedDraws(ON, NEAR)
    found = point("kf", draws)
    assert draws.draws == 1 and found.valid and found.on_manifold
    np.testing.assert_array_equal(found.q, ON)


def test_keyframe_only_in_collision_fails_at_once_with_its_reason() -> None:
    draws = ScriptedDraws(INSIDE_OBSTACLE, ON)
    found = point("kf", draws)
    assert draws.draws == 1 and not found.valid
    assert "in collision" in found.reason and "as it is" in found.reason


def test_resampling_redraws_until_a_sample_is_within_the_relaxed_tolerance() -> None:
    draws = ScriptedDraws(FAR, INSIDE_OBSTACLE, NEAR, ON)
    found = point("kf+resample", draws)
    assert draws.draws == 3 and found.valid and not found.on_manifold and found.attempts == 3
    np.testing.assert_array_equal(found.q, NEAR)  # the sample itself, not its projection
    always_far = ScriptedDraws(FAR)
    failed = point("kf+resample", always_far)
    assert always_far.draws == 20 and not failed.valid
    assert "beyond the relaxed tolerance" in failed.reason


def problem(draws: ScriptedDraws) -> PlanningProblem:
    """start —low— transition (low+right) —right— goal; only the transition is drawn."""
    points = np.array([ON])

    def keyframe(index: int, ids: set[str]) -> PlanningKeyframe:
        return PlanningKeyframe(index, True, frozenset(ids), points, draws)  # type: ignore[arg-type]

    keyframes = [keyframe(0, {"low"}), keyframe(1, {"low", "right"}), keyframe(2, {"right"})]
    return PlanningProblem(
        ToySpace(), keyframes, start=np.array([0.1, 0.1]), goal=np.array([0.9, 0.9])
    )


def plan(method: str, draws: ScriptedDraws):
    settings = IpdSettings(
        method=method, sampling="uniform", relaxed_distance=RELAXED, segment_time_limit=2.0
    )
    return plan_ipd(problem(draws), settings, seed=0)


def test_a_keyframe_only_sample_beyond_the_relaxed_tolerance_fails_its_segment() -> None:
    draws = ScriptedDraws(FAR, NEAR)
    result = plan("kf", draws)
    assert draws.draws == 1 and not result.success
    assert (
        result.reason.startswith("segment 1/2") and "beyond the relaxed tolerance" in result.reason
    )
    resampled = ScriptedDraws(FAR, NEAR)
    result = plan("kf+resample", resampled)
    assert resampled.draws == 2 and result.success, result.reason
    assert result.adherence_to_function < 1.0  # bridged to the off-manifold sample
    np.testing.assert_array_equal(result.nodes[1], NEAR)


def test_a_keyframe_only_sample_within_the_tolerance_is_bridged_and_counted_off() -> None:
    draws = ScriptedDraws(NEAR, ON)
    result = plan("kf", draws)
    assert draws.draws == 1 and result.success, result.reason
    np.testing.assert_array_equal(result.nodes[1], NEAR)
    assert all(segment.relaxed_states > 0 for segment in result.segments)
    assert 0.0 < result.adherence_to_function < 1.0
    again = plan("kf", ScriptedDraws(NEAR, ON))
    np.testing.assert_array_equal(again.path.q, result.path.q)  # deterministic given the seed
