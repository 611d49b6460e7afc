"""``arc-editor bench``: the thesis's benchmarks (``repair``: Table 2.2 skill repair;
``sampling``: Domain I, Fig. 4.12 biased sampling; ``ipd``: Tables 4.2/4.3 IPD-Relaxation)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from arc_editor.commands._argtypes import fraction_list, positive_float, positive_int, random_seed
from arc_editor.commands._data_args import data_directory, data_task
from arc_editor.commands._lfd_inputs import (
    add_fit_arguments,
    add_learning_arguments,
    fit_if_asked,
    label_report,
    learning_parameters,
    missing_constraint_ids,
    warn_label_conflicts,
)
from arc_editor.commands._output import print_json, write_json
from arc_editor.commands._progress import Progress
from arc_editor.commands._sweep_args import add_sweep_arguments, sweep_executor

if TYPE_CHECKING:
    from arc_editor.demos.datasets import Task

IPD_TASKS = {2: "cairo_2d_sim", 3: "ipd_pouring"}
"""The data set task each ``bench ipd --domain`` reads."""


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    parser = subparsers.add_parser("bench", help="reproduce the thesis's benchmarks")
    kinds = parser.add_subparsers(dest="bench", metavar="BENCHMARK", required=True)
    repair = kinds.add_parser(
        "repair",
        help="thesis Table 2.2: skill repair with good or constrained demonstrations",
        description="Learn a skill per condition (Baseline = poor demos; +k good unannotated; "
        "Constrained = poor + the constrained demo), reconstruct it --trials times (seeds 0…), "
        "and judge every interpolated path with a task oracle derived from the good demos "
        "alone. Works on our layout (poor/, constrained/, good/ and config.json[.gz]) and on a "
        "cairo-lfd clone (cc_lfd/<task>/repairs/*/raw/).",
    )
    repair.add_argument(
        "--data",
        metavar="DIR",
        help="data directory: ours, a clone of cairo-lfd, or the task's own folder "
        "(default: $ARC_EDITOR_DATA)",
    )
    repair.add_argument(
        "--task",
        default="cup_pour_repair",
        choices=("cup_pour_repair", "place_atop_repair"),
        help="the repair experiment of --data (%(default)s)",
    )
    repair.add_argument("--trials", type=positive_int, default=10)
    repair.add_argument("--scene", help="scene for collision checks during reconstruction")
    repair.add_argument(
        "--constraints",
        metavar="FILE",
        help="use this constraint set instead of the data's config.json (an edited copy)",
    )
    repair.add_argument("--condition", action="append", help="run only this condition (repeat)")
    repair.add_argument("--json", action="store_true", help="print the results as JSON")
    repair.add_argument("--paths-out", metavar="FILE", help="write every reconstructed path")
    repair.add_argument(
        "--model-per-trial",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="learn each trial's model afresh with the trial's seed, so the success rate "
        "includes how much the learnt model varies (on); off: one model per condition, seed 0, "
        "reconstructed --trials times",
    )
    add_sweep_arguments(repair)
    add_learning_arguments(repair, preset="thesis")
    add_fit_arguments(repair)
    repair.set_defaults(_bench=run_repair)
    add_sampling_parser(kinds)
    add_ipd_parser(kinds)
    return parser


def add_ipd_parser(kinds: argparse._SubParsersAction) -> argparse.ArgumentParser:
    from arc_editor.bench.ipd import SEGMENT_ITERATIONS

    ipd = kinds.add_parser(
        "ipd",
        help="thesis Tables 4.2/4.3: IPD-Relaxation under every condition on the real demos",
        description="Learn each participant's model from --demos (a participant directory or a "
        "folder of participant_* directories), then run --trials seeded IPD-Relaxation plans per "
        "condition: sampling (biased/uniform) × intersection points (KF, KF+resample, CO, OO), "
        "and for Domain III with and without the narrow-gap box. KF takes one keyframe sample "
        "as it is (the thesis's keyframe-only); KF+resample redraws it until it lies within the "
        "relaxed tolerance (ours, beside the thesis's KF). Prints the thesis's table layout, "
        "ours | thesis; PL, A2S, A2F and time over successful trials only.",
    )
    ipd.add_argument("--domain", type=int, choices=(2, 3), required=True)
    ipd.add_argument(
        "--trials", type=positive_int, default=3, help="trials per condition and participant"
    )
    ipd.add_argument(
        "--demos", metavar="DIR", help="a participant directory or a folder of participant_* ones"
    )
    ipd.add_argument(
        "--data",
        metavar="DIR",
        help="data directory: ours or a clone of cairo-lfd (Domain III: ipdrelax/pouring) / "
        "cairo_2d_sim (Domain II) (default: $ARC_EDITOR_DATA)",
    )
    ipd.add_argument(
        "--gold",
        metavar="FILE",
        help="gold demonstration for A2S (default: Domain II gold/, Domain III each "
        "participant's first demonstration)",
    )
    ipd.add_argument("--seed", type=random_seed, default=0, help="seed of the first trial")
    ipd.add_argument(
        "--segment-time",
        type=positive_float,
        help="bound each segment by the clock instead: S s (the interactive 2 in II, 10 in III); "
        "rows then depend on the machine's speed and load",
    )
    ipd.add_argument(
        "--segment-iterations",
        type=positive_int,
        metavar="N",
        help="CBiRRT iterations per segment, the benchmark's budget (default: "
        + ", ".join(f"{n} in {'II' if d == 2 else 'III'}" for d, n in SEGMENT_ITERATIONS.items())
        + "): rows depend on the seeds alone",
    )
    ipd.add_argument(
        "--condition",
        action="append",
        metavar="WORD",
        help="run only the conditions WORD names: each of its words a whole word of the "
        "label, e.g. KF (not KF+resample), KF+resample, 'uniform gap OO' (gap, not no-gap); "
        "repeat for more",
    )
    ipd.add_argument("--json", action="store_true", help="print the rows as JSON")
    ipd.add_argument("-o", "--output", metavar="FILE", help="write rows and every trial (JSON)")
    ipd.add_argument(
        "--plot",
        metavar="FILE.png",
        help="Domain II: draw the world, the constraints and one plan per method (first "
        "participant, first successful trial)",
    )
    add_sweep_arguments(ipd)
    ipd.set_defaults(_bench=run_ipd)
    return ipd


def run_ipd(args: argparse.Namespace) -> int:
    from arc_editor.bench import ipd, ipd_report, plots, sweep_workers
    from arc_editor.bench.sweep import run_sweep
    from arc_editor.errors import ArcEditorError

    if args.trials < 1:
        raise ArcEditorError("--trials must be at least 1")
    if args.segment_time is not None and args.segment_time <= 0:
        raise ArcEditorError("--segment-time must be positive")
    if args.segment_time is not None and args.segment_iterations is not None:
        raise ArcEditorError("bound segments by --segment-time or --segment-iterations, not both")
    if args.plot and args.domain != 2:
        raise ArcEditorError("--plot draws Domain II (the 2D world); use it with --domain 2")
    if args.plot:
        plots.require_matplotlib()
    ipd.select_conditions(args.domain, args.condition)  # a bad --condition fails before loading
    if args.demos and args.data:
        raise ArcEditorError("give --demos (participant folders) or --data (a data set), not both")
    executor = sweep_executor(args)
    source: Path | Task
    task = IPD_TASKS[args.domain]
    if args.demos:
        source = data_directory(args.demos, "--demos")
        where = sweep_workers.ipd_source(source, None, task)
    else:
        source = data_task(args.data, "--data", task, ("--demos",))
        where = sweep_workers.ipd_source(None, data_directory(args.data, "--data"), task)
    root = source if isinstance(source, Path) else source.directory
    names = ipd.participant_names(args.domain, source)
    settings = sweep_workers.ipd_settings(
        args.domain,
        where,
        gold=args.gold,
        seed=args.seed,
        segment_time=args.segment_time,
        segment_iterations=args.segment_iterations,
        keep_paths=bool(args.plot),
    )
    sweep = sweep_workers.ipd_sweep(settings, names, trials=args.trials, only=args.condition)
    with Progress("plans", quiet=args.json) as progress:
        rows = run_sweep(
            sweep,
            executor=executor,
            results=args.results,
            resume=args.resume,
            overwrite=args.overwrite,
            progress=lambda done, total: progress(f"domain {args.domain}", done, total),
        )
    trials = [sweep_workers.trial_from_json(row) for row in rows]
    summary = ipd.summarise(args.domain, trials)
    participants = sorted(names)
    if args.plot:
        first = sweep_workers.ipd_case(settings, names[0], None)
        print(f"wrote {plots.plot_domain2_plans(first, trials, args.plot)}", file=sys.stderr)
    if args.output:
        write_json(
            args.output,
            {
                "domain": args.domain,
                "demos": str(root),
                "participants": participants,
                "trials_per_condition": args.trials,
                "seed": args.seed,
                "segment_iterations": settings["segment_iterations"],
                "rows": summary,
                "trials": [ipd.trial_json(t._replace(task_path=None, nodes=None)) for t in trials],
            },
        )
    if args.json:
        print_json({"domain": args.domain, "participants": participants, "rows": summary})
        return 0
    print(ipd_report.format_report(args.domain, summary, args.trials, participants))
    return 0


def add_sampling_parser(kinds: argparse._SubParsersAction) -> argparse.ArgumentParser:
    from arc_editor.bench.sampling import DEFAULT_BANDWIDTH, DEFAULT_FRACTIONS
    from arc_editor.bench.thesis import FIG_4_12_COUNT

    sampling = kinds.add_parser(
        "sampling",
        help="thesis Domain I (Fig. 4.12): time to N satisfying configurations vs biased seeds",
        description="For an upright cone (KDE from the real ipd_pouring demonstrations, or the "
        "built-in pouring demos when the data is absent) and the glue constraints (5° vertical "
        "cone + on-board height band, KDE from the scripted assisted glue tracing), time how "
        "long projecting seeds takes to give --count satisfying configurations when a fraction "
        "of the seeds comes from the KDE and the rest is uniform in the joint limits.",
    )
    sampling.add_argument(
        "--count",
        type=positive_int,
        default=FIG_4_12_COUNT,
        help=f"configurations per run ({FIG_4_12_COUNT})",
    )
    sampling.add_argument("--repeats", type=positive_int, default=3, help="runs per fraction (3)")
    sampling.add_argument(
        "--fractions",
        type=fraction_list,
        default=",".join(f"{f:g}" for f in DEFAULT_FRACTIONS),
        help="comma-separated biased fractions in [0, 1] (%(default)s)",
    )
    sampling.add_argument(
        "--seed", type=random_seed, default=0, help="base seed of the repeats (0)"
    )
    sampling.add_argument(
        "--bandwidth",
        type=positive_float,
        default=DEFAULT_BANDWIDTH,
        help=f"KDE bandwidth in rad ({DEFAULT_BANDWIDTH}, the thesis's IPD setting)",
    )
    sampling.add_argument(
        "--data",
        metavar="DIR",
        help="data directory with the ipd_pouring task: ours or a cairo-lfd clone "
        "(default: $ARC_EDITOR_DATA)",
    )
    sampling.add_argument(
        "--plot",
        default="sampling_curve.png",
        metavar="FILE.png",
        help="where to save the curve as a PNG (default: sampling_curve.png here; the "
        "benchmark script keeps its own in results/sampling_curve.png)",
    )
    sampling.add_argument("--no-plot", action="store_true", help="do not save the PNG")
    sampling.add_argument("--json", action="store_true", help="print the results as JSON")
    sampling.set_defaults(_bench=run_sampling)
    return sampling


def run(args: argparse.Namespace) -> int:
    return int(args._bench(args))


def run_sampling(args: argparse.Namespace) -> int:
    from arc_editor.bench import plots, sampling
    from arc_editor.robot import Sawyer

    fractions = sampling.check_arguments(args.count, args.repeats, args.fractions, args.bandwidth)
    if not args.no_plot:
        plots.require_matplotlib()
    if args.data:
        data_directory(args.data, "--data")
    robot = Sawyer()
    conditions = [sampling.upright_condition(args.data), sampling.glue_condition(robot)]
    total = len(conditions) * len(fractions) * args.repeats
    with Progress("runs", quiet=args.json) as progress:
        results = [
            sampling.run_condition(
                robot,
                condition,
                count=args.count,
                repeats=args.repeats,
                fractions=fractions,
                bandwidth=args.bandwidth,
                seed=args.seed,
                progress=lambda: progress.tick("sampling", total),
            )
            for condition in conditions
        ]
    plot = None if args.no_plot else str(plots.plot_sampling_curve(results, args.plot))
    if args.json:
        payload = {
            "count": args.count,
            "repeats": args.repeats,
            "seed": args.seed,
            "plot": plot,
            "conditions": [sampling.result_to_json(r) for r in results],
        }
        print_json(payload, indent=1)
        return 0
    print(
        f"Domain I (thesis §4.4.1, Fig. 4.12): biased seeds + Jacobian projection, "
        f"seed {args.seed}\n"
    )
    print(sampling.format_sampling_table(results, args.repeats))
    if plot:
        print(f"wrote {plot}", file=sys.stderr)
    return 0


def run_repair(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from arc_editor.bench import repair, sweep_workers
    from arc_editor.bench.sweep import run_sweep
    from arc_editor.constraints.fit import format_fit_report
    from arc_editor.errors import ArcEditorError
    from arc_editor.scene import load_scene

    if args.trials < 1:
        raise ArcEditorError("--trials must be at least 1")
    executor = sweep_executor(args)
    task = data_task(args.data, "--data", args.task)
    directory = str(task.directory)
    data = repair.load_repair_data(task)
    if args.constraints:
        from arc_editor.constraints import ConstraintSet

        data = replace(data, constraints=ConstraintSet.load(args.constraints))
        missing = missing_constraint_ids(
            data.constraints, [*data.poor, *data.constrained, *data.good]
        )
        if missing:
            raise ArcEditorError(
                f"--constraints {args.constraints} does not define constraint ids "
                f"{', '.join(missing)}, which the demonstrations in {directory} are labelled "
                "with; give a set that defines them (edit a copy of constraints/cup_pour.json, "
                "the cup-pour config converted, as constraints/cup_pour_upright20.json is)"
            )
    if args.scene:
        load_scene(args.scene)  # a bad scene file stops here, before any worker starts
    demos = [*data.poor, *data.constrained, *data.good]
    labels = label_report(data.constraints, demos)
    fitted, fit = fit_if_asked(args, data.constraints, demos)
    if fit is None:
        warn_label_conflicts(labels, data.constraints)
    else:
        data = replace(data, constraints=fitted)
        if not args.json:
            print(format_fit_report(fit))
    params = learning_parameters(args)
    settings = sweep_workers.repair_settings(
        data_directory(args.data, "--data"),
        args.task,
        data.constraints,
        params=params,
        scene=args.scene,
        model_per_trial=args.model_per_trial,
        keep_paths=bool(args.paths_out),
    )
    demos_of = {name: len(demos) for name, demos in repair.conditions(data)}
    sweep = sweep_workers.repair_sweep(settings, demos_of, trials=args.trials, only=args.condition)
    with Progress("trials", quiet=args.json) as progress:
        trial_rows = run_sweep(
            sweep,
            executor=executor,
            results=args.results,
            resume=args.resume,
            overwrite=args.overwrite,
            progress=lambda done, total: progress("repair", done, total),
        )
    results = repair.condition_results(data, trial_rows, only=args.condition)
    oracle = repair.oracle_from_good_demos(data.good)
    if args.paths_out:
        write_json(
            args.paths_out,
            {"conditions": [{"name": r.name, "trials": r.trials} for r in results]},
            indent=None,
        )
    rows = repair.condition_rows(results)
    if args.json:
        print_json(
            {
                "data": directory,
                "oracle": oracle.to_json(),
                "label_consistency": labels,
                "fit": None if fit is None else fit.to_json(),
                "preset": args.preset,
                "learning_parameters": params.to_json(),
                "model_per_trial": args.model_per_trial,
                "conditions": rows,
            },
            indent=1,
        )
        return 0
    print(
        f"skill repair on {directory} ({args.trials} trials per condition, "
        f"--preset {args.preset} learning settings, "
        f"{'a model learnt per trial' if args.model_per_trial else 'one model per condition'})"
    )
    print(repair.format_repair_table(rows))
    print(repair.oracle_summary(oracle))
    if args.paths_out:
        print(f"wrote {args.paths_out}", file=sys.stderr)
    return 0
