"""DTW alignment of demonstrations and the merge of their constraint annotations."""

from __future__ import annotations

import copy
import itertools
from pathlib import Path

import numpy as np
import pytest
from real_data import require_data

from arc_editor.demos import Demonstration, find_demo_files, load_demonstration
from arc_editor.errors import LfdError
from arc_editor.lfd.alignment import (
    Alignment,
    align_demonstrations,
    merge_applied,
    project_onto_reference,
    warping_path,
)
from arc_editor.paths import data_dir

E: frozenset[str] = frozenset()
A = frozenset({"a"})
B = frozenset({"b"})
AB = frozenset({"a", "b"})


def make_demo(q: np.ndarray, applied: list[frozenset[str]] | None = None, name: str = "d"):
    n = len(q)
    quats = np.zeros((n, 4))
    quats[:, 0] = 1.0
    return Demonstration(
        times=np.arange(n, dtype=float) * 0.02,
        q=np.asarray(q, dtype=float),
        positions=np.zeros((n, 3)),
        quaternions_wxyz=quats,
        gripper=np.zeros(n),
        applied=list(applied) if applied is not None else [E] * n,
        metadata={"name": name},
    )


def curve(phase: np.ndarray) -> np.ndarray:
    """A smooth 7-D joint trajectory as a function of progress in [0, 1]."""
    k = np.arange(1, 8)
    return np.sin(np.outer(phase, k) * 1.3 + k) * 0.5 + 0.1 * k


def warped_demos() -> list[Demonstration]:
    """Three runs of one motion at different, uneven speeds; the middle one is annotated."""
    phases = [
        np.linspace(0, 1, 60),
        np.linspace(0, 1, 90) ** 1.4,
        np.sqrt(np.linspace(0, 1, 75)),
    ]
    demos = [make_demo(curve(p), name=f"d{i}") for i, p in enumerate(phases)]
    p = phases[1]
    demos[1].applied = [A if 0.3 <= x < 0.6 else AB if 0.6 <= x < 0.8 else E for x in p]
    return demos


def run_lengths(sequence) -> list[tuple[tuple[str, ...], int]]:
    return [(tuple(sorted(k)), len(list(g))) for k, g in itertools.groupby(sequence)]


def check_alignment(alignment: Alignment, demos: list[Demonstration]) -> None:
    lengths = {len(index) for index in alignment.indices}
    assert lengths == {alignment.length}
    assert len(alignment.indices) == len(demos)
    for index, demo in zip(alignment.indices, demos, strict=True):
        assert index.dtype == np.int64
        assert np.all(np.diff(index) >= 0)
        assert index[0] == 0
        assert index[-1] == demo.n_frames - 1


# --------------------------------------------------------------------------- DTW itself


def brute_force_dtw(a: np.ndarray, b: np.ndarray) -> float:
    """Textbook DTW with the Euclidean local cost (sum of distances along the path)."""
    cost = np.linalg.norm(a[:, None, :] - b[None, :, :], axis=2)
    acc = np.full((len(a) + 1, len(b) + 1), np.inf)
    acc[0, 0] = 0.0
    for i in range(1, len(a) + 1):
        for j in range(1, len(b) + 1):
            acc[i, j] = cost[i - 1, j - 1] + min(acc[i - 1, j], acc[i, j - 1], acc[i - 1, j - 1])
    return float(acc[-1, -1])


def test_warping_path_is_optimal_for_the_euclidean_cost() -> None:
    rng = np.random.default_rng(3)
    for _ in range(5):
        a = rng.normal(size=(17, 7))
        b = rng.normal(size=(23, 7))
        path = warping_path(a, b)
        assert tuple(path[0]) == (0, 0)
        assert tuple(path[-1]) == (16, 22)
        steps = np.diff(path, axis=0)
        assert np.all((steps >= 0) & (steps <= 1)) and np.all(steps.sum(axis=1) >= 1)
        along = np.linalg.norm(a[path[:, 0]] - b[path[:, 1]], axis=1).sum()
        assert along == pytest.approx(brute_force_dtw(a, b), rel=1e-9)


def test_projection_takes_the_middle_match_and_pins_the_ends() -> None:
    path = np.array([[0, 0], [1, 0], [2, 0], [3, 1], [4, 2], [5, 2], [6, 2], [7, 2]])
    assert project_onto_reference(path, 3).tolist() == [0, 3, 7]
    path = np.array([[0, 0], [1, 1], [2, 1], [3, 1], [4, 2]])
    assert project_onto_reference(path, 3).tolist() == [0, 2, 4]


# --------------------------------------------------------------------------- alignment


def test_aligns_time_warped_copies_of_one_motion() -> None:
    base = curve(np.linspace(0, 1, 40))
    slow = np.repeat(base, 2, axis=0)  # the same motion at half speed
    demos = [make_demo(base), make_demo(slow)]
    alignment = align_demonstrations(demos)
    check_alignment(alignment, demos)
    assert alignment.reference == 1
    np.testing.assert_array_equal(
        demos[0].q[alignment.indices[0]], demos[1].q[alignment.indices[1]]
    )


