"""Gizmo poses, sliders and choices: one geometry shared by the GUI, holograms and classifier."""

from __future__ import annotations

import math

import numpy as np
import pytest
from finite_differences import central_difference

from arc_editor.constraints import (
    Constraint,
    HeightConstraint,
    OrientationConstraint,
    OverUnderConstraint,
)
from arc_editor.constraints.base import axis_vector
from arc_editor.constraints.gizmo import Slider
from arc_editor.errors import ConstraintError
from arc_editor.geometry import quat_to_matrix, quaternion_z_to

IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


def axis_angle(axis: list[float], angle: float) -> np.ndarray:
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    return np.r_[math.cos(angle / 2), math.sin(angle / 2) * a]


CONSTRAINTS: list[Constraint] = [
    HeightConstraint(id="h", reference_height=0.3),
    HeightConstraint(id="h_below_x", reference_height=-0.2, direction="below", axis="x"),
    HeightConstraint(id="h_tilted", reference_height=0.45, axis=(0.6, 0.0, 0.8)),
    HeightConstraint(id="h_down", reference_height=0.1, axis=(0.0, 0.0, -1.0)),
    OrientationConstraint(id="o", reference_quaternion_wxyz=(0, 1, 0, 0), max_angle_deg=20),
    OrientationConstraint(
        id="o_twist",
        reference_quaternion_wxyz=tuple(axis_angle([1, 2, 3], 0.7)),
        max_angle_deg=35,
        axis="x",
        max_twist_deg=40,
    ),
    OverUnderConstraint(id="u", center=(0.6, 0.1, 0.2), radius=0.05),
    OverUnderConstraint(
        id="u_y", center=(0.5, -0.2, 0.3), radius=0.1, axis="y", height_min=-0.1, height_max=0.2
    ),
    OverUnderConstraint(id="u_tilted", center=(0.4, 0.0, 0.1), radius=0.08, axis=(0, 0.6, 0.8)),
]


@pytest.mark.parametrize("constraint", CONSTRAINTS, ids=lambda c: c.id)
def test_gizmo_round_trip_is_exact(constraint: Constraint) -> None:
    position, quaternion = constraint.gizmo_pose()
    assert position.shape == (3,) and quaternion.shape == (4,)
    assert np.linalg.norm(quaternion) == pytest.approx(1.0)
    assert constraint.with_gizmo_pose(position, quaternion) == constraint
    # the same rotation as −q, and float noise well below a millimetre, keep the file unchanged
    assert constraint.with_gizmo_pose(position + 1e-12, -quaternion) == constraint


@pytest.mark.parametrize(
    "constraint",
    [c for c in CONSTRAINTS if not isinstance(c, OrientationConstraint)],
    ids=lambda c: c.id,
)
def test_gizmo_z_is_the_constraint_axis(constraint: HeightConstraint | OverUnderConstraint) -> None:
    _, quaternion = constraint.gizmo_pose()
    np.testing.assert_allclose(
        quat_to_matrix(quaternion)[:, 2], axis_vector(constraint.axis), atol=1e-12
    )


@pytest.mark.parametrize(
    "axis", [[0, 0, 1], [0, 0, -1], [1, 0, 0], [0.3, -0.4, 0.866], [0, 1e-9, -1]]
)
def test_quaternion_z_to(axis: list[float]) -> None:
    n = np.asarray(axis) / np.linalg.norm(axis)
    np.testing.assert_allclose(quat_to_matrix(quaternion_z_to(n))[:, 2], n, atol=1e-8)


def test_height_gizmo_position_is_the_plane_point_nearest_the_origin() -> None:
    c = HeightConstraint(id="h", reference_height=0.45, axis=(0.6, 0.0, 0.8))
    position, _ = c.gizmo_pose()
    np.testing.assert_allclose(position, [0.27, 0.0, 0.36])


def test_moving_the_height_gizmo_moves_the_plane() -> None:
    c = HeightConstraint(id="h", reference_height=0.3)
    point, quat = np.array([[0.5, 0.0, 0.35]]), IDENTITY[None]
    assert c.test(point, quat)[0]
    position, q = c.gizmo_pose()
    # sliding within the plane changes nothing; lifting it 0.1 m raises the height
    assert c.with_gizmo_pose(position + np.array([0.2, -0.3, 0.0]), q) == c
    lifted = c.with_gizmo_pose(position + np.array([0.2, -0.3, 0.1]), q)
    assert lifted.reference_height == pytest.approx(0.4) and lifted.axis == "z"
    assert not lifted.test(point, quat)[0]


