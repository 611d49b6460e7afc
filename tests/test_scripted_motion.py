"""The spline helper of the scripted demonstrators: keys are passed through, holds stay put."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from arc_editor.geometry import from_rotation, quaternion_angle
from arc_editor.scripted_motion import KeyPoses, frame_pose, slerp


def test_key_poses_pass_through_the_keys_and_hold_without_overshoot() -> None:
    times = [0.0, 1.0, 2.0, 3.0]
    positions = [[0.0, 0.0, 0.0], [0.1, 0.0, 0.2], [0.1, 0.0, 0.2], [0.3, 0.1, 0.0]]
    rotations = Rotation.from_rotvec([[0, 0, 0], [0, 0, 1.0], [0, 0, 1.0], [0.5, 0, 1.0]])
    motion = KeyPoses(times, positions, rotations)
    keys = motion.sample(times)
    np.testing.assert_allclose(keys.positions, positions, atol=1e-12)
    assert quaternion_angle(keys.quaternions_wxyz, from_rotation(rotations)).max() < 1e-12
    hold = motion.sample(np.linspace(1.0, 2.0, 11))
    np.testing.assert_allclose(hold.positions, [[0.1, 0.0, 0.2]] * 11, atol=1e-12)  # PCHIP
    assert hold.positions[:, 2].max() <= 0.2 + 1e-12
    assert (keys.quaternions_wxyz[:, 0] >= 0).all()
    assert motion.key_index([-1.0, 0.0, 0.5, 1.0, 2.9, 3.0, 9.0]).tolist() == [0, 0, 0, 1, 2, 3, 3]


def test_frame_pose_is_linear_and_slerped_between_frames_and_clamped() -> None:
    times = np.array([0.0, 1.0, 3.0])
    positions = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 2.0, 0.0]])
    quats = np.array([[1.0, 0, 0, 0], [np.cos(0.5), 0, 0, np.sin(0.5)], [0.0, 1, 0, 0]])
    position, quat, index = frame_pose(times, positions, quats, 0.25)
    np.testing.assert_allclose(position, [0.25, 0, 0])
    assert quaternion_angle(quat, [np.cos(0.125), 0, 0, np.sin(0.125)]) < 1e-12 and index == 0
    assert frame_pose(times, positions, quats, 2.0)[2] == 1
    end = frame_pose(times, positions, quats, 7.0)
    np.testing.assert_array_equal(end[0], positions[-1])
    assert end[2] == 2
    assert frame_pose(times, positions, quats, -3.0)[2] == 0
    np.testing.assert_allclose(slerp(quats[0], -quats[1], 1.0), quats[1])  # shortest arc
    with pytest.raises(ValueError, match="finite"):
        frame_pose(times, positions, quats, float("nan"))
