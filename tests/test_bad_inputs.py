"""Every file reader against the corpus of bad inputs in ``tests/data/bad_inputs``.

Each case goes through its real reader and must raise the project's named error (an
``ArcEditorError`` subclass, never a bare ``RecursionError``/``KeyError``/``TypeError``) whose
message names the file and the key path, and nothing may be written. The big cases (100,000
levels of nesting, a gzip bomb, a 10,000-deep expression) are generated here at run time; the
skill cases are patches applied to a tiny valid skill built from the built-in pouring demos.
See ``tests/data/bad_inputs/README.md`` for the list.
"""

from __future__ import annotations

import gzip
import hashlib
import io
import json
import os
import shutil
import tempfile
import zipfile
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from arc_editor import fileio
from arc_editor.constraints import ConstraintSet
from arc_editor.constraints.cairo import load_cairo_config
from arc_editor.constraints.expression import ExpressionSyntaxError, parse_expression
from arc_editor.demos import find_demo_files, load_demonstrations
from arc_editor.demos.cairo import load_2d_demonstration
from arc_editor.demos.io import load_demonstration
from arc_editor.domains.agent2d import load_constraints_2d
from arc_editor.errors import (
    ArcEditorError,
    ConstraintError,
    DemonstrationError,
    InputFileError,
    SceneError,
    TrajectoryFileError,
)
from arc_editor.fileio import TEMP_NAME, read_json, remove_stale_temp_files
from arc_editor.lfd import LearningParameters, SkillFileError, build_skill, load_skill, save_skill
from arc_editor.paths import CONSTRAINTS_DIR, SCENES_DIR
from arc_editor.planning.trajectory import load_trajectory
from arc_editor.scene import load_scene
from arc_editor.teleop.tong_path import TongPathError, load_tong_path

CORPUS = Path(__file__).parent / "data" / "bad_inputs"

Reader = Callable[[Path], Any]

READERS: dict[str, tuple[Reader, type[InputFileError]]] = {
    "scene": (load_scene, SceneError),
    "demo": (load_demonstration, DemonstrationError),
    "cairo_demo": (load_demonstration, DemonstrationError),
    "sim2d": (load_2d_demonstration, DemonstrationError),
    "constraints": (ConstraintSet.load, ConstraintError),
    "cairo_config": (load_cairo_config, ConstraintError),
    "constraints_2d": (load_constraints_2d, ConstraintError),
    "trajectory": (load_trajectory, TrajectoryFileError),
    "skill": (load_skill, SkillFileError),
    "tong_path": (load_tong_path, TongPathError),
}
"""Every reader of a JSON file in the project, with the error it must raise."""


@dataclass(frozen=True)
class Case:
    """One corpus file: the key path its error must name and words the message must hold."""

    name: str
    field: str
    words: str = ""


def reader_of(group: str, name: str) -> str:
    """Which reader a corpus file goes through (its group, or a prefix inside the group)."""
    if group == "cairo_demo" and name.startswith("sim2d_"):
        return "sim2d"
    if group == "constraints" and name.startswith("cairo_config_"):
        return "cairo_config"
    if group == "constraints" and name.startswith("constraints_2d_"):
        return "constraints_2d"
    return group


# --------------------------------------------------------------------------- the expectations

JSON_CASES = [
    Case("empty.json", "", "not valid JSON"),
    Case("whitespace_only.json", "", "not valid JSON"),
    Case("truncated.json", "", "not valid JSON"),
    Case("not_utf8.json", "", "not UTF-8"),
    Case("utf16.json", "", "not UTF-8"),
    Case("duplicate_key.json", "schema", "appears twice"),
    Case("integer_too_long.json", "", "more than 4300 digits"),
    Case("trailing_garbage.json", "", "not valid JSON"),
    Case("nested_70_deep.json", "", "70 levels deep"),
    Case("truncated.json.gz", "", "not a complete gzip file"),
    Case("gzip_trailing_garbage.json.gz", "", "not a valid gzip file"),
    Case("gzip_bad_crc.json.gz", "", "not a valid gzip file"),
]

