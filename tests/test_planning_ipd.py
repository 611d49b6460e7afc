"""IPD-Relaxation on the built-in pouring skill: real plans, re-checked; failures say why."""

from __future__ import annotations

import json

import numpy as np
import pytest
from finite_differences import central_difference, central_jacobian

from arc_editor.cli import main
from arc_editor.constraints import HeightConstraint
from arc_editor.errors import PlanningError, TrajectoryFileError
from arc_editor.lfd.joint_path import JointPath
from arc_editor.planning.constrained import plan_segment
from arc_editor.planning.ipd import IpdSettings, plan_ipd, transition_keyframes
from arc_editor.planning.metrics import adherence_to_style, path_length, resample_by_arc_length
from arc_editor.planning.omega import DEFAULT_WEIGHTS, groove_loss, omega_objective
from arc_editor.planning.skill_problem import skill_problem
from arc_editor.planning.space import PlanningProblem, SawyerSpace
from arc_editor.planning.trajectory import load_trajectory, save_trajectory, trajectory_from_result
from arc_editor.robot import Sawyer
from arc_editor.workspace import open_skill_editor, open_workspace


@pytest.fixture(scope="module")
def problem(robot: Sawyer) -> PlanningProblem:
    workspace = open_workspace(robot=robot)
    editor = open_skill_editor(workspace)
    assert editor is not None
    return skill_problem(editor.model, robot, workspace.scene, name="built-in pouring")


def test_groove_loss_derivative_matches_finite_differences() -> None:
    x = np.linspace(-2, 2, 41)
    _, slope = groove_loss(x)
    numeric = central_difference(lambda v: groove_loss(v)[0], x, 1.0, 1e-6)
    np.testing.assert_allclose(slope, numeric, atol=1e-4)


def test_candidate_distance_and_omega_gradients(robot: Sawyer, problem: PlanningProblem) -> None:
    space = problem.space
    rng = np.random.default_rng(3)
    keyframe = transition_keyframes(problem)[2]
    for _ in range(5):
        q = keyframe.points[rng.integers(len(keyframe.points))] + rng.normal(0, 0.1, 7)
        candidate = keyframe.points[rng.integers(len(keyframe.points))] + rng.normal(0, 0.2, 7)
        distance = space.candidate_distance(q, candidate)
        for row in range(2):
            numeric = central_jacobian(
                lambda x, c=candidate, r=row: space.candidate_distance(x, c).value[r], q, 1e-6
            )
            np.testing.assert_allclose(distance.gradient[row], numeric, atol=1e-5)
        objective = omega_objective(
            space,
            keyframe.constraint_ids,
            candidate,
            weights=DEFAULT_WEIGHTS,
            margin=2e-3,
            scale=space.candidate_scale,
        )
        _, gradient = objective(q)
        numeric = central_jacobian(lambda x, f=objective: f(x)[0], q, 1e-6)
        np.testing.assert_allclose(gradient, numeric, rtol=1e-4, atol=1e-3)


@pytest.mark.slow
def test_omega_optimization_plans_the_pouring_skill_and_every_state_is_rechecked(
    problem: PlanningProblem,
) -> None:
    space = problem.space
    result = plan_ipd(problem, IpdSettings(method="oo"), seed=0)
    assert result.success, result.reason
    # the intersection points lie on their keyframes' combined constraints and are free
    transitions = transition_keyframes(problem)
    on_nodes = [q for q, ids in zip(result.nodes, result.node_ids, strict=True) if ids]
    assert len(on_nodes) == len(transitions)
    for keyframe, q in zip(transitions, on_nodes, strict=True):
        assert space.holds(keyframe.constraint_ids, q)[0]
        assert not space.collides(q[None])[0]
    # independent re-check of the joined path: no collisions, each segment's constraints hold
    path = result.path
    assert not space.collides(path.q).any()
    for s, segment in enumerate(result.segments):
        states = path.q[path.segment == s]
        assert space.holds(segment.constraint_ids, states).all()
    assert result.adherence_to_function == 1.0
    assert np.abs(np.diff(path.q, axis=0)).max() <= space.resolution + 1e-9
    # the path passes through the intersection points in order
    for q in result.nodes:
        assert np.min(np.abs(path.q - q).max(axis=1)) < 1e-9


