"""``arc-editor export lerobot``: a LeRobot v3.0 dataset that reads back frame for frame."""

from __future__ import annotations

import json
import sys
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from real_data import require_data
from skill_fixtures import small_skill

from arc_editor.cli import main
from arc_editor.demos import find_demo_files, load_demonstration
from arc_editor.demos.demo_set import DemoEntry, DemoSet
from arc_editor.demos.io import save_demonstration
from arc_editor.demos.model import Demonstration
from arc_editor.export.episodes import ExportError, path_times
from arc_editor.export.lerobot import read_frames, require_pyarrow
from arc_editor.export.resample import resample
from arc_editor.lfd import save_skill
from arc_editor.lfd.draft import Draft
from arc_editor.lfd.session import SessionWriter
from arc_editor.paths import CONSTRAINTS_DIR
from arc_editor.planning.trajectory import Trajectory, save_trajectory
from arc_editor.scene import load_scene
from arc_editor.workspace import builtin_demo_dir

pa, pq = require_pyarrow()
BUILTIN_CONSTRAINTS = CONSTRAINTS_DIR / "pouring_builtin.json"


def export(*argv: str) -> int:
    return main(["export", "lerobot", *argv])


def builtin_files() -> list[Path]:
    return find_demo_files(builtin_demo_dir("pouring"))


def expected_columns(demo: Demonstration, fps: float, ids: list[str]) -> dict[str, np.ndarray]:
    """What the frames must hold, written from the definitions (not by the exporter's code)."""
    frames = resample(demo, fps)
    state = np.concatenate([frames.q, frames.gripper[:, None]], axis=1).astype(np.float32)
    w, x, y, z = frames.quaternions_wxyz.T
    pose = np.column_stack([frames.positions, x, y, z, w]).astype(np.float32)
    hot = np.array([[cid in applied for cid in ids] for applied in frames.applied], np.float32)
    columns = {
        "observation.state": state,
        "action": np.concatenate([state[1:], state[-1:]]),
        "observation.ee_pose": pose,
        "observation.constraints": hot.reshape(frames.n_frames, len(ids)),
        "timestamp": (np.arange(frames.n_frames) / fps).astype(np.float32),
    }
    if not ids:
        del columns["observation.constraints"]
    return columns


def read_dataset(root: Path) -> dict[str, Any]:
    info = json.loads((root / "meta" / "info.json").read_text())
    return {
        "info": info,
        "stats": json.loads((root / "meta" / "stats.json").read_text()),
        "frames": read_frames(root),
        "episodes": pq.read_table(root / "meta/episodes/chunk-000/file-000.parquet").to_pylist(),
        "tasks": pq.read_table(root / "meta" / "tasks.parquet"),
    }


