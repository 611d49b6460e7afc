"""`arc-editor bench repair`: Table 2.2's contrast on the real data, and its file layout rules."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest
from real_data import require_data

from arc_editor.bench.repair import conditions, load_repair_data
from arc_editor.cli import main
from arc_editor.errors import LfdError
from arc_editor.lfd import LearningParameters
from arc_editor.lfd.parameters import THESIS_REPAIR_PARAMETERS
from arc_editor.paths import CONSTRAINTS_DIR, data_dir

DATA = data_dir() / "cairo_lfd" / "cup_pour_repair"


def test_conditions_follow_table_2_2() -> None:
    require_data("cairo_lfd", "cup_pour_repair")
    data = load_repair_data(DATA)
    names = [(name, len(demos)) for name, demos in conditions(data)]
    assert names == [
        ("Baseline", 3),
        ("+7 good", 10),
        ("+14 good", 17),
        ("+21 good", 24),
        ("+28 good", 31),
        ("Constrained", 4),
    ]
    # natural order: the 10th good demo is raw_demonstration9, not raw_demonstration10
    assert [d.name for d in data.good[9:11]] == ["raw_demonstration9", "raw_demonstration10"]


def test_constrained_repairs_and_baseline_fails(tmp_path: Path, capsys) -> None:
    require_data("cairo_lfd", "cup_pour_repair")
    paths = tmp_path / "paths.json"
    edited = CONSTRAINTS_DIR / "cup_pour_upright20.json"
    code = main(
        [
            "bench",
            "repair",
            "--data",
            str(DATA),
            "--trials",
            "3",
            "--constraints",
            str(edited),
            "--condition",
            "Baseline",
            "--condition",
            "Constrained",
            "--json",
            "--paths-out",
            str(paths),
        ]
    )
    assert code == 0
    report = json.loads(capsys.readouterr().out)
    rates = {row["name"]: row["success_percent"] for row in report["conditions"]}
    assert rates == {"Baseline": 0.0, "Constrained": 100.0}
    assert report["conditions"][0]["failures"] == ["spilled"]
    assert report["label_consistency"]["2"]["violating_frames"] == 0
    written = json.loads(paths.read_text())
    assert [c["name"] for c in written["conditions"]] == ["Baseline", "Constrained"]
    trial = written["conditions"][1]["trials"][0]
    assert set(trial["path"]) == {"q", "position", "quaternion_wxyz"}
    assert trial["seed"] == 0


def test_config_as_recorded_is_reported_not_changed(capsys) -> None:
    require_data("cairo_lfd", "cup_pour_repair")
    code = main(
        ["bench", "repair", "--data", str(DATA), "--trials", "1", "--condition", "Constrained"]
    )
    assert code == 0
    captured = capsys.readouterr()
    assert "599 of 652 frames labelled with constraint 2" in captured.err
    assert "Constrained" in captured.out


def test_bad_layout_is_named(tmp_path: Path) -> None:
    with pytest.raises(LfdError, match=r"config\.json"):
        load_repair_data(tmp_path)
    (tmp_path / "config.json").write_text('{"constraints": [], "robots": []}')
    with pytest.raises(LfdError, match="poor/"):
        load_repair_data(tmp_path)


def write_cairo_demo(path: Path, demo, applied_ids: list[int], upto: int) -> None:
    frames = []
    for i in range(upto):
        w, x, y, z = demo.quaternions_wxyz[i]
        frames.append(
            {
                "time": float(demo.times[i]),
                "applied_constraints": applied_ids if 5 <= i < upto - 5 else [],
                "triggered_constraints": [],
                "items": [],
                "robot": {
                    "id": 1,
                    "joints": demo.q[i].tolist(),
                    "position": demo.positions[i].tolist(),
                    "orientation": [x, y, z, w],
                    "gripper": 0.03,
                },
            }
        )
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(frames))


def test_same_layout_without_pouring_runs_unchanged(tmp_path: Path, capsys) -> None:
    """A task that never pours (the scripted demos cut before the pour) works with no change."""
    from arc_editor.demogen import UPRIGHT_XYZW
    from arc_editor.demos import find_demo_files, load_demonstration
    from arc_editor.workspace import builtin_demo_dir

    scripted = [load_demonstration(p) for p in find_demo_files(builtin_demo_dir("pouring"))]
    carry = [
        next(i for i, ids in enumerate(d.applied) if "over_receptacle" in ids) for d in scripted
    ]
    write_cairo_demo(tmp_path / "poor" / "p1.json", scripted[0], [], carry[0])
    write_cairo_demo(tmp_path / "constrained" / "c1.json", scripted[1], [1], carry[1])
    for k in (2, 3, 4):
        write_cairo_demo(tmp_path / "good" / f"g{k}.json", scripted[k], [], carry[k])
    config = {
        "constraints": [
            {
                "class": "OrientationConstraint",
                "init_args": {"constraint_id": 1, "item_id": 1, "threshold_angle": 15, "axis": "x"},
            }
        ],
        "robots": [{"init_args": {"upright_pose": {"orientation": list(UPRIGHT_XYZW)}}}],
    }
    (tmp_path / "config.json").write_text(json.dumps(config))
    assert main(["bench", "repair", "--data", str(tmp_path), "--trials", "2", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["oracle"]["pour_center"] is None
    names = [row["name"] for row in report["conditions"]]
    assert names == ["Baseline", "+3 good", "Constrained"]
    assert all(row["trials"] == 2 for row in report["conditions"])


def test_repair_starts_from_the_thesis_settings_and_flags_change_one_field(capsys) -> None:
    require_data(DATA)
    argv = ["bench", "repair", "--data", str(DATA), "--trials", "1", "--condition", "Baseline"]
    assert main([*argv, "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["preset"] == "thesis"
    assert report["learning_parameters"] == THESIS_REPAIR_PARAMETERS.to_json()
    assert main([*argv, "--json", "--preset", "ours", "--keyframe-count", "30"]) == 0
    report = json.loads(capsys.readouterr().out)
    expected = replace(LearningParameters(), keyframe_count=30)
    assert report["learning_parameters"] == expected.to_json()
