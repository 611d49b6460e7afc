"""One differential-IK step of the Sawyer toward the tong pose (mink + daqp).

Each :meth:`TeleopSolver.step` solves one quadratic program in the joint displacement
:math:`\\Delta q` and integrates it, :math:`q \\leftarrow q + \\Delta q`:

.. math::

    \\min_{\\Delta q}\\; \\lVert J_F \\Delta q + e_F \\rVert^2_{W_F}
        + c_P^2 \\lVert \\Delta q + (q - q_P) \\rVert^2 + \\lambda \\lVert \\Delta q \\rVert^2
    \\quad \\text{s.t.}\\quad
    \\begin{cases}
        q_{min} - q \\le \\Delta q \\le q_{max} - q & \\text{(ConfigurationLimit, gain 0.95)}\\\\
        |\\Delta q_i| \\le \\dot q_{i,max}\\, \\Delta t & \\text{(VelocityLimit, URDF)}\\\\
        -n_c^\\top J_c \\Delta q \\le \\beta\\,(d_c - d_{min}) & \\text{(collision pairs)}\\\\
        \\partial_q r_j \\Delta q \\le \\max(\\alpha (m - r_j), -\\rho \\Delta t)
            & \\text{(ConstraintLimit, assist on)}
    \\end{cases}

with :math:`e_F` the ``FrameTask`` error of site ``right_hand`` toward the tong pose and
:math:`q_P` the posture of the last :meth:`~TeleopSolver.reset`. It is **one** step, not
iterated to convergence: the loop (:mod:`arc_editor.teleop.loop`) calls it at 1 kHz, or at
200 Hz where the machine does not hold 1 kHz, so the arm converges over successive steps at most
as fast as the joint velocity limits allow. The bounds are per step and follow the rate
(:meth:`TeleopSolver.set_time_step`).

Collisions, joint and velocity limits come from the model of the robot among the scene
(:func:`~arc_editor.teleop.collision_limit.build_collision_model`, the model the collision checks
use); the frame and posture tasks and the QP are :class:`arc_editor.robot.ik.ToolIK`'s, the one
mink wrapper of the project; the assist terms are
:class:`~arc_editor.teleop.assist.ConstraintAssist`'s.

Scene edits (an obstacle switched on or off in the editor) reach the IK through
:meth:`TeleopSolver.set_scene`: the collision model (MuJoCo model, ``mink.Configuration``, the
model-bound limits) is rebuilt **outside** the solver's lock — the loop keeps stepping on the old
one meanwhile — and swapped in under it between two steps with the current configuration copied
over, so no step sees a half-built model and ``q`` does not jump. Measured on the pouring scene
(``narrow_gap_box`` toggled 100 times, 2 cores): the build takes 1.7 ms median idle, 2.1 ms with
the 200 Hz loop running (the whole call 1.9 / 2.5 ms); the lock is held 0.17 ms median, 0.34 ms
at most (copying ``q``, the penetration check), so the loop misses no deadline. Tasks and
their targets (tong, posture), assist and constraints are kept. An obstacle switched on while the
arm already penetrates it is *released* until the arm is out of it (why:
:mod:`arc_editor.teleop.collision_limit`); obstacles that were already there keep mink's hold.

Degradation: if the QP with assist is infeasible, the step is retried with the assist as soft
:class:`~arc_editor.teleop.assist.ConstraintTask` terms (status ``"relaxed"``); if that fails too,
the last command is kept (``"held"``). A NaN, infinite or non-unit target is ``"held"`` without
touching the state. Both are logged (rate-limited, a teleoperation loop runs at up to 1 kHz).
"""

from __future__ import annotations

import logging
import math
import threading
import time
from collections.abc import Sequence
from typing import TYPE_CHECKING, NamedTuple

import mink
import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from arc_editor.constraints.base import Constraint
from arc_editor.geometry import is_unit_norm
from arc_editor.robot.collision import Contact
from arc_editor.robot.ik import ToolIK
from arc_editor.robot.sawyer import TOOL_FRAME, Sawyer
from arc_editor.teleop.assist import (
    ASSIST_RECOVERY_RATE,
    ConstraintAssist,
    site_pose,
)
from arc_editor.teleop.collision_limit import (
    CollisionModel,
    build_collision_model,
    collision_gain,
    describe_contacts,
)
from arc_editor.teleop.rates import check_time_step

