"""Scenes: the table, task items, obstacles and named points around the Sawyer.

A scene is a versioned JSON file (``{"schema": "arc-editor/scene", "version": 1, ...}``) loaded
into frozen dataclasses; everything is in the robot base frame (metres, quaternions w, x, y, z).
Built-in scenes live in ``scenes/`` and load by name (``load_scene("pouring")``).
"""

from arc_editor.scene.loader import (
    builtin_scenes,
    load_scene,
    resolve_scene_path,
    save_scene,
    scene_from_dict,
    scene_to_dict,
)
from arc_editor.scene.model import (
    Obstacle,
    PointOfInterest,
    Pose,
    Scene,
    SceneObject,
    Table,
    colour_rgba,
)
from arc_editor.scene.schema import (
    OBJECT_GEOMETRY,
    SCHEMA_ID,
    SCHEMA_VERSION,
)
from arc_editor.scene.shapes import CollisionShape, ShapeKind

__all__ = [
    "OBJECT_GEOMETRY",
    "SCHEMA_ID",
    "SCHEMA_VERSION",
    "CollisionShape",
    "Obstacle",
    "PointOfInterest",
    "Pose",
    "Scene",
    "SceneObject",
    "ShapeKind",
    "Table",
    "builtin_scenes",
    "colour_rgba",
    "load_scene",
    "resolve_scene_path",
    "save_scene",
    "scene_from_dict",
    "scene_to_dict",
]
