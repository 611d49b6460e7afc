"""Demonstration I/O: our format round trip, the cairo importers, validation, natural sort."""

from __future__ import annotations

import gzip
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from real_data import require_data

from arc_editor.demos import (
    Demo2D,
    Demonstration,
    constraint_sets,
    detect_format,
    find_demo_files,
    fk_consistency,
    fk_pose,
    inspect_demonstration,
    load_2d_demonstration,
    load_demonstration,
    load_demonstrations,
    natural_sort,
    pose_errors,
    quaternion_angle,
    save_demonstration,
)
from arc_editor.errors import DemonstrationError
from arc_editor.robot import Sawyer

FIXTURES = Path(__file__).parent / "data" / "demos"
CAIRO_JOINTS = FIXTURES / "cairo_joints.json"
CAIRO_JOINT_ANGLE = FIXTURES / "cairo_joint_angle.json.gz"
SIM2D = FIXTURES / "sim2d.json"
ARC_NO_POSE = FIXTURES / "arc_no_pose.json"


def random_demo(robot: Sawyer, n: int = 50, seed: int = 3) -> Demonstration:
    rng = np.random.default_rng(seed)
    limits = robot.joint_limits
    q = rng.uniform(limits.lower, limits.upper, size=(n, 7))
    positions, quats = robot.fk_pose(q)
    times = np.cumsum(rng.uniform(0.0, 0.05, size=n)) + 0.1 + 0.2  # awkward floats on purpose
    times[5] = times[4]  # a repeated stamp is allowed
    pool = [frozenset(), frozenset({"1"}), frozenset({"1", "2"}), frozenset({"upright"})]
    applied = [pool[i] for i in rng.integers(0, len(pool), size=n)]
    triggered = [pool[i] for i in rng.integers(0, len(pool), size=n)]
    return Demonstration(
        times=times,
        q=q,
        positions=positions + rng.normal(0.0, 1e-3, size=(n, 3)),
        quaternions_wxyz=quats,
        gripper=rng.uniform(0.0, 0.04, size=n),
        applied=applied,
        triggered=triggered,
        metadata={
            "name": "random",
            "robot": "sawyer",
            "scene": None,
            "format": "arc-editor",
            "source": "generated",
            "extra": {"k": [1, 2.5, None]},
        },
    )


def assert_same(a: Demonstration, b: Demonstration) -> None:
    for name in ("times", "q", "positions", "quaternions_wxyz", "gripper"):
        left, right = getattr(a, name), getattr(b, name)
        assert left.dtype == right.dtype == np.float64, name
        assert np.array_equal(left, right), name
    assert a.applied == b.applied
    assert a.triggered == b.triggered


# --------------------------------------------------------------------------- our format


@pytest.mark.parametrize("suffix", [".json", ".json.gz"])
def test_round_trip_is_exact(robot: Sawyer, tmp_path: Path, suffix: str) -> None:
    demo = random_demo(robot)
    path = save_demonstration(demo, tmp_path / f"demo{suffix}")
    loaded = load_demonstration(path)
    assert_same(demo, loaded)
    assert loaded.metadata == {**demo.metadata, "file": str(path)}
    assert (
        detect_format(
            json.loads(
                gzip.decompress(path.read_bytes()) if suffix.endswith(".gz") else path.read_text()
            )
        )
        == "arc-editor"
    )
    # saving what was loaded gives the same bytes: "file" is never written
    again = save_demonstration(loaded, tmp_path / f"again{suffix}")
    assert again.read_bytes() == path.read_bytes()
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([path.name, again.name])


