"""cairo-lfd config import and label consistency on the real data (skipped without it)."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest
from real_data import require_data

from arc_editor.constraints import (
    CONE_AXIS,
    ConstraintSet,
    HeightConstraint,
    OrientationConstraint,
    OverUnderConstraint,
    constraints_from_cairo_config,
    label_consistency,
    load_cairo_config,
)
from arc_editor.demos import find_demo_files, load_demonstration
from arc_editor.errors import ConstraintError
from arc_editor.paths import CONSTRAINTS_DIR, PROJECT_ROOT, data_dir

CAIRO = data_dir() / "cairo_lfd"


def totals(cs: ConstraintSet, demos: list) -> dict[str, tuple[int, int]]:
    out: dict[str, list[int]] = {}
    for demo in demos:
        for key, counts in label_consistency(cs, demo).items():
            entry = out.setdefault(key, [0, 0])
            entry[0] += counts["labelled_frames"]
            entry[1] += counts["violating_frames"]
    return {key: (a, b) for key, (a, b) in out.items()}


@pytest.fixture(scope="module")
def ipd_demos() -> list:
    root = require_data("cairo_lfd", "ipd_pouring")
    files = [f for d in sorted(root.glob("participant_*")) for f in find_demo_files(d)]
    assert len(files) == 9
    return [load_demonstration(f) for f in files]


def test_cup_pour_config() -> None:
    cs = load_cairo_config(require_data("cairo_lfd", "cup_pour_repair", "config.json.gz"))
    assert list(cs) == ["1", "2"]
    height, upright = cs["1"], cs["2"]
    assert isinstance(height, HeightConstraint) and height.direction == "above"
    assert height.reference_height == pytest.approx(0.25)
    assert isinstance(upright, OrientationConstraint)
    assert upright.axis == "x" and upright.max_angle_deg == 5.0 and upright.max_twist_deg is None
    # (x, y, z, w) of robots[0].init_args.upright_pose converted to (w, x, y, z)
    np.testing.assert_allclose(
        upright.reference_quaternion_wxyz,
        np.array([-0.00430119065513, 0.712590112587, -0.00994445446764, 0.701496927312]),
        atol=1e-6,
    )
    assert ConstraintSet.load(CONSTRAINTS_DIR / "cup_pour.json") == cs


def test_ipd_pouring_config() -> None:
    cs = load_cairo_config(require_data("cairo_lfd", "ipd_pouring", "config.json.gz"))
    assert list(cs) == ["1", "2", "3"]
    cone, over, planar = cs["1"], cs["2"], cs["3"]
    assert isinstance(cone, OrientationConstraint)
    assert cone.axis == CONE_AXIS == "x" and cone.max_angle_deg == 15.0
    assert cone.reference_quaternion_wxyz[0] == pytest.approx(0.047804321047140386)
    assert isinstance(over, OverUnderConstraint) and over.radius == 0.075 and over.axis == "z"
    assert over.center == (0.678, -0.336, -0.2)
    assert isinstance(planar, HeightConstraint) and planar.reference_height == 0.15
    assert planar.direction == "above"
    assert ConstraintSet.load(CONSTRAINTS_DIR / "pouring.json") == cs


def test_cup_pour_labels_vs_constraints() -> None:
    cs = load_cairo_config(require_data("cairo_lfd", "cup_pour_repair", "config.json.gz"))
    demo = load_demonstration(
        CAIRO / "cup_pour_repair" / "constrained" / "constrained_demonstration.json.gz"
    )
    report = label_consistency(cs, demo)
    # height: the label is consistent with z >= 0.25
    assert report["1"] == {"labelled_frames": 298, "violating_frames": 0}
    # upright: the config says 5°, most labelled frames are further off than that ...
    assert report["2"] == {"labelled_frames": 652, "violating_frames": 599}
    # ... and the recording behaved like ~20°: editing the threshold makes the labels consistent
    edited = cs.with_constraint(cs["2"].with_params(max_angle_deg=20))
    assert label_consistency(edited, demo)["2"]["violating_frames"] == 0
    assert cs["2"].max_angle_deg == 5.0  # not changed by the check


def test_ipd_pouring_labels_vs_constraints(ipd_demos: list) -> None:
    cs = load_cairo_config(CAIRO / "ipd_pouring" / "config.json.gz")
    assert totals(cs, ipd_demos) == {"1": (4197, 386), "2": (2521, 159), "3": (2121, 0)}


def test_cone_axis_is_the_most_consistent(ipd_demos: list) -> None:
    cs = load_cairo_config(CAIRO / "ipd_pouring" / "config.json.gz")
    passing = {}
    for axis in "xyz":
        trial = ConstraintSet([cs["1"].with_params(axis=axis)])
        labelled, violating = totals(trial, ipd_demos)["1"]
        passing[axis] = 1.0 - violating / labelled
    assert passing == pytest.approx({"x": 0.9080, "y": 0.8754, "z": 0.8115}, abs=5e-4)
    assert max(passing, key=passing.get) == CONE_AXIS


def test_scripted_pouring_demos_vs_builtin_constraints() -> None:
    files = sorted((PROJECT_ROOT / "scenes" / "pouring_demos").glob("*.json"))
    assert files, "the project's built-in pouring demos are missing"
    cs = ConstraintSet.load(CONSTRAINTS_DIR / "pouring_builtin.json")
    for demo in map(load_demonstration, files):
        report = label_consistency(cs, demo)
        for constraint_id in ("upright", "clearance", "over_receptacle"):
            assert report[constraint_id]["labelled_frames"] > 0
            # The scripted demonstrator applies a constraint only while it holds.
            assert report[constraint_id]["violating_frames"] == 0, constraint_id


# --------------------------------------------------------------------------- bad configs


def config(*constraints: dict, upright: bool = True) -> dict:
    robots = [{"init_args": {"upright_pose": {"orientation": [0, 0, 0, 1]}}}] if upright else []
    return {"constraints": list(constraints), "robots": robots}


@pytest.mark.parametrize(
    ("payload", "field"),
    [
        (config({"class": "MagicConstraint", "init_args": {}}), "constraints[0].class"),
        (
            config({"class": "HeightConstraint", "init_args": {"constraint_id": 1}}),
            "constraints[0].init_args.reference_height",
        ),
        (
            config(
                {
                    "class": "OrientationConstraint",
                    "init_args": {"constraint_id": 1, "threshold_angle": 5, "axis": "x"},
                },
                upright=False,
            ),
            "robots[0].init_args.upright_pose.orientation",
        ),
        (
            config(
                {
                    "class": "OverUnderConstraint",
                    "init_args": {
                        "constraint_id": 2,
                        "threshold_distance": 0,
                        "axis": "z",
                        "reference_pose": {"position": [0, 0, 0]},
                    },
                }
            ),
            "constraints[0].init_args",
        ),
        (
            config(
                {
                    "class": "PlanarConstraint",
                    "init_args": {
                        "constraint_id": 3,
                        "reference_position": 0.1,
                        "threshold_distance": 0,
                        "direction": "up",
                    },
                }
            ),
            "constraints[0].init_args.direction",
        ),
        ({"constraints": None}, "constraints"),
    ],
)
def test_bad_configs(payload: dict, field: str) -> None:
    with pytest.raises(ConstraintError) as info:
        constraints_from_cairo_config(payload, "config.json")
    assert info.value.field == field
    assert info.value.path == Path("config.json")


def test_upright_and_planar_negative() -> None:
    cs = constraints_from_cairo_config(
        config(
            {
                "class": "UprightConstraint",
                "init_args": {"constraint_id": 4, "threshold_angle": 10, "axis": "z"},
            },
            {
                "class": "PlanarConstraint",
                "init_args": {
                    "constraint_id": 5,
                    "reference_position": 0.3,
                    "threshold_distance": 0.05,
                    "direction": "negative",
                    "axis": "y",
                },
            },
        )
    )
    assert cs["4"].reference_quaternion_wxyz == (1.0, 0.0, 0.0, 0.0)
    assert cs["4"].axis == "z" and cs["4"].max_angle_deg == 10.0
    assert cs["5"] == HeightConstraint(
        id="5", name="clearance", reference_height=0.25, direction="below", axis="y"
    )


# --------------------------------------------------------------------------- the older dialect

OLD_UPRIGHT = {
    "id": 1,
    "item": 1,
    "button": "right_button_circle",
    "threshold_angle": 20,
    "axis": "x",
}
NEW_UPRIGHT = {"constraint_id": 1, "item_id": 1, "threshold_angle": 20, "axis": "x"}
OLD_HEIGHT = {
    "id": 2,
    "item": 1,
    "button": "right_button_square",
    "reference_height": 0.05,
    "threshold_distance": 0.1,
}


@pytest.mark.parametrize("order", list(itertools.permutations(range(5))))
def test_old_dialect_is_read_by_key_in_any_order(order: tuple[int, ...]) -> None:
    """cc_lfd/transfer_learning's dialect (id, item, button) gives what the current one does."""

    def shuffled(args: dict) -> dict:
        keys = list(args)
        return {keys[i]: args[keys[i]] for i in order}

    old = constraints_from_cairo_config(
        config(
            {"class": "UprightConstraint", "init_args": shuffled(OLD_UPRIGHT)},
            {"class": "HeightConstraint", "init_args": shuffled(OLD_HEIGHT)},
        )
    )
    new_height = {"constraint_id": 2, "item_id": 1, "reference_height": 0.05}
    new = constraints_from_cairo_config(
        config(
            {"class": "UprightConstraint", "init_args": NEW_UPRIGHT},
            {"class": "HeightConstraint", "init_args": new_height | {"threshold_distance": 0.1}},
        )
    )
    assert list(old) == ["1", "2"]
    assert old["1"] == new["1"] and old["2"] == new["2"]
    assert isinstance(old["1"], OrientationConstraint)
    assert old["1"].max_angle_deg == 20.0 and old["1"].axis == "x"


