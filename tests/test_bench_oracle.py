"""The repair task oracle: derived from good demos only; good pass, poor spill, on real data."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from real_data import require_data

from arc_editor.bench.oracle import (
    DEFAULT_SPILL_ANGLE_DEG,
    GOAL_MARGIN_M,
    POUR_MARGIN_M,
    RepairOracle,
    oracle_from_good_demos,
    tilt_angles,
)
from arc_editor.demos import Demonstration, find_demo_files, load_demonstration
from arc_editor.paths import data_dir

CUP_POUR = data_dir() / "cairo_lfd" / "cup_pour_repair"
IPD_POURING = data_dir() / "cairo_lfd" / "ipd_pouring"

# tool x is the cup axis; rotating the tool -90° about y turns it to world +z (upright)
UPRIGHT_Q = np.array([math.cos(-math.pi / 4), 0.0, math.sin(-math.pi / 4), 0.0])


def quat_about(axis: tuple[float, float, float], angle: float) -> np.ndarray:
    a = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    return np.concatenate([[math.cos(angle / 2)], math.sin(angle / 2) * a])


def qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    w1, v1, w2, v2 = a[0], a[1:], b[0], b[1:]
    return np.concatenate([[w1 * w2 - v1 @ v2], w1 * v2 + w2 * v1 + np.cross(v1, v2)])


def tilted(angle_deg: float) -> np.ndarray:
    """Upright, then tipped by ``angle_deg`` about world x (the cup axis leaves +z)."""
    return qmul(quat_about((1, 0, 0), math.radians(angle_deg)), UPRIGHT_Q)


def make_demo(positions: np.ndarray, quats: np.ndarray, name: str = "synthetic") -> Demonstration:
    n = len(positions)
    return Demonstration(
        times=np.arange(n) * 0.02,
        q=np.zeros((n, 7)),
        positions=np.asarray(positions, dtype=float),
        quaternions_wxyz=np.asarray(quats, dtype=float),
        gripper=np.zeros(n),
        applied=[frozenset()] * n,
        metadata={"name": name},
    )


START = np.array([0.5, 0.3, 0.2])
TARGET = np.array([0.8, -0.3, 0.0])


def pour_demo(seed: int, pour_deg: float | None = 120.0, n: int = 200) -> Demonstration:
    """Carry upright (a few degrees of wobble) from START to TARGET, then tip over the target."""
    rng = np.random.default_rng(seed)
    s = np.linspace(0.0, 1.0, n)[:, None]
    positions = START + np.minimum(s / 0.7, 1.0) * (TARGET - START)
    positions = positions + rng.normal(0.0, 0.003, positions.shape)
    wobble = rng.uniform(-4.0, 4.0, n)
    tip = np.zeros(n) if pour_deg is None else np.clip((s[:, 0] - 0.75) / 0.2, 0, 1) * pour_deg
    twist = rng.uniform(-0.3, 0.3)  # free rotation about the cup axis: varies between demos
    quats = np.stack(
        [
            qmul(quat_about((0, 0, 1), twist), tilted(w + t))
            for w, t in zip(wobble, tip, strict=True)
        ]
    )
    return make_demo(positions, quats, f"synthetic{seed}")


def load_dir(directory: Path, *, recursive: bool = False) -> list[Demonstration]:
    require_data(*directory.relative_to(data_dir()).parts)
    return [load_demonstration(p) for p in find_demo_files(directory, recursive=recursive)]


@pytest.fixture(scope="module")
def cup_pour() -> dict[str, list[Demonstration]]:
    return {kind: load_dir(CUP_POUR / kind) for kind in ("good", "poor", "constrained")}


@pytest.fixture(scope="module")
def cup_oracle(cup_pour: dict[str, list[Demonstration]]) -> RepairOracle:
    return oracle_from_good_demos(cup_pour["good"])


# --------------------------------------------------------------------------- the tilt


def test_tilt_is_the_absolute_angle_from_upright_even_near_180() -> None:
    angles = np.array([0.0, 1e-4, 30.0, -30.0, 90.0, 179.999])
    quats = np.stack([tilted(a) for a in angles])
    got = np.degrees(tilt_angles(quats, [1, 0, 0], [0, 0, 1]))
    np.testing.assert_allclose(got, np.abs(angles), atol=1e-7)


# --------------------------------------------------------------------------- synthetic tasks


def test_synthetic_pour_finds_the_target_and_the_goal() -> None:
    oracle = oracle_from_good_demos([pour_demo(seed) for seed in range(5)])
    assert oracle.tool_axis_name == "x"
    assert np.degrees(np.arccos(oracle.upright_axis @ [0, 0, 1])) < 1.0
    assert oracle.pour_center is not None
    np.testing.assert_allclose(oracle.pour_center, TARGET[:2], atol=0.005)
    assert POUR_MARGIN_M < oracle.pour_radius < POUR_MARGIN_M + 0.02
    np.testing.assert_allclose(oracle.goal, TARGET, atol=0.005)
    assert GOAL_MARGIN_M < oracle.goal_tolerance < GOAL_MARGIN_M + 0.02
    good = oracle.judge_demo(pour_demo(99))
    assert good.success and good.reason == ""
    assert good.max_tilt_deg_outside < 10.0


def test_a_tip_far_from_the_target_is_a_spill_at_its_first_step() -> None:
    oracle = oracle_from_good_demos([pour_demo(seed) for seed in range(5)])
    demo = pour_demo(7)
    quats = demo.quaternions_wxyz.copy()
    quats[40:60] = tilted(70.0)  # tipped while still on the way, ~0.4 m from the target
    verdict = oracle.judge(demo.positions, quats)
    assert not verdict.success
    assert verdict.reason.startswith("spilled: tilt 70.0° at step 40 (")
    assert "m from the pour target" in verdict.reason
    assert verdict.max_tilt_deg_outside == pytest.approx(70.0, abs=0.5)
    # just below the spill angle is still fine
    quats[40:60] = tilted(DEFAULT_SPILL_ANGLE_DEG - 1.0)
    assert oracle.judge(demo.positions, quats).success


def test_an_end_far_from_the_goal_fails_and_both_failures_are_reported() -> None:
    oracle = oracle_from_good_demos([pour_demo(seed) for seed in range(5)])
    demo = pour_demo(8, pour_deg=None)  # never pours: fine for the spill check
    positions = demo.positions.copy()
    positions[-1] = oracle.goal + np.array([0.0, 0.0, oracle.goal_tolerance + 0.05])
    verdict = oracle.judge(positions, demo.quaternions_wxyz)
    assert not verdict.success
    assert verdict.reason.startswith(f"ends {oracle.goal_tolerance + 0.05:.2f} m from the goal")
    assert verdict.end_error_m == pytest.approx(oracle.goal_tolerance + 0.05)
    quats = demo.quaternions_wxyz.copy()
    quats[10] = tilted(90.0)
    both = oracle.judge(positions, quats)
    assert both.reason.startswith("spilled: tilt 90.0° at step 10") and "; ends " in both.reason


def test_a_task_without_pouring_has_no_pour_region_and_still_judges() -> None:
    oracle = oracle_from_good_demos([pour_demo(seed, pour_deg=None) for seed in range(4)])
    assert oracle.pour_center is None
    assert oracle.tool_axis_name == "x"
    np.testing.assert_allclose(oracle.goal, TARGET, atol=0.005)
    assert oracle.judge_demo(pour_demo(11, pour_deg=None)).success
    # tipping over the old target is now a spill too: there is no pour region anywhere
    verdict = oracle.judge_demo(pour_demo(12, pour_deg=120.0))
    assert not verdict.success and verdict.reason.startswith("spilled: tilt ")
    assert "pour target" not in verdict.reason
    assert verdict.max_tilt_deg_outside > 100.0


def test_the_cup_axis_is_the_one_nearest_vertical_not_merely_the_steadiest() -> None:
    """Wobble about tool y only: y has zero spread but is horizontal; the cup is tool x."""
    rng = np.random.default_rng(0)
    n = 100
    quats = np.stack([qmul(UPRIGHT_Q, quat_about((0, 1, 0), a)) for a in rng.normal(0, 0.03, n)])
    positions = np.linspace(START, TARGET, n)
    oracle = oracle_from_good_demos([make_demo(positions, quats)])
    scores = oracle.evidence["axis_scores"]
    assert scores["y"]["spread_deg"] < scores["x"]["spread_deg"]
    assert oracle.tool_axis_name == "x"
    forced = oracle_from_good_demos([make_demo(positions, quats)], tool_axis="z")
    assert forced.tool_axis_name == "z"
    with pytest.raises(ValueError, match="tool_axis"):
        oracle_from_good_demos([make_demo(positions, quats)], tool_axis="w")
    with pytest.raises(ValueError, match="at least one"):
        oracle_from_good_demos([])


def test_json_round_trip_gives_the_same_oracle_and_verdicts() -> None:
    for pour in (120.0, None):
        oracle = oracle_from_good_demos([pour_demo(s, pour_deg=pour) for s in range(3)])
        payload = json.loads(json.dumps(oracle.to_json()))
        again = RepairOracle.from_json(payload)
        assert again.to_json() == oracle.to_json()
        probe = pour_demo(5)
        assert again.judge_demo(probe) == oracle.judge_demo(probe)
    with pytest.raises(ValueError, match="schema"):
        RepairOracle.from_json({"schema": "something else"})


# --------------------------------------------------------------------------- the real data


def test_cup_pour_oracle_numbers(cup_oracle: RepairOracle) -> None:
    assert cup_oracle.tool_axis_name == "x"
    assert np.degrees(np.arccos(cup_oracle.upright_axis[2])) < 5.0
    assert cup_oracle.spill_angle_deg == DEFAULT_SPILL_ANGLE_DEG
    assert cup_oracle.pour_center is not None
    np.testing.assert_allclose(cup_oracle.pour_center, [0.878, -0.318], atol=0.01)
    assert 0.06 < cup_oracle.pour_radius < 0.1
    np.testing.assert_allclose(cup_oracle.goal, [0.878, -0.319, -0.087], atol=0.01)
    assert 0.06 < cup_oracle.goal_tolerance < 0.1


def test_every_good_cup_pour_demo_passes(
    cup_pour: dict[str, list[Demonstration]], cup_oracle: RepairOracle
) -> None:
    assert len(cup_pour["good"]) == 28
    for demo in cup_pour["good"]:
        verdict = cup_oracle.judge_demo(demo)
        assert verdict.success, (demo.name, verdict.reason)
        assert verdict.max_tilt_deg_outside < 20.0


def test_every_poor_cup_pour_demo_spills_far_from_the_plate(
    cup_pour: dict[str, list[Demonstration]], cup_oracle: RepairOracle
) -> None:
    assert len(cup_pour["poor"]) == 3
    for demo in cup_pour["poor"]:
        verdict = cup_oracle.judge_demo(demo)
        assert not verdict.success
        assert verdict.reason.startswith("spilled: "), (demo.name, verdict.reason)
        assert verdict.max_tilt_deg_outside > 90.0
        distance = float(verdict.reason.split("(")[1].split(" m from")[0])
        assert distance > 0.5, (demo.name, verdict.reason)


def test_the_constrained_repair_demo_passes(
    cup_pour: dict[str, list[Demonstration]], cup_oracle: RepairOracle
) -> None:
    (demo,) = cup_pour["constrained"]
    verdict = cup_oracle.judge_demo(demo)
    assert verdict.success, verdict.reason
    assert verdict.max_tilt_deg_outside < 20.0


def test_the_oracle_ignores_constraint_labels(cup_pour: dict[str, list[Demonstration]]) -> None:
    """Stripping every annotation changes nothing: the oracle reads poses only."""
    (demo,) = cup_pour["constrained"]
    stripped = make_demo(demo.positions, demo.quaternions_wxyz)
    with_labels = oracle_from_good_demos([*cup_pour["good"][:5], demo])
    without = oracle_from_good_demos([*cup_pour["good"][:5], stripped])
    assert with_labels.to_json() == without.to_json()


def test_ipd_pouring_all_nine_demos_as_good() -> None:
    demos = load_dir(IPD_POURING, recursive=True)
    assert len(demos) == 9
    oracle = oracle_from_good_demos(demos)
    assert oracle.tool_axis_name == "x"
    assert oracle.pour_center is not None
    # the lab's over-under constraint is centred at (0.678, -0.336) with 0.075 m
    assert np.linalg.norm(oracle.pour_center - [0.678, -0.336]) < 0.075
    for demo in demos:
        verdict = oracle.judge_demo(demo)
        assert verdict.success, (demo.name, verdict.reason)
