"""Robot-versus-scene collision checking with MuJoCo geoms.

One implementation serves every caller (reconstruction, planning, teleoperation): the scene's
obstacles become static geoms added to the robot's own MuJoCo spec. Robot geoms only collide with
scene geoms (``contype``/``conaffinity`` bits), never with each other or scene with scene.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Literal, NamedTuple

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:
    from arc_editor.robot.sawyer import Sawyer

ShapeKind = Literal["box", "cylinder", "sphere", "mesh"]

ROBOT_BIT = 1
SCENE_BIT = 2


@dataclass(frozen=True)
class CollisionShape:
    """A static obstacle in the robot base frame.

    ``size``: box → full extents (x, y, z); cylinder → (radius, length) along its local z;
    sphere → (radius,); mesh → unused (``vertices``/``faces`` give the shape; MuJoCo collides
    with its convex hull).
    """

    name: str
    kind: ShapeKind
    position: tuple[float, float, float]
    quaternion_wxyz: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    size: tuple[float, ...] = ()
    vertices: NDArray[np.float64] | None = field(default=None, compare=False)
    faces: NDArray[np.int32] | None = field(default=None, compare=False)


class Contact(NamedTuple):
    """A touching pair: the robot link, the scene obstacle and the penetration depth (m)."""

    robot_link: str
    obstacle: str
    depth: float


def _add_shape(spec: mujoco.MjSpec, shape: CollisionShape) -> None:
    geom = spec.worldbody.add_geom()
    geom.name = f"scene/{shape.name}"
    geom.pos = list(shape.position)
    geom.quat = list(shape.quaternion_wxyz)
    geom.contype = SCENE_BIT
    geom.conaffinity = ROBOT_BIT
    if shape.kind == "box":
        geom.type = mujoco.mjtGeom.mjGEOM_BOX
        geom.size = [s / 2.0 for s in shape.size[:3]]
    elif shape.kind == "cylinder":
        geom.type = mujoco.mjtGeom.mjGEOM_CYLINDER
        geom.size = [shape.size[0], shape.size[1] / 2.0, 0.0]
    elif shape.kind == "sphere":
        geom.type = mujoco.mjtGeom.mjGEOM_SPHERE
        geom.size = [shape.size[0], 0.0, 0.0]
    elif shape.kind == "mesh":
        if shape.vertices is None:
            raise ValueError(f"mesh obstacle {shape.name!r} has no vertices")
        mesh = spec.add_mesh()
        mesh.name = f"scene_mesh/{shape.name}"
        mesh.uservert = np.asarray(shape.vertices, dtype=float).reshape(-1).tolist()
        if shape.faces is not None:
            mesh.userface = np.asarray(shape.faces, dtype=int).reshape(-1).tolist()
        geom.type = mujoco.mjtGeom.mjGEOM_MESH
        geom.meshname = mesh.name
    else:  # pragma: no cover - guarded by the scene schema
        raise ValueError(f"unknown shape kind {shape.kind!r}")


class CollisionWorld:
    """The robot among static obstacles; answers "does configuration q touch anything?"."""

    def __init__(self, robot: Sawyer, shapes: list[CollisionShape], margin: float = 0.0) -> None:
        spec = robot.build_spec()
        for geom in spec.geoms:
            geom.contype = ROBOT_BIT
            geom.conaffinity = 0
            geom.margin = margin
        for shape in shapes:
            _add_shape(spec, shape)
        self.model = spec.compile()
        self.shapes = list(shapes)
        self.dof = robot.dof
        self._local = threading.local()
        scene_geoms = [
            i for i in range(self.model.ngeom) if self.model.geom(i).name.startswith("scene/")
        ]
        self.scene_geom_ids = np.array(scene_geoms, dtype=int)
        self.robot_geom_ids = np.array(
            [i for i in range(self.model.ngeom) if i not in set(scene_geoms)], dtype=int
        )

    @property
    def _data(self) -> mujoco.MjData:
        data = getattr(self._local, "data", None)
        if data is None:
            data = mujoco.MjData(self.model)
            self._local.data = data
        return data

    def _collide(self, q: NDArray[np.float64]) -> mujoco.MjData:
        data = self._data
        data.qpos[: self.dof] = q
        mujoco.mj_kinematics(self.model, data)
        mujoco.mj_collision(self.model, data)
        return data

    def in_collision(self, q: ArrayLike) -> bool | NDArray[np.bool_]:
        """Whether ``q`` (7,) or each row of ``q`` (N, 7) penetrates an obstacle."""
        array = np.asarray(q, dtype=float)
        flat = array.reshape(-1, self.dof)
        hits = np.zeros(flat.shape[0], dtype=bool)
        if self.scene_geom_ids.size:
            for index, config in enumerate(flat):
                data = self._collide(config)
                hits[index] = bool(np.any(data.contact.dist < 0.0))
        return bool(hits[0]) if array.ndim == 1 else hits

    def contacts(self, q: ArrayLike) -> list[Contact]:
        """Every penetrating (robot link, obstacle) pair at ``q`` (7,), deepest first."""
        data = self._collide(np.asarray(q, dtype=float))
        scene_ids = set(self.scene_geom_ids.tolist())
        found = []
        for dist, (first, second) in zip(data.contact.dist, data.contact.geom, strict=True):
            if dist >= 0.0:
                continue
            first, second = int(first), int(second)
            if first in scene_ids:
                first, second = second, first
            link = self.model.body(self.model.geom_bodyid[first]).name
            obstacle = self.model.geom(second).name.removeprefix("scene/")
            found.append(Contact(link, obstacle, float(-dist)))
        return sorted(found, key=lambda c: -c.depth)
