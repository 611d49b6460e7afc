"""Domain II constraints (within ε of a line segment, optionally facing a target), the heading
maths they need and their constraint-set file.

**Heading.** The heading that points at the target :math:`t` is thesis eq. 4.5 constraint 5,

.. math:: \\theta^*(x, y) = 360 - \\operatorname{atan2}(t_y - y,\\, t_x - x) \\cdot 180/\\pi,

i.e. θ is the counter-clockwise angle of the facing direction :math:`(\\cos\\theta,
-\\sin\\theta)` in pixel coordinates (y down), and θ = 360 faces +x (the start and goal heading).
Checked on the real demonstrations: on the distinct states labelled c2, :math:`|\\theta -
\\theta^*|` has a median of 1–2° for participants 1 and 3 (the opposite orientation,
:math:`+\\operatorname{atan2}`, is off by > 100°). Because atan2 ∈ (−180°, 180°], θ* lies in
[180°, 540°): this is the chart the agent's heading is kept in (:func:`wrap_heading`), and it
holds every recorded heading (202°–384°), the start/goal (360°) and the target headings of both
c2 lines (225°–315° on the upper line, 387°–513° on the lower) without a wrap. Every constraint
and distance uses the wrapped difference :math:`\\operatorname{wrap}(a - b) \\in [-180, 180)`, so
its value does not depend on the chart; only straight-line interpolation in the box does not cross
the seam at 180° ≡ 540° (facing −x, which a left-to-right task never needs).

**Heading tolerance** :data:`HEADING_TOLERANCE_DEG` = 10°. On the distinct (deduplicated)
states labelled c2, 10° covers 95 % of participant 1's and 100 % of participant 3's (5° would
cover 92 % and 98 %; 15° or 30° add nothing: the remaining 5 % of participant 1 are 45–55° off,
one demonstration that starts along the upper line before it has turned). It is also the lab's
own heading tolerance for reaching the goal (cairo_2d_sim ``eval_success``). Participant 2
never aims at the target (errors 25–120° along the whole line): their c2 frames satisfy the
position part but not the heading.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arc_editor.errors import ConstraintError
from arc_editor.fileio import atomic_write_json, read_versioned_json
from arc_editor.planning.space import TermRows
from arc_editor.validation import expect, list_of, vector

HEADING_CHART_DEG = (180.0, 540.0)
"""The heading interval states are kept in: the range of thesis eq. 4.5's θ* (see module doc)."""
EPSILON_PX = 50.0
"""Line tolerance ε of the lab's planner and of data/README."""
HEADING_TOLERANCE_DEG = 10.0
"""Heading tolerance of a targeting constraint, chosen from the demonstrations (module doc)."""
HEADING_TARGET_PX = (805.0, 500.0)
"""The black 'X' that c2 aims at."""

_DEG = 180.0 / np.pi
_TINY = 1e-12


# --------------------------------------------------------------------------- headings


def wrap_heading(theta: ArrayLike) -> NDArray[np.float64]:
    """Headings (deg) mapped into the chart :data:`HEADING_CHART_DEG`, [180, 540)."""
    low, high = HEADING_CHART_DEG
    return low + np.mod(np.asarray(theta, dtype=float) - low, high - low)


def heading_difference(a: ArrayLike, b: ArrayLike) -> NDArray[np.float64]:
    """The signed heading difference :math:`a - b` wrapped into [−180, 180) degrees."""
    return np.mod(np.asarray(a, dtype=float) - np.asarray(b, dtype=float) + 180.0, 360.0) - 180.0


class TargetHeading(NamedTuple):
    """θ* (N,) in [180, 540) deg and its gradient ∂θ*/∂(x, y) (N, 2) in deg/px."""

    value: NDArray[np.float64]
    gradient: NDArray[np.float64]


def target_heading(xy: ArrayLike, target: ArrayLike) -> TargetHeading:
    """Thesis eq. 4.5 constraint 5: :math:`\\theta^* = 360 - \\operatorname{atan2}(v, u)\\,180/\\pi`
    with :math:`u = t_x - x`, :math:`v = t_y - y`.

    Since :math:`d\\operatorname{atan2}(v,u) = (u\\,dv - v\\,du)/r^2` and
    :math:`du = -dx`, :math:`dv = -dy`:
    :math:`\\partial\\theta^*/\\partial x = -(180/\\pi)\\,v/r^2`,
    :math:`\\partial\\theta^*/\\partial y = (180/\\pi)\\,u/r^2`. At the target itself (r = 0) the
    heading is undefined; θ* = 360 there and the gradient is zero.
    """
    xy = np.atleast_2d(np.asarray(xy, dtype=float))
    tx, ty = np.asarray(target, dtype=float).reshape(2)
    u = tx - xy[:, 0]
    v = ty - xy[:, 1]
    r2 = u * u + v * v
    value = 360.0 - np.arctan2(v, u) * _DEG
    safe = np.where(r2 > _TINY, r2, 1.0)
    gradient = np.column_stack([-_DEG * v / safe, _DEG * u / safe])
    gradient[r2 <= _TINY] = 0.0
    return TargetHeading(value, gradient)


