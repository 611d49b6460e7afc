"""Fixed-fps resampling: joints linear, orientation slerp, constraints nearest, times k/fps."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from real_data import require_data
from test_imports import ABOVE_THE_CORE, import_graph, within

from arc_editor.demos import find_demo_files, load_demonstration
from arc_editor.demos.model import Demonstration
from arc_editor.errors import ParameterError
from arc_editor.export.resample import multi_hot, resample
from arc_editor.workspace import builtin_demo_dir

REPAIR = ("cairo_lfd", "cup_pour_repair")


def builtin_demo() -> Demonstration:
    return load_demonstration(find_demo_files(builtin_demo_dir("pouring"))[0])


def real_demo() -> Demonstration:
    path = require_data(*REPAIR, "constrained", "constrained_demonstration.json.gz")
    return load_demonstration(path)


def brute_force_linear(times: np.ndarray, values: np.ndarray, t: float) -> np.ndarray:
    """x_i + (t - t_i) / (t_{i+1} - t_i) (x_{i+1} - x_i), the segment found by a scan."""
    i = max(k for k in range(len(times)) if times[k] <= t)
    if i == len(times) - 1:
        return values[i]
    u = (t - times[i]) / (times[i + 1] - times[i])
    return values[i] + u * (values[i + 1] - values[i])


def textbook_slerp(q0: np.ndarray, q1: np.ndarray, u: float) -> np.ndarray:
    """sin((1-u)θ)/sin θ · q0 + sin(uθ)/sin θ · q1 on the short arc (q1 flipped to q0's side)."""
    if np.dot(q0, q1) < 0:
        q1 = -q1
    cos_theta = min(1.0, float(np.dot(q0, q1)))
    theta = np.arccos(cos_theta)
    if theta < 1e-9:
        return q0
    return (np.sin((1 - u) * theta) * q0 + np.sin(u * theta) * q1) / np.sin(theta)


def check_against_definitions(demo: Demonstration, fps: float) -> None:
    frames = resample(demo, fps)
    expected_count = int(np.floor((demo.times[-1] - demo.times[0]) * fps + 1e-9)) + 1
    assert frames.n_frames == expected_count
    assert np.array_equal(frames.timestamps, np.arange(expected_count) / fps)
    assert frames.times[-1] <= demo.times[-1] + 1e-9
    for k in range(frames.n_frames):
        t = frames.times[k]
        np.testing.assert_allclose(
            frames.q[k], brute_force_linear(demo.times, demo.q, t), rtol=0, atol=1e-12
        )
        assert frames.gripper[k] == pytest.approx(
            brute_force_linear(demo.times, demo.gripper, t), abs=1e-12
        )
        np.testing.assert_allclose(
            frames.positions[k], brute_force_linear(demo.times, demo.positions, t), atol=1e-12
        )
        i = max(j for j in range(demo.n_frames) if demo.times[j] <= t)
        if i < demo.n_frames - 1:
            u = (t - demo.times[i]) / (demo.times[i + 1] - demo.times[i])
            want = textbook_slerp(demo.quaternions_wxyz[i], demo.quaternions_wxyz[i + 1], u)
        else:
            want = demo.quaternions_wxyz[i]
        got = frames.quaternions_wxyz[k]
        assert abs(abs(float(np.dot(got, want / np.linalg.norm(want)))) - 1.0) < 1e-9
        nearest = int(np.argmin(np.abs(demo.times - t)))  # first of equals: ties go earlier
        assert frames.nearest[k] == nearest
        assert frames.applied[k] == demo.applied[nearest]
    norms = np.linalg.norm(frames.quaternions_wxyz, axis=1)
    np.testing.assert_allclose(norms, 1.0, atol=1e-12)
    assert np.all(frames.quaternions_wxyz[:, 0] >= 0)


def test_a_recording_at_the_export_rate_comes_back_unchanged() -> None:
    demo = builtin_demo()
    frames = resample(demo, 20.0)
    assert frames.n_frames == demo.n_frames
    np.testing.assert_allclose(frames.q, demo.q, atol=1e-12)
    np.testing.assert_allclose(frames.positions, demo.positions, atol=1e-12)
    assert frames.applied == demo.applied
    assert len(set(frames.applied)) == 5  # unlabelled, then the four pour phases


def test_builtin_demo_at_other_rates_matches_the_definitions() -> None:
    demo = builtin_demo()
    check_against_definitions(demo, 7.0)
    check_against_definitions(demo, 50.0)


def test_irregular_real_recording_matches_the_definitions() -> None:
    demo = real_demo()
    gaps = np.diff(demo.times)
    assert gaps.min() < 0.001 and gaps.max() > 0.07  # 0.6 ms … 78 ms: irregular
    check_against_definitions(demo, 20.0)
    frames = resample(demo, 20.0)
    assert frames.n_frames == 643  # 32.10 s at 20 fps, the last sample at 32.10 s
    labelled = [i for i, ids in enumerate(frames.applied) if ids]
    assert labelled and len(labelled) < frames.n_frames


def test_a_repeated_time_stamp_keeps_the_last_frame_recorded_at_it() -> None:
    demo = builtin_demo()
    times = demo.times.copy()
    times[10] = times[9]  # frame 9 and 10 share an instant: 10 is what the arm was at
    repeated = replace(demo, times=times)
    frames = resample(repeated, 20.0)
    np.testing.assert_allclose(frames.q[9], demo.q[10], atol=1e-12)
    assert frames.nearest[9] == 10


def test_a_single_frame_and_bad_rates() -> None:
    demo = builtin_demo()
    one = replace(
        demo,
        times=demo.times[:1],
        q=demo.q[:1],
        positions=demo.positions[:1],
        quaternions_wxyz=demo.quaternions_wxyz[:1],
        gripper=demo.gripper[:1],
        applied=demo.applied[:1],
        triggered=demo.triggered[:1],
    )
    frames = resample(one, 20.0)
    assert frames.n_frames == 1 and np.array_equal(frames.q, demo.q[:1])
    for bad in (0.0, -5.0, float("nan"), float("inf"), 1e9):
        with pytest.raises(ParameterError, match="fps"):
            resample(demo, bad)


def test_multi_hot_columns_follow_the_ids() -> None:
    hot = multi_hot([frozenset(), frozenset({"b"}), frozenset({"a", "b"})], ["a", "b"])
    assert hot.tolist() == [[0, 0], [0, 1], [1, 1]]


def test_the_exporters_sit_below_the_gui_and_the_command_line() -> None:
    graph = import_graph()
    export = {m: t for m, t in graph.items() if within(m, ("arc_editor.export",))}
    assert "arc_editor.export.resample" in export
    assert {
        m: sorted(t & set(graph))
        for m, t in export.items()
        if any(within(x, ABOVE_THE_CORE) for x in t)
    } == {}
    source = Path(__file__).parents[1] / "arc_editor" / "export" / "resample.py"
    assert "pyarrow" not in source.read_text() and "h5py" not in source.read_text()
