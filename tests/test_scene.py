"""Scene files: loading, validation messages, round-trips and collision against the real demos."""

from __future__ import annotations

import copy
import json
import re
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import trimesh
from real_data import require_data
from scipy.spatial.transform import Rotation

from arc_editor.errors import SceneError
from arc_editor.fileio import read_json
from arc_editor.paths import SCENES_DIR
from arc_editor.robot import CollisionWorld, Sawyer
from arc_editor.scene import (
    Scene,
    builtin_scenes,
    load_scene,
    save_scene,
    scene_from_dict,
    scene_to_dict,
)

Q_HOME = np.zeros(7)
Q_INTO_TABLE = np.array([0.5, 0.8, 0.0, 0.0, 0.0, 0.0, 0.0])
"""Shoulder pitched down, clear of the box: the forearm digs ~10 cm into the table."""
Q_THROUGH_GAP_BOX = np.array([0.3114, 0.1253, -1.6609, 1.2869, 0.0032, -0.9777, 0.3599])
"""An ipd_pouring demo frame whose forearm is inside the narrow-gap box (and nothing else)."""


@pytest.fixture(scope="module")
def pouring() -> Scene:
    return load_scene("pouring")


@pytest.fixture(scope="module")
def cup_pour() -> Scene:
    return load_scene("cup_pour")


# --- loading and saving --------------------------------------------------------------------------


def test_builtin_scenes_load_by_name_and_path(pouring: Scene, cup_pour: Scene) -> None:
    assert {"pouring", "cup_pour"} <= set(builtin_scenes())
    assert load_scene(SCENES_DIR / "pouring.json") == pouring
    assert pouring.name == "pouring" and cup_pour.name == "cup_pour"
    assert pouring.robot_base.is_identity
    assert {"receptacle", "start"} <= set(pouring.points)
    assert {"plate", "start"} <= set(cup_pour.points)
    assert pouring.obstacle("narrow_gap_box").enabled is False
    assert cup_pour.object("cup").collision is False
    assert pouring.description and cup_pour.description


def test_pouring_keeps_the_thesis_obstacles(pouring: Scene) -> None:
    cylinder, box, gap = (pouring.obstacle(n) for n in ("cylinder", "box", "narrow_gap_box"))
    assert cylinder.pose.position == (0.78, -0.34, -0.28) and cylinder.size[0] == 0.12
    assert box.pose.position == (0.8, -0.1, -0.2) and box.size == (0.25, 0.25, 0.6)
    assert gap.pose.position == (0.65, -0.1, 0.8) and gap.size == (0.1, 0.25, 0.8)
    receptacle = pouring.object("receptacle")
    assert receptacle.pose.position[:2] == (0.678, -0.336)


def test_unknown_builtin_name_lists_the_builtins() -> None:
    with pytest.raises(SceneError, match=r"built-in scenes: .*pouring"):
        load_scene("no_such_scene")


@pytest.mark.parametrize("name", ["pouring", "cup_pour"])
def test_round_trip(name: str, tmp_path: Path) -> None:
    scene = load_scene(name)
    saved = save_scene(scene, tmp_path / "copy.json")
    assert load_scene(saved) == scene
    assert scene_from_dict(scene_to_dict(scene)) == scene


def test_builtin_files_are_in_canonical_form(tmp_path: Path) -> None:
    """The shipped files are exactly what save_scene writes, so a GUI save produces no noise."""
    shutil.copytree(SCENES_DIR / "meshes", tmp_path / "meshes")  # mesh paths stay relative
    for name in ("pouring", "cup_pour"):
        copy_path = Path(shutil.copy(SCENES_DIR / f"{name}.json", tmp_path / f"{name}.json"))
        out = save_scene(load_scene(copy_path), tmp_path / f"{name}.saved.json")
        assert out.read_text() == (SCENES_DIR / f"{name}.json").read_text()


