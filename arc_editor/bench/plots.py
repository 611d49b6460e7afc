"""Every figure the benchmarks draw: the Domain I sampling curve and the Domain II world.

matplotlib is an optional extra (``pip install "arc-editor[plots]"``) imported only when a
figure is drawn, so the rest of the project runs without it; :func:`require_matplotlib` lets a
command stop before its runs, not after, when it is missing.
"""

from __future__ import annotations

import importlib
import io
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from arc_editor.bench.thesis import FIG_4_12_TRENDS
from arc_editor.domains.agent2d import GOAL, START, LineConstraint2D
from arc_editor.errors import ArcEditorError
from arc_editor.fileio import atomic_write_bytes

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from arc_editor.bench.ipd import Case, Trial
    from arc_editor.bench.sampling import ConditionResult

INSTALL_HINT = 'pip install "arc-editor[plots]"'
METHOD_COLOURS = {"kf": "C1", "co": "C3", "oo": "C2"}
CONSTRAINT_COLOURS = {"c1": "tab:red", "c2": "tab:green", "c3": "tab:blue"}


def require_matplotlib() -> None:
    """Raise an :class:`ArcEditorError` naming the extra to install when matplotlib is absent."""
    try:
        for module in ("matplotlib.figure", "matplotlib.backends.backend_agg"):
            importlib.import_module(module)
    except ImportError as exc:
        raise ArcEditorError(
            f"drawing a plot needs matplotlib, an optional extra ({exc}): {INSTALL_HINT}"
        ) from None


def _figure(figsize: tuple[float, float]) -> Figure:
    """A figure on the Agg canvas (no pyplot, no display, thread-safe)."""
    require_matplotlib()
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(figure)
    return figure


def _save_png(figure: Figure, path: str | Path) -> Path:
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=110)
    return atomic_write_bytes(path, buffer.getvalue())


# --------------------------------------------------------------------------- Domain I


def plot_sampling_curve(results: Sequence[ConditionResult], path: str | Path) -> Path:
    """Mean time with a ±σ band (gray, as Fig. 4.12) against the biased fraction, per panel."""
    figure = _figure((5.0 * len(results), 4.0))
    axes = figure.subplots(1, len(results), squeeze=False)[0]
    for panel, (ax, result) in enumerate(zip(axes, results, strict=True)):
        x = np.array([f.fraction for f in result.fractions])
        mean = np.array([f.mean_s for f in result.fractions])
        std = np.array([f.std_s for f in result.fractions])
        ax.fill_between(x, mean - std, mean + std, color="0.75", label="± σ")
        ax.plot(x, mean, "o-", color="C0", label="mean")
        ax.plot(x, [f.median_s for f in result.fractions], "x", color="C3", label="median")
        letter = "abcdefgh"[panel % 8]
        thesis = FIG_4_12_TRENDS.get(result.condition.name, "")
        ax.set_title(
            f"({letter}) {result.condition.name}: KDE of {result.condition.demo_kind}\n{thesis}",
            fontsize=9,
        )
        ax.set_xlabel("fraction of seeds from the demonstration KDE")
        ax.set_ylabel(f"time to {result.count} satisfying configurations (s)")
        ax.set_xlim(-0.02, 1.02)
        ax.set_ylim(bottom=0.0)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right")
    return _save_png(figure, path)


# --------------------------------------------------------------------------- Domain II


def plot_domain2(
    constraints: Mapping[str, LineConstraint2D],
    plans: Sequence[tuple[str, NDArray[np.float64] | None, NDArray[np.float64] | None]],
    path: str | Path,
    *,
    gold: NDArray[np.float64] | None = None,
    start: Sequence[float] | None = None,
    goal: Sequence[float] | None = None,
    title: str = "",
) -> Path:
    """Save the picture as a PNG; ``plans`` are ``(label, xy path (N, 2) or None for a failed
    plan, its intersection points (K, 2))``.

    The 1800×1000 px world is drawn as the agent sees it (y grows downward): each constraint's
    segments with their ε tube (c2's two lines are the disjoint manifold), the heading target,
    start and goal, the gold demonstration, and each plan with its intersection points — so a
    reader sees CO take the lower c1∩c2 corner or OO hug the demonstrations.
    """
    figure = _figure((9.0, 5.4))
    ax = figure.subplots()
    for name, constraint in constraints.items():
        colour = CONSTRAINT_COLOURS.get(name, "0.4")
        for k, ((x1, y1), (x2, y2)) in enumerate(constraint.segments):
            width = 2 * constraint.tolerance_px
            ax.plot(
                [x1, x2],
                [y1, y2],
                color=colour,
                lw=width * 0.36,
                alpha=0.15,
                solid_capstyle="round",
            )
            ax.plot(
                [x1, x2],
                [y1, y2],
                color=colour,
                lw=1.5,
                label=f"{name} (±{constraint.tolerance_px:.0f} px)" if k == 0 else None,
            )
        if constraint.heading_target is not None:
            ax.plot(*constraint.heading_target, "kx", ms=12, mew=2, label=f"{name} heading target")
    if gold is not None:
        ax.plot(gold[:, 0], gold[:, 1], color="0.5", lw=1, ls="--", label="gold demonstration")
    for label, xy, nodes in plans:
        colour = METHOD_COLOURS.get(label.split()[0].lower(), "C0")
        if xy is not None:
            ax.plot(xy[:, 0], xy[:, 1], color=colour, lw=2, label=label)
        if nodes is not None and len(nodes):
            marker, extra = ("o", {}) if xy is not None else ("X", {"label": label})
            ax.plot(nodes[:, 0], nodes[:, 1], marker, color=colour, ms=7, mec="k", **extra)
    for point, text in ((start, "start"), (goal, "goal")):
        if point is not None:
            ax.plot(point[0], point[1], "k^", ms=9)
            ax.annotate(text, (point[0], point[1]), xytext=(6, 6), textcoords="offset points")
    ax.set_xlim(0, 1800)
    ax.set_ylim(1000, 0)  # y grows downward, as in the simulator
    ax.set_aspect("equal")
    ax.set_xlabel("x (px)")
    ax.set_ylabel("y (px, downward)")
    ax.set_title(title, fontsize=10)
    ax.legend(loc="lower right", fontsize=7, ncol=2)
    ax.grid(alpha=0.2)
    return _save_png(figure, path)


def plot_domain2_plans(case: Case, trials: Sequence[Trial], path: str | Path) -> Path:
    """One plan per method of ``case``'s participant (a success if any, biased first), drawn in
    the 2D world; ``trials`` from :func:`arc_editor.bench.ipd.run_trials` with ``keep_paths``."""
    plans = []
    for method in ("oo", "kf", "co"):
        mine = [
            t for t in trials if t.participant == case.participant and t.condition.method == method
        ]
        mine.sort(key=lambda t: (not t.success, t.condition.sampling != "biased", t.seed))
        if mine:
            t = mine[0]
            outcome = "" if t.success else ", failed: its intersection points"
            label = f"{method.upper()} ({t.condition.sampling}, seed {t.seed}{outcome})"
            plans.append((label, t.task_path, t.nodes))
    return plot_domain2(
        case.problem.space.constraints,
        plans,
        path,
        gold=case.gold,
        start=START,
        goal=GOAL,
        title=f"Domain II, {case.participant}: one plan per intersection-point method",
    )