def check_dataset(root: Path, demos: list[Demonstration], fps: float) -> dict[str, Any]:
    """Everything the format promises, checked against the demonstrations themselves."""
    data = read_dataset(root)
    info, frames, episodes = data["info"], data["frames"], data["episodes"]
    feature = info["features"].get("observation.constraints")
    ids = feature["info"]["constraint_ids"] if feature else []
    assert {cid for demo in demos for cid in demo.constraint_ids} <= set(ids)
    assert info["codebase_version"] == "v3.0" and info["robot_type"] == "sawyer"
    assert info["fps"] == fps and info["video_path"] is None
    assert info["data_path"] == "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
    assert info["total_episodes"] == len(demos) == len(episodes)
    assert info["total_frames"] == len(frames["index"])
    assert info["total_tasks"] == data["tasks"].num_rows
    assert info["splits"] == {"train": f"0:{len(demos)}"}
    assert {"chunks_size", "data_files_size_in_mb", "video_files_size_in_mb"} <= set(info)
    assert info["resampling"]["ee_orientation"].startswith("slerp")
    assert set(info["features"]) == set(frames)
    for name, feature in info["features"].items():
        column = frames[name]
        assert str(column.dtype) == feature["dtype"]
        assert list(column.shape[1:]) == (feature["shape"] if column.ndim > 1 else [])
    assert np.array_equal(frames["index"], np.arange(len(frames["index"])))
    for number, (demo, row) in enumerate(zip(demos, episodes, strict=True)):
        assert row["episode_index"] == number
        rows = slice(row["dataset_from_index"], row["dataset_to_index"])
        assert row["length"] == rows.stop - rows.start == resample(demo, fps).n_frames
        assert np.all(frames["episode_index"][rows] == number)
        assert np.array_equal(frames["frame_index"][rows], np.arange(row["length"]))
        data_file = root / info["data_path"].format(
            chunk_index=row["data/chunk_index"], file_index=row["data/file_index"]
        )
        in_file = pq.read_table(data_file, columns=["index"]).column("index").to_numpy()
        assert set(range(rows.start, rows.stop)) <= set(in_file.tolist())
        for name, want in expected_columns(demo, fps, ids).items():
            assert np.array_equal(frames[name][rows], want), (demo.name, name)  # exact, float32
            stats = {s: row[f"stats/{name}/{s}"] for s in ("min", "max", "mean", "std", "count")}
            values = want.astype(np.float64).reshape(len(want), -1)
            np.testing.assert_allclose(stats["mean"], values.mean(axis=0), rtol=1e-12)
            assert stats["count"] == [len(want)]
        task = data["tasks"].column("task").to_pylist()[frames["task_index"][rows][0]]
        assert row["tasks"] == [task]
    for name, stats in data["stats"].items():
        values = frames[name].astype(np.float64).reshape(len(frames[name]), -1)
        np.testing.assert_allclose(stats["min"], values.min(axis=0), rtol=0, atol=0)
        np.testing.assert_allclose(stats["max"], values.max(axis=0), rtol=0, atol=0)
        np.testing.assert_allclose(stats["mean"], values.mean(axis=0), rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(stats["std"], values.std(axis=0), rtol=1e-9, atol=1e-12)
        assert stats["count"] == [len(values)]
    return data


def test_builtin_demos_export_and_read_back_exactly(tmp_path: Path) -> None:
    out = tmp_path / "ds"
    assert export(str(builtin_demo_dir("pouring")), "-o", str(out),
                  "--constraints", str(BUILTIN_CONSTRAINTS)) == 0  # fmt: skip
    demos = [load_demonstration(path) for path in builtin_files()]
    data = check_dataset(out, demos, 20)
    feature = data["info"]["features"]["observation.constraints"]
    assert feature["names"] == [  # "<id>: <name>" (the built-in set names them by their ids)
        "clearance: clearance",
        "over_receptacle: over_receptacle",
        "upright: upright",
    ]
    assert feature["info"]["constraint_ids"] == ["clearance", "over_receptacle", "upright"]
    assert data["info"]["features"]["observation.ee_pose"]["names"][3:] == ["qx", "qy", "qz", "qw"]
    tasks = data["tasks"]
    assert tasks.column("task_index").to_pylist() == list(range(tasks.num_rows))
    pandas_meta = json.loads(tasks.schema.metadata[b"pandas"])
    assert pandas_meta["index_columns"] == ["task"]
    origins = {row["arc_editor/origin"] for row in data["episodes"]}
    assert origins == {"file"}
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temp dir left


def test_irregular_real_recordings_are_resampled_and_named(tmp_path: Path) -> None:
    repair = require_data("cairo_lfd", "cup_pour_repair")
    inputs = [repair / "constrained", repair / "poor"]
    out = tmp_path / "repair"
    assert export(*map(str, inputs), "-o", str(out), "--fps", "25") == 0
    demos = [load_demonstration(p) for d in inputs for p in find_demo_files(d)]
    data = check_dataset(out, demos, 25)
    feature = data["info"]["features"]["observation.constraints"]
    # ids from the recordings, names from the experiment's config.json found beside them
    assert feature["names"] == ["1: above_table", "2: upright"]
    gaps = np.diff(demos[0].times)
    assert gaps.min() < 0.001 < 0.07 < gaps.max()
    assert data["info"]["total_frames"] == sum(resample(d, 25).n_frames for d in demos)


def test_a_session_exports_every_listed_demo_with_its_origin(robot: Any, tmp_path: Path) -> None:
    skill = small_skill(robot)
    files = builtin_files()[:3]
    demos = [load_demonstration(path) for path in files]
    entries = tuple(
        DemoEntry(f"d{i + 1}", demo, demo.name, i < 2, origin, path)
        for i, (demo, path, origin) in enumerate(
            zip(demos, files, ("built-in", "built-in", "recorded"), strict=True)
        )
    )
    session = tmp_path / "work" / "session.json"
    session.parent.mkdir()
    SessionWriter().save(session, skill, Draft.of(skill), DemoSet(entries))
    out = tmp_path / "from_session"
    assert export(str(session), "-o", str(out)) == 0
    data = check_dataset(out, demos, 20)
    rows = data["episodes"]
    assert [r["arc_editor/origin"] for r in rows] == ["built-in", "built-in", "recorded"]
    assert [json.loads(r["arc_editor/in_training"]) for r in rows] == [True, True, False]
    assert {r["arc_editor/session"] for r in rows} == {str(session)}
    names = data["info"]["features"]["observation.constraints"]["names"]
    assert all(": " in label for label in names)  # named by the session's skill


def test_from_skill_and_from_trajectory_are_one_episode_each(robot: Any, tmp_path: Path) -> None:
    skill = small_skill(robot)
    skill_path = save_skill(skill, tmp_path / "skill.json")
    reconstruction = skill.reconstruct(robot, seed=3, scene=load_scene("pouring"))  # its scene
    assert reconstruction.success
    out = tmp_path / "skill_ds"
    assert export("--from-skill", str(skill_path), "--seed", "3", "-o", str(out),
                  "--joint-speed", "0.4") == 0  # fmt: skip
    data = read_dataset(out)
    assert data["info"]["total_episodes"] == 1
    path = reconstruction.path
    times = path_times(path.q, 0.4)
    state = data["frames"]["observation.state"]
    stamps = np.arange(len(state)) / 20
    assert len(state) == int(np.floor(times[-1] * 20 + 1e-9)) + 1
    for j in range(7):
        want = np.interp(stamps, *_distinct(times, path.q[:, j]))
        assert np.array_equal(state[:, j], want.astype(np.float32))
    assert np.all(state[:, 7] == 0)  # a path has no gripper
    assert data["frames"]["observation.constraints"].sum() > 0
    assert data["episodes"][0]["arc_editor/origin"] == "skill"

    # a trajectory file as `plan -o` writes it: joints, segments, compliance, no tool poses
    bare = path._replace(position=None, quaternion_wxyz=None, collision=None)
    segment_ids = [["upright"]] * (int(path.segment.max()) + 1)
    trajectory = save_trajectory(
        Trajectory(bare, segment_ids, path.q[:2], {"scene": "pouring"}), tmp_path / "plan.json"
    )
    out = tmp_path / "plan_ds"
    assert export("--from-trajectory", str(trajectory), "-o", str(out)) == 0
    data = read_dataset(out)
    assert data["info"]["total_episodes"] == 1
    assert data["info"]["features"]["observation.constraints"]["info"]["constraint_ids"] == [
        "upright"
    ]
    assert np.all(data["frames"]["observation.constraints"] == 1)
    position, _ = robot.fk_pose(path.q[0])
    np.testing.assert_allclose(data["frames"]["observation.ee_pose"][0, :3], position, atol=1e-6)
    assert data["episodes"][0]["arc_editor/origin"] == "trajectory"


def _distinct(times: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    keep = np.append(np.diff(times) > 0, True)
    return times[keep], values[keep]


def test_bad_input_is_named_and_nothing_is_written(tmp_path: Path, capsys: Any) -> None:
    out = tmp_path / "never"
    missing = tmp_path / "nope.json"
    assert export(str(missing), "-o", str(out)) == 1
    assert str(missing) in capsys.readouterr().err and not out.exists()
    broken = tmp_path / "broken.json"
    broken.write_text('{"schema": "arc-editor/demonstration", "version": 1, "frames": 3}')
    good = builtin_files()[0]
    assert export(str(good), str(broken), "-o", str(out)) == 1
    error = capsys.readouterr().err
    assert "broken.json" in error and "nothing was written" in error
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["broken.json"]
    assert export("-o", str(out)) == 1
    assert "nothing to export" in capsys.readouterr().err


def test_an_existing_dataset_is_kept_unless_overwrite(tmp_path: Path, capsys: Any) -> None:
    out = tmp_path / "ds"
    first, second = map(str, builtin_files()[:2])
    assert export(first, "-o", str(out)) == 0
    assert export(second, "-o", str(out)) == 1
    assert "--overwrite" in capsys.readouterr().err
    assert read_dataset(out)["episodes"][0]["arc_editor/name"] == Path(first).stem
    assert export(second, "-o", str(out), "--overwrite") == 0
    assert read_dataset(out)["episodes"][0]["arc_editor/name"] == Path(second).stem
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ds"]


def test_without_pyarrow_the_error_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "pyarrow", None)
    with pytest.raises(ExportError, match=r"pip install 'arc-editor\[export\]'"):
        require_pyarrow()


def test_data_files_close_at_their_size_limit(tmp_path: Path) -> None:
    from arc_editor.export.episodes import collect
    from arc_editor.export.lerobot import write_lerobot

    episodes = collect(builtin_files()[:4]).episodes
    out = tmp_path / "small_files"
    result = write_lerobot(episodes, out, data_files_size_in_mb=0.05)  # ≈ 1.5 episodes a file
    assert len(result.data_files) >= 3
    data = check_dataset(out, [e.demo for e in episodes], 20)
    files = [(r["data/chunk_index"], r["data/file_index"]) for r in data["episodes"]]
    assert files == sorted(files) and len(set(files)) == len(result.data_files)
    assert data["info"]["data_files_size_in_mb"] == 0.05


@pytest.mark.parametrize("fps", ["0", "-1", "nan", "inf", "20000"])
def test_a_bad_rate_stops_at_parsing(fps: str, tmp_path: Path, capsys: Any) -> None:
    with pytest.raises(SystemExit) as stop:
        export(str(builtin_files()[0]), "-o", str(tmp_path / "x"), "--fps", fps)
    assert stop.value.code == 2 and "--fps" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_unlabelled_recordings_keep_the_config_columns_or_leave_the_feature_out(
    tmp_path: Path,
) -> None:
    poor = require_data("cairo_lfd", "cup_pour_repair", "poor")
    out = tmp_path / "poor"
    assert export(str(poor), "-o", str(out)) == 0
    demos = [load_demonstration(p) for p in find_demo_files(poor)]
    assert not any(demo.constraint_ids for demo in demos)
    data = check_dataset(out, demos, 20)  # the config beside them still defines 1 and 2
    assert data["info"]["features"]["observation.constraints"]["names"] == [
        "1: above_table",
        "2: upright",
    ]
    assert not data["frames"]["observation.constraints"].any()

    demo = load_demonstration(builtin_files()[0])
    bare = save_demonstration(
        replace(demo, applied=[frozenset()] * demo.n_frames), tmp_path / "bare.json"
    )
    out = tmp_path / "bare"
    assert export(str(bare), "-o", str(out)) == 0
    data = check_dataset(out, [load_demonstration(bare)], 20)
    assert "observation.constraints" not in data["info"]["features"]


def test_only_numeric_constraint_ids_without_a_name_are_warned_about(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Word ids ("upright") name themselves; a cairo-lfd number alone says nothing."""
    assert (
        main(["export", "lerobot", str(builtin_demo_dir("pouring")), "-o", str(tmp_path / "a")])
        == 0
    )
    assert "warning" not in capsys.readouterr().err
    recording = next(
        iter(find_demo_files(require_data("cairo_lfd", "ipd_pouring", "participant_1")))
    )
    alone = tmp_path / "alone" / recording.name  # no config.json beside it to name its ids
    alone.parent.mkdir()
    alone.write_bytes(recording.read_bytes())
    assert main(["export", "lerobot", str(alone.parent), "-o", str(tmp_path / "b")]) == 0
    err = capsys.readouterr().err
    assert "warning: numeric constraint ids 1" in err and "--cairo-config" in err
