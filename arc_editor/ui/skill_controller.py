"""The skill-editing half of the editor: selection, constraint edits, rebuilds, preview, sessions.

Every GUI event of the Keyframes, Constraints, Preview and Session folders is one method here;
headless scripts and tests call the same methods. After each call the scene state holds the
ghosts, the selected keyframe's holograms, the preview path and the GUI's status.

**Plan** (IPD-Relaxation, thesis ch. 4) runs on the *model* skill in a daemon thread, one plan at
a time: a request while one runs is refused with a notification (a running plan cannot be
interrupted mid-segment, so superseding would only pile up threads). A successful plan becomes
the preview (same Preview button and Path step slider) and is drawn at ``/skill/plan`` blue
where its segment's constraints hold and red where not; the reconstructed path is hidden
meanwhile. A failed plan only notifies and leaves the preview as it was. If the model changes
while planning (a rebuild, a relearn, a loaded session) the result is dropped, since it belongs
to constraints that are gone; a model change after a plan was shown returns the preview to the
new reconstruction and marks the plan summary *stale*. A trajectory file written by
``arc-editor plan`` is previewed the same way (:meth:`SkillController.load_trajectory_file`).
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from concurrent.futures import Future
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from arc_editor.demos.model import Demonstration
from arc_editor.errors import ArcEditorError, InputFileError, LfdError, TrajectoryFileError
from arc_editor.fileio import atomic_write_json, read_versioned_json
from arc_editor.lfd.editing import Draft, SkillEditor
from arc_editor.lfd.skill import Skill
from arc_editor.lfd.skill_file import load_skill, save_skill
from arc_editor.planning.ipd import SAMPLINGS, IpdSettings, plan_ipd
from arc_editor.planning.omega import METHODS
from arc_editor.planning.skill_problem import skill_problem
from arc_editor.planning.trajectory import Trajectory, load_trajectory
from arc_editor.robot import Sawyer
from arc_editor.ui.holograms import hologram_nodes
from arc_editor.ui.plan_preview import (
    PLAN_NODE,
    PlanSummary,
    Shown,
    info_number,
    plan_path_node,
    planned_demonstration,
)
from arc_editor.ui.playback import Playback
from arc_editor.ui.scene_nodes import ROBOT_NODE
from arc_editor.ui.skill_nodes import (
    PATH_NODE,
    SELECTION_NODE,
    Ghost,
    ghost_nodes,
    ghosts,
    path_node,
)
from arc_editor.ui.state import SceneState

SESSION_SCHEMA = "arc-editor/session"
SESSION_VERSION = 1
HOLOGRAM_ROOT = "/holograms"
PREVIEW_RATE_HZ = 60.0


class SessionFileError(InputFileError):
    """A session file is malformed or from another schema version."""


def path_demonstration(editor: SkillEditor) -> Demonstration | None:
    """The reconstructed path as a demonstration, so the playback machinery can animate it."""
    reconstruction = editor.reconstruction
    if reconstruction is None or reconstruction.path is None:
        return None
    path = reconstruction.path
    n = len(path.q)
    return Demonstration(
        times=np.arange(n) / PREVIEW_RATE_HZ,
        q=path.q,
        positions=path.position,
        quaternions_wxyz=path.quaternion_wxyz,
        gripper=np.full(n, 0.03),
        applied=[frozenset()] * n,
        metadata={"name": "preview"},
    )


class SkillController:
    """Skill editing on top of a shared scene state (see :class:`EditorController`)."""

    def __init__(
        self,
        editor: SkillEditor,
        state: SceneState,
        lock: threading.RLock,
        *,
        session_path: str | Path | None = None,
        notify: Callable[[str, str], None] | None = None,
    ) -> None:
        self.editor = editor
        self.state = state
        self.lock = lock
        self.session_path = Path(session_path) if session_path else None
        self.notify = notify or (lambda title, body: None)
        self.selected: int | None = None
        self.editing: str | None = None
        self.preview = Playback([])
        self.warnings: list[str] = []
        self._table: list[Ghost] = []
        self.on_change: list[Callable[[], None]] = []
        self.plan_summary = PlanSummary()
        self._shown: Shown | None = None
        self._next_seed = 0
        editor.listeners.append(self._on_editor_event)
        self._reload_preview()
        self.refresh()

    # ------------------------------------------------------------------ events from the core
    def _on_editor_event(self, event: str) -> None:
        if event == "error":
            self.notify("Rebuild failed", self.editor.status.last_error)
        if event in ("model", "draft", "error"):
            if event == "model":
                self._reload_preview()
            self.refresh()
            if event in ("model", "draft"):
                self.autosave()
        else:
            self._publish()
        for callback in list(self.on_change):
            callback()

    # ------------------------------------------------------------------ keyframes
    def ghost_table(self) -> list[Ghost]:
        return list(self._table)

    def select_keyframe(self, index: int | None) -> None:
        with self.lock:
            if index is not None and index not in self.editor.keyframe_indices():
                raise LfdError(f"no keyframe {index}")
            self.selected = index
            self.refresh()

    def drawn_keyframes(self) -> list[int]:
        return [g.keyframe for g in self._table]

    # ------------------------------------------------------------------ constraints
    def add_constraint(self, template: str) -> str:
        with self.lock:
            constraint_id = self.editor.add_constraint(template, near=self.selected)
            self.editing = constraint_id
            self.refresh()
            return constraint_id

    def edit_constraint(self, constraint_id: str | None) -> None:
        """Choose the constraint whose hologram and sliders the Constraints folder shows."""
        with self.lock:
            if constraint_id is not None and constraint_id not in self.editor.draft.constraints:
                raise LfdError(f"no constraint {constraint_id!r}")
            self.editing = constraint_id
            self.refresh()

    def set_slider(self, constraint_id: str, param: str, value: float) -> float:
        """Set a numeric parameter (clamped into its slider range); returns the value used."""
        with self.lock:
            constraint = self.editor.draft.constraints[constraint_id]
            if not math.isfinite(float(value)):
                self._warn(f"ignored non-finite {param} = {value} for {constraint_id}")
                return float(constraint.params()[param])
            updated, used = constraint.with_slider(param, float(value))
            self.editor.replace_constraint(updated)
            return used

    def set_choice(self, constraint_id: str, param: str, value: str) -> None:
        with self.lock:
            constraint = self.editor.draft.constraints[constraint_id]
            self.editor.replace_constraint(constraint.with_params(**{param: value}))

    def move_constraint(
        self, constraint_id: str, position: ArrayLike, quaternion_wxyz: ArrayLike
    ) -> bool:
        """Apply a transform-gizmo pose; NaN or degenerate poses are ignored with a warning."""
        with self.lock:
            constraint = self.editor.draft.constraints[constraint_id]
            try:
                moved = constraint.with_gizmo_pose(position, quaternion_wxyz)
            except ArcEditorError as exc:
                self._warn(f"ignored gizmo pose for {constraint_id}: {exc}")
                return False
            self.editor.replace_constraint(moved)
            return True

    def apply_constraint(self, constraint_id: str, first: int, last: int | None = None) -> None:
        self.editor.apply_constraint(constraint_id, first, last)

    def remove_constraint(self, constraint_id: str, first: int, last: int | None = None) -> None:
        self.editor.remove_constraint(constraint_id, first, last)

    def delete_constraint(self, constraint_id: str) -> None:
        with self.lock:
            self.editor.delete_constraint(constraint_id)
            if self.editing == constraint_id:
                self.editing = None
                self.refresh()

    def _warn(self, message: str) -> None:
        self.warnings.append(message)
        self.notify("Ignored", message)

    # ------------------------------------------------------------------ rebuild, undo
    def send_to_robot(self) -> Future[bool]:
        return self.editor.send_to_robot()

    def undo(self) -> bool:
        return self.editor.undo()

    def redo(self) -> bool:
        return self.editor.redo()

    # ------------------------------------------------------------------ preview
    def _reload_preview(self) -> None:
        """Preview the model's reconstruction; a planned path shown until now becomes stale."""
        demo = path_demonstration(self.editor)
        self.preview = Playback([demo] if demo is not None else [])
        if self._shown is not None:
            self._shown = None
            self.state.remove(PLAN_NODE)
            self.plan_summary.stale = True

    def preview_play(self) -> None:
        with self.lock:
            self.preview.play()
            self._show_preview()

    def preview_pause(self) -> None:
        with self.lock:
            self.preview.pause()
            self._publish()

    def preview_seek(self, frame: int) -> None:
        with self.lock:
            self.preview.seek(frame)
            self._show_preview()

    def tick(self, dt: float) -> bool:
        with self.lock:
            was = self.preview.playing
            moved = self.preview.advance(dt)
            if moved or was != self.preview.playing:
                self._show_preview()
            return moved

    def _show_preview(self) -> None:
        config = self.preview.configuration()
        if config is not None and ROBOT_NODE in self.state:
            self.state.update(ROBOT_NODE, params={"q": config[0], "gripper": config[1]})
        self._publish()

    # ------------------------------------------------------------------ planning
    def plan(
        self, method: str = "oo", sampling: str = "biased", seed: int | None = None
    ) -> Future[bool]:
        """Plan through the model skill with IPD-Relaxation in a background thread.

        Returns at once; the future resolves to ``True`` when the plan became the preview and to
        ``False`` when it failed, was dropped (the model changed meanwhile) or was refused (a
        plan is already running, or bad settings) — the notification says which. ``seed=None``
        takes the session's next seed (0, 1, 2, …): the first plan is reproducible and planning
        again tries another one. Never raises.
        """
        future: Future[bool] = Future()
        problem = ""
        if method not in METHODS:
            problem = f"method must be one of {', '.join(METHODS)}, got {method!r}"
        elif sampling not in SAMPLINGS:
            problem = f"sampling must be one of {', '.join(SAMPLINGS)}, got {sampling!r}"
        with self.lock:
            if not problem and self.plan_summary.running:
                self.notify(
                    "Planning already running",
                    f"{self.plan_summary.message}; wait for it to finish before planning again",
                )
                future.set_result(False)
                return future
            if problem:
                self.notify("Planning refused", problem)
                future.set_result(False)
                return future
            if seed is None:
                seed = self._next_seed
                self._next_seed += 1
            self.plan_summary.running = True
            self.plan_summary.progress = 0.0
            self.plan_summary.message = f"planning ({method.upper()}, {sampling}, seed {seed})…"
            skill, robot, scene = self.editor.model, self.editor.robot, self.editor.scene
            self._publish()
        threading.Thread(
            target=self._plan_job,
            args=(skill, robot, scene, method, sampling, int(seed), future),
            name="arc-plan",
            daemon=True,  # a plan still running never holds up the server's exit
        ).start()
        self._changed()
        return future

    def _plan_job(
        self,
        skill: Skill,
        robot: Sawyer,
        scene: object | None,
        method: str,
        sampling: str,
        seed: int,
        future: Future[bool],
    ) -> None:
        label = f"{method.upper()}, {sampling}, seed {seed}"

        def progress(stage: str, done: int, total: int) -> None:
            # intersection points are quick next to the segment plans: 20 % / 80 % of the bar
            share, offset = (0.8, 0.2) if stage == "segments" else (0.2, 0.0)
            with self.lock:
                self.plan_summary.progress = offset + share * done / max(total, 1)
                self.plan_summary.message = f"planning ({label}): {stage} {done}/{total}"
                self._publish()
            self._changed()

        began = time.perf_counter()
        result = None
        error = ""
        try:
            problem = skill_problem(skill, robot, scene, name="the model skill")
            result = plan_ipd(
                problem, IpdSettings(method=method, sampling=sampling), seed=seed, progress=progress
            )
        except ArcEditorError as exc:
            error = str(exc)
        except Exception as exc:  # a planning bug must not kill the server, only this plan
            error = f"{type(exc).__name__}: {exc}"
        installed = False
        try:
            with self.lock:
                installed = self._finish_plan(
                    skill, result, error, method, sampling, seed, time.perf_counter() - began
                )
        except Exception as exc:
            with self.lock:
                self.plan_summary.running = False
                self._publish()
            self.notify("Planning failed", f"{type(exc).__name__}: {exc}")
        finally:
            future.set_result(installed)
            self._changed()

    def _finish_plan(
        self,
        skill: Skill,
        result: Any,
        error: str,
        method: str,
        sampling: str,
        seed: int,
        elapsed: float,
    ) -> bool:
        summary = self.plan_summary
        summary.running = False
        summary.progress = 1.0
        label = f"{method.upper()}, {sampling}, seed {seed}"
        if skill is not self.editor.model:
            summary.message = f"plan ({label}) dropped: the skill changed while planning"
            self._publish()
            self.notify("Plan dropped", f"{label}: the skill changed while planning; plan again")
            return False
        if not error and not result.success:
            error = result.reason or "no reason given"
        took = result.planning_time_s if result is not None else elapsed
        settings = {"method": method, "sampling": sampling, "seed": seed}
        if error:
            self.plan_summary = PlanSummary(
                progress=1.0, source="plan", success=False, reason=error, time_s=took, **settings
            )
            self._publish()
            self.notify("Planning failed", f"{label}: {error}")
            return False
        a2f = float(result.adherence_to_function)
        self._show_planned(result.q, result.state_holds, "plan", "plan")
        self.plan_summary = PlanSummary(
            progress=1.0,
            source="plan",
            success=True,
            time_s=took,
            a2f=a2f,
            states=len(result.q),
            **settings,
        )
        self._publish()
        self.notify(
            "Planned", f"{label}: {len(result.q)} states in {took:.2f} s, A2F {100 * a2f:.1f} %"
        )
        return True

    def _show_planned(self, q: ArrayLike, state_holds: ArrayLike, source: str, name: str) -> None:
        """Make a planned path the preview and draw it (caller holds the lock)."""
        demo = planned_demonstration(self.editor.robot, q, name=name)
        holds = np.asarray(state_holds, dtype=bool)
        self.preview = Playback([demo])
        self._shown = Shown(demo, holds, source)
        self.state.put(plan_path_node(demo.positions, holds))
        if PATH_NODE in self.state:
            self.state.update(PATH_NODE, visible=False)

    def open_trajectory(self, path: str | Path) -> None:
        """Preview a trajectory file (``arc-editor plan -o``); a bad file raises
        :class:`TrajectoryFileError` naming the file and field, and changes nothing."""
        trajectory: Trajectory = load_trajectory(path)
        robot = self.editor.robot
        dof = trajectory.q.shape[1]
        if dof != robot.dof:
            raise TrajectoryFileError(path, "q", f"{robot.dof} joint angles per state, not {dof}")
        if len(trajectory.q) < 2:
            raise TrajectoryFileError(path, "q", "at least 2 states (a path to preview)")
        outside = np.flatnonzero(~robot.joint_limits.contains(trajectory.q, tolerance=1e-6))
        if len(outside):
            raise TrajectoryFileError(
                path, f"q[{outside[0]}]", "joint angles within the Sawyer's limits"
            )
        info = trajectory.info
        holds = trajectory.state_holds
        seed = info_number(info, "seed", math.nan)
        with self.lock:
            self._show_planned(trajectory.q, holds, "file", Path(path).name)
            self.plan_summary = PlanSummary(
                progress=1.0,
                source="file",
                success=True,
                time_s=info_number(info, "planning_time_s", 0.0),
                a2f=info_number(info, "a2f", float(np.mean(holds))),
                method=str(info.get("method", "")),
                sampling=str(info.get("sampling", "")),
                seed=int(seed) if math.isfinite(seed) else None,
                states=len(trajectory.q),
                file=str(path),
            )
            self._publish()
        self._changed()

    def load_trajectory_file(self, path: str | Path) -> bool:
        """:meth:`open_trajectory` for the GUI: a bad file is a notification, not an error."""
        try:
            self.open_trajectory(path)
        except ArcEditorError as exc:
            self.notify("Trajectory not loaded", str(exc))
            return False
        self.notify("Trajectory loaded", f"{path}: {self.plan_summary.states} states")
        return True

    def clear_plan(self) -> bool:
        """Back to previewing the reconstruction: the planned path (or loaded trajectory) is
        removed from the scene and the preview; its summary stays. ``False`` if none is shown."""
        with self.lock:
            if self._shown is None:
                return False
            self._shown = None
            self.state.remove(PLAN_NODE)
            self._reload_preview()
            self.refresh()  # shows the reconstructed path again
        self._changed()
        return True

    def _changed(self) -> None:
        """Tell the GUI (every tab) that something changed outside a GUI callback."""
        for callback in list(self.on_change):
            callback()

    # ------------------------------------------------------------------ sessions
    def save(self, path: str | Path | None = None) -> Path:
        """Write the session (model skill files + draft) atomically; returns the session file.

        The file saved to becomes the autosave target: every later edit is written there too.
        """
        target = Path(path) if path else self.session_path
        if target is None:
            raise ArcEditorError("no session file: give a path to save to")
        with self.lock:
            skill_file = target.with_name(target.name.removesuffix(".json") + ".skill.json")
            save_skill(self.editor.model, skill_file)
            payload = {
                "schema": SESSION_SCHEMA,
                "version": SESSION_VERSION,
                "skill": skill_file.name,
                "draft": self.editor.draft.to_json(),
            }
            written = atomic_write_json(target, payload)
            self.session_path = target
            return written

    def load(self, path: str | Path) -> None:
        """Open a saved session; a bad file raises and leaves the current session untouched."""
        target = Path(path)
        payload = read_versioned_json(
            target,
            error=SessionFileError,
            schema=SESSION_SCHEMA,
            version=SESSION_VERSION,
            what="a session file",
        )
        try:
            skill = load_skill(target.with_name(str(payload["skill"])))
            draft = Draft.from_json(payload["draft"])
        except (KeyError, TypeError, ValueError) as exc:
            raise SessionFileError(target, "", f"is not a valid session ({exc})") from exc
        with self.lock:
            editor = self.editor
            # Autosaves from here on go to the loaded file, never over the previous session.
            self.session_path = target
            editor.model = skill
            editor.reconstruction = skill.reconstruct(editor.robot, scene=editor.scene)
            editor.load_draft(draft)
            self.selected = None
            self._reload_preview()
            self.refresh()

    def autosave(self) -> None:
        if self.session_path is None:
            return
        try:
            self.save(self.session_path)
        except (OSError, ArcEditorError) as exc:
            self.notify("Autosave failed", str(exc))

    # ------------------------------------------------------------------ scene state
    def refresh(self) -> None:
        """Recompute ghosts, holograms and the path from the editor into the scene state."""
        with self.lock:
            self._table = ghosts(self.editor)
            if self.selected is not None and self.selected not in self.drawn_keyframes():
                self.selected = None
            if SELECTION_NODE in self.state:
                self.state.remove(SELECTION_NODE)
            for node in ghost_nodes(self._table, self.selected):
                self.state.put(node)
            self.state.put(path_node(self.editor.reconstruction))
            if self._shown is not None:  # the planned path is the preview: one path at a time
                self.state.update(PATH_NODE, visible=False)
            self._refresh_holograms()
            self._publish()

    def _hologram_ids(self) -> list[str]:
        draft = self.editor.draft
        ids: list[str] = []
        if self.selected is not None:
            ids += sorted(
                draft.assignments.get(self.selected, frozenset()) & set(draft.constraints)
            )
        if (
            self.editing is not None
            and self.editing in draft.constraints
            and self.editing not in ids
        ):
            ids.append(self.editing)
        return ids

    def _refresh_holograms(self) -> None:
        self.state.remove(HOLOGRAM_ROOT)
        selected = next((g for g in self._table if g.keyframe == self.selected), None)
        tool = selected.position if selected is not None else None
        if tool is None and self._table:
            tool = self._table[0].position
        for constraint_id in self._hologram_ids():
            constraint = self.editor.draft.constraints[constraint_id]
            for node in hologram_nodes(
                constraint, prefix=f"{HOLOGRAM_ROOT}/{constraint_id}", tool_position=tool
            ):
                self.state.put(node)

    def gui_state(self) -> dict[str, Any]:
        editor = self.editor
        selected = next((g for g in self._table if g.keyframe == self.selected), None)
        status = editor.status
        return {
            "selected": self.selected,
            "selected_info": selected.describe() if selected is not None else "",
            "editing": self.editing,
            "constraints": list(editor.draft.constraints),
            "keyframes": self.drawn_keyframes(),
            "red": [g.keyframe for g in self._table if g.red],
            "dirty": editor.dirty,
            "can_undo": editor.can_undo,
            "can_redo": editor.can_redo,
            "rebuild": {
                "running": status.running,
                "progress": status.progress,
                "message": status.message,
                "error": status.last_error,
            },
            "preview": {
                "frame": self.preview.frame,
                "frames": self.preview.n_frames,
                "playing": self.preview.playing,
                "source": self._shown.source if self._shown is not None else "reconstruction",
                "compliance": (
                    float(np.mean(self._shown.state_holds))
                    if self._shown is not None
                    else editor.reconstruction.compliance
                    if editor.reconstruction
                    else 0.0
                ),
            },
            "plan": asdict(self.plan_summary),
        }

    def _publish(self) -> None:
        self.state.set_gui(skill=self.gui_state())
