"""Send to Robot draws the rebuilt skill's ghosts before its path is checked.

The ghosts need the new model's waypoints only; the path follows with the job's outcome and is
installed (and certified) only if still current. Here the path check is held until the test
lets it go, so what is on screen in between can be looked at.
"""

from __future__ import annotations

import threading
from typing import Any

import numpy as np
import pytest
from real_data import require_data
from scipy.special import logsumexp

from arc_editor.constraints import ConstraintSet
from arc_editor.demos import find_demo_files, load_demonstrations
from arc_editor.lfd import build_skill, model_job, reconstruction
from arc_editor.lfd.keyframe_model import fit_kde
from arc_editor.lfd.reconstruction import most_likely_row
from arc_editor.paths import CONSTRAINTS_DIR
from arc_editor.robot import Sawyer
from arc_editor.scene import load_scene
from arc_editor.ui.controller import EditorController
from arc_editor.ui.skill_nodes import GHOSTS_NODE, PATH_NODE
from arc_editor.ui.state import values_equal


@pytest.fixture
def held_path(monkeypatch: pytest.MonkeyPatch) -> threading.Event:
    """The model job's path check waits for this event (set it to let the job finish)."""
    release = threading.Event()
    check = model_job.with_checked_path

    def held(*args: Any, **kwargs: Any) -> Any:
        assert release.wait(60), "the test never released the path check"
        return check(*args, **kwargs)

    monkeypatch.setattr(model_job, "with_checked_path", held)
    return release


def wait_for_new_ghosts(controller: EditorController, before: Any) -> None:
    """Drain the owner until the ghosts node is replaced (the early ghosts are posted)."""
    for _ in range(600):
        controller.skill.owner.drain()
        if controller.state[GHOSTS_NODE] is not before:
            return
        threading.Event().wait(0.05)
    raise AssertionError("the rebuilt skill's ghosts never came while its path was held")


def test_ghosts_show_the_new_model_while_its_path_is_checked(
    controller: EditorController, held_path: threading.Event
) -> None:
    skill = controller.skill
    editor = skill.editor
    skill.select_keyframe(6)
    cid = skill.add_constraint("height")
    skill.set_slider(cid, "reference_height", 0.30)
    skill.apply_constraint(cid, 6, 7)
    skill.wait_idle()  # the shown path's certification is in: it recolours the path no more
    old_model, old_path = editor.model, controller.state[PATH_NODE]
    before = controller.state[GHOSTS_NODE]
    future = skill.send_to_robot()
    wait_for_new_ghosts(controller, before)
    early = controller.state[GHOSTS_NODE]
    # the path is not in yet: the model on record, the path on screen and the future are old
    assert not future.done()
    assert editor.model is old_model and controller.state[PATH_NODE] is old_path
    assert editor.status.running
    assert skill.selected == 6  # a rebuild keeps the keyframes, so the selection stays
    held_path.set()
    assert future.result(timeout=60)
    skill.wait_idle()
    assert editor.model is not old_model
    assert controller.state[PATH_NODE] is not old_path
    installed = controller.state[GHOSTS_NODE]
    # the early ghosts were the installed skill's: same poses, colours, red flags
    assert values_equal(early.params, installed.params)
    positions = {g.keyframe: g.position for g in skill.ghost_table()}
    for waypoint in editor.reconstruction.waypoints:
        np.testing.assert_allclose(positions[waypoint.keyframe], waypoint.position)


def test_a_superseded_rebuild_draws_no_ghosts(
    controller: EditorController, held_path: threading.Event
) -> None:
    """Only the current job's ghosts are drawn: a job outdone by a newer send shows nothing of
    its own, even when its model comes in late."""
    skill = controller.skill
    editor = skill.editor
    stale_job = skill.owner.call(editor.begin_rebuild)  # never run: a newer send outdoes it
    cid = skill.add_constraint("height")
    skill.set_slider(cid, "reference_height", 0.30)
    skill.apply_constraint(cid, 6, 7)
    future = skill.send_to_robot()
    held_path.set()
    assert future.result(timeout=60), editor.status.last_error
    skill.wait_idle()
    shown = controller.state[GHOSTS_NODE]
    stale_model = stale_job.model.rebuild(
        constraints=stale_job.draft.constraints, robot=editor.robot
    )
    chosen = model_job.choose_waypoints(
        stale_model.keyframes,
        editor.robot,
        stale_model.constraints,
        stale_model.params,
        stale_model.seed,
        editor.scene,
    )
    show = skill._rebuilt(stale_job, stale_model, chosen)  # as on its worker
    assert show is not None
    skill.owner.call(show)
    assert controller.state[GHOSTS_NODE] is shown


