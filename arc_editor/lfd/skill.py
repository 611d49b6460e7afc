"""A learnt CC-LfD skill: build it from demonstrations, edit its constraints, reconstruct it.

Building runs the whole pipeline: DTW alignment → merged constraint annotations → keyframe
segmentation → per-keyframe KDE → relearning → culling. An *edit* (a constraint's parameters, a
keyframe's constraint assignment) re-runs relearning only for the keyframes it touches, then
culling, reusing the alignment and the keyframe clustering (:meth:`Skill.rebuild`).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

from arc_editor.constraints import ConstraintSet
from arc_editor.demos.model import Demonstration
from arc_editor.errors import LfdError
from arc_editor.lfd.alignment import Alignment, align_demonstrations
from arc_editor.lfd.keyframe_model import LearnedKeyframe, cull, relearn
from arc_editor.lfd.keyframes import keyframe_points, segment_keyframes
from arc_editor.lfd.parameters import LearningParameters
from arc_editor.lfd.reconstruction import Reconstruction, reconstruct
from arc_editor.robot import Sawyer

if TYPE_CHECKING:
    from arc_editor.scene import Scene

Progress = Callable[[str, int, int], None]
"""Called as ``progress(stage, done, total)`` during long work."""


@dataclass(frozen=True)
class DemoReference:
    """What a skill remembers of a demonstration it was learnt from."""

    name: str
    source: str
    frames: int


@dataclass(eq=False)
class Skill:
    """Keyframes learnt from demonstrations under a constraint set."""

    demos: tuple[DemoReference, ...]
    constraints: ConstraintSet
    params: LearningParameters
    seed: int
    alignment: Alignment
    keyframes: list[LearnedKeyframe]
    scene_name: str | None = None
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def active_keyframes(self) -> list[LearnedKeyframe]:
        return [k for k in self.keyframes if k.active]

    def keyframe(self, index: int) -> LearnedKeyframe:
        for keyframe in self.keyframes:
            if keyframe.index == index:
                return keyframe
        raise LfdError(f"no keyframe {index}; the skill has 0–{len(self.keyframes) - 1}")

    def rebuild(
        self,
        *,
        constraints: ConstraintSet | None = None,
        assignments: Mapping[int, frozenset[str]] | None = None,
        robot: Sawyer,
        progress: Progress | None = None,
    ) -> Skill:
        """A new skill after an edit: relearn the keyframes it touches, then cull again.

        ``assignments`` maps keyframe index → the constraint ids it must satisfy from now on.
        """
        start = time.perf_counter()
        new_constraints = constraints if constraints is not None else self.constraints
        changed_ids = {
            cid
            for cid in set(self.constraints) | set(new_constraints)
            if cid not in self.constraints
            or cid not in new_constraints
            or self.constraints[cid].to_json() != new_constraints[cid].to_json()
        }
        assignments = dict(assignments or {})
        for index in assignments:
            self.keyframe(index)  # raises for a keyframe that does not exist
        relearnt = []
        todo = [
            k for k in self.keyframes if k.index in assignments or (k.constraint_ids & changed_ids)
        ]
        for done, keyframe in enumerate(self.keyframes):
            if keyframe in todo:
                ids = frozenset(assignments.get(keyframe.index, keyframe.constraint_ids))
                _check_known(ids, new_constraints, f"keyframe {keyframe.index}")
                keyframe = relearn(
                    replace(keyframe, constraint_ids=ids),
                    robot,
                    new_constraints,
                    self.params,
                    self.seed,
                )
                if progress is not None:
                    progress("relearning", done + 1, len(self.keyframes))
            relearnt.append(keyframe)
        keyframes = cull(relearnt, self.params, self.seed)
        timings = {"rebuild_s": time.perf_counter() - start, "relearnt_keyframes": len(todo)}
        return replace(self, constraints=new_constraints, keyframes=keyframes, timings=timings)

    def reconstruct(
        self,
        robot: Sawyer,
        *,
        seed: int | None = None,
        scene: Scene | None = None,
        certify: bool = True,
    ) -> Reconstruction:
        """One reconstruction (deterministic given ``seed``, default the skill's seed); its path
        certified between waypoints unless ``certify`` is off."""
        return reconstruct(
            self.keyframes,
            robot,
            self.constraints,
            self.params,
            self.seed if seed is None else seed,
            scene,
            certify,
        )


def _check_known(ids: frozenset[str], constraints: ConstraintSet, where: str) -> None:
    unknown = sorted(ids - set(constraints))
    if unknown:
        raise LfdError(
            f"constraint ids {unknown} of {where}: the constraint set does not define them "
            f"(it defines {sorted(constraints) or 'none'})"
        )


def build_skill(
    demos: Sequence[Demonstration],
    constraints: ConstraintSet,
    *,
    robot: Sawyer,
    params: LearningParameters | None = None,
    seed: int = 0,
    scene_name: str | None = None,
    progress: Progress | None = None,
) -> Skill:
    """Learn a skill from ``demos`` under ``constraints`` (thesis Alg. 1–2)."""
    params = params or LearningParameters()
    if not demos:
        raise LfdError("cannot build a skill from no demonstrations")
    for demo in demos:
        if demo.n_frames == 0:
            raise LfdError(f"demonstration {demo.name} has no frames")
    robots = {str(d.metadata.get("robot", "sawyer")) for d in demos}
    if len(robots) > 1:
        raise LfdError(f"demonstrations come from different robots: {sorted(robots)}")
    timings: dict[str, float] = {}
    start = time.perf_counter()
    alignment = align_demonstrations(
        demos, reference=params.reference, max_iterations=params.dtw_passes
    )
    timings["align_s"] = time.perf_counter() - start
    _check_known(frozenset().union(*alignment.applied), constraints, "the demonstrations")
    mark = time.perf_counter()
    specs = segment_keyframes(
        alignment.applied,
        window=params.window,
        interval=params.interval_for(alignment.length),
        boundary_rule=params.boundary_rule,
        inherit=params.inherit,
    )
    keyframes = []
    for done, spec in enumerate(specs):
        data = keyframe_points(demos, alignment, spec, drop_repeats=params.drop_repeats)
        keyframe = LearnedKeyframe(spec, frozenset(spec.constraint_ids), data)
        keyframes.append(relearn(keyframe, robot, constraints, params, seed))
        if progress is not None:
            progress("relearning", done + 1, len(specs))
    timings["relearn_s"] = time.perf_counter() - mark
    mark = time.perf_counter()
    keyframes = cull(keyframes, params, seed)
    timings["cull_s"] = time.perf_counter() - mark
    timings["build_s"] = time.perf_counter() - start
    references = tuple(
        DemoReference(d.name, str(d.metadata.get("source", d.metadata.get("file", ""))), d.n_frames)
        for d in demos
    )
    return Skill(references, constraints, params, seed, alignment, keyframes, scene_name, timings)
