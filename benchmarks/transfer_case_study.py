"""The transfer case study (thesis §2.3.3) over seeds: grasp-A demos, upright restated for grasp B.

    python benchmarks/transfer_case_study.py [--a-counts 4 6 8] [--b-seeds 5] [--skill-seeds 3]

For every number of grasp-A scripted demos, grasp-B demo seed and skill seed: build with the
grasp-A demos alone under ``upright`` restated for grasp B (the cup turned 90° about the tool's
approach axis), then with one grasp-B demonstration added. Per trial it records the skill's own
report — infeasible boundary keyframes, their valid relearning samples and worst constraint, the
reconstruction's success, reason, compliance and collisions — and prints the totals. The test
``tests/test_case_study_transfer.py`` asserts one of these trials (6 demos, seeds 1 and 0).
"""

from __future__ import annotations

import argparse
from typing import Any

from _common import save

from arc_editor.constraints import ConstraintSet
from arc_editor.demogen import generate_pouring_demos, orientation_for_grasp
from arc_editor.lfd import build_skill
from arc_editor.lfd.skill import Skill
from arc_editor.robot import Sawyer
from arc_editor.scene import Scene, load_scene
from arc_editor.workspace import builtin_constraints, builtin_learning_parameters


def skill_report(skill: Skill, robot: Sawyer, scene: Scene) -> dict[str, Any]:
    """The skill's boundary keyframes and one reconstruction, as the skill reports them."""
    samples = skill.params.relearn_samples
    boundaries = [
        {
            "keyframe": k.index,
            "constraints": sorted(k.constraint_ids),
            "status": k.status,
            "valid_samples": round(k.feasibility * samples),
            "worst_constraint": k.worst_constraint(),
        }
        for k in skill.keyframes
        if k.kind == "boundary"
    ]
    reconstruction = skill.reconstruct(robot, scene=scene)
    return {
        "boundaries": boundaries,
        "success": reconstruction.success,
        "reason": reconstruction.reason,
        "compliance": reconstruction.compliance,
        "collisions": reconstruction.collisions,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--a-counts", type=int, nargs="+", default=[4, 6, 8])
    parser.add_argument("--b-seeds", type=int, default=5, help="grasp-B demo seeds 1..N")
    parser.add_argument("--skill-seeds", type=int, default=3, help="skill seeds 0..N-1")
    args = parser.parse_args()
    robot, scene = Sawyer(), load_scene("pouring")
    receptacle = scene.points["receptacle"].position[:2]
    params = builtin_learning_parameters()
    taught = ConstraintSet.load(builtin_constraints("pouring"))
    transferred = taught.with_constraint(orientation_for_grasp(taught["upright"], "b"))
    trials = []
    for count in args.a_counts:
        grasp_a = generate_pouring_demos(
            robot, scene, count=count, seed=0, receptacle_xy=receptacle
        )
        for b_seed in range(1, args.b_seeds + 1):
            grasp_b = generate_pouring_demos(
                robot, scene, count=1, seed=b_seed, receptacle_xy=receptacle, grasp="b"
            )
            for seed in range(args.skill_seeds):
                before = build_skill(grasp_a, transferred, robot=robot, params=params, seed=seed)
                after = build_skill(
                    [*grasp_a, *grasp_b], transferred, robot=robot, params=params, seed=seed
                )
                trial = {
                    "grasp_a_demos": count,
                    "grasp_b_seed": b_seed,
                    "skill_seed": seed,
                    "before": skill_report(before, robot, scene),
                    "after": skill_report(after, robot, scene),
                }
                trials.append(trial)

    def infeasible(report: dict[str, Any]) -> list[dict[str, Any]]:
        return [b for b in report["boundaries"] if b["status"] == "infeasible"]

    failed = [
        t
        for t in trials
        if infeasible(t["before"])
        and all(b["valid_samples"] == 0 for b in infeasible(t["before"]))
        and not t["before"]["success"]
    ]
    repaired = [
        t
        for t in trials
        if not infeasible(t["after"])
        and t["after"]["success"]
        and t["after"]["compliance"] == 1.0
        and t["after"]["collisions"] == 0
    ]
    kept = [
        b["valid_samples"]
        for t in trials
        for b in t["after"]["boundaries"]
        if "upright" in b["constraints"]
    ]
    worst = sorted({b["worst_constraint"] for t in trials for b in infeasible(t["before"])})
    compliance = [t["after"]["compliance"] for t in trials]
    summary = {
        "trials": len(trials),
        "failed_before_with_0_valid_samples": len(failed),
        "failing_constraints": worst,
        "repaired_compliant_after": len(repaired),
        "upright_boundary_valid_samples_after": [min(kept), max(kept)],
        "relearn_samples": params.relearn_samples,
        "compliance_after": [min(compliance), max(compliance)],
        "not_repaired": [
            {k: t[k] for k in ("grasp_a_demos", "grasp_b_seed", "skill_seed")} | t["after"]
            for t in trials
            if t not in repaired
        ],
    }
    print(
        f"{len(failed)}/{len(trials)} grasp-A skills fail at a boundary with 0 valid samples "
        f"(failing constraint: {', '.join(worst)}); {len(repaired)}/{len(trials)} repaired by one "
        f"grasp-B demo (all boundaries feasible, compliance 1.0, no collision); upright boundaries "
        f"keep {min(kept)}–{max(kept)} of {params.relearn_samples} samples; compliance "
        f"{min(compliance):.4f}–{max(compliance):.4f}"
    )
    for t in summary["not_repaired"]:
        print("  not repaired:", t)
    print("saved", save("transfer_case_study", {"summary": summary, "trials": trials}))


if __name__ == "__main__":
    main()
