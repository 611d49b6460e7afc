"""Editing sessions on disk: the model skill and the draft, saved and loaded as transactions.

A session is one JSON file (``arc-editor/session`` v3) that embeds the model skill's JSON, the
draft and the demonstration list (references to the demonstrations' files, which of them train:
:class:`~arc_editor.demos.demo_set.DemoSet`), plus one content-addressed arrays file beside it
(``<session>.<sha16>.npz``, see :mod:`arc_editor.lfd.skill_file`). The write order makes the
session file the single commit point: new arrays under a new name, then the session file (temp
file + fsync + rename + directory fsync), then the arrays nothing names any more are removed. A
kill at any instant leaves a session file whose arrays exist and match, so it always resumes with
every acknowledged edit.

Loading parses and checks everything — the header, the skill and its arrays, every field of the
draft, every keyframe and constraint id the draft names, the reconstruction — before returning a
:class:`LoadedSession`; nothing of the running editor changes until the caller installs it.

Version 1 sessions (``session.json`` naming a sibling ``session.skill.json``) and version 2 (no
demonstration list: the editor keeps its own and marks in training those the skill was learnt
from) still load; saving writes version 3.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

from arc_editor.demos.demo_set import DemoSet, trained_by
from arc_editor.errors import ArcEditorError, InputFileError
from arc_editor.fileio import atomic_write_json, check_header, read_json
from arc_editor.lfd.draft import Draft
from arc_editor.lfd.reconstruction import Reconstruction
from arc_editor.lfd.sidecar import remove_unreferenced_arrays
from arc_editor.lfd.skill import Skill
from arc_editor.lfd.skill_file import (
    SkillFileError,
    decode_skill,
    encode_skill,
    load_skill,
    write_arrays,
)
from arc_editor.robot import Sawyer

if TYPE_CHECKING:
    from arc_editor.scene import Scene

SESSION_SCHEMA = "arc-editor/session"
SESSION_VERSION = 3
READABLE_VERSIONS = (1, 2, 3)


class SessionFileError(InputFileError):
    """A session file is malformed, from another schema version, or does not fit its skill."""


class SessionContents(NamedTuple):
    """What a session file holds, parsed and checked."""

    model: Skill
    draft: Draft
    demos: DemoSet | None
    """``None`` for files from before version 3."""
    missing: list[str]
    """Listed demonstrations whose files did not load (one line each)."""


class LoadedSession(NamedTuple):
    """A session read and checked completely, ready to install."""

    path: Path
    model: Skill
    draft: Draft
    reconstruction: Reconstruction
    demos: DemoSet | None
    missing: list[str]


class SessionWriter:
    """Saves sessions; remembers the arrays it wrote so an autosave after a draft-only edit
    does not encode the model's arrays again."""

    def __init__(self) -> None:
        self._arrays: dict[Path, tuple[Skill, str, str]] = {}

    def save(
        self, path: str | Path, model: Skill, draft: Draft, demos: DemoSet | None = None
    ) -> Path:
        """Write the session atomically (see the module docstring for the order)."""
        target = Path(path)
        cached = self._arrays.get(target)
        if cached is not None and cached[0] is model and (target.parent / cached[1]).is_file():
            arrays_file, sha = cached[1], cached[2]
        else:
            arrays_file, sha = write_arrays(model, target)
            self._arrays[target] = (model, arrays_file, sha)
        payload = {
            "schema": SESSION_SCHEMA,
            "version": SESSION_VERSION,
            "skill": encode_skill(model, arrays_file, sha),
            "draft": draft.to_json(),
            "demos": (demos if demos is not None else DemoSet()).to_json(target),
        }
        written = atomic_write_json(target, payload)
        remove_unreferenced_arrays(target, {arrays_file})
        return written


def read_session(path: str | Path, *, known_demos: DemoSet | None = None) -> SessionContents:
    """Parse a session file, its skill and its demonstration list; raise
    :class:`SessionFileError` (or the skill's :class:`~arc_editor.lfd.skill_file.SkillFileError`)
    naming the file and field. ``known_demos`` (the editor's list) resolves entries saved
    without a file."""
    target = Path(path)
    payload = read_json(target, error=SessionFileError)
    version = payload.get("version") if isinstance(payload, dict) else None
    readable = type(version) is int and version in READABLE_VERSIONS  # JSON true is not 1
    payload = check_header(
        payload,
        target,
        schema=SESSION_SCHEMA,
        version=version if readable else SESSION_VERSION,
        error=SessionFileError,
        what="a session file",
    )
    skill_entry: Any = payload.get("skill")
    if version == 1:
        if not isinstance(skill_entry, str) or Path(skill_entry).name != skill_entry:
            raise SessionFileError(target, "skill", "the name of a skill file beside the session")
        model = load_skill(target.with_name(skill_entry))
    else:
        if not isinstance(skill_entry, dict):
            raise SessionFileError(target, "skill", "the embedded skill (an object)")
        try:
            model = decode_skill(skill_entry, target)
        except SkillFileError as exc:
            if exc.path is None or exc.path.resolve() != target.resolve():
                raise  # the arrays file: named as it is
            field = f"skill.{exc.field}" if exc.field else "skill"
            raise SessionFileError(target, field, exc.expected) from exc
    draft = Draft.from_json(payload.get("draft"), target)
    draft.check_fits(model, target)
    if version is not None and version < 3:
        return SessionContents(model, draft, None, [])
    demos, missing = DemoSet.from_json(
        payload.get("demos"), target, known=known_demos, error=SessionFileError
    )
    return SessionContents(model, draft, demos, missing)


def load_session(
    path: str | Path,
    robot: Sawyer,
    scene: Scene | None = None,
    *,
    known_demos: DemoSet | None = None,
) -> LoadedSession:
    """Read, check and reconstruct a session; nothing outside this call changes. A file from
    before version 3 gets ``known_demos`` with ``in_training`` said by its skill."""
    target = Path(path)
    model, draft, demos, missing = read_session(target, known_demos=known_demos)
    if demos is None and known_demos is not None:
        demos = known_demos.with_training_from(trained_by(model.demos))
    try:
        reconstruction = model.reconstruct(robot, scene=scene)
    except ArcEditorError as exc:
        raise SessionFileError(target, "skill", f"a skill that reconstructs ({exc})") from exc
    return LoadedSession(target, model, draft, reconstruction, demos, missing)
