"""The task oracle of ``arc-editor bench repair``: did a reconstructed pouring path succeed?

The verdict is derived from the **good demonstrations alone** — never from the model's own
constraint flags (a model judged by its own constraints would pass whatever it learnt) and never
from ``config.json`` (whose 5° upright threshold the recording itself does not keep: the demos
start up to ~9° off its upright pose). A path succeeds when the cup never tilts past the spill
angle outside the region where the good demonstrations pour, and it ends where they end. Every
number below is measured on ``shared/data/cairo_lfd/cup_pour_repair`` (28 good, 3 poor, 1
constrained demonstration, recorded poses) unless it says otherwise.

**Which tool axis is the cup's.** For each tool axis a ∈ {x, y, z} take its world direction
R·a over the first :data:`EARLY_FRACTION` (10 %) of every good demo's frames — before anything
is poured — and score it by the mean angle between those directions and the vertical line (the
base frame's ±z: the height constraints use z as up). The axis with the smallest score is the
cup axis; ``upright_axis`` is the normalised mean of its early directions (so a cup axis that
points down when upright works too). The score contains the spread (an axis that wobbles is
farther from vertical on average) and rules out horizontal axes, whose spread alone can be as
small: on ``ipd_pouring`` the demonstrations start at rest in one pose, and the early angular
spread (mean angle to the mean direction) is x 3.4°, y 3.1°, z 3.3° — spread alone would pick
the horizontal y axis there. Measured:

- cup_pour: mean angle to vertical x 4.5°, y 87.6°, z 86.7° (spread x 3.1°, y 5.0°, z 4.9°):
  the x axis, ``upright_axis`` = (0.044, 0.041, 0.998), 3.5° from vertical (the config's
  ``OrientationConstraint`` also uses x; it is not read).
- ipd_pouring (all 9 demos as good): to vertical x 3.3°, y 87.9°, z 87.9°: x again,
  ``upright_axis`` = (0.001, −0.017, 1.000), 1.0° from vertical (the project's cairo importer
  found x for the lab's cone too).

**Tilt** of a pose = the absolute geodesic angle between R·tool_axis and ``upright_axis``,
``atan2(|u × r|, u · r)`` — the same robust form as :class:`OrientationConstraint` (no
``arccos``; exact near 0 and 180°).

**Spill angle** :data:`DEFAULT_SPILL_ANGLE_DEG` = 45°. A cylindrical cup as tall as it is
wide, half full, spills at atan(2·h·(1 − fill)/d) = 45°. The data puts it in a wide, safe gap:
outside the pour region the good demos tilt at most 16.1° (median of per-demo maxima 9.5°); a
model that keeps a 20° cone about the config's upright pose — the threshold the recording
behaved like — may reach 20° + 9° ≈ 29° from our upright axis and must still pass; the poor
demos, which tip the cup early (first past 45° 0.61–0.64 m from the plate, at y ≈ +0.30
instead of −0.32), reach 98.7°, 121.0° and 117.9° outside the pour region. Every spill angle
from 18° to 98° passes all good demos and the constrained one and fails all poor ones; 45° sits
≥ 16° inside the part of that range a 20°-cone model needs (29°–98°). Good demos tilt past 20°
only over the plate (within 3.3 cm of its centre), so the choice hardly moves the pour region
(radius 0.0776 m at 30°, 0.0777 m at 45° and 60°).

**Pour region.** The frames of the good demos tilted past the spill angle; ``pour_center`` =
their median x/y, ``pour_radius`` = their :data:`POUR_RADIUS_QUANTILE` (95 %) distance to that
centre + :data:`POUR_MARGIN_M` (5 cm: a reconstructed skill blends the demos and its pour
waypoints spread over the demos' pour positions, and ~8 cm is the scale of the lab's own "over
the receptacle" tolerance, 7.5 cm in ``ipd_pouring``). cup_pour: centre (0.878, −0.318), 95 % of
the 11,601 pouring frames within 2.8 cm (all within 3.3 cm), radius 0.078 m. ipd_pouring: centre
(0.681, −0.367) (the config's over-under centre is (0.678, −0.336)), radius 0.155 m — three
people pour at different spots, all 960 pouring frames within 13.3 cm. Only x/y count (a cup
over the plate may pour from any height). ``None`` when no good demo ever tilts past the spill
angle — a task without pouring — and then the tilt must stay below the spill angle everywhere.

**Goal.** ``goal`` = the median of the good demos' last positions; ``goal_tolerance`` = the
largest distance of a good demo's end from it + :data:`GOAL_MARGIN_M` (5 cm, for the same
blending reason). cup_pour: goal (0.878, −0.319, −0.087), ends within 3.8 cm, tolerance 0.088 m;
ipd_pouring: goal (0.687, −0.369, −0.020), ends within 7.0 cm, tolerance 0.120 m. The cup_pour
poor demos end 6.4–7.6 cm from the goal — over the plate, after spilling — and pass this part:
their failure is the spill, as the brief reports for every baseline failure.

**Judging.** Every step of the (densely interpolated) path counts: a step outside the pour
region (x/y distance to ``pour_center`` > ``pour_radius``, or every step when there is no pour)
tilted past the spill angle is a spill, reported with the first such step; the end farther than
``goal_tolerance`` from the goal is a miss. Both are reported when both happen. On cup_pour all
28 good demos (max outside tilt 6.2–16.1°) and the constrained demo (11.6°) pass; all 3 poor
demos fail with ``spilled``. On ipd_pouring all 9 demos pass (max outside tilt 7.2–19.2°).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arc_editor.constraints.base import AXIS_NAMES, as_poses, axis_vector
from arc_editor.demos import Demonstration
from arc_editor.geometry import quat_to_matrix, rotate, vector_angle

DEFAULT_SPILL_ANGLE_DEG = 45.0
"""The tilt (degrees from upright) past which the cup spills; see the module docstring."""
EARLY_FRACTION = 0.1
"""The share of each good demo's first frames in which the cup is upright (before pouring)."""
POUR_RADIUS_QUANTILE = 0.95
"""Which quantile of the pouring frames' distance to the pour centre sets the pour radius."""
POUR_MARGIN_M = 0.05
"""Added to the pour radius (metres)."""
GOAL_MARGIN_M = 0.05
"""Added to the largest distance of a good demo's end from the goal (metres)."""
SCHEMA = "arc-editor/repair-oracle"
VERTICAL = np.array([0.0, 0.0, 1.0])


