"""``arc-editor plan``: a constraint-compliant path through a skill (IPD-Relaxation)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Iterable, Mapping
from typing import Any

from arc_editor.commands._argtypes import positive_float, random_seed
from arc_editor.commands._output import print_json, strict_json, warn_replaced
from arc_editor.planning.constrained import PLANNERS
from arc_editor.planning.ipd import SAMPLINGS
from arc_editor.planning.omega import METHOD_LABELS, METHODS


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    parser = subparsers.add_parser(
        "plan",
        help="plan a constraint-compliant path through a skill (IPD-Relaxation)",
        description="Intersection points at every constraint transition (Omega Optimization, "
        "a keyframe sample as it is (kf) or redrawn until near the constraints (kf+resample), "
        "or constraint-only optimisation), then a constrained plan per "
        "segment, re-checked densely for collisions and constraints. Writes a trajectory the "
        "editor previews (`serve --trajectory FILE`). Without --skill, the default scene's "
        "built-in skill is learnt and planned.",
    )
    parser.add_argument("--skill", metavar="SKILL", help="skill.json written by `build -o`")
    parser.add_argument("--scene", help="scene for collisions (default: the skill's scene)")
    parser.add_argument("--method", choices=METHODS, default="oo")
    parser.add_argument("--sampling", choices=SAMPLINGS, default="biased")
    parser.add_argument("--planner", choices=PLANNERS, default="cbirrt")
    parser.add_argument("--segment-time", type=positive_float, default=10.0, help="s per segment")
    parser.add_argument(
        "--bandwidth", type=positive_float, default=None, help="KDE bandwidth (rad)"
    )
    parser.add_argument("--seed", type=random_seed, default=0)
    parser.add_argument("-o", "--output", metavar="FILE", help="write the trajectory (JSON)")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")
    return parser


def constraint_names(ids: Iterable[str], constraints: Mapping[str, Any]) -> list[str | None]:
    """The human name (``Constraint.name``) of each id; ``None`` when unnamed or unknown."""
    names: list[str | None] = []
    for cid in ids:
        constraint = constraints.get(cid)
        names.append(getattr(constraint, "name", "") or None)
    return names


def _ids_and_names(ids: Iterable[str], constraints: Mapping[str, Any]) -> dict[str, list]:
    ordered = sorted(ids)
    return {"constraints": ordered, "constraint_names": constraint_names(ordered, constraints)}


def constraint_label(row: Mapping[str, Any]) -> str:
    """``upright+over_receptacle (2+3)`` from a row's ids and names (ids where unnamed)."""
    ids = row["constraints"]
    if not ids:
        return "unconstrained"
    names = [name or cid for cid, name in zip(ids, row["constraint_names"], strict=True)]
    label = "+".join(names)
    return label if names == ids else f"{label} ({'+'.join(ids)})"


