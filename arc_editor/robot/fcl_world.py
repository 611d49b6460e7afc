"""Exact robot collision with python-fcl: the robot's links and a scene's obstacles as FCL shapes.

MuJoCo collides every mesh as its convex hull (a capsule through a ring's hole "collides");
FCL keeps a mesh exact as a ``BVHModel`` of its triangles, and the primitives (table, boxes,
cylinders, spheres) as FCL's own shapes. The robot is the *same* geometry MuJoCo uses — the URDF
collision primitives compiled into :attr:`Sawyer.model` (cylinders, spheres, the gripper's
boxes), posed by MuJoCo's forward kinematics — so FCL and MuJoCo describe one robot.

Broadphase: the static scene and the robot are each in a ``DynamicAABBTreeCollisionManager``
(:meth:`FclWorld.contacts` collides the two). The hot queries (:meth:`FclWorld.in_collision` on
batches, :meth:`FclWorld.clearances`) use a cheaper broadphase of their own — vectorised bounds
from the links' covering balls and the obstacles' boxes (:mod:`.link_geometry`) — because
re-posing an FCL object from Python costs more than the exact test. Robot **self-collision** is
checked between non-adjacent links (:func:`~arc_editor.robot.link_geometry.self_pairs`).

A mesh is a triangle *surface*: a link wholly inside a closed mesh touches no triangle and is not
reported. A motion into a mesh crosses its surface, so certified motions (:mod:`.certify`) from
a free start still catch it.

Worlds are cached per (robot class, scene value, mesh file times), like
:meth:`~arc_editor.robot.collision.CollisionWorld.for_scene`. Thread-safe: each thread gets its
own MuJoCo data and FCL objects.
"""

from __future__ import annotations

import threading
from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING, NamedTuple

import fcl
import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from arc_editor.robot.fcl_shapes import fcl_transform, robot_geometry, scene_geometry
from arc_editor.robot.link_geometry import (
    SceneWorlds,
    covering_balls,
    robot_links,
    scene_box,
    self_pairs,
)
from arc_editor.scene.model import Scene
from arc_editor.scene.shapes import CollisionShape

if TYPE_CHECKING:
    from arc_editor.robot.sawyer import Sawyer

SELF_PREFIX = "self/"
"""Obstacle names of self-collisions: ``self/<other link>``."""

MAX_CONTACTS = 64


class FclContact(NamedTuple):
    """A penetrating pair: robot link, obstacle (``self/<link>`` for a self pair), depth (m)."""

    robot_link: str
    obstacle: str
    depth: float


class Clearance(NamedTuple):
    """Distances at one configuration: per link to the scene, per self pair, and the minimum.

    A distance ≤ 0 means the pair touches or penetrates (FCL reports penetration as −1).
    """

    link_scene: NDArray[np.float64]
    """(L,) each link's distance to the nearest obstacle (``inf`` without obstacles)."""
    pairs: NDArray[np.float64]
    """(P,) distance of each self pair of :attr:`FclWorld.self_pairs`."""
    nearest: float
    link: str
    obstacle: str


class _Objects(NamedTuple):
    """One thread's MuJoCo data, FCL objects and managers."""

    data: mujoco.MjData
    robot: list[fcl.CollisionObject]
    robot_manager: fcl.DynamicAABBTreeCollisionManager
    scene: list[fcl.CollisionObject]
    scene_manager: fcl.DynamicAABBTreeCollisionManager


