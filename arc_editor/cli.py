"""The ``arc-editor`` command line: one sub-command module per verb in ``arc_editor.commands``."""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from arc_editor import __version__
from arc_editor.errors import ArcEditorError

COMMANDS: tuple[str, ...] = (
    "serve",
    "snapshot",
    "inspect",
    "generate_demos",
    "build",
    "reconstruct",
    "bench",
    "teleop",
    "plan",
    "export",
    "data",
    "check_path",
    "suggest",
)
"""Modules of :mod:`arc_editor.commands`, each with ``add_parser(subparsers)`` and ``run(args)``."""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="arc-editor",
        description="Teach a Rethink Sawyer a skill from demonstrations and shape it with "
        "constraints, in the browser.",
    )
    parser.add_argument("--version", action="version", version=f"arc-editor {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        module = importlib.import_module(f"arc_editor.commands.{name}")
        sub = module.add_parser(subparsers)
        sub.set_defaults(_run=module.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "_run", None) is None:
        parser.print_help()
        return 2
    try:
        return int(args._run(args) or 0)
    except ArcEditorError as exc:
        print(f"arc-editor: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
