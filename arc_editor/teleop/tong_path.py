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

:func:`scripted_tong_path` writes such paths for the three thesis tasks (§3.3.4.2): a clean task
path plus smooth, human-like noise that breaks the task constraint (tilting while posting or
gluing, drifting off centre while stacking), so that constraint assist has something to fix.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import PchipInterpolator
from scipy.spatial.transform import Rotation, Slerp

from arc_editor.errors import InputFileError
from arc_editor.fileio import atomic_write_json, read_json
from arc_editor.geometry import is_unit_norm
from arc_editor.paths import SCENES_DIR
from arc_editor.validation import expect_column

if TYPE_CHECKING:
    from arc_editor.scene import Scene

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
        state: set[str] = set()
        out: list[frozenset[str]] = []
        for pressed in self.toggles:
            state ^= set(pressed)
            out.append(frozenset(state))
        return out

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


def _slerp(q0: NDArray[np.float64], q1: NDArray[np.float64], u: float) -> NDArray[np.float64]:
    """Shortest-arc spherical interpolation of two unit wxyz quaternions."""
    dot = float(q0 @ q1)
    if dot < 0.0:
        q1, dot = -q1, -dot
    if dot > 0.9995:  # nearly equal: lerp is exact to float precision and avoids 0/0
        out = q0 + u * (q1 - q0)
        return out / np.linalg.norm(out)
    theta = math.acos(min(dot, 1.0))
    sin = math.sin(theta)
    return (math.sin((1.0 - u) * theta) * q0 + math.sin(u * theta) * q1) / sin


def interpolate(path: TongPath, t: float) -> tuple[NDArray[np.float64], NDArray[np.float64], bool]:
    """The tong pose at time ``t`` (clamped to the path): linear position, slerp orientation.

    The gripper button holds its value until the next frame (a button does not interpolate).
    """
    times = path.time
    if not math.isfinite(t):
        raise ValueError(f"interpolation time must be finite, got {t!r}")
    t = min(max(float(t), float(times[0])), float(times[-1]))
    index = int(np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 2))
    u = (t - times[index]) / (times[index + 1] - times[index])
    if u >= 1.0:
        index, u = index + 1, 0.0
        if index == len(times) - 1:
            return (
                path.position[-1].copy(),
                path.quaternion_wxyz[-1].copy(),
                bool(path.gripper_open[-1]),
            )
    position = path.position[index] + u * (path.position[index + 1] - path.position[index])
    quat = _slerp(path.quaternion_wxyz[index], path.quaternion_wxyz[index + 1], u)
    return position, quat, bool(path.gripper_open[index])


# --------------------------------------------------------------------------- scripted tasks


class TaskSpec(NamedTuple):
    """Where a thesis task's scene and constraints live and which constraint assist fixes."""

    scene: str
    constraints: str
    constraint_id: str
    start_q: tuple[float, ...]
    """A configuration at the scene's start pose from which PoseIK tracks the clean path
    collision-free within the joint speed limits (found by a seeded search over IK seeds)."""


TASKS: dict[str, TaskSpec] = {
    "mailbox": TaskSpec(
        "mailbox",
        "mailbox",
        "horizontal",
        (0.4826, -0.2941, -0.7249, 2.1948, 0.1788, -1.6606, 0.8914),
    ),
    "glue_tracing": TaskSpec(
        "glue_tracing",
        "glue_tracing",
        "vertical",
        (0.6056, 0.6151, -2.4248, 0.986, -0.5786, -1.7669, 1.7585),
    ),
    "stacking": TaskSpec(
        "stacking", "stacking", "centred", (-0.819, -0.813, 1.124, 1.571, -0.706, 1.269, -0.98)
    ),
}
"""The three ARPOC-LfD tasks (thesis §3.3.4.2) → scene, constraint set, task constraint, start."""

