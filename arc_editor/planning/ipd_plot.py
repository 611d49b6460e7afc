"""A picture of Domain II plans: the world, its constraints and one planned path per method.

The 1800×1000 px world is drawn as the agent sees it (y grows downward): each constraint's
segments with their ε tube (c2's two lines are the disjoint manifold), the heading target, start
and goal, the gold demonstration, and for each intersection-point method the first successful
plan with its intersection points — so a reader sees CO take the lower c1∩c2 corner or OO hug
the demonstrations.
"""

from __future__ import annotations

import io
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from arc_editor.fileio import atomic_write_bytes

METHOD_COLOURS = {"kf": "C1", "co": "C3", "oo": "C2"}
CONSTRAINT_COLOURS = {"c1": "tab:red", "c2": "tab:green", "c3": "tab:blue"}


def capsule(a: Sequence[float], b: Sequence[float], radius: float) -> NDArray[np.float64]:
    """The outline (M, 2) of all points within ``radius`` of the segment ``a``–``b``."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    direction = b - a
    angle = np.arctan2(direction[1], direction[0]) if np.any(direction) else 0.0
    half = np.linspace(-np.pi / 2, np.pi / 2, 24)
    around_b = b + radius * np.column_stack([np.cos(angle + half), np.sin(angle + half)])
    around_a = a + radius * np.column_stack(
        [np.cos(angle + np.pi + half), np.sin(angle + np.pi + half)]
    )
    return np.vstack([around_b, around_a])


def plot_domain2(
    constraints: Mapping[str, Any],
    plans: Sequence[tuple[str, NDArray[np.float64] | None, NDArray[np.float64] | None]],
    path: str | Path,
    *,
    gold: NDArray[np.float64] | None = None,
    start: Sequence[float] | None = None,
    goal: Sequence[float] | None = None,
    title: str = "",
) -> Path:
    """Save the picture as a PNG; ``plans`` are ``(label, xy path (N, 2) or None for a failed
    plan, its intersection points (K, 2))``."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=(9.0, 5.4), layout="constrained")
    FigureCanvasAgg(figure)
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
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=110)
    return atomic_write_bytes(path, buffer.getvalue())


def plot_domain2_plans(case: Any, trials: Sequence[Any], path: str | Path) -> Path:
    """One plan per method of ``case``'s participant (a success if any, biased first), drawn in
    the 2D world; ``trials`` from :func:`arc_editor.planning.ipd_bench.run_trials` with
    ``keep_paths``."""
    from arc_editor.domains.agent2d import GOAL, START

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
