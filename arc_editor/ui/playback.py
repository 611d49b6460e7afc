"""Playback of a demonstration on the robot: which frame is shown at which moment.

Pure logic (no viser, no threads): the editor calls :meth:`Playback.advance` from its timer and
draws :attr:`Playback.frame`. Time follows the demonstration's own stamps, so gaps in a recording
play back as gaps, scaled by ``speed``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from arc_editor.demos.model import Demonstration


@dataclass
class Playback:
    """Cursor over one of several demonstrations."""

    demos: list[Demonstration]
    index: int = 0
    frame: int = 0
    playing: bool = False
    speed: float = 1.0
    loop: bool = False
    _clock: float = field(default=0.0, repr=False)

    @property
    def demo(self) -> Demonstration | None:
        return self.demos[self.index] if self.demos else None

    @property
    def n_frames(self) -> int:
        return self.demo.n_frames if self.demo is not None else 0

    def select(self, index: int) -> None:
        """Choose demonstration ``index`` and rewind to its first frame."""
        if not 0 <= index < len(self.demos):
            raise IndexError(f"no demonstration {index}; there are {len(self.demos)}")
        self.index = index
        self.playing = False
        self.seek(0)

    def seek(self, frame: int) -> None:
        """Show ``frame`` (clamped into the demonstration)."""
        self.frame = int(np.clip(frame, 0, max(self.n_frames - 1, 0)))
        if self.demo is not None and self.n_frames:
            self._clock = float(self.demo.times[self.frame])

    def play(self) -> None:
        if self.frame >= self.n_frames - 1:
            self.seek(0)
        self.playing = self.n_frames > 1

    def pause(self) -> None:
        self.playing = False

    def advance(self, dt: float) -> bool:
        """Move ``dt`` seconds forward while playing; returns whether the frame changed.

        A continuous clock is kept so that many small steps add up even when each is shorter
        than the gap between two recorded frames.
        """
        demo = self.demo
        if not self.playing or demo is None or dt <= 0:
            return False
        times = demo.times
        self._clock = max(self._clock, float(times[self.frame]))
        self._clock += dt * self.speed
        if self._clock >= times[-1]:
            if self.loop:
                self._clock = times[0] + (self._clock - times[-1])
            else:
                self._clock = times[-1]
                self.playing = False
        new = int(np.searchsorted(times, self._clock, side="right") - 1)
        new = min(max(new, 0), demo.n_frames - 1)
        changed = new != self.frame
        self.frame = new
        return changed

    def configuration(self) -> tuple[NDArray[np.float64], float] | None:
        """Joint angles and gripper opening at the current frame."""
        demo = self.demo
        if demo is None or demo.n_frames == 0:
            return None
        return demo.q[self.frame], float(demo.gripper[self.frame])
