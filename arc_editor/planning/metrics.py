"""The thesis's Table 4.1 metrics of a planned path: PL, A2S, A2F (success and time are the run's).

* Path length (PL): the summed Euclidean length of the path in task space (tool position in
  metres for the Sawyer, the agent's (x, y) in pixels for Domain II); the joint-space length is
  reported too.
* Adherence to style (A2S): the DTW cost — summed Euclidean distance along the optimal warping
  path (:func:`arc_editor.lfd.alignment.warping_path`) — between the planned task-space curve and
  the gold demonstration's, both resampled to ``A2S_POINTS`` points evenly spaced in arc length,
  so paths are compared by shape rather than by how densely they were sampled or recorded.
* Adherence to function (A2F): the fraction of the densely interpolated path whose states
  satisfy their own segment's constraints (the constraints' Boolean tests, no tolerance).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from arc_editor.lfd.alignment import warping_path

A2S_POINTS = 200


class PathMetrics(NamedTuple):
    path_length: float
    path_length_q: float
    a2s: float | None
    a2f: float


def path_length(points: NDArray[np.float64]) -> float:
    points = np.asarray(points, dtype=float)
    return (
        float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1))) if len(points) > 1 else 0.0
    )


def resample_by_arc_length(points: NDArray[np.float64], count: int) -> NDArray[np.float64]:
    """``count`` points evenly spaced along the polyline ``points`` (repeats collapse)."""
    points = np.asarray(points, dtype=float)
    if len(points) < 2:
        return np.repeat(points[:1], count, axis=0)
    steps = np.linalg.norm(np.diff(points, axis=0), axis=1)
    arc = np.concatenate(([0.0], np.cumsum(steps)))
    if arc[-1] <= 0:
        return np.repeat(points[:1], count, axis=0)
    targets = np.linspace(0.0, arc[-1], count)
    return np.column_stack([np.interp(targets, arc, points[:, d]) for d in range(points.shape[1])])


def dtw_cost(a: NDArray[np.float64], b: NDArray[np.float64]) -> float:
    """Summed Euclidean distance along the optimal DTW warping path of ``a`` and ``b``."""
    path = warping_path(a, b)
    return float(np.sum(np.linalg.norm(a[path[:, 0]] - b[path[:, 1]], axis=1)))


def adherence_to_style(
    planned: NDArray[np.float64], gold: NDArray[np.float64], points: int = A2S_POINTS
) -> float:
    return dtw_cost(resample_by_arc_length(planned, points), resample_by_arc_length(gold, points))


def path_metrics(
    q: NDArray[np.float64],
    task: NDArray[np.float64],
    state_holds: NDArray[np.bool_],
    gold_task: NDArray[np.float64] | None,
) -> PathMetrics:
    return PathMetrics(
        path_length=path_length(task),
        path_length_q=path_length(q),
        a2s=adherence_to_style(task, gold_task) if gold_task is not None else None,
        a2f=float(np.mean(state_holds)) if len(state_holds) else 0.0,
    )
