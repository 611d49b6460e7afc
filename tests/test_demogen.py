"""The scripted demonstrator: deterministic, collision-free, on the task, annotated in order."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from arc_editor.cli import main
from arc_editor.demogen import POURING_START_Q, generate_pouring_demos, grasp_start_q
from arc_editor.demos import find_demo_files, load_demonstration
from arc_editor.errors import ArcEditorError
from arc_editor.robot import CollisionWorld, Sawyer
from arc_editor.scene import load_scene
from arc_editor.workspace import builtin_demo_dir


def test_generation_is_deterministic_and_feasible(robot: Sawyer) -> None:
    scene = load_scene("pouring")
    receptacle = scene.points["receptacle"].position[:2]
    first = generate_pouring_demos(robot, scene, count=2, seed=7, receptacle_xy=receptacle)
    second = generate_pouring_demos(robot, scene, count=2, seed=7, receptacle_xy=receptacle)
    other = generate_pouring_demos(robot, scene, count=1, seed=8, receptacle_xy=receptacle)
    for a, b in zip(first, second, strict=True):
        np.testing.assert_array_equal(a.q, b.q)
    assert not np.allclose(first[0].q[-1], other[0].q[-1])
    for demo in first:
        assert not np.any(CollisionWorld.for_scene(robot, scene).in_collision(demo.q))
        assert robot.joint_limits.contains(demo.q).all()
        np.testing.assert_allclose(demo.q[0], POURING_START_Q, atol=1e-3)
        step = np.abs(np.diff(demo.q, axis=0)).max(axis=0) / np.diff(demo.times).min()
        assert np.all(step <= robot.joint_limits.velocity), "joint speed above the URDF limit"


def test_builtin_demos_pour_over_the_receptacle_in_the_annotated_order() -> None:
    scene = load_scene("pouring")
    files = find_demo_files(builtin_demo_dir("pouring"))
    assert len(files) >= 3
    rx, ry = scene.points["receptacle"].position[:2]
    for path in files:
        demo = load_demonstration(path)
        order: list[frozenset[str]] = []
        for ids in demo.applied:
            if not order or order[-1] != ids:
                order.append(ids)
        assert order == [
            frozenset(),
            frozenset({"upright"}),
            frozenset({"upright", "clearance"}),
            frozenset({"upright", "over_receptacle"}),
            frozenset({"over_receptacle"}),
        ]
        carrying = np.array([ids == {"upright", "clearance"} for ids in demo.applied])
        assert demo.positions[carrying][-10:, 2].min() > 0.15  # lifted above the clearance
        end = demo.positions[-1]
        assert np.hypot(end[0] - rx, end[1] - ry) < 0.075  # ends over the receptacle


def test_cli_writes_demos(tmp_path: Path) -> None:
    assert main(["generate-demos", "--count", "1", "--seed", "3", "--out", str(tmp_path)]) == 0
    (written,) = find_demo_files(tmp_path)
    demo = load_demonstration(written)
    assert demo.metadata["generator"]["seed"] == 3
    assert demo.metadata["scene"] == "pouring"


def test_grasp_b_turns_the_tool_90_degrees_about_its_approach_axis(robot: Sawyer) -> None:
    scene = load_scene("pouring")
    receptacle = scene.points["receptacle"].position[:2]
    (a,) = generate_pouring_demos(robot, scene, count=1, seed=4, receptacle_xy=receptacle)
    (b,) = generate_pouring_demos(
        robot, scene, count=1, seed=4, receptacle_xy=receptacle, grasp="b"
    )
    assert b.name == "scripted_pour_b_01" and b.metadata["generator"]["grasp"] == "b"
    assert "grasp" not in a.metadata["generator"]  # grasp "a" files keep the built-in bytes
    assert a.applied == b.applied and len(a.times) == len(b.times)  # the same script
    np.testing.assert_allclose(b.q[0], grasp_start_q("b"), atol=1e-3)
    assert np.degrees(b.q[0][6] - POURING_START_Q[6]) == pytest.approx(-90.0, abs=0.1)
    np.testing.assert_allclose(b.positions, a.positions, atol=0.01)  # the cup goes the same way
    # Tool y of grasp B is where tool x of grasp A points (up while upright), tool z is shared.
    ra = Rotation.from_quat(a.quaternions_wxyz, scalar_first=True).as_matrix()
    rb = Rotation.from_quat(b.quaternions_wxyz, scalar_first=True).as_matrix()
    assert np.degrees(np.arccos(np.clip(np.sum(ra[:, :, 0] * rb[:, :, 1], 1), -1, 1))).max() < 3
    assert np.degrees(np.arccos(np.clip(np.sum(ra[:, :, 2] * rb[:, :, 2], 1), -1, 1))).max() < 3
    upright = np.array(["upright" in ids for ids in b.applied])
    assert rb[upright][:, 2, 1].min() > np.cos(np.radians(15))  # tool y within 15° of world up
    assert not np.any(CollisionWorld.for_scene(robot, scene).in_collision(b.q))
    assert robot.joint_limits.contains(b.q).all()
    with pytest.raises(ArcEditorError, match="grasp 'c'"):
        grasp_start_q("c")  # type: ignore[arg-type]


def test_cli_grasp_option(tmp_path: Path) -> None:
    args = ["generate-demos", "--count", "1", "--seed", "3", "--grasp", "b", "--out", str(tmp_path)]
    assert main(args) == 0
    (written,) = find_demo_files(tmp_path)
    assert written.name == "scripted_pour_b_01.json"
    assert load_demonstration(written).metadata["generator"]["grasp"] == "b"
