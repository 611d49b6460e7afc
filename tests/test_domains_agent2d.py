"""Domain II: the 2D agent's constraints, their exact Jacobians, keyframe models from real demos.

The real-data tests read ``$ARC_EDITOR_DATA/cairo_2d_sim`` (default ``../shared/data``) and are
skipped, with the reason, when it is absent.
"""

from __future__ import annotations

import gzip
import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from finite_differences import central_jacobian
from real_data import require_data

from arc_editor.demos.cairo import load_2d_demonstration
from arc_editor.domains.agent2d import (
    BANDWIDTH_PX,
    GOAL,
    HEADING_TARGET_PX,
    HEADING_TOLERANCE_DEG,
    START,
    AgentSpace,
    LineConstraint2D,
    domain2_constraints,
    downsample_indices,
    heading_difference,
    held_out_bandwidth_scores,
    load_constraints_2d,
    load_domain2_problem,
    load_gold,
    prepare_domain2,
    save_constraints_2d,
    target_heading,
    wrap_heading,
)
from arc_editor.errors import ConstraintError, DemonstrationError, PlanningError
from arc_editor.planning.space import PlanningProblem, densify

PARTICIPANTS = ("participant_1", "participant_2", "participant_3")
UPPER = np.array([405.0, 100.0])
LOWER = np.array([405.0, 705.0])
STEP = 1e-5


def root_2d() -> Path:
    return require_data("cairo_2d_sim", what="real Domain II data")


def random_states(rng: np.random.Generator, n: int) -> np.ndarray:
    """Uniform states, plus states near both c2 lines and with headings near the chart's seam."""
    uniform = rng.uniform([0, 0, 180], [1800, 1000, 540], size=(n, 3))
    near_lines = np.column_stack(
        [
            rng.uniform(300, 1300, n),
            np.where(rng.random(n) < 0.5, 100.0, 705.0) + rng.normal(0, 40, n),
            rng.uniform(180, 540, n),
        ]
    )
    xy = rng.uniform([300, 50], [1300, 800], size=(n, 2))
    aim = target_heading(xy, HEADING_TARGET_PX).value
    # headings 170–179.9° away from the target (the wrap of the error) and at the chart ends
    flipped = aim + rng.choice([-1, 1], n) * rng.uniform(170, 179.9, n)
    seam = np.column_stack([xy, wrap_heading(flipped)])
    ends = np.column_stack([xy, rng.choice([180.5, 539.5], n)])
    return np.vstack([uniform, near_lines, seam, ends])


def away_from_kinks(constraint: LineConstraint2D, q: np.ndarray, margin: float = 1e-2) -> bool:
    """False where a term is not differentiable: equidistant segments, e = 0, |e| = 180."""
    distances = [
        LineConstraint2D("one", (segment,)).segment_distance(q[None]).distance[0]
        for segment in constraint.segments
    ]
    if len(distances) > 1 and abs(distances[0] - distances[1]) < margin:
        return False
    if min(distances) < margin:
        return False
    if constraint.heading_target is not None:
        error = abs(float(constraint.heading_error(q[None])[0]))
        if error < margin or error > 180.0 - margin:
            return False
        if np.linalg.norm(q[:2] - np.asarray(constraint.heading_target)) < 1.0:
            return False
    return True


# --------------------------------------------------------------------------- constraints


@pytest.mark.parametrize("cid", ["c1", "c2", "c3"])
def test_terms_jacobians_match_finite_differences(cid: str) -> None:
    constraint = domain2_constraints()[cid]
    rng = np.random.default_rng(7)
    checked = 0
    segments_seen: set[int] = set()
    for q in random_states(rng, 150):
        if not away_from_kinks(constraint, q):
            continue
        terms = constraint.terms(q)
        assert terms.value.shape == (constraint.n_terms,)
        assert terms.jacobian.shape == (constraint.n_terms, 3)
        numeric = central_jacobian(lambda x: constraint.terms(x).value, q, STEP)
        np.testing.assert_allclose(terms.jacobian, numeric, atol=1e-5, rtol=1e-5, err_msg=str(q))
        segments_seen.add(int(constraint.segment_distance(q[None]).segment[0]))
        checked += 1
    assert checked > 400
    assert segments_seen == set(range(len(constraint.segments)))  # both c2 lines for c2


