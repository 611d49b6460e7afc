"""Where shipped files and the real data are looked for (arc_editor.paths), and which scene counts
as built-in (by its ``"name"``, however it was given). ``test_wheel.py`` runs the same rules from
an installed wheel; here the installed case is simulated by clearing ``SOURCE_CHECKOUT``."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from arc_editor import paths
from arc_editor.bench.sampling import upright_condition
from arc_editor.cli import main
from arc_editor.errors import ArcEditorError, DataDirectoryError
from arc_editor.teleop.tong_path import TongPathError, builtin_tong_paths, resolve_tong_path
from arc_editor.workspace import (
    builtin_demo_dir,
    generated_demo_dir,
    open_workspace,
    shipped_task_file,
)

REPO = Path(__file__).resolve().parent.parent


@pytest.fixture
def installed(monkeypatch: pytest.MonkeyPatch) -> None:
    """As if installed from a wheel with ``$ARC_EDITOR_DATA`` unset: no checkout to lean on."""
    monkeypatch.setattr(paths, "SOURCE_CHECKOUT", None)
    monkeypatch.delenv(paths.DATA_ENV, raising=False)


def test_a_checkout_reads_its_own_scenes_and_constraints() -> None:
    assert paths.SOURCE_CHECKOUT == REPO
    assert paths.SCENES_DIR == REPO / "scenes"
    assert paths.CONSTRAINTS_DIR == REPO / "constraints"
    assert (paths.SCENES_DIR / "pouring.json").is_file()


def test_data_dir_is_the_variable_then_shared_data_beside_the_checkout(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    monkeypatch.setenv(paths.DATA_ENV, str(tmp_path))
    assert paths.data_dir() == tmp_path.resolve()
    monkeypatch.delenv(paths.DATA_ENV)
    assert paths.data_dir() == (REPO.parent / "shared" / "data").resolve()


@pytest.mark.usefixtures("installed")
def test_installed_without_the_variable_data_dir_names_both_fixes() -> None:
    with pytest.raises(DataDirectoryError, match=r"--data DIR.*\$ARC_EDITOR_DATA"):
        paths.data_dir()


@pytest.mark.usefixtures("installed")
def test_installed_without_data_bench_repair_stops_naming_its_option(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert main(["bench", "repair", "--trials", "1"]) == 1
    err = capsys.readouterr().err
    assert "$ARC_EDITOR_DATA" in err and "--data DIR" in err and "cup_pour_repair" in err


@pytest.mark.usefixtures("installed")
def test_installed_without_data_the_sampling_bench_falls_back_to_builtin_demos() -> None:
    condition = upright_condition()
    assert not condition.real_data
    assert "no data directory configured" in condition.source
    assert len(condition.groups) == len(list(builtin_demo_dir("pouring").glob("*.json"))) == 8


def test_a_scene_given_by_path_is_builtin_by_its_name(tmp_path: Path) -> None:
    copy = tmp_path / "copied.json"
    shutil.copyfile(paths.SCENES_DIR / "pouring.json", copy)
    shutil.copytree(paths.SCENES_DIR / "meshes", tmp_path / "meshes")  # the ring's mesh file
    by_path = open_workspace(copy)
    by_name = open_workspace("pouring", robot=by_path.robot)
    assert by_path.scene.name == "pouring"
    assert [d.name for d in by_path.demos] == [d.name for d in by_name.demos]
    assert len(by_path.demos) == 8 and by_path.builtin_demos

    payload = json.loads(copy.read_text())
    payload["name"] = "my_bench"
    renamed = tmp_path / "pouring.json"  # the file name does not make it built-in
    renamed.write_text(json.dumps(payload))
    own = open_workspace(renamed, robot=by_path.robot)
    assert own.scene.name == "my_bench" and own.demos == []


def test_generated_demos_never_go_into_an_installed_package(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    assert generated_demo_dir("pouring") == REPO / "scenes" / "pouring_demos"
    monkeypatch.setattr(paths, "SOURCE_CHECKOUT", None)
    monkeypatch.chdir(tmp_path)
    assert generated_demo_dir("pouring") == tmp_path / "pouring_demos"


def test_tong_paths_resolve_by_task_name_from_any_directory(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    assert builtin_tong_paths() == ["glue_tracing", "mailbox", "stacking"]
    assert resolve_tong_path("mailbox") == paths.SCENES_DIR / "tong" / "mailbox.json"
    (tmp_path / "mailbox").write_text("{}")  # an existing file wins over the name
    assert resolve_tong_path("mailbox") == Path("mailbox")
    with pytest.raises(TongPathError, match="tasks: glue_tracing, mailbox, stacking"):
        resolve_tong_path("letterbox")
    assert resolve_tong_path("elsewhere/x.json") == Path("elsewhere/x.json")


def test_a_scene_without_a_shipped_tong_path_names_the_option() -> None:
    assert shipped_task_file("tong", "stacking", "--tong FILE").is_file()
    assert shipped_task_file("constraints", "mailbox", "--constraints FILE").is_file()
    with pytest.raises(ArcEditorError, match=r"'cup_pour' has no shipped tong path: give --tong"):
        shipped_task_file("tong", "cup_pour", "--tong FILE")
    with pytest.raises(ArcEditorError, match="no shipped constraint set: give --constraints"):
        shipped_task_file("constraints", "nowhere", "--constraints FILE")
