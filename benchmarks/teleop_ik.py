"""Teleoperation IK step time with every limit and assist term on, vs a bare mink step, and the
1 kHz loop's missed deadlines.

The tong circles the pouring receptacle (radius 10 cm, wider than the 7.5 cm over-under
cylinder, with a ±20° tilt) so that the assist constraints of ``constraints/pouring_builtin.json``
(upright cone, clearance height, over the receptacle) are active part of the time; the solver has
ConfigurationLimit, VelocityLimit, CollisionAvoidanceLimit (scene ``pouring``) and the three
ConstraintLimits, stepping at ``--rate`` (default 1 kHz). Baseline **in the same run, interleaved
step by step** (so load hits both alike): a FrameTask + ConfigurationLimit step on the same path
(mink + daqp, nothing else). Reported per repeat and as the median over ``--repeats``: p50/p99
of both and their ratio. Aim (issue #15): p99 ≤ 1 ms and ≤ 5× the bare step's p99. Then the
parts of the full step, each timed by itself along one more run of the path (medians): the
constraint rows per constraint, the QP objective, inequalities, collision limit and solve.

Then the loop: :class:`~arc_editor.teleop.TeleopLoop` at ``--rate`` (no fallback, to measure it)
for ``--loop-seconds`` while this thread moves the tong along the circle at 60 Hz; reported: the
fraction of missed deadlines (aim < 0.1 %) and, from the schedule's tick record, the
distribution (p50/p90/p99/p99.9) of each tick's step time and of its start's lateness, for all
ticks and for the missed ones: whether misses are slow steps or late starts. Beside it, two
floors measured right after on the same schedule for as long: no work at all (the machine's
wake-up jitter) and the bare step. Also the
collision-model rebuild when an obstacle is toggled (``TeleopSolver.set_scene``, the narrow-gap
box on and off 20 times). ``/proc/loadavg`` is saved before and after: on a shared machine
absolute times are noise, the ratios less so.

python benchmarks/teleop_ik.py [--steps 3000] [--repeats 5] [--rate 1000] [--loop-seconds 10]
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

import mink
import numpy as np
import qpsolvers
from _common import save, summary
from scipy.spatial.transform import Rotation

from arc_editor.constraints import ConstraintSet
from arc_editor.demogen import POURING_START_Q
from arc_editor.paths import CONSTRAINTS_DIR
from arc_editor.robot import Sawyer
from arc_editor.robot.ik import qp_inequalities, qp_objective
from arc_editor.robot.sawyer import TOOL_FRAME
from arc_editor.scene import load_scene
from arc_editor.teleop import FixedRateSchedule, TeleopLoop, TeleopSolver, solve_until
from arc_editor.teleop.assist import ConstraintAssist, site_pose, terms_at, world_site_jacobian
from arc_editor.teleop.schedule import TickRecord

T = TypeVar("T")
DT = 1 / 200
"""The soak's (and the warm-up's) time step; this benchmark steps at 1 / ``--rate``."""
TONG_RATE_HZ = 60.0
AIM_P99_MS = 1.0
AIM_RATIO = 5.0
AIM_MISS_FRACTION = 1e-3


def tong_pose(centre: np.ndarray, quat_wxyz: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
    """The tong at time ``t`` (s): a circle of radius 0.1 m around ``centre``, 4 s per turn,
    tilting ±20° about the base x axis twice per turn."""
    phase = 2 * np.pi * t / 4.0
    position = centre + np.array([0.1 * np.cos(phase), 0.1 * np.sin(phase), 0.0])
    tilt = Rotation.from_rotvec([np.radians(20) * np.sin(2 * phase), 0.0, 0.0])
    base = Rotation.from_quat(np.asarray(quat_wxyz)[[1, 2, 3, 0]])
    return position, (tilt * base).as_quat()[[3, 0, 1, 2]]


def pouring_setup(
    robot: Sawyer, dt: float = DT
) -> tuple[TeleopSolver, np.ndarray, np.ndarray, int]:
    """The solver (scene ``pouring``, the built-in pouring constraints, assist on, time step
    ``dt``) warmed up at the start of the tong circle: solver, circle centre, tong orientation,
    warm-up steps."""
    scene = load_scene("pouring")
    constraints = list(ConstraintSet.load(CONSTRAINTS_DIR / "pouring_builtin.json").values())
    upright = next(c for c in constraints if c.id == "upright")
    receptacle = np.array(scene.points["receptacle"].position)
    centre = receptacle + np.array([0.0, 0.0, 0.45])  # z 0.25 m: above the 0.15 m clearance
    quat = np.asarray(upright.reference_quaternion_wxyz)
    solver = TeleopSolver(robot, scene, constraints=constraints, q0=POURING_START_Q)
    warm, warm_steps = solve_until(solver, *tong_pose(centre, quat, 0.0), max_steps=4000)
    solver.reset(warm.q)  # assist off to get there, then on
    solver.set_time_step(dt)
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


def distribution(record: TickRecord | None) -> dict[str, object]:
    """p50/p90/p99/p99.9 (ms) of the ticks' work and lateness, all and missed ones."""
    if record is None or not record.work_s.size:
        return {}

    def spread(values: np.ndarray) -> dict[str, float]:
        if not values.size:
            return {}
        quantiles = np.percentile(values * 1e3, [50, 90, 99, 99.9])
        return dict(
            zip(("p50_ms", "p90_ms", "p99_ms", "p99.9_ms"), quantiles.tolist(), strict=True)
        )

    missed = record.missed
    return {
        "ticks_recorded": int(record.work_s.size),
        "work": spread(record.work_s),
        "late": spread(record.late_s),
        "work_of_missed": spread(record.work_s[missed]),
        "late_of_missed": spread(record.late_s[missed]),
    }