# Reference orientations (wxyz) of the tool frame right_hand: +z is the approach axis (fingers).
HORIZONTAL_WXYZ = (0.5, -0.5, 0.5, -0.5)
"""Tool z along +x (into the mailbox slot), tool y down: fingers stacked vertically, letter flat."""
DOWN_WXYZ = (0.0, 1.0, 0.0, 0.0)
"""Tool z straight down, tool x along +x: the glue stick / a grasped block hangs vertically."""


@dataclass(frozen=True)
class Key:
    """A waypoint of a scripted path: time (s), tool pose, gripper, assist buttons pressed."""

    time: float
    position: tuple[float, float, float]
    quaternion_wxyz: tuple[float, float, float, float]
    gripper_open: bool = True
    toggles: tuple[str, ...] = ()


def _point(scene: Scene, name: str) -> tuple[float, float, float]:
    return tuple(scene.points[name].position)  # type: ignore[return-value]


def _mailbox_keys(scene: Scene) -> list[Key]:
    """Grasp the letter off its stand, post it through the slot level, let go, back off."""
    h = HORIZONTAL_WXYZ
    names = ("start", "letter_grasp", "pre_post", "slot")
    start, grasp, pre, slot = (_point(scene, n) for n in names)
    behind = (grasp[0] - 0.10, grasp[1], grasp[2])
    lifted = (grasp[0], grasp[1], grasp[2] + 0.05)
    return [
        Key(0.0, start, h),
        Key(2.0, behind, h),
        Key(3.5, grasp, h),
        Key(4.0, grasp, h, gripper_open=False),
        Key(5.0, lifted, h, gripper_open=False),
        Key(7.5, pre, h, gripper_open=False, toggles=("horizontal",)),
        Key(10.0, slot, h, gripper_open=False),
        Key(10.5, slot, h, gripper_open=True),
        Key(12.5, pre, h, gripper_open=True, toggles=("horizontal",)),
        Key(14.5, start, h),
    ]


def _glue_keys(scene: Scene) -> list[Key]:
    """Take the stick from its holder, trace around the block on the board, put it back."""
    d = DOWN_WXYZ
    start, holder = _point(scene, "start"), _point(scene, "holder")
    lift = (holder[0], holder[1], holder[2] + 0.12)
    corners = [_point(scene, f"path_{i}") for i in range(4)]
    above_first = (corners[0][0], corners[0][1], corners[0][2] + 0.06)
    keys = [
        Key(0.0, start, d),
        Key(1.5, holder, d),
        Key(2.0, holder, d, gripper_open=False),
        Key(3.5, lift, d, gripper_open=False),
        Key(5.5, above_first, d, gripper_open=False),
        Key(7.0, corners[0], d, gripper_open=False, toggles=("vertical",)),
    ]
    t = 7.0
    for corner in [*corners[1:], corners[0]]:
        t += 3.0
        keys.append(Key(t, corner, d, gripper_open=False))
    return [
        *keys,
        Key(t + 1.5, above_first, d, gripper_open=False, toggles=("vertical",)),
        Key(t + 3.5, lift, d, gripper_open=False),
        Key(t + 5.0, holder, d, gripper_open=False),
        Key(t + 5.5, holder, d, gripper_open=True),
        Key(t + 7.0, start, d),
    ]


def _stacking_keys(scene: Scene) -> list[Key]:
    """Pick each corner block in order and lower it, centred, onto the growing stack."""
    d = DOWN_WXYZ
    start = _point(scene, "start")
    target = _point(scene, "target")
    carry_z = _point(scene, "carry")[2]
    keys = [Key(0.0, start, d)]
    t = 0.0
    block_ids = sorted(k for k in scene.points if k.startswith("pick_"))
    for level, name in enumerate(block_ids):
        pick = _point(scene, name)
        release = (target[0], target[1], target[2] + level * STACK_BLOCK)
        keys += [
            Key(t + 2.0, (pick[0], pick[1], carry_z), d),
            Key(t + 3.0, pick, d),
            Key(t + 3.5, pick, d, gripper_open=False),
            Key(t + 4.5, (pick[0], pick[1], carry_z), d, False, ("clearance",)),
            Key(t + 6.5, (target[0], target[1], carry_z), d, False, ("centred", "clearance")),
            Key(t + 8.0, release, d, gripper_open=False),
            Key(t + 8.5, release, d, gripper_open=True),
            Key(t + 9.5, (target[0], target[1], carry_z), d, True, ("centred",)),
        ]
        t += 9.5
    return keys


