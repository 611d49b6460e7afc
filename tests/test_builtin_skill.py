"""The skill the editor opens with by default: every keyframe feasible, every label true.

A newcomer's first view is ``arc-editor serve`` with no arguments; a red (infeasible) ghost there
reads as a broken demo, so the built-in demonstrations, their constraint set and the parameters
they are learnt with must give a skill whose every keyframe has a valid waypoint.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from arc_editor.constraints import ConstraintSet
from arc_editor.lfd.editing import SkillEditor
from arc_editor.workspace import (
    Workspace,
    builtin_constraints,
    builtin_learning_parameters,
    open_skill_editor,
    open_workspace,
)


@pytest.fixture(scope="module")
def workspace() -> Workspace:
    return open_workspace()


@pytest.fixture(scope="module")
def editor(workspace: Workspace) -> SkillEditor:
    """Built exactly as ``serve`` and ``snapshot`` build it with no arguments."""
    editor = open_skill_editor(workspace)
    assert editor is not None
    return editor


def test_the_builtin_skill_is_learnt_with_the_builtin_parameters(editor: SkillEditor) -> None:
    assert editor.model.params == builtin_learning_parameters()
    assert editor.model.params.inherit == "segment"


def test_no_keyframe_of_the_builtin_skill_is_infeasible(editor: SkillEditor) -> None:
    statuses = {k.index: k.status for k in editor.model.keyframes}
    assert set(statuses.values()) <= {"ok", "culled"}, statuses
    # The pour itself keeps keyframes of its own, not only its two boundaries.
    pour = [k for k in editor.model.active_keyframes if k.constraint_ids == {"over_receptacle"}]
    assert len(pour) >= 2


def test_every_active_keyframe_has_a_valid_waypoint(editor: SkillEditor) -> None:
    reconstruction = editor.reconstruction
    assert reconstruction is not None and reconstruction.success, reconstruction
    assert reconstruction.skipped == []
    assert reconstruction.compliance == 1.0
    assert reconstruction.collisions == 0
    drawn = {w.keyframe: w for w in reconstruction.waypoints}
    active = [k for k in editor.model.keyframes if k.status != "culled"]
    assert sorted(drawn) == [k.index for k in active]
    constraints = editor.model.constraints
    for keyframe in active:
        waypoint = drawn[keyframe.index]
        for constraint_id in keyframe.constraint_ids:
            ok = constraints[constraint_id].test(
                waypoint.position[None, :], waypoint.quaternion_wxyz[None, :]
            )
            assert ok.all(), f"keyframe {keyframe.index} violates {constraint_id}"


MARGINS: dict[str, dict[str, Any]] = {
    "upright": {"max_angle_deg": 10.0},  # built-in: 15°
    "clearance": {"reference_height": 0.2},  # built-in: 0.15 m
    "over_receptacle": {"radius": 0.06},  # built-in: 0.075 m
}
"""Each built-in constraint tightened: the demonstrator's labels must hold with this margin, so
relearning samples around the demonstrations are not rejected by noise."""


@pytest.mark.parametrize("tighten", [False, True], ids=["as-defined", "with-margin"])
def test_every_labelled_frame_satisfies_its_labels(workspace: Workspace, tighten: bool) -> None:
    constraints = ConstraintSet.load(builtin_constraints(workspace.scene.name))
    assert set(MARGINS) == set(constraints)
    assert workspace.demos
    for demo in workspace.demos:
        for constraint_id, constraint in constraints.items():
            if tighten:
                constraint = constraint.with_params(**MARGINS[constraint_id])
            labelled = np.array([constraint_id in ids for ids in demo.applied])
            assert labelled.any(), f"{demo.name}: no frame labelled {constraint_id}"
            ok = constraint.test(demo.positions[labelled], demo.quaternions_wxyz[labelled])
            assert ok.all(), (
                f"{demo.name}: {int(np.sum(~ok))} of {int(labelled.sum())} frames labelled "
                f"{constraint_id} violate it"
            )
