"""``arc-editor generate-demos``: the scripted demonstrator that makes the built-in demos."""

from __future__ import annotations

import argparse
from pathlib import Path

from arc_editor.commands._argtypes import positive_int, random_seed
from arc_editor.commands._progress import Progress
from arc_editor.workspace import generated_demo_dir


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    parser = subparsers.add_parser(
        "generate-demos",
        help="generate scripted pouring demonstrations (mink IK, seeded)",
        description="Noisy task-space pouring paths (thesis Domain III) tracked with mink IK "
        "into joint trajectories, checked collision-free in the scene, written in the "
        "arc-editor demonstration format. Deterministic given --seed.",
    )
    parser.add_argument("--scene", default="pouring", help="scene with a 'receptacle' point")
    parser.add_argument("--count", type=positive_int, default=8, help="number of demonstrations")
    parser.add_argument("--seed", type=random_seed, default=0)
    parser.add_argument(
        "--grasp",
        choices=("a", "b"),
        default="a",
        help="how the tool holds the cup: 'a' the lab's grasp (tool x up when upright, the "
        "built-in demos), 'b' turned 90° about the tool's approach axis z (tool y up; the "
        "transfer case study, thesis §2.3.3); files are named scripted_pour_b_NN",
    )
    parser.add_argument(
        "--out",
        help="output directory (default: the scene's built-in scenes/<scene>_demos/ in a "
        "checkout, ./<scene>_demos/ when installed)",
    )
    return parser


def run(args: argparse.Namespace) -> int:
    from arc_editor.demogen import generate_pouring_demos
    from arc_editor.demos import save_demonstration
    from arc_editor.errors import ArcEditorError
    from arc_editor.robot import Sawyer
    from arc_editor.scene import load_scene

    scene = load_scene(args.scene)
    if "receptacle" not in scene.points:
        raise ArcEditorError(
            f"scene {scene.name!r} has no point 'receptacle' to pour into: the scripted "
            "demonstrator pours; use --scene pouring or a scene with a 'receptacle' point"
        )
    receptacle = scene.points["receptacle"].position
    out = Path(args.out) if args.out else generated_demo_dir(scene.name)
    robot = Sawyer()
    with Progress("demos") as progress:
        demos = generate_pouring_demos(
            robot,
            scene,
            count=args.count,
            seed=args.seed,
            receptacle_xy=(receptacle[0], receptacle[1]),
            scene_name=scene.name,
            grasp=args.grasp,
            progress=lambda done: progress("demonstrations", done, args.count),
        )
    for demo in demos:
        path = save_demonstration(demo, out / f"{demo.name}.json")
        print(f"wrote {path} ({demo.n_frames} frames, {demo.duration:.1f} s)")
    return 0
