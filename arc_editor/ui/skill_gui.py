"""The skill-editing GUI: folders Keyframes, Constraints, Preview and Session.

Widgets only forward events to :class:`~arc_editor.ui.skill_controller.SkillController` and mirror
its GUI state back (viser's GUI is shared, so every tab sees the same widgets). Labels are stable:
tests and docs use them.
"""

from __future__ import annotations

from collections.abc import Callable
from contextlib import nullcontext
from pathlib import Path
from typing import Any

import numpy as np
import viser

from arc_editor.constraints.registry import TEMPLATES
from arc_editor.planning.omega import METHOD_LABELS, METHODS
from arc_editor.ui.pending import PendingEvents
from arc_editor.ui.skill_controller import SkillController
from arc_editor.ui.skill_nodes import framing
from arc_editor.workspace_paths import confine

GIZMO_NODE = "/gizmo"
NO_SELECTION = "(none)"
NO_SUGGESTION = "(press Suggest)"
STATE_TAGS = {"ok": "", "violating": " (violating)", "skipped": " (skipped)", "culled": " (culled)"}
"""How the Keyframe dropdown marks a ghost's state (see :attr:`Ghost.state`)."""
HINT = "Click a ghost or choose a keyframe; shift-click a ghost to extend From–To."
METHOD_CHOICES = {
    METHOD_LABELS[method]: method for method in sorted(METHODS, key=lambda m: m != "oo")
}
"""Method dropdown label → IPD-Relaxation intersection-point method (thesis §4.2), the default
Omega Optimisation first: OO, KF (one keyframe sample as it is), KF+resample, CO."""
SAMPLINGS = ("biased", "uniform")
NO_PLAN = "*No plan yet: **Plan** finds a constraint-compliant path through the skill.*"


