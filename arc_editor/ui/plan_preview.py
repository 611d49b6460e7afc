"""What a joint path looks like in the editor: its preview timing, its drawn tool path and the
Plan widgets' summary (planning itself runs in :mod:`arc_editor.ui.skill_controller`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from arc_editor.demos.model import Demonstration
from arc_editor.lfd.joint_path import JointPath
from arc_editor.robot import Sawyer
from arc_editor.ui.skill_nodes import COMPLIANT, RED
from arc_editor.ui.state import Node

PLAN_NODE = "/skill/plan"
PREVIEW_RATE_HZ = 60.0
"""States per second when a reconstruction is previewed: its states are evenly spaced already."""
PLAN_JOINT_SPEED = 0.6
"""rad/s of the fastest joint when a planned path is previewed: the reconstruction preview's
pace (0.01 rad interpolation steps at 60 Hz), so both play alike although the planner's states
are up to 5× further apart."""


def path_demonstration(
    path: JointPath, robot: Sawyer, *, name: str, rate_hz: float | None = None
) -> Demonstration:
    """A joint path as a demonstration, so that :class:`Playback` can animate it on the robot.

    ``rate_hz``: one state per tick at that rate (a reconstruction, evenly spaced); ``None``:
    timed by joint distance (see :data:`PLAN_JOINT_SPEED`), for a plan's uneven states. Tool
    poses come from the path when it has them, else from the robot's forward kinematics.
    """
    q = np.asarray(path.q, dtype=float)
    n = len(q)
    if path.position is not None and path.quaternion_wxyz is not None:
        positions, quaternions = path.position, path.quaternion_wxyz
    else:
        positions, quaternions = robot.fk_pose(q)
    if rate_hz is not None:
        times = np.arange(n) / rate_hz
    else:
        steps = np.abs(np.diff(q, axis=0)).max(axis=1) if n > 1 else np.zeros(0)
        times = np.concatenate([[0.0], np.cumsum(np.maximum(steps / PLAN_JOINT_SPEED, 1e-3))])
    return Demonstration(
        times=times,
        q=q,
        positions=positions,
        quaternions_wxyz=quaternions,
        gripper=np.full(n, 0.03),
        applied=[frozenset()] * n,
        metadata={"name": name},
    )


def plan_path_node(positions: ArrayLike, compliant: ArrayLike) -> Node:
    """The planned tool path in the preview path's colours: blue where the state's segment
    constraints hold, red where not."""
    holds = np.asarray(compliant, dtype=bool)
    colors = np.where(holds[:, None], np.array(COMPLIANT), np.array(RED))
    return Node(
        PLAN_NODE,
        "polyline",
        color=COMPLIANT,
        params={
            "points": np.asarray(positions, dtype=float),
            "colors": colors.astype(np.int64),
            "thickness": 4.0,
            "a2f": float(np.mean(holds)) if len(holds) else 0.0,
        },
    )


@dataclass
class PlanSummary:
    """The Plan widgets' state: the run in progress (``running``, ``progress``, ``message``) and
    the last finished plan or loaded trajectory (the rest)."""

    running: bool = False
    progress: float = 0.0
    message: str = ""
    source: str = ""
    """``"plan"`` (planned here), ``"file"`` (a loaded trajectory) or ``""`` (none yet)."""
    success: bool | None = None
    reason: str = ""
    time_s: float = 0.0
    a2f: float = 0.0
    method: str = ""
    sampling: str = ""
    seed: int | None = None
    states: int = 0
    stale: bool = False
    """The skill changed after this plan was shown; its path is no longer the preview."""
    file: str = ""


class Shown(NamedTuple):
    """A planned path that is currently the preview."""

    demo: Demonstration
    path: JointPath
    source: str
    """``"plan"`` or ``"file"``."""


def info_number(info: dict[str, Any], key: str, default: float) -> float:
    """A number from a trajectory file's free-form ``info`` (junk falls back to ``default``)."""
    try:
        value = float(info.get(key, default))
    except (TypeError, ValueError):
        return default
    return value if math.isfinite(value) else default
