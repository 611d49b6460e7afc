"""The plain scene-state model the editor renders.

Everything the browser shows is first described here, as serialisable nodes, and only then drawn
by :mod:`arc_editor.ui.render`. Tests compare this state (``arc-editor snapshot``) without a
browser, and the renderer only ever reads it.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np

from arc_editor.fileio import atomic_write_json

NodeKind = Literal[
    "robot",
    "box",
    "cylinder",
    "sphere",
    "mesh",
    "polyline",
    "arrows",
    "frame",
    "label",
    "grid",
    "ghosts",
    "picker",
]
Rgb = tuple[int, int, int]

SNAPSHOT_SCHEMA = "arc-editor/scene-state"
SNAPSHOT_VERSION = 1
DEFAULT_DECIMALS = 6


def _plain(value: Any, decimals: int) -> Any:
    """Convert numpy values and tuples into JSON types, rounding floats for stable snapshots."""
    if isinstance(value, np.ndarray):
        return _plain(value.tolist(), decimals)
    if isinstance(value, (np.floating, float)):
        number = float(value)
        if not math.isfinite(number):
            raise ValueError(f"non-finite number {number} in scene state")
        rounded = round(number, decimals)
        return 0.0 if rounded == 0 else rounded
    if isinstance(value, (np.integer, int)) and not isinstance(value, bool):
        return int(value)
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, dict):
        return {str(k): _plain(v, decimals) for k, v in sorted(value.items())}
    if isinstance(value, (list, tuple)):
        return [_plain(v, decimals) for v in value]
    return value


def values_equal(a: Any, b: Any) -> bool:
    """Equality that also works for numpy arrays nested in dicts and lists."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return bool(np.array_equal(np.asarray(a), np.asarray(b)))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(values_equal(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(values_equal(x, y) for x, y in zip(a, b, strict=True))
    return bool(a == b)


@dataclass(frozen=True, eq=False)
class Node:
    """One drawable thing.

    ``name`` is its scene-graph path (``/scene/obstacles/box``). ``params`` holds what is specific
    to the kind: box ``dimensions``; cylinder ``radius``, ``height`` (along local z); sphere
    ``radius``; mesh ``vertices``/``faces`` or ``source``; polyline ``points`` (N, 3) and
    ``thickness``; robot ``q`` (7) and ``gripper`` (m); label ``text``.
    """

    name: str
    kind: NodeKind
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    quaternion_wxyz: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    color: Rgb = (200, 200, 200)
    opacity: float = 1.0
    visible: bool = True
    params: dict[str, Any] = field(default_factory=dict)

    def same_look(self, other: Node, *, ignore: tuple[str, ...] = ()) -> bool:
        """Same kind, colour, opacity and params (except ``ignore``): only a pose changed."""
        mine = {k: v for k, v in self.params.items() if k not in ignore}
        theirs = {k: v for k, v in other.params.items() if k not in ignore}
        return (
            self.kind == other.kind
            and self.color == other.color
            and self.opacity == other.opacity
            and values_equal(mine, theirs)
        )

    def to_dict(self, decimals: int = DEFAULT_DECIMALS) -> dict[str, Any]:
        return {
            "name": self.name,
            "kind": self.kind,
            "position": _plain(self.position, decimals),
            "quaternion_wxyz": _plain(self.quaternion_wxyz, decimals),
            "color": list(self.color),
            "opacity": _plain(self.opacity, decimals),
            "visible": self.visible,
            "params": _plain(self.params, decimals),
        }


class SceneState:
    """An ordered set of nodes plus the GUI's own state (selected demo, playback frame, …).

    ``revision`` increases on every change, so a renderer can tell whether to redraw.
    """

    def __init__(self) -> None:
        self._nodes: dict[str, Node] = {}
        self.gui: dict[str, Any] = {}
        self.revision = 0

    @property
    def nodes(self) -> dict[str, Node]:
        return dict(self._nodes)

    def __contains__(self, name: str) -> bool:
        return name in self._nodes

    def __getitem__(self, name: str) -> Node:
        return self._nodes[name]

    def put(self, node: Node) -> None:
        """Add ``node`` or replace the node of the same name."""
        self._nodes[node.name] = node
        self.revision += 1

    def update(self, name: str, **changes: Any) -> Node:
        """Replace fields of node ``name`` (``params`` entries are merged, not replaced)."""
        node = self._nodes[name]
        if "params" in changes:
            changes["params"] = {**node.params, **changes["params"]}
        new = replace(node, **changes)
        self._nodes[name] = new
        self.revision += 1
        return new

    def remove(self, name: str) -> None:
        """Remove ``name`` and every node below it in the scene graph."""
        doomed = [n for n in self._nodes if n == name or n.startswith(name.rstrip("/") + "/")]
        for n in doomed:
            del self._nodes[n]
        self.revision += 1

    def set_gui(self, **values: Any) -> None:
        self.gui.update(values)
        self.revision += 1

    def to_dict(self, decimals: int = DEFAULT_DECIMALS) -> dict[str, Any]:
        """Deterministic plain-JSON form: nodes sorted by name, floats rounded."""
        return {
            "schema": SNAPSHOT_SCHEMA,
            "version": SNAPSHOT_VERSION,
            "nodes": [self._nodes[name].to_dict(decimals) for name in sorted(self._nodes)],
            "gui": _plain(self.gui, decimals),
        }

    def to_json(self, decimals: int = DEFAULT_DECIMALS) -> str:
        return json.dumps(self.to_dict(decimals), indent=1, sort_keys=True)

    def save(self, path: str | Path, decimals: int = DEFAULT_DECIMALS) -> Path:
        return atomic_write_json(path, self.to_dict(decimals))