def test_with_obstacle_enabled_is_a_copy(pouring: Scene, robot: Sawyer) -> None:
    enabled = pouring.with_obstacle_enabled("narrow_gap_box", True)
    assert pouring.obstacle("narrow_gap_box").enabled is False
    assert enabled.obstacle("narrow_gap_box").enabled is True
    names = [s.name for s in pouring.collision_shapes()]
    assert "narrow_gap_box" not in names
    assert "narrow_gap_box" in [s.name for s in pouring.collision_shapes(include_disabled=True)]
    assert "narrow_gap_box" in [s.name for s in enabled.collision_shapes()]
    assert not CollisionWorld.for_scene(robot, pouring).in_collision(Q_THROUGH_GAP_BOX)
    assert CollisionWorld.for_scene(robot, enabled).in_collision(Q_THROUGH_GAP_BOX)
    assert enabled.with_obstacle_enabled("narrow_gap_box", False) == pouring
    with pytest.raises(KeyError, match="no obstacle 'nope'"):
        pouring.with_obstacle_enabled("nope", True)


# --- rejection of bad files ------------------------------------------------------------------


def _set(path: str, value: Any) -> Callable[[dict[str, Any]], None]:
    """An edit that sets the value at a key path (``obstacles[1].size``) of a scene payload."""
    parts = [int(p) if p.isdigit() else p for p in re.findall(r"[^.\[\]]+", path)]

    def edit(payload: dict[str, Any]) -> None:
        target: Any = payload
        for part in parts[:-1]:
            target = target[part]
        if value is _DELETE:
            del target[parts[-1]]
        else:
            target[parts[-1]] = value

    return edit


_DELETE = object()


def _mesh_obstacle(payload: dict[str, Any]) -> None:
    payload["obstacles"][0] = {
        "name": "scan",
        "shape": "mesh",
        "mesh": "meshes/missing.stl",
        "pose": {"position": [0.5, 0.0, 0.0]},
    }


BAD_SCENES: list[tuple[str, Callable[[dict[str, Any]], None], str, str]] = [
    ("unknown key", _set("obstacles[1].colr", "#ffffff"), "obstacles[1].colr", "unknown key"),
    (
        "unknown nested key",
        _set("table.pose.orientation", [0, 0, 0, 1]),
        "table.pose.orientation",
        "unknown key",
    ),
    ("unknown top key", _set("obstacle", []), "obstacle", "unknown key"),
    ("wrong type", _set("obstacles[2].enabled", "no"), "obstacles[2].enabled", "true or false"),
    ("wrong type list", _set("objects", {}), "objects", "expected a list"),
    ("number as string", _set("table.size", ["0.9", 1.8, 0.04]), "table.size", "positive numbers"),
    ("missing key", _set("objects[0].kind", _DELETE), "objects[0].kind", "missing required key"),
    (
        "non-unit quaternion",
        _set("obstacles[0].pose.quaternion_wxyz", [1.0, 0.1, 0.0, 0.0]),
        "obstacles[0].pose.quaternion_wxyz",
        "unit quaternion",
    ),
    (
        "point quaternion",
        _set("points.start.quaternion_wxyz", [0.5, 0.5, 0.5, 0.4]),
        "points.start.quaternion_wxyz",
        "unit quaternion",
    ),
    (
        "negative size",
        _set("obstacles[1].size", [0.25, -0.25, 0.6]),
        "obstacles[1].size",
        "3 positive numbers for a box: full extents",
    ),
    ("zero size", _set("table.size", [0.9, 0.0, 0.04]), "table.size", "positive numbers"),
    ("size arity", _set("obstacles[0].size", [0.12]), "obstacles[0].size", "radius, length"),
    ("unknown shape", _set("obstacles[0].shape", "cone"), "obstacles[0].shape", "'cylinder'"),
    ("unknown kind", _set("objects[0].kind", "teapot"), "objects[0].kind", "'receptacle'"),
    ("missing mesh", _mesh_obstacle, "obstacles[0].mesh", "not found"),
    ("mesh on a box", _set("obstacles[1].mesh", "box.stl"), "obstacles[1].mesh", "not allowed"),
    ("bad version", _set("version", 2), "version", "1 (the file has 2)"),
    ("bad schema", _set("schema", "arc-editor/skill"), "schema", "arc-editor/scene"),
    ("duplicate name", _set("obstacles[1].name", "cylinder"), "obstacles[1].name", "unique name"),
    ("name clash with table", _set("objects[0].name", "table"), "objects[0].name", "unique"),
    ("bad colour", _set("table.colour", "brown"), "table.colour", "#rrggbb"),
    ("moved robot base", _set("robot_base.position", [0.1, 0.0, 0.0]), "robot_base", "identity"),
    (
        "nan",
        _set("points.receptacle.position", [0.6, float("nan"), 0.0]),
        "points.receptacle.position",
        "numbers",
    ),
]


