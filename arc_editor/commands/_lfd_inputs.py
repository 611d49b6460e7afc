"""Shared argument handling of the CC-LfD commands (demo lists, constraint sources, parameters)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

from arc_editor.commands._argtypes import bounded_float, bounded_int, non_negative_int
from arc_editor.constraints import ConstraintSet, load_cairo_config
from arc_editor.demos import find_demo_files, load_demonstrations
from arc_editor.demos.model import Demonstration
from arc_editor.errors import ArcEditorError
from arc_editor.lfd import LearningParameters
from arc_editor.lfd.parameters import (
    BANDWIDTH_RANGE,
    MAX_SAMPLES,
    MAX_STEPS,
    THESIS_REPAIR_PARAMETERS,
)


def reference_argument(text: str) -> str | int:
    """``--reference``: ``longest``, ``shortest`` or a demonstration index ≥ 0."""
    if text in ("longest", "shortest"):
        return text
    try:
        return non_negative_int(text)
    except argparse.ArgumentTypeError:
        raise argparse.ArgumentTypeError(
            f"expected longest, shortest or a demonstration index ≥ 0 (got {text!r})"
        ) from None


PRESETS: dict[str, LearningParameters] = {
    "ours": LearningParameters(),
    "thesis": THESIS_REPAIR_PARAMETERS,
}
"""Named starting points of ``--preset``; every flag given changes one field of it."""

_FIELDS = {
    "bandwidth": "bandwidth",
    "boundary_rule": "boundary_rule",
    "inherit": "inherit",
    "reference": "reference",
    "dtw_passes": "dtw_passes",
    "window": "window",
    "interval": "interval",
    "keyframe_count": "keyframe_count",
    "relearn_samples": "relearn_samples",
    "relearn_unconstrained": "relearn_unconstrained",
    "drop_repeats": "drop_repeats",
    "samples": "reconstruction_samples",
    "max_draws": "reconstruction_max_draws",
}
"""argparse destination → :class:`LearningParameters` field."""


def add_learning_arguments(parser: argparse.ArgumentParser, *, preset: str = "ours") -> None:
    """The learning-parameter flags; unset ones keep the value of ``--preset`` (default
    ``preset``), so ``bench repair`` can start from the thesis settings and ``build`` from ours."""
    base = PRESETS[preset]
    group = parser.add_argument_group("learning parameters (unset: the preset's value)")
    group.add_argument(
        "--preset",
        choices=sorted(PRESETS),
        default=preset,
        help="starting settings: ours (the editor's) or thesis (one DTW pass, 20 keyframes, "
        "every keyframe relearnt, the most likely of 50 valid samples; bench repair's) "
        "(default %(default)s)",
    )
    group.add_argument(
        "--bandwidth",
        type=bounded_float(*BANDWIDTH_RANGE, unit="rad"),
        help=f"KDE bandwidth in joint space, rad ({base.bandwidth})",
    )
    group.add_argument(
        "--boundary-rule",
        choices=("both", "after"),
        help="constraints of a boundary keyframe: both sides of the transition "
        f"or only the set after it (the lab's rule) ({base.boundary_rule})",
    )
    group.add_argument(
        "--inherit",
        choices=("boundary", "segment"),
        help="constraints of intermediate keyframes: the preceding boundary "
        f"keyframe's (as in the thesis) or the segment's ({base.inherit})",
    )
    group.add_argument(
        "--reference",
        type=reference_argument,
        help=f"DTW reference: longest, shortest or a demo index ({base.reference})",
    )
    group.add_argument(
        "--dtw-passes",
        type=bounded_int(1, 100),
        help=f"most DTW passes; 1 aligns every demo to the reference once ({base.dtw_passes})",
    )
    group.add_argument(
        "--window",
        type=bounded_int(1, MAX_STEPS),
        help=f"aligned steps per keyframe window ({base.window})",
    )
    group.add_argument(
        "--interval",
        type=bounded_int(1, MAX_STEPS),
        help="steps between intermediate keyframes, unless --keyframe-count is given "
        f"({base.interval})",
    )
    group.add_argument(
        "--keyframe-count",
        type=bounded_int(1, MAX_STEPS),
        help="space intermediate keyframes at the aligned length divided by this "
        f"({base.keyframe_count or 'off: --interval'})",
    )
    group.add_argument(
        "--relearn-samples",
        type=bounded_int(1, MAX_SAMPLES),
        help=f"samples drawn per keyframe when relearning ({base.relearn_samples})",
    )
    group.add_argument(
        "--relearn-unconstrained",
        action=argparse.BooleanOptionalAction,
        help="relearn keyframes without constraints too, from their own samples "
        f"({'on' if base.relearn_unconstrained else 'off'})",
    )
    group.add_argument(
        "--drop-repeats",
        action=argparse.BooleanOptionalAction,
        help="drop a keyframe's repeated consecutive frames (the arm at rest) "
        f"({'on' if base.drop_repeats else 'off'})",
    )
    group.add_argument(
        "--samples",
        type=bounded_int(1, MAX_SAMPLES),
        help=f"samples per keyframe when reconstructing ({base.reconstruction_samples})",
    )
    group.add_argument(
        "--max-draws",
        type=bounded_int(1, MAX_SAMPLES),
        help="draw until --samples are valid, at most this many per keyframe "
        f"({base.reconstruction_max_draws or 'off: --samples once'})",
    )


def learning_parameters(args: argparse.Namespace) -> LearningParameters:
    """The preset with every flag the user gave applied."""
    changes: dict[str, Any] = {}
    for dest, field in _FIELDS.items():
        value = getattr(args, dest, None)
        if value is not None:
            changes[field] = value
    reference = changes.get("reference")
    if isinstance(reference, str) and reference.isdigit():
        changes["reference"] = int(reference)
    return replace(PRESETS[args.preset], **changes)


def expand_demo_paths(items: Sequence[str]) -> list[Path]:
    """Files as given; directories expand to their demo files (recursively, natural order)."""
    paths: list[Path] = []
    for item in items:
        path = Path(item)
        paths.extend(find_demo_files(path, recursive=True) if path.is_dir() else [path])
    return paths


def load_demos_or_fail(items: Sequence[str]) -> list[Demonstration]:
    """Load every demonstration; any bad file stops the command (a skill needs them all)."""
    demos, errors = load_demonstrations(expand_demo_paths(items))
    for error in errors:
        print(f"arc-editor: {error}", file=sys.stderr)
    if errors:
        raise ArcEditorError(
            f"{len(errors)} demonstration file(s) could not be loaded (each named above): fix "
            "them or leave them out"
        )
    if not demos:
        raise ArcEditorError(
            f"no demonstration files in {', '.join(items)}: give demonstration files "
            "(*.json, *.json.gz) or directories holding them"
        )
    return demos


def load_constraints(args: argparse.Namespace) -> ConstraintSet:
    if args.constraints and args.cairo_config:
        raise ArcEditorError("give either --constraints or --cairo-config, not both")
    if args.constraints:
        return ConstraintSet.load(args.constraints)
    if args.cairo_config:
        return load_cairo_config(args.cairo_config)
    return ConstraintSet()


CAIRO_CONFIG_NAMES = ("config.json", "config.json.gz")
"""What a cairo-lfd experiment calls its constraint configuration."""

CONFIG_SEARCH_LEVELS = 3
"""Directories searched for it: each demonstration's own and this many minus one above it."""


