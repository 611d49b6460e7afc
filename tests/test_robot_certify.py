"""Certified motions: the displacement bound holds, thin obstacles are not stepped over, and the
certified verdicts agree with a fine dense check on real paths."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from real_data import require_data

from arc_editor.geometry import quaternion_z_to
from arc_editor.robot import CollisionWorld, Sawyer
from arc_editor.robot.certify import Certifier, certify_path
from arc_editor.robot.fcl_world import FclWorld
from arc_editor.robot.link_geometry import RobotLink
from arc_editor.scene import CollisionShape, Scene, load_scene

DENSE_STEP = 0.025
"""The reconstruction's/planners' sampled check spacing the issue names (rad)."""
FINE_STEP = 0.002
"""A dense check fine enough to stand as ground truth on the Sawyer's paths (≲ 2.6 mm)."""


def _surface_points(link: RobotLink, rng: np.random.Generator) -> np.ndarray:
    """Points of a geom's boundary in its frame: corners / rim / random surface points."""
    a, b, c = link.size
    if link.kind == "box":
        signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
        return signs * np.array([a, b, c])
    if link.kind == "sphere":
        directions = rng.normal(size=(16, 3))
        return a * directions / np.linalg.norm(directions, axis=1, keepdims=True)
    angles = rng.uniform(0.0, 2 * np.pi, 16)
    rim = np.stack([a * np.cos(angles), a * np.sin(angles), rng.choice([-b, b], 16)], axis=1)
    return rim


def _worst_ratio(
    world: FclWorld, radii: np.ndarray, motions: list[tuple], points: list
) -> np.ndarray:
    """Per link, the largest (sampled displacement) / (bound) over the motions and fractions."""
    worst = np.zeros(len(world.links))
    for q0, delta in motions:
        bound = np.abs(delta) @ radii
        p0, r0 = world.geom_poses(q0)
        start = [p0[k] + points[k] @ r0[k].T for k in range(len(points))]
        for t in (0.25, 0.5, 1.0):
            pt, rt = world.geom_poses(q0 + t * delta)
            for k in range(len(points)):
                moved = np.linalg.norm(pt[k] + points[k] @ rt[k].T - start[k], axis=1).max()
                if bound[k] > 0:
                    worst[k] = max(worst[k], moved / (t * bound[k]))
                else:
                    assert moved < 1e-12  # the base does not move
    return worst


def test_the_link_radii_bound_every_sampled_displacement(robot: Sawyer) -> None:
    """Random motions: no sampled point of any link moves farther than Σ|Δqᵢ|·rᵢₖ from where it
    started, at any fraction of the motion; one joint at a time, each link's bound is nearly
    reached (≥ 85 %), so the bound is sound and not vacuous."""
    world = FclWorld(robot, [])
    radii = Certifier(world).radii
    rng = np.random.default_rng(11)
    points = [_surface_points(link, rng) for link in world.links]
    lower, upper = robot.joint_limits.lower, robot.joint_limits.upper
    motions = [(rng.uniform(lower, upper), rng.uniform(-0.6, 0.6, 7)) for _ in range(40)]
    worst = _worst_ratio(world, radii, motions, points)
    assert worst.max() <= 1.0 + 1e-9, worst
    single = []
    for _ in range(60):
        delta = np.zeros(7)
        delta[rng.integers(7)] = 0.3
        single.append((rng.uniform(lower, upper), delta))
    tight = _worst_ratio(world, radii, single, points)
    assert tight.max() <= 1.0 + 1e-9, tight
    assert tight[1:].min() > 0.85, tight  # links 1.. move


