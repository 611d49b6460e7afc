"""Skill files: ``skill.json`` (everything a person may read) + ``skill.npz`` (the arrays).

No pickle anywhere: the JSON holds the demonstrations' references, the constraint set, the
parameters, the seed and every keyframe's kind, constraints, status and feasibility; the NPZ
(written and read with ``allow_pickle=False``) holds the alignment indices and each keyframe's
steps, demonstration points and relearnt points. Loading refits the KDEs from the stored points
(fitting is deterministic), so ``load(save(skill))`` reproduces the skill exactly.

Both files are written atomically, arrays first; the JSON names the NPZ and its SHA-256, so a
JSON paired with the wrong or a torn NPZ is rejected instead of silently mis-loaded.
"""

from __future__ import annotations

import hashlib
import io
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


def arrays_path(path: str | Path) -> Path:
    target = Path(path)
    return target.with_name(target.name.removesuffix(".json") + ".npz")


def save_skill(skill: Skill, path: str | Path) -> Path:
    """Write ``path`` (JSON) and its ``.npz`` beside it, atomically, arrays first."""
    target = Path(path)
    arrays: dict[str, np.ndarray] = {}
    for demo, indices in enumerate(skill.alignment.indices):
        arrays[f"alignment_{demo}"] = np.asarray(indices, dtype=np.int64)
    keyframes = []
    for keyframe in skill.keyframes:
        prefix = f"keyframe_{keyframe.index}"
        arrays[f"{prefix}_steps"] = np.asarray(keyframe.spec.steps, dtype=np.int64)
        arrays[f"{prefix}_data"] = keyframe.data
        arrays[f"{prefix}_points"] = (
            keyframe.points if keyframe.points is not None else np.zeros((0, 7))
        )
        keyframes.append(
            {
                "index": keyframe.index,
                "kind": keyframe.kind,
                "derived_constraint_ids": sorted(keyframe.spec.constraint_ids),
                "constraint_ids": sorted(keyframe.constraint_ids),
                "status": keyframe.status,
                "feasibility": keyframe.feasibility,
                "violations": keyframe.violations,
            }
        )
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **arrays)
    data = buffer.getvalue()
    npz = atomic_write_bytes(arrays_path(target), data)
    payload = {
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
        "arrays": {"file": npz.name, "sha256": hashlib.sha256(data).hexdigest()},
    }
    return atomic_write_json(target, payload)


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
