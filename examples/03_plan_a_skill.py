"""Plan a constraint-compliant path through the built-in skill with IPD-Relaxation.

Where example 01 interpolates between keyframe waypoints (and checks compliance afterwards),
planning makes compliance the goal: it finds intersection points at every constraint transition
(Omega Optimization), then plans each segment on its constraint manifold (CBiRRT) and re-checks
the whole path densely. This is what `arc-editor plan` does without ``--skill``.

    .venv/bin/python examples/03_plan_a_skill.py
"""

from __future__ import annotations

from arc_editor.planning.ipd import IpdSettings, plan_ipd
from arc_editor.planning.metrics import path_metrics
from arc_editor.planning.skill_problem import IPD_BANDWIDTH, skill_problem
from arc_editor.workspace import open_skill_editor, open_workspace


def main() -> None:
    workspace = open_workspace("pouring")
    editor = open_skill_editor(workspace, seed=0)
    assert editor is not None
    problem = skill_problem(
        editor.model, workspace.robot, workspace.scene, bandwidth=IPD_BANDWIDTH, name="pouring"
    )
    settings = IpdSettings(
        method="oo", sampling="biased", planner="cbirrt", segment_time_limit=10.0
    )
    result = plan_ipd(problem, settings, seed=0)

    print(f"success: {result.success} {result.reason}".rstrip())
    for segment in result.segments:
        ids = "+".join(sorted(segment.constraint_ids)) or "unconstrained"
        states = segment.path.states
        print(f"  segment {ids:40s} {states:4d} states, compliance {segment.compliance:.0%}")
    if result.success:
        path = result.path
        metrics = path_metrics(path.q, problem.space.task_points(path.q), path.compliant, None)
        print(f"states: {path.states}, planning time {result.planning_time_s:.1f} s")
        joints = metrics.path_length_q
        print(f"path length: {metrics.path_length:.3f} m ({joints:.2f} rad in joint space)")


if __name__ == "__main__":
    main()
