"""Wall time of a small benchmark sweep with 1 and with 2 local workers, ratio in the same run.

    python benchmarks/sweep_scaling.py [--ipd-trials 10] [--repair-trials 10] [--repeats 2]

Runs ``arc-editor bench ipd --domain 2 --trials N`` (3 participants × 6 conditions) and
``arc-editor bench repair --trials N`` (6 conditions, one model each) as fresh processes, as a
user would (worker start-up included), with ``--workers 1`` and ``--workers 2`` alternately
(1, 2, 2, 1, …, so a drifting machine load biases neither), and reports the median wall time of
each and the speed-up. It also checks that both give the same rows, timing columns aside.
Saves ``results/sweep_scaling.json``. On a machine shared with other work the speed-up says
more about the load than about the sweep: re-run it on a quiet one.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from _common import save

TIMING = {"planning_time_s", "build_s"}


def _rows(path: Path) -> list[dict[str, Any]]:
    lines = path.read_text().splitlines()[1:]
    return sorted(
        ({k: v for k, v in json.loads(line).items() if k not in TIMING} for line in lines),
        key=lambda row: json.dumps(row, sort_keys=True),
    )


def _run(command: list[str], workers: int, results: Path) -> float:
    args = [sys.executable, "-m", "arc_editor.cli", *command, "--workers", str(workers)]
    args += ["--results", str(results), "--overwrite", "--json"]
    start = time.perf_counter()
    subprocess.run(args, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - start


def measure(name: str, command: list[str], repeats: int, scratch: Path) -> dict[str, Any]:
    times: dict[int, list[float]] = {1: [], 2: []}
    rows: dict[int, list[dict[str, Any]]] = {}
    for repeat in range(repeats):
        for workers in (1, 2) if repeat % 2 == 0 else (2, 1):
            results = scratch / f"{name}_{workers}.jsonl"
            times[workers].append(_run(command, workers, results))
            rows[workers] = _rows(results)
            print(f"{name}: {workers} worker(s) {times[workers][-1]:.1f} s", flush=True)
    one, two = statistics.median(times[1]), statistics.median(times[2])
    return {
        "command": "arc-editor " + " ".join(command),
        "trials": len(rows[1]),
        "seconds_1_worker": times[1],
        "seconds_2_workers": times[2],
        "median_1_worker_s": one,
        "median_2_workers_s": two,
        "speedup": one / two,
        "same_rows": rows[1] == rows[2],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--ipd-trials", type=int, default=10)
    parser.add_argument("--repair-trials", type=int, default=10)
    parser.add_argument("--repeats", type=int, default=2)
    args = parser.parse_args()
    sweeps = {
        "ipd_domain2": ["bench", "ipd", "--domain", "2", "--trials", str(args.ipd_trials)],
        "repair": ["bench", "repair", "--trials", str(args.repair_trials)],
    }
    results = {}
    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory() as scratch:
        for name, command in sweeps.items():
            results[name] = measure(name, command, args.repeats, Path(scratch))
            r = results[name]
            print(
                f"{name}: {r['trials']} trials, median {r['median_1_worker_s']:.1f} s with 1 "
                f"worker, {r['median_2_workers_s']:.1f} s with 2: ×{r['speedup']:.2f}; "
                f"same rows: {r['same_rows']}"
            )
    payload = {
        "repeats": args.repeats,
        "load_average_before_after": [load_before, os.getloadavg()],
        "sweeps": results,
    }
    print(f"saved {save('sweep_scaling', payload)}")


if __name__ == "__main__":
    main()
