"""What an export writes: episodes from demo files, directories, sessions, a skill or a plan.

An :class:`Episode` is one :class:`~arc_editor.demos.model.Demonstration` with where it came
from. The exporters (:mod:`.lerobot`, :mod:`.robomimic`) see nothing else, so every source
ends in the same columns:

- a demonstration file (ours or cairo-lfd's) → one episode, ``origin`` ``"file"``;
- a directory → its demonstration files (recursively, natural order) and sessions in it (a
  session saved beside its own demonstrations lists them again: give the session alone);
- a session file (``arc-editor/session`` v3) → every demonstration *listed* in it, in list
  order, whether it trains or not: the list is what the user kept (recorded with **Keep** or
  imported) and did not remove; ``origin`` is the entry's (``built-in``, ``imported``,
  ``recorded``) and ``in_training`` its tick, both written to the episode metadata. A listed
  demonstration whose file no longer loads stops the export (no dataset with a silent hole);
- ``--from-skill SKILL``: one seeded reconstruction of the skill (thesis Alg. 3) → one episode;
- ``--from-trajectory FILE``: a planned trajectory (``arc-editor plan -o``) → one episode.

A joint path has no clock: it is timed at a constant joint speed — state ``i+1`` follows state
``i`` after ``max_j |q_{i+1,j} − q_{i,j}| / joint_speed`` seconds — and its applied constraints
per state are its segment's (a reconstruction: the constraints both end keyframes of the segment
share, which is what it checks; a plan: the segment's constraint ids). A path carries no gripper:
its gripper column is 0 and the episode metadata says so.

Any bad input raises :class:`ExportError` (or the loader's own
:class:`~arc_editor.errors.InputFileError`) naming the file, before anything is written.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from arc_editor.constraints import ConstraintSet
from arc_editor.demos.io import find_demo_files, load_demonstration, natural_key
from arc_editor.demos.model import ConstraintIds, Demonstration
from arc_editor.errors import ArcEditorError, DemonstrationError, InputFileError
from arc_editor.fileio import read_json
from arc_editor.lfd.joint_path import JointPath
from arc_editor.robot import Sawyer

SESSION_SCHEMA = "arc-editor/session"
"""The ``schema`` of a session file (:mod:`arc_editor.lfd.session`)."""

DEFAULT_JOINT_SPEED = 0.5
"""rad/s of the fastest joint when a joint path (skill, plan) is given a clock."""

NO_GRIPPER = "none: a joint path has no gripper, written as 0"


class ExportError(ArcEditorError):
    """An export cannot be made as asked (no episodes, a bad source, an unwritable target)."""


@dataclass(frozen=True)
class Episode:
    """One episode of an export: a demonstration and where it came from."""

    name: str
    demo: Demonstration = field(compare=False)
    origin: str
    """``file``, a session entry's origin (``built-in``, ``imported``, ``recorded``), ``skill``
    or ``trajectory``."""
    source: str
    """The file it was read from (a session's demonstration: the demonstration's own file)."""
    in_training: bool | None = None
    """A session entry's tick; ``None`` outside a session."""
    session: str | None = None

    def metadata(self) -> dict[str, Any]:
        """What the exporters write beside the frames (JSON-safe)."""
        extra = {
            key: value
            for key, value in self.demo.metadata.items()
            if key in ("format", "scene", "gripper", "seed", "joint_speed")
        }
        return {
            "name": self.name,
            "origin": self.origin,
            "source": self.source,
            "in_training": self.in_training,
            "session": self.session,
            "native_frames": self.demo.n_frames,
            "native_duration_s": self.demo.duration,
            **extra,
        }


class Collected:
    """Episodes in order, and the constraint sets that name their constraint ids."""

    def __init__(self) -> None:
        self.episodes: list[Episode] = []
        self.constraint_sets: list[ConstraintSet] = []

    def names(self, extra: ConstraintSet | None = None) -> dict[str, str]:
        """Constraint id → human name over every known set (``extra`` first), '' if unnamed."""
        names: dict[str, str] = {}
        for constraints in ([extra] if extra is not None else []) + self.constraint_sets:
            for cid, constraint in constraints.items():
                if not names.get(cid):
                    names[cid] = constraint.name
        return names