FILE_CASES: dict[str, list[Case]] = {
    "demo": [
        Case("null_top_level.json", "", "a demonstration"),
        Case("top_level_number.json", "", "a demonstration"),
        Case("bool_in_time.json", "frames.time[1]", "True"),
        Case("bool_in_q_row.json", "frames.q[1]", "7 finite joint angles"),
        Case("bool_gripper.json", "frames.gripper[0]", "finite number"),
        Case("q_row_is_string.json", "frames.q[0]", "7 finite joint angles"),
        Case("q_is_string.json", "frames.q", "a list"),
        Case("q_ragged.json", "frames.q[1]", "got 6"),
        Case("q_row_nested.json", "frames.q[1]", "7 finite joint angles"),
        Case("nan_time.json", "frames.time[1]", "nan"),
        Case("position_1e400.json", "frames.position[0]", "finite"),
        Case("gripper_huge_integer.json", "frames.gripper[0]", "finite number"),
        Case("gripper_null.json", "frames.gripper[2]", "None"),
        Case("applied_is_string.json", "frames.applied_constraints[0]", "list of constraint ids"),
        Case("applied_has_bool.json", "frames.applied_constraints[1]", "integers or strings"),
        Case("applied_column_is_object.json", "frames.applied_constraints", "a list"),
        Case("frames_is_list.json", "frames", "an object of columns"),
        Case("frames_missing.json", "frames", "missing"),
        Case("metadata_is_list.json", "metadata", "an object"),
        Case("metadata_name_is_number.json", "metadata.name", "a string"),
        Case("unknown_column.json", "frames.quaternion_wxzy", "one of the columns"),
        Case("unknown_top_key.json", "frame", "one of the keys"),
        Case("version_true.json", "version", "got True"),
        Case("version_string.json", "version", "got '1'"),
        Case("empty_frames.json", "frames.time", "at least one frame"),
        Case("short_gripper_column.json", "frames.gripper", "3 entries"),
        Case("time_backwards.json", "frames.time[2]", "not before the previous"),
        Case("quaternion_zero.json", "frames.quaternion_wxyz[0]", "unit quaternion"),
    ],
    "cairo_demo": [
        Case("empty_list.json", "", "at least one frame"),
        Case("frame_is_list.json", "frames[1]", "a JSON object"),
        Case("robot_is_list.json", "frames[1].robot", "a JSON object"),
        Case("joints_is_string.json", "frames[0].robot.joints", "7 finite joint angles"),
        Case("bool_joint.json", "frames[1].robot.joints", "7 finite joint angles"),
        Case("bool_time.json", "frames[1].time", "finite number"),
        Case("time_missing.json", "frames[2].time", "key missing"),
        Case("nan_orientation.json", "frames[0].robot.orientation", "4 finite"),
        Case("gripper_null.json", "frames[1].robot.gripper", "finite number"),
        Case("applied_is_string.json", "frames[0].applied_constraints", "list of constraint ids"),
        Case("applied_has_bool.json", "frames[1].applied_constraints", "integers or strings"),
        Case("triggered_is_object.json", "frames[0].triggered_constraints", "list of constraint"),
        Case("position_1e400.json", "frames[2].robot.position", "3 finite"),
        Case("sim2d_flag_is_string.json", "frames[0].applied_constraints.c1", "true or false"),
        Case("sim2d_flags_is_list.json", "frames[0].applied_constraints", "flags"),
        Case("sim2d_bool_x.json", "frames[1].robot.x", "finite number"),
        Case("sim2d_theta_1e400.json", "frames[0].robot.theta", "finite number"),
        Case("sim2d_robot_is_string.json", "frames[1].robot", "a JSON object"),
    ],
    "constraints": [
        Case("null_top_level.json", "", "a JSON object"),
        Case("top_level_list.json", "", "a JSON object"),
        Case("version_true.json", "version", "got True"),
        Case("constraints_is_object.json", "constraints", "a list of constraints"),
        Case("entry_is_string.json", "constraints[0]", "a JSON object"),
        Case("template_is_list.json", "constraints[0].template", "height, orientation, over_under"),
        Case(
            "template_is_object.json", "constraints[0].template", "height, orientation, over_under"
        ),
        Case("template_unknown.json", "constraints[0].template", "got 'cone'"),
        Case("unknown_key.json", "constraints[0].parms", "id, name, template, params"),
        Case("unknown_param.json", "constraints[1].params.radiuss", "over_under template"),
        Case("missing_param.json", "constraints[1].params.radius", "missing"),
        Case("param_bool_for_number.json", "constraints[1].params.radius", "got True"),
        Case("param_string_for_number.json", "constraints[0].params.reference_height", "'0.15'"),
        Case("param_null_for_number.json", "constraints[2].params.max_angle_deg", "got None"),
        Case("param_1e400.json", "constraints[0].params.reference_height", "got inf"),
        Case("param_huge_integer.json", "constraints[0].params.reference_height", "finite"),
        Case("param_nan.json", "constraints[1].params.radius", "got nan"),
        Case("center_is_string.json", "constraints[1].params.center", "a list of 3 numbers"),
        Case("center_has_bool.json", "constraints[1].params.center[1]", "got True"),
        Case("axis_is_object.json", "constraints[0].params.axis", '"x", "y", "z"'),
        Case("direction_is_list.json", "constraints[0].params.direction", "'above', 'below'"),
        Case("params_is_list.json", "constraints[0].params", "a JSON object of parameters"),
        Case("duplicate_ids.json", "constraints[1].id", "repeats"),
        Case("id_is_number.json", "constraints[0].id", "identifier"),
        Case("id_is_keyword.json", "constraints[0].id", "not and/or/not"),
        Case("name_is_list.json", "constraints[0].name", "a string"),
        Case("expressions_is_list.json", "expressions", "name → expression"),
        Case("expression_is_number.json", "expressions.safe", "expression text"),
        Case("expression_unbalanced.json", "expressions.safe", "at character"),
        Case("expression_unknown_id.json", "expressions.safe", "unknown: low"),
        Case("expression_nested_150.json", "expressions.safe", "at most 100 nested"),
        Case("expression_python.json", "expressions.safe", "at character"),
        Case("cairo_config_constraints_is_object.json", "constraints", "cairo-lfd constraints"),
        Case("cairo_config_class_is_list.json", "constraints[0].class", "HeightConstraint"),
        Case("cairo_config_init_args_is_list.json", "constraints[0].init_args", "a JSON object"),
        Case(
            "cairo_config_threshold_bool.json",
            "constraints[0].init_args.threshold_distance",
            "got True",
        ),
        Case(
            "cairo_config_height_huge_integer.json",
            "constraints[0].init_args.reference_height",
            "reference height",
        ),
        Case("cairo_config_id_bool.json", "constraints[0].init_args.constraint_id", "integer id"),
        Case(
            "cairo_config_orientation_is_string.json",
            "constraints[1].init_args.reference_orientation",
            "quaternion",
        ),
        Case("cairo_config_duplicate_ids.json", "constraints[1].id", "repeats"),
        Case("constraints_2d_constraints_is_object.json", "constraints", "a list of constraints"),
        Case("constraints_2d_duplicate_ids.json", "constraints[1].id", "'c1' twice"),
        Case(
            "constraints_2d_heading_target_is_string.json",
            "constraints[1].heading_target_px",
            "a list of 2 numbers",
        ),
        Case(
            "constraints_2d_segment_coordinates_are_strings.json",
            "constraints[0].segments_px[0][1]",
            "['405', '805']",
        ),
        Case(
            "constraints_2d_segment_has_bool.json",
            "constraints[0].segments_px[0][0]",
            "[True, 105.0]",
        ),
        Case(
            "constraints_2d_segments_is_string.json",
            "constraints[2].segments_px",
            "a list of segments",
        ),
        Case("constraints_2d_tolerance_bool.json", "constraints[0].tolerance_px", "got True"),
    ],
    "scene": [
        Case("null_top_level.json", "", "a JSON object (a scene), got null"),
        Case("top_level_list.json", "", "a JSON object (a scene), got a list"),
        Case("version_true.json", "version", "the file has True"),
        Case("name_is_number.json", "name", "a name"),
        Case("unknown_key.json", "tabel", "unknown key"),
        Case("objects_is_object.json", "objects", "expected a list"),
        Case("enabled_is_string.json", "obstacles[0].enabled", "true or false"),
        Case("size_has_bool.json", "table.size", "positive numbers"),
        Case("position_1e400.json", "objects[0].pose.position", "3 numbers"),
        Case("position_huge_integer.json", "objects[0].pose.position", "3 numbers"),
        Case("quaternion_null.json", "table.pose.quaternion_wxyz", "got null"),
        Case("points_is_list.json", "points", "an object"),
        Case("duplicate_names.json", "obstacles[0].name", "unique name"),
        Case("mesh_is_a_device.json", "obstacles[0].mesh", "not found"),
        Case("size_is_string.json", "objects[0].size", "a list of numbers"),
    ],
    "trajectory": [
        Case("null_top_level.json", "", "a JSON object (an ARC Editor trajectory), got null"),
        Case("version_true.json", "version", "True"),
        Case("state_holds_is_string.json", "state_holds", "a list"),
        Case("state_holds_numbers.json", "state_holds[0]", "true or false"),
        Case("state_holds_strings.json", "state_holds[1]", "true or false"),
        Case("state_holds_short.json", "state_holds", "3 entries"),
        Case("q_has_bool.json", "q[0]", "7 finite joint values"),
        Case("q_rows_are_strings.json", "q[0]", "a list of joint values"),
        Case("q_ragged.json", "q[1]", "got 6"),
        Case("q_nan.json", "q[1]", "nan"),
        Case("q_1e400.json", "q[0]", "inf"),
        Case("q_empty.json", "q", "non-empty"),
        Case("q_is_object.json", "q", "a list of states"),
        Case("q_missing.json", "q", "missing"),
        Case("segment_of_state_floats.json", "segment_of_state[0]", "an integer"),
        Case("segment_of_state_bool.json", "segment_of_state[0]", "an integer"),
        Case("segment_of_state_out_of_range.json", "segment_of_state[1]", "from 0 to 1"),
        Case("segment_of_state_negative.json", "segment_of_state[0]", "from 0 to 1"),
        Case("segment_constraints_is_string.json", "segment_constraints", "a list of segments"),
        Case("segment_constraints_entry_is_string.json", "segment_constraints[0]", "ids"),
        Case("segment_constraints_id_is_number.json", "segment_constraints[0][0]", "ids"),
        Case("nodes_wrong_width.json", "nodes[0]", "7 finite joint values"),
        Case("nodes_missing.json", "nodes", "missing"),
        Case("info_is_list.json", "info", "an object"),
    ],
}

