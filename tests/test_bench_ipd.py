"""`arc-editor bench ipd` on the real 2D and pouring demonstrations (thesis Tables 4.2/4.3)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from real_data import require_data

from arc_editor.bench import ipd
from arc_editor.cli import main


def bench_json(capsys: pytest.CaptureFixture[str], *args: str) -> dict:
    assert main(["bench", "ipd", *args, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_every_condition_has_the_thesis_row_beside_it() -> None:
    for domain in (2, 3):
        conditions = ipd.conditions(domain)
        assert len(conditions) == (6 if domain == 2 else 12)
        rows = ipd.summarise(
            domain,
            [ipd.Trial("p", c, 0, False, "x", 1.0, None, None, None, None) for c in conditions],
        )
        assert all(row["thesis"] for row in rows)
        assert all(row["success"] == 0 and row["planning_time_s"] is None for row in rows)


def test_domain2_omega_optimization_beats_constraint_only(capsys) -> None:
    require_data("cairo_2d_sim")
    payload = bench_json(
        capsys, "--domain", "2", "--trials", "2", "--segment-time", "0.5", "--condition", "biased"
    )
    assert payload["participants"] == ["participant_1", "participant_2", "participant_3"]
    rows = {row["method"]: row for row in payload["rows"]}
    assert set(rows) == {"kf", "co", "oo"}
    assert rows["oo"]["success"] == 100.0
    assert rows["oo"]["a2f"]["mean"] == 100.0  # OO points lie on the manifolds
    assert rows["co"]["success"] < rows["oo"]["success"]
    assert rows["kf"]["a2f"]["mean"] < 100.0  # KF points are bridged off the manifolds
    assert rows["oo"]["a2s"]["mean"] > 0


def test_any_participant_directory_of_the_same_layout_works(tmp_path: Path, capsys) -> None:
    source = require_data("cairo_2d_sim", "participant_2")
    mine = tmp_path / "lab_member_7"
    shutil.copytree(source, mine)
    picture = tmp_path / "paths.png"
    payload = bench_json(
        capsys,
        *("--domain", "2", "--trials", "1", "--demos", str(mine), "--condition", "biased OO"),
        *("--plot", str(picture)),
    )
    assert payload["participants"] == ["lab_member_7"]
    assert [row["success"] for row in payload["rows"]] == [100.0]
    assert picture.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_bad_arguments_are_named(tmp_path: Path, capsys) -> None:
    with pytest.raises(SystemExit) as stop:
        main(["bench", "ipd", "--domain", "2", "--trials", "0"])
    assert stop.value.code == 2
    assert "argument --trials: expected an integer ≥ 1" in capsys.readouterr().err
    cases = [
        (["--domain", "2", "--demos", str(tmp_path / "missing")], "not a directory"),
        (["--domain", "3", "--demos", str(tmp_path)], "no participant directories"),
        (["--domain", "3", "--plot", str(tmp_path / "x.png")], "--plot draws Domain II"),
    ]
    for args, message in cases:
        assert main(["bench", "ipd", *args]) != 0
        assert message in capsys.readouterr().err


@pytest.mark.slow
def test_domain3_omega_optimization_plans_through_the_narrow_gap(capsys) -> None:
    participant = require_data("cairo_lfd", "ipd_pouring", "participant_1")
    payload = bench_json(
        capsys,
        "--domain",
        "3",
        "--trials",
        "1",
        "--demos",
        str(participant),
        "--condition",
        "biased gap OO",
    )
    rows = payload["rows"]
    assert [(r["narrow_gap"], r["method"]) for r in rows] == [(True, "oo")]
    assert rows[0]["success"] == 100.0 and rows[0]["a2f"]["mean"] == 100.0