def test_early_ghosts_flag_what_the_draft_says_when_they_are_drawn(
    controller: EditorController, held_path: threading.Event
) -> None:
    """The worker draws a rebuild's ghosts against the draft it was sent with; edited since,
    the owner recomputes their red flags against the draft as it is."""
    skill = controller.skill
    prepared: list[Any] = []
    prepare = skill.jobs.rebuilt
    assert prepare is not None

    def keep(*args: Any) -> Any:
        show = prepare(*args)
        prepared.append(show)
        return lambda: None  # shown below, after the edit

    skill.jobs.rebuilt = keep
    future = skill.send_to_robot()
    for _ in range(600):
        if prepared:
            break
        threading.Event().wait(0.05)
    assert prepared and prepared[0] is not None
    cid = skill.add_constraint("height")
    skill.set_slider(cid, "reference_height", 0.30)
    skill.apply_constraint(cid, 6, 7)  # keyframe 6's waypoint sits below it: red
    assert 6 in controller.state[GHOSTS_NODE].params["red"]
    skill.owner.call(prepared[0])  # the ghosts prepared before the edit, drawn after it
    flagged = {g.keyframe: g.violates for g in skill.ghost_table()}
    assert cid in flagged[6]
    assert 6 in controller.state[GHOSTS_NODE].params["red"]
    held_path.set()
    assert future.result(timeout=60)
    skill.wait_idle()


def test_most_likely_row_is_the_kde_argmax() -> None:
    """The ghosts' fallback pose: numpy gives the row sklearn's KDE scores highest where its tree
    is accurate (densities far from underflow, as on the real keyframes), and the row of the
    exact log-density everywhere (sklearn's tree overrates far points once they underflow)."""
    rng = np.random.default_rng(3)
    for trial in range(20):
        source = rng.normal(size=(int(rng.integers(5, 120)), 7))
        data = rng.normal(size=(int(rng.integers(1, 90)), 7))
        bandwidth = float(rng.uniform(0.6, 1.5))
        expected = int(np.argmax(fit_kde(source, bandwidth).score_samples(data)))
        assert most_likely_row(data, source, bandwidth) == expected, trial
        far, narrow = data * 3.0, bandwidth / 10
        exact = logsumexp(
            -((far[:, None, :] - source[None, :, :]) ** 2).sum(axis=2) / (2 * narrow**2), axis=1
        )
        assert most_likely_row(far, source, narrow) == int(np.argmax(exact)), trial


def test_most_likely_row_matches_sklearn_on_the_real_pouring_keyframes() -> None:
    folder = require_data("cairo_lfd", "ipd_pouring", "participant_1", what="ipd_pouring")
    demos, errors = load_demonstrations(find_demo_files(folder))
    assert demos and not errors
    skill = build_skill(demos, ConstraintSet.load(CONSTRAINTS_DIR / "pouring.json"), robot=Sawyer())
    bandwidth = skill.params.bandwidth
    for keyframe in skill.keyframes:
        scores = keyframe.kde(bandwidth).score_samples(keyframe.data)
        row = most_likely_row(keyframe.data, keyframe.kde_source, bandwidth)
        assert row == int(np.argmax(scores)), keyframe.index


def test_waypoints_are_sklearns_choice_on_the_real_pouring_keyframes(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The reconstruction picks its most likely valid sample in numpy: the same waypoint and
    reported log-likelihood as sklearn's argmax would give."""
    folder = require_data("cairo_lfd", "ipd_pouring", "participant_1", what="ipd_pouring")
    demos, _ = load_demonstrations(find_demo_files(folder))
    skill = build_skill(demos, ConstraintSet.load(CONSTRAINTS_DIR / "pouring.json"), robot=Sawyer())
    robot, scene = Sawyer(), load_scene("pouring")

    def by_sklearn(points: Any, source: Any, bandwidth: float) -> int:
        return int(np.argmax(fit_kde(source, bandwidth).score_samples(points)))

    args = (robot, skill.constraints, skill.params, skill.seed, scene, 0)
    active = [k for k in skill.keyframes if k.active]
    ours = [reconstruction._choose_waypoint(k, *args)[0] for k in active]
    monkeypatch.setattr(reconstruction, "most_likely_row", by_sklearn)
    theirs = [reconstruction._choose_waypoint(k, *args)[0] for k in active]
    assert any(w is not None for w in ours)
    for mine, reference in zip(ours, theirs, strict=True):
        assert (mine is None) == (reference is None)
        if mine is not None:
            np.testing.assert_array_equal(mine.q, reference.q)
            assert mine.log_likelihood == reference.log_likelihood
