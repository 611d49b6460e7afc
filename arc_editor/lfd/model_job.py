"""Rebuilds and relearns as jobs: frozen inputs, a pure runner, an outcome that says what happened.

A :class:`ModelJob` is everything a rebuild or relearn reads, snapshotted by the owner
(:class:`~arc_editor.lfd.editing.SkillEditor`); :func:`run_model_job` runs it on any thread and
turns every failure into a :class:`ModelOutcome` — the editor installs it only if still current.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, NamedTuple

from arc_editor.demos.demo_set import DemoSet
from arc_editor.errors import ArcEditorError, LfdError
from arc_editor.lfd.draft import Draft
from arc_editor.lfd.reconstruction import Reconstruction, choose_waypoints, with_checked_path
from arc_editor.lfd.skill import Skill, build_skill
from arc_editor.robot import Sawyer

if TYPE_CHECKING:
    from arc_editor.scene import Scene


@dataclass
class RebuildStatus:
    """What the GUI shows about rebuilding."""

    running: bool = False
    progress: float = 0.0
    message: str = ""
    last_error: str = ""
    duration_s: float = 0.0
    """Wall time of the last installed rebuild (kept out of snapshots: it varies run to run)."""


class ModelJob(NamedTuple):
    """A rebuild or relearn to run off the owner thread: everything it reads, frozen."""

    kind: str
    """``"rebuild"`` or ``"relearn"``."""
    generation: int
    draft_revision: int
    draft: Draft
    model: Skill
    robot: Sawyer
    scene: Scene | None
    demos: tuple[Any, ...] = ()


class ModelOutcome(NamedTuple):
    """What a finished :class:`ModelJob` produced: a model and its reconstruction, or an error."""

    job: ModelJob
    model: Skill | None
    reconstruction: Reconstruction | None
    error: str = ""
    duration_s: float = 0.0


Progress = Callable[[str, int, int], None]
Rebuilt = Callable[[Skill, Reconstruction], None]
"""Told the new model and its waypoints (``path`` still ``None``) before the path is checked."""


def run_model_job(
    job: ModelJob, progress: Progress | None = None, rebuilt: Rebuilt | None = None
) -> ModelOutcome:
    """Run a rebuild or relearn (pure; any thread). Failures of any kind become an outcome.

    ``rebuilt`` hears the model and its waypoints as soon as they are known, so the editor can
    draw the ghosts (they need no path) while the path between the waypoints is checked; the
    outcome, with the path, is what gets installed."""
    began = time.perf_counter()
    try:
        if job.kind == "relearn":
            skill = build_skill(
                list(job.demos),
                job.draft.constraints,
                robot=job.robot,
                params=job.model.params,
                seed=job.model.seed,
                scene_name=job.model.scene_name,
                progress=progress,
            )
        else:
            changed = {
                index: ids
                for index, ids in job.draft.assignments.items()
                if job.model.keyframe(index).constraint_ids != ids
            }
            skill = job.model.rebuild(
                constraints=job.draft.constraints,
                assignments=changed,
                robot=job.robot,
                progress=progress,
            )
        chosen = choose_waypoints(
            skill.keyframes, job.robot, skill.constraints, skill.params, skill.seed, job.scene
        )
        if not chosen.success:
            raise LfdError(
                f"the {'relearnt' if job.kind == 'relearn' else 'rebuilt'} skill cannot be "
                f"reconstructed: {chosen.reason}"
            )
        if rebuilt is not None:
            rebuilt(skill, chosen)
        # not certified here: an edit must not wait for it (the UI certifies off-thread); the
        # same reconstruction as skill.reconstruct(robot, scene=scene, certify=False)
        reconstruction = with_checked_path(
            chosen,
            skill.keyframes,
            job.robot,
            skill.constraints,
            skill.params,
            job.scene,
            certify=False,
        )
    except ArcEditorError as exc:
        return ModelOutcome(job, None, None, str(exc), time.perf_counter() - began)
    except Exception as exc:  # a bug in a job must end the job, not the editor
        return ModelOutcome(
            job, None, None, f"{type(exc).__name__}: {exc}", time.perf_counter() - began
        )
    return ModelOutcome(job, skill, reconstruction, "", time.perf_counter() - began)


def relearn_summary(before: Skill, after: Skill, old: DemoSet, new: DemoSet) -> str:
    """What a relearn changed, in one line: the demonstrations, then the keyframes (a changed
    keyframe structure said as such, since the draft's assignments start again from it)."""
    was, now = old.training_keys, new.training_keys
    added = [new.get(key).name for key in new.keys if key in now - was]
    dropped = [entry.name for entry in old if entry.key in was - now]
    changes = [f"+{name}" for name in added] + [f"−{name}" for name in dropped]
    listed = f" ({', '.join(changes)})" if changes else ""
    n_before, n_after = len(before.keyframes), len(after.keyframes)
    keyframes = (
        f"{n_after} keyframes, as before"
        if n_before == n_after
        else f"keyframes {n_before} → {n_after} (the keyframe structure changed)"
    )
    return f"relearnt from {len(now)} demonstrations{listed}: {keyframes}"
