"""ARPOC-LfD teleoperation: a live mink IK loop that makes the Sawyer follow a virtual tong.

:mod:`~arc_editor.teleop.solver` (one IK step with limits, collisions and constraint assist, on
:class:`arc_editor.robot.ik.ToolIK`), :mod:`~arc_editor.teleop.assist` (constraints as mink
limits and tasks), :mod:`~arc_editor.teleop.collision_limit` (the scene's collision model),
:mod:`~arc_editor.teleop.loop` (the fixed-rate thread), :mod:`~arc_editor.teleop.schedule`
(its schedule, missed deadlines and the 1 kHz → 200 Hz fallback),
:mod:`~arc_editor.teleop.recorder`, :mod:`~arc_editor.teleop.tong_path` (tong path files)
and :mod:`~arc_editor.teleop.tong_script` (the scripted ones). No viser here.
"""

from arc_editor.teleop.assist import (
    ConstraintLimit,
    ConstraintTask,
    TermJacobians,
    residual_jacobian,
    term_jacobians,
    world_site_jacobian,
)
from arc_editor.teleop.loop import LoopStats, TeleopLoop
from arc_editor.teleop.schedule import FixedRateSchedule, RateFallback
from arc_editor.teleop.solver import StepResult, TeleopSolver, check_target, solve_until

__all__ = [
    "ConstraintLimit",
    "ConstraintTask",
    "FixedRateSchedule",
    "LoopStats",
    "RateFallback",
    "StepResult",
    "TeleopLoop",
    "TeleopSolver",
    "TermJacobians",
    "check_target",
    "residual_jacobian",
    "solve_until",
    "term_jacobians",
    "world_site_jacobian",
]
