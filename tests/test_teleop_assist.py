"""Constraint assist: world-frame Jacobians by central finite differences, bounds, soft task."""

from __future__ import annotations

import mink
import numpy as np
import pytest
from finite_differences import central_jacobian

from arc_editor.constraints import (
    Constraint,
    HeightConstraint,
    OrientationConstraint,
    OverUnderConstraint,
)
from arc_editor.robot import Sawyer
from arc_editor.teleop.assist import (
    ConstraintLimit,
    ConstraintTask,
    residual_jacobian,
    term_jacobians,
    world_site_jacobian,
)

FD_STEP = 1e-6


TEMPLATES: dict[str, Constraint] = {
    "height_above_z": HeightConstraint(id="h", reference_height=0.1, direction="above"),
    "height_below_tilted": HeightConstraint(
        id="hb", reference_height=0.2, direction="below", axis=(0.6, 0.0, 0.8)
    ),
    "orientation_cone": OrientationConstraint(
        id="o",
        reference_quaternion_wxyz=(0.0478, 0.7241, -0.0116, 0.6879),
        max_angle_deg=15.0,
        axis="x",
    ),
    "orientation_twist": OrientationConstraint(
        id="ot",
        reference_quaternion_wxyz=(0.5, 0.5, -0.5, 0.5),
        max_angle_deg=40.0,
        axis="z",
        max_twist_deg=10.0,
    ),
    "over_under": OverUnderConstraint(id="ou", center=(0.6, -0.2, -0.1), radius=0.05),
    "over_under_heights": OverUnderConstraint(
        id="ouh", center=(0.6, 0.1, 0.0), radius=0.1, height_min=-0.05, height_max=0.3
    ),
}


def smooth_configs(robot: Sawyer, constraint: Constraint, n: int, seed: int) -> list[np.ndarray]:
    """Random configurations where the active term is strictly largest and smooth (FD valid)."""
    rng = np.random.default_rng(seed)
    limits = robot.joint_limits
    found = []
    while len(found) < n:
        q = rng.uniform(limits.lower, limits.upper)
        position, quat = robot.fk_pose(q)
        values = np.sort(constraint.terms(position[None], quat[None]).value[0])
        if values.size > 1 and values[-1] - values[-2] < 1e-2:
            continue  # near a kink of the max
        if isinstance(constraint, OrientationConstraint):
            theta, phi = constraint.angles(position[None], quat[None])
            if not (0.05 < theta[0] < np.pi - 0.05 and 0.05 < phi[0] < np.pi - 0.05):
                continue  # atan2 kinks at 0 and π
        if isinstance(constraint, OverUnderConstraint):
            d = position - np.asarray(constraint.center)
            if np.linalg.norm(d[:2]) < 0.02:
                continue  # on the axis
        found.append(q)
    return found


def configuration_at(robot: Sawyer, q: np.ndarray) -> mink.Configuration:
    return mink.Configuration(robot.model, q)


def ik_values(robot: Sawyer, constraint, q: np.ndarray) -> np.ndarray:
    """The constraint's IK-form terms (what the assist linearises) at configuration q."""
    position, quat = robot.fk_pose(q)
    return constraint.ik_terms(position[None], quat[None]).value[0]


def numeric_rows(robot: Sawyer, constraint, q: np.ndarray) -> np.ndarray:
    """Central differences of every IK term with respect to each joint, (k, 7)."""
    return central_jacobian(lambda x: ik_values(robot, constraint, x), q, FD_STEP)