def constraint_ids(episodes: Sequence[Episode], defined: Iterable[str] = ()) -> list[str]:
    """The multi-hot columns: every constraint id applied anywhere in ``episodes`` and every id
    ``defined`` by the constraint sets that name them (so exports made with one set share their
    columns), naturally sorted (``2`` before ``10``)."""
    used = {cid for episode in episodes for cid in episode.demo.constraint_ids}
    return sorted(used | set(defined), key=natural_key)


def is_session_file(path: Path) -> bool:
    """Whether ``path`` is an ARC Editor session (its JSON ``schema``), read only if ``*.json``."""
    if not path.is_file() or not path.name.endswith(".json"):
        return False
    payload = read_json(path, error=InputFileError)
    return isinstance(payload, dict) and payload.get("schema") == SESSION_SCHEMA


def _files(items: Sequence[str | Path]) -> list[Path]:
    paths: list[Path] = []
    for item in items:
        path = Path(item)
        if path.is_dir():
            found = find_demo_files(path, recursive=True)
            if not found:
                raise ExportError(
                    f"{path}: no demonstration files (*.json, *.json.gz) or sessions in it"
                )
            paths.extend(found)
        elif not path.exists():
            raise ExportError(
                f"{path}: no such file or directory (a demonstration, a session "
                "file or a directory of them)"
            )
        else:
            paths.append(path)
    return paths


def collect(
    items: Sequence[str | Path],
    robot: Sawyer | None = None,
    *,
    progress: Callable[[str, int, int], None] | None = None,
) -> Collected:
    """Episodes of every demonstration file, directory and session in ``items`` (module doc).

    Every file is loaded before the first error is raised, so the message lists all bad files.
    """
    collected = Collected()
    files = _files(items)
    problems: list[str] = []
    for done, path in enumerate(files, 1):
        try:
            if is_session_file(path):
                _add_session(collected, path)
            else:
                demo = load_demonstration(path, robot)
                collected.episodes.append(Episode(demo.name, demo, "file", str(path)))
        except InputFileError as exc:
            problems.append(str(exc))
        except ExportError as exc:
            problems.append(str(exc))
        if progress is not None:
            progress("reading inputs", done, len(files))
    if problems:
        raise ExportError(
            f"{len(problems)} input(s) could not be read, nothing was written:\n  "
            + "\n  ".join(problems)
        )
    return collected


def _add_session(collected: Collected, path: Path) -> None:
    from arc_editor.lfd.session import read_session

    contents = read_session(path)
    if contents.demos is None:
        raise ExportError(
            f"{path}: a session file from before version 3 has no demonstration list; "
            "export its demonstration files instead (or save the session again)"
        )
    if contents.missing:
        raise ExportError(
            f"{path}: listed demonstration(s) no longer load: " + "; ".join(contents.missing)
        )
    collected.constraint_sets.append(contents.model.constraints)
    for entry in contents.demos:
        source = entry.file if entry.file is not None else entry.demo.metadata.get("file", "")
        collected.episodes.append(
            Episode(
                entry.name,
                entry.demo,
                entry.origin,
                str(source),
                in_training=entry.in_training,
                session=str(path),
            )
        )


# --------------------------------------------------------------------------- joint paths


def path_times(q: NDArray[np.float64], joint_speed: float) -> NDArray[np.float64]:
    """Seconds of each state when the fastest joint moves at ``joint_speed`` rad/s."""
    if not np.isfinite(joint_speed) or joint_speed <= 0:
        raise ExportError(f"--joint-speed must be a positive number of rad/s (got {joint_speed})")
    steps = np.max(np.abs(np.diff(q, axis=0)), axis=1) if len(q) > 1 else np.zeros(0)
    return np.concatenate([[0.0], np.cumsum(steps / joint_speed)])


