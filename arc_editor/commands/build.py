"""``arc-editor build``: learn a CC-LfD skill from demonstrations and print its keyframes."""

from __future__ import annotations

import argparse
import time
from typing import Any

from arc_editor.commands._argtypes import random_seed
from arc_editor.commands._lfd_inputs import (
    add_fit_arguments,
    add_learning_arguments,
    check_constraint_ids,
    fit_if_asked,
    label_report,
    learning_parameters,
    load_constraints,
    load_demos_or_fail,
    warn_label_conflicts,
)
from arc_editor.commands._output import print_json
from arc_editor.commands._progress import Progress


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    parser = subparsers.add_parser(
        "build",
        help="learn a skill (DTW, keyframe KDEs, relearning, culling) and reconstruct it once",
        description="Learn a CC-LfD skill from demonstration files (or directories of them) and "
        "print, per keyframe: index, kind, constraints, valid/total samples, the reconstructed "
        "waypoint and whether it violates anything; plus timings.",
    )
    parser.add_argument("demos", nargs="+", metavar="DEMO", help="demonstration files or dirs")
    source = parser.add_mutually_exclusive_group()
    source.add_argument("--constraints", metavar="FILE", help="an arc-editor constraint set")
    source.add_argument("--cairo-config", metavar="FILE", help="a cairo-lfd config.json[.gz]")
    parser.add_argument("--scene", help="scene for collision checks (name or path)")
    parser.add_argument("-o", "--output", metavar="SKILL", help="write the skill (JSON + NPZ)")
    parser.add_argument("--seed", type=random_seed, default=0)
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    add_learning_arguments(parser)
    add_fit_arguments(parser)
    return parser


def keyframe_rows(skill: Any, reconstruction: Any, robot: Any) -> list[dict[str, Any]]:
    from arc_editor.lfd.keyframe_model import check_configurations

    by_keyframe = {w.keyframe: w for w in reconstruction.waypoints}
    rows = []
    for keyframe in skill.keyframes:
        waypoint = by_keyframe.get(keyframe.index)
        row: dict[str, Any] = {
            "index": keyframe.index,
            "kind": keyframe.kind,
            "constraints": sorted(keyframe.constraint_ids),
            "status": keyframe.status,
            "feasibility": round(keyframe.feasibility, 4),
            "steps": [int(keyframe.spec.steps[0]), int(keyframe.spec.steps[-1])],
        }
        if waypoint is not None:
            validity = check_configurations(
                robot, skill.constraints, keyframe.constraint_ids, waypoint.q[None, :]
            )
            row.update(
                valid_samples=waypoint.valid_samples,
                total_samples=waypoint.total_samples,
                q=waypoint.q.tolist(),
                position=waypoint.position.tolist(),
                quaternion_wxyz=waypoint.quaternion_wxyz.tolist(),
                violates=[k for k, v in validity.violations.items() if v],
            )
        else:
            row["waypoint"] = "skipped" if keyframe.index in reconstruction.skipped else None
        rows.append(row)
    return rows


def print_table(rows: list[dict[str, Any]]) -> None:
    print(
        f"{'kf':>3} {'kind':12} {'status':10} {'constraints':18} {'feas':>5} {'valid':>7}  "
        f"{'waypoint position (m)':26} violates"
    )
    for row in rows:
        valid = f"{row['valid_samples']}/{row['total_samples']}" if "q" in row else "-"
        where = (
            "(" + ", ".join(f"{v:+.3f}" for v in row["position"]) + ")"
            if "q" in row
            else str(row.get("waypoint") or "-")
        )
        print(
            f"{row['index']:>3} {row['kind']:12} {row['status']:10} "
            f"{','.join(row['constraints']) or '-':18} {row['feasibility']:5.2f} {valid:>7}  "
            f"{where:26} {','.join(row.get('violates', [])) or '-'}"
        )


def run(args: argparse.Namespace) -> int:
    from arc_editor.lfd import build_skill, save_skill
    from arc_editor.robot import Sawyer
    from arc_editor.scene import load_scene

    started = time.perf_counter()
    params = learning_parameters(args)
    constraints = load_constraints(args)
    demos = load_demos_or_fail(args.demos)
    check_constraint_ids(constraints, demos, args.demos, args.constraints or args.cairo_config)
    labels = label_report(constraints, demos)
    constraints, fit = fit_if_asked(args, constraints, demos)
    if fit is None:
        warn_label_conflicts(labels, constraints)
    elif not args.json:
        from arc_editor.constraints.fit import format_fit_report

        print(format_fit_report(fit))
    robot = Sawyer()
    scene = load_scene(args.scene) if args.scene else None
    with Progress("keyframes", quiet=args.json) as progress:
        skill = build_skill(
            demos,
            constraints,
            robot=robot,
            params=params,
            seed=args.seed,
            scene_name=scene.name if scene is not None else None,
            progress=progress,
        )
    mark = time.perf_counter()
    reconstruction = skill.reconstruct(robot, scene=scene)
    timings = {**skill.timings, "reconstruct_s": time.perf_counter() - mark}
    rows = keyframe_rows(skill, reconstruction, robot)
    if args.output:
        save_skill(skill, args.output)
    timings["total_s"] = time.perf_counter() - started
    summary = {
        "demos": [d.name for d in skill.demos],
        "aligned_steps": skill.alignment.length,
        "keyframes": rows,
        "reconstruction": {
            "success": reconstruction.success,
            "reason": reconstruction.reason,
            "compliance": reconstruction.compliance,
            "collisions": reconstruction.collisions,
            "skipped": reconstruction.skipped,
        },
        "label_consistency": labels,
        "fit": None if fit is None else fit.to_json(),
        "timings": {k: round(v, 4) if isinstance(v, float) else v for k, v in timings.items()},
        "output": args.output,
    }
    if args.json:
        print_json(summary, indent=1)
        return 0 if reconstruction.success else 1
    print(
        f"{len(demos)} demonstrations, {skill.alignment.length} aligned steps, "
        f"{len(skill.keyframes)} keyframes ({len(skill.active_keyframes)} active)"
    )
    print_table(rows)
    outcome = "succeeded" if reconstruction.success else f"FAILED: {reconstruction.reason}"
    print(
        f"reconstruction (seed {args.seed}) {outcome}; path compliance "
        f"{reconstruction.compliance:.1%}, {reconstruction.collisions} colliding steps"
    )
    print(
        "timings: "
        + ", ".join(
            f"{k} {v:.3f}" if isinstance(v, float) else f"{k} {v}" for k, v in timings.items()
        )
    )
    if args.output:
        print(f"wrote {args.output}")
    return 0 if reconstruction.success else 1
