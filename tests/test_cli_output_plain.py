"""CLI output a person can read when it is piped: plain progress on stderr, results after it.

pytest's captured streams are not terminals, exactly like ``arc-editor … | less`` or a CI log:
no carriage returns or escape codes may appear, ``--json`` must leave one strict JSON document
alone on stdout, and a command's table must come after its progress lines (checked on one
stream that joins stdout and stderr, as ``2>&1`` does). Errors must name their fix.
"""

from __future__ import annotations

import io
import json
import re
import shutil
import socket
from collections.abc import Sequence
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from real_data import require_data
from skill_fixtures import save_tiny_skill

from arc_editor.cli import main
from arc_editor.commands._progress import Progress
from arc_editor.paths import CONSTRAINTS_DIR
from arc_editor.workspace import builtin_demo_dir

CAIRO_DEMO = Path(__file__).parent / "data" / "demos" / "cairo_joints.json"
PROGRESS_LINE = re.compile(r"^[\w +%-]+: \d+(/\d+)?( \S+)?$")


def assert_plain(text: str) -> None:
    """No carriage return and no terminal escape sequence anywhere."""
    assert "\r" not in text, repr(text[:400])
    assert "\x1b[" not in text, repr(text[:400])


def run(argv: Sequence[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    """Exit code, stdout and stderr of ``arc-editor argv``, both streams checked plain."""
    code = main(list(argv))
    captured = capsys.readouterr()
    assert_plain(captured.out)
    assert_plain(captured.err)
    return code, captured.out, captured.err


def run_joined(argv: Sequence[str]) -> tuple[int, list[str]]:
    """Exit code and the lines of stdout and stderr written to one stream, in order."""
    stream = io.StringIO()
    with redirect_stdout(stream), redirect_stderr(stream):
        code = main(list(argv))
    assert_plain(stream.getvalue())
    return code, stream.getvalue().splitlines()


def strict_only_json(text: str) -> Any:
    """The one JSON document ``text`` is (strict: no NaN/Infinity); nothing else around it."""

    def refuse(constant: str) -> None:
        raise AssertionError(f"non-standard JSON constant {constant}")

    return json.loads(text, parse_constant=refuse)


def progress_lines(lines: Sequence[str], stage: str) -> list[int]:
    return [i for i, line in enumerate(lines) if line.startswith(f"{stage}: ")]


def two_builtin_demos() -> list[str]:
    from arc_editor.demos import find_demo_files

    return [str(p) for p in find_demo_files(builtin_demo_dir("pouring"))[:2]]


def build_args() -> list[str]:
    constraints = CONSTRAINTS_DIR / "pouring_builtin.json"
    return ["build", *two_builtin_demos(), "--constraints", str(constraints), "--samples", "5"]


# --- the shared helper ---------------------------------------------------------------------


class FakeTerminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_plain_lines_at_most_every_ten_percent_and_the_end() -> None:
    stream = io.StringIO()
    with Progress("keyframes", stream=stream) as progress:
        for done in range(101):
            progress("relearning", done, 100)
        for done in range(1, 4):
            progress("segments", done, 3)
        progress("segments", 3, 3)  # the end is not reported twice
    lines = stream.getvalue().splitlines()
    assert_plain(stream.getvalue())
    relearning = [line for line in lines if line.startswith("relearning")]
    assert relearning == [f"relearning: {k}/100 keyframes" for k in range(10, 101, 10)]
    assert lines[-3:] == [
        "segments: 1/3 keyframes",
        "segments: 2/3 keyframes",
        "segments: 3/3 keyframes",
    ]


def test_percent_ticks_and_quiet() -> None:
    stream = io.StringIO()
    with Progress("%", stream=stream) as progress:
        progress("teleop", 50, 100)
    with Progress("runs", stream=stream) as progress:
        for _ in range(2):
            progress.tick("sampling", 2)
    assert stream.getvalue().splitlines() == [
        "teleop: 50 %",
        "sampling: 1/2 runs",
        "sampling: 2/2 runs",
    ]
    quiet = io.StringIO()
    with Progress(stream=quiet, quiet=True) as progress:  # --json: nothing on a non-terminal
        progress("segments", 1, 1)
    with Progress(stream=quiet, enabled=False) as progress:
        progress("segments", 1, 1)
    assert quiet.getvalue() == ""


def test_a_terminal_gets_bars_that_are_cleared() -> None:
    terminal = FakeTerminal()
    with Progress("trials", stream=terminal, quiet=True) as progress:
        assert progress.mode == "bars"
        progress("Baseline", 1, 2)
        progress("Baseline", 2, 2)
    assert "\r" in terminal.getvalue() and "Baseline" in terminal.getvalue()


# --- commands ------------------------------------------------------------------------------


def test_build_prints_its_table_after_the_progress() -> None:
    code, lines = run_joined(build_args())
    assert code == 0
    progress = progress_lines(lines, "relearning")
    header = next(i for i, line in enumerate(lines) if line.startswith(" kf kind"))
    assert progress and max(progress) < header
    assert lines[max(progress)].endswith(" keyframes")
    assert all(PROGRESS_LINE.match(lines[i]) for i in progress)


def test_build_json_is_alone_on_stdout(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run([*build_args(), "--json"], capsys)
    assert code == 0
    summary = strict_only_json(out)
    assert summary["keyframes"] and "relearning" not in err


def test_build_without_a_config_names_cairo_config(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    experiment = tmp_path / "experiment"
    (experiment / "participant_1").mkdir(parents=True)
    shutil.copy(CAIRO_DEMO, experiment / "participant_1" / "demo.json")
    code, out, err = run(["build", str(experiment / "participant_1")], capsys)
    assert code == 1 and out == ""
    assert "constraint ids 1, 2" in err and "no constraint set was given" in err
    assert "--cairo-config FILE" in err and "--constraints FILE" in err
    config = experiment / "config.json"
    config.write_text("{}")  # found by name; never read, the build stops before
    code, out, err = run(["build", str(experiment / "participant_1" / "demo.json")], capsys)
    assert code == 1 and f"--cairo-config {config}" in err and "--constraints FILE" in err
    empty = tmp_path / "empty.json"
    empty.write_text(
        json.dumps({"schema": "arc-editor/constraints", "version": 1, "constraints": []})
    )
    code, _, err = run(["build", str(experiment), "--constraints", str(empty)], capsys)
    assert code == 1 and f"that {empty} does not define (it defines none)" in err
    assert f"--cairo-config {config}" in err


def _renamed_skill(tmp_path: Path) -> tuple[Path, dict[str, str]]:
    """The tiny skill with human names that differ from the ids."""
    path = save_tiny_skill(tmp_path / "skill.json")
    payload = json.loads(path.read_text())
    names = {}
    for constraint in payload["constraints"]["constraints"]:
        constraint["name"] = names[constraint["id"]] = f"the {constraint['id']} rule"
    path.write_text(json.dumps(payload))
    return path, names


@pytest.fixture
def stand_in_planner(monkeypatch: pytest.MonkeyPatch) -> None:
    """A plan through keyframes 0 → 3 → 12 at once (a real search takes seconds)."""
    from arc_editor.lfd.joint_path import JointPath
    from arc_editor.planning import ipd
    from arc_editor.planning.constrained import PlanResult

    def plan(problem, settings, *, seed, progress=None) -> ipd.IpdResult:
        dof = problem.space.dof
        q = np.zeros((5, dof))
        ids = [frozenset(), frozenset({"upright", "clearance"}), frozenset({"over_receptacle"})]
        for done in range(2):
            progress("intersection points", done, 1)
        segments = []
        for s, shared in enumerate((frozenset(), frozenset({"clearance"}))):
            progress("segments", s, 2)
            holds = np.ones(3, dtype=bool)
            path = JointPath.single_segment(q[:3], holds)
            segments.append(PlanResult(True, "", path, 0.01, 1.0, constraint_ids=shared))
        progress("segments", 2, 2)
        return ipd.IpdResult(
            True,
            "",
            JointPath(q, np.array([0, 0, 0, 1, 1]), np.ones(5, dtype=bool)),
            [q[0], q[2], q[4]],
            ids,
            segments,
            0.05,
            0.02,
            (0, 3, 12),
            ("start", "intersection", "end"),
        )

    monkeypatch.setattr(ipd, "plan_ipd", plan)


@pytest.mark.usefixtures("stand_in_planner")
def test_plan_json_names_the_constraints_of_segments_and_points(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    skill, names = _renamed_skill(tmp_path)
    code, out, err = run(["plan", "--skill", str(skill), "--json"], capsys)
    assert code == 0 and "segments:" not in err
    summary = strict_only_json(out)
    first, second = summary["segments"]
    assert first["constraints"] == [] and first["constraint_names"] == []
    assert second["constraints"] == ["clearance"]
    assert second["constraint_names"] == [names["clearance"]]
    assert [first["keyframes"], second["keyframes"]] == [[0, 3], [3, 12]]
    (point,) = summary["intersection_points"]
    assert point["keyframe"] == 3 and point["constraints"] == ["clearance", "upright"]
    assert point["constraint_names"] == [names["clearance"], names["upright"]]
    assert len(point["q"]) == 7


@pytest.mark.usefixtures("stand_in_planner")
def test_plan_text_lists_segments_by_name_after_the_progress(tmp_path: Path) -> None:
    skill, names = _renamed_skill(tmp_path)
    code, lines = run_joined(["plan", "--skill", str(skill)])
    assert code == 0
    progress = progress_lines(lines, "intersection points") + progress_lines(lines, "segments")
    assert [lines[i] for i in progress] == [
        "intersection points: 1/1",
        "segments: 1/2",
        "segments: 2/2",
    ]
    first_result = next(i for i, line in enumerate(lines) if line.startswith("planned "))
    assert max(progress) < first_result
    segment_lines = [line for line in lines if line.startswith("  segment ")]
    assert "unconstrained" in segment_lines[0]
    assert f"{names['clearance']} (clearance)" in segment_lines[1]


def test_reconstruct_progress_then_results(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    skill = save_tiny_skill(tmp_path / "skill.json")
    code, lines = run_joined(["reconstruct", str(skill), "--trials", "3"])
    assert code == 0
    progress = progress_lines(lines, "reconstructions")
    assert lines[progress[-1]] == "reconstructions: 3/3 trials"
    assert max(progress) < next(i for i, line in enumerate(lines) if line.startswith("seed "))
    code, out, err = run(["reconstruct", str(skill), "--trials", "3", "--json"], capsys)
    assert code == 0 and len(strict_only_json(out)["trials"]) == 3 and "reconstructions" not in err


def test_teleop_progress_is_plain(capsys: pytest.CaptureFixture[str]) -> None:
    tong = Path(__file__).parent.parent / "scenes" / "tong" / "mailbox.json"
    code, lines = run_joined(["teleop", "--scene", "mailbox", "--tong", str(tong)])
    assert code == 0
    progress = progress_lines(lines, "teleop")
    assert lines[progress[-1]] == "teleop: 100 %" and len(progress) <= 11
    assert max(progress) < next(i for i, line in enumerate(lines) if line.startswith("mailbox: "))
    code, out, err = run(["teleop", "--scene", "mailbox", "--tong", str(tong), "--json"], capsys)
    assert strict_only_json(out)["scene"] == "mailbox" and "teleop:" not in err


def test_generate_demos_progress_is_plain(tmp_path: Path) -> None:
    code, lines = run_joined(["generate-demos", "--count", "1", "--out", str(tmp_path)])
    assert code == 0
    assert lines[-2] == "demonstrations: 1/1 demos" and lines[-1].startswith("wrote ")


def test_bench_sampling_json_and_table(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """The glue condition (a scripted teleoperation first) stands in as a second upright cone."""
    from arc_editor.bench import sampling

    monkeypatch.setattr(sampling, "glue_condition", lambda robot: sampling.upright_condition())
    args = [
        "bench",
        "sampling",
        "--count",
        "3",
        "--repeats",
        "1",
        "--fractions",
        "0,1",
        "--no-plot",
    ]
    code, out, err = run([*args, "--json"], capsys)
    assert code == 0 and len(strict_only_json(out)["conditions"]) == 2
    assert "sampling:" not in err
    code, lines = run_joined(args)
    progress = progress_lines(lines, "sampling")
    assert lines[progress[-1]] == "sampling: 4/4 runs"
    assert max(progress) < next(i for i, line in enumerate(lines) if line.startswith("Domain I"))


def test_bench_repair_table_after_progress_and_json_only_with_json(
    capsys: pytest.CaptureFixture[str],
) -> None:
    require_data("cairo_lfd", "cup_pour_repair")
    args = ["bench", "repair", "--trials", "2", "--condition", "Constrained"]
    code, lines = run_joined(args)
    assert code == 0
    progress = progress_lines(lines, "repair")
    assert [lines[i] for i in progress] == ["repair: 1/2 trials", "repair: 2/2 trials"]
    header = next(i for i, line in enumerate(lines) if line.startswith("condition "))
    assert max(progress) < header
    assert not any(line.lstrip().startswith(("{", "oracle: {")) for line in lines)
    assert any(line.startswith("oracle (from 28 good demos): ") for line in lines[header:])
    code, out, err = run([*args, "--json"], capsys)
    report = strict_only_json(out)
    assert report["oracle"]["schema"] == "arc-editor/repair-oracle"
    assert [row["name"] for row in report["conditions"]] == ["Constrained"]
    assert "repair:" not in err


def test_bench_ipd_json_is_alone_on_stdout(capsys: pytest.CaptureFixture[str]) -> None:
    participant = require_data("cairo_2d_sim", "participant_1")
    args = ["bench", "ipd", "--domain", "2", "--trials", "1", "--demos", str(participant)]
    code, out, err = run([*args, "--condition", "biased OO", "--json"], capsys)
    assert code == 0 and strict_only_json(out)["rows"] and "domain 2:" not in err
    code, lines = run_joined([*args, "--condition", "biased OO"])
    progress = progress_lines(lines, "domain 2")
    assert progress and max(progress) < next(
        i for i, line in enumerate(lines) if line.startswith("Domain II")
    )


# --- errors that name the fix --------------------------------------------------------------


def test_missing_data_names_the_environment_variable_and_the_option(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setenv("ARC_EDITOR_DATA", str(tmp_path / "nowhere"))
    for args, option in ((["repair"], "--data DIR"), (["ipd", "--domain", "2"], "--demos DIR")):
        code, out, err = run(["bench", *args], capsys)
        assert code == 1 and out == ""
        assert "set $ARC_EDITOR_DATA" in err and option in err and str(tmp_path) in err
    code, _, err = run(["bench", "repair", "--data", str(tmp_path)], capsys)
    assert code == 1 and "poor/, constrained/ and good/" in err and "config.json" in err


def test_build_of_an_empty_directory_says_what_to_give(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, _, err = run(["build", str(tmp_path)], capsys)
    assert code == 1 and f"no demonstration files in {tmp_path}" in err and "*.json" in err


def test_plan_on_a_scene_without_a_skill_names_skill(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(["plan", "--scene", "mailbox"], capsys)
    assert code == 1 and "give --skill SKILL" in err and "build -o" in err


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


class ControllerReached(KeyboardInterrupt):
    """Raised by the stand-in controller: serve stops there (as on Ctrl-C), nothing served."""


def test_serve_without_a_skill_says_how_to_get_one(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    from arc_editor.ui import controller

    def stop(*args: Any, **kwargs: Any) -> None:
        raise ControllerReached

    monkeypatch.setattr(controller, "EditorController", stop)
    base = ["serve", "--port", str(free_port()), "--workspace", str(tmp_path)]
    code, _, err = run([*base, "--demos", str(CAIRO_DEMO)], capsys)
    assert code == 130
    (note,) = [line for line in err.splitlines() if "no skill is built" in line]
    assert "--constraints FILE" in note and "--skill FILE" in note
    empty = tmp_path / "empty.json"
    empty.write_text(
        json.dumps({"schema": "arc-editor/constraints", "version": 1, "constraints": []})
    )
    code, _, err = run([*base, "--demos", str(CAIRO_DEMO), "--constraints", str(empty)], capsys)
    assert code == 1 and "constraint ids 1, 2" in err and "--constraints FILE" in err
    assert "--cairo-config" not in err  # serve has no such option
