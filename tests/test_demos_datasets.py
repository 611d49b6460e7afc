"""Data layouts: our shared data and cairo-lfd / cairo_2d_sim clones read in place.

The clone is ``tests/data/cairo_clone/`` (synthetic files in the lab's folder layout, see its
README); the shared data is read with ``require_data`` and skipped without it.
"""

from __future__ import annotations

import gzip
import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from real_data import require_data

from arc_editor.bench.repair import load_repair_data
from arc_editor.bench.sampling import upright_condition
from arc_editor.cli import main
from arc_editor.demos import natural_sort
from arc_editor.demos.datasets import (
    AGENT2D,
    CAIRO_2D_CLONE,
    CAIRO_LFD_CLONE,
    OURS,
    SAWYER,
    find_task,
    scan_data,
)
from arc_editor.errors import DemonstrationError

CLONE = Path(__file__).parent / "data" / "cairo_clone"
CLONE_TASK_DIR = Path("cairo-lfd") / "lfd_experiments" / "experiment_data"
EXPERIMENTS = CLONE / CLONE_TASK_DIR


def reasons(layout) -> dict[str, str]:
    """Ignored paths (relative to the scanned root, POSIX) → reason."""
    return {i.path.relative_to(layout.root).as_posix(): i.reason for i in layout.ignored}


def names(paths) -> list[str]:
    return [p.name for p in paths]


# --------------------------------------------------------------------------- the clone fixture


def test_clone_tasks_participants_and_files() -> None:
    layout = scan_data(CLONE)
    assert layout.layouts == (CAIRO_LFD_CLONE, CAIRO_2D_CLONE)
    tasks = {t.name: t for t in layout.tasks}
    assert list(tasks) == ["cup_pour_repair", "transfer_learning", "ipd_pouring", "cairo_2d_sim"]

    repair = tasks["cup_pour_repair"]
    assert (repair.kind, repair.layout) == (SAWYER, CAIRO_LFD_CLONE)
    assert names(repair.configs) == ["config.json"]
    assert names(repair.files("poor")) == ["poor_raw_demonstration1.json"]
    assert names(repair.files("constrained")) == ["constrained_demonstration.json"]
    assert names(repair.files("good")) == ["raw_demonstration0.json", "raw_demonstration1.json"]
    # one copy per recording: the first repair folder in natural order
    assert repair.files("poor")[0].parent.parent.name == "01_repairs"
    assert repair.participants == ()

    assert names(tasks["transfer_learning"].configs) == ["flat_config.json"]
    assert names(tasks["transfer_learning"].files()) == ["horizontal_upright_demonstration1.json"]

    pouring = tasks["ipd_pouring"]
    assert pouring.participants == ("participant_1", "participant_2")
    first = ["raw_demo_a.json", "raw_demo_b.json"]
    assert names(pouring.files(participant="participant_1")) == first
    assert names(pouring.files(participant="participant_2")) == ["raw_demo_c.json"]
    assert [p.name for p in pouring.participant_dirs()] == ["participant_1", "participant_2"]

    sim = tasks["cairo_2d_sim"]
    assert (sim.kind, sim.configs) == (AGENT2D, ())
    assert len(sim.files("demos")) == 3 and len(sim.files("gold")) == 2
    assert names(sim.files("gold", "participant_2")) == ["gold_demo.json"]


def test_clone_ignores_what_is_not_a_demonstration_and_says_why() -> None:
    ignored = reasons(scan_data(CLONE))
    lfd = "cairo-lfd/lfd_experiments/experiment_data/"
    pouring = lfd + "ipdrelax/pouring/"
    assert "not valid JSON" in ignored[pouring + "participant_2/raw/notes.json"]
    serialisation = pouring + "participant_1/serialization_participant_1.json"
    assert "not in a raw/ folder" in ignored[serialisation]
    assert "not a participant_*" in ignored[pouring + "deprecated_scenario"]
    assert "labelled copies" in ignored[lfd + "cc_lfd/cup_pour_repair/repairs/02_repairs/labeled"]
    loose = lfd + "cc_lfd/transfer_learning/raw_demonstration0.json"
    assert "not in a raw/ folder" in ignored[loose]
    assert "not one of the published" in ignored[lfd + "acc_lfd"]
    sim = "cairo_2d_sim/data/experiments/"
    assert "planner output" in ignored[sim + "participant_1/output"]
    assert "planner output" in ignored[sim + "output_combined"]
    assert len(ignored) == 10