EXPRESSION_CASES = [
    Case("unbalanced_open.txt", "expression", "')' closing the '(' at character 12"),
    Case("stray_close.txt", "expression", "at character 7"),
    Case("python_call.txt", "expression", 'not "\'"'),
    Case("keyword_alone.txt", "expression", "found the end of the text"),
    Case("empty.txt", "expression", "at character 0"),
    Case("dangling_and.txt", "expression", "at character 11"),
    Case("two_ids.txt", "expression", "found 'clearance'"),
    Case("nested_not_150.txt", "expression", "at most 100 nested"),
    Case("nested_parens_150.txt", "expression", "at character 100"),
]

SKILL_CASES = [
    Case("violations_is_list.json", "keyframes[0].violations", "an object"),
    Case("violations_count_is_bool.json", "keyframes[0].violations.upright", "an integer"),
    Case("constraint_ids_is_string.json", "keyframes[0].constraint_ids", "list of constraint ids"),
    Case("constraint_ids_has_number.json", "keyframes[0].constraint_ids[0]", "got 6"),
    Case("constraint_id_unknown.json", "keyframes[0].constraint_ids", "unknown: ghost"),
    Case("derived_ids_is_string.json", "keyframes[0].derived_constraint_ids", "constraint ids"),
    Case("applied_is_string.json", "alignment.applied[0]", "constraint ids"),
    Case("applied_is_object.json", "alignment.applied", "a list"),
    Case("keyframes_is_object.json", "keyframes", "a list of keyframes"),
    Case("keyframes_empty.json", "keyframes", "at least 1 entry, got 0"),
    Case("keyframe_is_list.json", "keyframes[0]", "a keyframe"),
    Case("keyframe_index_bool.json", "keyframes[0].index", "an integer"),
    Case("keyframe_index_repeats.json", "keyframes[1].index", "place in the list (got 0)"),
    Case("keyframe_kind_unknown.json", "keyframes[0].kind", "'boundary', 'intermediate'"),
    Case("status_unknown.json", "keyframes[0].status", "'ok', 'infeasible', 'culled'"),
    Case("feasibility_string.json", "keyframes[0].feasibility", "a number from 0 to 1"),
    Case("feasibility_nan.json", "keyframes[0].feasibility", "a number from 0 to 1"),
    Case("feasibility_above_one.json", "keyframes[0].feasibility", "got 1.5"),
    Case("seed_negative.json", "seed", "got -1"),
    Case("seed_bool.json", "seed", "a boolean"),
    Case("seed_float.json", "seed", "an integer"),
    Case("parameters_is_list.json", "parameters", "learning parameters"),
    Case("parameters_window_string.json", "parameters.window", "an integer"),
    Case("parameters_bandwidth_bool.json", "parameters.bandwidth", "(got True)"),
    Case("parameters_samples_huge.json", "parameters.relearn_samples", "1000000"),
    Case("parameters_interpolation_tiny.json", "parameters.interpolation_step", "0.0001"),
    Case("parameters_unknown.json", "parameters.windw", "unknown learning parameters"),
    Case("parameters_reference_out_of_range.json", "parameters.reference", "from 0 to 1"),
    Case("parameters_drop_repeats_number.json", "parameters.drop_repeats", "true or false"),
    Case("demos_is_string.json", "demos", "a list of demonstrations"),
    Case("demo_frames_zero.json", "demos[0].frames", "≥ 1"),
    Case("demo_frames_bool.json", "demos[0].frames", "a boolean"),
    Case("alignment_reference_out_of_range.json", "alignment.reference", "0..1"),
    Case("alignment_is_list.json", "alignment", "the alignment"),
    Case("arrays_file_in_another_directory.json", "arrays.file", "no directory"),
    Case("arrays_sha256_not_hex.json", "arrays.sha256", "64 hex digits"),
    Case("arrays_missing.json", "arrays", "missing required key"),
    Case(
        "constraints_template_is_list.json",
        "constraints.constraints[0].template",
        "height, orientation, over_under",
    ),
    Case("constraints_is_list.json", "constraints", "a constraint set object"),
    Case("scene_is_number.json", "scene", "a scene name or null"),
    Case("top_level_list.json", "", "a JSON object (a skill file), got a list"),
    Case("top_level_null.json", "", "a JSON object (a skill file), got null"),
    Case("version_true.json", "version", "True"),
]

