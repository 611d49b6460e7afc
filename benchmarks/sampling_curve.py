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

from arc_editor.lfd.keyframe_model import held_out_log_likelihood
from arc_editor.planning import sampling_bench as bench
from arc_editor.robot import Sawyer

BANDWIDTHS = (0.02, 0.05, 0.1, 0.15, 0.3)
"""Bandwidths (rad) of the fairness check and the sensitivity runs."""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--count", type=int, default=bench.THESIS_COUNT)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--bandwidth", type=float, default=bench.DEFAULT_BANDWIDTH)
    args = parser.parse_args()
    start = time.perf_counter()
    robot = Sawyer()
    conditions = [bench.upright_condition(), bench.glue_condition(robot)]
    results = []
    for condition in conditions:
        began = time.perf_counter()
        results.append(
            bench.run_condition(
                robot,
                condition,
                count=args.count,
                repeats=args.repeats,
                bandwidth=args.bandwidth,
                seed=args.seed,
            )
        )
        print(f"{condition.name}: {time.perf_counter() - began:.0f} s")
    print(bench.format_table(results, args.repeats))
    fairness = {
        c.name: {f"{b:g}": held_out_log_likelihood(c.groups, b) for b in BANDWIDTHS}
        for c in conditions
    }
    sensitivity = {}
    for condition in conditions:
        row = {}
        for bandwidth in BANDWIDTHS:
            run = bench.run_condition(
                robot,
                condition,
                count=args.count,
                repeats=1,
                fractions=(1.0,),
                bandwidth=bandwidth,
                seed=args.seed,
            ).fractions[0]
            row[f"{bandwidth:g}"] = {
                "seconds": run.mean_s,
                "projection_iterations": run.iterations[0],
                "attempts": run.attempts[0],
            }
        sensitivity[condition.name] = row
    for name in fairness:
        print(
            f"{name}: held-out log-likelihood / fully biased time by bandwidth: "
            + ", ".join(
                f"{b}: {fairness[name][b]:.2f} / {sensitivity[name][b]['seconds']:.2f} s"
                for b in fairness[name]
            )
        )
    plot = bench.plot_curve(results, RESULTS_DIR / "sampling_curve.png")
    total = time.perf_counter() - start
    print(f"total {total:.0f} s; plot {plot}")
    payload = {
        "count": args.count,
        "repeats": args.repeats,
        "seed": args.seed,
        "total_seconds": total,
        "conditions": [bench.result_to_json(r) for r in results],
        "bandwidth_held_out_log_likelihood": fairness,
        "bandwidth_fully_biased_one_run": sensitivity,
        "plot": plot.name,
    }
    print(f"saved {save('sampling_curve', payload)}")


if __name__ == "__main__":
    main()
