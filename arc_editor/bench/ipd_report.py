"""Tables 4.2 / 4.3 as text: the thesis's layout (ours | thesis), the report ``bench ipd`` prints
and each method against constraint-only optimisation (CO) measured in the same run.

Rows come from :func:`arc_editor.bench.ipd.summarise`.
"""

from __future__ import annotations

from typing import Any

from arc_editor.bench.ipd import TASK_UNIT, TRIAL_SEED_STRIDE
from arc_editor.bench.thesis import TABLES_4_2_4_3_SETUP
from arc_editor.planning.omega import METHOD_LABELS

PT_WIDTH = max(len(label) for label in METHOD_LABELS.values())
"""Width of the intersection-point column (``KF+resample``)."""


def _cell(stats: dict[str, float] | None, digits: int) -> str:
    if stats is None:
        return "—"
    return f"{stats['mean']:.{digits}f} ± {stats['std']:.{digits}f}"


def format_ipd_table(domain: int, rows: list[dict[str, Any]]) -> str:
    """The thesis's table layout, ours beside theirs (``ours | thesis``)."""
    unit = TASK_UNIT[domain]
    head = "Sampling  " + ("Gap  " if domain == 3 else "") + f"{'Pt':<{PT_WIDTH}} "
    head += f"{'Success %':>17}  {'PL (' + unit + ')':>24}  {'A2S (DTW)':>26}  "
    head += f"{'A2F %':>20}  {'PT s (median)':>26}"
    lines = [head, "-" * len(head)]
    for row in rows:
        thesis = row["thesis"] or {}
        gap = ("yes  " if row["narrow_gap"] else "no   ") if domain == 3 else ""
        pt = row["planning_time_s"]
        pt_text = f"{_cell(pt, 2)} ({pt['median']:.2f})" if pt else "—"
        lines.append(
            f"{row['sampling']:<9} {gap}{METHOD_LABELS[row['method']]:<{PT_WIDTH}} "
            f"{row['success']:>6.1f} | {thesis.get('success', float('nan')):>6.1f}  "
            f"{_cell(row['path_length'], 2):>14} | {thesis.get('pl', float('nan')):>7.2f}  "
            f"{_cell(row['a2s'], 2):>15} | {thesis.get('a2s', float('nan')):>8.0f}  "
            f"{_cell(row['a2f'], 2):>12} | {thesis.get('a2f', float('nan')):>5.1f}  "
            f"{pt_text:>18} | {thesis.get('pt', float('nan')):>5.2f}"
        )
    return "\n".join(lines)


def format_report(
    domain: int, rows: list[dict[str, Any]], trials: int, participants: list[str]
) -> str:
    """What ``arc-editor bench ipd`` prints: a header naming the thesis table, the table, the
    planner samples drawn per condition and each condition's failure reasons."""
    name, table = ("II", "4.2") if domain == 2 else ("III", "4.3")
    header = (
        f"Domain {name} (thesis Table {table}): {trials} trial(s) × {len(participants)} "
        f"participant(s) {participants}; ours | thesis ({TABLES_4_2_4_3_SETUP}); participant p, "
        f"trial t: seed S + {TRIAL_SEED_STRIDE}p + t\n"
    )
    drawn = ", ".join(f"{r['label']} {r['samples']['median']:.0f}" for r in rows)
    lines = [
        header,
        format_ipd_table(domain, rows),
        f"planner samples drawn per trial (median): {drawn}",
    ]
    if any(r["thesis_method"] != r["method"] for r in rows):
        lines.append(
            "KF+resample is not a thesis condition: the thesis's KF row is beside it; KF takes "
            "one keyframe sample as it is"
        )
    for row in rows:
        lines += [
            f"  {row['label']}: {count}× {reason}" for reason, count in row["failures"].items()
        ]
    return "\n".join(lines)


def relative_to_co(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Each row's median planning time (all trials) and success against constraint-only
    optimisation (CO) under the same sampling and scene, measured in the same run."""
    baselines = {(r["sampling"], r["narrow_gap"]): r for r in rows if r["method"] == "co"}
    ratios = []
    for row in rows:
        base = baselines.get((row["sampling"], row["narrow_gap"]))
        mine, theirs = row["planning_time_all_s"], base and base["planning_time_all_s"]
        ratios.append(
            {
                "sampling": row["sampling"],
                "narrow_gap": row["narrow_gap"],
                "method": row["method"],
                "median_time_all_trials_s": mine and mine["median"],
                "median_time_vs_co": mine["median"] / theirs["median"] if mine and theirs else None,
                "success_minus_co": row["success"] - base["success"] if base else None,
            }
        )
    return ratios


def format_relative_to_co(ratios: list[dict[str, Any]]) -> str:
    """One line per row of :func:`relative_to_co` that has a CO baseline."""
    return "\n".join(
        f"  {r['sampling']:<8} {METHOD_LABELS[r['method']]} gap={r['narrow_gap']}: median time "
        f"(all trials) {r['median_time_all_trials_s']:.2f} s = {r['median_time_vs_co']:.2f}× CO's; "
        f"success {r['success_minus_co']:+.1f} points vs CO"
        for r in ratios
        if r["median_time_vs_co"] is not None
    )
