"""Skill editing on the controller API the GUI uses: ghosts, holograms, edits, rebuilds, sessions.

Golden file: regenerate after an intended change with ``python tests/test_ui_skill.py`` and review
the diff.
"""

from __future__ import annotations

import json
import threading
from pathlib import Path

import numpy as np
import pytest
from editor_fixtures import make_controller
from snapshot_compare import differences

from arc_editor.errors import ArcEditorError, LfdError
from arc_editor.ui.controller import EditorController
from arc_editor.ui.skill_nodes import (
    CULLED,
    GHOSTS_NODE,
    GRAY,
    GREEN,
    RED,
    SKIPPED,
    order_colors,
)

GOLDEN = Path(__file__).parent / "golden" / "skill_edit.json"


def scripted_edit(ctl: EditorController) -> None:
    """Select a carry keyframe, add a 0.30 m height plane, apply it to 6–7, send."""
    skill = ctl.skill
    skill.select_keyframe(6)
    cid = skill.add_constraint("height")
    skill.set_slider(cid, "reference_height", 0.30)
    skill.apply_constraint(cid, 6, 7)
    assert skill.send_to_robot().result(timeout=60)
    skill.wait_idle()  # the new path's certification is in (it runs after the ghosts update)


def test_ghosts_are_ordered_coloured_and_flag_violations(controller: EditorController) -> None:
    skill = controller.skill
    table = skill.ghost_table()
    model = skill.editor.model
    assert [g.keyframe for g in table] == [k.index for k in model.keyframes]  # every state
    culled = [g for g in table if g.state == "culled"]
    assert culled and all(model.keyframe(g.keyframe).status == "culled" for g in culled)
    node = controller.state[GHOSTS_NODE]
    colors = np.asarray(node.params["colors"])
    gradient = order_colors(len(table))
    assert tuple(gradient[0]) == GREEN and tuple(gradient[-1]) == GRAY
    looks = {"violating": RED, "skipped": SKIPPED, "culled": CULLED}
    for row, ghost in enumerate(table):
        assert tuple(colors[row]) == looks.get(ghost.state, tuple(gradient[row]))
        scale = 0.6 if ghost.state == "culled" else 1.3 if ghost.kind == "boundary" else 1.0
        assert node.params["scales"][row] == scale
        if ghost.state == "culled":
            assert "**culled**" in ghost.describe() and not ghost.violates
        elif ghost.has_waypoint:
            # a ghost sits at the reconstructed waypoint: the CLI's deterministic choice
            waypoint = next(
                w for w in skill.editor.reconstruction.waypoints if w.keyframe == ghost.keyframe
            )
            np.testing.assert_allclose(ghost.position, waypoint.position)
        else:
            assert "no valid sample" in ghost.violates


def test_selecting_a_keyframe_shows_its_holograms(controller: EditorController) -> None:
    skill = controller.skill
    skill.select_keyframe(6)
    holograms = {n for n in controller.state.nodes if n.startswith("/holograms/")}
    assert {"/holograms/clearance/plane", "/holograms/upright/cone"} <= holograms
    assert controller.state["/skill/selected"].params["keyframe"] == 6
    assert "keyframe **6**" in controller.state.gui["skill"]["selected_info"]
    skill.select_keyframe(None)
    assert not [n for n in controller.state.nodes if n.startswith("/holograms/")]
    with pytest.raises(LfdError):
        skill.select_keyframe(999)


def test_applying_turns_ghosts_red_at_once_and_send_repairs_them(
    controller: EditorController,
) -> None:
    skill = controller.skill
    skill.select_keyframe(6)
    cid = skill.add_constraint("height")
    skill.set_slider(cid, "reference_height", 0.30)
    skill.apply_constraint(cid, 6, 7)
    before = {g.keyframe: g for g in skill.ghost_table()}
    low = [k for k in (6, 7) if before[k].position[2] < 0.30]
    assert all(before[k].red for k in low)
    assert controller.state.gui["skill"]["dirty"]
    assert skill.send_to_robot().result(timeout=60)
    after = {g.keyframe: g for g in skill.ghost_table()}
    for k in (6, 7):
        assert not after[k].red and after[k].position[2] >= 0.30
    assert not controller.state.gui["skill"]["dirty"]


