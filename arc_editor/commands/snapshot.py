"""``arc-editor snapshot``: write the editor's scene state as JSON, without a browser."""

from __future__ import annotations

import argparse
import sys

from arc_editor.commands._argtypes import bounded_int, non_negative_int, positive_int
from arc_editor.workspace import DEFAULT_SCENE, open_skill_editor, open_workspace


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    parser = subparsers.add_parser(
        "snapshot",
        help="write the scene state (every node) as deterministic JSON",
        description="Build exactly what `serve` would show and write it as JSON: every node with "
        "name, kind, pose, colour, opacity, visibility and parameters.",
    )
    parser.add_argument("--scene", default=DEFAULT_SCENE, help="built-in scene name or path")
    parser.add_argument("--demos", nargs="+", metavar="FILE", help="demonstration files to open")
    parser.add_argument("--skill", metavar="SKILL", help="a skill.json to show")
    parser.add_argument("--constraints", metavar="FILE", help="build a skill with this set")
    parser.add_argument(
        "--keyframe", type=non_negative_int, help="select this keyframe (shows holograms)"
    )
    parser.add_argument(
        "--demo", type=positive_int, default=1, help="demonstration to play (1-based)"
    )
    parser.add_argument("--frame", type=non_negative_int, default=0, help="playback frame to show")
    parser.add_argument("--decimals", type=bounded_int(0, 15), default=6, help="rounding of floats")
    parser.add_argument("--out", required=True, help="output JSON file")
    return parser


def run(args: argparse.Namespace) -> int:
    from arc_editor.ui.controller import EditorController

    workspace = open_workspace(args.scene, args.demos)
    for error in workspace.load_errors:
        print(f"arc-editor: skipped demonstration: {error}", file=sys.stderr)
    if workspace.demos and args.demo > len(workspace.demos):
        from arc_editor.errors import ArcEditorError

        raise ArcEditorError(
            f"--demo {args.demo}: there are {len(workspace.demos)} demonstrations; give --demo "
            f"1 to {len(workspace.demos)}"
        )
    editor = open_skill_editor(workspace, skill_path=args.skill, constraints_path=args.constraints)
    controller = EditorController(
        workspace.robot,
        workspace.scene,
        workspace.demos,
        skill_editor=editor,
        demo_origin="built-in" if workspace.builtin_demos else "imported",
    )
    if controller.skill is not None and args.keyframe is not None:
        controller.skill.select_keyframe(args.keyframe)
    if workspace.demos:
        controller.select_demo(args.demo - 1)
        controller.seek(args.frame)
    if controller.skill is not None:
        controller.skill.wait_idle()  # the state once background work (certification) is in
    path = controller.state.save(args.out, decimals=args.decimals)
    controller.close()
    print(f"wrote {len(controller.state.nodes)} nodes to {path}")
    return 0
