"""Thesis Tables 4.2 and 4.3: IPD-Relaxation under every condition, on the real demonstrations.

Domain II (2D agent): sampling (biased/uniform) × intersection points (KF/CO/OO); Domain III
(Sawyer pouring): sampling × narrow-gap collision object (yes/no) × KF/CO/OO. Each participant
directory gives one learnt model (built once); each trial is one seeded IPD-Relaxation run.
Success is the fraction of trials whose joined path passed the independent re-check; PL, A2S,
A2F and planning time are over successful trials only, as in the thesis.
"""

from __future__ import annotations

import re
import statistics
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from arc_editor.errors import PlanningError
from arc_editor.planning.ipd import IpdSettings, plan_ipd
from arc_editor.planning.metrics import path_metrics
from arc_editor.planning.space import PlanningProblem

METHOD_ORDER = ("kf", "co", "oo")
TRIAL_SEED_STRIDE = 1000
"""Trial ``t`` of the ``p``-th participant (sorted by name) uses seed ``seed + 1000 p + t``."""

# thesis Table 4.2 (50 trials × 5 subjects): success %, PL px, A2S, A2F %, PT s (mean, std)
THESIS_DOMAIN2: dict[tuple[str, str], dict[str, Any]] = {
    ("biased", "kf"): {"success": 100, "pl": 13758.11, "a2s": 21957.74, "a2f": 91.0, "pt": 0.58},
    ("biased", "co"): {"success": 18.4, "pl": 16223.32, "a2s": 50390.76, "a2f": 95.0, "pt": 2.05},
    ("biased", "oo"): {"success": 100, "pl": 13400.16, "a2s": 18242.04, "a2f": 93.3, "pt": 0.68},
    ("uniform", "kf"): {"success": 100, "pl": 14387.65, "a2s": 21938.00, "a2f": 94.2, "pt": 0.59},
    ("uniform", "co"): {"success": 30, "pl": 16682.55, "a2s": 82589.71, "a2f": 96.0, "pt": 5.67},
    ("uniform", "oo"): {"success": 100, "pl": 13693.93, "a2s": 19794.15, "a2f": 96.2, "pt": 0.92},
}
# thesis Table 4.3 (25 trials × 5 participants): (sampling, narrow-gap object, method)
THESIS_DOMAIN3: dict[tuple[str, bool, str], dict[str, Any]] = {
    ("biased", True, "kf"): {
        "success": 2.4,
        "pl": 12.51,
        "a2s": 1488.36,
        "a2f": 69.65,
        "pt": 43.49,
    },
    ("biased", True, "co"): {
        "success": 20.8,
        "pl": 26.38,
        "a2s": 8961.26,
        "a2f": 99.76,
        "pt": 49.93,
    },
    ("biased", True, "oo"): {
        "success": 96.0,
        "pl": 10.06,
        "a2s": 1218.68,
        "a2f": 99.99,
        "pt": 44.18,
    },
    ("biased", False, "kf"): {
        "success": 11.2,
        "pl": 11.57,
        "a2s": 1285.38,
        "a2f": 75.09,
        "pt": 41.46,
    },
    ("biased", False, "co"): {
        "success": 27.2,
        "pl": 24.22,
        "a2s": 7434.85,
        "a2f": 99.89,
        "pt": 48.51,
    },
    ("biased", False, "oo"): {
        "success": 100,
        "pl": 9.99,
        "a2s": 1188.09,
        "a2f": 99.94,
        "pt": 42.79,
    },
    ("uniform", True, "kf"): {
        "success": 0.8,
        "pl": 21.15,
        "a2s": 2686.66,
        "a2f": 82.28,
        "pt": 94.57,
    },
    ("uniform", True, "co"): {
        "success": 4.0,
        "pl": 63.10,
        "a2s": 21921.38,
        "a2f": 99.77,
        "pt": 86.69,
    },
    ("uniform", True, "oo"): {
        "success": 88.0,
        "pl": 12.23,
        "a2s": 1474.80,
        "a2f": 99.98,
        "pt": 50.50,
    },
    ("uniform", False, "kf"): {
        "success": 0.8,
        "pl": 18.01,
        "a2s": 2798.93,
        "a2f": 63.27,
        "pt": 75.75,
    },
    ("uniform", False, "co"): {
        "success": 4.8,
        "pl": 58.84,
        "a2s": 18547.05,
        "a2f": 99.77,
        "pt": 92.30,
    },
    ("uniform", False, "oo"): {
        "success": 99.2,
        "pl": 10.50,
        "a2s": 1247.61,
        "a2f": 99.98,
        "pt": 45.40,
    },
}


