"""The Preview folder's logic: the path the robot animates, and the plans that replace it.

The preview plays the model's reconstruction, or a planned path: a plan made here
(IPD-Relaxation as a job, :mod:`arc_editor.planning.plan_job`) or a trajectory file written by
``arc-editor plan``. Like every controller it runs on the editor's owner thread
(:mod:`arc_editor.ui.owner`). A newer **Plan** cancels the running one; a model change
(:meth:`PreviewController.model_changed`) cancels a running plan, since it plans constraints that
are gone, and returns the preview to the new reconstruction, marking a shown plan *stale*.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from concurrent.futures import Future
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from arc_editor.demos.model import Demonstration
from arc_editor.errors import ArcEditorError, TrajectoryFileError
from arc_editor.lfd.editing import SkillEditor
from arc_editor.lfd.joint_path import JointPath
from arc_editor.planning.plan_job import PlanOutcome, PlanRunner, check_settings, run_plan
from arc_editor.planning.trajectory import Trajectory, load_trajectory
from arc_editor.ui.owner import Owner, owned
from arc_editor.ui.plan_preview import (
    PLAN_NODE,
    PREVIEW_RATE_HZ,
    PlanSummary,
    Shown,
    info_number,
    path_demonstration,
    plan_path_node,
)
from arc_editor.ui.playback import Playback
from arc_editor.ui.scene_nodes import ROBOT_NODE
from arc_editor.ui.skill_nodes import PATH_NODE
from arc_editor.ui.state import SceneState


def reconstruction_demonstration(editor: SkillEditor) -> Demonstration | None:
    """The reconstructed path as a demonstration, so the playback machinery can animate it."""
    reconstruction = editor.reconstruction
    if reconstruction is None or reconstruction.path is None:
        return None
    return path_demonstration(
        reconstruction.path, editor.robot, name="preview", rate_hz=PREVIEW_RATE_HZ
    )


class PreviewController:
    """Preview playback, plans and trajectory files of one skill editor."""

    def __init__(
        self,
        editor: Callable[[], SkillEditor],
        state: SceneState,
        owner: Owner,
        *,
        notify: Callable[[str, str], None],
        publish: Callable[[], None],
    ) -> None:
        self.editor = editor
        """The skill editor (a getter: it may be replaced)."""
        self.state = state
        self.owner = owner
        self.notify = notify
        self._publish = publish
        self.playback = Playback([])
        self.summary = PlanSummary()
        self.planner = PlanRunner()
        self._shown: Shown | None = None
        self._plan_futures: dict[int, Future[bool]] = {}
        self.reload()

    @property
    def showing_plan(self) -> bool:
        return self._shown is not None

    def model_changed(self) -> None:
        """A new model is on screen: a running plan plans what is gone, a shown one is stale."""
        if self.planner.cancel("the skill changed while planning") is not None:
            self.summary.running = False
            self.summary.message = "plan dropped: the skill changed while planning"
            self.notify("Plan dropped", "the skill changed while planning; plan again")
            for future in self._plan_futures.values():
                if not future.done():
                    future.set_result(False)
            self._plan_futures.clear()
        self.reload()

    def pending(self) -> list[Future[bool]]:
        return list(self._plan_futures.values())

    def reload(self) -> None:
        """Preview the model's reconstruction; a planned path shown until now becomes stale."""
        demo = reconstruction_demonstration(self.editor())
        self.playback = Playback([demo] if demo is not None else [])
        if self._shown is not None:
            self._shown = None
            self.state.remove(PLAN_NODE)
            self.summary.stale = True

    @owned
    def play(self) -> None:
        self.playback.play()
        self._show()

    @owned
    def pause(self) -> None:
        self.playback.pause()
        self._publish()

    @owned
    def seek(self, frame: int) -> None:
        self.playback.seek(frame)
        self._show()

    @owned
    def tick(self, dt: float) -> bool:
        was = self.playback.playing
        moved = self.playback.advance(dt)
        if moved or was != self.playback.playing:
            self._show()
        return moved

    def _show(self) -> None:
        config = self.playback.configuration()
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
        editor = self.editor()
        previous = self.planner.running
        request = self.planner.begin(
            editor.model, editor.robot, editor.scene, method, sampling, seed
        )
        if previous is not None:
            stale = self._plan_futures.pop(previous.generation, None)
            if stale is not None and not stale.done():
                stale.set_result(False)
        self._plan_futures[request.generation] = future
        self.summary.running = True
        self.summary.progress = 0.0
        self.summary.message = f"planning ({request.label})…"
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
        self.summary.progress = offset + share * done / max(total, 1)
        self.summary.message = f"planning ({running.label}): {stage} {done}/{total}"
        self._publish()

    def _plan_done(self, outcome: PlanOutcome | None, error: BaseException | None) -> None:
        if outcome is None:  # run_plan itself never raises; if it did, say so
            self.summary.running = False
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
            self.summary = PlanSummary(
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
        self._show_planned(result.path, "plan", "plan")
        self.summary = PlanSummary(
            progress=1.0,
            source="plan",
            success=True,
            time_s=took,
            a2f=a2f,
            states=result.path.states,
            **settings,
        )
        self._show()  # the robot at the plan's first state, with the step slider
        self.notify(
            "Planned",
            f"{request.label}: {result.path.states} states in {took:.2f} s, A2F {100 * a2f:.1f} %",
        )
        return True

    def _show_planned(self, path: JointPath, source: str, name: str) -> None:
        """Make a planned path the preview and draw it."""
        demo = path_demonstration(path, self.editor().robot, name=name)
        self.playback = Playback([demo])
        self._shown = Shown(demo, path, source)
        self.state.put(plan_path_node(demo.positions, path.compliant))
        if PATH_NODE in self.state:
            self.state.update(PATH_NODE, visible=False)

    @owned
    def open_trajectory(self, path: str | Path) -> None:
        """Preview a trajectory file (``arc-editor plan -o``); a bad file raises
        :class:`TrajectoryFileError` naming the file and field, and changes nothing."""
        trajectory: Trajectory = load_trajectory(path)
        planned = trajectory.path
        robot = self.editor().robot
        if planned.dof != robot.dof:
            raise TrajectoryFileError(
                path, "q", f"{robot.dof} joint angles per state, not {planned.dof}"
            )
        if planned.states < 2:
            raise TrajectoryFileError(path, "q", "at least 2 states (a path to preview)")
        outside = np.flatnonzero(~robot.joint_limits.contains(planned.q, tolerance=1e-6))
        if len(outside):
            raise TrajectoryFileError(
                path, f"q[{outside[0]}]", "joint angles within the Sawyer's limits"
            )
        info = trajectory.info
        seed = info_number(info, "seed", math.nan)
        self._show_planned(planned, "file", Path(path).name)
        self.summary = PlanSummary(
            progress=1.0,
            source="file",
            success=True,
            time_s=info_number(info, "planning_time_s", 0.0),
            a2f=info_number(info, "a2f", planned.compliance),
            method=str(info.get("method", "")),
            sampling=str(info.get("sampling", "")),
            seed=int(seed) if math.isfinite(seed) else None,
            states=planned.states,
            file=str(path),
        )
        self._show()

    @owned
    def load_trajectory_file(self, path: str | Path) -> bool:
        """:meth:`open_trajectory` for the GUI: a bad file is a notification, not an error."""
        try:
            self.open_trajectory(path)
        except ArcEditorError as exc:
            self.notify("Trajectory not loaded", str(exc))
            return False
        states = self.summary.states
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
        self.reload()
        if PATH_NODE in self.state:  # the reconstructed path is the preview again
            self.state.update(PATH_NODE, visible=True)
        self._publish()
        return True

    def gui_state(self) -> dict[str, Any]:
        """The ``preview`` and ``plan`` parts of the skill GUI state."""
        reconstruction = self.editor().reconstruction
        return {
            "preview": {
                "frame": self.playback.frame,
                "frames": self.playback.n_frames,
                "playing": self.playback.playing,
                "source": self._shown.source if self._shown is not None else "reconstruction",
                "compliance": (
                    self._shown.path.compliance
                    if self._shown is not None
                    else reconstruction.compliance
                    if reconstruction
                    else 0.0
                ),
            },
            "plan": asdict(self.summary),
        }
