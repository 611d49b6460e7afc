"""How CC-LfD build time grows with demonstrations and frames, and IPD planning time with
constraint transitions (issue #15, "Cost growth").

* **Demos**: the real cup-pour repair demos, the 3 poor then the 28 good in file order
  (``load_repair_data``), the first n = 1, 2, 4, 8, 16, 31, built under the repair config with
  both learning presets: ours (``LearningParameters()``: up to 10 DTW passes, a keyframe every
  20 aligned steps) and the thesis preset (``THESIS_REPAIR_PARAMETERS``: one DTW pass, 20
  keyframes). Stages from the skill's ``timings``: ``align_s`` (DTW), ``relearn_s`` (segmentation,
  KDEs, constrained relearning), ``cull_s``.
* **Frames**: the 3 poor + 1 constrained demos (as ``lfd_build.py``), each subsampled uniformly
  to a fraction of its frames (first and last kept, so the whole task and its constraint
  annotations remain; trimming would cut the task short instead).
* **Transitions**: IPD-Relaxation (OO, biased sampling, the thesis's Domain III settings) on
  each participant's pouring model (no narrow gap), truncated after its k-th constraint
  transition keyframe, k = 1…6 (all of them): the honest growth of one real problem, not a
  synthetic one. Seeds 0…s-1 per participant; the median is over participants × seeds and
  failed plans count with their time (``success`` says how many succeeded).

Every curve gets a power-law fit ``t ≈ a·x^b`` (least squares on log-log) and a sentence on its
exponent. A build slower than ``--slow`` seconds is repeated only once (the JSON says how many
repeats each point had). The machine's load (``/proc/loadavg``) before and after is saved.

    python benchmarks/cost_growth.py [--repeats 3] [--plan-seeds 3] [--slow 60]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
from _common import RESULTS_DIR, save

from arc_editor.bench import ipd
from arc_editor.bench.repair import load_repair_data
from arc_editor.constraints import ConstraintSet
from arc_editor.demos.model import Demonstration
from arc_editor.lfd import build_skill
from arc_editor.lfd.parameters import THESIS_REPAIR_PARAMETERS, LearningParameters
from arc_editor.paths import data_dir
from arc_editor.planning.ipd import IpdSettings, plan_ipd, transition_keyframes
from arc_editor.planning.space import PlanningProblem
from arc_editor.robot import Sawyer

DEMO_COUNTS = (1, 2, 4, 8, 16, 31)
FRACTIONS = (0.125, 0.25, 0.5, 1.0)
STAGES = ("align_s", "relearn_s", "cull_s", "build_s")
PRESETS = {"ours": LearningParameters(), "thesis": THESIS_REPAIR_PARAMETERS}


def load_average() -> list[float]:
    return [float(v) for v in Path("/proc/loadavg").read_text().split()[:3]]


def subsample(demo: Demonstration, fraction: float) -> Demonstration:
    """``demo`` with ``fraction`` of its frames, evenly spaced, first and last kept."""
    count = max(2, round(fraction * demo.n_frames))
    rows = np.unique(np.round(np.linspace(0, demo.n_frames - 1, count)).astype(int))
    return replace(
        demo,
        times=demo.times[rows],
        q=demo.q[rows],
        positions=demo.positions[rows],
        quaternions_wxyz=demo.quaternions_wxyz[rows],
        gripper=demo.gripper[rows],
        applied=[demo.applied[i] for i in rows],
        triggered=[demo.triggered[i] for i in rows],
        metadata={**demo.metadata, "name": f"{demo.name}@{fraction:g}"},
    )


def timed_builds(
    demos: Sequence[Demonstration],
    constraints: ConstraintSet,
    robot: Sawyer,
    params: LearningParameters,
    repeats: int,
    slow: float,
) -> dict[str, Any]:
    """Median of each stage over the builds (one only when the first is slower than ``slow``)."""
    runs = []
    for _ in range(repeats):
        skill = build_skill(demos, constraints, robot=robot, params=params, seed=0)
        runs.append(skill.timings)
        if skill.timings["build_s"] > slow:
            break
    point: dict[str, Any] = {s: statistics.median(r[s] for r in runs) for s in STAGES}
    point.update(
        repeats=len(runs),
        keyframes=len(skill.keyframes),
        frames=sum(d.n_frames for d in demos),
        aligned_steps=skill.alignment.length,
    )
    return point


def fit_power_law(xs: Sequence[float], ys: Sequence[float]) -> dict[str, float]:
    """``y ≈ a·x^b`` by least squares on ``log y = log a + b log x``; ``r2`` of that fit."""
    lx, ly = np.log(np.asarray(xs, dtype=float)), np.log(np.asarray(ys, dtype=float))
    b, log_a = np.polyfit(lx, ly, 1)
    residual = ly - (log_a + b * lx)
    total = float(np.sum((ly - ly.mean()) ** 2))
    r2 = 1.0 - float(np.sum(residual**2)) / total if total > 0 else 1.0
    return {"exponent": float(b), "prefactor": float(np.exp(log_a)), "r2": r2}


def dominant(points: Sequence[dict[str, Any]]) -> str:
    """The stage with the largest share of the largest point's build."""
    last = points[-1]
    stage = max(("align_s", "relearn_s", "cull_s"), key=lambda s: last[s])
    names = {"align_s": "DTW alignment", "relearn_s": "relearning", "cull_s": "culling"}
    return f"{names[stage]} ({last[stage] / last['build_s']:.0%} at the largest point)"


