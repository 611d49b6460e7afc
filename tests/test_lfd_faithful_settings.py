"""The learning settings of the independent implementation (``bench repair``'s default): one DTW
pass, a keyframe count instead of a step interval, every keyframe relearnt from its samples."""

from __future__ import annotations

import dataclasses
import itertools
from dataclasses import replace

import numpy as np
import pytest

from arc_editor.constraints import ConstraintSet
from arc_editor.demos import find_demo_files, load_demonstrations
from arc_editor.lfd import LearningParameters, build_skill
from arc_editor.lfd.alignment import align_demonstrations
from arc_editor.lfd.reconstruction import choose_waypoint
from arc_editor.robot import Sawyer
from arc_editor.workspace import builtin_constraints, builtin_demo_dir


@pytest.fixture(scope="module")
def demos() -> list:
    loaded, errors = load_demonstrations(find_demo_files(builtin_demo_dir("pouring"))[:4])
    assert not errors
    return loaded


@pytest.fixture(scope="module")
def constraints() -> ConstraintSet:
    return ConstraintSet.load(builtin_constraints("pouring"))


def test_one_dtw_pass_keeps_the_reference_length(demos: list) -> None:
    one = align_demonstrations(demos, max_iterations=1)
    longest = max(len(d.q) for d in demos)
    assert one.iterations == 1 and one.length == longest
    reference = one.indices[one.reference]
    assert np.array_equal(reference, np.arange(longest))  # the reference is not warped
    iterated = align_demonstrations(demos)
    assert iterated.length > longest  # re-referencing grows the aligned sequence


def test_keyframe_count_gives_about_that_many_keyframes(
    demos: list, constraints: ConstraintSet, robot: Sawyer
) -> None:
    params = LearningParameters(dtw_passes=1, keyframe_count=20, window=11)
    skill = build_skill(demos, constraints, robot=robot, params=params)
    spacing = skill.alignment.length // 20
    intermediates = [k for k in skill.keyframes if k.kind == "intermediate"]
    # about 20 keyframes over the task (a few places fall inside boundary windows)
    assert 12 <= len(skill.keyframes) <= 24
    centres = [int(k.spec.steps[5]) for k in intermediates]
    gaps = {b - a for a, b in itertools.pairwise(centres)}
    assert spacing in gaps and min(gaps) >= spacing
    assert {len(k.spec.steps) for k in skill.keyframes} == {11}


def test_relearning_every_keyframe_refits_unconstrained_ones_on_samples(
    demos: list, robot: Sawyer
) -> None:
    free = ConstraintSet([])
    demos = [dataclasses.replace(d, applied=[frozenset()] * d.n_frames) for d in demos]
    kept = build_skill(demos, free, robot=robot, params=LearningParameters(dtw_passes=1))
    relearnt = build_skill(
        demos,
        free,
        robot=robot,
        params=LearningParameters(dtw_passes=1, relearn_unconstrained=True, relearn_samples=50),
    )
    for before, after in zip(kept.keyframes, relearnt.keyframes, strict=True):
        assert before.points is before.data or np.array_equal(before.points, before.data)
        assert len(after.points) <= 50 and not np.array_equal(after.points, after.data)
        assert robot.joint_limits.contains(after.points).all()


def test_reconstruction_can_draw_until_enough_samples_are_valid(
    demos: list, constraints: ConstraintSet, robot: Sawyer
) -> None:
    skill = build_skill(demos, constraints, robot=robot, params=LearningParameters(dtw_passes=1))
    # a constrained keyframe whose KDE also puts mass outside its constraints
    keyframe = min(
        (k for k in skill.active_keyframes if k.constraint_ids),
        key=lambda k: k.feasibility,
    )
    assert keyframe.feasibility < 1.0
    once, _ = choose_waypoint(keyframe, robot, constraints, skill.params, 0, None)
    until = replace(skill.params, reconstruction_max_draws=5000)
    enough, _ = choose_waypoint(keyframe, robot, constraints, until, 0, None)
    assert once is not None and enough is not None
    assert once.total_samples == 50 and once.valid_samples < 50
    assert enough.valid_samples == 50 and enough.total_samples > 50
    # the first batch is the same stream: its best valid sample is still a candidate
    assert enough.log_likelihood >= once.log_likelihood
    capped = replace(skill.params, reconstruction_max_draws=60)
    few, _ = choose_waypoint(keyframe, robot, constraints, capped, 0, None)
    assert few is not None and few.total_samples == 60