@pytest.mark.parametrize("name", sorted(TEMPLATES))
def test_limit_rows_match_central_differences_of_the_ik_terms(robot: Sawyer, name: str) -> None:
    constraint = TEMPLATES[name]
    limit = ConstraintLimit(constraint, gain=1.0, recovery_rate=1e9)
    for q in smooth_configs(robot, constraint, 6, seed=sorted(TEMPLATES).index(name)):
        configuration = configuration_at(robot, q)
        g, h = limit.compute_qp_inequalities(configuration, 1 / 200)
        terms = term_jacobians(configuration, constraint)
        assert g.shape == (terms.value.size, 7)
        numeric = numeric_rows(robot, constraint, q)
        np.testing.assert_allclose(g, numeric, atol=2e-6, rtol=1e-4)
        residual, gradient = residual_jacobian(configuration, constraint)
        # same sign as the geodesic residual: the IK form has the same zero set
        assert np.sign(residual) == np.sign(constraint.residual_q(robot, q))
        np.testing.assert_allclose(gradient, numeric[terms.active], atol=2e-6, rtol=1e-4)
        np.testing.assert_allclose(h, -terms.value)  # gain 1, margin 0, unbounded recovery


def test_every_term_row_matches_its_own_finite_difference(robot: Sawyer) -> None:
    constraint = TEMPLATES["over_under_heights"]
    q = smooth_configs(robot, constraint, 1, seed=3)[0]
    rows = term_jacobians(configuration_at(robot, q), constraint).jacobian
    numeric = numeric_rows(robot, constraint, q)
    np.testing.assert_allclose(rows, numeric, atol=2e-6, rtol=1e-4)


def test_world_jacobian_is_not_the_body_frame_one(robot: Sawyer) -> None:
    q = np.array([0.3, -0.5, 0.2, 1.1, -0.4, 0.9, 1.3])
    configuration = configuration_at(robot, q)
    world = world_site_jacobian(configuration)
    np.testing.assert_allclose(world[:, :7], robot.jacobian(q), atol=1e-12)
    body = configuration.get_frame_jacobian("right_hand", "site")
    assert not np.allclose(world, body, atol=1e-3)


def test_bounds_use_the_gain_the_margin_and_a_bounded_recovery(robot: Sawyer) -> None:
    q = np.array([0.3, -0.5, 0.2, 1.1, -0.4, 0.9, 1.3])
    z = robot.fk_pose(q)[0][2]
    inside = HeightConstraint(id="a", reference_height=z - 0.1)
    violated = HeightConstraint(id="b", reference_height=z + 0.1)
    configuration = configuration_at(robot, q)
    _, h = ConstraintLimit(inside, gain=0.5).compute_qp_inequalities(configuration, 0.005)
    assert h[0] == pytest.approx(0.05)
    _, h = ConstraintLimit(inside, gain=0.5, margin=-0.02).compute_qp_inequalities(
        configuration, 0.005
    )
    assert h[0] == pytest.approx(0.04)
    _, h = ConstraintLimit(violated, gain=0.5, recovery_rate=0.2).compute_qp_inequalities(
        configuration, 0.005
    )
    assert h[0] == pytest.approx(-0.001)  # at most 0.2 m/s back, not 5 cm in one step
    with pytest.raises(mink.LimitDefinitionError):
        ConstraintLimit(inside, gain=0.0)


def test_soft_task_is_silent_inside_and_pulls_back_outside(robot: Sawyer) -> None:
    q = np.array([0.3, -0.5, 0.2, 1.1, -0.4, 0.9, 1.3])
    z = robot.fk_pose(q)[0][2]
    configuration = configuration_at(robot, q)
    inside = ConstraintTask(HeightConstraint(id="a", reference_height=z - 0.1))
    assert inside.compute_error(configuration)[0] == 0.0
    assert not np.any(inside.compute_jacobian(configuration))
    constraint = HeightConstraint(id="b", reference_height=z + 0.05)
    task = ConstraintTask(constraint, cost=1.0)
    assert task.compute_error(configuration)[0] == pytest.approx(0.05)
    for _ in range(20):
        velocity = mink.solve_ik(configuration, [task], 0.05, "daqp", 1e-6)
        configuration.integrate_inplace(velocity, 0.05)
    assert constraint.residual_q(robot, configuration.q) < 1e-4