def test_scene_state_after_scripted_edits_matches_golden(controller: EditorController) -> None:
    scripted_edit(controller)
    actual = controller.state.to_dict()
    expected = json.loads(GOLDEN.read_text())
    problems = differences(expected, actual, tolerance=1e-5)
    assert not problems, "\n".join(problems[:20])


def test_sliders_clamp_and_bad_gizmo_poses_are_ignored(controller: EditorController) -> None:
    skill = controller.skill
    cid = skill.add_constraint("over_under")
    assert skill.set_slider(cid, "radius", 5.0) == 0.5  # clamped to the slider's range
    assert skill.editor.draft.constraints[cid].params()["radius"] == 0.5
    before = skill.editor.draft
    assert not skill.move_constraint(cid, [np.nan, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0])
    assert not skill.move_constraint(cid, [0.7, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0])
    assert skill.editor.draft == before and len(skill.warnings) == 2
    assert controller.notifications[-1][0] == "Ignored"
    skill.set_slider(cid, "radius", float("nan"))
    assert skill.editor.draft == before
    with pytest.raises(LfdError, match="does not exist"):
        skill.apply_constraint(cid, 3, 999)
    with pytest.raises(LfdError, match="unknown constraint template"):
        skill.add_constraint("teleport")


def test_undo_redo_every_edit(controller: EditorController) -> None:
    skill = controller.skill
    original = skill.editor.draft
    cid = skill.add_constraint("height")
    skill.set_slider(cid, "reference_height", 0.25)
    skill.apply_constraint(cid, 6)
    skill.delete_constraint("clearance")
    for _ in range(4):
        assert skill.undo()
    assert skill.editor.draft == original
    assert not skill.undo()
    assert skill.redo() and cid in skill.editor.draft.constraints
    assert controller.state.gui["skill"]["can_redo"]


def test_failed_rebuild_keeps_the_last_good_model(controller: EditorController) -> None:
    skill = controller.skill
    model = skill.editor.model
    first = skill.drawn_keyframes()[0]
    cid = skill.add_constraint("height")
    skill.set_slider(cid, "reference_height", 1.4)  # far above anything demonstrated
    skill.apply_constraint(cid, first)  # a boundary keyframe: the rebuild must fail
    assert not skill.send_to_robot().result(timeout=60)
    assert skill.editor.model is model
    assert "boundary keyframe" in skill.editor.status.last_error
    assert controller.notifications[-1][0] == "Rebuild failed"
    assert controller.state.gui["skill"]["rebuild"]["error"]


def test_a_newer_send_supersedes_a_running_rebuild(controller: EditorController) -> None:
    skill = controller.skill
    gate = threading.Event()
    original = skill.editor.model.rebuild

    def slow_rebuild(**kwargs):
        gate.wait(10)
        return original(**kwargs)

    skill.editor.model.rebuild = slow_rebuild  # type: ignore[method-assign]
    cid = skill.add_constraint("height")
    skill.set_slider(cid, "reference_height", 0.2)
    skill.apply_constraint(cid, 6)
    first = skill.send_to_robot()
    skill.set_slider(cid, "reference_height", 0.3)
    second = skill.send_to_robot()
    gate.set()
    assert first.result(timeout=60) is False  # superseded: its result was dropped
    assert second.result(timeout=60) is True
    assert skill.editor.model.constraints[cid].params()["reference_height"] == 0.3


def test_sessions_save_load_autosave_and_reject_bad_files(tmp_path: Path) -> None:
    session = tmp_path / "session.json"
    ctl = make_controller(session=session)
    try:
        skill = ctl.skill
        cid = skill.add_constraint("height")  # autosaved at once
        assert session.exists()
        saved = json.loads(session.read_text())
        assert cid in [c["id"] for c in saved["draft"]["constraints"]["constraints"]]
        scripted_edit(ctl)
        other = make_controller()
        try:
            other.skill.load(session)
            assert other.skill.editor.draft == skill.editor.draft
            np.testing.assert_allclose(
                other.skill.editor.reconstruction.path.q, skill.editor.reconstruction.path.q
            )
            before = other.skill.editor.draft
            bad = tmp_path / "bad.json"
            bad.write_text(json.dumps({**saved, "version": 7}))
            with pytest.raises(ArcEditorError, match="version"):
                other.skill.load(bad)
            bad.write_text("{ not json")
            with pytest.raises(ArcEditorError, match="not valid JSON"):
                other.skill.load(bad)
            assert other.skill.editor.draft == before  # untouched
        finally:
            other.close()
    finally:
        ctl.close()


