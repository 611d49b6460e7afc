"""Teleoperation rates and time steps: 0, negative, NaN and inf are named errors, not a
ZeroDivisionError, a busy loop or a NaN slipping past ``rate <= 0``; a tong path too long for its
loop rate stops before its step buffers are allocated."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from arc_editor.cli import main
from arc_editor.constraints import ConstraintSet
from arc_editor.errors import ArcEditorError, ParameterError
from arc_editor.teleop.headless import run_tong_path
from arc_editor.teleop.loop import TeleopLoop
from arc_editor.teleop.rates import MAX_RATE_HZ, check_rate, check_time_step
from arc_editor.teleop.recorder import Recorder
from arc_editor.teleop.solver import TeleopSolver
from arc_editor.teleop.tong_path import TongPath, TongPathError, tong_path_file

BAD_RATES = [0, 0.0, -200.0, math.nan, math.inf, -math.inf, True, "200", None, 2 * MAX_RATE_HZ]


def _path(duration: float = 1.0) -> TongPath:
    return TongPath(
        scene="mailbox",
        rate_hz=2.0,
        time=np.array([0.0, duration]),
        position=np.array([[0.6, 0.0, 0.3], [0.6, 0.0, 0.3]]),
        quaternion_wxyz=np.array([[1.0, 0.0, 0.0, 0.0]] * 2),
        gripper_open=np.array([True, True]),
        toggles=[(), ()],
    )


@pytest.mark.parametrize("rate", BAD_RATES)
def test_bad_rate_is_a_parameter_error(rate: Any) -> None:
    with pytest.raises(ParameterError, match=r"record_hz must be a finite rate in \(0, 10000\]"):
        check_rate(rate, "record_hz")


def test_parameter_error_is_also_a_value_error() -> None:
    """Callers that caught the old ``ValueError`` keep working; the CLI catches it by name."""
    assert issubclass(ParameterError, ArcEditorError) and issubclass(ParameterError, ValueError)
    assert check_rate(200) == 200.0 and type(check_rate(np.int64(50))) is float
    assert check_rate(MAX_RATE_HZ) == MAX_RATE_HZ
    assert check_time_step(1 / 200) == 0.005


@pytest.mark.parametrize("rate", [0.0, -1.0, math.nan, math.inf])
def test_loop_recorder_and_solver_refuse_bad_rates(rate: float) -> None:
    with pytest.raises(ParameterError, match="rate_hz"):
        TeleopLoop(object(), rate_hz=rate)  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="rate_hz"):
        Recorder(rate_hz=rate)
    with pytest.raises(ParameterError, match="dt must be a finite time step"):
        TeleopSolver(object(), dt=rate)  # type: ignore[arg-type]  # checked before it is used


@pytest.mark.parametrize(("keyword", "name"), [("rate_hz", "rate_hz"), ("record_hz", "record_hz")])
@pytest.mark.parametrize("rate", [0.0, math.nan, math.inf])
def test_headless_run_refuses_bad_rates_before_stepping(
    keyword: str, name: str, rate: float
) -> None:
    """No solver is needed: the check comes before the first IK step."""
    with pytest.raises(ParameterError, match=name):
        run_tong_path(None, _path(), ConstraintSet(), **{keyword: rate})  # type: ignore[arg-type]


def test_headless_run_refuses_a_path_too_long_for_the_rate() -> None:
    with pytest.raises(TongPathError, match="more than the limit of 10,000,000"):
        run_tong_path(None, _path(3000.0), ConstraintSet(), rate_hz=MAX_RATE_HZ)  # type: ignore[arg-type]


def _write_scaled(tmp_path: Path, factor: float) -> Path:
    payload = json.loads(tong_path_file("mailbox").read_text())
    payload["frames"]["time"] = [t * factor for t in payload["frames"]["time"]]
    file = tmp_path / "scaled.json"
    file.write_text(json.dumps(payload))
    return file


def _teleop(file: Path, *extra: str) -> list[str]:
    return ["teleop", "--scene", "mailbox", "--tong", str(file), "--json", *extra]


def test_teleop_command_names_a_path_in_nanoseconds(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Times ×10⁹ used to make the loop allocate 2.9 TiB."""
    file = _write_scaled(tmp_path, 1e9)
    assert main(_teleop(file)) == 1
    captured = capsys.readouterr()
    assert captured.out == ""
    assert f"arc-editor: error: {file}: frames.time: at most 3600 s" in captured.err


def test_teleop_command_names_a_path_too_long_for_its_rate(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    file = _write_scaled(tmp_path, 200.0)  # 14.5 s → 48 min: allowed, but not at 10 kHz
    assert main(_teleop(file, "--rate", "10000")) == 1
    err = capsys.readouterr().err
    assert f"{file}: frames.time: a path the loop can follow" in err
    assert "10,000,000" in err and "Traceback" not in err


def test_teleop_rate_above_the_limit_is_an_argparse_error(
    capsys: pytest.CaptureFixture[str],
) -> None:
    with pytest.raises(SystemExit) as stop:
        main(_teleop(tong_path_file("mailbox"), "--rate", "1e6"))
    assert stop.value.code == 2
    assert "argument --rate: expected a finite number in (0, 10000] Hz" in capsys.readouterr().err
