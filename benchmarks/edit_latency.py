"""Edit-to-redraw latency of the editor on the real pouring skill (ipd_pouring participant 1).

Two edits, each → Send to Robot → the rebuilt skill's ghosts are in the scene state (and, a
second span, → its path is in the scene state too: the send's future), timed on the controller
API the GUI calls, 20 of each: the over-under radius (alternating 0.070 / 0.075
m; it relearns every keyframe that uses constraint 2), and a one-keyframe assignment edit
(removing and re-applying one constraint on one intermediate keyframe: it relearns that
keyframe alone). Baseline in the same run, per edit: the core rebuild alone (``Skill.rebuild``)
of the same change, so the ratio is what reconstruction, ghost and hologram refresh add. Each
edit starts once the previous path's background certification is in.

Then the core alone on the 102-keyframe cup-pour skill: build, the upright edit (99 keyframes)
and a one-keyframe edit.

    python benchmarks/edit_latency.py [--edits 20] [--participant 1] [--cup-pour-repeats 5]
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from pathlib import Path

from _common import save, summary

from arc_editor.constraints import ConstraintSet
from arc_editor.demos import find_demo_files, load_demonstrations
from arc_editor.lfd import build_skill
from arc_editor.lfd.editing import SkillEditor
from arc_editor.lfd.skill import Skill
from arc_editor.paths import CONSTRAINTS_DIR, data_dir
from arc_editor.robot import Sawyer
from arc_editor.scene import load_scene
from arc_editor.ui.controller import EditorController
from arc_editor.ui.skill_nodes import GHOSTS_NODE
from arc_editor.ui.state import Node, SceneState, values_equal


def one_keyframe_edit(skill: Skill) -> tuple[int, str]:
    """A keyframe and a constraint it has, for an assignment edit that relearns it alone: the
    first active intermediate keyframe with a constraint."""
    for keyframe in skill.keyframes:
        if keyframe.kind == "intermediate" and keyframe.active and keyframe.constraint_ids:
            return keyframe.index, sorted(keyframe.constraint_ids)[0]
    raise SystemExit("no active intermediate keyframe with a constraint to edit")


class GhostClock:
    """Stamps the moment the ghosts node is put into the scene state after a mark: the
    measured span ends when the ghosts the Send to Robot produced are in ``controller.state``
    (the benchmark checks afterwards that they are the installed skill's ghosts)."""

    def __init__(self, state: SceneState) -> None:
        self.mark: float | None = None
        self.stamp: float | None = None
        self.node: Node | None = None
        put = state.put

        def stamped(node: Node) -> None:
            put(node)
            if node.name == GHOSTS_NODE and self.mark is not None and self.stamp is None:
                self.stamp, self.node = time.perf_counter(), node

        state.put = stamped  # type: ignore[method-assign]

    def arm(self) -> None:
        self.mark, self.stamp, self.node = time.perf_counter(), None, None


def timed_edits(
    controller: EditorController,
    edits: int,
    gui_edit: Callable[[int], None],
    core_edit: Callable[[Skill, int], Skill],
) -> dict[str, list[float] | list[int]]:
    """Per edit: GUI edit → Send to Robot → the new skill's ghosts in the scene state, and →
    its path in the scene state (the send's future: model and path installed); and the core
    rebuild of the same change on the model it started from (the baseline, in the same run)."""
    panel, editor = controller.skill, controller.skill.editor  # type: ignore[union-attr]
    assert panel is not None
    clock = GhostClock(controller.state)
    latencies, paths, rebuilds, relearnt = [], [], [], []
    for edit in range(edits):
        panel.wait_idle()  # the previous path's certification is in: edits do not overlap it
        model = editor.model
        start = time.perf_counter()
        gui_edit(edit)
        clock.arm()  # the ghosts put from here on are the send's (a send itself draws none)
        future = panel.send_to_robot()
        installed = future.result(timeout=60)
        paths.append(time.perf_counter() - start)
        if not installed or clock.stamp is None or clock.node is None:
            raise SystemExit(f"edit {edit}: rebuild failed: {editor.status.last_error}")
        latencies.append(clock.stamp - start)
        shown = controller.state[GHOSTS_NODE]
        if not values_equal(clock.node.params, shown.params):
            raise SystemExit(f"edit {edit}: the first ghosts drawn are not the installed skill's")
        panel.wait_idle()
        mark = time.perf_counter()
        rebuilt = core_edit(model, edit)
        rebuilds.append(time.perf_counter() - mark)
        relearnt.append(int(rebuilt.timings["relearnt_keyframes"]))
    return {"ghosts": latencies, "path": paths, "rebuild": rebuilds, "relearnt": relearnt}


def report(name: str, spans: dict[str, list[float] | list[int]]) -> dict:
    ours, path = summary(spans["ghosts"]), summary(spans["path"])  # type: ignore[arg-type]
    base = summary(spans["rebuild"])  # type: ignore[arg-type]
    relearnt = max(spans["relearnt"])
    ratio, path_ratio = ours["median"] / base["median"], path["median"] / base["median"]
    print(
        f"{name} (relearns {relearnt} keyframes): edit → Send to Robot → ghosts "
        f"median {ours['median'] * 1e3:.0f} ms, p95 {ours['p95'] * 1e3:.0f} ms over "
        f"{len(spans['ghosts'])} edits; core rebuild alone (baseline) median "
        f"{base['median'] * 1e3:.0f} ms (ratio {ratio:.2f}x); → path in scene state median "
        f"{path['median'] * 1e3:.0f} ms ({path_ratio:.2f}x)"
    )
    return {
        "relearnt_keyframes": relearnt,
        "latency_s": ours,
        "path_latency_s": path,
        "rebuild_s": base,
        "ratio": ratio,
        "path_ratio": path_ratio,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--edits", type=int, default=20)
    parser.add_argument("--participant", type=int, default=1)
    parser.add_argument("--cup-pour-repeats", type=int, default=5)
    args = parser.parse_args()
    folder = data_dir() / "cairo_lfd" / "ipd_pouring" / f"participant_{args.participant}"
    demos, errors = load_demonstrations(find_demo_files(folder))
    if errors or not demos:
        raise SystemExit(f"cannot load {folder}: {errors[:1]}")
    robot, scene = Sawyer(), load_scene("pouring")
    constraints = ConstraintSet.load(CONSTRAINTS_DIR / "pouring.json")
    mark = time.perf_counter()
    skill = build_skill(demos, constraints, robot=robot, scene_name="pouring")
    build_s = time.perf_counter() - mark
    editor = SkillEditor(skill, robot, scene)
    controller = EditorController(robot, scene, demos, skill_editor=editor)
    panel = controller.skill
    assert panel is not None
    loads = [load_average()]

    def radius(edit: int) -> float:
        return 0.070 if edit % 2 == 0 else 0.075

    def radius_core(model: Skill, edit: int) -> Skill:
        edited = model.constraints.with_constraint(
            model.constraints["2"].with_params(radius=radius(edit))
        )
        return model.rebuild(constraints=edited, robot=robot)

    wide = timed_edits(
        controller,
        args.edits,
        lambda edit: panel.set_slider("2", "radius", radius(edit)),
        radius_core,
    )
    loads.append(load_average())
    keyframe, constraint_id = one_keyframe_edit(editor.model)

    def assign(edit: int) -> None:
        if edit % 2 == 0:
            panel.remove_constraint(constraint_id, keyframe)
        else:
            panel.apply_constraint(constraint_id, keyframe)

    def assign_core(model: Skill, edit: int) -> Skill:
        ids = model.keyframe(keyframe).constraint_ids
        ids = ids - {constraint_id} if edit % 2 == 0 else ids | {constraint_id}
        return model.rebuild(assignments={keyframe: ids}, robot=robot)

    narrow = timed_edits(controller, args.edits, assign, assign_core)
    loads.append(load_average())
    controller.close()
    cup_pour = cup_pour_rebuilds(args.cup_pour_repeats)
    loads.append(load_average())
    ghosts = len(panel.ghost_table())
    print(
        f"real pouring skill: {len(demos)} demos, {len(skill.keyframes)} keyframes, {ghosts} "
        f"ghosts; build {build_s:.2f} s; load average {min(loads):.1f}–{max(loads):.1f}"
    )
    radius_result = report("over-under radius edit", wide)
    one_result = report(f"one-keyframe edit ({constraint_id} on keyframe {keyframe})", narrow)
    path = save(
        "edit_latency",
        {
            "participant": args.participant,
            "edits": args.edits,
            "keyframes": len(skill.keyframes),
            "ghosts": ghosts,
            "build_s": build_s,
            "load_average_1min": loads,
            "radius_edit": radius_result,
            "one_keyframe_edit": {
                "keyframe": keyframe,
                "constraint": constraint_id,
                **one_result,
            },
            "cup_pour_core": cup_pour,
        },
    )
    print(f"saved {path}")


def cup_pour_rebuilds(repeats: int) -> dict:
    """The core alone on the real cup-pour skill (4 demos, 102 keyframes; as
    ``benchmarks/lfd_build.py`` builds it): the full build, the upright 20° → 15° edit (it
    relearns 99 keyframes) and a one-keyframe assignment edit, alternating so each rebuild
    really changes the model it starts from."""
    folder = data_dir() / "cairo_lfd" / "cup_pour_repair"
    demos, errors = load_demonstrations(
        [*find_demo_files(folder / "poor"), *find_demo_files(folder / "constrained")]
    )
    if errors or not demos:
        raise SystemExit(f"cannot load {folder}: {errors[:1]}")
    robot = Sawyer()
    constraints = ConstraintSet.load(CONSTRAINTS_DIR / "cup_pour_upright20.json")
    edited = constraints.with_constraint(constraints["2"].with_params(max_angle_deg=15.0))
    builds, wide, narrow, relearnt = [], [], [], set()
    skill = build_skill(demos, constraints, robot=robot)
    keyframe, constraint_id = one_keyframe_edit(skill)
    for _ in range(repeats):
        mark = time.perf_counter()
        skill = build_skill(demos, constraints, robot=robot)
        builds.append(time.perf_counter() - mark)
        mark = time.perf_counter()
        skill.rebuild(constraints=edited, robot=robot)
        wide.append(time.perf_counter() - mark)
        ids = skill.keyframe(keyframe).constraint_ids
        for flip in range(2):  # remove the constraint, then put it back
            model = skill
            ids = ids - {constraint_id} if flip == 0 else ids | {constraint_id}
            mark = time.perf_counter()
            skill = model.rebuild(assignments={keyframe: ids}, robot=robot)
            narrow.append(time.perf_counter() - mark)
            relearnt.add(int(skill.timings["relearnt_keyframes"]))
    result = {
        "keyframes": len(skill.keyframes),
        "build_s": summary(builds),
        "upright_edit_rebuild_s": summary(wide),
        "one_keyframe_rebuild_s": summary(narrow),
        "one_keyframe_relearnt": sorted(relearnt),
    }
    print(
        f"cup-pour skill ({len(skill.keyframes)} keyframes), core only: build median "
        f"{result['build_s']['median']:.3f} s; upright edit rebuild "
        f"{result['upright_edit_rebuild_s']['median']:.3f} s; one-keyframe edit rebuild "
        f"{result['one_keyframe_rebuild_s']['median']:.3f} s (relearns {sorted(relearnt)})"
    )
    return result


def load_average() -> float:
    return float(Path("/proc/loadavg").read_text().split()[0])


if __name__ == "__main__":
    main()
