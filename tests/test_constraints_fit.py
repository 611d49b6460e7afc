"""Fitting constraint parameters to labelled frames (issue #14 part 1): each template's rule on
synthetic frames, the orchestrator on the real cup_pour_repair labels, the CLI, bad input."""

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
from arc_editor.constraints.fit import fit_constraints, format_fit_report, labelled_poses
from arc_editor.demos import load_demonstrations
from arc_editor.demos.model import Demonstration
from arc_editor.errors import ConstraintError
from arc_editor.geometry import quat_from_axis_angle, quat_multiply

IDENTITY = (1.0, 0.0, 0.0, 0.0)


def tilted(angles_deg: np.ndarray, about: np.ndarray, base: np.ndarray) -> np.ndarray:
    """Quaternions ``base`` tilted by each angle about ``about`` (base frame)."""
    turns = quat_from_axis_angle(
        np.broadcast_to(about, (len(angles_deg), 3)), np.radians(angles_deg)
    )
    return quat_multiply(turns, np.broadcast_to(base, (len(angles_deg), 4)))


def demo(positions: np.ndarray, quats: np.ndarray, labels: list[frozenset[str]]) -> Demonstration:
    n = len(positions)
    return Demonstration(
        times=np.arange(n, dtype=float),
        q=np.zeros((n, 7)),
        positions=positions,
        quaternions_wxyz=quats,
        gripper=np.zeros(n),
        applied=labels,
        metadata={"name": "synthetic"},
    )


# ---------------------------------------------------------------------------- templates


def test_orientation_fit_covers_the_quantile_plus_margin() -> None:
    rng = np.random.default_rng(3)
    angles = rng.uniform(0.0, 30.0, 200)
    quats = tilted(angles, np.array([0.0, 1.0, 0.0]), np.array(IDENTITY))
    positions = np.zeros((200, 3))
    cone = OrientationConstraint(id="u", reference_quaternion_wxyz=IDENTITY, max_angle_deg=5.0)
    fit = cone.fitted(positions, quats, quantile=0.9, margin=0.0)
    # tilting about y moves the z axis by exactly the tilt angle
    assert fit.max_angle_deg == pytest.approx(np.quantile(angles, 0.9, method="higher"), abs=1e-5)
    assert fit.test(positions, quats).sum() >= 0.9 * 200
    assert fit.test(positions, quats).sum() < 200
    wider = cone.fitted(positions, quats, quantile=0.9, margin=3.0)
    assert wider.max_angle_deg == pytest.approx(fit.max_angle_deg + 3.0)
    assert wider.reference_quaternion_wxyz == cone.reference_quaternion_wxyz
    assert cone.fitted(positions, quats, quantile=1.0, margin=0.5).test(positions, quats).all()


def test_orientation_fit_twist_bound_and_reference_refit() -> None:
    offset = quat_from_axis_angle(np.array([1.0, 0.0, 0.0]), math.radians(25.0))
    spread = np.linspace(-4.0, 4.0, 41)
    quats = tilted(spread, np.array([0.0, 1.0, 0.0]), offset)  # all ~25° off identity about x
    twisted = tilted(np.full(41, 10.0), np.array([0.0, 0.0, 1.0]), np.array(IDENTITY))
    positions = np.zeros((41, 3))
    cone = OrientationConstraint(
        id="u", reference_quaternion_wxyz=IDENTITY, max_angle_deg=5.0, max_twist_deg=5.0
    )
    twist = cone.fitted(positions, twisted, quantile=1.0, margin=1.0)
    assert twist.max_twist_deg == pytest.approx(11.0, abs=1e-5)
    kept = cone.fitted(positions, quats, quantile=1.0, margin=0.0)
    assert kept.max_angle_deg > 25.0
    moved = cone.fitted(positions, quats, quantile=1.0, margin=0.0, refit_reference=True)
    assert moved.max_angle_deg < 5.0  # the reference moved to the frames' mean: a tight cone
    assert moved.test(positions, quats).all()
    free = OrientationConstraint(id="u", reference_quaternion_wxyz=IDENTITY, max_angle_deg=5.0)
    swung = free.fitted(positions, quats, quantile=1.0, margin=0.0, refit_reference=True)
    assert swung.max_angle_deg < 5.0 and swung.test(positions, quats).all()


