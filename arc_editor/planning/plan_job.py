"""Planning a skill as a job: requests with generations, cancelled when superseded.

The editor plans in the background; what runs there is :func:`run_plan` on a frozen
:class:`PlanRequest` (a skill, the robot, the scene and the settings — no editor state). A
:class:`PlanRunner`, owned by the same single thread as the rest of the session, decides what is
current, with the same rules as model rebuilds (:mod:`arc_editor.lfd.editing`):

- a newer **Plan** supersedes a running one: the old request's :class:`CancelToken` is cancelled,
  so its planner stops at its next check (CBiRRT steps, OMPL's termination condition, IPD between
  intersection points and segments) instead of piling CPU-bound threads onto two cores;
- a model change (rebuild, relearn, load, undo of a relearn) cancels the running plan too, since
  it plans constraints that are gone;
- an outcome is applied only when :meth:`PlanRunner.is_current` says so; a superseded, cancelled
  or stale plan changes nothing.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TYPE_CHECKING, NamedTuple

from arc_editor.errors import ArcEditorError
from arc_editor.lfd.skill import Skill
from arc_editor.planning.cancel import CancelToken
from arc_editor.planning.ipd import SAMPLINGS, IpdResult, IpdSettings, plan_ipd
from arc_editor.planning.omega import METHOD_LABELS, METHODS
from arc_editor.planning.skill_problem import skill_problem
from arc_editor.robot import Sawyer

if TYPE_CHECKING:
    from arc_editor.scene import Scene


class PlanRequest(NamedTuple):
    """One plan to run off the owner thread."""

    generation: int
    skill: Skill
    robot: Sawyer
    scene: Scene | None
    method: str
    sampling: str
    seed: int
    cancel: CancelToken

    @property
    def label(self) -> str:
        method = METHOD_LABELS.get(self.method, self.method)
        return f"{method}, {self.sampling}, seed {self.seed}"


class PlanOutcome(NamedTuple):
    """A finished request: a result (successful or not) or an error (a cancellation too)."""

    request: PlanRequest
    result: IpdResult | None
    error: str
    elapsed_s: float


def check_settings(method: str, sampling: str) -> str:
    """Why ``method``/``sampling`` cannot be planned (``""`` when they can)."""
    if method not in METHODS:
        return f"method must be one of {', '.join(METHODS)}, got {method!r}"
    if sampling not in SAMPLINGS:
        return f"sampling must be one of {', '.join(SAMPLINGS)}, got {sampling!r}"
    return ""


def run_plan(
    request: PlanRequest, progress: Callable[[str, int, int], None] | None = None
) -> PlanOutcome:
    """Plan ``request`` with IPD-Relaxation (pure; any thread). Failures become an outcome."""
    began = time.perf_counter()
    try:
        request.cancel.check()
        problem = skill_problem(request.skill, request.robot, request.scene, name="the model skill")
        result = plan_ipd(
            problem,
            IpdSettings(method=request.method, sampling=request.sampling),
            seed=request.seed,
            progress=progress,
            cancel=request.cancel,
        )
    except ArcEditorError as exc:  # PlanningCancelled too: a cancelled request is never current
        return PlanOutcome(request, None, str(exc), time.perf_counter() - began)
    except Exception as exc:  # a planning bug must end this plan, not the editor
        return PlanOutcome(
            request, None, f"{type(exc).__name__}: {exc}", time.perf_counter() - began
        )
    error = "" if result.success else (result.reason or "no reason given")
    return PlanOutcome(request, result, error, time.perf_counter() - began)


class PlanRunner:
    """Which plan is current. Owner-confined, like :class:`~arc_editor.lfd.editing.SkillEditor`."""

    def __init__(self) -> None:
        self.generation = 0
        self._running: PlanRequest | None = None
        self._next_seed = 0

    @property
    def running(self) -> PlanRequest | None:
        return self._running

    def begin(
        self,
        skill: Skill,
        robot: Sawyer,
        scene: Scene | None,
        method: str,
        sampling: str,
        seed: int | None = None,
    ) -> PlanRequest:
        """A new request; the running one (if any) is cancelled. ``seed=None`` takes the
        session's next seed (0, 1, 2, …): the first plan is reproducible and planning again
        tries another one."""
        problem = check_settings(method, sampling)
        if problem:
            raise ArcEditorError(problem)
        self.cancel("superseded by a newer plan")
        if seed is None:
            seed = self._next_seed
            self._next_seed += 1
        self.generation += 1
        self._running = PlanRequest(
            self.generation, skill, robot, scene, method, sampling, int(seed), CancelToken()
        )
        return self._running

    def cancel(self, reason: str) -> PlanRequest | None:
        """Cancel the running plan (if any); returns it."""
        running, self._running = self._running, None
        if running is not None:
            running.cancel.cancel(reason)
        return running

    def is_current(self, request: PlanRequest) -> bool:
        return self._running is not None and request.generation == self._running.generation

    def finish(self, outcome: PlanOutcome) -> bool:
        """Whether ``outcome`` is the current plan's (it is then no longer running)."""
        if not self.is_current(outcome.request):
            return False
        self._running = None
        return True