class FclWorld:
    """The robot among static obstacles, collided exactly by FCL, with self-collision.

    Re-posing an FCL object from Python costs more than the exact test itself (≈ 9 µs), so the
    per-configuration checks first bound every pair cheaply — each link's bounding ball against
    each obstacle's bounding box and against the other links' balls, vectorised — and pose and
    test exactly only the links of pairs that bound cannot separate. :meth:`contacts` poses every
    link and collides the two broadphase managers.
    """

    def __init__(
        self, robot: Sawyer, shapes: Sequence[CollisionShape], self_collision: bool = True
    ) -> None:
        self.robot = robot
        self.shapes = list(shapes)
        self.dof = robot.dof
        self.links = robot_links(robot)
        self.link_names = [link.body for link in self.links]
        self.self_pairs = self_pairs(robot, self.links) if self_collision else []
        pairs = np.array(self.self_pairs, dtype=int).reshape(-1, 2)
        self._pair_a, self._pair_b = pairs[:, 0], pairs[:, 1]
        balls = [covering_balls(link) for link in self.links]
        self._ball_link = np.concatenate(
            [np.full(len(r), index) for index, (_, r) in enumerate(balls)]
        )
        self._ball_offset = np.vstack([centres for centres, _ in balls])
        self._ball_radius = np.concatenate([r for _, r in balls])
        self._link_first_ball = np.searchsorted(self._ball_link, np.arange(len(self.links)))
        first, second, owner = [], [], []
        for index, (a, b) in enumerate(self.self_pairs):
            for u in np.flatnonzero(self._ball_link == a):
                for v in np.flatnonzero(self._ball_link == b):
                    first.append(u)
                    second.append(v)
                    owner.append(index)
        self._bp_first = np.array(first, dtype=int)
        self._bp_second = np.array(second, dtype=int)
        self._bp_reach = self._ball_radius[self._bp_first] + self._ball_radius[self._bp_second]
        self._bp_starts = np.searchsorted(
            np.array(owner, dtype=int), np.arange(len(self.self_pairs))
        )
        self._geom_ids = np.array([link.geom_id for link in self.links], dtype=int)
        self._boxes = np.array([scene_box(shape) for shape in self.shapes]).reshape(-1, 2, 3)
        self._robot_geometry = [robot_geometry(link) for link in self.links]
        self._scene_geometry = [scene_geometry(shape) for shape in self.shapes]
        self._names: dict[int, tuple[str, int]] = {}
        for index, geometry in enumerate(self._robot_geometry):
            self._names[id(geometry)] = ("robot", index)
        for index, geometry in enumerate(self._scene_geometry):
            self._names[id(geometry)] = ("scene", index)
        self._local = threading.local()

    @classmethod
    def for_scene(cls, robot: Sawyer, scene: Scene | None) -> FclWorld:
        """The FCL world of ``robot`` among ``scene`` (none for ``None``), cached by value."""
        return _worlds.get(
            robot, scene, lambda: cls(robot, scene.collision_shapes() if scene is not None else [])
        )

    @property
    def _objects(self) -> _Objects:
        objects = getattr(self._local, "objects", None)
        if objects is None:
            robot_objects = [fcl.CollisionObject(g, fcl.Transform()) for g in self._robot_geometry]
            robot_manager = fcl.DynamicAABBTreeCollisionManager()
            robot_manager.registerObjects(robot_objects)
            robot_manager.setup()
            scene_objects = [
                fcl.CollisionObject(g, fcl_transform(s.position, s.quaternion_wxyz))
                for g, s in zip(self._scene_geometry, self.shapes, strict=True)
            ]
            scene_manager = fcl.DynamicAABBTreeCollisionManager()
            if scene_objects:
                scene_manager.registerObjects(scene_objects)
            scene_manager.setup()
            objects = _Objects(
                mujoco.MjData(self.robot.model),
                robot_objects,
                robot_manager,
                scene_objects,
                scene_manager,
            )
            self._local.objects = objects
        return objects

    def _kinematics(self, q: NDArray[np.float64]) -> _Objects:
        """Forward kinematics only: the geoms' poses in ``data``, FCL objects not yet moved."""
        objects = self._objects
        objects.data.qpos[: self.dof] = q
        mujoco.mj_kinematics(self.robot.model, objects.data)
        return objects

    def _place(self, objects: _Objects, links: Iterable[int]) -> None:
        """Move the FCL objects of ``links`` to their geoms' poses in ``objects.data``."""
        data = objects.data
        for index in links:
            geom = self.links[index].geom_id
            objects.robot[index].setTransform(
                fcl.Transform(
                    data.geom_xmat[geom].reshape(3, 3).copy(), data.geom_xpos[geom].copy()
                )
            )

    def _place_undecided(
        self,
        objects: _Objects,
        near: NDArray[np.int64],
        close: NDArray[np.int64],
        rotations: NDArray[np.float64],
        positions: NDArray[np.float64],
    ) -> None:
        """Pose only the links the bounds could not decide: those of the (link, obstacle) rows
        ``near`` and of the self pairs ``close`` (setting an FCL pose costs more than a test)."""
        links = set(near[:, 0].tolist())
        links.update(self._pair_a[close].tolist())
        links.update(self._pair_b[close].tolist())
        for index in links:
            objects.robot[index].setTransform(
                fcl.Transform(rotations[index].reshape(3, 3).copy(), positions[index].copy())
            )

    def _pose(self, q: NDArray[np.float64]) -> _Objects:
        objects = self._kinematics(q)
        self._place(objects, range(len(self.links)))
        objects.robot_manager.update()
        return objects

    def _bounds(self, objects: _Objects) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """:meth:`_batch_bounds` at the configuration in ``objects.data``: (L, S) and (P,)."""
        data = objects.data
        scene, pairs = self._batch_bounds(
            data.geom_xpos[self._geom_ids][None], data.geom_xmat[self._geom_ids][None]
        )
        return scene[0], pairs[0]

    def geom_poses(self, q: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """World positions (L, 3) and rotations (L, 3, 3) of the robot's geoms at ``q``."""
        objects = self._kinematics(np.asarray(q, dtype=float))
        return (
            objects.data.geom_xpos[self._geom_ids].copy(),
            objects.data.geom_xmat[self._geom_ids].reshape(-1, 3, 3).copy(),
        )

    def _name(self, geometry: fcl.CollisionGeometry) -> tuple[str, int]:
        return self._names[id(geometry)]

    def contacts(self, q: ArrayLike) -> list[FclContact]:
        """Every penetrating (link, obstacle) pair at ``q`` (7,), self pairs included, deepest
        first; each pair once with its deepest contact."""
        objects = self._pose(np.asarray(q, dtype=float))
        deepest: dict[tuple[str, str], float] = {}
        if objects.scene:
            data = fcl.CollisionData(
                request=fcl.CollisionRequest(num_max_contacts=MAX_CONTACTS, enable_contact=True)
            )
            objects.robot_manager.collide(objects.scene_manager, data, fcl.defaultCollisionCallback)
            for contact in data.result.contacts:
                first, second = self._name(contact.o1), self._name(contact.o2)
                if first[0] == "scene":
                    first, second = second, first
                key = (self.link_names[first[1]], self.shapes[second[1]].name)
                deepest[key] = max(deepest.get(key, 0.0), float(contact.penetration_depth))
        _, pair_bounds = self._bounds(objects)
        for (a, b), bound in zip(self.self_pairs, pair_bounds, strict=True):
            if bound > 0.0:
                continue
            result = fcl.CollisionResult()
            request = fcl.CollisionRequest(num_max_contacts=1, enable_contact=True)
            if fcl.collide(objects.robot[a], objects.robot[b], request, result):
                depth = max((float(c.penetration_depth) for c in result.contacts), default=0.0)
                deepest[(self.link_names[a], SELF_PREFIX + self.link_names[b])] = depth
        found = [FclContact(link, obstacle, depth) for (link, obstacle), depth in deepest.items()]
        return sorted(found, key=lambda c: -c.depth)

    def _poses(self, flat: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The geoms' world positions (N, L, 3) and rotations (N, L, 9) at each row of ``flat``."""
        objects = self._objects
        data = objects.data
        positions = np.empty((len(flat), len(self.links), 3))
        rotations = np.empty((len(flat), len(self.links), 9))
        for row, q in enumerate(flat):
            data.qpos[: self.dof] = q
            mujoco.mj_kinematics(self.robot.model, data)
            positions[row] = data.geom_xpos[self._geom_ids]
            rotations[row] = data.geom_xmat[self._geom_ids]
        return positions, rotations

    def _batch_bounds(
        self, positions: NDArray[np.float64], rotations: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Lower bounds link↔obstacle (N, L, S) and per self pair (N, P) for geom positions
        (N, L, 3) and rotations (N, L, 9): the links' covering balls against the obstacles'
        bounding boxes and against each other (a lower bound, never more than the distance)."""
        count = len(positions)
        frames = rotations.reshape(count, -1, 3, 3)[:, self._ball_link]
        centres = positions[:, self._ball_link] + np.einsum(
            "nbij,bj->nbi", frames, self._ball_offset
        )
        below = self._boxes[None, None, :, 0, :] - centres[:, :, None, :]
        above = centres[:, :, None, :] - self._boxes[None, None, :, 1, :]
        outside = np.maximum(np.maximum(below, above), 0.0)
        balls = np.sqrt(np.sum(outside * outside, axis=3)) - self._ball_radius[None, :, None]
        scene = np.minimum.reduceat(balls, self._link_first_ball, axis=1)
        if len(self._bp_first) == 0:
            return scene, np.full((count, len(self.self_pairs)), np.inf)
        offsets = centres[:, self._bp_first] - centres[:, self._bp_second]
        gaps = np.sqrt(np.sum(offsets * offsets, axis=2)) - self._bp_reach[None, :]
        return scene, np.minimum.reduceat(gaps, self._bp_starts, axis=1)

    def in_collision(self, q: ArrayLike, *, scene: bool = True) -> bool | NDArray[np.bool_]:
        """Whether ``q`` (7,) or each row of ``q`` (N, 7) penetrates an obstacle or itself
        (itself only with ``scene=False``).

        Bounds for every row at once; exact FCL tests only where a bound cannot separate a pair.
        """
        array = np.asarray(q, dtype=float)
        flat = array.reshape(-1, self.dof)
        positions, rotations = self._poses(flat)
        scene_bounds, pair_bounds = self._batch_bounds(positions, rotations)
        if not scene:
            scene_bounds = np.full_like(scene_bounds, np.inf)
        hits = np.zeros(len(flat), dtype=bool)
        suspects = np.flatnonzero(
            np.any(scene_bounds.reshape(len(flat), -1) <= 0.0, axis=1)
            | np.any(pair_bounds <= 0.0, axis=1)
        )
        if len(suspects):
            objects = self._objects
            request = fcl.CollisionRequest()
            for row in suspects:
                near = np.argwhere(scene_bounds[row] <= 0.0)
                close = np.flatnonzero(pair_bounds[row] <= 0.0)
                self._place_undecided(objects, near, close, rotations[row], positions[row])
                tests = [(objects.robot[a], objects.scene[b]) for a, b in near]
                tests += [
                    (objects.robot[self._pair_a[p]], objects.robot[self._pair_b[p]]) for p in close
                ]
                hits[row] = any(
                    fcl.collide(first, second, request, fcl.CollisionResult())
                    for first, second in tests
                )
        return bool(hits[0]) if array.ndim == 1 else hits

    def clearance(self, q: ArrayLike, exact_within: float = np.inf) -> Clearance:
        """Each link's distance to the scene and each self pair's distance at ``q`` (7,).

        Pairs whose bounds (bounding ball / box) are more than ``exact_within`` apart get that
        lower bound instead of FCL's exact distance: certification needs only lower bounds, and
        most pairs are far apart. A penetrating pair is −1 (FCL's convention).
        """
        return self.clearances(np.asarray(q, dtype=float)[None], exact_within)[0]

    def clearances(self, qs: ArrayLike, exact_within: float = np.inf) -> list[Clearance]:
        """:meth:`clearance` of each row of ``qs`` (N, 7): the bounds of every row at once, FCL
        only for the pairs they cannot put beyond ``exact_within``."""
        flat = np.asarray(qs, dtype=float).reshape(-1, self.dof)
        positions, rotations = self._poses(flat)
        scene_all, pairs_all = self._batch_bounds(positions, rotations)
        objects = self._objects
        request = fcl.DistanceRequest()
        found = []
        for row in range(len(flat)):
            scene_bounds, pairs = scene_all[row], pairs_all[row]
            near = np.argwhere(scene_bounds <= exact_within)
            close = np.flatnonzero(pairs <= exact_within)
            self._place_undecided(objects, near, close, rotations[row], positions[row])
            for link, obstacle in near:
                scene_bounds[link, obstacle] = fcl.distance(
                    objects.robot[link], objects.scene[obstacle], request, fcl.DistanceResult()
                )
            for pair in close:
                a, b = self._pair_a[pair], self._pair_b[pair]
                pairs[pair] = fcl.distance(
                    objects.robot[a], objects.robot[b], request, fcl.DistanceResult()
                )
            found.append(self._summarise(scene_bounds, pairs))
        return found

    def _summarise(
        self, scene_bounds: NDArray[np.float64], pairs: NDArray[np.float64]
    ) -> Clearance:
        """Per-link minima and the nearest pair of one configuration's distances."""
        if not self.shapes:
            link_scene = np.full(len(self.links), np.inf)
            nearest, link, obstacle = np.inf, "", ""
        else:
            link_scene = scene_bounds.min(axis=1)
            at = np.unravel_index(int(np.argmin(scene_bounds)), scene_bounds.shape)
            nearest = float(scene_bounds[at])
            link, obstacle = self.link_names[at[0]], self.shapes[at[1]].name
        if len(pairs) and float(pairs.min()) < nearest:
            pair = int(np.argmin(pairs))
            nearest = float(pairs[pair])
            link = self.link_names[self._pair_a[pair]]
            obstacle = SELF_PREFIX + self.link_names[self._pair_b[pair]]
        return Clearance(link_scene, pairs, nearest, link, obstacle)

    def distance(self, q: ArrayLike) -> float:
        """The smallest robot↔scene or self-pair distance at ``q`` (≤ 0: touching/penetrating)."""
        return self.clearance(q).nearest


MAX_CACHED_WORLDS = 8
"""Worlds :meth:`FclWorld.for_scene` keeps (least recently used dropped)."""

_worlds: SceneWorlds[FclWorld] = SceneWorlds(MAX_CACHED_WORLDS)
