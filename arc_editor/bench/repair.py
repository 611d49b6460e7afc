"""The skill-repair benchmark of thesis Table 2.2, on any data set of the cairo-lfd layout.

A repair task (found by :mod:`arc_editor.demos.datasets` in our layout or a cairo-lfd clone)
has poor (low-quality) demonstrations, constrained (the annotated repair demonstration(s)), good
(unannotated high-quality demonstrations) and a ``config.json[.gz]`` (the constraints).
Conditions: *Baseline* (the poor demos), *+k good* for k = 7, 14, 21, 28 (as many as the data
has, in natural file order), and *Constrained* (poor + constrained). Each condition is learnt
once (seed 0) and reconstructed ``trials`` times with seeds 0…trials−1 — or, with
``model_per_trial``, learnt afresh for every trial with that trial's seed. A trial succeeds when
the reconstruction succeeds *and* the task oracle, derived from the good demonstrations alone,
accepts its interpolated path (:func:`arc_editor.bench.oracle.oracle_from_good_demos`). Trials
are keyed (condition, seed): ``bench repair`` runs them in parallel by key
(:mod:`arc_editor.bench.sweep`), with the same rows as :func:`run_benchmark`.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from arc_editor.bench.oracle import RepairOracle, oracle_from_good_demos
from arc_editor.bench.thesis import TABLE_2_2_REPAIR_SUCCESS
from arc_editor.constraints import ConstraintSet, load_cairo_config
from arc_editor.demos import load_demonstrations
from arc_editor.demos.datasets import Task, find_task
from arc_editor.demos.model import Demonstration
from arc_editor.errors import LfdError
from arc_editor.lfd.parameters import LearningParameters
from arc_editor.lfd.skill import Skill, build_skill
from arc_editor.robot import Sawyer
from arc_editor.scene import Scene

GOOD_STEP = 7


@dataclass(frozen=True)
class RepairData:
    """The demonstrations and constraints of one data directory."""

    poor: list[Demonstration]
    constrained: list[Demonstration]
    good: list[Demonstration]
    constraints: ConstraintSet
    directory: Path


REPAIR_TASK = "cup_pour_repair"
"""The task ``bench repair`` reads by default (``place_atop_repair`` has the same shape)."""
LAYOUT = (
    "a repair data directory holds poor/, constrained/ and good/ folders of demonstrations and "
    "the cairo-lfd config.json[.gz] (or, in a cairo-lfd clone, repairs/*/raw/ with poor_*, "
    "constrained_* and other recordings)"
)
"""What :func:`load_repair_data` expects, quoted by its errors."""


def load_repair_data(source: str | Path | Task, task: str = REPAIR_TASK) -> RepairData:
    """Load the poor, constrained and good demonstrations and the config of a repair task.

    ``source`` is a :class:`~arc_editor.demos.datasets.Task`, a data directory (our layout or a
    cairo-lfd clone, where ``task`` is looked up) or the task's own folder. Any bad file among
    the demonstrations is an error.
    """
    if not isinstance(source, Task):
        if not Path(source).is_dir():
            raise LfdError(f"{source}: not a directory ({LAYOUT})")
        source = find_task(source, task)
    root = source.directory
    if source.config is None:
        raise LfdError(f"{root}: no config.json or config.json.gz, the constraints ({LAYOUT})")
    groups = {}
    for name in ("poor", "constrained", "good"):
        files = source.files(name)
        if not files:
            raise LfdError(f"{root}: no {name} demonstrations (the {name}/ directory) ({LAYOUT})")
        demos, errors = load_demonstrations(files)
        if errors:
            raise LfdError(
                f"{root}: {len(errors)} {name} file(s) failed to load (fix or remove them); "
                f"first: {errors[0]}"
            )
        groups[name] = demos
    return RepairData(
        groups["poor"],
        groups["constrained"],
        groups["good"],
        load_cairo_config(source.config),
        root,
    )


def conditions(data: RepairData) -> list[tuple[str, list[Demonstration]]]:
    """The benchmark's conditions, in Table 2.2's order."""
    counts = list(range(GOOD_STEP, len(data.good) + 1, GOOD_STEP))
    if len(data.good) not in counts:
        counts.append(len(data.good))
    rows = [("Baseline", list(data.poor))]
    rows += [(f"+{k} good", [*data.poor, *data.good[:k]]) for k in counts]
    rows.append(("Constrained", [*data.poor, *data.constrained]))
    return rows


@dataclass
class ConditionResult:
    name: str
    demos: int
    successes: int
    trials: list[dict[str, Any]]
    build_s: float

    @property
    def success_rate(self) -> float:
        return self.successes / len(self.trials) if self.trials else 0.0


def build_condition(
    demos: Sequence[Demonstration],
    constraints: ConstraintSet,
    *,
    robot: Sawyer,
    params: LearningParameters | None,
    seed: int,
) -> tuple[Skill, float]:
    """One condition's skill and the seconds it took to learn."""
    start = time.perf_counter()
    skill = build_skill(demos, constraints, robot=robot, params=params, seed=seed)
    return skill, time.perf_counter() - start


