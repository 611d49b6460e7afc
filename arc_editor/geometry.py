r"""Rotations and unit quaternions: the project's one home for them.

**Convention.** A quaternion is :math:`q = (w, x, y, z) = (w, v)`, scalar first (as mink, MuJoCo,
viser and every file of the project write it; scipy's default and cairo-lfd's files are
:math:`(x, y, z, w)`, see :func:`wxyz_to_xyzw`). It is a Hamilton quaternion of norm 1 and acts
actively: the tool rotation :math:`R(q)` maps tool-frame vectors into the base frame,
:math:`u = R(q)\,a`. :math:`q` and :math:`-q` are the same rotation; the project stores
the hemisphere :math:`w \ge 0` (:func:`positive_w`) and every comparison here is sign-blind.

Every function takes stacks: a trailing axis of 4 (quaternions), 3 (vectors) or 3 × 3
(matrices) after any leading axes. They are numpy written out rather than
``scipy.spatial.transform.Rotation`` or ``mink.SO3``: the orientation constraint calls them per
sample of a rejection sampler and the teleoperation IK several times per step at up to 1 kHz,
mostly with one pose, where building a ``Rotation`` costs more than the maths (measured on the
2-core test machine, one pose: :func:`rotate` 20 µs vs ``Rotation.apply`` 56 µs,
:func:`quaternion_angle` 44 µs vs 128 µs, :func:`quat_multiply` 25 µs vs 135 µs). Where scipy is
faster (``as_matrix`` of a stack; ``mink.SO3(q).as_matrix()``, MuJoCo's ``mju_quat2Mat``, for
one pose) the last bits differ, and these functions reproduce the constraint, FK and demo
code they replaced bit for bit, so every residual, sample and learnt skill stays the same.
:func:`to_rotation` / :func:`from_rotation` hand over to scipy for its slerp and rotation
vectors where speed does not matter.

Importing this module imports numpy only, so any layer of the package may use it.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:
    from scipy.spatial.transform import Rotation

UNIT_NORM_TOLERANCE = 1e-3
"""How far from norm 1 a quaternion (or unit axis) read from a file, a scene or a tong may be:
closer is rounding of typed digits and is normalised; further is a mistake and is refused."""

WXYZ_FROM_XYZW = (3, 0, 1, 2)
"""Indices that reorder (x, y, z, w) into (w, x, y, z) (also for raw values before validation)."""
XYZW_FROM_WXYZ = (1, 2, 3, 0)
"""Indices that reorder (w, x, y, z) into (x, y, z, w)."""

_CONJUGATE = np.array([1.0, -1.0, -1.0, -1.0])


# --------------------------------------------------------------------------- norms


@overload
def is_unit_norm(norm: float) -> bool: ...
@overload
def is_unit_norm(norm: NDArray[np.float64]) -> NDArray[np.bool_]: ...
def is_unit_norm(norm: float | NDArray[np.float64]) -> bool | NDArray[np.bool_]:
    r"""Whether :math:`\lvert \lVert q \rVert - 1 \rvert \le` :data:`UNIT_NORM_TOLERANCE`
    (elementwise for an array of norms; NaN is not unit)."""
    return abs(norm - 1.0) <= UNIT_NORM_TOLERANCE  # type: ignore[no-any-return]


def normalize(vectors: ArrayLike) -> NDArray[np.float64]:
    r""":math:`v / \lVert v \rVert` along the last axis (quaternions or 3-vectors)."""
    v = np.asarray(vectors, dtype=float)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def positive_w(quaternions_wxyz: ArrayLike) -> NDArray[np.float64]:
    """The same rotations in the stored hemisphere :math:`w \\ge 0` (:math:`q \\to -q` where
    :math:`w < 0`)."""
    q = np.asarray(quaternions_wxyz, dtype=float)
    return np.where(q[..., :1] < 0.0, -q, q)


# --------------------------------------------------------------------------- vectors


def cross(a: ArrayLike, b: ArrayLike) -> NDArray[np.float64]:
    """:math:`a \\times b` of (…, 3) vectors (broadcast).

    The same products and differences as ``np.cross`` (so the same bits), without its
    axis-juggling overhead, which was a fifth of a constrained teleop IK step.
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a1 * b2 - a2 * b1
    out[..., 1] = a2 * b0 - a0 * b2
    out[..., 2] = a0 * b1 - a1 * b0
    return out


def vector_angle(u: ArrayLike, r: ArrayLike) -> NDArray[np.float64]:
    r"""Angle (rad, :math:`[0, \pi]`) between directions ``u`` (…, 3) and one direction ``r`` (3,):

    .. math::

        \theta = \operatorname{atan2}(\lVert u \times r \rVert,\; u \cdot r),

    exact near 0 and :math:`\pi`, where :math:`\arccos(u \cdot r)` loses half the digits.
    """
    u = np.asarray(u, dtype=float)
    r = np.asarray(r, dtype=float)
    return np.arctan2(np.linalg.norm(cross(u, r), axis=-1), u @ r)


# --------------------------------------------------------------------------- quaternion algebra


