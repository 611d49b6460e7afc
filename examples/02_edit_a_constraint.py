"""Edit a skill's constraints in code, the way the editor's *Constraints* panel does, and rebuild.

Shows the core :class:`~arc_editor.lfd.editing.SkillEditor` without a browser: edits change the
*draft* at once; **Send to Robot** is ``begin_rebuild`` → ``run_model_job`` (the editor runs it in
a background worker) → ``finish``, which installs the rebuilt model. Two edits: widen the
``upright`` cone from 15° to 25°, and add a height plane and apply it to the carry keyframes.

    .venv/bin/python examples/02_edit_a_constraint.py
"""

from __future__ import annotations

from arc_editor.lfd.model_job import run_model_job
from arc_editor.workspace import open_skill_editor, open_workspace


def main() -> None:
    workspace = open_workspace("pouring")
    editor = open_skill_editor(workspace)  # the built-in skill, as `arc-editor serve` opens it
    assert editor is not None and editor.reconstruction is not None
    before = editor.model
    compliance = editor.reconstruction.compliance
    print(f"before: {len(before.keyframes)} keyframes, compliance {compliance:.1%}")

    # 1. A parameter change: constraints are immutable values, replaced by id.
    upright = editor.draft.constraints["upright"]
    editor.replace_constraint(upright.with_params(max_angle_deg=25.0))
    print(f"upright cone: {upright.max_angle_deg:g}° -> 25°")

    # 2. A new constraint from a template, placed 5 cm below keyframe 4's waypoint, then applied
    #    to keyframes 4–7 (the carry towards the receptacle).
    height = editor.add_constraint("height", near=4)
    editor.apply_constraint(height, 4, 7)
    print(
        f"added {height}: {editor.draft.constraints[height].reference_height:.3f} m, keyframes 4–7"
    )

    # Send to Robot: relearns only the keyframes whose constraints changed.
    outcome = run_model_job(editor.begin_rebuild())
    print(
        f"rebuild: {editor.finish(outcome)} ({editor.status.message}) in {outcome.duration_s:.1f} s"
    )
    for old, new in zip(before.keyframes, editor.model.keyframes, strict=True):
        if old.constraint_ids != new.constraint_ids or old.status != new.status:
            print(
                f"  keyframe {new.index:2d}: {', '.join(sorted(new.constraint_ids))} "
                f"({old.status} -> {new.status}, feasibility {new.feasibility:.0%})"
            )
    assert editor.reconstruction is not None
    print(f"after: compliance {editor.reconstruction.compliance:.1%}, can undo: {editor.can_undo}")


if __name__ == "__main__":
    main()
