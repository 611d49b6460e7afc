"""Scene-state nodes of a skill: keyframe ghosts, their picker, the selection and the preview path.

Ghosts (thesis §3.2): one gripper mesh per keyframe at its reconstructed waypoint, coloured by
order from green to gray, **bright red** when the waypoint violates a constraint the *draft*
applies to that keyframe (so applying a constraint turns ghosts red before the rebuild), and
**orange** when the keyframe has no valid sample at all: the reconstruction skips it, and the
ghost sits at its most likely demonstration configuration, its panel sentence saying which
parameter value would admit a sample. Boundary keyframes are drawn 1.3× larger; culled ones
0.6× and pale, at their most likely demonstration configuration. All ghosts are one batched
mesh: a rebuild changes only poses and colours.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from arc_editor.constraints import ConstraintSet
from arc_editor.geometry import quat_to_matrix
from arc_editor.lfd.draft import Draft
from arc_editor.lfd.editing import SkillEditor
from arc_editor.lfd.keyframe_model import LearnedKeyframe
from arc_editor.lfd.memo import IdentityMemo, signature
from arc_editor.lfd.reconstruction import Reconstruction, most_likely_row
from arc_editor.lfd.skill import Skill
from arc_editor.robot import Sawyer
from arc_editor.ui.state import Node, Rgb

GHOSTS_NODE = "/skill/ghosts"
PICKER_NODE = "/skill/picker"
SELECTION_NODE = "/skill/selected"
PATH_NODE = "/skill/path"

GREEN: Rgb = (40, 190, 70)
GRAY: Rgb = (150, 150, 150)
RED: Rgb = (255, 0, 0)
SKIPPED: Rgb = (255, 140, 0)
"""A keyframe with no valid sample, drawn at its most likely demonstration pose."""
SELECTED: Rgb = (255, 200, 0)
COMPLIANT: Rgb = (40, 170, 255)
BOUNDARY_SCALE = 1.3
CULLED_SCALE = 0.6
CULLED: Rgb = (205, 205, 205)
"""A culled keyframe: drawn small and pale, at its most likely demonstration pose."""
GHOST_OPACITY = 0.6


class Ghost(NamedTuple):
    """What the editor knows about one drawn keyframe."""

    keyframe: int
    kind: str
    status: str
    constraints: tuple[str, ...]
    feasibility: float
    q: NDArray[np.float64]
    position: NDArray[np.float64]
    quaternion_wxyz: NDArray[np.float64]
    has_waypoint: bool
    violates: tuple[str, ...]
    advice: tuple[str, ...] = ()
    """For a skipped keyframe: per failing constraint, the parameter value that would admit its
    best demonstration sample (``upright: max_angle_deg ≥ 31.2``)."""

    @property
    def red(self) -> bool:
        """Drawn as a problem: violating (red) or skipped (orange)."""
        return bool(self.violates)

    @property
    def state(self) -> str:
        """``"ok"``, ``"violating"`` (its waypoint breaks a constraint the draft applies),
        ``"skipped"`` (no sample satisfies its constraints: the path leaves it out) or
        ``"culled"`` (learning dropped it as adding little over its predecessor)."""
        if self.status == "culled":
            return "culled"
        if not self.has_waypoint:
            return "skipped"
        return "violating" if self.violates else "ok"

    @property
    def scale(self) -> float:
        """How large the ghost is drawn (and picked): boundaries larger, culled ones smaller."""
        if self.status == "culled":
            return CULLED_SCALE
        return BOUNDARY_SCALE if self.kind == "boundary" else 1.0

    def describe(self) -> str:
        """The keyframe panel's sentence: what the ghost's look means and what to do."""
        constraints = ", ".join(self.constraints) or "none"
        head = f"keyframe **{self.keyframe}** ({self.kind}), constraints: {constraints}"
        if self.state == "culled":
            return (
                f"{head} — **culled**: its demonstrations are already likely under the keyframe "
                "before it, so learning left it out of the path (drawn small and pale). Nothing "
                "to do; constraints applied to it still count if a rebuild brings it back."
            )
        if self.state == "skipped":
            failing = [v for v in self.violates if v != "no valid sample"]
            needs = "; ".join(self.advice) or "a looser constraint"
            return (
                f"{head} — **skipped**: no sample satisfies "
                f"{', '.join(failing) or 'its constraints'}, so the path goes from its "
                f"neighbours straight past it. To keep it, loosen the constraint ({needs}) or "
                "remove it from this keyframe, then Send to Robot."
            )
        if self.state == "violating":
            return (
                f"{head} — **violates {', '.join(self.violates)}**: the draft applies a "
                "constraint its waypoint breaks; Send to Robot relearns it."
            )
        return f"{head}, feasibility {self.feasibility:.0%} of its samples satisfy them"


def order_colors(count: int) -> NDArray[np.int64]:
    """The green → gray gradient over ``count`` keyframes in order."""
    if count == 0:
        return np.zeros((0, 3), dtype=np.int64)
    t = np.linspace(0.0, 1.0, count)[:, None]
    return np.round((1 - t) * np.array(GREEN) + t * np.array(GRAY)).astype(np.int64)


_FALLBACK = IdentityMemo()
"""The most likely demonstration configuration of each keyframe without a waypoint (a KDE
evaluation), per keyframe distribution: the same for every redraw, and after an edit for every
keyframe it did not relearn (:mod:`arc_editor.lfd.memo`)."""


def _fallback_q(model: Skill, keyframe: LearnedKeyframe) -> NDArray[np.float64]:
    def most_likely() -> NDArray[np.float64]:
        data, bandwidth = keyframe.data, model.params.bandwidth
        return data[most_likely_row(data, keyframe.kde_source, bandwidth)]

    return _FALLBACK.get((keyframe.kde_source, keyframe.data), model.params.bandwidth, most_likely)


def ghosts(editor: SkillEditor) -> list[Ghost]:
    """Every keyframe with its waypoint (or fallback pose) and violations; culled ones too,
    at their most likely demonstration pose, so each keyframe's state can be seen.

    One FK batch for all ghosts and one constraint check per distinct constraint set: this runs
    after every edit.
    """
    return ghosts_of(editor.model, editor.draft, editor.robot, editor.reconstruction)


def ghosts_of(
    model: Skill, draft: Draft, robot: Sawyer, reconstruction: Reconstruction | None
) -> list[Ghost]:
    """:func:`ghosts` of any model and reconstruction — only its waypoints are read, so a
    rebuild's ghosts can be drawn before its path is checked."""
    by_keyframe = {w.keyframe: w for w in reconstruction.waypoints} if reconstruction else {}
    drawn = list(model.keyframes)
    if not drawn:
        return []
    waypoints = [by_keyframe.get(k.index) for k in drawn]
    qs = np.array(
        [
            w.q if w is not None else _fallback_q(model, k)
            for k, w in zip(drawn, waypoints, strict=True)
        ]
    )
    known = set(draft.constraints)
    id_sets = [draft.assignments.get(k.index, k.constraint_ids) & known for k in drawn]
    positions, quaternions = robot.fk_pose(qs)
    within = robot.joint_limits.contains(qs)
    violations: list[list[str]] = [[] if ok else ["joint_limits"] for ok in within]
    for ids in set(id_sets):  # the constraints' own tests, one call per distinct set
        rows = np.array([i for i, row_ids in enumerate(id_sets) if row_ids == ids])
        for name in sorted(ids):
            holds = draft.constraints[name].test(positions[rows], quaternions[rows])
            for row in rows[~np.asarray(holds, dtype=bool)]:
                violations[row].append(name)
    result = []
    for row, (keyframe, waypoint) in enumerate(zip(drawn, waypoints, strict=True)):
        violates = violations[row]
        advice: list[str] = []
        if keyframe.status == "culled":
            violates = []  # not part of the path: nothing it could violate there
        elif waypoint is None:
            violates.append("no valid sample")
            advice = _admitting(robot, draft.constraints, id_sets[row], keyframe)
        result.append(
            Ghost(
                keyframe.index,
                keyframe.kind,
                keyframe.status,
                tuple(sorted(id_sets[row])),
                keyframe.feasibility,
                qs[row],
                positions[row],
                quaternions[row],
                waypoint is not None,
                tuple(violates),
                tuple(advice),
            )
        )
    return result


