"""Suggest constraints from unannotated demonstrations (issue #14 part 2).

From the demonstrations alone, find which template instances hold consistently over which parts
of the task. Candidates per template, each a *mode* of the demonstrations (every demonstration
weighs the same, whatever its length), then the frames holding it:

* **orientation** — for each tool axis :math:`a` the direction :math:`d` that the most frames
  keep it near: among a subsample of the frames' axes :math:`u_t = R_t a` the one with the most
  (demo-weighted) frames at :math:`u_t \\cdot d \\ge \\cos k`, refined by the normalised mean of
  those frames; the frames holding it are those within :math:`k` of :math:`d`;
* **height** (along :math:`z`, above) — the highest level :math:`h` that every supporting demo
  stays above for a run of at least a fraction :math:`f` of its frames: per demo
  :math:`h_i = \\max_{|W| = \\lceil f n_i \\rceil} \\min_{t \\in W} z_t` (sliding windows), and
  :math:`h` the :math:`(1 - s)` quantile of the :math:`h_i` for the support :math:`s` asked;
* **over-under** (about :math:`z`) — the xy region the tool dwells over before the end: the
  mode of the last ``tail_fraction`` of each demo's xy positions (most frames within the dwell
  radius), refined by their mean.

A demo *supports* a candidate when it holds it over a run of at least :math:`\\lceil f n_i
\\rceil` frames (gaps of a few frames closed); ``support`` is the fraction of demos that do.
The final parameters come from the template's own ``fitted`` rule on the frames of the spans
(part 1, one source of truth): quantile plus margin for the cone angle and radius, the extreme
minus a margin for a height. ``matches`` names the config constraint of the same template whose
parameters are closest (angle between references, distance between centres, difference of
heights), within a threshold. Pure and deterministic: no randomness, nothing changed, so a
command prints the result and an editor applies one suggestion to its frames in one edit.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view
from numpy.typing import NDArray

from arc_editor.constraints._checks import AXIS_NAMES, axis_vector
from arc_editor.constraints._fit_checks import check_quantile, quaternion_between
from arc_editor.constraints.base import Constraint
from arc_editor.constraints.constraint_set import ConstraintSet
from arc_editor.constraints.height import HeightConstraint
from arc_editor.constraints.orientation import OrientationConstraint
from arc_editor.constraints.over_under import OverUnderConstraint
from arc_editor.demos.model import Demonstration
from arc_editor.errors import ConstraintError
from arc_editor.geometry import normalize, rotate, vector_angle

Span = tuple[int, int]
"""First and last frame (inclusive) of a run of frames."""

MODE_CANDIDATES_PER_DEMO = 60
"""Frames per demo tried as a mode's centre (evenly spaced: deterministic and cheap)."""
MODE_REFINEMENTS = 5
"""Mean-of-inliers steps refining a mode."""
MATCH_ANGLE_DEG = 20.0
"""Largest angle between reference axes for an orientation suggestion to match a config one."""
MATCH_DISTANCE_M = 0.10
"""Largest centre distance (across the axis) / height difference for a positional match."""


