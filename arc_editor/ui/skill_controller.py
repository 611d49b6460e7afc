"""The skill-editing half of the editor: selection, constraint edits, jobs, preview, sessions.

Every GUI event of the Keyframes, Constraints, Preview and Session folders is one method here;
headless scripts and tests call the same methods. All of them run on the editor's owner thread
(:mod:`arc_editor.ui.owner`: the ``@owned`` methods wait for it when called from elsewhere), which
alone touches the :class:`~arc_editor.lfd.editing.SkillEditor`, the selection, the preview and the
scene state. After each call the scene state holds the ghosts, the selected keyframe's holograms,
the preview path and the GUI's status.

Background work — Send to Robot (rebuild), relearn, Plan — runs as jobs on frozen inputs; their
outcomes come back as commands and are installed only when still current (generations in
:class:`~arc_editor.lfd.editing.SkillEditor` and :class:`~arc_editor.planning.plan_job.PlanRunner`).
A newer Plan cancels the running one; a model change cancels a running plan and marks a shown
plan *stale*. Sessions are saved and loaded as transactions (:mod:`arc_editor.lfd.session`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from concurrent.futures import Future
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from arc_editor.demos.model import Demonstration
from arc_editor.errors import ArcEditorError, LfdError, TrajectoryFileError
from arc_editor.lfd.editing import ModelJob, ModelOutcome, SkillEditor, run_model_job
from arc_editor.lfd.session import SessionWriter, load_session
from arc_editor.planning.plan_job import PlanOutcome, PlanRunner, check_settings, run_plan
from arc_editor.planning.trajectory import Trajectory, load_trajectory
from arc_editor.ui.holograms import hologram_nodes
from arc_editor.ui.owner import Owner, owned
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

HOLOGRAM_ROOT = "/holograms"
PREVIEW_RATE_HZ = 60.0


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
        owner: Owner,
        *,
        session_path: str | Path | None = None,
        notify: Callable[[str, str], None] | None = None,
    ) -> None:
        self.editor = editor
        self.state = state
        self.owner = owner
        self.session_path = Path(session_path) if session_path else None
        self.notify = notify or (lambda title, body: None)
        self.selected: int | None = None
        self.editing: str | None = None
        self.preview = Playback([])
        self.warnings: list[str] = []
        self._table: list[Ghost] = []
        self.plan_summary = PlanSummary()
        self.planner = PlanRunner()
        self._shown: Shown | None = None
        self._writer = SessionWriter()
        self._model_futures: dict[int, Future[bool]] = {}
        self._plan_futures: dict[int, Future[bool]] = {}
        self._reload_preview()
        self.refresh()

    # ------------------------------------------------------------------ after every change
    def _draft_changed(self) -> None:
        self.refresh()
        self.autosave()

    def _model_changed(self) -> None:
        """A new model is on screen: a running plan plans what is gone, a shown one is stale."""
        if self.planner.cancel("the skill changed while planning") is not None:
            self.plan_summary.running = False
            self.plan_summary.message = "plan dropped: the skill changed while planning"
            self.notify("Plan dropped", "the skill changed while planning; plan again")
        self._reload_preview()
        self._draft_changed()

    # ------------------------------------------------------------------ keyframes
    def ghost_table(self) -> list[Ghost]:
        return list(self._table)

    @owned
    def select_keyframe(self, index: int | None) -> None:
        if index is not None and index not in self.editor.keyframe_indices():
            raise LfdError(f"no keyframe {index}")
        self.selected = index
        self.refresh()

    def drawn_keyframes(self) -> list[int]:
        return [g.keyframe for g in self._table]

    # ------------------------------------------------------------------ constraints
    @owned
    def add_constraint(self, template: str) -> str:
        constraint_id = self.editor.add_constraint(template, near=self.selected)
        self.editing = constraint_id
        self._draft_changed()
        return constraint_id

    @owned
    def edit_constraint(self, constraint_id: str | None) -> None:
        """Choose the constraint whose hologram and sliders the Constraints folder shows."""
        if constraint_id is not None and constraint_id not in self.editor.draft.constraints:
            raise LfdError(f"no constraint {constraint_id!r}")
        self.editing = constraint_id
        self.refresh()

    @owned
    def set_slider(self, constraint_id: str, param: str, value: float) -> float:
        """Set a numeric parameter (clamped into its slider range); returns the value used."""
        constraint = self._constraint(constraint_id)
        if not math.isfinite(float(value)):
            self._warn(f"ignored non-finite {param} = {value} for {constraint_id}")
            return float(constraint.params()[param])
        updated, used = constraint.with_slider(param, float(value))
        self.editor.replace_constraint(updated)
        self._draft_changed()
        return used

    @owned
    def set_choice(self, constraint_id: str, param: str, value: str) -> None:
        constraint = self._constraint(constraint_id)
        self.editor.replace_constraint(constraint.with_params(**{param: value}))
        self._draft_changed()

    @owned
    def move_constraint(
        self, constraint_id: str, position: ArrayLike, quaternion_wxyz: ArrayLike
    ) -> bool:
        """Apply a transform-gizmo pose; NaN or degenerate poses are ignored with a warning."""
        constraint = self._constraint(constraint_id)
        try:
            moved = constraint.with_gizmo_pose(position, quaternion_wxyz)
        except ArcEditorError as exc:
            self._warn(f"ignored gizmo pose for {constraint_id}: {exc}")
            return False
        self.editor.replace_constraint(moved)
        self._draft_changed()
        return True

    @owned
    def apply_constraint(self, constraint_id: str, first: int, last: int | None = None) -> None:
        self.editor.apply_constraint(constraint_id, first, last)
        self._draft_changed()

    @owned
    def remove_constraint(self, constraint_id: str, first: int, last: int | None = None) -> None:
        self.editor.remove_constraint(constraint_id, first, last)
        self._draft_changed()

    @owned
    def delete_constraint(self, constraint_id: str) -> None:
        self.editor.delete_constraint(constraint_id)
        if self.editing == constraint_id:
            self.editing = None
        self._draft_changed()

    def _constraint(self, constraint_id: str) -> Any:
        constraint = self.editor.draft.constraints.get(constraint_id)
        if constraint is None:
            raise LfdError(f"no constraint {constraint_id!r}")
        return constraint

    def _warn(self, message: str) -> None:
        self.warnings.append(message)
        self.notify("Ignored", message)

    # ------------------------------------------------------------------ undo / redo
    @owned
    def undo(self) -> bool:
        return self._history(self.editor.undo)

    @owned
    def redo(self) -> bool:
        return self._history(self.editor.redo)

    def _history(self, step: Callable[[], bool]) -> bool:
        model = self.editor.model
        if not step():
            return False
        if self.editor.model is not model:  # a relearn undone or redone
            self._model_changed()
        else:
            self._draft_changed()
        return True

    # ------------------------------------------------------------------ model jobs
    @owned
    def send_to_robot(self) -> Future[bool]:
        """Rebuild the model from the draft in the background; newer sends supersede older ones.

        The future resolves to ``True`` when this rebuild's result was installed, ``False`` when
        it was superseded or failed (then ``editor.status.last_error`` says why).
        """
        return self._start(self.editor.begin_rebuild())

    @owned
    def relearn(self, demos: Sequence[Demonstration]) -> Future[bool]:
        """Learn the skill again from ``demos`` in the background (see :meth:`send_to_robot`)."""
        return self._start(self.editor.begin_relearn(demos))

    def _start(self, job: ModelJob) -> Future[bool]:
        future: Future[bool] = Future()
        for stale in self._model_futures.values():  # superseded: their results will drop
            if not stale.done():
                stale.set_result(False)
        self._model_futures = {job.generation: future}
        self._publish()

        def progress(stage: str, done: int, total: int) -> None:
            self.owner.post(lambda: self._job_progress(job, stage, done, total))

        self.owner.submit(lambda: run_model_job(job, progress), self._job_done)
        return future

    def _job_progress(self, job: ModelJob, stage: str, done: int, total: int) -> None:
        self.editor.progress(job, stage, done, total)
        self._publish()

    def _job_done(self, outcome: ModelOutcome | None, error: BaseException | None) -> None:
        if outcome is None:  # run_model_job itself never raises; if it did, say so
            self.notify("Rebuild failed", f"{type(error).__name__}: {error}")
            self.editor.status.running = False
            self._publish()
            return
        job = outcome.job
        verdict = self.editor.finish(outcome)
        try:
            self._show_verdict(outcome, verdict)
        finally:  # resolved after the scene state shows the outcome
            future = self._model_futures.pop(job.generation, None)
            if future is not None and not future.done():
                future.set_result(verdict == "installed")

    def _show_verdict(self, outcome: ModelOutcome, verdict: str) -> None:
        job = outcome.job
        what = "Relearn" if job.kind == "relearn" else "Rebuild"
        if verdict == "failed":
            self.notify(f"{what} failed", outcome.error)
            self.refresh()
        elif verdict == "edited":
            self.notify(
                "Relearn dropped",
                "the skill was edited while it relearnt, and your edit is kept; the new "
                "demonstration set is saved — relearn again to learn from it",
            )
            self.refresh()
        elif verdict == "installed":
            if job.kind == "relearn":
                self.notify("Relearnt", self.editor.status.message)
            self.selected = None if job.kind == "relearn" else self.selected
            self._model_changed()

    def wait_idle(self, timeout: float = 120.0) -> None:
        """Block until no rebuild, relearn or plan is running (scripts and tests)."""
        while True:
            futures = self.owner.call(
                lambda: [*self._model_futures.values(), *self._plan_futures.values()]
            )
            if not futures:
                return
            for future in futures:
                future.result(timeout)
            self.owner.drain(timeout)

    # ------------------------------------------------------------------ preview
    def _reload_preview(self) -> None:
        """Preview the model's reconstruction; a planned path shown until now becomes stale."""
        demo = path_demonstration(self.editor)
        self.preview = Playback([demo] if demo is not None else [])
        if self._shown is not None:
            self._shown = None
            self.state.remove(PLAN_NODE)
            self.plan_summary.stale = True

    @owned
    def preview_play(self) -> None:
        self.preview.play()
        self._show_preview()

    @owned
    def preview_pause(self) -> None:
        self.preview.pause()
        self._publish()

    @owned
    def preview_seek(self, frame: int) -> None:
        self.preview.seek(frame)
        self._show_preview()

    @owned
    def tick(self, dt: float) -> bool:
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
    @owned
    def plan(
        self, method: str = "oo", sampling: str = "biased", seed: int | None = None
    ) -> Future[bool]:
        """Plan through the model skill with IPD-Relaxation in the background.

        Returns at once; the future resolves to ``True`` when the plan became the preview and to
        ``False`` when it failed, was superseded by a newer plan, was dropped (the model changed
        meanwhile) or was refused (bad settings) — the notification says which. A running plan
        is cancelled by a newer one. Never raises.
        """
        future: Future[bool] = Future()
        problem = check_settings(method, sampling)
        if problem:
            self.notify("Planning refused", problem)
            future.set_result(False)
            return future
        editor = self.editor
        previous = self.planner.running
        request = self.planner.begin(
            editor.model, editor.robot, editor.scene, method, sampling, seed
        )
        if previous is not None:
            stale = self._plan_futures.pop(previous.generation, None)
            if stale is not None and not stale.done():
                stale.set_result(False)
        self._plan_futures[request.generation] = future
        self.plan_summary.running = True
        self.plan_summary.progress = 0.0
        self.plan_summary.message = f"planning ({request.label})…"
        self._publish()

        def progress(stage: str, done: int, total: int) -> None:
            self.owner.post(lambda: self._plan_progress(request.generation, stage, done, total))

        self.owner.submit(lambda: run_plan(request, progress), self._plan_done)
        return future

    def _plan_progress(self, generation: int, stage: str, done: int, total: int) -> None:
        running = self.planner.running
        if running is None or running.generation != generation:
            return
        # intersection points are quick next to the segment plans: 20 % / 80 % of the bar
        share, offset = (0.8, 0.2) if stage == "segments" else (0.2, 0.0)
        self.plan_summary.progress = offset + share * done / max(total, 1)
        self.plan_summary.message = f"planning ({running.label}): {stage} {done}/{total}"
        self._publish()

    def _plan_done(self, outcome: PlanOutcome | None, error: BaseException | None) -> None:
        if outcome is None:  # run_plan itself never raises; if it did, say so
            self.plan_summary.running = False
            self.notify("Planning failed", f"{type(error).__name__}: {error}")
            self._publish()
            return
        request = outcome.request
        future = self._plan_futures.pop(request.generation, None)
        installed = False
        if self.planner.finish(outcome):
            installed = self._show_outcome(outcome)
        if future is not None and not future.done():
            future.set_result(installed)

    def _show_outcome(self, outcome: PlanOutcome) -> bool:
        request, result = outcome.request, outcome.result
        settings = {"method": request.method, "sampling": request.sampling, "seed": request.seed}
        took = result.planning_time_s if result is not None else outcome.elapsed_s
        if outcome.error or result is None:
            self.plan_summary = PlanSummary(
                progress=1.0,
                source="plan",
                success=False,
                reason=outcome.error,
                time_s=took,
                **settings,
            )
            self._publish()
            self.notify("Planning failed", f"{request.label}: {outcome.error}")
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
        self._show_preview()  # the robot at the plan's first state, with the step slider
        self.notify(
            "Planned",
            f"{request.label}: {len(result.q)} states in {took:.2f} s, A2F {100 * a2f:.1f} %",
        )
        return True

    def _show_planned(self, q: ArrayLike, state_holds: ArrayLike, source: str, name: str) -> None:
        """Make a planned path the preview and draw it."""
        demo = planned_demonstration(self.editor.robot, q, name=name)
        holds = np.asarray(state_holds, dtype=bool)
        self.preview = Playback([demo])
        self._shown = Shown(demo, holds, source)
        self.state.put(plan_path_node(demo.positions, holds))
        if PATH_NODE in self.state:
            self.state.update(PATH_NODE, visible=False)

    @owned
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
        self._show_preview()

    @owned
    def load_trajectory_file(self, path: str | Path) -> bool:
        """:meth:`open_trajectory` for the GUI: a bad file is a notification, not an error."""
        try:
            self.open_trajectory(path)
        except ArcEditorError as exc:
            self.notify("Trajectory not loaded", str(exc))
            return False
        states = self.plan_summary.states
        self.notify("Trajectory loaded", f"{Path(path).resolve()}: {states} states")
        return True

    @owned
    def clear_plan(self) -> bool:
        """Back to previewing the reconstruction: the planned path (or loaded trajectory) is
        removed from the scene and the preview; its summary stays. ``False`` if none is shown."""
        if self._shown is None:
            return False
        self._shown = None
        self.state.remove(PLAN_NODE)
        self._reload_preview()
        self.refresh()  # shows the reconstructed path again
        return True

    # ------------------------------------------------------------------ sessions
    @owned
    def save(self, path: str | Path | None = None) -> Path:
        """Write the session (model + draft) atomically; returns the session file.

        The file saved to becomes the autosave target: every later edit is written there too.
        """
        target = Path(path) if path else self.session_path
        if target is None:
            raise ArcEditorError("no session file: give a path to save to")
        written = self._writer.save(target, self.editor.model, self.editor.draft)
        self.session_path = target
        return written

    @owned
    def load(self, path: str | Path) -> None:
        """Open a saved session: parsed and checked completely first, then model, draft, path
        and generation are swapped at once. A bad file raises and changes nothing."""
        loaded = load_session(path, self.editor.robot, self.editor.scene)
        self.editor.install(loaded.model, loaded.reconstruction, loaded.draft)
        for future in [*self._model_futures.values()]:  # superseded by the load
            if not future.done():
                future.set_result(False)
        self._model_futures.clear()
        # Autosaves from here on go to the loaded file, never over the previous session.
        self.session_path = loaded.path
        self.selected = None
        self.editing = None
        self._model_changed()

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
        self._table = ghosts(self.editor)
        if self.selected is not None and self.selected not in self.drawn_keyframes():
            self.selected = None
        if self.editing is not None and self.editing not in self.editor.draft.constraints:
            self.editing = None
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
            "session": str(self.session_path.resolve()) if self.session_path else None,
            "rebuild": {
                "running": status.running,
                "progress": status.progress,
                "message": status.message,
                "error": status.last_error,
                "relearn_pending": status.relearn_pending,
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
