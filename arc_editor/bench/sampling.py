"""Thesis Domain I (§4.4.1, Fig. 4.12): time to N constraint-satisfying configurations against
the fraction of seeds drawn from a demonstration KDE.

Two conditions, as in the thesis:

* **upright** (Fig. 4.12a) — an orientation cone. The KDE is fitted on the real kinesthetic
  demonstrations of the ``ipd_pouring`` task (our ``cairo_lfd/ipd_pouring`` or a cairo-lfd
  clone's ``ipdrelax/pouring``; every frame labelled with the cone, id ``"1"``;
  the cone itself from the data's ``config.json`` through the cairo importer). Without the data
  the project's scripted pouring demos (``scenes/pouring_demos``, constraint ``upright``) stand in,
  and the condition says so.
* **glue** (Fig. 4.12b) — the thesis's glue application restricts orientation *and* position
  against a surface. Ours: the 5° ``vertical`` cone of ``constraints/glue_tracing.json`` plus a
  height band of ±:data:`GLUE_HEIGHT_TOLERANCE` around the trace height of
  ``scenes/glue_tracing.json`` (its ``path_*`` points: the glue tip 5 mm above the board, so the
  band runs from the tip touching the board to 1 cm above it). The demonstration is the scripted
  teleoperation of ``scenes/tong/glue_tracing.json`` with constraint assist (deterministic); its
  frames where the assist is on and every glue constraint holds fit the KDE.

Every run of :func:`~arc_editor.planning.sampling.sample_satisfying` draws its seeds from
``SeedSequence([seed, repeat])``: the same seed for every fraction of a repeat, so fractions are
compared on common random numbers, and the configurations are deterministic given ``seed`` (the
wall-clock seconds are not).

KDE bandwidth (one isotropic value in joint space, radians): :data:`DEFAULT_BANDWIDTH` = 0.15,
the thesis's IPD-Relaxation setting (:data:`~arc_editor.planning.skill_problem.IPD_BANDWIDTH`).
It is also at or near the best held-out fit (:func:`bandwidth_fairness`): leaving one real
upright demonstration out, 0.10 scores best and 0.15 next; leaving one side of the glue trace
out, 0.15 scores best; 0.05 and below over-fit the demonstrated frames. So the KDE generalises
instead of replaying recorded configurations, which would flatter biasing.
"""

from __future__ import annotations

import statistics
from collections.abc import Callable, Sequence
from functools import lru_cache
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from arc_editor.bench.thesis import FIG_4_12_COUNT, FIG_4_12_TRENDS
from arc_editor.constraints import ConstraintSet, load_cairo_config
from arc_editor.constraints.base import Constraint
from arc_editor.constraints.height import HeightConstraint
from arc_editor.demos import find_demo_files, load_demonstration
from arc_editor.demos.datasets import find_task
from arc_editor.errors import ArcEditorError, DataDirectoryError, DemonstrationError
from arc_editor.lfd.keyframe_model import fit_kde, held_out_log_likelihood
from arc_editor.paths import CONSTRAINTS_DIR, data_dir
from arc_editor.planning.sampling import sample_satisfying
from arc_editor.planning.skill_problem import IPD_BANDWIDTH
from arc_editor.robot import Sawyer
from arc_editor.scene import load_scene
from arc_editor.teleop.headless import run_tong_path
from arc_editor.teleop.solver import TeleopSolver
from arc_editor.teleop.tong_path import load_tong_path, tong_path_file
from arc_editor.workspace import builtin_constraints, builtin_demo_dir

DEFAULT_FRACTIONS: tuple[float, ...] = (0.0, 0.2, 0.4, 0.6, 0.8, 1.0)
DEFAULT_BANDWIDTH = IPD_BANDWIDTH
"""KDE bandwidth (rad, isotropic in joint space): the thesis's IPD setting; see the module doc."""
BANDWIDTHS = (0.02, 0.05, 0.1, 0.15, 0.3)
"""Bandwidths (rad) of :func:`bandwidth_fairness` and :func:`bandwidth_sensitivity`."""
GLUE_HEIGHT_TOLERANCE = 0.005
"""Half-width (m) of the glue condition's height band around the trace height."""
IPD_TASK = "ipd_pouring"
"""The task (:mod:`arc_editor.demos.datasets`) whose demonstrations give the upright KDE."""
IPD_POURING = Path("cairo_lfd") / IPD_TASK
"""Where that task is in our layout (a clone has it in ``ipdrelax/pouring``)."""
UPRIGHT_ID = "1"
"""The cone's id in the ipd_pouring data (config.json and the frames' applied sets)."""