@dataclasses.dataclass(frozen=True, kw_only=True)
class SuggestOptions:
    """What "holds consistently" means.

    Attributes:
        angle_deg: an axis is kept when within this many degrees of its common direction.
        min_span_fraction: a span is at least this fraction of its demo's frames.
        min_support: a suggestion needs at least this fraction of demos with a span.
        gap_frames: gaps of at most this many frames inside a run are closed (jitter).
        dwell_radius: the xy radius (m) of the region the tool dwells over.
        tail_fraction: the final fraction of each demo searched for that region.
        quantile, margin_deg, margin_m: passed to the templates' ``fitted`` rules.
    """

    angle_deg: float = 15.0
    min_span_fraction: float = 0.15
    min_support: float = 1.0
    gap_frames: int = 5
    dwell_radius: float = 0.10
    tail_fraction: float = 0.3
    quantile: float = 0.95
    margin_deg: float = 2.0
    margin_m: float = 0.01

    def __post_init__(self) -> None:
        checks = {
            "angle_deg": (0.0, 90.0),
            "min_span_fraction": (0.0, 1.0),
            "min_support": (0.0, 1.0),
            "dwell_radius": (0.0, 1.0),
            "tail_fraction": (0.0, 1.0),
            "margin_deg": (-1e-12, 90.0),
            "margin_m": (-1e-12, 1.0),
        }
        for name, (low, high) in checks.items():
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ConstraintError(None, f"suggest {name}", f"a number (got {value!r})")
            if not (low < float(value) <= high):
                opening = "[0" if low < 0.0 else f"({low:g}"
                raise ConstraintError(
                    None, f"suggest {name}", f"a number in {opening}, {high:g}] (got {value})"
                )
        if isinstance(self.gap_frames, bool) or not isinstance(self.gap_frames, int):
            raise ConstraintError(
                None, "suggest gap_frames", f"an integer ≥ 0 (got {self.gap_frames!r})"
            )
        if self.gap_frames < 0:
            raise ConstraintError(
                None, "suggest gap_frames", f"an integer ≥ 0 (got {self.gap_frames})"
            )
        check_quantile(self.quantile)


class Suggestion(NamedTuple):
    """One suggested constraint: fitted, with the demos (by name) and frame spans holding it."""

    constraint: Constraint
    support: float
    frames: Mapping[str, tuple[Span, ...]]
    matches: str | None

    def to_json(self) -> dict[str, Any]:
        return {
            "template": self.constraint.template,
            "params": self.constraint.params(),
            "support": self.support,
            "frames": {name: [list(span) for span in spans] for name, spans in self.frames.items()},
            "matches": self.matches,
        }


# --------------------------------------------------------------------------- runs and modes


def runs(mask: NDArray[np.bool_], gap: int, min_length: int) -> tuple[Span, ...]:
    """The runs of ``True`` in ``mask``, gaps of ≤ ``gap`` frames closed, ≥ ``min_length`` long."""
    index = np.flatnonzero(mask)
    if len(index) == 0:
        return ()
    breaks = np.flatnonzero(np.diff(index) > gap + 1)
    starts = np.concatenate([[index[0]], index[breaks + 1]])
    ends = np.concatenate([index[breaks], [index[-1]]])
    return tuple(
        (int(s), int(e)) for s, e in zip(starts, ends, strict=True) if e - s + 1 >= min_length
    )


def span_mask(spans: Sequence[Span], n_frames: int) -> NDArray[np.bool_]:
    mask = np.zeros(n_frames, dtype=bool)
    for start, end in spans:
        mask[start : end + 1] = True
    return mask


def _mode(
    points: Sequence[NDArray[np.float64]], near: Any, refine: Any
) -> NDArray[np.float64] | None:
    """The candidate point with the most demo-weighted points ``near`` it, then refined.

    ``near(centre, pts)`` → Boolean mask; ``refine(pts)`` → the new centre of the inliers.
    Each demo's points weigh :math:`1 / n_i` so a long demo does not outvote the others.
    """
    candidates = np.concatenate(
        [
            p[np.linspace(0, len(p) - 1, min(len(p), MODE_CANDIDATES_PER_DEMO)).astype(int)]
            for p in points
        ]
    )
    every = np.concatenate(points)
    weight = np.concatenate([np.full(len(p), 1.0 / len(p)) for p in points])
    scores = [float(weight[near(c, every)].sum()) for c in candidates]
    centre = candidates[int(np.argmax(scores))]
    for _ in range(MODE_REFINEMENTS):
        inliers = near(centre, every)
        if not inliers.any():
            return None
        centre = refine(every[inliers])
    return np.asarray(centre, dtype=float)


# --------------------------------------------------------------------------- candidates


class _Candidate(NamedTuple):
    seed: Constraint
    masks: list[NDArray[np.bool_]]


