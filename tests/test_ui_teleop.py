"""The Teleop folder's controller: the tong drives the live IK; record, replay, discard, keep."""

from __future__ import annotations

import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from arc_editor.constraints import ConstraintSet
from arc_editor.demos import load_demonstration
from arc_editor.errors import ArcEditorError
from arc_editor.paths import CONSTRAINTS_DIR
from arc_editor.robot import Sawyer
from arc_editor.scene import load_scene
from arc_editor.ui.controller import EditorController
from arc_editor.ui.scene_nodes import ROBOT_NODE
from arc_editor.ui.teleop_controller import ERROR_LABEL, RED, TINTS, tint_for

GREEN, AMBER = TINTS[0][1], TINTS[1][1]


@pytest.fixture
def controller(tmp_path: Path) -> Iterator[EditorController]:
    scene = load_scene("mailbox")
    constraints = ConstraintSet.load(CONSTRAINTS_DIR / "mailbox.json")
    ctl = EditorController(
        Sawyer(), scene, [], teleop_constraints=constraints, demo_dir=tmp_path / "demos"
    )
    yield ctl
    ctl.teleop.close()


def wait_for(predicate, timeout: float = 20.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.02)
    return False


def test_tint_thresholds_with_hysteresis() -> None:
    assert tint_for(0.005) == GREEN and tint_for(0.02) == AMBER and tint_for(0.05) == RED
    assert tint_for(0.0105, GREEN) == GREEN  # within 2 mm of the threshold: no flicker
    assert tint_for(0.015, GREEN) == AMBER


def test_tong_moves_the_robot_and_tints_it(controller: EditorController) -> None:
    teleop = controller.teleop
    teleop.enable(True)
    start_q = controller.state[ROBOT_NODE].params["q"].copy()
    position, quaternion = teleop.tong
    target = position + np.array([0.0, 0.05, 0.03])
    assert teleop.set_tong(target, quaternion)

    def reached_target() -> bool:  # a step from before the new target also has a small error
        latest = teleop.loop.latest()
        return latest is not None and float(np.linalg.norm(latest.position - target)) < 0.001

    assert wait_for(reached_target)
    teleop.refresh()
    robot = controller.state[ROBOT_NODE]
    assert not np.allclose(robot.params["q"], start_q)
    assert robot.params["tint"] and robot.color == GREEN
    assert controller.state[ERROR_LABEL].params["text"].endswith("mm")
    reached = controller.robot.fk(robot.params["q"])[:3, 3]
    np.testing.assert_allclose(reached, position + np.array([0.0, 0.05, 0.03]), atol=1e-3)


def test_bad_tong_poses_are_ignored(controller: EditorController) -> None:
    teleop = controller.teleop
    before = teleop.tong
    assert not teleop.set_tong([np.nan, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0])
    assert not teleop.set_tong([0.7, 0.0, 0.2], [0.0, 0.0, 0.0, 0.0])
    assert teleop.tong is before
    assert controller.notifications[-1][0] == "Ignored"


def test_record_replay_discard_keep(controller: EditorController, tmp_path: Path) -> None:
    teleop = controller.teleop
    with pytest.raises(ArcEditorError, match="turn Teleop on"):
        teleop.record()
    teleop.enable(True)
    teleop.record()
    position, quaternion = teleop.tong
    teleop.toggle_constraint("horizontal")
    for step in range(10):
        teleop.set_tong(position + np.array([0.0, 0.005 * step, 0.0]), quaternion)
        time.sleep(0.05)
    demo = teleop.stop()
    assert demo.n_frames >= 5 and any("horizontal" in ids for ids in demo.applied)
    teleop.start_replay()
    assert not teleop.active and teleop.replay.playing
    controller.tick(0.2)
    teleop.discard()
    with pytest.raises(ArcEditorError, match="nothing recorded"):
        teleop.keep()
    teleop.enable(True)
    teleop.record()
    time.sleep(0.3)
    teleop.stop()
    path = teleop.keep()
    assert path.exists() and path.parent == tmp_path / "demos"
    kept = load_demonstration(path)
    assert kept.metadata["scene"] == "mailbox"
    assert controller.demos and controller.demos[-1].name == kept.name
    assert any(n.startswith("/demos/") for n in controller.state.nodes)
    assert controller.notifications[-1][0] == "Kept"


def test_a_kept_demo_is_learnt_from(tmp_path: Path) -> None:
    from arc_editor.workspace import open_skill_editor, open_workspace

    workspace = open_workspace()
    editor = open_skill_editor(workspace)
    ctl = EditorController(
        workspace.robot,
        workspace.scene,
        workspace.demos,
        skill_editor=editor,
        teleop_constraints=editor.draft.constraints,
        demo_dir=tmp_path,
    )
    try:
        before = editor.model
        teleop = ctl.teleop
        teleop.enable(True)
        teleop.record()
        position, quaternion = teleop.tong
        for step in range(8):
            teleop.set_tong(position + np.array([0.0, -0.01 * step, 0.01 * step]), quaternion)
            time.sleep(0.05)
        teleop.stop()
        teleop.keep()
        editor.wait()
        assert editor.model is not before
        assert len(editor.model.demos) == len(workspace.demos) + 1 == len(ctl.demos)
        assert editor.model.demos[-1].name.startswith("teleop_")
        assert not editor.can_undo
    finally:
        ctl.teleop.close()
        editor.close()
