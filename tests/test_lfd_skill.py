"""CC-LfD end to end on the real cup-pour repair data: build, edit, reconstruct, save, load."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from real_data import require_data

from arc_editor.bench.oracle import oracle_from_good_demos
from arc_editor.cli import main
from arc_editor.constraints import ConstraintSet
from arc_editor.demos import find_demo_files, load_demonstrations
from arc_editor.errors import LfdError
from arc_editor.lfd import LearningParameters, SkillFileError, build_skill, load_skill, save_skill
from arc_editor.lfd.keyframe_model import check_configurations
from arc_editor.lfd.skill_file import write_arrays
from arc_editor.paths import CONSTRAINTS_DIR, data_dir
from arc_editor.robot import Sawyer

DATA = data_dir() / "cairo_lfd" / "cup_pour_repair"
EDITED = CONSTRAINTS_DIR / "cup_pour_upright20.json"


@pytest.fixture(scope="module")
def demos() -> list:
    require_data("cairo_lfd", "cup_pour_repair")
    loaded, errors = load_demonstrations(
        [*find_demo_files(DATA / "poor"), *find_demo_files(DATA / "constrained")]
    )
    assert not errors
    return loaded


@pytest.fixture(scope="module")
def edited() -> ConstraintSet:
    return ConstraintSet.load(EDITED)


@pytest.fixture(scope="module")
def skill(demos: list, edited: ConstraintSet, robot: Sawyer):
    return build_skill(demos, edited, robot=robot, seed=0)


def test_edited_constraint_set_differs_from_the_config_only_in_the_upright_angle() -> None:
    config = ConstraintSet.load(CONSTRAINTS_DIR / "cup_pour.json")
    edited = ConstraintSet.load(EDITED)
    assert config["1"] == edited["1"]
    assert config["2"].params()["max_angle_deg"] == 5.0
    assert edited["2"] == config["2"].with_params(max_angle_deg=20.0)


def test_skill_structure(skill, robot: Sawyer) -> None:
    kinds = [k.kind for k in skill.keyframes]
    assert kinds[0] == kinds[-1] == "boundary"
    boundaries = [k for k in skill.keyframes if k.kind == "boundary"]
    assert all(k.status != "culled" for k in boundaries)
    assert any(k.status == "culled" for k in skill.keyframes)  # culling did something
    both_sides = [k for k in boundaries if k.constraint_ids == {"1", "2"}]
    assert len(both_sides) == 2  # where height starts and where it ends, upright on both sides
    # Every relearnt point satisfies its keyframe's constraints.
    for keyframe in skill.active_keyframes:
        if keyframe.constraint_ids:
            validity = check_configurations(
                robot, skill.constraints, keyframe.constraint_ids, keyframe.points
            )
            assert validity.valid.all()


def test_config_thresholds_make_a_boundary_keyframe_infeasible(demos: list, robot: Sawyer) -> None:
    """The config's 5° upright contradicts the labels; the failure names keyframe and constraint."""
    config = ConstraintSet.load(CONSTRAINTS_DIR / "cup_pour.json")
    strict = build_skill(demos, config, robot=robot)
    result = strict.reconstruct(robot)
    assert not result.success
    assert "boundary keyframe" in result.reason and "infeasible" in result.reason
    assert "most rejections: 2" in result.reason


def test_one_constrained_demo_repairs_the_skill(skill, robot: Sawyer) -> None:
    good, errors = load_demonstrations(find_demo_files(DATA / "good"))
    assert not errors
    oracle = oracle_from_good_demos(good)
    verdicts = []
    for seed in range(5):
        result = skill.reconstruct(robot, seed=seed)
        assert result.success, result.reason
        verdicts.append(oracle.judge(result.path.position, result.path.quaternion_wxyz).success)
    assert sum(verdicts) >= 4


def test_reconstruction_is_deterministic_and_valid(skill, robot: Sawyer) -> None:
    first, again = skill.reconstruct(robot, seed=3), skill.reconstruct(robot, seed=3)
    other = skill.reconstruct(robot, seed=4)
    np.testing.assert_array_equal(first.path.q, again.path.q)
    assert not np.array_equal(first.path.q, other.path.q)
    by_index = {k.index: k for k in skill.keyframes}
    for waypoint in first.waypoints:
        ids = by_index[waypoint.keyframe].constraint_ids
        validity = check_configurations(robot, skill.constraints, ids, waypoint.q[None, :])
        assert validity.valid.all()
    steps = np.abs(np.diff(first.path.q, axis=0)).max(axis=1)
    assert steps.max() <= skill.params.interpolation_step + 1e-12
    assert 0.0 <= first.compliance <= 1.0


def test_rebuild_after_an_edit_equals_a_fresh_build(
    skill, demos: list, edited: ConstraintSet, robot: Sawyer
) -> None:
    tighter = edited.with_constraint(edited["2"].with_params(max_angle_deg=15.0))
    rebuilt = skill.rebuild(constraints=tighter, robot=robot)
    fresh = build_skill(demos, tighter, robot=robot, seed=0)
    assert rebuilt.timings["relearnt_keyframes"] < len(skill.keyframes)
    for a, b in zip(rebuilt.keyframes, fresh.keyframes, strict=True):
        assert (a.status, a.constraint_ids) == (b.status, b.constraint_ids)
        np.testing.assert_array_equal(a.points, b.points)
    assert rebuilt.alignment is skill.alignment  # the alignment was reused, not recomputed


