"""Scripted tong paths through the live IK: recording, assist, and the `teleop` command."""

from __future__ import annotations

import dataclasses
import json
import re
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
from arc_editor.teleop.tong_path import load_tong_path, save_tong_path, tong_path_file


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


def _first_half_second(tmp_path: Path) -> Path:
    """The mailbox path cut to its first 0.5 s (a real-time run then takes 0.5 s)."""
    path = load_tong_path(tong_path_file("mailbox"))
    keep = path.time <= path.time[0] + 0.5
    short = dataclasses.replace(
        path,
        time=path.time[keep],
        position=path.position[keep],
        quaternion_wxyz=path.quaternion_wxyz[keep],
        gripper_open=path.gripper_open[keep],
        toggles=[ids for ids, k in zip(path.toggles, keep, strict=True) if k],
    )
    return save_tong_path(short, tmp_path / "short.json")


def test_teleop_at_1_khz_reports_its_missed_deadlines(tmp_path: Path, capsys) -> None:
    tong = str(_first_half_second(tmp_path))
    args = ["teleop", "--scene", "mailbox", "--tong", tong, "--assist", "--rate", "1000"]
    assert main([*args, "--realtime"]) == 0
    out = capsys.readouterr().out
    line = next(x for x in out.splitlines() if x.startswith("deadlines at 1000 Hz:"))
    missed, steps = (int(v) for v in re.findall(r"(\d+) of (\d+) missed", line)[0])
    assert steps == 501 and 0 <= missed <= steps and "paced in real time" in line

    assert main([*args, "--json"]) == 0  # simulated time: the same steps, misses by compute
    summary = json.loads(capsys.readouterr().out)
    deadlines = summary["deadlines"]
    assert summary["steps"] == 501
    assert deadlines["rate_hz"] == 1000.0 and not deadlines["realtime"]
    assert deadlines["miss_fraction"] == deadlines["missed"] / 501
