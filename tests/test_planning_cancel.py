"""Cooperative cancellation: a cancelled plan raises PlanningCancelled within one step.

Driven by events, not sleeps: a counting wrapper around the planning space runs a hook at its
N-th work call (projection terms, Boolean tests, collision checks); the hook either cancels the
token itself or lets the main thread cancel it while the planner thread waits. The assertions
count work calls after the cancel, never seconds.

The OMPL plans run in a fresh interpreter: OMPL's random stream is process-wide and cannot be
re-seeded, so OMPL plans made here would change what the OMPL tests that follow in this process
draw (``test_planning_constrained``'s ``ompl:RRT`` case solves its segment only on some streams).
"""

from __future__ import annotations

import multiprocessing
import pickle
import threading
from collections.abc import Callable
from concurrent.futures import Future, ProcessPoolExecutor, ThreadPoolExecutor
from typing import Any

import numpy as np
import pytest
from planning_fixtures import CountingSpace

from arc_editor.errors import ArcEditorError, PlanningCancelled, PlanningError
from arc_editor.planning import ipd as ipd_module
from arc_editor.planning.cancel import NEVER, CancelToken, token_or_never
from arc_editor.planning.cbirrt import shortcut
from arc_editor.planning.constrained import plan_segment
from arc_editor.planning.ipd import IpdSettings, plan_ipd, transition_keyframes
from arc_editor.planning.omega import METHODS, intersection_point, omega_optimize
from arc_editor.planning.projection import project_onto
from arc_editor.planning.skill_problem import skill_problem
from arc_editor.planning.space import PlanningProblem, SawyerSpace
from arc_editor.robot import Sawyer
from arc_editor.scene import CollisionShape
from arc_editor.workspace import open_skill_editor, open_workspace

AFTER_CANCEL = 2
"""Work calls a planner may still make once cancelled: the one in flight and its step's end."""


def wait_for_cancel(token: CancelToken, reached: threading.Event) -> Callable[[], None]:
    """A hook that tells the main thread the planner got here and waits until it cancels."""

    def hook() -> None:
        reached.set()
        assert token.wait(60), "the main thread never cancelled"

    return hook


def cancel_from_main_thread(
    plan: Callable[[], Any], token: CancelToken, reached: threading.Event
) -> Future:
    """Run ``plan`` in a worker thread, cancel ``token`` once ``reached``; the plan's future."""
    with ThreadPoolExecutor(1) as pool:
        future = pool.submit(plan)
        future.add_done_callback(lambda _: reached.set())  # a plan ending early wakes us too
        assert reached.wait(120), "the planner never reached the cancel point"
        assert not future.done(), f"the plan ended before the cancel point: {future.exception()}"
        token.cancel("superseded by a newer request")
        future.exception(timeout=120)  # the planner thread has returned (or raised)
    return future


def builtin_problem(robot: Sawyer) -> PlanningProblem:
    workspace = open_workspace(robot=robot)
    editor = open_skill_editor(workspace)
    assert editor is not None
    return skill_problem(editor.model, robot, workspace.scene, name="built-in pouring")


def blocked_segment(robot: Sawyer, problem: PlanningProblem):
    """An upright segment of the built-in skill with a ball on its straight walk (as the
    timeout test in test_planning_ipd): no direct walk, the planners have to sample."""
    space = problem.space
    ids = frozenset({"upright"})
    start = next(q for q in transition_keyframes(problem)[0].points if space.holds(ids, q)[0])
    goal = next(
        q
        for k in transition_keyframes(problem)[1:]
        for q in k.points
        if space.holds(ids, q)[0] and np.abs(q - start).max() > 0.5
    )
    middle = robot.fk(0.5 * (start + goal))[:3, 3]

    class Ball:
        def collision_shapes(self):
            return [CollisionShape("ball", "sphere", tuple(middle), size=(0.06,))]

    return SawyerSpace(robot, space.constraints, Ball()), ids, start, goal


@pytest.fixture(scope="module")
def problem(robot: Sawyer) -> PlanningProblem:
    return builtin_problem(robot)


@pytest.fixture(scope="module")
def blocked(robot: Sawyer, problem: PlanningProblem):
    return blocked_segment(robot, problem)


