"""Lighter robot meshes for drawing: the Sawyer's DAE/STL meshes decimated for the browser.

The original meshes total ~200k triangles (the gripper's connector plate alone 35k), which makes
software-rendered WebGL (headless browsers, remote desktops) take seconds to show the robot.
Each mesh over the budget is simplified with quadric decimation (``fast-simplification`` through
trimesh) and given its original main colour. Kinematics never uses these meshes.
"""

from __future__ import annotations

import trimesh

DISPLAY_FACE_BUDGET = 1000
"""Triangles kept per mesh at most (≈38k for the whole robot's 37 meshes; 3,000 gave ≈78k).
In software WebGL the robot took 26–37 s to appear at 3,000 and 21 s at 1,000, the same as at
400 and as a lone 12-triangle box on a bare viser server (the first lit mesh's shader
programs): below 1,000 only the look suffers (``benchmarks/startup.py --variants``)."""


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


GRIPPER_LINKS = frozenset({"gripper_base", "l_finger", "r_finger"})


GHOST_PART_FACES = 60
"""Triangles kept per gripper part of a ghost, roughly (six parts: ≈550 per ghost)."""


def gripper_mesh(
    urdf: object, *, max_faces: int = 1200, hulls: bool = True, part_faces: int = GHOST_PART_FACES
) -> trimesh.Trimesh:
    """The electric gripper as one mesh in the ``right_hand`` frame, for keyframe ghosts.

    Taken from the drawing model itself (base, connector plate, both fingers at the model's
    current finger position), so a ghost is where the gripper the robot carries would be. With
    ``hulls`` (the default) each part is its convex hull decimated to ``part_faces``: the parts
    are near-convex and ghosts are translucent, so the outline stays while a ghost costs ~550
    triangles instead of ~3400 (the display meshes are fragmented into up to a hundred pieces
    each, so quadric decimation of the parts themselves stalls near 3400; ``hulls=False``,
    kept for comparison, decimates them towards ``max_faces``).
    """
    scene: trimesh.Scene = urdf.scene  # type: ignore[attr-defined]
    graph = scene.graph
    parts = []
    for node in graph.nodes_geometry:
        if graph.transforms.parents.get(node) not in GRIPPER_LINKS:
            continue
        transform, geometry_name = graph.get(frame_to=node, frame_from="right_hand")
        part = scene.geometry[geometry_name].copy()
        part.apply_transform(transform)
        if hulls:
            part = part.convex_hull
            if len(part.faces) > part_faces:
                part = part.simplify_quadric_decimation(face_count=part_faces)
        parts.append(part)
    if not parts:
        raise ValueError("the drawing model has no gripper links")
    mesh = trimesh.util.concatenate(parts)
    if len(mesh.faces) > max_faces:
        mesh = mesh.simplify_quadric_decimation(face_count=max_faces)
    return mesh
