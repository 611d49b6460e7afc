"""Start-up of `arc-editor serve` (default scene + built-in demos) to the first drawn frame.

Measures, over repeated runs: seconds until the URL is printed, until a headless Chromium page
has its canvas, until its first frame is rendered (first screenshot returns: software WebGL
here, so this is dominated by shader compilation in SwiftShader), and until the Sawyer is visibly
drawn (red arm pixels in a screenshot); and the
server's resident memory (VmRSS, VmHWM peak) once the page is drawn. Baseline in the same run: a
bare viser server with an empty scene, started and loaded the same way.

    python benchmarks/startup.py [--repeats 5] [--variants]

``--variants`` adds the account of what bounds the first frame: the same measurement for bare
viser plus the robot's meshes only, for the editor's scene state without a skill or GUI, and
for bare viser with one lit 12-triangle box (the floor: the first lit mesh's shader programs).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from _common import save
from browser import arc_editor_command, browser_page, free_port, run_server
from test_browser import red_pixels

BARE_VISER = (
    "import time, viser; s = viser.ViserServer(port={port}, verbose=False); "
    "print(f'serving at http://127.0.0.1:{{s.get_port()}}', flush=True); time.sleep(600)"
)
ROBOT_ONLY = (
    "import time; from viser.extras import ViserUrdf; from arc_editor.robot import Sawyer; "
    "from arc_editor.ui.server import start_server; g = start_server(port={port}); "
    "ViserUrdf(g.server, Sawyer().urdf, root_node_name='/robot'); "
    "print(f'serving at {{g.url}}', flush=True); time.sleep(600)"
)
"""The editor's server (theme, camera) with the Sawyer's drawing meshes only (at q = 0)."""
SCENE_ONLY = (
    "import time; from arc_editor.ui.controller import EditorController; "
    "from arc_editor.ui.render import ViserRenderer; "
    "from arc_editor.ui.server import start_server; "
    "from arc_editor.workspace import open_workspace; g = start_server(port={port}); "
    "w = open_workspace(); c = EditorController(w.robot, w.scene, w.demos); "
    "ViserRenderer(g.server, w.robot).sync(c.owner.call(lambda: c.state)); "
    "print(f'serving at {{g.url}}', flush=True); time.sleep(600)"
)
"""The editor's scene state without a skill or GUI panels (robot, table, objects, demo paths)."""
LIT_BOX = (
    "import time, trimesh, viser; s = viser.ViserServer(port={port}, verbose=False); "
    "m = trimesh.creation.box((0.6, 0.6, 0.6)); "
    "s.scene.add_mesh_simple('/box', m.vertices, m.faces, color=(220, 20, 20)); "
    "print(f'serving at http://127.0.0.1:{{s.get_port()}}', flush=True); time.sleep(600)"
)
"""Bare viser with one red 12-triangle box: the floor of drawing any lit mesh (its shader
programs), whatever the triangle count."""
VARIANTS = {"robot_only": ROBOT_ONLY, "scene_only": SCENE_ONLY, "lit_box": LIT_BOX}
PIXELS = {"robot_only": 1000, "lit_box": 1000}
"""Red pixels that mean drawn: the robot alone stands at q = 0, further from the first camera,
and the box is small; the editor's scene needs 2,000."""


def memory_mb(pid: int) -> dict[str, float]:
    fields = {}
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        key, _, value = line.partition(":")
        if key in ("VmRSS", "VmHWM"):
            fields[key] = int(value.split()[0]) / 1024.0
    return fields


def load_average() -> float:
    """The 1-minute load average: the machine is shared, so figures are read beside it."""
    return float(Path("/proc/loadavg").read_text().split()[0])


def measure(
    command: list[str], *, wait_for_robot: bool, robot_pixels: int = 2000
) -> dict[str, float]:
    start = time.perf_counter()
    with run_server(command) as (url, process), browser_page() as page:
        printed = time.perf_counter() - start
        page.goto(url)
        page.wait_for_selector("canvas", timeout=60_000)
        canvas = time.perf_counter() - start
        first_png = page.screenshot()
        first_frame = time.perf_counter() - start
        drawn = first_frame
        if wait_for_robot and red_pixels(first_png) < robot_pixels:
            deadline = time.monotonic() + 60
            while red_pixels(page.screenshot()) < robot_pixels:
                if time.monotonic() > deadline:
                    raise RuntimeError("robot never drawn")
                time.sleep(0.1)
            drawn = time.perf_counter() - start
        memory = memory_mb(process.pid)
    return {
        "url_s": printed,
        "canvas_s": canvas,
        "first_frame_s": first_frame,
        "robot_drawn_s": drawn,
        "rss_mb": memory["VmRSS"],
        "peak_rss_mb": memory["VmHWM"],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument(
        "--variants",
        action="store_true",
        help="also time what bounds the first frame: bare viser + the robot's meshes only, and "
        "the editor's scene state without a skill or GUI, and bare viser with one lit box",
    )
    args = parser.parse_args()
    ours, bare = [], []
    parts: dict[str, list[dict[str, float]]] = {n: [] for n in VARIANTS} if args.variants else {}
    loads = [load_average()]
    for _ in range(args.repeats):
        ours.append(measure(arc_editor_command(), wait_for_robot=True))
        code = BARE_VISER.format(port=free_port())
        bare.append(measure([sys.executable, "-c", code], wait_for_robot=False))
        for name, runs in parts.items():
            code = VARIANTS[name].format(port=free_port())
            pixels = PIXELS.get(name, 2000)
            runs.append(
                measure([sys.executable, "-c", code], wait_for_robot=True, robot_pixels=pixels)
            )
        loads.append(load_average())

    def median(rows: list[dict[str, float]], key: str) -> float:
        return statistics.median(row[key] for row in rows)

    result = {key: median(ours, key) for key in ours[0]}
    baseline = {key: median(bare, key) for key in bare[0]}
    variants = {name: {key: median(runs, key) for key in runs[0]} for name, runs in parts.items()}
    print(f"arc-editor serve, median of {args.repeats} (baseline: bare viser server, same run)")
    print(f"  load average (1 min) over the run: {min(loads):.1f}–{max(loads):.1f}")
    for key, label in [
        ("url_s", "URL printed"),
        ("canvas_s", "page canvas"),
        ("first_frame_s", "first frame"),
        ("robot_drawn_s", "robot drawn"),
    ]:
        ratio = result[key] / baseline[key]
        extra = "".join(f", {name} {v[key]:.2f} s" for name, v in variants.items())
        print(
            f"  {label:12s}: {result[key]:6.2f} s   (baseline {baseline[key]:.2f} s, "
            f"{ratio:.2f}x{extra})"
        )
    if "lit_box" in variants:
        floor = variants["lit_box"]["robot_drawn_s"]
        print(
            f"  robot drawn vs one lit box drawn (the floor): "
            f"{result['robot_drawn_s'] / floor:.2f}x ({floor:.2f} s)"
        )
    ratio = result["rss_mb"] / baseline["rss_mb"]
    print(
        f"  resident mem: {result['rss_mb']:6.0f} MB  peak {result['peak_rss_mb']:.0f} MB "
        f"(baseline {baseline['rss_mb']:.0f} MB, ratio {ratio:.1f}x)"
    )
    path = save(
        "startup",
        {
            "repeats": args.repeats,
            "load_average_1min": loads,
            "arc_editor": result,
            "bare_viser": baseline,
            "ratios": {key: result[key] / baseline[key] for key in baseline},
            "variants": variants,
            "runs": ours,
        },
    )
    print(f"saved {path}")


if __name__ == "__main__":
    main()
