"""Scripted tong paths of the three thesis tasks (§3.3.4.2): the shipped ``scenes/tong/*.json``.

:func:`scripted_tong_path` writes, per task, a clean task path through timed key poses
(:class:`~arc_editor.scripted_motion.KeyPoses`: PCHIP position, slerp orientation) plus smooth,
human-like noise that breaks the task constraint (tilting while posting or gluing, drifting off
centre while stacking), so that constraint assist has something to fix.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from arc_editor.geometry import from_rotation, to_rotation
from arc_editor.scripted_motion import KeyPoses
from arc_editor.teleop.tong_path import DEFAULT_RATE_HZ, TongPath

if TYPE_CHECKING:
    from arc_editor.scene import Scene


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
    motion = KeyPoses(
        [k.time for k in keys],
        [k.position for k in keys],
        to_rotation([k.quaternion_wxyz for k in keys]),
    )
    times = np.arange(0.0, motion.times[-1] + 0.5 / rate_hz, 1.0 / rate_hz)
    positions, rotations = motion.sample(times)
    # buttons: the state of the last key at or before each frame; toggles on the key's frame
    gripper = np.array([keys[i].gripper_open for i in motion.key_index(times)], dtype=bool)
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
    wxyz = from_rotation(Rotation.from_rotvec(noise * ramp * rotvec) * rotations)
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
