"""``arc-editor suggest``: propose constraints from unannotated demonstrations (issue #14 part 2).

Prints, per suggestion, the template, its fitted parameters, its support (fraction of demos)
with the frame spans per demo, and the config constraint it matches; ``--score-against-labels``
adds, for demos carrying labels, the best suggestion per labelled constraint with frame-level
precision, recall and F1. The work is :func:`arc_editor.constraints.suggest.suggest_constraints`.
"""

from __future__ import annotations

import argparse
from typing import Any

from arc_editor.commands._argtypes import bounded_float
from arc_editor.commands._lfd_inputs import load_demos_or_fail
from arc_editor.commands._output import print_json
from arc_editor.constraints import load_cairo_config
from arc_editor.constraints.suggest import SuggestOptions, suggest_constraints
from arc_editor.constraints.suggest_report import (
    format_scores,
    format_suggestions,
    score_against_labels,
)


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    defaults = SuggestOptions()
    parser = subparsers.add_parser(
        "suggest",
        help="suggest constraints that hold consistently over unannotated demonstrations",
        description="Find, from the demonstrations alone, tool axes kept near a common "
        "direction, a height the tool stays above and the xy region it dwells over before the "
        "end, each over long spans in enough demos; print them fitted (part 1's rules) with "
        "their support and frame spans per demo.",
    )
    parser.add_argument("demos", nargs="+", metavar="DEMO", help="demonstration files or dirs")
    parser.add_argument(
        "--scene", help="scene (name or path): a height suggestion must lie above its table"
    )
    parser.add_argument(
        "--cairo-config", metavar="FILE", help="a cairo-lfd config.json[.gz] to match against"
    )
    parser.add_argument("--json", action="store_true", help="print the suggestions as JSON")
    parser.add_argument(
        "--score-against-labels",
        action="store_true",
        help="for demos with labels: best suggestion per labelled constraint, frame P/R/F1",
    )
    parser.add_argument(
        "--angle-deg",
        type=bounded_float(0.0, 90.0, low_open=True, unit="degrees"),
        default=defaults.angle_deg,
        help=f"an axis is kept within this angle of its direction (default {defaults.angle_deg})",
    )
    parser.add_argument(
        "--min-span-fraction",
        type=bounded_float(0.0, 1.0, low_open=True),
        default=defaults.min_span_fraction,
        help=f"shortest span, as a fraction of its demo (default {defaults.min_span_fraction})",
    )
    parser.add_argument(
        "--min-support",
        type=bounded_float(0.0, 1.0, low_open=True),
        default=defaults.min_support,
        help=f"fraction of demos that must hold it (default {defaults.min_support})",
    )
    parser.add_argument(
        "--dwell-radius",
        type=bounded_float(0.0, 1.0, low_open=True, unit="m"),
        default=defaults.dwell_radius,
        help=f"xy radius of the dwell region, m (default {defaults.dwell_radius})",
    )
    return parser


def run(args: argparse.Namespace) -> int:
    demos = load_demos_or_fail(args.demos)
    config = load_cairo_config(args.cairo_config) if args.cairo_config else None
    table_z = None
    if args.scene:
        from arc_editor.scene import load_scene

        table = load_scene(args.scene).table
        table_z = table.top_z if table is not None else None
    options = SuggestOptions(
        angle_deg=args.angle_deg,
        min_span_fraction=args.min_span_fraction,
        min_support=args.min_support,
        dwell_radius=args.dwell_radius,
    )
    suggestions = suggest_constraints(demos, config=config, table_z=table_z, options=options)
    scores = score_against_labels(suggestions, demos, config) if args.score_against_labels else None
    if args.json:
        payload: dict[str, Any] = {"suggestions": [s.to_json() for s in suggestions]}
        if scores is not None:
            payload["scores"] = [s.to_json() for s in scores]
        print_json(payload, indent=1)
        return 0
    print(format_suggestions(suggestions, len(demos)))
    if scores is not None:
        print(format_scores(scores))
    return 0