def quat_multiply(a: ArrayLike, b: ArrayLike) -> NDArray[np.float64]:
    r"""Hamilton product :math:`a \otimes b` of (…, 4) quaternions (broadcast):

    .. math::

        (w_a, v_a) \otimes (w_b, v_b) = (w_a w_b - v_a \cdot v_b,\;
            w_a v_b + w_b v_a + v_a \times v_b),

    so :math:`R(a \otimes b) = R(a)\,R(b)`.
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    aw, av = a[..., :1], a[..., 1:]
    bw, bv = b[..., :1], b[..., 1:]
    w = aw * bw - np.sum(av * bv, axis=-1, keepdims=True)
    v = aw * bv + bw * av + cross(av, bv)
    return np.concatenate([w, v], axis=-1)


def quat_conjugate(quaternions_wxyz: ArrayLike) -> NDArray[np.float64]:
    r""":math:`\bar q = (w, -v)`, the inverse rotation of a unit quaternion."""
    return np.asarray(quaternions_wxyz, dtype=float) * _CONJUGATE


def quaternion_angle(a: ArrayLike, b: ArrayLike) -> NDArray[np.float64]:
    r"""Geodesic angle (rad, :math:`[0, \pi]`) between the rotations of (…, 4) quaternions,
    normalised first. With :math:`\bar a \otimes b = (w, v)`:

    .. math::

        \theta = 2 \operatorname{atan2}(\lVert v \rVert,\; \lvert w \rvert),

    sign-blind (:math:`q` and :math:`-q` give 0) and exact for small angles, where
    :math:`2 \arccos \lvert a \cdot b \rvert` loses half the digits.
    """
    a = normalize(a)
    b = normalize(b)
    w1, v1 = a[..., :1], a[..., 1:]
    w2, v2 = b[..., :1], b[..., 1:]
    w = w1[..., 0] * w2[..., 0] + np.sum(v1 * v2, axis=-1)
    v = w1 * v2 - w2 * v1 - cross(v1, v2)
    return 2.0 * np.arctan2(np.linalg.norm(v, axis=-1), np.abs(w))


# --------------------------------------------------------------------------- matrices


def quat_to_matrix(quaternions_wxyz: ArrayLike) -> NDArray[np.float64]:
    r"""Rotation matrices (…, 3, 3) of quaternions (…, 4), normalised first:

    .. math::

        R = \begin{pmatrix}
            1 - 2(y^2 + z^2) & 2(xy - wz) & 2(xz + wy) \\
            2(xy + wz) & 1 - 2(x^2 + z^2) & 2(yz - wx) \\
            2(xz - wy) & 2(yz + wx) & 1 - 2(x^2 + y^2)
        \end{pmatrix}.
    """
    raw = np.asarray(quaternions_wxyz, dtype=float)
    if raw.size == 4:  # one pose (the IK and planner inner loops): float arithmetic, same bits
        return np.array(_one_quat_to_matrix(*raw.ravel().tolist())).reshape(*raw.shape[:-1], 3, 3)
    quats = normalize(raw)
    w, x, y, z = quats[..., 0], quats[..., 1], quats[..., 2], quats[..., 3]
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz = x * y, x * z, y * z
    wx, wy, wz = w * x, w * y, w * z
    out = np.empty((*quats.shape[:-1], 3, 3))
    out[..., 0, 0] = 1 - 2 * (yy + zz)
    out[..., 0, 1] = 2 * (xy - wz)
    out[..., 0, 2] = 2 * (xz + wy)
    out[..., 1, 0] = 2 * (xy + wz)
    out[..., 1, 1] = 1 - 2 * (xx + zz)
    out[..., 1, 2] = 2 * (yz - wx)
    out[..., 2, 0] = 2 * (xz - wy)
    out[..., 2, 1] = 2 * (yz + wx)
    out[..., 2, 2] = 1 - 2 * (xx + yy)
    return out


def _one_quat_to_matrix(w: float, x: float, y: float, z: float) -> list[list[float]]:
    """:func:`quat_to_matrix` of one quaternion in Python floats: the same IEEE operations in the
    same order as the array path (so the same bits), without ~30 array operations of overhead
    on a (1, 4) array — two thirds of a constraint row's cost in the projection loop."""
    norm = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / norm, x / norm, y / norm, z / norm
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz = x * y, x * z, y * z
    wx, wy, wz = w * x, w * y, w * z
    return [
        [1 - 2 * (yy + zz), 2 * (xy - wz), 2 * (xz + wy)],
        [2 * (xy + wz), 1 - 2 * (xx + zz), 2 * (yz - wx)],
        [2 * (xz - wy), 2 * (yz + wx), 1 - 2 * (xx + yy)],
    ]