def test_preview_animates_the_robot_along_the_reconstructed_path(
    controller: EditorController,
) -> None:
    skill = controller.skill
    path = skill.editor.reconstruction.path
    skill.preview.seek(len(path.q) // 2)
    np.testing.assert_allclose(controller.state["/robot"].params["q"], path.q[len(path.q) // 2])
    skill.preview.play()
    controller.tick(0.5)
    assert controller.state.gui["skill"]["preview"]["frame"] > len(path.q) // 2
    line = controller.state["/skill/path"]
    assert len(line.params["colors"]) == len(path.q)


def test_loading_another_session_never_overwrites_the_current_file(tmp_path: Path) -> None:
    first, second = tmp_path / "first.json", tmp_path / "second.json"
    ctl = make_controller(session=first)
    try:
        ctl.skill.add_constraint("height")  # autosaved to first.json
        saved_first = first.read_text()
        ctl.skill.save(second)
        ctl.skill.add_constraint("over_under")  # now autosaved to second.json
        ctl.skill.load(first)
        assert first.read_text() == saved_first or "over_under" not in first.read_text()
        assert "over_under" in second.read_text()
        assert ctl.skill.session_path == first
    finally:
        ctl.close()


def test_a_skipped_keyframe_says_what_it_means_and_what_to_do() -> None:
    """Learnt with the default inherit rule, the built-in pour's intermediates must stay upright
    while every demonstration tilts the cup: no valid sample, skipped — drawn orange, said so."""
    from arc_editor.constraints import ConstraintSet
    from arc_editor.lfd import build_skill
    from arc_editor.lfd.editing import SkillEditor
    from arc_editor.paths import CONSTRAINTS_DIR
    from arc_editor.ui.skill_nodes import SKIPPED
    from arc_editor.workspace import open_workspace

    workspace = open_workspace()
    skill = build_skill(
        workspace.demos,
        ConstraintSet.load(CONSTRAINTS_DIR / "pouring_builtin.json"),
        robot=workspace.robot,
        scene_name="pouring",
    )
    editor = SkillEditor(skill, workspace.robot, workspace.scene)
    ctl = EditorController(workspace.robot, workspace.scene, workspace.demos, skill_editor=editor)
    try:
        table = ctl.skill.ghost_table()
        skipped = [g for g in table if g.state == "skipped"]
        assert skipped, "the default inherit rule leaves pour keyframes without a valid sample"
        assert ctl.state.gui["skill"]["skipped"] == [g.keyframe for g in skipped]
        colors = np.asarray(ctl.state[GHOSTS_NODE].params["colors"])
        for ghost in skipped:
            assert tuple(colors[table.index(ghost)]) == SKIPPED
            text = ghost.describe()
            assert "**skipped**" in text and "upright" in text and "Send to Robot" in text
            (advice,) = [a for a in ghost.advice if a.startswith("upright: ")]
            needed = float(advice.split("≥ ")[1])
            # the advice is the tilt of the keyframe's most upright demonstration sample
            keyframe = skill.keyframe(ghost.keyframe)
            positions, quaternions = workspace.robot.fk_pose(keyframe.data)
            theta, _ = skill.constraints["upright"].angles(positions, quaternions)
            assert needed == pytest.approx(np.degrees(theta.min()), abs=0.05)
        ok = [g for g in table if g.state == "ok"]
        assert ok and all("feasibility" in g.describe() for g in ok)
        # following the advice (a person drags the cone slider to it) brings the keyframes back
        widest = max(float(a.split("≥ ")[1]) for g in skipped for a in g.advice)
        used = ctl.skill.set_slider("upright", "max_angle_deg", widest + 2.0)
        assert used == pytest.approx(widest + 2.0)
        assert ctl.skill.send_to_robot().result(timeout=60)
        still = [g.keyframe for g in ctl.skill.ghost_table() if g.state == "skipped"]
        assert not set(still) & {g.keyframe for g in skipped}, still
    finally:
        ctl.close()


if __name__ == "__main__":
    ctl = make_controller()
    scripted_edit(ctl)
    GOLDEN.write_text(json.dumps(ctl.state.to_dict(), indent=1, sort_keys=True))
    ctl.close()
    print(f"wrote {GOLDEN}")
