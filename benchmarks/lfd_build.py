"""CC-LfD build and edit-rebuild times on the real cup-pour demos (3 poor + 1 constrained).

Full build = DTW alignment, keyframe segmentation, KDEs, relearning and culling (the alignment is
also timed alone: ``tests/test_lfd_alignment.py`` used to assert it); the rebuild
after one constraint edit (upright 20° → 15°) reuses the alignment and clustering. Baseline in
the same run: the full build, so the rebuild's ratio says what the incremental path saves. Peak
memory: the process's maximum resident set (ru_maxrss) after one build, against after import.

    python benchmarks/lfd_build.py [--repeats 5] [--data DIR]
"""

from __future__ import annotations

import argparse
import resource
import tracemalloc

from _common import repeat, save, summary

from arc_editor.constraints import ConstraintSet
from arc_editor.demos import find_demo_files, load_demonstrations
from arc_editor.lfd import build_skill
from arc_editor.lfd.alignment import align_demonstrations
from arc_editor.paths import CONSTRAINTS_DIR, data_dir
from arc_editor.robot import Sawyer


def max_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--data", default=str(data_dir() / "cairo_lfd" / "cup_pour_repair"))
    args = parser.parse_args()
    robot = Sawyer()
    demos, errors = load_demonstrations(
        [*find_demo_files(f"{args.data}/poor"), *find_demo_files(f"{args.data}/constrained")]
    )
    if errors or not demos:
        raise SystemExit(f"cannot load the demos from {args.data}: {errors[:1]}")
    constraints = ConstraintSet.load(CONSTRAINTS_DIR / "cup_pour_upright20.json")
    edited = constraints.with_constraint(constraints["2"].with_params(max_angle_deg=15.0))
    rss_before = max_rss_mb()
    tracemalloc.start()
    skill = build_skill(demos, constraints, robot=robot)
    _, traced_peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    rss_after = max_rss_mb()
    builds = summary(repeat(lambda: build_skill(demos, constraints, robot=robot), args.repeats))
    rebuilds = summary(repeat(lambda: skill.rebuild(constraints=edited, robot=robot), args.repeats))
    alignments = summary(repeat(lambda: align_demonstrations(demos), args.repeats))
    relearnt = skill.rebuild(constraints=edited, robot=robot).timings["relearnt_keyframes"]
    frames = sum(d.n_frames for d in demos)
    print(f"{len(demos)} demos, {frames} frames, {len(skill.keyframes)} keyframes")
    print(
        f"full build      : median {builds['median']:.3f} s, p95 {builds['p95']:.3f} s "
        f"(of {args.repeats})"
    )
    print(f"DTW alignment   : median {alignments['median']:.3f} s, p95 {alignments['p95']:.3f} s")
    print(
        f"rebuild (1 edit): median {rebuilds['median']:.3f} s, p95 {rebuilds['p95']:.3f} s, "
        f"{relearnt} keyframes relearnt, {rebuilds['median'] / builds['median']:.2f}x the build"
    )
    print(
        f"peak memory     : {traced_peak / 2**20:.0f} MB traced Python allocations; "
        f"max RSS {rss_after:.0f} MB ({rss_after - rss_before:+.0f} MB over after-import)"
    )
    path = save(
        "lfd_build",
        {
            "demos": len(demos),
            "frames": frames,
            "keyframes": len(skill.keyframes),
            "build_s": builds,
            "rebuild_s": rebuilds,
            "alignment_s": alignments,
            "relearnt_keyframes": relearnt,
            "rebuild_to_build_ratio": rebuilds["median"] / builds["median"],
            "traced_peak_mb": traced_peak / 2**20,
            "max_rss_mb": rss_after,
            "rss_growth_mb": rss_after - rss_before,
        },
    )
    print(f"saved {path}")


if __name__ == "__main__":
    main()