def test_assignment_edit_and_bad_edits(skill, robot: Sawyer) -> None:
    target = next(k for k in skill.keyframes if k.kind == "intermediate" and not k.constraint_ids)
    rebuilt = skill.rebuild(assignments={target.index: frozenset({"1"})}, robot=robot)
    assert rebuilt.keyframe(target.index).constraint_ids == {"1"}
    assert rebuilt.timings["relearnt_keyframes"] == 1
    with pytest.raises(LfdError, match="no keyframe 999"):
        skill.rebuild(assignments={999: frozenset()}, robot=robot)
    with pytest.raises(LfdError, match="does not define"):
        skill.rebuild(assignments={target.index: frozenset({"nope"})}, robot=robot)


def test_save_load_round_trip_is_exact(skill, robot: Sawyer, tmp_path: Path) -> None:
    path = save_skill(skill, tmp_path / "skill.json")
    loaded = load_skill(path)
    assert loaded.constraints == skill.constraints
    assert loaded.params == skill.params
    for a, b in zip(loaded.keyframes, skill.keyframes, strict=True):
        assert (a.index, a.kind, a.status, a.constraint_ids) == (
            b.index,
            b.kind,
            b.status,
            b.constraint_ids,
        )
        np.testing.assert_array_equal(a.points, b.points)
        np.testing.assert_array_equal(a.data, b.data)
    np.testing.assert_array_equal(
        loaded.reconstruct(robot, seed=2).path.q, skill.reconstruct(robot, seed=2).path.q
    )


def test_bad_skill_files(skill, tmp_path: Path) -> None:
    path = save_skill(skill, tmp_path / "skill.json")
    payload = json.loads(path.read_text())
    payload["version"] = 99
    other = tmp_path / "other.json"
    other.write_text(json.dumps(payload))
    with pytest.raises(SkillFileError, match="version"):
        load_skill(other)
    (tmp_path / json.loads(path.read_text())["arrays"]["file"]).write_bytes(b"corrupt")
    with pytest.raises(SkillFileError, match="SHA-256"):
        load_skill(path)
    (tmp_path / "torn.json").write_text(path.read_text()[:100])
    with pytest.raises(SkillFileError, match="not valid JSON"):
        load_skill(tmp_path / "torn.json")


def test_arrays_are_content_addressed(skill, robot: Sawyer, tmp_path: Path) -> None:
    """New arrays never overwrite the ones the JSON on disk names: a crash after the arrays
    were written but before the JSON was renamed leaves the old pair loadable."""
    path = save_skill(skill, tmp_path / "skill.json")
    first = json.loads(path.read_text())["arrays"]["file"]
    assert first.startswith("skill.") and first.endswith(".npz") and len(first) == 26
    target = next(k for k in skill.keyframes if "1" not in k.constraint_ids)
    edited = skill.rebuild(assignments={target.index: target.constraint_ids | {"1"}}, robot=robot)
    write_arrays(edited, path)  # the crash: new arrays on disk, the JSON still the old one
    assert len(list(tmp_path.glob("skill.*.npz"))) == 2
    assert load_skill(path).keyframe(target.index).constraint_ids == target.constraint_ids
    save_skill(edited, path)  # the next save completes and removes what nothing names
    second = json.loads(path.read_text())["arrays"]["file"]
    assert second != first
    assert sorted(p.name for p in tmp_path.glob("*.npz")) == [second]
    assert "1" in load_skill(path).keyframe(target.index).constraint_ids


def test_bad_build_inputs(demos: list, edited: ConstraintSet, robot: Sawyer) -> None:
    with pytest.raises(LfdError, match="no demonstrations"):
        build_skill([], edited, robot=robot)
    with pytest.raises(LfdError, match="does not define"):
        build_skill(demos, ConstraintSet(), robot=robot)
    with pytest.raises(LfdError, match="bandwidth"):
        LearningParameters(bandwidth=0.0)


def test_build_and_reconstruct_cli(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    require_data("cairo_lfd", "cup_pour_repair")
    skill_path = tmp_path / "skill.json"
    args = ["build", str(DATA / "poor"), str(DATA / "constrained"), "--constraints", str(EDITED)]
    assert main([*args, "-o", str(skill_path), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["reconstruction"]["success"]
    row = next(r for r in summary["keyframes"] if "q" in r)
    assert {"index", "kind", "constraints", "valid_samples", "total_samples", "position"} <= set(
        row
    )
    paths = tmp_path / "paths.json"
    assert (
        main(["reconstruct", str(skill_path), "--trials", "3", "--seed", "5", "-o", str(paths)])
        == 0
    )
    trials = json.loads(paths.read_text())["trials"]
    assert [t["seed"] for t in trials] == [5, 6, 7]
    assert all(len(t["path"]["q"]) == len(t["path"]["quaternion_wxyz"]) for t in trials)
    config = DATA / "config.json.gz"
    assert (
        main(
            ["build", str(DATA / "poor"), str(DATA / "constrained"), "--cairo-config", str(config)]
        )
        == 1
    )  # the config's 5° makes a boundary keyframe infeasible
    assert "infeasible" in capsys.readouterr().out