def test_height_residual_follows_the_gizmo_by_finite_differences() -> None:
    """∂r/∂(gizmo offset δ along n) = −s for a fixed point (r = s(h − p·n), h = h₀ + δ)."""
    point, quat = np.array([[0.1, 0.2, 0.3]]), IDENTITY[None]
    for direction, sign in (("above", 1.0), ("below", -1.0)):
        c = HeightConstraint(
            id="h", reference_height=0.2, axis=(0.0, 0.6, 0.8), direction=direction
        )
        position, q = c.gizmo_pose()
        n = axis_vector(c.axis)
        slope = central_difference(
            lambda at, c=c, q=q: c.with_gizmo_pose(at, q).residual(point, quat)[0],
            position,
            n,
            1e-4,
        )
        assert slope == pytest.approx(sign, rel=1e-6)


def test_rotating_the_height_gizmo_turns_the_normal() -> None:
    c = HeightConstraint(id="h", reference_height=0.3)
    to_x = axis_angle([0, 1, 0], math.pi / 2)  # local +z → world +x
    turned = c.with_gizmo_pose([0.7, 0.1, 0.3], to_x)
    assert turned.axis == "x"  # snapped to the name, readable in files
    assert turned.reference_height == pytest.approx(0.7)
    tilt = axis_angle([1, 0, 0], 0.3)
    tilted = c.with_gizmo_pose([0.5, 0.2, 0.4], tilt)
    assert isinstance(tilted.axis, tuple)
    n = quat_to_matrix(tilt)[:, 2]
    np.testing.assert_allclose(tilted.axis, n)
    # the new plane passes through the gizmo position, on the allowed side just above it
    assert tilted.reference_height == pytest.approx(np.dot([0.5, 0.2, 0.4], n))
    probe = np.array([[0.5, 0.2, 0.4]]) + np.array([[1e-4], [-1e-4]]) * n
    assert tilted.test(probe, np.tile(IDENTITY, (2, 1))).tolist() == [True, False]


def test_orientation_gizmo_sets_the_reference() -> None:
    c = OrientationConstraint(id="o", reference_quaternion_wxyz=(1, 0, 0, 0), max_angle_deg=10)
    position, q = c.gizmo_pose()
    np.testing.assert_array_equal(position, np.zeros(3))
    np.testing.assert_array_equal(q, IDENTITY)
    target = axis_angle([1, 0, 0], math.radians(60))
    moved = c.with_gizmo_pose([3.0, 2.0, 1.0], 2.5 * target)  # position ignored, q normalised
    np.testing.assert_allclose(moved.reference_quaternion_wxyz, target)
    pose = (np.zeros((1, 3)), target[None])
    assert not c.test(*pose)[0] and moved.test(*pose)[0]


def test_over_under_gizmo_moves_centre_and_axis() -> None:
    c = OverUnderConstraint(id="u", center=(0.6, 0.0, 0.1), radius=0.05)
    _, q = c.gizmo_pose()
    moved = c.with_gizmo_pose([0.4, 0.3, 0.1], q)
    assert moved.center == pytest.approx((0.4, 0.3, 0.1)) and moved.axis == "z"
    over_new_bowl = np.array([[0.41, 0.3, 0.5]]), IDENTITY[None]
    assert not c.test(*over_new_bowl)[0] and moved.test(*over_new_bowl)[0]
    sideways = c.with_gizmo_pose([0.6, 0.0, 0.1], axis_angle([1, 0, 0], -math.pi / 2))
    assert sideways.axis == "y"


@pytest.mark.parametrize("constraint", CONSTRAINTS, ids=lambda c: c.id)
@pytest.mark.parametrize(
    ("position", "quaternion", "field"),
    [
        ([math.nan, 0, 0], [1, 0, 0, 0], "gizmo.position"),
        ([0, math.inf, 0], [1, 0, 0, 0], "gizmo.position"),
        ([0, 0], [1, 0, 0, 0], "gizmo.position"),
        ([0, 0, 0], [math.nan, 0, 0, 0], "gizmo.quaternion_wxyz"),
        ([0, 0, 0], [1, -math.inf, 0, 0], "gizmo.quaternion_wxyz"),
        ([0, 0, 0], [0, 0, 0, 0], "gizmo.quaternion_wxyz"),
        ([0, 0, 0], [1e-9, 0, 0, 0], "gizmo.quaternion_wxyz"),
    ],
)
def test_degenerate_gizmo_poses_are_rejected(
    constraint: Constraint, position: list[float], quaternion: list[float], field: str
) -> None:
    with pytest.raises(ConstraintError) as caught:
        constraint.with_gizmo_pose(position, quaternion)
    assert caught.value.field == field


