"""``arc-editor inspect``: check demonstration files before teaching from them.

Prints per file its timing, constraint annotations, repeated frames and how well FK of the
recorded joints reproduces the recorded pose. Bad files are reported and skipped, so one corrupt
recording does not hide the state of the others.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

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
    return parser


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
    reports = [inspect_demonstration(demo, robot) for demo in demos]
    if args.json:
        print(json.dumps(reports, indent=1))
    elif reports:
        print("\n\n".join(format_report(report) for report in reports))
    for path in empty:
        print(f"arc-editor inspect: {path}: no *.json / *.json.gz files", file=sys.stderr)
    for error in errors:
        print(f"arc-editor inspect: {error}", file=sys.stderr)
    if errors:
        print(
            f"arc-editor inspect: {len(errors)} of {len(files)} files failed to load",
            file=sys.stderr,
        )
    return 1 if errors or empty else 0
