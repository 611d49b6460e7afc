"""The three constraint templates: tests vs residuals, Jacobians vs finite differences, params."""

from __future__ import annotations

import math

import numpy as np
import pytest
from finite_differences import central_jacobian

from arc_editor.constraints import (
    Constraint,
    HeightConstraint,
    OrientationConstraint,
    OverUnderConstraint,
    constraint_from_json,
)
from arc_editor.errors import ConstraintError, InputFileError
from arc_editor.robot import Sawyer

REF = (0.5, 0.5, 0.5, 0.5)


def random_quats(rng: np.random.Generator, n: int) -> np.ndarray:
    quats = rng.normal(size=(n, 4))
    return quats / np.linalg.norm(quats, axis=1, keepdims=True)


CONSTRAINTS: list[Constraint] = [
    HeightConstraint(id="above", reference_height=0.1),
    HeightConstraint(id="below", reference_height=-0.1, direction="below", axis=(0.6, 0.0, 0.8)),
    OverUnderConstraint(id="bowl", center=(0.5, -0.2, 0.0), radius=0.3),
    OverUnderConstraint(
        id="bowl_h", center=(0.5, 0.0, 0.0), radius=0.4, axis="x", height_min=-0.2, height_max=0.3
    ),
    OrientationConstraint(id="cone_x", reference_quaternion_wxyz=REF, axis="x", max_angle_deg=60),
    OrientationConstraint(
        id="cone_v", reference_quaternion_wxyz=REF, axis=(0.0, 0.6, 0.8), max_angle_deg=100
    ),
    OrientationConstraint(
        id="twist", reference_quaternion_wxyz=REF, axis="z", max_angle_deg=120, max_twist_deg=90
    ),
]


@pytest.mark.parametrize("constraint", CONSTRAINTS, ids=lambda c: c.id)
def test_test_agrees_with_residual_sign(constraint: Constraint) -> None:
    rng = np.random.default_rng(1)
    positions = rng.uniform(-1.0, 1.0, size=(2000, 3))
    quats = random_quats(rng, 2000)
    residual = constraint.residual(positions, quats)
    passes = constraint.test(positions, quats)
    assert residual.shape == passes.shape == (2000,)
    clear = np.abs(residual) > 1e-9
    assert 0.01 < passes.mean() < 0.99  # both outcomes occur
    np.testing.assert_array_equal(passes[clear], residual[clear] <= 0.0)


def test_height_residual_is_signed_distance() -> None:
    above = HeightConstraint(id="h", reference_height=0.25)
    below = above.with_params(direction="below")
    p = np.array([[0.0, 0.0, 0.2], [0.0, 0.0, 0.4]])
    q = np.tile([1.0, 0, 0, 0], (2, 1))
    np.testing.assert_allclose(above.residual(p, q), [0.05, -0.15])
    np.testing.assert_allclose(below.residual(p, q), [-0.05, 0.15])


def test_over_under_residual_is_distance_minus_radius() -> None:
    c = OverUnderConstraint(id="o", center=(1.0, 1.0, 5.0), radius=0.1, height_max=0.5)
    q = np.tile([1.0, 0, 0, 0], (3, 1))
    p = np.array([[1.3, 1.4, 5.0], [1.0, 1.05, -3.0], [1.0, 1.0, 5.8]])
    np.testing.assert_allclose(c.residual(p, q), [0.4, -0.05, 0.3])


def test_orientation_angle_is_absolute_geodesic() -> None:
    c = OrientationConstraint(id="u", reference_quaternion_wxyz=(1, 0, 0, 0), max_angle_deg=10)
    angles = np.radians([-170.0, -30.0, -5.0, 0.0, 5.0, 30.0, 179.9])
    # rotation about y tilts the z axis by |angle| whatever the sign
    quats = np.stack([np.cos(angles / 2), 0 * angles, np.sin(angles / 2), 0 * angles], axis=1)
    theta, phi = c.angles(np.zeros((7, 3)), quats)
    np.testing.assert_allclose(theta, np.abs(angles), atol=1e-12)
    np.testing.assert_allclose(phi, 0.0, atol=1e-12)
    np.testing.assert_array_equal(c.test(np.zeros((7, 3)), quats), np.abs(angles) <= c.max_angle)
    # a tiny angle is resolved (arccos of a dot product would round it to 0)
    tiny = np.array([[math.cos(5e-9), 0.0, math.sin(5e-9), 0.0]])
    assert c.angles(np.zeros((1, 3)), tiny)[0][0] == pytest.approx(1e-8, rel=1e-6)


