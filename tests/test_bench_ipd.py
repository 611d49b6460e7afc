"""`arc-editor bench ipd` on the real 2D and pouring demonstrations (thesis Tables 4.2/4.3)."""

from __future__ import annotations

import importlib
import json
import shutil
from pathlib import Path

import pytest
from real_data import require_data

from arc_editor.bench import ipd, ipd_report
from arc_editor.cli import main
from arc_editor.errors import PlanningError


def bench_json(capsys: pytest.CaptureFixture[str], *args: str) -> dict:
    assert main(["bench", "ipd", *args, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def failed_trials(conditions: list[ipd.IpdCondition]) -> list[ipd.Trial]:
    return [ipd.Trial("p", c, 0, False, "x", 1.0, None, None, None, None) for c in conditions]


def test_every_condition_has_the_thesis_row_beside_it() -> None:
    for domain in (2, 3):
        conditions = ipd.conditions(domain)
        assert len(conditions) == (8 if domain == 2 else 16)
        rows = ipd.summarise(domain, failed_trials(conditions))
        assert all(row["thesis"] for row in rows)
        assert all(row["success"] == 0 and row["planning_time_s"] is None for row in rows)
        by_method = {(r["sampling"], r["narrow_gap"], r["method"]): r for r in rows}
        for (sampling, gap, method), row in by_method.items():
            if method == "kf+resample":  # not a thesis condition: the thesis's KF beside it
                assert row["thesis_method"] == "kf"
                assert row["thesis"] == by_method[(sampling, gap, "kf")]["thesis"]
            else:
                assert row["thesis_method"] == method


def test_rows_are_in_table_order_and_labelled() -> None:
    labels = [c.label for c in ipd.conditions(3)][:4]
    assert labels == [
        "biased gap KF",
        "biased gap KF+resample",
        "biased gap CO",
        "biased gap OO",
    ]
    report = ipd_report.format_report(
        2, ipd.summarise(2, failed_trials(ipd.conditions(2))), 1, ["p"]
    )
    table = report.splitlines()[4:12]  # after the header, a blank line, the head and a rule
    assert [line.split()[:2] for line in table] == [
        [s, m] for s in ("biased", "uniform") for m in ("KF", "KF+resample", "CO", "OO")
    ]
    assert len({line.index("|") for line in table}) == 1  # KF+resample keeps the columns
    assert "KF+resample is not a thesis condition" in report
    assert "biased KF+resample: 1× x" in report


@pytest.mark.parametrize(
    ("words", "expected"),
    [
        (["KF"], ["biased gap KF", "biased no-gap KF", "uniform gap KF", "uniform no-gap KF"]),
        (
            ["kf+resample"],
            [
                "biased gap KF+resample",
                "biased no-gap KF+resample",
                "uniform gap KF+resample",
                "uniform no-gap KF+resample",
            ],
        ),
        (["uniform gap OO"], ["uniform gap OO"]),
        (["biased OO"], ["biased gap OO", "biased no-gap OO"]),
        (
            ["no-gap KF", "gap CO"],
            ["biased gap CO", "biased no-gap KF", "uniform gap CO", "uniform no-gap KF"],
        ),
    ],
)
def test_condition_words_select_whole_words(words: list[str], expected: list[str]) -> None:
    assert [c.label for c in ipd.select_conditions(3, words)] == expected


def test_a_condition_naming_nothing_is_an_error_listing_the_labels() -> None:
    assert len(ipd.select_conditions(2, None)) == 8
    with pytest.raises(PlanningError, match=r"named by \['uni'\].*biased KF\+resample"):
        ipd.select_conditions(2, ["uni"])
    with pytest.raises(PlanningError, match="no Domain 3 condition"):
        ipd.select_conditions(3, ["   "])


def test_domain2_omega_optimization_beats_constraint_only(capsys) -> None:
    require_data("cairo_2d_sim")
    payload = bench_json(
        capsys, "--domain", "2", "--trials", "2", "--segment-time", "0.5", "--condition", "biased"
    )
    assert payload["participants"] == ["participant_1", "participant_2", "participant_3"]
    rows = {row["method"]: row for row in payload["rows"]}
    assert list(rows) == ["kf", "kf+resample", "co", "oo"]
    assert rows["oo"]["success"] == 100.0
    assert rows["oo"]["a2f"]["mean"] == 100.0  # OO points lie on the manifolds
    assert rows["co"]["success"] < rows["oo"]["success"]
    assert rows["kf+resample"]["a2f"]["mean"] < 100.0  # bridged off the manifolds
    assert rows["kf"]["success"] <= rows["kf+resample"]["success"]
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
    cases.append((["--domain", "2", "--condition", "KF+"], "no Domain 2 condition is named"))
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


def test_remeasured_rows_replace_theirs_in_the_saved_results(monkeypatch) -> None:
    benchmarks = Path(__file__).resolve().parents[1] / "benchmarks"
    monkeypatch.syspath_prepend(str(benchmarks))
    tables = importlib.import_module("ipd_tables")

    def row(method: str, success: float) -> dict:
        return {"sampling": "biased", "narrow_gap": True, "method": method, "success": success}

    def trial(method: str, seed: int) -> dict:
        return {"sampling": "biased", "narrow_gap": True, "method": method, "seed": seed}

    previous = {
        "command": "full run",
        "rows": [row("kf", 66.7), row("co", 0.0), row("oo", 100.0)],
        "relative_to_co": [row("kf", 66.7), row("co", 0.0), row("oo", 100.0)],
        "trials": [trial("kf", 0), trial("co", 0), trial("oo", 0)],
    }
    fresh_rows = [
        {**row(m, s), "label": f"biased gap {m}", "thesis_method": "kf"}
        for m, s in (("kf", 0.0), ("kf+resample", 60.0))
    ]
    fresh = {
        "command": "KF rows",
        "run_seconds": 1.0,
        "rows": fresh_rows,
        "relative_to_co": [row("kf", 0.0), row("kf+resample", 60.0)],
        "trials": [trial("kf", 0), trial("kf+resample", 0)],
    }
    merged = tables.merge(previous, fresh, conditions=["KF", "KF+resample"])
    assert [(r["method"], r["success"]) for r in merged["rows"]] == [
        ("kf", 0.0),
        ("kf+resample", 60.0),
        ("co", 0.0),
        ("oo", 100.0),
    ]
    assert merged["rows"][2]["label"] == "biased gap CO"  # a kept row gets its label
    assert [r["method"] for r in merged["relative_to_co"]] == ["kf", "kf+resample", "co", "oo"]
    assert sorted(t["method"] for t in merged["trials"]) == ["co", "kf", "kf+resample", "oo"]
    assert merged["command"] == "full run"
    (note,) = merged["remeasured"]
    assert note["command"] == "KF rows" and note["rows"] == [
        "biased gap kf",
        "biased gap kf+resample",
    ]
