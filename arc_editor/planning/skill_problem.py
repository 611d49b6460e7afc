"""A learnt Sawyer skill as a sequential manifold planning problem (thesis Domain III).

Each keyframe of the skill becomes a :class:`PlanningKeyframe` with its demonstration points
and a KDE of bandwidth ``bandwidth`` (the thesis's IPD setting, 0.15 rad, is wider than the
CC-LfD repair setting: here the distributions seed an optimiser and a sampler rather than being
the waypoints themselves). Culled intermediate keyframes are left out; boundary keyframes always
stay. Skills learnt with the one-sided ``after`` rule get the constraints in force before each
transition added, so every transition keyframe lies on the union of both sides, as Alg. 4 asks.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from arc_editor.constraints import ConstraintSet
from arc_editor.demos import find_demo_files, load_demonstrations
from arc_editor.errors import PlanningError
from arc_editor.lfd.keyframe_model import fit_kde
from arc_editor.lfd.keyframes import BOUNDARY
from arc_editor.lfd.parameters import LearningParameters
from arc_editor.lfd.skill import Skill, build_skill
from arc_editor.paths import CONSTRAINTS_DIR
from arc_editor.planning.space import PlanningKeyframe, PlanningProblem, SawyerSpace
from arc_editor.robot import Sawyer
from arc_editor.scene import Scene, load_scene

IPD_BANDWIDTH = 0.15
"""Thesis §4.3.4.1: the KDE bandwidth of keyframes and intermediate distributions (rad)."""


def skill_problem(
    skill: Skill,
    robot: Sawyer,
    scene: Scene | None,
    *,
    bandwidth: float = IPD_BANDWIDTH,
    name: str = "",
) -> PlanningProblem:
    """The skill's keyframes in order, with distributions of ``bandwidth``."""
    space = SawyerSpace(robot, skill.constraints, scene)
    keyframes: list[PlanningKeyframe] = []
    before: frozenset[str] = frozenset()
    for keyframe in skill.keyframes:
        boundary = keyframe.kind == BOUNDARY
        if not boundary and keyframe.status == "culled":
            continue
        ids = frozenset(keyframe.constraint_ids)
        if boundary and skill.params.boundary_rule == "after":
            ids, before = ids | before, ids
        points = keyframe.data
        keyframes.append(
            PlanningKeyframe(
                index=keyframe.index,
                boundary=boundary,
                constraint_ids=ids,
                points=points,
                kde=fit_kde(points, bandwidth),
            )
        )
    if not keyframes:
        raise PlanningError(f"skill {name or ''} has no keyframes to plan through")
    return PlanningProblem(space, keyframes, name=name)


def load_pouring_problem(
    participant_dir: str | Path,
    *,
    robot: Sawyer,
    narrow_gap: bool = False,
    constraints: ConstraintSet | None = None,
    params: LearningParameters | None = None,
    bandwidth: float = IPD_BANDWIDTH,
    seed: int = 0,
    files: Sequence[Path] | None = None,
    name: str | None = None,
) -> PlanningProblem:
    """Domain III: a skill learnt from one participant's ``ipd_pouring`` demonstrations, in the
    pouring scene with the cylinder and box obstacles (and the narrow-gap box if asked).

    ``files`` (default: the demonstration files of ``participant_dir``) and ``name`` (default:
    the folder's name) let a caller that resolved a data layout pass its own list."""
    directory = Path(participant_dir)
    files = list(files) if files is not None else find_demo_files(directory)
    if not files:
        raise PlanningError(f"{directory}: no demonstrations (*.json or *.json.gz) found")
    demos, errors = load_demonstrations(files)
    if errors:
        raise PlanningError(f"{directory}: {errors[0]}")
    constraints = constraints or ConstraintSet.load(CONSTRAINTS_DIR / "pouring.json")
    scene = load_scene("pouring").with_obstacle_enabled("narrow_gap_box", narrow_gap)
    skill = build_skill(demos, constraints, robot=robot, params=params, seed=seed)
    label = f"{name or directory.name}{' narrow gap' if narrow_gap else ''}"
    return skill_problem(skill, robot, scene, bandwidth=bandwidth, name=label)