class SkillPanels:
    """Builds the four folders and keeps them in step with the controller."""

    def __init__(
        self,
        server: viser.ViserServer,
        skill: SkillController,
        action: Callable[[Callable[[Any], Any]], Callable[[Any], Any]],
        *,
        workspace: Path,
        mirror: PendingEvents,
        skill_tab: Any = None,
        plan_tab: Any = None,
    ) -> None:
        self.server = server
        self.skill = skill
        self.action = action
        self.workspace = workspace
        self.mirror = mirror
        self._editing_built: str | None = None
        self._param_handles: dict[str, Any] = {}
        self._gizmo: viser.TransformControlsHandle | None = None
        gui = server.gui

        with skill_tab or nullcontext(), gui.add_folder("Keyframes"):
            self.keyframe = gui.add_dropdown("Keyframe", [NO_SELECTION])
            self.keyframe.on_update(action(self._on_keyframe))
            self.keyframe_info = gui.add_markdown(HINT)
            self.range_from = gui.add_number("From", 0, step=1)
            self.range_to = gui.add_number("To", 0, step=1)
            self.frame_button = gui.add_button(
                "Frame selection",
                icon=viser.Icon.FOCUS_CENTERED,
                hint="turn your camera to the selected keyframe (or the whole skill)",
            )
            self.frame_button.on_click(action(self._frame_selection))

        with skill_tab or nullcontext(), gui.add_folder("Constraints"):
            self.template = gui.add_dropdown("Template", sorted(TEMPLATES))
            self.add_button = gui.add_button("Add constraint", icon=viser.Icon.PLUS)
            self.add_button.on_click(action(lambda _: skill.add_constraint(self.template.value)))
            self.constraint = gui.add_dropdown("Constraint", [NO_SELECTION])
            self.constraint.on_update(action(self._on_constraint))
            self.params_folder = gui.add_folder("Parameters")
            self.apply_button = gui.add_button("Apply to keyframes")
            self.apply_button.on_click(action(lambda _: self._apply(add=True)))
            self.remove_button = gui.add_button("Remove from keyframes")
            self.remove_button.on_click(action(lambda _: self._apply(add=False)))
            self.fit_button = gui.add_button("Fit to labels", icon=viser.Icon.ADJUSTMENTS)
            self.fit_button.on_click(action(lambda _: skill.fit_to_labels()))
            self.suggest_button = gui.add_button(
                "Suggest",
                icon=viser.Icon.BULB,
                hint="find constraints that hold over the demonstrations in training",
            )
            self.suggest_button.on_click(action(lambda _: skill.suggest()))
            self.suggestion = gui.add_dropdown("Suggestion", [NO_SUGGESTION])
            self.apply_suggestion_button = gui.add_button(
                "Apply suggestion",
                icon=viser.Icon.CHECK,
                disabled=True,
                hint="add it (or update the constraint it matches) on the keyframes it covers",
            )
            self.apply_suggestion_button.on_click(action(lambda _: self._apply_suggestion()))
            self.delete_button = gui.add_button("Delete constraint", color="red")
            self.delete_button.on_click(action(self._delete))
            self.send_button = gui.add_button("Send to Robot", color="green", icon=viser.Icon.ROBOT)
            self.send_button.on_click(action(lambda _: skill.send_to_robot()))
            self.progress = gui.add_progress_bar(0.0, visible=False, animated=True)
            self.rebuild_info = gui.add_markdown("")

        with plan_tab or nullcontext(), gui.add_folder("Preview"):
            self.preview_button = gui.add_button("Preview", icon=viser.Icon.PLAYER_PLAY)
            self.preview_button.on_click(action(lambda _: self._toggle_preview()))
            self.preview_slider = gui.add_slider("Path step", min=0, max=1, step=1, initial_value=0)
            self.preview_slider.on_update(
                action(lambda event: skill.preview.seek(int(event.target.value)))
            )
            self.preview_info = gui.add_markdown("")
            self.method = gui.add_dropdown(
                "Method", list(METHOD_CHOICES), initial_value="OO", hint="intersection-point method"
            )
            self.sampling = gui.add_dropdown(
                "Sampling", list(SAMPLINGS), initial_value="biased", hint="segment sampling"
            )
            self.plan_button = gui.add_button("Plan", icon=viser.Icon.ROUTE)
            self.plan_button.on_click(action(lambda _: self._plan()))
            self.plan_progress = gui.add_progress_bar(0.0, visible=False, animated=True)
            self.plan_info = gui.add_markdown(NO_PLAN)
            self.clear_plan_button = gui.add_button(
                "Clear plan", icon=viser.Icon.X, disabled=True, hint="preview the reconstruction"
            )
            self.clear_plan_button.on_click(action(lambda _: skill.preview.clear_plan()))

        with skill_tab or nullcontext(), gui.add_folder("Session"):
            self.undo_button = gui.add_button("Undo", icon=viser.Icon.ARROW_BACK_UP)
            self.undo_button.on_click(action(lambda _: skill.undo()))
            self.redo_button = gui.add_button("Redo", icon=viser.Icon.ARROW_FORWARD_UP)
            self.redo_button.on_click(action(lambda _: skill.redo()))
            default = str(skill.session_path) if skill.session_path else "session.json"
            self.session_file = gui.add_text("Session file", default)
            self.save_button = gui.add_button("Save", icon=viser.Icon.DEVICE_FLOPPY)
            self.save_button.on_click(action(self._save))
            self.load_button = gui.add_button("Load", icon=viser.Icon.FOLDER_OPEN)
            self.load_button.on_click(action(self._load))
            self.session_info = gui.add_markdown("")

    # ------------------------------------------------------------------ events
    def _on_keyframe(self, event: Any) -> None:
        value = event.target.value
        self.skill.select_keyframe(None if value == NO_SELECTION else int(value.split(" ")[0]))
        if self.skill.selected is not None:
            self.range_from.value = self.skill.selected
            self.range_to.value = self.skill.selected

    def _on_constraint(self, event: Any) -> None:
        value = event.target.value
        self.skill.edit_constraint(None if value == NO_SELECTION else value)

    def _apply(self, *, add: bool) -> None:
        constraint_id = self.skill.editing
        if constraint_id is None:
            raise ValueError("choose a constraint first")
        first, last = int(self.range_from.value), int(self.range_to.value)
        if add:
            self.skill.apply_constraint(constraint_id, first, last)
        else:
            self.skill.remove_constraint(constraint_id, first, last)

    def _apply_suggestion(self) -> None:
        """Apply the chosen suggestion, by its number (its label may have changed since)."""
        number = str(self.suggestion.value).split(" ")[0]
        if not (number.startswith("s") and number[1:].isdecimal()):
            raise ValueError("choose a suggestion first (press Suggest)")
        self.skill.apply_suggestion(int(number[1:]) - 1)

    def _delete(self, _: Any) -> None:
        if self.skill.editing is None:
            raise ValueError("choose a constraint first")
        self.skill.delete_constraint(self.skill.editing)

    def _frame_selection(self, event: Any) -> None:
        """Frame the selected ghost (else the whole skill) in the clicking tab's camera, seen
        from where that camera looks now."""
        client = getattr(event, "client", None)
        if client is None:
            return
        camera = client.camera
        points = self.skill.framed_points(selected_only=True)
        position, look_at = framing(
            points,
            np.asarray(camera.position) - np.asarray(camera.look_at),
            camera.fov,
            minimum_radius=0.25 if self.skill.selected is not None else 0.15,
        )
        camera.position = tuple(position)  # viser moves look_at along with the position,
        camera.look_at = tuple(look_at)  # so the point looked at is set last

    def _session_file(self) -> Path:
        """The typed session file, confined to the workspace (anything outside is refused)."""
        return confine(str(self.session_file.value), self.workspace)

    def _save(self, event: Any) -> None:
        path = self.skill.save(self._session_file())
        target = getattr(event, "client", None) or self.server
        target.add_notification(title="Saved", body=str(path.resolve()), auto_close_seconds=4.0)

    def _load(self, event: Any) -> None:
        path = self._session_file()
        self.skill.load(path)
        target = getattr(event, "client", None) or self.server
        target.add_notification(title="Loaded", body=str(path), auto_close_seconds=4.0)

    def _plan(self) -> None:
        self.skill.preview.plan(METHOD_CHOICES[self.method.value], self.sampling.value)

    def _toggle_preview(self) -> None:
        if self.skill.preview.playback.playing:
            self.skill.preview.pause()
        else:
            self.skill.preview.play()

    def pick(self, instance: int, *, extend: bool = False) -> None:
        """A click on ghost number ``instance``; with shift, extend the From–To range to it."""
        keyframes = self.skill.drawn_keyframes()
        if not 0 <= instance < len(keyframes):
            return
        clicked = keyframes[instance]
        if extend and self.skill.selected is not None:
            first, last = sorted((self.skill.selected, clicked))
            self.range_from.value, self.range_to.value = first, last
            return
        self.skill.select_keyframe(clicked)
        self.range_from.value = self.range_to.value = clicked

    # ------------------------------------------------------------------ parameters
    def _build_params(self) -> None:
        for handle in self._param_handles.values():
            handle.remove()
        self._param_handles.clear()
        if self._gizmo is not None:
            self._gizmo.remove()
            self._gizmo = None
        constraint_id = self.skill.editing
        self._editing_built = constraint_id
        if constraint_id is None:
            return
        constraint = self.skill.editor.draft.constraints[constraint_id]
        with self.params_folder:
            for slider in constraint.sliders():
                handle = self.server.gui.add_slider(
                    f"{slider.label} ({slider.unit})" if slider.unit else slider.label,
                    min=slider.min,
                    max=slider.max,
                    step=slider.step,
                    initial_value=float(np.clip(slider.value, slider.min, slider.max)),
                )
                handle.on_update(self.action(self._slider_callback(constraint_id, slider.param)))
                self._param_handles[slider.param] = handle
            for param, options in constraint.choices().items():
                handle = self.server.gui.add_dropdown(
                    param, list(options), initial_value=str(constraint.params()[param])
                )
                handle.on_update(
                    self.action(
                        lambda event, p=param: self.skill.set_choice(
                            constraint_id, p, event.target.value
                        )
                    )
                )
                self._param_handles[param] = handle
        position, wxyz = constraint.gizmo_pose_near(self._anchor())
        self._gizmo = self.server.scene.add_transform_controls(
            f"{GIZMO_NODE}/{constraint_id}",
            scale=0.25,
            position=tuple(position),
            wxyz=tuple(wxyz),
        )
        self._gizmo.on_update(self.action(self._gizmo_callback(constraint_id)))

    def _slider_callback(self, constraint_id: str, param: str) -> Callable[[Any], None]:
        def callback(event: Any) -> None:
            # the clamped value used comes back to the slider with the next mirror (sync)
            self.skill.set_slider(constraint_id, param, float(event.target.value))

        return callback

    def _gizmo_callback(self, constraint_id: str) -> Callable[[Any], None]:
        def callback(event: Any) -> None:
            self.skill.move_constraint(constraint_id, event.target.position, event.target.wxyz)

        return callback

    # ------------------------------------------------------------------ mirror state
    def sync(self) -> None:
        """Mirror the controller's GUI state into the widgets.

        Runs on the owner thread (:meth:`EditorApp.render`); viser's ``on_update`` echoes of
        the values set here carry no client and are ignored by the handlers.
        """
        state = self.skill.gui_state()
        if True:
            table = {g.keyframe: g for g in self.skill.ghost_table()}
            options = [NO_SELECTION] + [
                f"{k} {table[k].kind}{STATE_TAGS[table[k].state]}" for k in state["keyframes"]
            ]
            if tuple(self.keyframe.options) != tuple(options):
                self.keyframe.options = options
            chosen = next(
                (o for o in options[1:] if o.split(" ")[0] == str(state["selected"])), NO_SELECTION
            )
            self.mirror.set(self.keyframe, "value", chosen)
            self.keyframe_info.content = state["selected_info"] or HINT
            constraint_options = [NO_SELECTION, *state["constraints"]]
            if tuple(self.constraint.options) != tuple(constraint_options):
                self.constraint.options = constraint_options
            editing = state["editing"] or NO_SELECTION
            self.mirror.set(self.constraint, "value", editing)
            if state["editing"] != self._editing_built:
                self._build_params()
            elif state["editing"] is not None:
                self._update_params(state["editing"])
            self._sync_suggestions(state["suggestions"])
            rebuild = state["rebuild"]
            self.progress.visible = rebuild["running"]
            self.progress.value = 100.0 * rebuild["progress"]
            problem = f" — **{rebuild['error']}**" if rebuild["error"] else ""
            dirty = " · unsent edits" if state["dirty"] else ""
            took = self.skill.editor.status.duration_s
            timing = f" in {took:.2f} s" if rebuild["message"].startswith("rebuilt") else ""
            certified = state["certification"]["message"]
            certified = f"\n\n{certified}" if certified else ""
            self.rebuild_info.content = f"{rebuild['message']}{timing}{problem}{dirty}{certified}"
            preview = state["preview"]
            self.preview_slider.max = max(preview["frames"] - 1, 1)
            self.mirror.set(
                self.preview_slider, "value", min(preview["frame"], self.preview_slider.max)
            )
            self.preview_button.label = "Pause" if preview["playing"] else "Preview"
            source = "planned path" if preview["source"] != "reconstruction" else "path"
            skipped = state["skipped"]
            left_out = (
                f", **{len(skipped)} keyframe{'s' if len(skipped) > 1 else ''} skipped** "
                f"({', '.join(map(str, skipped))}: no valid sample)"
                if skipped and source == "path"
                else ""
            )
            self.preview_info.content = (
                f"{source} compliance {preview['compliance']:.0%}, {preview['frames']} steps"
                f"{left_out}"
                if state["path"]["success"] or source != "path"
                else f"**no path** — {state['path']['reason']}"
            )
            plan = state["plan"]
            self.plan_progress.visible = plan["running"]
            self.plan_progress.value = 100.0 * plan["progress"]
            self.plan_button.disabled = plan["running"]
            self.clear_plan_button.disabled = preview["source"] == "reconstruction"
            self.plan_info.content = plan_text(plan)
            self.undo_button.disabled = not state["can_undo"]
            self.redo_button.disabled = not state["can_redo"]
            red = len(state["red"]) - len(state["skipped"])
            self.session_info.content = (
                f"{len(state['keyframes'])} keyframes, {red} violating, "
                f"{len(state['skipped'])} skipped"
            )

    def _sync_suggestions(self, suggestions: dict[str, Any]) -> None:
        """The offered suggestions, labelled against the draft now; the choice is kept by its
        number when a label changes (e.g. ``new`` → ``updates …`` once applied)."""
        labels = suggestions["labels"] or [NO_SUGGESTION]
        if tuple(self.suggestion.options) != tuple(labels):
            number = str(self.suggestion.value).split(" ")[0]
            self.suggestion.options = labels
            same = (o for o in labels if o.split(" ")[0] == number)
            self.suggestion.value = next(same, labels[0])
        self.suggest_button.disabled = suggestions["running"]
        self.apply_suggestion_button.disabled = not suggestions["labels"]

    def _update_params(self, constraint_id: str) -> None:
        constraint = self.skill.editor.draft.constraints.get(constraint_id)
        if constraint is None:
            return
        params = constraint.params()
        for param, handle in self._param_handles.items():
            value = params.get(param)
            if value is not None:
                self.mirror.set(handle, "value", value)
        if self._gizmo is not None and not self.mirror.busy(self._gizmo):
            position, wxyz = constraint.gizmo_pose_near(self._anchor())
            self._gizmo.position = tuple(position)
            self._gizmo.wxyz = tuple(wxyz)

    def _anchor(self) -> np.ndarray | None:
        """Where gizmos sit: the selected keyframe's ghost (else the first ghost)."""
        table = self.skill.ghost_table()
        chosen = next((g for g in table if g.keyframe == self.skill.selected), None)
        if chosen is None and table:
            chosen = table[0]
        return None if chosen is None else chosen.position


def plan_text(plan: dict[str, Any]) -> str:
    """The Plan summary line: the run in progress, else the last plan or trajectory file."""
    if plan["running"]:
        return plan["message"]
    if plan["success"] is None:
        return plan["message"] or NO_PLAN
    settings = ", ".join(
        part
        for part in (
            METHOD_LABELS.get(plan["method"], plan["method"].upper()),
            plan["sampling"],
            f"seed {plan['seed']}" if plan["seed"] is not None else "",
        )
        if part
    )
    origin = f"`{plan['file']}`" if plan["source"] == "file" else "plan"
    if plan["success"]:
        text = (
            f"**success** — {origin} ({settings}): {plan['states']} states, "
            f"{plan['time_s']:.2f} s, A2F {100 * plan['a2f']:.1f} %"
        )
    else:
        text = f"**failed** — plan ({settings}) after {plan['time_s']:.2f} s: {plan['reason']}"
    if plan["stale"]:
        text += " · *stale: the skill changed, the preview is its reconstruction again*"
    if plan["message"]:  # e.g. a later plan that was dropped
        text += f" · {plan['message']}"
    return text