def truncated(problem: PlanningProblem, transitions: int) -> PlanningProblem:
    """``problem`` ending at its ``transitions``-th constraint transition keyframe."""
    end = transition_keyframes(problem)[transitions - 1]
    keep = problem.keyframes[: problem.keyframes.index(end) + 1]
    return problem._replace(keyframes=keep, name=f"{problem.name} ×{transitions}")


def planning_growth(robot: Sawyer, seeds: int, log: Callable[[str], None]) -> dict[str, Any]:
    cases = [
        c
        for c in ipd.domain3_cases(data_dir() / "cairo_lfd" / "ipd_pouring", robot=robot)
        if not c.narrow_gap
    ]
    most = min(len(transition_keyframes(c.problem)) for c in cases)
    points = []
    for k in range(1, most + 1):
        times, successes = [], 0
        for case in cases:
            problem = truncated(case.problem, k)
            for seed in range(seeds):
                result = plan_ipd(problem, IpdSettings(), seed=seed)
                times.append(result.planning_time_s)
                successes += bool(result.success)
        points.append(
            {
                "transitions": k,
                "plan_s": statistics.median(times),
                "success": successes,
                "plans": len(times),
                "samples_s": times,
            }
        )
        log(f"  {k} transitions: median {points[-1]['plan_s']:.2f} s, {successes}/{len(times)} ok")
    return {"participants": [c.problem.name for c in cases], "seeds": seeds, "points": points}


def plot(result: dict[str, Any], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5))
    for preset, style in (("ours", "-"), ("thesis", "--")):
        for axis, key, x in ((axes[0], "demos", "demos"), (axes[1], "frames", "frames")):
            points = result[key][preset]["points"]
            xs = [p[x] for p in points]
            for stage, color in zip(STAGES, ("C0", "C1", "C2", "k"), strict=True):
                axis.loglog(
                    xs,
                    [max(p[stage], 1e-4) for p in points],
                    style,
                    color=color,
                    marker="o",
                    label=f"{preset} {stage[:-2]}",
                )
    axes[0].set(xlabel="demonstrations", ylabel="seconds", title="CC-LfD build vs demos")
    axes[1].set(
        xlabel="total frames of the 4 demos (each subsampled)",
        ylabel="seconds",
        title="CC-LfD build vs frames (4 demos)",
    )
    plan = result["transitions"]["points"]
    axes[2].loglog([p["transitions"] for p in plan], [p["plan_s"] for p in plan], "o-k")
    axes[2].set(
        xlabel="constraint transitions",
        ylabel="seconds (median)",
        title="IPD-Relaxation plan vs transitions",
    )
    axes[2].set_xticks([p["transitions"] for p in plan], [str(p["transitions"]) for p in plan])
    for axis in axes:
        axis.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _fit(points: Sequence[dict[str, Any]], x: str, y: str, least: float = 0.0) -> dict[str, Any]:
    """Power-law fit of ``y`` against ``x`` over the points with ``x ≥ least``."""
    chosen = [p for p in points if p[x] >= least and p[y] > 0]
    return {**fit_power_law([p[x] for p in chosen], [p[y] for p in chosen]), "from": least}


