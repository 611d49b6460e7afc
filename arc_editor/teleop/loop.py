"""The teleoperation loop: :meth:`TeleopSolver.step` at a fixed rate in its own thread.

The browser updates the tong whenever it likes (:meth:`TeleopLoop.set_target`); the loop always
steps from the **last** target, on an absolute schedule :math:`t_k = t_0 + k/f`. A step whose end
falls after its deadline :math:`t_k + 1/f` counts as a missed deadline; the schedule then restarts
from now (no burst of catch-up steps). Nothing a step or a callback raises stops the loop: it is
logged and the next tick runs.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from typing import NamedTuple

from numpy.typing import ArrayLike

from arc_editor.teleop.rates import check_rate
from arc_editor.teleop.solver import StepResult, TeleopSolver, check_target

logger = logging.getLogger(__name__)


class LoopStats(NamedTuple):
    """Counters of the loop since it was created (deadline = one period)."""

    steps: int
    missed_deadlines: int
    max_step_s: float
    mean_step_s: float


class TeleopLoop:
    """Runs ``solver.step`` at a fixed rate (default 200 Hz) in its own thread, always from the
    last target."""

    def __init__(self, solver: TeleopSolver, *, rate_hz: float = 200.0) -> None:
        self.rate_hz = check_rate(rate_hz)
        self.solver = solver
        self.period = 1.0 / self.rate_hz
        self.on_step: list[Callable[[StepResult], None]] = []
        self._lock = threading.Lock()
        self._target: tuple[object, object] | None = None
        self._latest: StepResult | None = None
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self._steps = 0
        self._missed = 0
        self._max_step = 0.0
        self._total_step = 0.0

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
            return LoopStats(self._steps, self._missed, self._max_step, mean)

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    # ------------------------------------------------------------------ thread

    def start(self) -> None:
        """Start the loop thread (no-op if it runs already)."""
        if self.running:
            return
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
        next_tick = time.perf_counter()
        while not self._stop.is_set():
            with self._lock:
                target = self._target
            if target is not None:
                self._tick(target, deadline=next_tick + self.period)
            next_tick += self.period
            delay = next_tick - time.perf_counter()
            if delay > 0.0:
                self._stop.wait(delay)
            elif delay < -self.period:  # fell behind: restart the schedule, no catch-up burst
                next_tick = time.perf_counter()

    def _tick(self, target: tuple[object, object], deadline: float) -> None:
        begin = time.perf_counter()
        try:
            result = self.solver.step(*target)  # type: ignore[arg-type]
        except Exception:  # the loop must survive anything a step raises
            logger.exception("teleop step failed")
            result = None
        elapsed = time.perf_counter() - begin
        with self._lock:
            self._steps += 1
            self._missed += time.perf_counter() > deadline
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
