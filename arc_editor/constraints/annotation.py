"""Per-frame applied constraint sets from triggers (button presses, web clicks) over time.

Two rules, given ``triggers[i]`` = the ids whose trigger fired at frame ``i``:

* **toggling** — each trigger flips its constraint: on at the frame of the first press, off at the
  frame of the next press (that frame excluded), and so on.
* **propagation** — a trigger turns its constraint on at that frame; it stays on while the
  constraint's test passes and turns off at the first frame where it is violated (excluded). A
  trigger at a frame that already violates the constraint applies nothing; a trigger while the
  constraint is on keeps it on.
"""

from __future__ import annotations

from collections.abc import Sequence

from numpy.typing import ArrayLike

from arc_editor.constraints.constraint_set import ConstraintSet
from arc_editor.errors import ConstraintError


def toggle_applied(triggers: Sequence[frozenset[str]]) -> list[frozenset[str]]:
    """Applied sets (one per frame) by toggling."""
    active: set[str] = set()
    applied: list[frozenset[str]] = []
    for fired in triggers:
        active.symmetric_difference_update(fired)
        applied.append(frozenset(active))
    return applied


def propagate_applied(
    triggers: Sequence[frozenset[str]],
    constraint_set: ConstraintSet,
    positions: ArrayLike,
    quaternions_wxyz: ArrayLike,
) -> list[frozenset[str]]:
    """Applied sets (one per frame) by propagation: on from a trigger until first violated.

    Raises:
        ConstraintError: a trigger names an id that is not in ``constraint_set``.
        ValueError: ``triggers`` and the poses have different lengths.
    """
    passes = constraint_set.test_all(positions, quaternions_wxyz)
    n = len(triggers)
    for key, values in passes.items():
        if len(values) != n:
            raise ValueError(f"{n} trigger frames but {len(values)} poses for {key!r}")
    active: set[str] = set()
    applied: list[frozenset[str]] = []
    for index, fired in enumerate(triggers):
        for key in fired:
            if key not in passes:
                raise ConstraintError(
                    None, f"triggers[{index}]", f"ids of the constraint set (unknown {key!r})"
                )
        active.update(fired)
        active = {key for key in active if passes[key][index]}
        applied.append(frozenset(active))
    return applied
