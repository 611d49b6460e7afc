"""Skill files: ``skill.json`` (everything a person may read) + ``skill.npz`` (the arrays).

No pickle anywhere: the JSON holds the demonstrations' references, the constraint set, the
parameters, the seed and every keyframe's kind, constraints, status and feasibility; the NPZ
(written and read with ``allow_pickle=False``) holds the alignment indices and each keyframe's
steps, demonstration points and relearnt points. Loading refits the KDEs from the stored points
(fitting is deterministic), so ``load(save(skill))`` reproduces the skill exactly.

Both files are written atomically, arrays first; the JSON names the NPZ and its SHA-256, so a
JSON paired with the wrong or a torn NPZ is rejected instead of silently mis-loaded. The NPZ's
name carries its hash (``skill.<sha16>.npz``): new arrays never overwrite the ones the JSON on
disk still names, so a crash between the two renames cannot break the saved pair.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from arc_editor.constraints import ConstraintSet
from arc_editor.errors import (
    ArcEditorError,
    ConstraintError,
    InputFileError,
    LearningParameterError,
    LfdError,
)
from arc_editor.fileio import (
    atomic_write_json,
    read_versioned_json,
)
from arc_editor.lfd.alignment import Alignment
from arc_editor.lfd.keyframe_model import LearnedKeyframe
from arc_editor.lfd.keyframes import KeyframeSpec
from arc_editor.lfd.parameters import LearningParameters
from arc_editor.lfd.sidecar import read_sidecar, remove_unreferenced_arrays, write_sidecar
from arc_editor.lfd.skill import DemoReference, Skill
from arc_editor.npz_file import npz_arrays
from arc_editor.validation import (
    Key,
    check_array,
    expect,
    integer,
    list_of,
    mapping_of,
    number,
    object_of,
    one_of,
    optional,
    record,
    string,
    string_list,
)

SCHEMA = "arc-editor/skill"
VERSION = 1


class SkillFileError(InputFileError):
    """A skill file (or its arrays) is malformed or from another schema version."""


def encode_arrays(skill: Skill) -> bytes:
    """The skill's arrays as NPZ bytes (no pickle)."""
    arrays: dict[str, np.ndarray] = {}
    for demo, indices in enumerate(skill.alignment.indices):
        arrays[f"alignment_{demo}"] = np.asarray(indices, dtype=np.int64)
    for keyframe in skill.keyframes:
        prefix = f"keyframe_{keyframe.index}"
        arrays[f"{prefix}_steps"] = np.asarray(keyframe.spec.steps, dtype=np.int64)
        arrays[f"{prefix}_data"] = keyframe.data
        arrays[f"{prefix}_points"] = (
            keyframe.points if keyframe.points is not None else np.zeros((0, 7))
        )
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **arrays)
    return buffer.getvalue()


def encode_skill(skill: Skill, arrays_file: str, sha256: str) -> dict[str, Any]:
    """The JSON payload of a skill whose arrays are in ``arrays_file`` (a sibling name)."""
    keyframes = [
        {
            "index": keyframe.index,
            "kind": keyframe.kind,
            "derived_constraint_ids": sorted(keyframe.spec.constraint_ids),
            "constraint_ids": sorted(keyframe.constraint_ids),
            "status": keyframe.status,
            "feasibility": keyframe.feasibility,
            "violations": keyframe.violations,
        }
        for keyframe in skill.keyframes
    ]
    return {
        "schema": SCHEMA,
        "version": VERSION,
        "demos": [{"name": d.name, "source": d.source, "frames": d.frames} for d in skill.demos],
        "scene": skill.scene_name,
        "seed": skill.seed,
        "parameters": skill.params.to_json(),
        "constraints": skill.constraints.to_json(),
        "alignment": {
            "reference": skill.alignment.reference,
            "iterations": skill.alignment.iterations,
            "applied": [sorted(ids) for ids in skill.alignment.applied],
        },
        "keyframes": keyframes,
        "arrays": {"file": arrays_file, "sha256": sha256},
    }


def write_arrays(skill: Skill, path: str | Path) -> tuple[str, str]:
    """Write the arrays of the JSON file ``path`` (content-addressed, atomically) before the
    JSON itself; returns ``(file name, sha256)`` for the payload."""
    return write_sidecar(path, encode_arrays(skill))


def save_skill(skill: Skill, path: str | Path) -> Path:
    """Write ``path`` (JSON) and its content-addressed ``.npz`` beside it, arrays first.

    Write order (each step atomic): new arrays under their own name, the JSON naming them, then
    the arrays no JSON names any more are removed. A crash at any instant leaves a JSON whose
    arrays exist and match.
    """
    arrays_file, sha = write_arrays(skill, path)
    written = atomic_write_json(path, encode_skill(skill, arrays_file, sha))
    remove_unreferenced_arrays(path, {arrays_file})
    return written


