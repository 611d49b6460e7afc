"""The lighter meshes the browser draws: the keyframe ghosts' gripper."""

from __future__ import annotations

import numpy as np
import pytest

from arc_editor.robot import Sawyer
from arc_editor.robot.display import GHOST_PART_FACES, gripper_mesh


@pytest.fixture(scope="module")
def robot() -> Sawyer:
    return Sawyer()


def test_ghost_gripper_is_light_and_keeps_the_outline(robot: Sawyer) -> None:
    ghost = gripper_mesh(robot.urdf)
    exact = gripper_mesh(robot.urdf, part_faces=10**6, max_faces=10**6)  # undecimated hulls
    detailed = gripper_mesh(robot.urdf, hulls=False)
    assert len(ghost.faces) <= 10 * GHOST_PART_FACES  # six parts; the decimator overshoots
    assert 5 * len(ghost.faces) < len(detailed.faces)  # why the hulls: a fifth of the triangles
    # decimating the hulls moves the outline by at most 3 mm anywhere
    np.testing.assert_allclose(ghost.bounds, exact.bounds, atol=0.003)
    # the hull of each part contains that part, so the ghost covers the detailed mesh
    assert np.all(ghost.bounds[0] <= detailed.bounds[0] + 0.003)
    assert np.all(ghost.bounds[1] >= detailed.bounds[1] - 0.003)


def test_ghost_gripper_is_the_same_every_time(robot: Sawyer) -> None:
    first, second = gripper_mesh(robot.urdf), gripper_mesh(robot.urdf)
    np.testing.assert_array_equal(first.vertices, second.vertices)
    np.testing.assert_array_equal(first.faces, second.faces)
