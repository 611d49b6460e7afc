"""CPU time of the planners' inner step: projecting a configuration onto constraints.

Every CBiRRT extension step, Omega Optimization's candidates and the keyframe repairs project
with :func:`project_onto`; each of its iterations asks the space for the constraints' IK rows
(forward kinematics, the world Jacobian, one row per term) and tests the constraints where it
converges. This times 400 projections from uniform random configurations onto the real Domain
III pouring constraints (upright, over the receptacle, above the table) in the pouring scene,
CPU time (``time.process_time``, so a shared machine's preemption does not count), the best of
``--repeats``; baseline in the same run: the forward kinematics and Jacobian alone, per
iteration, so the ratio is what the constraint rows and the step add. The converged count and
a checksum of the results say whether a change kept the answers.

    python benchmarks/projection_speed.py [--repeats 5] [--starts 400]

To compare two trees on the same machine, run it with ``PYTHONPATH=<other checkout>`` too.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from _common import save

from arc_editor.constraints import load_cairo_config
from arc_editor.paths import data_dir
from arc_editor.planning.projection import project_onto
from arc_editor.planning.space import SawyerSpace
from arc_editor.robot import Sawyer
from arc_editor.scene import load_scene


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--starts", type=int, default=400)
    args = parser.parse_args()
    config = data_dir() / "cairo_lfd" / "ipd_pouring" / "config.json.gz"
    if not config.exists():
        raise SystemExit(f"needs the real data: {config} is missing (set $ARC_EDITOR_DATA)")
    constraints = load_cairo_config(config)
    robot = Sawyer()
    by_id = {key: constraints[key] for key in constraints}
    space = SawyerSpace(robot, by_id, load_scene("pouring"))
    ids = frozenset(constraints)
    starts = np.random.default_rng(0).uniform(space.lower, space.upper, size=(args.starts, 7))
    projection, kinematics = [], []
    for _ in range(args.repeats):
        begin = time.process_time()
        results = [project_onto(space, ids, q, margin=0.01, max_iterations=30) for q in starts]
        projection.append(time.process_time() - begin)
        iterations = sum(result.iterations + 1 for result in results)
        begin = time.process_time()
        for result in results:
            for _ in range(result.iterations + 1):
                robot.fk_pose(result.q)
                robot.jacobian(result.q)
        kinematics.append((time.process_time() - begin) / iterations)
    per_projection = min(projection) / args.starts
    per_iteration = min(projection) / iterations
    converged = sum(result.converged for result in results)
    checksum = float(np.round(np.sum([result.q for result in results]), 6))
    ratio = per_iteration / min(kinematics)
    print(
        f"projection onto {len(ids)} constraints: {per_projection * 1e3:.3f} ms each "
        f"({iterations / args.starts:.1f} iterations, {per_iteration * 1e6:.0f} µs per iteration"
        f" = {ratio:.1f}x FK + Jacobian alone, {min(kinematics) * 1e6:.0f} µs); "
        f"converged {converged}/{args.starts}, checksum {checksum}"
    )
    path = save(
        "projection_speed",
        {
            "starts": args.starts,
            "repeats": args.repeats,
            "ms_per_projection": per_projection * 1e3,
            "us_per_iteration": per_iteration * 1e6,
            "us_fk_jacobian": min(kinematics) * 1e6,
            "ratio_to_kinematics": ratio,
            "converged": converged,
            "checksum": checksum,
        },
    )
    print(f"saved {path}")


if __name__ == "__main__":
    main()