# --------------------------------------------------------------------------- loading

KEYFRAME_KINDS = ("boundary", "intermediate")
KEYFRAME_STATUSES = ("ok", "infeasible", "culled")
DOF = 7
"""Joints of every configuration in a skill's arrays (the Sawyer arm)."""
DEMO = record(
    {
        "name": Key(string(what="a string")),
        "source": Key(string(what="a string")),
        "frames": Key(integer(minimum=1)),
    },
    what="a demonstration reference {name, source, frames}",
    allow_unknown=True,
)
ALIGNMENT = record(
    {
        "reference": Key(integer(minimum=0)),
        "iterations": Key(integer(minimum=0)),
        "applied": Key(
            list_of(string_list(what="a list of constraint ids"), min_length=1, what="a list")
        ),
    },
    what="the alignment {reference, iterations, applied}",
    allow_unknown=True,
)
KEYFRAME = record(
    {
        "index": Key(integer(minimum=0)),
        "kind": Key(one_of(KEYFRAME_KINDS)),
        "derived_constraint_ids": Key(string_list(what="a list of constraint ids")),
        "constraint_ids": Key(string_list(what="a list of constraint ids")),
        "status": Key(one_of(KEYFRAME_STATUSES)),
        "feasibility": Key(number(minimum=0.0, maximum=1.0)),
        "violations": Key(mapping_of(integer(minimum=0))),
    },
    what="a keyframe",
    allow_unknown=True,
)
SKILL = record(
    {
        "demos": Key(list_of(DEMO, min_length=1, what="a list of demonstrations")),
        "scene": Key(optional(string(what="a scene name or null")), None),
        "seed": Key(integer(minimum=0)),
        "parameters": Key(object_of(what="an object of learning parameters")),
        "constraints": Key(object_of(what="a constraint set object")),
        "alignment": Key(ALIGNMENT),
        "keyframes": Key(list_of(KEYFRAME, min_length=1, what="a list of keyframes")),
        "arrays": Key(
            record(
                {
                    "file": Key(
                        string(
                            pattern=r"[^/\\\x00]+\.npz",
                            what="the arrays file's name, beside the skill file (no directory)",
                        )
                    ),
                    "sha256": Key(string(pattern=r"[0-9a-f]{64}", what="64 hex digits")),
                },
                allow_unknown=True,
            )
        ),
    },
    what="a skill object",
    allow_unknown=True,
)
"""The JSON layout :func:`encode_skill` writes. Unknown keys are kept out of the result rather
than refused: the save side may grow a key before this reader learns it."""


def load_skill(path: str | Path) -> Skill:
    """Read a skill written by :func:`save_skill`; any problem raises :class:`SkillFileError`."""
    target = Path(path)
    payload = read_versioned_json(
        target,
        error=SkillFileError,
        schema=SCHEMA,
        version=VERSION,
        what="a skill file",
    )
    return decode_skill(payload, target)


def decode_skill(payload: Any, target: Path) -> Skill:
    """A skill from its JSON payload (read from, or embedded in, the file ``target``; its
    arrays file lies beside ``target``); any problem raises :class:`SkillFileError`.

    Every value is typed before use and every array checked for shape, dtype and range, so
    the errors name the key path (``keyframes[3].constraint_ids``) or the array
    (``keyframe_3_data``); the last-resort wrapper below should never fire.
    """
    try:
        return _skill_from(payload, Path(target))
    except SkillFileError:
        raise
    except (KeyError, TypeError, ValueError, IndexError, ArcEditorError) as exc:
        raise SkillFileError(target, "", f"is not a valid skill file ({exc})") from exc


def _parameters(raw: dict[str, Any], demos: int, target: Path) -> LearningParameters:
    """The learning parameters, checked by :class:`LearningParameters` itself (types and bounds
    have one home, :mod:`arc_editor.lfd.parameters`); the file adds that a numeric reference
    names one of its own demonstrations."""
    try:
        params = LearningParameters.from_json(raw)
    except LearningParameterError as exc:
        raise SkillFileError(target, f"parameters.{exc.name}", str(exc)) from exc
    except LfdError as exc:
        raise SkillFileError(target, "parameters", str(exc)) from exc
    reference = params.reference
    if not isinstance(reference, str) and reference >= demos:
        raise SkillFileError(
            target,
            "parameters.reference",
            f"a demonstration index from 0 to {demos - 1}, or longest/shortest",
        )
    return params


