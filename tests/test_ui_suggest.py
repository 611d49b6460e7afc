"""Suggest in the editor: suggestions from the training demonstrations, applied as one edit."""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path

import pytest
from browser import free_port
from editor_fixtures import make_controller

from arc_editor.constraints.orientation import OrientationConstraint
from arc_editor.constraints.suggest import (
    Suggestion,
    SuggestOptions,
    demo_names,
    span_mask,
    suggest_constraints,
)
from arc_editor.errors import LfdError
from arc_editor.geometry import vector_angle
from arc_editor.ui.app import EditorApp
from arc_editor.ui.controller import EditorController
from arc_editor.ui.skill_controller import SkillController
from arc_editor.ui.skill_gui import NO_SUGGESTION
from arc_editor.ui.skill_view import keyframe_ranges

TIMEOUT_S = 120.0


@pytest.fixture
def ctl() -> Iterator[EditorController]:
    controller = make_controller()
    yield controller
    controller.close()


def offered(skill: SkillController) -> list[str]:
    return list(skill.gui_state()["suggestions"]["labels"])


def within_spans(skill: SkillController, suggestion: Suggestion) -> dict[int, bool]:
    """Per keyframe: whether every demonstration's frames at its window's steps lie in the
    suggestion's spans (what "its window falls within the spans" means)."""
    demos = skill.editor.demos.training()
    model = skill.editor.model
    inside = {}
    for keyframe in model.keyframes:
        inside[keyframe.index] = all(
            span_mask(suggestion.frames[name], demo.n_frames)[indices[keyframe.spec.steps]].all()
            for name, demo, indices in zip(
                demo_names(demos), demos, model.alignment.indices, strict=True
            )
        )
    return inside


def test_suggest_finds_upright_and_apply_updates_it_on_its_keyframes_in_one_undo(
    ctl: EditorController,
) -> None:
    skill = ctl.skill
    assert skill is not None
    assert skill.suggest().result(TIMEOUT_S)
    labels = offered(skill)
    assert (
        ctl.notifications[-1][0] == "Suggestions"
        and f"{len(labels)} found" in (ctl.notifications[-1][1])
    )
    index = next(i for i, label in enumerate(labels) if label.endswith("updates upright"))
    suggestion = skill.suggestions.offered[index]
    upright = skill.editor.draft.constraints["upright"]
    assert isinstance(suggestion.constraint, OrientationConstraint)
    assert suggestion.constraint.axis == upright.axis == "x"
    angle = math.degrees(
        float(vector_angle(suggestion.constraint.reference_axis, upright.reference_axis))
    )
    assert angle < 5.0 and suggestion.support == 1.0
    angle_deg = suggestion.constraint.max_angle_deg
    assert labels[index] == (
        f"s{index + 1} orientation: tool x within {angle_deg:.1f}° · support 100% · updates upright"
    )

    before, history = skill.editor.draft, skill.editor.can_undo
    applied = skill.apply_suggestion(index)
    draft = skill.editor.draft
    inside = within_spans(skill, suggestion)
    assert applied.constraint_id == "upright" and applied.replaced == upright
    assert applied.keyframes == [k for k, ok in inside.items() if ok]
    assert applied.keyframes and not all(inside.values())  # some keyframes, not every one
    assert set(draft.constraints) == set(before.constraints)  # updated, not duplicated
    assert draft.constraints["upright"].params() == suggestion.constraint.params()
    for index_, ids in draft.assignments.items():
        kept = before.assignments[index_]
        assert ids == (kept | {"upright"} if index_ in applied.keyframes else kept)
    title, body = ctl.notifications[-1]
    assert title == "Suggestion applied"
    assert body.startswith("updated upright (max_angle_deg 15 → ")
    assert f"on keyframes {keyframe_ranges(applied.keyframes)} —" in body
    assert ctl.state.gui["skill"]["dirty"] and skill.editing == "upright"

    assert skill.undo()  # ONE step restores constraints and assignments exactly
    assert skill.editor.draft == before and skill.editor.can_undo == history


