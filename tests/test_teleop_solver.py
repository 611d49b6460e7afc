"""The teleoperation IK: tracking, limits, collisions, constraint assist, degradation, the loop."""

from __future__ import annotations

import dataclasses
import logging
import threading
import time

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from arc_editor.constraints import (
    Constraint,
    HeightConstraint,
    OrientationConstraint,
    OverUnderConstraint,
)
from arc_editor.demogen import POURING_START_Q
from arc_editor.robot import CollisionWorld, Sawyer
from arc_editor.scene import Obstacle, Pose, Scene, load_scene
from arc_editor.teleop import StepResult, TeleopLoop, TeleopSolver, solve_until
from arc_editor.teleop.solver import ASSIST_RECOVERY_RATE

DT = 1 / 200


@pytest.fixture(scope="module")
def scene() -> Scene:
    return load_scene("pouring")


@pytest.fixture(scope="module")
def start(robot: Sawyer) -> tuple[np.ndarray, np.ndarray]:
    """Tool pose at the lab's ready configuration."""
    return robot.fk_pose(POURING_START_Q)


def rotated(quat_wxyz: np.ndarray, rotvec: tuple[float, float, float], *, local: bool = False):
    base = Rotation.from_quat(np.asarray(quat_wxyz)[[1, 2, 3, 0]])
    turn = Rotation.from_rotvec(rotvec)
    return ((base * turn) if local else (turn * base)).as_quat()[[3, 0, 1, 2]]


def ramp(steps: int, total: int):
    """0 → 1 over ``steps`` steps, then 1, for ``total`` steps."""
    return (min(1.0, i / steps) for i in range(total))


# --------------------------------------------------------------------------- tracking and limits


def test_tracks_a_reachable_static_target_below_a_millimetre(
    robot: Sawyer, scene: Scene, start: tuple[np.ndarray, np.ndarray]
) -> None:
    solver = TeleopSolver(robot, scene, q0=POURING_START_Q)
    position = start[0] + np.array([0.08, -0.12, 0.1])
    quat = rotated(start[1], (0.0, 0.0, np.radians(20)))
    result, steps = solve_until(solver, position, quat, max_steps=1000)
    assert result.status == "ok"
    assert result.position_error < 1e-3
    assert result.orientation_error < np.radians(0.5)
    assert steps < 200  # 1 s at 200 Hz
    for _ in range(100):  # and it stays there
        result = solver.step(position, quat)
    assert result.position_error < 1e-4
    np.testing.assert_allclose(robot.fk_pose(result.q)[0], result.position, atol=1e-9)
    np.testing.assert_allclose(solver.q, result.q)


def test_joint_and_velocity_limits_hold_every_step(
    robot: Sawyer, start: tuple[np.ndarray, np.ndarray]
) -> None:
    """Spinning the tong about the tool axis winds ``right_j6`` up to its limit; far targets
    saturate the velocities. Neither limit is ever crossed."""
    solver = TeleopSolver(robot, None, q0=POURING_START_Q)
    limits = robot.joint_limits
    previous = solver.q
    closest = np.inf
    fastest = 0.0
    for i in range(1400):
        angle = 3.0 * i * DT  # 3 rad/s about the tool z axis, ~2 turns
        position = start[0] + (np.array([0.6, -0.6, 0.5]) if i % 400 > 300 else 0.0)
        result = solver.step(position, rotated(start[1], (0.0, 0.0, angle), local=True))
        assert result.status == "ok"
        assert limits.contains(result.q)
        speed = np.abs(result.q - previous) / DT
        assert np.all(speed <= limits.velocity + 1e-6)
        fastest = max(fastest, float(np.max(speed / limits.velocity)))
        closest = min(closest, float(np.min([result.q - limits.lower, limits.upper - result.q])))
        previous = result.q
    assert closest < 0.02  # the joint limit was actually reached
    assert fastest > 0.99  # and the velocity limit was active


