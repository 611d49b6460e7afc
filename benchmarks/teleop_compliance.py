"""Constraint compliance and tracking error of the three teleoperation tasks, assist off vs on.

Each task's shipped noisy tong path (``scenes/tong/<task>.json``) is followed by the live IK at
200 Hz (simulated time); compliance is the fraction of loop steps, while a constraint is toggled
on, that satisfy it. The assist-off run is the baseline measured in the same run.

    python benchmarks/teleop_compliance.py
"""

from __future__ import annotations

from _common import save

from arc_editor.constraints import ConstraintSet
from arc_editor.paths import CONSTRAINTS_DIR
from arc_editor.robot import Sawyer
from arc_editor.scene import load_scene
from arc_editor.teleop.headless import run_tong_path
from arc_editor.teleop.solver import TeleopSolver
from arc_editor.teleop.tong_path import load_tong_path, tong_path_file
from arc_editor.teleop.tong_script import TASKS


def main() -> None:
    robot = Sawyer()
    rows = {}
    for task in TASKS:
        scene = load_scene(task)
        constraints = ConstraintSet.load(CONSTRAINTS_DIR / f"{task}.json")
        path = load_tong_path(tong_path_file(task))
        row = {}
        for assist in (False, True):
            solver = TeleopSolver(
                robot, scene, constraints=list(constraints.values()), assist=assist
            )
            row["on" if assist else "off"] = run_tong_path(
                solver, path, constraints, scene_name=task
            ).summary()
        rows[task] = row
        for cid in row["on"]["compliance_percent"]:
            off = row["off"]["compliance_percent"][cid]
            on = row["on"]["compliance_percent"][cid]
            print(
                f"{task:13s} {cid:11s} compliance {off:5.1f} % → {on:5.1f} % with assist; "
                f"tracking p95 {row['off']['tracking_error_mm']['p95']:.1f} → "
                f"{row['on']['tracking_error_mm']['p95']:.1f} mm, IK step p99 "
                f"{row['on']['step_ms']['p99']:.2f} ms"
            )
    print(f"saved {save('teleop_compliance', {'tasks': rows})}")


if __name__ == "__main__":
    main()
