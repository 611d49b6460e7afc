"""The options of a parallel, resumable benchmark sweep (``bench ipd`` and ``bench repair``),
checked before any work starts (:mod:`arc_editor.bench.sweep` runs the sweep)."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

from arc_editor.commands._argtypes import positive_int

if TYPE_CHECKING:
    from arc_editor.bench.sweep import Executor


def add_sweep_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of a parallel, resumable sweep (:mod:`arc_editor.bench.sweep`)."""
    group = parser.add_argument_group(
        "parallel, resumable sweeps",
        "Trials are keyed by what defines them and seeded from their key: the same rows "
        "serially, on workers or on Ray (timing columns aside).",
    )
    group.add_argument(
        "--workers",
        type=positive_int,
        metavar="N",
        help="local worker processes (default: all cores); 1 runs the trials in this process",
    )
    group.add_argument(
        "--ray",
        nargs="?",
        const="",
        metavar="ADDRESS",
        help="run the trials on Ray: the cluster at ADDRESS (auto, or HOST:6379, from a node of "
        "the cluster) or, without it, $RAY_ADDRESS or a local Ray; every node needs ARC Editor "
        "and the data at the same paths. Needs Ray: pip install 'arc-editor[cluster]'",
    )
    group.add_argument(
        "--results",
        metavar="FILE",
        help="append every finished trial to FILE as one JSON line (the first line records the "
        "settings), so an interrupted sweep can --resume",
    )
    group.add_argument(
        "--resume",
        action="store_true",
        help="continue --results FILE: run only the trials it does not hold yet (its settings "
        "must be these)",
    )
    group.add_argument(
        "--overwrite", action="store_true", help="start --results FILE again, discarding it"
    )


def sweep_executor(args: argparse.Namespace) -> Executor:
    """Where the trials run; refuses contradictory sweep options before any work."""
    import importlib.util

    from arc_editor.bench.sweep import CLUSTER_HINT, Executor, default_workers
    from arc_editor.errors import ArcEditorError

    if args.ray is not None and args.workers is not None:
        raise ArcEditorError("give --workers (local processes) or --ray (a cluster), not both")
    if args.ray is not None and importlib.util.find_spec("ray") is None:
        raise ArcEditorError(f"--ray needs Ray, which is not installed: {CLUSTER_HINT}")
    if (args.resume or args.overwrite) and not args.results:
        raise ArcEditorError("--resume and --overwrite need --results FILE")
    if args.resume and args.overwrite:
        raise ArcEditorError("--resume continues --results FILE, --overwrite discards it: not both")
    return Executor(workers=args.workers or default_workers(), ray=args.ray)
