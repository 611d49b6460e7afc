"""Thesis Tables 4.2 (Domain II, 2D agent) and 4.3 (Domain III, Sawyer pouring) on the real data.

    python benchmarks/ipd_tables.py [--trials2 10] [--trials3 5] [--domain 2|3] [--condition W]

Every condition (sampling × narrow-gap object × KF/KF+resample/CO/OO) on every participant
directory of the shared data, seeded trials 0…N-1. Prints the tables beside the thesis's figures
and, as a baseline measured in the same run, each method's median planning time and success
relative to constraint-only optimisation (CO). Saves ``results/ipd_domain2.json`` /
``ipd_domain3.json`` (rows and every trial).

With ``--condition`` (words as ``arc-editor bench ipd --condition``) only those conditions run,
and their rows and trials replace the same conditions' in the saved file — the rest, and their
CO ratios, are kept from the run that measured them; a ``remeasured`` entry says which rows
were re-measured when, and the ratios of re-measured rows use only baselines of their own run.
"""

from __future__ import annotations

import argparse
import json
import time
from datetime import UTC, datetime
from typing import Any

from _common import RESULTS_DIR, save

from arc_editor.bench import ipd, ipd_report
from arc_editor.bench.plots import plot_domain2_plans
from arc_editor.paths import data_dir
from arc_editor.planning.omega import METHODS
from arc_editor.robot import Sawyer


def _key(row: dict[str, Any]) -> tuple[str, bool | None, str]:
    return row["sampling"], row["narrow_gap"], row["method"]


def _table_order(row: dict[str, Any]) -> tuple[int, int, int]:
    """Sampling, then gap (yes first), then method, as :func:`arc_editor.bench.ipd.conditions`."""
    return (
        ("biased", "uniform").index(row["sampling"]),
        0 if row["narrow_gap"] in (None, True) else 1,
        METHODS.index(row["method"]),
    )


def merge(
    previous: dict[str, Any], fresh: dict[str, Any], *, conditions: list[str]
) -> dict[str, Any]:
    """``previous``'s results with ``fresh``'s rows, trials and ratios put in their place."""
    mine = {_key(row) for row in fresh["rows"]}

    def kept(items: list[dict[str, Any]]) -> list[dict[str, Any]]:
        return [item for item in items if _key(item) not in mine]

    earlier = [  # rows saved before rows had labels get theirs
        {
            "label": ipd.IpdCondition(row["sampling"], row["method"], row["narrow_gap"]).label,
            "thesis_method": ipd.THESIS_METHOD.get(row["method"], row["method"]),
            **row,
        }
        for row in kept(previous["rows"])
    ]
    rows = sorted(earlier + fresh["rows"], key=_table_order)
    ratios = sorted(kept(previous["relative_to_co"]) + fresh["relative_to_co"], key=_table_order)
    note = {
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
        "command": fresh["command"],
        "conditions": conditions,
        "rows": [row["label"] for row in fresh["rows"]],
        "run_seconds": fresh["run_seconds"],
        "note": "only these rows (and their trials) were re-measured then; the other rows, "
        "their trials and their ratios to CO are from the run of `command` above, and a "
        "re-measured row's ratio to CO is null unless CO was re-measured with it",
    }
    return {
        **previous,
        "rows": rows,
        "relative_to_co": ratios,
        "trials": kept(previous["trials"]) + fresh["trials"],
        "remeasured": [*previous.get("remeasured", []), note],
    }


def run(domain: int, trials: int, conditions: list[str] | None = None) -> None:
    start = time.perf_counter()
    if domain == 2:
        cases = ipd.domain2_cases(data_dir() / "cairo_2d_sim")
    else:
        cases = ipd.domain3_cases(data_dir() / "cairo_lfd" / "ipd_pouring", robot=Sawyer())
    records = ipd.run_trials(
        domain, cases, trials=trials, only=conditions, keep_paths=domain == 2 and not conditions
    )
    rows = ipd.summarise(domain, records)
    seconds = time.perf_counter() - start
    participants = sorted({c.participant for c in cases})
    print(f"\nDomain {domain}: {trials} trials × {len(participants)} participants, {seconds:.0f} s")
    print(ipd_report.format_report(domain, rows, trials, participants))
    ratios = ipd_report.relative_to_co(rows)
    print(ipd_report.format_relative_to_co(ratios))
    if domain == 2 and not conditions:
        picture = plot_domain2_plans(cases[0], records, RESULTS_DIR / "ipd_domain2_paths.png")
        print(f"  wrote {picture}")
    command = f"python benchmarks/ipd_tables.py --domain {domain} --trials{domain} {trials}"
    command += "".join(f" --condition '{word}'" for word in conditions or [])
    payload = {
        "command": command,
        "trials_per_condition_and_participant": trials,
        "participants": participants,
        "run_seconds": seconds,
        "rows": rows,
        "relative_to_co": ratios,
        "trials": [ipd.trial_json(t) for t in records],
    }
    existing = RESULTS_DIR / f"ipd_domain{domain}.json"
    if conditions and existing.is_file():
        previous = json.loads(existing.read_text(encoding="utf-8"))
        if previous.get("trials_per_condition_and_participant") != trials:
            raise SystemExit(
                f"{existing} has {previous.get('trials_per_condition_and_participant')} trials "
                f"per condition, not {trials}: re-measure with the same --trials{domain}"
            )
        payload = merge(previous, payload, conditions=conditions)  # keeps the full run's date
    save(f"ipd_domain{domain}", payload)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--domain", type=int, choices=(2, 3), action="append")
    parser.add_argument("--trials2", type=int, default=10)
    parser.add_argument("--trials3", type=int, default=5)
    parser.add_argument(
        "--condition",
        action="append",
        metavar="WORDS",
        help="run only these conditions (as `bench ipd --condition`) and merge their rows into "
        "the saved results",
    )
    args = parser.parse_args()
    for domain in args.domain or (2, 3):
        run(domain, args.trials2 if domain == 2 else args.trials3, args.condition)


if __name__ == "__main__":
    main()
