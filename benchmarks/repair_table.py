"""Thesis Table 2.2 (skill repair, pouring) on the real data: the thesis preset (``bench
repair``'s default: the independent implementation's settings, a model learnt per trial) with
the config as recorded and with the upright constraint edited to the threshold the recording
actually used (20°), and our editor's settings with the edit.

    python benchmarks/repair_table.py [--trials 100] [--data DIR]

The config's 5° upright is contradicted by its own labels (599 of 652 labelled frames of the
constrained demo violate it), so with it the repair's boundary keyframe is infeasible; the edit
is what a user does in the editor (or ``--fit-constraints``). Every run is saved.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

from _common import save

from arc_editor.bench import repair
from arc_editor.constraints import ConstraintSet
from arc_editor.lfd.parameters import THESIS_REPAIR_PARAMETERS, LearningParameters
from arc_editor.paths import CONSTRAINTS_DIR, data_dir


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--trials", type=int, default=100)
    parser.add_argument("--data", default=str(data_dir() / "cairo_lfd" / "cup_pour_repair"))
    args = parser.parse_args()
    recorded = repair.load_repair_data(args.data)
    edited = replace(
        recorded, constraints=ConstraintSet.load(CONSTRAINTS_DIR / "cup_pour_upright20.json")
    )
    runs = (
        (
            "thesis preset, config as recorded (upright 5°)",
            recorded,
            THESIS_REPAIR_PARAMETERS,
            True,
        ),
        ("thesis preset, upright edited to 20°", edited, THESIS_REPAIR_PARAMETERS, True),
        (
            "ours, upright edited to 20° (one model per condition)",
            edited,
            LearningParameters(),
            False,
        ),
    )
    results = {}
    for label, data, params, per_trial in runs:
        start = time.perf_counter()
        _, conditions = repair.run_benchmark(
            data, trials=args.trials, params=params, model_per_trial=per_trial
        )
        seconds = time.perf_counter() - start
        rows = repair.condition_rows(conditions)
        print(f"{label}: {seconds:.1f} s")
        print(repair.format_repair_table(rows), flush=True)
        results[label] = {
            "seconds": seconds,
            "learning_parameters": params.to_json(),
            "model_per_trial": per_trial,
            "conditions": rows,
        }
    print(f"saved {save('repair_table', {'trials': args.trials, 'runs': results})}")


if __name__ == "__main__":
    main()
