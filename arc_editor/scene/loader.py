"""Reading and writing scene files: JSON ⇄ :class:`~arc_editor.scene.model.Scene`.

Loading validates the whole file (see :mod:`arc_editor.scene.schema`) and raises
:class:`~arc_editor.errors.SceneError` naming the file, the key path and what was expected.
Saving is atomic and writes mesh paths relative to the new file, so ``load(save(x)) == x``.
"""

from __future__ import annotations

import gzip
import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from arc_editor.errors import SceneError
from arc_editor.fileio import MAX_FILE_BYTES, atomic_write_bytes, check_header, read_json
from arc_editor.paths import SCENES_DIR
from arc_editor.scene.model import Obstacle, PointOfInterest, Pose, Scene, SceneObject, Table
from arc_editor.scene.schema import (
    OBJECT_GEOMETRY,
    SCENE,
    SCHEMA_ID,
    SCHEMA_VERSION,
    SIZE_MEANING,
    Invalid,
    child,
)


def builtin_scenes() -> list[str]:
    """Names of the scenes shipped in ``scenes/`` (what ``load_scene`` accepts as a name)."""
    return sorted(path.stem for path in SCENES_DIR.glob("*.json"))


def resolve_scene_path(name_or_path: str | Path) -> Path:
    """A built-in name (``"pouring"`` → ``scenes/pouring.json``) or an existing file path."""
    candidate = Path(name_or_path)
    if candidate.exists():
        return candidate
    text = str(name_or_path)
    if candidate.suffix == "" and os.sep not in text and "/" not in text:
        builtin = SCENES_DIR / f"{text}.json"
        if builtin.exists():
            return builtin
        known = ", ".join(builtin_scenes()) or "none"
        raise SceneError(
            candidate, "", f"is neither a file nor a built-in scene (built-in scenes: {known})"
        )
    return candidate  # read_json reports the missing file


def load_scene(name_or_path: str | Path) -> Scene:
    """Load and validate a scene by built-in name or path (``SceneError`` on any defect)."""
    path = resolve_scene_path(name_or_path)
    return scene_from_dict(read_json(path, error=SceneError), path)


def scene_from_dict(payload: Any, path: str | Path | None = None) -> Scene:
    """Validate parsed JSON and build the scene; ``path`` names the file in errors and anchors
    relative mesh paths (``None``: in-memory data, meshes relative to the working directory)."""
    source = None if path is None else Path(path)
    check_header(
        payload, source, schema=SCHEMA_ID, version=SCHEMA_VERSION, error=SceneError, what="a scene"
    )
    try:
        values = SCENE(payload, "")
        return _build(values, source)
    except Invalid as exc:
        raise SceneError(source, exc.path, exc.expected) from None


def save_scene(scene: Scene, path: str | Path) -> Path:
    """Write ``scene`` to ``path`` atomically; mesh paths are stored relative to the file."""
    target = Path(path)
    data = (_format_json(scene_to_dict(scene, target.parent)) + "\n").encode("utf-8")
    if target.name.endswith(".gz"):
        data = gzip.compress(data, mtime=0)
    return atomic_write_bytes(target, data)


def _format_json(value: Any, depth: int = 0) -> str:
    """Indented JSON that keeps number lists on one line, so people can read and edit poses."""
    pad = "  " * (depth + 1)
    if isinstance(value, dict) and value:
        items = [f"{pad}{json.dumps(k)}: {_format_json(v, depth + 1)}" for k, v in value.items()]
        return "{\n" + ",\n".join(items) + "\n" + "  " * depth + "}"
    if isinstance(value, list) and any(isinstance(v, dict | list) for v in value):
        items = [pad + _format_json(v, depth + 1) for v in value]
        return "[\n" + ",\n".join(items) + "\n" + "  " * depth + "]"
    return json.dumps(value, allow_nan=False, ensure_ascii=False)


def scene_to_dict(scene: Scene, base_dir: str | Path | None = None) -> dict[str, Any]:
    """The JSON layout of ``scene``; mesh paths relative to ``base_dir`` when given."""
    payload: dict[str, Any] = {
        "schema": SCHEMA_ID,
        "version": SCHEMA_VERSION,
        "name": scene.name,
        "description": scene.description,
        "robot_base": _pose(scene.robot_base),
    }
    if scene.table is not None:
        payload["table"] = {
            "name": scene.table.name,
            "pose": _pose(scene.table.pose),
            "size": list(scene.table.size),
            "colour": scene.table.colour,
        }
    payload["objects"] = [
        {
            "name": item.name,
            "kind": item.kind,
            "pose": _pose(item.pose),
            "size": list(item.size),
            "colour": item.colour,
            "collision": item.collision,
        }
        for item in scene.objects
    ]
    payload["obstacles"] = [_obstacle(obstacle, base_dir) for obstacle in scene.obstacles]
    payload["points"] = {
        point.name: {"position": list(point.position)}
        | (
            {"quaternion_wxyz": list(point.quaternion_wxyz)}
            if point.quaternion_wxyz is not None
            else {}
        )
        for point in scene.points.values()
    }
    return payload


def _pose(pose: Pose) -> dict[str, list[float]]:
    return {"position": list(pose.position), "quaternion_wxyz": list(pose.quaternion_wxyz)}


