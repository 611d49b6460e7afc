"""``arc-editor check-path``: certify a planned trajectory or a skill's reconstruction, per segment.

Every straight joint-space motion between consecutive states is certified collision-free by
conservative advancement on exact FCL distances (:mod:`arc_editor.robot.certify`) — nothing is
sampled, so no thin obstacle is stepped over — against the scene and the robot itself. A
segment (a planned segment of a trajectory, the line between two waypoints of a skill's
reconstruction) is *certified free* or *colliding*, with the first contact: the robot link, the
obstacle (``self/<link>`` for a self-collision), the step (the state the colliding motion starts
from) and where along that motion.

Exit status: 0 when every segment is certified free, 1 when one collides (or the skill cannot be
reconstructed), 2 on bad arguments.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from arc_editor.commands._output import print_json

if TYPE_CHECKING:
    from arc_editor.lfd.skill import Skill
    from arc_editor.planning.trajectory import Trajectory
    from arc_editor.robot.certify import MotionVerdict
    from arc_editor.scene import Scene

BUILTIN_PREFIX = "built-in "
"""How ``plan`` labels a trajectory of a scene's built-in skill (``info.skill``)."""


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    parser = subparsers.add_parser(
        "check-path",
        help="certify a trajectory or a skill's path collision-free, per segment",
        description="Certify every motion of a trajectory (`plan -o`) or of a skill's "
        "reconstruction (`build -o`) by conservative advancement on exact FCL distances: per "
        "segment, certified free, or colliding with the first contact (link, obstacle, step). "
        "Exit status 1 when a segment collides.",
    )
    parser.add_argument(
        "path", metavar="TRAJECTORY|SKILL", help="trajectory.json or skill.json to check"
    )
    parser.add_argument(
        "--scene",
        help="scene to check against (default: the skill's scene; a trajectory's skill's)",
    )
    parser.add_argument("--json", action="store_true", help="print the verdicts as JSON")
    return parser


class Segment(NamedTuple):
    """One segment's states (indices into the whole path) and its verdict."""

    index: int
    first_state: int
    last_state: int
    verdicts: list[MotionVerdict]


def segment_json(segment: Segment) -> dict[str, Any]:
    """A segment's verdict: free, or its first colliding motion with the contact."""
    entry: dict[str, Any] = {
        "segment": segment.index,
        "states": [segment.first_state, segment.last_state],
        "motions": len(segment.verdicts),
    }
    for offset, verdict in enumerate(segment.verdicts):
        if not verdict.free:
            step = segment.first_state + offset
            entry.update(
                free=False,
                step=step,
                fraction=verdict.fraction,
                link=verdict.link,
                obstacle=verdict.obstacle,
                depth_m=verdict.depth,
                certain=verdict.certain,
                q=None if verdict.q is None else np.asarray(verdict.q).tolist(),
            )
            return entry
    clearance = min((v.clearance for v in segment.verdicts), default=float("inf"))
    entry.update(free=True, closest_checked_m=clearance)
    return entry


def _scene_named(name: str | None) -> Scene | None:
    from arc_editor.scene import load_scene

    return load_scene(name) if name else None


def _read(path: Path) -> tuple[Trajectory | None, Skill | None]:
    """The trajectory or the skill in ``path`` (by its ``schema``)."""
    from arc_editor.errors import InputFileError
    from arc_editor.fileio import read_json
    from arc_editor.lfd import load_skill
    from arc_editor.lfd.skill_file import SCHEMA as SKILL_SCHEMA
    from arc_editor.planning.trajectory import SCHEMA as TRAJECTORY_SCHEMA
    from arc_editor.planning.trajectory import load_trajectory

    raw = read_json(path)
    schema = raw.get("schema") if isinstance(raw, dict) else None
    if schema == TRAJECTORY_SCHEMA:
        return load_trajectory(path), None
    if schema == SKILL_SCHEMA:
        return None, load_skill(path)
    raise InputFileError(
        path,
        "schema",
        f"an ARC Editor trajectory ({TRAJECTORY_SCHEMA!r}, `plan -o`) or skill "
        f"({SKILL_SCHEMA!r}, `build -o`) file",
    )


def _trajectory_scene(info: dict[str, Any]) -> str | None:
    """The scene of the skill a trajectory was planned for, when its file says which."""
    from arc_editor.lfd import load_skill

    label = info.get("skill")
    if not isinstance(label, str):
        return None
    if label.startswith(BUILTIN_PREFIX):
        return label.removeprefix(BUILTIN_PREFIX)
    if Path(label).is_file():
        return load_skill(label).scene_name
    return None


def check(
    path: str | Path, scene_name: str | None = None
) -> tuple[str, str | None, list[Segment], str]:
    """(kind, scene name, segments with verdicts, failure reason) of a trajectory or a skill.

    A skill is reconstructed (its own seed) and each waypoint-to-waypoint line is a segment; a
    trajectory's segments are its planned ones, each with the motion into its first state.
    """
    from arc_editor.robot import Sawyer
    from arc_editor.robot.certify import certify_path

    trajectory, skill = _read(Path(path))
    if scene_name is None:
        scene_name = skill.scene_name if skill is not None else _trajectory_scene(trajectory.info)
    scene = _scene_named(scene_name)
    robot = Sawyer()
    if skill is not None:
        reconstruction = skill.reconstruct(robot, scene=scene, certify=False)
        if not reconstruction.success:
            return "skill", scene_name, [], reconstruction.reason
        verdicts = certify_path(robot, scene, np.array([w.q for w in reconstruction.waypoints]))
        segments = [Segment(i, i, i + 1, [v]) for i, v in enumerate(verdicts)]
        return "skill", scene_name, segments, ""
    assert trajectory is not None
    verdicts = certify_path(robot, scene, trajectory.path.q)
    segments = []
    for index in np.unique(trajectory.path.segment):
        states = np.flatnonzero(trajectory.path.segment == index)
        start, last = max(int(states[0]) - 1, 0), int(states[-1])
        segments.append(Segment(int(index), start, last, verdicts[start:last]))
    return "trajectory", scene_name, segments, ""


def run(args: argparse.Namespace) -> int:
    kind, scene_name, segments, reason = check(args.path, args.scene)
    rows = [segment_json(s) for s in segments]
    free = bool(rows) and all(row["free"] for row in rows)
    if args.json:
        print_json(
            {
                "file": args.path,
                "kind": kind,
                "scene": scene_name,
                "certified_free": free,
                "reason": reason,
                "segments": rows,
            }
        )
        return 0 if free else 1
    where = f"scene {scene_name!r}" if scene_name else "no scene (self-collision only)"
    if reason:
        print(f"{args.path}: cannot be reconstructed: {reason}")
        return 1
    print(f"{args.path} ({kind}, {where}): {len(rows)} segments")
    for row in rows:
        span = f"states {row['states'][0]}-{row['states'][1]}"
        if row["free"]:
            print(
                f"  segment {row['segment']:>3}: certified free ({span}, "
                f"nearest pair {1e3 * row['closest_checked_m']:.1f} mm at the checked states)"
            )
        else:
            what = "collides" if row["certain"] else "not certifiable (clearance below resolution)"
            print(
                f"  segment {row['segment']:>3}: COLLIDING ({span}): {row['link']} {what} with "
                f"{row['obstacle']} ({1e3 * row['depth_m']:.1f} mm deep) at step {row['step']} "
                f"(fraction {row['fraction']:.3f} of the motion to step {row['step'] + 1})"
            )
    colliding = sum(not row["free"] for row in rows)
    print("certified free" if free else f"{colliding} of {len(rows)} segments collide")
    return 0 if free else 1
