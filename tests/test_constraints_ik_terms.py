"""IK forms of the constraints: the zero sets of the residual, gradients by finite differences."""

from __future__ import annotations

import numpy as np
import pytest
from finite_differences import central_jacobian
from scipy.spatial.transform import Rotation

from arc_editor.constraints import HeightConstraint, OrientationConstraint, OverUnderConstraint

CONSTRAINTS = [
    HeightConstraint(id="h", reference_height=0.2),
    OrientationConstraint(
        id="o", reference_quaternion_wxyz=(0.0, 1.0, 0.0, 0.0), max_angle_deg=15.0, axis="z"
    ),
    OrientationConstraint(
        id="t",
        reference_quaternion_wxyz=(0.5, 0.5, 0.5, 0.5),
        max_angle_deg=120.0,
        axis="x",
        max_twist_deg=20.0,
    ),
    OverUnderConstraint(id="u", center=(0.7, -0.3, 0.0), radius=0.05),
]


def poses(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    positions = rng.uniform([0.55, -0.45, 0.0], [0.85, -0.15, 0.4], size=(n, 3))
    xyzw = Rotation.random(n, random_state=seed).as_quat()
    return positions, np.column_stack([xyzw[:, 3], xyzw[:, :3]])


@pytest.mark.parametrize("constraint", CONSTRAINTS, ids=lambda c: c.id)
def test_ik_terms_have_the_same_sign_as_the_terms(constraint) -> None:
    positions, quats = poses(500)
    exact = constraint.terms(positions, quats).value
    smooth = constraint.ik_terms(positions, quats).value
    clear = np.abs(exact) > 1e-9
    assert np.array_equal(np.sign(exact[clear]), np.sign(smooth[clear]))


def turned_terms(constraint, p: np.ndarray, q: np.ndarray, rotvec: np.ndarray) -> np.ndarray:
    """The IK terms at ``p`` with orientation ``q`` (wxyz) turned by ``rotvec`` (world frame)."""
    x, y, z, w = (
        Rotation.from_rotvec(rotvec) * Rotation.from_quat(np.r_[q[0, 1:], q[0, 0]])
    ).as_quat()
    return constraint.ik_terms(p, np.array([[w, x, y, z]])).value[0]


@pytest.mark.parametrize("constraint", CONSTRAINTS, ids=lambda c: c.id)
def test_ik_term_gradients_match_finite_differences(constraint) -> None:
    positions, quats = poses(20, seed=1)
    eps = 1e-6
    terms = constraint.ik_terms(positions, quats)
    for i in range(len(positions)):
        p, q = positions[i : i + 1], quats[i : i + 1]
        by_position = central_jacobian(
            lambda x, q=q: constraint.ik_terms(x[None], q).value[0], p[0], eps
        )
        np.testing.assert_allclose(by_position, terms.d_position[i], atol=1e-5)
        by_turn = central_jacobian(
            lambda w, p=p, q=q: turned_terms(constraint, p, q, w), np.zeros(3), eps
        )
        np.testing.assert_allclose(by_turn, terms.d_omega[i], atol=1e-5)
