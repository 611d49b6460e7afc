"""A scripted demonstrator: noisy task-space pouring demonstrations turned into joint trajectories.

The project ships demonstrations of its own so the editor opens with something to teach from even
without the real data. Each demo follows the pouring task of thesis Domain III as recorded by the
lab (``data/cairo_lfd/ipd_pouring``): start low on the left, lift the cup upright above a clearance
height, carry it over the receptacle, then pour by rolling the wrist while descending. Waypoints
are jittered per demonstration (seeded), joined by a smooth C¹ spline in position and spherical
interpolation in orientation (:class:`arc_editor.scripted_motion.KeyPoses`), and tracked frame by
frame with mink IK (:class:`arc_editor.robot.ik.PoseIK`). Constraint annotations are applied as a
demonstrator would toggle them: ``upright`` until the pour, ``clearance`` while carrying,
``over_receptacle`` from arrival over the receptacle to the end.

**Grasp.** ``grasp="a"`` (the default, the built-in demos) holds the cup as the lab did: tool x
up when upright. ``grasp="b"`` holds a cup turned 90° about the tool's approach axis z (thesis
§2.3.3, the transfer case study): every scripted orientation R becomes R·Rz(−90°), so
tool y is up when upright, and the start configuration turns wrist joint j6 by the same angle —
j6's axis *is* the tool z axis, so the start position is unchanged.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Literal, get_args

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from arc_editor.constraints._checks import AXIS_NAMES, axis_vector
from arc_editor.constraints.orientation import OrientationConstraint
from arc_editor.demos.model import Demonstration
from arc_editor.errors import ArcEditorError
from arc_editor.robot import CollisionWorld, Sawyer
from arc_editor.robot.ik import PoseIK
from arc_editor.scripted_motion import KeyPoses

if TYPE_CHECKING:
    from arc_editor.scene import Scene

# The lab's recording start configuration for the pouring task (ipd_pouring config.json,
# settings.recording_settings.start_configuration).
POURING_START_Q = np.array(
    [
        0.5889033203125,
        0.5130458984375,
        -0.585072265625,
        0.61779296875,
        0.98657421875,
        -0.8804697265625,
        -1.3759873046875,
    ]
)
# Upright cup orientation: the cone constraint's reference of ipd_pouring (x, y, z, w there).
UPRIGHT_XYZW = (0.724142324757704, -0.011632070356660449, 0.687893404040879, 0.047804321047140386)


Grasp = Literal["a", "b"]
"""How the tool holds the cup: ``"a"`` the lab's grasp, ``"b"`` turned 90° about tool z."""
GRASP_ANGLES_DEG: dict[str, float] = {"a": 0.0, "b": -90.0}
"""Rotation of each grasp about the tool's approach axis z, relative to grasp ``"a"``; −90° puts
tool y where grasp ``"a"`` has tool x (up when upright)."""
WRIST_JOINT = 6
"""Index of j6, the joint whose axis is the tool's approach axis z."""


def check_grasp(grasp: str) -> Grasp:
    """``grasp`` if it is a known grasp, else a clear error naming the choices."""
    if grasp not in get_args(Grasp):
        raise ArcEditorError(
            f"scripted demonstrator: grasp {grasp!r} is not one of {list(get_args(Grasp))} "
            "('a' the lab's grasp, 'b' turned 90° about the tool's approach axis)"
        )
    return grasp  # type: ignore[return-value]


def grasp_rotation(grasp: Grasp) -> Rotation:
    """The tool-frame rotation of ``grasp`` about the approach axis z (identity for ``"a"``)."""
    return Rotation.from_rotvec([0.0, 0.0, np.radians(GRASP_ANGLES_DEG[check_grasp(grasp)])])


def grasp_start_q(grasp: Grasp) -> NDArray[np.float64]:
    """The recording start configuration holding the cup with ``grasp``: j6 turned by its angle."""
    q = POURING_START_Q.copy()
    q[WRIST_JOINT] += np.radians(GRASP_ANGLES_DEG[check_grasp(grasp)])
    return q


def upright_quaternion_wxyz(grasp: Grasp = "a") -> NDArray[np.float64]:
    """The upright tool orientation (w, x, y, z) under ``grasp``: the cup's reference pose."""
    rotation = Rotation.from_quat(UPRIGHT_XYZW)
    if GRASP_ANGLES_DEG[check_grasp(grasp)]:
        rotation = rotation * grasp_rotation(grasp)
    return rotation.as_quat(scalar_first=True)