def test_sliders_describe_the_tunable_params() -> None:
    height = HeightConstraint(id="h", reference_height=0.3)
    assert height.sliders() == [Slider("reference_height", "height", -1.0, 1.5, 0.005, 0.3, "m")]
    assert height.choices() == {"direction": ("above", "below")}
    plain = OrientationConstraint(id="o", reference_quaternion_wxyz=(1, 0, 0, 0), max_angle_deg=15)
    assert [s.param for s in plain.sliders()] == ["max_angle_deg"]
    twist = plain.with_params(max_twist_deg=30)
    assert [(s.param, s.min, s.max, s.value) for s in twist.sliders()] == [
        ("max_angle_deg", 0.5, 179.5, 15.0),
        ("max_twist_deg", 0.5, 179.5, 30.0),
    ]
    assert plain.choices() == {}
    cylinder = OverUnderConstraint(id="u", center=(0, 0, 0), radius=0.05)
    assert [(s.param, s.min, s.max) for s in cylinder.sliders()] == [("radius", 0.005, 0.5)]
    bounded = cylinder.with_params(height_min=0.1, height_max=0.4)
    assert [s.param for s in bounded.sliders()] == ["radius", "height_min", "height_max"]
    assert cylinder.choices() == {}


def test_slider_range_covers_a_valid_file_value() -> None:
    tall = HeightConstraint(id="h", reference_height=2.0)
    (item,) = tall.sliders()
    assert item.min == -1.0 and item.max == 2.0 and item.value == 2.0
    assert tall.with_slider("reference_height", 2.0) == (tall, 2.0)


@pytest.mark.parametrize(
    ("constraint", "param", "value", "clamped"),
    [
        (CONSTRAINTS[0], "reference_height", 5.0, 1.5),
        (CONSTRAINTS[0], "reference_height", -3.0, -1.0),
        (CONSTRAINTS[0], "reference_height", 0.42, 0.42),
        (CONSTRAINTS[4], "max_angle_deg", 0.0, 0.5),
        (CONSTRAINTS[4], "max_angle_deg", 400, 179.5),
        (CONSTRAINTS[5], "max_twist_deg", -10.0, 0.5),
        (CONSTRAINTS[6], "radius", 0.0, 0.005),
        (CONSTRAINTS[6], "radius", 2.0, 0.5),
        (CONSTRAINTS[7], "height_min", 0.5, 0.195),  # stops one step below height_max = 0.2
        (CONSTRAINTS[7], "height_max", -0.5, -0.095),
    ],
)
def test_with_slider_clamps_and_reports(
    constraint: Constraint, param: str, value: float, clamped: float
) -> None:
    changed, shown = constraint.with_slider(param, value)
    assert shown == pytest.approx(clamped)
    assert changed.params()[param] == shown
    assert changed.with_params(**{param: constraint.params()[param]}) == constraint


@pytest.mark.parametrize(
    ("param", "value"),
    [
        ("reference_height", math.nan),
        ("reference_height", math.inf),
        ("reference_height", True),
        ("reference_height", "0.3"),
        ("direction", 1.0),
        ("nonsense", 0.1),
    ],
)
def test_with_slider_rejects_bad_input(param: str, value: object) -> None:
    with pytest.raises(ConstraintError) as caught:
        CONSTRAINTS[0].with_slider(param, value)
    assert caught.value.field == f"params.{param}"


def test_twist_slider_only_when_twist_is_bounded() -> None:
    with pytest.raises(ConstraintError, match="max_twist_deg"):
        CONSTRAINTS[4].with_slider("max_twist_deg", 20.0)


@pytest.mark.parametrize(
    "constraint",
    [
        HeightConstraint(id="h", reference_height=0.3),
        HeightConstraint(id="h2", reference_height=0.1, axis=(0.0, 0.6, 0.8), direction="below"),
        OrientationConstraint(
            id="o", reference_quaternion_wxyz=(0.5, 0.5, 0.5, 0.5), max_angle_deg=10.0
        ),
        OverUnderConstraint(id="u", center=(0.7, -0.3, 0.0), radius=0.05),
    ],
)
def test_gizmo_near_an_anchor_moves_only_what_the_constraint_ignores(constraint) -> None:
    anchor = np.array([0.8, 0.2, 0.5])
    position, quaternion = constraint.gizmo_pose_near(anchor)
    assert constraint.with_gizmo_pose(position, quaternion) == constraint
    if constraint.template == "height":
        normal = np.asarray(constraint.axis if not isinstance(constraint.axis, str) else (0, 0, 1))
        offset = anchor - position
        np.testing.assert_allclose(offset - (offset @ normal) * normal, 0.0, atol=1e-12)
    if constraint.template == "orientation":
        np.testing.assert_allclose(position, anchor)