# --------------------------------------------------------------------------- constraints

LineSegment2D = tuple[tuple[float, float], tuple[float, float]]


class SegmentDistance(NamedTuple):
    """Distance of each point to the nearest segment of a constraint.

    ``distance`` (N,) px; ``segment`` (N,) index of that segment; ``closest`` (N, 2) the
    nearest point on it.
    """

    distance: NDArray[np.float64]
    segment: NDArray[np.int64]
    closest: NDArray[np.float64]


def _finite_pair(value: Any, field: str) -> tuple[float, float]:
    try:
        pair = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ConstraintError(None, field, f"[x, y] in px (got {value!r})") from None
    if pair.shape != (2,) or not np.all(np.isfinite(pair)):
        raise ConstraintError(None, field, f"[x, y] in px, finite (got {value!r})")
    return float(pair[0]), float(pair[1])


@dataclass(frozen=True)
class LineConstraint2D:
    """A Domain II constraint: be within ε of one of its line segments, optionally facing a target.

    The one definition every representation is derived from: the Boolean :meth:`test`, the
    signed :meth:`residual` and the planner's :meth:`terms` (with their Jacobian) share the same
    zero set,

    .. math:: d(q) = \\min_s \\lVert (x, y) - \\Pi_s(x, y) \\rVert \\le \\varepsilon
              \\quad\\text{and, with a target,}\\quad
              |\\operatorname{wrap}(\\theta - \\theta^*(x, y))| \\le \\tau,

    with :math:`\\Pi_s` the projection onto segment :math:`s` (clamped to its endpoints, so the
    tolerance region is a "stadium" around each segment) and τ the heading tolerance. Several
    segments form a disjoint manifold (c2); the nearest segment decides.

    Attributes:
        id: constraint id (``"c1"``…).
        segments: one or more segments ``((x1, y1), (x2, y2))`` in px.
        tolerance_px: ε.
        heading_target: ``(tx, ty)`` px the heading must point at, or ``None``.
        heading_tolerance_deg: τ (used only with a target).
    """

    id: str
    segments: tuple[LineSegment2D, ...]
    tolerance_px: float = EPSILON_PX
    heading_target: tuple[float, float] | None = None
    heading_tolerance_deg: float = HEADING_TOLERANCE_DEG

    def __post_init__(self) -> None:
        if not isinstance(self.id, str) or not self.id:
            raise ConstraintError(None, "id", f"a non-empty string (got {self.id!r})")
        where = f"constraints[{self.id}]"
        raw = list(self.segments) if isinstance(self.segments, list | tuple) else None
        if not raw:
            raise ConstraintError(
                None, f"{where}.segments", "at least one segment [[x, y], [x, y]]"
            )
        segments: list[LineSegment2D] = []
        for s, segment in enumerate(raw):
            field = f"{where}.segments[{s}]"
            if not isinstance(segment, list | tuple) or len(segment) != 2:
                raise ConstraintError(
                    None, field, f"two endpoints [[x, y], [x, y]] (got {segment!r})"
                )
            a = _finite_pair(segment[0], f"{field}[0]")
            b = _finite_pair(segment[1], f"{field}[1]")
            if a == b:
                raise ConstraintError(None, field, f"two different endpoints (both are {a})")
            segments.append((a, b))
        object.__setattr__(self, "segments", tuple(segments))
        for name, value, upper in (
            ("tolerance_px", self.tolerance_px, np.inf),
            ("heading_tolerance_deg", self.heading_tolerance_deg, 180.0),
        ):
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ConstraintError(None, f"{where}.{name}", f"a number (got {value!r})")
            if not 0.0 < float(value) < upper:
                raise ConstraintError(
                    None, f"{where}.{name}", f"a number in (0, {upper}) (got {value!r})"
                )
            object.__setattr__(self, name, float(value))
        if self.heading_target is not None:
            target = _finite_pair(self.heading_target, f"{where}.heading_target")
            object.__setattr__(self, "heading_target", target)

    # ----------------------------------------------------------------- geometry

    @property
    def n_terms(self) -> int:
        """Rows of :meth:`terms`: the distance, and the heading if there is a target."""
        return 1 if self.heading_target is None else 2

    def segment_distance(self, qs: ArrayLike) -> SegmentDistance:
        """Distance of each state's (x, y) to the nearest segment (ties go to the first)."""
        xy = np.atleast_2d(np.asarray(qs, dtype=float))[:, :2]
        best = np.full(len(xy), np.inf)
        index = np.zeros(len(xy), dtype=np.int64)
        closest = np.zeros_like(xy)
        for s, (a, b) in enumerate(self.segments):
            start = np.asarray(a)
            direction = np.asarray(b) - start
            t = np.clip((xy - start) @ direction / (direction @ direction), 0.0, 1.0)
            foot = start + t[:, None] * direction
            distance = np.linalg.norm(xy - foot, axis=1)
            better = distance < best
            best[better] = distance[better]
            index[better] = s
            closest[better] = foot[better]
        return SegmentDistance(best, index, closest)

    def heading_error(self, qs: ArrayLike) -> NDArray[np.float64]:
        """Wrapped heading error :math:`\\theta - \\theta^*(x, y)` (N,) deg; 0 without a target."""
        qs = np.atleast_2d(np.asarray(qs, dtype=float))
        if self.heading_target is None:
            return np.zeros(len(qs))
        return heading_difference(qs[:, 2], target_heading(qs[:, :2], self.heading_target).value)

    # ----------------------------------------------------------------- the three forms

    def residual(self, qs: ArrayLike) -> NDArray[np.float64]:
        """Signed violation (N,): :math:`\\max(d - \\varepsilon, |e_\\theta| - \\tau)`, ≤ 0 inside.

        The maximum of a px and a degree excess: only its sign and zero set are meaningful
        across the two; :meth:`terms` keeps them as separate rows.
        """
        qs = np.atleast_2d(np.asarray(qs, dtype=float))
        value = self.segment_distance(qs).distance - self.tolerance_px
        if self.heading_target is not None:
            heading = np.abs(self.heading_error(qs)) - self.heading_tolerance_deg
            value = np.maximum(value, heading)
        return value

    def test(self, qs: ArrayLike) -> NDArray[np.bool_]:
        """Whether each state (N, 3) satisfies the constraint: ``residual(qs) <= 0``."""
        return self.residual(qs) <= 0.0

    def terms(self, q: ArrayLike) -> TermRows:
        """Residual rows :math:`r(q) \\le 0` of one state and their exact Jacobian (k, 3).

        Distance row :math:`d - \\varepsilon`: :math:`\\partial d/\\partial(x, y) = (p - c)/d`
        with :math:`c` the nearest point of the nearest segment (valid inside the segment's span
        and at its endpoints alike, since :math:`c` moves along the segment only tangentially);
        zero at :math:`d = 0`. Heading row :math:`|e| - \\tau` with :math:`e =
        \\operatorname{wrap}(\\theta - \\theta^*)`: :math:`\\partial|e|/\\partial q =
        \\sigma\\,(-\\partial\\theta^*/\\partial x, -\\partial\\theta^*/\\partial y, 1)` with
        :math:`\\sigma = \\operatorname{sign}(e)` (+1 at :math:`e = 0`). The kinks — nearest
        segment switching, :math:`e = 0`, :math:`|e| = 180` — are measure zero.
        """
        q = np.asarray(q, dtype=float).reshape(3)
        nearest = self.segment_distance(q[None])
        distance = float(nearest.distance[0])
        row = np.zeros(3)
        if distance > _TINY:
            row[:2] = (q[:2] - nearest.closest[0]) / distance
        values = [distance - self.tolerance_px]
        rows = [row]
        if self.heading_target is not None:
            target = target_heading(q[None, :2], self.heading_target)
            error = float(heading_difference(q[2], target.value[0]))
            sign = 1.0 if error >= 0.0 else -1.0
            values.append(abs(error) - self.heading_tolerance_deg)
            rows.append(sign * np.array([-target.gradient[0, 0], -target.gradient[0, 1], 1.0]))
        return TermRows(np.array(values), np.vstack(rows))

    # ----------------------------------------------------------------- files

    def to_json(self) -> dict[str, Any]:
        """The constraint as JSON (units in the key names)."""
        return {
            "type": "line_2d",
            "id": self.id,
            "segments_px": [[list(a), list(b)] for a, b in self.segments],
            "tolerance_px": self.tolerance_px,
            "heading_target_px": None if self.heading_target is None else list(self.heading_target),
            "heading_tolerance_deg": self.heading_tolerance_deg,
        }

    @classmethod
    def from_json(
        cls, data: Any, path: str | Path | None = None, field: str = ""
    ) -> LineConstraint2D:
        """Inverse of :meth:`to_json`; a malformed entry raises :class:`ConstraintError`."""
        prefix = f"{field}." if field else ""
        if not isinstance(data, dict):
            raise ConstraintError(path, field, f"a JSON object (got {type(data).__name__})")
        if data.get("type", "line_2d") != "line_2d":
            raise ConstraintError(path, f"{prefix}type", f'"line_2d" (got {data.get("type")!r})')
        for key in ("id", "segments_px"):
            if key not in data:
                raise ConstraintError(path, f"{prefix}{key}", "present (key missing)")
        unknown = set(data) - {
            "type",
            "id",
            "segments_px",
            "tolerance_px",
            "heading_target_px",
            "heading_tolerance_deg",
        }
        if unknown:
            raise ConstraintError(path, f"{prefix}{sorted(unknown)[0]}", "no unknown keys")
        # Typed before numpy sees them: np.asarray turns [true, "5"] into [1.0, 5.0].
        point = vector(2, what="x, y in px")
        segment = list_of(point, min_length=2, what="two endpoints [[x, y], [x, y]]")
        segments = list_of(segment, min_length=1, what="a list of segments")
        expect(segments, data["segments_px"], path, f"{prefix}segments_px", ConstraintError)
        if data.get("heading_target_px") is not None:
            target = data["heading_target_px"]
            expect(point, target, path, f"{prefix}heading_target_px", ConstraintError)
        try:
            return cls(
                id=data["id"],
                segments=data["segments_px"],
                tolerance_px=data.get("tolerance_px", EPSILON_PX),
                heading_target=data.get("heading_target_px"),
                heading_tolerance_deg=data.get("heading_tolerance_deg", HEADING_TOLERANCE_DEG),
            )
        except ConstraintError as exc:  # its fields are the dataclass's: name the file's keys
            inner = exc.field.removeprefix(f"constraints[{data['id']}].")
            for key in ("segments", "heading_target"):
                if inner.startswith(key):
                    inner = f"{key}_px{inner[len(key) :]}"
            raise ConstraintError(path, f"{prefix}{inner}", exc.expected) from None