def test_equal_lengths_monotone_and_covering() -> None:
    demos = warped_demos()
    for reference in ("longest", "shortest", 0, 1, 2):
        alignment = align_demonstrations(demos, reference=reference)
        check_alignment(alignment, demos)
        assert 1 <= alignment.iterations <= 10


def test_inputs_are_not_modified() -> None:
    demos = warped_demos()
    before = copy.deepcopy(demos)
    align_demonstrations(demos)
    align_demonstrations(demos, reference="shortest", max_iterations=1)
    for got, kept in zip(demos, before, strict=True):
        np.testing.assert_array_equal(got.q, kept.q)
        np.testing.assert_array_equal(got.times, kept.times)
        assert got.applied == kept.applied
        assert got.metadata == kept.metadata


def test_deterministic() -> None:
    demos = warped_demos()
    first = align_demonstrations(demos)
    second = align_demonstrations(demos)
    assert first.iterations == second.iterations
    assert first.applied == second.applied
    for x, y in zip(first.indices, second.indices, strict=True):
        np.testing.assert_array_equal(x, y)


def test_reference_choice_is_respected() -> None:
    demos = warped_demos()  # 60, 90, 75 frames
    assert align_demonstrations(demos).reference == 1
    assert align_demonstrations(demos, reference="shortest").reference == 0
    assert align_demonstrations(demos, reference=2).reference == 2
    # One pass and the projection: every demo is shown on the reference's own frames.
    for reference, n in ((0, 60), (1, 90), (2, 75)):
        alignment = align_demonstrations(demos, reference=reference, max_iterations=1)
        assert alignment.iterations == 1
        assert alignment.length == n
        np.testing.assert_array_equal(alignment.indices[reference], np.arange(n))
        check_alignment(alignment, demos)


def test_stops_within_max_iterations() -> None:
    demos = warped_demos()
    for max_iterations in (1, 2, 3):
        alignment = align_demonstrations(demos, max_iterations=max_iterations)
        assert alignment.iterations <= max_iterations
        check_alignment(alignment, demos)


def test_single_demonstration() -> None:
    demo = warped_demos()[1]
    alignment = align_demonstrations([demo])
    assert alignment.iterations == 0
    np.testing.assert_array_equal(alignment.indices[0], np.arange(demo.n_frames))
    assert alignment.applied == tuple(demo.applied)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"reference": "median"}, "reference must be one of"),
        ({"reference": 3}, "out of range"),
        ({"reference": True}, "reference must be"),
        ({"max_iterations": 0}, "at least 1"),
    ],
)
def test_bad_arguments(kwargs, message) -> None:
    with pytest.raises(LfdError, match=message):
        align_demonstrations(warped_demos(), **kwargs)


def test_bad_demonstrations() -> None:
    with pytest.raises(LfdError, match="no demonstrations"):
        align_demonstrations([])
    empty = make_demo(np.zeros((0, 7)), name="empty")
    with pytest.raises(LfdError, match=r"'empty'.*no frames"):
        align_demonstrations([warped_demos()[0], empty])


def test_annotations_spread_onto_unannotated_demos() -> None:
    demos = warped_demos()
    alignment = align_demonstrations(demos)
    # the merged sequence has the annotated demo's transitions, in its order
    assert [ids for ids, _ in run_lengths(alignment.applied)] == [(), ("a",), ("a", "b"), ()]
    for demo, index in zip(demos, alignment.indices, strict=True):
        for step, frame in enumerate(index):
            assert demo.applied[frame] <= alignment.applied[step]
    # the unannotated demos' frames around the same progress now carry the constraints
    progress = np.sqrt(np.linspace(0, 1, 75))  # demo 2
    frames = {int(f) for f, ids in zip(alignment.indices[2], alignment.applied, strict=True)}
    labelled = [
        int(f) for f, ids in zip(alignment.indices[2], alignment.applied, strict=True) if "b" in ids
    ]
    assert labelled and frames == set(range(75))
    assert 0.5 < progress[labelled[0]] < 0.7 and 0.7 < progress[labelled[-1]] < 0.9


# --------------------------------------------------------------------------- merge_applied


def test_merge_is_the_union() -> None:
    first = [E, A, A, E, E]
    second = [E, E, B, B, E]
    assert merge_applied([first, second], max_gap=0) == (E, A, AB, B, E)
    assert merge_applied([first]) == tuple(first)
    assert merge_applied([]) == ()


def test_merge_debounces_short_gaps_only() -> None:
    # Two annotators whose "a" intervals leave a 3-step gap: on/off/on flicker.
    first = [E] * 5 + [A] * 10 + [E] * 25
    second = [E] * 18 + [A] * 10 + [E] * 12
    merged = merge_applied([first, second], max_gap=5)
    assert run_lengths(merged) == [((), 5), (("a",), 23), ((), 12)]
    assert run_lengths(merge_applied([first, second], max_gap=2)) == [
        ((), 5),
        (("a",), 10),
        ((), 3),
        (("a",), 10),
        ((), 12),
    ]
    # gaps touching the ends are not gaps; a short isolated run is kept
    edge = [E, E, A, A, A, A, E, E]
    assert merge_applied([edge], max_gap=5) == tuple(edge)
    blip = [E] * 10 + [B] + [E] * 10
    assert merge_applied([blip]) == tuple(blip)


