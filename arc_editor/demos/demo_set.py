"""The session's demonstrations as a managed list: which exist, what they are called, which train.

A :class:`DemoSet` is an immutable value, so undo can keep the list it replaced and a relearn
job can carry the list it learns from. Each :class:`DemoEntry` has a *key* that stays the same
when it is renamed or others are removed (``d1``, ``d2``, … in the order they joined), the name
the user sees, whether the skill is learnt from it, where it came from (``built-in``,
``imported``, ``recorded``) and the file it lives in.

On disk (inside a session file, :mod:`arc_editor.lfd.session`) the list is references, never a
copy of the data: each entry names its file relative to the session's folder *and* absolutely,
so a session moved together with its demonstrations and one moved alone both resolve. A file
that no longer loads is reported, not fatal: the rest of the list still opens.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, NamedTuple

from arc_editor.demos.io import load_demonstration
from arc_editor.demos.model import Demonstration
from arc_editor.errors import ArcEditorError, InputFileError, LfdError
from arc_editor.validation import expect_dict, expect_key

ORIGINS = ("built-in", "imported", "recorded")
MAX_NAME_CHARS = 64


@dataclass(frozen=True)
class DemoEntry:
    """One demonstration of the session (compared by everything but its arrays)."""

    key: str
    demo: Demonstration = field(compare=False)
    name: str
    in_training: bool
    origin: str = "imported"
    file: Path | None = None

    @property
    def frames(self) -> int:
        return self.demo.n_frames


class ResolvedList(NamedTuple):
    """A demonstration list read from a file: what loaded, and what did not (one line each)."""

    demos: DemoSet
    missing: list[str]


def check_name(name: Any) -> str:
    """A demonstration name as typed: trimmed, 1–64 printable characters."""
    if not isinstance(name, str) or not name.strip():
        raise LfdError("a demonstration name must be a non-empty text")
    text = name.strip()
    if len(text) > MAX_NAME_CHARS or not text.isprintable():
        raise LfdError(
            f"a demonstration name is at most {MAX_NAME_CHARS} printable characters "
            f"(got {len(text)})"
        )
    return text


@dataclass(frozen=True)
class DemoSet:
    """An ordered, immutable list of :class:`DemoEntry` (see the module docstring)."""

    entries: tuple[DemoEntry, ...] = ()

    @classmethod
    def of(
        cls,
        demos: Iterable[Demonstration],
        *,
        origin: str = "imported",
        trained: Callable[[Demonstration], bool] | None = None,
    ) -> DemoSet:
        """Entries for ``demos`` in order; ``trained`` says which the skill learnt from (all
        when not given)."""
        entries = tuple(
            DemoEntry(
                key=f"d{number}",
                demo=demo,
                name=demo.name,
                in_training=True if trained is None else trained(demo),
                origin=origin,
                file=_file_of(demo),
            )
            for number, demo in enumerate(demos, start=1)
        )
        return cls(entries)

    def __len__(self) -> int:
        return len(self.entries)

    def __iter__(self) -> Any:
        return iter(self.entries)

    @property
    def keys(self) -> list[str]:
        return [entry.key for entry in self.entries]

    def get(self, key: str) -> DemoEntry:
        for entry in self.entries:
            if entry.key == key:
                return entry
        raise LfdError(f"no demonstration {key!r} in this session")

    @property
    def demos(self) -> list[Demonstration]:
        return [entry.demo for entry in self.entries]

    @property
    def training_keys(self) -> frozenset[str]:
        return frozenset(entry.key for entry in self.entries if entry.in_training)

    def training(self) -> list[Demonstration]:
        """The demonstrations a relearn learns from, in list order."""
        return [entry.demo for entry in self.entries if entry.in_training]

    def next_key(self, *others: DemoSet) -> str:
        """A key no entry of this list (or of ``others``) uses."""
        used = {int(key[1:]) for s in (self, *others) for key in s.keys if key[1:].isdecimal()}
        return f"d{max(used, default=0) + 1}"

    # ------------------------------------------------------------------ changes (new values)
    def with_added(self, entry: DemoEntry) -> DemoSet:
        if entry.key in self.keys:
            raise LfdError(f"a demonstration with key {entry.key!r} is already listed")
        return DemoSet((*self.entries, entry))

    def with_training(self, key: str, in_training: bool) -> DemoSet:
        return self._replaced(key, in_training=bool(in_training))

    def renamed(self, key: str, name: str) -> DemoSet:
        text = check_name(name)
        clash = [e for e in self.entries if e.name == text and e.key != key]
        if clash:
            raise LfdError(f"another demonstration is already called {text!r}")
        return self._replaced(key, name=text)

    def without(self, key: str) -> DemoSet:
        self.get(key)
        return DemoSet(tuple(entry for entry in self.entries if entry.key != key))

    def _replaced(self, key: str, **changes: Any) -> DemoSet:
        self.get(key)
        return DemoSet(tuple(replace(e, **changes) if e.key == key else e for e in self.entries))

    def with_training_from(self, trained: Callable[[Demonstration], bool]) -> DemoSet:
        """This list with ``in_training`` said again by ``trained`` (a skill loaded from a file
        that does not list its demonstrations: see :func:`trained_by`)."""
        return DemoSet(tuple(replace(e, in_training=bool(trained(e.demo))) for e in self.entries))

    # ------------------------------------------------------------------ files
    def to_json(self, session_path: Path) -> list[dict[str, Any]]:
        """References to the entries' files, relative to ``session_path``'s folder and
        absolute. An entry without a file is kept by name only (see :meth:`from_json`)."""
        folder = session_path.resolve().parent
        out: list[dict[str, Any]] = []
        for entry in self.entries:
            item: dict[str, Any] = {
                "key": entry.key,
                "name": entry.name,
                "in_training": entry.in_training,
                "origin": entry.origin,
                "frames": entry.frames,
                "file": None,
                "absolute": None,
            }
            if entry.file is not None:
                absolute = entry.file.resolve()
                item["file"] = Path(os.path.relpath(absolute, folder)).as_posix()
                item["absolute"] = str(absolute)
            out.append(item)
        return out

    @classmethod
    def from_json(
        cls,
        payload: Any,
        session_path: Path,
        *,
        known: DemoSet | None = None,
        error: type[InputFileError] = InputFileError,
    ) -> ResolvedList:
        """Read a list written by :meth:`to_json`: each entry's file is loaded (relative path
        first, then absolute); an entry without a file is matched by name and frame count in
        ``known`` (the editor's current list). Entries that resolve nowhere are left out and
        named in ``missing``; a malformed entry raises ``error`` naming its field."""
        if not isinstance(payload, list):
            raise error(session_path, "demos", "a list of demonstration entries")
        folder = session_path.resolve().parent
        entries: list[DemoEntry] = []
        missing: list[str] = []
        seen: set[str] = set()
        for number, raw in enumerate(payload):
            where = f"demos[{number}]"
            item = expect_dict(raw, session_path, where, error, what="a demonstration entry")
            key = expect_key(item, "key", session_path, where, error)
            if not (isinstance(key, str) and key[:1] == "d" and key[1:].isdecimal()):
                raise error(session_path, f"{where}.key", 'a key like "d3"')
            if key in seen:
                raise error(session_path, f"{where}.key", f"a key used once ({key} repeats)")
            seen.add(key)
            try:
                name = check_name(item.get("name"))
            except LfdError as exc:
                raise error(session_path, f"{where}.name", str(exc)) from exc
            in_training = item.get("in_training")
            if type(in_training) is not bool:
                raise error(session_path, f"{where}.in_training", "true or false")
            origin = item.get("origin")
            if origin not in ORIGINS:
                raise error(session_path, f"{where}.origin", f"one of {', '.join(ORIGINS)}")
            demo, problem = _resolve(item, folder, known, name)
            if demo is None:
                missing.append(f"{name}: {problem}")
                continue
            entries.append(DemoEntry(key, demo, name, in_training, origin, _file_of(demo)))
        return ResolvedList(cls(tuple(entries)), missing)


def _file_of(demo: Demonstration) -> Path | None:
    file = demo.metadata.get("file")
    return Path(file) if isinstance(file, str) and file else None


def _resolve(
    item: dict[str, Any], folder: Path, known: DemoSet | None, name: str
) -> tuple[Demonstration | None, str]:
    """The demonstration an entry refers to, or why none was found."""
    candidates: list[Path] = []
    for field_name in ("file", "absolute"):
        value = item.get(field_name)
        if isinstance(value, str) and value:
            candidates.append(folder / value if field_name == "file" else Path(value))
    problems: list[str] = []
    for candidate in candidates:
        if not candidate.is_file():
            problems.append(f"{candidate} does not exist")
            continue
        try:
            return load_demonstration(candidate), ""
        except (ArcEditorError, OSError) as exc:
            problems.append(str(exc))
    for entry in known.entries if known is not None else ():
        same_name = entry.name == name or entry.demo.name == name
        if same_name and item.get("frames") in (None, entry.frames):
            return entry.demo, ""
    if not candidates:
        problems.append("it has no file and no open demonstration has its name")
    return None, "; ".join(problems)


def trained_by(references: Sequence[Any]) -> Callable[[Demonstration], bool]:
    """Whether a skill with these :class:`~arc_editor.lfd.skill.DemoReference` s learnt from a
    demonstration: same name and (when the reference names one) same source."""
    learnt_from = {(ref.name, str(ref.source or "")) for ref in references}

    def learnt(demo: Demonstration) -> bool:
        source = str(demo.metadata.get("source", demo.metadata.get("file", "")) or "")
        return (demo.name, source) in learnt_from or (demo.name, "") in learnt_from

    return learnt
