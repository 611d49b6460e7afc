"""The loop's fixed-rate schedule: missed deadlines, restart when behind, the 1 kHz fallback.

No wall-clock asserts: the work of a tick that must miss sleeps several periods, so it misses
on any machine; whether a fast loop *holds* its rate is measured by benchmarks/teleop_ik.py.
"""

from __future__ import annotations

import logging
import threading
import time

import numpy as np
import pytest

from arc_editor.demogen import POURING_START_Q
from arc_editor.errors import ParameterError
from arc_editor.robot import Sawyer
from arc_editor.scene import load_scene
from arc_editor.teleop.collision_limit import COLLISION_STEP_GAIN
from arc_editor.teleop.loop import TeleopLoop
from arc_editor.teleop.schedule import FixedRateSchedule, RateFallback
from arc_editor.teleop.solver import StepResult, TeleopSolver

POSE = (np.array([0.6, 0.0, 0.3]), np.array([1.0, 0.0, 0.0, 0.0]))


class SlowSolver:
    """Stands in for TeleopSolver: each step takes ``step_s`` (a sleep), from step
    ``slow_from`` on (before it, no time)."""

    def __init__(self, step_s: float, slow_from: int = 0) -> None:
        self.step_s = step_s
        self.slow_from = slow_from
        self.dts: list[float] = []
        self.steps = 0
        self.stepped = threading.Event()

    def step(self, position: np.ndarray, quaternion_wxyz: np.ndarray) -> StepResult:
        if self.steps >= self.slow_from:
            time.sleep(self.step_s)
        self.steps += 1
        self.stepped.set()
        return StepResult(np.zeros(7), position, quaternion_wxyz, 0.0, 0.0, "ok", self.step_s)

    def set_time_step(self, dt: float) -> None:
        self.dts.append(dt)


def test_work_longer_than_the_period_misses_and_the_schedule_restarts() -> None:
    schedule = FixedRateSchedule(100.0)
    assert schedule.wait()
    deadline = schedule.deadline()
    time.sleep(0.05)  # five periods
    assert schedule.finish()
    assert (schedule.ticks, schedule.missed, schedule.miss_fraction) == (1, 1, 1.0)
    # more than a period behind: the next tick is due now, not four periods ago (no burst)
    assert schedule.deadline() > deadline + 4 * schedule.period
    assert not schedule.finish(worked=False)  # a tick without a step does not count
    assert schedule.ticks == 1


def test_wait_returns_false_once_stopped() -> None:
    schedule = FixedRateSchedule(10.0)
    stop = threading.Event()
    assert schedule.wait(stop)
    schedule.finish()
    stop.set()
    assert not schedule.wait(stop)


def test_the_fallback_keeps_a_rate_within_its_miss_budget_and_says_why_otherwise() -> None:
    policy = RateFallback(rate_hz=1000.0, fallback_hz=200.0, probe_s=1.0)
    assert policy.probe_ticks == 1000
    assert policy.verdict(1, 1000) is None  # 0.1 % is allowed
    assert policy.verdict(0, 0) is None
    reason = policy.verdict(2, 1000)
    assert reason is not None
    assert "1000 Hz" in reason and "2 of its first 1000" in reason and "200 Hz" in reason
    assert "2 of a later window of 1000" in str(policy.verdict(2, 1000, first=False))


def test_a_loop_that_cannot_hold_its_rate_falls_back_and_tells(
    caplog: pytest.LogCaptureFixture,
) -> None:
    solver = SlowSolver(step_s=0.004)  # four periods of 1 kHz: every deadline is missed
    loop = TeleopLoop(
        solver,  # type: ignore[arg-type]
        fallback=RateFallback(rate_hz=1000.0, fallback_hz=100.0, probe_s=0.01),
    )
    assert loop.rate_hz == 1000.0
    told: list[str] = []
    loop.on_fallback.append(told.append)
    loop.set_target(*POSE)
    with caplog.at_level(logging.WARNING, logger="arc_editor.teleop"):
        loop.start()
        deadline = time.monotonic() + 30.0
        while not told and time.monotonic() < deadline:
            time.sleep(0.01)
        steps_at_fallback = solver.steps
        while solver.steps < steps_at_fallback + 3 and time.monotonic() < deadline:
            time.sleep(0.01)
        loop.stop()
    assert len(told) == 1 and loop.fallback_reason == told[0]
    assert "missed 10 of its first 10 deadlines" in told[0]
    assert told[0] in caplog.text
    assert solver.dts == [0.01]  # the solver steps over the new period
    stats = loop.stats
    assert loop.rate_hz == stats.rate_hz == 100.0
    assert 0 < stats.steps <= solver.steps - 10  # counters restarted at the new rate
    loop.start()  # a restart keeps the fallen-back rate and does not probe again
    solver.stepped.clear()
    assert solver.stepped.wait(30.0)
    loop.stop()
    assert solver.dts == [0.01] and loop.rate_hz == 100.0


