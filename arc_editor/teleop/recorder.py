"""Recording teleoperated demonstrations: frames at a fixed rate with gripper and annotations.

The IK loop runs at 200 Hz; a demonstration is sampled at ``rate_hz`` (20 Hz like the lab's
recordings) from the loop's results. While recording, the user toggles constraint ids on and off
(thesis §3.3: annotations toggled during the demonstration); each frame stores the ids applied
at that moment and the ids toggled at it (``triggered``), so CC-LfD can learn from the kept demo.
The toggling rule is :class:`arc_editor.constraints.annotation.Toggles`': replaying the recorded
triggers with :func:`~arc_editor.constraints.annotation.toggle_applied` gives the applied sets.
"""

from __future__ import annotations

import threading
from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from arc_editor.constraints.annotation import Toggles
from arc_editor.demos.model import Demonstration
from arc_editor.errors import ArcEditorError
from arc_editor.robot.assets import GRIPPER_MAX_OPENING
from arc_editor.teleop.rates import check_rate


@dataclass
class Recorder:
    """Collects frames between :meth:`start` and :meth:`stop` (thread-safe)."""

    rate_hz: float = 20.0
    recording: bool = False
    _frames: list[tuple[float, np.ndarray, np.ndarray, np.ndarray, float, frozenset, frozenset]] = (
        field(default_factory=list, repr=False)
    )
    _toggles: Toggles = field(default_factory=Toggles, repr=False)
    _next_time: float = field(default=0.0, repr=False)
    _start_time: float = field(default=0.0, repr=False)
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False)

    def __post_init__(self) -> None:
        self.rate_hz = check_rate(self.rate_hz)  # 0 would divide by zero at the first frame

    @property
    def active(self) -> frozenset[str]:
        """The constraint ids applied now."""
        with self._lock:
            return self._toggles.applied

    def start(self, time: float, *, applied: Iterable[str] = ()) -> None:
        """Begin a new recording at ``time`` (seconds on the caller's clock) with ``applied`` on."""
        with self._lock:
            self._frames = []
            self._toggles = Toggles(applied)
            self._start_time = self._next_time = float(time)
            self.recording = True

    def toggle(self, constraint_id: str) -> bool:
        """Turn ``constraint_id`` on or off for the frames to come; returns whether it is on."""
        with self._lock:
            return constraint_id in self._toggles.press((constraint_id,))

    def capture(
        self,
        time: float,
        q: ArrayLike,
        position: ArrayLike,
        quaternion_wxyz: ArrayLike,
        *,
        gripper_open: bool,
    ) -> bool:
        """Offer the loop's latest state; it is kept when the next sample time is reached."""
        with self._lock:
            if not self.recording or time + 1e-9 < self._next_time:
                return False
            applied, triggered = self._toggles.frame()
            self._frames.append(
                (
                    float(time - self._start_time),
                    np.array(q, dtype=float),
                    np.array(position, dtype=float),
                    np.array(quaternion_wxyz, dtype=float),
                    GRIPPER_MAX_OPENING if gripper_open else 0.0,
                    applied,
                    triggered,
                )
            )
            self._next_time += 1.0 / self.rate_hz
            if self._next_time <= time:  # the caller fell behind: resynchronise, no burst
                self._next_time = time + 1.0 / self.rate_hz
            return True

    @property
    def n_frames(self) -> int:
        return len(self._frames)

    def stop(self, *, name: str = "teleop", scene: str | None = None) -> Demonstration:
        """End the recording and return it as a demonstration (at least two frames)."""
        with self._lock:
            self.recording = False
            frames = list(self._frames)
        if len(frames) < 2:
            raise ArcEditorError("the recording has fewer than two frames: record for longer")
        times, qs, positions, quats, gripper, applied, triggered = zip(*frames, strict=True)
        return Demonstration(
            times=np.array(times),
            q=np.array(qs),
            positions=np.array(positions),
            quaternions_wxyz=np.array(quats),
            gripper=np.array(gripper),
            applied=list(applied),
            triggered=list(triggered),
            metadata={
                "name": name,
                "source": "arc-editor teleop",
                "robot": "sawyer",
                "scene": scene,
                "format": "arc-editor",
                "rate_hz": self.rate_hz,
            },
        )
