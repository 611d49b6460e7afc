"""The Teleop half of the editor: a virtual tong the live IK follows, recording demonstrations.

No viser here: the Teleop folder and the tong gizmo (:mod:`arc_editor.ui.teleop_gui`) call these
methods, and the app's frame timer calls :meth:`TeleopController.refresh` to show the latest IK
result — the robot tinted green / amber / red by tracking error, with the error in mm.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from arc_editor.constraints import ConstraintSet
from arc_editor.demos import save_demonstration
from arc_editor.demos.model import Demonstration
from arc_editor.errors import ArcEditorError
from arc_editor.robot import Sawyer
from arc_editor.teleop.collision_limit import describe_contacts
from arc_editor.teleop.loop import TeleopLoop
from arc_editor.teleop.recorder import Recorder
from arc_editor.teleop.schedule import RateFallback
from arc_editor.teleop.solver import StepResult, TeleopSolver
from arc_editor.ui.owner import Owner, owned
from arc_editor.ui.playback import Playback
from arc_editor.ui.scene_nodes import ROBOT_NODE, robot_node
from arc_editor.ui.state import Node, Rgb, SceneState

if TYPE_CHECKING:
    from arc_editor.scene import Scene

TONG_NODE = "/teleop/tong"
ERROR_LABEL = "/teleop/error"
TINTS: tuple[tuple[float, Rgb], ...] = ((0.01, (60, 200, 90)), (0.03, (245, 170, 40)))
"""Tracking-error thresholds (m) and colours: below 10 mm green, below 30 mm amber, else red."""
RED: Rgb = (230, 40, 40)
HYSTERESIS_M = 0.002
GRIPPER_OPEN_M = 0.0417
LABEL_OFFSET = np.array([0.0, 0.0, 0.12])
"""Where the tracking-error label sits relative to the hand (m)."""


def tint_for(error: float, previous: Rgb | None = None) -> Rgb:
    """The tint of a tracking error, sticking to ``previous`` within ±2 mm of a threshold."""

    def classify(value: float) -> Rgb:
        for threshold, color in TINTS:
            if value < threshold:
                return color
        return RED

    current = classify(error)
    near_previous = previous is not None and previous in (
        classify(error + HYSTERESIS_M),
        classify(error - HYSTERESIS_M),
    )
    if current != previous and near_previous:
        return previous  # type: ignore[return-value]
    return current


class TeleopController:
    """Tong, IK loop, recording and the recorded demonstration waiting to be kept or dropped."""

    def __init__(
        self,
        robot: Sawyer,
        scene: Scene | None,
        state: SceneState,
        owner: Owner,
        constraints: ConstraintSet,
        *,
        demo_dir: str | Path,
        q_start: ArrayLike,
        on_kept: Callable[[Demonstration, Path], None] | None = None,
        notify: Callable[[str, str], None] | None = None,
    ) -> None:
        self.robot = robot
        self.scene = scene
        self.state = state
        self.owner = owner
        self.constraints = constraints
        self.demo_dir = Path(demo_dir)
        self.on_kept = on_kept
        self.notify = notify or (lambda title, body: None)
        rates = RateFallback()  # 1 kHz where the machine holds it, else 200 Hz
        self.solver = TeleopSolver(
            robot,
            scene,
            constraints=[],  # the assist holds only what is toggled on (toggle_constraint)
            q0=np.asarray(q_start, dtype=float),
            dt=1.0 / rates.rate_hz,
        )
        self.loop = TeleopLoop(self.solver, fallback=rates)
        self.loop.on_step.append(self._on_step)
        self.loop.on_fallback.append(self._on_fallback)
        self.recorder = Recorder()
        self.active = False
        self.gripper_open = True
        self.pending: Demonstration | None = None
        self.replay = Playback([])
        self.kept = 0
        position, quaternion = robot.fk_pose(np.asarray(q_start, dtype=float))
        self.tong = (np.asarray(position), np.asarray(quaternion))
        self._tint: Rgb | None = None
        self._last: StepResult | None = None
        self.loop.set_target(*self.tong)

    # ------------------------------------------------------------------ loop thread
    def _on_step(self, result: StepResult) -> None:
        self.recorder.capture(
            time.monotonic(),
            result.q,
            result.position,
            result.quaternion_wxyz,
            gripper_open=self.gripper_open,
        )

    def _on_fallback(self, reason: str) -> None:
        """The loop could not hold 1 kHz and runs at 200 Hz: tell the user (owner thread)."""
        self.owner.post(lambda: self.notify("IK rate lowered", reason))

    # ------------------------------------------------------------------ user intents
    @owned
    def enable(self, on: bool) -> None:
        """Start or stop following the tong with the live IK loop."""
        if on and not self.active:
            self.loop.start()
        elif not on and self.active:
            self.loop.stop()
            self._restore_look()
        self.active = on
        self.refresh()

    def _restore_look(self) -> None:
        """Leaving teleop: the arm stays where the IK left it, in its own colours, and the
        tracking-error label goes."""
        if ROBOT_NODE in self.state:
            current = self.state[ROBOT_NODE].params
            self.state.put(robot_node(current["q"], float(current.get("gripper", 0.0))))
        self.state.remove(ERROR_LABEL)
        self._tint = None
        self._last = None

    @owned
    def set_tong(self, position: ArrayLike, quaternion_wxyz: ArrayLike) -> bool:
        """Move the tong; NaN or degenerate poses are ignored with a warning."""
        p = np.asarray(position, dtype=float)
        q = np.asarray(quaternion_wxyz, dtype=float)
        norm = float(np.linalg.norm(q)) if q.shape == (4,) else 0.0
        if p.shape != (3,) or not np.all(np.isfinite(p)) or not math.isfinite(norm) or norm < 1e-6:
            self.notify("Ignored", f"tong pose {p.tolist()} {q.tolist()} is not a valid pose")
            return False
        self.tong = (p, q / norm)
        return self.loop.set_target(p, q / norm)

    @owned
    def set_scene(self, scene: Scene | None) -> None:
        """Collide with the edited ``scene`` (an obstacle switched on or off) from the next IK
        step on, running or not; ``q``, tong, gripper, assist and recording carry on.

        An obstacle switched on around the arm is not avoided until the arm is out of it (see
        :mod:`arc_editor.teleop.solver`); the user is told so.
        """
        self.scene = scene
        contacts = self.solver.set_scene(scene)
        if contacts:
            self.notify(
                "Teleop: arm inside an obstacle",
                f"{describe_contacts(contacts)}. It is not avoided until the arm is out of it: "
                "move the tong out.",
            )

    @owned
    def set_gripper(self, open_: bool) -> None:
        self.gripper_open = bool(open_)

    @owned
    def set_assist(self, on: bool) -> None:
        self.solver.assist = bool(on)

    @owned
    def toggle_constraint(self, constraint_id: str) -> bool:
        if constraint_id not in self.constraints:
            raise ArcEditorError(f"no constraint {constraint_id!r} in this task")
        on = self.recorder.toggle(constraint_id)
        # the assist holds exactly the constraints annotated at this moment, as headless runs do
        self.solver.constraints = [
            constraint
            for cid, constraint in self.constraints.items()
            if cid in self.recorder.active
        ]
        return on

    @owned
    def record(self) -> None:
        if not self.active:
            raise ArcEditorError("turn Teleop on before recording")
        self.recorder.start(time.monotonic(), applied=set(self.recorder.active))
        self.pending = None

    @owned
    def stop(self) -> Demonstration:
        demo = self.recorder.stop(name=f"teleop_{self.kept + 1:02d}", scene=_scene_name(self.scene))
        self.pending = demo
        self.replay = Playback([demo])
        return demo

    @owned
    def start_replay(self) -> None:
        if self.pending is None:
            raise ArcEditorError("nothing recorded to replay")
        self.enable(False)
        self.replay.play()

    @owned
    def discard(self) -> None:
        self.pending = None
        self.replay = Playback([])

    @owned
    def keep(self) -> Path:
        """Save the recorded demonstration (atomically) and hand it to the session."""
        if self.pending is None:
            raise ArcEditorError("nothing recorded to keep")
        self.kept += 1
        path = save_demonstration(self.pending, self.demo_dir / f"{self.pending.name}.json")
        demo = self.pending
        self.discard()
        if self.on_kept is not None:
            self.on_kept(demo, path)
        return path

    # ------------------------------------------------------------------ scene state
    @owned
    def tick(self, dt: float) -> bool:
        if self.replay.playing:
            self.replay.advance(dt)
            config = self.replay.configuration()
            if config is not None:
                self.state.update(
                    ROBOT_NODE,
                    params={"q": config[0], "gripper": config[1], "tint": False},
                    color=(200, 200, 200),
                )
            return True
        return self.refresh()

    @owned
    def refresh(self) -> bool:
        """Show the latest IK result; returns whether anything changed."""
        result = self.loop.latest() if self.active else None
        tong_position, tong_quat = self.tong
        self.state.put(
            Node(
                TONG_NODE,
                "frame",
                position=tuple(tong_position),  # type: ignore[arg-type]
                quaternion_wxyz=tuple(tong_quat),  # type: ignore[arg-type]
                visible=self.active,
                params={"axes_length": 0.12, "axes_radius": 0.006},
            )
        )
        if result is None or result is self._last:
            return False
        self._last = result
        self._tint = tint_for(result.position_error, self._tint)
        gripper = GRIPPER_OPEN_M if self.gripper_open else 0.0
        self.state.update(
            ROBOT_NODE,
            params={"q": result.q, "gripper": gripper, "tint": True},
            color=self._tint,
        )
        label = f"{result.position_error * 1e3:.0f} mm" + (
            f" ({result.status})" if result.status != "ok" else ""
        )
        self.state.put(
            Node(
                ERROR_LABEL,
                "label",
                # above the hand, clear of the scene's own point labels ("start") there
                position=tuple(np.asarray(result.position) + LABEL_OFFSET),  # type: ignore[arg-type]
                color=self._tint,
                params={"text": label},
            )
        )
        return True

    def gui_state(self) -> dict[str, Any]:
        latest = self.loop.latest()
        return {
            "active": self.active,
            "assist": self.solver.assist,
            "gripper_open": self.gripper_open,
            "recording": self.recorder.recording,
            "recorded_frames": self.recorder.n_frames,
            "applied": sorted(self.recorder.active),
            "pending": self.pending.name if self.pending is not None else None,
            "error_mm": None if latest is None else latest.position_error * 1e3,
            "kept": self.kept,
        }

    @owned
    def close(self) -> None:
        if self.active:
            self.loop.stop()


def _scene_name(scene: Scene | None) -> str | None:
    return getattr(scene, "name", None)