def loadavg() -> str:
    """``/proc/loadavg`` (1, 5, 15 min load, running/total tasks)."""
    return Path("/proc/loadavg").read_text().strip()


def interleaved_steps(
    robot: Sawyer, steps: int, dt: float
) -> tuple[TeleopSolver, list[float], list[float], Counter[str], list[float], dict[str, float]]:
    """One repeat: a fresh warmed-up solver and a bare mink step on the same path, alternating
    step by step. Returns the solver (where the path left it), full-step and bare-step times
    (s), statuses, tracking errors and the worst residual per constraint after the first
    second (or half the run if shorter)."""
    solver, centre, quat, _ = pouring_setup(robot, dt)
    path = [tong_pose(centre, quat, i * dt) for i in range(steps)]
    configuration = mink.Configuration(robot.model, solver.q)
    task = mink.FrameTask(TOOL_FRAME, "site", position_cost=1.0, orientation_cost=0.5)
    limits = [mink.ConfigurationLimit(robot.model)]
    constraints = solver.constraints
    settle = min(round(1.0 / dt), steps // 2)
    full: list[float] = []
    bare: list[float] = []
    statuses: Counter[str] = Counter()
    errors: list[float] = []
    worst = {c.id: -np.inf for c in constraints}
    for index, (position, quaternion) in enumerate(path):
        begin = time.perf_counter()
        result = solver.step(position, quaternion)
        full.append(time.perf_counter() - begin)
        begin = time.perf_counter()
        task.set_target(mink.SE3.from_rotation_and_translation(mink.SO3(quaternion), position))
        velocity = mink.solve_ik(configuration, [task], dt, "daqp", 1e-6, limits=limits)
        configuration.integrate_inplace(velocity, dt)
        bare.append(time.perf_counter() - begin)
        statuses[result.status] += 1
        errors.append(result.position_error)
        for c in constraints if index >= settle else ():
            worst[c.id] = max(c.residual_q(robot, result.q), worst[c.id])
    return solver, full, bare, statuses, errors, worst


def step_parts(robot: Sawyer, steps: int, dt: float) -> dict[str, float]:
    """Median time (ms) of each part of the full step, each timed by itself on the state the
    step before left along the path: the tool pose and Jacobian, every constraint's rows and
    all of them (what the assist evaluates once per step), the QP objective, the inequalities
    (all; the collision limit alone), the QP solve, and the step itself. Where the time above
    the bare step goes."""
    solver, centre, quat, _ = pouring_setup(robot, dt)
    assist = ConstraintAssist(solver.constraints)
    times: dict[str, list[float]] = {}

    def timed(name: str, run: Callable[..., T], *args: object, **kwargs: object) -> T:
        begin = time.perf_counter()
        out = run(*args, **kwargs)
        times.setdefault(name, []).append(time.perf_counter() - begin)
        return out

    for i in range(steps):
        timed("step", solver.step, *tong_pose(centre, quat, i * dt))
        ik = solver.ik
        configuration = ik.configuration
        position, quaternion = timed("tool_pose", site_pose, configuration)
        jacobian = timed("tool_jacobian", world_site_jacobian, configuration)
        for c in solver.constraints:
            timed(f"rows_{c.id}", c.ik_rows, position, quaternion, jacobian)
        timed("constraint_rows_all", terms_at, configuration, assist.constraints)
        assist.cache.at(configuration)  # the limits below read the rows from the cache
        hessian, linear = timed("qp_objective", qp_objective, configuration, ik.tasks, ik.damping)
        limits = [*ik.limits, *assist.limits]
        lower, upper, rows, bounds = timed(
            "qp_inequalities", qp_inequalities, configuration, limits, dt
        )
        if solver.collision_limit is not None:
            timed(
                "collision_limit", solver.collision_limit.compute_qp_inequalities, configuration, dt
            )
        timed(
            "qp_solve",
            qpsolvers.solve_qp,
            hessian,
            linear,
            rows,
            bounds,
            None,
            None,
            lower,
            upper,
            solver="daqp",
        )
    return {name: float(np.median(values) * 1e3) for name, values in times.items()}


def loop_run(robot: Sawyer, rate_hz: float, seconds: float) -> dict[str, float]:
    """The loop at ``rate_hz`` (no fallback) for ``seconds`` with the tong moving at 60 Hz."""
    solver, centre, quat, _ = pouring_setup(robot, 1.0 / rate_hz)
    loop = TeleopLoop(solver, rate_hz=rate_hz)
    loop.set_target(*tong_pose(centre, quat, 0.0))
    load_before = loadavg()
    loop.start()
    begin = time.perf_counter()
    try:
        while (now := time.perf_counter()) - begin < seconds:
            loop.set_target(*tong_pose(centre, quat, now - begin))
            time.sleep(1 / TONG_RATE_HZ)
    finally:
        loop.stop()
    stats = loop.stats
    ticks = distribution(loop.tick_record())
    return {
        "rate_hz": rate_hz,
        "seconds": seconds,
        "steps": stats.steps,
        "missed_deadlines": stats.missed_deadlines,
        "miss_fraction": stats.miss_fraction,
        "mean_step_ms": stats.mean_step_s * 1e3,
        "max_step_ms": stats.max_step_s * 1e3,
        "tick_distribution": ticks,
        "loadavg_before": load_before,
        "loadavg_after": loadavg(),
    }


def schedule_floor(robot: Sawyer, rate_hz: float, seconds: float) -> dict[str, dict[str, float]]:
    """Baselines of the loop run on the same schedule for the same time: no work at all (the
    machine's wake-up jitter alone) and the bare mink FrameTask step as the work."""
    configuration = mink.Configuration(robot.model, POURING_START_Q)
    task = mink.FrameTask(TOOL_FRAME, "site", position_cost=1.0, orientation_cost=0.5)
    task.set_target(configuration.get_transform_frame_to_world(TOOL_FRAME, "site"))
    limits = [mink.ConfigurationLimit(robot.model)]
    dt = 1.0 / rate_hz

    def bare() -> None:
        velocity = mink.solve_ik(configuration, [task], dt, "daqp", 1e-6, limits=limits)
        configuration.integrate_inplace(velocity, dt)

    floors = {}
    for name, work in (("no_work", None), ("bare_step", bare)):
        schedule = FixedRateSchedule(rate_hz)
        begin = time.perf_counter()
        while time.perf_counter() - begin < seconds and schedule.wait():
            if work is not None:
                work()
            schedule.finish()
        floors[name] = {
            "ticks": schedule.ticks,
            "missed_deadlines": schedule.missed,
            "miss_fraction": schedule.miss_fraction,
            "tick_distribution": distribution(schedule.record()),
        }
    return floors


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--rate", type=float, default=1000.0)
    parser.add_argument("--loop-seconds", type=float, default=10.0)
    args = parser.parse_args()
    dt = 1.0 / args.rate

    robot = Sawyer()
    load_before = loadavg()
    repeats = []
    solver = None
    statuses: Counter[str] = Counter()
    errors: list[float] = []
    worst: dict[str, float] = {}
    for _ in range(args.repeats):
        solver, full, bare, run_statuses, run_errors, run_worst = interleaved_steps(
            robot, args.steps, dt
        )
        ours, baseline = percentiles(full), percentiles(bare)
        repeats.append(
            {
                "teleop_step": ours,
                "baseline_frame_task_step": baseline,
                "ratio_p50": ours["p50_ms"] / baseline["p50_ms"],
                "ratio_p99": ours["p99_ms"] / baseline["p99_ms"],
            }
        )
        statuses.update(run_statuses)
        errors.extend(run_errors)
        for key, value in run_worst.items():
            worst[key] = max(value, worst.get(key, -np.inf))
        print(
            f"repeat: step p50 {ours['p50_ms']:.3f} p99 {ours['p99_ms']:.3f} ms | bare p50 "
            f"{baseline['p50_ms']:.3f} p99 {baseline['p99_ms']:.3f} ms | ratio p50 "
            f"{repeats[-1]['ratio_p50']:.1f}x p99 {repeats[-1]['ratio_p99']:.1f}x",
            flush=True,
        )
    parts = step_parts(robot, args.steps, dt)
    print("step parts (median ms):", {k: round(v, 3) for k, v in parts.items()})
    load_after_steps = loadavg()

    def median(key: str, sub: str | None = None) -> float:
        values = [r[key][sub] if sub else r[key] for r in repeats]
        return float(statistics.median(values))

    medians = {
        "teleop_step_p50_ms": median("teleop_step", "p50_ms"),
        "teleop_step_p99_ms": median("teleop_step", "p99_ms"),
        "baseline_step_p50_ms": median("baseline_frame_task_step", "p50_ms"),
        "baseline_step_p99_ms": median("baseline_frame_task_step", "p99_ms"),
        "ratio_p50": median("ratio_p50"),
        "ratio_p99": median("ratio_p99"),
    }

    loop = None
    if args.loop_seconds > 0:
        loop = loop_run(robot, args.rate, args.loop_seconds)
        loop["floors"] = schedule_floor(robot, args.rate, args.loop_seconds)

    # Obstacle toggles: the solver rebuilds its collision model on the running configuration.
    assert solver is not None, "--repeats must be at least 1"
    plain = solver.scene
    gap = plain.with_obstacle_enabled("narrow_gap_box", True)
    rebuild_s: list[float] = []
    for i in range(20):
        solver.set_scene(gap if i % 2 == 0 else plain)
        rebuild_s.append(solver.rebuild_time_s)
    rebuild = percentiles(rebuild_s)

    print(
        f"median of {args.repeats} repeats x {args.steps} steps at {args.rate:g} Hz: step p50 "
        f"{medians['teleop_step_p50_ms']:.3f} ms, p99 {medians['teleop_step_p99_ms']:.3f} ms; "
        f"bare p50 {medians['baseline_step_p50_ms']:.3f} ms, p99 "
        f"{medians['baseline_step_p99_ms']:.3f} ms; ratio p50 {medians['ratio_p50']:.1f}x, "
        f"p99 {medians['ratio_p99']:.1f}x"
    )
    print(
        f"statuses {dict(statuses)}; tracking error median {np.median(errors) * 1e3:.1f} mm, "
        f"max {np.max(errors) * 1e3:.1f} mm"
    )
    print("worst residual after 1 s:", {k: round(v, 5) for k, v in worst.items()})
    if loop is not None:
        floors = loop["floors"]
        print(
            f"loop at {args.rate:g} Hz for {args.loop_seconds:g} s: {loop['missed_deadlines']} "
            f"of {loop['steps']} deadlines missed ({100 * loop['miss_fraction']:.2f} %); same "
            f"schedule with no work {100 * floors['no_work']['miss_fraction']:.2f} %, with the "
            f"bare step {100 * floors['bare_step']['miss_fraction']:.2f} %"
        )
        for name, ticks in (
            ("loop", loop["tick_distribution"]),
            *((n, f["tick_distribution"]) for n, f in floors.items()),
        ):
            for part in ("work", "late", "work_of_missed", "late_of_missed"):
                if ticks.get(part):
                    values = " / ".join(f"{v:.3f}" for v in ticks[part].values())
                    print(f"  {name} {part} p50/p90/p99/p99.9 ms: {values}")
    print(
        f"scene rebuild (obstacle toggle): p50 {rebuild['p50_ms']:.1f} ms, "
        f"max {rebuild['max_ms']:.1f} ms (20 toggles)"
    )
    print(f"loadavg before {load_before}, after the steps {load_after_steps}")
    meets = {
        "p99_ms": medians["teleop_step_p99_ms"] <= AIM_P99_MS,
        "ratio_p99": medians["ratio_p99"] <= AIM_RATIO,
        "loop_miss_fraction": loop is not None and loop["miss_fraction"] < AIM_MISS_FRACTION,
    }
    print("aims met:", meets)
    path_out = save(
        "teleop_ik",
        {
            "steps": args.steps,
            "repeats": args.repeats,
            "rate_hz": args.rate,
            "dt_s": dt,
            "scene": "pouring",
            "constraints": sorted(worst),
            "medians": medians,
            "repeat_results": repeats,
            "step_parts_median_ms": parts,
            "loop": loop,
            "scene_rebuild": rebuild,
            "statuses": dict(statuses),
            "worst_residual_after_settling": worst,
            "tracking_error_median_m": float(np.median(errors)),
            "tracking_error_max_m": float(np.max(errors)),
            "loadavg_before": load_before,
            "loadavg_after_steps": load_after_steps,
            "aims": {
                "p99_ms": AIM_P99_MS,
                "ratio_p99": AIM_RATIO,
                "miss_fraction": AIM_MISS_FRACTION,
            },
            "meets_aims": meets,
        },
    )
    print(f"saved {path_out}")


if __name__ == "__main__":
    main()
