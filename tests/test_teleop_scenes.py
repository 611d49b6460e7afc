"""The ARPOC-LfD task scenes and constraint sets: they load, and the robot can do the tasks."""

from __future__ import annotations

import numpy as np
import pytest

from arc_editor.constraints import ConstraintSet
from arc_editor.demos.inspect import quaternion_angle
from arc_editor.paths import CONSTRAINTS_DIR
from arc_editor.robot import CollisionWorld, Sawyer
from arc_editor.robot.ik import PoseIK
from arc_editor.scene import load_scene
from arc_editor.teleop.tong_script import TASKS, scripted_tong_path

TEMPLATES = {"horizontal": "orientation", "vertical": "orientation", "centred": "over_under"}
# Where the real pouring demos reach (base frame), with a margin: the thesis tasks live there too.
WORKSPACE = (np.array([0.4, -0.5, -0.2]), np.array([1.1, 0.6, 0.6]))


@pytest.mark.parametrize("task", list(TASKS))
def test_scene_and_constraints_load(task: str) -> None:
    spec = TASKS[task]
    scene = load_scene(spec.scene)
    assert scene.name == spec.scene
    assert scene.table is not None and scene.table.top_z == pytest.approx(-0.22)
    assert "start" in scene.points and len(scene.points) >= 4
    for name, point in scene.points.items():
        position = np.asarray(point.position)
        assert np.all(position >= WORKSPACE[0]) and np.all(position <= WORKSPACE[1]), name
    constraints = ConstraintSet.load(CONSTRAINTS_DIR / f"{spec.constraints}.json")
    assert constraints[spec.constraint_id].template == TEMPLATES[spec.constraint_id]


@pytest.mark.parametrize("task", list(TASKS))
def test_named_poses_are_reachable_and_collision_free(task: str, robot: Sawyer) -> None:
    """Every named tool pose: PoseIK converges from the task's start configuration, no contact,
    and (tool poses carry the constraint's reference) the task constraint holds there."""
    spec = TASKS[task]
    scene = load_scene(spec.scene)
    constraint = ConstraintSet.load(CONSTRAINTS_DIR / f"{spec.constraints}.json")[
        spec.constraint_id
    ]
    q_start = np.array(spec.start_q)
    position, quat = robot.fk_pose(q_start)
    start = scene.points["start"]
    assert np.linalg.norm(position - start.position) < 1e-3
    assert np.degrees(quaternion_angle(quat, np.asarray(start.quaternion_wxyz))) < 0.5
    assert not CollisionWorld.for_scene(robot, scene).in_collision(q_start)
    assert robot.joint_limits.contains(q_start)
    ik = PoseIK(robot)
    poses = {n: p for n, p in scene.points.items() if p.quaternion_wxyz is not None}
    assert len(poses) >= 3
    for name, point in poses.items():
        result = ik.solve(point.position, point.quaternion_wxyz, q_start, max_iterations=300)
        assert result.converged, (name, result.position_error, result.orientation_error)
        assert not CollisionWorld.for_scene(robot, scene).in_collision(result.q), name
        if spec.constraint_id != "centred":  # the cylinder is about one point only
            assert constraint.test([point.position], [point.quaternion_wxyz])[0], name
    if "target" in scene.points:
        assert constraint.test([scene.points["target"].position], [(1.0, 0.0, 0.0, 0.0)])[0]


@pytest.mark.parametrize("task", list(TASKS))
def test_clean_tong_path_is_tracked_collision_free(task: str, robot: Sawyer) -> None:
    """The robot can do the whole clean task: IK follows it to 2 mm, without contact, and
    within the joint speed limits (checked every 0.1 s)."""
    spec = TASKS[task]
    scene = load_scene(spec.scene)
    path = scripted_tong_path(task, seed=0, noise=0.0, scene=scene)
    ik = PoseIK(robot)
    q0 = np.array(spec.start_q)
    q = q0.copy()
    step = 5
    dt = step / path.rate_hz
    for i in range(0, path.n_frames, step):
        result = ik.solve(path.position[i], path.quaternion_wxyz[i], q, posture=q0)
        assert result.position_error < 2e-3, (path.time[i], result.position_error)
        assert not CollisionWorld.for_scene(robot, scene).in_collision(result.q), path.time[i]
        assert np.all(np.abs(result.q - q) / dt <= robot.joint_limits.velocity), path.time[i]
        q = result.q