def test_an_obstacle_between_the_tong_and_the_robot_is_not_penetrated(
    robot: Sawyer, scene: Scene, start: tuple[np.ndarray, np.ndarray]
) -> None:
    """The tong is dragged through the pouring scene's box to a point behind it."""
    behind_box = np.array([0.8, -0.4, -0.05])
    path = [(1 - a) * start[0] + a * behind_box for a in ramp(300, 1000)]

    blind = TeleopSolver(robot, None, q0=POURING_START_Q)  # no scene: goes straight through
    assert any(
        CollisionWorld.for_scene(robot, scene).in_collision(blind.step(p, start[1]).q) for p in path
    )

    solver = TeleopSolver(robot, scene, q0=POURING_START_Q)
    for position in path:
        result = solver.step(position, start[1])
        assert not CollisionWorld.for_scene(robot, scene).in_collision(result.q)
    assert result.position_error > 0.1  # held off by the box, and the error shows it


def test_an_extra_sphere_obstacle_keeps_its_clearance(
    robot: Sawyer, scene: Scene, start: tuple[np.ndarray, np.ndarray]
) -> None:
    centre = start[0] + np.array([0.0, -0.15, 0.0])
    sphere = Obstacle(name="ball", shape="sphere", pose=Pose(tuple(centre)), size=(0.05,))
    crowded = dataclasses.replace(scene, obstacles=(*scene.obstacles, sphere))
    solver = TeleopSolver(robot, crowded, q0=POURING_START_Q, collision_distance=0.02)
    target = centre + np.array([0.0, -0.02, 0.0])  # inside the ball
    for a in ramp(200, 500):
        result = solver.step((1 - a) * start[0] + a * target, start[1])
        assert not CollisionWorld.for_scene(robot, crowded).in_collision(result.q)
    gripper_to_centre = np.linalg.norm(result.position - centre)
    assert gripper_to_centre > 0.05  # the tool never reached the sphere
    assert result.position_error > 0.05


# --------------------------------------------------------------------------- constraint assist


def assist_run(
    robot: Sawyer, constraint: Constraint, tong, steps: int = 500
) -> tuple[float, StepResult]:
    """Worst residual along a tong path that violates ``constraint``; the last result."""
    solver = TeleopSolver(robot, None, q0=POURING_START_Q, assist=True, constraints=[constraint])
    worst = -np.inf
    for a in ramp(200, steps):
        result = solver.step(*tong(a))
        assert result.status == "ok"
        worst = max(worst, constraint.residual_q(robot, result.q))
    return worst, result


def test_assist_holds_a_height_while_the_tong_goes_below(
    robot: Sawyer, start: tuple[np.ndarray, np.ndarray]
) -> None:
    p0, quat0 = start
    height = HeightConstraint(id="h", reference_height=p0[2] - 0.02)
    tong_below = np.array([0.05, 0.05, -0.08])
    worst, result = assist_run(robot, height, lambda a: (p0 + a * tong_below, quat0))
    assert worst <= 1e-3
    assert result.position_error == pytest.approx(0.06, abs=2e-3)  # 8 cm asked, 2 cm allowed
    assert result.orientation_error < np.radians(0.5)
    assert result.position[0] == pytest.approx(p0[0] + 0.05, abs=2e-3)  # x, y still follow


def test_assist_holds_an_orientation_cone_while_the_tong_tilts(
    robot: Sawyer, start: tuple[np.ndarray, np.ndarray]
) -> None:
    p0, quat0 = start
    cone = OrientationConstraint(
        id="upright", reference_quaternion_wxyz=tuple(quat0), max_angle_deg=15.0, axis="x"
    )
    worst, result = assist_run(
        robot, cone, lambda a: (p0 + a * np.array([0, 0.05, 0]), rotated(quat0, (0.7 * a, 0, 0)))
    )
    assert worst <= 1e-3  # rad
    tong_tilt = np.degrees(0.7)  # about world x: tilts the tool x axis by ~40°
    assert np.degrees(result.orientation_error) == pytest.approx(tong_tilt - 15.0, abs=1.5)
    assert result.position_error < 2e-3


