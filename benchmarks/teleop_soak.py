"""Soak of the teleoperation loop: 200 Hz with a moving tong for N minutes.

The loop runs the full solver of ``teleop_ik.py`` (scene ``pouring``, every limit, the three
pouring assist constraints on) while this thread moves the tong along the same circle at ~60 Hz
(a browser's rate), with an ``on_step`` callback like the GUI's. Every 10 s it samples the
process RSS (``/proc/self/status`` VmRSS) and the loop's counters. Reported: memory growth (last
sample minus the one at the end of the first window) and missed-deadline drift (the missed
fraction of the first window vs the last; a window is one minute, or half the run if shorter).

python benchmarks/teleop_soak.py [--minutes 10]      (--minutes 0.5 for a quick run)
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from _common import save
from teleop_ik import pouring_setup, tong_pose

from arc_editor.robot import Sawyer
from arc_editor.teleop import StepResult, TeleopLoop

SAMPLE_INTERVAL_S = 10.0
TONG_RATE_HZ = 60.0


def rss_kib() -> int:
    """Resident set size of this process in KiB."""
    with open("/proc/self/status") as status:
        for line in status:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    raise RuntimeError("no VmRSS in /proc/self/status")


def window_rate(samples: list[dict], begin: float, end: float) -> dict[str, float]:
    """Steps and the missed-deadline fraction between the samples nearest ``begin``/``end``."""
    first = min(samples, key=lambda s: abs(s["t_s"] - begin))
    last = min(samples, key=lambda s: abs(s["t_s"] - end))
    steps = last["steps"] - first["steps"]
    missed = last["missed_deadlines"] - first["missed_deadlines"]
    return {
        "from_s": first["t_s"],
        "to_s": last["t_s"],
        "steps": steps,
        "missed": missed,
        "missed_fraction": missed / steps if steps else 0.0,
        "rate_hz": steps / (last["t_s"] - first["t_s"]) if last["t_s"] > first["t_s"] else 0.0,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--minutes", type=float, default=10.0)
    args = parser.parse_args()
    duration = args.minutes * 60.0
    sample_every = min(SAMPLE_INTERVAL_S, duration / 6)

    robot = Sawyer()
    solver, centre, quat, _ = pouring_setup(robot)
    loop = TeleopLoop(solver, rate_hz=200.0)
    errors = np.zeros(2)  # running sum and count: the callback must not grow memory itself

    def on_step(result: StepResult) -> None:
        errors[0] += result.position_error
        errors[1] += 1

    loop.on_step.append(on_step)
    loop.set_target(*tong_pose(centre, quat, 0.0))
    samples: list[dict] = []
    loop.start()
    begin = time.perf_counter()
    next_sample = begin
    try:
        while (now := time.perf_counter()) - begin < duration + 1e-3:
            if now >= next_sample:
                stats = loop.stats
                samples.append(
                    {
                        "t_s": now - begin,
                        "rss_kib": rss_kib(),
                        "steps": stats.steps,
                        "missed_deadlines": stats.missed_deadlines,
                        "max_step_ms": stats.max_step_s * 1e3,
                        "mean_step_ms": stats.mean_step_s * 1e3,
                    }
                )
                print(
                    f"t {now - begin:6.1f} s  RSS {samples[-1]['rss_kib'] / 1024:7.1f} MiB  "
                    f"steps {stats.steps:7d}  missed {stats.missed_deadlines:5d}  "
                    f"mean {stats.mean_step_s * 1e3:.3f} ms  max {stats.max_step_s * 1e3:.2f} ms",
                    flush=True,
                )
                next_sample += sample_every
            loop.set_target(*tong_pose(centre, quat, now - begin))
            time.sleep(1 / TONG_RATE_HZ)
    finally:
        loop.stop()
    stopped = not loop.running

    window = min(60.0, duration / 2)
    end_t = samples[-1]["t_s"]
    first = window_rate(samples, 0.0, window)
    last = window_rate(samples, end_t - window, end_t)
    reference = min(samples, key=lambda s: abs(s["t_s"] - window))  # after warm-up allocations
    growth_kib = samples[-1]["rss_kib"] - reference["rss_kib"]
    latest = loop.latest()
    stats = loop.stats
    print(
        f"memory growth after the first window: {growth_kib / 1024:+.2f} MiB "
        f"({reference['rss_kib'] / 1024:.1f} → {samples[-1]['rss_kib'] / 1024:.1f} MiB)"
    )
    print(
        f"missed deadlines: first window {first['missed_fraction']:.2%} "
        f"({first['rate_hz']:.1f} Hz), last window {last['missed_fraction']:.2%} "
        f"({last['rate_hz']:.1f} Hz); total {stats.missed_deadlines}/{stats.steps}"
    )
    print(
        f"mean tracking error {errors[0] / max(errors[1], 1) * 1e3:.1f} mm; "
        f"last status {latest.status if latest else None}; stopped cleanly: {stopped}"
    )
    path = save(
        "teleop_soak",
        {
            "minutes": args.minutes,
            "rate_hz": loop.rate_hz,
            "samples": samples,
            "memory_growth_kib": growth_kib,
            "first_window": first,
            "last_window": last,
            "missed_fraction_drift": last["missed_fraction"] - first["missed_fraction"],
            "steps": stats.steps,
            "missed_deadlines": stats.missed_deadlines,
            "max_step_ms": stats.max_step_s * 1e3,
            "mean_step_ms": stats.mean_step_s * 1e3,
            "mean_tracking_error_m": float(errors[0] / max(errors[1], 1)),
            "stopped_cleanly": stopped,
        },
    )
    print(f"saved {path}")


if __name__ == "__main__":
    main()