def test_a_loop_that_slows_down_later_falls_back_then() -> None:
    """The assist switched on after the first window makes the steps slower: the next window
    catches it."""
    solver = SlowSolver(step_s=0.04, slow_from=25)  # then four periods of 100 Hz
    policy = RateFallback(rate_hz=100.0, fallback_hz=50.0, probe_s=0.1, max_miss_fraction=0.5)
    loop = TeleopLoop(solver, fallback=policy)  # type: ignore[arg-type]
    told: list[str] = []
    loop.on_fallback.append(told.append)
    loop.set_target(*POSE)
    loop.start()
    deadline = time.monotonic() + 30.0
    while not told and time.monotonic() < deadline:
        time.sleep(0.01)
    loop.stop()
    assert len(told) == 1 and "of a later window of 10 deadlines" in told[0]
    assert solver.steps >= 30 and solver.dts == [0.02]


def test_a_loop_within_its_budget_keeps_the_fast_rate() -> None:
    solver = SlowSolver(step_s=0.0)
    loop = TeleopLoop(
        solver,  # type: ignore[arg-type]
        fallback=RateFallback(rate_hz=1000.0, fallback_hz=100.0, probe_s=0.01, max_miss_fraction=1),
    )
    loop.set_target(*POSE)
    loop.start()
    deadline = time.monotonic() + 30.0
    while solver.steps < 20 and time.monotonic() < deadline:
        time.sleep(0.01)
    loop.stop()
    assert solver.steps >= 20
    assert loop.fallback_reason is None and solver.dts == [] and loop.rate_hz == 1000.0


def test_a_bad_fallback_rate_is_a_parameter_error() -> None:
    with pytest.raises(ParameterError, match="fallback_hz"):
        TeleopLoop(object(), fallback=RateFallback(fallback_hz=0.0))  # type: ignore[arg-type]


def test_the_solver_follows_a_rate_change_with_its_per_step_bounds(robot: Sawyer) -> None:
    """At 1 kHz a far target moves each joint at most its speed limit over 1 ms, and the
    collision damper closes the same fraction of the clearance per (shorter) step."""
    solver = TeleopSolver(robot, load_scene("pouring"), q0=POURING_START_Q, dt=1 / 200)
    far = robot.fk_pose(POURING_START_Q)[0] + np.array([0.0, 0.3, 0.1])
    quat = robot.fk_pose(POURING_START_Q)[1]
    solver.set_time_step(1e-3)
    assert solver.dt == solver.ik.dt == 1e-3
    assert solver.collision_limit.gain == pytest.approx(COLLISION_STEP_GAIN * 1e-3)
    previous = solver.q
    fastest = 0.0
    for _ in range(50):
        result = solver.step(far, quat)
        speed = np.abs(result.q - previous) / 1e-3
        assert np.all(speed <= robot.joint_limits.velocity + 1e-6)
        fastest = max(fastest, float(np.max(speed / robot.joint_limits.velocity)))
        previous = result.q
    assert fastest > 0.99  # the velocity limit was active, over 1 ms steps
    with pytest.raises(ParameterError, match="dt"):
        solver.set_time_step(0.0)


def test_the_tick_record_tells_a_slow_step_from_a_late_start() -> None:
    schedule = FixedRateSchedule(100.0)
    assert schedule.wait()
    time.sleep(0.03)  # three periods of work: misses, and the schedule restarts from now
    assert schedule.finish()
    assert schedule.wait()  # due at once after the restart
    second = schedule.finish()  # no work
    record = schedule.record()
    assert record.missed.tolist() == [True, second]
    assert record.work_s[0] >= 0.03
    assert (record.late_s >= 0.0).all()
    assert not schedule.finish(worked=False)  # not recorded
    assert schedule.record().work_s.size == 2


def test_a_started_loop_freezes_the_heap_and_records_its_ticks() -> None:
    import gc

    gc.unfreeze()
    solver = SlowSolver(step_s=0.03)  # three periods of 100 Hz: every tick misses
    loop = TeleopLoop(solver, rate_hz=100.0)  # type: ignore[arg-type]
    assert loop.tick_record() is None
    loop.set_target(*POSE)
    loop.start()
    assert gc.get_freeze_count() > 0  # a full collection no longer walks the editor's heap
    deadline = time.monotonic() + 30.0
    while solver.steps < 3 and time.monotonic() < deadline:
        time.sleep(0.01)
    loop.stop()
    record = loop.tick_record()
    assert record is not None and record.work_s.size == loop.stats.steps >= 3
    assert record.missed.all() and (record.work_s >= 0.03).all()
