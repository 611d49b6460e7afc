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
from arc_editor.validation import (
    bool_array,
    expect,
    expect_dict,
    expect_key,
    expect_list,
    integer_array,
    list_of,
    number_array,
    string_list,
)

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
    """Read a trajectory file; anything malformed raises :class:`TrajectoryFileError`.

    Every column is typed before use: ``q`` and ``nodes`` lists of equally long lists of finite
    numbers, ``segment_of_state`` integers naming a segment, ``state_holds`` JSON booleans (the
    string ``"no"`` would otherwise be drawn as compliant), one entry per state.
    """
    error = TrajectoryFileError
    payload = read_versioned_json(
        path, error=error, schema=SCHEMA, version=VERSION, what="an ARC Editor trajectory"
    )
    raw_q = expect_list(
        expect_key(payload, "q", path, "", error), path, "q", error, what="a list of states"
    )
    if not raw_q:
        raise error(path, "q", "a non-empty list of states (got none)")
    first = expect_list(raw_q[0], path, "q[0]", error, what="a list of joint values", min_length=1)
    dof = len(first)
    q = number_array(raw_q, path, "q", error, width=dof, what="joint values")
    n = len(q)
    segments = expect(
        list_of(string_list(what="a list of constraint ids"), what="a list of segments"),
        expect_key(payload, "segment_constraints", path, "", error),
        path,
        "segment_constraints",
        error,
    )
    if not segments:
        raise error(path, "segment_constraints", "at least one segment (got none)")
    owners = integer_array(
        _states(payload, "segment_of_state", n, path),
        path,
        "segment_of_state",
        error,
        minimum=0,
        maximum=len(segments) - 1,
    )
    holds = bool_array(_states(payload, "state_holds", n, path), path, "state_holds", error)
    raw_nodes = expect_list(
        expect_key(payload, "nodes", path, "", error), path, "nodes", error, what="a list of states"
    )
    nodes = number_array(raw_nodes, path, "nodes", error, width=dof, what="joint values")
    info = expect_dict(payload.get("info", {}), path, "info", error)
    return Trajectory(q, owners, holds, [list(s) for s in segments], nodes, info)


def _states(payload: dict[str, Any], key: str, n: int, path: str | Path) -> list[Any]:
    """A per-state column: a list of exactly one entry per state of ``q``."""
    column = expect_list(
        expect_key(payload, key, path, "", TrajectoryFileError),
        path,
        key,
        TrajectoryFileError,
        what="a list with one entry per state",
    )
    if len(column) != n:
        like = " and ".join(other for other in ("q", "segment_of_state") if other != key)
        raise TrajectoryFileError(
            path, key, f"{n} entries, one per state like {like} (got {len(column)})"
        )
    return column