if TYPE_CHECKING:
    from arc_editor.scene import Scene
    from arc_editor.scene.shapes import CollisionShape

__all__ = ["ASSIST_RECOVERY_RATE", "StepResult", "TeleopSolver", "check_target", "solve_until"]

logger = logging.getLogger(__name__)

FRAME_LM_DAMPING = 10.0
"""Levenberg–Marquardt scale of the frame task, :math:`\\mu = 10\\,\\lVert W_F e_F \\rVert^2` on the
Hessian diagonal. While the tong stays unreachable (held off by an assist limit, an obstacle, a
joint limit) a dead-beat frame task with mink's default 1e-3 falls into a two-step limit cycle at
the joint velocity limits (measured: ~2 cm/step chatter and 2 mm overshoot of a 3 cm over-under
cylinder); 10 removes it and leaves the convergence to a reachable 10 cm step unchanged (32 vs 31
steps)."""
LOG_INTERVAL_S = 1.0


class StepResult(NamedTuple):
    """The outcome of one IK step."""

    q: NDArray[np.float64]
    """Joint configuration (7,) after the step (the commanded one)."""
    position: NDArray[np.float64]
    """Tool position (3,) at ``q``, base frame."""
    quaternion_wxyz: NDArray[np.float64]
    """Tool orientation (4,) at ``q``, w ≥ 0."""
    position_error: float
    """Distance (m) between the tong and the tool."""
    orientation_error: float
    """Geodesic angle (rad) between the tong and the tool orientation."""
    status: str
    """``"ok"``; ``"relaxed"``: the hard assist was infeasible and was applied softly;
    ``"held"``: QP infeasible or bad target, the last command is kept."""
    solve_time_s: float
    """Wall-clock time of the step."""


