"""Fixed-rate resampling of a demonstration: what a fixed-``fps`` dataset (LeRobot) needs.

Real recordings are irregular (the cup-pour repair demos: 0.6–85 ms between frames), while a
LeRobot dataset has one ``fps`` and frame ``k`` at ``timestamp = k / fps``. A demonstration is
resampled at the times ``t_k = t_0 + k / fps`` for ``k = 0 … ⌊(t_end − t_0)·fps⌋`` (never
beyond its last frame, so nothing is extrapolated):

- joints ``q`` and the gripper: linear interpolation between the recorded frames around
  ``t_k``: ``x(t) = x_i + (t − t_i)/(t_{i+1} − t_i) · (x_{i+1} − x_i)``;
- the tool position: linear in the same way;
- the tool orientation: spherical linear interpolation (slerp) of the recorded unit
  quaternions, ``q(t) = q_i (q_i⁻¹ q_{i+1})^u`` with ``u`` the same fraction — the shortest
  rotation between the two frames at constant angular rate (scipy's ``Slerp``); written with
  ``w ≥ 0`` (:func:`arc_editor.geometry.positive_w`);
- the applied constraints (ids, a set per frame): those of the *nearest* recorded frame in time
  (a tie goes to the earlier frame): a set cannot be interpolated, and the nearest frame keeps
  each constraint's span within half a sample of where it was recorded.

A repeated time stamp (allowed in a demonstration) keeps the *last* frame recorded at that
instant: interpolation needs strictly increasing times, and the last frame is the state the
arm was in when the clock moved on. Pure numpy/scipy; part of the headless core.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation, Slerp

from arc_editor.demos.model import ConstraintIds, Demonstration
from arc_editor.errors import ParameterError
from arc_editor.geometry import from_rotation, positive_w, to_rotation

MAX_FPS = 10_000.0
"""Highest ``fps`` accepted (a typo such as ``--fps 2e9`` would allocate without bound)."""

TIME_EPSILON = 1e-9
"""Slack (s) when deciding whether ``t_0 + k/fps`` still lies within the recording: float
rounding of a demo recorded at exactly ``fps`` must not drop its last frame."""


class Resampled(NamedTuple):
    """A demonstration at a fixed rate: M frames at ``timestamps = k / fps``."""

    fps: float
    timestamps: NDArray[np.float64]
    """(M,) seconds from the first frame, ``k / fps``."""
    times: NDArray[np.float64]
    """(M,) the same instants on the recording's own clock, ``t_0 + k / fps``."""
    q: NDArray[np.float64]
    """(M, 7) joints, linearly interpolated."""
    gripper: NDArray[np.float64]
    """(M,) gripper opening, linearly interpolated."""
    positions: NDArray[np.float64]
    """(M, 3) tool positions, linearly interpolated."""
    quaternions_wxyz: NDArray[np.float64]
    """(M, 4) tool orientations, slerped, ``w ≥ 0``."""
    applied: list[ConstraintIds]
    """Per frame, the applied constraint ids of the nearest recorded frame."""
    nearest: NDArray[np.int64]
    """(M,) index (into the demonstration) of the recorded frame the constraints came from."""

    @property
    def n_frames(self) -> int:
        return len(self.timestamps)


def check_fps(fps: float) -> float:
    """``fps`` as a float in (0, :data:`MAX_FPS`], else :class:`ParameterError`."""
    value = float(fps)
    if not math.isfinite(value) or not 0.0 < value <= MAX_FPS:
        raise ParameterError(f"fps must be in (0, {MAX_FPS:g}] frames per second (got {fps!r})")
    return value


def sample_times(start: float, end: float, fps: float) -> NDArray[np.float64]:
    """Offsets ``k / fps`` (s) of every sample from ``start`` that does not pass ``end``."""
    fps = check_fps(fps)
    count = math.floor((end - start) * fps + TIME_EPSILON) + 1
    return np.arange(max(count, 1), dtype=np.float64) / fps


def distinct_times(times: NDArray[np.float64]) -> NDArray[np.int64]:
    """Indices of the frames kept for interpolation: the last of every run of equal times."""
    times = np.asarray(times, dtype=float)
    if len(times) == 0:
        return np.zeros(0, dtype=np.int64)
    last_of_run = np.append(np.diff(times) > 0, True)
    return np.flatnonzero(last_of_run).astype(np.int64)


def nearest_frames(source: NDArray[np.float64], targets: NDArray[np.float64]) -> NDArray[np.int64]:
    """For each target time, the index of the nearest source time (ties: the earlier one).

    ``source`` is strictly increasing.
    """
    right = np.clip(np.searchsorted(source, targets, side="left"), 0, len(source) - 1)
    left = np.clip(right - 1, 0, len(source) - 1)
    choose_left = np.abs(targets - source[left]) <= np.abs(source[right] - targets)
    return np.where(choose_left, left, right).astype(np.int64)


def slerp(
    times: NDArray[np.float64], quaternions_wxyz: NDArray[np.float64], at: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Slerp of unit quaternions (wxyz) recorded at strictly increasing ``times``, ``w ≥ 0``."""
    if len(times) == 1:
        return np.repeat(positive_w(quaternions_wxyz[:1]), len(at), axis=0)
    interpolator = Slerp(times, to_rotation(quaternions_wxyz))
    rotations: Rotation = interpolator(np.clip(at, times[0], times[-1]))
    return positive_w(from_rotation(rotations))


def resample(demo: Demonstration, fps: float) -> Resampled:
    """``demo`` at ``fps`` frames per second (see the module docstring for each column)."""
    fps = check_fps(fps)
    if demo.n_frames == 0:
        raise ParameterError(f"demonstration {demo.name!r} has no frames to resample")
    keep = distinct_times(demo.times)
    source = np.asarray(demo.times, dtype=float)[keep]
    offsets = sample_times(float(source[0]), float(source[-1]), fps)
    at = source[0] + offsets
    if len(source) == 1:
        at = np.full_like(offsets, source[0])

    def linear(values: NDArray[np.float64]) -> NDArray[np.float64]:
        kept = np.asarray(values, dtype=float)[keep]
        if kept.ndim == 1:
            return np.interp(at, source, kept)
        return np.stack([np.interp(at, source, kept[:, j]) for j in range(kept.shape[1])], axis=1)

    nearest = keep[nearest_frames(source, at)]
    return Resampled(
        fps=fps,
        timestamps=offsets,
        times=at,
        q=linear(demo.q),
        gripper=linear(demo.gripper),
        positions=linear(demo.positions),
        quaternions_wxyz=slerp(source, np.asarray(demo.quaternions_wxyz, float)[keep], at),
        applied=[demo.applied[int(i)] for i in nearest],
        nearest=nearest,
    )


def multi_hot(applied: list[ConstraintIds], ids: list[str]) -> NDArray[np.uint8]:
    """(N, len(ids)) 0/1 matrix: column ``j`` is 1 where constraint ``ids[j]`` is applied."""
    column = {cid: j for j, cid in enumerate(ids)}
    hot = np.zeros((len(applied), len(ids)), dtype=np.uint8)
    for row, frame in enumerate(applied):
        for cid in frame:
            hot[row, column[cid]] = 1
    return hot
