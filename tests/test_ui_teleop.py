"""The Teleop folder's controller: the tong drives the live IK; record, replay, discard, keep."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest

from arc_editor.constraints import ConstraintSet
from arc_editor.demogen import POURING_START_Q
from arc_editor.demos import load_demonstration
from arc_editor.errors import ArcEditorError
from arc_editor.paths import CONSTRAINTS_DIR
from arc_editor.robot import CollisionWorld, Sawyer
from arc_editor.scene import Obstacle, Pose, load_scene
from arc_editor.teleop import StepResult
from arc_editor.ui.controller import EditorController
from arc_editor.ui.scene_nodes import ROBOT_NODE, robot_node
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
    ctl.close()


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

    teleop.enable(False)  # leaving teleop restores the arm's look where the IK left it
    robot = controller.state[ROBOT_NODE]
    assert not robot.params.get("tint") and robot.color == robot_node(np.zeros(7), 0.0).color
    np.testing.assert_allclose(controller.robot.fk(robot.params["q"])[:3, 3], reached)
    assert ERROR_LABEL not in controller.state
    teleop.refresh()
    assert ERROR_LABEL not in controller.state
    assert not controller.state[ROBOT_NODE].params.get("tint")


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
        ctl.skill.wait_idle()
        assert editor.model is not before
        assert len(editor.model.demos) == len(workspace.demos) + 1 == len(ctl.demos)
        assert editor.model.demos[-1].name.startswith("teleop_")
        assert "relearnt from" in editor.status.message and "keyframes" in editor.status.message
        rows = ctl.state.gui["demos"]["rows"]
        assert rows[-1]["name"].startswith("teleop_") and rows[-1]["in_training"]
        assert rows[-1]["origin"] == "recorded"
        assert editor.demos.entries[-1].file.parent == tmp_path  # where its file is
        assert ctl.skill.undo()  # the relearn is one undoable step: the model goes back
        assert editor.model is before
        rows = ctl.state.gui["demos"]["rows"]
        assert rows[-1]["name"].startswith("teleop_") and not rows[-1]["in_training"]
        assert ctl.skill.undo()  # ... and keeping it is another: off the list
        assert len(ctl.demos) == len(workspace.demos)
        assert not any(n.startswith(f"/demos/{len(workspace.demos):02d}_") for n in ctl.state.nodes)
        assert ctl.skill.redo() and ctl.demo_names()[-1].startswith("teleop_")
    finally:
        ctl.close()


# --------------------------------------------------------------------------- obstacle toggles

HOME_LIFT = np.array([0.0, 0.0, 0.05])
"""The tests' home is 5 cm above the lab's ready tool pose, where a link is 17 mm from the
table: inside the 2 cm collision margin, so the IK cannot get back there within 1 mm."""
BALL_OFFSET = np.array([0.0, -0.15, 0.0])
"""Where the ball sits from home: on the tong's sweep toward -y."""
SWEEP = np.array([0.0, -0.30, 0.0])


@pytest.fixture
def ball_scene(tmp_path: Path) -> Iterator[EditorController]:
    """The pouring scene plus a disabled 5 cm ball right on the tool path, teleop at the lab's
    ready pose. A sphere and not ``narrow_gap_box``: this loop runs in real time, so the arm's
    path varies from run to run, and against a box face some postures put a flat link cap
    parallel to it, where mink's one closest point per pair lets the margin erode to a graze
    (tests/test_teleop_solver.py has the box on a deterministic sweep)."""
    robot = Sawyer()
    pouring = load_scene("pouring")
    centre = robot.fk_pose(POURING_START_Q)[0] + HOME_LIFT + BALL_OFFSET
    ball = Obstacle("ball", "sphere", Pose(tuple(centre)), (0.05,), enabled=False)
    scene = dataclasses.replace(pouring, obstacles=(*pouring.obstacles, ball))
    constraints = ConstraintSet.load(CONSTRAINTS_DIR / "pouring.json")
    ctl = EditorController(
        robot, scene, [], teleop_constraints=constraints, demo_dir=tmp_path / "demos"
    )
    ctl.teleop.solver.reset(POURING_START_Q)
    yield ctl
    ctl.close()


def drive(teleop, a: np.ndarray, b: np.ndarray, seconds: float = 1.5) -> None:
    """Drag the tong from ``a`` to ``b`` as a browser would (~50 updates/s)."""
    quaternion = teleop.tong[1]
    n = int(seconds * 50)
    for i in range(1, n + 1):
        assert teleop.set_tong(a + (b - a) * i / n, quaternion)
        time.sleep(seconds / n)


def reached(teleop, target: np.ndarray, tolerance: float = 1e-3) -> Callable[[], bool]:
    def check() -> bool:
        latest = teleop.loop.latest()
        return latest is not None and float(np.linalg.norm(latest.position - target)) < tolerance

    return check


def assert_no_jump(robot: Sawyer, trace: list[StepResult], dt: float) -> None:
    speed = np.abs(np.diff(np.array([r.q for r in trace]), axis=0)) / dt
    assert np.all(speed <= robot.joint_limits.velocity + 1e-6), float(np.max(speed))


