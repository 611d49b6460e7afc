"""Tong path files: format, validation, interpolation and the scripted noisy task paths."""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from arc_editor.constraints import ConstraintSet
from arc_editor.demos.inspect import quaternion_angle
from arc_editor.paths import CONSTRAINTS_DIR
from arc_editor.scene import load_scene
from arc_editor.teleop.rates import MAX_RATE_HZ
from arc_editor.teleop.tong_path import (
    TongPath,
    TongPathError,
    interpolate,
    load_tong_path,
    loop_steps,
    save_tong_path,
    tong_path_file,
    tong_path_from_json,
)
from arc_editor.teleop.tong_script import TASKS, scripted_tong_path


def _compliance(path: TongPath, task: str) -> tuple[float, float]:
    """Share of the assist-on frames that satisfy the task constraint, and the worst residual."""
    spec = TASKS[task]
    constraint = ConstraintSet.load(CONSTRAINTS_DIR / f"{spec.constraints}.json")[
        spec.constraint_id
    ]
    on = path.active(spec.constraint_id)
    assert on.sum() > 50  # the assist is switched on for a real stretch of the task
    ok = constraint.test(path.position[on], path.quaternion_wxyz[on])
    return float(ok.mean()), float(
        constraint.residual(path.position[on], path.quaternion_wxyz[on]).max()
    )


@pytest.mark.parametrize("task", list(TASKS))
def test_shipped_file_loads_and_starts_at_the_scene_start(task: str) -> None:
    path = load_tong_path(tong_path_file(task))
    assert path.scene == TASKS[task].scene
    assert path.metadata["seed"] == 0 and path.metadata["task"] == task
    assert np.all(np.diff(path.time) > 0)
    np.testing.assert_allclose(np.linalg.norm(path.quaternion_wxyz, axis=1), 1.0, atol=1e-9)
    start = load_scene(path.scene).points["start"]
    assert np.linalg.norm(path.position[0] - start.position) < 2e-3
    assert (
        np.degrees(quaternion_angle(path.quaternion_wxyz[0], np.array(start.quaternion_wxyz))) < 1
    )
    assert path.gripper_open.any() and not path.gripper_open.all()  # grasps and lets go
    assert not path.applied()[-1]  # every assist switched on is switched off again
    regenerated = scripted_tong_path(task, seed=0)  # the file is what the script makes
    np.testing.assert_allclose(path.position, regenerated.position, atol=1e-12)
    np.testing.assert_allclose(path.quaternion_wxyz, regenerated.quaternion_wxyz, atol=1e-12)


@pytest.mark.parametrize("task", list(TASKS))
def test_noisy_path_violates_the_task_constraint_clean_path_does_not(task: str) -> None:
    clean, _ = _compliance(scripted_tong_path(task, seed=0, noise=0.0), task)
    assert clean == 1.0
    for seed in range(3):
        compliance, worst = _compliance(scripted_tong_path(task, seed=seed, noise=1.0), task)
        assert compliance < 0.5, (seed, compliance)
        assert worst > (0.01 if task == "stacking" else math.radians(2.0)), (seed, worst)
    noisy = load_tong_path(tong_path_file(task))
    assert _compliance(noisy, task)[0] < 0.5


def test_noise_size_is_human_like() -> None:
    """Tilt 5–15° while posting / gluing; 1–3 cm off centre while stacking (thesis brief)."""
    for task, reference in (("mailbox", (1.0, 0.0, 0.0)), ("glue_tracing", (0.0, 0.0, -1.0))):
        path = scripted_tong_path(task, seed=0)
        on = path.active(TASKS[task].constraint_id)
        constraint = ConstraintSet.load(CONSTRAINTS_DIR / f"{task}.json")[TASKS[task].constraint_id]
        np.testing.assert_allclose(constraint.reference_axis, reference, atol=1e-12)
        cone, _ = constraint.angles(path.position[on], path.quaternion_wxyz[on])
        assert np.degrees(cone).min() >= 5.0 and np.degrees(cone).max() <= 15.0
    path = scripted_tong_path("stacking", seed=0)
    on = path.active("centred")
    centre = np.array(load_scene("stacking").points["target"].position[:2])
    off = np.linalg.norm(path.position[on, :2] - centre, axis=1)
    assert off.min() >= 0.008 and off.max() <= 0.035


def test_noise_is_seeded_and_scales() -> None:
    a, b = scripted_tong_path("stacking", seed=3), scripted_tong_path("stacking", seed=3)
    np.testing.assert_array_equal(a.position, b.position)
    clean = scripted_tong_path("stacking", seed=3, noise=0.0)
    half = scripted_tong_path("stacking", seed=3, noise=0.5)
    np.testing.assert_allclose(half.position - clean.position, 0.5 * (a.position - clean.position))
    assert not np.allclose(a.position, scripted_tong_path("stacking", seed=4).position)
    with pytest.raises(ValueError, match="unknown task"):
        scripted_tong_path("juggling", seed=0)


