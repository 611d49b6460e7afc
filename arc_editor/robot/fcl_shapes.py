"""Robot links and scene shapes as python-fcl geometry: primitives as FCL's own shapes, meshes as
``BVHModel``s of their triangles (kept exact, holes and all — MuJoCo would take the hull)."""

from __future__ import annotations

import fcl
import numpy as np
from numpy.typing import ArrayLike

from arc_editor.geometry import quat_to_matrix
from arc_editor.robot.link_geometry import RobotLink
from arc_editor.scene.shapes import CollisionShape


def robot_geometry(link: RobotLink) -> fcl.CollisionGeometry:
    """A robot link's MuJoCo geom (half sizes) as the FCL shape of the same solid."""
    a, b, c = link.size
    if link.kind == "box":
        return fcl.Box(2 * a, 2 * b, 2 * c)
    if link.kind == "cylinder":
        return fcl.Cylinder(a, 2 * b)
    if link.kind == "capsule":
        return fcl.Capsule(a, 2 * b)
    return fcl.Sphere(a)


def scene_geometry(shape: CollisionShape) -> fcl.CollisionGeometry:
    """``shape`` as an FCL geometry in its own frame (a mesh exact, as a ``BVHModel``)."""
    if shape.kind == "box":
        return fcl.Box(*[float(s) for s in shape.size[:3]])
    if shape.kind == "cylinder":
        return fcl.Cylinder(float(shape.size[0]), float(shape.size[1]))
    if shape.kind == "sphere":
        return fcl.Sphere(float(shape.size[0]))
    if shape.kind == "mesh":
        if shape.vertices is None or shape.faces is None or len(shape.faces) == 0:
            raise ValueError(f"mesh obstacle {shape.name!r} has no vertices or faces")
        vertices = np.ascontiguousarray(shape.vertices, dtype=np.float64)
        faces = np.ascontiguousarray(shape.faces, dtype=np.int32)
        if faces.min() < 0 or faces.max() >= len(vertices):
            raise ValueError(f"mesh obstacle {shape.name!r} has faces outside its vertices")
        model = fcl.BVHModel()
        model.beginModel(len(vertices), len(faces))
        model.addSubModel(vertices, faces)
        model.endModel()
        return model
    raise ValueError(f"unknown shape kind {shape.kind!r}")  # guarded by the scene schema


def fcl_transform(position: ArrayLike, quaternion_wxyz: ArrayLike) -> fcl.Transform:
    """A pose (position, quaternion w, x, y, z) as an FCL transform."""
    return fcl.Transform(
        np.asarray(quat_to_matrix(np.asarray(quaternion_wxyz, dtype=float)), dtype=float),
        np.asarray(position, dtype=float),
    )