def _obstacle(obstacle: Obstacle, base_dir: str | Path | None) -> dict[str, Any]:
    entry: dict[str, Any] = {"name": obstacle.name, "shape": obstacle.shape}
    entry["pose"] = _pose(obstacle.pose)
    if obstacle.size:
        entry["size"] = list(obstacle.size)
    if obstacle.mesh is not None:
        mesh = obstacle.mesh
        if base_dir is not None:
            mesh = Path(os.path.relpath(mesh, Path(base_dir).resolve()))
        entry["mesh"] = mesh.as_posix()
    entry["colour"] = obstacle.colour
    entry["enabled"] = obstacle.enabled
    return entry


# --- building the dataclasses, with the rules that span several keys ---------------------------


def _build(values: dict[str, Any], source: Path | None) -> Scene:
    base = _pose_of(values["robot_base"])
    if not base.is_identity:
        raise Invalid(
            "robot_base",
            "expected the identity pose: in version 1 every pose is in the robot base frame",
        )
    table = None
    if values["table"] is not None:
        raw = values["table"]
        table = Table(raw["name"], _pose_of(raw["pose"]), raw["size"], raw["colour"])
    objects = []
    for index, raw in enumerate(values["objects"]):
        path = child("objects", index)
        shape = OBJECT_GEOMETRY[raw["kind"]]
        _check_size(raw["size"], shape, child(path, "size"), f"a {raw['kind']} ({shape})")
        objects.append(
            SceneObject(
                raw["name"],
                raw["kind"],
                _pose_of(raw["pose"]),
                raw["size"],
                raw["colour"],
                raw["collision"],
            )
        )
    mesh_dir = Path.cwd() if source is None else source.resolve().parent
    obstacles = [
        _build_obstacle(raw, child("obstacles", index), mesh_dir)
        for index, raw in enumerate(values["obstacles"])
    ]
    _check_unique_names(table, objects, obstacles)
    points = {
        key: PointOfInterest(key, raw["position"], raw["quaternion_wxyz"])
        for key, raw in values["points"].items()
    }
    return Scene(
        name=values["name"],
        description=values["description"],
        robot_base=base,
        table=table,
        objects=tuple(objects),
        obstacles=tuple(obstacles),
        points=points,
    )


def _pose_of(raw: dict[str, Any]) -> Pose:
    return Pose(tuple(raw["position"]), tuple(raw["quaternion_wxyz"]))  # type: ignore[arg-type]


def _check_size(size: tuple[float, ...] | None, shape: str, path: str, what: str) -> None:
    count, meaning = SIZE_MEANING[shape]
    if size is None or len(size) != count or min(size) <= 0.0:
        got = "nothing" if size is None else str(list(size))
        raise Invalid(path, f"expected {count} positive numbers for {what}: {meaning}; got {got}")


def _build_obstacle(raw: dict[str, Any], path: str, mesh_dir: Path) -> Obstacle:
    shape = raw["shape"]
    mesh_path: Path | None = None
    if shape == "mesh":
        if raw["mesh"] is None:
            raise Invalid(child(path, "mesh"), "missing required key for shape 'mesh'")
        mesh_path = (mesh_dir / raw["mesh"]).resolve()
        if not mesh_path.is_file():
            raise Invalid(
                child(path, "mesh"),
                f"expected a mesh file (path relative to the scene file), not found: {mesh_path}",
            )
        _check_mesh(mesh_path, child(path, "mesh"))
        if raw["size"] is not None:
            _check_size(raw["size"], shape, child(path, "size"), "a mesh")
    else:
        if raw["mesh"] is not None:
            raise Invalid(
                child(path, "mesh"),
                f"not allowed: only shape 'mesh' has a mesh file, not {shape!r}",
            )
        _check_size(raw["size"], shape, child(path, "size"), f"a {shape}")
    return Obstacle(
        name=raw["name"],
        shape=shape,
        pose=_pose_of(raw["pose"]),
        size=raw["size"] or (),
        mesh=mesh_path,
        colour=raw["colour"],
        enabled=raw["enabled"],
    )


def _check_mesh(path: Path, key_path: str) -> None:
    """Load the mesh now, so a broken file fails at load time rather than mid-planning.

    Bounded like every other file read (:data:`~arc_editor.fileio.MAX_FILE_BYTES`): trimesh
    would read whatever it is given.
    """
    size = path.stat().st_size
    if size > MAX_FILE_BYTES:
        raise Invalid(
            key_path, f"expected a mesh file of at most {MAX_FILE_BYTES} bytes ({path}: {size})"
        )
    try:
        mesh = Obstacle("mesh", "mesh", Pose(), mesh=path).trimesh()
    except Exception as exc:  # trimesh raises many types for unreadable files
        raise Invalid(key_path, f"expected a mesh file trimesh can read ({path}: {exc})") from exc
    if len(mesh.faces) == 0 or not np.all(np.isfinite(mesh.vertices)):
        raise Invalid(key_path, f"expected a mesh with faces and finite vertices ({path})")


def _check_unique_names(
    table: Table | None, objects: list[SceneObject], obstacles: list[Obstacle]
) -> None:
    """Table, objects and obstacles share one namespace: they become named collision geoms."""
    seen: dict[str, str] = {}
    entries: list[tuple[str, str]] = []
    if table is not None:
        entries.append(("table.name", table.name))
    entries += [(f"objects[{i}].name", o.name) for i, o in enumerate(objects)]
    entries += [(f"obstacles[{i}].name", o.name) for i, o in enumerate(obstacles)]
    for path, entry_name in entries:
        if entry_name in seen:
            raise Invalid(
                path,
                f"expected a unique name, {entry_name!r} is already used by {seen[entry_name]}",
            )
        seen[entry_name] = path
