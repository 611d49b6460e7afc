"""The identity memo behind fast one-keyframe rebuilds: it never changes a result."""

from __future__ import annotations

import numpy as np
from skill_fixtures import small_skill

from arc_editor.lfd import keyframe_model, reconstruction
from arc_editor.lfd.memo import IdentityMemo
from arc_editor.robot import Sawyer


def test_hits_only_the_same_objects_and_key() -> None:
    memo = IdentityMemo()
    a, b = np.zeros(3), np.zeros(3)
    calls: list[int] = []

    def compute(value: int) -> int:
        calls.append(value)
        return value

    assert memo.get((a,), "k", lambda: compute(1)) == 1
    assert memo.get((a,), "k", lambda: compute(2)) == 1  # remembered
    assert memo.get((b,), "k", lambda: compute(3)) == 3  # an equal but other array misses
    assert memo.get((a,), "other", lambda: compute(4)) == 4
    assert calls == [1, 3, 4]


def test_a_recycled_id_never_hits() -> None:
    memo = IdentityMemo()
    first = np.ones(4)
    memo.get((first,), "k", lambda: "first")
    ident = id(first)
    del first
    for _ in range(1000):  # try to get the same id again
        again = np.ones(4)
        if id(again) == ident:
            assert memo.get((again,), "k", lambda: "again") == "again"
            return
        del again


def test_it_stays_bounded() -> None:
    memo = IdentityMemo(max_entries=8)
    keep = [np.zeros(1) for _ in range(20)]
    for i, array in enumerate(keep):
        memo.get((array,), i, lambda i=i: i)
    assert len(memo) <= 8


def test_a_one_keyframe_rebuild_is_the_same_with_or_without_the_memo(robot: Sawyer) -> None:
    skill = small_skill(robot)
    target = next(k for k in skill.keyframes if k.constraint_ids)
    ids = frozenset(target.constraint_ids) - {sorted(target.constraint_ids)[0]}
    skill.reconstruct(robot, certify=False)  # its waypoints are remembered: the rebuild hits
    remembered = skill.rebuild(assignments={target.index: ids}, robot=robot)
    path = remembered.reconstruct(robot, certify=False)
    keyframe_model._CULL_SCORES.clear()
    reconstruction._WAYPOINTS.clear()
    fresh = skill.rebuild(assignments={target.index: ids}, robot=robot)
    fresh_path = fresh.reconstruct(robot, certify=False)
    assert [k.status for k in remembered.keyframes] == [k.status for k in fresh.keyframes]
    assert [w.keyframe for w in path.waypoints] == [w.keyframe for w in fresh_path.waypoints]
    for mine, theirs in zip(path.waypoints, fresh_path.waypoints, strict=True):
        np.testing.assert_array_equal(mine.q, theirs.q)
    assert remembered.timings["relearnt_keyframes"] == 1


def test_the_segment_checked_path_equals_checking_the_whole_path(robot: Sawyer) -> None:
    """Checked per segment (and remembered), the path is what checking every state at once
    gives: the same states, tool poses, collisions and compliance."""
    from arc_editor.robot import CollisionWorld
    from arc_editor.scene import load_scene

    scene = load_scene("pouring")
    skill = small_skill(robot)
    path = skill.reconstruct(robot, scene=scene, certify=False)
    assert path.success and path.path is not None
    waypoints, params = path.waypoints, skill.params
    qs, segments = reconstruction.interpolate(waypoints, params.interpolation_step)
    positions, quats = robot.fk_pose(qs)
    collision = np.asarray(CollisionWorld.for_scene(robot, scene).in_collision(qs), dtype=bool)
    compliant = ~collision
    by_index = {k.index: k for k in skill.keyframes}
    for segment in range(len(waypoints) - 1):
        shared = (
            by_index[waypoints[segment].keyframe].constraint_ids
            & by_index[waypoints[segment + 1].keyframe].constraint_ids
        )
        steps = segments == segment
        for cid in sorted(shared):
            compliant[steps] &= skill.constraints[cid].test(positions[steps], quats[steps])
    for remembered in (False, True):  # a fresh check, then one from the memo
        if not remembered:
            reconstruction._SEGMENTS.clear()
        checked = reconstruction.checked_path(
            waypoints, skill.keyframes, robot, skill.constraints, params, scene, certify=False
        )
        np.testing.assert_array_equal(checked.q, qs)
        np.testing.assert_array_equal(checked.position, positions)
        np.testing.assert_array_equal(checked.quaternion_wxyz, quats)
        np.testing.assert_array_equal(checked.collision, collision)
        np.testing.assert_array_equal(checked.compliant, compliant)
    assert compliant.any() and len(reconstruction._SEGMENTS) >= len(waypoints) - 1
