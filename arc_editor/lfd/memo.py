"""Per-keyframe results of a rebuild, remembered by the identity of their inputs.

Why: a one-keyframe edit relearns that keyframe alone, yet culling scores every keyframe
against its predecessor and the reconstruction samples every keyframe's waypoint again — the
very same deterministic computations on the very same arrays as before the edit. They are
remembered per input *object* (a relearnt keyframe has new sample arrays, so it misses), checked
through weak references so a recycled ``id`` never hits, and at most ``max_entries`` are held.
Results are shared: callers must not mutate them.
"""

from __future__ import annotations

import json
import threading
import weakref
from collections.abc import Callable, Hashable
from typing import Any, TypeVar

T = TypeVar("T")


class IdentityMemo:
    """``compute()`` once per (input objects, key); thread-safe (jobs run on workers)."""

    def __init__(self, max_entries: int = 4096) -> None:
        self.max_entries = max_entries
        self._entries: dict[tuple[Any, ...], tuple[tuple[weakref.ref[Any], ...], Any]] = {}
        self._lock = threading.Lock()  # guards the dict only: never held while computing

    def get(self, objects: tuple[Any, ...], key: Hashable, compute: Callable[[], T]) -> T:
        full = (tuple(id(o) for o in objects), key)
        with self._lock:
            hit = self._entries.get(full)
        if hit is not None and all(r() is o for r, o in zip(hit[0], objects, strict=True)):
            return hit[1]  # type: ignore[no-any-return]
        value = compute()
        refs = tuple(weakref.ref(o) for o in objects)
        with self._lock:
            if len(self._entries) >= self.max_entries:
                self._prune()
            self._entries[full] = (refs, value)
        return value

    def _prune(self) -> None:
        """Drop entries whose inputs are gone; if that frees nothing, start afresh."""
        alive = {k: v for k, v in self._entries.items() if all(r() is not None for r in v[0])}
        self._entries = alive if len(alive) < self.max_entries else {}

    def clear(self) -> None:
        with self._lock:
            self._entries.clear()

    def __len__(self) -> int:
        return len(self._entries)


_SIGNATURES = IdentityMemo()


def signature(constraint: Any) -> str:
    """A constraint's parameters as a memo key (its JSON, keys sorted), remembered per
    constraint object: memo keys of every keyframe and segment name the same few constraints,
    and an edit replaces a constraint object rather than changing one."""
    return _SIGNATURES.get(
        (constraint,), None, lambda: json.dumps(constraint.to_json(), sort_keys=True)
    )
