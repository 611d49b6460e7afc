"""Robot-versus-scene collision checking: a :class:`CollisionWorld` per (robot, scene).

One implementation serves every caller (reconstruction, planning, demo generation,
teleoperation). A caller that checks collisions gets its world explicitly with
:meth:`CollisionWorld.for_scene` (``None`` → a world without obstacles) and keeps it, or builds one
from explicit shapes with ``CollisionWorld(robot, shapes)``; :class:`~arc_editor.robot.Sawyer`
itself is pure kinematics and knows nothing of scenes.

The verdicts callers rely on are exact, from python-fcl (:mod:`arc_editor.robot.fcl_world`:
meshes as their triangles, not their convex hulls; robot self-collision between non-adjacent
links included):

- :meth:`CollisionWorld.in_collision` — does ``q`` (7,) / each row of ``q`` (N, 7) penetrate an
  obstacle or itself;
- :meth:`CollisionWorld.contacts` — the penetrating (robot link, obstacle, depth) pairs at ``q``
  (a self pair's obstacle is ``self/<link>``);
- :meth:`CollisionWorld.motion_in_collision` — does the joint-space straight line ``q0 → q1``
  collide: *certified* by conservative advancement (:mod:`arc_editor.robot.certify`), or, with
  ``step`` given, the old sampled check at samples at most ``step`` apart.

Where speed is everything, MuJoCo's convex geoms stay: :meth:`CollisionWorld.in_collision_hull`
(≈ 3× faster in batches, hulls, no self-collision; with :meth:`CollisionWorld.self_collision`
for a planner's inner-loop state validity), and
``model``, ``robot_geom_ids``, ``scene_geom_ids`` for the teleoperation IK (mink's collision
limit in the 200 Hz loop is built on the same model). MuJoCo backend: the scene's obstacles
become static geoms added to the robot's own MuJoCo spec; robot geoms only collide with scene
geoms (``contype``/``conaffinity`` bits), never with each other or scene with scene.

Worlds of :meth:`CollisionWorld.for_scene` are cached here, keyed by
:func:`~arc_editor.robot.fcl_world.scene_cache_key` — the scene *value* (scenes are frozen,
hashable dataclasses; the GUI edits by copying), the robot class and the modification times of
mesh files the scene refers to — never by ``id()``, which Python reuses once a scene is
garbage-collected. The key holds the scene itself, so an equal scene shares the world and a
different one never gets it.
"""

from __future__ import annotations

import threading
from typing import TYPE_CHECKING, NamedTuple

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from arc_editor.robot.certify import MotionVerdict, certifier
from arc_editor.robot.fcl_world import FclWorld
from arc_editor.robot.link_geometry import SceneWorlds
from arc_editor.scene.model import Scene
from arc_editor.scene.shapes import CollisionShape

if TYPE_CHECKING:
    from arc_editor.robot.sawyer import Sawyer

ROBOT_BIT = 1
SCENE_BIT = 2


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


MAX_CACHED_WORLDS = 8
"""Worlds :meth:`CollisionWorld.for_scene` keeps (least recently used dropped): each obstacle
toggle in the GUI makes a new scene value, so the cache must stay bounded."""

_worlds: SceneWorlds[CollisionWorld] = SceneWorlds(MAX_CACHED_WORLDS)


class CollisionWorld:
    """The robot among static obstacles; answers "does configuration q touch anything?".

    Thread-safe: each thread gets its own ``MjData`` and FCL objects.
    """

    def __init__(
        self,
        robot: Sawyer,
        shapes: list[CollisionShape],
        margin: float = 0.0,
        *,
        exact: FclWorld | None = None,
    ) -> None:
        self.robot = robot
        self._exact = exact
        """The FCL world of the same robot and shapes (given, e.g. the scene's, or built on
        first use)."""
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

    @classmethod
    def for_scene(cls, robot: Sawyer, scene: Scene | None) -> CollisionWorld:
        """The world of ``robot`` among ``scene``'s collision shapes (none for ``None``), built
        once per scene value and shared (see the module docstring for the cache key)."""

        def build() -> CollisionWorld:
            shapes = scene.collision_shapes() if scene is not None else []
            return cls(robot, shapes, exact=FclWorld.for_scene(robot, scene))  # one per scene

        return _worlds.get(robot, scene, build)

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

    @property
    def exact(self) -> FclWorld:
        """The FCL world of the same robot and shapes (built on first use)."""
        if self._exact is None:
            self._exact = FclWorld(self.robot, self.shapes)  # a benign race: two equal worlds
        return self._exact

    def in_collision(self, q: ArrayLike) -> bool | NDArray[np.bool_]:
        """Whether ``q`` (7,) or each row of ``q`` (N, 7) penetrates an obstacle or itself
        (exact, FCL)."""
        return self.exact.in_collision(q)

    def in_collision_hull(self, q: ArrayLike) -> bool | NDArray[np.bool_]:
        """Whether ``q`` (7,) or each row (N, 7) penetrates an obstacle's MuJoCo geom: meshes as
        convex hulls, no self-collision; for inner loops, never for a verdict."""
        array = np.asarray(q, dtype=float)
        flat = array.reshape(-1, self.dof)
        hits = np.zeros(flat.shape[0], dtype=bool)
        if self.scene_geom_ids.size:
            for index, config in enumerate(flat):
                data = self._collide(config)
                hits[index] = bool(np.any(data.contact.dist < 0.0))
        return bool(hits[0]) if array.ndim == 1 else hits

    def self_collision(self, q: ArrayLike) -> bool | NDArray[np.bool_]:
        """Whether ``q`` (7,) or each row (N, 7) has two non-adjacent links penetrating (exact,
        FCL; cheap when no two links' covering balls meet, which is most configurations)."""
        return self.exact.in_collision(q, scene=False)

    def motion_verdict(self, q0: ArrayLike, q1: ArrayLike) -> MotionVerdict:
        """The certified verdict on the straight line ``q0 → q1`` (first contact if any)."""
        return certifier(self.exact).motion(q0, q1)

    def path_verdicts(self, qs: ArrayLike) -> list[MotionVerdict]:
        """The certified verdict on each straight segment of ``qs`` (N, 7)."""
        return certifier(self.exact).path(qs)

    def motion_in_collision(self, q0: ArrayLike, q1: ArrayLike, step: float | None = None) -> bool:
        """Whether the joint-space straight line ``q0 → q1`` collides.

        Certified (no step is stepped over) when ``step`` is ``None``; otherwise checked at both
        ends and at evenly spaced samples no joint moves more than ``step`` (rad) between.
        """
        if step is None:
            return not self.motion_verdict(q0, q1).free
        start = np.asarray(q0, dtype=float)
        end = np.asarray(q1, dtype=float)
        count = max(1, int(np.ceil(np.max(np.abs(end - start)) / step)))
        fractions = np.linspace(0.0, 1.0, count + 1)[:, None]
        return bool(np.any(self.in_collision(start + fractions * (end - start))))

    def contacts(self, q: ArrayLike) -> list[Contact]:
        """Every penetrating (robot link, obstacle) pair at ``q`` (7,), deepest first (exact,
        FCL; self pairs named ``self/<link>``)."""
        return [Contact(*contact) for contact in self.exact.contacts(q)]

    def hull_contacts(self, q: ArrayLike) -> list[Contact]:
        """The penetrating pairs of MuJoCo's geoms (meshes as hulls) at ``q`` (7,), deepest
        first: what the teleoperation IK's collision limit sees."""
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