def _orientation_candidates(
    demos: Sequence[Demonstration], options: SuggestOptions
) -> list[_Candidate]:
    cos_k = math.cos(math.radians(options.angle_deg))
    found = []
    for axis in AXIS_NAMES:
        a = axis_vector(axis)
        axes = [rotate(d.quaternions_wxyz, a) for d in demos]
        direction = _mode(axes, lambda c, u: u @ c >= cos_k, lambda u: normalize(u.mean(axis=0)))
        if direction is None:
            continue
        reference = quaternion_between(a, direction)
        seed = OrientationConstraint(
            id=f"{axis}",
            reference_quaternion_wxyz=tuple(float(v) for v in reference),
            max_angle_deg=options.angle_deg,
            axis=axis,
        )
        found.append(_Candidate(seed, [u @ direction >= cos_k for u in axes]))
    return found


def _height_candidate(
    demos: Sequence[Demonstration], options: SuggestOptions, floor: float | None
) -> list[_Candidate]:
    levels = []
    for demo in demos:
        z = demo.positions[:, 2]
        window = min(len(z), max(1, math.ceil(options.min_span_fraction * len(z))))
        levels.append(float(sliding_window_view(z, window).min(axis=1).max()))
    level = float(np.quantile(levels, 1.0 - options.min_support, method="lower"))
    if floor is not None and level <= floor:
        return []
    seed = HeightConstraint(id="z", reference_height=level, direction="above", axis="z")
    return [_Candidate(seed, [d.positions[:, 2] >= level for d in demos])]


def _over_under_candidate(
    demos: Sequence[Demonstration], options: SuggestOptions
) -> list[_Candidate]:
    radius2 = options.dwell_radius**2
    tails = [d.positions[int((1.0 - options.tail_fraction) * d.n_frames) :, :2] for d in demos]
    centre = _mode(
        tails,
        lambda c, p: ((p - c) ** 2).sum(axis=1) <= radius2,
        lambda p: p.mean(axis=0),
    )
    if centre is None:
        return []
    masks = [((d.positions[:, :2] - centre) ** 2).sum(axis=1) <= radius2 for d in demos]
    height = float(
        np.mean([d.positions[m, 2].mean() for d, m in zip(demos, masks, strict=True) if m.any()])
    )
    seed = OverUnderConstraint(
        id="z",
        center=(float(centre[0]), float(centre[1]), height),
        radius=options.dwell_radius,
        axis="z",
    )
    return [_Candidate(seed, masks)]


# --------------------------------------------------------------------------- matching and fitting


def _distance(suggested: Constraint, existing: Constraint) -> float | None:
    """How far ``existing`` is from ``suggested`` in its template's own unit, or ``None`` when
    they cannot be the same constraint (other template, axis or direction, or beyond the
    threshold); degrees for orientation, metres otherwise."""
    if suggested.template != existing.template:
        return None
    if isinstance(suggested, OrientationConstraint) and isinstance(existing, OrientationConstraint):
        if suggested.axis != existing.axis:
            return None
        angle = math.degrees(float(vector_angle(suggested.reference_axis, existing.reference_axis)))
        return angle if angle <= MATCH_ANGLE_DEG else None
    if isinstance(suggested, HeightConstraint) and isinstance(existing, HeightConstraint):
        if (suggested.axis, suggested.direction) != (existing.axis, existing.direction):
            return None
        gap = abs(suggested.reference_height - existing.reference_height)
        return gap if gap <= MATCH_DISTANCE_M else None
    if isinstance(suggested, OverUnderConstraint) and isinstance(existing, OverUnderConstraint):
        if suggested.axis != existing.axis:
            return None
        d = np.asarray(suggested.center) - np.asarray(existing.center)
        n = axis_vector(existing.axis)
        gap = float(np.linalg.norm(d - (d @ n) * n))
        return gap if gap <= MATCH_DISTANCE_M else None
    return None