def test_assist_bounds_the_twist_while_the_tong_turns_about_the_tool_axis(
    robot: Sawyer, start: tuple[np.ndarray, np.ndarray]
) -> None:
    p0, quat0 = start
    twist = OrientationConstraint(
        id="t",
        reference_quaternion_wxyz=tuple(quat0),
        max_angle_deg=20.0,
        axis="z",
        max_twist_deg=10.0,
    )
    worst, result = assist_run(
        robot, twist, lambda a: (p0, rotated(quat0, (0, 0, np.radians(30) * a), local=True))
    )
    assert worst <= 1e-3
    assert np.degrees(result.orientation_error) == pytest.approx(20.0, abs=0.5)


def test_assist_keeps_the_tool_over_a_target_while_the_tong_drifts_off(
    robot: Sawyer, start: tuple[np.ndarray, np.ndarray]
) -> None:
    p0, quat0 = start
    over = OverUnderConstraint(id="over", center=tuple(p0), radius=0.03)
    worst, result = assist_run(robot, over, lambda a: (p0 + a * np.array([0.08, 0, 0.05]), quat0))
    assert worst <= 1e-3
    assert result.position_error == pytest.approx(0.05, abs=2e-3)
    assert result.position[2] == pytest.approx(p0[2] + 0.05, abs=2e-3)  # free along the axis


def test_assist_off_follows_the_tong_across_the_constraint(
    robot: Sawyer, start: tuple[np.ndarray, np.ndarray]
) -> None:
    p0, quat0 = start
    height = HeightConstraint(id="h", reference_height=p0[2] - 0.02)
    solver = TeleopSolver(robot, None, q0=POURING_START_Q, assist=False, constraints=[height])
    result, _ = solve_until(solver, p0 + np.array([0, 0, -0.08]), quat0)
    assert height.residual_q(robot, result.q) == pytest.approx(0.06, abs=1e-3)
    solver.assist = True  # switched on while violated: recovers at a bounded rate, no jump
    previous = height.residual_q(robot, result.q)
    for _ in range(200):
        result = solver.step(p0 + np.array([0, 0, -0.08]), quat0)
        assert result.status == "ok"
        residual = height.residual_q(robot, result.q)
        assert residual <= previous + 1e-6  # never worse (up to solver noise at the bound)
        assert previous - residual <= ASSIST_RECOVERY_RATE * DT + 1e-4  # bounded recovery
        previous = residual
    assert previous <= 1e-3
    assert result.position_error == pytest.approx(0.06, abs=2e-3)


# --------------------------------------------------------------------------- degradation


@pytest.mark.parametrize(
    "bad",
    [
        ([np.nan, 0.0, 0.0], None),
        ([np.inf, 0.0, 0.0], None),
        (None, [np.nan, 0.0, 0.0, 1.0]),
        (None, [0.0, 0.0, 0.0, 0.0]),
        (None, [1.0, 0.1, 0.0, 0.0]),  # not unit
        ([0.0, 0.0], None),  # wrong shape
    ],
)
def test_a_bad_target_is_held_without_touching_the_state(
    robot: Sawyer, start: tuple[np.ndarray, np.ndarray], bad
) -> None:
    solver = TeleopSolver(robot, None, q0=POURING_START_Q)
    good = start[0] + np.array([0.05, 0, 0])
    for _ in range(5):
        before = solver.step(good, start[1])
    position = start[0] if bad[0] is None else bad[0]
    quat = start[1] if bad[1] is None else bad[1]
    result = solver.step(position, quat)
    assert result.status == "held"
    np.testing.assert_array_equal(result.q, before.q)
    np.testing.assert_array_equal(solver.q, before.q)
    assert np.isfinite(result.position_error)
    assert solver.step(good, start[1]).status == "ok"  # and it carries on


