"""Teleoperate the Sawyer along a scripted tong path, headless, and record a demonstration.

In the editor's *Teleop* folder a person drags a virtual tong and a 1 kHz IK loop (200 Hz where
the machine cannot hold 1 kHz) makes the arm follow (ARPOC-LfD). Here a timed, noisy tong path
from ``scenes/tong/`` plays that person: the same solver steps in simulated time with the
constraint assist on (the IK holds the mailbox task's "keep the letter horizontal" constraint
while it is toggled on), and a recorder samples a 20 Hz demonstration; the loop runs at 200 Hz
here, the editor's fallback rate, so the example is quick. This is what `arc-editor teleop
--assist` does.

    .venv/bin/python examples/04_teleop_headless.py
"""

from __future__ import annotations

import numpy as np

from arc_editor.constraints import ConstraintSet
from arc_editor.paths import CONSTRAINTS_DIR, SCENES_DIR
from arc_editor.robot import Sawyer
from arc_editor.scene import load_scene
from arc_editor.teleop.headless import run_tong_path
from arc_editor.teleop.solver import TeleopSolver
from arc_editor.teleop.tong_path import load_tong_path


def main() -> None:
    scene = load_scene("mailbox")
    constraints = ConstraintSet.load(CONSTRAINTS_DIR / "mailbox.json")
    path = load_tong_path(SCENES_DIR / "tong" / "mailbox.json")
    solver = TeleopSolver(
        Sawyer(), scene, constraints=list(constraints.values()), assist=True, dt=1 / 200
    )
    run = run_tong_path(solver, path, constraints, rate_hz=200.0, scene_name=scene.name)

    errors_mm = 1e3 * run.position_errors
    print(f"{len(errors_mm)} IK steps at 200 Hz, statuses {run.statuses}")
    print(
        f"tracking error: mean {np.mean(errors_mm):.1f} mm, "
        f"p95 {np.percentile(errors_mm, 95):.1f} mm, max {np.max(errors_mm):.1f} mm"
    )
    for cid, fraction in run.compliance.items():
        print(f"constraint {cid}: satisfied on {fraction:.1%} of the steps it is on")
    demo = run.demo
    print(f"frames recorded: {demo.n_frames} at 20 Hz ({demo.times[-1] - demo.times[0]:.1f} s)")


if __name__ == "__main__":
    main()