def segment_rows(result: Any, constraints: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Per planned segment: its constraints (ids and names), keyframes and outcome."""
    keyframes = result.node_keyframes
    rows = []
    for s, segment in enumerate(result.segments):
        row: dict[str, Any] = _ids_and_names(segment.constraint_ids, constraints)
        if len(keyframes) > s + 1:
            row["keyframes"] = [keyframes[s], keyframes[s + 1]]
        row.update(
            success=segment.success,
            reason=segment.reason,
            states=segment.path.states,
            compliance=round(segment.compliance, 4),
            relaxed_states=segment.relaxed_states,
            planning_time_s=round(segment.planning_time_s, 4),
        )
        rows.append(row)
    return rows


def intersection_rows(result: Any, constraints: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Per intersection point: its keyframe, the constraints it lies on and its joints."""
    return [
        {"keyframe": keyframe, **_ids_and_names(ids, constraints), "q": q}
        for keyframe, kind, ids, q in zip(
            result.node_keyframes, result.node_kinds, result.node_ids, result.nodes, strict=False
        )
        if kind == "intersection"
    ]


def run(args: argparse.Namespace) -> int:
    from arc_editor.commands._progress import Progress
    from arc_editor.errors import ArcEditorError
    from arc_editor.planning.ipd import IpdSettings, plan_ipd
    from arc_editor.planning.metrics import path_metrics
    from arc_editor.planning.skill_problem import IPD_BANDWIDTH, skill_problem
    from arc_editor.planning.trajectory import save_trajectory, trajectory_from_result
    from arc_editor.robot import Sawyer
    from arc_editor.scene import load_scene

    robot = Sawyer()
    if args.skill:
        from arc_editor.lfd import load_skill

        skill = load_skill(args.skill)
        scene_name = args.scene or skill.scene_name
        scene = load_scene(scene_name) if scene_name else None
        label = args.skill
    else:
        from arc_editor.workspace import open_skill_editor, open_workspace

        workspace = open_workspace(scene=args.scene) if args.scene else open_workspace()
        editor = open_skill_editor(workspace, seed=args.seed)
        if editor is None:
            raise ArcEditorError(
                f"scene {workspace.scene.name!r} has no built-in skill: give --skill SKILL "
                "(written by `arc-editor build -o SKILL`)"
            )
        skill, scene, label = editor.model, workspace.scene, f"built-in {workspace.scene.name}"
    if args.segment_time <= 0:
        raise ArcEditorError("--segment-time must be positive")
    problem = skill_problem(
        skill, robot, scene, bandwidth=args.bandwidth or IPD_BANDWIDTH, name=label
    )
    settings = IpdSettings(
        method=args.method,
        sampling=args.sampling,
        planner=args.planner,
        segment_time_limit=args.segment_time,
    )
    with Progress(quiet=args.json) as progress:
        result = plan_ipd(problem, settings, seed=args.seed, progress=progress)
    summary = {
        "skill": label,
        "method": args.method,
        "sampling": args.sampling,
        "planner": args.planner,
        "seed": args.seed,
        "success": result.success,
        "reason": result.reason,
        "planning_time_s": round(result.planning_time_s, 4),
        "intersection_time_s": round(result.intersection_time_s, 4),
        "segments": segment_rows(result, skill.constraints),
        "intersection_points": intersection_rows(result, skill.constraints),
    }
    if result.success:
        path = result.path
        metrics = path_metrics(path.q, problem.space.task_points(path.q), path.compliant, None)
        summary.update(
            states=path.states,
            path_length_m=round(metrics.path_length, 4),
            path_length_rad=round(metrics.path_length_q, 4),
            a2f=round(metrics.a2f, 4),
        )
        if args.output:
            info, replaced = strict_json(
                {k: v for k, v in summary.items() if k not in ("segments", "intersection_points")}
            )
            warn_replaced(replaced, args.output)
            save_trajectory(trajectory_from_result(result, info), args.output)
            summary["output"] = args.output
    if args.json:
        print_json(summary, indent=1)
    elif result.success:
        print(
            f"planned {label} ({METHOD_LABELS[args.method]}, {args.sampling}): "
            f"{summary['states']} states "
            f"in {result.planning_time_s:.2f} s (intersection points "
            f"{result.intersection_time_s:.2f} s), tool path {summary['path_length_m']:.3f} m, "
            f"A2F {100 * summary['a2f']:.2f} %"
        )
        labels = [constraint_label(row) for row in summary["segments"]]
        width = max(map(len, labels), default=0)
        for s, (row, label) in enumerate(zip(summary["segments"], labels, strict=True), 1):
            print(
                f"  segment {s}: {label:<{width}} {row['states']:>4} states  "
                f"{row['planning_time_s']:6.2f} s  compliance {100 * row['compliance']:6.2f} %"
            )
        if args.output:
            print(f"trajectory written to {args.output}")
    else:
        print(f"planning failed: {result.reason}", file=sys.stderr)
    return 0 if result.success else 1
