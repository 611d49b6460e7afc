"""Pose inverse kinematics for the tool frame with mink (differential IK iterated to convergence).

Used by the scripted demonstrator and as the base of the teleoperation loop: a ``FrameTask`` on
the ``right_hand`` site, a light posture task that keeps the redundancy near the start
configuration, and mink's ``ConfigurationLimit`` so joint limits are never crossed.
"""

from __future__ import annotations

from typing import NamedTuple

import mink
import numpy as np
from numpy.typing import ArrayLike, NDArray

from arc_editor.robot.sawyer import TOOL_FRAME, Sawyer


class IKResult(NamedTuple):
    """Outcome of one pose solve: the configuration and its remaining error."""

    q: NDArray[np.float64]
    position_error: float
    """Distance (m) between the reached and the target tool position."""
    orientation_error: float
    """Geodesic angle (rad) between the reached and the target tool orientation."""
    converged: bool
    iterations: int


class PoseIK:
    """Iterated differential IK of the Sawyer tool frame."""

    def __init__(
        self,
        robot: Sawyer,
        *,
        posture_cost: float = 1e-3,
        dt: float = 0.05,
        damping: float = 1e-4,
        solver: str = "daqp",
    ) -> None:
        self.robot = robot
        self.configuration = mink.Configuration(robot.model)
        self.frame_task = mink.FrameTask(
            TOOL_FRAME, "site", position_cost=1.0, orientation_cost=0.5, lm_damping=1e-3
        )
        self.posture_task = mink.PostureTask(robot.model, cost=posture_cost)
        self.limits: list[mink.Limit] = [mink.ConfigurationLimit(robot.model)]
        self.dt = dt
        self.damping = damping
        self.solver = solver

    def solve(
        self,
        position: ArrayLike,
        quaternion_wxyz: ArrayLike,
        q_start: ArrayLike,
        *,
        max_iterations: int = 60,
        position_tolerance: float = 5e-4,
        orientation_tolerance: float = 2e-3,
        posture: ArrayLike | None = None,
    ) -> IKResult:
        """Move from ``q_start`` toward the tool pose; stops at tolerance or ``max_iterations``."""
        target = mink.SE3.from_rotation_and_translation(
            mink.SO3(np.asarray(quaternion_wxyz, dtype=float)), np.asarray(position, dtype=float)
        )
        self.frame_task.set_target(target)
        q0 = self.robot.joint_limits.clip(q_start)
        self.configuration.update(q0)
        self.posture_task.set_target(np.asarray(posture if posture is not None else q0))
        tasks = [self.frame_task, self.posture_task]
        iterations = 0
        for iterations in range(1, max_iterations + 1):  # noqa: B007 - reported below
            velocity = mink.solve_ik(
                self.configuration, tasks, self.dt, self.solver, self.damping, limits=self.limits
            )
            self.configuration.integrate_inplace(velocity, self.dt)
            pos_err, rot_err = self._errors(target)
            if pos_err < position_tolerance and rot_err < orientation_tolerance:
                break
        pos_err, rot_err = self._errors(target)
        converged = pos_err < position_tolerance and rot_err < orientation_tolerance
        return IKResult(self.configuration.q.copy(), pos_err, rot_err, converged, iterations)

    def _errors(self, target: mink.SE3) -> tuple[float, float]:
        reached = self.configuration.get_transform_frame_to_world(TOOL_FRAME, "site")
        error = target.inverse() @ reached
        return float(np.linalg.norm(error.translation())), float(
            np.linalg.norm(error.rotation().log())
        )
