"""The teleop step's shortcuts give what the long way gives: the QP with box bounds is mink's,
DAQP called directly is qpsolvers' DAQP, the broadphase finds every penetration, the term cache
serves only the configuration it was computed at, a step evaluates the assist terms once and its
orientation error is the geodesic angle."""

from __future__ import annotations

import mink
import mujoco
import numpy as np
import pytest
import qpsolvers

from arc_editor.constraints import ConstraintSet, HeightConstraint
from arc_editor.demogen import POURING_START_Q
from arc_editor.geometry import normalize, quaternion_angle
from arc_editor.paths import CONSTRAINTS_DIR
from arc_editor.robot import Sawyer
from arc_editor.robot.ik import solve_daqp
from arc_editor.scene import load_scene
from arc_editor.teleop.assist import ConstraintAssist, term_jacobians
from arc_editor.teleop.solver import TeleopSolver, orientation_angle


@pytest.fixture(scope="module")
def pouring_solver() -> TeleopSolver:
    constraints = list(ConstraintSet.load(CONSTRAINTS_DIR / "pouring_builtin.json").values())
    return TeleopSolver(
        Sawyer(), load_scene("pouring"), constraints=constraints, q0=POURING_START_Q, dt=1e-3
    )


def random_configurations(robot: Sawyer, n: int, seed: int) -> np.ndarray:
    limits = robot.joint_limits
    return np.random.default_rng(seed).uniform(limits.lower, limits.upper, size=(n, robot.dof))


def test_the_qp_with_box_bounds_is_minks(pouring_solver: TeleopSolver) -> None:
    solver = pouring_solver
    ik = solver.ik
    assist = ConstraintAssist(solver.constraints)
    limits = [*ik.limits, *assist.limits]
    target = solver.robot.fk_pose(POURING_START_Q)
    ik.set_target(target[0] + np.array([0.05, -0.03, 0.02]), target[1])
    solved = 0
    for q in random_configurations(solver.robot, 30, seed=3):
        ik.configuration.update(q)
        ik.posture_task.set_target(q)
        try:
            expected = mink.solve_ik(
                ik.configuration, ik.tasks, ik.dt, "daqp", ik.damping, limits=limits
            )
        except mink.NoSolutionFound:
            with pytest.raises(mink.NoSolutionFound):
                ik.velocity(ik.tasks, limits)
            continue
        np.testing.assert_allclose(ik.velocity(ik.tasks, limits), expected, atol=1e-9)
        solved += 1
    assert solved >= 10
    solver.reset(POURING_START_Q)


def test_daqp_called_directly_is_qpsolvers_daqp() -> None:
    rng = np.random.default_rng(11)
    outcomes = set()
    for trial in range(40):
        factor = rng.normal(size=(9, 7))
        hessian, linear = factor.T @ factor + 1e-6 * np.eye(7), rng.normal(size=7)
        rows, bounds = rng.normal(size=(5, 7)), rng.normal(size=5) * (trial % 3)  # some infeasible
        lower, upper = -rng.uniform(0.1, 1, 7), rng.uniform(0.1, 1, 7)
        upper[0] = np.inf  # as the joint and velocity boxes leave a free joint
        for g, h, lb, ub in (
            (rows, bounds, lower, upper),
            (None, None, lower, upper),
            (rows, bounds, None, None),
            (None, None, None, None),
        ):
            expected = qpsolvers.solve_qp(hessian, linear, g, h, lb=lb, ub=ub, solver="daqp")
            found = solve_daqp(hessian, linear, g, h, lb, ub)
            outcomes.add(expected is None)
            if expected is None:
                assert found is None
            else:
                assert found is not None
                np.testing.assert_array_equal(found, expected)
    assert outcomes == {True, False}  # solved and infeasible QPs both met


def test_the_broadphase_finds_every_penetrated_obstacle() -> None:
    robot = Sawyer()
    scene = load_scene("pouring").with_obstacle_enabled("narrow_gap_box", True)
    solver = TeleopSolver(robot, scene, q0=POURING_START_Q)
    limit = solver.collision_limit
    assert limit is not None
    data = solver.ik.configuration.data
    every = set(limit.pair_obstacle.tolist())
    fromto = np.empty(6)
    hits = 0
    for q in random_configurations(robot, 200, seed=5):
        solver.ik.configuration.update(q)
        pairs = zip(limit.geom_id_pairs, limit.pair_obstacle.tolist(), strict=True)
        exhaustive = {
            obstacle
            for (a, b), obstacle in pairs
            if mujoco.mj_geomDistance(limit.model, data, a, b, 0.0, fromto) < 0.0
        }
        assert limit.penetrated(data, every) == exhaustive
        hits += bool(exhaustive)
    assert hits >= 10  # the check saw penetrations, not only free configurations


def test_the_term_cache_serves_only_its_configuration(pouring_solver: TeleopSolver) -> None:
    constraints = pouring_solver.constraints
    assist = ConstraintAssist(constraints)
    configuration = mink.Configuration(pouring_solver.ik.configuration.model, POURING_START_Q)
    first = assist.cache.at(configuration)
    assert assist.cache.at(configuration) is first and assist.cache.evaluations == 1
    q = POURING_START_Q.copy()
    q[3] += 0.1
    configuration.update(q)
    moved = assist.cache.at(configuration)
    assert assist.cache.evaluations == 2
    for constraint, terms in zip(constraints, moved, strict=True):
        direct = term_jacobians(configuration, constraint)
        np.testing.assert_array_equal(terms.value, direct.value)
        np.testing.assert_array_equal(terms.jacobian, direct.jacobian)
    other = mink.Configuration(configuration.model, q)  # same q, another data: recomputed
    assist.cache.at(other)
    assert assist.cache.evaluations == 3


def test_a_step_evaluates_the_assist_terms_once(robot: Sawyer) -> None:
    """Held terms, QP rows and the correction share one evaluation per configuration: a step
    inside a loose constraint (nothing to correct) evaluates the terms once, at its new q (the
    next step starts there). Before the cache it was three times."""
    p0, quat = robot.fk_pose(POURING_START_Q)
    loose = HeightConstraint(id="h", reference_height=float(p0[2]) - 0.5)
    solver = TeleopSolver(robot, None, constraints=[loose], assist=True, q0=POURING_START_Q)
    solver.step(p0, quat)
    cache = solver._assist_terms.cache
    before = cache.evaluations
    steps = 100
    for i in range(steps):
        result = solver.step(p0 + np.array([0.0, 0.02 * np.sin((i + 1) / 20), 0.0]), quat)
        assert result.status == "ok"
    assert cache.evaluations - before == steps


def test_the_step_orientation_error_is_the_geodesic_angle() -> None:
    rng = np.random.default_rng(11)
    a = normalize(rng.normal(size=(200, 4)))
    b = normalize(a + rng.normal(scale=rng.uniform(1e-9, 2.0, size=(200, 1)), size=(200, 4)))
    b[::3] *= -1.0  # the same rotations in the other hemisphere
    for qa, qb in zip(a, b, strict=True):
        assert orientation_angle(qa, qb) == pytest.approx(
            float(quaternion_angle(qa, qb)), rel=1e-9, abs=1e-12
        )
