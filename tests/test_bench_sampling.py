"""Domain I benchmark (thesis Fig. 4.12): small real runs, checked against the constraints."""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import numpy as np
import pytest
from real_data import require_data

from arc_editor.bench import plots
from arc_editor.bench import sampling as bench
from arc_editor.cli import main
from arc_editor.errors import ArcEditorError
from arc_editor.lfd.keyframe_model import held_out_log_likelihood
from arc_editor.robot import Sawyer

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def builtin_upright(tmp_path_factory: pytest.TempPathFactory) -> bench.SamplingCondition:
    """The fallback, forced by pointing the data directory at an empty folder."""
    return bench.upright_condition(tmp_path_factory.mktemp("no_data"))


@pytest.fixture(scope="module")
def glue(robot: Sawyer) -> bench.SamplingCondition:
    return bench.glue_condition(robot)


def run_small(robot: Sawyer, condition: bench.SamplingCondition) -> bench.ConditionResult:
    return bench.run_condition(robot, condition, count=20, repeats=1, fractions=(0.0, 1.0))


def check_curve(robot: Sawyer, result: bench.ConditionResult) -> None:
    """Every configuration satisfies every constraint (their own tests); bias saves projection."""
    for row in result.fractions:
        assert row.found == (20,)
        for configurations in row.configurations:
            assert configurations.shape == (20, 7)
            assert robot.joint_limits.contains(configurations).all()
            positions, quaternions = robot.fk_pose(configurations)
            for constraint in result.condition.constraints:
                assert constraint.test(positions, quaternions).all(), constraint.id
    uniform, biased = result.fractions
    assert (uniform.fraction, biased.fraction) == (0.0, 1.0)
    assert biased.iterations[0] < uniform.iterations[0]


def test_builtin_fallback_upright(robot: Sawyer, builtin_upright: bench.SamplingCondition) -> None:
    assert not builtin_upright.real_data
    assert builtin_upright.source.startswith("FALLBACK")
    assert [c.id for c in builtin_upright.constraints] == ["upright"]
    assert len(builtin_upright.groups) > 1 and len(builtin_upright.points) > 100
    check_curve(robot, run_small(robot, builtin_upright))


def test_real_upright_from_ipd_pouring(robot: Sawyer) -> None:
    require_data(*bench.IPD_POURING.parts)
    condition = bench.upright_condition()
    assert condition.real_data and "real data" in condition.source
    (cone,) = condition.constraints
    assert (cone.id, cone.template, cone.max_angle_deg) == ("1", "orientation", 15.0)
    assert len(condition.groups) == 9  # 3 participants × 3 demonstrations
    check_curve(robot, run_small(robot, condition))


def test_glue_is_stricter_and_biasing_helps(robot: Sawyer, glue: bench.SamplingCondition) -> None:
    assert [c.id for c in glue.constraints] == ["vertical", "on_board_min", "on_board_max"]
    assert glue.constraints[0].max_angle_deg == 5.0  # type: ignore[attr-defined]
    low, high = glue.constraints[1].reference_height, glue.constraints[2].reference_height  # type: ignore[attr-defined]
    assert high - low == pytest.approx(2 * bench.GLUE_HEIGHT_TOLERANCE)
    # the KDE's demonstration frames themselves satisfy every glue constraint
    positions, quaternions = robot.fk_pose(glue.points)
    assert all(c.test(positions, quaternions).all() for c in glue.constraints)
    assert len(glue.points) > 100
    check_curve(robot, run_small(robot, glue))


def test_default_bandwidth_is_a_fair_fit(glue: bench.SamplingCondition) -> None:
    """Held out, the default beats a replaying (0.02) and an over-smoothed (0.3) bandwidth."""
    default = held_out_log_likelihood(glue.groups, bench.DEFAULT_BANDWIDTH)
    assert default > held_out_log_likelihood(glue.groups, 0.02)
    assert default > held_out_log_likelihood(glue.groups, 0.3)