def test_wrong_shapes_in_a_raw_folder_are_ignored(tmp_path: Path) -> None:
    clone = tmp_path / "clone"
    shutil.copytree(CLONE / "cairo-lfd", clone)
    raw = clone / "lfd_experiments/experiment_data/ipdrelax/pouring/participant_1/raw"
    (raw / "object.json").write_text('{"keyframes": []}')
    (raw / "empty.json").write_text("[]")
    agent = CLONE / "cairo_2d_sim/data/experiments/participant_1/input/participant_1_0_demo.json"
    shutil.copy(agent, raw / "agent.json")
    layout = scan_data(clone)
    ignored = {i.path.name: i.reason for i in layout.ignored}
    assert ignored["object.json"].startswith("not a Sawyer demonstration (got")
    assert ignored["empty.json"].startswith("not a Sawyer demonstration (got")
    assert ignored["agent.json"] == "not a Sawyer demonstration (got a cairo-2d-sim recording)"
    assert len(layout.task("pouring").files(participant="participant_1")) == 2
    # the clone's own experiment folder works as the root too
    inner = scan_data(clone / "lfd_experiments" / "experiment_data")
    assert [t.name for t in inner.tasks] == ["cup_pour_repair", "transfer_learning", "ipd_pouring"]


def test_a_missing_task_names_the_ones_found() -> None:
    layout = scan_data(CLONE / "cairo_2d_sim")
    assert layout.task("cairo_2d_sim").layout == CAIRO_2D_CLONE
    with pytest.raises(DemonstrationError, match=r"'cup_pour_repair'.*tasks found: cairo_2d_sim"):
        layout.task("cup_pour_repair")
    with pytest.raises(DemonstrationError, match="does not exist"):
        scan_data(CLONE / "nowhere")


# --------------------------------------------------------------------------- our layout


def our_copy(root: Path) -> Path:
    """The fixture clone's recordings in our layout, gzipped, with the same contents."""
    repair = find_task(CLONE, "cup_pour_repair")
    target = root / "cairo_lfd" / "cup_pour_repair"
    for role in ("poor", "constrained", "good"):
        for path in repair.files(role):
            write_gz(target / role / f"{path.name}.gz", path)
    write_gz(target / "config.json.gz", repair.config)
    pouring = find_task(CLONE, "ipd_pouring")
    for participant in pouring.participants:
        for path in pouring.files(participant=participant):
            write_gz(root / "cairo_lfd" / "ipd_pouring" / participant / f"{path.name}.gz", path)
    write_gz(root / "cairo_lfd" / "ipd_pouring" / "config.json.gz", pouring.config)
    return root


def write_gz(target: Path, source: Path | None) -> None:
    assert source is not None
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_bytes(gzip.compress(source.read_bytes(), mtime=0))


def test_our_layout_is_recognised(tmp_path: Path) -> None:
    layout = scan_data(our_copy(tmp_path))
    assert layout.layouts == (OURS,)
    assert [t.name for t in layout.tasks] == ["cup_pour_repair", "ipd_pouring"]
    assert layout.ignored == ()
    pouring = layout.task("ipd_pouring")
    assert pouring.layout == OURS and names(pouring.configs) == ["config.json.gz"]
    assert names(pouring.files(participant="participant_1")) == [
        "raw_demo_a.json.gz",
        "raw_demo_b.json.gz",
    ]


def same_demos(a: list, b: list) -> bool:
    return len(a) == len(b) and all(
        x.metadata["name"] == y.metadata["name"]
        and np.array_equal(x.q, y.q)
        and np.array_equal(x.times, y.times)
        and np.array_equal(x.positions, y.positions)
        and np.array_equal(x.quaternions_wxyz, y.quaternions_wxyz)
        and x.applied == y.applied
        for x, y in zip(a, b, strict=True)
    )


def test_repair_benchmark_reads_the_same_demos_from_a_clone(tmp_path: Path) -> None:
    ours = load_repair_data(our_copy(tmp_path))
    clone = load_repair_data(CLONE)
    assert clone.directory == EXPERIMENTS / "cc_lfd" / "cup_pour_repair"
    for role in ("poor", "constrained", "good"):
        assert same_demos(getattr(ours, role), getattr(clone, role)), role
    assert [len(ours.poor), len(ours.constrained), len(ours.good)] == [1, 1, 2]
    assert list(ours.constraints) == list(clone.constraints) == ["1", "2"]
    # the task's own folder, as bench repair --data took it before
    direct = load_repair_data(tmp_path / "cairo_lfd" / "cup_pour_repair")
    assert same_demos(direct.good, clone.good)


