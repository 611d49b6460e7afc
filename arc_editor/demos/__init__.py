"""Demonstrations: the in-memory model, our file format, the cairo-lfd importers, summaries."""

from arc_editor.demos.cairo import (
    Demo2D,
    demonstration_from_cairo,
    load_2d_demonstration,
    load_cairo_demonstration,
)
from arc_editor.demos.inspect import (
    constraint_sets,
    fk_consistency,
    format_report,
    inspect_demonstration,
    pose_errors,
    quaternion_angle,
)
from arc_editor.demos.io import (
    default_robot,
    demonstration_from_json,
    demonstration_to_json,
    detect_format,
    find_demo_files,
    fk_pose,
    load_demonstration,
    load_demonstrations,
    natural_sort,
    save_demonstration,
)
from arc_editor.demos.model import Demonstration

__all__ = [
    "Demo2D",
    "Demonstration",
    "constraint_sets",
    "default_robot",
    "demonstration_from_cairo",
    "demonstration_from_json",
    "demonstration_to_json",
    "detect_format",
    "find_demo_files",
    "fk_consistency",
    "fk_pose",
    "format_report",
    "inspect_demonstration",
    "load_2d_demonstration",
    "load_cairo_demonstration",
    "load_demonstration",
    "load_demonstrations",
    "natural_sort",
    "pose_errors",
    "quaternion_angle",
    "save_demonstration",
]
