"""Browser frame time with the default scene and ≥ 50 keyframe ghosts (headless Chromium).

The built-in pouring skill is rebuilt with dense keyframes (interval 3, no culling) so that at
least 50 ghosts are drawn; frame intervals are sampled with ``requestAnimationFrame`` for a few
seconds while the camera orbits (viser only renders when something moves). Baseline in the same
run: the same page with the ghosts hidden. Software WebGL (SwiftShader) here: absolute numbers
are far below a GPU's; the ratio is the point.

``--variant`` draws the ghosts differently, to find what their frame time is spent on (each
variant against its own ghosts-hidden baseline, in its own run): ``default`` (as the editor
draws them), ``opaque`` (opacity 1: no blending, no per-instance back-to-front sort),
``no-picker`` (the picker's click-target axes stay hidden), ``lod-off`` (no viser level of
detail), ``flat`` (flat shading), ``detailed`` (the gripper mesh drawn before issue #15: its
decimated parts, ~3400 triangles, instead of their convex hulls, ~550), ``hull-120`` (the
hulls decimated to 120 triangles per part, ~800) and ``box`` (one box per ghost: the floor of any
mesh). Results go to ``results/browser_frames.json`` (``default``) or
``results/browser_frames_<variant>.json``.
``--screenshot PATH`` saves the ghosts from a fixed camera at the end.

    python benchmarks/browser_frames.py [--seconds 5] [--repeats 3] [--variant NAME]
        [--screenshot PATH]
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path

import trimesh
import viser

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from _common import save
from browser import browser_page, free_port

import arc_editor.robot.display as display
import arc_editor.ui.skill_nodes as skill_nodes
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


def _scene_kwargs(**overrides: object) -> Callable[[], None]:
    """Patch viser's batched-mesh call (the ghosts' only) to pass ``overrides``."""

    def apply() -> None:
        original = viser.SceneApi.add_batched_meshes_simple

        def patched(self, *args, **kwargs):  # type: ignore[no-untyped-def]
            return original(self, *args, **{**kwargs, **overrides})

        viser.SceneApi.add_batched_meshes_simple = patched  # type: ignore[method-assign]

    return apply


def _gripper_as(shape: Callable[[trimesh.Trimesh], trimesh.Trimesh]) -> Callable[[], None]:
    def apply() -> None:
        original = display.gripper_mesh
        display.gripper_mesh = lambda urdf, **kw: shape(original(urdf, **kw))  # type: ignore

    return apply


def _detailed() -> None:
    """The ghost mesh before issue #15: the decimated parts themselves (~3400 triangles)."""
    original = display.gripper_mesh
    display.gripper_mesh = lambda urdf, **kw: original(urdf, **{**kw, "hulls": False})  # type: ignore


def _hull_120() -> None:
    """Each part's hull decimated to 120 triangles (~800 per ghost) instead of 60 (~550)."""
    original = display.gripper_mesh
    display.gripper_mesh = lambda urdf, **kw: original(urdf, **{**kw, "part_faces": 120})  # type: ignore


def _set_opacity(value: float) -> Callable[[], None]:
    def apply() -> None:
        skill_nodes.GHOST_OPACITY = value

    return apply


VARIANTS: dict[str, Callable[[], None]] = {
    "default": lambda: None,
    "opaque": _set_opacity(1.0),
    "no-picker": lambda: None,
    "lod-off": _scene_kwargs(lod="off"),
    "flat": _scene_kwargs(flat_shading=True),
    "detailed": _detailed,
    "hull-120": _hull_120,
    "box": _gripper_as(lambda mesh: trimesh.creation.box(bounds=mesh.bounds)),
}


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


def screenshot(page, app: EditorApp, controller: EditorController, path: Path) -> None:
    """The ghosts (and picker) shown, from a fixed camera over the pouring skill."""

    def show() -> None:
        controller.state.update(GHOSTS_NODE, visible=True)
        controller.state.update(PICKER_NODE, visible=True)

    controller.owner.call(show)
    app.sync()
    for client in app.server.get_clients().values():
        client.camera.position = (1.3, 0.8, 0.6)
        client.camera.look_at = (0.68, 0.05, 0.12)
    time.sleep(4.0)
    path.parent.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(path))
    print(f"saved {path}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--variant", choices=sorted(VARIANTS), default="default")
    parser.add_argument("--screenshot", type=Path, default=None)
    args = parser.parse_args()
    load_before = [float(v) for v in Path("/proc/loadavg").read_text().split()[:3]]
    VARIANTS[args.variant]()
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
    triangles = len(app.renderer.gripper_mesh()[1])
    picker = args.variant != "no-picker"
    shown, hidden = [], []
    try:
        with browser_page(1280, 800) as page:
            page.goto(app.url)
            page.wait_for_selector("canvas", timeout=60_000)
            time.sleep(8)  # meshes streamed and compiled
            for _ in range(args.repeats):
                for visible, bucket in ((True, shown), (False, hidden)):

                    def show(visible: bool = visible) -> None:
                        controller.state.update(GHOSTS_NODE, visible=visible)
                        controller.state.update(PICKER_NODE, visible=visible and picker)

                    controller.owner.call(show)
                    app.sync()
                    time.sleep(1.0)
                    bucket.extend(sample(page, app, args.seconds))
            if args.screenshot is not None:
                screenshot(page, app, controller, args.screenshot)
    finally:
        app.stop()
    med, base = statistics.median(shown), statistics.median(hidden)
    p95 = sorted(shown)[int(0.95 * (len(shown) - 1))]
    print(
        f"{ghosts} ghosts: frame time median {med:.1f} ms (p95 {p95:.1f} ms, "
        f"{1000 / med:.1f} fps) over {len(shown)} frames"
    )
    print(f"ghosts hidden (baseline): median {base:.1f} ms — ratio {med / base:.2f}x")
    name = "browser_frames" if args.variant == "default" else f"browser_frames_{args.variant}"
    path = save(
        name,
        {
            "variant": args.variant,
            "command": f"python benchmarks/browser_frames.py --seconds {args.seconds:g} "
            f"--repeats {args.repeats} --variant {args.variant}",
            "load_before": load_before,
            "load_after": [float(v) for v in Path("/proc/loadavg").read_text().split()[:3]],
            "ghosts": ghosts,
            "triangles_per_ghost": triangles,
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
