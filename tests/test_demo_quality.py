"""Demonstration quality (thesis §3.3.5.1): GMR mean, DTW warping distance, robot feasibility."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from real_data import require_data

from arc_editor.commands import inspect as inspect_command
from arc_editor.demos import Demonstration, load_demonstration
from arc_editor.demos.quality import (
    demo_feasibility,
    feasibility,
    gmr,
    gmr_mean_trajectory,
    quality_report,
    warping_distances,
)
from arc_editor.paths import PROJECT_ROOT, data_dir
from arc_editor.robot import Sawyer
from arc_editor.scene import Obstacle, Pose, load_scene

BUILTIN = PROJECT_ROOT / "scenes" / "pouring_demos"
REAL = data_dir() / "cairo_lfd" / "ipd_pouring" / "participant_1"


def _arc(noise: float = 0.0, seed: int = 0, n: int = 400) -> Demonstration:
    """A smooth 4 s half circle with a rise, plus white noise of ``noise`` m per axis."""
    t = np.linspace(0.0, 4.0, n)
    u = t / 4.0
    positions = np.c_[0.7 + 0.1 * np.sin(np.pi * u), 0.1 * np.cos(np.pi * u), 0.1 * u]
    positions += np.random.default_rng(seed).normal(0.0, noise, positions.shape)
    return Demonstration(
        times=t,
        q=np.zeros((n, 7)),
        positions=positions,
        quaternions_wxyz=np.tile([1.0, 0.0, 0.0, 0.0], (n, 1)),
        gripper=np.zeros(n),
        applied=[frozenset()] * n,
        metadata={"name": f"arc_{noise}_{seed}"},
    )


def test_gmr_of_identical_demos_is_the_demo() -> None:
    demo = _arc()
    mean = gmr_mean_trajectory([demo, demo, demo], n_points=101)
    u = np.linspace(0.0, 1.0, 101)
    expected = np.c_[0.7 + 0.1 * np.sin(np.pi * u), 0.1 * np.cos(np.pi * u), 0.1 * u]
    assert np.linalg.norm(mean - expected, axis=1).max() <= 1e-3


def test_gmr_of_one_gaussian_is_linear_regression() -> None:
    """One component: E[x | t] = μ_x + Σ_xt / Σ_tt (t − μ_t), and time stretching drops out."""
    mean = np.array([[0.5, 1.0, 2.0]])
    cov = np.array([[[0.04, 0.02, -0.01], [0.02, 0.5, 0.0], [-0.01, 0.0, 0.5]]])
    t = np.array([0.0, 0.5, 1.0])
    expected = np.c_[1.0 + 0.5 * (t - 0.5), 2.0 - 0.25 * (t - 0.5)]
    np.testing.assert_allclose(gmr([1.0], mean, cov, t), expected)


def test_warping_distance_is_zero_to_itself_and_grows_with_noise() -> None:
    clean = _arc()
    reference = gmr_mean_trajectory([clean], n_points=200)
    assert warping_distances([clean], clean.positions)["mean"] < 1e-9  # exactly itself
    assert warping_distances([clean], reference)["mean"] < 0.005
    by_noise = [
        warping_distances([_arc(noise, seed) for seed in range(4)], reference)
        for noise in (0.001, 0.005, 0.02)
    ]
    means = [w["mean"] for w in by_noise]
    assert means == sorted(means) and means[-1] > 5 * means[0]
    assert all(len(w["per_demo"]) == 4 and w["variance"] >= 0 for w in by_noise)


def test_feasibility_flags_each_failing_check(robot: Sawyer) -> None:
    scene = load_scene("pouring")
    demo = load_demonstration(BUILTIN / "scripted_pour_01.json")
    good = demo_feasibility(demo, robot, scene)
    assert good["feasible"] and good["failed"] == []
    assert good["checks"]["velocity"]["max_ratio"] < 1.0

    q = demo.q.copy()
    q[:, 6] += robot.joint_limits.upper[6] + 0.01 - q[:, 6].max()  # same speeds, peak beyond
    beyond = q[:, 6] > robot.joint_limits.upper[6]
    outside = demo_feasibility(dataclasses.replace(demo, q=q), robot, None)
    assert outside["failed"] == ["joint_limits"]
    assert outside["checks"]["joint_limits"] == {
        "ok": False,
        "frames": int(beyond.sum()),
        "first_frame": int(np.argmax(beyond)),
    }
    assert outside["checks"]["collision"] is None  # no scene: not checked

    fast = dataclasses.replace(demo, times=demo.times / 20.0)
    report = demo_feasibility(fast, robot, scene)
    assert report["failed"] == ["velocity"] and report["checks"]["velocity"]["max_ratio"] > 1.0

    block = Obstacle("block", "box", Pose(tuple(demo.positions[20])), (0.1, 0.1, 0.1))
    blocked = dataclasses.replace(scene, obstacles=(*scene.obstacles, block))
    hit = demo_feasibility(demo, robot, blocked)
    assert hit["failed"] == ["collision"] and hit["checks"]["collision"]["first_frame"] <= 20

    summary = feasibility([demo, fast], robot, scene)
    assert summary["percent"] == 50.0 and summary["feasible"] == 1 and summary["total"] == 2


def _cli_json(capsys: pytest.CaptureFixture[str], *argv: str) -> dict:
    parser = inspect_command.add_parser(__import__("argparse").ArgumentParser().add_subparsers())
    code = inspect_command.run(parser.parse_args(list(argv)))
    out = capsys.readouterr().out
    assert code == 0
    return json.loads(out)


def test_cli_quality_on_builtin_demos(capsys: pytest.CaptureFixture[str]) -> None:
    report = _cli_json(capsys, "--quality", "--json", str(BUILTIN))
    assert len(report["demos"]) == 8 and report["scene"] == "pouring"  # from the demos' metadata
    assert report["feasibility"]["percent"] == 100.0
    assert 0.0 < report["warping_distance"]["mean"] < 2.0
    text_parser = inspect_command.add_parser(
        __import__("argparse").ArgumentParser().add_subparsers()
    )
    assert inspect_command.run(text_parser.parse_args(["--quality", str(BUILTIN)])) == 0
    assert "robot-feasible: 8/8 (100.0 %)" in capsys.readouterr().out


def test_quality_report_matches_its_parts(robot: Sawyer) -> None:
    demos = [_arc(0.002, seed) for seed in range(3)]
    report = quality_report(demos, robot, None)
    assert report["feasibility"]["collision_checked"] is False
    assert report["warping_distance"] == warping_distances(demos, gmr_mean_trajectory(demos))


def test_cli_quality_on_real_demos(capsys: pytest.CaptureFixture[str]) -> None:
    require_data(*REAL.relative_to(data_dir()).parts, what="real ipd_pouring data")
    report = _cli_json(capsys, "--quality", "--json", "--scene", "pouring", str(REAL))
    assert len(report["demos"]) == len(list(Path(REAL).glob("*.json.gz")))
    assert report["scene"] == "pouring" and report["feasibility"]["collision_checked"]
    assert report["feasibility"]["percent"] == 100.0  # kinesthetic: feasible by construction
    assert 0.0 < report["warping_distance"]["mean"] < 2.0
