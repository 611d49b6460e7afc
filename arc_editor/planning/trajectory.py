"""Planned trajectories on disk: what ``arc-editor plan`` writes and the editor previews.

JSON, versioned (``schema`` ``"arc-editor/trajectory"``, ``version`` 1), written atomically:
the dense joint path, per state its segment and whether the segment's constraints hold there
(for colouring by compliance), the segments' constraint ids and the intersection points,
with the settings and metrics of the run.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from arc_editor.errors import TrajectoryFileError
from arc_editor.fileio import atomic_write_json, read_versioned_json

SCHEMA = "arc-editor/trajectory"
VERSION = 1


class Trajectory(NamedTuple):
    """A planned path as the editor shows it."""

    q: NDArray[np.float64]
    segment_of_state: NDArray[np.int64]
    state_holds: NDArray[np.bool_]
    segment_constraints: list[list[str]]
    nodes: NDArray[np.float64]
    info: dict[str, Any]


def trajectory_from_result(result: Any, info: dict[str, Any]) -> Trajectory:
    """From a successful :class:`arc_editor.planning.ipd.IpdResult`."""
    return Trajectory(
        q=np.asarray(result.q, dtype=float),
        segment_of_state=np.asarray(result.segment_of_state, dtype=np.int64),
        state_holds=np.asarray(result.state_holds, dtype=bool),
        segment_constraints=[sorted(s.constraint_ids) for s in result.segments],
        nodes=np.asarray(result.nodes, dtype=float).reshape(len(result.nodes), -1),
        info=dict(info),
    )


def save_trajectory(trajectory: Trajectory, path: str | Path) -> Path:
    payload = {
        "schema": SCHEMA,
        "version": VERSION,
        "q": trajectory.q.tolist(),
        "segment_of_state": trajectory.segment_of_state.tolist(),
        "state_holds": trajectory.state_holds.tolist(),
        "segment_constraints": trajectory.segment_constraints,
        "nodes": trajectory.nodes.tolist(),
        "info": trajectory.info,
    }
    return atomic_write_json(path, payload)


def load_trajectory(path: str | Path) -> Trajectory:
    """Read a trajectory file; anything malformed raises :class:`TrajectoryFileError`."""
    payload = read_versioned_json(
        path,
        error=TrajectoryFileError,
        schema=SCHEMA,
        version=VERSION,
        what="an ARC Editor trajectory",
    )

    def array(key: str, dtype: type, ndim: int) -> NDArray[Any]:
        try:
            value = np.asarray(payload[key], dtype=dtype)
        except KeyError as exc:
            raise TrajectoryFileError(path, key, "a value (missing)") from exc
        except (TypeError, ValueError) as exc:
            raise TrajectoryFileError(path, key, f"an array of {dtype.__name__}") from exc
        if value.ndim != ndim or (dtype is float and not np.all(np.isfinite(value))):
            raise TrajectoryFileError(path, key, f"a {ndim}-D array of finite {dtype.__name__}")
        return value

    q = array("q", float, 2)
    owners = array("segment_of_state", int, 1)
    holds = array("state_holds", bool, 1)
    nodes = array("nodes", float, 2)
    if len(q) == 0 or q.shape[1] != nodes.shape[1]:
        raise TrajectoryFileError(path, "q", "a non-empty (N, dof) path matching the nodes' dof")
    if len(owners) != len(q) or len(holds) != len(q):
        raise TrajectoryFileError(path, "segment_of_state", f"{len(q)} entries, one per state")
    segments = payload.get("segment_constraints")
    if not isinstance(segments, list) or not all(
        isinstance(s, list) and all(isinstance(c, str) for c in s) for s in segments
    ):
        raise TrajectoryFileError(path, "segment_constraints", "a list of lists of constraint ids")
    if owners.min() < 0 or owners.max() >= len(segments):
        raise TrajectoryFileError(path, "segment_of_state", f"indices in 0..{len(segments) - 1}")
    info = payload.get("info", {})
    if not isinstance(info, dict):
        raise TrajectoryFileError(path, "info", "a JSON object")
    return Trajectory(q, owners, holds, segments, nodes, info)