def domain2_constraints(
    *,
    tolerance_px: float = EPSILON_PX,
    heading_tolerance_deg: float = HEADING_TOLERANCE_DEG,
) -> dict[str, LineConstraint2D]:
    """The three constraints of thesis Domain II (data/README), by id."""
    c1 = LineConstraint2D("c1", (((405.0, 105.0), (405.0, 805.0)),), tolerance_px)
    c2 = LineConstraint2D(
        "c2",
        (((405.0, 100.0), (1205.0, 100.0)), ((405.0, 705.0), (1205.0, 705.0))),
        tolerance_px,
        heading_target=HEADING_TARGET_PX,
        heading_tolerance_deg=heading_tolerance_deg,
    )
    c3 = LineConstraint2D("c3", (((1205.0, 105.0), (1205.0, 505.0)),), tolerance_px)
    return {c.id: c for c in (c1, c2, c3)}


CONSTRAINTS_2D_SCHEMA = "arc-editor/constraints-2d"
CONSTRAINTS_2D_VERSION = 1


def save_constraints_2d(path: str | Path, constraints: Iterable[LineConstraint2D]) -> Path:
    """Write a versioned Domain II constraint-set file (atomically)."""
    payload = {
        "schema": CONSTRAINTS_2D_SCHEMA,
        "version": CONSTRAINTS_2D_VERSION,
        "constraints": [c.to_json() for c in constraints],
    }
    return atomic_write_json(path, payload)


def load_constraints_2d(path: str | Path) -> dict[str, LineConstraint2D]:
    """Read a file written by :func:`save_constraints_2d`, by id (ids must be unique)."""
    payload = read_versioned_json(
        path,
        error=ConstraintError,
        schema=CONSTRAINTS_2D_SCHEMA,
        version=CONSTRAINTS_2D_VERSION,
        what="a Domain II constraint set",
    )
    entries = payload.get("constraints")
    if not isinstance(entries, list):
        raise ConstraintError(path, "constraints", "a list of constraints")
    result: dict[str, LineConstraint2D] = {}
    for i, entry in enumerate(entries):
        constraint = LineConstraint2D.from_json(entry, path, f"constraints[{i}]")
        if constraint.id in result:
            raise ConstraintError(path, f"constraints[{i}].id", f"unique ({constraint.id!r} twice)")
        result[constraint.id] = constraint
    return result
