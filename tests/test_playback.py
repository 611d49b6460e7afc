"""Playback follows the demonstration's own clock."""

from __future__ import annotations

import numpy as np
import pytest

from arc_editor.demos.model import Demonstration
from arc_editor.ui.playback import Playback


def make_demo(times: list[float]) -> Demonstration:
    n = len(times)
    q = np.outer(np.arange(n), np.ones(7)) * 0.01
    return Demonstration(
        times=np.array(times),
        q=q,
        positions=np.zeros((n, 3)),
        quaternions_wxyz=np.tile([1.0, 0, 0, 0], (n, 1)),
        gripper=np.linspace(0.0, 0.04, n),
        applied=[frozenset()] * n,
        metadata={"name": f"d{n}"},
    )


def test_small_steps_accumulate_until_the_next_frame() -> None:
    playback = Playback([make_demo([10.0, 10.1, 10.2, 10.3])])
    playback.play()
    changes = [playback.advance(0.03) for _ in range(4)]
    assert changes == [False, False, False, True]
    assert playback.frame == 1


def test_gaps_in_the_recording_play_as_gaps_and_playback_stops_at_the_end() -> None:
    playback = Playback([make_demo([0.0, 0.1, 1.0, 1.1])])
    playback.play()
    playback.advance(0.5)
    assert playback.frame == 1
    playback.advance(0.55)
    assert playback.frame == 2
    playback.advance(5.0)
    assert playback.frame == 3 and not playback.playing
    playback.play()  # play again from the start
    assert playback.frame == 0 and playback.playing


def test_speed_and_seek_and_select() -> None:
    playback = Playback([make_demo([0.0, 1.0, 2.0]), make_demo([0.0, 0.5])], speed=2.0)
    playback.play()
    playback.advance(0.5)
    assert playback.frame == 1
    playback.seek(99)
    assert playback.frame == 2
    playback.select(1)
    assert playback.frame == 0 and playback.n_frames == 2 and not playback.playing
    q, gripper = playback.configuration()
    assert q.shape == (7,) and gripper == 0.0
    with pytest.raises(IndexError):
        playback.select(5)


def test_paused_playback_does_not_move() -> None:
    playback = Playback([make_demo([0.0, 0.1])])
    assert not playback.advance(1.0)
    assert playback.frame == 0
    assert Playback([]).configuration() is None
