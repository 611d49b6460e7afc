"""Importers for the CAIRO lab's recordings: cairo-lfd Sawyer demonstrations and cairo_2d_sim.

cairo-lfd files are a JSON list of frames ``{"time", "robot": {...}, "applied_constraints",
"triggered_constraints", "items"}``. Two variants exist in the published data: the cup-pour
repair set stores ``robot.joints`` and ``robot.gripper``; the IPD pouring set stores
``robot.joint_angle`` and ``robot.gripper_position``. Quaternions are (x, y, z, w) in the files
and (w, x, y, z) here. The recorded end-effector pose is kept as the demonstration's pose (it is
what the robot reported); FK of the joints is available through :func:`arc_editor.demos.fk_pose`
to check the two against each other.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from arc_editor.demos._checks import (
    check_times,
    check_unit_quaternions,
    constraint_ids,
    demo_name,
    describe,
    number_column,
    vector_column,
)
from arc_editor.demos.model import Demonstration, TimedFrames
from arc_editor.errors import DemonstrationError
from arc_editor.fileio import read_json

CAIRO_LFD_FORMAT = "cairo-lfd"
CAIRO_2D_FORMAT = "cairo-2d-sim"
JOINT_KEYS: tuple[str, ...] = ("joints", "joint_angle")
"""The two spellings of the joint-angle list, cup_pour_repair and ipd_pouring respectively."""
GRIPPER_KEYS: tuple[str, ...] = ("gripper_position", "gripper")
"""Where the gripper opening (m) lives; ``gripper_position`` wins when both are present."""


def _first_robot(payload: Any) -> dict[str, Any] | None:
    if isinstance(payload, list) and payload and isinstance(payload[0], dict):
        robot = payload[0].get("robot")
        if isinstance(robot, dict):
            return robot
    return None


def is_cairo_lfd(payload: Any) -> bool:
    """Whether parsed JSON looks like a cairo-lfd recording (judged from its first frame)."""
    robot = _first_robot(payload)
    return robot is not None and any(key in robot for key in JOINT_KEYS)


def is_cairo_2d(payload: Any) -> bool:
    """Whether parsed JSON looks like a cairo_2d_sim recording (judged from its first frame)."""
    robot = _first_robot(payload)
    return robot is not None and {"x", "y", "theta"} <= robot.keys()


def _require(mapping: dict[str, Any], key: str, path: Path, where: str, expected: str) -> Any:
    try:
        return mapping[key]
    except KeyError:
        raise DemonstrationError(path, f"{where}.{key}", f"{expected} (key missing)") from None


def _frame_objects(payload: Any, path: Path) -> list[dict[str, Any]]:
    if not isinstance(payload, list):
        raise DemonstrationError(path, "", f"a JSON list of frames (got {type(payload).__name__})")
    if not payload:
        raise DemonstrationError(path, "", "at least one frame (the list of frames is empty)")
    for index, frame in enumerate(payload):
        if not isinstance(frame, dict):
            raise DemonstrationError(
                path, f"frames[{index}]", f"a JSON object (got {describe(frame)})"
            )
    return payload


def demonstration_from_cairo(payload: Any, path: str | Path) -> Demonstration:
    """Build a :class:`Demonstration` from a parsed cairo-lfd file (see the module docstring)."""
    path = Path(path)
    frames = _frame_objects(payload, path)
    first = frames[0].get("robot")
    if not isinstance(first, dict):
        raise DemonstrationError(path, "frames[0].robot", f"a JSON object (got {describe(first)})")
    joint_key = next((key for key in JOINT_KEYS if key in first), JOINT_KEYS[0])
    times: list[Any] = []
    joints: list[Any] = []
    positions: list[Any] = []
    orientations: list[Any] = []
    grippers: list[Any] = []
    applied: list[frozenset[str]] = []
    triggered: list[frozenset[str]] = []
    cache: dict[tuple[Any, ...], frozenset[str]] = {}
    for index, frame in enumerate(frames):
        where = f"frames[{index}]"
        robot = _require(frame, "robot", path, where, "the robot state")
        if not isinstance(robot, dict):
            raise DemonstrationError(
                path, f"{where}.robot", f"a JSON object (got {describe(robot)})"
            )
        times.append(_require(frame, "time", path, where, "a time stamp in seconds"))
        joints.append(_require(robot, joint_key, path, f"{where}.robot", "7 joint angles (rad)"))
        positions.append(_require(robot, "position", path, f"{where}.robot", "[x, y, z] in m"))
        orientations.append(
            _require(robot, "orientation", path, f"{where}.robot", "a quaternion [x, y, z, w]")
        )
        gripper_key = next((key for key in GRIPPER_KEYS if key in robot), None)
        if gripper_key is None:
            raise DemonstrationError(
                path,
                f"{where}.robot.gripper",
                "the gripper opening in m, as 'gripper' or 'gripper_position' (key missing)",
            )
        grippers.append(robot[gripper_key])
        applied.append(
            constraint_ids(
                _require(frame, "applied_constraints", path, where, "a list of constraint ids"),
                path,
                f"{where}.applied_constraints",
                cache,
            )
        )
        # Older recordings have no trigger annotations: no trigger fired.
        triggered.append(
            constraint_ids(
                frame.get("triggered_constraints", []),
                path,
                f"{where}.triggered_constraints",
                cache,
            )
        )

    time_array = number_column(times, path, lambda i: f"frames[{i}].time")
    check_times(time_array, path, lambda i: f"frames[{i}].time")
    q = vector_column(joints, 7, path, lambda i: f"frames[{i}].robot.{joint_key}", "joint angles")
    position_array = vector_column(positions, 3, path, lambda i: f"frames[{i}].robot.position")
    xyzw = vector_column(orientations, 4, path, lambda i: f"frames[{i}].robot.orientation")
    check_unit_quaternions(xyzw, path, lambda i: f"frames[{i}].robot.orientation")
    gripper = number_column(grippers, path, lambda i: f"frames[{i}].robot.gripper")
    metadata: dict[str, Any] = {
        "name": demo_name(path),
        "source": str(path),
        "file": str(path),
        "format": CAIRO_LFD_FORMAT,
        "robot": "sawyer",
        "scene": None,
        "time_offset": float(time_array[0]),
        "joint_key": joint_key,
        "pose_source": "recorded",
    }
    return Demonstration(
        times=time_array,
        q=q,
        positions=position_array,
        quaternions_wxyz=np.ascontiguousarray(xyzw[:, [3, 0, 1, 2]]),
        gripper=gripper,
        applied=applied,
        triggered=triggered,
        metadata=metadata,
    )


def load_cairo_demonstration(path: str | Path) -> Demonstration:
    """Read a cairo-lfd recording (``.json`` or ``.json.gz``)."""
    path = Path(path)
    return demonstration_from_cairo(read_json(path, error=DemonstrationError), path)


@dataclass(eq=False)
class Demo2D(TimedFrames):
    """A cairo_2d_sim demonstration of the planar holonomic agent (thesis Domain II).

    Not a Sawyer demonstration: ``xy`` (N, 2) is in pixels of the 1800×1000 world (y grows
    downward) and ``theta`` (N,) in degrees, both as recorded; ``times`` (N,) seconds on the
    wall clock (Unix time; ~37 % of consecutive stamps repeat); ``applied`` per frame the set
    of constraint names (``"c1"``…``"c3"``) whose flag is true.
    """

    times: NDArray[np.float64]
    xy: NDArray[np.float64]
    theta: NDArray[np.float64]
    applied: list[frozenset[str]]
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        n = len(self.times)
        shapes = {
            "xy": (self.xy.shape, (n, 2)),
            "theta": (self.theta.shape, (n,)),
            "applied": ((len(self.applied),), (n,)),
        }
        self._check_shapes(shapes)

    @property
    def q(self) -> NDArray[np.float64]:
        """The agent's state per frame (N, 3): x px, y px, θ deg — what DTW aligns (read-only)."""
        state = np.column_stack([self.xy, self.theta])
        state.flags.writeable = False
        return state


