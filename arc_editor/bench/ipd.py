"""Thesis Tables 4.2 and 4.3: IPD-Relaxation under every condition, on the real demonstrations.

Domain II (2D agent): sampling (biased/uniform) × intersection points (KF, KF+resample, CO,
OO); Domain III (Sawyer pouring): sampling × narrow-gap collision object (yes/no) × the same
four. KF is the thesis's keyframe-only condition (one sample, as it is); KF+resample, ours,
redraws until a sample lies within the relaxed tolerance (:mod:`arc_editor.planning.omega`) and
is printed beside the thesis's KF row. Each participant directory gives one learnt model (built
once); each trial is one seeded IPD-Relaxation run. Success is the fraction of trials whose
joined path passed the independent re-check; PL, A2S, A2F and planning time are over successful
trials only, as in the thesis. The thesis's own rows, printed beside ours, are in
:mod:`arc_editor.bench.thesis`.
"""

from __future__ import annotations

import re
import statistics
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from arc_editor.bench.thesis import TABLE_4_2_DOMAIN2, TABLE_4_3_DOMAIN3
from arc_editor.constraints import ConstraintSet, load_cairo_config
from arc_editor.demos import find_demo_files, load_demonstration
from arc_editor.demos.cairo import load_2d_demonstration
from arc_editor.demos.datasets import Task
from arc_editor.domains.agent2d import EPSILON_PX, load_domain2_problem, load_gold
from arc_editor.errors import PlanningError
from arc_editor.planning.ipd import IpdSettings, plan_ipd
from arc_editor.planning.metrics import path_metrics
from arc_editor.planning.omega import METHOD_LABELS, METHODS
from arc_editor.planning.skill_problem import load_pouring_problem
from arc_editor.planning.space import PlanningProblem
from arc_editor.robot import Sawyer

THESIS_METHOD = {"kf+resample": "kf"}
"""The thesis row printed beside a method that is not a thesis condition: the one it varies."""
TASK_UNIT = {2: "px", 3: "m"}
"""Unit of path lengths per domain: the 2D agent's pixels, the Sawyer tool's metres."""
TRIAL_SEED_STRIDE = 1000
"""Trial ``t`` of the ``p``-th participant (sorted by name) uses seed ``seed + 1000 p + t``."""
SEGMENT_ITERATIONS = {2: 300, 3: 300}
"""The benchmark's CBiRRT budget per segment (sampler draws), instead of a clock, so a trial's
row depends on its seed alone: about what the interactive clock (2 s in Domain II, 10 s in III)
allows on a 2-core machine; successful Domain III segments drew at most ~140."""


class IpdCondition(NamedTuple):
    sampling: str
    method: str
    narrow_gap: bool | None = None
    """Domain III only: whether the narrow-gap box is in the scene."""

    @property
    def label(self) -> str:
        """``biased gap KF+resample``: the words ``--condition`` selects by."""
        gap = "" if self.narrow_gap is None else (" gap" if self.narrow_gap else " no-gap")
        return f"{self.sampling}{gap} {METHOD_LABELS[self.method]}"

    def named_by(self, words: str) -> bool:
        """Whether every whitespace-separated word of ``words`` is a word of :attr:`label`
        (case-insensitive): whole words, so ``KF`` is not ``KF+resample``, nor ``gap``
        ``no-gap``; ``"biased OO"`` names both scenes' biased OO rows."""
        mine = set(self.label.lower().split())
        return bool(words.split()) and set(words.lower().split()) <= mine


class Trial(NamedTuple):
    participant: str
    condition: IpdCondition
    seed: int
    success: bool
    reason: str
    planning_time_s: float
    path_length: float | None
    path_length_q: float | None
    a2s: float | None
    a2f: float | None
    samples: int = 0
    """Configurations the segment planners drew from their sampler in this trial."""
    task_path: NDArray[np.float64] | None = None
    """The planned path in task space, kept only when asked (``keep_paths``)."""
    nodes: NDArray[np.float64] | None = None
    """The intersection points (task space), kept with the path."""


class Case(NamedTuple):
    """One participant's model under one scene variant, and its gold task-space curve."""

    participant: str
    problem: PlanningProblem
    gold: NDArray[np.float64] | None
    narrow_gap: bool | None


