"""Bad numbers on the command line stop at parsing: argparse's usage line, the option named, exit 2.

None of these cases may reach a command (a traceback in a server thread, a hang, a huge
allocation): they are rejected before any robot, scene or data file is loaded, so they are fast.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pytest
from skill_fixtures import save_tiny_skill

from arc_editor.cli import build_parser, main
from arc_editor.commands import _argtypes

TELEOP = ["teleop", "--scene", "mailbox", "--tong", "t.json"]

BAD_ARGUMENTS = [
    (["serve", "--port", "70000"], "--port", "from 1 to 65535"),
    (["serve", "--port", "0"], "--port", "from 1 to 65535"),
    (["serve", "--port", "80.5"], "--port", "an integer"),
    (["serve", "--seed", "-1"], "--seed", "≥ 0"),
    (["build", "demo.json", "--seed", "-1"], "--seed", "≥ 0"),
    (["plan", "--seed", "-1"], "--seed", "≥ 0"),
    (["reconstruct", "skill.json", "--seed", "-1"], "--seed", "≥ 0"),
    (["generate-demos", "--seed", "-1"], "--seed", "≥ 0"),
    (["bench", "ipd", "--domain", "2", "--seed", "-1"], "--seed", "≥ 0"),
    (["bench", "sampling", "--seed", "-1"], "--seed", "≥ 0"),
    ([*TELEOP, "--rate", "0"], "--rate", "in (0, 10000] Hz"),
    ([*TELEOP, "--rate", "-5"], "--rate", "in (0, 10000] Hz"),
    ([*TELEOP, "--rate", "nan"], "--rate", "in (0, 10000] Hz"),
    ([*TELEOP, "--rate", "inf"], "--rate", "in (0, 10000] Hz"),
    (["reconstruct", "skill.json", "--trials", "0"], "--trials", "≥ 1"),
    (["bench", "repair", "--trials", "0"], "--trials", "≥ 1"),
    (["bench", "ipd", "--domain", "3", "--trials", "-2"], "--trials", "≥ 1"),
    (["bench", "ipd", "--domain", "2", "--segment-time", "0"], "--segment-time", "> 0"),
    (["bench", "sampling", "--count", "0"], "--count", "≥ 1"),
    (["bench", "sampling", "--repeats", "0"], "--repeats", "≥ 1"),
    (["bench", "sampling", "--bandwidth", "nan"], "--bandwidth", "> 0"),
    (["bench", "sampling", "--fractions", "0,1.5"], "--fractions", "[0, 1]"),
    (["bench", "sampling", "--fractions", "0,nan"], "--fractions", "[0, 1]"),
    (["bench", "sampling", "--fractions", ""], "--fractions", "got none"),
    (["generate-demos", "--count", "0"], "--count", "≥ 1"),
    (["plan", "--segment-time", "-1"], "--segment-time", "> 0"),
    (["plan", "--segment-time", "inf"], "--segment-time", "finite"),
    (["plan", "--bandwidth", "0"], "--bandwidth", "> 0"),
    (["build", "demo.json", "--bandwidth", "0"], "--bandwidth", "from 1e-06 to 10 rad"),
    (["build", "demo.json", "--window", "0"], "--window", "from 1 to"),
    (["build", "demo.json", "--interval", "-3"], "--interval", "from 1 to"),
    (["build", "demo.json", "--samples", "1000000000000"], "--samples", "from 1 to 100000"),
    (["build", "demo.json", "--reference", "-1"], "--reference", "demonstration index ≥ 0"),
    (["bench", "repair", "--samples", "0"], "--samples", "from 1 to"),
    (["snapshot", "--out", "x.json", "--demo", "0"], "--demo", "≥ 1"),
    (["snapshot", "--out", "x.json", "--frame", "-1"], "--frame", "≥ 0"),
    (["snapshot", "--out", "x.json", "--keyframe", "-1"], "--keyframe", "≥ 0"),
    (["snapshot", "--out", "x.json", "--decimals", "400"], "--decimals", "from 0 to 15"),
]


@pytest.mark.parametrize(("argv", "option", "words"), BAD_ARGUMENTS)
def test_bad_number_is_an_argparse_error_naming_the_option(
    argv: list[str], option: str, words: str, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit) as stop:
        main(argv)
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert f"argument {option}: expected" in err
    assert words in err
    assert "Traceback" not in err


def _numeric_actions(
    parser: argparse.ArgumentParser, prefix: str
) -> list[tuple[str, argparse.Action]]:
    found = []
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                found.extend(_numeric_actions(sub, f"{prefix} {name}"))
        elif action.type in (int, float):
            found.append((prefix, action))
    return found


def test_no_numeric_option_uses_a_bare_int_or_float() -> None:
    """``type=int`` accepts -1 and ``type=float`` accepts nan and inf; only ``choices`` may
    restrict a bare int (``bench ipd --domain 2|3``)."""
    unchecked = [
        f"{command}: {'/'.join(action.option_strings)}"
        for command, action in _numeric_actions(build_parser(), "arc-editor")
        if action.choices is None
    ]
    assert unchecked == []


def test_edge_values_are_accepted() -> None:
    parser = build_parser()
    assert parser.parse_args(["serve", "--port", "1"]).port == 1
    assert parser.parse_args(["serve", "--port", "65535", "--seed", "0"]).port == 65535
    args = parser.parse_args(["teleop", "--scene", "m", "--tong", "t", "--rate", "1e-3"])
    assert args.rate == pytest.approx(1e-3)
    args = parser.parse_args(["bench", "sampling", "--fractions", "0, 0.5,1"])
    assert args.fractions == [0.0, 0.5, 1.0]
    default = parser.parse_args(["bench", "sampling"])  # the string default goes through type
    assert default.fractions[0] == 0.0 and default.fractions[-1] == 1.0
    args = parser.parse_args(["build", "d.json", "--reference", "2"])
    assert args.reference == 2
    assert parser.parse_args(["build", "d.json", "--reference", "shortest"]).reference == "shortest"


@pytest.mark.parametrize(
    ("parse", "text", "words"),
    [
        (_argtypes.port, "65536", "from 1 to 65535"),
        (_argtypes.port, "http", "an integer"),
        (_argtypes.positive_int, "1.0", "an integer"),
        (_argtypes.positive_int, "9" * 5000, "an integer"),  # past the interpreter's digit limit
        (_argtypes.non_negative_int, "-1", "≥ 0"),
        (_argtypes.positive_float, "0", "> 0"),
        (_argtypes.positive_float, "-inf", "> 0"),
        (_argtypes.finite_float, "nan", "finite"),
        (_argtypes.finite_float, "1e999", "finite"),
        (_argtypes.fraction, "1.0001", "from 0 to 1"),
        (_argtypes.fraction_list, "0,,1", "[0, 1]"),
    ],
)
def test_argument_types_say_what_they_expect(parse, text: str, words: str) -> None:
    with pytest.raises(argparse.ArgumentTypeError, match="expected") as info:
        parse(text)
    assert words in str(info.value)


def test_bad_learning_parameter_in_a_skill_file_names_file_and_field(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """``interpolation_step`` 1e-300 would ask ``reconstruct`` for ~10³⁰⁰ path steps."""
    path = save_tiny_skill(tmp_path / "skill.json")
    payload = json.loads(path.read_text())
    payload["parameters"]["interpolation_step"] = 1e-300
    path.write_text(json.dumps(payload))
    assert main(["reconstruct", str(path), "--json"]) == 1
    captured = capsys.readouterr()
    assert captured.out == ""
    assert str(path) in captured.err and "interpolation_step" in captured.err
    assert "from 0.0001 to 1 rad" in captured.err


def test_snapshot_demo_beyond_the_demonstrations_is_named(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """It used to end in an IndexError traceback from the playback."""
    out = tmp_path / "state.json"
    assert main(["snapshot", "--demo", "99", "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert "arc-editor: error: --demo 99: there are" in err and "Traceback" not in err
    assert not out.exists()
