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

from dataclasses import asdict, dataclass, fields, replace
from typing import Any

from arc_editor.errors import LfdError

REFERENCE_BANDWIDTH = 0.008


@dataclass(frozen=True)
class LearningParameters:
    """Parameters of alignment, keyframing, relearning, culling and reconstruction."""

    reference: str | int = "longest"
    window: int = 10
    interval: int = 20
    boundary_rule: str = "both"
    inherit: str = "boundary"
    """Intermediate keyframes inherit the preceding boundary's constraints, or the segment's."""
    drop_repeats: bool = True
    bandwidth: float = REFERENCE_BANDWIDTH
    relearn_samples: int = 500
    culling_samples: int = 50
    culling_threshold: float = -1000.0
    reconstruction_samples: int = 50
    interpolation_step: float = 0.01
    """Largest joint change (rad) between two checked configurations of an interpolated path."""

    def __post_init__(self) -> None:
        checks = [
            (self.window >= 1, "window", "an integer ≥ 1"),
            (self.interval >= 1, "interval", "an integer ≥ 1"),
            (self.boundary_rule in ("both", "after"), "boundary_rule", '"both" or "after"'),
            (self.inherit in ("boundary", "segment"), "inherit", '"boundary" or "segment"'),
            (self.bandwidth > 0, "bandwidth", "a positive number (rad)"),
            (self.relearn_samples >= 1, "relearn_samples", "an integer ≥ 1"),
            (self.culling_samples >= 1, "culling_samples", "an integer ≥ 1"),
            (self.reconstruction_samples >= 1, "reconstruction_samples", "an integer ≥ 1"),
            (self.interpolation_step > 0, "interpolation_step", "a positive number (rad)"),
        ]
        if not (isinstance(self.reference, int) or self.reference in ("longest", "shortest")):
            checks.append((False, "reference", '"longest", "shortest" or a demo index'))
        for ok, name, expected in checks:
            if not ok:
                raise LfdError(f"learning parameter {name}: expected {expected}")

    @property
    def scaled_culling_threshold(self) -> float:
        """The culling threshold for this bandwidth (same culling distance as at 0.008 rad)."""
        return self.culling_threshold * (REFERENCE_BANDWIDTH / self.bandwidth) ** 2

    def to_json(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_json(cls, payload: dict[str, Any]) -> LearningParameters:
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(payload) - known)
        if unknown:
            raise LfdError(f"unknown learning parameters {unknown}; known: {sorted(known)}")
        return cls(**payload)

    def with_changes(self, **changes: Any) -> LearningParameters:
        return replace(self, **changes)