STACK_BLOCK = 0.05
"""Edge of the stacking task's blocks (m): each release is one block higher."""

_SCRIPTS = {"mailbox": _mailbox_keys, "glue_tracing": _glue_keys, "stacking": _stacking_keys}


def _smooth_noise(
    times: NDArray[np.float64], rng: np.random.Generator, dims: int, band: tuple[float, float]
) -> NDArray[np.float64]:
    """(N, dims) sums of random sinusoids in ``band`` Hz, each column peaking at ±1.

    Human hand drift is low-frequency and smooth; sinusoids keep it differentiable (an IK loop
    fed by it sees plausible speeds) and seeded.
    """
    count = 5
    freqs = rng.uniform(*band, size=(dims, count))
    phases = rng.uniform(0.0, 2.0 * math.pi, size=(dims, count))
    weights = rng.uniform(0.5, 1.0, size=(dims, count))
    waves = weights * np.sin(2.0 * math.pi * freqs * times[:, None, None] + phases)
    signal = waves.sum(axis=2)
    return signal / np.max(np.abs(signal), axis=0)


def _ramp(times: NDArray[np.float64], seconds: float = 1.0) -> NDArray[np.float64]:
    """Smoothstep 0 → 1 over the first ``seconds``: the path starts exactly at the start pose."""
    u = np.clip((times - times[0]) / seconds, 0.0, 1.0)
    return u * u * (3.0 - 2.0 * u)


