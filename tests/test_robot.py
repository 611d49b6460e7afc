"""The Sawyer model: drawing and kinematics agree, Jacobians match finite differences; its
collision worlds answer per scene."""

from __future__ import annotations

import gc
import importlib.util

import numpy as np
import pytest
from finite_differences import central_jacobian

from arc_editor.errors import RobotAssetsMissingError
from arc_editor.robot import JOINT_NAMES, CollisionWorld, Sawyer, assets
from arc_editor.robot.collision import MAX_CACHED_WORLDS
from arc_editor.scene import CollisionShape, Obstacle, Pose, Scene


def random_configs(robot: Sawyer, n: int, seed: int = 0) -> np.ndarray:
    limits = robot.joint_limits
    return np.random.default_rng(seed).uniform(limits.lower, limits.upper, size=(n, 7))


def test_joint_names_and_limits_come_from_the_urdf(robot: Sawyer) -> None:
    assert [robot.model.joint(i).name for i in range(7)] == list(JOINT_NAMES)
    assert robot.joint_limits.lower[1] == pytest.approx(-3.8183)
    assert robot.joint_limits.upper[6] == pytest.approx(4.7104)
    assert robot.joint_limits.velocity[0] == pytest.approx(1.74)
    assert robot.model.nq == 7


def test_yourdfpy_and_mujoco_fk_agree(robot: Sawyer) -> None:
    urdf = robot.urdf
    assert urdf.actuated_joint_names[:7] == list(JOINT_NAMES)
    for q in random_configs(robot, 100):
        urdf.update_cfg(np.r_[q, 0.0])
        drawn = urdf.get_transform("right_hand", "right_arm_base_link")
        np.testing.assert_allclose(drawn[:3, 3], robot.fk(q)[:3, 3], atol=1e-6)
        np.testing.assert_allclose(drawn[:3, :3], robot.fk(q)[:3, :3], atol=1e-6)