@pytest.mark.slow
@pytest.mark.parametrize("method", ["kf", "kf+resample"])
def test_keyframe_points_are_bridged_and_counted_in_a2f(
    problem: PlanningProblem, method: str
) -> None:
    settings = IpdSettings(method=method)
    results = [plan_ipd(problem, settings, seed=s) for s in range(5)]
    relaxed = [r for r in results if r.success and any(s.relaxed_states for s in r.segments)]
    assert relaxed, [r.reason for r in results]
    for r in relaxed:
        assert r.adherence_to_function < 1.0
    for r in results:
        assert r.success or r.reason
    if method == "kf":  # its one sample as it is: beyond the relaxed tolerance or colliding
        failed = [r.reason for r in results if not r.success]
        assert failed and all(
            "beyond the relaxed tolerance" in why or "in collision" in why for why in failed
        ), failed
    else:  # redrawn until near enough: every plan of the built-in skill succeeds
        assert all(r.success for r in results), [r.reason for r in results]


def test_unsatisfiable_constraints_give_a_reason_not_a_path(
    robot: Sawyer, problem: PlanningProblem
) -> None:
    sky = HeightConstraint(id="sky", reference_height=3.0)  # the arm cannot reach 3 m
    constraints = {**problem.space.constraints, "sky": sky}
    space = SawyerSpace(robot, constraints, problem.space.scene)
    keyframes = list(problem.keyframes)
    k = transition_keyframes(problem)[1]
    position = keyframes.index(k)
    keyframes[position] = k._replace(constraint_ids=k.constraint_ids | {"sky"})
    result = plan_ipd(
        PlanningProblem(space, keyframes), IpdSettings(method="oo", max_attempts=3), seed=0
    )
    assert not result.success
    assert f"keyframe {k.index}" in result.reason and "no valid intersection point" in result.reason
    assert result.path.states == 0


def test_unknown_constraints_and_bad_settings_raise(
    robot: Sawyer, problem: PlanningProblem
) -> None:
    space = SawyerSpace(robot, {}, None)
    with pytest.raises(PlanningError, match="does not define"):
        plan_ipd(PlanningProblem(space, problem.keyframes), seed=0)
    with pytest.raises(PlanningError, match="biased sampling needs"):
        plan_ipd(problem, IpdSettings(planner="ompl", sampling="biased"))
    with pytest.raises(PlanningError, match="method must be"):
        plan_ipd(problem, IpdSettings(method="magic"))


def test_a_timeout_is_a_failure_with_its_reason(robot: Sawyer, problem: PlanningProblem) -> None:
    from arc_editor.scene import CollisionShape

    space = problem.space
    segment_ids = frozenset({"upright"})
    keyframe = transition_keyframes(problem)[0]
    start = next(q for q in keyframe.points if space.holds(segment_ids, q)[0])
    goal = next(
        q
        for k in transition_keyframes(problem)[1:]
        for q in k.points
        if space.holds(segment_ids, q)[0] and np.abs(q - start).max() > 0.5
    )
    middle = robot.fk(0.5 * (start + goal))[:3, 3]

    class Blocked:  # a ball where the straight walk passes: the planner has to sample
        def collision_shapes(self):
            return [CollisionShape("ball", "sphere", tuple(middle), size=(0.06,))]

    blocked = SawyerSpace(robot, space.constraints, Blocked())
    assert not blocked.collides(np.vstack([start, goal])).any()
    result = plan_segment(blocked, segment_ids, start, goal, time_limit=1e-3)
    assert not result.success
    assert "no path found within" in result.reason and result.path.states == 0


