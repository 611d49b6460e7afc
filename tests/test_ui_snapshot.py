"""The editor's scene state, headless: what `serve` would draw, compared with golden JSON.

Regenerate the golden file after an intended change with
``arc-editor snapshot --frame 40 --out tests/golden/default_scene.json`` and review the diff.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from real_data import require_data
from snapshot_compare import differences, nodes_by_name

from arc_editor.cli import main
from arc_editor.ui.controller import EditorController
from arc_editor.ui.scene_nodes import ROBOT_NODE
from arc_editor.workspace import open_workspace

GOLDEN = Path(__file__).parent / "golden" / "default_scene.json"


@pytest.fixture(scope="module")
def controller() -> EditorController:
    workspace = open_workspace()
    assert not workspace.load_errors
    return EditorController(workspace.robot, workspace.scene, workspace.demos)


def test_default_workspace_is_the_pouring_scene_with_builtin_demos(
    controller: EditorController,
) -> None:
    names = set(controller.state.nodes)
    assert controller.scene.name == "pouring"
    assert {"/robot", "/scene/table", "/scene/obstacles/cylinder", "/scene/obstacles/box"} <= names
    paths = [n for n in names if n.startswith("/demos/")]
    assert len(paths) == len(controller.demos) >= 3
    narrow = controller.state["/scene/obstacles/narrow_gap_box"]
    assert not narrow.visible  # optional obstacle starts disabled


def test_snapshot_command_matches_golden(tmp_path: Path) -> None:
    out = tmp_path / "state.json"
    assert main(["snapshot", "--frame", "40", "--out", str(out)]) == 0
    actual = json.loads(out.read_text())
    expected = json.loads(GOLDEN.read_text())
    problems = differences(expected, actual)
    assert not problems, "\n".join(problems[:20])


def test_snapshot_is_deterministic(tmp_path: Path) -> None:
    first, second = tmp_path / "a.json", tmp_path / "b.json"
    assert main(["snapshot", "--out", str(first)]) == 0
    assert main(["snapshot", "--out", str(second)]) == 0
    assert first.read_bytes() == second.read_bytes()


def test_playback_moves_the_robot_to_the_recorded_joints(controller: EditorController) -> None:
    controller.select_demo(1)
    controller.seek(25)
    robot = controller.state[ROBOT_NODE]
    np.testing.assert_allclose(robot.params["q"], controller.demos[1].q[25])
    assert controller.state.gui["playback"]["frame"] == 25
    controller.play()
    controller.tick(1.0)
    assert controller.state.gui["playback"]["frame"] > 25
    controller.pause()


def test_toggles_change_visibility(controller: EditorController) -> None:
    name = next(n for n in controller.state.nodes if n.startswith("/demos/"))
    controller.set_demo_visible(0, False)
    assert not controller.state[name].visible
    controller.set_demo_visible(0, True)
    controller.set_obstacle_enabled("narrow_gap_box", True)
    assert controller.state["/scene/obstacles/narrow_gap_box"].visible
    assert controller.scene.obstacle("narrow_gap_box").enabled
    controller.set_obstacle_enabled("narrow_gap_box", False)


def test_snapshot_of_real_demonstrations(tmp_path: Path) -> None:
    directory = require_data("cairo_lfd", "ipd_pouring", "participant_1")
    files = sorted(directory.glob("*.json.gz"))
    out = tmp_path / "real.json"
    assert main(["snapshot", "--demos", *map(str, files), "--frame", "100", "--out", str(out)]) == 0
    nodes = nodes_by_name(json.loads(out.read_text()))
    demo_paths = [n for n in nodes if n.startswith("/demos/")]
    assert len(demo_paths) == 3
    from arc_editor.demos import load_demonstration

    first = load_demonstration(files[0])
    np.testing.assert_allclose(nodes[ROBOT_NODE]["params"]["q"], first.q[100], atol=1e-6)
