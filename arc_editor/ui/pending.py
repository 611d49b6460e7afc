"""User events on their way to the owner, per widget, so mirroring leaves those widgets alone.

A click on a checkbox reaches the server first as viser's own value (``True``), then as a command
queued for the owner thread. If the owner mirrors its state into the widgets before that command
runs, it would set the checkbox back to ``False`` for a moment: a checkbox that bounces back, a
slider that jumps under the mouse. :class:`PendingEvents` counts the events posted for each
widget and not yet applied; :meth:`PendingEvents.set` skips a widget while it has any.
"""

from __future__ import annotations

import threading
from typing import Any


class PendingEvents:
    """Per-widget count of posted, not yet applied, user events (thread-safe)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()  # a leaf lock: held only to count, never across a call
        self._counts: dict[int, int] = {}

    def begin(self, widget: Any) -> None:
        if widget is None:
            return
        with self._lock:
            self._counts[id(widget)] = self._counts.get(id(widget), 0) + 1

    def end(self, widget: Any) -> None:
        if widget is None:
            return
        with self._lock:
            left = self._counts.get(id(widget), 0) - 1
            if left > 0:
                self._counts[id(widget)] = left
            else:
                self._counts.pop(id(widget), None)

    def busy(self, widget: Any) -> bool:
        with self._lock:
            return id(widget) in self._counts

    def set(self, widget: Any, attribute: str, value: Any) -> None:
        """Mirror ``value`` into ``widget.attribute`` unless a user event for it is pending."""
        if self.busy(widget):
            return
        if getattr(widget, attribute) != value:
            setattr(widget, attribute, value)