NPZ_CASES = [
    Case("npz_truncated.json", "", "not a ZIP/NPZ archive"),
    Case("npz_not_a_zip.json", "", "not a ZIP/NPZ archive"),
    Case("npz_member_corrupted.json", "alignment_0", "a readable NPZ archive"),
    Case("npz_array_missing.json", "keyframe_1_points", "missing"),
    Case("npz_data_not_n_by_7.json", "keyframe_0_data", "N × 7"),
    Case("npz_data_object_dtype.json", "keyframe_0_data", "object arrays are never loaded"),
    Case("npz_data_nan.json", "keyframe_0_data", "finite"),
    Case("npz_data_empty.json", "keyframe_0_data", "at least one configuration"),
    Case("npz_data_complex.json", "keyframe_0_data", "complex128"),
    Case("npz_steps_float.json", "keyframe_0_steps", "integers"),
    Case("npz_steps_out_of_range.json", "keyframe_0_steps", "aligned steps in 0.."),
    Case("npz_alignment_out_of_range.json", "alignment_0", "frame indices in 0.."),
    Case("npz_alignment_wrong_length.json", "alignment_1", "got shape"),
    Case("npz_header_lies.json", "keyframe_0_data", "the header declares (1000000000, 7)"),
    Case("npz_checksum_differs.json", "", "SHA-256 differs"),
    Case("npz_file_missing.json", "", "missing or unreadable"),
]
"""Skill cases whose error names the arrays file (the NPZ beside the skill JSON)."""


