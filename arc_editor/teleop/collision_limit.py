"""mink's collision limit against the scene, where an obstacle switched on around the arm can be
*released* until the arm is out of it (see :mod:`arc_editor.teleop.solver` for why)."""

from __future__ import annotations

import logging
from collections.abc import Sequence

import mink
import mujoco
import numpy as np

from arc_editor.robot.collision import Contact

logger = logging.getLogger(__name__)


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
        self.released: set[int] = set()
        self._check_fromto = np.empty(6)

    def penetrated(self, data: mujoco.MjData, obstacles: set[int]) -> set[int]:
        """Which of the scene geoms ``obstacles`` some robot geom penetrates (kinematics of
        ``data`` current)."""
        hits: set[int] = set()
        for (a, b), obstacle in zip(self.geom_id_pairs, self.pair_obstacle.tolist(), strict=True):
            if (
                obstacle in obstacles
                and obstacle not in hits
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
