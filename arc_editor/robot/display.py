"""Lighter robot meshes for drawing: the Sawyer's DAE/STL meshes decimated for the browser.

The original meshes total ~200k triangles (the gripper's connector plate alone 35k), which makes
software-rendered WebGL (headless browsers, remote desktops) take seconds to show the robot.
Each mesh over the budget is simplified with quadric decimation (``fast-simplification`` through
trimesh) and given its original main colour. Kinematics never uses these meshes.
"""

from __future__ import annotations

import trimesh

DISPLAY_FACE_BUDGET = 3000
"""Triangles kept per mesh at most (≈45k for the whole robot)."""


def main_color(mesh: trimesh.Trimesh) -> tuple[int, int, int, int]:
    visual = mesh.visual
    if isinstance(visual, trimesh.visual.ColorVisuals):
        color = visual.main_color
    else:
        material = getattr(visual, "material", None)
        color = getattr(material, "main_color", (180, 180, 180, 255))
    return tuple(int(c) for c in color)  # type: ignore[return-value]


def decimate_scene(scene: trimesh.Scene, max_faces: int = DISPLAY_FACE_BUDGET) -> int:
    """Simplify, in place, every mesh of ``scene`` with more than ``max_faces`` faces.

    Returns how many meshes were simplified.
    """
    simplified = 0
    for name, mesh in list(scene.geometry.items()):
        if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) <= max_faces:
            continue
        color = main_color(mesh)
        light = mesh.simplify_quadric_decimation(face_count=max_faces)
        light.visual = trimesh.visual.ColorVisuals(light, face_colors=color)
        scene.geometry[name] = light
        simplified += 1
    return simplified
