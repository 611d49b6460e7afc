"""Exact (FCL) collision verdicts: meshes kept non-convex, robot self-collision, the same robot
as MuJoCo's."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from arc_editor.geometry import matrix_to_quat
from arc_editor.robot import CollisionWorld, Sawyer
from arc_editor.robot.fcl_world import FclWorld
from arc_editor.scene import CollisionShape, Scene, load_scene

Q_RING = np.array([-1.2, -0.3, 0.0, 1.2, 0.0, 0.7, 0.0])
"""The configuration the pouring scene's ring hangs around: the gripper in its hole."""
Q_FOLDED = np.array([0.0, 0.0, 0.0, 2.9, 0.0, 0.0, 0.0])
"""Elbow folded all the way (within the limits): the wrist comes down onto the shoulder."""


@pytest.fixture(scope="module")
def pouring() -> Scene:
    return load_scene("pouring")


def _torus_around(world: FclWorld, q: np.ndarray, link: str, offset: float) -> CollisionShape:
    """A torus (R 0.1, r 0.02: hole radius 0.08 m) around ``link``'s cylinder at ``q``, its axis
    along the cylinder's, moved ``offset`` m sideways."""
    mesh = trimesh.creation.torus(major_radius=0.1, minor_radius=0.02)
    positions, rotations = world.geom_poses(q)
    index = world.link_names.index(link)
    rotation = rotations[index]
    centre = positions[index] + offset * rotation[:, 0]
    return CollisionShape(
        "torus",
        "mesh",
        tuple(centre.tolist()),
        tuple(matrix_to_quat(rotation).tolist()),
        vertices=np.asarray(mesh.vertices, dtype=float),
        faces=np.asarray(mesh.faces, dtype=np.int32),
    )


def test_a_link_through_a_torus_hole_is_free_exactly_and_hits_the_hull(robot: Sawyer) -> None:
    """The forearm cylinder (r 0.045 m) through a hole of radius 0.08 m: free under FCL, in
    collision under MuJoCo's convex hull of the torus; moved 5 cm sideways, the tube cuts it."""
    q = np.array([0.3, -0.6, 0.2, 1.1, 0.4, 0.5, 0.0])
    probe = FclWorld(robot, [])
    centred = CollisionWorld(robot, [_torus_around(probe, q, "right_l4", 0.0)])
    assert not centred.in_collision(q)
    assert centred.contacts(q) == []
    clearance = centred.exact.clearance(q)
    # hole 0.08 - link radius 0.045 = 35 mm, less what the torus's polygons cut off the hole
    assert 0.025 < clearance.link_scene[probe.link_names.index("right_l4")] <= 0.035 + 1e-6
    assert centred.in_collision_hull(q)
    assert ("right_l4", "torus") in {(c.robot_link, c.obstacle) for c in centred.hull_contacts(q)}
    shifted = CollisionWorld(robot, [_torus_around(probe, q, "right_l4", 0.05)])
    assert shifted.in_collision(q)
    assert ("right_l4", "torus") in {(c.robot_link, c.obstacle) for c in shifted.contacts(q)}


def test_the_pouring_scene_ring_lets_the_gripper_through(robot: Sawyer, pouring: Scene) -> None:
    """The shipped mesh obstacle: what users see is what the verdicts say."""
    world = CollisionWorld.for_scene(robot, pouring)
    assert "ring" in {shape.name for shape in world.shapes}
    assert not world.in_collision(Q_RING)
    clearance = world.exact.clearance(Q_RING)
    assert (clearance.link, clearance.obstacle) == ("gripper_base", "ring")
    assert 0.015 < clearance.nearest < 0.021  # hole 0.06 - gripper radius 0.04 = 20 mm
    assert world.in_collision_hull(Q_RING)
    assert {c.obstacle for c in world.hull_contacts(Q_RING)} == {"ring"}


def test_fcl_and_mujoco_agree_on_primitives(robot: Sawyer, pouring: Scene) -> None:
    """Same robot geometry, same primitive obstacles: the exact scene check (self-collision off)
    and MuJoCo's give the same verdict on random configurations."""
    shapes = [s for s in pouring.collision_shapes() if s.kind != "mesh"]
    exact = FclWorld(robot, shapes, self_collision=False)
    mujoco_world = CollisionWorld(robot, shapes)
    rng = np.random.default_rng(7)
    qs = rng.uniform(robot.joint_limits.lower, robot.joint_limits.upper, size=(400, 7))
    hull = mujoco_world.in_collision_hull(qs)
    assert 0.02 < hull.mean() < 0.5  # the sample does exercise both verdicts
    assert np.array_equal(exact.in_collision(qs), hull)


def test_self_collision_is_found_and_adjacent_links_are_excluded(robot: Sawyer) -> None:
    world = CollisionWorld.for_scene(robot, None)
    assert robot.joint_limits.contains(Q_FOLDED)
    assert world.in_collision(Q_FOLDED)
    pairs = {(c.robot_link, c.obstacle) for c in world.contacts(Q_FOLDED)}
    assert ("right_l1", "self/right_l5") in pairs
    assert world.exact.distance(Q_FOLDED) < 0.0
    names = world.exact.link_names
    checked = {(names[a], names[b]) for a, b in world.exact.self_pairs}
    assert ("right_arm_base_link", "right_l1") in checked
    for adjacent in [
        ("right_l0", "right_l1"),
        ("right_l5", "right_l6"),
        ("right_l6", "gripper_base"),
    ]:
        assert adjacent not in checked
    # the gripper's fingers overlap its base by construction (one rigid body): not a collision
    assert ("gripper_base", "l_finger") not in checked
    home = np.zeros(7)
    assert not world.in_collision(home)
    assert world.contacts(home) == []
    assert 0.0 < world.exact.distance(home) < 0.1


def test_batches_and_single_configurations_agree(robot: Sawyer, pouring: Scene) -> None:
    world = FclWorld.for_scene(robot, pouring)
    assert FclWorld.for_scene(robot, load_scene("pouring")) is world  # cached by scene value
    rng = np.random.default_rng(3)
    qs = rng.uniform(robot.joint_limits.lower, robot.joint_limits.upper, size=(60, 7))
    batch = world.in_collision(qs)
    assert batch.dtype == bool and batch.shape == (60,)
    assert batch.tolist() == [world.in_collision(q) for q in qs]
    assert [bool(world.contacts(q)) for q in qs] == batch.tolist()
    for q, hit in zip(qs, batch, strict=True):
        assert (world.distance(q) <= 0.0) == hit