def matrix_to_quat(rotations: ArrayLike) -> NDArray[np.float64]:
    """Unit quaternions (…, 4), :math:`w \\ge 0`, of rotation matrices (…, 3, 3) or MuJoCo's
    flat (…, 9) ``xmat`` rows.

    MuJoCo's own conversion (``mju_mat2Quat``), so a pose read from a simulation or from FK is
    the quaternion MuJoCo itself would use; imported here so that importing this module does
    not load MuJoCo.
    """
    import mujoco

    mats = np.asarray(rotations, dtype=float)
    if mats.shape in ((3, 3), (9,)):  # one pose (the planner's projection loop): no batching
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, np.ascontiguousarray(mats).reshape(9))
        return -quat if quat[0] < 0.0 else quat
    lead = mats.shape[:-2] if mats.shape[-2:] == (3, 3) else mats.shape[:-1]
    flat = np.ascontiguousarray(mats).reshape(-1, 9)
    quats = np.empty((flat.shape[0], 4))
    for row, mat in zip(quats, flat, strict=True):
        mujoco.mju_mat2Quat(row, mat)
    np.negative(quats, out=quats, where=quats[:, :1] < 0.0)
    return quats.reshape(*lead, 4)


def rotate(quaternions_wxyz: ArrayLike, vectors: ArrayLike) -> NDArray[np.float64]:
    """:math:`R(q)\\,a`: ``vectors`` (3,) or (…, 3) rotated by quaternions (…, 4) (broadcast)."""
    matrices = quat_to_matrix(quaternions_wxyz)
    a = np.asarray(vectors, dtype=float)
    if a.ndim == 1:
        return matrices @ a
    return (matrices @ a[..., None])[..., 0]


def quaternion_z_to(axis: ArrayLike) -> NDArray[np.float64]:
    r"""The shortest-arc rotation (4,) taking :math:`\hat z` to the direction ``axis`` (3,):

    .. math::

        q = \frac{(1 + n_z,\; -n_y,\; n_x,\; 0)}{\lVert (1 + n_z, -n_y, n_x, 0) \rVert},
        \qquad n = \frac{axis}{\lVert axis \rVert},

    with :math:`q = (0, 1, 0, 0)` (half a turn about :math:`x`) when :math:`n = -\hat z`.
    """
    n = np.asarray(axis, dtype=float)
    n = n / np.linalg.norm(n)
    q = np.array([1.0 + n[2], -n[1], n[0], 0.0])
    norm = float(np.linalg.norm(q))
    if norm < 1e-9:
        return np.array([0.0, 1.0, 0.0, 0.0])
    return q / norm


# --------------------------------------------------------------------------- axis–angle


def quat_from_axis_angle(axis: ArrayLike, angle: ArrayLike) -> NDArray[np.float64]:
    r""":math:`q = (\cos\tfrac{\theta}{2},\; \sin\tfrac{\theta}{2}\, n)` for axes (…, 3)
    (normalised) and angles (…) in radians."""
    n = normalize(axis)
    half = 0.5 * np.asarray(angle, dtype=float)
    return np.concatenate([np.cos(half)[..., None], np.sin(half)[..., None] * n], axis=-1)


def quat_to_axis_angle(
    quaternions_wxyz: ArrayLike,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    r"""Unit axes (…, 3) and angles (…) in :math:`[0, \pi]` of quaternions (…, 4):
    :math:`\theta = 2 \operatorname{atan2}(\lVert v \rVert, \lvert w \rvert)`, :math:`n =
    \operatorname{sign}(w)\, v / \lVert v \rVert` (:math:`\hat x` for the identity)."""
    q = positive_w(normalize(quaternions_wxyz))
    v = q[..., 1:]
    sin = np.linalg.norm(v, axis=-1)
    safe = np.where(sin > 0.0, sin, 1.0)[..., None]
    axes = np.where(sin[..., None] > 0.0, v / safe, np.array([1.0, 0.0, 0.0]))
    return axes, 2.0 * np.arctan2(sin, q[..., 0])


# --------------------------------------------------------------------------- other conventions


def wxyz_to_xyzw(quaternions_wxyz: ArrayLike) -> NDArray[np.float64]:
    """(…, 4) scalar-first → scalar-last (cairo-lfd files, ``Rotation.from_quat``'s default)."""
    return np.asarray(quaternions_wxyz, dtype=float)[..., list(XYZW_FROM_WXYZ)]


def xyzw_to_wxyz(quaternions_xyzw: ArrayLike) -> NDArray[np.float64]:
    """(…, 4) scalar-last → the project's scalar-first order."""
    return np.asarray(quaternions_xyzw, dtype=float)[..., list(WXYZ_FROM_XYZW)]


def to_rotation(quaternions_wxyz: ArrayLike) -> Rotation:
    """A scipy ``Rotation`` of (…, 4) quaternions, for its slerp, rotation vectors and
    composition where speed does not matter."""
    from scipy.spatial.transform import Rotation

    return Rotation.from_quat(np.asarray(quaternions_wxyz, dtype=float), scalar_first=True)


def from_rotation(rotation: Rotation) -> NDArray[np.float64]:
    """The quaternions (…, 4), :math:`w \\ge 0`, of a scipy ``Rotation``."""
    return positive_w(rotation.as_quat(scalar_first=True))


def perpendicular_basis(n: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Unit :math:`e_1, e_2` with :math:`(e_1, e_2, n)` right-handed and orthonormal."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = helper - (helper @ n) * n
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(n, e1)