def find_cairo_config(items: Sequence[str | Path]) -> Path | None:
    """The nearest ``config.json[.gz]`` in or above the demonstrations' directories, if any."""
    for path in expand_demo_paths([str(item) for item in items]):
        folder = path.parent.resolve()
        for candidate in [folder, *folder.parents][:CONFIG_SEARCH_LEVELS]:
            for name in CAIRO_CONFIG_NAMES:
                if (candidate / name).is_file():
                    return candidate / name
    return None


def _id_list(ids: Sequence[str]) -> str:
    return ", ".join(ids) if ids else "none"


def missing_constraint_ids(constraints: ConstraintSet, demos: Sequence[Demonstration]) -> list[str]:
    """Constraint ids the demonstrations are labelled with that ``constraints`` lacks, sorted."""
    used = {cid for demo in demos for cid in demo.constraint_ids}
    return sorted(used - set(constraints))


def check_constraint_ids(
    constraints: ConstraintSet,
    demos: Sequence[Demonstration],
    items: Sequence[str | Path],
    source: str | Path | None,
    *,
    cairo_config: bool = True,
) -> None:
    """Stop, naming the fix, when the demos are labelled with ids ``constraints`` lacks.

    ``source`` is where the constraints came from (``None``: none given). The fix is a
    constraint set that defines the ids: ``--cairo-config`` (the experiment's ``config.json``,
    shown when one lies in or above the demonstrations; only if the command has ``cairo_config``)
    or ``--constraints``.
    """
    missing = missing_constraint_ids(constraints, demos)
    if not missing:
        return
    config = find_cairo_config(items) if cairo_config else None
    if config is None:
        cairo_hint = "--cairo-config FILE (the cairo-lfd experiment's config.json)"
    else:
        cairo_hint = f"--cairo-config {config} (the experiment's config, found with the demos)"
    if source is not None:
        problem = (
            f"the demonstrations are labelled with constraint ids {_id_list(missing)} that "
            f"{source} does not define (it defines {_id_list(sorted(constraints))})"
        )
    else:
        problem = (
            f"the demonstrations are labelled with constraint ids {_id_list(missing)}, but no "
            "constraint set was given"
        )
    constraints_hint = "--constraints FILE (an arc-editor constraint set)"
    hints = f"{cairo_hint}, or {constraints_hint}" if cairo_config else constraints_hint
    raise ArcEditorError(f"{problem}; give one that defines them: {hints}")