def test_old_dialect_fixture_config() -> None:
    path = PROJECT_ROOT / "tests/data/cairo_clone/cairo-lfd/lfd_experiments/experiment_data"
    cs = load_cairo_config(path / "cc_lfd/transfer_learning/flat_config.json")
    assert list(cs) == ["1", "2"]
    assert cs["1"].max_angle_deg == 20.0 and cs["1"].axis == "x"
    assert isinstance(cs["2"], HeightConstraint)


@pytest.mark.parametrize(
    ("args", "field", "expected"),
    [
        (
            {"item": 1, "threshold_angle": 20, "axis": "x"},
            "constraints[0].init_args.constraint_id",
            "the numeric constraint id, as constraint_id (or id, older dialect) (missing)",
        ),
        (OLD_UPRIGHT | {"id": True}, "constraints[0].init_args.id", "an integer id (got True)"),
        (
            OLD_UPRIGHT | {"constraint_id": 2},
            "constraints[0].init_args.id",
            "the same id as constraint_id (got id 1, constraint_id 2)",
        ),
    ],
)
def test_neither_dialect_names_the_field(args: dict, field: str, expected: str) -> None:
    with pytest.raises(ConstraintError) as info:
        constraints_from_cairo_config(
            config({"class": "UprightConstraint", "init_args": args}), "config.json"
        )
    assert (info.value.field, info.value.expected) == (field, expected)


def test_both_ids_agreeing_is_fine() -> None:
    cs = constraints_from_cairo_config(
        config({"class": "UprightConstraint", "init_args": NEW_UPRIGHT | {"id": "1"}})
    )
    assert list(cs) == ["1"]