class SamplingCondition(NamedTuple):
    """A constraint set and the demonstrated configurations its KDE is fitted on."""

    name: str
    constraints: tuple[Constraint, ...]
    points: NDArray[np.float64]
    """(M, 7) demonstrated joint configurations."""
    groups: tuple[NDArray[np.float64], ...]
    """The same points split into demonstrations (or trace segments) for held-out checks."""
    description: str
    source: str
    """Where the demonstrations came from (and, for a fallback, why)."""
    real_data: bool
    demo_kind: str
    """A few words for plot titles: what kind of demonstrations fit the KDE."""


class FractionResult(NamedTuple):
    """``repeats`` runs at one biased fraction."""

    fraction: float
    seconds: tuple[float, ...]
    attempts: tuple[int, ...]
    iterations: tuple[int, ...]
    found: tuple[int, ...]
    configurations: tuple[NDArray[np.float64], ...]

    @property
    def mean_s(self) -> float:
        return statistics.fmean(self.seconds)

    @property
    def std_s(self) -> float:
        """Sample standard deviation over the repeats (0 for a single run)."""
        return statistics.stdev(self.seconds) if len(self.seconds) > 1 else 0.0

    @property
    def median_s(self) -> float:
        return statistics.median(self.seconds)


class ConditionResult(NamedTuple):
    condition: SamplingCondition
    bandwidth: float
    count: int
    fractions: tuple[FractionResult, ...]

    def speedup(self, result: FractionResult) -> float | None:
        """Mean time of the uniform run over this one's (``None`` without a uniform run)."""
        uniform = [f for f in self.fractions if f.fraction == 0.0]
        return uniform[0].mean_s / result.mean_s if uniform and result.mean_s > 0 else None


# --------------------------------------------------------------------------- conditions


def _frames_with(demo: Any, constraint_id: str) -> NDArray[np.float64]:
    rows = [i for i, ids in enumerate(demo.applied) if constraint_id in ids]
    return np.asarray(demo.q[rows], dtype=float)


def _configured_data_dir() -> Path | None:
    """The real data directory, or ``None`` when none is configured (an installed package)."""
    try:
        return data_dir()
    except DataDirectoryError:
        return None


def upright_condition(data: str | Path | None = None) -> SamplingCondition:
    """The orientation cone with the real ipd_pouring demonstrations, else the built-in ones."""
    root = Path(data) if data is not None else _configured_data_dir()
    pouring, participants, files, config = root, (), (), None
    task = None
    if root is not None:
        try:
            task = find_task(root, IPD_TASK)
        except DemonstrationError:  # data without this task: the fallback below
            task = None
    if task is not None:
        pouring, participants, config = task.directory, task.participants, task.config
        files = task.files() if participants else ()
    if files and config is not None:
        cone = load_cairo_config(config)[UPRIGHT_ID]
        groups = tuple(_frames_with(load_demonstration(f), UPRIGHT_ID) for f in files)
        source = (
            f"real data: {pouring} ({len(files)} kinesthetic demonstrations of "
            f"{len(participants)} participants, frames labelled with cone id {UPRIGHT_ID!r}; "
            f"constraint from {config.name})"
        )
        real = True
    else:
        directory = builtin_demo_dir("pouring")
        cone = ConstraintSet.load(builtin_constraints("pouring"))["upright"]
        files = find_demo_files(directory)
        groups = tuple(_frames_with(load_demonstration(f), "upright") for f in files)
        source = (
            f"FALLBACK (real data not found at {pouring or 'no data directory configured'}): "
            f"{len(files)} built-in scripted demonstrations in {directory.name}/, constraint "
            f"'upright' of {builtin_constraints('pouring').name}"
        )
        real = False
    groups = tuple(g for g in groups if len(g))
    return SamplingCondition(
        "upright",
        (cone,),
        np.vstack(groups),
        groups,
        f"orientation cone {cone.max_angle_deg:g}° about tool {cone.axis} "  # type: ignore[attr-defined]
        f"(constraint {cone.id!r} {cone.name!r})",
        source,
        real,
        "real kinesthetic demos" if real else "built-in scripted demos (no real data)",
    )