def test_heading_jacobian_across_the_wrap() -> None:
    """Error ±179° either side of the wrap: |e| is continuous, its θ-slope flips sign."""
    c2 = domain2_constraints()["c2"]
    for xy in ([805.0, 103.0], [405.0, 700.0], [1200.0, 96.0]):  # off the lines: d > 0
        aim = float(target_heading(np.array([xy]), HEADING_TARGET_PX).value[0])
        for offset, slope in ((179.0, 1.0), (-179.0, -1.0), (181.0, -1.0), (-181.0, 1.0)):
            q = np.array([*xy, float(wrap_heading(aim + offset))])
            terms = c2.terms(q)
            numeric = central_jacobian(lambda x: c2.terms(x).value, q, STEP)
            np.testing.assert_allclose(terms.jacobian, numeric, atol=1e-6)
            assert terms.jacobian[1, 2] == slope
            assert terms.value[1] == pytest.approx(179.0 - HEADING_TOLERANCE_DEG)


def test_heading_points_at_the_target_in_image_coordinates() -> None:
    """θ* faces the target along (cos θ, −sin θ) (y grows downward); corner values by hand."""
    rng = np.random.default_rng(3)
    xy = rng.uniform([0, 0], [1800, 1000], size=(200, 2))
    theta = np.radians(target_heading(xy, HEADING_TARGET_PX).value)
    facing = np.column_stack([np.cos(theta), -np.sin(theta)])
    towards = np.asarray(HEADING_TARGET_PX) - xy
    towards /= np.linalg.norm(towards, axis=1, keepdims=True)
    np.testing.assert_allclose(facing, towards, atol=1e-12)
    corners = target_heading(np.array([UPPER, [805, 100], [1205, 100], LOWER]), HEADING_TARGET_PX)
    np.testing.assert_allclose(
        corners.value, [315.0, 270.0, 225.0, 360.0 + np.degrees(np.arctan2(205, 400))]
    )
    assert np.all((corners.value >= 180) & (corners.value < 540))


def test_test_agrees_with_residual_sign_and_holds() -> None:
    space = AgentSpace()
    rng = np.random.default_rng(11)
    qs = random_states(rng, 500)
    for cid, constraint in space.constraints.items():
        residual = constraint.residual(qs)
        np.testing.assert_array_equal(constraint.test(qs), residual <= 0)
        np.testing.assert_array_equal(space.holds({cid}, qs), residual <= 0)
        terms_ok = np.array([np.all(constraint.terms(q).value <= 0) for q in qs])
        np.testing.assert_array_equal(terms_ok, residual <= 0)
        assert 0 < np.mean(residual <= 0) < 1
    both = space.holds({"c1", "c2"}, qs)
    np.testing.assert_array_equal(both, space.holds({"c1"}, qs) & space.holds({"c2"}, qs))
    np.testing.assert_array_equal(space.holds(set(), qs), np.ones(len(qs), bool))


def test_intersections_upper_reaches_c3_lower_does_not() -> None:
    """The Ω-set: c1∩c2 exists near both ends of c1, but only the upper line meets c3."""
    space = AgentSpace()
    upper = np.array([405.0, 100.0, 315.0])
    lower = np.array([405.0, 705.0, float(target_heading(LOWER[None], HEADING_TARGET_PX)[0][0])])
    assert space.holds({"c1", "c2"}, np.vstack([upper, lower])).all()
    assert space.holds({"c2", "c3"}, np.array([[1205.0, 100.0, 225.0]])).all()
    x = np.linspace(405, 1205, 801)
    lower_line = np.column_stack([x, np.full_like(x, 705.0), np.zeros_like(x)])
    lower_line[:, 2] = target_heading(lower_line[:, :2], HEADING_TARGET_PX).value
    assert space.holds({"c2"}, lower_line).all()
    assert not space.holds({"c3"}, lower_line).any()
    assert space.holds({"c3"}, GOAL[None]).all()
    assert not space.holds({"c1"}, START[None]).any()
    # a heading 11° off the target breaks c2 but not c1
    off = upper + np.array([0.0, 0.0, 11.0])
    assert space.holds({"c1"}, off[None]).all() and not space.holds({"c2"}, off[None]).any()


