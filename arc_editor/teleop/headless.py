"""Drive the teleoperation IK from a scripted tong path, without a browser.

The same solver the editor's Teleop folder uses steps at the loop rate toward the tong pose
interpolated at each instant; a :class:`~arc_editor.teleop.recorder.Recorder` samples the result
as a demonstration, applying the path's constraint toggles. As in the editor, the assist (when
on) holds exactly the constraints toggled on at that moment, and compliance is measured over the
steps where each is on. Simulated time, so a run is deterministic and as fast as the solver
allows. Each step is also held against the loop's deadline (one period): in simulated time a
step longer than the period is a miss (compute alone); ``realtime=True`` paces the steps on the
loop's :class:`~arc_editor.teleop.schedule.FixedRateSchedule` and counts its misses (compute,
sleep and scheduling), as the editor's loop would — the trajectory is the same either way.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from arc_editor.constraints import ConstraintSet
from arc_editor.demos.model import Demonstration
from arc_editor.errors import ArcEditorError
from arc_editor.robot import Sawyer
from arc_editor.robot.ik import PoseIK
from arc_editor.teleop.rates import check_rate
from arc_editor.teleop.recorder import Recorder
from arc_editor.teleop.schedule import FixedRateSchedule
from arc_editor.teleop.solver import TeleopSolver
from arc_editor.teleop.tong_path import TongPath, interpolate, loop_steps


class TeleopRun(NamedTuple):
    """What a scripted teleoperation produced and how well it went."""

    demo: Demonstration
    position_errors: NDArray[np.float64]
    """Tong-to-end-effector distance (m) at every loop step."""
    compliance: dict[str, float]
    """Per constraint toggled on somewhere, the fraction of the steps it is on that satisfy it."""
    statuses: dict[str, int]
    """How many steps ended ``ok``, ``relaxed`` or ``held``."""
    step_times: NDArray[np.float64]
    rate_hz: float = 200.0
    missed_deadlines: int = 0
    """Steps that missed their deadline (module docstring)."""
    realtime: bool = False
    """Whether the steps were paced in real time (else simulated time)."""

    @property
    def miss_fraction(self) -> float:
        steps = len(self.position_errors)
        return self.missed_deadlines / steps if steps else 0.0

    def summary(self) -> dict[str, object]:
        errors = self.position_errors
        return {
            "frames": self.demo.n_frames,
            "steps": len(errors),
            "tracking_error_mm": {
                "mean": float(np.mean(errors) * 1e3),
                "p95": float(np.percentile(errors, 95) * 1e3),
                "max": float(np.max(errors) * 1e3),
            },
            "compliance_percent": {k: 100.0 * v for k, v in self.compliance.items()},
            "statuses": self.statuses,
            "step_ms": {
                "p50": float(np.percentile(self.step_times, 50) * 1e3),
                "p99": float(np.percentile(self.step_times, 99) * 1e3),
            },
            "deadlines": {
                "rate_hz": self.rate_hz,
                "missed": self.missed_deadlines,
                "miss_fraction": self.miss_fraction,
                "realtime": self.realtime,
            },
        }


READY_Q = np.array([0.5889, 0.5130, -0.5851, 0.6178, 0.9866, -0.8805, -1.3760])
"""The lab's ready configuration (the pouring recordings' start), where teleoperation begins."""


def starting_configuration(
    robot: Sawyer,
    position: NDArray[np.float64],
    quaternion_wxyz: NDArray[np.float64],
    seeds: tuple[NDArray[np.float64], ...] = (),
) -> NDArray[np.float64]:
    """IK of the tong's first pose from the given seeds, then :data:`READY_Q`, then zero.

    Raises :class:`ArcEditorError` when no seed reaches it (within 1 cm and 3°).
    """
    ik = PoseIK(robot)
    best = None
    for seed in (*seeds, READY_Q, np.zeros(7)):
        result = ik.solve(position, quaternion_wxyz, seed, max_iterations=400)
        if result.position_error < 0.01 and result.orientation_error < np.radians(3):
            return result.q
        if best is None or result.position_error < best.position_error:
            best = result
    raise ArcEditorError(
        f"the tong path starts out of reach: {best.position_error * 1e3:.0f} mm away"  # type: ignore[union-attr]
    )


def run_tong_path(
    solver: TeleopSolver,
    path: TongPath,
    constraints: ConstraintSet,
    *,
    rate_hz: float = 200.0,
    record_hz: float = 20.0,
    scene_name: str | None = None,
    q_start: NDArray[np.float64] | None = None,
    progress: Callable[[float], None] | None = None,
    realtime: bool = False,
) -> TeleopRun:
    """Follow ``path`` from its first pose; record a demonstration; measure compliance.

    The robot starts at ``q_start``, by default the IK solution of the path's first pose from
    the lab's ready configuration (as a user would first grab the tong where the robot is).
    A rate that is not finite and positive raises :class:`~arc_editor.errors.ParameterError`, a
    path too long for the rate :class:`~arc_editor.teleop.tong_path.TongPathError`.
    ``realtime`` paces the steps at the rate (module docstring).
    """
    rate_hz = check_rate(rate_hz)
    record_hz = check_rate(record_hz, "record_hz")
    loop_steps(path, rate_hz)  # before the step buffers below are allocated
    times = np.asarray(path.time)
    start_position, start_quat, _ = interpolate(path, float(times[0]))
    if q_start is None:
        hint = path.metadata.get("start_q")
        seeds = (np.asarray(hint, dtype=float),) if hint is not None else ()
        q_start = starting_configuration(solver.robot, start_position, start_quat, seeds)
    solver.reset(q_start)
    recorder = Recorder(rate_hz=record_hz)
    recorder.start(float(times[0]))
    toggle_at = {int(i): ids for i, ids in enumerate(path.toggles) if ids}
    toggled_until = -1
    steps = np.arange(float(times[0]), float(times[-1]) + 1e-9, 1.0 / rate_hz)
    errors = np.empty(len(steps))
    step_times = np.empty(len(steps))
    positions = np.empty((len(steps), 3))
    quats = np.empty((len(steps), 4))
    statuses: dict[str, int] = {}
    applied_steps = np.zeros((len(steps), len(constraints)), dtype=bool)
    ids = list(constraints)
    schedule = FixedRateSchedule(rate_hz) if realtime else None
    missed = 0
    for index, time in enumerate(steps):
        if schedule is not None:
            schedule.wait()
        frame = int(np.searchsorted(times, time, side="right") - 1)
        changed = False
        for pending in range(toggled_until + 1, frame + 1):
            for constraint_id in toggle_at.get(pending, ()):
                recorder.toggle(constraint_id)
                changed = True
        toggled_until = max(toggled_until, frame)
        if changed or index == 0:
            # the assist holds exactly the constraints toggled on at this moment
            solver.constraints = [constraints[c] for c in ids if c in recorder.active]
        applied_steps[index] = [c in recorder.active for c in ids]
        position, quat, gripper_open = interpolate(path, float(time))
        result = solver.step(position, quat)
        if schedule is not None:
            missed += schedule.finish()
        else:
            missed += result.solve_time_s > 1.0 / rate_hz
        errors[index] = result.position_error
        step_times[index] = result.solve_time_s
        positions[index], quats[index] = result.position, result.quaternion_wxyz
        statuses[result.status] = statuses.get(result.status, 0) + 1
        recorder.capture(
            float(time),
            result.q,
            result.position,
            result.quaternion_wxyz,
            gripper_open=bool(gripper_open),
        )
        if progress is not None and index % 200 == 0:
            progress(index / len(steps))
    demo = recorder.stop(name=f"teleop_{path.scene or 'run'}", scene=scene_name or path.scene)
    compliance = {}
    for column, cid in enumerate(ids):
        applied = applied_steps[:, column]
        if applied.any():
            ok = constraints[cid].test(positions[applied], quats[applied])
            compliance[cid] = float(np.mean(ok))
    return TeleopRun(
        demo, errors, compliance, statuses, step_times, rate_hz, missed, schedule is not None
    )
