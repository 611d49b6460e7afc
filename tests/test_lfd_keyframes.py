"""Keyframe segmentation of merged constraint sequences and the frames of each keyframe."""

from __future__ import annotations

import numpy as np
import pytest
from test_lfd_alignment import E, load_repair_demos, make_demo

from arc_editor.errors import LfdError
from arc_editor.lfd.alignment import Alignment, align_demonstrations
from arc_editor.lfd.keyframes import (
    KeyframeSpec,
    keyframe_points,
    segment_keyframes,
    transitions,
)

A = frozenset({"a"})
B = frozenset({"b"})
AB = frozenset({"a", "b"})

# () [0, 50), a [50, 120), a+b [120, 200), b [200, 260)
SEQUENCE = [E] * 50 + [A] * 70 + [AB] * 80 + [B] * 60


def summary(specs: list[KeyframeSpec]) -> list[tuple[str, int, int, tuple[str, ...]]]:
    return [
        (s.kind[0], int(s.steps[0]), int(s.steps[-1]) + 1, tuple(sorted(s.constraint_ids)))
        for s in specs
    ]


def test_transitions() -> None:
    assert transitions(SEQUENCE) == [50, 120, 200]
    assert transitions([A] * 5) == []


BOTH_SEGMENT_TABLE = [
    ("b", 0, 10, ()),
    ("i", 20, 30, ()),
    ("b", 45, 55, ("a",)),
    ("i", 65, 75, ("a",)),
    ("i", 85, 95, ("a",)),
    ("i", 105, 115, ("a",)),
    ("b", 115, 125, ("a", "b")),
    ("i", 135, 145, ("a", "b")),
    ("i", 155, 165, ("a", "b")),
    ("i", 175, 185, ("a", "b")),
    ("b", 195, 205, ("a", "b")),  # where "a" ends: both sides
    ("i", 215, 225, ("b",)),
    ("i", 235, 245, ("b",)),
    ("b", 250, 260, ("b",)),
]


def test_segmentation_rule_both_inheriting_the_segment() -> None:
    specs = segment_keyframes(
        SEQUENCE, window=10, interval=20, boundary_rule="both", inherit="segment"
    )
    assert summary(specs) == BOTH_SEGMENT_TABLE
    assert [s.index for s in specs] == list(range(len(specs)))


def test_intermediates_inherit_the_preceding_boundary_by_default() -> None:
    """Thesis rule: after the boundary where "a" ends, the intermediates still carry "a"."""
    specs = segment_keyframes(SEQUENCE, window=10, interval=20, boundary_rule="both")
    expected = [
        (kind, start, end, ("a", "b") if start in (215, 235) else ids)
        for kind, start, end, ids in BOTH_SEGMENT_TABLE
    ]
    assert summary(specs) == expected
    with pytest.raises(LfdError, match="inherit"):
        segment_keyframes(SEQUENCE, inherit="nope")


def test_segmentation_rule_after() -> None:
    both = segment_keyframes(SEQUENCE, boundary_rule="both", inherit="segment")
    after = segment_keyframes(SEQUENCE, boundary_rule="after", inherit="segment")
    assert [(k, s, e) for k, s, e, _ in summary(after)] == [
        (k, s, e) for k, s, e, _ in summary(both)
    ]
    changed = [
        (int(x.steps[0]), sorted(x.constraint_ids), sorted(y.constraint_ids))
        for x, y in zip(both, after, strict=True)
        if x.constraint_ids != y.constraint_ids
    ]
    assert changed == [(195, ["a", "b"], ["b"])]
    # removing constraints: the lab's rule leaves the transition keyframe unconstrained
    specs = segment_keyframes([A] * 40 + [E] * 40, boundary_rule="after")
    assert [sorted(s.constraint_ids) for s in specs if s.kind == "boundary"] == [["a"], [], []]
    specs = segment_keyframes([A] * 40 + [E] * 40, boundary_rule="both")
    assert [sorted(s.constraint_ids) for s in specs if s.kind == "boundary"] == [["a"], ["a"], []]


def test_intermediate_windows_never_overlap_boundaries() -> None:
    for window, interval in ((10, 20), (6, 7), (15, 9), (1, 1)):
        specs = segment_keyframes(SEQUENCE, window=window, interval=interval)
        boundary = set().union(*(set(s.steps.tolist()) for s in specs if s.kind == "boundary"))
        for spec in specs:
            assert len(spec.steps) == window
            assert np.all(np.diff(spec.steps) == 1)
            if spec.kind == "intermediate":
                assert not boundary & set(spec.steps.tolist())
        centres = [int(s.steps[0]) for s in specs]
        assert centres == sorted(centres)