def glue_constraints() -> tuple[Constraint, ...]:
    """The 5° vertical cone of glue_tracing.json and the on-board height band (see module doc)."""
    vertical = ConstraintSet.load(CONSTRAINTS_DIR / "glue_tracing.json")["vertical"]
    scene = load_scene("glue_tracing")
    trace = [p.position[2] for name, p in scene.points.items() if name.startswith("path_")]
    height = float(np.mean(trace))
    return (
        vertical,
        HeightConstraint(
            id="on_board_min", reference_height=height - GLUE_HEIGHT_TOLERANCE, direction="above"
        ),
        HeightConstraint(
            id="on_board_max", reference_height=height + GLUE_HEIGHT_TOLERANCE, direction="below"
        ),
    )


@lru_cache(maxsize=1)
def _glue_demonstration_q() -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Joint angles of the scripted assisted glue tracing and whether the assist was on.

    Cached: the headless teleoperation takes a few seconds and is deterministic.
    """
    constraints = ConstraintSet.load(CONSTRAINTS_DIR / "glue_tracing.json")
    solver = TeleopSolver(
        Sawyer(), load_scene("glue_tracing"), constraints=list(constraints.values()), assist=True
    )
    run = run_tong_path(
        solver, load_tong_path(tong_path_file("glue_tracing")), constraints, scene_name="glue"
    )
    q = np.array(run.demo.q, dtype=float)
    assisted = np.array(["vertical" in ids for ids in run.demo.applied], dtype=bool)
    q.setflags(write=False)
    assisted.setflags(write=False)
    return q, assisted


def glue_condition(robot: Sawyer) -> SamplingCondition:
    """The glue constraints with the frames of the scripted assisted tracing that satisfy them."""
    constraints = glue_constraints()
    q, assisted = _glue_demonstration_q()
    position, quaternion = robot.fk_pose(q)
    holds = assisted & np.all([c.test(position, quaternion) for c in constraints], axis=0)
    points = np.array(q[holds])
    if len(points) < 2:
        raise ArcEditorError(
            "the scripted glue tracing kept fewer than 2 frames on its constraints"
        )
    band = constraints[1].reference_height, constraints[2].reference_height  # type: ignore[attr-defined]
    return SamplingCondition(
        "glue",
        constraints,
        points,
        tuple(np.array_split(points, 4)),  # ≈ the four sides of the traced square
        f"glue stick vertical ({constraints[0].max_angle_deg:g}° cone, "  # type: ignore[attr-defined]
        f"glue_tracing.json) + right_hand z in [{band[0]:.3f}, {band[1]:.3f}] m (on the board)",
        f"scripted teleoperation scenes/tong/glue_tracing.json with constraint assist: "
        f"{len(points)} of {len(q)} frames (assist on and every glue constraint holding)",
        False,
        "scripted assisted teleoperation",
    )


# --------------------------------------------------------------------------- the curve


def check_arguments(
    count: int, repeats: int, fractions: Sequence[float], bandwidth: float
) -> tuple[float, ...]:
    """Validated fractions, or an :class:`ArcEditorError` saying what is wrong."""
    if count < 1:
        raise ArcEditorError(f"--count must be at least 1 (got {count})")
    if repeats < 1:
        raise ArcEditorError(f"--repeats must be at least 1 (got {repeats})")
    if not fractions:
        raise ArcEditorError("--fractions needs at least one biased fraction")
    bad = [f for f in fractions if not 0.0 <= f <= 1.0]
    if bad:
        raise ArcEditorError(f"biased fractions must lie in [0, 1] (got {bad[0]:g})")
    if not bandwidth > 0.0:
        raise ArcEditorError(f"--bandwidth must be > 0 rad (got {bandwidth:g})")
    return tuple(float(f) for f in fractions)


def run_seed(seed: int, repeat: int) -> int:
    return int(np.random.SeedSequence([seed, repeat]).generate_state(1)[0])


def run_condition(
    robot: Sawyer,
    condition: SamplingCondition,
    *,
    count: int = FIG_4_12_COUNT,
    repeats: int = 3,
    fractions: Sequence[float] = DEFAULT_FRACTIONS,
    bandwidth: float = DEFAULT_BANDWIDTH,
    seed: int = 0,
    progress: Callable[[], None] | None = None,
) -> ConditionResult:
    """Every fraction ``repeats`` times; ``progress`` is called after each run."""
    fractions = check_arguments(count, repeats, fractions, bandwidth)
    kde = fit_kde(condition.points, bandwidth)
    rows = []
    for fraction in fractions:
        runs = []
        for repeat in range(repeats):
            runs.append(
                sample_satisfying(
                    robot,
                    condition.constraints,
                    count,
                    kde=kde,
                    biased=fraction,
                    seed=run_seed(seed, repeat),
                )
            )
            if progress is not None:
                progress()
        rows.append(
            FractionResult(
                fraction,
                tuple(r.seconds for r in runs),
                tuple(r.attempts for r in runs),
                tuple(r.projection_iterations for r in runs),
                tuple(len(r.configurations) for r in runs),
                tuple(r.configurations for r in runs),
            )
        )
    return ConditionResult(condition, bandwidth, count, tuple(rows))


def result_to_json(result: ConditionResult) -> dict[str, Any]:
    condition = result.condition
    return {
        "name": condition.name,
        "description": condition.description,
        "constraints": [c.to_json() for c in condition.constraints],
        "demonstrations": condition.source,
        "real_data": condition.real_data,
        "kde_points": len(condition.points),
        "kde_bandwidth": result.bandwidth,
        "count": result.count,
        "thesis": FIG_4_12_TRENDS.get(condition.name),
        "fractions": [
            {
                "fraction": f.fraction,
                "mean_s": f.mean_s,
                "std_s": f.std_s,
                "median_s": f.median_s,
                "speedup_vs_uniform": result.speedup(f),
                "seconds": list(f.seconds),
                "attempts": list(f.attempts),
                "attempts_mean": statistics.fmean(f.attempts),
                "projection_iterations": list(f.iterations),
                "projection_iterations_mean": statistics.fmean(f.iterations),
                "found": list(f.found),
                "complete": all(n == result.count for n in f.found),
            }
            for f in result.fractions
        ],
    }


def format_sampling_table(results: Sequence[ConditionResult], repeats: int) -> str:
    """The curve as text, each condition headed by the thesis's figure for it."""
    lines = []
    for result in results:
        condition = result.condition
        lines += [
            f"{condition.name}: {condition.description}",
            f"  demonstrations: {condition.source}",
            f"  KDE: {len(condition.points)} configurations, bandwidth {result.bandwidth:g} rad",
            f"  {FIG_4_12_TRENDS.get(condition.name, '')}",
            f"  time to {result.count} satisfying configurations ({repeats} repeats):",
            f"  {'biased':>6}  {'mean ± std (s)':>17}  {'median':>8}  {'attempts':>9}  "
            f"{'proj. iters':>11}  {'vs uniform':>10}",
        ]
        for f in result.fractions:
            speedup = result.speedup(f)
            short = "" if all(n == result.count for n in f.found) else f"  only {min(f.found)}"
            lines.append(
                f"  {f.fraction:6.2f}  {f.mean_s:8.2f} ± {f.std_s:6.2f}  {f.median_s:8.2f}  "
                f"{statistics.fmean(f.attempts):9.0f}  {statistics.fmean(f.iterations):11.0f}  "
                f"{'' if speedup is None else f'{speedup:9.2f}×'}{short}"
            )
        lines.append("")
    return "\n".join(lines).rstrip()


