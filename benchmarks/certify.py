"""Certified motion checks vs the dense sampled check, on the same paths in the same run.

Paths: the built-in skill's reconstruction (its waypoint lines, and the dense path at the
skill's ``interpolation_step``) and Domain III plans — IPD (KF+resample points, biased
sampling) on every participant of the real ``cairo_lfd/ipd_pouring`` data, with and without the
narrow-gap box, seeds 0…N-1 — saved as trajectory files (``--plans DIR``, reused when present)
and read back.

Per path, medians over ``--repeats``:

- *certified*: :func:`arc_editor.robot.certify.certify_path` on the path's states (every
  straight motion between consecutive states certified by conservative advancement on FCL
  distances; what the verdicts now use);
- *dense*: the exact (FCL) state check at samples no joint moves more than 0.025 rad apart
  (the planners' re-check spacing, ``CHECK_SPACING`` × resolution), which can step over a thin
  obstacle — the ratio certified / dense is the price of not stepping over anything;
- *dense (MuJoCo hull)*: the same samples with MuJoCo's convex geoms (the old verdict);
- agreement: per motion, certified vs a fine dense check (0.002 rad) — disagreements counted.

Growth with path length: the longest plan's first 1/8, 1/4, 1/2 and all of its states.

python benchmarks/certify.py [--repeats 5] [--seeds 2] [--plans DIR]
"""

from __future__ import annotations

import argparse
import itertools
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
from _common import repeat, save

from arc_editor.bench.ipd import IpdCondition, domain3_cases, domain_settings
from arc_editor.paths import data_dir
from arc_editor.planning.ipd import plan_ipd
from arc_editor.planning.trajectory import Trajectory, load_trajectory, save_trajectory
from arc_editor.robot import CollisionWorld, Sawyer
from arc_editor.robot.certify import certify_path
from arc_editor.scene import Scene
from arc_editor.workspace import open_skill_editor, open_workspace

DENSE_STEP = 0.025
FINE_STEP = 0.002


def densify(qs: np.ndarray, step: float) -> np.ndarray:
    """States no joint moves more than ``step`` apart, on the same straight lines."""
    pieces = [qs[:1]]
    for a, b in itertools.pairwise(qs):
        count = max(1, int(np.ceil(np.max(np.abs(b - a)) / step)))
        pieces.append(a + np.arange(1, count + 1)[:, None] / count * (b - a))
    return np.vstack(pieces)


def length_rad(qs: np.ndarray) -> float:
    """Joint-space length Σ‖Δq‖∞ (rad): what the dense check's sample count grows with."""
    return float(np.sum(np.max(np.abs(np.diff(qs, axis=0)), axis=1))) if len(qs) > 1 else 0.0


def domain3_plans(robot: Sawyer, seeds: int, directory: Path) -> list[tuple[str, Path, Scene]]:
    """(label, trajectory file, scene) of each successful plan; planned once, then read back."""
    root = data_dir() / "cairo_lfd" / "ipd_pouring"
    plans = []
    for case in domain3_cases(root, robot=robot):
        condition = IpdCondition("biased", "kf+resample", case.narrow_gap)
        for seed in range(seeds):
            gap = "gap" if case.narrow_gap else "no-gap"
            label = f"{case.participant} {gap} seed {seed}"
            file = directory / f"{case.participant}_{gap}_{seed}.json"
            if not file.exists():
                result = plan_ipd(case.problem, domain_settings(3, condition, 10.0), seed=seed)
                if not result.success:
                    print(f"  {label}: no plan ({result.reason})")
                    continue
                save_trajectory(
                    Trajectory(result.path, [[]] * len(result.segments), np.zeros((0, 7)), {}),
                    file,
                )
            scene = case.problem.space.scene
            assert scene is not None
            plans.append((label, file, scene))
    return plans


