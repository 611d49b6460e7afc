"""Timed tong poses: the file that drives the teleoperation loop without a browser.

A tong path is what a person holding the instrumented tong would have produced: the pose of the
tong (the target of the ``right_hand`` tool frame, robot base frame), the gripper button and the
constraint-assist toggles, sampled at a fixed rate. File format (``scenes/tong/<task>.json``)::

    {"schema": "arc-editor/tong-path", "version": 1, "scene": "mailbox", "rate_hz": 50.0,
     "metadata": {...},                       # optional: task, seed, noise, description
     "frames": {"time": [N], "position": [[3] * N], "quaternion_wxyz": [[4] * N],
                "gripper_open": [bool * N], "toggles": [[constraint ids] * N]}}

``toggles[i]`` lists the constraint ids whose assist button was pressed at frame ``i`` (each press
flips it; all start off), the way a demonstrator switches assist on before posting and off after.

This module reads, validates, writes and interpolates tong paths;
:func:`arc_editor.teleop.tong_script.scripted_tong_path` writes them for the three thesis tasks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from arc_editor.constraints.annotation import toggle_applied
from arc_editor.errors import InputFileError
from arc_editor.fileio import atomic_write_json, read_json
from arc_editor.geometry import is_unit_norm
from arc_editor.paths import SCENES_DIR
from arc_editor.scripted_motion import frame_pose
from arc_editor.validation import expect_column

SCHEMA = "arc-editor/tong-path"
VERSION = 1
DEFAULT_RATE_HZ = 50.0
MAX_DURATION_S = 3600.0
"""Longest tong path, first to last frame. The thesis's demonstrations last 15–60 s; an hour is
already 720 000 IK steps at the 200 Hz loop rate, and a longer path is a unit error (times in
ms or ns: ×10⁹ asked the loop for 2.9 TiB of step buffers)."""
MAX_LOOP_STEPS = 10_000_000
"""Most IK steps one run of a tong path may take (duration × loop rate): every step keeps a
pose, an error and a timing, ~100 bytes, so this is ~1 GB at most."""
MAX_POSITION_M = 10.0
"""Largest tong coordinate (m, robot base frame). The Sawyer reaches 1.26 m, so a position
beyond 10 m is a unit error (mm for m), not a pose to follow."""


class TongPathError(InputFileError):
    """A tong path file is malformed (names the file and the key path)."""


@dataclass(eq=False)
class TongPath:
    """A timed tong pose sequence (N frames); see the module docstring for the meaning."""

    scene: str
    rate_hz: float
    time: NDArray[np.float64]
    position: NDArray[np.float64]
    quaternion_wxyz: NDArray[np.float64]
    gripper_open: NDArray[np.bool_]
    toggles: list[tuple[str, ...]]
    metadata: dict[str, Any] = field(default_factory=dict)

    @property
    def n_frames(self) -> int:
        return len(self.time)

    @property
    def duration(self) -> float:
        return float(self.time[-1] - self.time[0])

    def applied(self) -> list[frozenset[str]]:
        """The constraint ids whose assist is on at each frame (toggles applied in order)."""
        return toggle_applied([frozenset(pressed) for pressed in self.toggles])

    def active(self, constraint_id: str) -> NDArray[np.bool_]:
        """Per frame: whether the assist of ``constraint_id`` is on."""
        return np.array([constraint_id in ids for ids in self.applied()], dtype=bool)

    def to_json(self) -> dict[str, Any]:
        return {
            "schema": SCHEMA,
            "version": VERSION,
            "scene": self.scene,
            "rate_hz": float(self.rate_hz),
            "metadata": dict(self.metadata),
            "frames": {
                "time": self.time.tolist(),
                "position": self.position.tolist(),
                "quaternion_wxyz": self.quaternion_wxyz.tolist(),
                "gripper_open": [bool(v) for v in self.gripper_open],
                "toggles": [list(ids) for ids in self.toggles],
            },
        }


# --------------------------------------------------------------------------- validation


def _fail(path: Path | None, field_name: str, expected: str) -> TongPathError:
    return TongPathError(path, field_name, expected)


def _fits_float(value: int) -> bool:
    """JSON integers are unbounded; 10**400 would be an ``OverflowError`` in ``float()``."""
    try:
        float(value)
    except OverflowError:
        return False
    return True


def _numbers(
    rows: list[Any], width: int | None, path: Path | None, key: str
) -> NDArray[np.float64]:
    """A float array of ``rows`` ((N,) or (N, width)); the first bad entry is named."""
    for index, row in enumerate(rows):
        values = [row] if width is None else row
        if width is not None and (not isinstance(row, list) or len(row) != width):
            raise _fail(path, f"frames.{key}[{index}]", f"a list of {width} numbers (got {row!r})")
        for value in values:
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise _fail(path, f"frames.{key}[{index}]", f"finite numbers (got {row!r})")
            if isinstance(value, int) and not _fits_float(value):
                raise _fail(
                    path, f"frames.{key}[{index}]", "finite numbers (got an integer beyond 1e308)"
                )
    array = np.asarray(rows, dtype=float)
    finite = np.isfinite(array) if width is None else np.isfinite(array).all(axis=1)
    if not finite.all():
        index = int(np.argmin(finite))
        raise _fail(path, f"frames.{key}[{index}]", f"finite numbers (got {rows[index]!r})")
    return array


def tong_path_from_json(payload: Any, path: str | Path | None = None) -> TongPath:
    """Validate a parsed tong path file; errors name the file and the key path."""
    where = None if path is None else Path(path)
    if not isinstance(payload, dict):
        raise _fail(where, "", "a tong path object {schema, version, scene, rate_hz, frames}")
    if payload.get("schema") != SCHEMA:
        raise _fail(where, "schema", f"{SCHEMA!r} (got {payload.get('schema')!r})")
    if payload.get("version") != VERSION:
        raise _fail(where, "version", f"{VERSION} (got {payload.get('version')!r})")
    known = ("schema", "version", "scene", "rate_hz", "metadata", "frames")
    for key in payload:
        if key not in known:
            raise _fail(where, key, f"unknown key; known keys: {', '.join(known)}")
    scene = payload.get("scene")
    if not isinstance(scene, str) or not scene:
        raise _fail(where, "scene", f"a scene name or path (got {scene!r})")
    rate = payload.get("rate_hz")
    if isinstance(rate, bool) or not isinstance(rate, int | float) or not rate > 0:
        raise _fail(where, "rate_hz", f"a positive number of frames per second (got {rate!r})")
    if (isinstance(rate, int) and not _fits_float(rate)) or not math.isfinite(rate):
        raise _fail(where, "rate_hz", "a finite positive number (got one beyond 1e308)")
    metadata = payload.get("metadata", {})
    if not isinstance(metadata, dict):
        raise _fail(where, "metadata", "a JSON object")
    frames = payload.get("frames")
    if not isinstance(frames, dict):
        raise _fail(where, "frames", "a JSON object of columns")
    for key in frames:
        if key not in ("time", "position", "quaternion_wxyz", "gripper_open", "toggles"):
            raise _fail(where, f"frames.{key}", "unknown column")
    raw_time = expect_column(frames, "time", None, where, TongPathError)
    n = len(raw_time)
    if n < 2:
        raise _fail(where, "frames.time", f"at least 2 frames (got {n})")
    time = _numbers(raw_time, None, where, "time")
    steps = np.diff(time)
    if np.any(steps <= 0):
        index = int(np.argmax(steps <= 0)) + 1
        raise _fail(
            where,
            f"frames.time[{index}]",
            f"strictly increasing times (got {time[index]!r} s after {time[index - 1]!r} s)",
        )
    duration = float(time[-1] - time[0])
    if not duration <= MAX_DURATION_S:  # also inf: finite times far apart can overflow
        raise _fail(
            where,
            "frames.time",
            f"at most {MAX_DURATION_S:g} s from the first to the last frame (got {duration:.6g} s;"
            " are the times in seconds?)",
        )
    position = _numbers(
        expect_column(frames, "position", n, where, TongPathError), 3, where, "position"
    )
    far = np.flatnonzero(np.abs(position).max(axis=1) > MAX_POSITION_M)
    if far.size:
        index = int(far[0])
        raise _fail(
            where,
            f"frames.position[{index}]",
            f"coordinates within ±{MAX_POSITION_M:g} m of the robot base (got "
            f"{position[index].tolist()}; are they in metres?)",
        )
    quats = _numbers(
        expect_column(frames, "quaternion_wxyz", n, where, TongPathError),
        4,
        where,
        "quaternion_wxyz",
    )
    norms = np.linalg.norm(quats, axis=1)
    bad = np.flatnonzero(~is_unit_norm(norms))
    if bad.size:
        index = int(bad[0])
        raise _fail(
            where,
            f"frames.quaternion_wxyz[{index}]",
            f"a unit quaternion (w, x, y, z) (got norm {norms[index]:.6g})",
        )
    gripper = expect_column(frames, "gripper_open", n, where, TongPathError)
    for index, value in enumerate(gripper):
        if not isinstance(value, bool):
            raise _fail(where, f"frames.gripper_open[{index}]", f"true or false (got {value!r})")
    toggles: list[tuple[str, ...]] = []
    for index, ids in enumerate(expect_column(frames, "toggles", n, where, TongPathError)):
        if not isinstance(ids, list) or not all(isinstance(i, str) and i for i in ids):
            raise _fail(
                where, f"frames.toggles[{index}]", f"a list of constraint ids (got {ids!r})"
            )
        if len(set(ids)) != len(ids):
            raise _fail(where, f"frames.toggles[{index}]", f"each id at most once (got {ids!r})")
        toggles.append(tuple(ids))
    return TongPath(
        scene=scene,
        rate_hz=float(rate),
        time=time,
        position=position,
        # renormalise only what is not unit already, so save → load is exact
        quaternion_wxyz=np.where(
            np.abs(norms - 1.0)[:, None] > 1e-12, quats / norms[:, None], quats
        ),
        gripper_open=np.array(gripper, dtype=bool),
        toggles=toggles,
        metadata=dict(metadata),
    )


def loop_steps(tong: TongPath, rate_hz: float, source: str | Path | None = None) -> int:
    """How many IK steps following ``tong`` at ``rate_hz`` takes; :class:`TongPathError` (naming
    ``source`` and ``frames.time``) beyond :data:`MAX_LOOP_STEPS`, before anything is allocated."""
    span = tong.duration * rate_hz  # steps after the first
    if not (math.isfinite(span) and span < MAX_LOOP_STEPS):
        raise TongPathError(
            source,
            "frames.time",
            f"a path the loop can follow: {tong.duration:.6g} s at {rate_hz:g} Hz is "
            f"{span:.3g} IK steps, more than the limit of {MAX_LOOP_STEPS:,} (shorten the path "
            "or lower the rate)",
        )
    return int(span + 1e-9) + 1


def load_tong_path(path: str | Path) -> TongPath:
    """Read and validate a tong path file (:class:`TongPathError` on any defect)."""
    return tong_path_from_json(read_json(path, error=TongPathError), path)


def save_tong_path(tong: TongPath, path: str | Path) -> Path:
    """Write ``tong`` atomically; what is written loads back identical."""
    return atomic_write_json(path, tong.to_json(), indent=None)


# --------------------------------------------------------------------------- interpolation


def interpolate(path: TongPath, t: float) -> tuple[NDArray[np.float64], NDArray[np.float64], bool]:
    """The tong pose at time ``t`` (clamped to the path): linear position, slerp orientation
    (:func:`arc_editor.scripted_motion.frame_pose`).

    The gripper button holds its value until the next frame (a button does not interpolate).
    """
    position, quat, index = frame_pose(path.time, path.position, path.quaternion_wxyz, t)
    return position, quat, bool(path.gripper_open[index])


def tong_path_file(task: str) -> Path:
    """The shipped tong path of ``task``: ``scenes/tong/<task>.json``."""
    return SCENES_DIR / "tong" / f"{task}.json"


def builtin_tong_paths() -> list[str]:
    """Tasks with a shipped tong path (what :func:`resolve_tong_path` accepts as a name)."""
    return sorted(path.stem for path in (SCENES_DIR / "tong").glob("*.json"))


def resolve_tong_path(name_or_path: str | Path) -> Path:
    """An existing file, else a shipped task's tong path by name (``"mailbox"``).

    Names work from any directory, also when the package is installed and ``scenes/tong/`` is
    not beside the working directory; anything else is returned as given, for
    :func:`load_tong_path` to report the missing file.
    """
    candidate = Path(name_or_path)
    text = str(name_or_path)
    if not candidate.exists() and candidate.suffix == "" and "/" not in text and "\\" not in text:
        shipped = tong_path_file(text)
        if shipped.is_file():
            return shipped
        known = ", ".join(builtin_tong_paths()) or "none"
        raise TongPathError(
            candidate, "", f"is neither a file nor a shipped task's tong path (tasks: {known})"
        )
    return candidate
