"""Which ghost a click in the 3D view lands on (viser gives the ray, not the instance)."""

from __future__ import annotations

import numpy as np

from arc_editor.ui.skill_nodes import Ghost, bounding_sphere, ghost_under_ray

IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])
SPHERE = (np.array([0.0, 0.0, 0.05]), 0.04)
"""A gripper-like pick volume: 5 cm along the tool z, 4 cm radius."""


def ghost(keyframe: int, position: tuple[float, float, float], kind: str = "intermediate"):
    return Ghost(keyframe, kind, "ok", (), 1.0, np.zeros(7), np.array(position), IDENTITY, True, ())


def test_the_nearest_ghost_on_the_ray_is_picked() -> None:
    table = [ghost(0, (1.0, 0.0, 0.0)), ghost(1, (2.0, 0.0, 0.0)), ghost(2, (1.0, 1.0, 0.0))]
    origin, along_x = np.array([0.0, 0.0, 0.05]), np.array([1.0, 0.0, 0.0])
    assert ghost_under_ray(table, origin, along_x, SPHERE) == 0  # 0 hides 1 behind it
    assert ghost_under_ray(table[1:], origin, along_x, SPHERE) == 0  # row of ghost 1 now
    assert ghost_under_ray(table, origin, -along_x, SPHERE) is None  # behind the camera
    between = origin + np.array([0.0, 0.5, 0.0])  # the ray passes between the ghosts
    assert ghost_under_ray(table, between, along_x, SPHERE) is None
    assert ghost_under_ray([], origin, along_x, SPHERE) is None


def test_the_pick_volume_follows_the_ghost_pose_and_scale() -> None:
    turned = np.array([np.cos(np.pi / 4), np.sin(np.pi / 4), 0.0, 0.0])  # 90° about x: z → -y
    table = [ghost(0, (1.0, 0.0, 0.0))._replace(quaternion_wxyz=turned)]
    down_y = np.array([1.0, -0.05, 0.5]), np.array([0.0, 0.0, -1.0])
    assert ghost_under_ray(table, *down_y, SPHERE) == 0
    assert ghost_under_ray(table, np.array([1.0, 0.05, 0.5]), down_y[1], SPHERE) is None
    # drawn 1.3× larger, picked so too: centre 6.5 cm up, radius 5.2 cm (not 5 cm and 4 cm)
    big = [ghost(0, (1.0, 0.0, 0.0), kind="boundary")]
    small = [ghost(0, (1.0, 0.0, 0.0))]
    high = np.array([0.0, 0.0, 0.11]), np.array([1.0, 0.0, 0.0])
    assert ghost_under_ray(big, *high, SPHERE) == 0
    assert ghost_under_ray(small, *high, SPHERE) is None


def test_bounding_sphere_of_a_box() -> None:
    corners = np.array([[x, y, z] for x in (0, 2) for y in (0, 2) for z in (0, 2)], dtype=float)
    centre, radius = bounding_sphere(corners)
    np.testing.assert_allclose(centre, [1, 1, 1])
    assert radius == np.sqrt(3)


def test_framing_fits_the_points_in_the_field_of_view() -> None:
    from arc_editor.ui.skill_nodes import framing

    rng = np.random.default_rng(0)
    points = rng.uniform(-0.4, 0.4, size=(200, 3)) + np.array([0.6, 0.1, 0.2])
    fov = np.radians(75.0)
    position, look_at = framing(points, np.array([1.0, 1.0, 0.6]), fov)
    centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
    np.testing.assert_allclose(look_at, centre)
    view = (look_at - position) / np.linalg.norm(look_at - position)
    offsets = points - position
    angles = np.arccos(np.clip(offsets @ view / np.linalg.norm(offsets, axis=1), -1, 1))
    assert angles.max() < 0.5 * fov  # every point inside the (vertical) field of view
    single, _ = framing(points[:1], np.array([0.0, 0.0, 1.0]), fov)  # one point: a minimum size
    assert single[2] - points[0, 2] > 0.15