def test_contradicting_assists_relax_and_keep_the_loop_alive(
    robot: Sawyer, start: tuple[np.ndarray, np.ndarray], caplog: pytest.LogCaptureFixture
) -> None:
    p0, quat0 = start
    above = HeightConstraint(id="above", reference_height=p0[2] + 0.05)
    below = HeightConstraint(id="below", reference_height=p0[2] - 0.05, direction="below")
    solver = TeleopSolver(robot, None, q0=POURING_START_Q, assist=True, constraints=[above, below])
    with caplog.at_level(logging.WARNING, logger="arc_editor.teleop"):
        result = solver.step(p0 + np.array([0.02, 0, 0]), quat0)
    assert result.status == "relaxed"
    assert "relaxed" in caplog.text
    assert robot.joint_limits.contains(result.q)

    loop = TeleopLoop(solver, rate_hz=200.0)
    statuses: list[str] = []
    loop.on_step.append(lambda r: statuses.append(r.status))
    loop.set_target(p0 + np.array([0.03, 0, 0]), quat0)
    loop.start()
    time.sleep(0.3)
    assert loop.running
    solver.constraints = [above]  # the user drops one of them: feasible again
    time.sleep(0.3)
    loop.stop()
    assert not loop.running
    assert "relaxed" in statuses
    assert statuses[-1] == "ok"


# --------------------------------------------------------------------------- the loop


def test_loop_runs_at_200_hz_and_stops_cleanly(
    robot: Sawyer, scene: Scene, start: tuple[np.ndarray, np.ndarray]
) -> None:
    p0, quat0 = start
    solver = TeleopSolver(robot, scene, q0=POURING_START_Q)
    loop = TeleopLoop(solver, rate_hz=200.0)
    assert loop.latest() is None
    seen: list[StepResult] = []
    threads: set[str] = set()

    def record(result: StepResult) -> None:
        seen.append(result)
        threads.add(threading.current_thread().name)

    def broken(result: StepResult) -> None:
        raise RuntimeError("a GUI callback that fails")

    loop.on_step.extend([broken, record])
    assert loop.set_target(p0, quat0)
    loop.start()
    begin = time.perf_counter()
    while time.perf_counter() - begin < 1.0:  # the browser moves the tong at ~30 Hz
        t = time.perf_counter() - begin
        loop.set_target(p0 + 0.05 * np.array([np.sin(3 * t), np.cos(3 * t) - 1, 0]), quat0)
        time.sleep(1 / 30)
    assert not loop.set_target([np.nan, 0, 0], quat0)  # ignored, loop unaffected
    loop.stop()
    stats = loop.stats
    # No wall-clock asserts here (a busy machine would fail them): the loop's rate, missed
    # deadlines and step time are measured by benchmarks/teleop_soak.py (--minutes 0.5) and
    # benchmarks/teleop_ik.py.
    assert stats.steps > 0
    assert len(seen) == stats.steps and threads == {"teleop-loop"}
    assert loop.latest() is seen[-1]
    assert seen[-1].position_error < 0.02  # following the moving tong
    time.sleep(0.05)
    assert loop.stats.steps == stats.steps  # stopped means stopped
    loop.start()  # and it can be started again
    time.sleep(0.1)
    loop.stop()
    assert loop.stats.steps > stats.steps


# --------------------------------------------------------------------------- scene edits

GAP_SIDE = np.array([0.65, 0.30, 0.45])
"""Beside ``narrow_gap_box`` (x 0.60..0.70, y -0.225..0.025, z 0.40..1.20), on its +y side."""
GAP_FAR_SIDE = np.array([0.65, -0.45, 0.45])
GAP_INSIDE = np.array([0.65, -0.10, 0.45])
GAP_BELOW = np.array([0.65, -0.10, 0.25])


