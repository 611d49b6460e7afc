"""The Demonstrations and Playback folders: the session's demonstration list, managed.

One chooser picks *the* demonstration — the one Playback plays and the buttons act on — so
the panel never needs a row of widgets per demonstration (whose labels wrapped mid-word in
viser's narrow label column). A short table lists them all: number, name, frames, whether the
skill learns from it, where it came from. Ticking *In training*, renaming and removing are
commands on the controller; with a skill each is an undoable edit (a change to what trains
relearns in the background with a before/after summary). **Add file** lists a demonstration
file from the workspace and ticks it into training (the way a kept Teleop recording joins).
"""

from __future__ import annotations

from collections.abc import Callable, Coroutine
from pathlib import Path
from typing import Any

import viser

from arc_editor.ui.controller import EditorController
from arc_editor.ui.pending import PendingEvents
from arc_editor.workspace_paths import confine

LABEL_CHARS = 22
NO_DEMO = "(none)"
Action = Callable[[Callable[[Any], Any]], Callable[[Any], Coroutine[Any, Any, None]]]


def short_label(index: int, name: str) -> str:
    """GUI label of a demonstration: its number and a name short enough for the panel."""
    return f"{index + 1}: {short_name(name)}"


def short_name(name: str) -> str:
    return name if len(name) <= LABEL_CHARS else name[: LABEL_CHARS - 1] + "…"


def demo_table(rows: list[dict[str, Any]], *, trains: bool, pending: bool) -> str:
    """The list as a markdown table (names cut, never wrapped mid-word)."""
    if not rows:
        return "*No demonstrations yet: record one in Teleop, or open some with `--demos`.*"
    head = "| # | name | frames |" + (" trains |" if trains else "") + "\n"
    head += "|--:|:--|--:|" + (":-:|" if trains else "") + "\n"
    lines = []
    for index, row in enumerate(rows):
        mark = (" ✓ |" if row["in_training"] else " – |") if trains else ""
        lines.append(f"| {index + 1} | {short_name(row['name'])} | {row['frames']} |{mark}")
    note = "\n\n*Relearning with the ticks shown…*" if pending else ""
    return head + "\n".join(lines) + note


