"""The editor's state under jobs, loads and bad sessions (reproductions of issue 10, items 3–8).

Races are driven by events, not sleeps: a stand-in rebuild or relearn waits on a gate that the
test opens once the competing command has been applied.
"""

from __future__ import annotations

import json
import threading
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
from editor_fixtures import make_controller

from arc_editor.errors import ArcEditorError
from arc_editor.lfd import model_job
from arc_editor.lfd.session import read_session
from arc_editor.ui.controller import EditorController

TIMEOUT_S = 60.0


@pytest.fixture
def session(tmp_path: Path) -> Iterator[EditorController]:
    ctl = make_controller(session=tmp_path / "a.json")
    yield ctl
    ctl.close()


def gate_rebuilds(ctl: EditorController) -> threading.Event:
    """Make the model's next rebuilds wait until the returned event is set."""
    gate = threading.Event()
    model = ctl.skill.editor.model
    original = model.rebuild

    def held(**kwargs: Any) -> Any:
        assert gate.wait(TIMEOUT_S)
        return original(**kwargs)

    model.rebuild = held  # type: ignore[method-assign]
    return gate


def gate_relearns(monkeypatch: pytest.MonkeyPatch) -> tuple[threading.Event, threading.Event]:
    """Make relearns wait: (started, release)."""
    started, release = threading.Event(), threading.Event()
    original = model_job.build_skill

    def held(*args: Any, **kwargs: Any) -> Any:
        started.set()
        assert release.wait(TIMEOUT_S)
        return original(*args, **kwargs)

    monkeypatch.setattr(model_job, "build_skill", held)
    return started, release


def saved_constraints(path: Path) -> list[str]:
    payload = json.loads(path.read_text())
    return [c["id"] for c in payload["draft"]["constraints"]["constraints"]]


def test_load_during_a_rebuild_never_mixes_two_sessions(tmp_path: Path) -> None:
    """Item 3: a rebuild of session A finishing after session B was loaded changes nothing."""
    b_path = tmp_path / "b.json"
    other = make_controller(session=b_path)
    try:
        other.skill.add_constraint("over_under")  # session B: its own draft, autosaved
        b_draft = other.skill.editor.draft
    finally:
        other.close()
    ctl = make_controller(session=tmp_path / "a.json")
    try:
        skill = ctl.skill
        gate = gate_rebuilds(ctl)
        cid = skill.add_constraint("height")
        skill.apply_constraint(cid, 6)
        running = skill.send_to_robot()  # A's rebuild, held
        skill.load(b_path)
        assert skill.editor.draft == b_draft
        loaded_model = skill.editor.model
        gate.set()
        assert running.result(TIMEOUT_S) is False  # superseded by the load
        ctl.owner.drain()
        assert skill.editor.model is loaded_model and skill.editor.draft == b_draft
        model, draft, *_ = read_session(b_path)
        assert draft == b_draft and cid not in model.constraints  # B's file is B's
        assert not skill.editor.status.running
    finally:
        ctl.close()