def ompl_scenarios() -> dict[str, Any]:
    """The OMPL cancels, in the interpreter this runs in: what each plan raised (type name,
    message) and how many work calls it made. Plain data, to come back from a child process."""
    robot = Sawyer()
    space, ids, start, goal = blocked_segment(robot, builtin_problem(robot))

    def plan(on: Any, token: CancelToken | None = None) -> Any:
        return plan_segment(on, ids, start, goal, planner="ompl", time_limit=60.0, cancel=token)

    def outcome(error: BaseException | None, counting: CountingSpace) -> tuple[str, str, int]:
        return type(error).__name__, str(error), counting.calls

    results: dict[str, Any] = {"inside": {}}
    token, reached = CancelToken(), threading.Event()
    at = 20  # constraint/validity callbacks: the segment needs hundreds to be solved
    counting = CountingSpace(space, at, wait_for_cancel(token, reached))
    future = cancel_from_main_thread(lambda: plan(counting, token), token, reached)
    results["thread"] = (at, *outcome(future.exception(), counting))
    for at in (7, 9, 31, 64):  # from call 7 on, OMPL calls back: validity, constraint
        token = CancelToken()
        counting = CountingSpace(space, at, lambda token=token: token.cancel("again"))
        try:
            plan(counting, token)
            results["inside"][at] = outcome(None, counting)
        except PlanningError as exc:
            results["inside"][at] = outcome(exc, counting)
    after = plan(space)  # the exceptions crossed OMPL's C++ planner loop: OMPL still plans
    results["after"] = (after.success, after.reason)
    return results


@pytest.fixture(scope="module")
def ompl_results() -> dict[str, Any]:
    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as pool:
        return pool.submit(ompl_scenarios).result(timeout=600)


def test_a_token_is_a_one_way_thread_safe_flag() -> None:
    token = CancelToken()
    assert not token.cancelled and token.reason == ""
    token.check()  # not cancelled: returns
    threading.Thread(target=token.cancel, args=("model changed",)).start()
    assert token.wait(10)
    token.cancel("later reason")  # the first reason wins
    assert token.cancelled and token.reason == "model changed"
    with pytest.raises(PlanningCancelled, match="planning cancelled: model changed") as caught:
        token.check()
    assert isinstance(caught.value, PlanningError) and isinstance(caught.value, ArcEditorError)
    assert caught.value.reason == "model changed"
    assert str(PlanningCancelled()) == "planning cancelled"
    copy = pickle.loads(pickle.dumps(caught.value))
    assert copy.reason == "model changed" and str(copy) == str(caught.value)


def test_never_is_the_default_and_cannot_be_cancelled() -> None:
    assert token_or_never(None) is NEVER
    token = CancelToken()
    assert token_or_never(token) is token
    with pytest.raises(RuntimeError, match="cannot be cancelled"):
        NEVER.cancel("oops")
    assert not NEVER.cancelled
    NEVER.check()


def cancelled_token() -> CancelToken:
    token = CancelToken()
    token.cancel("before the call")
    return token


@pytest.mark.parametrize("planner", ["cbirrt", "ompl"])
def test_a_segment_cancelled_before_the_call_does_no_work(blocked, planner: str) -> None:
    space, ids, start, goal = blocked
    counting = CountingSpace(space)
    with pytest.raises(PlanningCancelled, match="before the call"):
        plan_segment(counting, ids, start, goal, planner=planner, cancel=cancelled_token())
    assert counting.calls == 0


def test_ipd_and_its_steps_cancelled_before_the_call_do_no_work(problem: PlanningProblem) -> None:
    counting = CountingSpace(problem.space)
    steps: list[str] = []
    with pytest.raises(PlanningCancelled):
        plan_ipd(
            problem._replace(space=counting),
            seed=0,
            progress=lambda stage, *_: steps.append(stage),
            cancel=cancelled_token(),
        )
    assert counting.calls == 0 and steps == []
    keyframe = transition_keyframes(problem)[1]
    for method in METHODS:
        with pytest.raises(PlanningCancelled):
            intersection_point(
                counting,
                keyframe.constraint_ids,
                lambda rng: keyframe.points[0],
                method=method,
                rng=np.random.default_rng(0),
                omega_tolerance=0.075,
                relaxed_distance=0.15,
                cancel=cancelled_token(),
            )
    with pytest.raises(PlanningCancelled):
        project_onto(
            counting, keyframe.constraint_ids, keyframe.points[0], cancel=cancelled_token()
        )
    assert counting.calls == 0


