"""Suggesting constraints from unannotated demonstrations (issue #14 part 2): synthetic demos
whose truth is known, the real ipd_pouring labels and cup_pour_repair fit, the command line."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from cli_capture import run_cli
from real_data import require_data

from arc_editor.constraints import (
    ConstraintSet,
    HeightConstraint,
    OrientationConstraint,
    OverUnderConstraint,
    load_cairo_config,
)
from arc_editor.constraints.fit import fit_constraints
from arc_editor.constraints.suggest import (
    Suggestion,
    SuggestOptions,
    apply_suggestion,
    runs,
    suggest_constraints,
)
from arc_editor.constraints.suggest_report import score_against_labels
from arc_editor.demos import find_demo_files, load_demonstrations
from arc_editor.demos.model import Demonstration
from arc_editor.errors import ConstraintError
from arc_editor.geometry import quat_from_axis_angle, quat_multiply, vector_angle
from arc_editor.scene import load_scene

UPRIGHT = np.array(quat_from_axis_angle(np.array([0.0, 1.0, 0.0]), -math.pi / 2))
"""Tool x axis along +z."""
DWELL = np.array([0.7, -0.3])
LIFT = 0.3


def synthetic_demo(n: int, seed: int) -> Demonstration:
    """Upright (tool x within 4° of +z) for the first 65 %, then tipped 110°; lifted to 0.3 m
    from 30 %; over ``DWELL`` from 60 % to the end. Labels: u, h, o on exactly those frames."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / n
    tilt = np.radians(110.0) * np.clip((t - 0.65) / 0.05, 0.0, 1.0) * (t >= 0.65)
    quats = []
    for i in range(n):
        wobble_axis = rng.normal(size=3)
        wobble = quat_from_axis_angle(
            wobble_axis / np.linalg.norm(wobble_axis), np.radians(rng.uniform(0, 4))
        )
        tip = quat_from_axis_angle(np.array([1.0, 0.0, 0.0]), float(tilt[i]))
        quats.append(quat_multiply(tip, quat_multiply(wobble, UPRIGHT)))
    z = LIFT * np.clip((t - 0.2) / 0.1, 0.0, 1.0) + rng.normal(0, 0.001, n) * (t >= 0.3)
    start = np.array([0.5, 0.2])
    xy = start + (DWELL - start) * np.clip((t - 0.3) / 0.3, 0.0, 1.0)[:, None]
    xy = xy + rng.normal(0, 0.005, (n, 2)) * (t >= 0.6)[:, None]
    applied = [
        frozenset(k for k, on in (("u", ti < 0.65), ("h", ti >= 0.3), ("o", ti >= 0.6)) if on)
        for ti in t
    ]
    return Demonstration(
        times=np.arange(n) * 0.05,
        q=np.zeros((n, 7)),
        positions=np.column_stack([xy, z]),
        quaternions_wxyz=np.array(quats),
        gripper=np.zeros(n),
        applied=applied,
        metadata={"name": f"demo{seed}"},
    )


@pytest.fixture(scope="module")
def synthetic() -> list[Demonstration]:
    return [synthetic_demo(n, seed) for seed, n in enumerate((200, 260, 300, 340))]


def of_template(suggestions: tuple[Suggestion, ...], template: str, axis: str) -> Suggestion:
    found = [
        s
        for s in suggestions
        if s.constraint.template == template and getattr(s.constraint, "axis", None) == axis
    ]
    assert len(found) == 1, [s.constraint for s in suggestions]
    return found[0]


def test_runs_close_gaps_and_drop_short_runs() -> None:
    mask = np.array([1, 1, 0, 1, 1, 0, 0, 0, 1, 0, 1, 1, 1, 1], dtype=bool)
    assert runs(mask, gap=1, min_length=3) == ((0, 4), (8, 13))
    assert runs(mask, gap=0, min_length=3) == ((10, 13),)
    assert runs(mask, gap=3, min_length=1) == ((0, 13),)
    assert runs(np.zeros(5, dtype=bool), gap=2, min_length=1) == ()