def test_metrics_on_known_curves() -> None:
    line = np.column_stack([np.linspace(0, 1, 11), np.zeros(11)])
    assert path_length(line) == pytest.approx(1.0)
    dense = resample_by_arc_length(line[[0, -1]], 50)
    assert adherence_to_style(line, dense) == pytest.approx(0.0, abs=1e-9)
    shifted = line + np.array([0.0, 0.1])
    assert adherence_to_style(line, shifted, points=10) == pytest.approx(10 * 0.1)


@pytest.mark.slow
def test_plan_command_writes_a_trajectory_that_loads(tmp_path, capsys) -> None:
    out = tmp_path / "plan.json"
    code = main(["plan", "--method", "oo", "--seed", "1", "-o", str(out), "--json"])
    summary = json.loads(capsys.readouterr().out)
    assert code == 0 and summary["success"], summary["reason"]
    trajectory = load_trajectory(out)
    assert trajectory.path.q.shape == (summary["states"], 7)
    assert trajectory.path.compliant.all() and trajectory.info["method"] == "oo"
    payload = json.loads(out.read_text())
    payload["compliant"] = payload["compliant"][:-1]
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(payload))
    with pytest.raises(TrajectoryFileError, match="like q and segment"):
        load_trajectory(bad)
    payload["version"] = 99
    bad.write_text(json.dumps(payload))
    with pytest.raises(TrajectoryFileError, match="version"):
        load_trajectory(bad)


def test_trajectory_round_trip(tmp_path, problem: PlanningProblem) -> None:
    class Fake:
        path = JointPath(np.zeros((3, 7)), np.array([0, 0, 1]), np.array([True, False, True]))
        segments = (type("S", (), {"constraint_ids": frozenset({"a"})})(),) * 2
        nodes = (np.zeros(7), np.ones(7))

    saved = save_trajectory(trajectory_from_result(Fake(), {"method": "kf"}), tmp_path / "t.json")
    loaded = load_trajectory(saved)
    for field in ("q", "segment", "compliant"):
        np.testing.assert_array_equal(getattr(loaded.path, field), getattr(Fake.path, field))
    assert loaded.path.position is None and loaded.path.collision is None
    assert loaded.segment_constraints == [["a"], ["a"]]


def test_a_version_1_trajectory_still_loads(tmp_path) -> None:
    payload = {
        "schema": "arc-editor/trajectory",
        "version": 1,
        "q": [[0.0] * 7, [0.1] * 7, [0.2] * 7],
        "segment_of_state": [0, 0, 1],
        "state_holds": [True, True, False],
        "segment_constraints": [["upright"], []],
        "nodes": [[0.0] * 7, [0.2] * 7],
        "info": {"method": "kf"},
    }
    old = tmp_path / "v1.json"
    old.write_text(json.dumps(payload))
    loaded = load_trajectory(old)
    np.testing.assert_array_equal(loaded.path.segment, [0, 0, 1])
    np.testing.assert_array_equal(loaded.path.compliant, [True, True, False])
    assert loaded.path.dof == 7 and loaded.info == {"method": "kf"}
    # a version 1 file's errors name its own keys
    old.write_text(json.dumps({**payload, "state_holds": [True, True]}))
    with pytest.raises(TrajectoryFileError, match=r"state_holds.*like q and segment_of_state"):
        load_trajectory(old)
    # and version 2 names (the fields) are not read from a version 1 file
    del payload["segment_of_state"]
    old.write_text(json.dumps({**payload, "segment": [0, 0, 1]}))
    with pytest.raises(TrajectoryFileError, match="segment_of_state"):
        load_trajectory(old)


@pytest.mark.slow
def test_the_same_seed_gives_the_same_plan(problem: PlanningProblem) -> None:
    first, second = (plan_ipd(problem, IpdSettings(method="kf"), seed=4) for _ in range(2))
    assert first.success == second.success
    np.testing.assert_array_equal(first.path.q, second.path.q)
