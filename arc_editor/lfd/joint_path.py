"""A dense joint path in segments: what a reconstruction and a plan both produce.

One type for every joint path of the package — a skill's reconstruction (:mod:`.reconstruction`),
a planned segment and a whole IPD-Relaxation plan (:mod:`arc_editor.planning`) — so that they
are shown, played back and written to a file the same way. It lives in ``lfd``, the lowest layer
both producers import. Tool poses and collisions are optional: the 2D agent of Domain II has no
tool pose, and a plan is collision-free by construction.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arc_editor.validation import (
    ErrorType,
    FilePath,
    bool_array,
    child,
    expect_key,
    expect_list,
    integer_array,
    number_array,
)


class JointPath(NamedTuple):
    """N states of a joint path, each with its segment and whether that segment's constraints
    hold there."""

    q: NDArray[np.float64]
    """(N, dof) joint values."""
    segment: NDArray[np.int64]
    """(N,) per state, the index of its segment (a reconstruction: of the waypoint it starts
    from; a plan: of the planned segment)."""
    compliant: NDArray[np.bool_]
    """(N,) per state, whether its segment's constraints hold (no tolerance; a reconstruction
    also counts a collision as non-compliant)."""
    position: NDArray[np.float64] | None = None
    """(N, 3) tool positions, when the robot has a tool (the Sawyer)."""
    quaternion_wxyz: NDArray[np.float64] | None = None
    """(N, 4) tool orientations, with ``position``."""
    collision: NDArray[np.bool_] | None = None
    """(N,) per state, whether the robot touches the scene, when it was checked."""

    @property
    def states(self) -> int:
        return len(self.q)

    @property
    def dof(self) -> int:
        return int(self.q.shape[1])

    @property
    def compliance(self) -> float:
        """Fraction of states whose segment constraints hold (A2F); 0 for an empty path."""
        return float(np.mean(self.compliant)) if len(self.compliant) else 0.0

    @classmethod
    def empty(cls, dof: int) -> JointPath:
        """No states: the path of a failed plan."""
        return cls(np.zeros((0, dof)), np.zeros(0, dtype=np.int64), np.zeros(0, dtype=bool))

    @classmethod
    def single_segment(cls, q: ArrayLike, compliant: ArrayLike, index: int = 0) -> JointPath:
        """States that all belong to segment ``index`` (one planned segment)."""
        q = np.asarray(q, dtype=float)
        return cls(q, np.full(len(q), index, dtype=np.int64), np.asarray(compliant, dtype=bool))

    def to_json(self) -> dict[str, list]:
        """The columns as JSON lists, keyed by field name; absent optional columns left out."""
        return {
            key: getattr(self, key).tolist()
            for key in self._fields
            if getattr(self, key) is not None
        }

    @classmethod
    def from_json(
        cls,
        payload: Mapping[str, Any],
        path: FilePath,
        error: ErrorType,
        *,
        where: str = "",
        segments: int | None = None,
        non_empty: bool = False,
        names: Mapping[str, str] | None = None,
    ) -> JointPath:
        """Inverse of :meth:`to_json`, every column typed before use; ``error`` names the file
        and key path of the first bad entry.

        ``q`` is a list of equally long lists of finite numbers, ``segment`` integers from 0
        (below ``segments`` when given), ``compliant`` and ``collision`` JSON booleans (the
        string ``"no"`` would otherwise be drawn as compliant), one entry per state. ``names``
        maps a field to the key an older file keeps it under (trajectory files v1).
        """
        names = dict(names or {})

        def key(field: str) -> str:
            return names.get(field, field)

        def at(field: str) -> str:
            return child(where, key(field))

        raw_q = expect_list(
            expect_key(payload, key("q"), path, where, error),
            path,
            at("q"),
            error,
            what="a list of states",
        )
        if non_empty and not raw_q:
            raise error(path, at("q"), "a non-empty list of states (got none)")
        dof = None
        if raw_q:
            first = expect_list(
                raw_q[0], path, f"{at('q')}[0]", error, what="a list of joint values", min_length=1
            )
            dof = len(first)
        q = (
            number_array(raw_q, path, at("q"), error, width=dof, what="joint values")
            if dof is not None
            else np.zeros((0, 0))
        )
        n = len(q)

        def column(field: str, required: bool = True) -> list[Any] | None:
            if not required and key(field) not in payload:
                return None
            values = expect_list(
                expect_key(payload, key(field), path, where, error),
                path,
                at(field),
                error,
                what="a list with one entry per state",
            )
            if len(values) != n:
                like = " and ".join(key(other) for other in ("q", "segment") if other != field)
                raise error(
                    path, at(field), f"{n} entries, one per state like {like} (got {len(values)})"
                )
            return values

        segment = integer_array(
            column("segment"),
            path,
            at("segment"),
            error,
            minimum=0,
            maximum=None if segments is None else segments - 1,
        )
        compliant = bool_array(column("compliant"), path, at("compliant"), error)
        optional: dict[str, Any] = {}
        poses = (("position", 3, "coordinates"), ("quaternion_wxyz", 4, "quaternion parts"))
        for field, width, what in poses:
            values = column(field, required=False)
            if values is not None:
                optional[field] = number_array(
                    values, path, at(field), error, width=width, what=what
                )
        collision = column("collision", required=False)
        if collision is not None:
            optional["collision"] = bool_array(collision, path, at("collision"), error)
        return cls(q, segment, compliant, **optional)


def concatenate(paths: Sequence[JointPath], *, joined: bool = False) -> JointPath:
    """One path through ``paths`` in order, each piece's segments numbered after the previous
    pieces'. ``joined``: each piece starts where the previous one ended, so its first state is
    left out. Optional columns are kept only when every piece has them.

    Raises:
        ValueError: no paths.
    """
    if not paths:
        raise ValueError("concatenate needs at least one path")
    pieces: list[JointPath] = []
    offset = 0
    for index, path in enumerate(paths):
        first = 1 if joined and index > 0 else 0
        piece = JointPath(*(None if column is None else column[first:] for column in path))
        pieces.append(piece._replace(segment=piece.segment + offset))
        offset += int(path.segment.max()) + 1 if len(path.segment) else 0
    columns: dict[str, Any] = {}
    for field in JointPath._fields:
        values = [getattr(piece, field) for piece in pieces]
        if any(value is None for value in values):
            continue
        columns[field] = np.concatenate(values)
    return JointPath(**columns)
