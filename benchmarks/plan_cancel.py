"""Cancel latency of a running plan: ``CancelToken.cancel()`` → the planner thread has returned.

IPD-Relaxation (OO) on the default scene's built-in pouring skill, segments planned by CBiRRT
(biased sampling) or OMPL RRTConnect (uniform). Each run first plans uncancelled (the baseline:
how long the thread would have kept a core busy, and how many work calls — projection terms,
constraint tests, collision checks — the whole plan makes); then the same seed is planned in a
background thread and, when its work-call count reaches a fraction of the baseline's (spread
over the runs from 5 % to 95 %, so cancels land in intersection points and in segments), the
main thread cancels it and waits for the thread to end. Goal: under 0.2 s.

    python benchmarks/plan_cancel.py [--runs 10] [--planner cbirrt|ompl ...]
"""

from __future__ import annotations

import argparse
import sys
import threading
import time
from pathlib import Path
from typing import Any

from _common import save, summary

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from planning_fixtures import CountingSpace

from arc_editor.errors import PlanningCancelled
from arc_editor.planning.cancel import CancelToken
from arc_editor.planning.ipd import IpdSettings, plan_ipd
from arc_editor.planning.skill_problem import skill_problem
from arc_editor.planning.space import PlanningProblem
from arc_editor.robot import Sawyer
from arc_editor.workspace import open_skill_editor, open_workspace

SETTINGS = {
    "cbirrt": IpdSettings(method="oo", sampling="biased", planner="cbirrt"),
    "ompl": IpdSettings(method="oo", sampling="uniform", planner="ompl"),
}


def one_run(problem: PlanningProblem, settings: IpdSettings, seed: int, fraction: float) -> dict:
    """Baseline plan, then the same plan cancelled at ``fraction`` of its work calls."""
    counting = CountingSpace(problem.space)
    began = time.perf_counter()
    baseline = plan_ipd(problem._replace(space=counting), settings, seed=seed)
    baseline_s, baseline_calls = time.perf_counter() - began, counting.calls
    at = max(1, int(fraction * baseline_calls))
    token, reached = CancelToken(), threading.Event()
    counting = CountingSpace(problem.space, at, reached.set)
    outcome: dict[str, str] = {}

    def work() -> None:
        try:
            result = plan_ipd(problem._replace(space=counting), settings, seed=seed, cancel=token)
            outcome["ended"] = f"finished first (success {result.success})"
        except PlanningCancelled:
            outcome["ended"] = "cancelled"
        finally:
            reached.set()

    thread = threading.Thread(target=work, name="plan", daemon=True)
    started = time.perf_counter()
    thread.start()
    reached.wait()
    calls_at_cancel = counting.calls  # the plan ran on while this thread waited for the GIL
    cancelled_at = time.perf_counter()
    token.cancel("benchmark")
    thread.join()
    latency = time.perf_counter() - cancelled_at
    return {
        "seed": seed,
        "fraction": round(fraction, 3),
        "baseline_s": baseline_s,
        "baseline_success": baseline.success,
        "baseline_reason": baseline.reason,
        "baseline_calls": baseline_calls,
        "cancel_at_call": at,
        "cancel_after_s": cancelled_at - started,
        "latency_s": latency,
        "calls_before_cancel_ran": calls_at_cancel - at,
        "calls_after_cancel": counting.calls - calls_at_cancel,
        "ended": outcome.get("ended", "?"),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--runs", type=int, default=10)
    parser.add_argument(
        "--planner", nargs="+", choices=sorted(SETTINGS), default=["cbirrt", "ompl"]
    )
    args = parser.parse_args()
    robot = Sawyer()
    workspace = open_workspace(robot=robot)
    editor = open_skill_editor(workspace)
    if editor is None:
        raise SystemExit("the default scene has no built-in skill")
    problem = skill_problem(editor.model, robot, workspace.scene, name="built-in pouring")
    payload: dict[str, Any] = {"skill": "built-in pouring", "runs": args.runs, "planners": {}}
    for planner in args.planner:
        runs = [
            one_run(problem, SETTINGS[planner], seed, (seed + 0.5) / args.runs * 0.9 + 0.05)
            for seed in range(args.runs)
        ]
        cancelled = [r for r in runs if r["ended"] == "cancelled"]
        latency = summary([r["latency_s"] for r in cancelled]) if cancelled else {}
        baseline = summary([r["baseline_s"] for r in runs])
        payload["planners"][planner] = {
            "settings": SETTINGS[planner]._asdict(),
            "cancel_latency_s": latency,
            "uncancelled_plan_s": baseline,
            "max_calls_after_cancel": max((r["calls_after_cancel"] for r in cancelled), default=0),
            "cancelled_runs": len(cancelled),
            "trials": runs,
        }
        print(
            f"{planner}: cancel → thread returned, median {1e3 * latency.get('median', 0):.1f} ms, "
            f"max {1e3 * max((r['latency_s'] for r in cancelled), default=0):.1f} ms "
            f"over {len(cancelled)}/{len(runs)} cancelled runs (work calls after cancel ≤ "
            f"{payload['planners'][planner]['max_calls_after_cancel']}); uncancelled plan "
            f"median {baseline['median']:.2f} s"
        )
    print(f"saved {save('plan_cancel', payload)}")


if __name__ == "__main__":
    main()
