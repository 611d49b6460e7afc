"""Planned trajectories on disk: what ``arc-editor plan`` writes and the editor previews.

JSON, versioned (``schema`` ``"arc-editor/trajectory"``, ``version`` 2), written atomically:
the dense joint path as :meth:`JointPath.to_json` writes it (``q``, per state its ``segment``
and whether the segment's constraints hold there, ``compliant``, for colouring by compliance),
the segments' constraint ids and the intersection points, with the settings and metrics of the
run. Version 1 files, whose per-state columns were named ``segment_of_state`` and
``state_holds``, are still read.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from arc_editor.errors import TrajectoryFileError
from arc_editor.fileio import atomic_write_json, check_header, read_json
from arc_editor.lfd.joint_path import JointPath
from arc_editor.validation import (
    expect,
    expect_dict,
    expect_key,
    expect_list,
    list_of,
    number_array,
    string_list,
)

SCHEMA = "arc-editor/trajectory"
VERSION = 2
V1_NAMES = {"segment": "segment_of_state", "compliant": "state_holds"}
"""Where version 1 files keep the path's columns that version 2 names as the fields."""
WHAT = "an ARC Editor trajectory"


class Trajectory(NamedTuple):
    """A planned path as the editor shows it."""

    path: JointPath
    segment_constraints: list[list[str]]
    nodes: NDArray[np.float64]
    info: dict[str, Any]


def trajectory_from_result(result: Any, info: dict[str, Any]) -> Trajectory:
    """From a successful :class:`arc_editor.planning.ipd.IpdResult`."""
    return Trajectory(
        path=result.path,
        segment_constraints=[sorted(s.constraint_ids) for s in result.segments],
        nodes=np.asarray(result.nodes, dtype=float).reshape(len(result.nodes), -1),
        info=dict(info),
    )


def save_trajectory(trajectory: Trajectory, path: str | Path) -> Path:
    payload = {
        "schema": SCHEMA,
        "version": VERSION,
        **trajectory.path.to_json(),
        "segment_constraints": trajectory.segment_constraints,
        "nodes": trajectory.nodes.tolist(),
        "info": trajectory.info,
    }
    return atomic_write_json(path, payload)


def load_trajectory(path: str | Path) -> Trajectory:
    """Read a trajectory file (version 2 or 1); anything malformed raises
    :class:`TrajectoryFileError` naming the field (by the file's own key names).

    Every column is typed before use (:meth:`JointPath.from_json`): ``q`` and ``nodes`` lists of
    equally long lists of finite numbers, the segment of each state an integer naming a segment,
    its compliance a JSON boolean, one entry per state.
    """
    error = TrajectoryFileError
    raw = read_json(path, error=error)
    found = raw.get("version") if isinstance(raw, dict) else None
    version = 1 if type(found) is int and found == 1 else VERSION  # true == 1 in Python
    payload = check_header(raw, path, schema=SCHEMA, version=version, error=error, what=WHAT)
    segments = expect(
        list_of(string_list(what="a list of constraint ids"), what="a list of segments"),
        expect_key(payload, "segment_constraints", path, "", error),
        path,
        "segment_constraints",
        error,
    )
    if not segments:
        raise error(path, "segment_constraints", "at least one segment (got none)")
    joint_path = JointPath.from_json(
        payload,
        path,
        error,
        segments=len(segments),
        non_empty=True,
        names=V1_NAMES if version == 1 else None,
    )
    raw_nodes = expect_list(
        expect_key(payload, "nodes", path, "", error), path, "nodes", error, what="a list of states"
    )
    nodes = number_array(raw_nodes, path, "nodes", error, width=joint_path.dof, what="joint values")
    info = expect_dict(payload.get("info", {}), path, "info", error)
    return Trajectory(joint_path, [list(s) for s in segments], nodes, info)