def analyse(result: dict[str, Any]) -> list[str]:
    """Add the power-law fits to ``result``; the sentences saying what they mean.

    Over all points, and (for demos) over n ≥ 8, where the fixed per-build cost no longer
    hides the growth; stage fits start at n = 2 (one demo needs no DTW)."""
    sentences = []
    for preset, curve in result["demos"].items():
        points = curve["points"]
        curve["fit"] = _fit(points, "demos", "build_s")
        curve["fit_large"] = _fit(points, "demos", "build_s", 8)
        curve["stage_fits"] = {s: _fit(points, "demos", s, 2) for s in STAGES[:-1]}
        sentences.append(
            f"{preset} preset: build time grows as n^{curve['fit']['exponent']:.2f} with the "
            f"number of demos n = 1…{points[-1]['demos']} (r² {curve['fit']['r2']:.2f}; "
            f"n^{curve['fit_large']['exponent']:.2f} from n = 8), dominated by "
            f"{dominant(points)}; DTW alone grows as "
            f"n^{curve['stage_fits']['align_s']['exponent']:.2f}"
        )
    for preset, curve in result["frames"].items():
        points = curve["points"]
        curve["fit"] = _fit(points, "frames", "build_s")
        curve["stage_fits"] = {s: _fit(points, "frames", s) for s in STAGES[:-1]}
        sentences.append(
            f"{preset} preset: the build of 4 demos grows as F^{curve['fit']['exponent']:.2f} "
            f"with their total frames F = {points[0]['frames']}…{points[-1]['frames']} "
            f"(r² {curve['fit']['r2']:.2f}), DTW as "
            f"F^{curve['stage_fits']['align_s']['exponent']:.2f}, dominated by "
            f"{dominant(points)}"
        )
    plan = result["transitions"]["points"]
    fit = result["transitions"]["fit"] = _fit(plan, "transitions", "plan_s")
    sentences.append(
        f"IPD-Relaxation planning time grows as k^{fit['exponent']:.2f} with the number of "
        f"constraint transitions k = 1…{plan[-1]['transitions']} (r² {fit['r2']:.2f}; median "
        f"of {plan[-1]['plans']} plans per k, {sum(p['success'] for p in plan)} of "
        f"{sum(p['plans'] for p in plan)} succeeded)"
    )
    return sentences


def measure(args: argparse.Namespace) -> dict[str, Any]:
    robot = Sawyer()
    data = load_repair_data(data_dir() / "cairo_lfd" / "cup_pour_repair")
    ordered = [*data.poor, *data.good]
    result: dict[str, Any] = {"demos": {}, "frames": {}}
    for preset, params in PRESETS.items():
        points = []
        for n in [n for n in DEMO_COUNTS if n <= min(args.max_demos, len(ordered))]:
            point = {
                "demos": n,
                **timed_builds(
                    ordered[:n], data.constraints, robot, params, args.repeats, args.slow
                ),
            }
            points.append(point)
            print(
                f"{preset} {n:2d} demos: build {point['build_s']:.2f} s "
                f"(align {point['align_s']:.2f}, relearn {point['relearn_s']:.2f})",
                flush=True,
            )
        result["demos"][preset] = {"points": points}
        base = [*data.poor, *data.constrained]
        points = []
        for fraction in FRACTIONS:
            demos = [subsample(d, fraction) for d in base]
            point = {
                "fraction": fraction,
                **timed_builds(demos, data.constraints, robot, params, args.repeats, args.slow),
            }
            points.append(point)
            print(
                f"{preset} {fraction:g} of frames ({point['frames']}): build "
                f"{point['build_s']:.2f} s (align {point['align_s']:.2f})",
                flush=True,
            )
        result["frames"][preset] = {"points": points}
    print("IPD-Relaxation (OO, biased, Domain III, no gap), truncated after k transitions:")
    result["transitions"] = planning_growth(robot, args.plan_seeds, print)
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--plan-seeds", type=int, default=3)
    parser.add_argument("--slow", type=float, default=60.0, help="seconds: repeat once above")
    parser.add_argument("--max-demos", type=int, default=31)
    parser.add_argument(
        "--refit", action="store_true", help="redo the fits and plot of the saved results only"
    )
    args = parser.parse_args()
    saved = RESULTS_DIR / "cost_growth.json"
    if args.refit:
        payload = json.loads(saved.read_text())
        result = {k: payload[k] for k in ("demos", "frames", "transitions")}
        kept = {k: payload[k] for k in ("command", "load_before", "load_after", "run_seconds")}
        kept["measured"] = payload.get("measured", payload["date"])
    else:
        load_before = load_average()
        began = time.perf_counter()
        result = measure(args)
        kept = {
            "command": "python benchmarks/cost_growth.py "
            f"--repeats {args.repeats} --plan-seeds {args.plan_seeds} --slow {args.slow:g}",
            "load_before": load_before,
            "load_after": load_average(),
            "run_seconds": time.perf_counter() - began,
        }
    sentences = analyse(result)
    for sentence in sentences:
        print(sentence)
    plot(result, RESULTS_DIR / "cost_growth.png")
    path = save("cost_growth", {**kept, "sentences": sentences, **result})
    print(f"saved {path} and {RESULTS_DIR / 'cost_growth.png'}")


if __name__ == "__main__":
    main()