def _plate_between_samples(robot: Sawyer) -> tuple[np.ndarray, np.ndarray, CollisionShape]:
    """Two waypoints 0.1 rad apart in every joint and a 3 mm plate (2 x 2 cm) across the
    fingertip's path halfway between two 0.025 rad samples, facing the way it moves."""
    world = FclWorld(robot, [])
    q0 = np.array([0.0, -0.4, 0.0, 1.2, 0.0, 0.8, 0.0])
    q1 = q0 + np.array([0.1, 0.1, 0.1, -0.1, 0.1, 0.1, 0.1])
    count = int(np.ceil(np.max(np.abs(q1 - q0)) / DENSE_STEP))
    finger = world.link_names.index("l_finger")

    def tip(t: float) -> np.ndarray:
        positions, rotations = world.geom_poses(q0 + t * (q1 - q0))
        return positions[finger] + rotations[finger] @ np.array([0.0, 0.0, 0.03])

    middle = 1.5 / count
    heading = tip(middle + 1e-4) - tip(middle)
    plate = CollisionShape(
        "plate",
        "box",
        tuple(tip(middle).tolist()),
        tuple(quaternion_z_to(heading / np.linalg.norm(heading)).tolist()),
        (0.02, 0.02, 0.003),
    )
    return q0, q1, plate


def test_a_thin_plate_stepped_over_by_the_dense_check_is_caught(robot: Sawyer) -> None:
    q0, q1, plate = _plate_between_samples(robot)
    world = CollisionWorld(robot, [plate])
    count = int(np.ceil(np.max(np.abs(q1 - q0)) / DENSE_STEP))
    samples = q0 + np.linspace(0.0, 1.0, count + 1)[:, None] * (q1 - q0)
    assert not world.in_collision(samples).any()  # every sample misses the plate …
    assert not world.motion_in_collision(q0, q1, step=DENSE_STEP)
    assert world.in_collision(q0 + 1.5 / count * (q1 - q0))  # … which the motion goes through
    verdict = world.motion_verdict(q0, q1)
    assert not verdict.free and verdict.certain
    assert (verdict.link, verdict.obstacle) == ("l_finger", "plate")
    assert 1.0 / count < verdict.fraction < 1.5 / count  # between the two samples, before the
    assert world.in_collision(verdict.q)  # plate's centre, and the reported state touches it
    assert world.motion_in_collision(q0, q1)  # the certified check (no step)
    # first contact: every state before it is free
    before = q0 + np.linspace(0.0, verdict.fraction - 1e-3, 200)[:, None] * (q1 - q0)
    assert not world.in_collision(before).any()


def _bead_below_the_sweep(
    robot: Sawyer, gap: float
) -> tuple[np.ndarray, np.ndarray, CollisionShape]:
    """A base-yaw motion (joint 0 only, 0.2 rad), gripper pointing down, and a 1 cm sphere
    ``gap`` below the lowest fingertip corner at its middle. Yaw keeps every point's height, and
    nothing of the robot is lower than that corner, so the motion's closest approach is ``gap``."""
    q0 = np.array([-0.1, -0.4, 0.0, 1.2, 0.0, 0.8, 0.0])
    q1 = q0 + np.array([0.2, 0, 0, 0, 0, 0, 0])
    world = FclWorld(robot, [])
    positions, rotations = world.geom_poses(0.5 * (q0 + q1))
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
    corners = np.vstack(
        [
            positions[k] + (signs * np.array(world.links[k].size)) @ rotations[k].T
            for k in (world.link_names.index("l_finger"), world.link_names.index("r_finger"))
        ]
    )
    corner = corners[np.argmin(corners[:, 2])]
    radius = 0.01
    centre = corner - np.array([0.0, 0.0, gap + radius])
    return q0, q1, CollisionShape("bead", "sphere", tuple(centre.tolist()), size=(radius,))


