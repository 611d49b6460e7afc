"""JointPath: the one joint-path type of reconstructions and plans, and its JSON."""

from __future__ import annotations

import json

import numpy as np
import pytest

from arc_editor.errors import TrajectoryFileError
from arc_editor.lfd.joint_path import JointPath, concatenate


def sawyer_path(n: int = 4) -> JointPath:
    rng = np.random.default_rng(0)
    quats = rng.normal(size=(n, 4))
    return JointPath(
        rng.uniform(-1, 1, size=(n, 7)),
        np.array([0, 0, 1, 1][:n]),
        np.array([True, False, True, True][:n]),
        rng.uniform(-1, 1, size=(n, 3)),
        quats / np.linalg.norm(quats, axis=1, keepdims=True),
        np.array([False, True, False, False][:n]),
    )


def test_json_round_trip_keeps_every_column() -> None:
    path = sawyer_path()
    payload = json.loads(json.dumps(path.to_json()))
    assert tuple(payload) == JointPath._fields
    loaded = JointPath.from_json(payload, "p.json", TrajectoryFileError, segments=2)
    for field in JointPath._fields:
        np.testing.assert_array_equal(getattr(loaded, field), getattr(path, field))
    assert loaded.segment.dtype == np.int64 and loaded.compliant.dtype == bool


def test_a_path_without_tool_poses_leaves_them_out() -> None:
    path = JointPath(np.zeros((2, 3)), np.zeros(2, dtype=np.int64), np.ones(2, dtype=bool))
    payload = path.to_json()
    assert list(payload) == ["q", "segment", "compliant"]
    loaded = JointPath.from_json(payload, None, TrajectoryFileError)
    assert loaded.position is None and loaded.collision is None and loaded.dof == 3


@pytest.mark.parametrize(
    ("change", "field", "phrase"),
    [
        ({"compliant": ["yes", True, True, True]}, "path.compliant[0]", "true or false"),
        ({"segment": [0, 0, 1, 2]}, "path.segment[3]", "from 0 to 1"),
        ({"position": [[0.0, 0.0]] * 4}, "path.position[0]", "3 finite coordinates"),
        ({"collision": [False]}, "path.collision", "4 entries"),
    ],
)
def test_bad_columns_are_named(change: dict, field: str, phrase: str) -> None:
    payload = {**sawyer_path().to_json(), **change}
    with pytest.raises(TrajectoryFileError, match=phrase) as caught:
        JointPath.from_json(payload, "p.json", TrajectoryFileError, where="path", segments=2)
    assert caught.value.field == field


def test_empty_and_compliance() -> None:
    empty = JointPath.empty(7)
    assert empty.states == 0 and empty.dof == 7 and empty.compliance == 0.0
    assert sawyer_path().compliance == 0.75


def test_concatenate_numbers_segments_on_and_drops_shared_states() -> None:
    a = JointPath.single_segment(np.array([[0.0], [1.0], [2.0]]), np.array([True, True, False]))
    b = JointPath.single_segment(np.array([[2.0], [3.0]]), np.array([False, True]))
    joined = concatenate([a, b], joined=True)
    np.testing.assert_array_equal(joined.q[:, 0], [0, 1, 2, 3])
    np.testing.assert_array_equal(joined.segment, [0, 0, 0, 1])
    np.testing.assert_array_equal(joined.compliant, [True, True, False, True])
    assert joined.segment.dtype == np.int64 and joined.position is None
    assert concatenate([a, b]).states == 5
    with pytest.raises(ValueError):
        concatenate([])
