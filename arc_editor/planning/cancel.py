"""Cooperative cancellation of a running plan.

Python threads cannot be killed, so a plan superseded in the editor (a newer request, a changed
model) would keep a core busy until it finished. Instead the planners take a
:class:`CancelToken` and call :meth:`CancelToken.check` between their steps — every tree
extension step, projection iteration, optimiser evaluation and OMPL constraint callback — which
raises :class:`~arc_editor.errors.PlanningCancelled` once another thread has called
:meth:`CancelToken.cancel`. A check is one ``Event.is_set()``; callers that pass no token get
:data:`NEVER`, which is never cancelled.
"""

from __future__ import annotations

import threading

from arc_editor.errors import PlanningCancelled

__all__ = ["NEVER", "CancelToken", "PlanningCancelled", "token_or_never"]


class CancelToken:
    """A thread-safe, one-way flag: once cancelled it stays cancelled."""

    __slots__ = ("_event", "_reason")

    def __init__(self) -> None:
        self._event = threading.Event()
        self._reason = ""

    def cancel(self, reason: str = "") -> None:
        """Ask the plan holding this token to stop at its next check (the first reason wins)."""
        if not self._event.is_set():
            self._reason = reason  # written before the flag, so a checker sees it
            self._event.set()

    @property
    def cancelled(self) -> bool:
        return self._event.is_set()

    @property
    def reason(self) -> str:
        """What :meth:`cancel` was given ("" until then, or if it was given nothing)."""
        return self._reason

    def check(self) -> None:
        """Raise :class:`PlanningCancelled` if cancelled; otherwise return at once."""
        if self._event.is_set():
            raise PlanningCancelled(self._reason)

    def wait(self, timeout: float | None = None) -> bool:
        """Block until cancelled or ``timeout`` s passed; whether it was cancelled."""
        return self._event.wait(timeout)

    def __repr__(self) -> str:
        state = f"cancelled {self._reason!r}" if self.cancelled else "active"
        return f"<{type(self).__name__} {state}>"


class _Never(CancelToken):
    """The shared token of callers that cannot cancel: cancelling it would stop every such plan,
    so it refuses."""

    __slots__ = ()

    def cancel(self, reason: str = "") -> None:
        raise RuntimeError("NEVER cannot be cancelled; give the plan its own CancelToken")


NEVER: CancelToken = _Never()
"""The token of plans nobody can cancel (the default of every planner's ``cancel``)."""


def token_or_never(cancel: CancelToken | None) -> CancelToken:
    """``cancel``, or :data:`NEVER` when ``None``: planners check a token unconditionally."""
    return NEVER if cancel is None else cancel
