"""The thesis's ARC-LfD case studies (§3.2.6–3.2.8), scripted on the controller the GUI uses.

Each edits the built-in pouring skill exactly as a user would (select, add a constraint, set its
sliders or gizmo, apply it to keyframes, Send to Robot) and asserts the resulting poses.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from editor_fixtures import make_controller

from arc_editor.demos import quaternion_angle
from arc_editor.robot import CollisionWorld
from arc_editor.scene.model import Obstacle, Pose
from arc_editor.ui.controller import EditorController
from arc_editor.ui.skill_controller import SkillController


def send(skill: SkillController) -> None:
    assert skill.send_to_robot().result(timeout=60), skill.editor.status.last_error


def test_case_i_orientation_constraint_sets_the_final_gripper_orientation(
    controller: EditorController,
) -> None:
    skill = controller.skill
    last = skill.drawn_keyframes()[-1]
    before = next(g for g in skill.ghost_table() if g.keyframe == last)
    # The required final orientation: the demonstrated end pose farthest from today's.
    ends = np.array([d.quaternions_wxyz[-1] for d in controller.demos])
    required = ends[int(np.argmax(quaternion_angle(ends, before.quaternion_wxyz[None, :])))]
    assert np.degrees(quaternion_angle(required[None], before.quaternion_wxyz[None]))[0] > 10

    skill.select_keyframe(last)
    cid = skill.add_constraint("orientation")
    skill.move_constraint(cid, [0.0, 0.0, 0.0], required)
    assert skill.set_slider(cid, "max_angle_deg", 5.0) == 5.0
    skill.apply_constraint(cid, last - 1, last)
    assert last in skill.gui_state()["red"]  # the old waypoint violates it before the rebuild
    send(skill)

    after = next(g for g in skill.ghost_table() if g.keyframe == last)
    assert not after.red
    constraint = skill.editor.draft.constraints[cid]
    tilt = constraint.angles(after.position[None], after.quaternion_wxyz[None])[0]
    assert np.degrees(tilt[0]) <= 5.0
    final = skill.editor.reconstruction.path.quaternion_wxyz[-1]
    assert constraint.test(skill.editor.reconstruction.path.position[-1:], final[None])[0]


def with_box(scene):
    box = Obstacle(
        name="foam_blocks",
        shape="box",
        pose=Pose((0.78, 0.05, 0.03)),
        size=(0.2, 0.2, 0.5),  # from the table (z −0.22) up to z 0.28
        colour="#e0a040",
    )
    return dataclasses.replace(scene, obstacles=(*scene.obstacles, box))


def test_case_ii_height_constraint_lifts_the_skill_over_a_new_obstacle() -> None:
    controller = make_controller(scene_edit=with_box)
    skill = controller.skill
    try:
        top = 0.28
        robot, scene = controller.robot, controller.scene

        def over_box(position: np.ndarray, margin: float = 0.15) -> bool:
            return abs(position[0] - 0.78) < 0.1 + margin and abs(position[1] - 0.05) < 0.1 + margin

        def box_hits(qs: np.ndarray) -> int:
            world = CollisionWorld(
                robot, [s for s in scene.collision_shapes() if s.name == "foam_blocks"]
            )
            return int(np.sum(world.in_collision(qs)))

        # The carrying keyframes near the obstacle (the boundary where the lift crosses the
        # clearance height cannot be 5 cm above the box: it is the start of the carry).
        targets = [
            g.keyframe
            for g in skill.ghost_table()
            if over_box(g.position) and "clearance" in g.constraints and g.kind == "intermediate"
        ]
        model = skill.editor.model
        demonstrated = np.vstack([model.keyframe(k).data for k in targets])
        assert box_hits(demonstrated) > 0  # the demonstrated carry runs into the new obstacle

        skill.select_keyframe(targets[0])
        cid = skill.add_constraint("height")
        skill.set_slider(cid, "reference_height", top + 0.05)
        skill.apply_constraint(cid, targets[0], targets[-1])
        send(skill)

        for ghost in skill.ghost_table():
            if targets[0] <= ghost.keyframe <= targets[-1]:
                assert not ghost.red
                assert ghost.position[2] >= top + 0.05 - 1e-9
        relearnt = np.vstack([skill.editor.model.keyframe(k).points for k in targets])
        assert np.all(robot.fk_pose(relearnt)[0][:, 2] >= top + 0.05)  # the whole distribution
        chosen = np.array([g.q for g in skill.ghost_table() if g.keyframe in targets])
        assert box_hits(chosen) == 0
        path = skill.editor.reconstruction.path
        assert box_hits(path.q) == 0
        assert not np.any(path.collision)
    finally:
        controller.close()


def test_case_iii_moving_the_over_under_cylinder_moves_the_pour(
    controller: EditorController,
) -> None:
    skill = controller.skill
    draft = skill.editor.draft
    receptacle = np.array(draft.constraints["over_receptacle"].center)
    # The new bowl: where the demonstration that poured farthest from the receptacle poured.
    pours = np.array([d.positions[-1] for d in controller.demos])
    new_bowl = pours[int(np.argmax(np.linalg.norm(pours[:, :2] - receptacle[:2], axis=1)))]
    new_centre = np.array([new_bowl[0], new_bowl[1], receptacle[2]])
    radius = 0.02

    def pouring_ghosts():
        return [
            g for g in skill.ghost_table() if "over_receptacle" in g.constraints and g.has_waypoint
        ]

    def off_centre(ghosts) -> np.ndarray:
        return np.array([np.linalg.norm(g.position[:2] - new_centre[:2]) for g in ghosts])

    assert off_centre(pouring_ghosts()).max() > radius  # today's pour is elsewhere
    _, wxyz = draft.constraints["over_receptacle"].gizmo_pose()
    skill.edit_constraint("over_receptacle")
    assert skill.move_constraint("over_receptacle", new_centre, wxyz)
    assert skill.set_slider("over_receptacle", "radius", radius) == radius
    send(skill)

    moved = pouring_ghosts()
    assert moved and off_centre(moved).max() <= radius + 1e-9
    cylinder = controller.state["/holograms/over_receptacle/cylinder"]
    np.testing.assert_allclose(cylinder.position[:2], new_centre[:2], atol=1e-9)
