"""Progress of a long command, on stderr only, readable wherever stderr goes.

Every command that shows progress (``build``, ``plan``, ``reconstruct``, ``teleop``,
``generate-demos``, ``bench ipd|sampling|repair``) uses one :class:`Progress`:

- stderr is a terminal: one tqdm bar per stage, cleared when the command ends;
- anywhere else (a pipe, a file, a CI log, a test's captured stream): plain lines such as
  ``relearning: 3/10 keyframes``, at most one per :data:`STEP_PERCENT` % of a stage plus its
  last, with no carriage returns or escape codes; ``quiet`` (the commands' ``--json``) drops
  these lines, so a program reading stderr sees only warnings and errors.

Progress never goes to stdout: a command's ``--json`` document stays the only thing there, and
its table is printed after the progress has ended.
"""

from __future__ import annotations

import sys
from types import TracebackType
from typing import TextIO

from tqdm import tqdm

STEP_PERCENT = 10
"""A plain progress line at most every this many percent of a stage (and at its end)."""


class Progress:
    """``progress(stage, done, total)`` callback of a command (bars, plain lines or nothing).

    Use as a context manager (or call :meth:`close`) so the bars are cleared before the
    command prints its results.
    """

    def __init__(
        self,
        unit: str = "",
        *,
        enabled: bool = True,
        quiet: bool = False,
        stream: TextIO | None = None,
        step_percent: int = STEP_PERCENT,
    ) -> None:
        self.unit = unit
        self.stream = stream if stream is not None else sys.stderr
        is_terminal = bool(getattr(self.stream, "isatty", lambda: False)())
        self.mode = "off" if not enabled else "bars" if is_terminal else "off" if quiet else "lines"
        self.step_percent = max(1, int(step_percent))
        self._bars: dict[str, tqdm] = {}
        self._printed: dict[str, int] = {}
        self._ticks: dict[str, int] = {}

    def __call__(self, stage: str, done: int, total: int) -> None:
        """``done`` of ``total`` steps of ``stage`` are finished."""
        if self.mode == "bars":
            bar = self._bars.get(stage)
            if bar is None:
                bar = self._bars[stage] = tqdm(
                    total=total, desc=stage, unit=self.unit or "it", leave=False, file=self.stream
                )
            if bar.total != total:
                bar.total = total
            bar.update(done - bar.n)
        elif self.mode == "lines":
            self._line(stage, done, total)

    def tick(self, stage: str, total: int) -> None:
        """One more step of ``stage`` is finished (for callbacks that only say "one more")."""
        self._ticks[stage] = self._ticks.get(stage, 0) + 1
        self(stage, self._ticks[stage], total)

    def _line(self, stage: str, done: int, total: int) -> None:
        if total <= 0 or done <= 0:
            return
        bucket = min(done, total) * 100 // total // self.step_percent
        if done < total and bucket <= self._printed.get(stage, 0):
            return
        if done >= total and self._printed.get(stage) == -1:
            return  # the end of this stage was already reported
        self._printed[stage] = -1 if done >= total else bucket
        sys.stdout.flush()  # anything printed before stays before, also when 2>&1 joins them
        if self.unit == "%" and total == 100:
            text = f"{stage}: {done} %"
        else:
            text = f"{stage}: {done}/{total}" + (f" {self.unit}" if self.unit else "")
        print(text, file=self.stream, flush=True)

    def close(self) -> None:
        """Clear the bars (plain lines stay: they are the log)."""
        for bar in self._bars.values():
            bar.close()
        self._bars.clear()

    def __enter__(self) -> Progress:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()