# --------------------------------------------------------------------------- helpers


def listing(directory: Path) -> dict[str, bytes]:
    """Every file under ``directory`` with its content, to prove a failed read wrote nothing."""
    return {
        str(p.relative_to(directory)): p.read_bytes() for p in directory.rglob("*") if p.is_file()
    }


@pytest.fixture
def no_writes(monkeypatch: pytest.MonkeyPatch) -> None:
    """A reader must never write: fail the test at the first atomic write or rename."""

    def refuse(*args: Any, **kwargs: Any) -> Any:
        raise AssertionError(f"a reader tried to write ({args!r})")

    monkeypatch.setattr(os, "replace", refuse)
    monkeypatch.setattr(tempfile, "mkstemp", refuse)


def check_error(
    error: BaseException, expected: type[InputFileError], file: Path | None, case: Case
) -> None:
    """The named error of the right type, naming the file, the key path and what was wrong."""
    assert isinstance(error, ArcEditorError), f"a bare {type(error).__name__}: {error}"
    assert isinstance(error, expected), f"{type(error).__name__} instead of {expected.__name__}"
    message = str(error)
    if file is not None:
        assert error.path == file, message
        assert str(file) in message
    assert error.field == case.field, message
    if case.field:
        assert f"{case.field}:" in message
    assert case.words in message, message


def read_through(reader: Reader, path: Path) -> BaseException:
    """The exception ``reader(path)`` raises (any type: the test checks it is a named one)."""
    with pytest.raises(Exception) as caught:  # the type is what is checked
        reader(path)
    return caught.value


def copy_case(group: str, name: str, directory: Path) -> Path:
    target = directory / name
    shutil.copyfile(CORPUS / group / name, target)
    return target


# --------------------------------------------------------------------------- the corpus itself


def all_cases() -> dict[str, list[Case]]:
    return {
        "json": JSON_CASES,
        **FILE_CASES,
        "expression": EXPRESSION_CASES,
        "skill": SKILL_CASES + NPZ_CASES,
    }


def test_every_corpus_file_is_a_case_and_listed_in_the_readme() -> None:
    readme = (CORPUS / "README.md").read_text(encoding="utf-8")
    on_disk = {
        f"{p.parent.name}/{p.name}"
        for p in CORPUS.rglob("*")
        if p.is_file() and p.name != "README.md" and "valid_reference" not in p.name
    }
    expected = {f"{group}/{case.name}" for group, cases in all_cases().items() for case in cases}
    assert on_disk == expected
    for entry in expected:
        assert f"`{entry}`" in readme, f"{entry} is not in the README"


@pytest.mark.parametrize(
    ("group", "name"),
    [
        ("demo", "valid_reference.json"),
        ("cairo_demo", "valid_reference.json"),
        ("cairo_demo", "sim2d_valid_reference.json"),
        ("constraints", "valid_reference.json"),
        ("constraints", "cairo_config_valid_reference.json"),
        ("constraints", "constraints_2d_valid_reference.json"),
        ("scene", "valid_reference.json"),
        ("trajectory", "valid_reference.json"),
    ],
)
def test_the_reference_each_case_edits_is_valid(group: str, name: str) -> None:
    reader, _ = READERS[reader_of(group, name)]
    reader(CORPUS / group / name)


# --------------------------------------------------------------------------- JSON-level defects