def test_wrapping() -> None:
    np.testing.assert_allclose(
        wrap_heading([0, 180, 360, 539.9, 540, 720, -10]), [360, 180, 360, 539.9, 180, 360, 350]
    )
    np.testing.assert_allclose(
        heading_difference([10, 350, 185, 180, 0], [350, 10, 535, 540, 180]), [20, -20, 10, 0, -180]
    )


def test_json_round_trip_and_errors(tmp_path: Path) -> None:
    constraints = domain2_constraints()
    for constraint in constraints.values():
        assert (
            LineConstraint2D.from_json(json.loads(json.dumps(constraint.to_json()))) == constraint
        )
    path = save_constraints_2d(tmp_path / "domain2.json", constraints.values())
    assert load_constraints_2d(path) == constraints
    with pytest.raises(ConstraintError, match="segments"):
        LineConstraint2D("bad", ())
    with pytest.raises(ConstraintError, match=r"segments\[0\]"):
        LineConstraint2D("bad", (((1.0, 1.0), (1.0, 1.0)),))
    with pytest.raises(ConstraintError, match="tolerance_px"):
        LineConstraint2D("bad", (((0.0, 0.0), (1.0, 0.0)),), tolerance_px=-1.0)
    broken = constraints["c2"].to_json() | {"heading_target_px": [1, "x"]}
    with pytest.raises(ConstraintError, match="heading_target"):
        LineConstraint2D.from_json(broken, tmp_path / "f.json", "constraints[1]")
    future = tmp_path / "future.json"
    future.write_text(json.dumps({"schema": "arc-editor/constraints-2d", "version": 9}))
    with pytest.raises(ConstraintError, match="version"):
        load_constraints_2d(future)


# --------------------------------------------------------------------------- the space


def test_agent_space_protocol() -> None:
    space = AgentSpace()
    assert space.dof == 3 and space.task_unit == "px" and space.resolution == 10.0
    np.testing.assert_array_equal(space.lower, [0, 0, 180])
    np.testing.assert_array_equal(space.upper, [1800, 1000, 540])
    assert space.constraint_ids() == {"c1", "c2", "c3"}
    qs = np.array([START, GOAL, [405.0, 100.0, 315.0]])
    assert not space.collides(qs).any() and space.collides(qs).shape == (3,)
    np.testing.assert_array_equal(space.task_points(qs), qs[:, :2])
    terms = space.terms({"c3", "c1", "c2"}, qs[2])
    assert terms.value.shape == (4,) and terms.jacobian.shape == (4, 3)
    assert space.terms(set(), qs[2]).jacobian.shape == (0, 3)
    with pytest.raises(PlanningError, match="c9"):
        space.terms({"c9"}, qs[0])
    with pytest.raises(PlanningError, match="twice"):
        AgentSpace([domain2_constraints()["c1"]] * 2)
    path = densify(np.array([START, GOAL]), space.resolution)
    assert np.abs(np.diff(path, axis=0)).max() <= space.resolution + 1e-9


def test_candidate_distance_and_gradient() -> None:
    space = AgentSpace()
    rng = np.random.default_rng(5)
    for q, candidate in zip(random_states(rng, 50), random_states(rng, 50), strict=True):
        result = space.candidate_distance(q, candidate)
        assert result.value[0] == pytest.approx(np.linalg.norm(q[:2] - candidate[:2]))
        assert result.value[1] == pytest.approx(abs(heading_difference(q[2], candidate[2])))
        if 1e-2 < result.value[1] < 180 - 1e-2:
            numeric = central_jacobian(
                lambda x, c=candidate: space.candidate_distance(x, c).value, q, STEP
            )
            np.testing.assert_allclose(result.gradient, numeric, atol=1e-5)
    # 350° and 370° are 20° apart, not 340°
    assert space.candidate_distance(np.array([0, 0, 350.0]), np.array([0, 0, 190.0 + 180])).value[
        1
    ] == pytest.approx(20.0)


