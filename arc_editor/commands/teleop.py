"""``arc-editor teleop``: drive the teleoperation IK from a scripted tong path, headless."""

from __future__ import annotations

import argparse

from arc_editor.commands._argtypes import bounded_float
from arc_editor.commands._output import print_json
from arc_editor.commands._progress import Progress
from arc_editor.teleop.rates import MAX_RATE_HZ


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    parser = subparsers.add_parser(
        "teleop",
        help="follow a tong path file with the live IK loop (no browser) and record a demo",
        description="Run the editor's teleoperation IK (mink, joint/velocity limits, collision "
        "avoidance, optional constraint assist) along a timed tong path at the loop rate, "
        "record the result as a demonstration and report tracking error and constraint "
        "compliance.",
    )
    parser.add_argument("--scene", required=True, help="built-in scene name or path")
    parser.add_argument(
        "--tong",
        metavar="PATH|TASK",
        help="tong path file (JSON) or a shipped task's name (default: the scene's shipped path, "
        "scenes/tong/<scene>.json)",
    )
    parser.add_argument(
        "--constraints",
        metavar="FILE",
        help="task constraints (default: the shipped constraints/<scene>.json)",
    )
    parser.add_argument("--assist", action="store_true", help="turn constraint assist on")
    parser.add_argument(
        "--rate",
        type=bounded_float(0.0, MAX_RATE_HZ, low_open=True, unit="Hz"),
        default=200.0,
        help="IK loop rate, Hz (the editor runs 1000 where the machine holds it, else 200); "
        "the fraction of missed deadlines is printed at exit",
    )
    parser.add_argument(
        "--realtime",
        action="store_true",
        help="pace the steps at the rate on the loop's fixed-rate schedule and count its missed "
        "deadlines (default: simulated time, as fast as possible; a step longer than the "
        "period counts as missed)",
    )
    parser.add_argument("-o", "--output", metavar="DEMO", help="save the recorded demonstration")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    return parser


def run(args: argparse.Namespace) -> int:
    from arc_editor.constraints import ConstraintSet
    from arc_editor.demos import save_demonstration
    from arc_editor.robot import Sawyer
    from arc_editor.scene import load_scene
    from arc_editor.teleop.headless import run_tong_path
    from arc_editor.teleop.solver import TeleopSolver
    from arc_editor.teleop.tong_path import load_tong_path, loop_steps, resolve_tong_path
    from arc_editor.workspace import shipped_task_file

    scene = load_scene(args.scene)
    constraints = ConstraintSet.load(
        args.constraints or shipped_task_file("constraints", scene.name, "--constraints FILE")
    )
    tong_file = (
        resolve_tong_path(args.tong)
        if args.tong
        else shipped_task_file("tong", scene.name, "--tong FILE")
    )
    path = load_tong_path(tong_file)
    loop_steps(path, args.rate, tong_file)  # a path too long for the rate stops here, named
    robot = Sawyer()
    solver = TeleopSolver(
        robot,
        scene,
        constraints=list(constraints.values()),
        assist=args.assist,
        dt=1.0 / args.rate,
    )
    with Progress("%", quiet=args.json) as progress:
        run_result = run_tong_path(
            solver,
            path,
            constraints,
            rate_hz=args.rate,
            scene_name=scene.name,
            progress=lambda fraction: progress("teleop", int(fraction * 100), 100),
            realtime=args.realtime,
        )
        progress("teleop", 100, 100)
    summary = {
        "scene": scene.name,
        "tong": args.tong or str(tong_file),
        "assist": args.assist,
        **run_result.summary(),
    }
    if args.output:
        save_demonstration(run_result.demo, args.output)
        summary["output"] = args.output
    if args.json:
        print_json(summary, indent=1)
        return 0
    errors = summary["tracking_error_mm"]
    print(
        f"{scene.name}: {summary['steps']} IK steps, {summary['frames']} recorded frames, "
        f"assist {'on' if args.assist else 'off'}"
    )
    print(
        f"tracking error: mean {errors['mean']:.1f} mm, p95 {errors['p95']:.1f} mm, "
        f"max {errors['max']:.1f} mm"
    )
    for cid, percent in summary["compliance_percent"].items():
        print(f"constraint {cid}: satisfied on {percent:.1f} % of steps")
    print(
        f"steps: {summary['statuses']}, IK step p50 {summary['step_ms']['p50']:.2f} ms, "
        f"p99 {summary['step_ms']['p99']:.2f} ms"
    )
    deadlines = summary["deadlines"]
    how = (
        "paced in real time"
        if args.realtime
        else "simulated time: steps longer than the period; --realtime paces the loop"
    )
    print(
        f"deadlines at {args.rate:g} Hz: {deadlines['missed']} of {summary['steps']} missed "
        f"({100 * deadlines['miss_fraction']:.2f} %, {how})"
    )
    if args.output:
        print(f"wrote {args.output}")
    return 0