def _small() -> TongPath:
    q0 = np.array([1.0, 0.0, 0.0, 0.0])
    q1 = np.array([math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4)])  # 90° about z
    return TongPath(
        scene="stacking",
        rate_hz=2.0,
        time=np.array([0.0, 0.5, 1.0]),
        position=np.array([[0.0, 0.0, 0.0], [0.1, 0.2, 0.3], [0.1, 0.2, 0.5]]),
        quaternion_wxyz=np.array([q0, q1, q1]),
        gripper_open=np.array([True, False, False]),
        toggles=[("centred",), (), ("centred",)],
    )


def test_interpolation_at_frames_and_between() -> None:
    path = _small()
    for i, t in enumerate(path.time):
        position, quat, gripper = interpolate(path, float(t))
        np.testing.assert_allclose(position, path.position[i], atol=1e-15)
        np.testing.assert_allclose(quat, path.quaternion_wxyz[i], atol=1e-15)
        assert gripper == path.gripper_open[i]
    position, quat, gripper = interpolate(path, 0.125)  # a quarter of the first step
    np.testing.assert_allclose(position, [0.025, 0.05, 0.075])
    np.testing.assert_allclose(quat, [math.cos(math.pi / 16), 0, 0, math.sin(math.pi / 16)])
    assert gripper is True  # the button holds until the next frame
    assert interpolate(path, 0.49)[2] is True and interpolate(path, 0.5)[2] is False
    np.testing.assert_allclose(interpolate(path, 0.75)[0], [0.1, 0.2, 0.4])
    np.testing.assert_allclose(interpolate(path, -3.0)[0], path.position[0])  # clamped
    np.testing.assert_allclose(interpolate(path, 9.0)[0], path.position[-1])
    # the shorter arc: -q is the same rotation
    flipped = _small()
    flipped.quaternion_wxyz[1:] *= -1.0
    q = interpolate(flipped, 0.25)[1]
    assert np.degrees(quaternion_angle(q, interpolate(path, 0.25)[1])) < 1e-9
    with pytest.raises(ValueError):
        interpolate(path, float("nan"))


def test_toggles_flip_assist_state() -> None:
    path = _small()
    assert path.applied() == [frozenset({"centred"}), frozenset({"centred"}), frozenset()]
    np.testing.assert_array_equal(path.active("centred"), [True, True, False])


def test_save_load_round_trip(tmp_path: Path) -> None:
    original = scripted_tong_path("mailbox", seed=5)
    loaded = load_tong_path(save_tong_path(original, tmp_path / "m.json"))
    for key in ("time", "position", "quaternion_wxyz", "gripper_open"):
        np.testing.assert_array_equal(getattr(loaded, key), getattr(original, key))
    assert loaded.toggles == original.toggles and loaded.metadata == original.metadata
    assert loaded.rate_hz == original.rate_hz and loaded.scene == original.scene


def _payload() -> dict[str, Any]:
    return _small().to_json()


def _broken(change: Any) -> dict[str, Any]:
    payload = copy.deepcopy(_payload())
    change(payload)
    return payload


@pytest.mark.parametrize(
    ("change", "field", "words"),
    [
        (
            lambda p: p["frames"]["position"][1].__setitem__(0, float("nan")),
            "frames.position[1]",
            "finite",
        ),
        (lambda p: p["frames"]["time"].__setitem__(2, 0.25), "frames.time[2]", "increasing"),
        (lambda p: p["frames"]["time"].__setitem__(1, 0.0), "frames.time[1]", "increasing"),
        (
            lambda p: p["frames"]["quaternion_wxyz"].__setitem__(2, [1, 1, 0, 0]),
            "frames.quaternion_wxyz[2]",
            "unit",
        ),
        (
            lambda p: p["frames"]["quaternion_wxyz"].__setitem__(0, [1, 0, 0]),
            "frames.quaternion_wxyz[0]",
            "4 numbers",
        ),
        (
            lambda p: p["frames"]["gripper_open"].__setitem__(1, 1),
            "frames.gripper_open[1]",
            "true or false",
        ),
        (
            lambda p: p["frames"]["toggles"].__setitem__(0, "centred"),
            "frames.toggles[0]",
            "constraint ids",
        ),
        (lambda p: p["frames"].pop("position"), "frames.position", "missing"),
        (lambda p: p["frames"]["gripper_open"].pop(), "frames.gripper_open", "3 entries"),
        (lambda p: p.__setitem__("rate_hz", 0), "rate_hz", "positive"),
        (lambda p: p.__setitem__("schema", "arc-editor/scene"), "schema", "tong-path"),
        (lambda p: p.__setitem__("version", 2), "version", "1"),
        (lambda p: p.__setitem__("scene", ""), "scene", "scene"),
        (lambda p: p.__setitem__("extra", 1), "extra", "unknown"),
    ],
)
def test_bad_files_are_rejected_with_the_field(
    tmp_path: Path, change: Any, field: str, words: str
) -> None:
    assert_rejected(tmp_path / "bad.json", change, field, words)