def orientation_for_grasp(constraint: OrientationConstraint, grasp: Grasp) -> OrientationConstraint:
    """``constraint`` (stated for grasp ``"a"``) restated for a tool holding the cup with ``grasp``.

    The cup's requirement is unchanged; only the tool frame turns. With the grasp rotation
    :math:`R_g`, a tool holding the cup the same way has :math:`R' = R R_g`, so the reference
    becomes :math:`R_{ref} R_g` and the tool axis :math:`a' = R_g^T a` (then :math:`R' a' = R a`
    and :math:`R'_{ref} a' = R_{ref} a`: the cone angle, and the twist about the axis, are those
    of grasp ``"a"``). An axis that lands on a tool axis up to sign is named by it ("x" under
    grasp ``"a"`` is "y" under ``"b"``): the test uses the same axis on both sides, so its sign
    cancels.
    """
    g = grasp_rotation(grasp)
    axis = g.inv().apply(axis_vector(constraint.axis))
    named: str | tuple[float, float, float] = (float(axis[0]), float(axis[1]), float(axis[2]))
    for name, unit in AXIS_NAMES.items():
        if abs(abs(float(np.dot(axis, unit))) - 1.0) < 1e-9:
            named = name
    reference = Rotation.from_quat(constraint.reference_quaternion_wxyz, scalar_first=True) * g
    return replace(
        constraint,
        axis=named,
        reference_quaternion_wxyz=tuple(float(v) for v in reference.as_quat(scalar_first=True)),
    )


@dataclass(frozen=True)
class ScriptPose:
    """A task-space key pose of the script: time (s), tool position, roll about world x (rad)."""

    time: float
    position: tuple[float, float, float]
    pour_roll: float
    applied: frozenset[str]


def pouring_script(
    receptacle_xy: tuple[float, float], rng: np.random.Generator
) -> list[ScriptPose]:
    """The pouring task's waypoints, varied per demonstration.

    Cruise height 0.24–0.40 m, pour point anywhere within 5 cm of the receptacle centre, pour
    roll 110–150°, timing ±15 %, plus centimetre jitter: the spread is what lets a constraint
    select among demonstrations (a higher clearance, a moved bowl, a required final tilt).
    """
    radius, angle = 0.05 * np.sqrt(rng.uniform()), rng.uniform(0.0, 2 * np.pi)
    rx = receptacle_xy[0] + radius * np.cos(angle)
    ry = receptacle_xy[1] + radius * np.sin(angle)

    def jitter(scale: float) -> NDArray[np.float64]:
        return rng.normal(0.0, scale, size=3)

    upright = frozenset({"upright"})
    carrying = frozenset({"upright", "clearance"})
    arriving = frozenset({"upright", "over_receptacle"})
    pouring = frozenset({"over_receptacle"})
    start = (0.728, 0.443, -0.139)
    cruise = rng.uniform(0.24, 0.40)
    pour_roll = -np.radians(rng.uniform(110.0, 150.0))
    key = [
        (0.0, start, 0.0, frozenset()),
        (1.0, np.add((0.745, 0.45, -0.10), jitter(0.01)), 0.0, upright),
        (3.0, np.add((0.80, 0.42, cruise), jitter(0.01)), 0.0, carrying),
        (6.5, (rx + rng.normal(0, 0.004), ry + rng.normal(0, 0.004), cruise), 0.0, arriving),
        # The pour starts here: from now on the cup tilts, so "upright" is no longer applied.
        (8.0, (rx + rng.normal(0, 0.004), ry + rng.normal(0, 0.004), cruise - 0.03), 0.0, pouring),
        (
            10.5,
            (rx + rng.normal(0, 0.004), ry + rng.normal(0, 0.004), -0.06 + rng.normal(0, 0.01)),
            pour_roll,
            pouring,
        ),
        (11.5, (rx, ry, -0.06), pour_roll, pouring),
    ]
    stretch = rng.uniform(0.85, 1.15)
    points = []
    for index, (time, position, roll, applied) in enumerate(key):
        pos = tuple(float(v) for v in position)
        if index == len(key) - 1:
            pos = points[-1].position
        points.append(ScriptPose(time * stretch, pos, float(roll), applied))
    return points