def demo2d_from_frames(payload: Any, path: str | Path) -> Demo2D:
    """Build a :class:`Demo2D` from a parsed cairo_2d_sim file."""
    path = Path(path)
    frames = _frame_objects(payload, path)
    times: list[Any] = []
    xs: list[Any] = []
    ys: list[Any] = []
    thetas: list[Any] = []
    applied: list[frozenset[str]] = []
    cache: dict[tuple[tuple[Any, Any], ...], frozenset[str]] = {}
    for index, frame in enumerate(frames):
        where = f"frames[{index}]"
        robot = _require(frame, "robot", path, where, "the agent state {time, x, y, theta}")
        if not isinstance(robot, dict):
            raise DemonstrationError(
                path, f"{where}.robot", f"a JSON object (got {describe(robot)})"
            )
        times.append(_require(robot, "time", path, f"{where}.robot", "a time stamp in seconds"))
        xs.append(_require(robot, "x", path, f"{where}.robot", "x in pixels"))
        ys.append(_require(robot, "y", path, f"{where}.robot", "y in pixels"))
        thetas.append(_require(robot, "theta", path, f"{where}.robot", "a heading in degrees"))
        flags = _require(frame, "applied_constraints", path, where, 'flags {"c1": bool, ...}')
        if not isinstance(flags, dict):
            raise DemonstrationError(
                path,
                f"{where}.applied_constraints",
                f'flags {{"c1": bool, ...}} (got {describe(flags)})',
            )
        for name, value in flags.items():
            if type(value) is not bool:  # checked before the cache: 1 == True as a dict key
                raise DemonstrationError(
                    path,
                    f"{where}.applied_constraints.{name}",
                    f"true or false (got {describe(value)})",
                )
        key = tuple(flags.items())
        ids = cache.get(key)
        if ids is None:
            ids = cache[key] = frozenset(name for name, value in flags.items() if value)
        applied.append(ids)
    time_array = number_column(times, path, lambda i: f"frames[{i}].robot.time")
    check_times(time_array, path, lambda i: f"frames[{i}].robot.time")
    x = number_column(xs, path, lambda i: f"frames[{i}].robot.x")
    y = number_column(ys, path, lambda i: f"frames[{i}].robot.y")
    theta = number_column(thetas, path, lambda i: f"frames[{i}].robot.theta")
    metadata: dict[str, Any] = {
        "name": demo_name(path),
        "source": str(path),
        "file": str(path),
        "format": CAIRO_2D_FORMAT,
        "time_offset": float(time_array[0]),
    }
    return Demo2D(
        times=time_array,
        xy=np.column_stack([x, y]),
        theta=theta,
        applied=applied,
        metadata=metadata,
    )


def load_2d_demonstration(path: str | Path) -> Demo2D:
    """Read a cairo_2d_sim recording (``.json`` or ``.json.gz``)."""
    path = Path(path)
    payload = read_json(path, error=DemonstrationError)
    if is_cairo_lfd(payload):
        raise DemonstrationError(
            path,
            "frames[0].robot",
            "a cairo_2d_sim frame with time, x, y, theta (this is a Sawyer cairo-lfd "
            "recording: read it with load_demonstration)",
        )
    return demo2d_from_frames(payload, path)