def test_downsample_keeps_transitions() -> None:
    q = np.array(
        [[0, 0, 0], [0, 0, 0], [1, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0], [4, 0, 0]], float
    )
    a, b = frozenset(), frozenset({"c1"})
    applied = [a, a, a, b, b, b, b]
    np.testing.assert_array_equal(downsample_indices(q, applied), [0, 2, 3, 4, 5, 6])
    # distinct frames 0 2 3 4 5 6: every 3rd (0, 4), the annotation change (3), the last (6)
    np.testing.assert_array_equal(downsample_indices(q, applied, stride=3), [0, 3, 4, 6])
    with pytest.raises(PlanningError, match="stride"):
        downsample_indices(q, applied, stride=0)


def test_missing_demos_name_the_directory(tmp_path: Path) -> None:
    with pytest.raises(DemonstrationError, match=str(tmp_path / "input")):
        load_domain2_problem(tmp_path)
    (tmp_path / "input").mkdir()
    with pytest.raises(DemonstrationError, match="found none"):
        load_domain2_problem(tmp_path)
    with pytest.raises(DemonstrationError, match="gold"):
        load_gold(tmp_path)


# --------------------------------------------------------------------------- real demonstrations


@pytest.fixture(scope="module")
def prepared() -> dict:
    root = root_2d()
    return {name: prepare_domain2(root / name) for name in PARTICIPANTS}


@pytest.fixture(scope="module")
def problems() -> dict[str, PlanningProblem]:
    root = root_2d()
    return {name: load_domain2_problem(root / name) for name in PARTICIPANTS}


def test_demo2d_state() -> None:
    path = next((root_2d() / "participant_1" / "input").glob("*.json.gz"))
    demo = load_2d_demonstration(path)
    assert demo.q.shape == (demo.n_frames, 3)
    np.testing.assert_array_equal(demo.q[:, :2], demo.xy)
    assert not demo.q.flags.writeable


def test_labelled_frames_satisfy_their_constraints() -> None:
    """On the distinct states of every demo: every line holds (≥ 99 %); the c2 heading holds for
    participants 1 and 3 (95 %, 100 %) — participant 2 never aims at the target (< 1 %)."""
    space = AgentSpace()
    fractions: dict[tuple[str, str], float] = {}
    for name in PARTICIPANTS:
        ok: dict[str, list[np.ndarray]] = {"c1": [], "c2 line": [], "c2": [], "c3": []}
        for path in sorted((root_2d() / name / "input").glob("*.json.gz")):
            demo = load_2d_demonstration(path)
            kept = downsample_indices(demo.q, demo.applied)
            qs = demo.q[kept]
            applied = [demo.applied[i] for i in kept]
            for cid, constraint in space.constraints.items():
                labelled = np.array([cid in ids for ids in applied])
                inside = constraint.segment_distance(qs[labelled]).distance <= 50.0
                ok["c2 line" if cid == "c2" else cid].append(inside)
                if cid == "c2":
                    ok["c2"].append(constraint.test(qs[labelled]))
        for key, parts in ok.items():
            fractions[name, key] = float(np.mean(np.concatenate(parts)))
    for name in PARTICIPANTS:
        for key in ("c1", "c2 line", "c3"):
            assert fractions[name, key] >= 0.99, (name, key, fractions)
    assert fractions["participant_1", "c2"] >= 0.94
    assert fractions["participant_3", "c2"] >= 0.99
    assert fractions["participant_2", "c2"] < 0.01


