"""Constrained planning on OMPL: real segments succeed and are re-checked; bad input says why."""

from __future__ import annotations

import numpy as np
import pytest

from arc_editor.constraints import ConstraintSet, HeightConstraint
from arc_editor.demos import find_demo_files, load_demonstration
from arc_editor.paths import CONSTRAINTS_DIR
from arc_editor.planning.constrained import path_compliance, plan_segment
from arc_editor.planning.space import SawyerSpace
from arc_editor.robot import Sawyer
from arc_editor.scene import load_scene
from arc_editor.workspace import builtin_demo_dir

pytestmark = pytest.mark.slow


def upright_segment():
    demo = load_demonstration(find_demo_files(builtin_demo_dir("pouring"))[0])
    frames = [i for i, ids in enumerate(demo.applied) if "upright" in ids]
    return demo.q[frames[0]], demo.q[frames[-1]]


def test_upright_segment_is_planned_and_rechecked(robot: Sawyer) -> None:
    upright = ConstraintSet.load(CONSTRAINTS_DIR / "pouring_builtin.json")["upright"]
    scene = load_scene("pouring")
    start, goal = upright_segment()
    space = SawyerSpace(robot, {"upright": upright}, scene)
    result = plan_segment(space, {"upright"}, start, goal, time_limit=20.0, seed=1)
    assert result.success, result.reason
    assert result.compliance == 1.0
    np.testing.assert_allclose(result.path.q[0], start, atol=1e-6)
    np.testing.assert_allclose(result.path.q[-1], goal, atol=1e-6)
    compliance, hits = path_compliance(robot, [upright], result.path.q, scene)
    assert compliance == 1.0 and hits == 0
    assert np.abs(np.diff(result.path.q, axis=0)).max() < 0.2  # densely interpolated


def test_start_violating_the_segment_is_refused(robot: Sawyer) -> None:
    start, goal = upright_segment()
    above = HeightConstraint(id="sky", reference_height=1.5)
    result = plan_segment(SawyerSpace(robot, {"sky": above}), {"sky"}, start, goal, time_limit=1.0)
    assert not result.success and "start state violates" in result.reason
    assert result.path.states == 0


def test_goal_in_collision_is_refused(robot: Sawyer) -> None:
    from arc_editor.scene import CollisionShape

    start, goal = upright_segment()
    upright = ConstraintSet.load(CONSTRAINTS_DIR / "pouring_builtin.json")["upright"]
    tool = robot.fk(goal)[:3, 3]

    class Blocked:
        def collision_shapes(self):
            return [CollisionShape("block", "sphere", tuple(tool), size=(0.05,))]

    space = SawyerSpace(robot, {"upright": upright}, Blocked())
    result = plan_segment(space, {"upright"}, start, goal, time_limit=1.0)
    assert not result.success and "goal state is in collision" in result.reason


def test_ompl_backend_plans_the_same_segment(robot: Sawyer) -> None:
    upright = ConstraintSet.load(CONSTRAINTS_DIR / "pouring_builtin.json")["upright"]
    space = SawyerSpace(robot, {"upright": upright}, load_scene("pouring"))
    start, goal = upright_segment()
    result = plan_segment(space, {"upright"}, start, goal, planner="ompl", time_limit=20.0)
    assert result.success, result.reason
    assert result.compliance == 1.0


def test_off_manifold_end_is_bridged_only_within_the_relaxed_tolerance(robot: Sawyer) -> None:
    upright = ConstraintSet.load(CONSTRAINTS_DIR / "pouring_builtin.json")["upright"]
    space = SawyerSpace(robot, {"upright": upright}, load_scene("pouring"))
    start, goal = upright_segment()
    tilted = goal.copy()
    tilted[5] += 0.6  # wrist pitch: tips the cup well past the cone
    assert not space.holds({"upright"}, tilted)[0]
    strict = plan_segment(space, {"upright"}, start, tilted, time_limit=2.0)
    assert not strict.success and "goal state violates" in strict.reason
    relaxed = plan_segment(space, {"upright"}, start, tilted, time_limit=20.0, relaxed_distance=1.0)
    assert relaxed.success, relaxed.reason
    assert relaxed.relaxed_states > 0 and relaxed.compliance < 1.0
    np.testing.assert_allclose(relaxed.path.q[-1], tilted)
    too_far = plan_segment(space, {"upright"}, start, tilted, time_limit=2.0, relaxed_distance=1e-3)
    assert not too_far.success and "beyond the relaxed tolerance" in too_far.reason


@pytest.mark.parametrize("name", ["ompl:RRT", "ompl:KPIECE1"])
def test_other_ompl_planners_can_be_chosen(
    robot: Sawyer, name: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The named OMPL planner is the one that runs; what it returns is checked like any plan.

    Whether RRT or KPIECE1 solves this segment within the limit depends on OMPL's process-wide
    random stream, which cannot be re-seeded once used (in fresh processes RRT solved it in 1
    of 8 runs, 3 of 4 on a shorter segment): a success is re-checked, a failure must be the
    time limit, never another reason.
    """
    import ompl.geometric as og

    planner_class = name.split(":")[1]
    made: list[object] = []
    real = getattr(og, planner_class)

    def spy(information: object) -> object:
        made.append(information)
        return real(information)

    monkeypatch.setattr(og, planner_class, spy)
    upright = ConstraintSet.load(CONSTRAINTS_DIR / "pouring_builtin.json")["upright"]
    space = SawyerSpace(robot, {"upright": upright}, load_scene("pouring"))
    start, goal = upright_segment()
    result = plan_segment(space, {"upright"}, start, goal, planner=name, time_limit=10.0)
    assert len(made) == 1  # exactly that planner class was built
    if result.success:
        assert result.compliance == 1.0
        np.testing.assert_allclose(result.path.q[0], start, atol=1e-6)
        np.testing.assert_allclose(result.path.q[-1], goal, atol=1e-6)
    else:
        assert "no path found within" in result.reason, result.reason


def test_an_unknown_planner_is_refused(robot: Sawyer) -> None:
    from arc_editor.errors import PlanningError

    start, goal = upright_segment()
    with pytest.raises(PlanningError, match="planner must be one of"):
        plan_segment(SawyerSpace(robot, {}), set(), start, goal, planner="ompl:PRM")