def test_sampling_benchmark_reads_the_same_frames_from_a_clone(tmp_path: Path) -> None:
    ours = upright_condition(our_copy(tmp_path))
    clone = upright_condition(CLONE)
    assert ours.real_data and clone.real_data
    # every frame labelled with the cone (id 1): 6 of 8 frames in each of 3 demonstrations
    assert clone.points.shape == (18, 7)
    np.testing.assert_array_equal(ours.points, clone.points)
    assert "2 participants" in clone.source and "config.json" in clone.source


def test_shared_data_layout() -> None:
    root = require_data("cairo_lfd", what="the shared real data").parent
    layout = scan_data(root)
    assert layout.layouts == (OURS,)
    tasks = {t.name: t for t in layout.tasks}
    assert list(tasks) == ["cup_pour_repair", "ipd_pouring", "cairo_2d_sim"]
    repair = tasks["cup_pour_repair"]
    assert [len(repair.files(r)) for r in ("poor", "constrained", "good")] == [3, 1, 28]
    assert names(repair.files("good"))[8:11] == [
        "raw_demonstration8.json.gz",
        "raw_demonstration9.json.gz",
        "raw_demonstration10.json.gz",
    ]
    pouring = tasks["ipd_pouring"]
    assert pouring.participants == ("participant_1", "participant_2", "participant_3")
    assert [len(pouring.files(participant=p)) for p in pouring.participants] == [3, 3, 3]
    sim = tasks["cairo_2d_sim"]
    assert (len(sim.files("demos")), len(sim.files("gold"))) == (9, 3)
    assert layout.ignored == ()
    # a task's own folder resolves to the same files
    direct = find_task(repair.directory, "cup_pour_repair")
    assert direct.files("good") == repair.files("good")


# --------------------------------------------------------------------------- data list


def test_data_list_prints_tasks_participants_and_ignored(capsys: pytest.CaptureFixture) -> None:
    assert main(["data", "list", str(CLONE)]) == 0
    out = capsys.readouterr().out
    assert f"{CLONE}: {CAIRO_LFD_CLONE}, {CAIRO_2D_CLONE}" in out
    assert "  files: 1 poor, 1 constrained, 2 good" in out
    assert "  participant_1: 2 demos" in out
    assert "  participant_2: 1 demos, 1 gold" in out
    assert "ignored (10):" in out
    assert "config: flat_config.json" in out


def test_data_list_json(capsys: pytest.CaptureFixture) -> None:
    assert main(["data", "list", str(CLONE), "--json"]) == 0
    payload = json.loads(capsys.readouterr().out)
    tasks = {t["name"]: t for t in payload["tasks"]}
    assert tasks["cup_pour_repair"]["files"] == {"poor": 1, "constrained": 1, "good": 2}
    assert tasks["ipd_pouring"]["participants"] == {
        "participant_1": {"demos": 2},
        "participant_2": {"demos": 1},
    }
    assert tasks["cairo_2d_sim"]["kind"] == AGENT2D
    assert len(payload["ignored"]) == 10