class Condition(NamedTuple):
    sampling: str
    method: str
    narrow_gap: bool | None = None
    """Domain III only: whether the narrow-gap box is in the scene."""

    @property
    def label(self) -> str:
        gap = "" if self.narrow_gap is None else (" gap" if self.narrow_gap else " no-gap")
        return f"{self.sampling}{gap} {self.method.upper()}"


class Trial(NamedTuple):
    participant: str
    condition: Condition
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


def conditions(domain: int) -> list[Condition]:
    gaps: list[bool | None] = [None] if domain == 2 else [True, False]
    return [
        Condition(sampling, method, gap)
        for sampling in ("biased", "uniform")
        for gap in gaps
        for method in METHOD_ORDER
    ]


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


def domain_settings(domain: int, condition: Condition, segment_time: float | None) -> IpdSettings:
    """Thesis §4.3.4.1 tolerances: Domain II ε = 50 px; Domain III OO tolerance 0.075, and the
    relaxed tolerance of KF points the CBiRRT2 ε-tolerance 0.15 rad (:class:`IpdSettings`)."""
    if domain == 2:
        return IpdSettings(
            method=condition.method,
            sampling=condition.sampling,
            omega_tolerance=50.0,
            relaxed_distance=50.0,
            segment_time_limit=segment_time or 2.0,
        )
    return IpdSettings(
        method=condition.method,
        sampling=condition.sampling,
        segment_time_limit=segment_time or 10.0,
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
) -> list[Trial]:
    """Every condition × case × trial; ``only`` keeps conditions whose label contains a word."""
    if trials < 1:
        raise PlanningError("trials must be at least 1")
    cases = list(cases)
    chosen = [
        c
        for c in conditions(domain)
        if not only or any(word.lower() in c.label.lower() for word in only)
    ]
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
        # a participant's own seeds: with shared seeds, CO (which ignores the model) would draw
        # the very same intersection points for every participant
        trial_seed = seed + TRIAL_SEED_STRIDE * participants.index(case.participant) + t
        result = plan_ipd(
            case.problem, domain_settings(domain, condition, segment_time), seed=trial_seed
        )
        space = case.problem.space
        nodes = space.task_points(np.asarray(result.nodes)) if keep_paths and result.nodes else None
        measured: tuple[float | None, ...] = (None, None, None, None)
        task = None
        if result.success:
            task = space.task_points(result.q)
            measured = tuple(path_metrics(result.q, task, result.state_holds, case.gold))
        records.append(
            Trial(
                case.participant,
                condition,
                trial_seed,
                result.success,
                result.reason,
                result.planning_time_s,
                *measured,
                result.samples,
                task if keep_paths else None,
                nodes,
            )
        )
    if progress:
        progress(len(runs), len(runs))
    return records


