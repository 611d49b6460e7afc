"""Every tunable number of CC-LfD in one documented, serialisable place.

Defaults follow what the real cup-pour data taught (``shared/BRIEF.md``):

* ``bandwidth`` 0.008 rad — the lab's 2018 skill-repair setting. The KDE is isotropic in joint
  space, so the bandwidth is the per-joint standard deviation of the kernel: 0.05 roughly halved
  repair success and 0.15 (the IPD-Relaxation setting, ≈0.4 rad of noise over 7 joints) failed
  everywhere. Scale it with the spread of the data, never per skill by hand.
* ``culling_threshold`` −1000 — the lab's mean log-likelihood threshold. With an isotropic kernel
  of bandwidth h, a sample at joint distance d from its predecessor's data scores about
  ``-d²/(2h²)``; −1000 at h = 0.008 culls keyframes within ≈0.36 rad of their predecessor.
  It is scaled by ``(0.008/h)²`` for other bandwidths so the culling distance stays the same.
* ``boundary_rule`` "both" — a boundary keyframe lies on the intersection of the constraint
  manifolds before and after its transition, so it must satisfy both sets; the lab's "after"
  rule left the keyframe where "upright" ends unconstrained (~15 % one-shot repair vs 86–100 %).
* ``reference`` "longest" — DTW reference; the shortest squeezed the poor demos' early tip
  (~12 % repair in a prototype).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import asdict, dataclass, fields
from typing import Any, NoReturn

from arc_editor.errors import LearningParameterError, LfdError

REFERENCE_BANDWIDTH = 0.008

MAX_SAMPLES = 100_000
"""Most KDE samples per keyframe (relearning, culling, reconstruction): each is drawn, run
through FK and checked against every constraint and the scene, so 10⁵ (200× the relearning
default) already takes minutes per keyframe; more is a typo, and 10¹² would not fit in memory."""

MAX_STEPS = 1_000_000
"""Most aligned steps in a keyframe window or between intermediate keyframes (≈4.6 h of a
60 Hz recording): a longer one cannot fit any demonstration and is a typo."""

BANDWIDTH_RANGE = (1e-6, 10.0)
"""KDE bandwidth, rad. Below 1 µrad the KDE only replays the recorded points and the culling
threshold's ``(0.008/h)²`` scaling overflows; above 10 rad (wider than every Sawyer joint range)
the kernel is flat over the whole workspace and nothing is learnt."""

INTERPOLATION_STEP_RANGE = (1e-4, 1.0)
"""Largest joint change between checked configurations of a reconstructed path, rad. The widest
Sawyer joint range is 9.42 rad (J6), so 10⁻⁴ rad gives at most ~94 000 checked configurations
per segment (each one FK'd and tested); smaller steps only multiply that (10⁻³⁰⁰ would ask for
10³⁰⁰). Above 1 rad the tool sweeps up to ~1 m between checks, so the compliance and collision
checks of the path would mean nothing."""

INTEGER_BOUNDS: dict[str, tuple[int, int, str]] = {
    "window": (1, MAX_STEPS, "aligned steps"),
    "dtw_passes": (1, 100, "DTW passes"),
    "interval": (1, MAX_STEPS, "aligned steps"),
    "relearn_samples": (1, MAX_SAMPLES, "samples"),
    "culling_samples": (1, MAX_SAMPLES, "samples"),
    "reconstruction_samples": (1, MAX_SAMPLES, "samples"),
}
"""Integer parameters: inclusive range and unit."""

REAL_BOUNDS: dict[str, tuple[float | None, float | None, str]] = {
    "bandwidth": (*BANDWIDTH_RANGE, "rad"),
    "culling_threshold": (None, None, "(mean log-likelihood)"),
    "interpolation_step": (*INTERPOLATION_STEP_RANGE, "rad"),
}
"""Real parameters: inclusive range (``None``: only finite) and unit."""


def _fail(name: str, expected: str, value: Any) -> NoReturn:
    shown = repr(value)
    if len(shown) > 60:  # a pasted megabyte or a 400-digit integer: its start says enough
        shown = shown[:57] + "..."
    raise LearningParameterError(
        name, f"learning parameter {name}: expected {expected} (got {shown})"
    )


def _is_integer(value: Any) -> bool:
    """A bool is not a count, though Python lets ``True`` be 1."""
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def _integer(name: str, value: Any, low: int, high: int, unit: str) -> int:
    expected = f"an integer from {low} to {high} ({unit})"
    if not _is_integer(value) or not low <= value <= high:
        _fail(name, expected, value)
    return int(value)


def _real(name: str, value: Any, low: float | None, high: float | None, unit: str) -> float:
    expected = (
        f"a finite number {unit}".rstrip()
        if low is None or high is None
        else f"a number from {low:g} to {high:g} {unit}".rstrip()
    )
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        _fail(name, expected, value)
    try:
        number = float(value)
    except OverflowError:  # an integer too large for a float
        _fail(name, expected, value)
    if not math.isfinite(number) or (low is not None and number < low):
        _fail(name, expected, value)
    if high is not None and number > high:
        _fail(name, expected, value)
    return number


@dataclass(frozen=True)
class LearningParameters:
    """Parameters of alignment, keyframing, relearning, culling and reconstruction.

    Every field is checked at construction (so also when read from a skill file or the command
    line) against :data:`INTEGER_BOUNDS` / :data:`REAL_BOUNDS`: a value out of range raises
    :class:`LfdError` naming the field, instead of an absurd allocation later.
    """

    reference: str | int = "longest"
    dtw_passes: int = 10
    """Most DTW passes of the alignment; 1 is one path per demonstration against the reference,
    each reference step taking the middle of its matched frames (no re-referencing)."""
    window: int = 10
    interval: int = 20
    keyframe_count: int | None = None
    """Intermediate keyframe spacing as a count: ``interval`` becomes the aligned length divided
    by it (at least 1), so the skill has about this many keyframes whatever its length."""
    boundary_rule: str = "both"
    inherit: str = "boundary"
    """Intermediate keyframes inherit the preceding boundary's constraints, or the segment's."""
    drop_repeats: bool = True
    bandwidth: float = REFERENCE_BANDWIDTH
    relearn_samples: int = 500
    relearn_unconstrained: bool = False
    """Also relearn keyframes without constraints (their KDE refit on ``relearn_samples`` of its
    own samples, which widens it by √2); off, they keep the demonstration points."""
    culling_samples: int = 50
    culling_threshold: float = -1000.0
    reconstruction_samples: int = 50
    reconstruction_max_draws: int | None = None
    """Draw until ``reconstruction_samples`` are valid, at most this many in all; ``None``: draw
    ``reconstruction_samples`` once and keep the valid ones."""
    interpolation_step: float = 0.01
    """Largest joint change (rad) between two checked configurations of an interpolated path."""

    def __post_init__(self) -> None:
        for name, (low, high, unit) in INTEGER_BOUNDS.items():
            object.__setattr__(self, name, _integer(name, getattr(self, name), low, high, unit))
        for name, (low, high, unit) in REAL_BOUNDS.items():
            object.__setattr__(self, name, _real(name, getattr(self, name), low, high, unit))
        for name in ("drop_repeats", "relearn_unconstrained"):
            if not isinstance(getattr(self, name), bool):
                _fail(name, "true or false", getattr(self, name))
        if self.reconstruction_max_draws is not None:
            object.__setattr__(
                self,
                "reconstruction_max_draws",
                _integer(
                    "reconstruction_max_draws",
                    self.reconstruction_max_draws,
                    1,
                    MAX_SAMPLES,
                    "samples",
                ),
            )
        if self.keyframe_count is not None:
            object.__setattr__(
                self,
                "keyframe_count",
                _integer("keyframe_count", self.keyframe_count, 1, MAX_STEPS, "keyframes"),
            )
        if self.boundary_rule not in ("both", "after"):
            _fail("boundary_rule", '"both" or "after"', self.boundary_rule)
        if self.inherit not in ("boundary", "segment"):
            _fail("inherit", '"boundary" or "segment"', self.inherit)
        reference = self.reference
        if _is_integer(reference):
            if reference < 0:
                _fail("reference", "a demo index ≥ 0", reference)
            object.__setattr__(self, "reference", int(reference))
        elif reference not in ("longest", "shortest"):
            _fail("reference", '"longest", "shortest" or a demo index', reference)

    def interval_for(self, aligned_length: int) -> int:
        """Steps between intermediate keyframes for an alignment of ``aligned_length`` steps."""
        if self.keyframe_count is None:
            return self.interval
        return max(1, aligned_length // self.keyframe_count)

    @property
    def scaled_culling_threshold(self) -> float:
        """The culling threshold for this bandwidth (same culling distance as at 0.008 rad)."""
        return self.culling_threshold * (REFERENCE_BANDWIDTH / self.bandwidth) ** 2

    def to_json(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_json(cls, payload: dict[str, Any]) -> LearningParameters:
        """Parameters from a skill file; every value is checked as at construction."""
        if not isinstance(payload, dict):
            raise LfdError(f"learning parameters: expected a JSON object (got {payload!r})")
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(payload) - known)
        if unknown:
            raise LearningParameterError(
                unknown[0], f"unknown learning parameters {unknown}; known: {sorted(known)}"
            )
        return cls(**payload)


THESIS_REPAIR_PARAMETERS = LearningParameters(
    dtw_passes=1,
    window=11,
    keyframe_count=20,
    relearn_unconstrained=True,
    reconstruction_max_draws=1000,
)
"""The settings of an independent implementation of the thesis's skill repair (Table 2.2): one
DTW pass against the longest demonstration, about 20 keyframes with ±5-step windows, every
keyframe relearnt, the most likely of 50 *valid* samples per keyframe (at most 1,000 drawn).
``bench repair`` starts from them (``--preset thesis``). Two of its choices are ours instead,
because each alone cost one-shot repair (Constrained, 100 trials, a model per trial): keeping
repeated frames (95 %: the end keyframe is drawn to where the poor demonstrations rest, 2 mm
outside the goal) and relearning from 50 samples (99 %: a boundary keyframe with 8 % feasibility
gets no valid sample in 1 model of 100). ``--no-drop-repeats --relearn-samples 50`` gives its
exact settings (``benchmarks/repair_settings.py`` measures each choice)."""
