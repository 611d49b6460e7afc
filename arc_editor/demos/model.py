"""The in-memory demonstration: a timed sequence of robot frames with constraint annotations."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

ConstraintIds = frozenset[str]


class TimedFrames:
    """What every timed recording offers: a name, a frame count, a duration, shape checks.

    Shared by the Sawyer :class:`Demonstration` and the 2D agent's demonstrations.
    """

    times: NDArray[np.float64]
    metadata: dict[str, Any]

    def _check_shapes(self, shapes: dict[str, tuple[tuple[int, ...], tuple[int, ...]]]) -> None:
        for name, (got, expected) in shapes.items():
            if got != expected:
                raise ValueError(
                    f"{type(self).__name__}.{name} has shape {got}, expected {expected}"
                )

    @property
    def name(self) -> str:
        return str(self.metadata.get("name", "demo"))

    @property
    def n_frames(self) -> int:
        return len(self.times)

    @property
    def duration(self) -> float:
        return float(self.times[-1] - self.times[0]) if self.n_frames else 0.0


@dataclass(eq=False)
class Demonstration(TimedFrames):
    """One demonstration of a skill.

    Arrays are per frame (N frames): ``times`` (N,) seconds, strictly increasing or equal
    (a repeated time stamp is allowed; a step backwards is not); ``q`` (N, 7) joint angles in
    URDF order; ``positions`` (N, 3) and ``quaternions_wxyz`` (N, 4) of the ``right_hand`` tool
    frame in the base frame; ``gripper`` (N,) opening in metres; ``applied`` the set of constraint
    ids applied at each frame; ``triggered`` the ids whose trigger fired at that frame.

    ``metadata`` keeps provenance: ``name``, ``source`` (file it came from), ``robot`` (always
    ``"sawyer"`` for now), ``scene`` (scene name or ``None``), ``format`` (``"arc-editor"`` or
    ``"cairo-lfd"``), and anything else the importer learnt.
    """

    times: NDArray[np.float64]
    q: NDArray[np.float64]
    positions: NDArray[np.float64]
    quaternions_wxyz: NDArray[np.float64]
    gripper: NDArray[np.float64]
    applied: list[ConstraintIds]
    triggered: list[ConstraintIds] = field(default_factory=list)
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        n = len(self.times)
        if not self.triggered:
            self.triggered = [frozenset()] * n
        shapes = {
            "q": (self.q.shape, (n, 7)),
            "positions": (self.positions.shape, (n, 3)),
            "quaternions_wxyz": (self.quaternions_wxyz.shape, (n, 4)),
            "gripper": (self.gripper.shape, (n,)),
            "applied": ((len(self.applied),), (n,)),
            "triggered": ((len(self.triggered),), (n,)),
        }
        self._check_shapes(shapes)

    @property
    def constraint_ids(self) -> list[str]:
        """Every constraint id applied somewhere in the demonstration, sorted."""
        return sorted(set().union(*self.applied)) if self.applied else []

    def frame_counts(self) -> dict[tuple[str, ...], int]:
        """How many frames carry each distinct applied set (sorted id tuples; ``()`` = none)."""
        counts: dict[tuple[str, ...], int] = {}
        for ids in self.applied:
            key = tuple(sorted(ids))
            counts[key] = counts.get(key, 0) + 1
        return counts