def conditions(domain: int) -> list[IpdCondition]:
    gaps: list[bool | None] = [None] if domain == 2 else [True, False]
    return [
        IpdCondition(sampling, method, gap)
        for sampling in ("biased", "uniform")
        for gap in gaps
        for method in METHODS
    ]


def select_conditions(domain: int, only: Iterable[str] | None = None) -> list[IpdCondition]:
    """The conditions some entry of ``only`` names (:meth:`IpdCondition.named_by`), in table
    order; all of them without ``only``.

    Raises:
        PlanningError: ``only`` names none (the message lists the labels).
    """
    wanted = list(only or [])
    every = conditions(domain)
    chosen = [c for c in every if not wanted or any(c.named_by(w) for w in wanted)]
    if not chosen:
        raise PlanningError(
            f"no Domain {domain} condition is named by {wanted} (conditions: "
            f"{', '.join(c.label for c in every)})"
        )
    return chosen


def participant_dirs(root: str | Path, *, marker: Callable[[Path], bool]) -> list[Path]:
    """``root`` itself if it is a participant directory, else its ``participant_*`` children."""
    root = Path(root)
    if not root.is_dir():
        raise PlanningError(f"{root}: not a directory")
    if marker(root):
        return [root]
    children = sorted(p for p in root.iterdir() if p.is_dir() and marker(p))
    if not children:
        raise PlanningError(
            f"{root}: no participant directories with demonstrations found (give a "
            "participant directory of demonstration files, or a folder of participant_* ones)"
        )
    return children


def domain_settings(
    domain: int,
    condition: IpdCondition,
    segment_time: float | None,
    segment_iterations: int | None = None,
) -> IpdSettings:
    """Thesis §4.3.4.1 tolerances: Domain II ε = 50 px; Domain III OO tolerance 0.075, and the
    relaxed tolerance of KF points the CBiRRT2 ε-tolerance 0.15 rad (:class:`IpdSettings`).
    ``segment_iterations`` bounds segments by iterations instead of the clock."""
    if domain == 2:
        return IpdSettings(
            method=condition.method,
            sampling=condition.sampling,
            omega_tolerance=EPSILON_PX,
            relaxed_distance=EPSILON_PX,
            segment_time_limit=segment_time or 2.0,
            segment_iterations=segment_iterations,
        )
    return IpdSettings(
        method=condition.method,
        sampling=condition.sampling,
        segment_time_limit=segment_time or 10.0,
        segment_iterations=segment_iterations,
    )


def segment_budget(
    domain: int, segment_time: float | None, segment_iterations: int | None
) -> int | None:
    """The benchmark's iteration budget: the one given, the domain's (:data:`SEGMENT_ITERATIONS`)
    when no ``segment_time`` asks for the clock, else ``None`` (the clock)."""
    if segment_time is not None and segment_iterations is not None:
        raise PlanningError("bound segments by time or by iterations, not both")
    if segment_iterations is not None:
        if segment_iterations < 1:
            raise PlanningError("segment_iterations must be at least 1")
        return segment_iterations
    return None if segment_time is not None else SEGMENT_ITERATIONS[domain]


def trial_seed(seed: int, participant_index: int, t: int) -> int:
    """A participant's own seeds: with shared seeds, CO (which ignores the model) would draw
    the very same intersection points for every participant."""
    return seed + TRIAL_SEED_STRIDE * participant_index + t


def run_trial(
    case: Case,
    condition: IpdCondition,
    seed: int,
    settings: IpdSettings,
    *,
    keep_paths: bool = False,
) -> Trial:
    """One seeded IPD-Relaxation plan of ``case`` under ``condition``, measured."""
    result = plan_ipd(case.problem, settings, seed=seed)
    space = case.problem.space
    nodes = space.task_points(np.asarray(result.nodes)) if keep_paths and result.nodes else None
    measured: tuple[float | None, ...] = (None, None, None, None)
    task = None
    if result.success:
        task = space.task_points(result.path.q)
        measured = tuple(path_metrics(result.path.q, task, result.path.compliant, case.gold))
    return Trial(
        case.participant,
        condition,
        seed,
        result.success,
        result.reason,
        result.planning_time_s,
        *measured,
        result.samples,
        task if keep_paths else None,
        nodes,
    )