def test_orientation_twist_is_rotation_about_the_axis() -> None:
    c = OrientationConstraint(
        id="u", reference_quaternion_wxyz=(1, 0, 0, 0), max_angle_deg=10, max_twist_deg=20
    )
    twist = np.radians(-35.0)
    quat = np.array([[math.cos(twist / 2), 0.0, 0.0, math.sin(twist / 2)]])  # about tool z
    theta, phi = c.angles(np.zeros((1, 3)), quat)
    assert theta[0] == pytest.approx(0.0, abs=1e-12)
    assert phi[0] == pytest.approx(abs(twist))
    assert c.residual(np.zeros((1, 3)), quat)[0] == pytest.approx(abs(twist) - math.radians(20))
    assert not c.test(np.zeros((1, 3)), quat)[0]
    free = c.with_params(max_twist_deg=None)
    assert free.test(np.zeros((1, 3)), quat)[0]


@pytest.mark.parametrize("constraint", CONSTRAINTS, ids=lambda c: c.id)
def test_jacobian_matches_central_finite_differences(robot: Sawyer, constraint: Constraint) -> None:
    rng = np.random.default_rng(7)
    lower, upper = robot.joint_limits.lower, robot.joint_limits.upper
    eps = 1e-6
    checked = 0
    while checked < 25:
        q = rng.uniform(lower, upper)
        position, quat = robot.fk_pose(q)
        p, quats = position[None], quat[None]
        terms = constraint.terms(p, quats / np.linalg.norm(quats))
        values = np.sort(terms.value[0])
        if isinstance(constraint, OrientationConstraint):
            theta, phi = constraint.angles(p, quats)
            if min(theta[0], math.pi - theta[0], phi[0], math.pi - phi[0]) < 1e-3:
                continue  # non-differentiable points
        if (
            isinstance(constraint, OverUnderConstraint)
            and terms.value[0, 0] + constraint.radius < 1e-3
        ):
            continue
        if len(values) > 1 and values[-1] - values[-2] < 1e-3:
            continue  # the max switches terms here
        jac = constraint.jacobian_q(robot, q)
        assert jac.shape == (7,)
        numeric = central_jacobian(lambda x: constraint.residual_q(robot, x), q, eps)
        np.testing.assert_allclose(jac, numeric, atol=1e-6)
        checked += 1


def test_twist_term_is_exercised_by_the_jacobian_test() -> None:
    rng = np.random.default_rng(7)
    twist = CONSTRAINTS[-1]
    terms = twist.terms(np.zeros((500, 3)), random_quats(rng, 500))
    assert 0.2 < np.mean(terms.value.argmax(axis=1) == 1) < 0.8


@pytest.mark.parametrize("constraint", CONSTRAINTS, ids=lambda c: c.id)
def test_json_round_trip_and_with_params(constraint: Constraint) -> None:
    payload = constraint.to_json()
    assert constraint_from_json(payload) == constraint
    import json

    assert json.loads(json.dumps(payload)) == payload
    renamed = constraint.with_params(name="something")
    assert renamed.name == "something" and constraint.name == ""
    with pytest.raises(AttributeError):
        constraint.id = "other"  # type: ignore[misc]


def test_params_use_degrees_and_lists() -> None:
    c = OrientationConstraint(id="u", reference_quaternion_wxyz=[1, 0, 0, 0], max_angle_deg=15)
    assert c.params() == {
        "reference_quaternion_wxyz": [1.0, 0.0, 0.0, 0.0],
        "max_angle_deg": 15.0,
        "axis": "z",
        "max_twist_deg": None,
    }
    wider = c.with_params(max_angle_deg=20)
    assert wider.max_angle == pytest.approx(math.radians(20)) and c.max_angle_deg == 15.0


