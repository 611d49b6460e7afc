"""Edit-to-redraw latency of the editor on the real pouring skill (ipd_pouring participant 1).

One edit = change the over-under radius (alternating 0.075 / 0.070 m) → Send to Robot → the
rebuilt skill's ghosts are in the scene state. Timed on the controller API the GUI calls, over
20 edits. Baseline in the same run: the core rebuild alone (``Skill.rebuild``), so the ratio is
what reconstruction, ghost and hologram refresh add.

    python benchmarks/edit_latency.py [--edits 20] [--participant 1]
"""

from __future__ import annotations

import argparse
import time

from _common import save, summary

from arc_editor.constraints import ConstraintSet
from arc_editor.demos import find_demo_files, load_demonstrations
from arc_editor.lfd import build_skill
from arc_editor.lfd.editing import SkillEditor
from arc_editor.paths import CONSTRAINTS_DIR, data_dir
from arc_editor.robot import Sawyer
from arc_editor.scene import load_scene
from arc_editor.ui.controller import EditorController
from arc_editor.ui.skill_nodes import GHOSTS_NODE


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--edits", type=int, default=20)
    parser.add_argument("--participant", type=int, default=1)
    args = parser.parse_args()
    folder = data_dir() / "cairo_lfd" / "ipd_pouring" / f"participant_{args.participant}"
    demos, errors = load_demonstrations(find_demo_files(folder))
    if errors or not demos:
        raise SystemExit(f"cannot load {folder}: {errors[:1]}")
    robot, scene = Sawyer(), load_scene("pouring")
    constraints = ConstraintSet.load(CONSTRAINTS_DIR / "pouring.json")
    skill = build_skill(demos, constraints, robot=robot, scene_name="pouring")
    editor = SkillEditor(skill, robot, scene)
    controller = EditorController(robot, scene, demos, skill_editor=editor)
    panel = controller.skill
    assert panel is not None
    latencies, rebuilds = [], []
    for edit in range(args.edits):
        radius = 0.070 if edit % 2 == 0 else 0.075
        ghosts_before = controller.state[GHOSTS_NODE]
        start = time.perf_counter()
        panel.set_slider("2", "radius", radius)
        installed = panel.send_to_robot().result(timeout=60)
        latencies.append(time.perf_counter() - start)
        if not installed or controller.state[GHOSTS_NODE] is ghosts_before:
            raise SystemExit(f"edit {edit}: rebuild failed: {editor.status.last_error}")
        model = editor.model
        edited = model.constraints.with_constraint(
            model.constraints["2"].with_params(radius=0.075 if radius == 0.070 else 0.070)
        )
        mark = time.perf_counter()
        model.rebuild(constraints=edited, robot=robot)
        rebuilds.append(time.perf_counter() - mark)
    controller.close()
    ours, base = summary(latencies), summary(rebuilds)
    ghosts = len(panel.ghost_table())
    print(
        f"real pouring skill: {len(demos)} demos, {len(skill.keyframes)} keyframes, {ghosts} ghosts"
    )
    print(
        f"edit → Send to Robot → ghosts updated: median {ours['median'] * 1e3:.0f} ms, "
        f"p95 {ours['p95'] * 1e3:.0f} ms over {args.edits} edits"
    )
    print(
        f"core rebuild alone (baseline): median {base['median'] * 1e3:.0f} ms "
        f"(ratio {ours['median'] / base['median']:.2f}x)"
    )
    path = save(
        "edit_latency",
        {
            "participant": args.participant,
            "edits": args.edits,
            "ghosts": ghosts,
            "latency_s": ours,
            "rebuild_s": base,
            "ratio": ours["median"] / base["median"],
        },
    )
    print(f"saved {path}")


if __name__ == "__main__":
    main()
