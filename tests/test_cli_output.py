"""Command JSON is strict JSON: no ``NaN``/``Infinity`` (which jq, browsers and most languages
reject), the non-finite values written as ``null`` and named in one warning on stderr."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from skill_fixtures import save_tiny_skill

from arc_editor.cli import main
from arc_editor.commands._output import dumps, strict_json, write_json


def _strict_loads(text: str) -> object:
    """``json.loads`` that fails on the non-standard constants instead of accepting them."""

    def refuse(constant: str) -> None:
        raise AssertionError(f"non-standard JSON constant {constant} in output")

    return json.loads(text, parse_constant=refuse)


def test_non_finite_values_become_null_at_any_depth() -> None:
    payload = {
        "trials": [
            {"time_s": 1.5},
            {"time_s": math.inf, "distance": np.float64("nan")},
            {"q": np.array([0.0, -np.inf]), "n": np.int64(3), "ok": np.bool_(True)},
        ],
        "pair": (np.float32(2.5), float("-inf")),
        "name": "x",
        "missing": None,
    }
    clean, replaced = strict_json(payload)
    assert replaced == ["trials[1].time_s", "trials[1].distance", "trials[2].q[1]", "pair[1]"]
    assert clean == {
        "trials": [
            {"time_s": 1.5},
            {"time_s": None, "distance": None},
            {"q": [0.0, None], "n": 3, "ok": True},
        ],
        "pair": [2.5, None],
        "name": "x",
        "missing": None,
    }
    assert type(clean["trials"][2]["n"]) is int  # numpy scalars are plain Python now
    assert payload["trials"][1]["time_s"] == math.inf  # the input is not modified


def test_dumps_warns_once_naming_the_keys(capsys: pytest.CaptureFixture[str]) -> None:
    text = dumps({"rows": [{"pl": math.nan}, {"pl": 1.0}], "best": math.inf}, indent=1)
    assert _strict_loads(text) == {"rows": [{"pl": None}, {"pl": 1.0}], "best": None}
    err = capsys.readouterr().err.splitlines()
    assert err == ["arc-editor: warning: non-finite values written as null: rows[0].pl, best"]
    dumps({"fine": [1.0, 2]})
    assert capsys.readouterr().err == ""  # no warning when nothing was replaced


def test_warning_counts_what_it_does_not_list(capsys: pytest.CaptureFixture[str]) -> None:
    dumps(np.full(20, np.nan))
    err = capsys.readouterr().err
    assert "[0], [1]" in err and "and 12 more" in err and err.count("\n") == 1
    dumps(math.inf)
    assert "null: <value>" in capsys.readouterr().err


def test_written_file_is_strict_and_names_the_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = write_json(tmp_path / "out.json", {"a": [np.inf]})
    assert _strict_loads(path.read_text()) == {"a": [None]}
    assert f"null in {path}: a[0]" in capsys.readouterr().err


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")
def test_inspect_json_with_an_infinite_rate_is_strict(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Time stamps 5e-324 s apart (denormal) are increasing, so the file loads, but the frame
    rate 1/5e-324 overflows to inf: it used to be printed as ``Infinity``."""
    source = Path(__file__).parent / "data" / "demos" / "cairo_joints.json"
    frames = json.loads(source.read_text())
    for index, frame in enumerate(frames):
        frame["time"] = index * 5e-324
    demo = tmp_path / "denormal.json"
    demo.write_text(json.dumps(frames))
    assert main(["inspect", "--json", str(demo)]) == 0
    captured = capsys.readouterr()
    assert "Infinity" not in captured.out and "NaN" not in captured.out
    (report,) = _strict_loads(captured.out)
    assert report["rate_hz"] is None and report["frames"] == len(frames)
    assert "non-finite values written as null: [0].rate_hz" in captured.err


def test_failed_plan_json_is_strict(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """A failed segment can report an unbounded time and an undefined (NaN) compliance; the
    summary ``plan --json`` prints must still parse. The planner is replaced by one that fails
    at once that way (a real search would only fail on the clock)."""
    from arc_editor.lfd.joint_path import JointPath
    from arc_editor.planning import ipd
    from arc_editor.planning.constrained import PlanResult

    def failing_plan(problem, settings, *, seed, progress=None) -> ipd.IpdResult:
        dof = problem.space.dof
        empty = JointPath.empty(dof)
        segment = PlanResult(
            False, "gave up", empty, math.inf, math.nan, constraint_ids=frozenset({"upright"})
        )
        return ipd.IpdResult(
            False,
            "segment 1/1: gave up",
            empty,
            [],
            [],
            [segment],
            math.inf,
            0.25,
        )

    monkeypatch.setattr(ipd, "plan_ipd", failing_plan)
    skill = save_tiny_skill(tmp_path / "skill.json")
    assert main(["plan", "--skill", str(skill), "--json"]) == 1
    captured = capsys.readouterr()
    summary = _strict_loads(captured.out)
    assert summary["success"] is False and summary["planning_time_s"] is None
    assert summary["segments"][0]["compliance"] is None
    assert summary["intersection_time_s"] == 0.25
    assert (
        "null: planning_time_s, segments[0].compliance, segments[0].planning_time_s" in captured.err
    )
