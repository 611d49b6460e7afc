"""Which of our CC-LfD choices costs Table 2.2's +k good rows: one change at a time.

    python benchmarks/repair_settings.py [--trials 20] [--data DIR] [--only NAME ...]

An independent implementation reached 62–83 % on the +k good rows of the cup-pour repair with
the settings of :data:`FAITHFUL`; ours, 0–20 %. Each setting below is run on the same data,
oracle and seeds. ``ours + X`` changes one of our choices to the faithful one; ``faithful − X``
puts one of ours back into the all-faithful setting. A *fresh model per trial* builds the skill
again with each trial's seed (as the independent implementation did) instead of learning it once
with seed 0 and reconstructing it ``trials`` times. The Constrained row (poor + the annotated
demonstration, upright edited to 20°) shows that a setting keeps one-shot repair.
"""

from __future__ import annotations

import argparse
import time
from collections import Counter
from dataclasses import replace
from typing import Any

from _common import save

from arc_editor.bench import repair
from arc_editor.bench.oracle import oracle_from_good_demos
from arc_editor.constraints import ConstraintSet
from arc_editor.lfd.parameters import LearningParameters
from arc_editor.paths import CONSTRAINTS_DIR, data_dir
from arc_editor.robot import Sawyer

CHANGES: dict[str, dict[str, Any]] = {
    "one DTW pass": {"dtw_passes": 1},
    "20 keyframes, ±5 windows": {"keyframe_count": 20, "window": 11},
    "relearn every keyframe from 50": {"relearn_samples": 50, "relearn_unconstrained": True},
    "keep repeated frames": {"drop_repeats": False},
    "fresh model per trial": {"fresh_model": True},
    "most likely of 50 valid samples": {"reconstruction_max_draws": 1000},
}
"""Each of our choices that differs from the independent implementation, as the change to it."""

VARIANTS: dict[str, dict[str, Any]] = {
    "faithful, repeats dropped": {"drop_repeats": True},
    "faithful, repeats dropped, relearn from 500": {"drop_repeats": True, "relearn_samples": 500},
}
"""Changes to the faithful setting that keep Constrained at 100 % (measured with 100 trials)."""

OURS: dict[str, Any] = {"fresh_model": False}
FAITHFUL: dict[str, Any] = {key: v for change in CHANGES.values() for key, v in change.items()}


def settings() -> dict[str, dict[str, Any]]:
    result = {"ours": dict(OURS)}
    result |= {f"ours + {name}": {**OURS, **change} for name, change in CHANGES.items()}
    result["faithful"] = dict(FAITHFUL)
    for name, change in CHANGES.items():
        back = {key: getattr(LearningParameters(), key, False) for key in change}
        result[f"faithful − {name}"] = {**FAITHFUL, **back}
    result |= {name: {**FAITHFUL, **change} for name, change in VARIANTS.items()}
    return result


def run_setting(
    data: repair.RepairData, setting: dict[str, Any], trials: int, robot: Sawyer, oracle: Any
) -> list[dict[str, Any]]:
    """Every condition but Baseline under one setting: success, active keyframes, failures."""
    fresh = setting.get("fresh_model", False)
    params = LearningParameters(**{k: v for k, v in setting.items() if k != "fresh_model"})
    rows = []
    for name, demos in repair.conditions(data):
        if name == "Baseline":
            continue
        model = None
        outcomes, keyframes = [], []
        for seed in range(trials):
            if model is None or fresh:
                model, _ = repair.build_condition(
                    demos, data.constraints, robot=robot, params=params, seed=seed if fresh else 0
                )
            keyframes.append(len(model.active_keyframes))
            outcomes.append(repair.judge_trial(model, oracle, robot=robot, seed=seed))
        failures = Counter(t["reason"].split(":")[0] for t in outcomes if not t["success"])
        rows.append(
            {
                "condition": name,
                "success_percent": 100.0 * sum(t["success"] for t in outcomes) / trials,
                "active_keyframes": sorted(set(keyframes)),
                "failures": dict(failures),
            }
        )
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--trials", type=int, default=20)
    parser.add_argument("--data", default=str(data_dir() / "cairo_lfd" / "cup_pour_repair"))
    parser.add_argument("--only", action="append", help="run only this setting (repeat)")
    parser.add_argument("--name", default="repair_settings", help="results file name")
    args = parser.parse_args()
    data = repair.load_repair_data(args.data)
    data = replace(
        data, constraints=ConstraintSet.load(CONSTRAINTS_DIR / "cup_pour_upright20.json")
    )
    robot = Sawyer()
    oracle = oracle_from_good_demos(data.good)
    results = {}
    for label, setting in settings().items():
        if args.only and label not in args.only:
            continue
        start = time.perf_counter()
        rows = run_setting(data, setting, args.trials, robot, oracle)
        seconds = time.perf_counter() - start
        cells = "  ".join(f"{r['condition']} {r['success_percent']:3.0f}%" for r in rows)
        print(f"{label:40} {cells}  ({seconds:.0f} s)", flush=True)
        results[label] = {"setting": setting, "seconds": seconds, "conditions": rows}
    print(f"saved {save(args.name, {'trials': args.trials, 'runs': results})}")


if __name__ == "__main__":
    main()