class DemoPanels:
    """Demonstrations (list, chooser, path, training, rename, remove) and Playback."""

    def __init__(
        self,
        server: viser.ViserServer,
        controller: EditorController,
        action: Action,
        *,
        mirror: PendingEvents,
        workspace: Path | None = None,
    ) -> None:
        self.server = server
        self.workspace = (workspace or Path.cwd()).resolve()
        """Where typed demonstration files must lie (:func:`confine`)."""
        self.controller = controller
        self.pending = mirror
        gui = server.gui
        ctl = controller
        managed = ctl.skill is not None
        self._labels: tuple[str, ...] | None = None
        self._named: tuple[int, str] | None = None
        """The (demonstration, name) last put in the Name box."""
        with gui.add_folder("Demonstrations"):
            self.table = gui.add_markdown("")
            self.chooser = gui.add_dropdown("Demo", [NO_DEMO], hint="the demonstration to act on")
            self.chooser.on_update(action(self._choose))
            self.show_path = gui.add_checkbox("Show path", True, hint="draw its tool path")
            self.show_path.on_update(
                action(lambda event: ctl.set_demo_visible(ctl.playback.index, event.target.value))
            )
            self.in_training: viser.GuiCheckboxHandle | None = None
            self.name: viser.GuiTextHandle | None = None
            if managed:
                self.in_training = gui.add_checkbox(
                    "In training", True, hint="learn the skill from it (relearns; Undo restores)"
                )
                self.in_training.on_update(
                    action(
                        lambda event: ctl.set_demo_training(
                            ctl.playback.index, bool(event.target.value)
                        )
                    )
                )
                self.name = gui.add_text("Name", "", hint="type a new name, then Rename")
                rename = gui.add_button("Rename", icon=viser.Icon.PENCIL)
                rename.on_click(action(lambda _: self._rename()))
                remove = gui.add_button(
                    "Remove from list",
                    icon=viser.Icon.TRASH,
                    color="red",
                    hint="the file stays on disk; Undo brings it back",
                )
                remove.on_click(action(lambda _: ctl.remove_demo(ctl.playback.index)))
                self._managed_widgets: list[Any] = [self.in_training, self.name, rename, remove]
            else:
                self._managed_widgets = []
            self.demo_file = gui.add_text(
                "Demo file", "", hint="a demonstration file in the workspace (.json or .json.gz)"
            )
            add = gui.add_button(
                "Add file",
                icon=viser.Icon.FILE_PLUS,
                hint="list it and learn from it too (relearns; Undo takes it back)"
                if managed
                else "list it",
            )
            add.on_click(action(lambda _: self._add_file()))
        with gui.add_folder("Playback"):
            self.play_button = gui.add_button("Play", icon=viser.Icon.PLAYER_PLAY)
            self.play_button.on_click(action(lambda _: self._toggle_play()))
            self.frame_slider = gui.add_slider(
                "Frame", min=0, max=max(ctl.playback.n_frames - 1, 1), step=1, initial_value=0
            )
            self.frame_slider.on_update(action(lambda event: ctl.seek(event.target.value)))
            self.speed_slider = gui.add_slider(
                "Speed", min=0.1, max=4.0, step=0.1, initial_value=1.0
            )
            self.speed_slider.on_update(action(lambda event: ctl.set_speed(event.target.value)))
            self.status = gui.add_markdown("")
        self.sync()

    # ------------------------------------------------------------------ events (owner thread)
    def _choose(self, event: Any) -> None:
        value = str(event.target.value)
        if value != NO_DEMO and self._labels and value in self._labels:
            self.controller.select_demo(self._labels.index(value))

    def _add_file(self) -> None:
        """The typed file, confined to the workspace, joins the list (and training)."""
        self.controller.add_demo_file(confine(str(self.demo_file.value), self.workspace))

    def _rename(self) -> None:
        if self.name is not None:
            self.controller.rename_demo(self.controller.playback.index, self.name.value)

    def _toggle_play(self) -> None:
        if self.controller.playback.playing:
            self.controller.pause()
        else:
            self.controller.play()

    # ------------------------------------------------------------------ mirroring
    def sync(self) -> None:
        """Mirror the list, the chosen demonstration and playback into the widgets."""
        ctl = self.controller
        listed = ctl.state.gui.get("demos", {"rows": [], "trains": False, "pending": False})
        rows = listed["rows"]
        self.table.content = demo_table(rows, trains=listed["trains"], pending=listed["pending"])
        labels = tuple(short_label(i, row["name"]) for i, row in enumerate(rows)) or (NO_DEMO,)
        if labels != self._labels:
            self._labels = labels
            self.chooser.options = labels
        chosen = ctl.playback.index if rows else None
        self.pending.set(self.chooser, "value", labels[chosen] if chosen is not None else NO_DEMO)
        for widget in (self.chooser, self.show_path, self.play_button, self.frame_slider):
            widget.disabled = not rows
        for widget in self._managed_widgets:
            widget.disabled = not rows
        if chosen is not None:
            self.pending.set(self.show_path, "value", ctl.demo_path_visible(chosen))
            if self.in_training is not None:
                self.pending.set(self.in_training, "value", bool(rows[chosen]["in_training"]))
            if self.name is not None and not self.pending.busy(self.name):
                self._offer_name(rows[chosen]["name"])
        playback = ctl.state.gui.get("playback", {})
        if playback:
            self.frame_slider.max = max(int(playback["frames"]) - 1, 1)
            self.pending.set(self.frame_slider, "value", int(playback["frame"]))
            self.play_button.label = "Pause" if playback["playing"] else "Play"
            self.play_button.icon = (
                viser.Icon.PLAYER_PAUSE if playback["playing"] else viser.Icon.PLAYER_PLAY
            )
            self.status.content = (
                f"**{playback['demo']}** — frame {playback['frame'] + 1}/"
                f"{playback['frames']}, t = {playback['time_s']:.2f} s"
                if playback["demo"] is not None
                else "*Nothing to play: no demonstrations yet.*"
            )

    def _offer_name(self, name: str) -> None:
        """Put the chosen demonstration's name in the Name box when the choice changed (not
        while the user may be typing a new one for the same demonstration)."""
        key = (self.controller.playback.index, name)
        if self._named != key:
            self._named = key
            assert self.name is not None
            self.name.value = name