class Verdict(NamedTuple):
    """One judged path. ``reason`` is empty on success."""

    success: bool
    reason: str
    max_tilt_deg_outside: float
    end_error_m: float


def tilt_angles(
    quaternions_wxyz: ArrayLike, tool_axis: ArrayLike, upright_axis: ArrayLike
) -> NDArray[np.float64]:
    """Tilt (rad) of each pose: the angle between R·tool_axis and ``upright_axis``."""
    quats = np.asarray(quaternions_wxyz, dtype=float).reshape(-1, 4)
    return vector_angle(rotate(quats, tool_axis), upright_axis)


def _unit(vector: ArrayLike, what: str) -> NDArray[np.float64]:
    v = np.asarray(vector, dtype=float)
    norm = float(np.linalg.norm(v)) if v.shape == (3,) else 0.0
    if not math.isfinite(norm) or norm < 1e-9:
        raise ValueError(f"{what} must be a non-zero 3-vector, got {vector!r}")
    return v / norm


@dataclass(frozen=True, eq=False)
class RepairOracle:
    """Spill and goal checks derived from good demonstrations (see the module docstring).

    ``evidence`` keeps the measurements the numbers came from, for reports; it does not change
    a verdict.
    """

    upright_axis: NDArray[np.float64]
    tool_axis: NDArray[np.float64]
    spill_angle_deg: float
    pour_center: NDArray[np.float64] | None
    pour_radius: float
    goal: NDArray[np.float64]
    goal_tolerance: float
    evidence: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "upright_axis", _unit(self.upright_axis, "upright_axis"))
        set_(self, "tool_axis", _unit(self.tool_axis, "tool_axis"))
        if not 0.0 < float(self.spill_angle_deg) < 180.0:
            raise ValueError(f"spill_angle_deg must be in (0, 180), got {self.spill_angle_deg}")
        if self.pour_center is not None:
            center = np.asarray(self.pour_center, dtype=float)
            if center.shape != (2,) or not np.all(np.isfinite(center)):
                raise ValueError(f"pour_center must be an x/y pair, got {self.pour_center!r}")
            set_(self, "pour_center", center)
        goal = np.asarray(self.goal, dtype=float)
        if goal.shape != (3,) or not np.all(np.isfinite(goal)):
            raise ValueError(f"goal must be a 3-vector, got {self.goal!r}")
        set_(self, "goal", goal)
        for name in ("pour_radius", "goal_tolerance"):
            value = float(getattr(self, name))
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name} must be a finite distance ≥ 0, got {value}")
            set_(self, name, value)
        set_(self, "spill_angle_deg", float(self.spill_angle_deg))

    @property
    def tool_axis_name(self) -> str:
        """``"x"``, ``"y"``, ``"z"`` (or ``"-x"``…) when the tool axis is a frame axis."""
        for name, vector in AXIS_NAMES.items():
            for sign, prefix in ((1.0, ""), (-1.0, "-")):
                if np.allclose(self.tool_axis, sign * np.asarray(vector), atol=1e-9):
                    return prefix + name
        return str(np.round(self.tool_axis, 4).tolist())

    def tilts(self, quaternions_wxyz: ArrayLike) -> NDArray[np.float64]:
        """Tilt (rad) of each pose from upright."""
        return tilt_angles(quaternions_wxyz, self.tool_axis, self.upright_axis)

    def pour_distances(self, positions: ArrayLike) -> NDArray[np.float64] | None:
        """x/y distance (m) of each position to the pour target; ``None`` without a pour."""
        if self.pour_center is None:
            return None
        return np.linalg.norm(np.asarray(positions, dtype=float)[:, :2] - self.pour_center, axis=1)

    def judge(self, positions: ArrayLike, quaternions_wxyz: ArrayLike) -> Verdict:
        """Judge a path of N ≥ 1 tool poses (positions (N, 3) m, quaternions wxyz (N, 4))."""
        p, quats = as_poses(positions, quaternions_wxyz)
        if len(p) == 0:
            raise ValueError("cannot judge an empty path")
        tilt = np.degrees(self.tilts(quats))
        distances = self.pour_distances(p)
        outside = np.ones(len(p), bool) if distances is None else distances > self.pour_radius
        max_outside = float(tilt[outside].max()) if outside.any() else 0.0
        end_error = float(np.linalg.norm(p[-1] - self.goal))
        reasons: list[str] = []
        spilled = np.flatnonzero(outside & (tilt > self.spill_angle_deg))
        if spilled.size:
            step = int(spilled[0])
            where = "" if distances is None else f"{distances[step]:.2f} m from the pour target; "
            reasons.append(
                f"spilled: tilt {tilt[step]:.1f}° at step {step} ({where}spill angle"
                f" {self.spill_angle_deg:g}°, up to {max_outside:.1f}° outside the pour region)"
            )
        if end_error > self.goal_tolerance:
            reasons.append(
                f"ends {end_error:.2f} m from the goal (tolerance {self.goal_tolerance:.3f} m)"
            )
        return Verdict(not reasons, "; ".join(reasons), max_outside, end_error)

    def judge_demo(self, demo: Demonstration) -> Verdict:
        """Judge a demonstration's recorded path."""
        return self.judge(demo.positions, demo.quaternions_wxyz)

    def to_json(self) -> dict[str, Any]:
        """Plain JSON types; :meth:`from_json` restores an equal oracle."""
        return {
            "schema": SCHEMA,
            "upright_axis": self.upright_axis.tolist(),
            "tool_axis": self.tool_axis.tolist(),
            "spill_angle_deg": self.spill_angle_deg,
            "pour_center": None if self.pour_center is None else self.pour_center.tolist(),
            "pour_radius": self.pour_radius,
            "goal": self.goal.tolist(),
            "goal_tolerance": self.goal_tolerance,
            "evidence": dict(self.evidence),
        }

    @classmethod
    def from_json(cls, payload: Mapping[str, Any]) -> RepairOracle:
        if payload.get("schema") != SCHEMA:
            raise ValueError(f"not a repair oracle (schema {payload.get('schema')!r})")
        pour = payload["pour_center"]
        return cls(
            upright_axis=np.asarray(payload["upright_axis"], dtype=float),
            tool_axis=np.asarray(payload["tool_axis"], dtype=float),
            spill_angle_deg=float(payload["spill_angle_deg"]),
            pour_center=None if pour is None else np.asarray(pour, dtype=float),
            pour_radius=float(payload["pour_radius"]),
            goal=np.asarray(payload["goal"], dtype=float),
            goal_tolerance=float(payload["goal_tolerance"]),
            evidence=dict(payload.get("evidence", {})),
        )


