"""Constraint holograms: translucent purple scene nodes drawn from a constraint object itself.

Every shape is derived from the constraint's :meth:`~arc_editor.constraints.base.Constraint.
gizmo_pose` and parameters, so the hologram, the gizmo and the classifier cannot disagree:

* **Height** — a thin square on the plane :math:`x \\cdot n = h` (under/over the tool when its
  position is known), its outline, and arrows from the plane toward the allowed side
  (:math:`+n` for ``"above"``, :math:`-n` for ``"below"``).
* **Orientation** — an open cone with its apex at the tool, axis :math:`r = R_{ref} a` and
  half-angle :math:`\\theta_{max}`: the ring is :math:`o + L(\\cos\\theta_{max}\\,r +
  \\sin\\theta_{max}(\\cos\\phi\\,e_1 + \\sin\\phi\\,e_2))` with slant length :math:`L`, so
  :math:`\\operatorname{atan2}(\\text{radius}, \\text{axial length}) = \\theta_{max}` for any
  angle in (0°, 180°); with ``max_twist_deg`` a flat fan of :math:`\\pm\\varphi_{max}` about
  :math:`r` starting from the reference tool frame's perpendicular axis.
* **Over-under** — a cylinder of the validity radius about the axis through the centre, spanning
  ``height_min`` … ``height_max`` (or ``extent`` where a bound is unset), and its axis line.

Meshes are listed with both windings so they show from inside and outside (the renderer draws
front faces only).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arc_editor.constraints.base import Constraint, axis_vector
from arc_editor.constraints.height import HeightConstraint
from arc_editor.constraints.orientation import OrientationConstraint
from arc_editor.constraints.over_under import OverUnderConstraint
from arc_editor.geometry import quat_to_matrix
from arc_editor.ui.state import Node, Rgb

HOLOGRAM_COLOR: Rgb = (150, 60, 220)
EDGE_COLOR: Rgb = (120, 30, 200)
SURFACE_OPACITY = 0.35
FAN_OPACITY = 0.5
EDGE_OPACITY = 0.9
PLANE_THICKNESS = 0.002
ARROW_LENGTH_FRACTION = 0.2
"""Arrow length as a fraction of ``extent``."""
CONE_LENGTH = 0.15
"""Slant length of the orientation cone (m)."""
FAN_RADIUS = 0.08
CONE_SEGMENTS = 48
FAN_MAX_SEGMENTS = 48
EDGE_THICKNESS = 2.0


def hologram_nodes(
    constraint: Constraint,
    *,
    prefix: str,
    tool_position: ArrayLike | None = None,
    extent: float = 0.6,
) -> list[Node]:
    """The hologram of ``constraint`` as nodes named ``<prefix>/<part>``.

    Args:
        constraint: a Height, Orientation or Over-under constraint.
        prefix: scene-graph folder, e.g. ``/holograms/<constraint id>``.
        tool_position: the selected keyframe's tool position (m); centres the Height square and
            is the Orientation cone's apex (the origin when ``None``).
        extent: side of the Height square and length of an unbounded Over-under cylinder (m).

    Raises:
        ValueError: non-finite ``tool_position``, ``extent`` ≤ 0, or an unknown template.
    """
    base = prefix.rstrip("/")
    if not math.isfinite(extent) or extent <= 0.0:
        raise ValueError(f"extent must be a finite number > 0, got {extent}")
    tool = None if tool_position is None else np.asarray(tool_position, dtype=float)
    if tool is not None and (tool.shape != (3,) or not np.all(np.isfinite(tool))):
        raise ValueError(f"tool_position must be 3 finite numbers, got {tool}")
    if isinstance(constraint, HeightConstraint):
        return _height(constraint, base, tool, extent)
    if isinstance(constraint, OrientationConstraint):
        return _orientation(constraint, base, np.zeros(3) if tool is None else tool)
    if isinstance(constraint, OverUnderConstraint):
        return _over_under(constraint, base, extent)
    raise ValueError(f"no hologram for template {constraint.template!r}")


# --------------------------------------------------------------------------- helpers


def _vec(v: NDArray[np.float64]) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))


def _quat(q: NDArray[np.float64]) -> tuple[float, float, float, float]:
    return (float(q[0]), float(q[1]), float(q[2]), float(q[3]))


def perpendicular_basis(n: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Unit :math:`e_1, e_2` with :math:`(e_1, e_2, n)` right-handed and orthonormal."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = helper - (helper @ n) * n
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(n, e1)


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


# --------------------------------------------------------------------------- templates


def _height(
    c: HeightConstraint, base: str, tool: NDArray[np.float64] | None, extent: float
) -> list[Node]:
    position, quat = c.gizmo_pose()
    normal = axis_vector(c.axis)
    if tool is not None:  # the tool projected onto the plane x·n = h
        position = tool - (tool @ normal - c.reference_height) * normal
    rotation = quat_to_matrix(quat)
    e1, e2 = rotation[:, 0], rotation[:, 1]
    half = extent / 2.0
    corners = [
        position + sx * half * e1 + sy * half * e2
        for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))
    ]
    outline = np.array([*corners, corners[0]])
    length = ARROW_LENGTH_FRACTION * extent
    offsets = [(0.0, 0.0), (-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)]
    starts = np.array([position + half * (ox * e1 + oy * e2) for ox, oy in offsets])
    arrows = np.stack([starts, starts + c.sign * length * normal], axis=1)
    return [
        Node(
            f"{base}/plane",
            "box",
            position=_vec(position),
            quaternion_wxyz=_quat(quat),
            color=HOLOGRAM_COLOR,
            opacity=SURFACE_OPACITY,
            params={"dimensions": [extent, extent, PLANE_THICKNESS]},
        ),
        Node(
            f"{base}/outline",
            "polyline",
            color=EDGE_COLOR,
            opacity=EDGE_OPACITY,
            params={"points": outline.tolist(), "thickness": EDGE_THICKNESS},
        ),
        Node(
            f"{base}/arrows",
            "arrows",
            color=EDGE_COLOR,
            opacity=1.0,
            params={
                "points": arrows.tolist(),
                "shaft_radius": 0.006,
                "head_radius": 0.014,
                "head_length": 0.3 * length,
            },
        ),
    ]


def _orientation(c: OrientationConstraint, base: str, apex: NDArray[np.float64]) -> list[Node]:
    axis = c.reference_axis
    axis = axis / np.linalg.norm(axis)
    e1, e2 = perpendicular_basis(axis)
    phi = np.linspace(0.0, 2.0 * np.pi, CONE_SEGMENTS + 1)  # closed ring: last = first
    ring_dirs = np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2
    alpha = c.max_angle
    rim = apex + CONE_LENGTH * (math.cos(alpha) * axis + math.sin(alpha) * ring_dirs)
    vertices, faces = _fan_mesh(apex, rim)
    nodes = [
        Node(
            f"{base}/cone",
            "mesh",
            color=HOLOGRAM_COLOR,
            opacity=SURFACE_OPACITY,
            params={"vertices": vertices, "faces": faces},
        ),
        Node(
            f"{base}/rim",
            "polyline",
            color=EDGE_COLOR,
            opacity=EDGE_OPACITY,
            params={"points": rim.tolist(), "thickness": EDGE_THICKNESS},
        ),
    ]
    if c.max_twist is not None:
        # twist φ turns the reference tool frame about a, i.e. the world frame about r = R_ref a
        tool_axis = axis_vector(c.axis)
        start_local, _ = perpendicular_basis(tool_axis / np.linalg.norm(tool_axis))
        start = quat_to_matrix(np.asarray(c.reference_quaternion_wxyz)) @ start_local
        side = np.cross(axis, start)
        count = max(2, min(FAN_MAX_SEGMENTS, math.ceil(2.0 * c.max_twist / math.radians(7.5))))
        angles = np.linspace(-c.max_twist, c.max_twist, count + 1)
        arc = apex + FAN_RADIUS * (np.cos(angles)[:, None] * start + np.sin(angles)[:, None] * side)
        fan_vertices, fan_faces = _fan_mesh(apex, arc)
        nodes.append(
            Node(
                f"{base}/fan",
                "mesh",
                color=HOLOGRAM_COLOR,
                opacity=FAN_OPACITY,
                params={"vertices": fan_vertices, "faces": fan_faces},
            )
        )
    return nodes


def _over_under(c: OverUnderConstraint, base: str, extent: float) -> list[Node]:
    center, quat = c.gizmo_pose()
    normal = axis_vector(c.axis)
    low, high = c.height_min, c.height_max
    if low is None and high is None:
        low, high = -extent / 2.0, extent / 2.0
    elif low is None:
        low = high - extent  # type: ignore[operator]
    elif high is None:
        high = low + extent
    assert low is not None and high is not None
    middle = center + 0.5 * (low + high) * normal
    return [
        Node(
            f"{base}/cylinder",
            "cylinder",
            position=_vec(middle),
            quaternion_wxyz=_quat(quat),
            color=HOLOGRAM_COLOR,
            opacity=SURFACE_OPACITY,
            params={"radius": c.radius, "height": high - low},
        ),
        Node(
            f"{base}/axis",
            "polyline",
            color=EDGE_COLOR,
            opacity=EDGE_OPACITY,
            params={
                "points": [_vec(center + low * normal), _vec(center + high * normal)],
                "thickness": EDGE_THICKNESS,
            },
        ),
    ]
