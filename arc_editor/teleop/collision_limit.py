r"""The teleoperation IK's collision model: mink's collision limit against the scene, built
per scene, where an obstacle switched on around the arm is *released* until the arm is out of it.

:func:`build_collision_model` compiles the robot among the scene's collision shapes
(:class:`~arc_editor.robot.collision.CollisionWorld`, the same model the collision checks use)
and binds to it everything of the IK that depends on the model: the ``mink.Configuration``, the
joint, velocity and collision limits. Collision pairs are every moving robot geom against every
scene geom (table, task items, enabled obstacles). mink 1.3's collision bound is
:math:`\text{gain}\,(d - d_{min}) / \Delta t` although the QP variable is a displacement, so
its ``gain`` is passed as :math:`\beta\,\Delta t`: then a pair may close at most a fraction
:math:`\beta` of its remaining clearance per step (a velocity damper), whatever the rate.

An obstacle switched on while the arm already penetrates it is **released**: reported
(returned and logged), and not avoided by the IK until no robot geom penetrates it any more;
from then on it is avoided as usual, from wherever the arm left it. The two other choices fail
here. *Holding* (mink's bound for a pair at or below ``collision_distance`` is
:math:`-n^\top J \Delta q \le 0`: not closer) pins the arm for good when the obstacle has
parts of the hand on both sides — measured: a 5 cm ball switched on around the gripper, the
finger 1.2 mm outside it on the far side, the tong pulled out for 1500 steps and the arm did not
move. *Pushing out* has no direction when the obstacle surrounds a link (the penetration normal
of a geom whose centre is inside is arbitrary) and would move the robot without the operator.
Released, the tong leads the arm out (or through) and the QP stays feasible. Obstacles that were
already there keep mink's hold.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Sequence
from typing import NamedTuple

import mink
import mujoco
import numpy as np

from arc_editor.robot.collision import CollisionWorld, Contact
from arc_editor.robot.sawyer import JOINT_NAMES, Sawyer
from arc_editor.scene.shapes import CollisionShape

logger = logging.getLogger(__name__)

COLLISION_DETECTION_BAND = 0.05
"""m beyond ``collision_distance`` at which a robot–scene pair starts to be constrained."""
COLLISION_STEP_GAIN = 0.5
""":math:`\\beta`: fraction of the remaining clearance a pair may close per step."""


class SceneCollisionLimit(mink.CollisionAvoidanceLimit):
    """mink's collision limit between the robot geoms and the scene geoms, where a scene geom
    can be *released* (its rows dropped) until no robot geom penetrates it any more.

    Attributes:
        released: scene geom ids not avoided at the moment; each is re-armed by the first
            :meth:`compute_qp_inequalities` at which nothing of the robot penetrates it.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        robot_geoms: Sequence[int],
        scene_geoms: Sequence[int],
        **kwargs: float,
    ) -> None:
        super().__init__(model, [(list(robot_geoms), list(scene_geoms))], **kwargs)
        scene = set(scene_geoms)
        self.pair_obstacle = np.array(
            [a if a in scene else b for a, b in self.geom_id_pairs], dtype=int
        )
        pairs = np.array(self.geom_id_pairs, dtype=int).reshape(-1, 2)
        self._first, self._second = pairs[:, 0], pairs[:, 1]
        radius = model.geom_rbound
        self._reach = radius[self._first] + radius[self._second]
        self._unbounded = (radius[self._first] == 0.0) | (radius[self._second] == 0.0)  # planes
        self.released: set[int] = set()
        self._check_fromto = np.empty(6)

    def penetrated(self, data: mujoco.MjData, obstacles: set[int]) -> set[int]:
        """Which of the scene geoms ``obstacles`` some robot geom penetrates (kinematics of
        ``data`` current). Only pairs whose bounding spheres overlap reach the exact distance
        (a broadphase: most of the robot is far from a released obstacle)."""
        centres = data.geom_xpos
        apart = np.linalg.norm(centres[self._first] - centres[self._second], axis=1)
        near = (apart < self._reach) | self._unbounded
        hits: set[int] = set()
        for pair in np.flatnonzero(near & np.isin(self.pair_obstacle, list(obstacles))).tolist():
            obstacle = int(self.pair_obstacle[pair])
            a, b = self.geom_id_pairs[pair]
            if (
                obstacle not in hits
                and mujoco.mj_geomDistance(self.model, data, a, b, 0.0, self._check_fromto) < 0.0
            ):
                hits.add(obstacle)
        return hits

    def compute_qp_inequalities(
        self, configuration: mink.Configuration, dt: float
    ) -> mink.Constraint:
        if self.released:
            still = self.penetrated(configuration.data, self.released)
            for geom in self.released - still:
                logger.info("the arm is out of %s: avoided again", obstacle_name(self.model, geom))
            self.released = still
        constraint = super().compute_qp_inequalities(configuration, dt)
        if self.released:
            rows = np.isin(self.pair_obstacle, list(self.released))
            constraint.G[rows] = 0.0
            constraint.h[rows] = np.inf
        return constraint

    def release_penetrated(self, data: mujoco.MjData, avoided: set[str]) -> None:
        """Release every scene geom some robot geom penetrates, except those of the obstacles
        named in ``avoided`` (already there and avoided: they keep mink's hold)."""
        candidates = {
            g for g in self.pair_obstacle.tolist() if obstacle_name(self.model, g) not in avoided
        }
        self.released = self.penetrated(data, candidates)

    def released_names(self) -> set[str]:
        """The names of the released obstacles."""
        return {obstacle_name(self.model, g) for g in self.released}