@pytest.mark.parametrize("reader_name", sorted(READERS))
@pytest.mark.parametrize("case", JSON_CASES, ids=[c.name for c in JSON_CASES])
def test_json_defects_through_every_reader(
    case: Case, reader_name: str, tmp_path: Path, no_writes: None
) -> None:
    reader, error_type = READERS[reader_name]
    path = copy_case("json", case.name, tmp_path)
    before = listing(tmp_path)
    check_error(read_through(reader, path), error_type, path, case)
    assert listing(tmp_path) == before


@pytest.mark.parametrize("reader_name", sorted(READERS))
def test_100000_levels_of_nesting_through_every_reader(
    reader_name: str, tmp_path: Path, no_writes: None
) -> None:
    reader, error_type = READERS[reader_name]
    for name, text in {
        "deep_lists.json": "[" * 100_000 + "]" * 100_000,
        "deep_objects.json": '{"a":' * 100_000 + "1" + "}" * 100_000,
        "deep_unclosed.json": "[" * 100_000,
    }.items():
        path = tmp_path / name
        path.write_text(text)
        check_error(read_through(reader, path), error_type, path, Case(name, "", "100000 levels"))


@pytest.mark.parametrize("reader_name", sorted(READERS))
def test_gzip_bomb_and_oversized_files_through_every_reader(
    reader_name: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, no_writes: None
) -> None:
    reader, error_type = READERS[reader_name]
    monkeypatch.setattr(fileio, "MAX_FILE_BYTES", 1 << 20)  # 1 MiB, so the bomb stays small
    bomb = tmp_path / "bomb.json.gz"
    bomb.write_bytes(gzip.compress(b"[" + b" " * (4 << 20) + b"]", mtime=0))
    assert bomb.stat().st_size < 10_000
    case = Case("bomb.json.gz", "", "decompresses to more than 1 MiB")
    check_error(read_through(reader, bomb), error_type, bomb, case)
    big = tmp_path / "big.json"
    big.write_bytes(b"[" + b" " * (2 << 20) + b"]")
    check_error(read_through(reader, big), error_type, big, Case("big.json", "", "too large"))
    folder = tmp_path / "folder.json"
    folder.mkdir()
    check_error(
        read_through(reader, folder), error_type, folder, Case("", "", "not a regular file")
    )
    missing = tmp_path / "missing.json"
    check_error(read_through(reader, missing), error_type, missing, Case("", "", "cannot be read"))


def test_a_gzip_bomb_is_refused_at_the_default_cap(tmp_path: Path) -> None:
    """285 KB that would expand to 300 MiB: refused after 256 MiB, not after building it all."""
    bomb = tmp_path / "bomb.json.gz"
    with gzip.open(bomb, "wb", compresslevel=9) as handle:
        handle.write(b"[")
        chunk = b" " * (1 << 20)
        for _ in range(300):
            handle.write(chunk)
        handle.write(b"]")
    assert bomb.stat().st_size < 400_000
    with pytest.raises(DemonstrationError, match="decompresses to more than 256 MiB"):
        load_demonstration(bomb)


def test_a_byte_order_mark_is_accepted(tmp_path: Path) -> None:
    """Windows editors write one; RFC 8259 lets a parser ignore it."""
    source = CORPUS / "scene" / "valid_reference.json"
    path = tmp_path / "bom.json"
    path.write_bytes(b"\xef\xbb\xbf" + source.read_bytes())
    assert load_scene(path).name == "tiny"


# --------------------------------------------------------------------------- format defects


FILE_PARAMS = [(group, case) for group, cases in FILE_CASES.items() for case in cases]


@pytest.mark.parametrize(
    ("group", "case"), FILE_PARAMS, ids=[f"{g}/{c.name}" for g, c in FILE_PARAMS]
)
def test_bad_file(group: str, case: Case, tmp_path: Path, no_writes: None) -> None:
    reader, error_type = READERS[reader_of(group, case.name)]
    path = copy_case(group, case.name, tmp_path)
    before = listing(tmp_path)
    check_error(read_through(reader, path), error_type, path, case)
    assert listing(tmp_path) == before


@pytest.mark.parametrize("case", EXPRESSION_CASES, ids=[c.name for c in EXPRESSION_CASES])
def test_bad_expression(case: Case) -> None:
    text = (CORPUS / "expression" / case.name).read_text(encoding="utf-8")
    check_error(read_through(parse_expression, text), ExpressionSyntaxError, None, case)


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("not " * 2_000 + "upright", "at most 100 nested"),
        ("not " * 10_000 + "upright", "at most 10000 characters"),
        ("(" * 10_000, "at most 100 nested"),
        ("(" * 10_001, "at most 10000 characters"),
        ("upright or " * 1_000 + "upright", "at most 10000 characters"),
    ],
    ids=["not-2000", "not-10000", "paren-10000", "paren-10001", "or-1000"],
)
def test_huge_expressions(text: str, words: str) -> None:
    error = read_through(parse_expression, text)
    check_error(error, ExpressionSyntaxError, None, Case("", "expression", words))
    assert "at character" in str(error) and len(str(error)) < 300


