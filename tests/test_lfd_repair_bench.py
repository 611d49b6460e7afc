"""`arc-editor bench repair`: Table 2.2's contrast on the real data, and its file layout rules."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from arc_editor.cli import main
from arc_editor.errors import LfdError
from arc_editor.lfd.repair_bench import conditions, load_repair_data
from arc_editor.paths import CONSTRAINTS_DIR, data_dir

DATA = data_dir() / "cairo_lfd" / "cup_pour_repair"


def require_data() -> None:
    if not DATA.is_dir():
        pytest.skip(f"real data not found at {DATA}")


def test_conditions_follow_table_2_2() -> None:
    require_data()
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
    require_data()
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
    require_data()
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