def run_trials(
    domain: int,
    cases: Iterable[Case],
    *,
    trials: int,
    seed: int = 0,
    segment_time: float | None = None,
    only: Iterable[str] | None = None,
    progress: Callable[[int, int], None] | None = None,
    keep_paths: bool = False,
    segment_iterations: int | None = None,
) -> list[Trial]:
    """Every condition × case × trial, serially; ``only`` as in :func:`select_conditions`.
    Segments are bounded by :func:`segment_budget` (iterations unless ``segment_time``).
    (``bench ipd`` runs the same trials by key, in parallel: :mod:`arc_editor.bench.sweep`.)"""
    if trials < 1:
        raise PlanningError("trials must be at least 1")
    budget = segment_budget(domain, segment_time, segment_iterations)
    cases = list(cases)
    chosen = select_conditions(domain, only)
    participants = sorted({case.participant for case in cases})
    runs = [
        (condition, case, t)
        for condition in chosen
        for case in cases
        if case.narrow_gap == condition.narrow_gap
        for t in range(trials)
    ]
    records: list[Trial] = []
    for done, (condition, case, t) in enumerate(runs):
        if progress:
            progress(done, len(runs))
        seed_t = trial_seed(seed, participants.index(case.participant), t)
        settings = domain_settings(domain, condition, segment_time, budget)
        records.append(run_trial(case, condition, seed_t, settings, keep_paths=keep_paths))
    if progress:
        progress(len(runs), len(runs))
    return records


def trial_json(trial: Trial) -> dict[str, Any]:
    """A trial as a JSON row (with its task path and nodes when it kept them)."""
    row = {
        "participant": trial.participant,
        "sampling": trial.condition.sampling,
        "method": trial.condition.method,
        "narrow_gap": trial.condition.narrow_gap,
        "seed": trial.seed,
        "success": trial.success,
        "reason": trial.reason,
        "planning_time_s": trial.planning_time_s,
        "path_length": trial.path_length,
        "path_length_q": trial.path_length_q,
        "a2s": trial.a2s,
        "a2f": trial.a2f,
        "samples": trial.samples,
    }
    if trial.task_path is not None:
        row["task_path"] = trial.task_path.tolist()
    if trial.nodes is not None:
        row["nodes"] = trial.nodes.tolist()
    return row


def _stats(values: list[float]) -> dict[str, float] | None:
    if not values:
        return None
    return {
        "mean": statistics.fmean(values),
        "std": statistics.pstdev(values) if len(values) > 1 else 0.0,
        "median": statistics.median(values),
    }


def summarise(domain: int, records: list[Trial]) -> list[dict[str, Any]]:
    """One row per condition (in table order) with the thesis's row beside it."""
    rows = []
    for condition in conditions(domain):
        mine = [r for r in records if r.condition == condition]
        if not mine:
            continue
        good = [r for r in mine if r.success]
        thesis_method = THESIS_METHOD.get(condition.method, condition.method)
        thesis = (
            TABLE_4_2_DOMAIN2.get((condition.sampling, thesis_method))
            if domain == 2
            else TABLE_4_3_DOMAIN3.get(
                (condition.sampling, bool(condition.narrow_gap), thesis_method)
            )
        )
        reasons: dict[str, int] = {}
        for r in mine:
            if not r.success:
                key = re.sub(r"\d+(\.\d+)?", "#", r.reason)[:120]
                reasons[key] = reasons.get(key, 0) + 1
        rows.append(
            {
                "sampling": condition.sampling,
                "narrow_gap": condition.narrow_gap,
                "method": condition.method,
                "label": condition.label,
                "trials": len(mine),
                "success": 100.0 * len(good) / len(mine),
                "path_length": _stats([r.path_length for r in good if r.path_length is not None]),
                "path_length_q": _stats(
                    [r.path_length_q for r in good if r.path_length_q is not None]
                ),
                "a2s": _stats([r.a2s for r in good if r.a2s is not None]),
                "a2f": _stats([100.0 * r.a2f for r in good if r.a2f is not None]),
                "planning_time_s": _stats([r.planning_time_s for r in good]),
                "planning_time_all_s": _stats([r.planning_time_s for r in mine]),
                "samples": _stats([float(r.samples) for r in mine]),
                "failures": reasons,
                "thesis": thesis,
                "thesis_method": thesis_method,
            }
        )
    return rows