@pytest.mark.parametrize(
    ("edit", "field", "message"),
    [case[1:] for case in BAD_SCENES],
    ids=[case[0] for case in BAD_SCENES],
)
def test_bad_scene_is_rejected_naming_file_and_key(
    edit: Callable[[dict[str, Any]], None], field: str, message: str, tmp_path: Path
) -> None:
    payload = copy.deepcopy(read_json(SCENES_DIR / "pouring.json"))
    edit(payload)
    shutil.copytree(SCENES_DIR / "meshes", tmp_path / "meshes")  # the ring's mesh file
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(payload))  # NaN is written as NaN, which Python's json accepts
    with pytest.raises(SceneError) as info:
        load_scene(path)
    error = info.value
    assert error.field == field
    assert error.path == path
    assert str(path) in str(error) and field in str(error)
    assert message in str(error)


def test_truncated_json_is_rejected(tmp_path: Path) -> None:
    path = tmp_path / "cut.json"
    path.write_text((SCENES_DIR / "pouring.json").read_text()[:200])
    with pytest.raises(SceneError, match=re.escape(str(path)) + ".*not valid JSON"):
        load_scene(path)


def test_not_an_object_is_rejected(tmp_path: Path) -> None:
    path = tmp_path / "list.json"
    path.write_text("[]")
    with pytest.raises(SceneError, match=r"a JSON object \(a scene\), got a list"):
        load_scene(path)


# --- meshes ------------------------------------------------------------------------------


def _mesh_scene(tmp_path: Path) -> Path:
    """A scene with a 10 cm cube mesh (scaled ×2 along x) around the forearm at q = 0."""
    (tmp_path / "meshes").mkdir()
    trimesh.creation.box(extents=(0.1, 0.1, 0.1)).export(tmp_path / "meshes" / "cube.stl")
    payload = {
        "schema": "arc-editor/scene",
        "version": 1,
        "name": "mesh_test",
        "obstacles": [
            {
                "name": "cube",
                "shape": "mesh",
                "mesh": "meshes/cube.stl",
                "size": [2.0, 1.0, 1.0],
                "pose": {"position": [0.6, 0.03, 0.317]},
            }
        ],
    }
    path = tmp_path / "scene.json"
    path.write_text(json.dumps(payload))
    return path


def test_mesh_obstacle_collides_and_round_trips_from_another_directory(
    tmp_path: Path, robot: Sawyer
) -> None:
    scene = load_scene(_mesh_scene(tmp_path))
    cube = scene.obstacle("cube")
    assert cube.mesh == (tmp_path / "meshes" / "cube.stl").resolve()
    (shape,) = scene.collision_shapes()
    assert shape.kind == "mesh" and shape.vertices is not None
    assert np.allclose(np.ptp(shape.vertices, axis=0), (0.2, 0.1, 0.1))
    assert CollisionWorld.for_scene(robot, scene).in_collision(Q_HOME)
    moved = tmp_path / "elsewhere" / "deeper" / "scene.json"
    save_scene(scene, moved)
    assert json.loads(moved.read_text())["obstacles"][0]["mesh"] == "../../meshes/cube.stl"
    assert load_scene(moved) == scene


