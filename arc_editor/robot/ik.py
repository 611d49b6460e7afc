r"""Inverse kinematics of the Sawyer tool frame with mink: the project's one mink wrapper.

:class:`ToolIK` is the plumbing every IK here shares: a ``mink.Configuration`` of one MuJoCo
model, a ``FrameTask`` on the ``right_hand`` site, a ``PostureTask`` that keeps the redundancy
near a reference configuration, the limits, and one quadratic program per call,

.. math::

    \min_{v}\; \lVert J_F v\,\Delta t + e_F \rVert^2_{W_F}
        + c_P^2 \lVert v\,\Delta t + (q - q_P) \rVert^2 + \lambda \lVert v\,\Delta t \rVert^2
    \quad \text{s.t. the limits},

assembled here and solved by DAQP, called directly (:func:`solve_daqp`; qpsolvers for any other
backend) (:math:`W_F`: position cost 1, orientation cost 0.5).
The QP is mink's (``mink.build_ik``) but for its joint and velocity limits: on a model of hinge
and slide joints (``nq == nv``) ``ConfigurationLimit`` and ``VelocityLimit`` are the box
:math:`\max(\gamma (q_{min} - q), -\dot q_{max} \Delta t) \le \Delta q \le
\min(\gamma (q_{max} - q), \dot q_{max} \Delta t)`, handed to the solver as bounds rather than
as 28 general rows — the same feasible set and solution (3e-17 apart on the pouring
step). For the pouring teleoperation QP (every limit, three assist rows; medians, same run,
load 8 on 2 cores) ``mink.solve_ik`` took 275 µs, this 233 µs. Every other limit gives
its rows as in mink. mink's out-of-limits warning (``check_limits``) is not repeated: both users
clip into the joint limits. Two users:

* :class:`PoseIK` iterates that step to convergence (the scripted demonstrator, IK seeds);
* :class:`arc_editor.teleop.solver.TeleopSolver` takes **one** step per loop tick and adds
  velocity and collision limits, constraint assist and its degradation policy.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import daqp
import mink
import numpy as np
import qpsolvers
from numpy.typing import ArrayLike, NDArray

from arc_editor.robot.sawyer import TOOL_FRAME, Sawyer

TOOL_POSITION_COST = 1.0
"""Frame task cost per metre of tool position error."""
TOOL_ORIENTATION_COST = 0.5
"""Frame task cost per radian of tool orientation error (a radian weighs like 0.5 m)."""


def tool_target(position: ArrayLike, quaternion_wxyz: ArrayLike) -> mink.SE3:
    """The tool pose as mink's ``SE3`` (position (3,), quaternion (4,) w, x, y, z), built from
    its parameters at once (what ``SE3.from_rotation_and_translation`` stores; 9.5 vs 12 µs
    interleaved A/B, load 3.8, at every IK step)."""
    return mink.SE3(
        np.concatenate(
            (
                np.asarray(quaternion_wxyz, dtype=float).reshape(4),
                np.asarray(position, dtype=float).reshape(3),
            )
        )
    )


class IKResult(NamedTuple):
    """Outcome of one pose solve: the configuration and its remaining error."""

    q: NDArray[np.float64]
    position_error: float
    """Distance (m) between the reached and the target tool position."""
    orientation_error: float
    """Geodesic angle (rad) between the reached and the target tool orientation."""
    converged: bool
    iterations: int


class ToolIK:
    """Tool frame task, posture task and limits at a configuration of one model; one QP per
    :meth:`velocity` (see the module docstring). The tasks are built on the configuration's
    model, the limits default to its ``ConfigurationLimit``.

    Attributes:
        configuration: the mink configuration the tasks and limits are evaluated at.
        frame_task: ``FrameTask`` of site :data:`~arc_editor.robot.sawyer.TOOL_FRAME`.
        posture_task: ``PostureTask`` toward the reference configuration :math:`q_P`.
        limits: the hard limits of every step (``ConfigurationLimit`` unless given).
        dt: :math:`\\Delta t`, the step the velocity is integrated over (s).
        damping: :math:`\\lambda`, Levenberg–Marquardt damping of the whole QP.
        solver: the qpsolvers backend.
    """

    def __init__(
        self,
        configuration: mink.Configuration,
        *,
        limits: Sequence[mink.Limit] | None = None,
        posture_cost: float = 1e-3,
        frame_lm_damping: float = 1e-3,
        dt: float = 0.05,
        damping: float = 1e-4,
        solver: str = "daqp",
    ) -> None:
        model = configuration.model
        self.configuration = configuration
        self.frame_task = mink.FrameTask(
            TOOL_FRAME,
            "site",
            position_cost=TOOL_POSITION_COST,
            orientation_cost=TOOL_ORIENTATION_COST,
            lm_damping=frame_lm_damping,
        )
        self.posture_task = mink.PostureTask(model, cost=posture_cost)
        self.limits: list[mink.Limit] = (
            [mink.ConfigurationLimit(model)] if limits is None else list(limits)
        )
        self.dt = dt
        self.damping = damping
        self.solver = solver

    def rebind(self, configuration: mink.Configuration, limits: Sequence[mink.Limit]) -> None:
        """Evaluate from now on at ``configuration`` with ``limits`` (a rebuilt model of the
        same robot); the tasks and their targets are kept."""
        self.configuration = configuration
        self.limits = list(limits)

    @property
    def tasks(self) -> list[mink.Task]:
        """The frame and posture tasks, the objective of every step."""
        return [self.frame_task, self.posture_task]

    def set_target(self, position: ArrayLike, quaternion_wxyz: ArrayLike) -> mink.SE3:
        """Aim the frame task at the tool pose; returns it as an ``SE3``."""
        target = tool_target(position, quaternion_wxyz)
        self.frame_task.set_target(target)
        return target

    def velocity(
        self,
        tasks: Sequence[mink.Task] | None = None,
        limits: Sequence[mink.Limit] | None = None,
    ) -> NDArray[np.float64]:
        """One QP at the current configuration: the joint velocity (nv,) over :attr:`dt`.

        ``tasks`` and ``limits`` default to :attr:`tasks` and :attr:`limits`; an infeasible QP
        raises ``mink.NoSolutionFound``.
        """
        configuration = self.configuration
        hessian, linear = qp_objective(
            configuration, self.tasks if tasks is None else tasks, self.damping
        )
        lower, upper, rows, bounds = qp_inequalities(
            configuration, self.limits if limits is None else limits, self.dt
        )
        try:
            if self.solver == "daqp":
                delta_q = solve_daqp(hessian, linear, rows, bounds, lower, upper)
            else:
                delta_q = qpsolvers.solve_qp(
                    hessian, linear, rows, bounds, lb=lower, ub=upper, solver=self.solver
                )
        except qpsolvers.QPError as exc:
            raise mink.NoSolutionFound(self.solver) from exc
        if delta_q is None:
            raise mink.NoSolutionFound(self.solver)
        return np.asarray(delta_q) / self.dt

    def tool_errors(self, target: mink.SE3) -> tuple[float, float]:
        """Position (m) and geodesic orientation (rad) error of the tool from ``target``:
        :math:`\\lVert \\log(T^{-1} T_{tool}) \\rVert` split into translation and rotation."""
        reached = self.configuration.get_transform_frame_to_world(TOOL_FRAME, "site")
        error = target.inverse() @ reached
        return float(np.linalg.norm(error.translation())), float(
            np.linalg.norm(error.rotation().log())
        )


def qp_objective(
    configuration: mink.Configuration, tasks: Sequence[mink.Task], damping: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """:math:`(H, c)` of the tasks, as ``mink.build_ik``: :math:`\\sum W_i^T W_i` of the weighted
    residuals, the LM terms and ``damping`` on the diagonal, dense tasks added. Accumulated task
    by task rather than stacked first: the same sum without the stacking copies (70 vs 72 µs,
    interleaved A/B along the pouring teleop path, load 3.8)."""
    nv = configuration.model.nv
    hessian = np.zeros((nv, nv))
    linear = np.zeros(nv)
    diagonal = damping
    for task in tasks:
        residual = task.compute_qp_residual(configuration)
        if residual is None:
            h_task, c_task = task.compute_qp_objective(configuration)
            hessian += h_task
            linear += c_task
        else:
            weighted, error, mu = residual
            hessian += weighted.T @ weighted
            linear -= error @ weighted
            diagonal += mu
    hessian.flat[:: nv + 1] += diagonal
    return hessian, linear


def qp_inequalities(
    configuration: mink.Configuration, limits: Sequence[mink.Limit], dt: float
) -> tuple[
    NDArray[np.float64] | None,
    NDArray[np.float64] | None,
    NDArray[np.float64] | None,
    NDArray[np.float64] | None,
]:
    """Box bounds ``(lb, ub)`` from the joint and velocity limits and rows ``(G, h)`` from the
    others (module docstring); ``None`` for a part that is empty."""
    model = configuration.model
    box = model.nq == model.nv  # hinge and slide joints only: Δq is a difference of q
    lower = np.full(model.nv, -np.inf)
    upper = np.full(model.nv, np.inf)
    bounded = False
    rows: list[NDArray[np.float64]] = []
    bounds: list[NDArray[np.float64]] = []
    q = configuration.data.qpos
    for limit in limits:
        if box and type(limit) is mink.ConfigurationLimit and limit.indices.size:
            index = limit.indices
            lower[index] = np.maximum(lower[index], limit.gain * (limit.lower[index] - q[index]))
            upper[index] = np.minimum(upper[index], limit.gain * (limit.upper[index] - q[index]))
            bounded = True
            continue
        if box and type(limit) is mink.VelocityLimit and limit.indices.size:
            index = limit.indices
            lower[index] = np.maximum(lower[index], -dt * limit.limit)
            upper[index] = np.minimum(upper[index], dt * limit.limit)
            bounded = True
            continue
        inequality = limit.compute_qp_inequalities(configuration, dt)
        if not inequality.inactive:
            rows.append(inequality.G)
            bounds.append(inequality.h)
    stacked = np.vstack(rows) if rows else None
    right = np.concatenate(bounds) if bounds else None
    return (lower, upper, stacked, right) if bounded else (None, None, stacked, right)


def solve_daqp(
    hessian: NDArray[np.float64],
    linear: NDArray[np.float64],
    rows: NDArray[np.float64] | None,
    bounds: NDArray[np.float64] | None,
    lower: NDArray[np.float64] | None,
    upper: NDArray[np.float64] | None,
) -> NDArray[np.float64] | None:
    """:math:`\\min \\tfrac12 x^T H x + c^T x` s.t. ``rows @ x <= bounds``, ``lower <= x <= upper``
    by DAQP, ``None`` if it finds no solution: the call qpsolvers makes for ``solver="daqp"``
    (box first, then the rows; the same arrays and result) without its ``Problem`` and
    ``Solution`` objects: 30 vs 66-73 µs on the pouring teleoperation QP (interleaved A/B along
    its path, load 3.8)."""
    upper_parts, lower_parts = [], []
    if upper is not None and lower is not None:
        upper_parts.append(upper)
        lower_parts.append(lower)
    if bounds is not None:
        upper_parts.append(bounds)
        lower_parts.append(np.full(bounds.size, -1e30))
    if upper_parts:
        b_upper, b_lower = np.concatenate(upper_parts), np.concatenate(lower_parts)
    else:
        b_upper, b_lower = np.zeros(0), np.zeros(0)
    matrix = rows if rows is not None else np.zeros((0, linear.size))
    sense = np.zeros(b_upper.size, dtype=np.intc)
    x, _, exitflag, _ = daqp.solve(hessian, linear, matrix, b_upper, b_lower, sense)
    return x if exitflag > 0 else None


class PoseIK(ToolIK):
    """Iterated differential IK of the Sawyer tool frame: :meth:`ToolIK.velocity` integrated
    until the pose is within tolerance (joint limits from ``ConfigurationLimit``)."""

    def __init__(
        self,
        robot: Sawyer,
        *,
        posture_cost: float = 1e-3,
        dt: float = 0.05,
        damping: float = 1e-4,
        solver: str = "daqp",
    ) -> None:
        super().__init__(
            mink.Configuration(robot.model),
            posture_cost=posture_cost,
            dt=dt,
            damping=damping,
            solver=solver,
        )
        self.robot = robot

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
        """Move from ``q_start`` toward the tool pose; stops at tolerance or ``max_iterations``.
        The posture target is ``posture`` (default ``q_start``)."""
        target = self.set_target(position, quaternion_wxyz)
        q0 = self.robot.joint_limits.clip(q_start)
        self.configuration.update(q0)
        self.posture_task.set_target(np.asarray(posture if posture is not None else q0))
        iterations = 0
        for iterations in range(1, max_iterations + 1):  # noqa: B007 - reported below
            self.configuration.integrate_inplace(self.velocity(), self.dt)
            pos_err, rot_err = self.tool_errors(target)
            if pos_err < position_tolerance and rot_err < orientation_tolerance:
                break
        pos_err, rot_err = self.tool_errors(target)
        converged = pos_err < position_tolerance and rot_err < orientation_tolerance
        return IKResult(self.configuration.q.copy(), pos_err, rot_err, converged, iterations)
