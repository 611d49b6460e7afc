r"""Scripted motion through timed key poses: the one spline helper of the scripted demonstrators.

Two scripts turn key poses into a dense tool path: the pouring demonstrator
(:mod:`arc_editor.demogen`) and the scripted tong paths (:mod:`arc_editor.teleop.tong_script`).
Both interpolate the same way (:class:`KeyPoses`):

* **position** — PCHIP (``scipy.interpolate.PchipInterpolator``), a C¹ piecewise cubic Hermite
  spline whose slopes are chosen so that each coordinate stays monotone between keys: a hold (two
  keys at one position, a grasp) stays put and a descent onto a key does not undershoot it, which
  a ``CubicSpline`` would (it overshoots at every change of direction);
* **orientation** — slerp between consecutive keys (``scipy.spatial.transform.Slerp``),
  :math:`R(t) = R_k \exp\big(u \log(R_k^{-1} R_{k+1})\big)`, :math:`u = (t - t_k)/(t_{k+1} - t_k)`:
  constant angular velocity per segment, the shortest arc.

:func:`frame_pose` is the other direction: the pose at one instant between recorded frames
(piecewise linear position, slerp orientation), as the teleoperation loop reads a tong path at its
own rate. It keeps its hand-written slerp: scipy's ``Slerp`` differs in the last bits, and it
would change every recorded joint trajectory, and building one per call costs more than the maths.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import PchipInterpolator
from scipy.spatial.transform import Rotation, Slerp

from arc_editor.geometry import from_rotation


class MotionSamples(NamedTuple):
    """The path at the sample times: positions (N, 3) and rotations (N)."""

    positions: NDArray[np.float64]
    rotations: Rotation

    @property
    def quaternions_wxyz(self) -> NDArray[np.float64]:
        """The orientations as (N, 4) quaternions, :math:`w \\ge 0`."""
        return from_rotation(self.rotations)


class KeyPoses:
    """Timed key poses of a script and the smooth path through them (module docstring).

    Attributes:
        times: key times (K,), strictly increasing (s).
        positions: key positions (K, 3).
        rotations: key orientations (K).
    """

    def __init__(self, times: ArrayLike, positions: ArrayLike, rotations: Rotation) -> None:
        self.times = np.asarray(times, dtype=float)
        self.positions = np.asarray(positions, dtype=float)
        self.rotations = rotations

    def sample(self, times: ArrayLike) -> MotionSamples:
        """Positions (PCHIP) and orientations (slerp) at ``times`` (within the key times)."""
        return MotionSamples(
            PchipInterpolator(self.times, self.positions)(times),
            Slerp(self.times, self.rotations)(times),
        )

    def key_index(self, times: ArrayLike) -> NDArray[np.intp]:
        """Per time, the index of the last key at or before it (0 before the first): the key
        whose discrete values (gripper, applied constraints) hold then."""
        index = np.searchsorted(self.times, times, side="right") - 1
        return np.clip(index, 0, len(self.times) - 1)


def slerp(q0: NDArray[np.float64], q1: NDArray[np.float64], u: float) -> NDArray[np.float64]:
    """Shortest-arc spherical interpolation of two unit wxyz quaternions,
    :math:`\\frac{\\sin((1-u)\\theta)\\, q_0 + \\sin(u\\theta)\\, q_1}{\\sin\\theta}`,
    :math:`\\cos\\theta = |q_0 \\cdot q_1|`; normalised lerp when they nearly coincide."""
    dot = float(q0 @ q1)
    if dot < 0.0:
        q1, dot = -q1, -dot
    if dot > 0.9995:  # nearly equal: lerp is exact to float precision and avoids 0/0
        out = q0 + u * (q1 - q0)
        return out / np.linalg.norm(out)
    theta = math.acos(min(dot, 1.0))
    sin = math.sin(theta)
    return (math.sin((1.0 - u) * theta) * q0 + math.sin(u * theta) * q1) / sin


def frame_pose(
    times: NDArray[np.float64],
    positions: NDArray[np.float64],
    quaternions_wxyz: NDArray[np.float64],
    t: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64], int]:
    """The pose at time ``t`` (clamped to the frames) between recorded frames: linear position,
    :func:`slerp` orientation; and the index of the frame whose held values apply (the last one
    at or before ``t``).

    Raises:
        ValueError: ``t`` is not finite.
    """
    if not math.isfinite(t):
        raise ValueError(f"interpolation time must be finite, got {t!r}")
    t = min(max(float(t), float(times[0])), float(times[-1]))
    index = int(np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 2))
    u = (t - times[index]) / (times[index + 1] - times[index])
    if u >= 1.0:
        index, u = index + 1, 0.0
        if index == len(times) - 1:
            return positions[-1].copy(), quaternions_wxyz[-1].copy(), index
    position = positions[index] + u * (positions[index + 1] - positions[index])
    quat = slerp(quaternions_wxyz[index], quaternions_wxyz[index + 1], u)
    return position, quat, index
