"""The thesis's transfer case study (§2.3.3), on the project's own scripted demonstrator.

A pouring skill is taught with grasp A (tool x up when the cup is upright). A new cup is held
orthogonally — grasp B, turned 90° about the tool's approach axis — so "upright" is now stated
about tool y. Interpreted against the grasp-A demonstrations, that constraint "universally results
in skill failure, as at least one boundary keyframe distribution is unable to produce any viable
samples"; one demonstration under the new grasp repairs it. The skill's own report (keyframe
status, feasibility, per-constraint rejections, the reconstruction's reason) is what is asserted.
"""

from __future__ import annotations

import numpy as np
import pytest

from arc_editor.constraints import ConstraintSet
from arc_editor.demogen import (
    generate_pouring_demos,
    orientation_for_grasp,
    upright_quaternion_wxyz,
)
from arc_editor.demos.model import Demonstration
from arc_editor.lfd import build_skill
from arc_editor.lfd.skill import Skill
from arc_editor.robot import Sawyer
from arc_editor.scene import Scene, load_scene
from arc_editor.workspace import builtin_constraints, builtin_learning_parameters

GRASP_A_DEMOS = 6
SEED = 0
PARAMS = builtin_learning_parameters()  # how the built-in pouring skill is taught


@pytest.fixture(scope="module")
def scene() -> Scene:
    return load_scene("pouring")


@pytest.fixture(scope="module")
def demos(robot: Sawyer, scene: Scene) -> dict[str, list[Demonstration]]:
    receptacle = scene.points["receptacle"].position[:2]
    grasp_a = generate_pouring_demos(
        robot, scene, count=GRASP_A_DEMOS, seed=SEED, receptacle_xy=receptacle
    )
    grasp_b = generate_pouring_demos(
        robot, scene, count=1, seed=SEED + 1, receptacle_xy=receptacle, grasp="b"
    )
    return {"a": grasp_a, "b": grasp_b}


@pytest.fixture(scope="module")
def constraints() -> dict[str, ConstraintSet]:
    """The built-in pouring constraints as taught (grasp A) and as stated for the new cup."""
    taught = ConstraintSet.load(builtin_constraints("pouring"))
    upright = taught["upright"]
    transferred = orientation_for_grasp(upright, "b")
    assert (upright.axis, transferred.axis) == ("x", "y")
    np.testing.assert_allclose(
        transferred.reference_quaternion_wxyz, upright_quaternion_wxyz("b"), atol=1e-9
    )
    return {"a": taught, "b": taught.with_constraint(transferred)}


def upright_boundaries(skill: Skill) -> list:
    return [k for k in skill.keyframes if k.kind == "boundary" and "upright" in k.constraint_ids]


def upright_angles_deg(constraints: ConstraintSet, demo: Demonstration) -> np.ndarray:
    labelled = np.array(["upright" in ids for ids in demo.applied])
    theta, _ = constraints["upright"].angles(
        demo.positions[labelled], demo.quaternions_wxyz[labelled]
    )
    return np.degrees(theta)


def test_the_transferred_constraint_is_about_the_axis_vertical_under_grasp_b(
    robot: Sawyer,
    scene: Scene,
    demos: dict[str, list[Demonstration]],
    constraints: dict[str, ConstraintSet],
) -> None:
    # The same script under grasp B: the restated cone measures the cup as the taught one does.
    (same_script,) = generate_pouring_demos(
        robot,
        scene,
        count=1,
        seed=SEED,
        receptacle_xy=scene.points["receptacle"].position[:2],
        grasp="b",
    )
    np.testing.assert_allclose(
        upright_angles_deg(constraints["b"], same_script),
        upright_angles_deg(constraints["a"], demos["a"][0]),
        atol=1.0,
    )
    # Grasp B holds the cup upright about tool y exactly where grasp A does about tool x ...
    assert upright_angles_deg(constraints["b"], demos["b"][0]).max() < 5.0
    assert upright_angles_deg(constraints["a"], demos["a"][0]).max() < 15.0
    # ... and the grasp-A demonstrations hold tool y ~90° away from the new reference.
    for demo in demos["a"]:
        assert upright_angles_deg(constraints["b"], demo).min() > 75.0


def test_transfer_fails_at_a_boundary_then_one_new_demonstration_repairs_it(
    robot: Sawyer,
    scene: Scene,
    demos: dict[str, list[Demonstration]],
    constraints: dict[str, ConstraintSet],
) -> None:
    # Control: the grasp-A skill under the constraint as taught is feasible at every boundary.
    taught = build_skill(demos["a"], constraints["a"], robot=robot, seed=SEED, params=PARAMS)
    assert all(k.status == "ok" for k in taught.keyframes if k.kind == "boundary")

    # Transfer: the same demonstrations, upright stated about grasp B's vertical axis.
    failed = build_skill(demos["a"], constraints["b"], robot=robot, seed=SEED, params=PARAMS)
    infeasible = [k for k in upright_boundaries(failed) if k.status == "infeasible"]
    assert infeasible, "no boundary keyframe lost its samples"
    samples = failed.params.relearn_samples
    for keyframe in infeasible:
        assert keyframe.feasibility == 0.0
        assert keyframe.points is not None and len(keyframe.points) == 0  # 0 valid samples
        assert keyframe.worst_constraint() == "upright"
        assert keyframe.violations["upright"] == samples  # it rejected every sample
        others = {c: n for c, n in keyframe.violations.items() if c != "upright"}
        assert all(n < samples for n in others.values())  # no other constraint explains it
    first = infeasible[0]
    reconstruction = failed.reconstruct(robot, scene=scene)
    assert not reconstruction.success and reconstruction.path is None
    assert f"boundary keyframe {first.index} is infeasible" in reconstruction.reason
    assert "upright" in reconstruction.reason

    # Repair: one grasp-B demonstration added, the skill relearnt.
    repaired = build_skill(
        [*demos["a"], *demos["b"]], constraints["b"], robot=robot, seed=SEED, params=PARAMS
    )
    boundaries = [k for k in repaired.keyframes if k.kind == "boundary"]
    assert all(k.status == "ok" and k.feasibility > 0.0 for k in boundaries)
    assert upright_boundaries(repaired)
    reconstruction = repaired.reconstruct(robot, scene=scene)
    assert reconstruction.success, reconstruction.reason
    assert reconstruction.compliance == 1.0 and reconstruction.collisions == 0
    chosen = {w.keyframe: w for w in reconstruction.waypoints}
    upright = constraints["b"]["upright"]
    for keyframe in upright_boundaries(repaired):
        waypoint = chosen[keyframe.index]
        assert waypoint.valid_samples > 0
        assert upright.test(waypoint.position[None], waypoint.quaternion_wxyz[None])[0]
