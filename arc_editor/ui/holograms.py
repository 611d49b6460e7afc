"""Constraint holograms: translucent purple scene nodes drawn from a constraint's own shapes.

The constraint says where (:meth:`~arc_editor.constraints.base.Constraint.hologram`: named
:mod:`~arc_editor.constraints.hologram` parts in the base frame, derived from its gizmo pose and
parameters, so the hologram, the gizmo and the classifier cannot disagree); this module says how
they look: surfaces (boxes, cylinders, cones) translucent, fans a little less, edges (lines,
arrows) nearly opaque and darker. It knows shapes, not templates.

Meshes are listed with both windings so they show from inside and outside (the renderer draws
front faces only).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arc_editor.constraints.base import Constraint
from arc_editor.constraints.hologram import Arrows, Box, Cone, Cylinder, Fan, Polyline
from arc_editor.ui.state import Node, Rgb

HOLOGRAM_COLOR: Rgb = (150, 60, 220)
EDGE_COLOR: Rgb = (120, 30, 200)
SURFACE_OPACITY = 0.35
FAN_OPACITY = 0.5
EDGE_OPACITY = 0.9
EDGE_THICKNESS = 2.0
ARROW_SHAFT_RADIUS = 0.006
ARROW_HEAD_RADIUS = 0.014
ARROW_HEAD_FRACTION = 0.3
"""Arrow head length as a fraction of the arrow's length."""


def hologram_nodes(
    constraint: Constraint,
    *,
    prefix: str,
    tool_position: ArrayLike | None = None,
    extent: float = 0.6,
) -> list[Node]:
    """The hologram of ``constraint`` as nodes named ``<prefix>/<part>``.

    Args:
        constraint: any template.
        prefix: scene-graph folder, e.g. ``/holograms/<constraint id>``.
        tool_position: the selected keyframe's tool position (m), e.g. where the Height square is
            centred and the Orientation cone's apex (see each template's ``hologram``).
        extent: length of shapes the parameters leave unbounded (m), e.g. the Height square.

    Raises:
        ValueError: non-finite ``tool_position`` or ``extent`` ≤ 0.
    """
    base = prefix.rstrip("/")
    if not math.isfinite(extent) or extent <= 0.0:
        raise ValueError(f"extent must be a finite number > 0, got {extent}")
    tool = None if tool_position is None else np.asarray(tool_position, dtype=float)
    if tool is not None and (tool.shape != (3,) or not np.all(np.isfinite(tool))):
        raise ValueError(f"tool_position must be 3 finite numbers, got {tool}")
    return [
        _DRAW[type(part)](part, f"{base}/{part.name}") for part in constraint.hologram(tool, extent)
    ]


# --------------------------------------------------------------------------- helpers


def _vec(v: NDArray[np.float64]) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))


def _quat(q: NDArray[np.float64]) -> tuple[float, float, float, float]:
    return (float(q[0]), float(q[1]), float(q[2]), float(q[3]))


def _two_sided(faces: NDArray[np.int64]) -> NDArray[np.int64]:
    return np.concatenate([faces, faces[:, ::-1]])


def _fan_mesh(
    center: NDArray[np.float64], rim: NDArray[np.float64]
) -> tuple[list[list[float]], list[list[int]]]:
    """Triangles (center, rim[i], rim[i+1]) — an open cone or a flat sector, both windings."""
    vertices = np.vstack([center[None], rim])
    index = np.arange(1, len(rim))
    faces = np.stack([np.zeros_like(index), index, index + 1], axis=1)
    return vertices.tolist(), _two_sided(faces).tolist()


# --------------------------------------------------------------------------- shapes


def _box(part: Box, name: str) -> Node:
    return Node(
        name,
        "box",
        position=_vec(part.center),
        quaternion_wxyz=_quat(part.quaternion_wxyz),
        color=HOLOGRAM_COLOR,
        opacity=SURFACE_OPACITY,
        params={"dimensions": list(part.dimensions)},
    )


def _cylinder(part: Cylinder, name: str) -> Node:
    return Node(
        name,
        "cylinder",
        position=_vec(part.center),
        quaternion_wxyz=_quat(part.quaternion_wxyz),
        color=HOLOGRAM_COLOR,
        opacity=SURFACE_OPACITY,
        params={"radius": part.radius, "height": part.height},
    )


def _polyline(part: Polyline, name: str) -> Node:
    return Node(
        name,
        "polyline",
        color=EDGE_COLOR,
        opacity=EDGE_OPACITY,
        params={"points": np.asarray(part.points).tolist(), "thickness": EDGE_THICKNESS},
    )


def _arrows(part: Arrows, name: str) -> Node:
    return Node(
        name,
        "arrows",
        color=EDGE_COLOR,
        opacity=1.0,
        params={
            "points": np.asarray(part.segments).tolist(),
            "shaft_radius": ARROW_SHAFT_RADIUS,
            "head_radius": ARROW_HEAD_RADIUS,
            "head_length": ARROW_HEAD_FRACTION * part.length,
        },
    )


def _cone(part: Cone, name: str) -> Node:
    vertices, faces = _fan_mesh(part.apex, part.rim)
    return Node(
        name,
        "mesh",
        color=HOLOGRAM_COLOR,
        opacity=SURFACE_OPACITY,
        params={"vertices": vertices, "faces": faces},
    )


def _fan(part: Fan, name: str) -> Node:
    vertices, faces = _fan_mesh(part.apex, part.arc)
    return Node(
        name,
        "mesh",
        color=HOLOGRAM_COLOR,
        opacity=FAN_OPACITY,
        params={"vertices": vertices, "faces": faces},
    )


_DRAW: dict[type, Callable[[Any, str], Node]] = {
    Box: _box,
    Cylinder: _cylinder,
    Polyline: _polyline,
    Arrows: _arrows,
    Cone: _cone,
    Fan: _fan,
}
"""Shape type → the node that draws it."""
