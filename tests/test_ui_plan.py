"""The Preview folder's **Plan** (IPD-Relaxation) on the controller API, and once in Chromium.

One real plan runs on the built-in pouring skill (OO, ≈ 1–3 s, so not marked slow); failures,
refusals and races use a stand-in for :func:`plan_ipd`, so they are fast and exact. The browser
test is slow and saves its screenshot to ``/tmp/plan.png``.
"""

from __future__ import annotations

import json
import re
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from browser import free_port
from editor_fixtures import make_controller

from arc_editor import cli
from arc_editor.errors import PlanningError
from arc_editor.lfd.joint_path import JointPath
from arc_editor.planning import ipd, plan_job
from arc_editor.planning.constrained import PlanResult
from arc_editor.planning.ipd import IpdResult
from arc_editor.planning.trajectory import save_trajectory, trajectory_from_result
from arc_editor.ui.controller import EditorController
from arc_editor.ui.plan_preview import PLAN_NODE
from arc_editor.ui.skill_gui import plan_text
from arc_editor.ui.skill_nodes import COMPLIANT, PATH_NODE, RED

TIMEOUT_S = 120.0


def fake_result(ctl: EditorController, *, success: bool = True, reason: str = "") -> IpdResult:
    """A plan along every 4th state of the reconstruction, its middle third off the manifold."""
    q = ctl.skill.editor.reconstruction.path.q[::4]
    n = len(q) if success else 0
    holds = np.ones(n, dtype=bool)
    holds[n // 3 : 2 * n // 3] = False
    segment = PlanResult(
        success,
        reason,
        JointPath.single_segment(q, np.ones(len(q), dtype=bool)),
        0.1,
        2 / 3,
        constraint_ids=frozenset({"upright"}),
    )
    return IpdResult(
        success,
        reason,
        JointPath.single_segment(q[:n], holds) if success else JointPath.empty(7),
        [q[0], q[-1]],
        [frozenset({"upright"}), frozenset({"upright"})],
        [segment],
        0.25,
        0.05,
    )


def stand_in(
    monkeypatch: pytest.MonkeyPatch,
    behave: Callable[..., IpdResult],
) -> list[dict[str, Any]]:
    """Replace the planner the controller calls; returns the calls it got."""
    calls: list[dict[str, Any]] = []

    def planner(
        problem: Any, settings: Any, *, seed: int = 0, progress: Any = None, cancel: Any = None
    ) -> IpdResult:
        calls.append({"settings": settings, "seed": seed, "cancel": cancel})
        if progress:
            progress("intersection points", 0, 1)
        return behave()

    monkeypatch.setattr(plan_job, "plan_ipd", planner)
    return calls


def held_planner(ctl: EditorController, monkeypatch: pytest.MonkeyPatch) -> threading.Event:
    """A stand-in planner that finishes (successfully) only once the returned event is set."""
    gate = threading.Event()
    result = fake_result(ctl)

    def slow() -> IpdResult:
        gate.wait(30)
        return result

    stand_in(monkeypatch, slow)
    return gate


def preview_q(ctl: EditorController) -> np.ndarray:
    return ctl.skill.preview.playback.demo.q.copy()


def plan_colors_match(ctl: EditorController, holds: np.ndarray) -> None:
    colors = np.asarray(ctl.state[PLAN_NODE].params["colors"])
    expected = np.where(holds[:, None], np.array(COMPLIANT), np.array(RED))
    np.testing.assert_array_equal(colors, expected)


# ---------------------------------------------------------------------------- real plans
def test_plan_on_the_builtin_skill_becomes_the_preview(
    controller: EditorController, monkeypatch: pytest.MonkeyPatch
) -> None:
    skill = controller.skill
    results: list[IpdResult] = []

    def spy(*args: Any, **kwargs: Any) -> IpdResult:
        results.append(ipd.plan_ipd(*args, **kwargs))
        return results[-1]

    monkeypatch.setattr(plan_job, "plan_ipd", spy)
    progress: list[float] = []
    controller.owner.after_commands.append(lambda: progress.append(skill.preview.summary.progress))
    reconstruction_q = preview_q(controller)

    future = skill.preview.plan()  # OO, biased, the session's first seed (0)
    assert controller.state.gui["skill"]["plan"]["running"]
    assert future.result(timeout=TIMEOUT_S) is True
    (result,) = results
    assert result.success, result.reason

    # the preview now plays the planned path, from its first to its last configuration
    q = preview_q(controller)
    assert q.shape == result.path.q.shape
    assert q.shape != reconstruction_q.shape or not np.allclose(q, reconstruction_q)
    np.testing.assert_allclose(q[0], result.path.q[0])
    np.testing.assert_allclose(q[-1], result.path.q[-1])
    skill.preview.seek(10**6)
    np.testing.assert_allclose(controller.state["/robot"].params["q"], result.path.q[-1])
    skill.preview.seek(0)
    skill.preview.play()
    controller.tick(0.5)
    assert controller.state.gui["skill"]["preview"]["frame"] > 0

    # drawn blue/red per state by compliance, the reconstructed path hidden meanwhile
    plan_colors_match(controller, result.path.compliant)
    positions, _ = skill.editor.robot.fk_pose(result.path.q)
    np.testing.assert_allclose(controller.state[PLAN_NODE].params["points"], positions)
    assert not controller.state[PATH_NODE].visible

    gui = controller.state.gui["skill"]
    summary = gui["plan"]
    assert summary["success"] is True and summary["reason"] == ""
    assert (summary["method"], summary["sampling"], summary["seed"]) == ("oo", "biased", 0)
    assert summary["a2f"] == pytest.approx(result.adherence_to_function)
    assert summary["time_s"] == pytest.approx(result.planning_time_s)
    assert summary["states"] == len(result.path.q) and not summary["running"]
    assert gui["preview"]["source"] == "plan" and gui["preview"]["frames"] == len(result.path.q)
    assert any(0.0 < p < 1.0 for p in progress), progress  # the progress bar moved
    title, body = controller.notifications[-1]
    assert title == "Planned" and "A2F" in body and " s" in body
    assert plan_text(summary).startswith("**success** — plan (OO, biased, seed 0)")


# ---------------------------------------------------------------------------- colours, failures
def test_planned_path_colours_follow_state_holds(
    controller: EditorController, monkeypatch: pytest.MonkeyPatch
) -> None:
    result = fake_result(controller)
    calls = stand_in(monkeypatch, lambda: result)
    assert controller.skill.preview.plan("kf", "uniform").result(timeout=TIMEOUT_S)
    assert calls[0]["settings"].method == "kf" and calls[0]["settings"].sampling == "uniform"
    assert not result.path.compliant.all() and result.path.compliant.any()
    plan_colors_match(controller, result.path.compliant)
    preview = controller.state.gui["skill"]["preview"]
    assert preview["compliance"] == pytest.approx(result.adherence_to_function)
    assert controller.state[PLAN_NODE].params["a2f"] == pytest.approx(result.adherence_to_function)


@pytest.mark.parametrize(
    "failure",
    [
        "returns",
        PlanningError("keyframe 9 needs constraints ['spill'] the space does not define"),
        RuntimeError("numerical trouble"),
    ],
    ids=["returns-failure", "raises-planning-error", "raises-bug"],
)
def test_a_failed_plan_keeps_the_previous_preview_and_says_why(
    controller: EditorController, monkeypatch: pytest.MonkeyPatch, failure: object
) -> None:
    skill = controller.skill
    good = fake_result(controller)
    stand_in(monkeypatch, lambda: good)
    assert skill.preview.plan().result(timeout=TIMEOUT_S)  # a planned preview to keep
    before_q, before_state = preview_q(controller), controller.state.to_dict()
    reason = "segment 2/3 (upright, keyframes 4→8): no path found within 10.0 s"

    def fail() -> IpdResult:
        if isinstance(failure, Exception):
            raise failure
        return fake_result(controller, success=False, reason=reason)

    stand_in(monkeypatch, fail)
    assert skill.preview.plan().result(timeout=TIMEOUT_S) is False
    np.testing.assert_array_equal(preview_q(controller), before_q)
    after_state = controller.state.to_dict()
    assert after_state["nodes"] == before_state["nodes"]  # the planned path is still drawn
    title, body = controller.notifications[-1]
    expected = reason if failure == "returns" else str(failure)
    assert title == "Planning failed" and expected in body
    summary = controller.state.gui["skill"]["plan"]
    assert summary["success"] is False and expected in summary["reason"]
    assert summary["seed"] == 1 and not summary["running"]  # seed=None: the next seed
    assert plan_text(summary).startswith("**failed**")
    assert controller.state.gui["skill"]["preview"]["source"] == "plan"  # the earlier one


def test_a_newer_plan_supersedes_and_cancels_the_running_one(
    controller: EditorController, monkeypatch: pytest.MonkeyPatch
) -> None:
    skill = controller.skill
    gate = threading.Event()
    calls = stand_in(monkeypatch, lambda: (gate.wait(30), fake_result(controller))[1])
    first = skill.preview.plan()
    assert controller.state.gui["skill"]["plan"]["running"]
    deadline = time.monotonic() + TIMEOUT_S
    while not calls and time.monotonic() < deadline:  # the first planner is running
        time.sleep(0.01)
    assert calls, "the first plan never started"
    second = skill.preview.plan("kf")
    assert first.result(timeout=TIMEOUT_S) is False  # superseded at once
    assert calls[0]["cancel"].cancelled  # its planner was told to stop
    gate.set()
    assert second.result(timeout=TIMEOUT_S) is True
    assert controller.state.gui["skill"]["plan"]["method"] == "kf"  # the newer request's
    assert not controller.state.gui["skill"]["plan"]["running"]


def test_bad_settings_are_refused_without_a_thread(controller: EditorController) -> None:
    before = controller.state.to_dict()
    assert controller.skill.preview.plan(method="teleport").result(timeout=1) is False
    assert controller.notifications[-1][0] == "Planning refused"
    assert "teleport" in controller.notifications[-1][1]
    assert controller.skill.preview.plan(sampling="lucky").result(timeout=1) is False
    assert controller.state.to_dict() == before


def rebuild_with_a_height_plane(ctl: EditorController) -> None:
    skill = ctl.skill
    cid = skill.add_constraint("height")
    skill.set_slider(cid, "reference_height", 0.30)
    skill.apply_constraint(cid, 6, 7)
    assert skill.send_to_robot().result(timeout=60)


def test_a_plan_of_a_skill_that_changed_meanwhile_is_dropped(
    controller: EditorController, monkeypatch: pytest.MonkeyPatch
) -> None:
    skill = controller.skill
    gate = held_planner(controller, monkeypatch)
    future = skill.preview.plan()
    rebuild_with_a_height_plane(controller)  # the model changes while planning
    gate.set()
    assert future.result(timeout=TIMEOUT_S) is False
    assert controller.notifications[-1][0] == "Plan dropped"
    assert PLAN_NODE not in controller.state
    np.testing.assert_array_equal(preview_q(controller), skill.editor.reconstruction.path.q)
    summary = controller.state.gui["skill"]["plan"]
    assert summary["success"] is None and "dropped" in summary["message"]


def test_a_shown_plan_goes_stale_when_the_skill_is_rebuilt(
    controller: EditorController, monkeypatch: pytest.MonkeyPatch
) -> None:
    skill = controller.skill
    result = fake_result(controller)
    stand_in(monkeypatch, lambda: result)
    assert skill.preview.plan().result(timeout=TIMEOUT_S)
    rebuild_with_a_height_plane(controller)
    assert PLAN_NODE not in controller.state and controller.state[PATH_NODE].visible
    np.testing.assert_array_equal(preview_q(controller), skill.editor.reconstruction.path.q)
    gui = controller.state.gui["skill"]
    assert gui["preview"]["source"] == "reconstruction"
    assert gui["plan"]["stale"] and gui["plan"]["success"] is True
    assert "stale" in plan_text(gui["plan"])


# ---------------------------------------------------------------------------- trajectory files
def write_trajectory(ctl: EditorController, path: Path) -> IpdResult:
    result = fake_result(ctl)
    info = {"method": "kf", "sampling": "uniform", "seed": 7, "planning_time_s": 1.5, "a2f": 0.66}
    save_trajectory(trajectory_from_result(result, info), path)
    return result


def test_a_trajectory_file_round_trips_into_the_preview(
    controller: EditorController, tmp_path: Path
) -> None:
    path = tmp_path / "plan.json"
    result = write_trajectory(controller, path)
    assert controller.skill.preview.load_trajectory_file(path)
    np.testing.assert_allclose(preview_q(controller), result.path.q)
    plan_colors_match(controller, result.path.compliant)
    gui = controller.state.gui["skill"]
    assert gui["preview"]["source"] == "file" and gui["preview"]["frames"] == len(result.path.q)
    summary = gui["plan"]
    assert (summary["source"], summary["file"], summary["success"]) == ("file", str(path), True)
    assert (summary["method"], summary["sampling"], summary["seed"]) == ("kf", "uniform", 7)
    assert summary["a2f"] == pytest.approx(0.66) and summary["time_s"] == pytest.approx(1.5)
    assert controller.notifications[-1][0] == "Trajectory loaded"
    assert "plan.json" in plan_text(summary)


STATE_KEYS = ("q", "segment", "compliant")


def six(rows: list[list[float]]) -> list[list[float]]:
    return [row[:6] for row in rows]


@pytest.mark.parametrize(
    ("corrupt", "field"),
    [
        (lambda p: "{ not json", "not valid JSON"),
        (lambda p: json.dumps({**p, "version": 9}), "version"),
        (lambda p: json.dumps({**p, "q": six(p["q"]), "nodes": six(p["nodes"])}), "q"),
        (lambda p: json.dumps({**p, "compliant": p["compliant"][:-1]}), "like q and segment"),
        (lambda p: json.dumps({k: v for k, v in p.items() if k != "nodes"}), "nodes"),
        (lambda p: json.dumps({**p, "q": [[9.0] * 7, *p["q"][1:]]}), "q[0]"),
        (lambda p: json.dumps({**p, **{k: p[k][:1] for k in STATE_KEYS}}), "at least 2"),
    ],
    ids=[
        "not-json",
        "version",
        "six-joints",
        "short-holds",
        "no-nodes",
        "out-of-limits",
        "one-state",
    ],
)
def test_a_corrupt_trajectory_file_notifies_and_changes_nothing(
    controller: EditorController,
    tmp_path: Path,
    corrupt: Callable[[dict[str, Any]], str],
    field: str,
) -> None:
    good = tmp_path / "good.json"
    write_trajectory(controller, good)
    bad = tmp_path / "bad.json"
    bad.write_text(corrupt(json.loads(good.read_text())))
    before, before_q = controller.state.to_dict(), preview_q(controller)
    assert controller.skill.preview.load_trajectory_file(bad) is False
    title, body = controller.notifications[-1]
    assert title == "Trajectory not loaded" and "bad.json" in body and field in body, body
    assert controller.state.to_dict() == before
    np.testing.assert_array_equal(preview_q(controller), before_q)


def test_serve_stops_on_a_bad_trajectory_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "broken.json"
    bad.write_text("[]")
    assert cli.main(["serve", "--port", str(free_port()), "--trajectory", str(bad)]) == 1
    assert "broken.json" in capsys.readouterr().err


def test_serve_opens_a_trajectory_file(controller: EditorController, tmp_path: Path) -> None:
    from browser import arc_editor_command, run_server

    path = tmp_path / "plan.json"
    write_trajectory(controller, path)
    command = arc_editor_command("--trajectory", str(path))
    with run_server(command, pattern=r"previewing trajectory (\S+)") as (shown, process):
        assert shown == str(path) and process.poll() is None


# ---------------------------------------------------------------------------- in the browser
@pytest.mark.slow
@pytest.mark.browser
def test_plan_button_in_the_browser_previews_the_planned_path() -> None:
    from browser import browser_page, require_chromium, wait_for_view, wait_until

    from arc_editor.ui.app import EditorApp

    require_chromium()
    controller = make_controller()
    app = EditorApp(controller, port=free_port())
    skill = controller.skill
    try:
        reconstruction_q = preview_q(controller)
        with browser_page(1400, 1000) as page:
            page.goto(app.url)
            wait_for_view(page)
            page.get_by_role("tab", name="Plan").click()  # the Plan mode
            page.get_by_role("combobox", name="Method").click()
            # KF+resample: the built-in skill's seed-0 KF sample lies beyond the relaxed tolerance
            page.get_by_role("option", name="KF+resample", exact=True).click()
            page.wait_for_timeout(300)
            page.get_by_role("button", name="Plan", exact=True).click()
            summary_text = page.get_by_text(re.compile(r"success — plan \(KF\+resample"))
            summary_text.wait_for(timeout=60_000)
            assert wait_until(lambda: not skill.preview.summary.running, 15)
            summary_text.scroll_into_view_if_needed()  # the summary shows in the screenshot
            page.wait_for_timeout(2000)  # let the renderer draw the planned path
            page.screenshot(path="/tmp/plan.png")
        summary = controller.state.gui["skill"]["plan"]
        assert summary["success"] and summary["method"] == "kf+resample", summary
        q = preview_q(controller)
        assert q.shape != reconstruction_q.shape or not np.allclose(q, reconstruction_q)
        assert PLAN_NODE in controller.state and not controller.state[PATH_NODE].visible
        assert len(controller.state[PLAN_NODE].params["points"]) == len(q)
    finally:
        app.stop()


def test_the_method_dropdown_offers_every_method_with_oo_the_default(
    controller: EditorController, monkeypatch: pytest.MonkeyPatch
) -> None:
    from arc_editor.ui.app import EditorApp

    app = EditorApp(controller, port=free_port())
    try:
        assert app.panels is not None
        dropdown = app.panels.method
        assert tuple(dropdown.options) == ("OO", "KF", "KF+resample", "CO")
        assert dropdown.value == "OO"
        calls = stand_in(monkeypatch, lambda: fake_result(controller))
        dropdown.value = "KF+resample"
        app.panels._plan()
        deadline = time.monotonic() + TIMEOUT_S
        while not calls and time.monotonic() < deadline:
            time.sleep(0.01)
        assert calls and calls[0]["settings"].method == "kf+resample"
    finally:
        app.stop()


def test_the_plan_summary_names_the_method_by_its_label(
    controller: EditorController, monkeypatch: pytest.MonkeyPatch
) -> None:
    stand_in(monkeypatch, lambda: fake_result(controller))
    assert controller.skill.preview.plan("kf+resample").result(timeout=TIMEOUT_S)
    summary = controller.state.gui["skill"]["plan"]
    assert plan_text(summary).startswith("**success** — plan (KF+resample, biased, seed ")


def test_obstacle_toggles_reach_the_planner(
    controller: EditorController, monkeypatch: pytest.MonkeyPatch
) -> None:
    scenes: list[Any] = []

    def planner(problem: Any, settings: Any, **kwargs: Any) -> IpdResult:
        scenes.append(problem.space.scene)
        return fake_result(controller)

    monkeypatch.setattr(plan_job, "plan_ipd", planner)
    controller.set_obstacle_enabled("narrow_gap_box", True)
    assert controller.skill.preview.plan().result(timeout=TIMEOUT_S)
    gap = [o for o in scenes[0].obstacles if o.name == "narrow_gap_box"]
    assert gap and gap[0].enabled


def test_clear_plan_returns_to_the_reconstruction(
    controller: EditorController, monkeypatch: pytest.MonkeyPatch
) -> None:
    skill = controller.skill
    reconstruction_q = preview_q(controller)
    assert skill.preview.clear_plan() is False  # nothing shown yet
    stand_in(monkeypatch, lambda: fake_result(controller))
    assert skill.preview.plan().result(timeout=TIMEOUT_S)
    assert PLAN_NODE in controller.state and not controller.state[PATH_NODE].visible
    assert skill.preview.clear_plan() is True
    assert PLAN_NODE not in controller.state and controller.state[PATH_NODE].visible
    np.testing.assert_array_equal(preview_q(controller), reconstruction_q)
    preview = controller.state.gui["skill"]["preview"]
    assert preview["source"] == "reconstruction"
    assert controller.state.gui["skill"]["plan"]["success"]  # the summary stays
