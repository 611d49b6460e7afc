"""Constrained motion planning (IPD-Relaxation, thesis ch. 4): projection onto constraint sets."""

from arc_editor.planning.projection import ProjectionResult, constraint_rows, project

__all__ = ["ProjectionResult", "constraint_rows", "project"]
