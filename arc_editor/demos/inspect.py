"""Summaries of a demonstration for people: timing, constraint annotations, FK consistency.

The FK check compares the recorded end-effector pose with FK of the recorded joints. A large
error means a wrong tool frame, a wrong joint order or a corrupt file — the first thing to look
at when a learnt skill lands in the wrong place.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from arc_editor.demos.io import fk_pose
from arc_editor.demos.model import Demonstration
from arc_editor.geometry import quaternion_angle

if TYPE_CHECKING:
    from arc_editor.robot import Sawyer


def pose_errors(
    demo: Demonstration, robot: Sawyer | None = None
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Per frame: position error (m) and orientation error (rad) of the recorded pose vs FK."""
    positions, quats = fk_pose(demo, robot)
    position_error = np.linalg.norm(demo.positions - positions, axis=1)
    return position_error, quaternion_angle(demo.quaternions_wxyz, quats)


def fk_consistency(demo: Demonstration, robot: Sawyer | None = None) -> dict[str, float]:
    """Median / p95 / max position error (mm) and median / max orientation error (degrees)."""
    position_error, angle_error = pose_errors(demo, robot)
    mm = position_error * 1000.0
    degrees = np.degrees(angle_error)
    return {
        "position_median_mm": float(np.median(mm)),
        "position_p95_mm": float(np.percentile(mm, 95)),
        "position_max_mm": float(mm.max()),
        "orientation_median_deg": float(np.median(degrees)),
        "orientation_max_deg": float(degrees.max()),
    }


def constraint_sets(demo: Demonstration) -> list[dict[str, Any]]:
    """Each distinct applied set with its frame count, in order of first appearance."""
    counts: dict[frozenset[str], int] = {}
    for ids in demo.applied:
        counts[ids] = counts.get(ids, 0) + 1
    return [{"ids": sorted(ids, key=_id_key), "frames": count} for ids, count in counts.items()]


def _id_key(identifier: str) -> tuple[int, int | str]:
    return (0, int(identifier)) if identifier.isdigit() else (1, identifier)


def inspect_demonstration(demo: Demonstration, robot: Sawyer | None = None) -> dict[str, Any]:
    """Everything ``arc-editor inspect`` reports about one demonstration, as JSON-ready values."""
    times = demo.times
    steps = np.diff(times)
    positive = steps[steps > 0]
    repeats = np.all(demo.q[1:] == demo.q[:-1], axis=1) if demo.n_frames > 1 else np.zeros(0)
    changes = sum(1 for a, b in zip(demo.applied, demo.applied[1:], strict=False) if a != b)
    return {
        "file": str(demo.metadata.get("file", demo.metadata.get("source", ""))),
        "name": demo.name,
        "format": str(demo.metadata.get("format", "")),
        "frames": demo.n_frames,
        "duration_s": demo.duration,
        "rate_hz": float(1.0 / np.median(positive)) if positive.size else None,
        "time_offset": float(demo.metadata.get("time_offset", times[0])),
        "max_gap_s": float(steps.max()) if steps.size else 0.0,
        "repeated_time_stamps": int(np.count_nonzero(steps == 0)),
        "constraint_sets": constraint_sets(demo),
        "constraint_changes": changes,
        "repeated_frame_fraction": float(repeats.mean()) if repeats.size else 0.0,
        "gripper_min": float(demo.gripper.min()),
        "gripper_max": float(demo.gripper.max()),
        "pose_source": str(demo.metadata.get("pose_source", "recorded")),
        "fk_consistency": fk_consistency(demo, robot),
    }


def _ids_text(ids: list[str]) -> str:
    return "{" + ", ".join(ids) + "}" if ids else "(none)"


def format_report(report: dict[str, Any]) -> str:
    """The readable table ``arc-editor inspect`` prints for one report."""
    fk = report["fk_consistency"]
    rate = f"{report['rate_hz']:.1f} Hz (median)" if report["rate_hz"] else "n/a"
    sets = "; ".join(
        f"{_ids_text(entry['ids'])} × {entry['frames']}" for entry in report["constraint_sets"]
    )
    note = " (pose computed by FK: trivially equal)" if report["pose_source"] == "fk" else ""
    rows = [
        ("file", report["file"]),
        ("format", report["format"]),
        ("frames", str(report["frames"])),
        ("duration", f"{report['duration_s']:.2f} s"),
        ("rate", rate),
        ("time offset", f"{report['time_offset']:.3f} s"),
        ("largest gap", f"{report['max_gap_s']:.3f} s"),
        ("repeated stamps", str(report["repeated_time_stamps"])),
        ("constraint sets", f"{sets}  ({report['constraint_changes']} changes)"),
        (
            "repeated joints",
            f"{100.0 * report['repeated_frame_fraction']:.1f} % of consecutive frames",
        ),
        ("gripper", f"{report['gripper_min']:.4f} – {report['gripper_max']:.4f} m"),
        (
            "FK position",
            f"median {fk['position_median_mm']:.2f} mm, p95 {fk['position_p95_mm']:.2f} mm, "
            f"max {fk['position_max_mm']:.2f} mm{note}",
        ),
        (
            "FK orientation",
            f"median {fk['orientation_median_deg']:.2f}°, max {fk['orientation_max_deg']:.2f}°",
        ),
    ]
    width = max(len(label) for label, _ in rows)
    lines = [report["name"]] + [f"  {label:<{width}}  {value}" for label, value in rows]
    return "\n".join(lines)
