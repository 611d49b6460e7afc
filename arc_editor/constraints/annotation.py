"""Per-frame applied constraint sets from triggers (button presses, web clicks) over time.

Two rules, given ``triggers[i]`` = the ids whose trigger fired at frame ``i``:

* **toggling** — each trigger flips its constraint: on at the frame of the first press, off at the
  frame of the next press (that frame excluded), and so on. :class:`Toggles` applies it as the
  presses come (the teleoperation recorder), :func:`toggle_applied` to a recorded sequence.
* **propagation** — a trigger turns its constraint on at that frame; it stays on while the
  constraint's test passes and turns off at the first frame where it is violated (excluded). A
  trigger at a frame that already violates the constraint applies nothing; a trigger while the
  constraint is on keeps it on.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from numpy.typing import ArrayLike

from arc_editor.constraints.constraint_set import ConstraintSet
from arc_editor.errors import ConstraintError


class Toggles:
    """The toggling rule as the presses come: the applied set now, and the triggers of the
    frame being recorded (:meth:`frame` closes it).

    A constraint pressed twice within one frame is no trigger of that frame (the triggers
    accumulate by symmetric difference too), so that :func:`toggle_applied` of the recorded
    triggers, from the applied set at the start, gives back the recorded applied sets.
    """

    def __init__(self, applied: Iterable[str] = ()) -> None:
        self._applied: set[str] = set(applied)
        self._fired: set[str] = set()

    @property
    def applied(self) -> frozenset[str]:
        """The ids on now."""
        return frozenset(self._applied)

    def press(self, ids: Iterable[str]) -> frozenset[str]:
        """Flip each of ``ids``; returns the applied set after."""
        pressed = set(ids)
        self._applied ^= pressed
        self._fired ^= pressed
        return frozenset(self._applied)

    def frame(self) -> tuple[frozenset[str], frozenset[str]]:
        """The applied set and the triggers since the last frame; starts the next frame."""
        fired, self._fired = frozenset(self._fired), set()
        return frozenset(self._applied), fired


def toggle_applied(
    triggers: Sequence[frozenset[str]], initial: Iterable[str] = ()
) -> list[frozenset[str]]:
    """Applied sets (one per frame) by toggling, from ``initial`` on before the first frame."""
    toggles = Toggles(initial)
    return [toggles.press(fired) for fired in triggers]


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