def _admitting(
    robot: Sawyer, constraints: ConstraintSet, ids: frozenset[str], keyframe: LearnedKeyframe
) -> list[str]:
    """Per constraint no demonstration sample of ``keyframe`` satisfies: what would admit one
    (remembered per keyframe data and constraint, like :func:`_fallback_q`)."""

    def advice() -> list[str]:
        positions, quaternions = robot.fk_pose(keyframe.data)
        found = []
        for name in sorted(ids):
            needs = constraints[name].admitting(positions, quaternions)
            if needs:
                found.append(f"{name}: {needs}")
        return found

    key = tuple((name, signature(constraints[name])) for name in sorted(ids))
    return list(_ADVICE.get((keyframe.data, robot), key, advice))


_ADVICE = IdentityMemo()


def framing(
    points: NDArray[np.float64],
    direction: NDArray[np.float64],
    fov: float,
    *,
    margin: float = 1.25,
    minimum_radius: float = 0.15,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Camera ``(position, look_at)`` that shows ``points`` whole: looking at their bounding
    sphere's centre from ``direction`` (unit, centre → camera), far enough that the sphere (at
    least ``minimum_radius``, times ``margin``) fits the vertical field of view ``fov``."""
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
    radius = max(float(np.linalg.norm(points - centre, axis=1).max()), minimum_radius)
    unit = np.asarray(direction, dtype=float)
    unit = unit / max(float(np.linalg.norm(unit)), 1e-12)
    distance = margin * radius / np.sin(0.5 * fov)
    return centre + distance * unit, centre


def bounding_sphere(vertices: NDArray[np.float64]) -> tuple[NDArray[np.float64], float]:
    """Centre (of the bounding box) and radius of a mesh, in its own frame: a ghost's pick
    volume."""
    vertices = np.asarray(vertices, dtype=float)
    centre = 0.5 * (vertices.min(axis=0) + vertices.max(axis=0))
    return centre, float(np.linalg.norm(vertices - centre, axis=1).max())


def ghost_under_ray(
    table: list[Ghost],
    origin: NDArray[np.float64],
    direction: NDArray[np.float64],
    sphere: tuple[NDArray[np.float64], float],
) -> int | None:
    """Row of the nearest ghost whose pick sphere the camera ray through the click passes
    (viser reports no instance for a batched mesh, only the ray), or ``None``.

    Sphere ``i`` has centre ``p_i + R_i c s_i`` and radius ``r s_i`` (``c``, ``r`` from
    :func:`bounding_sphere`, ``s_i`` the ghost's scale); the ray hits it where the distance from
    the centre to the ray is at most the radius, in front of the camera.
    """
    if not table:
        return None
    d = np.asarray(direction, dtype=float)
    d = d / max(float(np.linalg.norm(d)), 1e-12)
    centre_local, radius = sphere
    scales = np.array([g.scale for g in table])
    rotations = quat_to_matrix(np.array([g.quaternion_wxyz for g in table]))
    centres = np.array([g.position for g in table]) + scales[:, None] * (
        rotations @ np.asarray(centre_local, dtype=float)
    )
    offset = centres - np.asarray(origin, dtype=float)
    along = offset @ d
    miss = np.linalg.norm(offset - along[:, None] * d, axis=1)
    hit = (along > 0) & (miss <= radius * scales)
    if not hit.any():
        return None
    return int(np.flatnonzero(hit)[np.argmin(along[hit])])


def ghost_nodes(table: list[Ghost], selected: int | None) -> list[Node]:
    """The batched ghost mesh, its click picker and the selected keyframe's marker."""
    colors = order_colors(len(table))
    for row, ghost in enumerate(table):
        if ghost.state != "ok":
            colors[row] = {"skipped": SKIPPED, "violating": RED, "culled": CULLED}[ghost.state]
    positions = np.array([g.position for g in table]).reshape(-1, 3)
    wxyzs = np.array([g.quaternion_wxyz for g in table]).reshape(-1, 4)
    scales = np.array([g.scale for g in table])
    keyframes = [g.keyframe for g in table]
    nodes = [
        Node(
            GHOSTS_NODE,
            "ghosts",
            opacity=GHOST_OPACITY,
            params={
                "mesh": "gripper",
                "positions": positions,
                "wxyzs": wxyzs,
                "colors": colors,
                "scales": scales,
                "keyframes": keyframes,
                "red": [g.keyframe for g in table if g.red],
            },
        ),
        Node(
            PICKER_NODE,
            "picker",
            params={"positions": positions, "wxyzs": wxyzs, "keyframes": keyframes},
        ),
    ]
    chosen = next((g for g in table if g.keyframe == selected), None)
    if chosen is not None:
        nodes.append(
            Node(
                SELECTION_NODE,
                "frame",
                position=tuple(chosen.position),  # type: ignore[arg-type]
                quaternion_wxyz=tuple(chosen.quaternion_wxyz),  # type: ignore[arg-type]
                color=SELECTED,
                params={"axes_length": 0.08, "axes_radius": 0.004, "keyframe": chosen.keyframe},
            )
        )
    return nodes


def path_node(reconstruction: Reconstruction | None) -> Node:
    """The reconstructed path, blue where it complies with its constraints, red where not."""
    if reconstruction is None or reconstruction.path is None:
        return Node(PATH_NODE, "polyline", visible=False, params={"points": np.zeros((2, 3))})
    path = reconstruction.path
    colors = np.where(path.compliant[:, None], np.array(COMPLIANT), np.array(RED))
    return Node(
        PATH_NODE,
        "polyline",
        color=COMPLIANT,
        params={
            "points": path.position,
            "colors": colors.astype(np.int64),
            "thickness": 4.0,
            "compliance": reconstruction.compliance,
        },
    )