def test_keyframe_model_follows_the_constraint_sequence(
    problems: dict[str, PlanningProblem],
) -> None:
    for name, problem in problems.items():
        assert problem.name.endswith(name)
        np.testing.assert_array_equal(problem.start, START)
        np.testing.assert_array_equal(problem.goal, GOAL)
        boundaries = [k.constraint_ids for k in problem.keyframes if k.boundary]
        assert problem.keyframes[0].boundary and problem.keyframes[-1].boundary
        assert boundaries[0] == frozenset()  # the start: nothing applied yet
        order = [ids for i, ids in enumerate(boundaries[1:]) if ids != boundaries[i]]
        assert order == [{"c1"}, {"c1", "c2"}, {"c2", "c3"}, {"c3"}], (name, boundaries)
        for keyframe in problem.keyframes:
            assert keyframe.points.shape[1] == 3 and len(keyframe.points)
            assert np.all(keyframe.points >= problem.space.lower)
            assert np.all(keyframe.points <= problem.space.upper)
            if not keyframe.boundary and keyframe.constraint_ids:
                # intermediate keyframes take the segment's constraints: their positions hold
                for cid in keyframe.constraint_ids:
                    distance = problem.space.constraints[cid].segment_distance(keyframe.points)
                    assert np.all(distance.distance <= 50.0), (name, keyframe.index, cid)


def test_c1_c2_keyframes_lie_at_the_upper_intersection(
    problems: dict[str, PlanningProblem],
) -> None:
    for name, problem in problems.items():
        intersections = [
            k for k in problem.keyframes if k.boundary and k.constraint_ids == {"c1", "c2"}
        ]
        assert intersections, name
        for keyframe in intersections:
            xy = keyframe.points[:, :2]
            assert np.linalg.norm(xy.mean(axis=0) - UPPER) < 30.0, (name, xy.mean(axis=0))
            to_upper = np.linalg.norm(xy - UPPER, axis=1)
            assert np.all(to_upper < 60.0)
            assert np.all(to_upper < np.linalg.norm(xy - LOWER, axis=1))
            samples = keyframe.kde.sample(200, random_state=0)
            assert np.mean(np.linalg.norm(samples[:, :2] - UPPER, axis=1) < 60.0) > 0.95
            assert problem.space.holds({"c1"}, keyframe.points).all()


def test_bandwidth_is_near_the_held_out_optimum(prepared: dict) -> None:
    grid = [4.0, 5.0, 7.0, 10.0, 15.0, 20.0]
    for name, data in prepared.items():
        scores = held_out_bandwidth_scores(data, [*grid, BANDWIDTH_PX])
        assert scores[BANDWIDTH_PX] >= max(scores.values()) - 0.5, (name, scores)
        assert scores[BANDWIDTH_PX] > scores[20.0] and scores[BANDWIDTH_PX] > scores[4.0] - 0.5


def test_downsampling_shortens_but_keeps_transitions(prepared: dict) -> None:
    for name, data in prepared.items():
        for demo, raw in zip(data.demos, data.raw_frames, strict=True):
            assert len(demo.q) < 0.5 * raw, name
            assert demo.frames[0] == 0  # the last kept frame is the last distinct state


def test_gold_and_a_copied_layout(tmp_path: Path) -> None:
    root = root_2d()
    gold = load_gold(root / "participant_1")
    (gold_file,) = (root / "participant_1" / "gold").glob("*.json.gz")
    np.testing.assert_array_equal(gold, load_2d_demonstration(gold_file).xy)
    assert gold.shape[1] == 2 and len(load_gold(root / "participant_1", drop_repeats=True)) < len(
        gold
    )
    # any directory with the same layout works; .json files too
    (tmp_path / "input").mkdir()
    for i, path in enumerate(sorted((root / "participant_3" / "input").glob("*.json.gz"))[:2]):
        target = tmp_path / "input" / f"demo{i}.json"
        target.write_bytes(gzip.decompress(path.read_bytes()))
    problem = load_domain2_problem(tmp_path)
    assert any(k.constraint_ids == {"c2", "c3"} for k in problem.keyframes)
    shutil.copytree(root / "participant_3" / "gold", tmp_path / "gold")
    shutil.copy(gold_file, tmp_path / "gold" / "second.json.gz")
    with pytest.raises(PlanningError, match="one gold"):
        load_gold(tmp_path)