def test_no_transition_and_tiny_sequences() -> None:
    specs = segment_keyframes([A] * 100)
    assert [s.kind for s in specs] == ["boundary"] + ["intermediate"] * 4 + ["boundary"]
    assert all(s.constraint_ids == A for s in specs)
    assert summary(segment_keyframes([A])) == [("b", 0, 1, ("a",))]
    assert summary(segment_keyframes([E, A, A], window=10)) == [
        ("b", 0, 3, ()),
        ("b", 0, 3, ("a",)),
        ("b", 0, 3, ("a",)),
    ]


def test_close_transitions_give_no_intermediate_between() -> None:
    specs = segment_keyframes([E] * 50 + [A] * 3 + [AB] * 50, window=10, interval=20)
    kinds = [(s.kind[0], int(s.steps[0])) for s in specs]
    assert ("b", 45) in kinds and ("b", 48) in kinds
    assert kinds.index(("b", 48)) == kinds.index(("b", 45)) + 1


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"boundary_rule": "before"}, "boundary_rule"),
        ({"window": 0}, "window"),
        ({"interval": 0}, "interval"),
        ({"window": 2.5}, "window"),
    ],
)
def test_bad_arguments(kwargs, message) -> None:
    with pytest.raises(LfdError, match=message):
        segment_keyframes(SEQUENCE, **kwargs)
    with pytest.raises(LfdError, match="no steps"):
        segment_keyframes([])


# --------------------------------------------------------------------------- keyframe_points


def test_keyframe_points_shapes_and_repeats() -> None:
    rest = np.tile(np.arange(7.0), (6, 1))  # the arm at rest: identical joints
    moving = np.arange(42.0).reshape(6, 7)
    back_and_forth = np.array([moving[0], moving[1], moving[0], moving[0], moving[1], moving[2]])
    demos = [make_demo(rest), make_demo(moving), make_demo(back_and_forth)]
    ramp = np.arange(6, dtype=np.int64)
    warped = np.array([0, 1, 1, 1, 2, 3, 4, 5], dtype=np.int64)  # frame 1 repeated by DTW
    alignment = Alignment(
        reference=1,
        indices=(np.array([0, 1, 2, 3, 4, 5, 5, 5]), warped, np.concatenate([ramp, [5, 5]])),
        applied=(E,) * 8,
        iterations=1,
    )
    spec = KeyframeSpec(index=0, kind="boundary", steps=np.arange(0, 6), constraint_ids=E)
    full = keyframe_points(demos, alignment, spec, drop_repeats=False)
    assert full.shape == (18, 7) and full.dtype == np.float64
    points = keyframe_points(demos, alignment, spec)
    expected = np.concatenate(
        [rest[:1], moving[[0, 1, 2, 3]], back_and_forth[[0, 1, 2, 4, 5]]]  # 1 + 4 + 5
    )
    np.testing.assert_array_equal(points, expected)
    lone = KeyframeSpec(index=1, kind="intermediate", steps=np.array([6, 7]), constraint_ids=E)
    # demos 0 and 2 show one repeated frame (kept once, never emptied), demo 1 frames 4 and 5
    np.testing.assert_array_equal(
        keyframe_points(demos, alignment, lone),
        np.stack([rest[5], moving[4], moving[5], back_and_forth[5]]),
    )
    with pytest.raises(LfdError, match="outside"):
        bad = KeyframeSpec(index=2, kind="boundary", steps=np.array([7, 8]), constraint_ids=E)
        keyframe_points(demos, alignment, bad)
    with pytest.raises(LfdError, match="2 demonstrations"):
        keyframe_points(demos[:2], alignment, spec)


# --------------------------------------------------------------------------- real data


def test_real_keyframes() -> None:
    demos = load_repair_demos()
    alignment = align_demonstrations(demos)
    results = {}
    for rule in ("both", "after"):
        specs = segment_keyframes(alignment.applied, window=10, interval=20, boundary_rule=rule)
        boundary = [s for s in specs if s.kind == "boundary"]
        assert len(boundary) == 6  # start, 4 transitions, end
        results[rule] = [sorted(s.constraint_ids) for s in boundary]
        for spec in specs:
            points = keyframe_points(demos, alignment, spec)
            assert points.shape[1] == 7 and 4 <= len(points) <= 40
            assert len(keyframe_points(demos, alignment, spec, drop_repeats=False)) == 40
    assert results["both"] == [[], ["2"], ["1", "2"], ["1", "2"], ["2"], []]
    assert results["after"] == [[], ["2"], ["1", "2"], ["2"], [], []]