def test_height_fit_takes_the_labelled_extreme_minus_the_margin() -> None:
    z = np.array([0.31, 0.27, 0.4, 0.29])
    positions = np.column_stack([np.zeros(4), np.zeros(4), z])
    quats = np.tile(IDENTITY, (4, 1))
    above = HeightConstraint(id="h", reference_height=0.3, direction="above")
    fit = above.fitted(positions, quats, quantile=0.5, margin=0.02)
    assert fit.reference_height == pytest.approx(0.25)
    assert fit.test(positions, quats).all() and not above.test(positions, quats).all()
    below = HeightConstraint(id="h", reference_height=0.3, direction="below")
    assert below.fitted(positions, quats, quantile=1.0, margin=0.01).reference_height == (
        pytest.approx(0.41)
    )


def test_over_under_fit_centre_and_radius() -> None:
    rng = np.random.default_rng(5)
    angle = rng.uniform(0.0, 2 * np.pi, 100)
    distance = rng.uniform(0.0, 0.04, 100)
    centre = np.array([0.6, -0.2, 0.1])
    positions = centre + np.column_stack(
        [distance * np.cos(angle), distance * np.sin(angle), rng.uniform(0.0, 0.3, 100)]
    )
    quats = np.tile(IDENTITY, (100, 1))
    region = OverUnderConstraint(id="o", center=(0.5, -0.1, 0.1), radius=0.02)
    fit = region.fitted(positions, quats, quantile=0.95, margin=0.005)
    assert np.allclose(fit.center[:2], centre[:2], atol=0.01)
    assert fit.center[2] == pytest.approx(0.1)  # along the axis the centre stays
    assert 0.03 < fit.radius < 0.05
    assert fit.test(positions, quats).sum() >= 95
    assert region.test(positions, quats).sum() == 0


@pytest.mark.parametrize(
    ("positions", "quats", "message"),
    [
        (np.zeros((0, 3)), np.zeros((0, 4)), "at least one labelled frame"),
        (np.array([[0.0, np.nan, 0.3]]), np.array([IDENTITY]), "1 of 1 frames are NaN"),
    ],
)
def test_fit_bad_frames_name_the_constraint(
    positions: np.ndarray, quats: np.ndarray, message: str
) -> None:
    cone = OrientationConstraint(id="7", reference_quaternion_wxyz=IDENTITY, max_angle_deg=5.0)
    with pytest.raises(ConstraintError, match="labelled frames of constraint 7") as caught:
        cone.fitted(positions, quats, quantile=0.9, margin=1.0)
    assert message in str(caught.value)


def test_fit_rejects_bad_quantile_and_margin() -> None:
    constraints = ConstraintSet([HeightConstraint(id="1", reference_height=0.2)])
    with pytest.raises(ConstraintError, match=r"fit quantile: a number in \(0, 1\]"):
        fit_constraints(constraints, [], quantile=0.0)
    with pytest.raises(ConstraintError, match="fit margin \\(degrees\\)"):
        fit_constraints(constraints, [], margin_deg=-1.0)


def test_unlabelled_constraints_stay_as_they_are() -> None:
    positions = np.column_stack([np.zeros(3), np.zeros(3), [0.3, 0.35, 0.4]])
    labels = [frozenset({"1"})] * 3
    constraints = ConstraintSet(
        [
            HeightConstraint(id="1", reference_height=0.5, name="above_table"),
            OverUnderConstraint(id="2", center=(0.0, 0.0, 0.0), radius=0.05),
        ]
    )
    report = fit_constraints(
        constraints, [demo(positions, np.tile(IDENTITY, (3, 1)), labels)], margin_m=0.0
    )
    height, region = report.entry("1"), report.entry("2")
    assert (height.labelled_frames, height.admitted_current, height.admitted_fitted) == (3, 0, 3)
    assert report.constraints["1"].reference_height == pytest.approx(0.3)
    assert not region.fitted and "no labelled frame" in region.note
    assert report.constraints["2"] == constraints["2"]
    text = format_fit_report(report)
    assert "reference_height 0.5 → 0.3" in text and "no labelled frame: kept" in text
    assert json.loads(json.dumps(report.to_json()))["constraints"][0]["new_params"][
        "reference_height"
    ] == pytest.approx(0.3)