def sweep(solver: TeleopSolver, a, b, quat, steps: int = 600) -> list[StepResult]:
    """The tong from ``a`` to ``b`` over 80 % of ``steps``, then held at ``b``."""
    return [solver.step((1 - s) * a + s * b, quat) for s in ramp(int(0.8 * steps), steps)]


def qs_of(results: list[StepResult]) -> np.ndarray:
    return np.array([r.q for r in results])


def assert_continuous(robot: Sawyer, qs: np.ndarray) -> None:
    """Every step within the joint velocity limits: no jump."""
    speed = np.abs(np.diff(qs, axis=0)) / DT
    assert np.all(speed <= robot.joint_limits.velocity + 1e-6), float(np.max(speed))


def test_set_scene_follows_an_obstacle_toggle_without_a_jump(
    robot: Sawyer, scene: Scene, start: tuple[np.ndarray, np.ndarray]
) -> None:
    """Off, the tong drags the tool through ``narrow_gap_box``; switched on, the same sweep
    stops at it (5 mm closest clearance of any link). Not every arm posture is as clean: with
    ``right_l6``'s flat end cap parallel to the box face (the arm arriving straight from the far
    side) mink's one closest point per geom pair flips between the two ends of the cap and the
    20 mm margin erodes to a 1.2 mm graze, with or without a toggle."""
    quat = start[1]
    gap = scene.with_obstacle_enabled("narrow_gap_box", True)
    loose = HeightConstraint(id="h", reference_height=-1.0)  # assist on, never in the way
    solver = TeleopSolver(robot, scene, q0=POURING_START_Q, assist=True, constraints=[loose])
    solve_until(solver, GAP_SIDE, quat)
    through = sweep(solver, GAP_SIDE, GAP_FAR_SIDE, quat)
    assert np.any(
        CollisionWorld.for_scene(robot, gap).in_collision(qs_of(through))
    )  # disabled: straight through it
    assert through[-1].position_error < 1e-3
    sweep(solver, GAP_FAR_SIDE, GAP_SIDE, quat)  # and back, the way a user would
    solve_until(solver, GAP_SIDE, quat)

    q_before, posture = solver.q, solver.ik.posture_task.target_q.copy()
    assert solver.set_scene(gap) == []  # nothing of the arm is inside the new box
    # The rebuild time (< 50 ms here) is measured by benchmarks/teleop_ik.py, not asserted.
    assert solver.scene is gap and solver.rebuild_time_s > 0.0
    np.testing.assert_array_equal(solver.q, q_before)  # the configuration carried over exactly
    np.testing.assert_array_equal(solver.ik.posture_task.target_q, posture)
    assert solver.assist and solver.constraints == [loose]
    assert len(solver.world.scene_geom_ids) == len(gap.collision_shapes())

    held_off = sweep(solver, GAP_SIDE, GAP_FAR_SIDE, quat)
    qs = qs_of(held_off)
    assert not np.any(
        CollisionWorld.for_scene(robot, gap).in_collision(qs)
    )  # enabled: no step penetrates it
    assert_continuous(robot, np.vstack([q_before, qs]))
    assert held_off[-1].position_error > 0.3  # stopped at the box, the error shows it
    assert held_off[-1].position[1] > 0.025  # still on the +y side of the box
    assert all(r.status == "ok" for r in held_off)

    world = solver.world
    solver.set_scene(gap.with_obstacle_enabled("narrow_gap_box", True))  # same shapes: no rebuild
    assert solver.world is world
    solver.set_scene(scene)  # switched off again: the tong is followed through
    result, _ = solve_until(solver, GAP_FAR_SIDE, quat)
    assert result.position_error < 1e-3


