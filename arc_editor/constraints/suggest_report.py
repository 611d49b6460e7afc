"""Suggestions scored against labels and written as text: what ``arc-editor suggest`` prints.

:func:`score_against_labels` says, per labelled constraint, which suggestion's spans best
reproduce its frames (frame-level precision, recall and F1 pooled over the labelled demos).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from arc_editor.constraints.constraint_set import ConstraintSet
from arc_editor.constraints.fit import short_value
from arc_editor.constraints.suggest import Suggestion, demo_names, span_mask
from arc_editor.demos.model import Demonstration


class LabelScore(NamedTuple):
    """How well the best suggestion's spans reproduce one labelled constraint's frames."""

    constraint_id: str
    template: str | None
    labelled_frames: int
    suggestion: int | None
    precision: float
    recall: float
    f1: float

    def to_json(self) -> dict[str, Any]:
        return self._asdict()


def _labelled(demo: Demonstration, constraint_id: str) -> NDArray[np.bool_]:
    return np.array([constraint_id in ids for ids in demo.applied], dtype=bool)


def score_against_labels(
    suggestions: Sequence[Suggestion],
    demos: Sequence[Demonstration],
    config: ConstraintSet | None = None,
) -> tuple[LabelScore, ...]:
    """Per labelled constraint id, the suggestion whose spans best reproduce its frames.

    Frame-level over every demo carrying any label: :math:`P = TP / (TP + FP)`,
    :math:`R = TP / (TP + FN)`, :math:`F_1 = 2PR / (P + R)`, pooled over the demos. A
    suggestion competes for an id only if it has the id's template in ``config`` (any template
    when the config does not define the id); the best is the highest :math:`F_1`, ties going
    to the first suggestion.
    """
    demos = [d for d in demos if d.n_frames >= 2]
    names = demo_names(demos)
    labelled = [(n, d) for n, d in zip(names, demos, strict=True) if any(d.applied)]
    ids = sorted({cid for _, d in labelled for ids in d.applied for cid in ids})
    scores = []
    for cid in ids:
        template = config[cid].template if config is not None and cid in config else None
        truth = [_labelled(d, cid) for _, d in labelled]
        best = LabelScore(cid, template, int(sum(t.sum() for t in truth)), None, 0.0, 0.0, 0.0)
        for index, suggestion in enumerate(suggestions, start=1):
            if template is not None and suggestion.constraint.template != template:
                continue
            tp = fp = fn = 0
            for (name, demo), t in zip(labelled, truth, strict=True):
                guess = span_mask(suggestion.frames.get(name, ()), demo.n_frames)
                tp += int((guess & t).sum())
                fp += int((guess & ~t).sum())
                fn += int((~guess & t).sum())
            precision = tp / (tp + fp) if tp + fp else 0.0
            recall = tp / (tp + fn) if tp + fn else 0.0
            f1 = 2 * precision * recall / (precision + recall) if precision + recall else 0.0
            if best.suggestion is None or f1 > best.f1:
                best = best._replace(suggestion=index, precision=precision, recall=recall, f1=f1)
        scores.append(best)
    return tuple(scores)


def format_suggestions(suggestions: Sequence[Suggestion], n_demos: int) -> str:
    """One block per suggestion: template, fitted parameters, support, match, spans per demo."""
    if not suggestions:
        return "no constraint holds consistently over the demonstrations"
    lines = []
    for index, s in enumerate(suggestions, start=1):
        params = ", ".join(
            f"{k} {short_value(v)}" for k, v in s.constraint.params().items() if v is not None
        )
        lines.append(
            f"s{index} {s.constraint.template}: {params}; support {s.support:.0%} "
            f"({len(s.frames)} of {n_demos} demos); matches {s.matches or '-'}"
        )
        for name, spans in s.frames.items():
            lines.append(f"    {name}: " + ", ".join(f"{a}–{b}" for a, b in spans))
    return "\n".join(lines)


def format_scores(scores: Sequence[LabelScore]) -> str:
    if not scores:
        return "no demonstration carries labels: nothing to score"
    lines = [f"  {'id':4} {'template':12} {'labelled':>8} {'best':>5} {'P':>6} {'R':>6} {'F1':>6}"]
    for s in scores:
        best = f"s{s.suggestion}" if s.suggestion is not None else "-"
        lines.append(
            f"  {s.constraint_id:4} {(s.template or '-'):12} {s.labelled_frames:>8} {best:>5} "
            f"{s.precision:>6.3f} {s.recall:>6.3f} {s.f1:>6.3f}"
        )
    return "score against labels (frame-level, pooled over labelled demos):\n" + "\n".join(lines)