def _tilt_noise(
    times: NDArray[np.float64], rng: np.random.Generator, axis: NDArray[np.float64], deg: float
) -> NDArray[np.float64]:
    """Rotation vectors (N, 3) tilting ``axis`` by ``deg`` × (0.6 … 1.4) in a wandering direction.

    The direction turns slowly around the axis and the magnitude breathes, like a wrist that
    cannot hold a pose: always noticeably off, never a fixed offset that a bias would remove.
    """
    helper = np.array([0.0, 0.0, 1.0]) if abs(axis[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    e1 = np.cross(axis, helper)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    wander = _smooth_noise(times, rng, 2, (0.03, 0.15))
    angle = rng.uniform(0.0, 2.0 * math.pi) + math.pi * wander[:, 0]
    magnitude = math.radians(deg) * (1.0 + 0.4 * wander[:, 1])
    return magnitude[:, None] * (np.cos(angle)[:, None] * e1 + np.sin(angle)[:, None] * e2)


def scripted_tong_path(
    task: str,
    *,
    seed: int = 0,
    noise: float = 1.0,
    rate_hz: float = DEFAULT_RATE_HZ,
    scene: Scene | None = None,
) -> TongPath:
    """A human-like tong path of ``task`` (``mailbox``, ``glue_tracing`` or ``stacking``).

    ``noise`` scales the human error: 0 gives the clean path (compliant with the task
    constraint), 1 a typical demonstrator: 1–3 mm tremor everywhere, and the task's own error —
    the tool tilted 6–14° (mailbox, glue tracing) or the hand 1–3 cm off centre (stacking).
    """
    if task not in TASKS:
        raise ValueError(f"unknown task {task!r}; tasks: {', '.join(TASKS)}")
    if not noise >= 0.0:
        raise ValueError(f"noise must be ≥ 0, got {noise!r}")
    if scene is None:
        from arc_editor.scene import load_scene

        scene = load_scene(TASKS[task].scene)
    keys = _SCRIPTS[task](scene)
    key_times = np.array([k.time for k in keys])
    times = np.arange(0.0, key_times[-1] + 0.5 / rate_hz, 1.0 / rate_hz)
    positions = PchipInterpolator(key_times, np.array([k.position for k in keys]))(times)
    key_rot = Rotation.from_quat([(*k.quaternion_wxyz[1:], k.quaternion_wxyz[0]) for k in keys])
    rotations = Slerp(key_times, key_rot)(times)
    # buttons: the state of the last key at or before each frame; toggles on the key's frame
    segment = np.searchsorted(key_times, times, side="right") - 1
    gripper = np.array([keys[i].gripper_open for i in segment], dtype=bool)
    toggles: list[tuple[str, ...]] = [() for _ in times]
    for key in keys:
        if key.toggles:
            index = int(np.argmin(np.abs(times - key.time)))
            toggles[index] = tuple(sorted(set(toggles[index]) ^ set(key.toggles)))

    rng = np.random.default_rng(seed)
    ramp = _ramp(times)[:, None]
    tremor = 0.002 * _smooth_noise(times, rng, 3, (0.5, 2.0))
    positions = positions + noise * ramp * tremor
    if task == "stacking":
        wander = _smooth_noise(times, rng, 2, (0.03, 0.12))
        angle = rng.uniform(0.0, 2.0 * math.pi) + math.pi * wander[:, 0]
        drift = 0.02 * (1.0 + 0.5 * wander[:, 1])
        positions[:, :2] += noise * ramp * (drift[:, None] * np.c_[np.cos(angle), np.sin(angle)])
        rotvec = 3.0 * np.radians(_smooth_noise(times, rng, 3, (0.05, 0.3)))  # orientation free
    else:
        axis = np.array([1.0, 0.0, 0.0]) if task == "mailbox" else np.array([0.0, 0.0, -1.0])
        rotvec = _tilt_noise(times, rng, axis, 10.0)
        rotvec += np.radians(3.0) * _smooth_noise(times, rng, 1, (0.05, 0.3)) * axis  # twist
    rotations = Rotation.from_rotvec(noise * ramp * rotvec) * rotations
    xyzw = rotations.as_quat()
    wxyz = np.c_[xyzw[:, 3], xyzw[:, :3]]
    wxyz[wxyz[:, 0] < 0] *= -1.0
    return TongPath(
        scene=TASKS[task].scene,
        rate_hz=float(rate_hz),
        time=times,
        position=positions,
        quaternion_wxyz=wxyz,
        gripper_open=gripper,
        toggles=toggles,
        metadata={
            "task": task,
            "seed": seed,
            "noise": float(noise),
            "constraints": TASKS[task].constraints,
            "constraint_id": TASKS[task].constraint_id,
            "start_q": list(TASKS[task].start_q),
            "description": (scripted_tong_path.__doc__ or "").split("\n")[0],
        },
    )


def tong_path_file(task: str) -> Path:
    """The shipped tong path of ``task``: ``scenes/tong/<task>.json``."""
    return SCENES_DIR / "tong" / f"{task}.json"


def write_builtin_tong_paths(tasks: Sequence[str] = tuple(TASKS)) -> list[Path]:
    """Regenerate the shipped tong paths (seed 0, noise 1)."""
    return [save_tong_path(scripted_tong_path(t, seed=0), tong_path_file(t)) for t in tasks]


def interpolate_many(path: TongPath, times: ArrayLike) -> tuple[NDArray[np.float64], ...]:
    """:func:`interpolate` at each of ``times`` (positions (M, 3), quaternions (M, 4), gripper)."""
    out = [interpolate(path, float(t)) for t in np.asarray(times, dtype=float).ravel()]
    return (
        np.array([o[0] for o in out]),
        np.array([o[1] for o in out]),
        np.array([o[2] for o in out], dtype=bool),
    )