BAD = [
    ({"template": "over_under", "params": {"center": [0, 0, 0], "radius": 0.0}}, "params.radius"),
    ({"template": "over_under", "params": {"center": [0, 0, 0], "radius": -1}}, "params.radius"),
    ({"template": "over_under", "params": {"center": [0, 0], "radius": 1}}, "params.center"),
    ({"template": "over_under", "params": {"radius": 1}}, "params.center"),
    (
        {
            "template": "orientation",
            "params": {"reference_quaternion_wxyz": [1, 0, 0, 0], "max_angle_deg": 180},
        },
        "params.max_angle_deg",
    ),
    (
        {
            "template": "orientation",
            "params": {"reference_quaternion_wxyz": [1, 0, 0, 0], "max_angle_deg": 0},
        },
        "params.max_angle_deg",
    ),
    (
        {
            "template": "orientation",
            "params": {
                "reference_quaternion_wxyz": [1, 0, 0, 0],
                "max_angle_deg": 10,
                "max_twist_deg": -3,
            },
        },
        "params.max_twist_deg",
    ),
    (
        {
            "template": "orientation",
            "params": {"reference_quaternion_wxyz": [1, 1, 0, 0], "max_angle_deg": 10},
        },
        "params.reference_quaternion_wxyz",
    ),
    (
        {
            "template": "orientation",
            "params": {"reference_quaternion_wxyz": [1, 0, 0, 0], "max_angle_deg": 10, "axis": "w"},
        },
        "params.axis",
    ),
    ({"template": "height", "params": {"reference_height": 0.1, "axis": [0, 0, 2]}}, "params.axis"),
    ({"template": "height", "params": {"reference_height": "high"}}, "params.reference_height"),
    (
        {"template": "height", "params": {"reference_height": 0.1, "direction": "up"}},
        "params.direction",
    ),
    ({"template": "height", "params": {"reference_height": 0.1, "colour": 1}}, "params.colour"),
    ({"template": "height", "params": {}}, "params.reference_height"),
    ({"template": "cylinder", "params": {}}, "template"),
    ({"params": {}}, "template"),
]


@pytest.mark.parametrize(("entry", "field"), BAD, ids=[field for _, field in BAD])
def test_bad_inputs_name_the_field(entry: dict, field: str) -> None:
    with pytest.raises(ConstraintError) as info:
        constraint_from_json({"id": "c", **entry})
    assert isinstance(info.value, InputFileError)
    assert info.value.field == field
    assert info.value.expected


@pytest.mark.parametrize("bad_id", ["", "has space", "and", "not", "é", 3])
def test_bad_ids(bad_id: object) -> None:
    with pytest.raises(ConstraintError, match="identifier"):
        HeightConstraint(id=bad_id, reference_height=0.0)  # type: ignore[arg-type]


def test_with_params_rejects_unknown_and_invalid() -> None:
    c = OverUnderConstraint(id="o", center=(0, 0, 0), radius=0.1)
    with pytest.raises(ConstraintError) as info:
        c.with_params(diameter=0.2)
    assert info.value.field == "params.diameter"
    with pytest.raises(ConstraintError) as info:
        c.with_params(radius=0)
    assert info.value.field == "params.radius"
    with pytest.raises(ConstraintError) as info:
        c.with_params(height_min=0.5, height_max=0.1)
    assert info.value.field == "params.height_max"


def test_pose_shapes_are_checked() -> None:
    c = HeightConstraint(id="h", reference_height=0.0)
    with pytest.raises(ValueError, match="positions"):
        c.test(np.zeros(3), np.zeros(4))
    with pytest.raises(ValueError, match="quaternions"):
        c.residual(np.zeros((2, 3)), np.zeros((3, 4)))


def test_admitting_names_the_loosest_parameter_that_admits_a_pose() -> None:
    """What the editor tells a person about a keyframe none of whose samples satisfies a
    constraint: the parameter value that would admit the best one."""
    import math

    from arc_editor.constraints import HeightConstraint, OrientationConstraint, OverUnderConstraint

    identity = np.array([[1.0, 0.0, 0.0, 0.0]])
    tilts = np.radians([30.0, 20.0])  # tool x tilted about z by 30° and 20°
    quats = np.stack([np.cos(tilts / 2), 0 * tilts, 0 * tilts, np.sin(tilts / 2)], axis=1)
    cone = OrientationConstraint(
        id="up", reference_quaternion_wxyz=(1.0, 0.0, 0.0, 0.0), max_angle_deg=10.0, axis="x"
    )
    assert cone.admitting(np.zeros((2, 3)), quats) == "max_angle_deg ≥ 20.0"
    assert cone.with_params(max_angle_deg=25.0).admitting(np.zeros((2, 3)), quats) == ""
    points = np.array([[0.0, 0.0, 0.10], [0.0, 0.0, 0.20]])
    above = HeightConstraint(id="h", reference_height=0.3, direction="above")
    assert above.admitting(points, np.repeat(identity, 2, 0)) == "reference_height ≤ 0.200 m"
    below = HeightConstraint(id="h", reference_height=0.05, direction="below")
    assert below.admitting(points, np.repeat(identity, 2, 0)) == "reference_height ≥ 0.100 m"
    ring = OverUnderConstraint(id="o", center=(0.0, 0.0, 0.0), radius=0.05)
    far = np.array([[0.3, 0.0, 0.0], [0.0, 0.12, 0.5]])
    assert ring.admitting(far, np.repeat(identity, 2, 0)) == "radius ≥ 0.120 m"
    assert math.isclose(float(ring.admitting(far, np.repeat(identity, 2, 0)).split()[-2]), 0.12)