class CollisionModel(NamedTuple):
    """Everything of the IK that is bound to one MuJoCo model (rebuilt on a scene edit)."""

    world: CollisionWorld
    configuration: mink.Configuration
    limits: list[mink.Limit]
    """``ConfigurationLimit``, ``VelocityLimit`` (URDF speeds) and, with scene geoms, the
    collision limit."""
    collision_limit: SceneCollisionLimit | None
    build_time_s: float
    """Wall-clock time of the build."""


def build_collision_model(
    robot: Sawyer, shapes: list[CollisionShape], *, dt: float, collision_distance: float
) -> CollisionModel:
    """The robot among ``shapes`` and the configuration and limits bound to its model
    (module docstring); a pair is constrained from ``collision_distance`` +
    :data:`COLLISION_DETECTION_BAND` and kept ``collision_distance`` apart."""
    start = time.perf_counter()
    world = CollisionWorld(robot, shapes)
    model = world.model
    velocities = dict(zip(JOINT_NAMES, robot.joint_limits.velocity.tolist(), strict=True))
    limits: list[mink.Limit] = [
        mink.ConfigurationLimit(model),
        mink.VelocityLimit(model, velocities),
    ]
    scene_geoms = world.scene_geom_ids.tolist()
    collision_limit = None
    if scene_geoms:
        collision_limit = SceneCollisionLimit(
            model,
            world.robot_geom_ids.tolist(),
            scene_geoms,
            gain=collision_gain(dt),
            minimum_distance_from_collisions=collision_distance,
            collision_detection_distance=collision_distance + COLLISION_DETECTION_BAND,
        )
        limits.append(collision_limit)
    configuration = mink.Configuration(model)
    return CollisionModel(
        world, configuration, limits, collision_limit, time.perf_counter() - start
    )


def collision_gain(dt: float) -> float:
    """mink's collision ``gain`` that lets a pair close :data:`COLLISION_STEP_GAIN` of its
    clearance per step of ``dt`` s (module docstring)."""
    return COLLISION_STEP_GAIN * dt


def obstacle_name(model: mujoco.MjModel, geom: int) -> str:
    return model.geom(geom).name.removeprefix("scene/")


def describe_contacts(contacts: Sequence[Contact]) -> str:
    """``"gripper_base in narrow_gap_box 52 mm deep, right_l6 in ..."``: each (link, obstacle)
    pair once, at its deepest, the deepest first."""
    deepest: dict[tuple[str, str], float] = {}
    for c in contacts:
        key = (c.robot_link, c.obstacle)
        deepest[key] = max(deepest.get(key, 0.0), c.depth)
    ranked = sorted(deepest.items(), key=lambda item: -item[1])
    return ", ".join(
        f"{link} in {obstacle} {depth * 1e3:.0f} mm deep" for (link, obstacle), depth in ranked
    )
