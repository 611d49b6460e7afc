"""Draw a :class:`~arc_editor.ui.state.SceneState` with viser, redrawing only what changed.

The renderer owns the viser handles; the rest of the program only edits the scene state and calls
:meth:`ViserRenderer.sync`. Pose and visibility changes are applied to existing handles; a change of
shape or colour replaces the handle.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
import viser
from viser.extras import ViserUrdf

from arc_editor.robot.assets import finger_position
from arc_editor.ui.state import Node, SceneState

if TYPE_CHECKING:
    from arc_editor.robot import Sawyer


POSE_PARAMS: dict[str, tuple[str, ...]] = {
    "robot": ("q", "gripper"),
    "ghosts": ("positions", "wxyzs", "colors", "scales", "keyframes", "red"),
    "picker": ("positions", "wxyzs", "keyframes"),
}
"""Per kind, the params a redraw applies to the existing handle instead of replacing it."""


class Pick(NamedTuple):
    """A click in the 3D view: the batch instance (for batched axes), the camera ray, shift."""

    instance: int | None
    ray_origin: tuple[float, ...]
    ray_direction: tuple[float, ...]
    extend: bool


class ViserRenderer:
    """Keeps a viser server's scene equal to a scene state."""

    def __init__(self, server: viser.ViserServer, robot: Sawyer) -> None:
        self.server = server
        self.robot = robot
        self._handles: dict[str, Any] = {}
        self._drawn: dict[str, Node] = {}
        self._urdfs: dict[str, ViserUrdf] = {}
        self._lock = threading.Lock()
        self.draw_count = 0
        self.pick_handlers: dict[str, Callable[[str, Pick], None]] = {}
        """Node name, or a prefix ending in ``/`` → called with (node name, :class:`Pick`) when
        that node (or one below the prefix) is clicked in the 3D view."""
        self._gripper: tuple[np.ndarray, np.ndarray] | None = None

    def sync(self, state: SceneState) -> int:
        """Bring the viser scene in line with ``state``; returns the number of nodes touched."""
        with self._lock:
            wanted = state.nodes
            touched = 0
            for name in [n for n in self._drawn if n not in wanted]:
                self._remove(name)
                touched += 1
            for name, node in wanted.items():
                old = self._drawn.get(name)
                if old is node:
                    continue
                if old is not None and self._same_shape(old, node):
                    self._move(node)
                else:
                    if old is not None:
                        self._remove(name)
                    self._create(node)
                    self._clickable(name)
                self._drawn[name] = node
                touched += 1
            self.draw_count += touched
            return touched

    def _clickable(self, name: str) -> None:
        """Route clicks on node ``name`` to its pick handler (exact name, else longest prefix)."""
        prefixes = [k for k in self.pick_handlers if k.endswith("/") and name.startswith(k)]
        key = name if name in self.pick_handlers else max(prefixes, key=len, default=None)
        handle = self._handles.get(name)
        if key is None or handle is None or not hasattr(handle, "on_click"):
            return
        callback = self.pick_handlers[key]

        async def clicked(event: Any) -> None:  # in viser's event loop: clicks stay in order
            modifier = str(event.modifier or "")
            callback(
                name,
                Pick(
                    None if event.instance_index is None else int(event.instance_index),
                    tuple(float(v) for v in event.ray_origin),
                    tuple(float(v) for v in event.ray_direction),
                    "shift" in modifier.split("+"),
                ),
            )

        handle.on_click(clicked)
        # viser matches modifiers exactly: a plain callback never sees a shift-click
        handle.on_click(modifier="shift")(clicked)

    @staticmethod
    def _same_shape(old: Node, new: Node) -> bool:
        return old.same_look(new, ignore=POSE_PARAMS.get(new.kind, ()))

    def _move(self, node: Node) -> None:
        if node.kind == "robot":
            self._pose_robot(node)
            return
        handle = self._handles[node.name]
        if node.kind in ("ghosts", "picker"):
            self._update_batch(handle, node)
        handle.position = node.position
        handle.wxyz = node.quaternion_wxyz
        handle.visible = node.visible

    def _remove(self, name: str) -> None:
        self._drawn.pop(name, None)
        # A robot's meshes live below its root frame: removing the root removes them all.
        self._urdfs.pop(name, None)
        handle = self._handles.pop(name, None)
        if handle is not None:
            handle.remove()

    def _pose_robot(self, node: Node) -> None:
        urdf = self._urdfs[node.name]
        q = np.asarray(node.params.get("q", np.zeros(7)), dtype=float)
        finger = finger_position(float(node.params.get("gripper", 0.0)))
        urdf.update_cfg(np.r_[q, finger])
        root = self._handles[node.name]
        root.position = node.position
        root.wxyz = node.quaternion_wxyz
        root.visible = node.visible

    def gripper_mesh(self) -> tuple[np.ndarray, np.ndarray]:
        """Vertices and faces of the ghost gripper (built once from the drawing model)."""
        if self._gripper is None:
            from arc_editor.robot.display import gripper_mesh

            mesh = gripper_mesh(self.robot.urdf)
            self._gripper = (
                np.asarray(mesh.vertices, dtype=np.float32),
                np.asarray(mesh.faces, dtype=np.uint32),
            )
        return self._gripper

    @staticmethod
    def _update_batch(handle: Any, node: Node) -> None:
        p = node.params
        handle.batched_positions = np.asarray(p["positions"], dtype=np.float32).reshape(-1, 3)
        handle.batched_wxyzs = np.asarray(p["wxyzs"], dtype=np.float32).reshape(-1, 4)
        if node.kind == "ghosts":
            handle.batched_colors = np.asarray(p["colors"], dtype=np.uint8).reshape(-1, 3)
            handle.batched_scales = np.asarray(p["scales"], dtype=np.float32)
        handle.visible = node.visible

    def _create(self, node: Node) -> None:
        scene = self.server.scene
        common = {"position": node.position, "wxyz": node.quaternion_wxyz, "visible": node.visible}
        opacity = None if node.opacity >= 1.0 else node.opacity
        p = node.params
        if node.kind == "robot":
            root = scene.add_frame(node.name, show_axes=False, **common)
            self._handles[node.name] = root
            override = (
                None
                if node.opacity >= 1.0 and not p.get("tint")
                else (
                    *[c / 255 for c in node.color],
                    node.opacity,
                )
            )
            self._urdfs[node.name] = ViserUrdf(
                self.server,
                self.robot.urdf,
                root_node_name=node.name,
                mesh_color_override=override,
            )
            self._pose_robot(node)
        elif node.kind == "box":
            self._handles[node.name] = scene.add_box(
                node.name,
                color=node.color,
                dimensions=tuple(p["dimensions"]),
                opacity=opacity,
                **common,
            )
        elif node.kind == "cylinder":
            self._handles[node.name] = scene.add_cylinder(
                node.name,
                radius=float(p["radius"]),
                height=float(p["height"]),
                color=node.color,
                opacity=opacity,
                **common,
            )
        elif node.kind == "sphere":
            self._handles[node.name] = scene.add_icosphere(
                node.name, radius=float(p["radius"]), color=node.color, opacity=opacity, **common
            )
        elif node.kind == "mesh":
            self._handles[node.name] = scene.add_mesh_simple(
                node.name,
                vertices=np.asarray(p["vertices"], dtype=np.float32),
                faces=np.asarray(p["faces"], dtype=np.uint32),
                color=node.color,
                opacity=opacity,
                **common,
            )
        elif node.kind == "polyline":
            points = np.asarray(p["points"], dtype=np.float32)
            segments = np.stack([points[:-1], points[1:]], axis=1)
            colors = p.get("colors")
            seg_colors: Any = (
                np.asarray(colors, dtype=np.uint8)[:-1, None, :].repeat(2, axis=1)
                if colors is not None
                else node.color
            )
            self._handles[node.name] = scene.add_line_segments(
                node.name,
                points=segments,
                colors=seg_colors,
                thickness=float(p.get("thickness", 3.0)),
                thickness_units="screen",
                **common,
            )
        elif node.kind == "arrows":
            self._handles[node.name] = scene.add_arrows(
                node.name,
                points=np.asarray(p["points"], dtype=np.float32).reshape(-1, 2, 3),
                colors=node.color,
                shaft_radius=float(p.get("shaft_radius", 0.005)),
                head_radius=float(p.get("head_radius", 0.012)),
                head_length=float(p.get("head_length", 0.03)),
                **common,
            )
        elif node.kind == "ghosts":
            vertices, faces = self.gripper_mesh()
            self._handles[node.name] = scene.add_batched_meshes_simple(
                node.name,
                vertices=vertices,
                faces=faces,
                batched_wxyzs=np.asarray(p["wxyzs"], dtype=np.float32).reshape(-1, 4),
                batched_positions=np.asarray(p["positions"], dtype=np.float32).reshape(-1, 3),
                batched_scales=np.asarray(p["scales"], dtype=np.float32),
                batched_colors=np.asarray(p["colors"], dtype=np.uint8).reshape(-1, 3),
                opacity=opacity,
                cast_shadow=False,  # ghosts are holograms: no shadow pass for 100+ instances
                receive_shadow=False,
                visible=node.visible,
            )
        elif node.kind == "picker":
            handle = scene.add_batched_axes(
                node.name,
                batched_wxyzs=np.asarray(p["wxyzs"], dtype=np.float32).reshape(-1, 4),
                batched_positions=np.asarray(p["positions"], dtype=np.float32).reshape(-1, 3),
                axes_length=0.02,
                axes_radius=0.003,
                visible=node.visible,
            )
            self._handles[node.name] = handle
        elif node.kind == "frame":
            self._handles[node.name] = scene.add_frame(
                node.name,
                axes_length=float(p.get("axes_length", 0.1)),
                axes_radius=float(p.get("axes_radius", 0.005)),
                **common,
            )
        elif node.kind == "label":
            self._handles[node.name] = scene.add_label(node.name, text=str(p["text"]), **common)
        elif node.kind == "grid":
            self._handles[node.name] = scene.add_grid(
                node.name,
                width=float(p.get("width", 4.0)),
                height=float(p.get("height", 4.0)),
                cell_size=float(p.get("cell_size", 0.1)),
                section_size=float(p.get("section_size", 0.5)),
                **common,
            )
        else:  # pragma: no cover - NodeKind is closed
            raise ValueError(f"cannot draw node kind {node.kind!r}")
