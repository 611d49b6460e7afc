"""``arc-editor inspect``: check demonstration files before teaching from them.

Prints per file its timing, constraint annotations, repeated frames and how well FK of the
recorded joints reproduces the recorded pose. Bad files are reported and skipped, so one corrupt
recording does not hide the state of the others.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from arc_editor.commands._output import dumps, print_json
from arc_editor.demos.inspect import format_report, inspect_demonstration
from arc_editor.demos.io import default_robot, find_demo_files, load_demonstrations

PROGRESS_MIN_FILES = 4
"""Show a progress bar from this many files on (and only when stderr is a terminal)."""


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    parser = subparsers.add_parser(
        "inspect",
        help="summarise demonstration files (timing, constraints, FK consistency)",
        description="Summarise demonstration files: frames, duration, rate, time offset, applied "
        "constraint sets, repeated frames, gripper range and the FK consistency of the recorded "
        "pose. Reads our format and cairo-lfd recordings (.json or .json.gz). Bad files are "
        "reported on stderr and the others are still inspected.",
        epilog="Exit status: 0 if every file loaded, 1 if any file failed to load.",
    )
    parser.add_argument(
        "files",
        nargs="+",
        type=Path,
        metavar="FILE",
        help="demonstration files; a directory stands for its *.json / *.json.gz files, "
        "recursively, in natural order",
    )
    parser.add_argument(
        "--json", action="store_true", help="print a JSON list of reports instead of tables"
    )
    parser.add_argument(
        "--quality",
        action="store_true",
        help="instead, report the set's quality (thesis 3.3.5.1): DTW distance of each demo to "
        "the GMR mean trajectory (mean, variance) and the robot-feasibility %% (joint limits, "
        "collisions with --scene, joint speed limits)",
    )
    parser.add_argument(
        "--scene",
        metavar="SCENE",
        help="with --quality: scene name or file for the collision check (default: the demos' "
        "own scene when they all name the same one; otherwise collisions are not checked)",
    )
    return parser


def _quality_scene(args: argparse.Namespace, demos: list[Any]) -> Any:
    """The scene of ``--scene``, else the one every demo's metadata names, else ``None``."""
    from arc_editor.scene import load_scene

    if args.scene:
        return load_scene(args.scene)
    names = {demo.metadata.get("scene") for demo in demos}
    if len(names) == 1 and (name := names.pop()):
        return load_scene(name)
    return None


def expand_paths(paths: list[Path]) -> tuple[list[Path], list[Path]]:
    """Files as given, each directory replaced by its demonstration files in natural order.

    Also returns the directories that held none, which count as failures.
    """
    expanded: list[Path] = []
    empty: list[Path] = []
    for path in paths:
        if path.is_dir():
            found = find_demo_files(path, recursive=True)
            expanded.extend(found)
            if not found:
                empty.append(path)
        else:
            expanded.append(path)
    return expanded, empty


def run(args: argparse.Namespace) -> int:
    files, empty = expand_paths(list(args.files))
    robot = default_robot()
    progress = len(files) >= PROGRESS_MIN_FILES and sys.stderr.isatty()
    demos, errors = load_demonstrations(files, robot, progress=progress)
    if getattr(args, "quality", False):
        return _run_quality(args, demos, errors, empty, len(files), robot)
    reports = [inspect_demonstration(demo, robot) for demo in demos]
    if args.json:
        print_json(reports, indent=1)
    elif reports:
        print("\n\n".join(format_report(report) for report in reports))
    return _report_errors(errors, empty, len(files))


def _run_quality(
    args: argparse.Namespace,
    demos: list[Any],
    errors: list[Any],
    empty: list[Path],
    n_files: int,
    robot: Any,
) -> int:
    """``--quality``: one report over the loaded set (bad files reported, as without it)."""
    from arc_editor.demos.quality import format_quality, quality_report
    from arc_editor.errors import SceneError

    status = _report_errors(errors, empty, n_files)
    usable = [demo for demo in demos if demo.n_frames >= 2]
    for demo in demos:
        if demo.n_frames < 2:
            print(f"arc-editor inspect: {demo.name}: fewer than 2 frames, skipped", file=sys.stderr)
    if not usable:
        print("arc-editor inspect: --quality needs at least one demonstration", file=sys.stderr)
        return 1
    try:
        scene = _quality_scene(args, usable)
    except SceneError as exc:
        print(f"arc-editor inspect: {exc}", file=sys.stderr)
        return 1
    report = quality_report(usable, robot, scene)
    print(dumps(report, indent=1) if args.json else format_quality(report))
    return status


def _report_errors(errors: list[Any], empty: list[Path], n_files: int) -> int:
    for path in empty:
        print(f"arc-editor inspect: {path}: no *.json / *.json.gz files", file=sys.stderr)
    for error in errors:
        print(f"arc-editor inspect: {error}", file=sys.stderr)
    if errors:
        print(
            f"arc-editor inspect: {len(errors)} of {n_files} files failed to load",
            file=sys.stderr,
        )
    return 1 if errors or empty else 0
