"""The scene as frozen dataclasses: what the GUI draws and the collision checker avoids.

Everything is in the robot base frame (``right_arm_base_link``), metres, quaternions (w, x, y, z).
Scenes are immutable so that a scene can be shared between threads and used as a cache key
(:meth:`arc_editor.robot.collision.CollisionWorld.for_scene` keys its worlds by scene value); the
GUI edits by making a changed copy (:meth:`Scene.with_obstacle_enabled`).
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

import numpy as np
import trimesh

from arc_editor.scene.schema import IDENTITY_QUATERNION, OBJECT_GEOMETRY
from arc_editor.scene.shapes import CollisionShape

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]


@dataclass(frozen=True)
class Pose:
    """A rigid pose in the robot base frame."""

    position: Vec3 = (0.0, 0.0, 0.0)
    quaternion_wxyz: Quat = IDENTITY_QUATERNION

    @property
    def is_identity(self) -> bool:
        """Whether this is the identity pose (up to float noise)."""
        return bool(
            np.allclose(self.position, 0.0, atol=1e-9)
            and np.allclose(np.abs(self.quaternion_wxyz), IDENTITY_QUATERNION, atol=1e-9)
        )


def colour_rgba(colour: str) -> tuple[float, float, float, float]:
    """``"#rrggbb[aa]"`` → (r, g, b, a) in [0, 1] (viser and trimesh want numbers)."""
    digits = colour.lstrip("#")
    if len(digits) == 6:
        digits += "ff"
    r, g, b, a = (int(digits[i : i + 2], 16) / 255.0 for i in range(0, 8, 2))
    return (r, g, b, a)


@dataclass(frozen=True)
class Table:
    """The work table, a box (``size`` = full extents; ``pose`` = centre of the box)."""

    name: str
    pose: Pose
    size: Vec3
    colour: str = "#b08d5a"

    @property
    def top_z(self) -> float:
        """Height of the table top (assumes an upright table, as in every built-in scene)."""
        return self.pose.position[2] + self.size[2] / 2.0


@dataclass(frozen=True)
class SceneObject:
    """A task item (cup, plate, receptacle…). Its primitive follows its kind (:attr:`shape`).

    ``collision=False`` marks an item that must not block the robot, e.g. the cup it holds.
    """

    name: str
    kind: str
    pose: Pose
    size: tuple[float, ...]
    colour: str = "#9e9e9e"
    collision: bool = True

    @property
    def shape(self) -> str:
        """The primitive (box, cylinder, sphere) this kind is drawn and collided as."""
        return OBJECT_GEOMETRY[self.kind]


@dataclass(frozen=True)
class Obstacle:
    """Something the robot must avoid. ``mesh`` is an absolute path (resolved at load time).

    For ``shape == "mesh"``, ``size`` holds the scale factors of the mesh file.
    """

    name: str
    shape: str
    pose: Pose
    size: tuple[float, ...] = ()
    mesh: Path | None = None
    colour: str = "#9e9e9e"
    enabled: bool = True

    def trimesh(self) -> trimesh.Trimesh:
        """The mesh in the obstacle's own frame, scaled (only for ``shape == "mesh"``)."""
        if self.mesh is None:
            raise ValueError(f"obstacle {self.name!r} is a {self.shape}, not a mesh")
        scale = self.size or (1.0, 1.0, 1.0)
        mesh = _load_mesh(str(self.mesh), self.mesh.stat().st_mtime_ns).copy()
        mesh.apply_transform(np.diag([*scale, 1.0]))
        return mesh


@functools.lru_cache(maxsize=64)
def _load_mesh(path: str, mtime_ns: int) -> trimesh.Trimesh:
    """Load a mesh file once per modification time (GUI redraws ask again and again)."""
    del mtime_ns  # part of the cache key only
    return trimesh.load(path, force="mesh")


@dataclass(frozen=True)
class PointOfInterest:
    """A named place the GUI labels and constraints refer to (the pour target, the start)."""

    name: str
    position: Vec3
    quaternion_wxyz: Quat | None = None


@dataclass(frozen=True)
class Scene:
    """A workspace for the Sawyer: table, task items, obstacles and named points.

    ``robot_base`` is the pose of the robot base in the scene; every other pose is already in
    the robot base frame, so it is the identity in version 1 of the format (kept for later
    multi-robot or moved-robot scenes).
    """

    name: str
    description: str = ""
    robot_base: Pose = Pose()
    table: Table | None = None
    objects: tuple[SceneObject, ...] = ()
    obstacles: tuple[Obstacle, ...] = ()
    points: Mapping[str, PointOfInterest] = field(
        default_factory=lambda: MappingProxyType({}), hash=False
    )

    def __post_init__(self) -> None:
        # A read-only view, so that a frozen scene cannot be changed through its points.
        if not isinstance(self.points, MappingProxyType):
            object.__setattr__(self, "points", MappingProxyType(dict(self.points)))

    def obstacle(self, name: str) -> Obstacle:
        """The obstacle called ``name`` (``KeyError`` naming the known ones otherwise)."""
        for obstacle in self.obstacles:
            if obstacle.name == name:
                return obstacle
        known = ", ".join(o.name for o in self.obstacles) or "none"
        raise KeyError(f"scene {self.name!r} has no obstacle {name!r} (obstacles: {known})")

    def object(self, name: str) -> SceneObject:
        """The task item called ``name`` (``KeyError`` naming the known ones otherwise)."""
        for item in self.objects:
            if item.name == name:
                return item
        known = ", ".join(o.name for o in self.objects) or "none"
        raise KeyError(f"scene {self.name!r} has no object {name!r} (objects: {known})")

    def with_obstacle_enabled(self, name: str, enabled: bool) -> Scene:
        """A copy with obstacle ``name`` switched on or off (the GUI's narrow-gap toggle)."""
        target = self.obstacle(name)
        obstacles = tuple(
            dataclasses.replace(o, enabled=enabled) if o is target else o for o in self.obstacles
        )
        return dataclasses.replace(self, obstacles=obstacles)

    def collision_shapes(self, include_disabled: bool = False) -> list[CollisionShape]:
        """Table, collision objects and (enabled) obstacles as robot-frame collision shapes."""
        shapes: list[CollisionShape] = []
        if self.table is not None:
            shapes.append(_primitive(self.table.name, "box", self.table.pose, self.table.size))
        for item in self.objects:
            if item.collision:
                shapes.append(_primitive(item.name, item.shape, item.pose, item.size))
        for obstacle in self.obstacles:
            if not (obstacle.enabled or include_disabled):
                continue
            if obstacle.shape == "mesh":
                mesh = obstacle.trimesh()
                shapes.append(
                    CollisionShape(
                        name=obstacle.name,
                        kind="mesh",
                        position=obstacle.pose.position,
                        quaternion_wxyz=obstacle.pose.quaternion_wxyz,
                        vertices=np.asarray(mesh.vertices, dtype=np.float64),
                        faces=np.asarray(mesh.faces, dtype=np.int32),
                    )
                )
            else:
                shapes.append(
                    _primitive(obstacle.name, obstacle.shape, obstacle.pose, obstacle.size)
                )
        return shapes


def _primitive(name: str, kind: str, pose: Pose, size: tuple[float, ...]) -> CollisionShape:
    return CollisionShape(
        name=name,
        kind=kind,  # type: ignore[arg-type]  # checked against the schema's closed sets
        position=pose.position,
        quaternion_wxyz=pose.quaternion_wxyz,
        size=tuple(size),
    )