def check_target(
    position: ArrayLike, quaternion_wxyz: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    """The target as a position (3,) and a unit quaternion (4,), or ``None`` when it has
    NaN/inf values, the wrong shape or a quaternion whose norm is not 1 (±
    :data:`~arc_editor.geometry.UNIT_NORM_TOLERANCE`)."""
    try:
        p = np.asarray(position, dtype=float).reshape(3)
        quat = np.asarray(quaternion_wxyz, dtype=float).reshape(4)
    except (TypeError, ValueError):
        return None
    values = quat.tolist()  # scalar maths: this runs twice per tick of a 1 kHz loop
    if not all(map(math.isfinite, p.tolist() + values)):
        return None
    norm = math.hypot(*values)
    if not is_unit_norm(norm):
        return None
    return p, quat / norm


class TeleopSolver:
    """Differential IK of the Sawyer tool toward a tong pose, with limits, collisions and
    optional constraint assist (see the module docstring). Thread-safe.

    Attributes:
        ik: the mink plumbing (configuration, frame and posture tasks, base limits, the QP),
            rebound to a new collision model on a scene edit.
    """

    def __init__(
        self,
        robot: Sawyer,
        scene: Scene | None = None,
        *,
        constraints: Sequence[Constraint] = (),
        assist: bool = False,
        dt: float = 1 / 200,
        collision_distance: float = 0.02,
        q0: ArrayLike | None = None,
        posture_cost: float = 1e-3,
        damping: float = 1e-6,
        solver: str = "daqp",
    ) -> None:
        self.dt = check_time_step(dt)
        self.robot = robot
        self.scene = scene
        self._lock = threading.RLock()
        self._last_log = 0.0

        self.collision_distance = float(collision_distance)
        self._rebuild_lock = threading.Lock()
        self.rebuild_time_s = 0.0
        """Wall-clock time of the last collision-model build (s)."""

        built = self._build(scene.collision_shapes() if scene is not None else [])
        self.ik = ToolIK(
            built.configuration,
            limits=built.limits,
            posture_cost=posture_cost,
            frame_lm_damping=FRAME_LM_DAMPING,
            dt=self.dt,
            damping=damping,
            solver=solver,
        )
        self._install(built)

        self._assist = bool(assist)
        self._assist_terms = ConstraintAssist()
        self.constraints = list(constraints)
        self._target: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None
        self.reset(robot.joint_limits.clip(np.zeros(7)) if q0 is None else q0)

    # ------------------------------------------------------------------ the collision model

    def _build(self, shapes: list[CollisionShape]) -> CollisionModel:
        built = build_collision_model(
            self.robot, shapes, dt=self.dt, collision_distance=self.collision_distance
        )
        self.rebuild_time_s = built.build_time_s
        return built

    def _install(self, built: CollisionModel) -> None:
        self.world = built.world
        self.collision_limit = built.collision_limit
        self.ik.rebind(built.configuration, built.limits)

    @property
    def released_obstacles(self) -> set[str]:
        """Names of the obstacles switched on around the arm and not avoided until it is out of
        them (module docstring)."""
        with self._lock:
            limit = self.collision_limit
            return set() if limit is None else limit.released_names()

    def set_scene(self, scene: Scene | None) -> list[Contact]:
        """Collide with ``scene`` from the next step on (an obstacle was switched on or off).

        The new collision model is built without the lock (the loop keeps stepping on the old
        one meanwhile) and swapped in under it with the current configuration, so ``q``, the
        tong and posture targets, assist and constraints carry over unchanged. Nothing is
        rebuilt when the collision shapes are the same. A newly enabled obstacle that the arm
        already penetrates is released until the arm is out of it (module docstring); returns
        the penetrating robot–obstacle contacts of the released obstacles (and logs them).
        """
        with self._rebuild_lock:  # serialise concurrent edits: the last one in wins
            shapes = scene.collision_shapes() if scene is not None else []
            if shapes == self.world.shapes:
                with self._lock:
                    self.scene = scene
                return []
            built = self._build(shapes)
            old_names = {shape.name for shape in self.world.shapes}
            with self._lock:
                carried = self.released_obstacles
                built.configuration.update(self.ik.configuration.q)
                if built.collision_limit is not None:
                    built.collision_limit.release_penetrated(
                        built.configuration.data, old_names - carried
                    )
                self._install(built)
                self.scene = scene
                q = self.ik.configuration.q[: self.robot.dof].copy()
                released = self.released_obstacles
        logger.info(
            "teleop IK now collides with %d scene shapes (rebuilt in %.1f ms)",
            len(shapes),
            self.rebuild_time_s * 1e3,
        )
        if not released:
            return []
        contacts = [c for c in built.world.hull_contacts(q) if c.obstacle in released]
        logger.warning(
            "the arm is inside an obstacle switched on (%s): not avoided until it is out",
            describe_contacts(contacts),
        )
        return contacts

    def set_time_step(self, dt: float) -> None:
        """Step over ``dt`` (s) from the next step on: the loop changed its rate (1 kHz fell
        back to 200 Hz). The velocity limits, the assist's recovery and the collision damper
        are per step, so they follow; the configuration and the targets carry over."""
        dt = check_time_step(dt)
        with self._rebuild_lock, self._lock:
            self.dt = dt
            self.ik.dt = dt
            if self.collision_limit is not None:
                self.collision_limit.gain = collision_gain(dt)

    # ------------------------------------------------------------------ state

    @property
    def q(self) -> NDArray[np.float64]:
        """The current (last commanded) configuration (7,), a copy."""
        with self._lock:
            return self.ik.configuration.q[: self.robot.dof].copy()

    @property
    def assist(self) -> bool:
        """Whether the constraints are hard limits of the IK."""
        return self._assist

    @assist.setter
    def assist(self, on: bool) -> None:
        with self._lock:
            self._assist = bool(on)

    @property
    def constraints(self) -> list[Constraint]:
        """The constraints the assist holds (a copy; assign a new list to change them)."""
        return list(self._assist_terms.constraints)

    @constraints.setter
    def constraints(self, constraints: Sequence[Constraint]) -> None:
        terms = ConstraintAssist(constraints)
        with self._lock:
            self._assist_terms = terms

    def reset(self, q: ArrayLike) -> None:
        """Jump to configuration ``q`` (7,) (clipped into the joint limits); it becomes the
        posture the redundancy is drawn toward."""
        array = np.asarray(q, dtype=float)
        if array.shape != (self.robot.dof,) or not np.all(np.isfinite(array)):
            raise ValueError(f"q must be 7 finite joint values, got {array!r}")
        q_clipped = self.robot.joint_limits.clip(array)
        with self._lock:
            self.ik.configuration.update(q_clipped)
            self.ik.posture_task.set_target(q_clipped)

    # ------------------------------------------------------------------ the step

    def step(self, position: ArrayLike, quaternion_wxyz: ArrayLike) -> StepResult:
        """One differential-IK step toward the tong pose (see the module docstring)."""
        start = time.perf_counter()
        target = check_target(position, quaternion_wxyz)
        with self._lock:
            if target is None:
                self._log("refused a NaN, infinite or non-unit tong target; holding")
                return self._result("held", start)
            self._target = target
            ik, assist = self.ik, self._assist_terms
            ik.set_target(*target)
            tasks = ik.tasks
            assisted = self._assist and bool(assist)
            attempts: list[tuple[str, list[mink.Task], list[mink.Limit]]] = []
            if assisted:
                attempts.append(("ok", tasks, [*ik.limits, *assist.limits]))
                attempts.append(("relaxed", [*tasks, *assist.tasks], ik.limits))
            else:
                attempts.append(("ok", tasks, ik.limits))
            held_before = assist.held(ik.configuration) if assisted else []
            for status, attempt_tasks, limits in attempts:
                velocity = self._solve(attempt_tasks, limits)
                if velocity is not None:
                    if status != "ok":
                        self._log("assist infeasible with the limits: applied softly (relaxed)")
                    self._integrate(velocity)
                    if status == "ok" and assisted:
                        assist.correct(
                            ik.configuration, held_before, self.robot.joint_limits, self.dt
                        )
                    return self._result(status, start)
            self._log("IK step infeasible: keeping the last command (held)")
            return self._result("held", start)

    def _solve(self, tasks: list[mink.Task], limits: list[mink.Limit]) -> np.ndarray | None:
        try:
            velocity = self.ik.velocity(tasks, limits)
        except (mink.MinkError, ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
            logger.debug("QP failed: %s", exc)
            return None
        if not np.all(np.isfinite(velocity)):
            return None
        return velocity

    def _integrate(self, velocity: np.ndarray) -> None:
        configuration = self.ik.configuration
        q = configuration.integrate(velocity, self.dt)
        configuration.update(self.robot.joint_limits.clip(q[: self.robot.dof]))

    def _result(self, status: str, start: float) -> StepResult:
        q = self.ik.configuration.q[: self.robot.dof].copy()
        position, quat = site_pose(self.ik.configuration, TOOL_FRAME)
        if self._target is None:
            position_error = orientation_error = 0.0
        else:
            position_error = math.dist(self._target[0], position)
            orientation_error = orientation_angle(self._target[1], quat)
        elapsed = time.perf_counter() - start
        return StepResult(q, position, quat, position_error, orientation_error, status, elapsed)

    def _log(self, message: str) -> None:
        now = time.monotonic()
        if now - self._last_log >= LOG_INTERVAL_S:
            self._last_log = now
            logger.warning(message)
        else:
            logger.debug(message)


def orientation_angle(a: NDArray[np.float64], b: NDArray[np.float64]) -> float:
    """Geodesic angle (rad) between unit quaternions ``a`` and ``b``: what
    :func:`~arc_editor.geometry.quaternion_angle` gives, by MuJoCo's ``mju_subQuat`` (the
    rotation vector of :math:`\\bar b \\otimes a`, shortest way round) in 1.8 µs instead of 30-70 µs
    of small-array numpy, once per step."""
    rotation = np.empty(3)
    mujoco.mju_subQuat(rotation, np.ascontiguousarray(a), np.ascontiguousarray(b))
    return math.hypot(*rotation.tolist())


def solve_until(
    solver: TeleopSolver,
    position: ArrayLike,
    quaternion_wxyz: ArrayLike,
    *,
    max_steps: int = 2000,
    position_tolerance: float = 1e-3,
    orientation_tolerance: float = 1e-2,
) -> tuple[StepResult, int]:
    """Step toward a static target until within tolerance (or ``max_steps``), as the loop would.

    Returns the last result and the number of steps taken.
    """
    result = solver.step(position, quaternion_wxyz)
    steps = 1
    while steps < max_steps and not (
        result.position_error < position_tolerance
        and result.orientation_error < orientation_tolerance
    ):
        result = solver.step(position, quaternion_wxyz)
        steps += 1
    return result, steps