def measure(robot: Sawyer, label: str, qs: np.ndarray, scene: Scene, repeats: int) -> dict:
    world = CollisionWorld.for_scene(robot, scene)
    certify_path(robot, scene, qs[:2])  # build the world and the certifier outside the timing
    dense = densify(qs, DENSE_STEP)
    certified = statistics.median(repeat(lambda: certify_path(robot, scene, qs), repeats))
    exact = statistics.median(repeat(lambda: world.in_collision(dense), repeats))
    hull = statistics.median(repeat(lambda: world.in_collision_hull(dense), repeats))
    verdicts = certify_path(robot, scene, qs)
    fine = [
        bool(world.in_collision(densify(np.vstack([a, b]), FINE_STEP)).any())
        for a, b in itertools.pairwise(qs)
    ]
    disagree = sum((not v.free) != f for v, f in zip(verdicts, fine, strict=True))
    row = {
        "path": label,
        "states": len(qs),
        "length_rad": length_rad(qs),
        "dense_samples": len(dense),
        "certified_s": certified,
        "dense_exact_s": exact,
        "dense_hull_s": hull,
        "ratio_certified_to_dense_exact": certified / exact,
        "ratio_certified_to_dense_hull": certified / hull,
        "colliding_motions": sum(not v.free for v in verdicts),
        "disagreements_with_fine_dense": disagree,
    }
    print(
        f"  {label:<34} {len(qs):>5} states {row['length_rad']:6.2f} rad  certified "
        f"{1e3 * certified:7.1f} ms  dense exact {1e3 * exact:7.1f} ms  hull {1e3 * hull:6.1f} ms"
        f"  ratio {certified / exact:5.2f}  colliding {row['colliding_motions']}  "
        f"disagree {disagree}"
    )
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--plans", type=Path, default=Path(tempfile.gettempdir()) / "arc_plans")
    args = parser.parse_args()
    args.plans.mkdir(parents=True, exist_ok=True)
    began = time.perf_counter()
    robot = Sawyer()
    workspace = open_workspace()
    editor = open_skill_editor(workspace)
    assert editor is not None and editor.reconstruction is not None
    reconstruction = editor.reconstruction
    assert reconstruction.path is not None
    rows: list[dict[str, Any]] = []
    print("built-in skill's reconstruction")
    waypoints = np.array([w.q for w in reconstruction.waypoints])
    rows.append(measure(robot, "built-in waypoints", waypoints, workspace.scene, args.repeats))
    rows.append(
        measure(robot, "built-in dense path", reconstruction.path.q, workspace.scene, args.repeats)
    )
    gap_scene = workspace.scene.with_obstacle_enabled("narrow_gap_box", True)
    rows.append(measure(robot, "built-in waypoints, gap box", waypoints, gap_scene, args.repeats))
    print("Domain III plans (IPD, KF+resample, biased)")
    plans = domain3_plans(robot, args.seeds, args.plans)
    for label, file, scene in plans:
        rows.append(measure(robot, label, load_trajectory(file).path.q, scene, args.repeats))
    growth = []
    if plans:
        label, file, scene = max(plans, key=lambda p: len(load_trajectory(p[1]).path.q))
        qs = load_trajectory(file).path.q
        print(f"growth with path length ({label})")
        for share in (8, 4, 2, 1):
            part = qs[: max(2, len(qs) // share)]
            growth.append(measure(robot, f"first 1/{share}", part, scene, args.repeats))
    plan_rows = [r for r in rows if not r["path"].startswith("built-in")]
    ratios = [r["ratio_certified_to_dense_exact"] for r in plan_rows]
    summary = {
        "plans": len(plan_rows),
        "median_ratio_certified_to_dense_exact_on_plans": statistics.median(ratios)
        if ratios
        else None,
        "builtin_waypoints_ratio_certified_to_dense_exact": rows[0][
            "ratio_certified_to_dense_exact"
        ],
        "disagreements_with_fine_dense": sum(r["disagreements_with_fine_dense"] for r in rows),
    }
    print(summary)
    save(
        "certify",
        {
            "command": "python benchmarks/certify.py "
            f"--repeats {args.repeats} --seeds {args.seeds}",
            "dense_step_rad": DENSE_STEP,
            "fine_step_rad": FINE_STEP,
            "run_seconds": time.perf_counter() - began,
            "summary": summary,
            "paths": rows,
            "growth": growth,
        },
    )


if __name__ == "__main__":
    main()
