"""The teleoperation loop: :meth:`TeleopSolver.step` at a fixed rate in its own thread.

The browser updates the tong whenever it likes (:meth:`TeleopLoop.set_target`); the loop always
steps from the **last** target, on the absolute schedule of
:class:`~arc_editor.teleop.schedule.FixedRateSchedule` (a step ending after its deadline is a
missed deadline; no burst of catch-up steps). With a ``fallback`` policy the loop runs at the
fast rate (1 kHz) while each 1 s window of it misses at most 0.1 % of its deadlines, and else
continues at the fallback rate (200 Hz) for good, logs why and tells its ``on_fallback``
callbacks; the solver's time step follows the rate. Nothing a step or a callback raises stops
the loop: it is logged and the next tick runs.

Garbage collection: :meth:`TeleopLoop.start` freezes the objects alive at that moment
(``gc.freeze``) so that the collector, whichever thread triggers it, no longer walks them. A full
collection of the editor's heap (≈ 106 000 tracked objects: MuJoCo, viser, scipy) takes 126 ms
with the GIL held — over a hundred missed 1 kHz deadlines at once; after the freeze 0.01 ms. The
cost: a reference cycle among the frozen objects is never collected (they are modules, models
and the scene, alive for the whole session anyway).
"""

from __future__ import annotations

import gc
import logging
import threading
import time
from collections.abc import Callable
from typing import NamedTuple

from numpy.typing import ArrayLike

from arc_editor.teleop.rates import check_rate
from arc_editor.teleop.schedule import FixedRateSchedule, RateFallback, TickRecord
from arc_editor.teleop.solver import StepResult, TeleopSolver, check_target

logger = logging.getLogger(__name__)


class LoopStats(NamedTuple):
    """Counters of the loop at its current rate (since it was created or fell back; deadline =
    one period)."""

    steps: int
    missed_deadlines: int
    max_step_s: float
    mean_step_s: float
    rate_hz: float = 200.0

    @property
    def miss_fraction(self) -> float:
        """Missed deadlines per step (0 before the first step)."""
        return self.missed_deadlines / self.steps if self.steps else 0.0


class TeleopLoop:
    """Runs ``solver.step`` at a fixed rate (default 200 Hz) in its own thread, always from the
    last target; with ``fallback``, at ``fallback.rate_hz`` where the machine holds it and at
    ``fallback.fallback_hz`` elsewhere (module docstring).

    Attributes:
        fallback_reason: why the loop fell back to the slower rate (``None`` if it did not).
    """

    def __init__(
        self,
        solver: TeleopSolver,
        *,
        rate_hz: float = 200.0,
        fallback: RateFallback | None = None,
    ) -> None:
        self.rate_hz = check_rate(fallback.rate_hz if fallback is not None else rate_hz)
        if fallback is not None:
            check_rate(fallback.fallback_hz, "fallback_hz")
        self.solver = solver
        self.period = 1.0 / self.rate_hz
        self.fallback = fallback
        self.fallback_reason: str | None = None
        self.on_step: list[Callable[[StepResult], None]] = []
        self.on_fallback: list[Callable[[str], None]] = []
        self._lock = threading.Lock()
        self._target: tuple[object, object] | None = None
        self._latest: StepResult | None = None
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self._steps = 0
        self._missed = 0
        self._max_step = 0.0
        self._total_step = 0.0
        self._schedule: FixedRateSchedule | None = None

    # ------------------------------------------------------------------ inputs and outputs

    def set_target(self, position: ArrayLike, quaternion_wxyz: ArrayLike) -> bool:
        """Set the tong pose the next steps go toward; ``False`` (ignored, warning logged) for
        NaN/inf values or a non-unit quaternion."""
        target = check_target(position, quaternion_wxyz)
        if target is None:
            logger.warning("ignored a NaN, infinite or degenerate tong target")
            return False
        with self._lock:
            self._target = target
        return True

    def latest(self) -> StepResult | None:
        """The result of the last step (``None`` before the first)."""
        with self._lock:
            return self._latest

    @property
    def stats(self) -> LoopStats:
        with self._lock:
            mean = self._total_step / self._steps if self._steps else 0.0
            return LoopStats(self._steps, self._missed, self._max_step, mean, self.rate_hz)

    def tick_record(self) -> TickRecord | None:
        """Lateness, work time and miss of the recent ticks at the current rate (``None``
        before the loop first ran): whether misses come from slow steps or late starts."""
        with self._lock:
            schedule = self._schedule
        return None if schedule is None else schedule.record()

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    # ------------------------------------------------------------------ thread

    def start(self) -> None:
        """Start the loop thread (no-op if it runs already); freezes the heap (module
        docstring)."""
        if self.running:
            return
        gc.freeze()
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, name="teleop-loop", daemon=True)
        self._thread.start()

    def stop(self, timeout: float = 2.0) -> None:
        """Stop the loop thread and wait for it (no-op if it is not running)."""
        thread = self._thread
        if thread is None:
            return
        self._stop.set()
        if thread is not threading.current_thread():
            thread.join(timeout)
            if thread.is_alive():  # pragma: no cover - a step never takes seconds
                logger.error("teleop loop did not stop within %.1f s", timeout)
                return
        self._thread = None

    def _run(self) -> None:
        schedule = FixedRateSchedule(self.rate_hz)
        with self._lock:
            self._schedule = schedule
        window = (0, 0)  # ticks and misses at the start of the current window
        first = True
        while schedule.wait(self._stop):
            with self._lock:
                target = self._target
            if target is None:
                schedule.finish(worked=False)
            else:
                self._tick(target, schedule)
            policy = self.fallback
            if (
                policy is not None
                and self.fallback_reason is None
                and schedule.ticks - window[0] >= policy.probe_ticks
            ):
                reason = policy.verdict(
                    schedule.missed - window[1], schedule.ticks - window[0], first=first
                )
                window, first = (schedule.ticks, schedule.missed), False
                if reason is not None:
                    schedule = self._fall_back(reason)

    def _fall_back(self, reason: str) -> FixedRateSchedule:
        """Continue at the fallback rate: the solver's time step follows, the counters restart,
        the reason is logged and handed to :attr:`on_fallback`."""
        assert self.fallback is not None
        logger.warning("%s", reason)
        self.solver.set_time_step(1.0 / self.fallback.fallback_hz)
        with self._lock:
            self.rate_hz = self.fallback.fallback_hz
            self.period = 1.0 / self.rate_hz
            self.fallback_reason = reason
            self._steps = self._missed = 0
            self._max_step = self._total_step = 0.0
            self._schedule = schedule = FixedRateSchedule(self.rate_hz)
        for callback in list(self.on_fallback):
            try:
                callback(reason)
            except Exception:
                logger.exception("teleop on_fallback callback failed")
        return schedule

    def _tick(self, target: tuple[object, object], schedule: FixedRateSchedule) -> None:
        begin = time.perf_counter()
        try:
            result = self.solver.step(*target)  # type: ignore[arg-type]
        except Exception:  # the loop must survive anything a step raises
            logger.exception("teleop step failed")
            result = None
        elapsed = time.perf_counter() - begin
        missed = schedule.finish()  # the callbacks below are not part of the deadline
        with self._lock:
            self._steps += 1
            self._missed += missed
            self._max_step = max(self._max_step, elapsed)
            self._total_step += elapsed
            if result is not None:
                self._latest = result
        if result is None:
            return
        for callback in list(self.on_step):
            try:
                callback(result)
            except Exception:
                logger.exception("teleop on_step callback failed")