def test_save_replaces_atomically_and_writes_string_ids(robot: Sawyer, tmp_path: Path) -> None:
    path = tmp_path / "demo.json"
    path.write_text("old")
    save_demonstration(random_demo(robot), path)
    document = json.loads(path.read_text())
    assert document["schema"] == "arc-editor/demonstration" and document["version"] == 1
    assert set(document["frames"]) == {
        "time",
        "q",
        "position",
        "quaternion_wxyz",
        "gripper",
        "applied_constraints",
        "triggered_constraints",
    }
    ids = {i for frame in document["frames"]["applied_constraints"] for i in frame}
    assert ids == {"1", "2", "upright"}
    assert [p.name for p in tmp_path.iterdir()] == ["demo.json"]


def test_cairo_import_then_save_round_trips(tmp_path: Path) -> None:
    demo = load_demonstration(CAIRO_JOINTS)
    loaded = load_demonstration(save_demonstration(demo, tmp_path / "x.json.gz"))
    assert_same(demo, loaded)
    assert loaded.metadata["format"] == "cairo-lfd"
    assert loaded.metadata["source"] == str(CAIRO_JOINTS)


def test_missing_pose_is_recomputed_by_fk(robot: Sawyer) -> None:
    demo = load_demonstration(ARC_NO_POSE)
    positions, quats = robot.fk_pose(demo.q)
    assert np.array_equal(demo.positions, positions)
    assert np.array_equal(demo.quaternions_wxyz, quats)
    assert demo.metadata["pose_source"] == "fk"
    assert demo.metadata["name"] == "hand_written"
    assert demo.applied == [frozenset(), frozenset({"1"}), frozenset({"1"})]
    assert demo.triggered == [frozenset()] * 3


# --------------------------------------------------------------------------- cairo-lfd


def test_cairo_joints_variant() -> None:
    demo = load_demonstration(CAIRO_JOINTS)
    frames = json.loads(CAIRO_JOINTS.read_text())
    assert demo.n_frames == 6
    assert demo.q[2].tolist() == frames[2]["robot"]["joints"]
    assert demo.positions[3].tolist() == frames[3]["robot"]["position"]
    x, y, z, w = frames[1]["robot"]["orientation"]
    assert demo.quaternions_wxyz[1].tolist() == [w, x, y, z]
    assert demo.times.tolist() == [f["time"] for f in frames]  # kept as recorded
    assert demo.metadata["time_offset"] == 10.0
    assert demo.applied[3] == frozenset({"1", "2"})
    assert demo.triggered[4] == frozenset({"1"})
    assert demo.gripper.tolist() == [0.0317] * 6
    meta = demo.metadata
    assert (meta["format"], meta["robot"], meta["source"], meta["name"]) == (
        "cairo-lfd",
        "sawyer",
        str(CAIRO_JOINTS),
        "cairo_joints",
    )


def test_cairo_joint_angle_variant_without_triggers() -> None:
    demo = load_demonstration(CAIRO_JOINT_ANGLE)
    assert demo.n_frames == 5
    assert demo.gripper.tolist() == [0.0313] * 5  # from gripper_position
    assert demo.triggered == [frozenset()] * 5
    assert demo.applied[2] == frozenset({"1", "3"})
    assert demo.metadata["joint_key"] == "joint_angle"
    assert demo.metadata["time_offset"] == 33.75


def test_recorded_pose_is_kept_and_fk_pose_is_separate(robot: Sawyer) -> None:
    demo = load_demonstration(CAIRO_JOINTS)
    demo.positions[:] += [0.01, 0.0, 0.0]  # the recorded pose is not replaced by FK
    positions, _ = fk_pose(demo, robot)
    assert np.allclose(np.linalg.norm(demo.positions - positions, axis=1), 0.01)
    report = fk_consistency(demo, robot)
    assert report["position_median_mm"] == pytest.approx(10.0)
    assert report["orientation_max_deg"] < 1e-6


def test_real_cup_pour_constrained_demo() -> None:
    path = require_data(
        "cairo_lfd", "cup_pour_repair", "constrained", "constrained_demonstration.json.gz"
    )
    demo = load_demonstration(path)
    assert demo.n_frames == 1444
    assert demo.frame_counts() == {(): 792, ("2",): 354, ("1", "2"): 298}
    assert demo.metadata["time_offset"] == pytest.approx(17.778154134750366)
    assert demo.metadata["joint_key"] == "joints"
    assert {tuple(sorted(ids)) for ids in demo.triggered} == {(), ("2",), ("1", "2"), ("1",)}


