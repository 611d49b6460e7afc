"""Scripted tong paths through the live IK: recording, assist, and the `teleop` command."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from arc_editor.cli import main
from arc_editor.constraints import ConstraintSet
from arc_editor.demos import load_demonstration
from arc_editor.paths import CONSTRAINTS_DIR
from arc_editor.robot import CollisionWorld, Sawyer
from arc_editor.scene import load_scene
from arc_editor.teleop.headless import run_tong_path
from arc_editor.teleop.solver import TeleopSolver
from arc_editor.teleop.tong_path import load_tong_path, tong_path_file


def run(robot: Sawyer, task: str, assist: bool):
    scene = load_scene(task)
    constraints = ConstraintSet.load(CONSTRAINTS_DIR / f"{task}.json")
    solver = TeleopSolver(robot, scene, constraints=list(constraints.values()), assist=assist)
    return run_tong_path(solver, load_tong_path(tong_path_file(task)), constraints, scene_name=task)


def test_mailbox_assist_holds_the_gripper_horizontal(robot: Sawyer) -> None:
    free = run(robot, "mailbox", assist=False)
    held = run(robot, "mailbox", assist=True)
    assert free.compliance["horizontal"] < 0.5  # the noisy tong tilts the letter
    assert held.compliance["horizontal"] > 0.9
    assert held.statuses.get("held", 0) == 0
    # tracking stays bounded: the assist wins only within its constraint
    assert np.percentile(held.position_errors, 95) < 0.01


def test_recorded_demo_has_the_toggled_annotations_and_is_collision_free(robot: Sawyer) -> None:
    result = run(robot, "mailbox", assist=True)
    demo = result.demo
    assert demo.metadata["scene"] == "mailbox"
    assert any("horizontal" in ids for ids in demo.applied)
    assert any(ids for ids in demo.triggered)
    assert not np.any(CollisionWorld.for_scene(robot, load_scene("mailbox")).in_collision(demo.q))
    assert robot.joint_limits.contains(demo.q).all()


def test_teleop_command_writes_a_demo_that_loads_back(tmp_path: Path, capsys) -> None:
    out = tmp_path / "posting.json"
    code = main(
        [
            "teleop",
            "--scene",
            "mailbox",
            "--tong",
            str(tong_path_file("mailbox")),
            "--assist",
            "--json",
            "-o",
            str(out),
        ]
    )
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["assist"] and summary["compliance_percent"]["horizontal"] > 90
    demo = load_demonstration(out)
    assert demo.n_frames == summary["frames"]
