"""Teleoperation IK step time with every limit and assist term on, vs a bare mink step.

The tong circles the pouring receptacle (radius 10 cm, wider than the 7.5 cm over-under
cylinder, with a ±20° tilt) so that the assist constraints of ``constraints/pouring_builtin.json``
(upright cone, clearance height, over the receptacle) are active part of the time; the solver has
ConfigurationLimit, VelocityLimit, CollisionAvoidanceLimit (scene ``pouring``) and the three
ConstraintLimits. Baseline in the same run: a FrameTask + ConfigurationLimit step on the same
path (mink + daqp, nothing else). Aim: p99 ≤ 2 ms (the loop holds 200 Hz with margin). Also the
collision-model rebuild when an obstacle is toggled (``TeleopSolver.set_scene``, the narrow-gap
box on and off 20 times; ``tests/test_teleop_solver.py`` used to assert < 50 ms).

python benchmarks/teleop_ik.py [--steps 5000]
"""

from __future__ import annotations

import argparse
import time
from collections import Counter

import mink
import numpy as np
from _common import save, summary
from scipy.spatial.transform import Rotation

from arc_editor.constraints import ConstraintSet
from arc_editor.demogen import POURING_START_Q
from arc_editor.paths import CONSTRAINTS_DIR
from arc_editor.robot import Sawyer
from arc_editor.robot.sawyer import TOOL_FRAME
from arc_editor.scene import load_scene
from arc_editor.teleop import TeleopSolver, solve_until

DT = 1 / 200
SETTLE_STEPS = 200
"""The path starts 2.5 cm outside the receptacle cylinder; residuals are reported after 1 s."""


