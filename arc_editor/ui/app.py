"""The viser application: GUI panels wired to the controller, and the render/playback loop.

Every GUI callback only *posts* one command to the editor's owner thread
(:mod:`arc_editor.ui.owner`) and returns; the owner runs the command, and once its queue is
drained it renders the scene state and mirrors the GUI state into the widgets. viser calls
``on_update`` for values the server sets too (with ``client=None``): those echoes of our own
mirroring are ignored, and every event a user caused is applied exactly once. viser's scene is
shared, so every open tab sees the same state.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Coroutine, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
import viser

from arc_editor import __version__
from arc_editor.ui.controller import EditorController
from arc_editor.ui.demo_gui import DemoPanels
from arc_editor.ui.guard import GuardedServer
from arc_editor.ui.pending import PendingEvents
from arc_editor.ui.render import Pick, ViserRenderer
from arc_editor.ui.server import CAMERA_LOOK_AT, CAMERA_POSITION, start_server

if TYPE_CHECKING:
    from arc_editor.ui.skill_gui import SkillPanels
    from arc_editor.ui.teleop_gui import TeleopPanel

FRAME_PERIOD_S = 1.0 / 30.0
HELP_SKILL = (
    "1. **Click a ghost** (a gripper) to see its keyframe, constraints and why it is coloured.  \n"
    "2. Under *Constraints*, add or pick one, drag its gizmo or sliders, **Apply to keyframes**, "
    "then **Send to Robot**.  \n"
    "3. *Preview* plays the path and **Plan** finds a constrained one; *Teleop* records a new "
    "demonstration with the tong."
)
"""The first-run hint: what to do first, in three lines."""
HELP_SCENE = (
    "1. *Demonstrations* lists each recorded tool path; choose one.  \n"
    "2. *Playback* plays it on the robot.  \n"
    "3. *Teleop* (when the task has constraints) records a new one with the tong."
)

LEARNING = "*Learning the skill…* Its ghosts, constraints and planning appear here once it is in."


def _first_camera(client: Any) -> bool:
    """Whether a connected tab's camera is still the first one (``CAMERA_POSITION``)."""
    try:
        return bool(np.allclose(client.camera.position, CAMERA_POSITION, atol=1e-3))
    except AssertionError:  # viser asserts until the page reports its camera: not moved yet
        return True


class EventValues(NamedTuple):
    """What a GUI event carried, read when it arrived (the widget may change before the owner
    runs the command). ``target`` is itself, so handlers read ``event.target.value``."""

    client: Any
    value: Any = None
    position: Any = None
    wxyz: Any = None

    @property
    def target(self) -> EventValues:
        return self

    @classmethod
    def of(cls, event: Any) -> EventValues:
        target = getattr(event, "target", None)
        return cls(
            getattr(event, "client", None),
            getattr(target, "value", None),
            getattr(target, "position", None),
            getattr(target, "wxyz", None),
        )


