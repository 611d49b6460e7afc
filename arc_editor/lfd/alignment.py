"""Time alignment of demonstrations with DTW and the merge of their constraint annotations.

Thesis Algorithm 1 (CC-LfD trajectory preprocessing), with the lab's mistakes fixed: exact DTW
(``dtaidistance``, C implementation) with the Euclidean distance in joint space instead of
approximate fastdtw with the Manhattan distance, no mutation of the demonstrations (everything is
an index array into the original frames) and a guaranteed stop.

An alignment of :math:`D` demonstrations is, for each demonstration :math:`k`, a monotone index
array :math:`I_k \\in \\mathbb{N}^L`: aligned step :math:`i` shows frame :math:`I_k[i]` of
demonstration :math:`k`, and every demonstration has the same number of steps :math:`L`.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from arc_editor.demos import Demonstration
from arc_editor.errors import LfdError

REFERENCE_CHOICES = ("longest", "shortest")
"""Named reference choices; an ``int`` picks a demonstration by its index."""

DEFAULT_REFERENCE = "longest"
"""The longest demonstration (by frame count) is the default reference.

On the real cup-pour repair data the choice matters: aligning against the longest demonstration
gave ~86 % one-shot repair in a prototype, against the shortest ~12 % (the choice stretches or
squeezes the poor demonstrations' early tip).
"""

DEBOUNCE_STEPS = 5
"""Longest gap (aligned steps) in a merged constraint that is filled: on/off/on becomes on."""


class Alignment(NamedTuple):
    """The result of :func:`align_demonstrations`.

    Attributes:
        reference: index (into the demos list) of the reference demonstration chosen for the
            first DTW pass (the ``reference`` argument resolved).
        indices: per demonstration, the original frame index at each aligned step; every array
            has the same length :math:`L`, is non-decreasing and starts at frame 0 and ends at
            the last frame (for :math:`L \\ge 2`).
        applied: the merged constraint ids at each aligned step (:func:`merge_applied`).
        iterations: DTW passes made (0 for a single demonstration).
    """

    reference: int
    indices: tuple[NDArray[np.int64], ...]
    applied: tuple[frozenset[str], ...]
    iterations: int

    @property
    def length(self) -> int:
        """The number of aligned steps :math:`L`."""
        return len(self.applied)


def resolve_reference(lengths: Sequence[int], reference: str | int) -> int:
    """The index of the reference demonstration; ties go to the lowest index."""
    if isinstance(reference, bool) or not isinstance(reference, int | str):
        raise LfdError(f"reference must be 'longest', 'shortest' or an index, got {reference!r}")
    if isinstance(reference, str):
        if reference not in REFERENCE_CHOICES:
            raise LfdError(
                f"reference must be one of {REFERENCE_CHOICES} or an index, got {reference!r}"
            )
        pick = np.argmax if reference == "longest" else np.argmin
        return int(pick(np.asarray(lengths)))
    if not 0 <= reference < len(lengths):
        raise LfdError(
            f"reference index {reference} is out of range for {len(lengths)} demonstrations"
        )
    return reference


def warping_path(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.int64]:
    """The exact DTW warping path between two (N, d) and (M, d) sequences, as a (P, 2) array.

    The local cost is the Euclidean distance :math:`\\lVert a_i - b_j \\rVert_2`; the path
    minimises its sum. Rows ``(i, j)`` run from ``(0, 0)`` to ``(N-1, M-1)``, both columns
    non-decreasing, each step advancing ``i``, ``j`` or both by one.

    dtaidistance 2.5.1's ``dtw_ndim.warping_path(..., use_c=True, inner_dist="euclidean")`` drops
    ``inner_dist`` on its way to C and silently uses the squared Euclidean cost, so its C routine
    is called directly with the setting (a test checks optimality against a textbook DTW).
    """
    try:
        from dtaidistance import dtw_cc
    except ImportError as exc:  # pragma: no cover - the wheel ships the C extension
        raise LfdError("dtaidistance was installed without its C extension") from exc
    a = np.ascontiguousarray(a, dtype=np.float64)
    b = np.ascontiguousarray(b, dtype=np.float64)
    if a.ndim != 2 or b.ndim != 2 or a.shape[1] != b.shape[1]:
        raise LfdError(f"cannot warp sequences of shapes {a.shape} and {b.shape}")
    path = dtw_cc.warping_path_ndim(
        a, b, ndim=a.shape[1], include_distance=False, inner_dist="euclidean"
    )
    return np.asarray(path, dtype=np.int64).reshape(-1, 2)


def project_onto_reference(path: NDArray[np.int64], n_reference: int) -> NDArray[np.int64]:
    """For each reference step ``j``, the position in the other sequence matched to it.

    When several positions match one reference step, the middle one is taken, except at the
    first reference step (the first match) and the last (the last match), so the projection
    still starts at position 0 and ends at the last position.
    """
    j = path[:, 1]
    steps = np.arange(n_reference)
    first = np.searchsorted(j, steps, side="left")
    last = np.searchsorted(j, steps, side="right") - 1
    chosen = (first + last) // 2
    chosen[0] = first[0]
    chosen[-1] = last[-1]
    return path[chosen, 0]


def align_demonstrations(
    demos: Sequence[Demonstration],
    *,
    reference: str | int = DEFAULT_REFERENCE,
    max_iterations: int = 10,
) -> Alignment:
    """Align demonstrations in time by iterated DTW on their joint trajectories (thesis Alg. 1).

    Procedure, on index arrays :math:`I_k` (initially :math:`0..N_k-1`):

    1. The reference :math:`r` is the longest demonstration by frame count (``"longest"``),
       the shortest (``"shortest"``) or the given index; ties go to the lowest index.
    2. A pass: for every :math:`k \\ne r`, compute the DTW warping path :math:`P_k` between
       :math:`q_k[I_k]` and :math:`q_r[I_r]` and warp onto it, :math:`I_k \\leftarrow
       I_k[P_k^{(0)}]`, so the warped sequence has the path's length
       :math:`|P_k| \\ge \\max(|I_k|, |I_r|)` (frames repeat where one frame matches several).
       The reference keeps :math:`I_r` (its path to itself is the diagonal).
    3. If all :math:`|I_k|` are equal, stop. Otherwise the longest warped sequence becomes the
       reference (lowest index on ties) and another pass is made, at most ``max_iterations``.
    4. If lengths still differ after ``max_iterations`` passes, each :math:`I_k` of the last
       pass is replaced by its projection onto the last reference's steps
       (:func:`project_onto_reference`: for each reference step the matched frame, the middle
       one of several), so :math:`|I_k| = |I_r|` for all :math:`k`.

    Guarantee: at most ``max_iterations`` DTW passes (each :math:`D-1` exact DTWs), and the result
    always has equal lengths. Every :math:`I_k` is non-decreasing, starts at frame 0 and ends at
    the last frame; without the projection every frame of every demonstration appears.
    The projection may skip frames (never the first or last), and so could skip a constraint
    annotation run shorter than the compression there. The inputs are never modified.

    The merged constraints per aligned step are :func:`merge_applied` of the demonstrations'
    annotations at their aligned frames.

    Raises:
        LfdError: no demonstrations, a demonstration without frames, a bad ``reference`` or
            ``max_iterations < 1``, or annotations whose transitions conflict in order.
    """
    if not demos:
        raise LfdError("cannot align: no demonstrations")
    if isinstance(max_iterations, bool) or not isinstance(max_iterations, int):
        raise LfdError(f"max_iterations must be an integer, got {max_iterations!r}")
    if max_iterations < 1:
        raise LfdError(f"max_iterations must be at least 1, got {max_iterations}")
    for k, demo in enumerate(demos):
        if len(demo.q) == 0:
            raise LfdError(f"cannot align demonstration {k} ({demo.name!r}): it has no frames")
    lengths = [len(demo.q) for demo in demos]
    first_reference = resolve_reference(lengths, reference)
    trajectories = [np.asarray(demo.q, dtype=np.float64) for demo in demos]
    indices = [np.arange(n, dtype=np.int64) for n in lengths]

    current = first_reference
    iterations = 0
    while len(demos) > 1:
        iterations += 1
        reference_sequence = trajectories[current][indices[current]]
        previous = list(indices)
        paths: dict[int, NDArray[np.int64]] = {}
        for k, trajectory in enumerate(trajectories):
            if k == current:
                continue
            paths[k] = warping_path(trajectory[previous[k]], reference_sequence)
            indices[k] = previous[k][paths[k][:, 0]]
        if len({len(index) for index in indices}) == 1:
            break
        if iterations >= max_iterations:
            n_reference = len(reference_sequence)
            for k, path in paths.items():
                indices[k] = previous[k][project_onto_reference(path, n_reference)]
            break
        current = int(np.argmax([len(index) for index in indices]))

    per_demo = [
        [demo.applied[frame] for frame in index.tolist()]
        for demo, index in zip(demos, indices, strict=True)
    ]
    return Alignment(
        reference=first_reference,
        indices=tuple(indices),
        applied=merge_applied(per_demo),
        iterations=iterations,
    )


def _runs(mask: NDArray[np.bool_]) -> NDArray[np.int64]:
    """The ``True`` runs of a Boolean array as (R, 2) ``[start, stop)`` rows."""
    padded = np.concatenate(([False], mask, [False])).astype(np.int8)
    edges = np.flatnonzero(np.diff(padded))
    return edges.reshape(-1, 2).astype(np.int64)


def _fill_gaps(mask: NDArray[np.bool_], max_gap: int) -> NDArray[np.bool_]:
    """``mask`` with interior ``False`` runs of at most ``max_gap`` steps set to ``True``."""
    filled = mask.copy()
    runs = _runs(mask)
    for (_, stop), (start, _) in itertools.pairwise(runs):
        if start - stop <= max_gap:
            filled[stop:start] = True
    return filled


def _check_transition_order(
    per_demo: Sequence[Sequence[frozenset[str]]],
    merged: dict[str, NDArray[np.bool_]],
    tolerance: int,
) -> None:
    """Raise if the merge orders two transitions in a way no demonstration does.

    Each demonstration's transitions are the starts and stops of its on-runs per constraint id.
    Each run lies inside one merged run; the merged run's start is where the first run it holds
    turns on, its stop where the last one turns off (the others were absorbed by the union or
    the debounce). Two transitions at demo steps :math:`s_a < s_b` with merged steps
    :math:`m_a, m_b` are reversed when :math:`m_a - m_b > \\text{tolerance}`. Demonstrations may
    disagree (one stops "clearance" before "over" starts, another lets them overlap): a
    reversal is an error only when no demonstration has the merged order itself.
    """
    reversals: list[tuple[int, tuple[int, int, str], tuple[int, int, str]]] = []
    orders: list[dict[str, int]] = []
    for k, sequence in enumerate(per_demo):
        ids = sorted(set().union(*sequence))
        order: dict[str, int] = {}
        orders.append(order)
        if not ids:
            continue
        events: list[tuple[int, int, str]] = []  # (demo step, merged step, description)
        for cid in ids:
            own = _runs(np.fromiter((cid in s for s in sequence), bool, len(sequence)))
            for start, stop in _runs(merged[cid]):
                inside = own[(own[:, 0] >= start) & (own[:, 1] <= stop)]
                if len(inside):
                    events.append((int(inside[0, 0]), int(start), f"{cid} on"))
                    events.append((int(inside[-1, 1]), int(stop), f"{cid} off"))
        events.sort()
        for step, _, description in events:
            order.setdefault(description, step)
        earlier: tuple[int, int, str] | None = None  # latest merged step among earlier steps
        group: list[tuple[int, int, str]] = []
        for event in [*events, (len(sequence) + 1, -1, "")]:
            if group and event[0] != group[0][0]:
                for done in group:
                    if earlier is None or done[1] > earlier[1]:
                        earlier = done
                group = []
            if event[2] and earlier is not None and earlier[1] - event[1] > tolerance:
                reversals.append((k, earlier, event))
            group.append(event)
    for k, earlier, event in reversals:
        supported = any(
            earlier[2] in order and event[2] in order and order[event[2]] < order[earlier[2]]
            for order in orders
        )
        if not supported:
            raise LfdError(
                f"merging constraint annotations reverses the order of transitions of "
                f"demonstration {k}: it has '{earlier[2]}' at aligned step {earlier[0]} "
                f"before '{event[2]}' at step {event[0]}, the merged sequence has them at "
                f"steps {earlier[1]} and {event[1]}, and no demonstration has that order"
            )


def merge_applied(
    per_demo: Sequence[Sequence[frozenset[str]]], *, max_gap: int = DEBOUNCE_STEPS
) -> tuple[frozenset[str], ...]:
    """Merge the aligned constraint annotations of several demonstrations (thesis Alg. 1).

    At aligned step :math:`i` the merged set is the union of every demonstration's applied ids,
    :math:`c_i = \\bigcup_k c_{k,i}` (the thesis's AND of every constraint any demonstration has
    there), so one annotated demonstration spreads its constraints onto unannotated ones.

    Debounce: per constraint id, a gap of at most ``max_gap`` steps between two steps where it is
    on is filled (on/off/on becomes on), so slightly misaligned annotations of several
    demonstrations do not create flickering transitions. Only gaps are filled: a short isolated
    run is kept (a constraint someone annotated is never dropped).

    Order: the merged transitions must keep each demonstration's order of transitions (which
    constraint turns on or off before which); a reversal by more than ``max_gap`` steps raises.

    Args:
        per_demo: per demonstration, its applied ids at each aligned step (all the same length).
        max_gap: longest filled gap, in aligned steps (0 disables the debounce).

    Raises:
        LfdError: sequences of different lengths, a negative ``max_gap`` or reversed transitions.
    """
    if max_gap < 0:
        raise LfdError(f"max_gap must be at least 0, got {max_gap}")
    lengths = {len(sequence) for sequence in per_demo}
    if len(lengths) > 1:
        raise LfdError(f"cannot merge annotations of different lengths {sorted(lengths)}")
    n = lengths.pop() if lengths else 0
    union = [frozenset().union(*(sequence[i] for sequence in per_demo)) for i in range(n)]
    ids = sorted(set().union(*union)) if union else []
    merged = {
        cid: _fill_gaps(np.fromiter((cid in s for s in union), bool, n), max_gap) for cid in ids
    }
    _check_transition_order(per_demo, merged, max_gap)
    shared: dict[frozenset[str], frozenset[str]] = {}
    result: list[frozenset[str]] = []
    for i in range(n):
        ids_here = frozenset(cid for cid in ids if merged[cid][i])
        result.append(shared.setdefault(ids_here, ids_here))
    return tuple(result)
