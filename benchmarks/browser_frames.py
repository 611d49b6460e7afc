"""Browser frame time with the default scene and ≥ 50 keyframe ghosts (headless Chromium).

The built-in pouring skill is rebuilt with dense keyframes (interval 3, no culling) so that at
least 50 ghosts are drawn; frame intervals are sampled with ``requestAnimationFrame`` for a few
seconds while the camera orbits (viser only renders when something moves). Baseline in the same
run: the same page with the ghosts hidden. Software WebGL (SwiftShader) here: absolute numbers
are far below a GPU's; the ratio is the point.

    python benchmarks/browser_frames.py [--seconds 5] [--repeats 3]
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from _common import save
from browser import browser_page, free_port

from arc_editor.constraints import ConstraintSet
from arc_editor.lfd import LearningParameters, build_skill
from arc_editor.lfd.editing import SkillEditor
from arc_editor.ui.app import EditorApp
from arc_editor.ui.controller import EditorController
from arc_editor.ui.skill_nodes import GHOSTS_NODE, PICKER_NODE
from arc_editor.workspace import builtin_constraints, open_workspace

SAMPLER = """async (ms) => {
  const gaps = []; let last = performance.now(); const end = last + ms;
  await new Promise(resolve => {
    function frame(now) { gaps.push(now - last); last = now;
      if (now < end) requestAnimationFrame(frame); else resolve(); }
    requestAnimationFrame(frame);
  });
  return gaps.slice(1);
}"""


def sample(page, app: EditorApp, seconds: float) -> list[float]:
    """rAF gaps while a thread orbits every client's camera (viser renders on demand)."""
    stop = threading.Event()

    def orbit() -> None:
        angle = 0.0
        while not stop.wait(0.03):
            angle += 0.05
            for client in app.server.get_clients().values():
                client.camera.position = (0.6 + 1.8 * math.cos(angle), 1.8 * math.sin(angle), 1.1)
                client.camera.look_at = (0.6, 0.0, 0.0)

    thread = threading.Thread(target=orbit, daemon=True)
    thread.start()
    try:
        return page.evaluate(SAMPLER, int(seconds * 1000))
    finally:
        stop.set()
        thread.join()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    workspace = open_workspace()
    params = LearningParameters(interval=3, culling_threshold=1e12)
    skill = build_skill(
        workspace.demos,
        ConstraintSet.load(builtin_constraints("pouring")),
        robot=workspace.robot,
        params=params,
        scene_name="pouring",
    )
    editor = SkillEditor(skill, workspace.robot, workspace.scene)
    controller = EditorController(
        workspace.robot, workspace.scene, workspace.demos, skill_editor=editor
    )
    ghosts = len(controller.skill.ghost_table())
    app = EditorApp(controller, port=free_port())
    shown, hidden = [], []
    try:
        with browser_page(1280, 800) as page:
            page.goto(app.url)
            page.wait_for_selector("canvas", timeout=60_000)
            time.sleep(8)  # meshes streamed and compiled
            for _ in range(args.repeats):
                for visible, bucket in ((True, shown), (False, hidden)):

                    def show(visible: bool = visible) -> None:
                        for name in (GHOSTS_NODE, PICKER_NODE):
                            controller.state.update(name, visible=visible)

                    controller.owner.call(show)
                    app.sync()
                    time.sleep(1.0)
                    bucket.extend(sample(page, app, args.seconds))
    finally:
        app.stop()
    med, base = statistics.median(shown), statistics.median(hidden)
    p95 = sorted(shown)[int(0.95 * (len(shown) - 1))]
    print(
        f"{ghosts} ghosts: frame time median {med:.1f} ms (p95 {p95:.1f} ms, "
        f"{1000 / med:.1f} fps) over {len(shown)} frames"
    )
    print(f"ghosts hidden (baseline): median {base:.1f} ms — ratio {med / base:.2f}x")
    path = save(
        "browser_frames",
        {
            "ghosts": ghosts,
            "frame_ms_median": med,
            "frame_ms_p95": p95,
            "baseline_frame_ms_median": base,
            "ratio": med / base,
            "frames": len(shown),
            "renderer": "SwiftShader (software)",
        },
    )
    print(f"saved {path}")


if __name__ == "__main__":
    main()
