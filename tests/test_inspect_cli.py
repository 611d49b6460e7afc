"""``arc-editor inspect``: tables and JSON, bad files reported on stderr, exit status."""

from __future__ import annotations

import argparse
import importlib.util
import json
from collections.abc import Sequence
from pathlib import Path

import pytest
from real_data import require_data

from arc_editor.commands import inspect as inspect_command

FIXTURES = Path(__file__).parent / "data" / "demos"
REPORT_FIELDS = {
    "file",
    "name",
    "format",
    "frames",
    "duration_s",
    "rate_hz",
    "time_offset",
    "constraint_sets",
    "repeated_frame_fraction",
    "gripper_min",
    "gripper_max",
    "fk_consistency",
}


def _all_commands_present() -> bool:
    from arc_editor.cli import COMMANDS

    return all(importlib.util.find_spec(f"arc_editor.commands.{name}") for name in COMMANDS)


def run_cli(argv: Sequence[str]) -> int:
    """Through ``arc_editor.cli.main`` once every command module exists, else the module alone."""
    if _all_commands_present():
        from arc_editor.cli import main

        return main(list(argv))
    parser = argparse.ArgumentParser(prog="arc-editor")
    subparsers = parser.add_subparsers(dest="command")
    inspect_command.add_parser(subparsers).set_defaults(_run=inspect_command.run)
    args = parser.parse_args(list(argv))
    return int(args._run(args))


def real_files() -> list[Path]:
    return [
        require_data(
            "cairo_lfd", "cup_pour_repair", "constrained", "constrained_demonstration.json.gz"
        ),
        require_data(
            "cairo_lfd",
            "ipd_pouring",
            "participant_2",
            "raw_demo_0e8721d2-9e28-4bc3-855e-e42231fb307c.json.gz",
        ),
    ]


@pytest.fixture
def broken_file(tmp_path: Path) -> Path:
    path = tmp_path / "broken.json"
    frames = json.loads((FIXTURES / "cairo_joints.json").read_text())
    frames[3]["robot"]["joints"] = frames[3]["robot"]["joints"][:6]
    path.write_text(json.dumps(frames))
    return path


def test_two_real_files_and_a_broken_one(
    broken_file: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    first, second = real_files()
    assert run_cli(["inspect", str(first), str(broken_file), str(second)]) == 1
    out, err = capsys.readouterr()
    assert "constrained_demonstration" in out and "raw_demo_0e8721d2" in out
    assert out.index("constrained_demonstration") < out.index("raw_demo_0e8721d2")
    assert "FK position" in out and "{1, 2} × 298" in out
    assert str(broken_file) in err and "frames[3].robot.joints" in err
    assert "broken" not in out


def test_json_output(broken_file: Path, capsys: pytest.CaptureFixture[str]) -> None:
    first, second = real_files()
    assert run_cli(["inspect", "--json", str(first), str(second), str(broken_file)]) == 1
    out, err = capsys.readouterr()
    reports = json.loads(out)
    assert [r["name"] for r in reports] == [
        "constrained_demonstration",
        "raw_demo_0e8721d2-9e28-4bc3-855e-e42231fb307c",
    ]
    for report in reports:
        assert report.keys() >= REPORT_FIELDS
        assert report["format"] == "cairo-lfd"
        assert report["fk_consistency"]["position_median_mm"] < 5.0
        assert set(report["fk_consistency"]) == {
            "position_median_mm",
            "position_p95_mm",
            "position_max_mm",
            "orientation_median_deg",
            "orientation_max_deg",
        }
    constrained = reports[0]
    assert constrained["frames"] == 1444
    assert constrained["rate_hz"] == pytest.approx(45.0, rel=0.01)
    assert constrained["constraint_sets"] == [
        {"ids": [], "frames": 792},
        {"ids": ["2"], "frames": 354},
        {"ids": ["1", "2"], "frames": 298},
    ]
    assert reports[1]["rate_hz"] == pytest.approx(20.0, rel=0.01)
    assert "broken.json" in err


def test_fixtures_only_exit_zero(capsys: pytest.CaptureFixture[str]) -> None:
    files = [
        FIXTURES / "cairo_joints.json",
        FIXTURES / "cairo_joint_angle.json.gz",
        FIXTURES / "arc_no_pose.json",
    ]
    assert run_cli(["inspect", "--json", *map(str, files)]) == 0
    out, err = capsys.readouterr()
    assert [r["name"] for r in json.loads(out)] == [
        "cairo_joints",
        "cairo_joint_angle",
        "hand_written",
    ]
    assert err == ""  # no progress bar when stderr is not a terminal


def test_directory_expands_naturally(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    source = (FIXTURES / "cairo_joints.json").read_text()
    for index in (10, 9, 1):
        (tmp_path / f"raw_demonstration{index}.json").write_text(source)
    (tmp_path / "config.json").write_text("{}")
    assert run_cli(["inspect", "--json", str(tmp_path)]) == 0
    names = [r["name"] for r in json.loads(capsys.readouterr().out)]
    assert names == ["raw_demonstration1", "raw_demonstration9", "raw_demonstration10"]


def test_only_bad_files(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    missing = tmp_path / "missing.json"
    assert run_cli(["inspect", str(missing), str(tmp_path)]) == 1
    out, err = capsys.readouterr()
    assert out == ""
    assert str(missing) in err and "no *.json" in err


def test_help_states_the_exit_status(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        run_cli(["inspect", "--help"])
    assert "1 if any file failed" in capsys.readouterr().out


def test_progress_bar_on_a_terminal(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import sys

    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    files = [str(FIXTURES / "cairo_joints.json")] * inspect_command.PROGRESS_MIN_FILES
    assert run_cli(["inspect", "--json", *files]) == 0
    out, err = capsys.readouterr()
    assert len(json.loads(out)) == len(files)
    assert "loading" in err and f"/{len(files)}" in err