def test_real_ipd_pouring_demo() -> None:
    directory = require_data("cairo_lfd", "ipd_pouring", "participant_1")
    path = directory / "raw_demo_343af90c-1210-406b-adfc-b98f265b46b1.json.gz"
    demo = load_demonstration(path)
    assert demo.n_frames == 518
    assert demo.metadata["joint_key"] == "joint_angle"
    assert demo.gripper[0] == pytest.approx(0.0313246553571429)
    assert demo.frame_counts()[("1", "3")] == 189
    assert np.median(np.diff(demo.times)) == pytest.approx(0.05, abs=1e-3)  # 20 Hz


def test_fk_reproduces_every_recorded_position(robot: Sawyer) -> None:
    """The tool frame and joint order are right: FK of the joints lands on the recorded pose."""
    root = require_data("cairo_lfd")
    files = find_demo_files(root, recursive=True)
    assert len(files) >= 40
    # The load time of every real recording is measured by benchmarks/fk_throughput.py.
    demos, errors = load_demonstrations(files, robot)
    assert errors == []
    datasets = {"cup_pour_repair": 0, "ipd_pouring": 0}
    for demo in demos:
        position_error, angle_error = pose_errors(demo, robot)
        median_mm = 1000.0 * float(np.median(position_error))
        assert median_mm <= 5.0, (demo.metadata["file"], median_mm)
        assert 1000.0 * position_error.max() < 25.0, demo.metadata["file"]
        assert np.degrees(np.median(angle_error)) < 1.0, demo.metadata["file"]
        datasets[Path(demo.metadata["file"]).relative_to(root).parts[0]] += 1
    assert datasets == {"cup_pour_repair": 32, "ipd_pouring": 9}


def test_real_time_stamps_never_repeat_or_go_back() -> None:
    root = require_data("cairo_lfd")
    demos, _ = load_demonstrations(find_demo_files(root, recursive=True))
    for demo in demos:
        assert np.all(np.diff(demo.times) > 0), demo.metadata["file"]


# --------------------------------------------------------------------------- bad input


def cairo_frames(n: int = 6) -> list[dict[str, Any]]:
    return json.loads(CAIRO_JOINTS.read_text())[:n]


def error_of(loader: Any, path: Path) -> DemonstrationError:
    with pytest.raises(DemonstrationError) as caught:
        loader(path)
    return caught.value


def write(path: Path, payload: Any) -> Path:
    path.write_text(json.dumps(payload))
    return path


