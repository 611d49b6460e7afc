"""Learn a skill from demonstrations, as the editor does on start, and reconstruct it.

Shows the CC-LfD pipeline in four calls: open the pouring scene with its built-in scripted
demonstrations, load the constraint set they are annotated with, build the keyframe skill (with
the learning parameters the editor uses for built-in demos) and reconstruct one path through it.

    .venv/bin/python examples/01_learn_a_skill.py
"""

from __future__ import annotations

from arc_editor.constraints import ConstraintSet
from arc_editor.lfd import build_skill
from arc_editor.workspace import builtin_constraints, builtin_learning_parameters, open_workspace


def main() -> None:
    # The scene, its 8 built-in demonstrations and a Sawyer (what `arc-editor serve` opens).
    workspace = open_workspace("pouring")
    constraints = ConstraintSet.load(builtin_constraints(workspace.scene.name))
    print(f"{len(workspace.demos)} demonstrations, constraints: {', '.join(constraints)}")

    # inherit="segment": why the built-in demos need it is in builtin_learning_parameters().
    skill = build_skill(
        workspace.demos,
        constraints,
        robot=workspace.robot,
        params=builtin_learning_parameters(),
        seed=0,
        scene_name=workspace.scene.name,
    )
    print(f"keyframes: {len(skill.keyframes)} ({len(skill.active_keyframes)} active)")
    for keyframe in skill.keyframes:
        ids = ", ".join(sorted(keyframe.constraint_ids)) or "-"
        print(f"  {keyframe.index:3d} {keyframe.kind:12s} {keyframe.status:10s} {ids}")

    # One seeded reconstruction: a waypoint per active keyframe, interpolated in joint space.
    # Compliance is the fraction of that path satisfying its segment's constraints.
    reconstruction = skill.reconstruct(workspace.robot, scene=workspace.scene)
    waypoints = len(reconstruction.waypoints)
    print(f"reconstruction: success {reconstruction.success}, {waypoints} waypoints")
    print(f"compliance: {reconstruction.compliance:.1%}, collisions: {reconstruction.collisions}")


if __name__ == "__main__":
    main()
