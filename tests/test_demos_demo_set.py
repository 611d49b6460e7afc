"""The session's demonstration list as a value: keys, renames, training ticks, file references."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from arc_editor.demos import load_demonstration
from arc_editor.demos.demo_set import DemoEntry, DemoSet, trained_by
from arc_editor.errors import InputFileError, LfdError
from arc_editor.workspace import builtin_demo_dir

BUILTIN = sorted(builtin_demo_dir("pouring").glob("*.json"))[:3]


@pytest.fixture(scope="module")
def demos() -> DemoSet:
    return DemoSet.of([load_demonstration(p) for p in BUILTIN], origin="built-in")


def test_keys_stay_when_entries_are_renamed_or_removed(demos: DemoSet) -> None:
    assert demos.keys == ["d1", "d2", "d3"] and demos.training_keys == {"d1", "d2", "d3"}
    renamed = demos.renamed("d2", "  second pour ")
    assert renamed.get("d2").name == "second pour" and renamed.keys == demos.keys
    assert demos.get("d2").name == BUILTIN[1].stem  # values: the original is unchanged
    shorter = renamed.without("d1")
    assert shorter.keys == ["d2", "d3"] and shorter.next_key() == "d4"
    assert shorter.next_key(demos.with_added(_entry(demos, "d9"))) == "d10"


def _entry(demos: DemoSet, key: str) -> DemoEntry:
    return DemoEntry(key, demos.entries[0].demo, f"copy {key}", False, "recorded", None)


def test_bad_names_and_unknown_keys_are_refused(demos: DemoSet) -> None:
    for bad in ("", "   ", "x" * 65, "tab\there", 3):
        with pytest.raises(LfdError, match="name"):
            demos.renamed("d1", bad)  # type: ignore[arg-type]
    with pytest.raises(LfdError, match="already called"):
        demos.renamed("d1", demos.get("d2").name)
    with pytest.raises(LfdError, match="no demonstration 'd7'"):
        demos.with_training("d7", False)
    with pytest.raises(LfdError, match="already listed"):
        demos.with_added(_entry(demos, "d1"))


def test_training_follows_the_ticks_in_list_order(demos: DemoSet) -> None:
    off = demos.with_training("d2", False)
    assert off.training_keys == {"d1", "d3"}
    assert [d.name for d in off.training()] == [BUILTIN[0].stem, BUILTIN[2].stem]
    assert off != demos and off.with_training("d2", True) == demos


def test_file_references_resolve_relative_then_absolute(demos: DemoSet, tmp_path: Path) -> None:
    """A session moved together with its demonstrations, or alone, still finds them."""
    folder = tmp_path / "project"
    (folder / "demos").mkdir(parents=True)
    copies = [shutil.copy(p, folder / "demos" / p.name) for p in BUILTIN]
    local = DemoSet.of([load_demonstration(p) for p in copies]).with_training("d3", False)
    payload = local.to_json(folder / "session.json")
    assert payload[0]["file"] == f"demos/{BUILTIN[0].name}"
    moved = tmp_path / "moved"
    shutil.copytree(folder, moved)
    shutil.rmtree(folder)  # the absolute paths are gone: the relative ones resolve
    read, missing = DemoSet.from_json(payload, moved / "session.json")
    assert not missing and read.keys == local.keys and read.training_keys == {"d1", "d2"}
    assert read.entries[0].file == moved / "demos" / BUILTIN[0].name
    alone = tmp_path / "elsewhere" / "session.json"  # moved alone: the absolute ones resolve
    read, missing = DemoSet.from_json(read.to_json(moved / "session.json"), alone)
    assert not missing and len(read) == 3


def test_a_file_that_went_missing_is_named_and_the_rest_opens(
    demos: DemoSet, tmp_path: Path
) -> None:
    copy = Path(shutil.copy(BUILTIN[0], tmp_path / "only.json"))
    listed = DemoSet.of([load_demonstration(copy), *demos.demos[1:]])
    payload = listed.to_json(tmp_path / "s.json")
    copy.unlink()
    read, missing = DemoSet.from_json(payload, tmp_path / "s.json")
    assert read.keys == ["d2", "d3"]
    (line,) = missing
    assert line.startswith(f"{BUILTIN[0].stem}: ") and "only.json does not exist" in line


def test_an_entry_without_a_file_is_matched_by_name_in_the_open_list(demos: DemoSet) -> None:
    entry = DemoEntry("d4", demos.entries[0].demo, "in memory", True, "recorded", None)
    payload = demos.with_added(entry).to_json(Path("/tmp/s.json"))
    assert payload[-1]["file"] is None
    read, missing = DemoSet.from_json(payload, Path("/tmp/s.json"), known=demos)
    assert missing and missing[0].startswith("in memory: ") and "no file" in missing[0]
    known = demos.with_added(entry)
    read, missing = DemoSet.from_json(payload, Path("/tmp/s.json"), known=known)
    assert not missing and read.get("d4").demo is entry.demo


@pytest.mark.parametrize(
    ("change", "field"),
    [
        (lambda items: items[0].update(key="x1"), "demos[0].key"),
        (lambda items: items[1].update(key="d1"), "demos[1].key"),
        (lambda items: items[0].update(in_training="yes"), "demos[0].in_training"),
        (lambda items: items[0].update(origin="web"), "demos[0].origin"),
        (lambda items: items[2].update(name=""), "demos[2].name"),
        (lambda items: items.__setitem__(1, [1, 2]), "demos[1]"),
    ],
)
def test_malformed_entries_name_their_field(demos: DemoSet, change, field: str) -> None:
    payload = json.loads(json.dumps(demos.to_json(Path("/tmp/s.json"))))
    change(payload)
    with pytest.raises(InputFileError) as caught:
        DemoSet.from_json(payload, Path("/tmp/s.json"))
    assert caught.value.field == field


def test_trained_by_matches_name_and_source(demos: DemoSet) -> None:
    from arc_editor.lfd.skill import DemoReference

    first = demos.entries[0].demo
    source = str(first.metadata.get("source"))
    learnt = trained_by([DemoReference(first.name, source, first.n_frames)])
    assert [learnt(d) for d in demos.demos] == [True, False, False]
    other_source = trained_by([DemoReference(first.name, "elsewhere.json", first.n_frames)])
    assert not other_source(first)