def path_demonstration(
    path: JointPath,
    applied_of_segment: Sequence[ConstraintIds],
    robot: Sawyer,
    *,
    name: str,
    joint_speed: float,
    metadata: dict[str, Any],
) -> Demonstration:
    """A joint path as a demonstration: timed at ``joint_speed``, tool poses from the path or FK."""
    if path.states == 0:
        raise ExportError(f"{name}: the path has no states")
    q = np.asarray(path.q, dtype=float)
    if path.position is not None and path.quaternion_wxyz is not None:
        positions, quaternions = np.asarray(path.position), np.asarray(path.quaternion_wxyz)
    else:
        positions, quaternions = robot.fk_pose(q)
    applied = [applied_of_segment[int(s)] for s in path.segment]
    return Demonstration(
        times=path_times(q, joint_speed),
        q=q,
        positions=np.asarray(positions, dtype=float),
        quaternions_wxyz=np.asarray(quaternions, dtype=float),
        gripper=np.zeros(len(q)),
        applied=applied,
        metadata={
            "name": name,
            "robot": "sawyer",
            "gripper": NO_GRIPPER,
            "joint_speed": joint_speed,
            **metadata,
        },
    )


def skill_episode(
    skill_path: str | Path,
    robot: Sawyer,
    *,
    seed: int | None = None,
    joint_speed: float = DEFAULT_JOINT_SPEED,
    scene: Any = None,
) -> tuple[Episode, ConstraintSet]:
    """One seeded reconstruction of a saved skill as an episode (and the skill's constraints).

    Collisions are checked against ``scene``, by default the skill's own (as ``arc-editor
    reconstruct`` does), so the episode is the path that command would write for that seed.
    """
    from arc_editor.lfd.skill_file import load_skill
    from arc_editor.scene import load_scene

    skill = load_skill(skill_path)
    if scene is None and skill.scene_name:
        scene = load_scene(skill.scene_name)
    reconstruction = skill.reconstruct(robot, seed=seed, scene=scene)
    if not reconstruction.success or reconstruction.path is None:
        raise ExportError(
            f"{skill_path}: the reconstruction (seed {reconstruction.seed}) failed, nothing "
            f"to export: {reconstruction.reason}"
        )
    keyframes = {keyframe.index: keyframe for keyframe in skill.keyframes}
    waypoints = reconstruction.waypoints
    shared = [
        keyframes[a.keyframe].constraint_ids & keyframes[b.keyframe].constraint_ids
        for a, b in itertools.pairwise(waypoints)
    ]
    name = f"{Path(skill_path).name.split('.')[0]}_reconstruction_seed{reconstruction.seed}"
    demo = path_demonstration(
        reconstruction.path,
        shared,
        robot,
        name=name,
        joint_speed=joint_speed,
        metadata={"scene": skill.scene_name, "seed": reconstruction.seed, "format": "skill"},
    )
    return Episode(name, demo, "skill", str(skill_path)), skill.constraints


def trajectory_episode(
    trajectory_path: str | Path, robot: Sawyer, *, joint_speed: float = DEFAULT_JOINT_SPEED
) -> Episode:
    """A planned trajectory file as one episode."""
    from arc_editor.planning.trajectory import load_trajectory

    trajectory = load_trajectory(trajectory_path)
    if trajectory.path.dof != 7:
        raise ExportError(
            f"{trajectory_path}: a Sawyer trajectory has 7 joints per state "
            f"(got {trajectory.path.dof}: the 2D agent's plans are not exported)"
        )
    segments = [frozenset(ids) for ids in trajectory.segment_constraints]
    name = Path(trajectory_path).name.split(".")[0]
    demo = path_demonstration(
        trajectory.path,
        segments,
        robot,
        name=name,
        joint_speed=joint_speed,
        metadata={"format": "trajectory", "scene": trajectory.info.get("scene")},
    )
    return Episode(name, demo, "trajectory", str(trajectory_path))


def check_robot(episodes: Sequence[Episode]) -> None:
    """Every episode is a Sawyer's (the datasets say ``robot_type "sawyer"``)."""
    for episode in episodes:
        robot = str(episode.demo.metadata.get("robot", "sawyer"))
        if robot != "sawyer":
            raise DemonstrationError(
                episode.source, "metadata.robot", f"a Sawyer demonstration (got {robot!r})"
            )
