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

import glob
import hashlib
import io
import re
from pathlib import Path
from typing import Any

import numpy as np

from arc_editor.constraints import ConstraintSet
from arc_editor.errors import ArcEditorError, InputFileError
from arc_editor.fileio import (
    atomic_write_bytes,
    atomic_write_json,
    read_versioned_json,
)
from arc_editor.lfd.alignment import Alignment
from arc_editor.lfd.keyframe_model import LearnedKeyframe
from arc_editor.lfd.keyframes import KeyframeSpec
from arc_editor.lfd.parameters import LearningParameters
from arc_editor.lfd.skill import DemoReference, Skill

SCHEMA = "arc-editor/skill"
VERSION = 1


class SkillFileError(InputFileError):
    """A skill file (or its arrays) is malformed or from another schema version."""


ARRAYS_NAME = re.compile(r"\.[0-9a-f]{16}\.npz$")
"""How a content-addressed arrays file name ends: ``.<first 16 hex digits of SHA-256>.npz``."""


def arrays_name(path: str | Path, sha256: str) -> str:
    """The arrays file of the JSON file ``path`` holding arrays with this SHA-256.

    Content-addressed, so writing new arrays never touches the ones the JSON on disk still
    names: a crash between the two renames leaves the old pair intact and loadable.
    """
    return Path(path).name.removesuffix(".json") + f".{sha256[:16]}.npz"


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
    data = encode_arrays(skill)
    sha = hashlib.sha256(data).hexdigest()
    target = Path(path).with_name(arrays_name(path, sha))
    if not (target.is_file() and hashlib.sha256(target.read_bytes()).hexdigest() == sha):
        atomic_write_bytes(target, data)
    return target.name, sha


def remove_unreferenced_arrays(path: str | Path, keep: set[str]) -> list[Path]:
    """After the JSON ``path`` was renamed into place: delete its older arrays files (and a
    legacy ``<name>.npz``) whose names are not in ``keep``."""
    target = Path(path)
    stem = target.name.removesuffix(".json")
    removed = []
    for candidate in target.parent.glob(f"{glob.escape(stem)}.*npz"):
        name = candidate.name
        legacy = name == f"{stem}.npz"
        addressed = name.startswith(f"{stem}.") and bool(
            ARRAYS_NAME.fullmatch(name[len(stem) :])
        )
        if (legacy or addressed) and name not in keep:
            candidate.unlink(missing_ok=True)
            removed.append(candidate)
    return removed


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
    arrays file lies beside ``target``); any problem raises :class:`SkillFileError`."""
    try:
        return _skill_from(payload, target)
    except SkillFileError:
        raise
    except (KeyError, TypeError, ValueError, ArcEditorError) as exc:
        raise SkillFileError(target, "", f"is not a valid skill file ({exc})") from exc


def _skill_from(payload: dict[str, Any], target: Path) -> Skill:
    meta = payload["arrays"]
    npz_path = target.with_name(str(meta["file"]))
    try:
        data = npz_path.read_bytes()
    except OSError as exc:
        raise SkillFileError(npz_path, "", f"arrays file missing ({exc.strerror})") from exc
    if hashlib.sha256(data).hexdigest() != meta["sha256"]:
        raise SkillFileError(npz_path, "", "does not match its skill file (SHA-256 differs)")
    with np.load(io.BytesIO(data), allow_pickle=False) as npz:
        arrays = {name: npz[name] for name in npz.files}
    demos = tuple(DemoReference(d["name"], d["source"], int(d["frames"])) for d in payload["demos"])
    alignment_json = payload["alignment"]
    alignment = Alignment(
        reference=int(alignment_json["reference"]),
        indices=tuple(arrays[f"alignment_{i}"] for i in range(len(demos))),
        applied=tuple(frozenset(ids) for ids in alignment_json["applied"]),
        iterations=int(alignment_json["iterations"]),
    )
    constraints = ConstraintSet.from_json(payload["constraints"], target)
    keyframes = []
    for entry in payload["keyframes"]:
        prefix = f"keyframe_{entry['index']}"
        spec = KeyframeSpec(
            int(entry["index"]),
            str(entry["kind"]),
            arrays[f"{prefix}_steps"],
            frozenset(entry["derived_constraint_ids"]),
        )
        keyframes.append(
            LearnedKeyframe(
                spec=spec,
                constraint_ids=frozenset(entry["constraint_ids"]),
                data=arrays[f"{prefix}_data"],
                points=arrays[f"{prefix}_points"],
                feasibility=float(entry["feasibility"]),
                status=str(entry["status"]),
                violations={str(k): int(v) for k, v in entry["violations"].items()},
            )
        )
    return Skill(
        demos=demos,
        constraints=constraints,
        params=LearningParameters.from_json(payload["parameters"]),
        seed=int(payload["seed"]),
        alignment=alignment,
        keyframes=keyframes,
        scene_name=payload.get("scene"),
    )