def test_a_graze_closer_than_the_floor_is_not_called_free(robot: Sawyer) -> None:
    """20 µm of clearance, less than the bound can resolve at the 1e-4 rad floor: the dense
    check says free, certification says colliding — not certain — never free wrongly; with
    5 mm of clearance it certifies the motion free."""
    q0, q1, bead = _bead_below_the_sweep(robot, 2e-5)
    world = CollisionWorld(robot, [bead])
    clearance = world.exact.clearance(0.5 * (q0 + q1))
    assert clearance.obstacle == "bead"
    assert abs(clearance.nearest - 2e-5) < 1e-9  # the fingertip corner is the nearest point
    assert not world.motion_in_collision(q0, q1, step=DENSE_STEP)
    verdict = world.motion_verdict(q0, q1)
    assert not verdict.free and not verdict.certain
    assert verdict.link in {"l_finger", "r_finger"} and verdict.obstacle == "bead"
    assert abs(verdict.fraction - 0.5) < 0.1  # where the sweep comes closest
    q0, q1, bead = _bead_below_the_sweep(robot, 5e-3)
    assert CollisionWorld(robot, [bead]).motion_verdict(q0, q1).free


def _dense_segment_hits(world: CollisionWorld, qs: np.ndarray, step: float) -> list[bool]:
    return [world.motion_in_collision(a, b, step=step) for a, b in itertools.pairwise(qs)]


def _agree(world: CollisionWorld, qs: np.ndarray) -> tuple[int, int]:
    """(segments, colliding segments), asserting certified == fine dense on each segment."""
    certified = [not v.free for v in world.path_verdicts(qs)]
    dense = _dense_segment_hits(world, qs, FINE_STEP)
    disagreements = [i for i, (c, d) in enumerate(zip(certified, dense, strict=True)) if c != d]
    assert not disagreements, disagreements
    return len(certified), sum(certified)


@pytest.fixture(scope="module")
def builtin_waypoints() -> tuple[np.ndarray, Scene]:
    from arc_editor.workspace import open_skill_editor, open_workspace

    workspace = open_workspace()
    editor = open_skill_editor(workspace)
    assert editor is not None and editor.reconstruction is not None
    return np.array([w.q for w in editor.reconstruction.waypoints]), workspace.scene


def test_certified_and_dense_agree_on_the_builtin_reconstruction(
    robot: Sawyer, builtin_waypoints: tuple[np.ndarray, Scene]
) -> None:
    qs, scene = builtin_waypoints
    segments, colliding = _agree(CollisionWorld.for_scene(robot, scene), qs)
    assert segments == len(qs) - 1 and colliding == 0
    # the narrow-gap box switched on blocks some of the same lines: both checks say which
    gap = CollisionWorld.for_scene(robot, scene.with_obstacle_enabled("narrow_gap_box", True))
    segments, colliding = _agree(gap, qs)
    assert 0 < colliding < segments
    verdicts = certify_path(robot, scene, qs)
    assert [v.free for v in verdicts] == [True] * segments


def test_certified_and_dense_agree_on_domain_iii_plans(robot: Sawyer) -> None:
    """Plans of the real pouring data (IPD, KF+resample points: bridged off the manifolds, and
    most succeed), with and without the narrow-gap box."""
    from arc_editor.bench.ipd import IpdCondition, domain3_cases, domain_settings
    from arc_editor.planning.ipd import plan_ipd

    root = require_data("cairo_lfd", "ipd_pouring")
    cases = [c for c in domain3_cases(root, robot=robot) if c.participant == "participant_1"]
    checked = 0
    for case in cases:
        condition = IpdCondition("biased", "kf+resample", case.narrow_gap)
        result = plan_ipd(case.problem, domain_settings(3, condition, 5.0), seed=0)
        if not result.success:
            continue
        world = CollisionWorld.for_scene(robot, case.problem.space.scene)
        segments, colliding = _agree(world, result.path.q)
        assert colliding == 0  # a successful plan passed the certified re-check
        checked += segments
    assert checked > 100


def test_certify_path_of_one_state_and_repeated_states(robot: Sawyer) -> None:
    scene = load_scene("pouring")
    assert certify_path(robot, scene, np.zeros((1, 7))) == []
    verdicts = certify_path(robot, scene, np.zeros((3, 7)))
    assert [v.free for v in verdicts] == [True, True]