def judge_trial(
    skill: Skill,
    oracle: RepairOracle,
    *,
    robot: Sawyer,
    seed: int,
    scene: Scene | None = None,
    keep_paths: bool = False,
) -> dict[str, Any]:
    """Reconstruct ``skill`` with ``seed`` and judge its path: ``{seed, success, reason}`` (and
    ``path`` when kept)."""
    reconstruction = skill.reconstruct(robot, seed=seed, scene=scene)
    if reconstruction.path is None:
        verdict_ok, reason = False, f"reconstruction failed: {reconstruction.reason}"
    else:
        verdict = oracle.judge(reconstruction.path.position, reconstruction.path.quaternion_wxyz)
        verdict_ok, reason = verdict.success, verdict.reason
    trial: dict[str, Any] = {"seed": seed, "success": verdict_ok, "reason": reason}
    if keep_paths and reconstruction.path is not None:
        path = reconstruction.path
        trial["path"] = {
            "q": path.q.tolist(),
            "position": path.position.tolist(),
            "quaternion_wxyz": path.quaternion_wxyz.tolist(),
        }
    return trial


TRIAL_ROW_EXTRA = ("condition", "demos", "build_s")
"""What a sweep row adds to a :func:`judge_trial` trial: its condition, the condition's number
of demonstrations and the seconds its model took to learn."""


def condition_results(
    data: RepairData, rows: Sequence[dict[str, Any]], *, only: Sequence[str] | None = None
) -> list[ConditionResult]:
    """Sweep rows (a trial plus :data:`TRIAL_ROW_EXTRA`) grouped per condition, in Table 2.2's
    order and by seed."""
    results = []
    for name, demos in conditions(data):
        mine = sorted((r for r in rows if r["condition"] == name), key=lambda r: r["seed"])
        if (only is not None and name not in only) or not mine:
            continue
        trials = [{k: v for k, v in r.items() if k not in TRIAL_ROW_EXTRA} for r in mine]
        build_s = statistics.fmean(r["build_s"] for r in mine)
        results.append(
            ConditionResult(name, len(demos), sum(t["success"] for t in trials), trials, build_s)
        )
    return results


def run_benchmark(
    data: RepairData,
    *,
    trials: int,
    params: LearningParameters | None = None,
    robot: Sawyer | None = None,
    scene: Scene | None = None,
    keep_paths: bool = False,
    progress: Callable[[str, int, int], None] | None = None,
    only: Sequence[str] | None = None,
    model_per_trial: bool = False,
) -> tuple[RepairOracle, list[ConditionResult]]:
    """Run every condition (or those named in ``only``) serially and judge each trial with the
    oracle; ``model_per_trial`` learns each trial's model with the trial's seed."""
    robot = robot or Sawyer()
    oracle = oracle_from_good_demos(data.good)
    rows = []
    for name, demos in conditions(data):
        if only is not None and name not in only:
            continue
        model: tuple[Skill, float] | None = None
        for seed in range(trials):
            if model is None or model_per_trial:
                model = build_condition(
                    demos,
                    data.constraints,
                    robot=robot,
                    params=params,
                    seed=seed if model_per_trial else 0,
                )
            skill, build_s = model
            trial = judge_trial(
                skill, oracle, robot=robot, seed=seed, scene=scene, keep_paths=keep_paths
            )
            rows.append({"condition": name, "demos": len(demos), "build_s": build_s, **trial})
            if progress is not None:
                progress(name, seed + 1, trials)
    return oracle, condition_results(data, rows, only=only)


def condition_rows(results: Sequence[ConditionResult]) -> list[dict[str, Any]]:
    """One row per condition, Table 2.2's success % beside ours, and the failure kinds (the
    reasons' text before the first colon)."""
    return [
        {
            "name": r.name,
            "demos": r.demos,
            "successes": r.successes,
            "trials": len(r.trials),
            "success_percent": 100.0 * r.success_rate,
            "thesis_percent": TABLE_2_2_REPAIR_SUCCESS.get(r.name),
            "build_s": r.build_s,
            "failures": sorted({t["reason"].split(":")[0] for t in r.trials if not t["success"]}),
        }
        for r in results
    ]


def format_repair_table(rows: Sequence[dict[str, Any]]) -> str:
    """The rows of :func:`condition_rows` as a table, ours beside the thesis's."""
    lines = [f"{'condition':14} {'demos':>5} {'success':>8} {'thesis':>7}  failures"]
    for row in rows:
        thesis = f"{row['thesis_percent']}%" if row["thesis_percent"] is not None else "-"
        lines.append(
            f"{row['name']:14} {row['demos']:>5} {row['success_percent']:7.0f}% {thesis:>7}  "
            f"{', '.join(row['failures']) or '-'}"
        )
    return "\n".join(lines)


def _vector(values: Sequence[float], digits: int = 3) -> str:
    return "(" + ", ".join(f"{v:.{digits}f}" for v in values) + ")"


def oracle_summary(oracle: RepairOracle) -> str:
    """The oracle in one sentence; :meth:`RepairOracle.to_json` has every number and the
    evidence behind it."""
    good = oracle.evidence.get("n_good")
    source = f"{good} good demos" if good is not None else "the good demos"
    if oracle.pour_center is None:
        region = "anywhere (the good demos never tilt that far)"
    else:
        region = (
            f"outside the pour region (x/y centre {_vector(oracle.pour_center)} m, radius "
            f"{oracle.pour_radius:.3f} m)"
        )
    return (
        f"oracle (from {source}): a spill is the cup's {oracle.tool_axis_name} axis tilted "
        f"over {oracle.spill_angle_deg:g}° from {_vector(oracle.upright_axis)} {region}; "
        f"the goal is {_vector(oracle.goal)} m ± {oracle.goal_tolerance:.3f} m"
    )
