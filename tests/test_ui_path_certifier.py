"""The editor certifies its path after the ghosts update and recolours it when the verdict is in.

An edit never waits for certification (the model job reconstructs with ``certify=False``); the
verdict is installed only while the reconstruction it certified is still the one on screen.
"""

from __future__ import annotations

import dataclasses
import threading
from collections.abc import Iterator

import numpy as np
import pytest
from editor_fixtures import make_controller

from arc_editor.lfd import path_certificate
from arc_editor.lfd.reconstruction import mark_certified_contacts
from arc_editor.robot.certify import MotionVerdict
from arc_editor.robot.fcl_world import FclWorld
from arc_editor.scene import Obstacle, Pose, Scene
from arc_editor.ui.controller import EditorController
from arc_editor.ui.skill_nodes import PATH_NODE, RED

TIMEOUT_S = 120.0


@pytest.fixture(scope="module")
def plain() -> Iterator[EditorController]:
    controller = make_controller()
    controller.skill.wait_idle(TIMEOUT_S)
    yield controller
    controller.close()


def red_states(ctl: EditorController) -> int:
    colors = np.asarray(ctl.state[PATH_NODE].params["colors"])
    return int(np.sum(np.all(colors == np.array(RED), axis=1)))


def test_the_built_in_path_is_certified_free_once_the_verdict_is_in(
    plain: EditorController,
) -> None:
    state = plain.state.gui["skill"]["certification"]
    assert state["state"] == "free", state
    assert state["message"].startswith("path certified collision-free")
    done = plain.skill.certifier.certification
    assert done is not None and done.source is plain.skill.editor.reconstruction
    assert len(done.verdicts) == len(done.source.waypoints) - 1
    assert all(v.free for v in done.verdicts)


def _ball_on_the_path(ctl: EditorController) -> tuple[Obstacle, int]:
    """A 1 cm ball at the fingertip of the middle state of the shown path's longest line."""
    skill = ctl.skill
    path = skill.editor.reconstruction.path
    world = FclWorld(skill.editor.robot, [])
    finger = world.link_names.index("l_finger")
    line = int(np.argmax(np.bincount(path.segment)))
    steps = np.flatnonzero(path.segment == line)
    positions, rotations = world.geom_poses(path.q[steps[len(steps) // 2]])
    tip = positions[finger] + rotations[finger] @ np.array([0.0, 0.0, 0.03])
    return Obstacle("ball", "sphere", Pose(tuple(tip.tolist())), (0.01,)), line


def test_a_colliding_path_is_named_and_notified_once_certified(plain: EditorController) -> None:
    ball, line = _ball_on_the_path(plain)

    def with_ball(scene: Scene) -> Scene:
        return dataclasses.replace(scene, obstacles=(*scene.obstacles, ball))

    ctl = make_controller(scene_edit=with_ball)
    try:
        ctl.skill.wait_idle(TIMEOUT_S)
        state = ctl.state.gui["skill"]["certification"]
        assert state["state"] == "colliding", state
        done = ctl.skill.certifier.certification
        colliding = [i for i, v in enumerate(done.verdicts) if not v.free]
        assert line in colliding and done.verdicts[colliding[0]].obstacle == "ball"
        assert "against ball" in state["message"] and "lines collide" in state["message"]
        assert ctl.notifications[-1] == ("Path collides", state["message"])
        assert red_states(ctl) >= 1
    finally:
        ctl.close()


def test_a_contact_the_states_step_over_marks_the_first_state_after_it() -> None:
    """Line 1 of three is certified colliding at 40 % though none of its states touches: its
    first state at or after 40 % turns colliding; a line whose states already collide, and free
    lines, are left as they are."""
    segments = np.array([0, 0, 1, 1, 1, 1, 1, 2, 2])
    collision = np.array([False, False, False, False, False, False, False, True, False])
    verdicts = [
        MotionVerdict(True),
        MotionVerdict(False, fraction=0.4, link="l_finger", obstacle="plate"),
        MotionVerdict(False, fraction=0.5, link="l_finger", obstacle="box"),
    ]
    marked = mark_certified_contacts(collision, segments, verdicts)
    # line 1's five states lie at 1/5 … 5/5 of it: 40 % is its second state (index 3)
    assert marked.tolist() == [False, False, False, True, False, False, False, True, False]
    assert collision.tolist().count(True) == 1  # the input is not changed


def test_an_edit_does_not_wait_and_a_stale_verdict_is_dropped(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    ctl = make_controller()
    skill = ctl.skill
    try:
        skill.wait_idle(TIMEOUT_S)
        first = skill.editor.reconstruction
        gate, started = threading.Event(), threading.Event()
        real = path_certificate.certify_reconstruction
        certified: list[object] = []

        def gated(reconstruction, robot, scene):  # type: ignore[no-untyped-def]
            started.set()
            assert gate.wait(TIMEOUT_S)
            certified.append(reconstruction)
            return real(reconstruction, robot, scene)

        monkeypatch.setattr("arc_editor.ui.path_certifier.certify_reconstruction", gated)
        cid = skill.add_constraint("height")
        skill.set_slider(cid, "reference_height", -0.5)
        skill.apply_constraint(cid, 0)
        assert skill.send_to_robot().result(TIMEOUT_S)  # installed while certification waits
        second = skill.editor.reconstruction
        assert second is not first and started.wait(TIMEOUT_S)
        assert ctl.state.gui["skill"]["certification"]["state"] == "running"
        # a third reconstruction on screen before any verdict is in: the rebuild does not wait
        skill.set_slider(cid, "reference_height", -0.4)
        assert skill.send_to_robot().result(TIMEOUT_S)
        third = skill.editor.reconstruction
        assert third is not second
        gate.set()
        skill.wait_idle(TIMEOUT_S)
        done = skill.certifier.certification
        assert done is not None and done.source is third  # only the current one is installed
        assert second in certified  # the superseded verdict was computed, then dropped
        assert ctl.state.gui["skill"]["certification"]["state"] == "free"
    finally:
        ctl.close()
