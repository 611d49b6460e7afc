"""The robot's collision geometry as plain data: its links, which pairs can self-collide, and
cheap covering shapes for distance bounds — what an FCL world is built from.

The links are the collision geoms compiled into :attr:`Sawyer.model` (the URDF's primitives:
cylinders, spheres, the gripper's boxes), so every backend describes the same robot. Two links
are *adjacent* when their nearest upstream joints are consecutive in the chain (or the same
joint: rigidly joined, like the gripper base and its fingers); only the other pairs are
checked for self-collision. Covering balls (robot) and axis-aligned boxes (obstacles) give
vectorised lower bounds on distances, so that exact tests run only where they cannot decide.

Also the cache key of per-scene worlds (:func:`scene_cache_key`), shared by the FCL and the
MuJoCo collision worlds.
"""

from __future__ import annotations

import itertools
import os
import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable, Sequence
from typing import TYPE_CHECKING, Generic, NamedTuple, TypeVar

import mujoco
import numpy as np
from numpy.typing import NDArray

from arc_editor.geometry import quat_to_matrix
from arc_editor.scene.model import Scene
from arc_editor.scene.shapes import CollisionShape

if TYPE_CHECKING:
    from arc_editor.robot.sawyer import Sawyer

W = TypeVar("W")


class RobotLink(NamedTuple):
    """One robot collision geom: its MuJoCo geom id, body name, kind and MuJoCo size."""

    geom_id: int
    body: str
    kind: str
    size: tuple[float, float, float]


def robot_links(robot: Sawyer) -> list[RobotLink]:
    """The robot's collision geoms (one per link on the Sawyer), from the compiled model."""
    model = robot.model
    kinds = {
        int(mujoco.mjtGeom.mjGEOM_BOX): "box",
        int(mujoco.mjtGeom.mjGEOM_CYLINDER): "cylinder",
        int(mujoco.mjtGeom.mjGEOM_SPHERE): "sphere",
        int(mujoco.mjtGeom.mjGEOM_CAPSULE): "capsule",
    }
    links = []
    for geom in range(model.ngeom):
        if model.geom_contype[geom] == 0 and model.geom_conaffinity[geom] == 0:
            continue  # visual-only geom
        kind = kinds.get(int(model.geom_type[geom]))
        if kind is None:
            raise ValueError(
                f"robot geom {geom} on {model.body(model.geom_bodyid[geom]).name!r} has a type "
                "FCL worlds do not model (expected box, cylinder, sphere or capsule)"
            )
        size = tuple(float(s) for s in model.geom_size[geom])
        links.append(RobotLink(geom, model.body(model.geom_bodyid[geom]).name, kind, size))
    return links


