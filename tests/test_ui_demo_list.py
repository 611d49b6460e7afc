"""The demonstration list as a person manages it: tick in or out of training, rename, remove,
undo — and the session file that remembers it (issue 11, item 3)."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from types import SimpleNamespace

import pytest
from editor_fixtures import make_controller

from arc_editor.errors import LfdError
from arc_editor.lfd.model_job import relearn_summary
from arc_editor.lfd.session import read_session
from arc_editor.ui.controller import EditorController

TIMEOUT_S = 60.0


@pytest.fixture
def ctl(tmp_path: Path) -> Iterator[EditorController]:
    controller = make_controller(session=tmp_path / "s.json")
    yield controller
    controller.close()


def rows(ctl: EditorController) -> list[dict]:
    return ctl.state.gui["demos"]["rows"]


def saved(path: Path) -> list[dict]:
    return json.loads(path.read_text())["demos"]


def test_ticking_a_demo_out_relearns_and_undo_brings_model_and_tick_back(
    ctl: EditorController, tmp_path: Path
) -> None:
    skill = ctl.skill
    before = skill.editor.model
    name = ctl.demo_names()[2]
    assert ctl.set_demo_training(2, False).result(TIMEOUT_S) is True
    after = skill.editor.model
    assert after is not before and name not in [d.name for d in after.demos]
    assert [r["in_training"] for r in rows(ctl)].count(False) == 1 and not rows(ctl)[2][
        "in_training"
    ]
    message = skill.editor.status.message
    assert message.startswith(f"relearnt from {len(before.demos) - 1} demonstrations (−{name})")
    assert ctl.notifications[-1] == ("Relearnt", message)
    assert saved(tmp_path / "s.json")[2]["in_training"] is False  # autosaved with the model
    assert skill.undo()
    assert skill.editor.model is before and rows(ctl)[2]["in_training"]
    assert saved(tmp_path / "s.json")[2]["in_training"] is True
    assert skill.redo() and skill.editor.model is after and not rows(ctl)[2]["in_training"]
    assert ctl.set_demo_training(2, False).result(TIMEOUT_S) is True  # no change: no relearn
    assert skill.editor.model is after


def test_the_last_demo_in_training_cannot_be_ticked_out(ctl: EditorController) -> None:
    for index in range(1, len(ctl.demos)):
        assert ctl.set_demo_training(index, False).result(TIMEOUT_S) is True
    model = ctl.skill.editor.model
    with pytest.raises(LfdError, match="keep at least one in training"):
        ctl.set_demo_training(0, False)
    assert ctl.skill.editor.model is model and rows(ctl)[0]["in_training"]
    assert len(model.demos) == 1


def test_rename_is_an_undoable_edit_seen_everywhere(ctl: EditorController, tmp_path: Path) -> None:
    old = ctl.demo_names()[1]
    ctl.select_demo(1)
    ctl.rename_demo(1, "slow pour / left")
    assert ctl.demo_names()[1] == "slow pour / left" and rows(ctl)[1]["name"] == "slow pour / left"
    assert ctl.state.gui["playback"]["demo"] == "slow pour / left"
    path_nodes = sorted(n for n in ctl.state.nodes if n.startswith("/demos/"))
    assert "/demos/01_slow_pour___left/path" in path_nodes  # one node, a safe name
    assert len(path_nodes) == len(ctl.demos)
    assert saved(tmp_path / "s.json")[1]["name"] == "slow pour / left"
    with pytest.raises(LfdError, match="already called"):
        ctl.rename_demo(1, ctl.demo_names()[0])
    assert ctl.skill.undo() and ctl.demo_names()[1] == old
    assert ctl.skill.editor.model.demos[1].name == old  # a rename never relearns


def test_remove_takes_it_off_the_list_not_off_the_disk(
    ctl: EditorController, tmp_path: Path
) -> None:
    skill = ctl.skill
    count = len(ctl.demos)
    file = skill.editor.demos.entries[-1].file
    assert ctl.remove_demo(count - 1).result(TIMEOUT_S) is True  # it trains: a relearn
    assert len(ctl.demos) == count - 1 and len(skill.editor.model.demos) == count - 1
    assert file is not None and file.is_file()
    assert len([n for n in ctl.state.nodes if n.startswith("/demos/")]) == count - 1
    assert ctl.set_demo_training(0, False).result(TIMEOUT_S) is True
    model = skill.editor.model
    assert ctl.remove_demo(0).result(TIMEOUT_S) is True  # not in training: at once
    assert skill.editor.model is model and len(ctl.demos) == count - 2
    assert skill.undo() and len(ctl.demos) == count - 1  # one step each, in reverse
    assert skill.undo() and rows(ctl)[0]["in_training"]
    assert skill.undo() and len(ctl.demos) == count and len(skill.editor.model.demos) == count


def test_the_session_file_restores_the_list(ctl: EditorController, tmp_path: Path) -> None:
    ctl.rename_demo(0, "first")
    assert ctl.set_demo_training(1, False).result(TIMEOUT_S) is True
    listed = read_session(tmp_path / "s.json").demos
    assert listed is not None and listed.get("d1").name == "first"
    assert listed.training_keys == ctl.skill.editor.demos.training_keys
    other = make_controller()
    try:
        other.skill.load(tmp_path / "s.json")
        assert other.demo_names() == ctl.demo_names()
        assert [r["in_training"] for r in rows(other)] == [r["in_training"] for r in rows(ctl)]
        assert other.skill.editor.model.demos == ctl.skill.editor.model.demos
    finally:
        other.close()


def test_a_version_2_session_keeps_the_open_list_and_ticks_what_its_skill_learnt(
    ctl: EditorController, tmp_path: Path
) -> None:
    assert ctl.set_demo_training(1, False).result(TIMEOUT_S) is True
    payload = json.loads((tmp_path / "s.json").read_text())
    payload["version"] = 2
    del payload["demos"]
    (tmp_path / "s.json").write_text(json.dumps(payload))
    other = make_controller()
    try:
        names = other.demo_names()
        other.skill.load(tmp_path / "s.json")
        assert other.demo_names() == names
        assert [r["in_training"] for r in rows(other)] == [i != 1 for i in range(len(names))]
    finally:
        other.close()


def test_a_listed_demo_whose_file_is_gone_is_named_on_load(
    ctl: EditorController, tmp_path: Path
) -> None:
    ctl.skill.save()
    payload = json.loads((tmp_path / "s.json").read_text())
    payload["demos"][0]["file"] = "gone/nowhere.json"
    payload["demos"][0]["absolute"] = str(tmp_path / "gone" / "nowhere.json")
    payload["demos"][0]["name"] = "renamed away"  # not in the open list under this name either
    (tmp_path / "s.json").write_text(json.dumps(payload))
    other = make_controller()
    try:
        other.skill.load(tmp_path / "s.json")
        assert len(other.demos) == len(ctl.demos) - 1
        title, body = other.notifications[-1]
        assert title == "Demonstrations missing"
        assert str(tmp_path / "s.json") in body and "renamed away" in body
        assert "nowhere.json does not exist" in body
    finally:
        other.close()


def test_relearn_summary_says_when_the_keyframe_structure_changed(ctl: EditorController) -> None:
    listed = ctl.skill.editor.demos
    fewer = listed.with_training("d2", False)
    skill = SimpleNamespace(keyframes=[0] * 13)
    other = SimpleNamespace(keyframes=[0] * 10)
    text = relearn_summary(skill, other, listed, fewer)  # type: ignore[arg-type]
    assert text == (
        f"relearnt from {len(listed) - 1} demonstrations (−{listed.get('d2').name}): "
        "keyframes 13 → 10 (the keyframe structure changed)"
    )
    assert relearn_summary(skill, skill, fewer, listed).endswith(": 13 keyframes, as before")  # type: ignore[arg-type]
