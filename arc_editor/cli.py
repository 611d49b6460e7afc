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


def build_parser(commands: Sequence[str] = COMMANDS) -> argparse.ArgumentParser:
    """The parser with the sub-commands of ``commands`` (modules of :data:`COMMANDS`)."""
    parser = argparse.ArgumentParser(
        prog="arc-editor",
        description="Teach a Rethink Sawyer a skill from demonstrations and shape it with "
        "constraints, in the browser.",
    )
    parser.add_argument("--version", action="version", version=f"arc-editor {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in commands:
        module = importlib.import_module(f"arc_editor.commands.{name}")
        sub = module.add_parser(subparsers)
        sub.set_defaults(_run=module.run)
    return parser


def chosen_command(argv: Sequence[str]) -> str | None:
    """The module of the sub-command ``argv`` starts with, if it names one.

    Why: importing every command module costs seconds (``build`` pulls in the learning stack,
    scikit-learn among it) that ``serve`` would spend before it answers; a named command only
    needs its own. Anything else (``--help``, a typo) gets the full parser and its message.
    """
    if not argv:
        return None
    name = argv[0].replace("-", "_")
    return name if name in COMMANDS else None


def main(argv: Sequence[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    chosen = chosen_command(argv)
    parser = build_parser(COMMANDS if chosen is None else (chosen,))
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
