"""The skill editor's model jobs as the GUI runs them: Send to Robot (rebuild) and relearns.

A job is made by the :class:`~arc_editor.lfd.editing.SkillEditor` from frozen inputs, runs on
the owner's workers (:func:`~arc_editor.lfd.model_job.run_model_job`), reports progress to the
owner thread and ends with the editor's verdict on its outcome (installed, failed, superseded,
or dropped because the skill was edited meanwhile). Each job has a future that resolves to
``True`` only when its result was installed — after the scene state shows it; a newer job
resolves every older one's future to ``False`` at once (their results will be dropped).

Before a job's path is checked, its new model and waypoints go to ``rebuilt`` on the job's
worker, which may prepare what to show from them (pure) and return the command that shows it on
the owner thread: the ghosts can show the new model while the path follows with the outcome.
Progress reports are coalesced: while one is queued for the owner, newer ones only replace its
figures, so a fast job does not make the owner redraw the GUI once per keyframe.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from concurrent.futures import Future

from arc_editor.lfd.editing import SkillEditor
from arc_editor.lfd.model_job import ModelJob, ModelOutcome, run_model_job
from arc_editor.lfd.reconstruction import Reconstruction
from arc_editor.lfd.skill import Skill
from arc_editor.ui.owner import Owner


class ModelJobs:
    """Model jobs of one skill controller; every method on the owner thread."""

    def __init__(
        self,
        editor: Callable[[], SkillEditor],
        owner: Owner,
        *,
        publish: Callable[[], None],
        notify: Callable[[str, str], None],
        finished: Callable[[ModelOutcome, str], None],
        rebuilt: Callable[[ModelJob, Skill, Reconstruction], Callable[[], None] | None]
        | None = None,
    ) -> None:
        self._editor = editor
        self.owner = owner
        self.publish = publish
        self.notify = notify
        self.finished = finished
        """Shows a finished job's verdict (the scene state and notifications)."""
        self.rebuilt = rebuilt
        """Told a running job's new model and waypoints before its path is checked, on the job's
        worker (so it may only compute); the command it returns is posted to the owner, which
        must check there that the job is still current."""
        self._futures: dict[int, Future[bool]] = {}

    def start(self, job: ModelJob) -> Future[bool]:
        future: Future[bool] = Future()
        self.drop()
        self._futures[job.generation] = future
        self.publish()

        latest: dict[str, tuple[str, int, int]] = {}  # the report not yet shown
        lock = threading.Lock()  # guards ``latest`` only, never held while calling out

        def progress(stage: str, done: int, total: int) -> None:
            with lock:
                queued = "report" in latest
                latest["report"] = (stage, done, total)
            if not queued:
                self.owner.post(show_progress)

        def show_progress() -> None:
            with lock:
                report = latest.pop("report")
            self._progress(job, *report)

        rebuilt = self.rebuilt

        def early(model: Skill, chosen: Reconstruction) -> None:
            assert rebuilt is not None
            show = rebuilt(job, model, chosen)
            if show is not None:
                self.owner.post(show)

        self.owner.submit(
            lambda: run_model_job(job, progress, early if rebuilt else None), self._done
        )
        return future

    def start_or_done(self, job: ModelJob | None) -> Future[bool]:
        """Start ``job``, or (no job: the change needed no model) a future already ``True``."""
        if job is not None:
            return self.start(job)
        done: Future[bool] = Future()
        done.set_result(True)
        return done

    def drop(self) -> None:
        """Resolve the futures of superseded jobs to ``False`` (their results will drop)."""
        for future in self._futures.values():
            if not future.done():
                future.set_result(False)
        self._futures.clear()

    def pending(self) -> list[Future[bool]]:
        return [f for f in self._futures.values() if not f.done()]

    def _progress(self, job: ModelJob, stage: str, done: int, total: int) -> None:
        self._editor().progress(job, stage, done, total)
        self.publish()

    def _done(self, outcome: ModelOutcome | None, error: BaseException | None) -> None:
        editor = self._editor()
        if outcome is None:  # run_model_job itself never raises; if it did, say so
            self.notify("Rebuild failed", f"{type(error).__name__}: {error}")
            editor.status.running = False
            self.publish()
            return
        job = outcome.job
        verdict = editor.finish(outcome)
        try:
            self.finished(outcome, verdict)
        finally:  # resolved after the scene state shows the outcome
            future = self._futures.pop(job.generation, None)
            if future is not None and not future.done():
                future.set_result(verdict == "installed")