def _early_quaternions(good: Sequence[Demonstration]) -> NDArray[np.float64]:
    """The first :data:`EARLY_FRACTION` of each demo's frames (at least one), stacked."""
    return np.concatenate(
        [d.quaternions_wxyz[: max(1, int(EARLY_FRACTION * d.n_frames))] for d in good]
    )


def cup_axis_scores(good: Sequence[Demonstration]) -> dict[str, dict[str, Any]]:
    """Per tool axis: early mean direction, its spread and mean angle to vertical (degrees)."""
    rotations = quat_to_matrix(_early_quaternions(good))
    scores: dict[str, dict[str, Any]] = {}
    for name in ("x", "y", "z"):
        directions = rotations @ axis_vector(name)
        mean = directions.mean(axis=0)
        norm = float(np.linalg.norm(mean))
        mean = mean / norm if norm > 1e-9 else VERTICAL
        to_vertical = vector_angle(directions, VERTICAL)
        scores[name] = {
            "mean_direction": mean.tolist(),
            "spread_deg": float(np.degrees(vector_angle(directions, mean).mean())),
            "from_vertical_deg": float(
                np.degrees(np.minimum(to_vertical, np.pi - to_vertical)).mean()
            ),
        }
    return scores


def oracle_from_good_demos(
    good: Sequence[Demonstration],
    *,
    spill_angle_deg: float = DEFAULT_SPILL_ANGLE_DEG,
    tool_axis: str | None = None,
) -> RepairOracle:
    """Derive the oracle from good demonstrations (recorded poses), as the module docstring says.

    ``tool_axis`` (``"x"``/``"y"``/``"z"``) overrides the derived cup axis.
    """
    good = [d for d in good if d.n_frames]
    if not good:
        raise ValueError("the oracle needs at least one good demonstration with frames")
    scores = cup_axis_scores(good)
    if tool_axis is None:
        tool_axis = min(scores, key=lambda name: scores[name]["from_vertical_deg"])
    elif tool_axis not in scores:
        raise ValueError(f'tool_axis must be "x", "y" or "z", got {tool_axis!r}')
    axis = axis_vector(tool_axis)
    rotations = quat_to_matrix(_early_quaternions(good))
    upright = _unit((rotations @ axis).mean(axis=0), "the mean early cup direction")

    positions = np.concatenate([d.positions for d in good])
    tilt = np.degrees(
        tilt_angles(np.concatenate([d.quaternions_wxyz for d in good]), axis, upright)
    )
    pouring = tilt > spill_angle_deg
    pour_center: NDArray[np.float64] | None = None
    pour_radius = 0.0
    evidence: dict[str, Any] = {"n_good": len(good), "axis_scores": scores}
    if pouring.any():
        pour_center = np.median(positions[pouring, :2], axis=0)
        distances = np.linalg.norm(positions[pouring, :2] - pour_center, axis=1)
        pour_radius = float(np.quantile(distances, POUR_RADIUS_QUANTILE)) + POUR_MARGIN_M
        evidence["pour_frames"] = int(pouring.sum())
        evidence["pour_distance_max_m"] = float(distances.max())
    ends = np.stack([d.positions[-1] for d in good])
    goal = np.median(ends, axis=0)
    end_spread = float(np.linalg.norm(ends - goal, axis=1).max())
    evidence["goal_end_spread_m"] = end_spread
    return RepairOracle(
        upright_axis=upright,
        tool_axis=axis,
        spill_angle_deg=spill_angle_deg,
        pour_center=pour_center,
        pour_radius=pour_radius,
        goal=goal,
        goal_tolerance=end_spread + GOAL_MARGIN_M,
        evidence=evidence,
    )