class EditorApp:
    """One running editor: a viser server, its GUI and the loop that animates playback."""

    def __init__(
        self,
        controller: EditorController,
        *,
        host: str = "127.0.0.1",
        port: int = 8080,
        allow_origins: Sequence[str] = (),
        token: str | None = None,
        workspace: Path | None = None,
        guarded: GuardedServer | None = None,
    ) -> None:
        """``guarded``: a server :func:`start_server` started already (``serve`` prints its URL
        before loading anything); else one is started on ``host``/``port`` here."""
        self.controller = controller
        self.workspace = (Path.cwd() if workspace is None else Path(workspace)).resolve()
        if guarded is None:
            guarded = start_server(host, port, allow_origins=allow_origins, token=token)
        self.guarded = guarded
        self.server = self.guarded.server
        self.renderer = ViserRenderer(self.server, controller.robot)
        self._stop = threading.Event()
        self._tick_pending = threading.Event()
        self.owner = controller.owner
        self._rendered_revision = -1
        self.pending = PendingEvents()
        self.panels: SkillPanels | None = None
        self._build_gui()
        self.teleop_panel: TeleopPanel | None = None
        if controller.teleop is not None:
            from arc_editor.ui.teleop_gui import TeleopPanel

            with self.tabs["Teleop"]:
                self.teleop_panel = TeleopPanel(
                    self.server, controller.teleop, self._action, mirror=self.pending
                )
        controller.notify_hooks.append(self._broadcast_notification)
        controller.skill_hooks.append(self._skill_panels)
        self.owner.call(self._skill_panels)  # the skill now, or once it is learnt
        self.owner.after_commands.append(self.render)
        self.sync()
        self._thread = threading.Thread(target=self._loop, name="arc-editor-loop", daemon=True)
        self._thread.start()

    def _skill_panels(self) -> None:
        """Build the Skill and Plan tabs' widgets once there is a skill (owner thread: at
        start-up, or when the one learnt in the background is installed)."""
        skill = self.controller.skill
        if skill is None or self.panels is not None:
            return
        # imported here: the learning stack they need is not on the way to the first view
        from arc_editor.ui.skill_controller import HOLOGRAM_ROOT
        from arc_editor.ui.skill_gui import SkillPanels
        from arc_editor.ui.skill_nodes import GHOSTS_NODE, PICKER_NODE, framing

        for handle in self._learning_widgets:
            handle.remove()
        self._learning_widgets = []
        self.help.content = HELP_SKILL
        self.panels = SkillPanels(
            self.server,
            skill,
            self._action,
            workspace=self.workspace,
            mirror=self.pending,
            skill_tab=self.tabs["Skill"],
            plan_tab=self.tabs["Plan"],
        )
        self.renderer.pick_handlers[PICKER_NODE] = self._picked
        self.renderer.pick_handlers[GHOSTS_NODE] = self._picked
        self.renderer.pick_handlers[f"{HOLOGRAM_ROOT}/"] = self._picked_hologram
        # the first view shows the whole skill (for tabs opened from now on)
        position, look_at = framing(
            skill.framed_points(),
            np.subtract(CAMERA_POSITION, CAMERA_LOOK_AT),
            self.server.initial_camera.fov,
        )
        self.server.initial_camera.position = tuple(position)
        self.server.initial_camera.look_at = tuple(look_at)
        # A tab opened while the skill was learnt still has the first camera: frame it too
        # (one already turned by its user keeps its view).
        for client in self.server.get_clients().values():
            if _first_camera(client):
                client.camera.position = tuple(position)
                client.camera.look_at = tuple(look_at)
        self._rendered_revision = -1

    def _sync_learning(self) -> None:
        """Mirror a background learning's progress into the placeholder widgets."""
        learning = self.controller.state.gui.get("learning")
        if learning is None or not self._learning_widgets:
            return
        done, total = learning["done"], learning["total"]
        self.learning_bar.value = 100.0 * done / total if total else 0.0
        if learning["error"] is not None:
            self.learning_info.content = f"**Learning failed:** {learning['error']}"
            self.learning_bar.visible = False
        else:
            step = f" — {learning['stage']} {done}/{total}" if total else ""
            self.learning_info.content = f"*Learning the skill from {learning['what']}…*{step}"

    @property
    def url(self) -> str:
        return self.guarded.url

    def _picked(self, name: str, pick: Pick) -> None:
        """A click on a ghost (or its axes) in the 3D view (viser's thread): post it."""
        panels = self.panels
        if panels is None:
            return

        from arc_editor.ui.skill_nodes import bounding_sphere, ghost_under_ray

        def command() -> None:
            row = pick.instance
            if row is None:  # the ghost mesh itself: find the ghost under the ray
                sphere = bounding_sphere(self.renderer.gripper_mesh()[0])
                table = panels.skill.ghost_table()
                row = ghost_under_ray(table, pick.ray_origin, pick.ray_direction, sphere)
            if row is not None:
                panels.pick(row, extend=pick.extend)

        self.owner.post(self._safely(command, None))

    def _picked_hologram(self, name: str, pick: Pick) -> None:
        """A click on a constraint's hologram selects that constraint for editing."""
        from arc_editor.ui.skill_controller import HOLOGRAM_ROOT

        panels = self.panels
        constraint_id = name[len(HOLOGRAM_ROOT) + 1 :].split("/")[0]
        if panels is not None and constraint_id:
            self.owner.post(self._safely(lambda: panels.skill.edit_constraint(constraint_id), None))

    def _broadcast_notification(self, title: str, body: str) -> None:
        color = "red" if "fail" in title.lower() else "yellow"
        for client in self.server.get_clients().values():
            client.add_notification(title=title, body=body, color=color, auto_close_seconds=8.0)

    def sync(self) -> None:
        """Render now and wait for it (scripts and tests; the owner renders by itself)."""
        self.owner.call(self.render)

    def render(self) -> None:
        """Draw the scene state and mirror the GUI state into the widgets (owner thread).

        Setting a widget's value makes viser call its ``on_update`` with ``client=None``; the
        handlers ignore those, so mirroring never re-enters the controller.
        """
        controller = self.controller
        if controller.state.revision == self._rendered_revision:
            return  # nothing changed since the last render (e.g. an idle tick)
        self._rendered_revision = controller.state.revision
        self.renderer.sync(controller.state)
        self._sync_learning()
        if self.panels is not None:
            self.panels.sync()
        if self.teleop_panel is not None:
            self.teleop_panel.sync()
        self.demo_panels.sync()

    def _action(self, call: Callable[[Any], Any]) -> Callable[[Any], Coroutine[Any, Any, None]]:
        """Wrap a GUI callback: post it to the owner with the event's values, and return.

        Events without a client are viser echoing a value the server set: ignored. The handler
        is a coroutine on purpose: viser awaits those in its event loop in the order the
        messages came, where a plain function runs on a thread pool — two quick clicks could
        then post out of order, or both read the later value.
        """

        async def handler(event: Any) -> None:
            if getattr(event, "client", None) is None:
                return
            values = EventValues.of(event)
            widget = getattr(event, "target", None)
            self.pending.begin(widget)

            def command() -> None:
                try:
                    call(values)
                finally:
                    self.pending.end(widget)
                    self._rendered_revision = -1  # mirror this widget again, changed or not

            self.owner.post(self._safely(command, values.client))

        return handler

    def _safely(self, command: Callable[[], Any], client: Any) -> Callable[[], None]:
        """``command`` as the owner runs it: a failure becomes a notification, never a crash."""

        def run() -> None:
            try:
                command()
            except Exception as exc:  # a GUI event must never kill the editor
                if client is not None:
                    client.add_notification(
                        title="Action failed", body=str(exc), color="red", auto_close_seconds=8.0
                    )
                else:
                    self._broadcast_notification("Action failed", str(exc))

        return run

    def _build_gui(self) -> None:
        gui = self.server.gui
        ctl = self.controller
        gui.add_markdown(f"**ARC Editor** {__version__} — scene *{ctl.scene.name}*")
        with gui.add_folder("Help", expand_by_default=True):
            self.help = gui.add_markdown(HELP_SKILL if ctl.skill is not None else HELP_SCENE)
        # Modes: one tab each, in the order a person uses them; only what exists (or is being
        # learnt) gets a tab.
        modes: list[tuple[str, Any]] = []
        if ctl.skill is not None or ctl.learning is not None:
            modes += [("Skill", viser.Icon.VECTOR_BEZIER_2), ("Plan", viser.Icon.ROUTE)]
        if ctl.teleop is not None:
            modes.append(("Teleop", viser.Icon.HAND_GRAB))
        modes.append(("Scene", viser.Icon.BOX))
        group = gui.add_tab_group()
        self.tabs: dict[str, Any] = {name: group.add_tab(name, icon) for name, icon in modes}
        self._learning_widgets: list[Any] = []
        if ctl.skill is None and ctl.learning is not None:  # until the skill lands
            with self.tabs["Skill"]:
                self.learning_info = gui.add_markdown(LEARNING)
                self.learning_bar = gui.add_progress_bar(0.0, animated=True)
            with self.tabs["Plan"]:
                plan_info = gui.add_markdown(LEARNING)
            self._learning_widgets = [self.learning_info, self.learning_bar, plan_info]
        with self.tabs["Scene"]:
            self._build_scene_tab()

    def _build_scene_tab(self) -> None:
        """Scene (obstacle toggles), Demonstrations (tool paths) and Playback."""
        gui = self.server.gui
        ctl = self.controller
        with gui.add_folder("Scene"):
            for obstacle in ctl.scene.obstacles:
                box = gui.add_checkbox(obstacle.name, obstacle.enabled, hint="obstacle enabled")
                box.on_update(
                    self._action(
                        lambda event, name=obstacle.name: ctl.set_obstacle_enabled(
                            name, event.target.value
                        )
                    )
                )

        # The demonstration list and playback (see DemoPanels): a kept teleop recording appears
        # there, ticked into training when there is a skill.
        self.demo_panels = DemoPanels(
            self.server, ctl, self._action, mirror=self.pending, workspace=self.workspace
        )

    def _loop(self) -> None:
        """The frame clock: posts one tick at a time (never a backlog of them)."""
        last = time.perf_counter()
        while not self._stop.wait(FRAME_PERIOD_S):
            if self._tick_pending.is_set():
                continue
            now = time.perf_counter()
            dt, last = now - last, now
            self._tick_pending.set()
            self.owner.post(lambda dt=dt: self._tick(dt))

    def _tick(self, dt: float) -> None:
        self._tick_pending.clear()
        self.controller.tick(dt)

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)
        self.controller.close()
        self.server.stop()