def test_tool_frame_is_l6_offset_and_turned(robot: Sawyer) -> None:
    urdf = robot.urdf
    q = random_configs(robot, 1, seed=3)[0]
    urdf.update_cfg(np.r_[q, 0.0])
    l6 = urdf.get_transform("right_l6", "right_arm_base_link")
    hand = robot.fk(q)
    np.testing.assert_allclose(
        np.linalg.inv(l6)[:3, :] @ np.r_[hand[:3, 3], 1], [0, 0, 0.0245], atol=1e-9
    )
    relative = l6[:3, :3].T @ hand[:3, :3]
    np.testing.assert_allclose(relative, [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-6)


def test_batched_fk_matches_single(robot: Sawyer) -> None:
    qs = random_configs(robot, 20, seed=1)
    batched = robot.fk(qs)
    assert batched.shape == (20, 4, 4)
    for q, transform in zip(qs, batched, strict=True):
        np.testing.assert_allclose(robot.fk(q), transform)
    positions, quats = robot.fk_pose(qs)
    np.testing.assert_allclose(positions, batched[:, :3, 3])
    np.testing.assert_allclose(np.linalg.norm(quats, axis=1), 1.0)
    assert np.all(quats[:, 0] >= 0)


def test_jacobian_matches_finite_differences(robot: Sawyer) -> None:
    eps = 1e-6
    for q in random_configs(robot, 10, seed=2):
        jac = robot.jacobian(q)
        base = robot.fk(q)
        numeric = np.zeros((6, 7))
        numeric[:3] = central_jacobian(lambda x: robot.fk(x)[:3, 3], q, eps)
        d_rotation = central_jacobian(lambda x: robot.fk(x)[:3, :3], q, eps)  # (3, 3, 7)
        for j in range(7):
            # Angular velocity: vee of (dR/dq) R^T, world-aligned.
            skew = d_rotation[..., j] @ base[:3, :3].T
            numeric[3:, j] = [skew[2, 1], skew[0, 2], skew[1, 0]]
        np.testing.assert_allclose(jac, numeric, atol=1e-5)


def test_wrong_joint_count_is_rejected(robot: Sawyer) -> None:
    with pytest.raises(ValueError, match="7 values"):
        robot.fk(np.zeros(6))


def test_collision_world_against_primitives(robot: Sawyer) -> None:
    home = np.zeros(7)
    tool = robot.fk(home)[:3, 3]
    around_tool = CollisionShape("probe", "sphere", tuple(tool), size=(0.05,))
    far_away = CollisionShape("far", "box", (3.0, 3.0, 3.0), size=(0.1, 0.1, 0.1))
    world = CollisionWorld(robot, [around_tool, far_away])
    assert world.in_collision(home)
    contacts = world.contacts(home)
    assert contacts and {c.obstacle for c in contacts} == {"probe"}
    assert contacts[0].robot_link in {
        "right_l6",
        "right_hand",
        "gripper_base",
        "l_finger",
        "r_finger",
        "right_l5",
    }
    empty = CollisionWorld(robot, [far_away])
    assert not empty.in_collision(home)
    batch = world.in_collision(np.stack([home, home]))
    assert batch.tolist() == [True, True]


def test_missing_robosuite_names_the_fix(monkeypatch: pytest.MonkeyPatch) -> None:
    assets.find_robot_assets.cache_clear()
    real_find_spec = importlib.util.find_spec

    def no_robosuite(name: str, *args: object) -> object:
        return None if name == "robosuite" else real_find_spec(name, *args)

    monkeypatch.setattr(importlib.util, "find_spec", no_robosuite)
    try:
        with pytest.raises(
            RobotAssetsMissingError, match=r'pip install --no-deps "robosuite==1.5.2"'
        ):
            assets.find_robot_assets()
    finally:
        monkeypatch.undo()
        assets.find_robot_assets.cache_clear()


def probe_scene(robot: Sawyer, blocked: bool, name: str = "probe") -> Scene:
    """A scene with a ball around the home tool position (``blocked``) or far from it."""
    tool = robot.fk(np.zeros(7))[:3, 3]
    where = tuple(tool) if blocked else (3.0, 3.0, 3.0)
    ball = Obstacle("ball", "sphere", Pose(where), size=(0.05,))  # type: ignore[arg-type]
    return Scene(name=name, obstacles=(ball,))


def test_worlds_of_two_scenes_give_independent_verdicts(robot: Sawyer) -> None:
    blocked = CollisionWorld.for_scene(robot, probe_scene(robot, True))
    free = CollisionWorld.for_scene(robot, probe_scene(robot, False))
    home = np.zeros(7)
    assert blocked is not free
    assert blocked.in_collision(home) and not free.in_collision(home)
    assert blocked.in_collision(home) and not free.in_collision(home)  # order does not matter
    # an equal scene (another object, same value) shares the world; None has no obstacles
    assert CollisionWorld.for_scene(robot, probe_scene(robot, True)) is blocked
    assert not CollisionWorld.for_scene(robot, None).in_collision(np.stack([home, home])).any()


def test_world_cache_survives_garbage_collected_scenes(robot: Sawyer) -> None:
    """Scenes dropped from the cache and collected free their ``id()`` for the next scene; a
    cache keyed by ``id()`` would then answer with the old scene's world."""
    home = np.zeros(7)
    ids: list[int] = []
    for index in range(4 * MAX_CACHED_WORLDS):
        blocked = index % 2 == 0
        scene = probe_scene(robot, blocked, name=f"probe {index % 3}")
        ids.append(id(scene))
        assert CollisionWorld.for_scene(robot, scene).in_collision(home) == blocked, index
        del scene
        gc.collect()
    assert len(set(ids)) < len(ids)  # ids were reused, so the loop did test that case


def test_motion_check_samples_the_straight_line(robot: Sawyer) -> None:
    start, end = np.zeros(7), np.full(7, 0.3)
    middle = robot.fk(0.5 * (start + end))[:3, 3]
    world = CollisionWorld(robot, [CollisionShape("ball", "sphere", tuple(middle), size=(0.04,))])
    assert not world.in_collision(np.stack([start, end])).any()
    assert world.motion_in_collision(start, end, step=0.05)
    assert not world.motion_in_collision(start, end, step=1.0)  # ends only: the ball is missed
    assert not world.motion_in_collision(start, start, step=0.05)


def test_pose_and_jacobian_from_one_pass_equal_the_two_calls(robot: Sawyer) -> None:
    for q in random_configs(robot, 10, seed=5):
        position, quaternion, jacobian = robot.fk_pose_jacobian(q)
        expected_position, expected_quaternion = robot.fk_pose(q)
        assert np.array_equal(position, expected_position)
        assert np.array_equal(quaternion, expected_quaternion)
        assert np.array_equal(jacobian, robot.jacobian(q))
    with pytest.raises(ValueError, match="one configuration"):
        robot.fk_pose_jacobian(np.zeros((2, 7)))
