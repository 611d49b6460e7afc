"""Thesis Domain II: the planar holonomic agent (x, y, θ) with line-tracking constraints.

The world is the cairo_2d_sim window, 1800×1000 px with y growing **downward**; the state is
:math:`q = (x, y, \\theta)` in pixels and degrees. Three constraints (data/README, thesis §4.4.2):

- ``c1``: the line x = 405, y ∈ [105, 805];
- ``c2``: *two* lines, y = 100 and y = 705, x ∈ [405, 1205], while the heading points at the
  target (805, 500) — a disjoint manifold: only the upper c1∩c2 intersection near (405, 100)
  reaches c3 (the lower line ends 200 px below c3's end), which is the intersection point
  dependency IPD-Relaxation must resolve;
- ``c3``: the line x = 1205, y ∈ [105, 505];

each with the tolerance ε = 50 px around its segments.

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

Collision objects are not used in Domain II (thesis §4.4.2.1): :meth:`AgentSpace.collides` is
always ``False``.
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arc_editor.demos.cairo import load_2d_demonstration
from arc_editor.demos.io import find_demo_files
from arc_editor.errors import ConstraintError, DemonstrationError, LfdError, PlanningError
from arc_editor.fileio import atomic_write_json, read_versioned_json
from arc_editor.lfd.alignment import DEFAULT_REFERENCE, Alignment, align_demonstrations
from arc_editor.lfd.keyframe_model import fit_kde, held_out_log_likelihood
from arc_editor.lfd.keyframes import BOUNDARY, KeyframeSpec, keyframe_points, segment_keyframes
from arc_editor.planning.space import (
    CandidateDistance,
    PlanningKeyframe,
    PlanningProblem,
    TermRows,
    select_constraints,
)
from arc_editor.validation import expect, list_of, vector

__all__ = [
    "BANDWIDTH_PX",
    "EPSILON_PX",
    "GOAL",
    "HEADING_CHART_DEG",
    "HEADING_TARGET_PX",
    "HEADING_TOLERANCE_DEG",
    "RESOLUTION_PX",
    "START",
    "WORLD_SIZE_PX",
    "AgentDemo",
    "AgentSpace",
    "Domain2Data",
    "LineConstraint2D",
    "SegmentDistance",
    "domain2_constraints",
    "downsample_indices",
    "heading_difference",
    "held_out_bandwidth_scores",
    "load_constraints_2d",
    "load_domain2_problem",
    "load_gold",
    "prepare_domain2",
    "save_constraints_2d",
    "target_heading",
    "wrap_heading",
]

WORLD_SIZE_PX = (1800.0, 1000.0)
"""Width and height of the cairo_2d_sim world (px)."""
HEADING_CHART_DEG = (180.0, 540.0)
"""The heading interval states are kept in: the range of thesis eq. 4.5's θ* (see module doc)."""
EPSILON_PX = 50.0
"""Line tolerance ε of the lab's planner and of data/README."""
HEADING_TOLERANCE_DEG = 10.0
"""Heading tolerance of a targeting constraint, chosen from the demonstrations (module doc)."""
HEADING_TARGET_PX = (805.0, 500.0)
"""The black 'X' that c2 aims at."""
RESOLUTION_PX = 10.0
"""Dense-path spacing: the thesis's extension distance 10 (∞-norm, so also 10° of heading)."""
BANDWIDTH_PX = 7.0
"""Default KDE bandwidth (isotropic in px and degrees).

The thesis's 0.15 (and the lab code's 0.35) are far below one pixel: the KDE would be the
empirical distribution. 7 is chosen by leave-one-demonstration-out log-likelihood on the real
data (:func:`held_out_bandwidth_scores`, mean over every keyframe, fit on two demonstrations and
scored on the third): the optimum is 10 px for participant 1 and 5 px for participants 2 and 3,
and 7 px is within 0.5 nat of each participant's optimum. It matches the spread of the
demonstrations inside a keyframe window (per-axis standard deviations of 2–9 px at the
transition keyframes) and stays well inside ε = 50 px.
"""

_START = np.array([100.0, 500.0, 360.0])
_START.flags.writeable = False
_GOAL = np.array([1205.0, 500.0, 360.0])
_GOAL.flags.writeable = False
START: NDArray[np.float64] = _START
"""The lab's start state (x px, y px, θ deg)."""
GOAL: NDArray[np.float64] = _GOAL
"""The lab's goal state (x px, y px, θ deg), at the lower end of c3."""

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

Segment = tuple[tuple[float, float], tuple[float, float]]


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
    segments: tuple[Segment, ...]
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
        segments: list[Segment] = []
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


