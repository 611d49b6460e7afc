"""The fixed-rate schedule of the teleoperation loop: ticks, deadlines, misses and the rate
fallback.

Ticks run on an absolute schedule :math:`t_k = t_0 + k/f`. A tick whose work ends after its
deadline :math:`t_k + 1/f` is a *missed deadline*; when the loop falls more than a period
behind, the schedule restarts from now (no burst of catch-up ticks). The same schedule paces the
editor's loop thread (:class:`~arc_editor.teleop.loop.TeleopLoop`) and a real-time headless run
(``arc-editor teleop --realtime``).

:class:`RateFallback` is the policy for a rate the machine may not hold (1 kHz on a busy
two-core machine): ticks at the fast rate are judged in windows of ``probe_s`` (the first one
right at the start); when more than :data:`MAX_MISS_FRACTION` of a window's deadlines were missed,
the loop continues at the fallback rate for good, and says why (:meth:`RateFallback.verdict`).
Every window and not only the first, because what a step costs changes while the loop runs: the
assist's constraints are toggled on later, an obstacle is switched on, another program starts.

Waking: the schedule sleeps until :data:`SPIN_S` before the tick and spins the rest. A sleep
alone wakes late (measured on 2 loaded cores, 1 kHz pouring loop: 0.17 ms median, 0.8 ms p90)
and on a core gone cold; with the spin the median is 0 and the step itself ran faster
(1.04 → 0.75 ms median in the loop), missed deadlines 70 % → 32 % at load 1.8 (two more
alternating pairs at load 3.8-4.8: 90 → 75 %, 96 → 35 %; noisy, always lower). The spin holds
the GIL for at most :data:`SPIN_S` per tick. Each tick's lateness (start after its due time) and
work time are kept for the last :data:`RECORD_TICKS` ticks (:meth:`FixedRateSchedule.record`),
so a reader can tell misses of slow steps from misses of late starts.
"""

from __future__ import annotations

import threading
import time
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from arc_editor.teleop.rates import check_rate

MAX_MISS_FRACTION = 1e-3
"""Largest fraction of missed deadlines a rate may show in its probe and be kept (0.1 %)."""
FAST_RATE_HZ = 1000.0
"""The rate the loop tries first where the machine allows."""
FALLBACK_RATE_HZ = 200.0
"""The rate it falls back to (one IK step ≈ 1 ms leaves a 5 ms period ample margin)."""
PROBE_S = 1.0
"""Length of a judged window at the fast rate (s): 1000 ticks at 1 kHz, so one miss is 0.1 %."""
SPIN_S = 2e-4
"""How long before a tick the sleep ends and a busy wait takes over (s; module docstring)."""
RECORD_TICKS = 1 << 16
"""Ticks whose lateness and work time are kept (about a minute at 1 kHz)."""


class TickRecord(NamedTuple):
    """Per tick, oldest first: how late it started after its due time and how long its work
    took until :meth:`FixedRateSchedule.finish` (s), and whether it missed its deadline."""

    late_s: NDArray[np.float64]
    work_s: NDArray[np.float64]
    missed: NDArray[np.bool_]


class FixedRateSchedule:
    """Absolute tick times at ``rate_hz``, with the count of missed deadlines.

    Use: :meth:`wait` until the tick is due, do the work, :meth:`finish` it.

    Attributes:
        ticks: ticks finished.
        missed: ticks that ended after their deadline.
    """

    def __init__(self, rate_hz: float) -> None:
        self.rate_hz = check_rate(rate_hz)
        self.period = 1.0 / self.rate_hz
        self.ticks = 0
        self.missed = 0
        self._next: float | None = None
        self._started = 0.0
        self._late = np.zeros(RECORD_TICKS)
        self._work = np.zeros(RECORD_TICKS)
        self._missed = np.zeros(RECORD_TICKS, dtype=bool)

    @property
    def miss_fraction(self) -> float:
        """``missed / ticks`` (0 before the first tick)."""
        return self.missed / self.ticks if self.ticks else 0.0

    def deadline(self) -> float:
        """When the current tick's work must be done (``perf_counter`` seconds)."""
        if self._next is None:
            self._next = time.perf_counter()
        return self._next + self.period

    def record(self) -> TickRecord:
        """Lateness, work time and miss of the last :data:`RECORD_TICKS` worked ticks."""
        count = min(self.ticks, RECORD_TICKS)
        order = np.arange(self.ticks - count, self.ticks) % RECORD_TICKS
        return TickRecord(self._late[order], self._work[order], self._missed[order])

    def wait(self, stop: threading.Event | None = None) -> bool:
        """Sleep until :data:`SPIN_S` before the current tick is due, spin to it; ``False``
        if ``stop`` was set meanwhile."""
        if self._next is None:
            self._next = self._started = time.perf_counter()
            return stop is None or not stop.is_set()
        due = self._next
        delay = due - time.perf_counter() - SPIN_S
        if delay > 0.0:
            if stop is None:
                time.sleep(delay)
            elif stop.wait(delay):
                return False
        while (now := time.perf_counter()) < due:
            pass
        self._started = now
        return stop is None or not stop.is_set()

    def finish(self, *, worked: bool = True) -> bool:
        """End the current tick (``worked``: it did a step that counts toward the misses);
        returns whether it missed its deadline. Restarts the schedule when more than a period
        behind."""
        now = time.perf_counter()
        missed = worked and now > self.deadline()
        assert self._next is not None  # set by deadline()
        if worked:
            slot = self.ticks % RECORD_TICKS
            self._late[slot] = self._started - self._next
            self._work[slot] = now - self._started
            self._missed[slot] = missed
            self.ticks += 1
            self.missed += missed
        self._next += self.period
        if now - self._next > self.period:
            self._next = now
        return missed


class RateFallback(NamedTuple):
    """Run at ``rate_hz`` while every window of ``probe_s`` misses at most
    ``max_miss_fraction`` of its deadlines, else continue at ``fallback_hz``."""

    rate_hz: float = FAST_RATE_HZ
    fallback_hz: float = FALLBACK_RATE_HZ
    probe_s: float = PROBE_S
    max_miss_fraction: float = MAX_MISS_FRACTION

    @property
    def probe_ticks(self) -> int:
        """Ticks in a window."""
        return max(1, round(self.probe_s * self.rate_hz))

    def verdict(self, missed: int, ticks: int, *, first: bool = True) -> str | None:
        """Why to fall back after a window of ``ticks`` with ``missed`` deadlines (the loop's
        ``first`` or a later one); ``None``: keep the rate."""
        if ticks == 0 or missed / ticks <= self.max_miss_fraction:
            return None
        which = "its first" if first else "a later window of"
        return (
            f"the {self.rate_hz:g} Hz teleop loop missed {missed} of {which} {ticks} "
            f"deadlines ({100 * missed / ticks:.1f} %, more than {100 * self.max_miss_fraction:g} "
            f"%) on this machine: running at {self.fallback_hz:g} Hz instead"
        )