def test_deterministic_given_seed(robot: Sawyer, builtin_upright: bench.SamplingCondition) -> None:
    runs = [
        bench.run_condition(
            robot, builtin_upright, count=5, repeats=2, fractions=(0.5,), seed=seed
        ).fractions[0]
        for seed in (3, 3, 4)
    ]
    for a, b in zip(runs[0].configurations, runs[1].configurations, strict=True):
        np.testing.assert_array_equal(a, b)
    assert not np.array_equal(runs[0].configurations[0], runs[2].configurations[0])


def test_plot_is_a_png(
    robot: Sawyer, builtin_upright: bench.SamplingCondition, tmp_path: Path
) -> None:
    from matplotlib.image import imread

    result = bench.run_condition(
        robot, builtin_upright, count=3, repeats=2, fractions=(0.0, 0.5, 1.0)
    )
    path = plots.plot_sampling_curve([result, result], tmp_path / "sub" / "curve.png")
    assert path.read_bytes()[:8] == PNG_SIGNATURE
    height, width, _ = imread(path).shape
    assert width > height > 100


def test_cli_json_has_both_conditions(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    args = ["bench", "sampling", "--count", "10", "--repeats", "1", "--fractions", "0,1"]
    plot = tmp_path / "curve.png"
    assert main([*args, "--json", "--plot", str(plot)]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["plot"] == str(plot) and plot.read_bytes()[:8] == PNG_SIGNATURE
    assert [c["name"] for c in payload["conditions"]] == ["upright", "glue"]
    for condition in payload["conditions"]:
        assert [f["fraction"] for f in condition["fractions"]] == [0.0, 1.0]
        assert all(f["complete"] and f["found"] == [10] for f in condition["fractions"])
        assert condition["kde_bandwidth"] == bench.DEFAULT_BANDWIDTH
        assert condition["fractions"][0]["speedup_vs_uniform"] == 1.0


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (
            ["--fractions", "0,1.5"],
            "argument --fractions: expected comma-separated numbers in [0, 1]",
        ),
        (["--fractions", "-0.2"], "numbers in [0, 1] (got '-0.2'"),
        (["--fractions", "0,half"], "comma-separated numbers"),
        (["--count", "0"], "argument --count: expected an integer ≥ 1"),
        (["--repeats", "0"], "argument --repeats: expected an integer ≥ 1"),
    ],
)
def test_cli_rejects_bad_arguments(
    extra: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    """Bad numbers stop at parsing (usage, exit 2), before any robot or data is loaded."""
    with pytest.raises(SystemExit) as stop:
        main(["bench", "sampling", *extra, "--json"])
    assert stop.value.code == 2
    captured = capsys.readouterr()
    assert message in captured.err and captured.out == ""


def test_bad_fraction_is_an_arc_editor_error() -> None:
    with pytest.raises(ArcEditorError, match=r"in \[0, 1\]"):
        bench.check_arguments(10, 1, [0.0, 2.0], 0.15)
    with pytest.raises(ArcEditorError, match="bandwidth"):
        bench.check_arguments(10, 1, [0.0], 0.0)


def test_without_matplotlib_the_plot_stops_first_and_names_the_extra(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """matplotlib is the optional ``plots`` extra: a plot asked for without it stops before any
    run, naming what to install; ``--no-plot`` does not need it."""
    for module in ("matplotlib", "matplotlib.figure", "matplotlib.backends.backend_agg"):
        monkeypatch.setitem(sys.modules, module, None)
    with pytest.raises(ArcEditorError, match=re.escape('pip install "arc-editor[plots]"')):
        plots.require_matplotlib()
    monkeypatch.setattr(bench, "upright_condition", lambda data: pytest.fail("ran without plots"))
    assert main(["bench", "sampling", "--count", "1", "--repeats", "1"]) == 1
    assert 'pip install "arc-editor[plots]"' in capsys.readouterr().err
