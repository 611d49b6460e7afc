"""Two tabs hammering the editor: clicks per second applied, and the GUI's response time.

Two raw viser-protocol clients (``tests/viser_client.py``, what a browser tab sends) click
**Add constraint** every ``--period`` seconds for ``--seconds``; a third client watches the
*Constraint* dropdown. Measured: clicks applied per second (every click must be applied exactly
once), and per click the time from sending it to the watcher seeing the constraint it added
(median, p95, worst; the i-th click sent is paired with the i-th constraint seen). Baseline in
the same run: one client clicking alone at the same period.

    python benchmarks/gui_load.py [--seconds 5] [--period 0.02]
"""

from __future__ import annotations

import argparse
import sys
import threading
import time
from pathlib import Path

from _common import save, summary

TESTS = Path(__file__).resolve().parents[1] / "tests"
sys.path.insert(0, str(TESTS))

from browser import free_port  # noqa: E402
from editor_fixtures import make_controller  # noqa: E402
from viser_client import ViserClient  # noqa: E402

from arc_editor.ui.app import EditorApp  # noqa: E402


def run(app: EditorApp, clickers: int, seconds: float, period: float) -> dict[str, float]:
    """Clicks sent and applied per second, and click → visible latency, for ``clickers`` tabs."""
    controller = app.controller
    start_count = controller.owner.call(lambda: len(controller.skill.editor.draft.constraints))
    sent: list[float] = []
    lock = threading.Lock()
    seen: dict[int, float] = {}
    with ViserClient(app.url) as watcher:
        clients = [ViserClient(app.url) for _ in range(clickers)]

        def options() -> tuple:
            return tuple(watcher.gui_props("Constraint").get("options") or ())

        def watch() -> None:
            """Time when each new constraint first appears in the dropdown ("(none)" + ids)."""
            last = len(options())
            deadline = time.monotonic() + seconds + 30
            while time.monotonic() < deadline and not (done.is_set() and len(seen) >= len(sent)):
                try:
                    now_options = watcher.wait_for(
                        lambda seen_length=last: len(options()) != seen_length and options(),
                        timeout=0.5,
                    )
                except TimeoutError:
                    continue
                now = time.perf_counter()
                last = len(now_options)
                for count in range(len(seen) + 1, last - 1 - start_count + 1):
                    seen[count] = now

        done = threading.Event()

        def click(client: ViserClient) -> None:
            uuid = client.find_gui("Add constraint")
            end = time.monotonic() + seconds
            while time.monotonic() < end:
                with lock:
                    sent.append(time.perf_counter())
                    client.click(uuid)
                time.sleep(period)

        began = time.perf_counter()
        threads = [threading.Thread(target=click, args=(c,)) for c in clients]
        for thread in threads:
            thread.start()
        watcher_thread = threading.Thread(target=watch)
        watcher_thread.start()
        for thread in threads:
            thread.join()
        done.set()
        watcher_thread.join(seconds + 60)
        elapsed = time.perf_counter() - began
        for client in clients:
            client.close()
    applied = controller.owner.call(lambda: len(controller.skill.editor.draft.constraints))
    applied -= start_count
    latencies = [seen[i + 1] - sent[i] for i in range(min(len(sent), len(seen)))]
    stats = summary(latencies) if latencies else {"median": float("nan"), "p95": float("nan")}
    return {
        "clients": clickers,
        "clicks_sent": len(sent),
        "clicks_applied": applied,
        "applied_per_s": applied / elapsed,
        "latency_median_s": stats["median"],
        "latency_p95_s": stats["p95"],
        "latency_worst_s": max(latencies) if latencies else float("nan"),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--period", type=float, default=0.02, help="seconds between clicks")
    args = parser.parse_args()
    controller = make_controller()
    app = EditorApp(controller, port=free_port())
    try:
        alone = run(app, 1, args.seconds, args.period)
        app.controller.owner.call(lambda: None)
        both = run(app, 2, args.seconds, args.period)
    finally:
        app.stop()
    for label, row in (("one tab", alone), ("two tabs", both)):
        print(
            f"{label}: {row['clicks_applied']}/{row['clicks_sent']} clicks applied, "
            f"{row['applied_per_s']:.0f}/s; click → seen by a third tab: median "
            f"{row['latency_median_s'] * 1e3:.0f} ms, p95 {row['latency_p95_s'] * 1e3:.0f} ms, "
            f"worst {row['latency_worst_s'] * 1e3:.0f} ms"
        )
    ratio = both["latency_median_s"] / alone["latency_median_s"]
    print(f"two tabs / one tab median latency: {ratio:.2f}×")
    path = save(
        "gui_load",
        {"seconds": args.seconds, "period_s": args.period, "one_tab": alone, "two_tabs": both},
    )
    print(f"saved {path}")


if __name__ == "__main__":
    main()
