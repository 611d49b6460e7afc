"""A planning space that counts its work calls, for the cancellation tests and benchmark."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

WORK = frozenset({"terms", "holds", "collides", "candidate_distance"})
"""The space methods that are a planner's work: projection terms, tests, collision checks."""


class CountingSpace:
    """A planning space counting its work calls; runs ``hook`` just before call ``hook_at``."""

    def __init__(
        self, inner: Any, hook_at: int | None = None, hook: Callable[[], None] | None = None
    ) -> None:
        self._inner = inner
        self._hook_at = hook_at
        self._hook = hook
        self.calls = 0

    def __getattr__(self, name: str) -> Any:
        value = getattr(self._inner, name)
        if name not in WORK:
            return value

        def counted(*args: Any, **kwargs: Any) -> Any:
            self.calls += 1
            if self.calls == self._hook_at and self._hook is not None:
                self._hook()
            return value(*args, **kwargs)

        return counted