# --- collision -----------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["pouring", "cup_pour"])
def test_table_collision(name: str, robot: Sawyer) -> None:
    scene = load_scene(name)
    assert not CollisionWorld.for_scene(robot, scene).in_collision(Q_HOME)
    assert CollisionWorld.for_scene(robot, scene).in_collision(Q_INTO_TABLE)
    world = CollisionWorld(robot, scene.collision_shapes())
    assert {c.obstacle for c in world.contacts(Q_INTO_TABLE)} == {"table"}


def test_held_cup_is_not_an_obstacle(cup_pour: Scene) -> None:
    names = {shape.name for shape in cup_pour.collision_shapes()}
    assert names == {"table", "plate"}


# --- the real demonstrations -------------------------------------------------------------------


def _natural(path: Path) -> list[Any]:
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", str(path))]


def _joints(root: Path, pattern: str, key: str) -> dict[Path, np.ndarray]:
    files = sorted(root.glob(pattern), key=_natural)
    assert files, f"no demonstrations match {root / pattern}"
    return {f: np.array([frame["robot"][key] for frame in read_json(f)]) for f in files}


def test_cup_pour_demos_are_collision_free(cup_pour: Scene, robot: Sawyer) -> None:
    demos = _joints(require_data("cairo_lfd", "cup_pour_repair"), "*/*.json.gz", "joints")
    assert len(demos) == 32
    for path, q in demos.items():
        hits = CollisionWorld.for_scene(robot, cup_pour).in_collision(q)
        assert not hits.any(), f"{path.name}: {hits.sum()} of {len(q)} frames collide"


def test_pouring_demos_clear_table_receptacle_and_cylinder(pouring: Scene, robot: Sawyer) -> None:
    """The box and narrow-gap box came from simulation and do cross the real demos (the scene's
    description gives the fractions); everything else must be clear."""
    demos = _joints(
        require_data("cairo_lfd", "ipd_pouring"), "participant_*/*.json.gz", "joint_angle"
    )
    assert len(demos) == 9
    shapes = [s for s in pouring.collision_shapes() if s.name not in {"box", "narrow_gap_box"}]
    assert {s.name for s in shapes} == {"table", "receptacle", "cylinder", "ring"}
    world = CollisionWorld(robot, shapes)
    for path, q in demos.items():
        hits = world.in_collision(q)
        assert not hits.any(), f"{path.name}: {hits.sum()} of {len(q)} frames collide"


def test_plate_is_below_where_the_good_demos_pour(cup_pour: Scene, robot: Sawyer) -> None:
    root = require_data("cairo_lfd", "cup_pour_repair")
    config = read_json(root / "config.json.gz")
    upright = Rotation.from_quat(config["robots"][0]["init_args"]["upright_pose"]["orientation"])
    pours = []
    for q in _joints(root, "good/*.json.gz", "joints").values():
        transforms = robot.fk(q)
        tilt = (upright.inv() * Rotation.from_matrix(transforms[:, :3, :3])).magnitude()
        pours.append(transforms[np.argmax(tilt), :3, 3])
    pour = np.median(pours, axis=0)
    plate = cup_pour.object("plate")
    assert np.linalg.norm(pour[:2] - plate.pose.position[:2]) < 0.005
    assert cup_pour.table is not None
    assert plate.pose.position[2] - plate.size[1] / 2 == pytest.approx(cup_pour.table.top_z)


def test_pouring_start_point_is_fk_of_the_recording_start(pouring: Scene, robot: Sawyer) -> None:
    config = read_json(require_data("cairo_lfd", "ipd_pouring") / "config.json.gz")
    q0 = config["settings"]["recording_settings"]["start_configuration"]
    position, quat = robot.fk_pose(np.array(q0))
    start = pouring.points["start"]
    assert np.allclose(start.position, position, atol=1e-4)
    assert start.quaternion_wxyz is not None
    assert abs(np.dot(start.quaternion_wxyz, quat)) == pytest.approx(1.0, abs=1e-6)