def test_long_but_shallow_expressions_still_parse() -> None:
    text = " or ".join(f"c{i}" for i in range(1_000))
    assert len(text) < 10_000 and len(parse_expression(text).ids()) == 1_000
    assert parse_expression("not " * 100 + "x").ids() == {"x"}


# --------------------------------------------------------------------------- skill files


@pytest.fixture(scope="module")
def valid_skill(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A tiny skill (two built-in pouring demos, few samples), saved once for every case."""
    from arc_editor.robot import Sawyer

    demos, errors = load_demonstrations(find_demo_files(SCENES_DIR / "pouring_demos")[:2])
    assert not errors
    params = LearningParameters(relearn_samples=20, culling_samples=5, reconstruction_samples=5)
    constraints = ConstraintSet.load(CONSTRAINTS_DIR / "pouring_builtin.json")
    skill = build_skill(demos, constraints, robot=Sawyer(), params=params, seed=0)
    path = save_skill(skill, tmp_path_factory.mktemp("skill") / "skill.json")
    assert len(skill.keyframes) >= 2 and any(k.constraint_ids for k in skill.keyframes)
    return path


def _key(part: str) -> str | int:
    return int(part) if part.isdigit() else part


def apply_json(payload: Any, ops: list[list[Any]]) -> Any:
    """Apply the corpus file's ``["set"|"delete"|"replace", "a.0.b", value]`` edits."""
    for op, where, *value in ops:
        if op == "replace":
            payload = value[0]
            continue
        parts = [_key(p) for p in where.split(".")]
        target = payload
        for part in parts[:-1]:
            target = target[part]
        if op == "set":
            target[parts[-1]] = value[0]
        else:
            del target[parts[-1]]
    return payload


def npz_members(data: bytes) -> dict[str, bytes]:
    with zipfile.ZipFile(io.BytesIO(data)) as archive:
        return {info.filename: archive.read(info) for info in archive.infolist()}


def npz_bytes(members: dict[str, bytes]) -> bytes:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, content in members.items():
            archive.writestr(name, content)
    return buffer.getvalue()


def npy(array: np.ndarray) -> bytes:
    buffer = io.BytesIO()
    np.lib.format.write_array(buffer, array, allow_pickle=True)
    return buffer.getvalue()


def apply_npz(data: bytes, op: dict[str, Any]) -> bytes:
    """Corrupt the arrays file as the corpus file says (see the README)."""
    kind = op["op"]
    if kind == "truncate":
        return data[: len(data) // 2]
    if kind == "replace":
        return op["data"].encode()
    if kind == "corrupt_member":
        with zipfile.ZipFile(io.BytesIO(data)) as archive:
            info = archive.getinfo(f"{op['array']}.npy")
        start = info.header_offset + 30 + len(info.filename) + len(info.extra) + 10
        corrupted = bytearray(data)
        for offset in range(start, start + 16):
            corrupted[offset] ^= 0x5A
        return bytes(corrupted)
    members = npz_members(data)
    name = f"{op['array']}.npy"
    if kind == "drop":
        del members[name]
    elif kind == "array":
        fill = op.get("fill", 0.5)
        array = np.full(op["shape"], np.nan if fill == "nan" else fill, dtype=op["dtype"])
        members[name] = npy(array)
    elif kind == "object_array":
        members[name] = npy(np.array([[{"pickled": True}] * 7] * 3, dtype=object))
    elif kind in ("scale", "shorten"):
        array = np.load(io.BytesIO(members[name]), allow_pickle=False)
        array = array * op["factor"] + 1 if kind == "scale" else array[:-1]
        members[name] = npy(array)
    elif kind == "lying_header":
        array = np.zeros((3, 7))
        header = np.lib.format.header_data_from_array_1_0(array)
        header["shape"] = tuple(op["shape"])
        buffer = io.BytesIO()
        np.lib.format.write_array_header_1_0(buffer, header)
        members[name] = buffer.getvalue() + array.tobytes()
    else:
        raise AssertionError(kind)
    return npz_bytes(members)


def corrupt_skill(source: Path, patch: dict[str, Any], directory: Path) -> tuple[Path, Path]:
    """The skill copied into ``directory`` and corrupted: (skill JSON, its arrays file)."""
    payload = json.loads(source.read_text())
    arrays = directory / payload["arrays"]["file"]
    shutil.copyfile(source.with_name(arrays.name), arrays)
    npz = patch.get("npz")
    if npz is not None:
        if npz["op"] == "delete":
            arrays.unlink()
        else:
            data = apply_npz(arrays.read_bytes(), npz)
            arrays.write_bytes(data)
            if npz["rehash"]:
                payload["arrays"]["sha256"] = hashlib.sha256(data).hexdigest()
    payload = apply_json(payload, patch["json"])
    target = directory / "skill.json"
    target.write_text(json.dumps(payload, indent=1))  # NaN is written as NaN, as in the corpus
    return target, arrays


@pytest.mark.parametrize(
    "case", SKILL_CASES + NPZ_CASES, ids=[c.name for c in SKILL_CASES + NPZ_CASES]
)
def test_bad_skill(case: Case, valid_skill: Path, tmp_path: Path, no_writes: None) -> None:
    patch = json.loads((CORPUS / "skill" / case.name).read_text())
    skill_json, arrays = corrupt_skill(valid_skill, patch, tmp_path)
    before = listing(tmp_path)
    error = read_through(load_skill, skill_json)
    check_error(error, SkillFileError, arrays if case in NPZ_CASES else skill_json, case)
    assert listing(tmp_path) == before


def test_the_tiny_skill_loads_unchanged(valid_skill: Path, tmp_path: Path) -> None:
    skill_json, _ = corrupt_skill(valid_skill, {"json": [], "npz": None}, tmp_path)
    loaded = load_skill(skill_json)
    assert len(loaded.keyframes) == len(load_skill(valid_skill).keyframes)


# --------------------------------------------------------------------------- atomic writes


def test_a_killed_write_leaves_a_temp_file_that_is_cleaned_up(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def killed(*args: Any) -> None:
        raise KeyboardInterrupt  # as if the process died between the write and the rename

    monkeypatch.setattr(os, "replace", killed)
    monkeypatch.setattr(Path, "unlink", lambda self, missing_ok=False: None)  # no cleanup either
    with pytest.raises(KeyboardInterrupt):
        fileio.atomic_write_json(tmp_path / "scene.json", {"a": 1})
    monkeypatch.undo()
    (orphan,) = list(tmp_path.iterdir())
    assert TEMP_NAME.fullmatch(orphan.name) and orphan.name.startswith(".scene.json.")
    keep = ["scene.json", ".scene.json.tmp", "x.scene.json.abcdefgh.tmp", ".scene.json.abc.tmp"]
    for name in keep:
        (tmp_path / name).write_text("keep")
    (tmp_path / ".dir.json.abcdefgh.tmp").mkdir()  # a directory is never removed
    os.symlink(tmp_path / "scene.json", tmp_path / ".link.json.abcdefgh.tmp")
    assert remove_stale_temp_files(tmp_path, older_than_s=3600) == []  # too recent
    assert remove_stale_temp_files(tmp_path) == [orphan]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        [*keep, ".dir.json.abcdefgh.tmp", ".link.json.abcdefgh.tmp"]
    )
    assert remove_stale_temp_files(tmp_path / "missing") == []


def test_the_directory_is_fsynced_after_the_rename(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    events: list[str] = []
    real_replace, real_fsync, real_open = os.replace, os.fsync, os.open

    def replace(src: Any, dst: Any) -> None:
        events.append("replace")
        real_replace(src, dst)

    def opened(path: Any, flags: int, *args: Any) -> int:
        fd = real_open(path, flags, *args)
        if Path(path) == tmp_path:
            events.append(f"open-dir-{fd}")
        return fd

    def fsync(fd: int) -> None:
        events.append(f"fsync-{fd}")
        real_fsync(fd)

    monkeypatch.setattr(os, "replace", replace)
    monkeypatch.setattr(os, "open", opened)
    monkeypatch.setattr(os, "fsync", fsync)
    fileio.atomic_write_bytes(tmp_path / "a.json", b"{}")
    opened_at = next(i for i, e in enumerate(events) if e.startswith("open-dir-"))
    directory_fd = events[opened_at].removeprefix("open-dir-")
    assert events.index("replace") < opened_at and f"fsync-{directory_fd}" in events[opened_at:]
    assert (tmp_path / "a.json").read_bytes() == b"{}"


# --------------------------------------------------------------------------- valid files


def real_json_files() -> Iterator[Path]:
    from arc_editor.paths import data_dir

    roots = [SCENES_DIR, CONSTRAINTS_DIR, Path(__file__).parent / "golden", data_dir()]
    for root in roots:
        if root.is_dir():
            yield from sorted(p for p in root.rglob("*.json*") if p.is_file())


def test_every_real_json_file_reads_within_the_bounds() -> None:
    """The caps are far above any legitimate file: depth ≤ 8 of 64, size ≤ 2 MB of 256 MiB."""
    files = list(real_json_files())
    assert len(files) > 20
    for path in files:
        read_json(path)
        raw = path.read_bytes()
        text = gzip.decompress(raw) if raw[:2] == b"\x1f\x8b" else raw
        assert fileio.json_depth(text) <= 8, path
        assert len(text) < 8 << 20, path
