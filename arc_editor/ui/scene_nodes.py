"""Scene-state nodes for the robot, the scene and demonstrations (what each looks like).

Pure functions from core objects to :class:`~arc_editor.ui.state.Node` values: the controller
puts them into the scene state, the renderer draws them, snapshot tests compare them.
"""

from __future__ import annotations

import re

import numpy as np
from numpy.typing import ArrayLike

from arc_editor.demos.model import Demonstration
from arc_editor.scene import Scene
from arc_editor.scene.model import Pose, colour_rgba
from arc_editor.ui.state import Node, Rgb

ROBOT_NODE = "/robot"
MAX_PATH_POINTS = 400
"""A demonstration path is drawn with at most this many points (uniformly decimated)."""

DEMO_PALETTE: tuple[Rgb, ...] = (
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
)


def _rgb_opacity(colour: str) -> tuple[Rgb, float]:
    r, g, b, a = colour_rgba(colour)
    return (round(r * 255), round(g * 255), round(b * 255)), round(a, 6)


def _placed(name: str, kind: str, pose: Pose, colour: str, **params: object) -> Node:
    rgb, opacity = _rgb_opacity(colour)
    return Node(
        name=name,
        kind=kind,  # type: ignore[arg-type]
        position=tuple(pose.position),  # type: ignore[arg-type]
        quaternion_wxyz=tuple(pose.quaternion_wxyz),  # type: ignore[arg-type]
        color=rgb,
        opacity=opacity,
        params=dict(params),
    )


def _primitive_params(shape: str, size: tuple[float, ...]) -> tuple[str, dict[str, object]]:
    if shape == "box":
        return "box", {"dimensions": list(size[:3])}
    if shape == "cylinder":
        return "cylinder", {"radius": size[0], "height": size[1]}
    if shape == "sphere":
        return "sphere", {"radius": size[0]}
    raise ValueError(f"no primitive for shape {shape!r}")


def scene_nodes(scene: Scene) -> list[Node]:
    """Ground grid, table, task items, obstacles (hidden when disabled) and labelled points."""
    nodes = [
        Node(
            "/scene/grid",
            "grid",
            position=(0.0, 0.0, _floor_z(scene)),
            params={"width": 4.0, "height": 4.0, "cell_size": 0.1, "section_size": 0.5},
        )
    ]
    if scene.table is not None:
        table = scene.table
        nodes.append(
            _placed("/scene/table", "box", table.pose, table.colour, dimensions=list(table.size))
        )
    for item in scene.objects:
        kind, params = _primitive_params(item.shape, item.size)
        nodes.append(
            _placed(
                f"/scene/objects/{item.name}",
                kind,
                item.pose,
                item.colour,
                item_kind=item.kind,
                collision=item.collision,
                **params,
            )
        )
    for obstacle in scene.obstacles:
        if obstacle.shape == "mesh":
            mesh = obstacle.trimesh()
            node = _placed(
                f"/scene/obstacles/{obstacle.name}",
                "mesh",
                obstacle.pose,
                obstacle.colour,
                vertices=np.asarray(mesh.vertices).tolist(),
                faces=np.asarray(mesh.faces).tolist(),
                enabled=obstacle.enabled,
            )
        else:
            kind, params = _primitive_params(obstacle.shape, obstacle.size)
            node = _placed(
                f"/scene/obstacles/{obstacle.name}",
                kind,
                obstacle.pose,
                obstacle.colour,
                enabled=obstacle.enabled,
                **params,
            )
        nodes.append(_with_visibility(node, obstacle.enabled))
    for point in scene.points.values():
        nodes.append(
            Node(
                f"/scene/points/{point.name}",
                "label",
                position=tuple(point.position),  # type: ignore[arg-type]
                params={"text": point.name},
            )
        )
    return nodes


def _with_visibility(node: Node, visible: bool) -> Node:
    from dataclasses import replace

    return replace(node, visible=visible)


def _floor_z(scene: Scene) -> float:
    if scene.table is None:
        return 0.0
    return scene.table.pose.position[2] - scene.table.size[2] / 2.0


def demo_color(index: int) -> Rgb:
    return DEMO_PALETTE[index % len(DEMO_PALETTE)]


def demo_path_name(index: int, name: str) -> str:
    """Scene-state name of demonstration ``index``'s tool path (``name`` made path-safe)."""
    return f"/demos/{index:02d}_{re.sub(r'[^A-Za-z0-9_.-]', '_', name)}/path"


def demo_path_node(demo: Demonstration, index: int, *, name: str | None = None) -> Node:
    """The tool path of demonstration ``index`` (called ``name``, default its own) as a
    polyline in its palette colour."""
    label = demo.name if name is None else name
    points = demo.positions
    if len(points) > MAX_PATH_POINTS:
        keep = np.unique(np.linspace(0, len(points) - 1, MAX_PATH_POINTS).round().astype(int))
        points = points[keep]
    return Node(
        name=demo_path_name(index, label),
        kind="polyline",
        color=demo_color(index),
        params={"points": points, "thickness": 3.0, "demo": label},
    )


def robot_node(q: ArrayLike, gripper: float) -> Node:
    """The Sawyer at joint angles ``q`` with the gripper ``gripper`` metres open."""
    return Node(ROBOT_NODE, "robot", params={"q": np.asarray(q, dtype=float), "gripper": gripper})
