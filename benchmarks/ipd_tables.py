"""Thesis Tables 4.2 (Domain II, 2D agent) and 4.3 (Domain III, Sawyer pouring) on the real data.

    python benchmarks/ipd_tables.py [--trials2 10] [--trials3 5] [--domain 2|3]

Every condition (sampling × narrow-gap object × KF/CO/OO) on every participant directory of
the shared data, seeded trials 0…N-1. Prints the tables beside the thesis's figures and, as a
baseline measured in the same run, each method's median planning time and success relative
to constraint-only optimisation (CO). Saves ``results/ipd_domain2.json`` / ``ipd_domain3.json``
(rows and every trial).
"""

from __future__ import annotations

import argparse
import time

from _common import RESULTS_DIR, save

from arc_editor.bench import ipd, ipd_report
from arc_editor.bench.plots import plot_domain2_plans
from arc_editor.paths import data_dir
from arc_editor.robot import Sawyer


def run(domain: int, trials: int) -> None:
    start = time.perf_counter()
    if domain == 2:
        cases = ipd.domain2_cases(data_dir() / "cairo_2d_sim")
    else:
        cases = ipd.domain3_cases(data_dir() / "cairo_lfd" / "ipd_pouring", robot=Sawyer())
    records = ipd.run_trials(domain, cases, trials=trials, keep_paths=domain == 2)
    rows = ipd.summarise(domain, records)
    seconds = time.perf_counter() - start
    participants = sorted({c.participant for c in cases})
    print(f"\nDomain {domain}: {trials} trials × {len(participants)} participants, {seconds:.0f} s")
    print(ipd_report.format_report(domain, rows, trials, participants))
    ratios = ipd_report.relative_to_co(rows)
    print(ipd_report.format_relative_to_co(ratios))
    if domain == 2:
        picture = plot_domain2_plans(cases[0], records, RESULTS_DIR / "ipd_domain2_paths.png")
        print(f"  wrote {picture}")
    save(
        f"ipd_domain{domain}",
        {
            "command": f"python benchmarks/ipd_tables.py --domain {domain} "
            f"--trials{domain} {trials}",
            "trials_per_condition_and_participant": trials,
            "participants": participants,
            "run_seconds": seconds,
            "rows": rows,
            "relative_to_co": ratios,
            "trials": [ipd.trial_json(t) for t in records],
        },
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--domain", type=int, choices=(2, 3), action="append")
    parser.add_argument("--trials2", type=int, default=10)
    parser.add_argument("--trials3", type=int, default=5)
    args = parser.parse_args()
    for domain in args.domain or (2, 3):
        run(domain, args.trials2 if domain == 2 else args.trials3)


if __name__ == "__main__":
    main()
