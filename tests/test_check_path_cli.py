"""``arc-editor check-path``: per segment, certified free or the first contact (link, obstacle,
step), for a skill and for a trajectory file, as text and as JSON."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from skill_fixtures import save_tiny_skill

from arc_editor.cli import main
from arc_editor.lfd import load_skill
from arc_editor.lfd.reconstruction import Reconstruction
from arc_editor.planning.trajectory import Trajectory, save_trajectory
from arc_editor.robot import CollisionWorld, Sawyer
from arc_editor.scene import Obstacle, Pose, load_scene, save_scene

GRIPPER = {"right_l6", "gripper_base", "l_finger", "r_finger", "right_l5", "right_l4"}


@pytest.fixture(scope="module")
def skill_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return save_tiny_skill(tmp_path_factory.mktemp("skill") / "skill.json")


@pytest.fixture(scope="module")
def reconstruction(skill_file: Path, robot: Sawyer) -> Reconstruction:
    result = load_skill(skill_file).reconstruct(robot, scene=load_scene("pouring"))
    assert result.success and len(result.waypoints) > 3
    return result


@pytest.fixture(scope="module")
def blocked(reconstruction: Reconstruction, robot: Sawyer) -> int:
    """The waypoint line the block goes on: the one the tool travels farthest along."""
    tools = robot.fk(np.array([w.q for w in reconstruction.waypoints]))[:, :3, 3]
    return int(np.argmax(np.linalg.norm(np.diff(tools, axis=0), axis=1)))


@pytest.fixture(scope="module")
def blocked_scene(
    reconstruction: Reconstruction,
    blocked: int,
    robot: Sawyer,
    tmp_path_factory: pytest.TempPathFactory,
) -> Path:
    """The pouring scene with a 2 cm cube on the tool's way halfway along one waypoint line
    (clear of every waypoint)."""
    waypoints = reconstruction.waypoints
    middle = 0.5 * (waypoints[blocked].q + waypoints[blocked + 1].q)
    tool = robot.fk(middle)[:3, 3]
    block = Obstacle("block", "box", Pose(tuple(tool.tolist())), size=(0.02, 0.02, 0.02))
    pouring = load_scene("pouring")
    scene = replace(pouring, obstacles=(*pouring.obstacles, block))
    world = CollisionWorld(robot, scene.collision_shapes())
    assert not world.in_collision(np.array([w.q for w in waypoints])).any()
    return save_scene(scene, tmp_path_factory.mktemp("scene") / "blocked.json")


def _run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(["check-path", *args])
    out, err = capsys.readouterr()
    return code, out, err


def test_a_free_skill_is_certified_per_segment(
    skill_file: Path, reconstruction: Reconstruction, capsys: pytest.CaptureFixture[str]
) -> None:
    code, out, _ = _run([str(skill_file)], capsys)
    assert code == 0
    lines = out.splitlines()
    segments = len(reconstruction.waypoints) - 1
    assert lines[0] == f"{skill_file} (skill, scene 'pouring'): {segments} segments"
    assert sum("certified free (states" in line for line in lines) == segments
    assert lines[-1] == "certified free"
    code, out, _ = _run([str(skill_file), "--json"], capsys)
    payload = json.loads(out)
    assert code == 0 and payload["certified_free"] is True and payload["kind"] == "skill"
    assert [row["states"] for row in payload["segments"]] == [[i, i + 1] for i in range(segments)]
    assert all(0.0 < row["closest_checked_m"] < 1.0 for row in payload["segments"])


def test_a_blocked_segment_names_its_first_contact(
    skill_file: Path, blocked_scene: Path, blocked: int, capsys: pytest.CaptureFixture[str]
) -> None:
    code, out, _ = _run([str(skill_file), "--scene", str(blocked_scene), "--json"], capsys)
    assert code == 1
    payload = json.loads(out)
    assert payload["certified_free"] is False
    rows = payload["segments"]
    assert all(row["free"] for row in rows[:blocked])
    hit = rows[blocked]
    assert hit["free"] is False and hit["certain"] is True
    assert hit["obstacle"] == "block" and hit["link"] in GRIPPER
    assert hit["step"] == blocked and 0.0 < hit["fraction"] < 0.5
    assert len(hit["q"]) == 7 and hit["depth_m"] >= 0.0
    code, out, _ = _run([str(skill_file), "--scene", str(blocked_scene)], capsys)
    assert code == 1
    line = next(line for line in out.splitlines() if f"segment {blocked:>3}:" in line)
    assert "COLLIDING" in line and "with block" in line and f"at step {blocked}" in line
    assert out.splitlines()[-1].endswith("segments collide")


def test_a_trajectory_file_is_checked_per_planned_segment(
    skill_file: Path,
    reconstruction: Reconstruction,
    blocked_scene: Path,
    blocked: int,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    path = reconstruction.path
    assert path is not None
    segments = int(path.segment.max()) + 1
    trajectory = Trajectory(
        path,
        [[] for _ in range(segments)],
        np.array([w.q for w in reconstruction.waypoints]),
        {"skill": str(skill_file)},
    )
    file = save_trajectory(trajectory, tmp_path / "trajectory.json")
    code, out, _ = _run([str(file), "--json"], capsys)
    payload = json.loads(out)
    assert code == 0 and payload["kind"] == "trajectory" and payload["scene"] == "pouring"
    assert len(payload["segments"]) == segments
    assert sum(row["motions"] for row in payload["segments"]) == path.states - 1
    code, out, _ = _run([str(file), "--scene", str(blocked_scene), "--json"], capsys)
    assert code == 1
    hit = json.loads(out)["segments"][blocked]
    states = np.flatnonzero(path.segment == blocked)
    assert hit["obstacle"] == "block" and states[0] - 1 <= hit["step"] < states[-1]


def test_a_file_of_another_kind_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    other = tmp_path / "other.json"
    other.write_text(json.dumps({"schema": "arc-editor/scene", "version": 1}))
    code, _, err = _run([str(other)], capsys)
    assert code == 1
    assert "schema" in err and "trajectory" in err and "skill" in err