def test_synthetic_truth_recovered(synthetic: list[Demonstration]) -> None:
    suggestions = suggest_constraints(synthetic)
    upright = of_template(suggestions, "orientation", "x").constraint
    assert isinstance(upright, OrientationConstraint)
    assert math.degrees(float(vector_angle(upright.reference_axis, [0, 0, 1]))) < 1.5
    assert 2.0 < upright.max_angle_deg < 4.0 + 2.0 + 0.5  # wobble ≤ 4°, quantile + 2° margin
    height = of_template(suggestions, "height", "z").constraint
    assert isinstance(height, HeightConstraint)
    assert height.reference_height == pytest.approx(LIFT - 0.01, abs=0.006)
    over = of_template(suggestions, "over_under", "z").constraint
    assert isinstance(over, OverUnderConstraint)
    assert np.linalg.norm(np.asarray(over.center[:2]) - DWELL) < 0.01
    assert all(s.support == 1.0 for s in suggestions)
    scores = {s.constraint_id: s for s in score_against_labels(suggestions, synthetic)}
    best = {cid: suggestions[s.suggestion - 1].constraint.template for cid, s in scores.items()}
    assert best == {"u": "orientation", "h": "height", "o": "over_under"}
    # the last ~5 % of the approach already lies within the 10 cm dwell radius: o's precision
    # is ≈ 0.88 by construction
    assert scores["u"].f1 > 0.97 and scores["o"].f1 > 0.9 and scores["h"].f1 > 0.9


def test_deterministic_and_matches_the_closest_config_constraint(
    synthetic: list[Demonstration],
) -> None:
    near = OrientationConstraint(
        id="near", reference_quaternion_wxyz=tuple(UPRIGHT), max_angle_deg=5.0, axis="x"
    )
    tilted = quat_multiply(quat_from_axis_angle(np.array([1.0, 0, 0]), math.radians(8)), UPRIGHT)
    nearer_far = OrientationConstraint(
        id="tilted", reference_quaternion_wxyz=tuple(tilted), max_angle_deg=5.0, axis="x"
    )
    other_axis = OrientationConstraint(
        id="y", reference_quaternion_wxyz=tuple(UPRIGHT), max_angle_deg=5.0, axis="y"
    )
    far_plane = HeightConstraint(id="floor", reference_height=-0.5)
    config = ConstraintSet([nearer_far, near, other_axis, far_plane])
    first = suggest_constraints(synthetic, config=config)
    second = suggest_constraints(synthetic, config=config)
    assert [s.to_json() for s in first] == [s.to_json() for s in second]
    assert of_template(first, "orientation", "x").matches == "near"
    assert of_template(first, "height", "z").matches is None  # 0.8 m away
    assert of_template(first, "over_under", "z").matches is None


def test_scene_table_and_support_thresholds(synthetic: list[Demonstration]) -> None:
    above = suggest_constraints(synthetic, table_z=LIFT + 0.05)
    assert not [s for s in above if s.constraint.template == "height"]
    # a demo that never lifts: with every demo required the only level all hold is the table
    # (throughout); with 3/4 required the lift is found again, without that demo
    still = synthetic_demo(200, 9)
    still.positions[:, 2] = 0.0
    mixed = [*synthetic, still]
    strict = of_template(suggest_constraints(mixed), "height", "z")
    assert strict.constraint.params()["reference_height"] == pytest.approx(-0.01)
    assert strict.frames["demo9"] == ((0, 199),)
    loose = suggest_constraints(mixed, options=SuggestOptions(min_support=0.75))
    height = of_template(loose, "height", "z")
    assert height.support == 0.8 and "demo9" not in height.frames
    assert height.constraint.params()["reference_height"] == pytest.approx(LIFT - 0.01, abs=0.006)


def test_applied_suggestion_labels_its_spans_and_part_1_refits_it(
    synthetic: list[Demonstration],
) -> None:
    suggestions = suggest_constraints(synthetic)
    for suggestion in suggestions:
        labelled = apply_suggestion(synthetic, suggestion)
        for before, after in zip(synthetic, labelled, strict=True):
            on = np.array([suggestion.constraint.id in ids for ids in after.applied])
            start, end = suggestion.frames[before.name][0]
            assert on[start : end + 1].all() and on.sum() == sum(
                b - a + 1 for a, b in suggestion.frames[before.name]
            )
            assert all(
                a - {suggestion.constraint.id} == b
                for a, b in zip(after.applied, before.applied, strict=True)
            )
        assert not any(suggestion.constraint.id in ids for d in synthetic for ids in d.applied)
        # one source of truth: part 1's fit on the applied labels gives the same parameters
        config = ConstraintSet([suggestion.constraint])
        refit = fit_constraints(config, labelled, refit_reference=True).constraints
        got, want = refit[suggestion.constraint.id].params(), suggestion.constraint.params()
        assert got.keys() == want.keys()
        for key, value in want.items():
            assert got[key] == pytest.approx(value, abs=1e-9), key


