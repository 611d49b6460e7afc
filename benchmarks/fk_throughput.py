"""FK batch throughput of the MuJoCo Sawyer vs yourdfpy's FK of the same URDF (the baseline).

With the real data present (``$ARC_EDITOR_DATA``), also the time to load every real recording
under ``cairo_lfd`` with the FK consistency check (``tests/test_demos.py`` used to assert < 10 s).

python benchmarks/fk_throughput.py [--n 20000] [--repeats 5]
"""

from __future__ import annotations

import argparse

import numpy as np
from _common import repeat, save, summary

from arc_editor.demos import find_demo_files, load_demonstrations
from arc_editor.paths import data_dir
from arc_editor.robot import Sawyer


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--n", type=int, default=20000)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    robot = Sawyer()
    limits = robot.joint_limits
    qs = np.random.default_rng(0).uniform(limits.lower, limits.upper, size=(args.n, 7))
    mujoco_s = summary(repeat(lambda: robot.fk(qs), args.repeats))
    urdf = robot.urdf
    baseline_n = max(args.n // 20, 100)

    def yourdfpy_fk() -> None:
        for q in qs[:baseline_n]:
            urdf.update_cfg(np.r_[q, 0.0])
            urdf.get_transform("right_hand", "right_arm_base_link")

    baseline_s = summary(repeat(yourdfpy_fk, args.repeats))
    ours = args.n / mujoco_s["median"]
    base = baseline_n / baseline_s["median"]
    print(f"MuJoCo FK  : {ours:,.0f} configurations/s (median of {args.repeats}, batch {args.n})")
    print(f"yourdfpy FK: {base:,.0f} configurations/s (baseline, same run)")
    print(f"ratio      : {ours / base:.1f}x")
    real = data_dir() / "cairo_lfd"
    files = find_demo_files(real, recursive=True) if real.is_dir() else []
    load_s = (
        summary(repeat(lambda: load_demonstrations(files, robot), args.repeats)) if files else None
    )
    if load_s is not None:
        print(f"real load  : {load_s['median']:.2f} s for {len(files)} recordings with FK check")
    path = save(
        "fk_throughput",
        {
            "batch": args.n,
            "repeats": args.repeats,
            "mujoco_configs_per_s": ours,
            "yourdfpy_configs_per_s": base,
            "ratio": ours / base,
            "real_recordings": len(files),
            "real_load_with_fk_s": load_s,
        },
    )
    print(f"saved {path}")


if __name__ == "__main__":
    main()