def test_an_obstacle_enabled_around_the_arm_is_released_until_the_arm_is_out(
    robot: Sawyer, scene: Scene, start: tuple[np.ndarray, np.ndarray], caplog
) -> None:
    quat = start[1]
    gap = scene.with_obstacle_enabled("narrow_gap_box", True)
    world = CollisionWorld(robot, gap.collision_shapes())
    solver = TeleopSolver(robot, scene, q0=POURING_START_Q)
    solve_until(solver, GAP_SIDE, quat)
    solve_until(solver, GAP_INSIDE, quat)  # disabled: the gripper goes into it

    with caplog.at_level(logging.WARNING, logger="arc_editor.teleop"):
        contacts = solver.set_scene(gap)
    assert contacts and {c.obstacle for c in contacts} == {"narrow_gap_box"}
    assert max(c.depth for c in contacts) > 0.03
    assert "inside an obstacle" in caplog.text and "narrow_gap_box" in caplog.text
    assert solver.released_obstacles == {"narrow_gap_box"}

    held = [solver.step(GAP_INSIDE, quat) for _ in range(100)]  # no crash, no jump, no push:
    assert all(r.status == "ok" and r.position_error < 1e-3 for r in held)  # still on the tong
    out = sweep(solver, GAP_INSIDE, GAP_BELOW, quat, steps=800)  # the tong leads it out
    assert_continuous(robot, qs_of(held + out))
    assert not world.contacts(out[-1].q) and out[-1].position_error < 1e-3
    assert solver.released_obstacles == set()  # re-armed once out of it

    back_in = sweep(solver, GAP_BELOW, GAP_INSIDE, quat)  # and avoided again
    assert not np.any(CollisionWorld.for_scene(robot, gap).in_collision(qs_of(back_in)))
    assert back_in[-1].position_error > 0.1
    assert solver.set_scene(scene) == [] and solver.released_obstacles == set()


def test_only_obstacles_switched_on_are_released(
    robot: Sawyer, scene: Scene, start: tuple[np.ndarray, np.ndarray]
) -> None:
    """An obstacle that was there before keeps mink's hold when another one is toggled."""
    quat = start[1]
    gap = scene.with_obstacle_enabled("narrow_gap_box", True)
    solver = TeleopSolver(robot, scene, q0=POURING_START_Q)
    solve_until(solver, GAP_SIDE, quat)
    solve_until(solver, GAP_INSIDE, quat)
    solver.set_scene(gap)
    assert solver.released_obstacles == {"narrow_gap_box"}
    no_box = dataclasses.replace(gap, obstacles=tuple(o for o in gap.obstacles if o.name != "box"))
    solver.set_scene(no_box)  # another edit while still inside: it stays released
    assert solver.released_obstacles == {"narrow_gap_box"}
    solver.set_scene(scene)
    assert solver.released_obstacles == set()


def test_set_scene_while_the_loop_runs(
    robot: Sawyer, scene: Scene, start: tuple[np.ndarray, np.ndarray], caplog
) -> None:
    """Toggling 40 times while the 200 Hz loop steps: no failed step, no jump."""
    p0, quat0 = start
    gap = scene.with_obstacle_enabled("narrow_gap_box", True)
    solver = TeleopSolver(robot, scene, q0=POURING_START_Q)
    loop = TeleopLoop(solver, rate_hz=200.0)
    seen: list[StepResult] = []
    loop.on_step.append(seen.append)
    loop.set_target(p0, quat0)
    loop.start()
    try:
        with caplog.at_level(logging.ERROR, logger="arc_editor.teleop"):
            begin = time.perf_counter()
            for i in range(40):
                t = time.perf_counter() - begin
                loop.set_target(p0 + 0.05 * np.array([np.sin(3 * t), np.cos(3 * t) - 1, 0]), quat0)
                solver.set_scene(gap if i % 2 == 0 else scene)
                time.sleep(0.01)
    finally:
        loop.stop()
    assert not caplog.records  # no "teleop step failed"
    assert len(seen) == loop.stats.steps > 40
    assert all(r.status == "ok" for r in seen)
    assert_continuous(robot, qs_of(seen))
    assert solver.scene is scene and len(solver.world.scene_geom_ids) == len(
        scene.collision_shapes()
    )