def broken(kind: str, tmp_path: Path) -> tuple[Path, str]:
    """A broken file of the given kind and the field its error must name."""
    frames = cairo_frames()
    path = tmp_path / f"{kind}.json"
    if kind == "truncated_gz":
        data = gzip.compress(CAIRO_JOINTS.read_bytes())
        path = tmp_path / "truncated.json.gz"
        path.write_bytes(data[: len(data) // 2])
        return path, ""
    if kind == "truncated_json":
        path.write_text(CAIRO_JOINTS.read_text()[:500])
        return path, ""
    if kind == "six_joints":
        frames[3]["robot"]["joints"] = frames[3]["robot"]["joints"][:6]
        return write(path, frames), "frames[3].robot.joints"
    if kind == "nan_joint":
        frames[2]["robot"]["joints"][4] = float("nan")
        return write(path, frames), "frames[2].robot.joints"  # json writes NaN
    if kind == "inf_position":
        frames[4]["robot"]["position"][0] = float("inf")
        return write(path, frames), "frames[4].robot.position"
    if kind == "nan_time":
        frames[1]["time"] = float("nan")
        return write(path, frames), "frames[1].time"
    if kind == "nan_gripper":
        frames[5]["robot"]["gripper"] = float("-inf")
        return write(path, frames), "frames[5].robot.gripper"
    if kind == "backwards_time":
        frames[3]["time"] = frames[1]["time"]
        return write(path, frames), "frames[3].time"
    if kind == "empty":
        return write(path, []), ""
    if kind == "unknown_format":
        return write(path, {"hello": "world"}), ""
    if kind == "list_of_numbers":
        return write(path, [1, 2, 3]), ""
    if kind == "missing_position":
        del frames[2]["robot"]["position"]
        return write(path, frames), "frames[2].robot.position"
    if kind == "missing_applied":
        del frames[4]["applied_constraints"]
        return write(path, frames), "frames[4].applied_constraints"
    if kind == "missing_robot":
        del frames[1]["robot"]
        return write(path, frames), "frames[1].robot"
    if kind == "string_joint":
        frames[2]["robot"]["joints"][0] = "0.5"
        return write(path, frames), "frames[2].robot.joints"
    if kind == "bad_id":
        frames[2]["applied_constraints"] = [1.5]
        return write(path, frames), "frames[2].applied_constraints"
    if kind == "bool_id":  # True == 1, and frame 2 already has [1]
        frames[3]["applied_constraints"] = [True]
        return write(path, frames), "frames[3].applied_constraints"
    if kind == "not_unit_quaternion":
        frames[3]["robot"]["orientation"] = [0.0, 0.0, 0.0, 2.0]
        return write(path, frames), "frames[3].robot.orientation"
    if kind == "sim2d":
        return write(path, json.loads(SIM2D.read_text())), ""
    ours = json.loads(ARC_NO_POSE.read_text())
    if kind == "ours_version":
        ours["version"] = 2
        return write(path, ours), "version"
    if kind == "ours_schema":
        ours["schema"] = "something/else"
        return write(path, ours), "schema"
    if kind == "ours_ragged_q":
        ours["frames"]["q"][1] = ours["frames"]["q"][1][:6]
        return write(path, ours), "frames.q[1]"
    if kind == "ours_short_column":
        ours["frames"]["gripper"] = ours["frames"]["gripper"][:2]
        return write(path, ours), "frames.gripper"
    if kind == "ours_missing_q":
        del ours["frames"]["q"]
        return write(path, ours), "frames.q"
    if kind == "ours_empty":
        ours["frames"] = {key: [] for key in ours["frames"]}
        return write(path, ours), "frames.time"
    if kind == "ours_backwards":
        ours["frames"]["time"] = [0.0, 1.0, 0.5]
        return write(path, ours), "frames.time[2]"
    raise AssertionError(kind)


BAD_KINDS = [
    "truncated_gz",
    "truncated_json",
    "six_joints",
    "nan_joint",
    "inf_position",
    "nan_time",
    "nan_gripper",
    "backwards_time",
    "empty",
    "unknown_format",
    "list_of_numbers",
    "missing_position",
    "missing_applied",
    "missing_robot",
    "string_joint",
    "bad_id",
    "bool_id",
    "not_unit_quaternion",
    "sim2d",
    "ours_version",
    "ours_schema",
    "ours_ragged_q",
    "ours_short_column",
    "ours_missing_q",
    "ours_empty",
    "ours_backwards",
]


@pytest.mark.parametrize("kind", BAD_KINDS)
def test_bad_file_is_reported_and_good_files_still_load(kind: str, tmp_path: Path) -> None:
    bad, field = broken(kind, tmp_path)
    with pytest.raises(DemonstrationError) as caught:
        load_demonstration(bad)
    error = caught.value
    assert error.path == bad
    assert error.field == field
    assert str(bad) in str(error)
    if field:
        assert f"{field}:" in str(error)

    demos, errors = load_demonstrations([CAIRO_JOINTS, bad, CAIRO_JOINT_ANGLE])
    assert [d.name for d in demos] == ["cairo_joints", "cairo_joint_angle"]
    assert len(errors) == 1 and errors[0].path == bad


def test_error_messages_say_what_was_expected(tmp_path: Path) -> None:
    bad, _ = broken("six_joints", tmp_path)
    message = str(error_of(load_demonstration, bad))
    assert "7 finite joint angles (got 6" in message
    bad, _ = broken("backwards_time", tmp_path)
    message = str(error_of(load_demonstration, bad))
    assert "not before the previous frame" in message
    bad, _ = broken("empty", tmp_path)
    assert "at least one frame" in str(error_of(load_demonstration, bad))
    bad, _ = broken("sim2d", tmp_path)
    assert "load_2d_demonstration" in str(error_of(load_demonstration, bad))


def test_equal_consecutive_time_stamps_are_fine(tmp_path: Path) -> None:
    frames = cairo_frames()
    frames[3]["time"] = frames[2]["time"]
    demo = load_demonstration(write(tmp_path / "eq.json", frames))
    assert demo.times[3] == demo.times[2]


def test_missing_file_is_a_demonstration_error(tmp_path: Path) -> None:
    demos, errors = load_demonstrations([tmp_path / "nope.json", CAIRO_JOINTS])
    assert len(demos) == 1 and len(errors) == 1
    assert "cannot be read" in str(errors[0])


# --------------------------------------------------------------------------- cairo_2d_sim


def test_2d_fixture() -> None:
    demo = load_2d_demonstration(SIM2D)
    assert isinstance(demo, Demo2D)
    assert demo.n_frames == 5
    assert demo.xy.shape == (5, 2) and demo.xy[1].tolist() == [110.0, 495.0]
    assert demo.theta.tolist() == [360.0, 359.0, 358.0, 357.0, 356.0]
    assert demo.times[0] == demo.times[1]  # repeated stamps are in the real data too
    assert demo.applied == [frozenset(), frozenset(), {"c1"}, {"c1"}, {"c1", "c2"}]
    assert demo.metadata["format"] == "cairo-2d-sim"


def test_2d_real_data_gold_equals_its_input_copy() -> None:
    root = require_data("cairo_2d_sim")
    files = find_demo_files(root, recursive=True)
    assert len(files) == 12
    demos = [load_2d_demonstration(path) for path in files]
    by_name: dict[str, list[Demo2D]] = {}
    for demo in demos:
        by_name.setdefault(demo.name, []).append(demo)
        assert demo.applied[0] == frozenset()
        assert demo.xy[0].tolist() == [100.0, 500.0]
        assert set().union(*demo.applied) == {"c1", "c2", "c3"}
    gold = by_name["9c190ce8-8bc9-4fc8-9240-d955c724d497_demo"]
    assert len(gold) == 4
    assert all(np.array_equal(gold[0].xy, other.xy) for other in gold)


@pytest.mark.parametrize(
    ("change", "field"),
    [
        (lambda f: f[2]["robot"].__setitem__("theta", "90"), "frames[2].robot.theta"),
        (lambda f: f[1]["robot"].__setitem__("x", math.nan), "frames[1].robot.x"),
        (
            lambda f: f[3]["applied_constraints"].__setitem__("c1", 1),
            "frames[3].applied_constraints.c1",
        ),
        (lambda f: f[4]["robot"].__setitem__("time", 0.0), "frames[4].robot.time"),
        (lambda f: f[0]["robot"].pop("y"), "frames[0].robot.y"),
    ],
)
def test_2d_bad_input(tmp_path: Path, change: Any, field: str) -> None:
    frames = json.loads(SIM2D.read_text())
    change(frames)
    path = write(tmp_path / "bad2d.json", frames)
    error = error_of(load_2d_demonstration, path)
    assert error.path == path and error.field == field


def test_2d_loader_refuses_a_sawyer_file() -> None:
    with pytest.raises(DemonstrationError, match="load_demonstration"):
        load_2d_demonstration(CAIRO_JOINTS)


# --------------------------------------------------------------------------- files, sorting


def test_natural_sort() -> None:
    names = [
        "raw_demonstration10.json",
        "raw_demonstration9.json",
        "raw_demonstration1.json",
        "Raw_demonstration2.json",
        "raw_demonstration0.json",
    ]
    assert natural_sort(names) == [
        "raw_demonstration0.json",
        "raw_demonstration1.json",
        "Raw_demonstration2.json",
        "raw_demonstration9.json",
        "raw_demonstration10.json",
    ]
    paths = [Path("p10/a.json"), Path("p2/b.json"), Path("p2/a.json")]
    assert natural_sort(paths) == [Path("p2/a.json"), Path("p2/b.json"), Path("p10/a.json")]


def test_find_demo_files(tmp_path: Path) -> None:
    for name in ["d10.json", "d9.json.gz", "d1.json", "config.json.gz", "notes.txt"]:
        (tmp_path / name).write_text("[]")
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "d2.json").write_text("[]")
    assert [p.name for p in find_demo_files(tmp_path)] == ["d1.json", "d9.json.gz", "d10.json"]
    assert [
        p.relative_to(tmp_path).as_posix() for p in find_demo_files(tmp_path, recursive=True)
    ] == [
        "d1.json",
        "d9.json.gz",
        "d10.json",
        "sub/d2.json",
    ]


def test_real_good_demos_sort_naturally() -> None:
    files = find_demo_files(require_data("cairo_lfd", "cup_pour_repair", "good"))
    assert [p.name for p in files[:3]] == [
        "raw_demonstration0.json.gz",
        "raw_demonstration1.json.gz",
        "raw_demonstration2.json.gz",
    ]
    assert files[-1].name == "raw_demonstration27.json.gz"


# --------------------------------------------------------------------------- inspect


def test_quaternion_angle() -> None:
    identity = np.array([1.0, 0.0, 0.0, 0.0])
    quarter_z = np.array([math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4)])
    assert math.degrees(quaternion_angle(identity, quarter_z)) == pytest.approx(90.0)
    assert math.degrees(quaternion_angle(quarter_z, -quarter_z)) == pytest.approx(0.0, abs=1e-9)
    tiny = np.array([math.cos(1e-7), math.sin(1e-7), 0.0, 0.0])
    assert quaternion_angle(identity, tiny) == pytest.approx(2e-7, rel=1e-6)


