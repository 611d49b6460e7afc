"""Keyframe segmentation of aligned demonstrations (thesis §2.2.2.2, keyframe clustering).

The aligned steps :math:`0..L-1` carry merged constraint sets :math:`c_0..c_{L-1}`. A
*transition* is a step :math:`t \\ge 1` with :math:`c_t \\ne c_{t-1}`. Keyframes, in order:

- a *boundary* keyframe at the start of the skill (steps :math:`[0, w)`, constraints
  :math:`c_0`), one per transition (steps :math:`[t - \\lfloor w/2 \\rfloor,
  t - \\lfloor w/2 \\rfloor + w)`) and one at the end (steps :math:`[L - w, L)`, constraints
  :math:`c_{L-1}`), windows clipped to :math:`[0, L)`; boundary windows may overlap when
  transitions are closer than :math:`w`;
- *intermediate* keyframes between consecutive boundary keyframes, centred every
  :math:`\\Delta` (``interval``) steps after the preceding boundary's centre, each with a
  :math:`w`-step window that overlaps no boundary window. By default (``inherit="boundary"``)
  they inherit the constraints of the preceding boundary keyframe, as the thesis states; with
  ``inherit="segment"`` they take the set in force in that segment (the boundary's *after* set).
  The difference matters right after a constraint ends: on the cup-pour repair data the poor
  demonstrations are still tipping the cup at the start side when the constrained one starts
  pouring over the plate, so the unconstrained keyframes there are dominated by the spill
  (0/10 repairs); inheriting "upright" makes those keyframes infeasible, they are skipped, and
  the path goes from the last upright keyframe over the plate straight into the pour.

A transition keyframe lies on both constraint manifolds (IPD-Relaxation assumes the same), so by
default it must satisfy :math:`c_{t-1} \\cup c_t` (rule ``"both"``); the lab's rule ``"after"``
uses :math:`c_t` only. On the real cup-pour repair data, requiring both sides gave 86–100 %
one-shot repair against ~15 % with the lab's rule: the keyframe where "upright" ends otherwise
has no constraint and mixes the poor demonstrations' early tips.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from arc_editor.demos import Demonstration
from arc_editor.errors import LfdError
from arc_editor.lfd.alignment import Alignment

BOUNDARY = "boundary"
INTERMEDIATE = "intermediate"
BOUNDARY_RULES = ("both", "after")
DEFAULT_BOUNDARY_RULE = "both"
INHERIT_RULES = ("boundary", "segment")
DEFAULT_INHERIT = "boundary"


class KeyframeSpec(NamedTuple):
    """One keyframe of a skill, before any distribution is fitted.

    Attributes:
        index: order in the skill, ``0..K-1``.
        kind: ``"boundary"`` (start, end or a constraint transition; never culled) or
            ``"intermediate"``.
        steps: the aligned steps covered (the window), increasing.
        constraint_ids: the constraints this keyframe must satisfy.
    """

    index: int
    kind: str
    steps: NDArray[np.int64]
    constraint_ids: frozenset[str]


def transitions(applied: Sequence[frozenset[str]]) -> list[int]:
    """The steps :math:`t \\ge 1` where the set changes, :math:`c_t \\ne c_{t-1}`."""
    return [t for t in range(1, len(applied)) if applied[t] != applied[t - 1]]


def _window(start: int, width: int, length: int) -> NDArray[np.int64]:
    return np.arange(max(start, 0), min(start + width, length), dtype=np.int64)


def segment_keyframes(
    applied: Sequence[frozenset[str]],
    *,
    window: int = 10,
    interval: int = 20,
    boundary_rule: str = DEFAULT_BOUNDARY_RULE,
    inherit: str = DEFAULT_INHERIT,
) -> list[KeyframeSpec]:
    """Boundary and intermediate keyframes of an aligned, merged constraint sequence.

    See the module docstring for the placement rules. A sequence of one step gives a single
    boundary keyframe; otherwise the first keyframe is the start and the last is the end.

    Args:
        applied: the merged constraint ids per aligned step (``Alignment.applied``).
        window: :math:`w`, steps per keyframe window.
        interval: :math:`\\Delta`, steps between intermediate keyframe centres.
        boundary_rule: ``"both"`` (:math:`c_{t-1} \\cup c_t`) or ``"after"`` (:math:`c_t`).
        inherit: what an intermediate keyframe must satisfy: ``"boundary"`` — the constraints
            of the preceding boundary keyframe, as the thesis states (under ``"both"`` this keeps
            a constraint that just ended on the keyframes after it; where the demonstrations
            then violate it, those keyframes are infeasible and skipped, so the path goes
            straight from the boundary to the next feasible keyframe) — or ``"segment"``, the set
            in force after the transition (:math:`c_t`).

    Raises:
        LfdError: an empty sequence, ``window`` or ``interval`` below 1 or an unknown rule.
    """
    if boundary_rule not in BOUNDARY_RULES:
        raise LfdError(f"boundary_rule must be one of {BOUNDARY_RULES}, got {boundary_rule!r}")
    if inherit not in INHERIT_RULES:
        raise LfdError(f"inherit must be one of {INHERIT_RULES}, got {inherit!r}")
    for name, value in (("window", window), ("interval", interval)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise LfdError(f"{name} must be an integer of at least 1, got {value!r}")
    length = len(applied)
    if length == 0:
        raise LfdError("cannot segment keyframes: the aligned sequence has no steps")
    half = window // 2

    # (centre, steps, constraints, set in force after it)
    boundaries: list[tuple[int, NDArray[np.int64], frozenset[str], frozenset[str]]] = [
        (min(half, length - 1), _window(0, window, length), applied[0], applied[0])
    ]
    for t in transitions(applied):
        ids = applied[t] | applied[t - 1] if boundary_rule == "both" else applied[t]
        boundaries.append((t, _window(t - half, window, length), ids, applied[t]))
    if length > 1:
        end_start = max(length - window, 0)
        end_centre = min(end_start + half, length - 1)
        boundaries.append(
            (end_centre, _window(end_start, window, length), applied[-1], applied[-1])
        )

    kinds_steps_ids: list[tuple[str, NDArray[np.int64], frozenset[str]]] = []
    for b, (centre, steps, ids, after) in enumerate(boundaries):
        kinds_steps_ids.append((BOUNDARY, steps, ids))
        if b + 1 == len(boundaries):
            break
        free_from = int(steps[-1]) + 1
        free_to = int(boundaries[b + 1][1][0])  # exclusive
        c = centre + interval
        while c - half + window <= free_to:
            if c - half >= free_from:
                inherited = ids if inherit == "boundary" else after
                kinds_steps_ids.append((INTERMEDIATE, _window(c - half, window, length), inherited))
            c += interval
    return [
        KeyframeSpec(index=i, kind=kind, steps=steps, constraint_ids=ids)
        for i, (kind, steps, ids) in enumerate(kinds_steps_ids)
    ]


def drop_consecutive_repeats(q: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rows of ``q`` equal to the row before them removed (the first row is always kept)."""
    if len(q) < 2:
        return q
    keep = np.concatenate(([True], np.any(q[1:] != q[:-1], axis=1)))
    return q[keep]