def label_report(constraints: ConstraintSet, demos: Sequence[Demonstration]) -> dict[str, dict]:
    """Per constraint, over all demos: labelled frames and how many violate the constraint."""
    from arc_editor.constraints import label_consistency

    totals: dict[str, dict[str, int]] = {}
    for demo in demos:
        for cid, counts in label_consistency(constraints, demo).items():
            entry = totals.setdefault(cid, {"labelled_frames": 0, "violating_frames": 0})
            entry["labelled_frames"] += counts["labelled_frames"]
            entry["violating_frames"] += counts["violating_frames"]
    return totals


def _short_params(params: dict[str, Any]) -> str:
    """``key=value`` pairs with floats to 4 significant digits (a warning, not a file)."""

    def short(value: Any) -> str:
        if isinstance(value, float):
            return f"{value:.4g}"
        if isinstance(value, list | tuple):
            return "[" + ", ".join(short(v) for v in value) + "]"
        return str(value)

    return ", ".join(f"{key}={short(value)}" for key, value in params.items())


def warn_label_conflicts(report: dict[str, dict], constraints: ConstraintSet) -> None:
    """Tell the user when the demonstrations' own labels contradict a constraint."""
    for cid, counts in report.items():
        labelled, violating = counts["labelled_frames"], counts["violating_frames"]
        if labelled and violating / labelled > 0.05:
            name = constraints[cid].name or cid
            params = _short_params(constraints[cid].params())
            print(
                f"arc-editor: warning: {violating} of {labelled} frames labelled with constraint "
                f"{cid} ({name}) violate it as defined ({params}); the recording behaved "
                "differently — edit the constraint if the labels are right",
                file=sys.stderr,
            )


def add_fit_arguments(parser: argparse.ArgumentParser) -> None:
    """``--fit-constraints`` and its options (issue #14: fit parameters to the labels)."""
    from arc_editor.constraints.fit import (
        DEFAULT_MARGIN_DEG,
        DEFAULT_MARGIN_M,
        DEFAULT_QUANTILE,
        MAX_MARGIN_DEG,
        MAX_MARGIN_M,
    )

    group = parser.add_argument_group("fit constraints to labels")
    group.add_argument(
        "--fit-constraints",
        action="store_true",
        help="fit each labelled constraint's parameters to the frames labelled with it "
        "(cone/twist angle, height plane, over-under centre and radius) before learning",
    )
    group.add_argument(
        "--fit-quantile",
        type=bounded_float(0.0, 1.0, unit="", low_open=True),
        default=DEFAULT_QUANTILE,
        metavar="Q",
        help=f"fraction of labelled frames a fitted angle or radius admits (default "
        f"{DEFAULT_QUANTILE}; the height plane always takes the extreme)",
    )
    group.add_argument(
        "--fit-margin-deg",
        type=bounded_float(0.0, MAX_MARGIN_DEG, unit="degrees"),
        default=DEFAULT_MARGIN_DEG,
        metavar="D",
        help=f"degrees added to a fitted cone or twist angle (default {DEFAULT_MARGIN_DEG})",
    )
    group.add_argument(
        "--fit-margin-m",
        type=bounded_float(0.0, MAX_MARGIN_M, unit="metres"),
        default=DEFAULT_MARGIN_M,
        metavar="M",
        help=f"metres a fitted height plane or over-under radius is widened by (default "
        f"{DEFAULT_MARGIN_M})",
    )
    group.add_argument(
        "--fit-reference",
        action="store_true",
        help="also refit an orientation constraint's reference to the labelled frames' mean",
    )


def fit_if_asked(
    args: argparse.Namespace, constraints: ConstraintSet, demos: Sequence[Demonstration]
) -> tuple[ConstraintSet, Any]:
    """The constraints fitted to the demos' labels when ``--fit-constraints`` is given, and the
    :class:`~arc_editor.constraints.fit.FitReport` (``None`` without the option)."""
    if not args.fit_constraints:
        return constraints, None
    from arc_editor.constraints.fit import fit_constraints

    report = fit_constraints(
        constraints,
        demos,
        quantile=args.fit_quantile,
        margin_deg=args.fit_margin_deg,
        margin_m=args.fit_margin_m,
        refit_reference=args.fit_reference,
    )
    if not any(entry.fitted for entry in report.entries):
        raise ArcEditorError(
            "--fit-constraints: no constraint has a labelled frame in the demonstrations "
            f"(constraint ids {_id_list(sorted(constraints))}); label frames with them, or leave "
            "the option out"
        )
    return report.constraints, report