def test_merge_debounce_is_per_constraint() -> None:
    sequence = [A] * 4 + [AB] * 2 + [A] * 2 + [AB] * 2 + [A] * 4
    assert run_lengths(merge_applied([sequence], max_gap=2)) == [
        (("a",), 4),
        (("a", "b"), 6),
        (("a",), 4),
    ]


def test_merge_keeps_consistent_offsets() -> None:
    def annotated(on_a: int, on_ab: int, off: int) -> list[frozenset[str]]:
        return [E] * on_a + [A] * (on_ab - on_a) + [AB] * (off - on_ab) + [E] * (100 - off)

    merged = merge_applied([annotated(20, 50, 80), annotated(24, 46, 85)])
    assert run_lengths(merged) == [((), 20), (("a",), 26), (("a", "b"), 39), ((), 15)]


def test_merge_rejects_reversed_transitions() -> None:
    # demo 0 ends "a" (step 50) before starting "b" (60); demo 1 starts "b" at 30.
    first = [A if 10 <= i < 50 else B if 60 <= i < 100 else E for i in range(120)]
    second = [B if 30 <= i < 70 else E for i in range(120)]
    with pytest.raises(LfdError, match=r"demonstration 0.*'a off'.*'b on'"):
        merge_applied([first, second])
    # a reversal within the debounce tolerance is accepted
    near = [B if 47 <= i < 70 else E for i in range(120)]
    shifted = [A if 10 <= i < 50 else B if 50 <= i < 100 else E for i in range(120)]
    merged = merge_applied([shifted, near])
    assert run_lengths(merged) == [((), 10), (("a",), 37), (("a", "b"), 3), (("b",), 50), ((), 20)]


def test_merge_accepts_an_order_some_demonstration_has() -> None:
    """Like the real IPD pouring demos: one ends "a" before "b" starts, the other overlaps them."""
    ends_first = [A if 10 <= i < 50 else B if 60 <= i < 100 else E for i in range(120)]
    overlaps = [
        E if i < 10 else A if i < 55 else AB if i < 65 else B if i < 100 else E for i in range(120)
    ]
    merged = merge_applied([ends_first, overlaps])
    assert run_lengths(merged) == [((), 10), (("a",), 45), (("a", "b"), 10), (("b",), 35), ((), 20)]


def test_merge_rejects_bad_input() -> None:
    with pytest.raises(LfdError, match="different lengths"):
        merge_applied([[E, E], [E]])
    with pytest.raises(LfdError, match="max_gap"):
        merge_applied([[E]], max_gap=-1)


# --------------------------------------------------------------------------- real data

REPAIR = data_dir() / "cairo_lfd" / "cup_pour_repair"


def load_repair_demos() -> list[Demonstration]:
    require_data("cairo_lfd", "cup_pour_repair", "poor")
    require_data("cairo_lfd", "cup_pour_repair", "constrained")
    files: list[Path] = find_demo_files(REPAIR / "poor") + find_demo_files(REPAIR / "constrained")
    return [load_demonstration(path) for path in files]


@pytest.fixture(scope="module")
def repair_demos() -> list[Demonstration]:
    return load_repair_demos()


def test_real_alignment(repair_demos) -> None:
    demos = repair_demos
    assert [d.n_frames for d in demos] == [827, 857, 869, 1444]
    before = [(d.q.copy(), list(d.applied)) for d in demos]
    # Its time (~0.35 s on a 2-core machine) is measured by benchmarks/lfd_build.py.
    alignment = align_demonstrations(demos)
    check_alignment(alignment, demos)
    assert alignment.reference == 3  # the constrained demo is the longest
    assert alignment.iterations <= 10
    for (q, applied), demo in zip(before, demos, strict=True):
        np.testing.assert_array_equal(q, demo.q)
        assert applied == demo.applied
    again = align_demonstrations(demos)
    for x, y in zip(alignment.indices, again.indices, strict=True):
        np.testing.assert_array_equal(x, y)


def test_real_merged_constraints(repair_demos) -> None:
    demos = repair_demos
    constrained = demos[3]
    own = [ids for ids, _ in run_lengths(constrained.applied)]
    assert own == [(), ("2",), ("1", "2"), ("2",), ()]
    for reference in ("longest", "shortest"):
        alignment = align_demonstrations(demos, reference=reference)
        assert [ids for ids, _ in run_lengths(alignment.applied)] == own
        # every constrained frame keeps its ids at its aligned steps
        for step, frame in enumerate(alignment.indices[3]):
            assert constrained.applied[frame] <= alignment.applied[step]
        # ids 1 and 2 spread onto the aligned frames of each poor demo
        for k in range(3):
            for cid in ("1", "2"):
                frames = {
                    int(f)
                    for f, ids in zip(alignment.indices[k], alignment.applied, strict=True)
                    if cid in ids
                }
                assert frames, (k, cid)
