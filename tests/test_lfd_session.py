"""Session files in the core, without the editor: round trip, arrays reuse, transactions."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from skill_fixtures import small_skill

from arc_editor.lfd.draft import Draft, DraftError
from arc_editor.lfd.session import SessionFileError, SessionWriter, load_session, read_session
from arc_editor.lfd.skill_file import SkillFileError
from arc_editor.robot import Sawyer


def test_round_trip_reuses_the_arrays_of_an_unchanged_model(robot: Sawyer, tmp_path: Path) -> None:
    skill = small_skill(robot)
    path = tmp_path / "s.json"
    writer = SessionWriter()
    draft = Draft.of(skill)
    writer.save(path, skill, draft)
    first = sorted(p.name for p in tmp_path.glob("*.npz"))
    arrays = tmp_path / first[0]
    stamp = arrays.stat().st_mtime_ns
    index = skill.keyframes[0].index
    edited = Draft(draft.constraints, {**draft.assignments, index: frozenset()})
    writer.save(path, skill, edited)  # a draft-only edit: the arrays are not written again
    assert sorted(p.name for p in tmp_path.glob("*.npz")) == first
    assert arrays.stat().st_mtime_ns == stamp
    model, loaded_draft, *_ = read_session(path)
    assert loaded_draft == edited
    assert [k.index for k in model.keyframes] == [k.index for k in skill.keyframes]
    loaded = load_session(path, robot)
    assert loaded.reconstruction.success and loaded.path == path


def test_a_new_model_replaces_its_arrays_after_the_commit(robot: Sawyer, tmp_path: Path) -> None:
    skill = small_skill(robot)
    other = small_skill(robot, seed=1)
    path = tmp_path / "s.json"
    SessionWriter().save(path, skill, Draft.of(skill))
    (before,) = [p.name for p in tmp_path.glob("*.npz")]
    SessionWriter().save(path, other, Draft.of(other))
    names = [p.name for p in tmp_path.glob("*.npz")]
    assert names == [json.loads(path.read_text())["skill"]["arrays"]["file"]]
    assert names != [before]  # the old arrays went once nothing named them


def test_missing_arrays_and_foreign_files_are_named(robot: Sawyer, tmp_path: Path) -> None:
    skill = small_skill(robot)
    path = tmp_path / "s.json"
    SessionWriter().save(path, skill, Draft.of(skill))
    payload = json.loads(path.read_text())
    for npz in tmp_path.glob("*.npz"):
        npz.unlink()
    with pytest.raises(SkillFileError, match=r"s\.[0-9a-f]{16}\.npz"):
        read_session(path)  # names the arrays file it needs
    path.write_text(json.dumps({**payload, "schema": "arc-editor/skill"}))
    with pytest.raises(SessionFileError, match="schema"):
        read_session(path)
    path.write_text(json.dumps({**payload, "version": 1, "skill": "../elsewhere.json"}))
    with pytest.raises(SessionFileError, match="skill: the name of a skill file beside"):
        read_session(path)


def test_a_draft_is_checked_against_its_skill(robot: Sawyer) -> None:
    skill = small_skill(robot)
    draft = Draft.of(skill)
    with pytest.raises(DraftError, match=r"draft\.assignments\.999"):
        Draft(draft.constraints, {**draft.assignments, 999: frozenset()}).check_fits(skill)
    with pytest.raises(DraftError, match="a list of constraint ids"):
        Draft.from_json({**draft.to_json(), "assignments": {"0": "upright"}})
    with pytest.raises(DraftError, match="a keyframe index"):
        Draft.from_json({**draft.to_json(), "assignments": {"-1": []}})
