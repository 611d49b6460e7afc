"""``arc-editor bench``: the thesis's benchmarks (``repair``: Table 2.2 skill repair)."""

from __future__ import annotations

import argparse
import json
import sys

from tqdm import tqdm

from arc_editor.commands._lfd_inputs import (
    add_learning_arguments,
    label_report,
    learning_parameters,
    warn_label_conflicts,
)


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    parser = subparsers.add_parser("bench", help="reproduce the thesis's benchmarks")
    kinds = parser.add_subparsers(dest="bench", metavar="BENCHMARK", required=True)
    repair = kinds.add_parser(
        "repair",
        help="thesis Table 2.2: skill repair with good or constrained demonstrations",
        description="Learn a skill per condition (Baseline = poor demos; +k good unannotated; "
        "Constrained = poor + the constrained demo), reconstruct it --trials times (seeds 0…), "
        "and judge every interpolated path with a task oracle derived from the good demos "
        "alone. Works on any directory with poor/, constrained/, good/ and config.json[.gz].",
    )
    repair.add_argument("--data", help="data directory (default: the shared cup_pour_repair)")
    repair.add_argument("--trials", type=int, default=10)
    repair.add_argument("--scene", help="scene for collision checks during reconstruction")
    repair.add_argument(
        "--constraints",
        metavar="FILE",
        help="use this constraint set instead of the data's config.json (an edited copy)",
    )
    repair.add_argument("--condition", action="append", help="run only this condition (repeat)")
    repair.add_argument("--json", action="store_true", help="print the results as JSON")
    repair.add_argument("--paths-out", metavar="FILE", help="write every reconstructed path")
    add_learning_arguments(repair)
    return parser


def run(args: argparse.Namespace) -> int:
    from arc_editor.errors import ArcEditorError
    from arc_editor.fileio import atomic_write_json
    from arc_editor.lfd.repair_bench import THESIS_POURING, load_repair_data, run_repair_benchmark
    from arc_editor.paths import data_dir
    from arc_editor.scene import load_scene

    if args.trials < 1:
        raise ArcEditorError("--trials must be at least 1")
    directory = args.data or str(data_dir() / "cairo_lfd" / "cup_pour_repair")
    data = load_repair_data(directory)
    if args.constraints:
        from dataclasses import replace

        from arc_editor.constraints import ConstraintSet

        data = replace(data, constraints=ConstraintSet.load(args.constraints))
    scene = load_scene(args.scene) if args.scene else None
    labels = label_report(data.constraints, [*data.poor, *data.constrained, *data.good])
    warn_label_conflicts(labels, data.constraints)
    bars: dict[str, tqdm] = {}

    def progress(name: str, done: int, total: int) -> None:
        bar = bars.setdefault(
            name, tqdm(total=total, desc=name, unit="trial", leave=False, disable=args.json)
        )
        bar.update(done - bar.n)

    oracle, results = run_repair_benchmark(
        data,
        trials=args.trials,
        params=learning_parameters(args),
        scene=scene,
        keep_paths=bool(args.paths_out),
        progress=progress,
        only=args.condition,
    )
    for bar in bars.values():
        bar.close()
    if args.paths_out:
        atomic_write_json(
            args.paths_out,
            {"conditions": [{"name": r.name, "trials": r.trials} for r in results]},
            indent=None,
        )
    rows = [
        {
            "name": r.name,
            "demos": r.demos,
            "successes": r.successes,
            "trials": len(r.trials),
            "success_percent": 100.0 * r.success_rate,
            "thesis_percent": THESIS_POURING.get(r.name),
            "build_s": r.build_s,
            "failures": sorted({t["reason"].split(":")[0] for t in r.trials if not t["success"]}),
        }
        for r in results
    ]
    if args.json:
        print(
            json.dumps(
                {
                    "data": directory,
                    "oracle": oracle.to_json(),
                    "label_consistency": labels,
                    "conditions": rows,
                },
                indent=1,
            )
        )
        return 0
    print(f"skill repair on {directory} ({args.trials} trials per condition)")
    print(f"oracle: {json.dumps(oracle.to_json())}")
    print(f"{'condition':14} {'demos':>5} {'success':>8} {'thesis':>7}  failures")
    for row in rows:
        thesis = f"{row['thesis_percent']}%" if row["thesis_percent"] is not None else "-"
        print(
            f"{row['name']:14} {row['demos']:>5} {row['success_percent']:7.0f}% {thesis:>7}  "
            f"{', '.join(row['failures']) or '-'}"
        )
    if args.paths_out:
        print(f"wrote {args.paths_out}", file=sys.stderr)
    return 0