def test_a_new_suggestion_gets_a_fresh_id_and_applying_it_again_updates_it(
    ctl: EditorController,
) -> None:
    skill = ctl.skill
    assert skill is not None
    assert skill.suggest().result(TIMEOUT_S)
    index = next(i for i, label in enumerate(offered(skill)) if label.endswith(" · new"))
    suggestion = skill.suggestions.offered[index]
    template = suggestion.constraint.template
    count = len(skill.editor.draft.constraints)
    first = skill.apply_suggestion(index)
    assert first.constraint_id == f"{template}_1" and first.replaced is None
    assert len(skill.editor.draft.constraints) == count + 1
    assert ctl.notifications[-1][1].startswith(f"added {template}_1 ({template}: ")
    assert offered(skill)[index].endswith(f"updates {template}_1")  # labelled against the draft

    again = skill.apply_suggestion(index)  # the same suggestion: nothing new, no duplicate
    assert not again.changed and ctl.notifications[-1][0] == "Already applied"
    assert len(skill.editor.draft.constraints) == count + 1

    # Suggest with a wider cone: the same axis' suggestion, other values, updates that one.
    applied_draft = skill.editor.draft
    assert skill.suggest(SuggestOptions(angle_deg=30.0)).result(TIMEOUT_S)
    label = next(x for x in offered(skill) if x.endswith(f"updates {template}_1"))
    wider = skill.suggestions.offered[offered(skill).index(label)]
    assert wider.constraint.params() != suggestion.constraint.params()
    second = skill.apply_suggestion(offered(skill).index(label))
    assert second.changed and second.constraint_id == f"{template}_1"
    assert len(skill.editor.draft.constraints) == count + 1
    assert skill.editor.draft.constraints[f"{template}_1"].params() == wider.constraint.params()
    assert skill.undo() and skill.editor.draft == applied_draft

    assert skill.send_to_robot().result(TIMEOUT_S)  # the draft's new constraint is relearnt
    model = skill.editor.model
    assert f"{template}_1" in model.constraints
    for keyframe in first.keyframes:
        assert f"{template}_1" in model.keyframe(keyframe).constraint_ids


def test_two_rapid_suggest_calls_offer_only_the_latest_result(ctl: EditorController) -> None:
    skill = ctl.skill
    assert skill is not None
    wide = SuggestOptions(angle_deg=30.0)
    # Both started in one owner command: the first run cannot finish in between.
    older, newer = ctl.owner.call(lambda: (skill.suggest(), skill.suggest(wide)))
    assert newer.result(TIMEOUT_S) is True and older.result(TIMEOUT_S) is False
    skill.wait_idle(TIMEOUT_S)
    ctl.owner.drain()  # the older run's result has come back by now, and was dropped
    demos = skill.editor.demos.training()
    config = skill.editor.draft.constraints
    expected = suggest_constraints(demos, config=config, options=wide)
    default = suggest_constraints(demos, config=config)
    got = [s.to_json() for s in skill.suggestions.offered]
    assert got == [s.to_json() for s in expected]
    assert got != [s.to_json() for s in default]  # the older run's would differ
    assert [t for t, _ in ctl.notifications].count("Suggestions") == 1
    assert not skill.gui_state()["suggestions"]["running"]


def test_apply_needs_a_current_suggestion(ctl: EditorController) -> None:
    skill = ctl.skill
    assert skill is not None
    with pytest.raises(LfdError, match="press Suggest first"):
        skill.apply_suggestion(0)
    assert skill.suggest().result(TIMEOUT_S)
    key = skill.editor.demos.entries[0].key
    assert skill.set_demo_training(key, False).result(TIMEOUT_S)  # relearnt without it
    relearnt = skill.editor.draft
    assert offered(skill) == []  # found in other demonstrations: no longer offered
    with pytest.raises(LfdError, match="changed since Suggest"):
        skill.apply_suggestion(0)
    assert skill.editor.draft is relearnt
    assert skill.undo() and offered(skill)  # the list they were found in is back


def test_the_constraints_folder_offers_the_suggestions_and_applies_the_chosen_one(
    tmp_path: Path,
) -> None:
    """The widgets (a viser server, no browser): Suggest fills the dropdown, the chosen number
    is applied, and a label turns from ``new`` to ``updates …``."""
    app = EditorApp(make_controller(), port=free_port(), workspace=tmp_path)
    try:
        panels, skill = app.panels, app.controller.skill
        assert panels is not None and skill is not None
        app.sync()
        assert tuple(panels.suggestion.options) == (NO_SUGGESTION,)
        assert panels.apply_suggestion_button.disabled
        assert skill.suggest().result(TIMEOUT_S)
        app.sync()
        labels = offered(skill)
        assert tuple(panels.suggestion.options) == tuple(labels)
        assert not panels.apply_suggestion_button.disabled
        chosen = next(label for label in labels if label.endswith(" · new"))
        panels.suggestion.value = chosen
        app.owner.call(panels._apply_suggestion)
        template = chosen.split(" ")[1].rstrip(":")
        assert f"{template}_1" in skill.editor.draft.constraints
        app.sync()
        number = chosen.split(" ")[0]
        assert panels.suggestion.value.startswith(f"{number} ")  # kept by its number
        assert panels.suggestion.value.endswith(f"updates {template}_1")
    finally:
        app.stop()