def tong_pose(centre: np.ndarray, quat_wxyz: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
    """The tong at time ``t`` (s): a circle of radius 0.1 m around ``centre``, 4 s per turn,
    tilting ±20° about the base x axis twice per turn."""
    phase = 2 * np.pi * t / 4.0
    position = centre + np.array([0.1 * np.cos(phase), 0.1 * np.sin(phase), 0.0])
    tilt = Rotation.from_rotvec([np.radians(20) * np.sin(2 * phase), 0.0, 0.0])
    base = Rotation.from_quat(np.asarray(quat_wxyz)[[1, 2, 3, 0]])
    return position, (tilt * base).as_quat()[[3, 0, 1, 2]]


def pouring_setup(robot: Sawyer) -> tuple[TeleopSolver, np.ndarray, np.ndarray, int]:
    """The solver (scene ``pouring``, the built-in pouring constraints, assist on) warmed up at
    the start of the tong circle: solver, circle centre, tong orientation, warm-up steps."""
    scene = load_scene("pouring")
    constraints = list(ConstraintSet.load(CONSTRAINTS_DIR / "pouring_builtin.json").values())
    upright = next(c for c in constraints if c.id == "upright")
    receptacle = np.array(scene.points["receptacle"].position)
    centre = receptacle + np.array([0.0, 0.0, 0.45])  # z 0.25 m: above the 0.15 m clearance
    quat = np.asarray(upright.reference_quaternion_wxyz)
    solver = TeleopSolver(robot, scene, constraints=constraints, q0=POURING_START_Q)
    warm, warm_steps = solve_until(solver, *tong_pose(centre, quat, 0.0), max_steps=4000)
    solver.reset(warm.q)  # assist off to get there, then on
    solver.assist = True
    return solver, centre, quat, warm_steps


def percentiles(samples: list[float]) -> dict[str, float]:
    """p50/p99/max in milliseconds, plus the shared ``summary`` (seconds)."""
    array = np.asarray(samples) * 1e3
    return {
        "p50_ms": float(np.percentile(array, 50)),
        "p99_ms": float(np.percentile(array, 99)),
        "max_ms": float(array.max()),
        "summary_s": summary(samples),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--steps", type=int, default=5000)
    args = parser.parse_args()

    robot = Sawyer()
    solver, centre, quat, warm_steps = pouring_setup(robot)
    constraint_objects = solver.constraints
    path = [tong_pose(centre, quat, i * DT) for i in range(args.steps)]
    start_q = solver.q
    statuses: Counter[str] = Counter()
    wall: list[float] = []
    errors: list[float] = []
    worst_residual = {c.id: -np.inf for c in constraint_objects}
    solve_s: list[float] = []
    for index, (position, quaternion) in enumerate(path):
        begin = time.perf_counter()
        result = solver.step(position, quaternion)
        wall.append(time.perf_counter() - begin)
        solve_s.append(result.solve_time_s)
        statuses[result.status] += 1
        errors.append(result.position_error)
        for c in constraint_objects if index >= SETTLE_STEPS else ():
            worst_residual[c.id] = max(c.residual_q(robot, result.q), worst_residual[c.id])

    # Baseline: a bare FrameTask + ConfigurationLimit step on the robot model, same path.
    configuration = mink.Configuration(robot.model, start_q)
    task = mink.FrameTask(TOOL_FRAME, "site", position_cost=1.0, orientation_cost=0.5)
    limits = [mink.ConfigurationLimit(robot.model)]
    bare: list[float] = []
    for position, quaternion in path:
        begin = time.perf_counter()
        task.set_target(mink.SE3.from_rotation_and_translation(mink.SO3(quaternion), position))
        velocity = mink.solve_ik(configuration, [task], DT, "daqp", 1e-6, limits=limits)
        configuration.integrate_inplace(velocity, DT)
        bare.append(time.perf_counter() - begin)

    # Obstacle toggles: the solver rebuilds its collision model on the running configuration.
    plain = solver.scene
    gap = plain.with_obstacle_enabled("narrow_gap_box", True)
    rebuild_s: list[float] = []
    for i in range(20):
        solver.set_scene(gap if i % 2 == 0 else plain)
        rebuild_s.append(solver.rebuild_time_s)

    ours = percentiles(wall)
    baseline = percentiles(bare)
    rebuild = percentiles(rebuild_s)
    print(
        f"teleop step, all limits + assist : p50 {ours['p50_ms']:.3f} ms, "
        f"p99 {ours['p99_ms']:.3f} ms, max {ours['max_ms']:.3f} ms ({args.steps} steps)"
    )
    print(
        f"baseline FrameTask + ConfigLimit : p50 {baseline['p50_ms']:.3f} ms, "
        f"p99 {baseline['p99_ms']:.3f} ms, max {baseline['max_ms']:.3f} ms"
    )
    print(
        f"statuses {dict(statuses)}; tracking error median {np.median(errors) * 1e3:.1f} mm, "
        f"max {np.max(errors) * 1e3:.1f} mm; warm-up {warm_steps} steps"
    )
    print(
        f"scene rebuild (obstacle toggle)  : p50 {rebuild['p50_ms']:.1f} ms, "
        f"max {rebuild['max_ms']:.1f} ms (20 toggles)"
    )
    print("worst residual after 1 s:", {k: round(v, 5) for k, v in worst_residual.items()})
    print("p99 ≤ 2 ms:", "yes" if ours["p99_ms"] <= 2.0 else "NO")
    path_out = save(
        "teleop_ik",
        {
            "steps": args.steps,
            "dt_s": DT,
            "scene": "pouring",
            "constraints": [c.id for c in constraint_objects],
            "teleop_step": ours,
            "teleop_step_inside_solver": percentiles(solve_s),
            "baseline_frame_task_step": baseline,
            "scene_rebuild": rebuild,
            "statuses": dict(statuses),
            "worst_residual_after_settling": worst_residual,
            "tracking_error_median_m": float(np.median(errors)),
            "tracking_error_max_m": float(np.max(errors)),
            "aim_p99_ms": 2.0,
            "meets_aim": ours["p99_ms"] <= 2.0,
        },
    )
    print(f"saved {path_out}")


if __name__ == "__main__":
    main()
