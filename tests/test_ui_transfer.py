"""The transfer case study (thesis §2.3.3) in the editor: see why there is no path, repair it.

A skill taught with grasp A, its upright constraint stated about grasp B's vertical axis: a
boundary keyframe has no valid sample, and the editor must say so (which keyframe, which
constraint, 0 valid samples). Adding one grasp-B demonstration file through the Scene tab's
Add file path relearns it into a compliant skill; Undo brings the infeasible model back.
Few, short scripted demonstrations keep it quick (two grasp-A, one grasp-B).
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
from browser import free_port

from arc_editor.constraints import ConstraintSet
from arc_editor.demogen import generate_pouring_demos, orientation_for_grasp
from arc_editor.demos.io import save_demonstration
from arc_editor.errors import PathOutsideWorkspaceError
from arc_editor.lfd import build_skill
from arc_editor.lfd.editing import SkillEditor
from arc_editor.robot import Sawyer
from arc_editor.scene import load_scene
from arc_editor.ui.app import EditorApp
from arc_editor.ui.controller import EditorController
from arc_editor.workspace import builtin_constraints, builtin_learning_parameters

GRASP_A_DEMOS = 2
SEED = 0
TIMEOUT_S = 120.0


@pytest.fixture
def transfer(robot: Sawyer, tmp_path: Path) -> Iterator[tuple[EditorController, Path]]:
    """An editor on grasp-A demonstrations with upright stated for grasp B, and a grasp-B
    demonstration saved to a file."""
    scene = load_scene("pouring")
    receptacle = scene.points["receptacle"].position[:2]
    grasp_a = generate_pouring_demos(
        robot, scene, count=GRASP_A_DEMOS, seed=SEED, receptacle_xy=receptacle
    )
    (grasp_b,) = generate_pouring_demos(
        robot, scene, count=1, seed=SEED + 1, receptacle_xy=receptacle, grasp="b"
    )
    taught = ConstraintSet.load(builtin_constraints("pouring"))
    stated = taught.with_constraint(orientation_for_grasp(taught["upright"], "b"))
    model = build_skill(
        grasp_a,
        stated,
        robot=robot,
        seed=SEED,
        params=builtin_learning_parameters(),
        scene_name="pouring",
    )
    ctl = EditorController(robot, scene, grasp_a, skill_editor=SkillEditor(model, robot, scene))
    yield ctl, save_demonstration(grasp_b, tmp_path / "grasp_b.json")
    ctl.close()


def test_the_infeasible_boundary_is_shown_and_one_added_file_repairs_it(
    transfer: tuple[EditorController, Path], tmp_path: Path
) -> None:
    ctl, grasp_b_file = transfer
    skill = ctl.skill
    assert skill is not None
    infeasible = skill.editor.model
    samples = infeasible.params.relearn_samples

    # The editor names the boundary keyframe, the constraint and 0 valid samples.
    path = ctl.state.gui["skill"]["path"]
    failing = path["failing"]
    assert not path["success"] and failing is not None
    assert f"boundary keyframe {failing} is infeasible" in path["reason"]
    keyframe = infeasible.keyframe(failing)
    assert (keyframe.kind, keyframe.status, keyframe.worst_constraint()) == (
        "boundary",
        "infeasible",
        "upright",
    )
    ghost = next(g for g in skill.ghost_table() if g.keyframe == failing)
    assert ghost.state == "skipped" and "upright" in ghost.violates
    skill.select_keyframe(failing)
    sentence = ctl.state.gui["skill"]["selected_info"]
    assert "**infeasible boundary**" in sentence and "**no path**" in sentence
    assert f"0 of {samples} relearning samples satisfy its constraints" in sentence
    assert f"upright rejects all {samples}" in sentence
    assert "Add file" in sentence
    later = max(g.keyframe for g in skill.ghost_table())
    skill.select_keyframe(later)
    assert "**not reached**" in ctl.state.gui["skill"]["selected_info"]

    # A bad file changes nothing and says which file and what is expected.
    listed, history = ctl.demo_list(), skill.editor.can_undo
    bad = tmp_path / "notes.json"
    bad.write_text('{"notes": "not a demonstration"}')
    assert ctl.add_demo_file(bad).result(TIMEOUT_S) is False
    title, body = ctl.notifications[-1]
    assert title == "Add file failed" and str(bad) in body
    assert "expected a Sawyer demonstration file" in body and "nothing changed" in body
    assert ctl.demo_list() is listed and skill.editor.can_undo == history

    # One grasp-B demonstration file: listed, ticked into training, relearnt — feasible.
    assert ctl.add_demo_file(grasp_b_file).result(TIMEOUT_S)
    rows = ctl.state.gui["demos"]["rows"]
    assert len(rows) == GRASP_A_DEMOS + 1 and rows[-1]["in_training"]
    assert rows[-1]["origin"] == "imported"
    assert any(t == "Relearnt" for t, _ in ctl.notifications[-2:])
    repaired = skill.editor.model
    assert repaired is not infeasible
    assert all(k.status == "ok" for k in repaired.keyframes if k.kind == "boundary")
    reconstruction = skill.editor.reconstruction
    assert reconstruction is not None and reconstruction.success, reconstruction.reason
    assert reconstruction.compliance == 1.0 and reconstruction.collisions == 0
    assert ctl.state.gui["skill"]["path"] == {"success": True, "reason": "", "failing": None}
    assert ctl.add_demo_file(grasp_b_file).result(TIMEOUT_S) is False  # listed already
    assert ctl.notifications[-1][0] == "Add file refused"

    # Undo: the relearn goes back — the infeasible model, the file listed out of training.
    assert skill.undo()
    assert skill.editor.model is infeasible
    assert ctl.state.gui["skill"]["path"]["failing"] == failing
    title, body = ctl.notifications[-1]
    assert title == "No path" and f"boundary keyframe {failing} is infeasible: 0 of" in body
    assert f"upright rejects all {samples}" in body and "Add file" in body
    rows = ctl.state.gui["demos"]["rows"]
    assert len(rows) == GRASP_A_DEMOS + 1 and not rows[-1]["in_training"]
    assert skill.undo() and len(ctl.demo_list()) == GRASP_A_DEMOS  # and the listing


def test_add_file_in_the_scene_tab_takes_files_inside_the_workspace_only(
    transfer: tuple[EditorController, Path], tmp_path: Path
) -> None:
    """The Demonstrations folder's Demo file box: a path outside the workspace is refused
    before anything is read; the file's name inside it is added and learnt from."""
    ctl, grasp_b_file = transfer
    app = EditorApp(ctl, port=free_port(), workspace=tmp_path)
    try:
        panels = app.demo_panels
        listed = ctl.demo_list()
        panels.demo_file.value = "../outside.json"
        with pytest.raises(PathOutsideWorkspaceError, match="outside the workspace"):
            app.owner.call(panels._add_file)
        assert ctl.demo_list() is listed
        panels.demo_file.value = grasp_b_file.name  # relative to the workspace
        app.owner.call(panels._add_file)
        assert ctl.skill is not None
        ctl.skill.wait_idle(TIMEOUT_S)
        assert [e.name for e in ctl.demo_list().entries][-1] == "scripted_pour_b_01"
        assert ctl.demo_list().entries[-1].in_training
        app.sync()
        assert "scripted_pour_b_01" in panels.table.content
    finally:
        app.stop()
