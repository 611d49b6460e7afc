"""The Teleop folder: tong gizmo, Gripper, Constraint assist, annotations, Record … Keep.

Widgets forward to :class:`~arc_editor.ui.teleop_controller.TeleopController`; the gizmo is the
virtual tong (thesis §3.3's instrumented tong): drag it and the Sawyer follows through the live
IK loop.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import viser

from arc_editor.ui.pending import PendingEvents
from arc_editor.ui.teleop_controller import TeleopController

TONG_GIZMO = "/teleop/gizmo"


class TeleopPanel:
    """Builds the Teleop folder and mirrors the controller's state into it."""

    def __init__(
        self,
        server: viser.ViserServer,
        teleop: TeleopController,
        action: Callable[[Callable[[Any], Any]], Callable[[Any], Any]],
        *,
        mirror: PendingEvents,
    ) -> None:
        self.server = server
        self.teleop = teleop
        self.mirror = mirror
        gui = server.gui
        with gui.add_folder("Teleop"):
            self.enabled = gui.add_checkbox("Teleop", False, hint="the robot follows the tong")
            self.enabled.on_update(action(lambda event: teleop.enable(event.target.value)))
            self.gripper = gui.add_checkbox("Gripper", True, hint="open (checked) or closed")
            self.gripper.on_update(action(lambda event: teleop.set_gripper(event.target.value)))
            self.assist = gui.add_checkbox(
                "Constraint assist", False, hint="IK keeps the task constraints"
            )
            self.assist.on_update(action(lambda event: teleop.set_assist(event.target.value)))
            self.annotations: dict[str, viser.GuiCheckboxHandle] = {}
            with gui.add_folder("Annotate while recording"):
                for cid, constraint in teleop.constraints.items():
                    # Spaces, not underscores: viser's narrow label column then wraps between
                    # words ("over / receptacle"), never inside one ("over_ / receptacle").
                    label = (constraint.name or cid).replace("_", " ")
                    box = gui.add_checkbox(label, False, hint=f"constraint {cid}")
                    box.on_update(action(lambda _, c=cid: teleop.toggle_constraint(c)))
                    self.annotations[cid] = box
            self.record = gui.add_button("Record", color="red", icon=viser.Icon.PLAYER_RECORD)
            self.record.on_click(action(lambda _: teleop.record()))
            self.stop = gui.add_button("Stop", icon=viser.Icon.PLAYER_STOP)
            self.stop.on_click(action(lambda _: teleop.stop()))
            self.replay = gui.add_button("Replay", icon=viser.Icon.PLAYER_PLAY)
            self.replay.on_click(action(lambda _: teleop.start_replay()))
            self.discard = gui.add_button("Discard", icon=viser.Icon.TRASH)
            self.discard.on_click(action(lambda _: teleop.discard()))
            self.keep = gui.add_button("Keep", color="green", icon=viser.Icon.DEVICE_FLOPPY)
            self.keep.on_click(action(lambda _: teleop.keep()))
            self.status = gui.add_markdown("")
        position, wxyz = teleop.tong
        self.gizmo = server.scene.add_transform_controls(
            TONG_GIZMO, scale=0.2, position=tuple(position), wxyz=tuple(wxyz), visible=False
        )
        self.gizmo.on_update(
            action(lambda event: teleop.set_tong(event.target.position, event.target.wxyz))
        )

    def sync(self) -> None:
        state = self.teleop.gui_state()
        self.gizmo.visible = state["active"]
        self.mirror.set(self.enabled, "value", state["active"])
        for cid, box in self.annotations.items():
            self.mirror.set(box, "value", cid in state["applied"])
        recording = state["recording"]
        self.record.disabled = recording or not state["active"]
        self.stop.disabled = not recording
        self.replay.disabled = self.discard.disabled = self.keep.disabled = state["pending"] is None
        error = "-" if state["error_mm"] is None else f"{state['error_mm']:.0f} mm"
        what = (
            f"recording, {state['recorded_frames']} frames"
            if recording
            else f"recorded **{state['pending']}**"
            if state["pending"]
            else "not recording"
        )
        self.status.content = f"tracking error {error} · {what} · kept {state['kept']}"