def trial_json(trial: Trial) -> dict[str, Any]:
    return {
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
        thesis = (
            THESIS_DOMAIN2.get((condition.sampling, condition.method))
            if domain == 2
            else THESIS_DOMAIN3.get(
                (condition.sampling, bool(condition.narrow_gap), condition.method)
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
            }
        )
    return rows


def _cell(stats: dict[str, float] | None, digits: int) -> str:
    if stats is None:
        return "—"
    return f"{stats['mean']:.{digits}f} ± {stats['std']:.{digits}f}"


def format_table(domain: int, rows: list[dict[str, Any]], unit: str) -> str:
    """The thesis's table layout, ours beside theirs (``ours | thesis``)."""
    head = "Sampling  " + ("Gap  " if domain == 3 else "") + "Pt  "
    head += f"{'Success %':>17}  {'PL (' + unit + ')':>24}  {'A2S (DTW)':>26}  "
    head += f"{'A2F %':>20}  {'PT s (median)':>26}"
    lines = [head, "-" * len(head)]
    for row in rows:
        thesis = row["thesis"] or {}
        gap = ("yes  " if row["narrow_gap"] else "no   ") if domain == 3 else ""
        pt = row["planning_time_s"]
        pt_text = f"{_cell(pt, 2)} ({pt['median']:.2f})" if pt else "—"
        lines.append(
            f"{row['sampling']:<9} {gap}{row['method'].upper():<3} "
            f"{row['success']:>6.1f} | {thesis.get('success', float('nan')):>6.1f}  "
            f"{_cell(row['path_length'], 2):>14} | {thesis.get('pl', float('nan')):>7.2f}  "
            f"{_cell(row['a2s'], 2):>15} | {thesis.get('a2s', float('nan')):>8.0f}  "
            f"{_cell(row['a2f'], 2):>12} | {thesis.get('a2f', float('nan')):>5.1f}  "
            f"{pt_text:>18} | {thesis.get('pt', float('nan')):>5.2f}"
        )
    return "\n".join(lines)


def _has_demos(path: Path) -> bool:
    from arc_editor.demos import find_demo_files

    return bool(find_demo_files(path))


def _cairo_config(directory: Path) -> Any:
    """The constraint set of a cairo-lfd ``config.json[.gz]`` beside or above the demos."""
    from arc_editor.constraints import load_cairo_config

    for folder in (directory, directory.parent):
        for name in ("config.json", "config.json.gz"):
            if (folder / name).is_file():
                return load_cairo_config(folder / name)
    return None


def domain3_cases(
    root: str | Path, *, robot: Any, gold: str | Path | None = None, seed: int = 0
) -> list[Case]:
    """Each participant's pouring model, with and without the narrow-gap box.

    A2S is measured against ``gold`` (a demonstration file) or, as the data has no gold
    pouring demonstration, against each participant's first demonstration (natural order).
    The constraints come from a cairo-lfd ``config.json[.gz]`` in the participant directory or
    its parent (the shared data's), else from ``constraints/pouring.json`` (the same three).
    """
    from arc_editor.demos import find_demo_files, load_demonstration
    from arc_editor.planning.skill_problem import load_pouring_problem

    cases = []
    gold_points = load_demonstration(gold).positions if gold else None
    for directory in participant_dirs(root, marker=_has_demos):
        reference = gold_points
        if reference is None:
            reference = load_demonstration(find_demo_files(directory)[0]).positions
        for gap in (True, False):
            problem = load_pouring_problem(
                directory,
                robot=robot,
                narrow_gap=gap,
                constraints=_cairo_config(directory),
                seed=seed,
            )
            cases.append(Case(directory.name, problem, np.asarray(reference), gap))
    return cases


def domain2_cases(root: str | Path, *, gold: str | Path | None = None) -> list[Case]:
    """Each participant's 2D model; A2S against ``gold`` or the participant's ``gold/`` demo."""
    from arc_editor.demos.cairo import load_2d_demonstration
    from arc_editor.domains.agent2d import load_domain2_problem, load_gold

    cases = []
    for directory in participant_dirs(root, marker=lambda p: (p / "input").is_dir()):
        reference = load_2d_demonstration(gold).xy if gold else load_gold(directory)
        problem = load_domain2_problem(directory)
        cases.append(Case(directory.name, problem, np.asarray(reference), None))
    return cases