def test_an_edit_during_a_relearn_is_kept(
    session: EditorController, monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    """Item 5: the relearn stands down instead of replacing the edited draft."""
    skill = session.skill
    started, release = gate_relearns(monkeypatch)
    before = skill.editor.model
    running = session.set_demo_training(0, False)
    assert started.wait(TIMEOUT_S)
    assert session.state.gui["demos"]["pending"]  # the list shows what was asked
    assert not session.state.gui["demos"]["rows"][0]["in_training"]
    cid = skill.add_constraint("height")  # the edit, made while relearning
    release.set()
    assert running.result(TIMEOUT_S) is False
    assert cid in skill.editor.draft.constraints and skill.editor.model is before
    assert session.notifications[-1][0] == "Relearn dropped"
    assert not skill.editor.status.running
    assert session.state.gui["demos"]["rows"][0]["in_training"]  # not applied, and shown so
    assert cid in saved_constraints(tmp_path / "a.json")
    assert skill.undo() and cid not in skill.editor.draft.constraints  # history intact


def test_a_relearn_superseded_by_a_send_changes_nothing(
    session: EditorController, monkeypatch: pytest.MonkeyPatch
) -> None:
    skill = session.skill
    started, release = gate_relearns(monkeypatch)
    running = skill.relearn()
    assert started.wait(TIMEOUT_S)
    cid = skill.add_constraint("height")
    skill.apply_constraint(cid, 6)
    sent = skill.send_to_robot()
    assert running.result(TIMEOUT_S) is False  # superseded at once
    assert sent.result(TIMEOUT_S) is True
    rebuilt = skill.editor.model
    release.set()
    skill.wait_idle()
    session.owner.drain()
    assert skill.editor.model is rebuilt  # the relearn's model was never installed
    assert cid in skill.editor.model.keyframe(6).constraint_ids
    assert 6 in skill.editor.draft.assignments and cid in skill.editor.draft.assignments[6]


def test_a_relearn_is_one_undoable_step(session: EditorController) -> None:
    skill = session.skill
    before, draft = skill.editor.model, skill.editor.draft
    last = len(session.demos) - 1
    assert session.set_demo_training(last, False).result(TIMEOUT_S) is True
    relearnt = skill.editor.model
    assert relearnt is not before and len(relearnt.demos) == len(before.demos) - 1
    assert f"−{session.demo_names()[last]}" in skill.editor.status.message
    assert skill.undo()
    assert skill.editor.model is before and skill.editor.draft == draft
    assert skill.redo() and skill.editor.model is relearnt


def test_undoing_a_relearn_supersedes_a_running_rebuild(session: EditorController) -> None:
    """The model changes under a running Send: its result must drop and its progress end."""
    skill = session.skill
    assert session.set_demo_training(len(session.demos) - 1, False).result(TIMEOUT_S) is True
    relearnt = skill.editor.model
    gate = gate_rebuilds(session)
    cid = skill.add_constraint("height")
    skill.apply_constraint(cid, 6)
    running = skill.send_to_robot()
    assert session.state.gui["skill"]["rebuild"]["running"]
    assert skill.undo() and skill.undo()  # the application and the new constraint
    assert skill.editor.model is relearnt
    assert skill.undo()  # ... and the relearn: the previous model is back
    assert skill.editor.model is not relearnt
    assert running.result(TIMEOUT_S) is False  # superseded at once
    assert not session.state.gui["skill"]["rebuild"]["running"]
    gate.set()
    skill.wait_idle()
    session.owner.drain()
    assert skill.editor.model is not relearnt and not skill.editor.status.running


def test_a_job_failing_with_any_exception_ends_its_progress(
    session: EditorController, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Item 7: a bug (not our own error type) in a relearn still ends the progress bar."""

    def broken(*args: Any, **kwargs: Any) -> Any:
        raise ZeroDivisionError("a bug in learning")

    monkeypatch.setattr(model_job, "build_skill", broken)
    skill = session.skill
    model = skill.editor.model
    assert skill.relearn().result(TIMEOUT_S) is False
    gui = session.state.gui["skill"]["rebuild"]
    assert not gui["running"] and "ZeroDivisionError" in gui["error"]
    title, body = session.notifications[-1]
    assert title == "Relearn failed" and body.startswith("ZeroDivisionError: a bug in learning")
    assert "demonstrations in training are unchanged" in body
    assert skill.editor.model is model


def write_session_with(path: Path, source: Path, change: Callable[[dict], None]) -> None:
    payload = json.loads(source.read_text())
    change(payload)
    path.write_text(json.dumps(payload))
    for arrays in source.parent.glob(f"{source.stem}.*.npz"):  # the arrays it names
        (path.parent / arrays.name.replace(source.stem, path.stem, 1)).write_bytes(
            arrays.read_bytes()
        )
    payload = json.loads(path.read_text())
    name = payload["skill"]["arrays"]["file"]
    payload["skill"]["arrays"]["file"] = name.replace(source.stem, path.stem, 1)
    path.write_text(json.dumps(payload))


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        (
            lambda p: p["draft"]["assignments"].update({"999": []}),
            "draft.assignments.999: a keyframe of the skill",
        ),
        (
            lambda p: p["draft"]["assignments"].update({"6": "upright"}),
            "draft.assignments.6: expected a list of constraint ids",
        ),
        (
            lambda p: p["draft"]["assignments"].update({"6": ["no_such_constraint"]}),
            "unknown: no_such_constraint",
        ),
        (lambda p: p.update(draft=[]), "draft: expected an object"),
        (
            lambda p: p["skill"].update(keyframes="many"),
            "bad.json: skill.keyframes: expected a list",
        ),
        (lambda p: p.update(version=9), "version"),
    ],
    ids=["unknown-keyframe", "string-for-list", "unknown-id", "draft-list", "skill", "version"],
)
def test_a_bad_session_changes_nothing(
    session: EditorController,
    tmp_path: Path,
    change: Callable[[dict], None],
    expected: str,
) -> None:
    """Items 6 and 8: the load fails whole, and the next edit goes to the previous session."""
    skill = session.skill
    skill.add_constraint("height")  # autosaved to a.json
    current = tmp_path / "a.json"
    bad = tmp_path / "bad.json"
    write_session_with(bad, current, change)
    bad_text = bad.read_text()
    model, draft, recon = skill.editor.model, skill.editor.draft, skill.editor.reconstruction
    with pytest.raises(ArcEditorError, match=expected):
        skill.load(bad)
    assert (skill.editor.model, skill.editor.draft) == (model, draft)
    assert skill.editor.reconstruction is recon and skill.session_path == current
    cid = skill.add_constraint("over_under")  # the next edit autosaves to a.json, not bad.json
    assert bad.read_text() == bad_text
    assert cid in saved_constraints(current)


def test_version_1_sessions_still_load(session: EditorController, tmp_path: Path) -> None:
    """The previous layout: ``session.json`` naming a sibling ``session.skill.json``."""
    from arc_editor.lfd import save_skill

    skill = session.skill
    cid = skill.add_constraint("height")
    old = tmp_path / "old.json"
    save_skill(skill.editor.model, tmp_path / "old.skill.json")
    old.write_text(
        json.dumps(
            {
                "schema": "arc-editor/session",
                "version": 1,
                "skill": "old.skill.json",
                "draft": skill.editor.draft.to_json(),
            }
        )
    )
    other = make_controller()
    try:
        other.skill.load(old)
        assert cid in other.skill.editor.draft.constraints
        other.skill.add_constraint("over_under")  # autosaves in the current version
        assert json.loads(old.read_text())["version"] == 3
        assert read_session(old).draft == other.skill.editor.draft
    finally:
        other.close()