def _constraints(raw: dict[str, Any], target: Path) -> ConstraintSet:
    try:
        return ConstraintSet.from_json(raw, target)
    except ConstraintError as exc:
        field = f"constraints.{exc.field}" if exc.field else "constraints"
        raise SkillFileError(target, field, exc.expected) from exc


def _read_arrays(values: dict[str, Any], target: Path) -> tuple[Path, dict[str, np.ndarray]]:
    """The arrays file beside ``target``, its SHA-256 checked, unpacked."""
    npz_path, data = read_sidecar(
        target, values["arrays"]["file"], values["arrays"]["sha256"], error=SkillFileError
    )
    names = [f"alignment_{i}" for i in range(len(values["demos"]))]
    for entry in values["keyframes"]:
        prefix = f"keyframe_{entry['index']}"
        names += [f"{prefix}_steps", f"{prefix}_data", f"{prefix}_points"]
    return npz_path, npz_arrays(data, npz_path, names, error=SkillFileError)


def _indices(
    array: np.ndarray, npz: Path, name: str, length: int, upper: int, what: str
) -> NDArray[np.int64]:
    """An integer array of ``length`` entries in ``0..upper-1``, non-decreasing."""
    result = check_array(array, npz, name, SkillFileError, shape=(length,), kinds="iu")
    if result.size and (result.min() < 0 or result.max() >= upper):
        raise SkillFileError(npz, name, f"{what} in 0..{upper - 1}")
    if result.size > 1 and np.any(np.diff(result) < 0):
        raise SkillFileError(npz, name, f"{what} in increasing order")
    return result


def _skill_from(payload: Any, target: Path) -> Skill:
    error = SkillFileError
    values = expect(SKILL, payload, target, "", error)
    demos = tuple(DemoReference(d["name"], d["source"], d["frames"]) for d in values["demos"])
    params = _parameters(values["parameters"], len(demos), target)
    constraints = _constraints(values["constraints"], target)
    known = set(constraints)

    raw_alignment = values["alignment"]
    steps = len(raw_alignment["applied"])
    if raw_alignment["reference"] >= len(demos):
        raise error(target, "alignment.reference", f"a demonstration index in 0..{len(demos) - 1}")
    entries = values["keyframes"]
    for position, entry in enumerate(entries):
        where = f"keyframes[{position}]"
        if entry["index"] != position:
            raise error(
                target,
                f"{where}.index",
                f"{position}, the keyframe's place in the list (got {entry['index']})",
            )
        unknown = sorted(set(entry["constraint_ids"]) - known)
        if unknown:
            raise error(
                target,
                f"{where}.constraint_ids",
                f"ids of the skill's constraints ({', '.join(sorted(known)) or 'none'}); "
                f"unknown: {', '.join(unknown)}",
            )

    npz, arrays = _read_arrays(values, target)
    indices = tuple(
        _indices(
            arrays[f"alignment_{i}"], npz, f"alignment_{i}", steps, demo.frames, "frame indices"
        )
        for i, demo in enumerate(demos)
    )
    alignment = Alignment(
        reference=raw_alignment["reference"],
        indices=indices,
        applied=tuple(frozenset(ids) for ids in raw_alignment["applied"]),
        iterations=raw_alignment["iterations"],
    )
    keyframes = []
    for entry in entries:
        prefix = f"keyframe_{entry['index']}"
        window = _indices(
            arrays[f"{prefix}_steps"],
            npz,
            f"{prefix}_steps",
            len(arrays[f"{prefix}_steps"]),
            steps,
            "aligned steps",
        )
        if not window.size:
            raise error(npz, f"{prefix}_steps", "at least one aligned step")
        data = check_array(
            arrays[f"{prefix}_data"], npz, f"{prefix}_data", error, shape=(None, DOF), kinds="iuf"
        )
        if not len(data):
            raise error(npz, f"{prefix}_data", f"at least one configuration of {DOF} joints")
        points = check_array(
            arrays[f"{prefix}_points"],
            npz,
            f"{prefix}_points",
            error,
            shape=(None, DOF),
            kinds="iuf",
        )
        spec = KeyframeSpec(
            entry["index"], entry["kind"], window, frozenset(entry["derived_constraint_ids"])
        )
        keyframes.append(
            LearnedKeyframe(
                spec=spec,
                constraint_ids=frozenset(entry["constraint_ids"]),
                data=data,
                points=points,
                feasibility=entry["feasibility"],
                status=entry["status"],
                violations=dict(entry["violations"]),
            )
        )
    return Skill(
        demos=demos,
        constraints=constraints,
        params=params,
        seed=values["seed"],
        alignment=alignment,
        keyframes=keyframes,
        scene_name=values["scene"],
    )