# --------------------------------------------------------------------------- the space


class AgentSpace:
    """The :class:`~arc_editor.planning.space.PlanningSpace` of the Domain II agent.

    State :math:`q = (x, y, \\theta)`: x ∈ [0, 1800] px, y ∈ [0, 1000] px, θ ∈ [180, 540] deg
    (the chart of the module docstring). No obstacles. The task space is (x, y) in px;
    :meth:`candidate_distance` is the (xy distance px, |wrapped heading difference| deg) pair.
    """

    dof = 3
    task_unit = "px"

    def __init__(
        self,
        constraints: Mapping[str, LineConstraint2D] | Iterable[LineConstraint2D] | None = None,
        *,
        resolution: float = RESOLUTION_PX,
        world_size: tuple[float, float] = WORLD_SIZE_PX,
    ) -> None:
        if constraints is None:
            constraints = domain2_constraints()
        if isinstance(constraints, Mapping):
            for key, constraint in constraints.items():
                if key != constraint.id:
                    raise PlanningError(f"constraint {constraint.id!r} is filed under {key!r}")
            self.constraints = dict(constraints)
        else:
            self.constraints = {}
            for constraint in constraints:
                if constraint.id in self.constraints:
                    raise PlanningError(f"constraint id {constraint.id!r} is given twice")
                self.constraints[constraint.id] = constraint
        if not resolution > 0:
            raise PlanningError(f"resolution must be positive, got {resolution!r}")
        self.resolution = float(resolution)
        self.lower = np.array([0.0, 0.0, HEADING_CHART_DEG[0]])
        self.upper = np.array([float(world_size[0]), float(world_size[1]), HEADING_CHART_DEG[1]])

    def constraint_ids(self) -> frozenset[str]:
        return frozenset(self.constraints)

    def _lookup(self, ids: Iterable[str]) -> list[LineConstraint2D]:
        return select_constraints(self.constraints, ids)

    def terms(self, ids: Iterable[str], q: NDArray[np.float64]) -> TermRows:
        """Every chosen constraint's rows (sorted by id), stacked."""
        chosen = self._lookup(ids)
        if not chosen:
            return TermRows(np.zeros(0), np.zeros((0, self.dof)))
        parts = [constraint.terms(q) for constraint in chosen]
        return TermRows(
            np.concatenate([p.value for p in parts]), np.vstack([p.jacobian for p in parts])
        )

    def holds(self, ids: Iterable[str], qs: NDArray[np.float64]) -> NDArray[np.bool_]:
        qs = np.atleast_2d(np.asarray(qs, dtype=float))
        ok = np.ones(len(qs), dtype=bool)
        for constraint in self._lookup(ids):
            if len(qs):
                ok &= constraint.test(qs)
        return ok

    def collides(self, qs: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Always ``False``: Domain II has no collision objects (thesis §4.4.2.1)."""
        return np.zeros(len(np.atleast_2d(qs)), dtype=bool)

    def task_points(self, qs: NDArray[np.float64]) -> NDArray[np.float64]:
        """(x, y) px of each state (N, 2)."""
        return np.atleast_2d(np.asarray(qs, dtype=float))[:, :2].copy()

    def candidate_distance(
        self, q: NDArray[np.float64], candidate: NDArray[np.float64]
    ) -> CandidateDistance:
        """(‖xy − xy_c‖ px, |wrap(θ − θ_c)| deg) and their gradients (2, 3).

        :math:`\\partial\\lVert\\Delta\\rVert/\\partial(x, y) = \\Delta/\\lVert\\Delta\\rVert`
        (zero at Δ = 0); :math:`\\partial|e|/\\partial\\theta = \\operatorname{sign}(e)`.
        """
        q = np.asarray(q, dtype=float).reshape(3)
        candidate = np.asarray(candidate, dtype=float).reshape(3)
        offset = q[:2] - candidate[:2]
        distance = float(np.linalg.norm(offset))
        gradient = np.zeros((2, 3))
        if distance > _TINY:
            gradient[0, :2] = offset / distance
        error = float(heading_difference(q[2], candidate[2]))
        gradient[1, 2] = 1.0 if error >= 0.0 else -1.0
        return CandidateDistance(np.array([distance, abs(error)]), gradient)


# --------------------------------------------------------------------------- demonstrations


class AgentDemo(NamedTuple):
    """A downsampled Domain II demonstration as the aligner sees it (duck-typed on ``q``,
    ``applied``, ``name``): states (M, 3) with θ in the chart, their annotations and the
    original frame index of each kept state."""

    name: str
    q: NDArray[np.float64]
    applied: list[frozenset[str]]
    frames: NDArray[np.int64]
    source: str


def downsample_indices(
    q: NDArray[np.float64], applied: Sequence[frozenset[str]], stride: int = 1
) -> NDArray[np.int64]:
    """Frames kept from a recording: repeats dropped, then every ``stride``-th state.

    A frame is a repeat when both its state and its annotation equal the frame before it (the
    agent at rest: 65–86 % of the real demonstrations' frames). Of the remaining frames every
    ``stride``-th is kept, together with every frame whose annotation differs from the frame
    before it (so no constraint transition moves) and the last distinct state (the trailing
    repeats of the final rest are dropped like any other).
    """
    if isinstance(stride, bool) or not isinstance(stride, int) or stride < 1:
        raise PlanningError(f"stride must be an integer of at least 1, got {stride!r}")
    n = len(q)
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    changed = np.ones(n, dtype=bool)
    changed[1:] = np.any(q[1:] != q[:-1], axis=1)
    annotation_change = np.zeros(n, dtype=bool)
    annotation_change[1:] = [a != b for a, b in zip(applied[1:], applied[:-1], strict=True)]
    distinct = np.flatnonzero(changed | annotation_change)
    keep = np.zeros(len(distinct), dtype=bool)
    keep[::stride] = True
    keep |= annotation_change[distinct]
    keep[-1] = True
    return distinct[keep].astype(np.int64)


class Domain2Data(NamedTuple):
    """The demonstrations of one participant, aligned and segmented into keyframes."""

    directory: Path
    demos: list[AgentDemo]
    alignment: Alignment
    specs: list[KeyframeSpec]
    raw_frames: list[int]
    """Frame count of each recording before downsampling."""
    timings: dict[str, float]
    """Seconds spent reading, aligning (``"load"``, ``"align"``)."""


def _demo_files(participant_dir: Path) -> list[Path]:
    input_dir = participant_dir / "input"
    if not input_dir.is_dir():
        raise DemonstrationError(
            input_dir,
            "",
            "a directory of cairo_2d_sim demonstrations (participant_dir/input/*.json.gz): "
            "it does not exist",
        )
    files = find_demo_files(input_dir)
    if not files:
        raise DemonstrationError(
            input_dir, "", "at least one cairo_2d_sim demonstration (*.json.gz): found none"
        )
    return files


def prepare_domain2(
    participant_dir: str | Path,
    *,
    window: int = 10,
    interval: int = 20,
    stride: int = 1,
    reference: str | int = DEFAULT_REFERENCE,
    inherit: str = "segment",
) -> Domain2Data:
    """Read ``participant_dir/input/*`` (natural order), downsample, align (DTW on (x, y, θ)),
    merge the annotations and segment keyframes with the both-sides boundary rule.

    DTW compares states with the Euclidean distance in (px, px, deg). Dropping the repeated
    states (:func:`downsample_indices`) cuts the real recordings from 3000–7000 frames to
    ~950–1050, and alignment from 2–7 s to 0.05–0.2 s with the same keyframe sequence.
    """
    directory = Path(participant_dir)
    files = _demo_files(directory)
    started = time.perf_counter()
    demos: list[AgentDemo] = []
    raw_frames: list[int] = []
    for path in files:
        recording = load_2d_demonstration(path)
        q = recording.q
        kept = downsample_indices(q, recording.applied, stride)
        states = q[kept].copy()
        states[:, 2] = wrap_heading(states[:, 2])
        demos.append(
            AgentDemo(
                name=recording.name,
                q=states,
                applied=[recording.applied[i] for i in kept.tolist()],
                frames=kept,
                source=str(path),
            )
        )
        raw_frames.append(recording.n_frames)
    loaded = time.perf_counter()
    try:
        alignment = align_demonstrations(demos, reference=reference)  # type: ignore[arg-type]
        specs = segment_keyframes(
            alignment.applied,
            window=window,
            interval=interval,
            boundary_rule="both",
            inherit=inherit,
        )
    except LfdError as exc:
        raise PlanningError(f"{directory}: cannot build the keyframe model: {exc}") from exc
    aligned = time.perf_counter()
    return Domain2Data(
        directory=directory,
        demos=demos,
        alignment=alignment,
        specs=specs,
        raw_frames=raw_frames,
        timings={"load": loaded - started, "align": aligned - loaded},
    )


def _points(data: Domain2Data, spec: KeyframeSpec, which: Sequence[int] | None = None):
    chosen = range(len(data.demos)) if which is None else which
    demos = [data.demos[k] for k in chosen]
    alignment = data.alignment._replace(indices=tuple(data.alignment.indices[k] for k in chosen))
    points = keyframe_points(demos, alignment, spec)  # type: ignore[arg-type]
    return points.reshape(-1, 3)  # (0, 7) when there are no blocks


def load_domain2_problem(
    participant_dir: str | Path,
    *,
    bandwidth: float = BANDWIDTH_PX,
    window: int = 10,
    interval: int = 20,
    stride: int = 1,
    reference: str | int = DEFAULT_REFERENCE,
    inherit: str = "segment",
    space: AgentSpace | None = None,
) -> PlanningProblem:
    """The Domain II planning problem of one participant: the agent, the keyframes learnt from
    the demonstrations (one KDE of bandwidth ``bandwidth`` px/deg per keyframe, fit on the
    states of every demonstration in its window, repeats dropped) and the lab's start and goal.

    ``window``/``interval`` are in aligned steps of the downsampled demonstrations (see
    :func:`prepare_domain2`).

    Raises:
        DemonstrationError: no ``input`` directory, no demonstrations in it, or a bad file.
        PlanningError: a bad parameter, or annotations that cannot be merged.
    """
    if not (isinstance(bandwidth, int | float) and bandwidth > 0):
        raise PlanningError(f"bandwidth must be a positive number, got {bandwidth!r}")
    data = prepare_domain2(
        participant_dir,
        window=window,
        interval=interval,
        stride=stride,
        reference=reference,
        inherit=inherit,
    )
    space = AgentSpace() if space is None else space
    unknown = set().union(*(spec.constraint_ids for spec in data.specs)) - space.constraint_ids()
    if unknown:
        raise PlanningError(
            f"{data.directory}: the demonstrations apply constraints {sorted(unknown)} that the "
            f"space does not define (known: {sorted(space.constraint_ids())})"
        )
    keyframes = []
    for spec in data.specs:
        points = _points(data, spec)
        if len(points) == 0:
            raise PlanningError(f"{data.directory}: keyframe {spec.index} has no points")
        keyframes.append(
            PlanningKeyframe(
                index=spec.index,
                boundary=spec.kind == BOUNDARY,
                constraint_ids=spec.constraint_ids,
                points=points,
                kde=fit_kde(points, float(bandwidth)),
            )
        )
    return PlanningProblem(
        space=space,
        keyframes=keyframes,
        start=START.copy(),
        goal=GOAL.copy(),
        name=f"domain2/{data.directory.name}",
    )


def held_out_bandwidth_scores(data: Domain2Data, bandwidths: Iterable[float]) -> dict[float, float]:
    """Leave-one-demonstration-out score of each KDE bandwidth, for choosing it from the data.

    For each keyframe, :func:`~arc_editor.lfd.keyframe_model.held_out_log_likelihood` of the
    demonstrations' window points (each demonstration scored under a KDE of the others); the
    score is the mean over keyframes (nats per point, higher is better). Needs at least two
    demonstrations.
    """
    n = len(data.demos)
    if n < 2:
        raise PlanningError(f"{data.directory}: held-out scoring needs at least 2 demonstrations")
    per_demo = [[_points(data, spec, [k]) for k in range(n)] for spec in data.specs]
    return {
        float(bandwidth): float(
            np.mean([held_out_log_likelihood(blocks, float(bandwidth)) for blocks in per_demo])
        )
        for bandwidth in bandwidths
    }


def load_gold(participant_dir: str | Path, *, drop_repeats: bool = False) -> NDArray[np.float64]:
    """The task points (N, 2) px of the participant's gold demonstration (``gold/*``), for A2S.

    Exactly one gold file is expected. The frames are kept as recorded, repeats included (the
    lab's A2S used the whole recording); ``drop_repeats`` removes consecutive equal points.
    """
    gold_dir = Path(participant_dir) / "gold"
    files = find_demo_files(gold_dir) if gold_dir.is_dir() else []
    if not files:
        raise DemonstrationError(
            gold_dir, "", "one cairo_2d_sim gold demonstration (*.json.gz): found none"
        )
    if len(files) > 1:
        raise PlanningError(
            f"{gold_dir}: expected one gold demonstration, found {len(files)}: "
            f"{', '.join(path.name for path in files)}"
        )
    xy = np.asarray(load_2d_demonstration(files[0]).xy, dtype=float).copy()
    if drop_repeats and len(xy) > 1:
        xy = xy[np.concatenate(([True], np.any(xy[1:] != xy[:-1], axis=1)))]
    return xy
