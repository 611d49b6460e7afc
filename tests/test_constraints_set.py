"""ConstraintSet files (round trip, errors with key paths), the shipped files, annotation rules."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from arc_editor.constraints import (
    ConstraintSet,
    HeightConstraint,
    OrientationConstraint,
    OverUnderConstraint,
    propagate_applied,
    toggle_applied,
)
from arc_editor.errors import ConstraintError
from arc_editor.paths import CONSTRAINTS_DIR


def example_set() -> ConstraintSet:
    return ConstraintSet(
        [
            OrientationConstraint(
                id="upright", reference_quaternion_wxyz=(1, 0, 0, 0), max_angle_deg=15
            ),
            HeightConstraint(id="low", name="low", reference_height=0.1, direction="below"),
            OverUnderConstraint(id="over_bowl", center=(0.5, 0.0, 0.0), radius=0.05),
        ],
        {"safe": "upright and (over_bowl or not low)"},
    )


def test_round_trip_through_a_file(tmp_path: Path) -> None:
    original = example_set()
    path = original.save(tmp_path / "set.json")
    loaded = ConstraintSet.load(path)
    assert loaded == original
    assert list(loaded) == ["upright", "low", "over_bowl"]
    assert loaded.to_json() == json.loads(path.read_text())
    assert not list(tmp_path.glob(".*.tmp"))


def test_test_all_and_expressions() -> None:
    cs = example_set()
    positions = np.array([[0.5, 0.0, 0.0], [0.5, 0.0, 0.5], [0.9, 0.0, 0.0], [0.9, 0.0, 0.5]])
    quats = np.tile([1.0, 0.0, 0.0, 0.0], (4, 1))
    truth = cs.test_all(positions, quats)
    np.testing.assert_array_equal(truth["low"], [True, False, True, False])
    np.testing.assert_array_equal(truth["over_bowl"], [True, True, False, False])
    np.testing.assert_array_equal(cs.evaluate("safe", positions, quats), [True, True, False, True])
    np.testing.assert_array_equal(cs.evaluate("not low", positions, quats), ~truth["low"])


def test_with_constraint_replaces_in_place() -> None:
    cs = example_set()
    moved = cs.with_constraint(cs["over_bowl"].with_params(center=[0.6, 0.1, 0.0]))
    assert list(moved) == list(cs)
    assert moved["over_bowl"].center == (0.6, 0.1, 0.0)
    assert cs["over_bowl"].center == (0.5, 0.0, 0.0)
    with pytest.raises(ConstraintError, match="unknown: low"):
        cs.without("low")


def document(**changes: object) -> dict:
    payload = example_set().to_json()
    payload.update(changes)
    return payload


def bad_params(index: int, **params: object) -> dict:
    payload = example_set().to_json()
    payload["constraints"][index]["params"].update(params)
    return payload


@pytest.mark.parametrize(
    ("payload", "field"),
    [
        (bad_params(2, radius=0), "constraints[2].params.radius"),
        (bad_params(0, max_angle_deg=200), "constraints[0].params.max_angle_deg"),
        (
            bad_params(0, reference_quaternion_wxyz=[0.9, 0, 0, 0]),
            "constraints[0].params.reference_quaternion_wxyz",
        ),
        (document(schema="arc-editor/scene"), "schema"),
        (document(version=2), "version"),
        (document(constraints={}), "constraints"),
        (document(expressions={"safe": "upright and (over_bowl or"}), "expressions.safe"),
        (document(expressions={"safe": "upright and ghost"}), "expressions.safe"),
        (document(expressions={"low": "upright"}), "expressions.low"),
    ],
)
def test_file_errors_name_file_and_key_path(tmp_path: Path, payload: dict, field: str) -> None:
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(payload))
    with pytest.raises(ConstraintError) as info:
        ConstraintSet.load(path)
    assert info.value.path == path
    assert info.value.field == field
    assert str(path) in str(info.value) and field in str(info.value)


def test_missing_parameter_and_unknown_template(tmp_path: Path) -> None:
    payload = example_set().to_json()
    del payload["constraints"][1]["params"]["reference_height"]
    payload["constraints"][2]["template"] = "torus"
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(payload))
    with pytest.raises(ConstraintError, match=r"constraints\[1\]\.params\.reference_height"):
        ConstraintSet.load(path)
    payload["constraints"][1]["params"]["reference_height"] = 0.1
    path.write_text(json.dumps(payload))
    with pytest.raises(ConstraintError, match=r"constraints\[2\]\.template: one of height"):
        ConstraintSet.load(path)


def test_duplicate_ids_rejected(tmp_path: Path) -> None:
    payload = example_set().to_json()
    payload["constraints"][2]["id"] = "low"
    path = tmp_path / "dup.json"
    path.write_text(json.dumps(payload))
    with pytest.raises(ConstraintError) as info:
        ConstraintSet.load(path)
    assert info.value.field == "constraints[2].id"
    with pytest.raises(ConstraintError, match="repeats"):
        ConstraintSet([HeightConstraint(id="h", reference_height=0)] * 2)


def test_invalid_json_names_the_file(tmp_path: Path) -> None:
    path = tmp_path / "broken.json"
    path.write_text("{")
    with pytest.raises(ConstraintError, match=r"broken\.json"):
        ConstraintSet.load(path)


@pytest.mark.parametrize("name", ["cup_pour", "pouring", "pouring_builtin"])
def test_shipped_constraint_files_load(name: str) -> None:
    cs = ConstraintSet.load(CONSTRAINTS_DIR / f"{name}.json")
    assert len(cs) >= 2
    assert all(c.name for c in cs.values())


def test_builtin_pouring_ids() -> None:
    cs = ConstraintSet.load(CONSTRAINTS_DIR / "pouring_builtin.json")
    assert list(cs) == ["upright", "clearance", "over_receptacle"]
    assert cs["upright"].axis == "x" and cs["upright"].max_angle_deg == 15.0
    assert cs["over_receptacle"].radius == 0.075


# --------------------------------------------------------------------------- annotation

F = frozenset


def test_toggling() -> None:
    triggers = [F(), F({"a"}), F(), F({"b"}), F({"a"}), F(), F({"a", "b"}), F()]
    assert toggle_applied(triggers) == [
        F(),
        F({"a"}),
        F({"a"}),
        F({"a", "b"}),
        F({"b"}),
        F({"b"}),
        F({"a"}),
        F({"a"}),
    ]


def test_propagation_until_violated() -> None:
    cs = ConstraintSet(
        [
            HeightConstraint(id="high", reference_height=0.5),
            OverUnderConstraint(id="near", center=(0, 0, 0), radius=1.0),
        ]
    )
    z = np.array([0.6, 0.7, 0.8, 0.4, 0.9, 0.3, 0.8, 0.8])
    x = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0])
    positions = np.stack([x, 0 * x, z], axis=1)
    quats = np.tile([1.0, 0, 0, 0], (8, 1))
    triggers = [F({"high"}), F(), F({"near"}), F(), F({"high"}), F({"high"}), F({"near"}), F()]
    assert propagate_applied(triggers, cs, positions, quats) == [
        F({"high"}),
        F({"high"}),
        F({"high", "near"}),
        F({"near"}),  # z 0.4 < 0.5: high ends, near stays
        F({"high", "near"}),
        F(),  # both violated at once; a trigger at a violating frame applies nothing
        F({"near"}),
        F({"near"}),
    ]
    with pytest.raises(ConstraintError, match="unknown 'ghost'"):
        propagate_applied([F({"ghost"})] + [F()] * 7, cs, positions, quats)
    with pytest.raises(ValueError, match="trigger frames"):
        propagate_applied([F()], cs, positions, quats)
