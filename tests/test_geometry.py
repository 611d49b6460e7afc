"""arc_editor.geometry: conventions, round trips, sign invariance, the unit tolerance, agreement
with scipy's Rotation, and bit-identity with the code it replaced (numpy's cross)."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from arc_editor import geometry
from arc_editor.constraints import OrientationConstraint
from arc_editor.errors import ConstraintError
from arc_editor.geometry import (
    UNIT_NORM_TOLERANCE,
    cross,
    from_rotation,
    is_unit_norm,
    matrix_to_quat,
    normalize,
    positive_w,
    quat_conjugate,
    quat_from_axis_angle,
    quat_multiply,
    quat_to_axis_angle,
    quat_to_matrix,
    quaternion_angle,
    quaternion_z_to,
    rotate,
    to_rotation,
    vector_angle,
    wxyz_to_xyzw,
    xyzw_to_wxyz,
)
from arc_editor.scene.schema import quaternion
from arc_editor.teleop import check_target
from arc_editor.validation import Invalid

IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])
QUARTER_Z = np.array([math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4)])


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20240611)


def random_quats(rng: np.random.Generator, *shape: int) -> np.ndarray:
    return normalize(rng.normal(size=(*shape, 4)))


def skew(w: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


# --------------------------------------------------------------------------- layering


def test_importing_geometry_loads_nothing_else_of_the_package() -> None:
    code = (
        "import sys, arc_editor.geometry; "
        "print(sorted(m for m in sys.modules if m.startswith('arc_editor')), "
        "'scipy' in sys.modules, 'mujoco' in sys.modules)"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    assert out.strip() == "['arc_editor', 'arc_editor.geometry'] False False"


# --------------------------------------------------------------------------- round trips


def test_matrix_round_trip(rng: np.random.Generator) -> None:
    q = random_quats(rng, 200)
    rotations = quat_to_matrix(q)
    np.testing.assert_allclose(
        rotations @ np.swapaxes(rotations, -1, -2),
        np.broadcast_to(np.eye(3), (200, 3, 3)),
        atol=1e-14,
    )
    np.testing.assert_allclose(np.linalg.det(rotations), 1.0, atol=1e-14)
    back = matrix_to_quat(rotations)
    assert np.all(back[:, 0] >= 0.0)
    np.testing.assert_allclose(back, positive_w(q), atol=1e-14)
    # MuJoCo's flat xmat rows and single matrices give the same quaternions
    np.testing.assert_array_equal(matrix_to_quat(rotations.reshape(-1, 9)), back)
    np.testing.assert_array_equal(matrix_to_quat(rotations[3]), back[3])


def test_xyzw_round_trip_is_exact(rng: np.random.Generator) -> None:
    q = random_quats(rng, 5, 3)
    xyzw = wxyz_to_xyzw(q)
    np.testing.assert_array_equal(xyzw[..., 3], q[..., 0])
    np.testing.assert_array_equal(xyzw_to_wxyz(xyzw), q)
    raw = ["x", "y", "z", "w"]
    assert [raw[i] for i in geometry.WXYZ_FROM_XYZW] == ["w", "x", "y", "z"]
    assert [["w", "x", "y", "z"][i] for i in geometry.XYZW_FROM_WXYZ] == raw


def test_axis_angle_round_trip(rng: np.random.Generator) -> None:
    axes = normalize(rng.normal(size=(100, 3)))
    angles = rng.uniform(0.0, math.pi, size=100)
    q = quat_from_axis_angle(axes, angles)
    back_axes, back_angles = quat_to_axis_angle(q)
    np.testing.assert_allclose(back_angles, angles, atol=1e-12)
    np.testing.assert_allclose(back_axes, axes, atol=1e-9)
    axis, angle = quat_to_axis_angle(IDENTITY)
    assert angle == 0.0
    np.testing.assert_array_equal(axis, [1.0, 0.0, 0.0])
    # −q: the same rotation, the same axis and angle
    back_axes, back_angles = quat_to_axis_angle(-q)
    np.testing.assert_allclose(back_angles, angles, atol=1e-12)


def test_scipy_round_trip(rng: np.random.Generator) -> None:
    q = positive_w(random_quats(rng, 50))
    np.testing.assert_allclose(from_rotation(to_rotation(q)), q, atol=1e-15)  # scipy renormalises
    assert np.all(from_rotation(to_rotation(-q))[:, 0] >= 0.0)


# --------------------------------------------------------------------------- sign invariance


def test_sign_invariance(rng: np.random.Generator) -> None:
    a, b = random_quats(rng, 2, 100)
    np.testing.assert_array_equal(quat_to_matrix(-a), quat_to_matrix(a))
    np.testing.assert_array_equal(quaternion_angle(a, -a), 0.0)
    np.testing.assert_array_equal(quaternion_angle(a, -b), quaternion_angle(a, b))
    np.testing.assert_array_equal(quaternion_angle(-a, b), quaternion_angle(a, b))
    np.testing.assert_array_equal(
        matrix_to_quat(quat_to_matrix(-a)), matrix_to_quat(quat_to_matrix(a))
    )
    np.testing.assert_array_equal(positive_w(-a), positive_w(a))


# --------------------------------------------------------------------------- known values


def test_known_angles() -> None:
    assert quaternion_angle(IDENTITY, QUARTER_Z) == pytest.approx(math.pi / 2)
    half_x = np.array([0.0, 1.0, 0.0, 0.0])
    assert quaternion_angle(IDENTITY, half_x) == pytest.approx(math.pi)
    tiny = quat_from_axis_angle([0.3, -0.2, 0.9], 2e-9)
    assert quaternion_angle(IDENTITY, tiny) == pytest.approx(2e-9, rel=1e-9)
    # non-unit inputs are normalised first
    assert quaternion_angle(3.0 * IDENTITY, 0.5 * QUARTER_Z) == pytest.approx(math.pi / 2)
    np.testing.assert_allclose(rotate(QUARTER_Z, [1.0, 0.0, 0.0]), [0.0, 1.0, 0.0], atol=1e-15)
    assert vector_angle([[1.0, 0.0, 0.0]], [0.0, 1.0, 0.0])[0] == pytest.approx(math.pi / 2)
    # atan2 form: exact where arccos of the dot product is not
    assert vector_angle([[1.0, 1e-9, 0.0]], [1.0, 0.0, 0.0])[0] == pytest.approx(1e-9, rel=1e-9)
    assert vector_angle([[-1.0, 1e-9, 0.0]], [1.0, 0.0, 0.0])[0] == pytest.approx(
        math.pi - 1e-9, rel=1e-15
    )


@pytest.mark.parametrize(
    "axis", [[0.0, 0.0, 1.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.2, -0.5, 0.3]]
)
def test_quaternion_z_to_turns_z_onto_the_axis(axis: list[float]) -> None:
    q = quaternion_z_to(axis)
    assert np.linalg.norm(q) == pytest.approx(1.0)
    n = np.asarray(axis) / np.linalg.norm(axis)
    np.testing.assert_allclose(rotate(q, [0.0, 0.0, 1.0]), n, atol=1e-12)
    # shortest arc: the turn is the angle between z and the axis
    assert quaternion_angle(IDENTITY, q) == pytest.approx(math.acos(np.clip(n[2], -1, 1)))


def test_stacks_broadcast(rng: np.random.Generator) -> None:
    q = random_quats(rng, 2, 3)
    assert quat_to_matrix(q).shape == (2, 3, 3, 3)
    assert quaternion_angle(q, IDENTITY).shape == (2, 3)
    assert quat_multiply(q, IDENTITY).shape == (2, 3, 4)
    assert rotate(q, rng.normal(size=(2, 3, 3))).shape == (2, 3, 3)
    assert matrix_to_quat(quat_to_matrix(q)).shape == (2, 3, 4)
    np.testing.assert_array_equal(quat_multiply(q, IDENTITY), q)


# --------------------------------------------------------------------------- the one tolerance


def test_unit_tolerance() -> None:
    assert UNIT_NORM_TOLERANCE == 1e-3
    inside = 1.0 + 0.999 * UNIT_NORM_TOLERANCE
    outside = 1.0 + 1.001 * UNIT_NORM_TOLERANCE
    assert is_unit_norm(inside) and is_unit_norm(2.0 - inside)
    assert not is_unit_norm(outside) and not is_unit_norm(2.0 - outside)
    np.testing.assert_array_equal(
        is_unit_norm(np.array([1.0, inside, outside, np.nan, np.inf])),
        [True, True, False, False, False],
    )


@pytest.mark.parametrize("scale", [1.0 + 0.9e-3, 1.0 - 0.9e-3, 1.0 + 1.1e-3, 1.0 - 1.1e-3])
def test_every_reader_uses_the_one_tolerance(scale: float) -> None:
    q = scale * QUARTER_Z
    accepted = abs(scale - 1.0) <= UNIT_NORM_TOLERANCE
    target = check_target([0.5, 0.0, 0.3], q)
    assert (target is not None) == accepted
    try:
        constraint = OrientationConstraint(
            id="o", reference_quaternion_wxyz=tuple(q), max_angle_deg=10.0
        )
    except ConstraintError:
        assert not accepted
    else:
        assert accepted
        assert np.linalg.norm(constraint.reference_quaternion_wxyz) == pytest.approx(1.0)
    try:
        quaternion()(list(q), "pose.quaternion_wxyz")
    except Invalid:
        assert not accepted
    else:
        assert accepted


# --------------------------------------------------------------------------- derivatives


def test_base_frame_angular_velocity_convention(rng: np.random.Generator) -> None:
    """The constraints' ∂/∂ω assume :math:`\\dot R = [\\omega]_\\times R` for
    :math:`q(\\varepsilon) = \\exp(\\varepsilon\\omega) \\otimes q` (ω in the base frame)."""
    q = random_quats(rng, 1)[0]
    omega = rng.normal(size=3)
    eps = 1e-6
    step = quat_from_axis_angle(omega, eps * np.linalg.norm(omega))
    numeric = (
        quat_to_matrix(quat_multiply(step, q))
        - quat_to_matrix(quat_multiply(quat_conjugate(step), q))
    ) / (2 * eps)
    np.testing.assert_allclose(numeric, skew(omega) @ quat_to_matrix(q), atol=1e-8)


def test_vector_angle_gradient_by_finite_differences(rng: np.random.Generator) -> None:
    """:math:`\\partial\\theta/\\partial\\omega = -(u \\times r)/\\lVert u \\times r \\rVert`
    under :math:`\\dot u = \\omega \\times u` (the orientation cone's gradient)."""
    u = normalize(rng.normal(size=3))
    r = normalize(rng.normal(size=3))
    analytic = -cross(u, r) / np.linalg.norm(cross(u, r))
    eps = 1e-6
    numeric = np.empty(3)
    for i in range(3):
        e = np.zeros(3)
        e[i] = eps
        plus = rotate(quat_from_axis_angle(e, eps), u)
        minus = rotate(quat_from_axis_angle(-e, eps), u)
        numeric[i] = (vector_angle(plus[None], r)[0] - vector_angle(minus[None], r)[0]) / (2 * eps)
    np.testing.assert_allclose(numeric, analytic, atol=1e-8)


# --------------------------------------------------------------------------- agreement with scipy


def test_agreement_with_scipy(rng: np.random.Generator) -> None:
    a, b = random_quats(rng, 2, 300)
    ra, rb = to_rotation(a), to_rotation(b)
    np.testing.assert_allclose(quat_to_matrix(a), ra.as_matrix(), atol=1e-14)
    np.testing.assert_allclose(
        positive_w(quat_multiply(a, b)),
        positive_w((ra * rb).as_quat(scalar_first=True)),
        atol=1e-14,
    )
    np.testing.assert_allclose(quaternion_angle(a, b), (ra.inv() * rb).magnitude(), atol=1e-12)
    v = rng.normal(size=(300, 3))
    np.testing.assert_allclose(rotate(a, v), ra.apply(v), atol=1e-14)
    np.testing.assert_allclose(
        matrix_to_quat(ra.as_matrix()), positive_w(ra.as_quat(scalar_first=True)), atol=1e-14
    )
    np.testing.assert_allclose(
        positive_w(quat_conjugate(a)), positive_w(ra.inv().as_quat(scalar_first=True)), atol=1e-15
    )
    rotvec = rng.normal(size=(300, 3))
    angle = np.linalg.norm(rotvec, axis=1)
    np.testing.assert_allclose(
        positive_w(quat_from_axis_angle(rotvec, angle)),
        from_rotation(Rotation.from_rotvec(rotvec)),
        atol=1e-14,
    )
    axes, angles = quat_to_axis_angle(a)
    np.testing.assert_allclose(axes * angles[:, None], ra.as_rotvec(), atol=1e-12)
    np.testing.assert_allclose(wxyz_to_xyzw(a), ra.as_quat(), atol=1e-15)


def test_cross_is_numpys_bit_for_bit(rng: np.random.Generator) -> None:
    a = rng.normal(size=(50, 3))
    b = rng.normal(size=(50, 3))
    np.testing.assert_array_equal(cross(a, b), np.cross(a, b))
    np.testing.assert_array_equal(cross(a, b[0]), np.cross(a, b[0]))
    np.testing.assert_array_equal(cross(a[0], b[0]), np.cross(a[0], b[0]))


def test_perpendicular_basis_is_right_handed_and_orthonormal() -> None:
    from arc_editor.geometry import perpendicular_basis

    rng = np.random.default_rng(3)
    for n in [np.array([1.0, 0, 0]), np.array([0, 0, 1.0]), *rng.normal(size=(20, 3))]:
        n = n / np.linalg.norm(n)
        e1, e2 = perpendicular_basis(n)
        frame = np.stack([e1, e2, n], axis=1)
        np.testing.assert_allclose(frame.T @ frame, np.eye(3), atol=1e-12)
        assert np.linalg.det(frame) == pytest.approx(1.0)


def test_one_quaternion_matrix_has_the_batch_bits(rng: np.random.Generator) -> None:
    """The single-pose fast path (IK and planner inner loops) is the array path, bit for bit."""
    quats = rng.normal(size=(500, 4))  # unnormalised on purpose: both paths normalise
    batch = quat_to_matrix(quats)
    for quat, expected in zip(quats, batch, strict=True):
        assert np.array_equal(quat_to_matrix(quat), expected)
        assert np.array_equal(quat_to_matrix(quat[None])[0], expected)
    assert quat_to_matrix(quats[0]).shape == (3, 3)
    assert quat_to_matrix(quats[:1]).shape == (1, 3, 3)


def test_one_matrix_quaternion_has_the_batch_bits(rng: np.random.Generator) -> None:
    rotations = quat_to_matrix(rng.normal(size=(300, 4)))
    batch = matrix_to_quat(rotations)
    for rotation, expected in zip(rotations, batch, strict=True):
        assert np.array_equal(matrix_to_quat(rotation), expected)
        assert np.array_equal(matrix_to_quat(rotation.reshape(9)), expected)
    assert matrix_to_quat(rotations[:1]).shape == (1, 4)
