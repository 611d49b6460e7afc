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
iterated to convergence: the loop (:mod:`arc_editor.teleop.loop`) calls it at 200 Hz, so the
arm converges over successive steps at most as fast as the joint velocity limits allow.

Collision pairs are every moving robot geom against every scene geom (table, task items,
enabled obstacles), on the model of :class:`arc_editor.robot.collision.CollisionWorld` (the same
one the collision checks use). mink 1.3's collision bound is :math:`\\text{gain}\\,(d - d_{min})
/ \\Delta t` although the QP variable is a displacement, so its ``gain`` is passed as
:math:`\\beta\\,\\Delta t`: then a pair may close at most a fraction :math:`\\beta` of its
remaining clearance per step (a velocity damper), whatever the rate.

Scene edits (an obstacle switched on or off in the editor) reach the IK through
:meth:`TeleopSolver.set_scene`: the collision model (MuJoCo model, ``mink.Configuration``, the
model-bound limits) is rebuilt **outside** the solver's lock — the loop keeps stepping on the old
one meanwhile — and swapped in under it between two steps with the current configuration copied
over, so no step sees a half-built model and ``q`` does not jump. Measured on the pouring scene
(``narrow_gap_box`` toggled 100 times, 2 cores): the build takes 1.7 ms median idle, 2.1 ms with
the 200 Hz loop running (the whole call 1.9 / 2.5 ms); the lock is held 0.17 ms median, 0.34 ms
at most (copying ``q``, the penetration check below), so the loop misses no deadline. Tasks and
their targets (tong, posture), assist and constraints are kept.

An obstacle switched on while the arm already penetrates it is **released**: reported
(returned and logged), and not avoided by the IK until no robot geom penetrates it any more;
from then on it is avoided as usual, from wherever the arm left it. The two other choices fail
here. *Holding* (mink's bound for a pair at or below ``collision_distance`` is
:math:`-n^\\top J \\Delta q \\le 0`: not closer) pins the arm for good when the obstacle has
parts of the hand on both sides — measured: a 5 cm ball switched on around the gripper, the
finger 1.2 mm outside it on the far side, the tong pulled out for 1500 steps and the arm did not
move. *Pushing out* has no direction when the obstacle surrounds a link (the penetration normal
of a geom whose centre is inside is arbitrary) and would move the robot without the operator.
Released, the tong leads the arm out (or through) and the QP stays feasible. Obstacles that were
already there keep mink's hold, as before.

Degradation: if the QP with assist is infeasible, the step is retried with the assist as soft
:class:`~arc_editor.teleop.assist.ConstraintTask` terms (status ``"relaxed"``); if that fails too,
the last command is kept (``"held"``). A NaN, infinite or non-unit target is ``"held"`` without
touching the state. Both are logged (rate-limited, a teleoperation loop runs at 200 Hz).
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Sequence
from typing import TYPE_CHECKING, NamedTuple

import mink
import numpy as np
from numpy.typing import ArrayLike, NDArray

from arc_editor.constraints.base import Constraint
from arc_editor.geometry import is_unit_norm, quaternion_angle
from arc_editor.robot.collision import CollisionShape, CollisionWorld, Contact
from arc_editor.robot.sawyer import JOINT_NAMES, TOOL_FRAME, Sawyer
from arc_editor.teleop.assist import ConstraintLimit, ConstraintTask, site_pose, term_jacobians
from arc_editor.teleop.collision_limit import (
    SceneCollisionLimit,
    describe_contacts,
    obstacle_name,
)
from arc_editor.teleop.rates import check_time_step

if TYPE_CHECKING:
    from arc_editor.scene import Scene

logger = logging.getLogger(__name__)

COLLISION_DETECTION_BAND = 0.05
"""m beyond ``collision_distance`` at which a robot–scene pair starts to be constrained."""
COLLISION_STEP_GAIN = 0.5
""":math:`\\beta`: fraction of the remaining clearance a pair may close per step."""
FRAME_LM_DAMPING = 10.0
"""Levenberg–Marquardt scale of the frame task, :math:`\\mu = 10\\,\\lVert W_F e_F \\rVert^2` on the
Hessian diagonal. While the tong stays unreachable (held off by an assist limit, an obstacle, a
joint limit) a dead-beat frame task with mink's default 1e-3 falls into a two-step limit cycle at
the joint velocity limits (measured: ~2 cm/step chatter and 2 mm overshoot of a 3 cm over-under
cylinder); 10 removes it and leaves the convergence to a reachable 10 cm step unchanged (32 vs 31
steps)."""
LOG_INTERVAL_S = 1.0


ASSIST_RECOVERY_RATE = 2.0
"""Fastest return into a violated constraint (m/s or rad/s). The assist is a linearisation:
when the tong drags the arm fast, second-order drift can exceed a slow recovery bound and the
violation creeps up while every QP is feasible (seen at ~1 mrad per step on the glue path with
0.2/s); 2/s out-recovers that drift and still stays far below the joint speed limits."""

CORRECTION_ITERATIONS = 2
"""Gauss–Newton corrections onto the assisted constraints after each step (see
:meth:`TeleopSolver._correct_onto_assist`)."""

ASSIST_MARGIN = 1e-3
"""How far inside its bound the assist holds a constraint (1 mm or 0.057°), so that a held
constraint passes its own Boolean test rather than sitting on the boundary within solver noise."""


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


class _CollisionModel(NamedTuple):
    """Everything of the IK that is bound to one MuJoCo model (rebuilt on a scene edit)."""

    world: CollisionWorld
    configuration: mink.Configuration
    limits: list[mink.Limit]
    collision_limit: SceneCollisionLimit | None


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
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(quat))):
        return None
    norm = float(np.linalg.norm(quat))
    if not is_unit_norm(norm):
        return None
    return p, quat / norm


class TeleopSolver:
    """Differential IK of the Sawyer tool toward a tong pose, with limits, collisions and
    optional constraint assist (see the module docstring). Thread-safe."""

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
        self.damping = damping
        self.solver = solver
        self._lock = threading.RLock()
        self._last_log = 0.0

        self.collision_distance = float(collision_distance)
        self._rebuild_lock = threading.Lock()
        self.rebuild_time_s = 0.0
        """Wall-clock time of the last collision-model build (s)."""

        built = self._build(scene.collision_shapes() if scene is not None else [])
        self._install(built)
        model = built.world.model
        self.frame_task = mink.FrameTask(
            TOOL_FRAME, "site", position_cost=1.0, orientation_cost=0.5, lm_damping=FRAME_LM_DAMPING
        )
        self.posture_task = mink.PostureTask(model, cost=posture_cost)

        self._assist = bool(assist)
        self._constraints: list[Constraint] = []
        self._assist_limits: list[ConstraintLimit] = []
        self._assist_tasks: list[ConstraintTask] = []
        self.constraints = list(constraints)
        self._target: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None
        self.reset(robot.joint_limits.clip(np.zeros(7)) if q0 is None else q0)

    # ------------------------------------------------------------------ the collision model

    def _build(self, shapes: list[CollisionShape]) -> _CollisionModel:
        """A MuJoCo model of the robot among ``shapes`` and everything bound to it: the
        ``mink.Configuration``, the joint, velocity and collision limits. Touches no state."""
        start = time.perf_counter()
        world = CollisionWorld(self.robot, shapes)
        model = world.model
        velocities = dict(zip(JOINT_NAMES, self.robot.joint_limits.velocity.tolist(), strict=True))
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
                gain=COLLISION_STEP_GAIN * self.dt,
                minimum_distance_from_collisions=self.collision_distance,
                collision_detection_distance=self.collision_distance + COLLISION_DETECTION_BAND,
            )
            limits.append(collision_limit)
        built = _CollisionModel(world, mink.Configuration(model), limits, collision_limit)
        self.rebuild_time_s = time.perf_counter() - start
        return built

    def _install(self, built: _CollisionModel) -> None:
        self.world = built.world
        self.configuration = built.configuration
        self.base_limits = built.limits
        self.collision_limit = built.collision_limit

    @property
    def released_obstacles(self) -> set[str]:
        """Names of the obstacles switched on around the arm and not avoided until it is out of
        them (module docstring)."""
        with self._lock:
            limit = self.collision_limit
            if limit is None:
                return set()
            return {obstacle_name(limit.model, g) for g in limit.released}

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
                built.configuration.update(self.configuration.q)
                limit = built.collision_limit
                if limit is not None:
                    model = built.world.model
                    candidates = {
                        g
                        for g in built.world.scene_geom_ids.tolist()
                        if obstacle_name(model, g) not in old_names - carried
                    }
                    limit.released = limit.penetrated(built.configuration.data, candidates)
                self._install(built)
                self.scene = scene
                q = self.configuration.q[: self.robot.dof].copy()
                released = self.released_obstacles
        logger.info(
            "teleop IK now collides with %d scene shapes (rebuilt in %.1f ms)",
            len(shapes),
            self.rebuild_time_s * 1e3,
        )
        if not released:
            return []
        contacts = [c for c in built.world.contacts(q) if c.obstacle in released]
        logger.warning(
            "the arm is inside an obstacle switched on (%s): not avoided until it is out",
            describe_contacts(contacts),
        )
        return contacts

    # ------------------------------------------------------------------ state

    @property
    def q(self) -> NDArray[np.float64]:
        """The current (last commanded) configuration (7,), a copy."""
        with self._lock:
            return self.configuration.q[: self.robot.dof].copy()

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
        return list(self._constraints)

    @constraints.setter
    def constraints(self, constraints: Sequence[Constraint]) -> None:
        items = list(constraints)
        for item in items:
            if not isinstance(item, Constraint):
                raise TypeError(f"constraints must be Constraint objects, got {item!r}")
        with self._lock:
            self._constraints = items
            self._assist_limits = [
                ConstraintLimit(c, margin=-ASSIST_MARGIN, recovery_rate=ASSIST_RECOVERY_RATE)
                for c in items
            ]
            self._assist_tasks = [
                ConstraintTask(c, cost=10.0, margin=-ASSIST_MARGIN) for c in items
            ]

    def reset(self, q: ArrayLike) -> None:
        """Jump to configuration ``q`` (7,) (clipped into the joint limits); it becomes the
        posture the redundancy is drawn toward."""
        array = np.asarray(q, dtype=float)
        if array.shape != (self.robot.dof,) or not np.all(np.isfinite(array)):
            raise ValueError(f"q must be 7 finite joint values, got {array!r}")
        q_clipped = self.robot.joint_limits.clip(array)
        with self._lock:
            self.configuration.update(q_clipped)
            self.posture_task.set_target(q_clipped)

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
            self.frame_task.set_target(
                mink.SE3.from_rotation_and_translation(mink.SO3(target[1]), target[0])
            )
            tasks: list[mink.Task] = [self.frame_task, self.posture_task]
            attempts: list[tuple[str, list[mink.Task], list[mink.Limit]]] = []
            if self._assist and self._assist_limits:
                attempts.append(("ok", tasks, [*self.base_limits, *self._assist_limits]))
                attempts.append(("relaxed", [*tasks, *self._assist_tasks], self.base_limits))
            else:
                attempts.append(("ok", tasks, self.base_limits))
            held_before = (
                [
                    term_jacobians(self.configuration, lim.constraint).value <= 0.0
                    for lim in self._assist_limits
                ]
                if self._assist
                else []
            )
            for status, attempt_tasks, limits in attempts:
                velocity = self._solve(attempt_tasks, limits)
                if velocity is not None:
                    if status != "ok":
                        self._log("assist infeasible with the limits: applied softly (relaxed)")
                    self._integrate(velocity)
                    if status == "ok" and self._assist and self._assist_limits:
                        self._correct_onto_assist(held_before)
                    return self._result(status, start)
            self._log("IK step infeasible: keeping the last command (held)")
            return self._result("held", start)

    def _solve(self, tasks: list[mink.Task], limits: list[mink.Limit]) -> np.ndarray | None:
        try:
            velocity = mink.solve_ik(
                self.configuration, tasks, self.dt, self.solver, self.damping, limits=limits
            )
        except (mink.MinkError, ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
            logger.debug("QP failed: %s", exc)
            return None
        if not np.all(np.isfinite(velocity)):
            return None
        return velocity

    def _correct_onto_assist(self, held_before: list[NDArray[np.bool_]]) -> None:
        """Pull the arm back onto the assisted constraints after the linearised step.

        The QP bounds each term to first order only; with a tight cone (5°) and a fast tong,
        the second-order change of a step can exceed the bound and a violation creeps up
        while every QP is feasible. A few Gauss–Newton steps on the violated terms,
        :math:`\\Delta q = -J^+ (r + \\text{margin})` (minimum norm, per-step joint change
        capped by the velocity limits), remove it; the joint limits are kept by clipping.
        Only terms that held before the step are corrected: a constraint switched on while
        violated still returns at the bounded recovery rate, without a jump.
        """
        dof = self.robot.dof
        cap = self.robot.joint_limits.velocity * self.dt
        for _ in range(CORRECTION_ITERATIONS):
            rows, values = [], []
            for limit, held in zip(self._assist_limits, held_before, strict=True):
                terms = term_jacobians(self.configuration, limit.constraint)
                violated = (terms.value > -ASSIST_MARGIN / 2) & held
                rows.append(terms.jacobian[violated, :dof])
                values.append(terms.value[violated] + ASSIST_MARGIN)
            jacobian = np.vstack(rows) if rows else np.zeros((0, dof))
            if jacobian.shape[0] == 0:
                return
            residual = np.concatenate(values)
            step = -np.linalg.lstsq(jacobian, residual, rcond=None)[0]
            step = np.clip(step, -cap, cap)
            q = self.configuration.q.copy()
            q[:dof] = self.robot.joint_limits.clip(q[:dof] + step)
            self.configuration.update(q)

    def _integrate(self, velocity: np.ndarray) -> None:
        q = self.configuration.integrate(velocity, self.dt)
        self.configuration.update(self.robot.joint_limits.clip(q[: self.robot.dof]))

    def _result(self, status: str, start: float) -> StepResult:
        q = self.configuration.q[: self.robot.dof].copy()
        position, quat = site_pose(self.configuration, TOOL_FRAME)
        if self._target is None:
            position_error = orientation_error = 0.0
        else:
            position_error = float(np.linalg.norm(self._target[0] - position))
            orientation_error = float(quaternion_angle(self._target[1], quat))
        elapsed = time.perf_counter() - start
        return StepResult(q, position, quat, position_error, orientation_error, status, elapsed)

    def _log(self, message: str) -> None:
        now = time.monotonic()
        if now - self._last_log >= LOG_INTERVAL_S:
            self._last_log = now
            logger.warning(message)
        else:
            logger.debug(message)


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