def track_script(
    robot: Sawyer,
    waypoints: list[ScriptPose],
    *,
    q_start: NDArray[np.float64],
    rate_hz: float = 20.0,
    gripper: float = 0.0313,
    position_tolerance: float = 0.005,
    grasp: Grasp = "a",
) -> Demonstration:
    """Turn task-space waypoints into a demonstration by tracking them with IK at ``rate_hz``,
    the cup held with ``grasp`` (the scripted orientations turned about the tool's z axis).

    Raises:
        ArcEditorError: the IK could not follow the path within ``position_tolerance``.
    """
    times = np.array([w.time for w in waypoints])
    frame_times = np.arange(0.0, times[-1] + 1e-9, 1.0 / rate_hz)
    # The path starts exactly at the start configuration's pose, then settles into the script.
    start = robot.fk(np.asarray(q_start, dtype=float))
    key_positions = np.array([w.position for w in waypoints])
    key_positions[0] = start[:3, 3]
    upright = Rotation.from_quat(UPRIGHT_XYZW)
    rotations = Rotation.from_rotvec([[w.pour_roll, 0.0, 0.0] for w in waypoints]) * upright
    if GRASP_ANGLES_DEG[check_grasp(grasp)]:  # grasp "a" untouched: the built-in demos' bytes
        rotations = rotations * grasp_rotation(grasp)
    rotations = Rotation.concatenate([Rotation.from_matrix(start[:3, :3]), rotations[1:]])
    motion = KeyPoses(times, key_positions, rotations)
    positions, orientations = motion.sample(frame_times)
    quaternions = orientations.as_quat(scalar_first=True)  # either hemisphere: IK targets
    ik = PoseIK(robot)
    q = np.asarray(q_start, dtype=float).copy()
    qs = []
    for time, position, quaternion in zip(frame_times, positions, quaternions, strict=True):
        result = ik.solve(position, quaternion, q, posture=q_start)
        if result.position_error > position_tolerance:
            raise ArcEditorError(
                f"scripted demonstrator: IK missed the path by {result.position_error * 1e3:.1f} "
                f"mm at t={time:.2f} s (target {np.round(position, 3).tolist()})"
            )
        q = result.q
        qs.append(q)
    applied = [waypoints[i].applied for i in motion.key_index(frame_times)]
    q_array = np.array(qs)
    fk_positions, fk_quats = robot.fk_pose(q_array)
    return Demonstration(
        times=frame_times,
        q=q_array,
        positions=fk_positions,
        quaternions_wxyz=fk_quats,
        gripper=np.full(len(frame_times), gripper),
        applied=applied,
    )


def generate_pouring_demos(
    robot: Sawyer,
    scene: Scene,
    *,
    count: int,
    seed: int,
    receptacle_xy: tuple[float, float],
    scene_name: str = "pouring",
    progress: Callable[[int], None] | None = None,
    max_attempts_per_demo: int = 5,
    grasp: Grasp = "a",
) -> list[Demonstration]:
    """``count`` collision-free scripted pouring demonstrations, deterministic given ``seed``,
    the cup held with ``grasp`` (the same seed draws the same script under either grasp).

    A draw whose path collides with the scene or leaves the IK's reach is redrawn (at most
    ``max_attempts_per_demo`` times) so the set never contains an infeasible demonstration.
    """
    q_start = grasp_start_q(check_grasp(grasp))
    rng = np.random.default_rng(seed)
    world = CollisionWorld.for_scene(robot, scene)
    demos: list[Demonstration] = []
    for index in range(count):
        last_error = ""
        for attempt in range(max_attempts_per_demo):
            script = pouring_script(receptacle_xy, rng)
            try:
                demo = track_script(robot, script, q_start=q_start, grasp=grasp)
            except ArcEditorError as exc:
                last_error = str(exc)
                continue
            hits = world.in_collision(demo.q)
            if np.any(hits):
                last_error = f"{int(np.sum(hits))} frames in collision"
                continue
            generator: dict[str, object] = {"seed": seed, "index": index, "attempt": attempt}
            if grasp != "a":  # the built-in (grasp "a") files keep their bytes
                generator["grasp"] = grasp
            demo.metadata.update(
                name=f"scripted_pour_{'' if grasp == 'a' else grasp + '_'}{index + 1:02d}",
                source="arc-editor generate-demos",
                robot="sawyer",
                scene=scene_name,
                format="arc-editor",
                generator=generator,
            )
            demos.append(demo)
            break
        else:
            raise ArcEditorError(
                f"scripted demonstrator: demo {index + 1} failed {max_attempts_per_demo} times "
                f"({last_error})"
            )
        if progress is not None:
            progress(index + 1)
    return demos
