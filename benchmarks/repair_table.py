"""Thesis Table 2.2 (skill repair, pouring) on the real data, with the config as recorded and
with the upright constraint edited to the threshold the recording actually used (20°).

    python benchmarks/repair_table.py [--trials 10] [--data DIR]

The config's 5° upright is contradicted by its own labels (599 of 652 labelled frames of the
constrained demo violate it), so with it the repair's boundary keyframe is infeasible; the edit
is what a user does in the editor. Both runs are saved.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

from _common import save

from arc_editor.constraints import ConstraintSet
from arc_editor.lfd.repair_bench import THESIS_POURING, load_repair_data, run_repair_benchmark
from arc_editor.paths import CONSTRAINTS_DIR, data_dir


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--trials", type=int, default=10)
    parser.add_argument("--data", default=str(data_dir() / "cairo_lfd" / "cup_pour_repair"))
    args = parser.parse_args()
    recorded = load_repair_data(args.data)
    edited = replace(
        recorded, constraints=ConstraintSet.load(CONSTRAINTS_DIR / "cup_pour_upright20.json")
    )
    results = {}
    for label, data in (
        ("config as recorded (upright 5°)", recorded),
        ("upright edited to 20°", edited),
    ):
        start = time.perf_counter()
        _, rows = run_repair_benchmark(data, trials=args.trials)
        seconds = time.perf_counter() - start
        print(f"{label}: {seconds:.1f} s")
        print(f"  {'condition':14} {'ours':>6} {'thesis':>7}")
        for row in rows:
            print(
                f"  {row.name:14} {100 * row.success_rate:5.0f}% "
                f"{THESIS_POURING.get(row.name, '-'):>6}%"
            )
        results[label] = {
            "seconds": seconds,
            "conditions": [
                {
                    "name": r.name,
                    "demos": r.demos,
                    "success_percent": 100 * r.success_rate,
                    "thesis_percent": THESIS_POURING.get(r.name),
                    "reasons": sorted(
                        {t["reason"].split(":")[0] for t in r.trials if not t["success"]}
                    ),
                }
                for r in rows
            ],
        }
    print(f"saved {save('repair_table', {'trials': args.trials, 'runs': results})}")


if __name__ == "__main__":
    main()