def test_cancelling_from_the_progress_callback_stops_before_the_next_step(
    problem: PlanningProblem, monkeypatch: pytest.MonkeyPatch
) -> None:
    planned: list[str] = []

    def counted(name: str, function: Callable[..., Any]) -> Callable[..., Any]:
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            planned.append(name)
            return function(*args, **kwargs)

        return wrapper

    monkeypatch.setattr(ipd_module, "plan_segment", counted("segment", ipd_module.plan_segment))
    monkeypatch.setattr(
        ipd_module, "intersection_point", counted("point", ipd_module.intersection_point)
    )
    settings = IpdSettings(method="oo")
    for stage, at, expected in (
        ("intersection points", 1, ["point"]),
        ("segments", 1, ["point"] * len(transition_keyframes(problem)) + ["segment"]),
    ):
        planned.clear()
        token = CancelToken()

        def progress(now: str, done: int, total: int, stage=stage, at=at, token=token) -> None:
            if (now, done) == (stage, at):
                token.cancel(f"{stage} {done}/{total}")

        with pytest.raises(PlanningCancelled, match=f"{stage} {at}/"):
            plan_ipd(problem, settings, seed=0, progress=progress, cancel=token)
        assert planned == expected, stage


def test_cbirrt_cancelled_mid_extension_stops_within_one_step(blocked) -> None:
    space, ids, start, goal = blocked
    token = CancelToken()
    # the 10th work call is inside the direct walk's projected extension
    counting = CountingSpace(space, 10, lambda: token.cancel("model changed"))
    with pytest.raises(PlanningCancelled, match="model changed"):
        plan_segment(counting, ids, start, goal, time_limit=60.0, seed=1, cancel=token)
    assert 10 <= counting.calls <= 10 + AFTER_CANCEL


def test_cbirrt_cancelled_from_another_thread_while_sampling(blocked) -> None:
    space, ids, start, goal = blocked
    counting = CountingSpace(space)
    token, reached = CancelToken(), threading.Event()
    drawn: list[int] = []
    hook = wait_for_cancel(token, reached)

    def sampler(rng: np.random.Generator) -> np.ndarray:
        drawn.append(counting.calls)
        if len(drawn) == 1:  # the direct walk failed: the tree loop draws its first sample
            hook()
        return rng.uniform(space.lower, space.upper)

    future = cancel_from_main_thread(
        lambda: plan_segment(
            counting, ids, start, goal, sampler=sampler, time_limit=60.0, seed=1, cancel=token
        ),
        token,
        reached,
    )
    assert isinstance(future.exception(), PlanningCancelled), future.exception()
    assert "superseded" in str(future.exception())
    assert len(drawn) == 1 and counting.calls - drawn[0] <= AFTER_CANCEL


def test_ompl_cancelled_from_another_thread_stops_within_one_callback(ompl_results) -> None:
    at, raised, message, calls = ompl_results["thread"]
    assert raised == "PlanningCancelled" and "superseded" in message, message
    assert at <= calls <= at + AFTER_CANCEL


def test_ompl_cancelled_inside_a_callback_raises_every_time(ompl_results) -> None:
    for at, (raised, message, calls) in ompl_results["inside"].items():
        assert raised == "PlanningCancelled" and "again" in message, (at, message)
        assert at <= calls <= at + AFTER_CANCEL
    success, reason = ompl_results["after"]  # and OMPL still plans in that process
    assert success, reason


def test_omega_optimisation_is_cancelled_inside_lbfgsb(problem: PlanningProblem) -> None:
    keyframe = transition_keyframes(problem)[1]
    token = CancelToken()
    at = 5  # mid-optimisation: L-BFGS-B evaluates the objective dozens of times
    counting = CountingSpace(problem.space, at, lambda: token.cancel("newer plan"))
    seed = np.random.default_rng(0).uniform(problem.space.lower, problem.space.upper)
    with pytest.raises(PlanningCancelled, match="newer plan"):
        omega_optimize(counting, keyframe.constraint_ids, seed, use_candidate=True, cancel=token)
    assert at <= counting.calls <= at + AFTER_CANCEL
    uncancelled = CountingSpace(problem.space)
    omega_optimize(uncancelled, keyframe.constraint_ids, seed, use_candidate=True)
    assert uncancelled.calls > at + AFTER_CANCEL  # so the cancel above did cut it short


def test_shortcutting_is_cancelled(blocked) -> None:
    space, ids, start, goal = blocked
    found = plan_segment(space, ids, start, goal, time_limit=60.0, seed=1, shortcut_attempts=0)
    assert found.success, found.reason
    waypoints = found.path.q[:: max(1, found.path.states // 12)]
    token = CancelToken()
    counting = CountingSpace(space, 3, lambda: token.cancel("edit"))
    rng = np.random.default_rng(0)
    with pytest.raises(PlanningCancelled, match="edit"):
        shortcut(counting, ids, waypoints, rng=rng, step=0.1, margin=2e-3, cancel=token)
    assert 3 <= counting.calls <= 3 + AFTER_CANCEL
