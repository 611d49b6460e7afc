"""``arc-editor reconstruct``: seeded reconstructions of a saved skill, with dense paths."""

from __future__ import annotations

import argparse
from typing import Any

from arc_editor.commands._argtypes import positive_int, random_seed
from arc_editor.commands._output import print_json, write_json
from arc_editor.commands._progress import Progress


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    parser = subparsers.add_parser(
        "reconstruct",
        help="run N seeded reconstructions of a skill and write their paths",
        description="Reconstruct a skill --trials times with seeds S, S+1, …: each trial's "
        "waypoints, its densely interpolated joint path with tool poses, and whether it "
        "succeeded (with the reason when not).",
    )
    parser.add_argument("skill", metavar="SKILL", help="skill.json written by `build -o`")
    parser.add_argument("--trials", type=positive_int, default=1)
    parser.add_argument("--seed", type=random_seed, default=0, help="seed of the first trial")
    parser.add_argument("--scene", help="override the skill's scene for collision checks")
    parser.add_argument("--json", action="store_true", help="print the trials as JSON")
    parser.add_argument("-o", "--output", metavar="PATHS", help="write all trials as JSON")
    return parser


def trial_json(reconstruction: Any) -> dict[str, Any]:
    return {
        "seed": reconstruction.seed,
        "success": reconstruction.success,
        "reason": reconstruction.reason,
        "compliance": reconstruction.compliance,
        "collisions": reconstruction.collisions,
        "skipped_keyframes": reconstruction.skipped,
        "waypoints": [
            {
                "keyframe": w.keyframe,
                "kind": w.kind,
                "q": w.q.tolist(),
                "position": w.position.tolist(),
                "quaternion_wxyz": w.quaternion_wxyz.tolist(),
                "log_likelihood": w.log_likelihood,
                "valid_samples": w.valid_samples,
                "total_samples": w.total_samples,
            }
            for w in reconstruction.waypoints
        ],
        "path": reconstruction.path.to_json() if reconstruction.path is not None else None,
    }


def run(args: argparse.Namespace) -> int:
    from arc_editor.errors import ArcEditorError
    from arc_editor.lfd import load_skill
    from arc_editor.robot import Sawyer
    from arc_editor.scene import load_scene

    if args.trials < 1:
        raise ArcEditorError("--trials must be at least 1")
    skill = load_skill(args.skill)
    scene_name = args.scene or skill.scene_name
    scene = load_scene(scene_name) if scene_name else None
    robot = Sawyer()
    trials = []
    seeds = range(args.seed, args.seed + args.trials)
    with Progress("trials", enabled=args.trials >= 3, quiet=args.json) as progress:
        for done, seed in enumerate(seeds, 1):
            trials.append(trial_json(skill.reconstruct(robot, seed=seed, scene=scene)))
            progress("reconstructions", done, args.trials)
    payload = {"skill": args.skill, "scene": scene_name, "trials": trials}
    if args.output:
        write_json(args.output, payload, indent=None)
    if args.json:
        print_json(payload)
    else:
        for trial in trials:
            state = "ok  " if trial["success"] else "FAIL"
            steps = len(trial["path"]["q"]) if trial["path"] else 0
            print(
                f"seed {trial['seed']:>4} {state} {len(trial['waypoints'])} waypoints, "
                f"{steps} path steps, compliance {trial['compliance']:.1%} {trial['reason']}"
            )
        done = sum(t["success"] for t in trials)
        print(f"{done}/{len(trials)} reconstructions succeeded")
        if args.output:
            print(f"wrote {args.output}")
    return 0 if all(t["success"] for t in trials) else 1
