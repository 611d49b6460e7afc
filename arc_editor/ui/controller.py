"""The editor's controller: owns the scene state and turns user intents into core calls.

The viser GUI (:mod:`arc_editor.ui.app`) and headless scripts/tests call the same methods; nothing
here imports viser. Every method runs on the editor's one owner thread (:mod:`arc_editor.ui.owner`),
the only thread that touches the scene state and the skill and teleop controllers; after each call
the scene state describes what the browser must show.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from concurrent.futures import Future
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from arc_editor.demos.demo_set import DemoEntry, DemoSet, trained_by
from arc_editor.demos.io import load_demonstration
from arc_editor.demos.model import Demonstration
from arc_editor.errors import ArcEditorError
from arc_editor.robot import Sawyer
from arc_editor.scene import Scene
from arc_editor.ui.owner import Owner, owned
from arc_editor.ui.playback import Playback
from arc_editor.ui.scene_nodes import (
    ROBOT_NODE,
    demo_path_name,
    demo_path_node,
    robot_node,
    scene_nodes,
)
from arc_editor.ui.state import SceneState

if TYPE_CHECKING:
    from arc_editor.constraints import ConstraintSet
    from arc_editor.lfd.editing import SkillEditor
    from arc_editor.ui.skill_controller import SkillController
    from arc_editor.ui.skill_learning import Build, SkillLearning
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
        demo_origin: str = "imported",
    ) -> None:
        self.robot = robot
        self.scene = scene
        listed = DemoSet.of(
            demos,
            origin=demo_origin,
            trained=trained_by(skill_editor.model.demos) if skill_editor is not None else None,
        )
        if skill_editor is not None and not len(skill_editor.demos):
            skill_editor.demos = listed
        self._viewer_demos = listed
        """The list when there is no skill (nothing trains; only kept recordings join it)."""
        self._skill_editor = skill_editor
        self.playback = Playback(self.demo_list().demos)
        self.state = SceneState()
        self.owner = Owner()
        self._hidden_paths: set[str] = set()
        self._shown_list: DemoSet | None = None
        for node in scene_nodes(scene):
            self.state.put(node)
        self._sync_demos()
        start = self.playback.configuration()
        q, gripper = start if start is not None else (np.zeros(7), 0.0)
        self.state.put(robot_node(q, gripper))
        self._publish_playback()
        self.notifications: list[tuple[str, str]] = []
        self.notify_hooks: list[Callable[[str, str], None]] = []
        self.skill_hooks: list[Callable[[], None]] = []
        """Called on the owner thread once a skill learnt in the background is installed (the
        app builds the Skill and Plan tabs' widgets there)."""
        self.skill: SkillController | None = None
        self.learning: SkillLearning | None = None
        """The skill being learnt in the background, if :meth:`learn_skill` started one."""
        if skill_editor is not None:
            self._install_skill(skill_editor, session_path)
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

    def _install_skill(self, editor: SkillEditor, session_path: str | Path | None) -> None:
        from arc_editor.ui.skill_controller import SkillController

        self.skill = SkillController(
            editor,
            self.state,
            self.owner,
            session_path=session_path,
            notify=self.notify,
            list_changed=self._sync_demos,
        )

    @owned
    def learn_skill(
        self,
        build: Build,
        *,
        what: str,
        session_path: str | Path | None = None,
        installed: Callable[[SkillController], None] | None = None,
        start: bool = True,
    ) -> SkillLearning:
        """Learn the skill in the background (:mod:`arc_editor.ui.skill_learning`); its future
        resolves to ``True`` once it is installed. ``start=False``: only say that it will be
        (the app builds the "learning…" tabs), and start it with ``.start()`` once serving."""
        if self.skill is not None or self.learning is not None:
            raise ArcEditorError("the editor has a skill already, or is learning one")
        from arc_editor.ui.skill_learning import SkillLearning

        def attach(editor: SkillEditor) -> SkillController | None:
            if self.skill is not None:  # never installed over a skill
                return None
            self.attach_skill(editor, session_path)
            return self.skill

        self.learning = SkillLearning(
            self.owner,
            self.state,
            build,
            attach=attach,
            notify=self.notify,
            what=what,
            installed=installed,
        )
        if start:
            self.learning.start()
        return self.learning

    def attach_skill(self, editor: SkillEditor, session_path: str | Path | None = None) -> None:
        """Install a skill learnt after start-up (owner thread): the listed demonstrations keep
        their order and keys (recordings kept meanwhile stay listed, out of training), the
        editor checks collisions in the scene as it is now, and :attr:`skill_hooks` run."""
        if self.skill is not None:
            raise ArcEditorError("the editor has a skill already")
        editor.scene = self.scene  # an obstacle toggled while it was learnt
        if not len(editor.demos):
            editor.demos = self._viewer_demos.with_training_from(trained_by(editor.model.demos))
        self._skill_editor = editor
        self._install_skill(editor, session_path)
        self._sync_demos()
        for hook in list(self.skill_hooks):
            hook()

    def _kept(self, demo: Demonstration, path: Path) -> None:
        """A kept teleoperated demonstration joins the list (owner thread); with a skill it is
        ticked into training, which relearns (both undoable)."""
        demo.metadata["file"] = str(path)
        self.notify("Kept", f"{demo.name}: {demo.n_frames} frames saved to {Path(path).resolve()}")
        if self.skill is not None:
            self.skill.keep_demo(demo, Path(path))  # the skill's refresh redraws the list
            return
        key = self._viewer_demos.next_key()
        self._viewer_demos = self._viewer_demos.with_added(
            DemoEntry(key, demo, demo.name, False, "recorded", Path(path))
        )
        self._sync_demos()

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
    def demo_list(self) -> DemoSet:
        """The session's demonstrations as listed (the skill editor's, else the viewer's)."""
        editor = self._skill_editor
        return editor.listed_demos if editor is not None else self._viewer_demos

    @property
    def demos(self) -> list[Demonstration]:
        return self.demo_list().demos

    def demo_names(self) -> list[str]:
        return [entry.name for entry in self.demo_list()]

    def _key(self, index: int) -> str:
        listed = self.demo_list()
        if not 0 <= index < len(listed):
            raise IndexError(f"no demonstration {index + 1}; there are {len(listed)}")
        return listed.entries[index].key

    def _sync_demos(self) -> None:
        """Tool paths, playback and the list's GUI state follow the list (after any change to it
        or to a relearn in flight; owner thread)."""
        listed = self.demo_list()
        self._publish_demos(listed)
        if listed is self._shown_list:  # lists are values: a change is a new object
            return
        playing = self.playback.demo
        self._shown_list = listed
        self.state.remove("/demos")
        for index, entry in enumerate(listed):
            node = demo_path_node(entry.demo, index, name=entry.name)
            self.state.put(node)
            if entry.key in self._hidden_paths:
                self.state.update(node.name, visible=False)
        demos = listed.demos
        self.playback.demos = demos
        if playing is not None and any(d is playing for d in demos):
            self.playback.index = next(i for i, d in enumerate(demos) if d is playing)
        elif demos:
            self.playback.select(min(self.playback.index, len(demos) - 1))
        else:
            self.playback.index, self.playback.frame, self.playback.playing = 0, 0, False
        self._publish_playback()

    def _publish_demos(self, listed: DemoSet) -> None:
        """The list as the Scene tab shows it, one source for the skill editor and the viewer."""
        editor = self._skill_editor
        self.state.set_gui(
            demos={
                "rows": [
                    {
                        "key": entry.key,
                        "name": entry.name,
                        "frames": entry.frames,
                        "in_training": entry.in_training and editor is not None,
                        "origin": entry.origin,
                    }
                    for entry in listed
                ],
                "trains": editor is not None,
                "pending": editor is not None and editor.pending_demos is not None,
            }
        )

    @owned
    def set_demo_visible(self, index: int, visible: bool) -> None:
        """Show or hide the end-effector path of demonstration ``index``."""
        key = self._key(index)
        if visible:
            self._hidden_paths.discard(key)
        else:
            self._hidden_paths.add(key)
        name = demo_path_name(index, self.demo_list().entries[index].name)
        self.state.update(name, visible=bool(visible))

    def demo_path_visible(self, index: int) -> bool:
        return self._key(index) not in self._hidden_paths

    def _skill_or_refuse(self, what: str) -> SkillController:
        if self.skill is None:
            raise ArcEditorError(f"{what} needs a skill (open the editor with constraints)")
        return self.skill

    @owned
    def set_demo_training(self, index: int, in_training: bool) -> Future[bool]:
        """Tick demonstration ``index`` in or out of training (a relearn; undoable)."""
        future = self._skill_or_refuse("training").set_demo_training(self._key(index), in_training)
        return future

    @owned
    def add_demo_file(self, path: str | Path) -> Future[bool]:
        """List the demonstration in ``path`` and, with a skill, tick it into training (a
        relearn; both steps undoable, see :meth:`SkillController.keep_demo`). A file that does
        not load, or is listed already, changes nothing: a notification names the file and
        what is expected. The future resolves to ``True`` once it is listed (and learnt from)."""
        file = Path(path)
        listed = next(
            (i for i, e in enumerate(self.demo_list()) if e.file and _same_file(e.file, file)),
            None,
        )
        refused: Future[bool] = Future()
        refused.set_result(False)
        if listed is not None:
            self.notify(
                "Add file refused",
                f"{file}: already listed as demonstration {listed + 1} "
                f"({self.demo_list().entries[listed].name}); nothing changed",
            )
            return refused
        try:
            demo = load_demonstration(file, self.robot)
        except ArcEditorError as exc:
            self.notify(
                "Add file failed",
                f"{exc} — nothing changed; expected a Sawyer demonstration file: arc-editor "
                "JSON (as generate-demos and Teleop write it) or a cairo-lfd recording",
            )
            return refused
        self.notify("Added", f"{demo.name}: {demo.n_frames} frames from {file.resolve()}")
        if self.skill is not None:
            return self.skill.keep_demo(demo, file, origin="imported")
        key = self._viewer_demos.next_key()
        self._viewer_demos = self._viewer_demos.with_added(
            DemoEntry(key, demo, demo.name, False, "imported", file)
        )
        self._sync_demos()
        done: Future[bool] = Future()
        done.set_result(True)
        return done

    @owned
    def rename_demo(self, index: int, name: str) -> None:
        self._skill_or_refuse("renaming a demonstration").rename_demo(self._key(index), name)

    @owned
    def remove_demo(self, index: int) -> Future[bool]:
        """Take demonstration ``index`` off the list; its file is never deleted."""
        future = self._skill_or_refuse("removing a demonstration").remove_demo(self._key(index))
        return future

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
        listed = self.demo_list()
        name = (
            listed.entries[self.playback.index].name
            if demo is not None and self.playback.index < len(listed)
            else None
        )
        self.state.set_gui(
            playback={
                "demo": name,
                "frame": self.playback.frame,
                "frames": self.playback.n_frames,
                "playing": self.playback.playing,
                "speed": self.playback.speed,
                "time_s": float(demo.times[self.playback.frame] - demo.times[0])
                if demo is not None and demo.n_frames
                else 0.0,
            }
        )


def _same_file(a: Path, b: Path) -> bool:
    try:
        return a.resolve() == b.resolve()
    except OSError:
        return False
