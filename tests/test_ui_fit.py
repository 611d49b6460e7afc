"""Fit to labels in the editor: the proposal shown, applied to the draft as one undoable edit."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from editor_fixtures import make_controller
from real_data import require_data

from arc_editor.constraints import load_cairo_config
from arc_editor.demos import find_demo_files, load_demonstrations
from arc_editor.lfd import build_skill
from arc_editor.lfd.editing import SkillEditor
from arc_editor.robot import Sawyer
from arc_editor.scene import load_scene
from arc_editor.ui.controller import EditorController

TIMEOUT_S = 120.0


def test_fit_on_the_built_in_skill_is_one_undoable_draft_edit() -> None:
    ctl = make_controller()
    skill = ctl.skill
    try:
        before = skill.editor.draft.constraints
        report = skill.fit_to_labels()
        changed = [e for e in report.entries if e.fitted and e.new_params != e.old_params]
        assert changed, [e.note for e in report.entries]
        assert skill.editor.draft.constraints == report.constraints
        assert ctl.state.gui["skill"]["dirty"]  # a draft edit: Send to Robot rebuilds with it
        title, body = ctl.notifications[-1]
        assert title == "Fitted to labels"
        for entry in changed:
            assert f"{entry.constraint_id}: admits {entry.admitted_current} → " in body
            assert entry.admitted_fitted >= entry.admitted_current
        assert skill.undo() and skill.editor.draft.constraints == before  # one step back
        assert skill.redo() and skill.editor.draft.constraints == report.constraints
        assert skill.send_to_robot().result(TIMEOUT_S)
        assert skill.editor.model.constraints == report.constraints
    finally:
        ctl.close()


@pytest.fixture(scope="module")
def cup_pour_editor() -> Iterator[EditorController]:
    root = require_data("cairo_lfd", "cup_pour_repair")
    demos, errors = load_demonstrations(
        [*find_demo_files(root / "constrained"), *find_demo_files(root / "poor")]
    )
    assert not errors
    robot, scene = Sawyer(), load_scene("cup_pour")
    constraints = load_cairo_config(root / "config.json.gz")
    model = build_skill(demos, constraints, robot=robot, scene_name="cup_pour")
    editor = SkillEditor(model, robot, scene)
    ctl = EditorController(robot, scene, demos, skill_editor=editor)
    yield ctl
    ctl.close()


def test_fit_repairs_the_cup_pour_config_as_recorded(cup_pour_editor: EditorController) -> None:
    """The recorded 5° upright admits 53 of the 652 labelled frames; the fit widens it to the
    quantile plus margin (≈ 14°) and the rebuilt skill carries it."""
    skill = cup_pour_editor.skill
    report = skill.fit_to_labels()
    upright = next(e for e in report.entries if e.template == "orientation")
    assert (upright.labelled_frames, upright.admitted_current) == (652, 53)
    assert upright.admitted_fitted >= 0.95 * 652
    angle = upright.new_params["max_angle_deg"]
    assert 12.0 < angle < 17.0 and upright.old_params["max_angle_deg"] == 5.0
    assert "max_angle_deg 5 → " in cup_pour_editor.notifications[-1][1]
    assert skill.send_to_robot().result(TIMEOUT_S)
    fitted = skill.editor.model.constraints[upright.constraint_id]
    assert fitted.params()["max_angle_deg"] == pytest.approx(angle)
