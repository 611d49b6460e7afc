"""Projection onto constraint sets: converges where reachable, reports failure otherwise."""

from __future__ import annotations

import numpy as np
import pytest
from finite_differences import central_jacobian

from arc_editor.constraints import ConstraintSet, HeightConstraint
from arc_editor.demos import find_demo_files, load_demonstration
from arc_editor.paths import CONSTRAINTS_DIR
from arc_editor.planning import constraint_rows, project
from arc_editor.robot import Sawyer
from arc_editor.workspace import builtin_demo_dir


@pytest.fixture(scope="module")
def pouring() -> ConstraintSet:
    return ConstraintSet.load(CONSTRAINTS_DIR / "pouring_builtin.json")


def test_rows_match_finite_differences(robot: Sawyer, pouring: ConstraintSet) -> None:
    q = load_demonstration(find_demo_files(builtin_demo_dir("pouring"))[0]).q[80]
    _, rows = constraint_rows(robot, list(pouring.values()), q)
    numeric = central_jacobian(
        lambda x: constraint_rows(robot, list(pouring.values()), x)[0], q, 1e-6
    )
    np.testing.assert_allclose(rows, numeric, atol=1e-5)


def test_perturbed_demonstration_frames_project_back(robot: Sawyer, pouring) -> None:
    """Carry frames (upright, clearance, over the receptacle) are reachable: projection works."""
    demo = load_demonstration(find_demo_files(builtin_demo_dir("pouring"))[0])
    frames = [i for i, ids in enumerate(demo.applied) if ids == {"upright", "over_receptacle"}]
    constraints = [pouring["upright"], pouring["clearance"], pouring["over_receptacle"]]
    rng = np.random.default_rng(0)
    converged = 0
    for index in frames[:: max(1, len(frames) // 10)]:
        start = demo.q[index] + rng.normal(0.0, 0.15, size=7)
        result = project(robot, constraints, start)
        if result.converged:
            converged += 1
            position, quaternion = robot.fk_pose(result.q)
            for constraint in constraints:
                assert constraint.test(position[None], quaternion[None])[0]
            assert robot.joint_limits.contains(result.q)
    assert converged >= 8


def test_unreachable_sets_report_failure(robot: Sawyer) -> None:
    too_high = HeightConstraint(id="sky", reference_height=2.5)
    result = project(robot, [too_high], np.zeros(7), max_iterations=60)
    assert not result.converged
    assert "not converged" in result.reason and result.violation > 0.5
    assert robot.joint_limits.contains(result.q)  # never leaves the joint limits


def test_space_tests_reuse_a_pose_only_at_the_same_configuration(
    robot: Sawyer, pouring: ConstraintSet
) -> None:
    """``holds`` right after ``terms`` at the same q reuses that pose; at any other q (or on
    another thread) it computes its own, so a verdict is never about a stale configuration."""
    import threading

    from arc_editor.planning.space import SawyerSpace

    space = SawyerSpace(robot, dict(pouring))
    ids = frozenset(pouring)
    qs = load_demonstration(find_demo_files(builtin_demo_dir("pouring"))[0]).q
    fresh = SawyerSpace(robot, dict(pouring)).holds(ids, qs)
    assert fresh.any() and not fresh.all()  # the demo both meets and leaves the constraints
    for index in range(0, len(qs), 7):
        space.terms(ids, qs[index])
        assert space.holds(ids, qs[index : index + 1])[0] == fresh[index]
        other = (index + 3) % len(qs)
        assert space.holds(ids, qs[other : other + 1])[0] == fresh[other]
    seen: list[bool] = []
    space.terms(ids, qs[0])
    worker = threading.Thread(target=lambda: seen.append(bool(space.holds(ids, qs[5:6])[0])))
    worker.start()
    worker.join()
    assert seen == [bool(fresh[5])]
