"""``arc-editor export robomimic``: an HDF5 file in robomimic's layout, native frames exactly."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from real_data import require_data
from skill_fixtures import small_skill

from arc_editor.cli import main
from arc_editor.demos import find_demo_files, load_demonstration
from arc_editor.demos.model import Demonstration
from arc_editor.export.episodes import ExportError
from arc_editor.export.robomimic import require_h5py
from arc_editor.lfd import save_skill
from arc_editor.paths import CONSTRAINTS_DIR
from arc_editor.workspace import builtin_demo_dir

h5py = require_h5py()


def export(*argv: str) -> int:
    return main(["export", "robomimic", *argv])


def check_file(path: Path, demos: list[Demonstration]) -> h5py.File:
    """Every dataset and attribute robomimic reads, against the demonstrations themselves."""
    handle = h5py.File(path, "r")
    data = handle["data"]
    assert data.attrs["total"] == sum(d.n_frames for d in demos)
    env = json.loads(data.attrs["env_args"])
    assert {"env_name", "env_type", "env_kwargs"} <= set(env)
    assert env["env_kwargs"]["eef_quat_order"] == "xyzw"
    names = [f"demo_{i}" for i in range(len(demos))]
    assert sorted(data.keys(), key=lambda k: int(k.split("_")[1])) == names
    assert [n.decode() for n in handle["mask/train"][()]] == names
    assert handle["mask/train"].dtype.kind == "S"
    ids = list(data["demo_0/obs/constraints"].attrs["constraint_ids"])
    assert {cid for demo in demos for cid in demo.constraint_ids} <= set(ids)
    for name, demo in zip(names, demos, strict=True):
        group = data[name]
        n = demo.n_frames
        assert group.attrs["num_samples"] == n
        assert np.array_equal(group["obs/joint_pos"][()], demo.q)
        assert np.array_equal(group["obs/eef_pos"][()], demo.positions)
        w, x, y, z = demo.quaternions_wxyz.T
        assert np.array_equal(group["obs/eef_quat"][()], np.column_stack([x, y, z, w]))
        assert np.array_equal(group["obs/gripper"][()], demo.gripper[:, None])
        assert np.array_equal(group["obs/time"][()], demo.times)  # native, irregular clock
        state = np.column_stack([demo.q, demo.gripper])
        assert np.array_equal(group["actions"][()], np.vstack([state[1:], state[-1:]]))
        hot = np.array([[cid in applied for cid in ids] for applied in demo.applied], np.uint8)
        constraints = group["obs/constraints"]
        assert np.array_equal(constraints[()], hot.reshape(n, len(ids)))
        assert list(constraints.attrs["constraint_ids"]) == ids
        rewards, dones = group["rewards"][()], group["dones"][()]
        assert rewards.shape == dones.shape == (n,)
        assert rewards[-1] == 1 and dones[-1] == 1 and rewards[:-1].sum() == dones[:-1].sum() == 0
        for key in group["obs"]:
            obs = group[f"obs/{key}"][()]
            assert np.array_equal(group[f"next_obs/{key}"][()], np.concatenate([obs[1:], obs[-1:]]))
        for key in ("obs/joint_pos", "obs/eef_pos", "obs/eef_quat", "obs/time", "actions"):
            assert group[key].dtype == np.float64
        assert group.attrs["arc_editor_name"] == demo.name
    assert handle.attrs["arc_editor_version"]
    return handle


def test_builtin_demos_read_back_exactly(tmp_path: Path) -> None:
    out = tmp_path / "pour.hdf5"
    constraints = CONSTRAINTS_DIR / "pouring_builtin.json"
    assert export(str(builtin_demo_dir("pouring")), "-o", str(out), "--constraints",
                  str(constraints)) == 0  # fmt: skip
    demos = [load_demonstration(p) for p in find_demo_files(builtin_demo_dir("pouring"))]
    with check_file(out, demos) as handle:
        attrs = handle["data/demo_0/obs/constraints"].attrs
        assert list(attrs["names"]) == [
            "clearance: clearance",
            "over_receptacle: over_receptacle",
            "upright: upright",
        ]
        assert json.loads(handle["data"].attrs["env_args"])["env_name"] == "arc-editor/pouring"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pour.hdf5"]


def test_irregular_real_recordings_keep_their_time_stamps(tmp_path: Path) -> None:
    repair = require_data("cairo_lfd", "cup_pour_repair")
    out = tmp_path / "repair.hdf5"
    assert export(str(repair / "constrained"), str(repair / "poor"), "-o", str(out)) == 0
    demos = [load_demonstration(p) for d in ("constrained", "poor")
             for p in find_demo_files(repair / d)]  # fmt: skip
    with check_file(out, demos) as handle:
        time = handle["data/demo_0/obs/time"][()]
        assert np.diff(time).min() < 0.001 < 0.07 < np.diff(time).max()
        attrs = handle["data/demo_0/obs/constraints"].attrs
        assert list(attrs["names"]) == ["1: above_table", "2: upright"]
        assert handle["data"].attrs["total"] == 1444 + 827 + 857 + 869


def test_a_skill_is_one_demo(robot: Any, tmp_path: Path) -> None:
    skill_path = save_skill(small_skill(robot), tmp_path / "skill.json")
    out = tmp_path / "skill.hdf5"
    assert export("--from-skill", str(skill_path), "-o", str(out)) == 0
    with h5py.File(out, "r") as handle:
        assert list(handle["data"].keys()) == ["demo_0"]
        group = handle["data/demo_0"]
        assert group.attrs["arc_editor_origin"] == "skill"
        q = group["obs/joint_pos"][()]
        time = group["obs/time"][()]
        steps = np.max(np.abs(np.diff(q, axis=0)), axis=1)
        np.testing.assert_allclose(np.diff(time), steps / 0.5, rtol=1e-12)  # 0.5 rad/s
        position, _ = robot.fk_pose(q[-1])
        np.testing.assert_allclose(group["obs/eef_pos"][-1], position, atol=1e-9)


def test_bad_input_is_named_and_no_file_is_left(tmp_path: Path, capsys: Any) -> None:
    out = tmp_path / "never.hdf5"
    broken = tmp_path / "broken.json.gz"
    broken.write_bytes(b"\x1f\x8b not really gzip")
    assert export(str(broken), "-o", str(out)) == 1
    assert "broken.json.gz" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["broken.json.gz"]
    good = find_demo_files(builtin_demo_dir("pouring"))[0]
    out.write_bytes(b"precious")
    assert export(str(good), "-o", str(out)) == 1
    assert "--overwrite" in capsys.readouterr().err and out.read_bytes() == b"precious"
    assert export(str(good), "-o", str(out), "--overwrite") == 0
    assert h5py.is_hdf5(out)


def test_without_h5py_the_error_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "h5py", None)
    with pytest.raises(ExportError, match=r"pip install 'arc-editor\[export\]'"):
        require_h5py()