# ---------------------------------------------------------------------------- real data


@pytest.fixture(scope="module")
def cup_pour() -> tuple[ConstraintSet, list[Demonstration]]:
    root = require_data("cairo_lfd", "cup_pour_repair")
    files = sorted((root / "constrained").glob("*.json*"))
    demos, errors = load_demonstrations(files)
    assert not errors
    return load_cairo_config(root / "config.json.gz"), demos


def test_cup_pour_upright_fit_admits_the_quantile(
    cup_pour: tuple[ConstraintSet, list[Demonstration]],
) -> None:
    constraints, demos = cup_pour
    report = fit_constraints(constraints, demos, quantile=0.95, margin_deg=2.0)
    upright = report.entry("2")
    assert upright.name == "upright"
    assert (upright.labelled_frames, upright.admitted_current) == (652, 53)
    assert upright.admitted_fitted >= 0.95 * 652
    # the labelled frames sit up to 17.7° from upright: the 95 % angle lies below that
    assert 5.0 < upright.new_params["max_angle_deg"] < 17.7 + 2.0
    assert fit_constraints(constraints, demos, quantile=1.0).entry("2").admitted_fitted == 652
    height = report.entry("1")
    assert height.labelled_frames == height.admitted_fitted == 298
    p, _ = labelled_poses(demos, "1")
    assert report.constraints["1"].reference_height == pytest.approx(p[:, 2].min() - 0.01)


def test_build_fit_constraints_cli() -> None:
    root = require_data("cairo_lfd", "cup_pour_repair")
    config = str(root / "config.json.gz")
    base = ["build", str(root / "constrained"), "--cairo-config", config, "--fit-constraints"]
    code, out, err = run_cli([*base, "--fit-quantile", "1", "--fit-margin-deg", "1", "--json"])
    fit = json.loads(out)["fit"]
    assert (fit["quantile"], fit["margin_deg"]) == (1.0, 1.0)
    upright = next(c for c in fit["constraints"] if c["constraint_id"] == "2")
    assert upright["admitted_current"] == 53 and upright["admitted_fitted"] == 652
    assert "violate it as defined" not in err  # the fit replaces the label warning
    code, out, err = run_cli(base)
    assert "fit to labels (quantile 0.95, margin 2° / 0.01 m):" in out
    assert "max_angle_deg 5 → " in out
    code, out, err = run_cli(
        ["build", str(root / "poor"), "--cairo-config", config, "--fit-constraints"]
    )
    assert code != 0 and "no constraint has a labelled frame" in err
    code, _, err = run_cli([*base, "--fit-quantile", "0"])
    assert code == 2 and "--fit-quantile" in err


def test_bench_repair_fit_constraints_repairs_the_config_as_recorded() -> None:
    """Issue #14's goal: the config as recorded (upright 5°, Constrained 0 %) repairs once fit."""
    root = require_data("cairo_lfd", "cup_pour_repair")
    args = ["bench", "repair", "--data", str(root), "--trials", "3", "--fit-constraints"]
    args += ["--condition", "Baseline", "--condition", "Constrained", "--json"]
    code, out, err = run_cli(args)
    assert code == 0, err
    report = json.loads(out)
    upright = next(c for c in report["fit"]["constraints"] if c["name"] == "upright")
    assert upright["admitted_current"] == 53 and upright["admitted_fitted"] >= 0.95 * 652
    assert 5.0 < upright["new_params"]["max_angle_deg"] < 20.0
    rates = {row["name"]: row["success_percent"] for row in report["conditions"]}
    assert rates["Constrained"] >= 90.0 and rates["Baseline"] <= 10.0