def test_an_obstacle_switched_on_is_avoided_by_the_live_ik(ball_scene: EditorController) -> None:
    ctl, teleop, robot = ball_scene, ball_scene.teleop, ball_scene.robot
    ball_on = ctl.scene.with_obstacle_enabled("ball", True)
    p0, quaternion = robot.fk_pose(POURING_START_Q)
    p0 = p0 + HOME_LIFT
    trace: list[StepResult] = []
    teleop.loop.on_step.append(trace.append)
    teleop.set_tong(p0, quaternion)
    teleop.enable(True)
    assert wait_for(reached(teleop, p0))

    centre = p0 + BALL_OFFSET

    def tool_to_centre(results: list[StepResult]) -> np.ndarray:
        return np.linalg.norm(np.array([r.position for r in results]) - centre, axis=1)

    mark = len(trace)  # switched off: the tool goes straight through the ball
    drive(teleop, p0, p0 + SWEEP)
    assert wait_for(reached(teleop, p0 + SWEEP))
    assert np.any(
        CollisionWorld.for_scene(robot, ball_on).in_collision(np.array([r.q for r in trace[mark:]]))
    )
    assert np.min(tool_to_centre(trace[mark:])) < 0.01
    drive(teleop, p0 + SWEEP, p0)
    assert wait_for(reached(teleop, p0))

    teleop.set_gripper(False)  # everything the user set up carries over the toggle
    teleop.record()
    teleop.toggle_constraint("1")
    tong = teleop.tong
    time.sleep(0.1)
    frames = teleop.recorder.n_frames
    ctl.set_obstacle_enabled("ball", True)  # while the loop runs
    assert teleop.solver.scene is ctl.scene and teleop.scene is ctl.scene
    assert not any(title.startswith("Teleop") for title, _ in ctl.notifications)  # not inside
    assert teleop.tong is tong and not teleop.gripper_open and not teleop.solver.assist
    assert teleop.loop.running and teleop.active

    mark = len(trace)  # switched on: the same sweep goes around the ball
    drive(teleop, p0, p0 + SWEEP)
    assert wait_for(reached(teleop, p0 + SWEEP))
    around = trace[mark:]
    assert len(around) > 200 and all(r.status == "ok" for r in around)
    assert not np.any(
        CollisionWorld.for_scene(robot, ctl.scene).in_collision(np.array([r.q for r in around]))
    )
    assert np.min(tool_to_centre(around)) > 0.05  # the tool point never entered the ball
    assert max(r.position_error for r in around) > 0.03  # it left the tong to get round
    assert teleop.recorder.recording and teleop.recorder.active == {"1"}
    assert teleop.recorder.n_frames > frames  # recording went on through the toggle

    ctl.set_obstacle_enabled("ball", False)  # and off again: the tool goes into it
    drive(teleop, p0 + SWEEP, centre, seconds=0.75)
    assert wait_for(reached(teleop, centre))
    teleop.stop()
    assert_no_jump(robot, trace, teleop.solver.dt)  # no step anywhere jumped, toggles included


def test_an_obstacle_switched_on_around_the_arm_is_reported_and_released(
    ball_scene: EditorController,
) -> None:
    ctl, teleop, robot = ball_scene, ball_scene.teleop, ball_scene.robot
    ball_on = ctl.scene.with_obstacle_enabled("ball", True)
    world = CollisionWorld(robot, ball_on.collision_shapes())
    home = robot.fk_pose(POURING_START_Q)[0] + HOME_LIFT
    centre = home + BALL_OFFSET
    trace: list[StepResult] = []
    teleop.loop.on_step.append(trace.append)
    teleop.set_tong(home, teleop.tong[1])
    teleop.enable(True)
    assert wait_for(reached(teleop, home))
    drive(teleop, home, centre, seconds=0.75)
    assert wait_for(reached(teleop, centre))

    def contacts() -> list:
        return world.contacts(teleop.solver.q)

    assert max(c.depth for c in contacts()) > 0.02  # the gripper sits in the ball
    ctl.set_obstacle_enabled("ball", True)
    title, body = ctl.notifications[-1]
    assert title == "Teleop: arm inside an obstacle" and "ball" in body and "mm deep" in body
    assert teleop.solver.released_obstacles == {"ball"}
    time.sleep(0.3)  # no crash, the loop carries on
    assert teleop.loop.running and teleop.loop.latest().status == "ok"
    drive(teleop, centre, home, seconds=0.75)  # the tong leads it out
    assert wait_for(reached(teleop, home))
    assert not contacts() and teleop.solver.released_obstacles == set()

    mark = len(trace)  # out of it, the ball is avoided again
    drive(teleop, home, centre, seconds=0.75)
    time.sleep(0.3)
    assert not np.any(world.in_collision(np.array([r.q for r in trace[mark:]])))

    drive(teleop, centre, home, seconds=0.75)
    assert wait_for(reached(teleop, home))
    teleop.enable(False)  # switched off while teleop is stopped: the next start follows it
    ctl.set_obstacle_enabled("ball", False)
    assert teleop.solver.scene is ctl.scene
    teleop.enable(True)
    drive(teleop, home, centre, seconds=0.75)
    assert wait_for(reached(teleop, centre))
    teleop.enable(False)
    assert_no_jump(robot, trace, teleop.solver.dt)


def test_the_assist_holds_only_the_toggled_constraints(controller: EditorController) -> None:
    teleop = controller.teleop
    assert teleop.solver.constraints == []
    ids = list(teleop.constraints)
    teleop.toggle_constraint(ids[0])
    assert [c.id for c in teleop.solver.constraints] == [ids[0]]
    teleop.toggle_constraint(ids[0])
    assert teleop.solver.constraints == []