def covering_balls(link: RobotLink) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Balls whose union holds the geom: centres (k, 3) in the geom's frame and radii (k,).

    A long cylinder (or box) is cut along its axis (its longest side) into ``k`` slices about
    twice as long as it is thick, each inside the ball through its corners, so a ball's radius
    is at most ≈ 1.41× the cross-section's: tight enough bounds for the cheap distance tests,
    few enough balls (≈ 30 on the Sawyer) to test every pair of them.
    """
    a, b, c = link.size
    if link.kind == "sphere":
        return np.zeros((1, 3)), np.array([a])
    if link.kind in ("cylinder", "capsule"):
        axis, half, cross = 2, b, a  # MuJoCo: radius, half-length along z
    else:
        halves = np.array([a, b, c])
        axis = int(np.argmax(halves))
        half = float(halves[axis])
        cross = float(np.linalg.norm(np.delete(halves, axis)))
    count = max(1, int(np.ceil(half / max(cross, 1e-9))))
    piece = half / count  # half-length of a slice
    centres = np.zeros((count, 3))
    centres[:, axis] = -half + piece * (2 * np.arange(count) + 1)
    radius = float(np.hypot(cross, piece))
    if link.kind == "capsule":
        radius = float(np.hypot(a, piece)) + a
    return centres, np.full(count, radius)


def _joint_groups(robot: Sawyer, links: Sequence[RobotLink]) -> list[int]:
    """Per link, the id of the nearest joint upstream of its body (−1: moves with the world)."""
    model = robot.model
    groups = []
    for link in links:
        body = int(model.geom_bodyid[link.geom_id])
        joint = -1
        while body > 0:
            if model.body_jntnum[body] > 0:
                joint = int(model.body_jntadr[body])
                break
            body = int(model.body_parentid[body])
        groups.append(joint)
    return groups


def self_pairs(robot: Sawyer, links: Sequence[RobotLink]) -> list[tuple[int, int]]:
    """Link index pairs checked for self-collision: not rigidly joined, not adjacent.

    Adjacent: the nearest upstream joints of the two links are consecutive in the chain (the
    link of joint ``j`` and the link of joint ``j + 1``, or the fixed base and joint 0's link).
    """
    groups = _joint_groups(robot, links)
    parent_joint = {}
    model = robot.model
    for joint in range(model.njnt):
        body = int(model.body_parentid[model.jnt_bodyid[joint]])
        upstream = -1
        while body > 0:
            if model.body_jntnum[body] > 0:
                upstream = int(model.body_jntadr[body])
                break
            body = int(model.body_parentid[body])
        parent_joint[joint] = upstream
    pairs = []
    for a, b in itertools.combinations(range(len(links)), 2):
        ga, gb = groups[a], groups[b]
        if ga == gb or parent_joint.get(gb) == ga or parent_joint.get(ga) == gb:
            continue
        pairs.append((a, b))
    return pairs


def scene_box(shape: CollisionShape) -> NDArray[np.float64]:
    """The world axis-aligned bounding box (2, 3) of a scene shape: lower and upper corners."""
    rotation = quat_to_matrix(np.asarray(shape.quaternion_wxyz, dtype=float))
    centre = np.asarray(shape.position, dtype=float)
    if shape.kind == "mesh" and shape.vertices is not None:
        points = np.asarray(shape.vertices, dtype=float) @ rotation.T + centre
        return np.vstack([points.min(axis=0), points.max(axis=0)])
    if shape.kind == "box":
        half = np.asarray(shape.size[:3], dtype=float) / 2.0
    elif shape.kind == "cylinder":
        half = np.array([shape.size[0], shape.size[0], shape.size[1] / 2.0], dtype=float)
    else:
        half = np.full(3, float(shape.size[0]))
    reach = np.abs(rotation) @ half
    return np.vstack([centre - reach, centre + reach])


class SceneWorlds(Generic[W]):
    """Worlds built once per (robot, scene value) and shared, least recently used dropped past
    ``size`` (each obstacle toggle in the GUI makes a new scene value, so it must stay bounded).

    A world is built outside the lock; a concurrent twin is merely dropped. Scenes that cannot
    be keyed (:func:`scene_cache_key` is ``None``) get a fresh world every time.
    """

    def __init__(self, size: int) -> None:
        self.size = size
        self._worlds: OrderedDict[Hashable, W] = OrderedDict()
        self._lock = threading.Lock()

    def get(self, robot: Sawyer, scene: Scene | None, build: Callable[[], W]) -> W:
        key = scene_cache_key(robot, scene)
        if key is not None:
            with self._lock:
                world = self._worlds.get(key)
                if world is not None:
                    self._worlds.move_to_end(key)
                    return world
        world = build()
        if key is not None:
            with self._lock:
                world = self._worlds.setdefault(key, world)
                self._worlds.move_to_end(key)
                while len(self._worlds) > self.size:
                    self._worlds.popitem(last=False)
        return world


def scene_cache_key(robot: Sawyer, scene: Scene | None) -> Hashable | None:
    """The cache key of ``scene``'s world: (robot class, scene value, mesh file times), or
    ``None`` for "do not cache" (not a hashable :class:`~arc_editor.scene.Scene`, e.g. a test
    double). Never ``id()``, which Python reuses once a scene is garbage-collected."""
    if scene is None:
        return (type(robot), None)
    if not isinstance(scene, Scene):
        return None
    meshes = tuple((str(o.mesh), _mtime_ns(o.mesh)) for o in scene.obstacles if o.mesh is not None)
    key = (type(robot), scene, meshes)
    try:
        hash(key)
    except TypeError:  # a scene built by hand with a list or an array somewhere
        return None
    return key


def _mtime_ns(path: os.PathLike[str]) -> int:
    try:
        return os.stat(path).st_mtime_ns
    except OSError:  # building the world reports the missing mesh itself
        return -1
