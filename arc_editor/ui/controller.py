"""The editor's controller: owns the scene state and turns user intents into core calls.

The viser GUI (:mod:`arc_editor.ui.app`) and headless scripts/tests call the same methods; nothing
here imports viser. Every method runs on the editor's one owner thread (:mod:`arc_editor.ui.owner`),
the only thread that touches the scene state and the skill and teleop controllers; after each call
the scene state describes what the browser must show.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from arc_editor.demos.model import Demonstration
from arc_editor.robot import Sawyer
from arc_editor.scene import Scene
from arc_editor.ui.owner import Owner, owned
from arc_editor.ui.playback import Playback
from arc_editor.ui.scene_nodes import ROBOT_NODE, demo_path_node, robot_node, scene_nodes
from arc_editor.ui.state import SceneState

if TYPE_CHECKING:
    from arc_editor.constraints import ConstraintSet
    from arc_editor.lfd.editing import SkillEditor
    from arc_editor.ui.skill_controller import SkillController
    from arc_editor.ui.teleop_controller import TeleopController


class EditorController:
    """State of one editing session shared by every browser tab."""

    def __init__(
        self,
        robot: Sawyer,
        scene: Scene,
        demos: Sequence[Demonstration],
        *,
        skill_editor: SkillEditor | None = None,
        session_path: str | Path | None = None,
        teleop_constraints: ConstraintSet | None = None,
        demo_dir: str | Path | None = None,
    ) -> None:
        self.robot = robot
        self.scene = scene
        self.demos = list(demos)
        self.playback = Playback(self.demos)
        self.state = SceneState()
        self.owner = Owner()
        for node in scene_nodes(scene):
            self.state.put(node)
        for index, demo in enumerate(self.demos):
            self.state.put(demo_path_node(demo, index))
        start = self.playback.configuration()
        q, gripper = start if start is not None else (np.zeros(7), 0.0)
        self.state.put(robot_node(q, gripper))
        self._publish_playback()
        self.notifications: list[tuple[str, str]] = []
        self.notify_hooks: list[Callable[[str, str], None]] = []
        self.skill: SkillController | None = None
        if skill_editor is not None:
            from arc_editor.ui.skill_controller import SkillController

            self.skill = SkillController(
                skill_editor, self.state, self.owner, session_path=session_path, notify=self.notify
            )
        self.teleop: TeleopController | None = None
        if teleop_constraints is not None:
            from arc_editor.ui.teleop_controller import TeleopController

            self.teleop = TeleopController(
                robot,
                scene,
                self.state,
                self.owner,
                teleop_constraints,
                demo_dir=demo_dir or Path.cwd() / "arc-editor-demos",
                q_start=q,
                on_kept=self._kept,
                notify=self.notify,
            )

    def _kept(self, demo: Demonstration, path: Path) -> None:
        """A kept teleoperated demonstration joins the session's demonstrations (owner thread)."""
        demo.metadata["file"] = str(path)
        self.demos.append(demo)
        self.state.put(demo_path_node(demo, len(self.demos) - 1))
        self.notify("Kept", f"{demo.name}: {demo.n_frames} frames saved to {Path(path).resolve()}")
        if self.skill is not None:  # CC-LfD learns again with the new demonstration
            self.skill.relearn(list(self.demos))

    def close(self) -> None:
        """Stop the teleop loop and the owner thread (queued commands finish first); again is
        a no-op."""
        if self.owner.stopped:
            return
        if self.teleop is not None:
            self.owner.call(self.teleop.close)
        self.owner.stop()

    def notify(self, title: str, body: str) -> None:
        """Tell the user something (every open tab, through the app's hooks; owner thread)."""
        self.notifications.append((title, body))
        for hook in list(self.notify_hooks):
            hook(title, body)

    # -- demonstrations -------------------------------------------------------------------
    def demo_names(self) -> list[str]:
        return [demo.name for demo in self.demos]

    @owned
    def set_demo_visible(self, index: int, visible: bool) -> None:
        """Show or hide the end-effector path of demonstration ``index``."""
        name = demo_path_node(self.demos[index], index).name
        self.state.update(name, visible=bool(visible))

    # -- scene ----------------------------------------------------------------------------
    @owned
    def set_obstacle_enabled(self, name: str, enabled: bool) -> None:
        """Enable/disable an obstacle (drawn and used for collision checks only when enabled)."""
        self.scene = self.scene.with_obstacle_enabled(name, enabled)
        if self.skill is not None:  # plans and rebuilds check collisions in this scene too
            self.skill.editor.scene = self.scene
        if self.teleop is not None:  # and the live IK avoids what is drawn (~2 ms rebuild)
            self.teleop.set_scene(self.scene)
        for node in scene_nodes(self.scene):
            if node.name.startswith("/scene/obstacles/"):
                self.state.put(node)

    # -- playback -------------------------------------------------------------------------
    @owned
    def select_demo(self, index: int) -> None:
        self.playback.select(index)
        self._show_frame()

    @owned
    def play(self) -> None:
        self.playback.play()
        self._publish_playback()

    @owned
    def pause(self) -> None:
        self.playback.pause()
        self._publish_playback()

    @owned
    def seek(self, frame: int) -> None:
        self.playback.seek(frame)
        self._show_frame()

    @owned
    def set_speed(self, speed: float) -> None:
        self.playback.speed = float(np.clip(speed, 0.1, 10.0))
        self._publish_playback()

    @owned
    def tick(self, dt: float) -> bool:
        """Advance playback (and the skill preview) by ``dt`` seconds; True if the robot moved."""
        was_playing = self.playback.playing
        moved = self.playback.advance(dt)
        if moved or was_playing != self.playback.playing:
            self._show_frame()
        if self.skill is not None:
            moved = self.skill.preview.tick(dt) or moved
        if self.teleop is not None:
            moved = self.teleop.tick(dt) or moved
        return moved

    def _show_frame(self) -> None:
        config = self.playback.configuration()
        if config is not None:
            q, gripper = config
            self.state.update(ROBOT_NODE, params={"q": q, "gripper": gripper})
        self._publish_playback()

    def _publish_playback(self) -> None:
        demo = self.playback.demo
        self.state.set_gui(
            playback={
                "demo": demo.name if demo is not None else None,
                "frame": self.playback.frame,
                "frames": self.playback.n_frames,
                "playing": self.playback.playing,
                "speed": self.playback.speed,
                "time_s": float(demo.times[self.playback.frame] - demo.times[0])
                if demo is not None and demo.n_frames
                else 0.0,
            }
        )