def bandwidth_fairness(
    conditions: Sequence[SamplingCondition], bandwidths: Sequence[float] = BANDWIDTHS
) -> dict[str, dict[str, float]]:
    """Held-out log-likelihood of each bandwidth per condition (one group left out at a time):
    whether the chosen bandwidth is a fair fit and not one that flatters biasing."""
    return {
        c.name: {f"{b:g}": held_out_log_likelihood(c.groups, b) for b in bandwidths}
        for c in conditions
    }


def bandwidth_sensitivity(
    robot: Sawyer,
    conditions: Sequence[SamplingCondition],
    bandwidths: Sequence[float] = BANDWIDTHS,
    *,
    count: int = FIG_4_12_COUNT,
    seed: int = 0,
) -> dict[str, dict[str, dict[str, float]]]:
    """One fully biased run per condition and bandwidth: how the biased time depends on it."""
    sensitivity = {}
    for condition in conditions:
        row = {}
        for bandwidth in bandwidths:
            run = run_condition(
                robot,
                condition,
                count=count,
                repeats=1,
                fractions=(1.0,),
                bandwidth=bandwidth,
                seed=seed,
            ).fractions[0]
            row[f"{bandwidth:g}"] = {
                "seconds": run.mean_s,
                "projection_iterations": run.iterations[0],
                "attempts": run.attempts[0],
            }
        sensitivity[condition.name] = row
    return sensitivity
