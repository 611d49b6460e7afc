"""``arc-editor data list [DIR]``: which tasks, participants and files a data directory holds.

DIR is our layout or a clone of the CAIRO lab's ``cairo-lfd`` / ``cairo_2d_sim`` repositories
read in place (:mod:`arc_editor.demos.datasets`); without it, ``$ARC_EDITOR_DATA``. It answers
"will the benchmarks find my data?" before they run, and why a file is not read.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, Any

from arc_editor.commands._output import print_json

if TYPE_CHECKING:
    from arc_editor.demos.datasets import DataLayout, Task


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    parser = subparsers.add_parser("data", help="what a real-data directory holds")
    verbs = parser.add_subparsers(dest="data_verb", metavar="VERB", required=True)
    listing = verbs.add_parser(
        "list",
        help="tasks, participants and demonstration files found (and the files ignored)",
        description="Scan DIR (default: $ARC_EDITOR_DATA) as our data layout or a clone of "
        "cairo-lfd / cairo_2d_sim and print each task, its config, participants and file "
        "counts per role, then the files and folders not read, with the reason.",
    )
    listing.add_argument("directory", nargs="?", metavar="DIR", help="default: $ARC_EDITOR_DATA")
    listing.add_argument("--json", action="store_true", help="print the listing as JSON")
    return parser


def run(args: argparse.Namespace) -> int:
    from arc_editor.demos.datasets import scan_data
    from arc_editor.errors import ArcEditorError
    from arc_editor.paths import DATA_ENV, data_dir

    root = Path(args.directory) if args.directory else data_dir()
    if not root.is_dir():
        given = "" if args.directory else f" (${DATA_ENV}, or its default)"
        raise ArcEditorError(
            f"{root}{given}: not a directory; give DIR, our data directory or a clone of "
            f"cairo-lfd / cairo_2d_sim, or set ${DATA_ENV}"
        )
    layout = scan_data(root)
    if args.json:
        print_json(layout_json(layout))
    else:
        print(format_layout(layout))
    return 0 if layout.tasks else 1


def _counts(task: Task) -> dict[str, int]:
    from arc_editor.demos.datasets import ROLES

    return {role: len(task.files(role)) for role in ROLES if task.files(role)}


def layout_json(layout: DataLayout) -> dict[str, Any]:
    """The listing as plain data (paths as strings)."""
    return {
        "root": str(layout.root),
        "layouts": list(layout.layouts),
        "tasks": [
            {
                "name": task.name,
                "kind": task.kind,
                "layout": task.layout,
                "directory": str(task.directory),
                "configs": [str(p) for p in task.configs],
                "participants": {
                    p: {r: len(task.files(r, p)) for r in _counts(task) if task.files(r, p)}
                    for p in task.participants
                },
                "files": _counts(task),
            }
            for task in layout.tasks
        ],
        "ignored": [{"path": str(i.path), "reason": i.reason} for i in layout.ignored],
    }


def _shown(path: Path, root: Path) -> str:
    """``path`` relative to the scanned root (the listing's first line names the root)."""
    return path.relative_to(root).as_posix() if path.is_relative_to(root) else str(path)


def format_layout(layout: DataLayout) -> str:
    """The listing for a terminal: one block per task, then what was ignored (paths below
    the root line are relative to it)."""
    layouts = ", ".join(layout.layouts) or "nothing recognised"
    lines = [f"{layout.root}: {layouts}"]
    if not layout.tasks:
        lines.append(
            "  no task found (expected cairo_lfd/<task>/ and cairo_2d_sim/, or a clone with "
            "lfd_experiments/experiment_data/ or data/experiments/)"
        )
    for task in layout.tasks:
        counts = ", ".join(f"{n} {role}" for role, n in _counts(task).items())
        lines.append(f"{task.name} ({task.layout}) {_shown(task.directory, layout.root)}")
        configs = ", ".join(p.name for p in task.configs) or "none"
        lines.append(f"  config: {configs}")
        lines.append(f"  files: {counts}")
        for participant in task.participants:
            per = ", ".join(
                f"{len(task.files(role, participant))} {role}"
                for role in _counts(task)
                if task.files(role, participant)
            )
            lines.append(f"  {participant}: {per}")
    if layout.ignored:
        lines.append(f"ignored ({len(layout.ignored)}):")
        lines.extend(f"  {_shown(i.path, layout.root)}: {i.reason}" for i in layout.ignored)
    return "\n".join(lines)
