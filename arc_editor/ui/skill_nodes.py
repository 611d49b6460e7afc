"""Scene-state nodes of a skill: keyframe ghosts, their picker, the selection and the preview path.

Ghosts (thesis §3.2): one gripper mesh per keyframe at its reconstructed waypoint, coloured by
order from green to gray, **bright red** when the waypoint violates a constraint the *draft*
applies to that keyframe (so applying a constraint turns ghosts red before the rebuild), or when
the keyframe has no valid waypoint at all (then the ghost sits at its most likely demonstration
configuration). Boundary keyframes are drawn 1.3× larger. Culled keyframes are not drawn. All
ghosts are one batched mesh: a rebuild changes only poses and colours.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from arc_editor.lfd.editing import SkillEditor
from arc_editor.lfd.keyframe_model import check_configurations
from arc_editor.lfd.reconstruction import Reconstruction
from arc_editor.ui.state import Node, Rgb

GHOSTS_NODE = "/skill/ghosts"
PICKER_NODE = "/skill/picker"
SELECTION_NODE = "/skill/selected"
PATH_NODE = "/skill/path"

GREEN: Rgb = (40, 190, 70)
GRAY: Rgb = (150, 150, 150)
RED: Rgb = (255, 0, 0)
SELECTED: Rgb = (255, 200, 0)
COMPLIANT: Rgb = (40, 170, 255)
BOUNDARY_SCALE = 1.3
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

    @property
    def red(self) -> bool:
        return bool(self.violates)

    def describe(self) -> str:
        constraints = ", ".join(self.constraints) or "none"
        problem = f" — **violates {', '.join(self.violates)}**" if self.violates else ""
        return (
            f"keyframe **{self.keyframe}** ({self.kind}), constraints: {constraints}, "
            f"feasibility {self.feasibility:.0%} of its samples satisfy them{problem}"
        )


def order_colors(count: int) -> NDArray[np.int64]:
    """The green → gray gradient over ``count`` keyframes in order."""
    if count == 0:
        return np.zeros((0, 3), dtype=np.int64)
    t = np.linspace(0.0, 1.0, count)[:, None]
    return np.round((1 - t) * np.array(GREEN) + t * np.array(GRAY)).astype(np.int64)


def ghosts(editor: SkillEditor) -> list[Ghost]:
    """Every non-culled keyframe with its waypoint (or fallback pose) and violations."""
    model, draft, robot = editor.model, editor.draft, editor.robot
    reconstruction = editor.reconstruction
    by_keyframe = {w.keyframe: w for w in reconstruction.waypoints} if reconstruction else {}
    result = []
    for keyframe in model.keyframes:
        if keyframe.status == "culled":
            continue
        waypoint = by_keyframe.get(keyframe.index)
        if waypoint is not None:
            q = waypoint.q
        else:
            scores = keyframe.kde(model.params.bandwidth).score_samples(keyframe.data)
            q = keyframe.data[int(np.argmax(scores))]
        ids = draft.assignments.get(keyframe.index, keyframe.constraint_ids) & set(
            draft.constraints
        )
        validity = check_configurations(robot, draft.constraints, ids, q[None, :])
        violates = [name for name, count in validity.violations.items() if count]
        if waypoint is None:
            violates.append("no valid sample")
        position, quaternion = robot.fk_pose(q)
        result.append(
            Ghost(
                keyframe.index,
                keyframe.kind,
                keyframe.status,
                tuple(sorted(ids)),
                keyframe.feasibility,
                q,
                position,
                quaternion,
                waypoint is not None,
                tuple(violates),
            )
        )
    return result


def ghost_nodes(table: list[Ghost], selected: int | None) -> list[Node]:
    """The batched ghost mesh, its click picker and the selected keyframe's marker."""
    colors = order_colors(len(table))
    for row, ghost in enumerate(table):
        if ghost.red:
            colors[row] = RED
    positions = np.array([g.position for g in table]).reshape(-1, 3)
    wxyzs = np.array([g.quaternion_wxyz for g in table]).reshape(-1, 4)
    scales = np.array([BOUNDARY_SCALE if g.kind == "boundary" else 1.0 for g in table])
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
