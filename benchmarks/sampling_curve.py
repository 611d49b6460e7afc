"""Thesis Domain I (Fig. 4.12): time to 1000 constraint-satisfying configurations against the
fraction of seeds drawn from a demonstration KDE, for the upright cone (real ipd_pouring
demonstrations, or the built-in ones without the data) and the glue constraints.

    python benchmarks/sampling_curve.py [--count 1000] [--repeats 3] [--seed 0]

Also records why the KDE bandwidth is fair (held-out log-likelihood per bandwidth) and how the
fully biased time depends on it (one run per bandwidth). Saves
``benchmarks/results/sampling_curve.json`` and ``sampling_curve.png``.
"""

from __future__ import annotations

import argparse
import time

from _common import RESULTS_DIR, save

from arc_editor.bench import sampling
from arc_editor.bench.plots import plot_sampling_curve
from arc_editor.bench.thesis import FIG_4_12_COUNT
from arc_editor.robot import Sawyer


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--count", type=int, default=FIG_4_12_COUNT)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--bandwidth", type=float, default=sampling.DEFAULT_BANDWIDTH)
    args = parser.parse_args()
    start = time.perf_counter()
    robot = Sawyer()
    conditions = [sampling.upright_condition(), sampling.glue_condition(robot)]
    results = []
    for condition in conditions:
        began = time.perf_counter()
        results.append(
            sampling.run_condition(
                robot,
                condition,
                count=args.count,
                repeats=args.repeats,
                bandwidth=args.bandwidth,
                seed=args.seed,
            )
        )
        print(f"{condition.name}: {time.perf_counter() - began:.0f} s")
    print(sampling.format_sampling_table(results, args.repeats))
    fairness = sampling.bandwidth_fairness(conditions)
    sensitivity = sampling.bandwidth_sensitivity(
        robot, conditions, count=args.count, seed=args.seed
    )
    for name in fairness:
        print(
            f"{name}: held-out log-likelihood / fully biased time by bandwidth: "
            + ", ".join(
                f"{b}: {fairness[name][b]:.2f} / {sensitivity[name][b]['seconds']:.2f} s"
                for b in fairness[name]
            )
        )
    plot = plot_sampling_curve(results, RESULTS_DIR / "sampling_curve.png")
    total = time.perf_counter() - start
    print(f"total {total:.0f} s; plot {plot}")
    payload = {
        "count": args.count,
        "repeats": args.repeats,
        "seed": args.seed,
        "total_seconds": total,
        "conditions": [sampling.result_to_json(r) for r in results],
        "bandwidth_held_out_log_likelihood": fairness,
        "bandwidth_fully_biased_one_run": sensitivity,
        "plot": plot.name,
    }
    print(f"saved {save('sampling_curve', payload)}")


if __name__ == "__main__":
    main()