def assert_rejected(file: Path, change: Any, field: str, words: str) -> None:
    """The changed payload, written to ``file``, is refused naming the file and ``field``."""
    file.write_text(json.dumps(_broken(change)))
    with pytest.raises(TongPathError) as info:
        load_tong_path(file)
    assert info.value.field == field
    assert words in info.value.expected
    assert str(file) in str(info.value)


def test_good_payload_is_accepted() -> None:
    path = tong_path_from_json(_payload(), "x.json")
    assert path.n_frames == 3 and path.duration == 1.0


def _scaled_times(payload: dict[str, Any], factor: float) -> None:
    payload["frames"]["time"] = [t * factor for t in payload["frames"]["time"]]


@pytest.mark.parametrize(
    ("change", "field", "words"),
    [
        # times in ns instead of s: the loop would have allocated 2.9 TiB of step buffers
        (lambda p: _scaled_times(p, 1e9), "frames.time", "at most 3600 s"),
        (lambda p: _scaled_times(p, 1e306), "frames.time", "at most 3600 s"),  # span overflows
        (lambda p: p["frames"]["time"].__setitem__(2, 10**400), "frames.time[2]", "finite"),
        (lambda p: p["frames"]["time"].__setitem__(1, "0.5"), "frames.time[1]", "finite"),
        (lambda p: p["frames"]["time"].__setitem__(1, True), "frames.time[1]", "finite"),
        (lambda p: p["frames"].__setitem__("time", "0 0.5 1"), "frames.time", "a list"),
        (lambda p: p["frames"]["time"].__setitem__(1, float("inf")), "frames.time[1]", "finite"),
        (
            lambda p: p["frames"]["position"].__setitem__(1, [100.0, 200.0, 300.0]),
            "frames.position[1]",
            "±10 m",
        ),
        (
            lambda p: p["frames"]["position"].__setitem__(2, [0, 0, 10**400]),
            "frames.position[2]",
            "finite",
        ),
        (
            lambda p: p["frames"]["quaternion_wxyz"].__setitem__(1, [0, 0, 0, 0]),
            "frames.quaternion_wxyz[1]",
            "unit quaternion",
        ),
        (
            lambda p: p["frames"]["quaternion_wxyz"].__setitem__(1, [1, 0, float("nan"), 0]),
            "frames.quaternion_wxyz[1]",
            "finite",
        ),
        (lambda p: p.__setitem__("rate_hz", 10**400), "rate_hz", "finite"),
        (lambda p: p.__setitem__("rate_hz", True), "rate_hz", "positive"),
        (lambda p: p.__setitem__("rate_hz", "50"), "rate_hz", "positive"),
    ],
)
def test_absurd_files_are_rejected_before_anything_is_expanded(
    tmp_path: Path, change: Any, field: str, words: str
) -> None:
    assert_rejected(tmp_path / "absurd.json", change, field, words)


def test_an_hour_is_the_longest_path() -> None:
    payload = _payload()
    payload["frames"]["time"] = [0.0, 1800.0, 3600.0]
    assert tong_path_from_json(payload).duration == 3600.0
    payload["frames"]["time"][-1] = 3600.5
    with pytest.raises(TongPathError, match="at most 3600 s"):
        tong_path_from_json(payload)


def test_loop_steps_are_bounded_by_duration_times_rate() -> None:
    path = _small()  # 1 s
    assert loop_steps(path, 200.0) == 201
    assert loop_steps(path, 2.0) == 3
    long = TongPath(**{**vars(_small()), "time": np.array([0.0, 1000.0, 3000.0])})
    with pytest.raises(TongPathError) as info:
        loop_steps(long, MAX_RATE_HZ, "long.json")
    assert info.value.field == "frames.time" and "10,000,000" in info.value.expected
    assert str(info.value).startswith("long.json: frames.time:")
    endless = TongPath(**{**vars(_small()), "time": np.array([0.0, 1.0, math.inf])})
    with pytest.raises(TongPathError, match="more than the limit"):
        loop_steps(endless, 200.0)