def closest_match(suggested: Constraint, config: ConstraintSet | None) -> str | None:
    """The id of the config constraint nearest ``suggested`` (see :func:`_distance`), if any."""
    best: tuple[float, str] | None = None
    for cid, existing in (config or ConstraintSet()).items():
        gap = _distance(suggested, existing)
        if gap is not None and (best is None or gap < best[0]):
            best = (gap, cid)
    return None if best is None else best[1]


def demo_names(demos: Sequence[Demonstration]) -> list[str]:
    """Each demo's name, made unique with ``#<index>`` where two share one."""
    names = [d.name for d in demos]
    return [n if names.count(n) == 1 else f"{n}#{i}" for i, n in enumerate(names)]


def suggest_constraints(
    demos: Sequence[Demonstration],
    *,
    config: ConstraintSet | None = None,
    table_z: float | None = None,
    options: SuggestOptions | None = None,
) -> tuple[Suggestion, ...]:
    """Suggested constraints, fitted, ordered by support then template (ids ``s1``, ``s2``…).

    ``table_z`` (a scene's table top) drops a height suggestion not above the table; ``config``
    only names the matches.
    """
    options = options or SuggestOptions()
    demos = [d for d in demos if d.n_frames >= 2]
    if not demos:
        raise ConstraintError(None, "demonstrations", "at least one with two frames or more")
    names = demo_names(demos)
    candidates = [
        *_orientation_candidates(demos, options),
        *_height_candidate(demos, options, table_z),
        *_over_under_candidate(demos, options),
    ]
    found: list[tuple[float, int, Constraint, dict[str, tuple[Span, ...]]]] = []
    for order, candidate in enumerate(candidates):
        frames = {}
        for name, demo, mask in zip(names, demos, candidate.masks, strict=True):
            length = max(1, math.ceil(options.min_span_fraction * demo.n_frames))
            spans = runs(mask, options.gap_frames, length)
            if spans:
                frames[name] = spans
        support = len(frames) / len(demos)
        if support < options.min_support - 1e-12:
            continue
        picked = [
            span_mask(frames[n], d.n_frames)
            for n, d in zip(names, demos, strict=True)
            if n in frames
        ]
        held = [d for n, d in zip(names, demos, strict=True) if n in frames]
        p = np.concatenate([d.positions[m] for d, m in zip(held, picked, strict=True)])
        q = np.concatenate([d.quaternions_wxyz[m] for d, m in zip(held, picked, strict=True)])
        unit = getattr(candidate.seed, "fit_margin_unit", "m")
        fitted = candidate.seed.fitted(
            p,
            q,
            quantile=options.quantile,
            margin=options.margin_deg if unit == "deg" else options.margin_m,
            refit_reference=True,
        )
        found.append((support, order, fitted, frames))
    found.sort(key=lambda item: (-item[0], item[1]))
    result = []
    for index, (support, _, fitted, frames) in enumerate(found, start=1):
        constraint = dataclasses.replace(fitted, id=f"s{index}")
        result.append(Suggestion(constraint, support, frames, closest_match(constraint, config)))
    return tuple(result)


def apply_suggestion(
    demos: Sequence[Demonstration], suggestion: Suggestion, constraint_id: str | None = None
) -> list[Demonstration]:
    """Copies of ``demos`` labelled with the suggestion on its spans (nothing else changes).

    ``constraint_id`` (default the suggestion's own id) joins each span frame's applied set, so
    an editor applies a suggestion as one edit, and part 1's fit on these labels reproduces
    the suggestion's parameters. Demos are named as :func:`suggest_constraints` named them.
    """
    cid = constraint_id or suggestion.constraint.id
    kept = [d for d in demos if d.n_frames >= 2]
    names = dict(zip((id(d) for d in kept), demo_names(kept), strict=True))
    result = []
    for demo in demos:
        spans = suggestion.frames.get(names.get(id(demo), ""), ())
        if not spans:
            result.append(demo)
            continue
        mask = span_mask(spans, demo.n_frames)
        applied = [ids | {cid} if on else ids for ids, on in zip(demo.applied, mask, strict=True)]
        result.append(dataclasses.replace(demo, applied=applied))
    return result