@pytest.mark.parametrize(
    ("field", "value"),
    [("angle_deg", 0.0), ("min_span_fraction", 1.5), ("gap_frames", -1), ("quantile", 0.0)],
)
def test_bad_options_name_the_field(field: str, value: float) -> None:
    with pytest.raises(ConstraintError, match=field if field != "quantile" else "fit quantile"):
        SuggestOptions(**{field: value})


# ---------------------------------------------------------------------------- real data


def test_ipd_pouring_upright_and_over_receptacle_recovered() -> None:
    root = require_data("cairo_lfd", "ipd_pouring")
    demos, errors = load_demonstrations(find_demo_files(root, recursive=True))
    assert not errors and len(demos) == 9
    config = load_cairo_config(root / "config.json.gz")
    suggestions = suggest_constraints(demos, config=config)
    scores = {s.constraint_id: s for s in score_against_labels(suggestions, demos, config)}
    # measured: upright F1 0.905, over-receptacle 0.881 (README, "Suggest constraints")
    assert scores["1"].f1 >= 0.8 and scores["2"].f1 >= 0.8
    assert suggestions[scores["1"].suggestion - 1].matches == "1"
    assert suggestions[scores["2"].suggestion - 1].matches == "2"


def test_cup_pour_good_suggestions_close_to_the_fit_on_the_constrained_demo() -> None:
    root = require_data("cairo_lfd", "cup_pour_repair")
    config = load_cairo_config(root / "config.json.gz")
    constrained, _ = load_demonstrations(find_demo_files(root / "constrained"))
    fitted = fit_constraints(config, constrained).constraints
    good, errors = load_demonstrations(find_demo_files(root / "good"))
    assert not errors and len(good) == 28
    suggestions = suggest_constraints(good, config=config)
    upright = of_template(suggestions, "orientation", "x")
    height = of_template(suggestions, "height", "z")
    assert (upright.matches, height.matches) == ("2", "1")
    u, f = upright.constraint, fitted["2"]
    assert isinstance(u, OrientationConstraint) and isinstance(f, OrientationConstraint)
    # measured: 4.5° between references, 11.2° vs 14.2°; heights 0.261 vs 0.243 m
    assert math.degrees(float(vector_angle(u.reference_axis, f.reference_axis))) < 5.0
    assert abs(u.max_angle_deg - f.max_angle_deg) < 5.0
    assert isinstance(height.constraint, HeightConstraint)
    assert abs(height.constraint.reference_height - fitted["1"].params()["reference_height"]) < 0.02


# ---------------------------------------------------------------------------- command line


def test_suggest_cli_json_and_text() -> None:
    root = require_data("cairo_lfd", "ipd_pouring")
    config = str(root / "config.json.gz")
    base = ["suggest", str(root / "participant_1"), "--cairo-config", config]
    code, out, _ = run_cli([*base, "--json", "--score-against-labels"])
    assert code == 0
    payload = json.loads(out)
    first = payload["suggestions"][0]
    assert set(first) == {"template", "params", "support", "frames", "matches"}
    assert len(first["frames"]) == 3 and first["support"] == 1.0
    for spans in first["frames"].values():
        assert all(0 <= a <= b for a, b in spans)
    assert {s["constraint_id"] for s in payload["scores"]} == {"1", "2", "3"}
    code, out, _ = run_cli([*base, "--score-against-labels"])
    assert code == 0 and out.startswith("s1 orientation: ") and "matches 1" in out
    assert "score against labels (frame-level" in out
    code, out, _ = run_cli([*base, "--scene", "pouring", "--json"])
    table_z = load_scene("pouring").table.top_z
    heights = [s for s in json.loads(out)["suggestions"] if s["template"] == "height"]
    assert code == 0 and all(s["params"]["reference_height"] > table_z for s in heights)
    code, _, err = run_cli([*base, "--angle-deg", "0"])
    assert code == 2 and "--angle-deg" in err
    code, _, err = run_cli(["suggest", str(root / "no_such_dir")])
    assert code == 1