def test_inspect_fixture(robot: Sawyer) -> None:
    demo = load_demonstration(CAIRO_JOINTS)
    report = inspect_demonstration(demo, robot)
    assert report["file"] == str(CAIRO_JOINTS)
    assert report["name"] == "cairo_joints" and report["format"] == "cairo-lfd"
    assert report["frames"] == 6
    assert report["duration_s"] == pytest.approx(0.1)
    assert report["rate_hz"] == pytest.approx(50.0)
    assert report["time_offset"] == 10.0
    assert report["constraint_sets"] == [
        {"ids": [], "frames": 3},
        {"ids": ["1"], "frames": 1},
        {"ids": ["1", "2"], "frames": 2},
    ]
    assert constraint_sets(demo) == report["constraint_sets"]
    assert report["repeated_frame_fraction"] == pytest.approx(1 / 5)
    assert report["gripper_min"] == report["gripper_max"] == 0.0317
    fk = report["fk_consistency"]
    assert fk["position_max_mm"] < 1e-6 and fk["orientation_max_deg"] < 1e-4
    json.dumps(report)  # JSON-ready


def test_ids_sort_numerically_in_reports(robot: Sawyer) -> None:
    demo = load_demonstration(CAIRO_JOINTS)
    demo.applied = [frozenset({"10", "2", "a"})] * demo.n_frames
    assert constraint_sets(demo) == [{"ids": ["2", "10", "a"], "frames": 6}]