def keyframe_points(
    demos: Sequence[Demonstration],
    alignment: Alignment,
    spec: KeyframeSpec,
    *,
    drop_repeats: bool = True,
) -> NDArray[np.float64]:
    """The joint configurations of all demonstrations in a keyframe's window, (M, 7).

    For demonstration :math:`k`, the rows are :math:`q_k[I_k[s]]` for the window's steps
    :math:`s`, in order, demonstration after demonstration. With ``drop_repeats``, a row equal
    (exactly) to the row before it in the same demonstration's window is dropped: a frame
    repeated by the warping, or the arm at rest (2–48 % of consecutive recorded frames repeat
    the same joints, and maximum-likelihood waypoints get drawn toward such clusters). Each
    demonstration keeps at least one row.

    Raises:
        LfdError: demonstrations that do not match the alignment, or steps outside it.
    """
    if len(demos) != len(alignment.indices):
        raise LfdError(
            f"{len(demos)} demonstrations given for an alignment of {len(alignment.indices)}"
        )
    steps = np.asarray(spec.steps, dtype=np.int64)
    if steps.size and (steps.min() < 0 or steps.max() >= alignment.length):
        raise LfdError(
            f"keyframe {spec.index} covers steps {int(steps.min())}..{int(steps.max())}, "
            f"outside the alignment's 0..{alignment.length - 1}"
        )
    blocks = []
    for demo, index in zip(demos, alignment.indices, strict=True):
        q = np.asarray(demo.q, dtype=np.float64)[index[steps]]
        blocks.append(drop_consecutive_repeats(q) if drop_repeats else q)
    if not blocks:
        return np.empty((0, 7), dtype=np.float64)
    return np.concatenate(blocks, axis=0)