def _has_demos(path: Path) -> bool:
    return bool(find_demo_files(path))


def _has_2d_input(path: Path) -> bool:
    return (path / "input").is_dir()


def participant_names(domain: int, root: str | Path | Task) -> list[str]:
    """The participants :func:`domain2_cases` / :func:`domain3_cases` would build, in order,
    without building them."""
    if isinstance(root, Task):
        if domain == 2:
            return [d.name for d in root.participant_dirs()]
        return list(root.participants)
    return [
        d.name for d in participant_dirs(root, marker=_has_demos if domain == 3 else _has_2d_input)
    ]


def _cairo_config(directory: Path) -> ConstraintSet | None:
    """The constraint set of a cairo-lfd ``config.json[.gz]`` beside or above the demos."""
    for folder in (directory, directory.parent):
        for name in ("config.json", "config.json.gz"):
            if (folder / name).is_file():
                return load_cairo_config(folder / name)
    return None


def domain3_cases(
    root: str | Path | Task,
    *,
    robot: Sawyer,
    gold: str | Path | None = None,
    seed: int = 0,
    participants: Iterable[str] | None = None,
    narrow_gaps: Iterable[bool] = (True, False),
) -> list[Case]:
    """Each participant's pouring model, with and without the narrow-gap box.

    ``root`` is the ``ipd_pouring`` :class:`~arc_editor.demos.datasets.Task` (our layout or a
    cairo-lfd clone's ``ipdrelax/pouring``), or a participant directory or a folder of them.
    A2S is measured against ``gold`` (a demonstration file) or, as the data has no gold
    pouring demonstration, against each participant's first demonstration (natural order).
    The constraints come from the task's config, else a cairo-lfd ``config.json[.gz]`` in the
    participant directory or its parent, else from ``constraints/pouring.json`` (the same three).
    ``participants`` and ``narrow_gaps`` keep only those cases (what one worker needs).
    """
    cases = []
    gold_points = load_demonstration(gold).positions if gold else None
    wanted = None if participants is None else set(participants)
    if isinstance(root, Task):
        config = load_cairo_config(root.config) if root.config else None
        found = [
            (name, root.files(participant=name), config)
            for name in root.participants
            if wanted is None or name in wanted
        ]
        if not root.participants:
            raise PlanningError(f"{root.directory}: no participant_* demonstrations found")
    else:
        found = [
            (d.name, find_demo_files(d), _cairo_config(d))
            for d in participant_dirs(root, marker=_has_demos)
            if wanted is None or d.name in wanted
        ]
    for name, files, constraints in found:
        reference = gold_points
        if reference is None:
            reference = load_demonstration(files[0]).positions
        for gap in narrow_gaps:
            problem = load_pouring_problem(
                files[0].parent,
                robot=robot,
                narrow_gap=gap,
                constraints=constraints,
                seed=seed,
                files=files,
                name=name,
            )
            cases.append(Case(name, problem, np.asarray(reference), gap))
    return cases


def domain2_cases(
    root: str | Path | Task,
    *,
    gold: str | Path | None = None,
    participants: Iterable[str] | None = None,
) -> list[Case]:
    """Each participant's 2D model; A2S against ``gold`` or the participant's ``gold/`` demo.

    ``root`` is the ``cairo_2d_sim`` :class:`~arc_editor.demos.datasets.Task` (our layout or a
    clone's ``data/experiments``), or a participant directory or a folder of them.
    ``participants`` keeps only those (what one worker needs).
    """
    wanted = None if participants is None else set(participants)
    if isinstance(root, Task):
        if not root.participant_dirs():
            raise PlanningError(f"{root.directory}: no participant_*/input/ demonstrations found")
        found = [
            (d, root.files("demos", d.name), root.files("gold", d.name))
            for d in root.participant_dirs()
            if wanted is None or d.name in wanted
        ]
    else:
        directories = participant_dirs(root, marker=_has_2d_input)
        found = [(d, None, None) for d in directories if wanted is None or d.name in wanted]
    cases = []
    for directory, files, gold_files in found:
        if gold:
            reference = load_2d_demonstration(gold).xy
        else:
            reference = load_gold(directory, files=gold_files)
        problem = load_domain2_problem(directory, files=files)
        cases.append(Case(directory.name, problem, np.asarray(reference), None))
    return cases
