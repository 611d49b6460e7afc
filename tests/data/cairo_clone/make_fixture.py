"""Write the tiny synthetic clone tree beside this file (run once; the output is committed).

Every number is made up here (seed 0): nothing is copied from the lab's repositories. Only the
folder names, file names and JSON shapes follow cairo-lfd and cairo_2d_sim (see README.md).
``python tests/data/cairo_clone/make_fixture.py`` rewrites the tree identically.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
LFD = HERE / "cairo-lfd" / "lfd_experiments" / "experiment_data"
SIM = HERE / "cairo_2d_sim" / "data" / "experiments"


def write(path: Path, payload: object) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(payload, indent=1) + "\n")


def sawyer_frames(rng: np.random.Generator, labels: list[list[int]], joint_key: str) -> list:
    """One frame per label list: joints drifting from a start pose, a tool pose near upright."""
    q = np.array([0.59, 0.51, -0.59, 0.62, 0.99, -0.88, -1.38])
    frames = []
    for i, applied in enumerate(labels):
        q = q + rng.normal(0.0, 0.01, 7)
        tilt = math.radians(2.0 + i)
        xyzw = [math.sin(tilt / 2), 0.0, 0.0, math.cos(tilt / 2)]
        robot: dict[str, object] = {
            "id": 1,
            joint_key: [round(float(v), 6) for v in q],
            "position": [round(0.6 + 0.01 * i, 6), round(-0.3 + 0.005 * i, 6), 0.2],
            "orientation": [round(v, 9) for v in xyzw],
        }
        robot["gripper" if joint_key == "joints" else "gripper_position"] = 0.03
        frames.append(
            {
                "time": round(10.0 + 0.05 * i, 3),
                "applied_constraints": applied,
                "triggered_constraints": [],
                "items": [],
                "robot": robot,
            }
        )
    return frames


def agent_frames(rng: np.random.Generator, count: int) -> list:
    frames = []
    for i in range(count):
        x, y = 100.0 + 40.0 * i + rng.normal(0, 1), 500.0 + rng.normal(0, 1)
        robot = {"time": 1700000000.0 + 0.1 * i, "x": round(x, 3), "y": round(y, 3), "theta": 360}
        flags = {"c1": 3 <= i < 6, "c2": 5 <= i < 8, "c3": i >= 8}
        frames.append({"robot": robot, "applied_constraints": flags})
    return frames


REPAIR_CONFIG = {
    "settings": {"planner": "RRTkConfigDefault"},
    "constraints": [
        {
            "class": "HeightConstraint",
            "init_args": {
                "constraint_id": 1,
                "item_id": 1,
                "reference_height": 0.0,
                "threshold_distance": 0.25,
            },
        },
        {
            "class": "OrientationConstraint",
            "init_args": {"constraint_id": 2, "item_id": 1, "threshold_angle": 20, "axis": "x"},
        },
    ],
    "items": [],
    "robots": [
        {
            "class": "SawyerRobot",
            "init_args": {"item_id": 1, "upright_pose": {"orientation": [0.0, 0.0, 0.0, 1.0]}},
        }
    ],
}
OLD_DIALECT_CONFIG = {
    "constraints": [
        {
            "class": "UprightConstraint",
            # the older dialect (id, item, button), keys deliberately not in the lab's order
            "init_args": {
                "axis": "x",
                "button": "right_button_circle",
                "threshold_angle": 20,
                "item": 1,
                "id": 1,
            },
        },
        {
            "class": "HeightConstraint",
            "init_args": {
                "threshold_distance": 0.1,
                "id": 2,
                "reference_height": 0.05,
                "button": "right_button_square",
                "item": 1,
            },
        },
    ],
    "items": [],
    "robots": [
        {
            "class": "SawyerRobot",
            "init_args": {"id": 1, "upright_pose": {"orientation": [0.0, 0.0, 0.0, 1.0]}},
        }
    ],
}
IPD_CONFIG = {
    "settings": {"modeling_settings": {"bandwidth": 0.15, "number_of_samples": 100}},
    "constraints": [
        {
            "class": "ConeConstraint",
            "init_args": {
                "constraint_id": 1,
                "item_id": 1,
                "threshold_angle": 15,
                "reference_orientation": [0.0, 0.0, 0.0, 1.0],
            },
        },
        {
            "class": "OverUnderConstraint",
            "init_args": {
                "constraint_id": 2,
                "above_item_id": 1,
                "below_item_id": 2,
                "threshold_distance": 0.075,
                "reference_pose": {"position": [0.7, -0.3, -0.2], "orientation": [0, 0, 0, 1]},
                "axis": "z",
            },
        },
        {
            "class": "PlanarConstraint",
            "init_args": {
                "constraint_id": 3,
                "item_id": 1,
                "reference_position": 0.15,
                "threshold_distance": 0.0,
                "direction": "positive",
                "axis": "z",
            },
        },
    ],
    "items": [],
    "robots": [{"class": "SawyerRobot", "init_args": {"item_id": 1}}],
}


def main() -> None:
    rng = np.random.default_rng(0)
    repair = LFD / "cc_lfd" / "cup_pour_repair"
    write(repair / "config.json", REPAIR_CONFIG)
    (repair / "README.md").write_text("Synthetic: 1 poor, 1 constrained, 2 good demos.\n")
    poor = sawyer_frames(rng, [[]] * 6, "joints")
    constrained = sawyer_frames(rng, [[], [1, 2], [1, 2], [2], [2], []], "joints")
    good = [sawyer_frames(rng, [[]] * 6, "joints") for _ in range(2)]
    # a clone copies the same recordings into every repair folder
    write(repair / "repairs" / "broken" / "raw" / "poor_raw_demonstration1.json", poor)
    folder = repair / "repairs" / "constraint_repaired" / "raw"
    write(folder / "poor_raw_demonstration1.json", poor)
    write(folder / "constrained_demonstration.json", constrained)
    for name, count in (("01_repairs", 1), ("02_repairs", 2)):
        folder = repair / "repairs" / name / "raw"
        write(folder / "poor_raw_demonstration1.json", poor)
        for k in range(count):
            write(folder / f"raw_demonstration{k}.json", good[k])
    labeled = repair / "repairs" / "02_repairs" / "labeled" / "labeled_demonstration0.json"
    write(labeled, [{"keyframe_id": 1, "keyframe_type": "constraint_transition"}])

    transfer = LFD / "cc_lfd" / "transfer_learning"
    write(transfer / "flat_config.json", OLD_DIALECT_CONFIG)
    upright = sawyer_frames(rng, [[], [1], [1], [1, 2], [1], []], "joints")
    horizontal = transfer / "horizontal_upright" / "raw"
    write(horizontal / "horizontal_upright_demonstration1.json", upright)
    write(transfer / "raw_demonstration0.json", upright)

    pouring = LFD / "ipdrelax" / "pouring"
    write(pouring / "config.json", IPD_CONFIG)
    labels = [[1], [1], [1, 3], [1, 3], [2], [2], [1, 2], [1, 2]]
    for participant, names in (("participant_1", ("a", "b")), ("participant_2", ("c",))):
        for name in names:
            frames = sawyer_frames(rng, labels, "joint_angle")
            write(pouring / participant / "raw" / f"raw_demo_{name}.json", frames)
        write(pouring / participant / f"serialization_{participant}.json", {"keyframes": {}})
    (pouring / "participant_2" / "raw" / "notes.json").write_text('{"unfinished": \n')
    old = sawyer_frames(rng, labels, "joint_angle")
    write(pouring / "deprecated_scenario" / "1" / "raw" / "raw_demo_old.json", old)
    write(LFD / "acc_lfd" / "perimeter" / "config.json", OLD_DIALECT_CONFIG)

    for participant, count in (("participant_1", 2), ("participant_2", 1)):
        for k in range(count):
            frames = agent_frames(rng, 10)
            write(SIM / participant / "input" / f"{participant}_{k}_demo.json", frames)
        write(SIM / participant / "gold" / "gold_demo.json", agent_frames(rng, 10))
        write(SIM / participant / "output" / "1_0_kf.json", {"path": [[0, 0], [1, 1]]})
    write(SIM / "output_combined" / "1_0_kf.json", {"path": []})


if __name__ == "__main__":
    main()