def test_data_list_of_an_empty_or_missing_directory(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    assert main(["data", "list", str(tmp_path)]) == 1
    assert "no task found" in capsys.readouterr().out
    assert main(["data", "list", str(tmp_path / "absent")]) == 1
    assert "not a directory" in capsys.readouterr().err


def test_bench_names_the_missing_task_and_data_list(capsys: pytest.CaptureFixture) -> None:
    assert main(["bench", "repair", "--data", str(CLONE / "cairo_2d_sim"), "--json"]) == 1
    err = capsys.readouterr().err
    assert "'cup_pour_repair'" in err and "tasks found: cairo_2d_sim" in err
    assert "arc-editor data list" in err


# --------------------------------------------------------------------------- real data as a clone


def unzip_to(source: Path, target: Path) -> None:
    """``source`` (a ``.json.gz`` of the shared data) as the clone's plain ``.json``."""
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_bytes(gzip.decompress(source.read_bytes()))


def test_real_repair_data_read_from_a_clone_shaped_tree(tmp_path: Path) -> None:
    """The shared cup_pour_repair, laid out as cairo-lfd publishes it, loads to the same demos."""
    shared = require_data("cairo_lfd", "cup_pour_repair", what="the shared cup_pour_repair")
    task = tmp_path / CLONE_TASK_DIR / "cc_lfd" / "cup_pour_repair"
    unzip_to(shared / "config.json.gz", task / "config.json")
    poor = sorted((shared / "poor").iterdir())
    good = natural_sort((shared / "good").iterdir())
    folders = {"broken": [], "constraint_repaired": list((shared / "constrained").iterdir())}
    folders |= {f"{k:02d}_repairs": good[:k] for k in (7, 14, 21, 28)}
    for folder, files in folders.items():
        for path in [*poor, *files]:
            unzip_to(path, task / "repairs" / folder / "raw" / path.name.removesuffix(".gz"))
    ours = load_repair_data(shared.parent.parent)
    clone = load_repair_data(tmp_path)
    assert [len(clone.poor), len(clone.constrained), len(clone.good)] == [3, 1, 28]
    for role in ("poor", "constrained", "good"):
        assert same_demos(getattr(ours, role), getattr(clone, role)), role
    assert list(clone.constraints) == list(ours.constraints) == ["1", "2"]


def test_real_domain2_benchmark_runs_the_same_on_a_clone(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    """bench ipd --data on a cairo_2d_sim-shaped tree (with files the layout ignores) gives the
    rows of our layout's folder."""
    shared = require_data("cairo_2d_sim", "participant_2", what="the shared cairo_2d_sim")
    participant = tmp_path / "cairo_2d_sim" / "data" / "experiments" / "participant_2"
    for path in shared.rglob("*.json.gz"):
        relative = path.relative_to(shared).with_suffix("")
        unzip_to(path, participant / relative)
    (participant / "input" / "notes.json").write_text("{")  # the layout ignores it
    (participant / "output" / "1_0_kf.json").parent.mkdir()
    (participant / "output" / "1_0_kf.json").write_text('{"path": []}')
    common = ["bench", "ipd", "--domain", "2", "--trials", "1", "--condition", "biased OO"]
    rows = []
    for source in (["--demos", str(shared)], ["--data", str(tmp_path)]):
        assert main([*common, *source, "--json"]) == 0
        payload = json.loads(capsys.readouterr().out)
        assert payload["participants"] == ["participant_2"]
        # everything but the planning times (wall clock) is a function of the data and the seed
        rows.append([{k: v for k, v in r.items() if "time" not in k} for r in payload["rows"]])
    assert rows[0] == rows[1]
    assert rows[1][0]["path_length"]["mean"] > 0
    assert [row["success"] for row in rows[1]] == [100.0]


def test_real_domain3_cases_from_a_clone_skip_what_it_ignores(tmp_path: Path, robot) -> None:
    """ipdrelax/pouring/participant_1/raw/ (plus a serialisation and a bad file the layout
    ignores) gives the models that our participant folder gives."""
    from arc_editor.bench import ipd

    shared = require_data("cairo_lfd", "ipd_pouring", what="the shared ipd_pouring")
    pouring = tmp_path / CLONE_TASK_DIR / "ipdrelax" / "pouring"
    unzip_to(shared / "config.json.gz", pouring / "config.json")
    for path in (shared / "participant_1").iterdir():
        unzip_to(path, pouring / "participant_1" / "raw" / path.name.removesuffix(".gz"))
    (pouring / "participant_1" / "raw" / "notes.json").write_text("{")
    (pouring / "participant_1" / "serialization_1.json").write_text('{"keyframes": {}}')
    task = find_task(tmp_path, "ipd_pouring")
    assert len(task.files()) == 3
    ours = ipd.domain3_cases(shared / "participant_1", robot=robot)
    clone = ipd.domain3_cases(task, robot=robot)
    assert [(c.participant, c.problem.name, c.narrow_gap) for c in clone] == [
        ("participant_1", "participant_1 narrow gap", True),
        ("participant_1", "participant_1", False),
    ]
    for a, b in zip(ours, clone, strict=True):
        assert [k.constraint_ids for k in a.problem.keyframes] == [
            k.constraint_ids for k in b.problem.keyframes
        ]
        for ka, kb in zip(a.problem.keyframes, b.problem.keyframes, strict=True):
            np.testing.assert_array_equal(ka.points, kb.points)
        np.testing.assert_array_equal(a.gold, b.gold)


def test_data_list_defaults_to_arc_editor_data(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture
) -> None:
    monkeypatch.setenv("ARC_EDITOR_DATA", str(CLONE / "cairo-lfd"))
    assert main(["data", "list", "--json"]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["root"] == str((CLONE / "cairo-lfd").resolve())
    assert [t["name"] for t in payload["tasks"]] == [
        "cup_pour_repair",
        "transfer_learning",
        "ipd_pouring",
    ]
    # and the benchmarks resolve their task there too
    assert upright_condition().source.startswith(f"real data: {payload['tasks'][2]['directory']}")
