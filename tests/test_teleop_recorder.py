"""Recording teleoperated frames: fixed rate, toggled annotations, a demonstration out."""

from __future__ import annotations

import numpy as np
import pytest

from arc_editor.constraints.annotation import toggle_applied
from arc_editor.demos import load_demonstration, save_demonstration
from arc_editor.errors import ArcEditorError
from arc_editor.teleop.recorder import Recorder


def feed(recorder: Recorder, start: float, seconds: float, rate: float = 200.0) -> None:
    for step in range(int(seconds * rate)):
        t = start + step / rate
        q = np.full(7, t)
        recorder.capture(t, q, [t, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0], gripper_open=step % 2 == 0)


def test_samples_the_loop_at_the_recording_rate() -> None:
    recorder = Recorder(rate_hz=20.0)
    recorder.start(100.0)
    feed(recorder, 100.0, 1.0)
    demo = recorder.stop(name="d")
    assert demo.n_frames == 20
    np.testing.assert_allclose(np.diff(demo.times), 0.05, atol=1e-6)
    assert demo.times[0] == 0.0
    np.testing.assert_allclose(demo.q[:, 0], 100.0 + demo.times)


def test_toggles_annotate_the_frames_and_mark_triggers(tmp_path) -> None:
    recorder = Recorder(rate_hz=10.0)
    recorder.start(0.0)
    feed(recorder, 0.0, 0.5)
    assert recorder.toggle("horizontal")
    feed(recorder, 0.5, 0.5)
    assert not recorder.toggle("horizontal")
    feed(recorder, 1.0, 0.5)
    demo = recorder.stop(name="posting", scene="mailbox")
    on = [i for i, ids in enumerate(demo.applied) if "horizontal" in ids]
    assert on == list(range(5, 10))
    assert [i for i, ids in enumerate(demo.triggered) if ids] == [5, 10]
    assert demo.metadata["scene"] == "mailbox"
    path = save_demonstration(demo, tmp_path / "posting.json")
    again = load_demonstration(path)
    np.testing.assert_array_equal(again.q, demo.q)
    assert again.applied == demo.applied and again.triggered == demo.triggered


def test_a_lagging_caller_does_not_produce_a_burst_and_empty_recordings_fail() -> None:
    recorder = Recorder(rate_hz=10.0)
    recorder.start(0.0)
    recorder.capture(0.0, np.zeros(7), np.zeros(3), [1, 0, 0, 0], gripper_open=True)
    recorder.capture(2.0, np.zeros(7), np.zeros(3), [1, 0, 0, 0], gripper_open=True)
    assert not recorder.capture(2.01, np.zeros(7), np.zeros(3), [1, 0, 0, 0], gripper_open=True)
    assert recorder.n_frames == 2
    empty = Recorder()
    empty.start(0.0)
    with pytest.raises(ArcEditorError, match="fewer than two frames"):
        empty.stop()


def test_the_recorded_triggers_replay_to_the_recorded_annotations() -> None:
    """One toggling rule (constraints/annotation.py): ``toggle_applied`` of the triggers, from
    the ids on at the start, is what was recorded; a double press within a frame is no trigger."""
    recorder = Recorder(rate_hz=10.0)
    recorder.start(0.0, applied={"upright"})
    feed(recorder, 0.0, 0.3)
    recorder.toggle("clearance")
    recorder.toggle("upright")
    feed(recorder, 0.3, 0.3)
    assert recorder.toggle("clearance") is False
    assert recorder.toggle("clearance") is True  # pressed twice before the next frame
    assert recorder.active == {"clearance"}
    feed(recorder, 0.6, 0.3)
    demo = recorder.stop()
    assert demo.applied[0] == {"upright"} and demo.applied[-1] == {"clearance"}
    assert [ids for ids in demo.triggered if ids] == [{"clearance", "upright"}]
    assert toggle_applied(demo.triggered, initial={"upright"}) == demo.applied
